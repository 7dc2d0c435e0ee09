#include "stsculpt/geometry/topology.h"

#include <algorithm>

namespace stsculpt {

VertexFaces vertex_faces(const TriangleMesh& mesh)
{
    const std::size_t n = mesh.vertex_count();
    VertexFaces result;
    result.offsets.assign(n + 1, 0);
    for (const Triangle& t : mesh.triangles)
        for (std::uint32_t v : t) ++result.offsets[v + 1];
    for (std::size_t v = 0; v < n; ++v) result.offsets[v + 1] += result.offsets[v];
    result.faces.resize(result.offsets[n]);
    std::vector<std::uint32_t> cursor(result.offsets.begin(), result.offsets.end() - 1);
    for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f)
        for (std::uint32_t v : mesh.triangles[f]) result.faces[cursor[v]++] = f;
    return result;
}

VertexAdjacency vertex_adjacency(const TriangleMesh& mesh)
{
    // Gathered per vertex from its incident faces: rows are written in order (no scattered
    // writes), a neighbour already in the row is skipped (a manifold interior vertex sees each
    // neighbour twice; rows are about six long, so a scan beats any set), then the row is sorted.
    const VertexFaces incident = vertex_faces(mesh);
    const std::size_t n = mesh.vertex_count();
    VertexAdjacency result;
    result.offsets.assign(n + 1, 0);
    result.neighbors.reserve(incident.faces.size() + n);
    std::vector<std::uint32_t> row(64);
    for (std::uint32_t v = 0; v < n; ++v) {
        const auto faces = incident.faces_of(v);
        if (row.size() < 2 * faces.size()) row.resize(2 * faces.size());
        std::uint32_t* first = row.data();
        std::uint32_t* last = first;
        for (std::uint32_t f : faces)
            for (std::uint32_t w : mesh.triangles[f])
                if (w != v && std::find(first, last, w) == last) *last++ = w;
        std::sort(first, last);
        result.neighbors.insert(result.neighbors.end(), first, last);
        result.offsets[v + 1] = static_cast<std::uint32_t>(result.neighbors.size());
    }
    result.neighbors.shrink_to_fit();
    return result;
}

} // namespace stsculpt
