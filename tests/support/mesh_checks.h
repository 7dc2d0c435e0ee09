#pragma once
// Topology and quality of a triangle mesh, counted here independently of the library (its
// boundary_loops and adjacency are what the tests check): boundary loops, non-manifold edges,
// orientation, degenerate triangles, edge lengths.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt::test {

struct MeshCheck {
    std::size_t boundary_edges = 0;
    std::size_t boundary_loops = 0;  ///< connected pieces of the boundary-edge graph
    std::size_t non_manifold_edges = 0;  ///< edges used by more than two triangles
    std::size_t inconsistent_edges = 0;  ///< directed edges held by two triangles (a flip between them)
    std::size_t degenerate_triangles = 0;  ///< area below 1e-10 of the length squared
    std::size_t repeated_vertex_triangles = 0;
};

/// `length` scales the degenerate-triangle threshold; by default the mesh's bounding box diagonal.
inline MeshCheck check_mesh(const TriangleMesh& m, float length = 0)
{
    MeshCheck c;
    if (!(length > 0)) {
        BoundingBox box;
        for (const Vec3f& p : m.positions) box.add(p);
        length = box.diagonal();
    }
    const double tiny = 1e-10 * double(length) * double(length);
    std::vector<std::uint64_t> undirected, directed;
    for (const Triangle& t : m.triangles) {
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ++c.repeated_vertex_triangles;
        const Vec3f n = cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
        if (0.5 * double(norm(n)) < tiny) ++c.degenerate_triangles;
        for (int e = 0; e < 3; ++e) {
            const std::uint64_t a = t[e], b = t[(e + 1) % 3];
            undirected.push_back(a < b ? (a << 32 | b) : (b << 32 | a));
            directed.push_back(a << 32 | b);
        }
    }
    std::sort(directed.begin(), directed.end());
    for (std::size_t i = 1; i < directed.size(); ++i) c.inconsistent_edges += directed[i] == directed[i - 1];
    std::sort(undirected.begin(), undirected.end());
    std::vector<std::uint32_t> parent(m.vertex_count());
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    std::vector<std::uint8_t> on_boundary(m.vertex_count(), 0);
    for (std::size_t i = 0; i < undirected.size();) {
        std::size_t j = i;
        while (j < undirected.size() && undirected[j] == undirected[i]) ++j;
        if (j - i == 1) {
            ++c.boundary_edges;
            const auto a = std::uint32_t(undirected[i] >> 32), b = std::uint32_t(undirected[i] & 0xffffffffu);
            on_boundary[a] = on_boundary[b] = 1;
            parent[find(a)] = find(b);
        }
        if (j - i > 2) ++c.non_manifold_edges;
        i = j;
    }
    for (std::uint32_t v = 0; v < m.vertex_count(); ++v) c.boundary_loops += on_boundary[v] && find(v) == v;
    return c;
}

} // namespace stsculpt::test
