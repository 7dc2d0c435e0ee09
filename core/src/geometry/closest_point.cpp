#include "stsculpt/geometry/closest_point.h"

#include <cmath>

#include "geometry/point_kd_tree.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/topology.h"

namespace stsculpt {

std::array<float, 3> closest_triangle_weights(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c)
{
    const Vec3f ab = b - a, ac = c - a, ap = p - a;
    const float d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
    const Vec3f bp = p - b;
    const float d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const float s = d1 / (d1 - d3);
        return {1 - s, s, 0};
    }
    const Vec3f cp = p - c;
    const float d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const float s = d2 / (d2 - d6);
        return {1 - s, 0, s};
    }
    const float va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const float s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return {0, 1 - s, s};
    }
    const float denom = va + vb + vc;
    if (!(denom > 0)) return {1, 0, 0};  // a degenerate triangle
    const float v = vb / denom, w = vc / denom;
    return {1 - v - w, v, w};
}

struct ClosestPoint::Index {
    explicit Index(const TriangleMesh& mesh)
        : faces(vertex_faces(mesh)), cloud{&mesh.positions},
          tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(detail::kd_tree_leaf_size))
    {
    }
    VertexFaces faces;
    detail::PointCloud cloud;
    detail::KdTree tree;
};

ClosestPoint::ClosestPoint(const TriangleMesh& mesh) : mesh_(mesh)
{
    if (mesh.vertex_count() == 0) throw UsageError("ClosestPoint: the mesh has no vertices");
    index_ = std::make_unique<Index>(mesh);
}

ClosestPoint::~ClosestPoint() = default;

ClosestPoint::Result ClosestPoint::operator()(const Vec3f& p) const
{
    const detail::NearestPoint nearest = detail::nearest_point(index_->tree, p);
    Result best;
    best.triangle = ~0u;
    best.vertex = nearest.index;
    best.point = mesh_.positions[nearest.index];
    best.distance = std::sqrt(nearest.squared_distance);
    for (std::uint32_t f : index_->faces.faces_of(nearest.index)) {
        const Triangle& t = mesh_.triangles[f];
        const Vec3f &a = mesh_.positions[t[0]], &b = mesh_.positions[t[1]], &c = mesh_.positions[t[2]];
        const std::array<float, 3> w = closest_triangle_weights(p, a, b, c);
        const Vec3f q = a * w[0] + b * w[1] + c * w[2];
        const float d = distance(p, q);
        if (best.triangle == ~0u || d < best.distance) best = {f, w, nearest.index, q, d};
    }
    return best;
}

} // namespace stsculpt
