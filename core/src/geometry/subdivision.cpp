#include "stsculpt/geometry/subdivision.h"

#include <string>
#include <vector>

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include "stsculpt/error.h"
#include "stsculpt/io/openmesh_bridge.h"

namespace stsculpt {
namespace {
constexpr std::uint32_t kUnused = ~std::uint32_t{0};
}

SubdivisionResult loop_subdivide(const TriangleMesh& mesh, int levels)
{
    if (levels < 0 || levels > 6) throw UsageError("subdivision: levels must be in 0..6, got " + std::to_string(levels));
    if (double(mesh.face_count()) * double(1u << (2 * levels)) > double(1u << 31))
        throw UsageError("subdivision: " + std::to_string(mesh.face_count()) + " faces at " + std::to_string(levels) +
                         " levels would pass 2^31 faces");
    // Vertices no face uses would stay isolated through every level: dropped first.
    TriangleMesh used;
    std::vector<std::uint32_t> renumbered(mesh.vertex_count(), kUnused);
    for (const Triangle& t : mesh.triangles) {
        Triangle u{};
        for (int c = 0; c < 3; ++c) {
            std::uint32_t& r = renumbered[t[c]];
            if (r == kUnused) {
                r = static_cast<std::uint32_t>(used.positions.size());
                used.positions.push_back(mesh.positions[t[c]]);
            }
            u[c] = r;
        }
        used.triangles.push_back(u);
    }
    SubdivisionResult result;
    OpenMeshTriMesh om = to_openmesh(used, &result.faces_refused);
    if (levels > 0) {
        OpenMesh::Subdivider::Uniform::LoopT<OpenMeshTriMesh> loop;
        loop.attach(om);
        if (!loop(static_cast<std::size_t>(levels))) throw Error("subdivision: OpenMesh's Loop subdivider failed");
        loop.detach();
    }
    result.mesh = from_openmesh(om);
    return result;
}

} // namespace stsculpt
