#pragma once
// Symmetric Hausdorff distance between two triangle meshes, sampled at their vertices: for every
// vertex of one mesh, the exact distance to the nearest triangle of the other (closest point on a
// triangle, Ericson, Real-Time Collision Detection 5.1.5), both ways. Candidate triangles are the
// 24 with the nearest centroids (nanoflann k-d tree): a candidate set that misses the nearest
// triangle can only overestimate, so the result is an upper bound of the vertex-sampled distance.
// Written for the tests, independent of the library's own geometry code.

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt::test {

inline Vec3f closest_point_on_triangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c)
{
    const Vec3f ab = b - a, ac = c - a, ap = p - a;
    const float d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Vec3f bp = p - b;
    const float d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
    const Vec3f cp = p - c;
    const float d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
    const float va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    const float denom = 1.0f / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

class TriangleDistance {
public:
    explicit TriangleDistance(const TriangleMesh& m) : mesh_(m), cloud_{&centroids_}, tree_(3, cloud_)
    {
        for (const Triangle& t : m.triangles)
            centroids_.push_back((m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f);
        tree_.buildIndex();
    }

    float distance_to(const Vec3f& p) const
    {
        const std::size_t k = std::min<std::size_t>(24, centroids_.size());
        std::vector<std::uint32_t> index(k);
        std::vector<float> d2(k);
        const float q[3] = {p.x, p.y, p.z};
        const std::size_t found = tree_.knnSearch(q, k, index.data(), d2.data());
        float best = INFINITY;
        for (std::size_t i = 0; i < found; ++i) {
            const Triangle& t = mesh_.triangles[index[i]];
            best = std::min(best, distance(p, closest_point_on_triangle(p, mesh_.positions[t[0]], mesh_.positions[t[1]],
                                                                         mesh_.positions[t[2]])));
        }
        return best;
    }

private:
    struct Cloud {
        const std::vector<Vec3f>* points;
        std::size_t kdtree_get_point_count() const { return points->size(); }
        float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][int(d)]; }
        template <class B>
        bool kdtree_get_bbox(B&) const
        {
            return false;
        }
    };
    const TriangleMesh& mesh_;
    std::vector<Vec3f> centroids_;
    Cloud cloud_;
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, std::uint32_t> tree_;
};

/// max over vertices of a of the distance to b's surface, and the same from b to a.
inline float symmetric_hausdorff(const TriangleMesh& a, const TriangleMesh& b)
{
    const TriangleDistance to_a(a), to_b(b);
    float worst = 0;
    for (const Vec3f& p : a.positions) worst = std::max(worst, to_b.distance_to(p));
    for (const Vec3f& p : b.positions) worst = std::max(worst, to_a.distance_to(p));
    return worst;
}

/// The same for two meshes with the same triangles where only some vertices moved: a vertex
/// that did not move lies on its own unchanged triangles in both meshes (distance 0), so only the
/// moved ones are measured.
inline float symmetric_hausdorff_of_moved(const TriangleMesh& a, const TriangleMesh& b)
{
    const TriangleDistance to_a(a), to_b(b);
    float worst = 0;
    for (std::size_t v = 0; v < a.vertex_count(); ++v) {
        if (a.positions[v] == b.positions[v]) continue;
        worst = std::max({worst, to_b.distance_to(a.positions[v]), to_a.distance_to(b.positions[v])});
    }
    return worst;
}

} // namespace stsculpt::test
