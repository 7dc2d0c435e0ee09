#pragma once
// Shared by the procedural generators: option checks that name the option as the header does (so
// a CLI or REST message points at the field to fix), and the grid coordinates.

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt::procedural_detail {

inline constexpr int max_frames = 100000;
inline constexpr int max_plane_resolution = 4097;

inline void require_positive(double value, const char* name)
{
    if (!(std::isfinite(value) && value > 0))
        throw UsageError(std::string(name) + " must be finite and > 0, got " + format_number(value));
}

inline void require_non_negative(double value, const char* name)
{
    if (!(std::isfinite(value) && value >= 0))
        throw UsageError(std::string(name) + " must be finite and >= 0, got " + format_number(value));
}

inline void require_range(long long value, long long min, long long max, const char* name)
{
    if (value < min || value > max)
        throw UsageError(std::string(name) + " must be in [" + std::to_string(min) + ", " + std::to_string(max) +
                         "], got " + std::to_string(value));
}

/// n coordinates from -size/2 to size/2 in equal steps. The last is set to +size/2 rather than
/// computed, so that rounding never moves the border; both generators use this one function, so
/// an ocean without choppiness lies exactly on the plane's grid.
inline std::vector<float> grid_coordinates(float size, int n)
{
    const double half = 0.5 * static_cast<double>(size);
    const double step = static_cast<double>(size) / (n - 1);
    std::vector<float> c(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) c[static_cast<std::size_t>(i)] = static_cast<float>(-half + i * step);
    c.back() = static_cast<float>(half);
    return c;
}

} // namespace stsculpt::procedural_detail
