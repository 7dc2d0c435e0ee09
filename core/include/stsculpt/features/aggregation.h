#pragma once
/// \file aggregation.h
/// \brief Aggregation of frame features into space-time features (paper section 4.3, Algorithm 1,
///        appendix C), and the connected reading in which a feature may split and merge.
///
/// The frame features of consecutive frames are joined by weighted links (equation 5). The graph
/// only links frame t to frame t + 1, so a vertex-disjoint path cover is a set of independent
/// bipartite matchings, one per consecutive frame pair. Three methods:
///
/// - AggregationMethod::greedy is Algorithm 1 with the condition its proof (appendix C) relies on:
///   an edge i -> j is accepted iff nothing leaves i yet and nothing arrives at j yet. (The printed
///   condition, "both endpoints have degree < 2", would let two edges leave one vertex.) Because
///   out-degree(i) and in-degree(j) only ever involve edges of the pair (t, t + 1), running the
///   global Kruskal-like pass pair by pair gives exactly the same result. Each path is a feature.
/// - AggregationMethod::optimal is the exact minimum-cost maximum-cardinality matching of each pair:
///   first as many links as possible, then, among those, the least total cost. The greedy pass is a
///   maximal matching only; it can take a cheap edge that blocks two others (see the tests).
/// - AggregationMethod::connected keeps greedy's paths and adds split and merge links: a frame
///   feature that starts a path (no path link arrives) is linked to the cheapest frame feature of
///   the frame before, and one that ends a path to the cheapest of the frame after, when that
///   cost is within split_epsilon. A space-time feature is then a connected set of frame features
///   (a connected component of the links): a region that splits into several parts and merges
///   again, as a bow wave shedding spray or a crown breaking into droplets does, stays one
///   feature, and a frame may hold several of its parts. Path links compete (each frame feature
///   has at most one of each), split and merge links do not (any number of parts may join), so
///   their cut is tighter: split_epsilon = 0.001 admits centres about 4% of L(M) apart
///   (w_d (d / l)^2 <= 0.001), the path links' epsilon = 0.003 about 7%.
///
/// The cut: the default epsilon 0.003 keeps links within about 7% of L(M) per frame; the paper's
/// 0.3 admits every pair within 0.7 L(M), through which a connected feature would grow across the
/// domain. Why these values, measured on the real data and on synthetic tracks: core/README.md,
/// "Detection defaults" and "Aggregation on synthetic tracks".
///
/// \cite Space-time sculpting of liquid animation, section 4.3.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/features/frame_feature.h"

namespace stsculpt {

/// How frame features are linked into space-time features (see the file comment).
enum class AggregationMethod : std::uint8_t {
    greedy,   ///< Algorithm 1: edges in ascending (cost, t, from, to) order, proof's degree condition.
    optimal,  ///< Minimum-cost maximum-cardinality bipartite matching per frame pair (Hungarian).
    connected,  ///< greedy's paths plus split and merge links: features are connected sets.
};

/// "greedy", "optimal", "connected".
const char* to_string(AggregationMethod method);

struct AggregationOptions {
    /// (w_d, w_s, w_v) of equation 5; the paper's examples use (0.6, 0.2, 0.2).
    std::array<float, 3> weights{0.6f, 0.2f, 0.2f};
    /// Path links whose cost is above epsilon are dropped (cost == epsilon is kept). The paper
    /// writes "0.3 x l", but equation 5 already divides every term by the matching power of l, so
    /// costs are dimensionless and epsilon is a plain number; the default is tighter than the
    /// paper's (see the file comment). The paper's text says edges "below" the threshold are
    /// discarded, its Figure 5 caption says "over": only the latter is meaningful.
    float epsilon = 0.003f;
    AggregationMethod method = AggregationMethod::connected;
    /// When a frame feature i at t already has an incoming link from h at t - 1, measure the
    /// distance term from its constant-velocity extrapolation C_i + (C_i - C_h) instead of C_i
    /// (the "inferred velocity" the paper's discussion asks for). Costs of pair (t, t + 1) then
    /// depend on the links chosen for (t - 1, t), so pairs are always solved in time order.
    bool predict_position = false;
    /// AggregationMethod::connected: split and merge links whose cost (equation 5, without
    /// prediction) is above this are dropped. Ignored by the path covers.
    float split_epsilon = 0.001f;

    friend bool operator==(const AggregationOptions&, const AggregationOptions&) = default;
};

/// What a link stands for.
enum class LinkKind : std::uint8_t {
    path,   ///< a link of the path cover: at most one leaves and one arrives at each frame feature
    split,  ///< connected: a frame feature starting a path, linked to the frame feature it left
    merge,  ///< connected: a frame feature ending a path, linked to the frame feature it joined
};

/// One accepted edge: frame feature `from` of frame t to `to` of frame t + 1.
struct FrameLink {
    std::uint32_t t = 0;
    std::uint32_t from = 0;
    std::uint32_t to = 0;
    /// Equation 5's cost of the link (with the predicted centre when predict_position is on, for
    /// path links).
    float cost = 0;
    LinkKind kind = LinkKind::path;

    friend bool operator==(const FrameLink&, const FrameLink&) = default;
};

/// One space-time feature: a path of the cover (greedy, optimal), or a connected set of frame
/// features (connected), followed from frame `start` to frame `end`.
struct SpaceTimeFeature {
    /// Stable, unique, non-negative and below 2^31 (a JS number, also a non-negative int32).
    /// It is FNV-1a (32 bit) of the 12 bytes start, end, frames.front().first_vertex, each as a
    /// little-endian uint32, masked to its low 31 bits; when that value is already taken, the next
    /// free value (+1 modulo 2^31) is used, features being visited in their sorted order. So the
    /// same input always gives the same ids, and editing one feature only moves ids that collide.
    std::uint32_t id = 0;
    std::uint32_t start = 0;  ///< first frame
    std::uint32_t end = 0;    ///< last frame, inclusive: parts.size() == end - start + 1
    /// parts[k] are the frame features (component indices, ascending, never empty) of the feature
    /// at frame start + k: exactly one for a path, one or more for a connected feature.
    std::vector<std::vector<std::uint32_t>> parts;
    /// frames[k] are the statistics of the union of parts[k] (union_stats()).
    std::vector<FrameFeatureStats> frames;

    /// The most parts the feature has on one frame.
    std::size_t max_parts() const;
};

/// \brief The statistics of several frame features of one frame taken as one: vertex and wall
///        vertex counts, area and (when every part is closed) volume summed; the lowest first
///        vertex; closed when every part is closed; the area-weighted centre (vertex-weighted
///        when the total area is 0); the vertex-weighted mean curvature. One part gives itself.
/// \pre parts is not empty.
FrameFeatureStats union_stats(std::span<const FrameFeatureStats> parts);

/// The links and features of a whole sequence.
struct Aggregation {
    /// The accepted links, sorted by (t, from, to).
    std::vector<FrameLink> links;
    /// Every frame feature belongs to exactly one space-time feature (a lone frame feature is a
    /// one-frame feature). Sorted by (start, lowest first_vertex of the first frame's parts, that
    /// part's component).
    std::vector<SpaceTimeFeature> features;
    /// feature_of[t][component] is the index into `features` of the feature holding that frame
    /// feature. Always >= 0 after aggregate(); int32 so that callers may mark removed entries -1.
    std::vector<std::vector<std::int32_t>> feature_of;
};

/// \brief Equation 5: w_d (d / l)^2 + w_s (s / l^2)^2 + w_v (v / l^3)^2, with d the distance between
///        the centres, s the difference of areas, v the difference of volumes when both features
///        are closed (otherwise the volume term is 0).
/// \param l the characteristic length L(M), the bounding-box diagonal of the whole sequence.
/// \throw UsageError when a weight is negative or not finite, or l is not a positive finite number.
float link_cost(const FrameFeatureStats& from, const FrameFeatureStats& to, float l,
                const AggregationOptions& options = {});

/// \brief link_cost() with the distance measured from `from`'s constant-velocity extrapolation
///        from.center + (from.center - predecessor.center), as used by predict_position.
/// \throw UsageError as link_cost().
float predicted_link_cost(const FrameFeatureStats& predecessor, const FrameFeatureStats& from,
                          const FrameFeatureStats& to, float l, const AggregationOptions& options = {});

/// \brief Builds the space-time features of a sequence from its frame features.
/// \param frames frames[t] lists the frame features of frame t, in component order.
/// \param characteristic_length l = L(M), the diagonal of the bounding box of the whole sequence.
/// \post every link joins t to t + 1; path links have cost <= options.epsilon and no frame
///       feature has two outgoing or two incoming path links; with AggregationMethod::optimal each
///       frame pair carries as many links as any matching of the pair's allowed edges, at the
///       least total cost among those. Only connected adds split links (to a frame feature no path
///       link arrives at, from its cheapest predecessor) and merge links (from one no path link
///       leaves, to its cheapest successor), each with cost <= options.split_epsilon; its
///       features are the connected components of all links, the path covers' their paths.
/// \post the result only depends on the input values (not on timing, threads or memory addresses).
/// \throw UsageError when a weight is negative or not finite, epsilon or split_epsilon is not a
///        positive finite number, characteristic_length is not a positive finite number, or the
///        method is unknown.
/// \throw InputError when a frame feature has a non-finite centre, area or volume.
/// Cost: O(sum n_t n_{t+1}) link costs at worst (pairs whose distance term alone exceeds epsilon
/// are skipped without being costed), then per pair a sort (greedy, connected) or a Hungarian
/// assignment per connected component of the allowed edges (optimal, cubic in the component size);
/// connected adds one sweep per pair within split_epsilon and a union-find over all links.
Aggregation aggregate(std::span<const FrameFeatures> frames, float characteristic_length,
                      const AggregationOptions& options = {});

/// \brief Updates `aggregation` after frame t's frame features changed (incremental repaint).
///
/// Only the pairs (t - 1, t) and (t, t + 1) are relinked. With predict_position the pair
/// (t + 1, t + 2) is relinked too (frame t supplies its predecessors' centres), and so is each later
/// pair whose previous pair's links changed; every other pair keeps its links without being costed.
/// The features and the lookup table are then rebuilt from the links, which is linear in size.
/// \param frames the whole sequence with frame t's new frame features; the other frames must be the
///        ones `aggregation` was computed from.
/// \pre aggregation was produced by aggregate() (or relink_frame()) with the same
///      characteristic_length and options.
/// \post aggregation equals aggregate(frames, characteristic_length, options).
/// \throw UsageError as aggregate(), or when frames.size() differs from the aggregation's frame
///        count, or a kept link refers to a frame feature that does not exist.
/// \throw NotFoundError when t is not a frame of the sequence.
/// \throw InputError when a frame feature of frame t has a non-finite centre, area or volume.
void relink_frame(Aggregation& aggregation, std::span<const FrameFeatures> frames, std::size_t t,
                  float characteristic_length, const AggregationOptions& options = {});

} // namespace stsculpt
