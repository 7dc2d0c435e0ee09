#include "api/curvature_scale.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt::api {

std::optional<LevelScale> curvature_scale(const CurvatureColorRange& range, int bits)
{
    if (bits < 1 || bits > 15) throw UsageError("curvature scale: bits must be in 1..15, got " + std::to_string(bits));
    const float low = range.signed_values.low, high = range.signed_values.high, top = range.magnitude.high;
    if (!(std::isfinite(low) && std::isfinite(high) && std::isfinite(top) && low < 0 && high > 0 && top > 0))
        return std::nullopt;
    // Between consecutive breakpoints each map's unit per curvature is constant: the signed map's
    // 1/|end of its half| inside (low, high), the magnitude map's 1/top inside (-top, top).
    std::vector<float> breaks{std::min(low, -top), -top, low, 0.0f, high, top, std::max(high, top)};
    std::sort(breaks.begin(), breaks.end());
    breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    auto unit_per_curvature = [&](double v) {
        const double signed_rate = v < 0 ? (v > low ? 1.0 / -low : 0.0) : (v < high ? 1.0 / high : 0.0);
        const double magnitude_rate = std::abs(v) < top ? 1.0 / top : 0.0;
        return std::max(signed_rate, magnitude_rate);
    };
    std::vector<double> units{0.0};
    for (std::size_t k = 1; k < breaks.size(); ++k)
        units.push_back(units.back() + (double(breaks[k]) - breaks[k - 1]) * unit_per_curvature(0.5 * (double(breaks[k]) + breaks[k - 1])));
    LevelScale scale;
    scale.bits = bits;
    const double per_unit = scale.top_level() / units.back();
    for (std::size_t k = 0; k < breaks.size(); ++k) {
        const float level = k + 1 == breaks.size() ? float(scale.top_level()) : float(units[k] * per_unit);
        // A stretch too short to move the level in float precision adds no knot.
        if (!scale.levels.empty() && !(level > scale.levels.back())) {
            if (k + 1 < breaks.size()) continue;
            scale.levels.pop_back();
            scale.values.pop_back();
        }
        scale.levels.push_back(level);
        scale.values.push_back(breaks[k]);
    }
    return scale;
}

} // namespace stsculpt::api
