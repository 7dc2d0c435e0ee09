#pragma once
// Analytic meshes with known answers, shared by the unit tests (real data: test_data.h).

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>

#include "stsculpt/triangle_mesh.h"
#include "test_data.h"

namespace stsculpt::test {

/// A unit-radius icosahedron subdivided `levels` times, scaled to `radius`, centred at `center`;
/// outward-facing (counter-clockwise seen from outside).
inline TriangleMesh icosphere(int levels, float radius = 1.0f, Vec3f center = {})
{
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    TriangleMesh m;
    m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (auto& p : m.positions) p = normalized(p);
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            m.positions.push_back(normalized(m.positions[a] + m.positions[b]));
            const auto idx = static_cast<std::uint32_t>(m.positions.size() - 1);
            mid.emplace(key, idx);
            return idx;
        };
        std::vector<Triangle> next;
        for (const Triangle& tri : m.triangles) {
            const auto a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
            next.push_back({tri[0], a, c});
            next.push_back({tri[1], b, a});
            next.push_back({tri[2], c, b});
            next.push_back({a, b, c});
        }
        m.triangles = std::move(next);
    }
    for (auto& p : m.positions) p = p * radius + center;
    return m;
}

/// An n x n vertex grid over [-size/2, size/2]^2 at z = height(x, y), normals up (+z).
template <class Height>
TriangleMesh grid(int n, float size, Height height)
{
    TriangleMesh m;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const float x = -size / 2 + size * i / float(n - 1), y = -size / 2 + size * j / float(n - 1);
            m.positions.push_back({x, y, height(x, y)});
        }
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const auto a = std::uint32_t(j * n + i), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
            m.triangles.push_back({a, b, d});
            m.triangles.push_back({a, d, c});
        }
    return m;
}

inline TriangleMesh flat_grid(int n, float size)
{
    return grid(n, size, [](float, float) { return 0.0f; });
}

/// Edges used by exactly one triangle (undirected): a crack or an open border. Counted here from
/// the triangle list, independently of the library.
inline std::size_t boundary_edge_count(const TriangleMesh& m)
{
    std::vector<std::uint64_t> edges;
    for (const Triangle& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint64_t a = t[c], b = t[(c + 1) % 3];
            edges.push_back(a < b ? (a << 32 | b) : (b << 32 | a));
        }
    std::sort(edges.begin(), edges.end());
    std::size_t once = 0;
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        once += j - i == 1;
        i = j;
    }
    return once;
}

} // namespace stsculpt::test
