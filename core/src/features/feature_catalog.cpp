#include "stsculpt/features/feature_catalog.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt {
namespace {

void validate(const FeatureCatalogOptions& o, std::size_t frame_count, float l, bool any)
{
    if (any && frame_count == 0) throw UsageError("feature catalogue: features of a sequence without frames");
    if (!(l > 0) || !std::isfinite(l)) throw UsageError("feature catalogue: the characteristic length must be positive and finite");
    for (float share : {o.boundary_min_presence, o.wall_share, o.obstacle_min_presence})
        if (!(share >= 0 && share <= 1)) throw UsageError("feature catalogue: shares must be in [0, 1], got " + std::to_string(share));
    for (float v : {o.boundary_max_drift, o.obstacle_max_drift, o.wave_travel_ratio})
        if (!(v >= 0) || !std::isfinite(v)) throw UsageError("feature catalogue: options must be finite and >= 0, got " + std::to_string(v));
}

float median(std::vector<float> values)
{
    const auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
    std::nth_element(values.begin(), middle, values.end());
    return *middle;
}

/// The largest distance of a frame's centre from the median centre (per axis), in units of l.
float drift(const SpaceTimeFeature& f, float l)
{
    std::vector<float> axis[3];
    for (const FrameFeatureStats& s : f.frames)
        for (int c = 0; c < 3; ++c) axis[c].push_back(s.center[c]);
    const Vec3f middle{median(axis[0]), median(axis[1]), median(axis[2])};
    float worst = 0;
    for (const FrameFeatureStats& s : f.frames) worst = std::max(worst, distance(s.center, middle));
    return worst / l;
}

FeatureKind kind_of(const SpaceTimeFeature& f, std::size_t frame_count, float l, const FeatureCatalogOptions& o)
{
    const double presence = double(f.frames.size()) / double(frame_count);
    if (presence >= o.boundary_min_presence) {
        const float moved = drift(f, l);
        std::size_t on_walls = 0;
        for (const FrameFeatureStats& s : f.frames)
            on_walls += s.vertex_count > 0 && double(s.wall_vertex_count) >= double(o.wall_share) * s.vertex_count;
        if (moved <= o.boundary_max_drift && 2 * on_walls > f.frames.size()) return FeatureKind::boundary;
        if (presence >= o.obstacle_min_presence && moved <= o.obstacle_max_drift) return FeatureKind::boundary;
    }
    std::size_t closed = 0;
    for (const FrameFeatureStats& s : f.frames) closed += s.closed;
    if (2 * closed > f.frames.size()) return FeatureKind::drop;
    BoundingBox path;
    float size = 0;
    for (const FrameFeatureStats& s : f.frames) {
        path.add(s.center);
        size = std::max(size, std::sqrt(s.area));
    }
    const float horizontal = std::hypot(path.max.x - path.min.x, path.max.y - path.min.y);
    const float vertical = path.max.z - path.min.z;
    if (horizontal > o.wave_travel_ratio * vertical && horizontal >= size) return FeatureKind::wave;
    return FeatureKind::splash;
}

} // namespace

const char* feature_label(FeatureKind kind)
{
    switch (kind) {
    case FeatureKind::drop: return "closed drop";
    case FeatureKind::splash: return "splash or crown";
    case FeatureKind::wave: return "wave";
    case FeatureKind::boundary: return "boundary";
    }
    return "feature";
}

const char* to_string(FeatureKind kind)
{
    switch (kind) {
    case FeatureKind::drop: return "drop";
    case FeatureKind::splash: return "splash";
    case FeatureKind::wave: return "wave";
    case FeatureKind::boundary: return "boundary";
    }
    return "unknown";
}

std::vector<FeatureSummary> summarize_features(std::span<const SpaceTimeFeature> features, std::size_t frame_count,
                                               float l, const FeatureCatalogOptions& o)
{
    validate(o, frame_count, l, !features.empty());
    std::vector<FeatureSummary> result(features.size());
    for (std::size_t i = 0; i < features.size(); ++i) {
        const SpaceTimeFeature& f = features[i];
        FeatureSummary& s = result[i];
        s.kind = kind_of(f, frame_count, l, o);
        std::uint32_t largest = 0;
        double area = 0, curvature = 0, vertices = 0;
        for (const FrameFeatureStats& fr : f.frames) {
            largest = std::max(largest, fr.vertex_count);
            area += fr.area;
            curvature += double(fr.mean_curvature) * fr.vertex_count;
            vertices += fr.vertex_count;
        }
        s.noise = f.frames.size() < o.min_span || largest < o.min_vertices;
        const double span_share = double(f.frames.size()) / double(frame_count);
        const double size = std::sqrt(area / double(std::max<std::size_t>(f.frames.size(), 1))) / l;
        const double sharpness = vertices > 0 ? std::max(0.0, curvature / vertices) : 0.0;
        s.salience = static_cast<float>(span_share * size * sharpness);
    }
    std::vector<std::size_t> order(features.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (result[a].salience != result[b].salience) return result[a].salience > result[b].salience;
        return features[a].id < features[b].id;
    });
    for (std::size_t r = 0; r < order.size(); ++r) result[order[r]].rank = static_cast<std::uint32_t>(r);
    return result;
}

} // namespace stsculpt
