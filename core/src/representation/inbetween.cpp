#include "stsculpt/representation/inbetween.h"

#include "stsculpt/error.h"
#include "stsculpt/geometry/closest_point.h"

namespace stsculpt {

FrameCorrespondence correspond(const ClipFrame& from, const ClipFrame& to)
{
    if (from.kind != to.kind || from.kind == RepresentationKind::differential)
        throw UsageError("correspond: two mesh frames of the same kind expected");
    const ClosestPoint closest(to.mesh);
    FrameCorrespondence c;
    const std::size_t n = from.mesh.vertex_count();
    c.triangle.resize(n);
    c.vertex.resize(n);
    c.weights.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const ClosestPoint::Result r = closest(from.mesh.positions[i]);
        c.triangle[i] = r.triangle;
        c.vertex[i] = r.vertex;
        c.weights[i] = r.weights;
    }
    return c;
}

ClipFrame inbetween(const ClipFrame& from, const ClipFrame& to, const FrameCorrespondence& c, float share)
{
    ClipFrame result = from;
    const bool relative = from.kind == RepresentationKind::relative_mesh;
    auto at = [&](const std::vector<Vec3f>& positions, std::size_t i) {
        if (c.triangle[i] == ~0u) return positions[c.vertex[i]];
        const Triangle& t = to.mesh.triangles[c.triangle[i]];
        return positions[t[0]] * c.weights[i][0] + positions[t[1]] * c.weights[i][1] + positions[t[2]] * c.weights[i][2];
    };
    for (std::size_t i = 0; i < from.mesh.vertex_count(); ++i) {
        const Vec3f& p = from.mesh.positions[i];
        result.mesh.positions[i] = p + (at(to.mesh.positions, i) - p) * share;
        if (!relative) continue;
        const Vec3f& b = from.base_positions[i];
        result.base_positions[i] = b + (at(to.base_positions, i) - b) * share;
        if (p == b) result.mesh.positions[i] = result.base_positions[i];
    }
    return result;
}

} // namespace stsculpt
