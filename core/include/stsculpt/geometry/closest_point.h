#pragma once
/// \file closest_point.h
/// \brief The closest point of a triangle mesh's surface to query points: the nearest vertex
///        (a k-d tree), refined over the triangles around it.
///
/// The refinement over the nearest vertex's fan is exact wherever the closest surface point lies
/// in a triangle touching the nearest vertex (always on meshes whose triangles are not much longer
/// than they are wide, as liquid surfaces are) and an upper bound elsewhere.

#include <array>
#include <cstdint>
#include <memory>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// The closest point of the triangle (a, b, c) to p as barycentric weights, by Voronoi regions
/// (Ericson, Real-Time Collision Detection, 5.1.5); {1, 0, 0} for a degenerate triangle.
std::array<float, 3> closest_triangle_weights(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

class ClosestPoint {
public:
    struct Result {
        std::uint32_t triangle = 0;  ///< absent (~0u) for a mesh without triangles: then `vertex`
        std::array<float, 3> weights{1, 0, 0};  ///< barycentric weights of the point in `triangle`
        std::uint32_t vertex = 0;  ///< the nearest vertex
        Vec3f point{};
        float distance = 0;
    };

    /// \pre mesh has at least one vertex and outlives this object.
    explicit ClosestPoint(const TriangleMesh& mesh);
    ~ClosestPoint();
    ClosestPoint(const ClosestPoint&) = delete;
    ClosestPoint& operator=(const ClosestPoint&) = delete;

    Result operator()(const Vec3f& p) const;

private:
    struct Index;
    const TriangleMesh& mesh_;
    std::unique_ptr<Index> index_;
};

} // namespace stsculpt
