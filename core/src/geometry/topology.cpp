#include "stsculpt/geometry/topology.h"

#include <algorithm>

#include "../thread_scratch.h"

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
    // Each corner scatters its two triangle neighbours into its vertex's slice of a scratch array
    // (a counting sort: rows fill without any per-vertex search or face list); each row of
    // candidates (about twelve) is then deduplicated and sorted. The scratch is kept per thread, up
    // to a cap (thread_scratch.h): fresh pages cost a fault each, more than the whole scatter, when
    // a sequence's frames are processed one after another.
    thread_local std::vector<std::uint32_t> start, cursor, candidates, last_row;
    const std::size_t n = mesh.vertex_count();
    const detail::ScratchRelease release(n, start, cursor, candidates, last_row);
    start.assign(n + 1, 0);
    for (const Triangle& t : mesh.triangles)
        for (std::uint32_t v : t) start[v + 1] += 2;
    for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
    candidates.resize(start[n]);
    cursor.assign(start.begin(), start.end() - 1);
    std::uint32_t* c = candidates.data();
    for (const Triangle& t : mesh.triangles) {
        const std::uint32_t a = t[0], b = t[1], d = t[2];
        std::uint32_t* pa = c + cursor[a];
        pa[0] = b;
        pa[1] = d;
        cursor[a] += 2;
        std::uint32_t* pb = c + cursor[b];
        pb[0] = d;
        pb[1] = a;
        cursor[b] += 2;
        std::uint32_t* pd = c + cursor[d];
        pd[0] = a;
        pd[1] = b;
        cursor[d] += 2;
    }

    // Deduplicated and compacted in place towards the front of the scratch: the compacted rows end
    // at or before the current row's start, so writing never overtakes reading. A neighbour already
    // in the row is recognised by last_row[w] == v, without a branch (each neighbour of a manifold
    // vertex comes twice, so a branch would be a coin toss); seeding last_row[v] = v drops v itself,
    // which a degenerate face (a repeated corner) would list. Rows are not sorted: no user needs the
    // order, and sorting them took a fifth of the time.
    last_row.assign(n, ~std::uint32_t{0});
    std::uint32_t* seen = last_row.data();
    VertexAdjacency result;
    result.offsets.resize(n + 1);
    result.offsets[0] = 0;
    std::uint32_t written = 0;
    for (std::uint32_t v = 0; v < n; ++v) {
        const std::uint32_t* in = c + start[v];
        const std::uint32_t* end = c + start[v + 1];
        std::uint32_t* first = c + written;
        std::uint32_t* last = first;
        seen[v] = v;
        for (; in < end; ++in) {
            const std::uint32_t w = *in;
            *last = w;
            last += seen[w] != v ? 1 : 0;
            seen[w] = v;
        }
        written = static_cast<std::uint32_t>(last - c);
        result.offsets[v + 1] = written;
    }
    result.neighbors.assign(c, c + written);
    return result;
}

std::vector<std::vector<std::uint32_t>> chain_loops(std::vector<DirectedEdge> edges)
{
    std::sort(edges.begin(), edges.end());
    std::vector<std::uint8_t> used(edges.size(), 0);
    auto unused_from = [&](std::uint32_t v) {
        for (auto it = std::lower_bound(edges.begin(), edges.end(), DirectedEdge{v, 0u}); it != edges.end() && it->first == v; ++it)
            if (!used[std::size_t(it - edges.begin())]) return std::size_t(it - edges.begin());
        return edges.size();
    };
    std::vector<std::vector<std::uint32_t>> loops;
    for (std::size_t e = 0; e < edges.size(); ++e) {
        if (used[e]) continue;
        std::vector<std::uint32_t> loop;
        for (std::size_t at = e; at < edges.size();) {
            used[at] = 1;
            loop.push_back(edges[at].first);
            if (edges[at].second == edges[e].first) break;
            at = unused_from(edges[at].second);
        }
        // A walk through a vertex where two loops touch (a pinch) may go round both: split it at
        // every vertex it visits twice, so that the loops of the part and of the hole, walked
        // from different triangles, come out the same.
        std::vector<std::pair<std::uint32_t, std::size_t>> seen;  // (vertex, position in `simple`)
        std::vector<std::uint32_t> simple;
        for (std::uint32_t v : loop) {
            const auto again = std::find_if(seen.begin(), seen.end(), [&](const auto& entry) { return entry.first == v; });
            if (again == seen.end()) {
                seen.push_back({v, simple.size()});
                simple.push_back(v);
                continue;
            }
            const std::size_t from = again->second;
            if (simple.size() - from >= 3) loops.emplace_back(simple.begin() + std::ptrdiff_t(from), simple.end());
            for (std::size_t k = from + 1; k < simple.size(); ++k)
                seen.erase(std::find_if(seen.begin(), seen.end(), [&](const auto& entry) { return entry.first == simple[k]; }));
            simple.resize(from + 1);
        }
        if (simple.size() >= 3) loops.push_back(std::move(simple));
    }
    return loops;
}

std::vector<std::vector<std::uint32_t>> boundary_loops(const TriangleMesh& mesh)
{
    // An undirected edge used by one triangle, kept with that triangle's direction.
    std::vector<std::pair<std::uint64_t, DirectedEdge>> edges;
    edges.reserve(mesh.triangles.size() * 3);
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            edges.push_back({(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), {a, b}});
        }
    std::sort(edges.begin(), edges.end());
    std::vector<DirectedEdge> boundary;
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j].first == edges[i].first) ++j;
        if (j - i == 1) boundary.push_back(edges[i].second);
        i = j;
    }
    return chain_loops(std::move(boundary));
}

} // namespace stsculpt
