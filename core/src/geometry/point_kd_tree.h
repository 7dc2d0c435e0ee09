#pragma once
// nanoflann's k-d tree over a position array: the nearest-vertex index shared by insertion targets
// (representation/insertion.cpp) and the edited-frame correspondence (features/edited_attributes.cpp).
// Private to the core library.

#include <nanoflann.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt::detail {

/// nanoflann's dataset interface over a position array.
struct PointCloud {
    const std::vector<Vec3f>* points = nullptr;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    float kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][int(dim)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const
    {
        return false;
    }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointCloud>, PointCloud, 3, std::uint32_t>;

/// Leaf size of every tree built here: nanoflann's suggested range for 3-D points.
constexpr std::size_t kd_tree_leaf_size = 16;

/// The point nearest to p and its squared distance. \pre the tree's cloud is not empty.
struct NearestPoint {
    std::uint32_t index = 0;
    float squared_distance = 0;
};
inline NearestPoint nearest_point(const KdTree& tree, const Vec3f& p)
{
    NearestPoint n;
    nanoflann::KNNResultSet<float, std::uint32_t> result(1);
    result.init(&n.index, &n.squared_distance);
    const float query[3] = {p.x, p.y, p.z};
    tree.findNeighbors(result, query, nanoflann::SearchParams());
    return n;
}

} // namespace stsculpt::detail
