#include "stsculpt/features/aggregation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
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
    if (!std::isfinite(options.split_epsilon) || options.split_epsilon <= 0)
        throw UsageError("aggregation: split_epsilon must be a positive finite number, got " +
                         std::to_string(options.split_epsilon));
    if (!std::isfinite(l) || l <= 0)
        throw UsageError("aggregation: the characteristic length must be a positive finite number, got " +
                         std::to_string(l));
    if (options.method != AggregationMethod::greedy && options.method != AggregationMethod::optimal &&
        options.method != AggregationMethod::connected)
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

// Every pair (i of a, j of b) whose cost from source[i] is within `eps`. Every term of equation 5
// is >= 0, so such a pair has w_d (d / l)^2 <= eps: a sweep along x over that radius finds all of
// them without costing distant pairs. The radius is widened slightly so that rounding never hides
// a pair the exact test would keep.
std::vector<Candidate> candidates_within(const FrameFeatures& a, const FrameFeatures& b, std::span<const Vec3f> source,
                                         double l, double eps, const AggregationOptions& options)
{
    const double radius = options.weights[0] > 0 ? l * std::sqrt(eps / options.weights[0]) * (1.0 + 1e-6) + 1e-30
                                                 : std::numeric_limits<double>::infinity();
    std::vector<std::uint32_t> by_x(b.size());
    for (std::uint32_t j = 0; j < b.size(); ++j) by_x[j] = j;
    std::sort(by_x.begin(), by_x.end(), [&](std::uint32_t p, std::uint32_t q) {
        return b[p].center.x < b[q].center.x || (b[p].center.x == b[q].center.x && p < q);
    });
    std::vector<Candidate> candidates;
    for (std::uint32_t i = 0; i < a.size(); ++i) {
        const double lo = source[i].x - radius, hi = source[i].x + radius;
        auto it = std::partition_point(by_x.begin(), by_x.end(), [&](std::uint32_t j) { return b[j].center.x < lo; });
        for (; it != by_x.end() && b[*it].center.x <= hi; ++it) {
            const double cost = cost_from(source[i], a[i], b[*it], l, options);
            if (cost <= eps) candidates.push_back({static_cast<float>(cost), i, *it});
        }
    }
    return candidates;
}

bool cheaper(const Candidate& p, const Candidate& q)
{
    if (p.cost != q.cost) return p.cost < q.cost;
    if (p.from != q.from) return p.from < q.from;
    return p.to < q.to;
}

// connected: split links to the frame features of b that no path link reaches, from their
// cheapest frame feature of a, and merge links from the frame features of a that no path link
// leaves, to their cheapest of b; each within split_epsilon, costed without prediction.
void add_split_and_merge_links(const FrameFeatures& a, const FrameFeatures& b, std::uint32_t t, double l,
                               const AggregationOptions& options, std::vector<FrameLink>& links)
{
    std::vector<char> has_out(a.size(), 0), has_in(b.size(), 0);
    for (const FrameLink& link : links) has_out[link.from] = has_in[link.to] = 1;
    std::vector<Vec3f> centres(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) centres[i] = a[i].center;
    const std::vector<Candidate> near = candidates_within(a, b, centres, l, options.split_epsilon, options);
    constexpr std::size_t none = ~std::size_t{0};
    std::vector<std::size_t> best_into(b.size(), none), best_from(a.size(), none);
    for (std::size_t c = 0; c < near.size(); ++c) {
        const Candidate& k = near[c];
        if (!has_in[k.to] && (best_into[k.to] == none || cheaper(k, near[best_into[k.to]]))) best_into[k.to] = c;
        if (!has_out[k.from] && (best_from[k.from] == none || cheaper(k, near[best_from[k.from]]))) best_from[k.from] = c;
    }
    for (std::size_t c : best_into)
        if (c != none) links.push_back({t, near[c].from, near[c].to, near[c].cost, LinkKind::split});
    for (std::size_t c : best_from)
        // A frame feature both ending and starting a path across this pair would have been linked
        // by the path cover (split_epsilon is tighter than epsilon in any sensible setting); keep
        // one link per pair of frame features all the same.
        if (c != none && best_into[near[c].to] != c) links.push_back({t, near[c].from, near[c].to, near[c].cost, LinkKind::merge});
}

// Links of the pair (t, t + 1). `incoming` are the path links of (t - 1, t), needed only to predict.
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
            if (link.kind != LinkKind::path) continue;
            const Vec3f& c = a[link.to].center;
            source[link.to] = c + (c - frames[t - 1][link.from].center);
        }
    std::vector<Candidate> candidates = candidates_within(a, b, source, l, options.epsilon, options);

    std::vector<FrameLink> links;
    const auto tt = static_cast<std::uint32_t>(t);
    if (options.method != AggregationMethod::optimal) {
        std::sort(candidates.begin(), candidates.end(), cheaper);
        std::vector<char> has_out(a.size(), 0), has_in(b.size(), 0);
        for (const Candidate& c : candidates) {
            if (has_out[c.from] || has_in[c.to]) continue;
            has_out[c.from] = has_in[c.to] = 1;
            links.push_back({tt, c.from, c.to, c.cost});
        }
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
    if (options.method == AggregationMethod::connected) add_split_and_merge_links(a, b, tt, l, options, links);
    std::sort(links.begin(), links.end(),
              [](const FrameLink& p, const FrameLink& q) { return p.from < q.from || (p.from == q.from && p.to < q.to); });
    return links;
}

// The path links among `links` (those prediction extrapolates along).
std::vector<FrameLink> path_links(std::vector<FrameLink> links)
{
    std::erase_if(links, [](const FrameLink& link) { return link.kind != LinkKind::path; });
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

// Features from links: the connected components of the links (for a path cover, its paths),
// sorted, with ids. Linear in the number of frame features and links (near-constant union-find).
void build_features(Aggregation& result, std::span<const FrameFeatures> frames)
{
    const std::size_t frame_count = frames.size();
    std::vector<std::size_t> base(frame_count + 1, 0);
    for (std::size_t t = 0; t < frame_count; ++t) base[t + 1] = base[t] + frames[t].size();
    std::vector<std::uint32_t> parent(base[frame_count]);
    for (std::uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
    auto find = [&](std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    for (const FrameLink& link : result.links) {
        const std::uint32_t p = find(static_cast<std::uint32_t>(base[link.t] + link.from));
        const std::uint32_t q = find(static_cast<std::uint32_t>(base[link.t + 1] + link.to));
        // The root is the member seen first in (frame, component) order, so that it is the
        // feature's head.
        if (p != q) parent[std::max(p, q)] = std::min(p, q);
    }

    // Members of each component in (frame, component) order; roots are heads.
    struct Head {
        std::uint32_t start, first_vertex, component, root;
    };
    std::vector<Head> heads;
    std::vector<std::uint32_t> root_of(parent.size());
    for (std::size_t t = 0; t < frame_count; ++t)
        for (std::uint32_t k = 0; k < frames[t].size(); ++k) {
            const auto node = static_cast<std::uint32_t>(base[t] + k);
            root_of[node] = find(node);
            if (root_of[node] == node) heads.push_back({static_cast<std::uint32_t>(t), 0, k, node});
        }
    std::unordered_map<std::uint32_t, std::size_t> head_index;
    head_index.reserve(heads.size() * 2);
    for (std::size_t h = 0; h < heads.size(); ++h) head_index[heads[h].root] = h;
    // The first frame's lowest first vertex (a path's head is the only part of its first frame).
    for (std::size_t t = 0; t < frame_count; ++t)
        for (std::uint32_t k = 0; k < frames[t].size(); ++k) {
            Head& head = heads[head_index[root_of[base[t] + k]]];
            if (head.start == t && frames[t][k].first_vertex < frames[t][head.component].first_vertex) head.component = k;
        }
    for (Head& head : heads) head.first_vertex = frames[head.start][head.component].first_vertex;
    std::vector<std::size_t> order(heads.size());
    for (std::size_t h = 0; h < order.size(); ++h) order[h] = h;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
        const Head &p = heads[x], &q = heads[y];
        if (p.start != q.start) return p.start < q.start;
        if (p.first_vertex != q.first_vertex) return p.first_vertex < q.first_vertex;
        return p.component < q.component;
    });
    std::vector<std::size_t> feature_of_head(heads.size());
    for (std::size_t f = 0; f < order.size(); ++f) feature_of_head[order[f]] = f;

    result.features.assign(heads.size(), {});
    result.feature_of.resize(frame_count);
    for (std::size_t t = 0; t < frame_count; ++t) {
        result.feature_of[t].assign(frames[t].size(), -1);
        for (std::uint32_t k = 0; k < frames[t].size(); ++k) {
            const std::size_t f = feature_of_head[head_index[root_of[base[t] + k]]];
            SpaceTimeFeature& feature = result.features[f];
            if (feature.parts.empty()) feature.start = static_cast<std::uint32_t>(t);
            // Frames are visited in order and a component spans consecutive frames (links only
            // join t and t + 1), so the feature's frames are appended without gaps.
            if (feature.start + feature.parts.size() <= t) feature.parts.emplace_back();
            feature.parts.back().push_back(k);
            result.feature_of[t][k] = static_cast<std::int32_t>(f);
        }
    }
    std::unordered_set<std::uint32_t> taken;
    taken.reserve(heads.size() * 2);
    std::vector<FrameFeatureStats> members;
    for (std::size_t f = 0; f < result.features.size(); ++f) {
        SpaceTimeFeature& feature = result.features[f];
        feature.end = feature.start + static_cast<std::uint32_t>(feature.parts.size()) - 1;
        feature.frames.reserve(feature.parts.size());
        for (std::size_t k = 0; k < feature.parts.size(); ++k) {
            members.clear();
            for (std::uint32_t c : feature.parts[k]) members.push_back(frames[feature.start + k][c]);
            feature.frames.push_back(union_stats(members));
        }
        std::uint32_t id = feature_hash(feature.start, feature.end, heads[order[f]].first_vertex);
        while (!taken.insert(id).second) id = (id + 1) & 0x7fffffffu;
        feature.id = id;
    }
}

} // namespace

const char* to_string(AggregationMethod method)
{
    switch (method) {
    case AggregationMethod::greedy: return "greedy";
    case AggregationMethod::optimal: return "optimal";
    case AggregationMethod::connected: return "connected";
    }
    return "unknown";
}

std::size_t SpaceTimeFeature::max_parts() const
{
    std::size_t most = 0;
    for (const auto& p : parts) most = std::max(most, p.size());
    return most;
}

FrameFeatureStats union_stats(std::span<const FrameFeatureStats> parts)
{
    if (parts.empty()) throw UsageError("union_stats: no part");
    if (parts.size() == 1) return parts.front();
    FrameFeatureStats u;
    u.first_vertex = parts.front().first_vertex;
    u.closed = true;
    double area = 0, volume = 0, curvature = 0, vertices = 0;
    double weighted[3] = {0, 0, 0}, by_vertex[3] = {0, 0, 0};
    for (const FrameFeatureStats& p : parts) {
        u.vertex_count += p.vertex_count;
        u.wall_vertex_count += p.wall_vertex_count;
        u.first_vertex = std::min(u.first_vertex, p.first_vertex);
        u.closed = u.closed && p.closed;
        area += p.area;
        volume += p.volume;
        curvature += double(p.mean_curvature) * p.vertex_count;
        vertices += p.vertex_count;
        for (int c = 0; c < 3; ++c) {
            weighted[c] += double(p.area) * p.center[c];
            by_vertex[c] += double(p.vertex_count) * p.center[c];
        }
    }
    u.area = static_cast<float>(area);
    u.volume = u.closed ? static_cast<float>(volume) : 0.0f;
    u.mean_curvature = vertices > 0 ? static_cast<float>(curvature / vertices) : 0.0f;
    const double* sum = area > 0 ? weighted : by_vertex;
    const double weight = area > 0 ? area : std::max(vertices, 1.0);
    u.center = {static_cast<float>(sum[0] / weight), static_cast<float>(sum[1] / weight), static_cast<float>(sum[2] / weight)};
    return u;
}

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
    std::vector<FrameLink> previous;
    for (std::size_t t = 0; t + 1 < frames.size(); ++t) {
        std::vector<FrameLink> pair = link_pair(frames, t, characteristic_length, options, previous);
        result.links.insert(result.links.end(), pair.begin(), pair.end());
        if (options.predict_position) previous = path_links(std::move(pair));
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
            pair = link_pair(frames, p, characteristic_length, options, path_links(previous));
            previous_changed = path_links(pair) != path_links(old_pairs[p]);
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
