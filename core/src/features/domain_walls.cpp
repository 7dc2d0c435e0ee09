#include "stsculpt/features/domain_walls.h"

#include <cmath>
#include <string>

#include "stsculpt/error.h"
#include "../multiversion.h"

namespace stsculpt {

float typical_edge_length(const TriangleMesh& mesh)
{
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t f = 0; f < mesh.triangles.size(); f += 16) {
        const Triangle& t = mesh.triangles[f];
        for (int c = 0; c < 3; ++c) {
            sum += double(sqrnorm(mesh.positions[t[c]] - mesh.positions[t[(c + 1) % 3]]));
            ++count;
        }
    }
    return count ? static_cast<float>(std::sqrt(sum / double(count))) : 0.0f;
}

STSCULPT_MULTIVERSION VertexMask domain_wall_band(const TriangleMesh& mesh, const BoundingBox& domain, const DomainWallOptions& options)
{
    for (float v : {options.contact_edges, options.min_contact_share, options.band_edges})
        if (!(v >= 0) || !std::isfinite(v)) throw UsageError("domain walls: options must be finite and >= 0, got " + std::to_string(v));
    const std::size_t n = mesh.vertex_count();
    VertexMask band(n, 0);
    const float edge = typical_edge_length(mesh);
    if (!(edge > 0) || domain.empty()) return band;

    // Distance of each vertex to the six faces: x-, x+, y-, y+, z-, z+.
    auto distance_to = [&](const Vec3f& p, int face) {
        const int axis = face / 2;
        return face % 2 == 0 ? p[axis] - domain.min[axis] : domain.max[axis] - p[axis];
    };
    const float contact = options.contact_edges * edge;
    std::size_t touching[6] = {0, 0, 0, 0, 0, 0};
    for (const Vec3f& p : mesh.positions)
        for (int face = 0; face < 6; ++face) touching[face] += distance_to(p, face) <= contact ? 1 : 0;
    bool wall[6];
    bool any = false;
    for (int face = 0; face < 6; ++face) {
        wall[face] = double(touching[face]) >= double(options.min_contact_share) * double(n) && touching[face] > 0;
        any = any || wall[face];
    }
    if (!any) return band;
    const float width = options.band_edges * edge;
    for (std::size_t v = 0; v < n; ++v) {
        const Vec3f& p = mesh.positions[v];
        for (int face = 0; face < 6; ++face)
            if (wall[face] && distance_to(p, face) <= width) {
                band[v] = 1;
                break;
            }
    }
    return band;
}

} // namespace stsculpt
