#pragma once
// A mesh seen from above, for the tests: the heights of its upward-facing triangles over a point
// (x, y), by linear interpolation inside each, through a uniform grid. Written independently of
// the library's seating probe (seating.cpp), which the transfer tests check.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt::test {

class HeightField {
public:
    HeightField(const TriangleMesh& mesh, float cell) : mesh_(mesh), cell_(cell)
    {
        for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f) {
            const Triangle& t = mesh.triangles[f];
            const Vec3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
            if ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) <= 0) continue;  // faces down or edge-on
            const long i0 = index(std::min({a.x, b.x, c.x})), i1 = index(std::max({a.x, b.x, c.x}));
            const long j0 = index(std::min({a.y, b.y, c.y})), j1 = index(std::max({a.y, b.y, c.y}));
            for (long j = j0; j <= j1; ++j)
                for (long i = i0; i <= i1; ++i) cells_[key(i, j)].push_back(f);
        }
    }

    /// Heights of the upward-facing triangles over (x, y), lowest first (several where the surface
    /// folds over itself or a droplet hangs above it; none outside the mesh).
    std::vector<float> heights(float x, float y) const
    {
        std::vector<float> out;
        const auto it = cells_.find(key(index(x), index(y)));
        if (it == cells_.end()) return out;
        for (std::uint32_t f : it->second) {
            const Triangle& t = mesh_.triangles[f];
            const Vec3f &a = mesh_.positions[t[0]], &b = mesh_.positions[t[1]], &c = mesh_.positions[t[2]];
            const double area = double(b.x - a.x) * (c.y - a.y) - double(b.y - a.y) * (c.x - a.x);
            const double l0 = (double(b.x - x) * (c.y - y) - double(b.y - y) * (c.x - x)) / area;
            const double l1 = (double(c.x - x) * (a.y - y) - double(c.y - y) * (a.x - x)) / area;
            const double l2 = 1 - l0 - l1;
            if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
            const float z = float(l0 * a.z + l1 * b.z + l2 * c.z);
            // A point on a shared edge is found in both triangles: count that height once.
            if (std::none_of(out.begin(), out.end(), [&](float h) { return std::fabs(h - z) < 1e-6f; })) out.push_back(z);
        }
        std::sort(out.begin(), out.end());
        return out;
    }

private:
    long index(float v) const { return long(std::floor(v / cell_)); }
    static std::int64_t key(long i, long j) { return (std::int64_t(i) << 32) ^ std::int64_t(std::uint32_t(j)); }
    const TriangleMesh& mesh_;
    float cell_;
    std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells_;
};

} // namespace stsculpt::test
