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
    const std::size_t n = mesh.vertex_count();
    // Rows are first laid out with room for each corner's two face-neighbours (an upper bound) and
    // filled face by face, skipping a neighbour already in the row (a manifold interior vertex sees
    // each neighbour twice; rows are about six long, so a scan beats any set), then sorted and
    // compacted in place.
    VertexAdjacency result;
    result.offsets.assign(n + 1, 0);
    std::vector<std::uint32_t> bound(n + 1, 0);
    for (const Triangle& t : mesh.triangles)
        for (std::uint32_t v : t) bound[v + 1] += 2;
    for (std::size_t v = 0; v < n; ++v) bound[v + 1] += bound[v];
    result.neighbors.resize(bound[n]);
    std::vector<std::uint32_t> fill(bound.begin(), bound.end() - 1);
    for (const Triangle& t : mesh.triangles) {
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = t[c];
            for (int k = 1; k <= 2; ++k) {
                const std::uint32_t w = t[(c + k) % 3];
                if (w == v) continue;
                const std::uint32_t* row = result.neighbors.data() + bound[v];
                const std::uint32_t* row_end = result.neighbors.data() + fill[v];
                if (std::find(row, row_end, w) == row_end) result.neighbors[fill[v]++] = w;
            }
        }
    }
    std::uint32_t out = 0;
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint32_t first = bound[v], last = fill[v];
        result.offsets[v] = out;
        std::uint32_t* row = result.neighbors.data() + first;
        // Insertion sort: rows hold about six entries.
        for (std::uint32_t i = 1; i < last - first; ++i)
            for (std::uint32_t j = i; j > 0 && row[j - 1] > row[j]; --j) std::swap(row[j - 1], row[j]);
        for (std::uint32_t i = first; i < last; ++i) result.neighbors[out++] = result.neighbors[i];
    }
    result.offsets[n] = out;
    result.neighbors.resize(out);
    result.neighbors.shrink_to_fit();
    return result;
}

} // namespace stsculpt
