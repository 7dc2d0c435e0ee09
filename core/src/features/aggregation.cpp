#include "stsculpt/features/aggregation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_set>

#include "features/assignment.h"
#include "stsculpt/error.h"

namespace stsculpt {
namespace {

void validate(const AggregationOptions& options, float l)
{
    for (float w : options.weights)
        if (!std::isfinite(w) || w < 0)
            throw UsageError("aggregation: weights must be finite and >= 0, got " + std::to_string(w));
    if (!std::isfinite(options.epsilon) || options.epsilon <= 0)
        throw UsageError("aggregation: epsilon must be a positive finite number, got " +
                         std::to_string(options.epsilon));
    if (!std::isfinite(l) || l <= 0)
        throw UsageError("aggregation: the characteristic length must be a positive finite number, got " +
                         std::to_string(l));
    if (options.method != AggregationMethod::greedy && options.method != AggregationMethod::optimal)
        throw UsageError("aggregation: unknown method " + std::to_string(static_cast<int>(options.method)));
}

void validate_frame(const FrameFeatures& frame, std::size_t t)
{
    for (std::size_t k = 0; k < frame.size(); ++k) {
        const FrameFeatureStats& f = frame[k];
        if (!is_finite(f.center) || !std::isfinite(f.area) || !std::isfinite(f.volume))
            throw InputError("frame features", InputLocation{},
                             "frame " + std::to_string(t) + " component " + std::to_string(k) +
                                 ": non-finite centre, area or volume");
    }
}

// Equation 5 in double, with the source centre given explicitly so that the predicted centre
// shares the code path.
double cost_from(const Vec3f& from_center, const FrameFeatureStats& from, const FrameFeatureStats& to,
                 double l, const AggregationOptions& options)
{
    const double dx = double(from_center.x) - to.center.x, dy = double(from_center.y) - to.center.y,
                 dz = double(from_center.z) - to.center.z;
    const double d2 = (dx * dx + dy * dy + dz * dz) / (l * l);
    const double s = (double(from.area) - to.area) / (l * l);
    double cost = options.weights[0] * d2 + options.weights[1] * s * s;
    if (from.closed && to.closed) {
        const double v = (double(from.volume) - to.volume) / (l * l * l);
        cost += options.weights[2] * v * v;
    }
    return cost;
}

struct Candidate {
    float cost;
    std::uint32_t from, to;
};

// Links of the pair (t, t + 1). `incoming` are the links of (t - 1, t), needed only to predict.
std::vector<FrameLink> link_pair(std::span<const FrameFeatures> frames, std::size_t t, double l,
                                 const AggregationOptions& options, std::span<const FrameLink> incoming)
{
    const FrameFeatures& a = frames[t];
    const FrameFeatures& b = frames[t + 1];
    if (a.empty() || b.empty()) return {};

    std::vector<Vec3f> source(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) source[i] = a[i].center;
    if (options.predict_position && t > 0)
        for (const FrameLink& link : incoming) {
            const Vec3f& c = a[link.to].center;
            source[link.to] = c + (c - frames[t - 1][link.from].center);
        }

    // Every term of equation 5 is >= 0, so an edge within epsilon has w_d (d / l)^2 <= epsilon:
    // a sweep along x over that radius finds all of them without costing distant pairs. The
    // radius is widened slightly so that rounding never hides a pair the exact test would keep.
    const double eps = options.epsilon;
    const double radius = options.weights[0] > 0
                              ? l * std::sqrt(eps / options.weights[0]) * (1.0 + 1e-6) + 1e-30
                              : std::numeric_limits<double>::infinity();
    std::vector<std::uint32_t> by_x(b.size());
    for (std::uint32_t j = 0; j < b.size(); ++j) by_x[j] = j;
    std::sort(by_x.begin(), by_x.end(), [&](std::uint32_t p, std::uint32_t q) {
        return b[p].center.x < b[q].center.x || (b[p].center.x == b[q].center.x && p < q);
    });
    std::vector<Candidate> candidates;
    for (std::uint32_t i = 0; i < a.size(); ++i) {
        const double lo = source[i].x - radius, hi = source[i].x + radius;
        auto it = std::partition_point(by_x.begin(), by_x.end(),
                                       [&](std::uint32_t j) { return b[j].center.x < lo; });
        for (; it != by_x.end() && b[*it].center.x <= hi; ++it) {
            const double cost = cost_from(source[i], a[i], b[*it], l, options);
            if (cost <= eps) candidates.push_back({static_cast<float>(cost), i, *it});
        }
    }

    std::vector<FrameLink> links;
    const auto tt = static_cast<std::uint32_t>(t);
    if (options.method == AggregationMethod::greedy) {
        std::sort(candidates.begin(), candidates.end(), [](const Candidate& p, const Candidate& q) {
            if (p.cost != q.cost) return p.cost < q.cost;
            if (p.from != q.from) return p.from < q.from;
            return p.to < q.to;
        });
        std::vector<char> has_out(a.size(), 0), has_in(b.size(), 0);
        for (const Candidate& c : candidates) {
            if (has_out[c.from] || has_in[c.to]) continue;
            has_out[c.from] = has_in[c.to] = 1;
            links.push_back({tt, c.from, c.to, c.cost});
        }
        std::sort(links.begin(), links.end(), [](const FrameLink& p, const FrameLink& q) { return p.from < q.from; });
    } else {
        // The stored float costs are what the solver minimises, so a caller summing link.cost sees
        // the optimum it was promised.
        std::vector<detail::AssignmentEdge> edges;
        edges.reserve(candidates.size());
        for (const Candidate& c : candidates) edges.push_back({c.from, c.to, c.cost});
        const std::vector<std::int32_t> match = detail::min_cost_max_matching(a.size(), b.size(), edges);
        std::vector<float> cost_of(a.size());
        for (const Candidate& c : candidates)
            if (match[c.from] == static_cast<std::int32_t>(c.to)) cost_of[c.from] = c.cost;
        for (std::uint32_t i = 0; i < a.size(); ++i)
            if (match[i] >= 0) links.push_back({tt, i, static_cast<std::uint32_t>(match[i]), cost_of[i]});
    }
    return links;
}

std::uint32_t feature_hash(std::uint32_t start, std::uint32_t end, std::uint32_t first_vertex)
{
    std::uint32_t h = 2166136261u;
    for (std::uint32_t word : {start, end, first_vertex})
        for (int byte = 0; byte < 4; ++byte) {
            h ^= (word >> (8 * byte)) & 0xffu;
            h *= 16777619u;
        }
    return h & 0x7fffffffu;
}

// Paths from links, sorted, with ids: linear in the number of frame features.
void build_features(Aggregation& result, std::span<const FrameFeatures> frames)
{
    const std::size_t frame_count = frames.size();
    std::vector<std::vector<std::int32_t>> next(frame_count);
    std::vector<std::vector<char>> has_in(frame_count);
    for (std::size_t t = 0; t < frame_count; ++t) {
        next[t].assign(frames[t].size(), -1);
        has_in[t].assign(frames[t].size(), 0);
    }
    for (const FrameLink& link : result.links) {
        next[link.t][link.from] = static_cast<std::int32_t>(link.to);
        has_in[link.t + 1][link.to] = 1;
    }

    struct Head {
        std::uint32_t start, first_vertex, component;
    };
    std::vector<Head> heads;
    for (std::size_t t = 0; t < frame_count; ++t)
        for (std::uint32_t k = 0; k < frames[t].size(); ++k)
            if (!has_in[t][k]) heads.push_back({static_cast<std::uint32_t>(t), frames[t][k].first_vertex, k});
    std::sort(heads.begin(), heads.end(), [](const Head& p, const Head& q) {
        if (p.start != q.start) return p.start < q.start;
        if (p.first_vertex != q.first_vertex) return p.first_vertex < q.first_vertex;
        return p.component < q.component;
    });

    result.features.assign(heads.size(), {});
    result.feature_of.resize(frame_count);
    for (std::size_t t = 0; t < frame_count; ++t) result.feature_of[t].assign(frames[t].size(), -1);
    std::unordered_set<std::uint32_t> taken;
    taken.reserve(heads.size() * 2);
    for (std::size_t f = 0; f < heads.size(); ++f) {
        SpaceTimeFeature& feature = result.features[f];
        feature.start = heads[f].start;
        std::size_t t = heads[f].start;
        std::int32_t k = static_cast<std::int32_t>(heads[f].component);
        while (true) {
            feature.components.push_back(static_cast<std::uint32_t>(k));
            feature.frames.push_back(frames[t][static_cast<std::size_t>(k)]);
            result.feature_of[t][static_cast<std::size_t>(k)] = static_cast<std::int32_t>(f);
            const std::int32_t after = next[t][static_cast<std::size_t>(k)];
            if (after < 0) break;
            k = after;
            ++t;
        }
        feature.end = static_cast<std::uint32_t>(t);
        std::uint32_t id = feature_hash(feature.start, feature.end, heads[f].first_vertex);
        while (!taken.insert(id).second) id = (id + 1) & 0x7fffffffu;
        feature.id = id;
    }
}

} // namespace

float link_cost(const FrameFeatureStats& from, const FrameFeatureStats& to, float l,
                const AggregationOptions& options)
{
    validate(options, l);
    return static_cast<float>(cost_from(from.center, from, to, l, options));
}

float predicted_link_cost(const FrameFeatureStats& predecessor, const FrameFeatureStats& from,
                          const FrameFeatureStats& to, float l, const AggregationOptions& options)
{
    validate(options, l);
    const Vec3f predicted = from.center + (from.center - predecessor.center);
    return static_cast<float>(cost_from(predicted, from, to, l, options));
}

Aggregation aggregate(std::span<const FrameFeatures> frames, float characteristic_length,
                      const AggregationOptions& options)
{
    validate(options, characteristic_length);
    for (std::size_t t = 0; t < frames.size(); ++t) validate_frame(frames[t], t);
    Aggregation result;
    std::size_t previous_begin = 0;
    for (std::size_t t = 0; t + 1 < frames.size(); ++t) {
        const std::size_t begin = result.links.size();
        const std::span<const FrameLink> incoming(result.links.data() + previous_begin, begin - previous_begin);
        std::vector<FrameLink> pair = link_pair(frames, t, characteristic_length, options, incoming);
        result.links.insert(result.links.end(), pair.begin(), pair.end());
        previous_begin = begin;
    }
    build_features(result, frames);
    return result;
}

void relink_frame(Aggregation& aggregation, std::span<const FrameFeatures> frames, std::size_t t,
                  float characteristic_length, const AggregationOptions& options)
{
    validate(options, characteristic_length);
    if (frames.size() != aggregation.feature_of.size())
        throw UsageError("relink_frame: " + std::to_string(frames.size()) + " frames given, the aggregation has " +
                         std::to_string(aggregation.feature_of.size()));
    if (t >= frames.size())
        throw NotFoundError("relink_frame: frame " + std::to_string(t) + " not in a sequence of " +
                            std::to_string(frames.size()) + " frames");
    validate_frame(frames[t], t);

    const std::size_t pair_count = frames.empty() ? 0 : frames.size() - 1;
    std::vector<std::vector<FrameLink>> old_pairs(pair_count);
    for (const FrameLink& link : aggregation.links) {
        // Links into frame t refer to its old components and are replaced; every other kept link
        // must index existing frame features, or prediction and the path walk would read past them.
        const bool touches_t = link.t + 1 == t || link.t == t;
        if (link.t >= pair_count ||
            (!touches_t && (link.from >= frames[link.t].size() || link.to >= frames[link.t + 1].size())))
            throw UsageError("relink_frame: the aggregation does not match the frames (link at frame " +
                             std::to_string(link.t) + ")");
        old_pairs[link.t].push_back(link);
    }

    // Frame t enters the costs of pairs t - 1 and t; with prediction also of pair t + 1 (as the
    // predecessor of frame t + 1's features), and a pair whose incoming links changed must be
    // redone as well. Every other pair keeps its links untouched.
    const std::size_t first = t > 0 ? t - 1 : 0;
    const std::size_t last_always = std::min(pair_count, options.predict_position ? t + 2 : t + 1);
    std::vector<FrameLink> links;
    links.reserve(aggregation.links.size());
    for (std::size_t p = 0; p < first && p < pair_count; ++p)
        links.insert(links.end(), old_pairs[p].begin(), old_pairs[p].end());
    std::vector<FrameLink> previous = first > 0 ? old_pairs[first - 1] : std::vector<FrameLink>{};
    bool previous_changed = false;
    for (std::size_t p = first; p < pair_count; ++p) {
        std::vector<FrameLink> pair;
        if (p < last_always || (options.predict_position && previous_changed)) {
            pair = link_pair(frames, p, characteristic_length, options, previous);
            previous_changed = pair != old_pairs[p];
        } else {
            pair = old_pairs[p];
            previous_changed = false;
        }
        links.insert(links.end(), pair.begin(), pair.end());
        previous = std::move(pair);
    }
    aggregation.links = std::move(links);
    build_features(aggregation, frames);
}

} // namespace stsculpt
