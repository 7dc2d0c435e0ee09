#pragma once
// Points hashed into a uniform grid, for the tests: the nearest point within a few cells of a query
// without a quadratic scan, written independently of the library's k-d tree.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt::test {

class PointGrid {
public:
    PointGrid(const std::vector<Vec3f>& points, float cell) : points_(points), cell_(cell)
    {
        for (std::uint32_t i = 0; i < points.size(); ++i) cells_[key(cell_of(points[i]))].push_back(i);
    }
    /// Distance to the nearest point within `reach` cells (INFINITY when none there).
    float nearest(const Vec3f& q, int reach = 1) const
    {
        const std::optional<std::uint32_t> i = nearest_index(q, reach);
        return i ? distance(points_[*i], q) : INFINITY;
    }
    /// The nearest point within `reach` cells (the lowest index among equally near ones), if any.
    std::optional<std::uint32_t> nearest_index(const Vec3f& q, int reach = 1) const
    {
        const auto c = cell_of(q);
        std::optional<std::uint32_t> best;
        float best_d2 = INFINITY;
        for (int dz = -reach; dz <= reach; ++dz)
            for (int dy = -reach; dy <= reach; ++dy)
                for (int dx = -reach; dx <= reach; ++dx) {
                    const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
                    if (it == cells_.end()) continue;
                    for (std::uint32_t i : it->second) {
                        const float d2 = sqrnorm(points_[i] - q);
                        if (d2 < best_d2 || (d2 == best_d2 && best && i < *best)) {
                            best_d2 = d2;
                            best = i;
                        }
                    }
                }
        return best;
    }

    /// Every point within `radius` of q (searched `reach` cells away), in index order.
    std::vector<std::uint32_t> within(const Vec3f& q, float radius, int reach = 1) const
    {
        const auto c = cell_of(q);
        std::vector<std::uint32_t> found;
        for (int dz = -reach; dz <= reach; ++dz)
            for (int dy = -reach; dy <= reach; ++dy)
                for (int dx = -reach; dx <= reach; ++dx) {
                    const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
                    if (it == cells_.end()) continue;
                    for (std::uint32_t i : it->second)
                        if (sqrnorm(points_[i] - q) <= radius * radius) found.push_back(i);
                }
        std::sort(found.begin(), found.end());
        found.erase(std::unique(found.begin(), found.end()), found.end());
        return found;
    }

private:
    std::array<long long, 3> cell_of(const Vec3f& p) const
    {
        return {static_cast<long long>(std::floor(p.x / cell_)), static_cast<long long>(std::floor(p.y / cell_)),
                static_cast<long long>(std::floor(p.z / cell_))};
    }
    static long long key(const std::array<long long, 3>& c)
    {
        return (c[0] & 0x1fffff) | ((c[1] & 0x1fffff) << 21) | ((c[2] & 0x1fffff) << 42);
    }
    const std::vector<Vec3f>& points_;
    float cell_;
    std::unordered_map<long long, std::vector<std::uint32_t>> cells_;
};

} // namespace stsculpt::test
