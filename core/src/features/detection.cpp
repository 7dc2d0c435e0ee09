#include "stsculpt/features/detection.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>
#include <unordered_map>

#include "stsculpt/error.h"
#include "stsculpt/features/domain_walls.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/topology.h"
#include "frame_result.h"
#include "ray_pick.h"

namespace stsculpt {

using detail::CompactLabels;
using detail::FrameResult;
using detail::RegionKey;

namespace {

/// The region the labels hold: every member of the region is in a component (segmentation.h).
VertexMask region_mask(const CompactLabels& labels)
{
    VertexMask region(labels.size(), 0);
    labels.for_each_member([&](std::size_t v, std::int32_t) { region[v] = 1; });
    return region;
}

/// Every stride-th value of `diffused`, with the stride that keeps at most `quota` of them.
std::vector<float> color_sample(std::span<const float> diffused, std::size_t quota)
{
    const std::size_t stride = std::max<std::size_t>(1, (diffused.size() + quota - 1) / std::max<std::size_t>(quota, 1));
    std::vector<float> sample;
    sample.reserve(diffused.size() / stride + 1);
    for (std::size_t k = 0; k < diffused.size(); k += stride) sample.push_back(diffused[k]);
    return sample;
}

/// The names of `before`'s features carried to the features of `after` that still match them: a
/// named feature's name goes to the new feature holding the most of its (frame, vertex) members,
/// when that is at least half of the old feature's members and at least half of the new
/// feature's; where two names want one feature, the larger overlap keeps it. Frames whose
/// geometry changed (`changed`, one flag per frame or empty for none) are not compared: their
/// vertex indices mean other vertices.
std::vector<std::string> carried_names(const Aggregation& before, std::span<const FrameResult> before_frames,
                                       std::span<const std::string> names, const Aggregation& after,
                                       std::span<const FrameResult> after_frames, std::span<const std::uint8_t> changed)
{
    std::vector<std::string> result(after.features.size());
    struct Claim {
        std::size_t overlap = 0, from = 0;
    };
    std::vector<Claim> claims(after.features.size());
    for (std::size_t f = 0; f < before.features.size() && f < names.size(); ++f) {
        if (names[f].empty()) continue;
        const SpaceTimeFeature& old = before.features[f];
        std::unordered_map<std::int32_t, std::size_t> overlap;
        std::size_t members = 0;
        for (std::uint32_t t = old.start; t <= old.end && t < after_frames.size(); ++t) {
            if ((!changed.empty() && changed[t]) || !before_frames[t].components || !after_frames[t].components) continue;
            const CompactLabels& was = *before_frames[t].components;
            const CompactLabels& now = *after_frames[t].components;
            if (was.size() != now.size()) continue;
            const std::vector<std::int32_t>& now_feature = after.feature_of[t];
            was.for_each_member([&](std::size_t v, std::int32_t c) {
                if (before.feature_of[t][std::size_t(c)] != std::int32_t(f)) return;
                ++members;
                if (const std::int32_t n = now[v]; n >= 0) ++overlap[now_feature[std::size_t(n)]];
            });
        }
        std::int32_t best = -1;
        std::size_t best_overlap = 0;
        for (const auto& [g, n] : overlap)
            if (n > best_overlap || (n == best_overlap && g < best)) best = g, best_overlap = n;
        if (best < 0 || 2 * best_overlap < members) continue;
        std::size_t size = 0;
        for (const FrameFeatureStats& s : after.features[std::size_t(best)].frames) size += s.vertex_count;
        if (2 * best_overlap < size) continue;
        Claim& c = claims[std::size_t(best)];
        if (best_overlap > c.overlap) c = {best_overlap, f};
    }
    for (std::size_t g = 0; g < claims.size(); ++g)
        if (claims[g].overlap > 0) result[g] = names[claims[g].from];
    return result;
}

void apply_strokes(VertexMask& mask, const TriangleMesh& mesh, std::span<const PaintStroke> strokes)
{
    for (const PaintStroke& s : strokes) {
        if (s.center)
            paint_sphere(mask, mesh, *s.center, s.radius, s.mode);
        else
            paint_vertices(mask, s.vertices, s.mode);
    }
}

} // namespace

void validate(const DetectionParameters& p)
{
    if (p.beta < 0 || p.beta > 10000) throw UsageError("beta must be an integer in [0, 10000], got " + std::to_string(p.beta));
    if (!(p.lambda > 0 && p.lambda <= 1))
        throw UsageError("lambda must be in (0, 1], got " + std::to_string(p.lambda));
    if (!std::isfinite(p.gamma)) throw UsageError("gamma must be a finite number");
    for (const MorphologyStep& s : p.morphology)
        if (s.order < 0 || s.order > 1000)
            throw UsageError("morphology order must be in [0, 1000], got " + std::to_string(s.order));
    for (float w : p.aggregation.weights)
        if (!(w >= 0 && std::isfinite(w))) throw UsageError("aggregation weights must be finite and >= 0");
    if (!(p.aggregation.epsilon > 0 && std::isfinite(p.aggregation.epsilon)))
        throw UsageError("aggregation epsilon must be a positive finite number");
}

VertexMask detection_region(std::span<const float> diffused, const TriangleMesh& mesh, const VertexAdjacency& adjacency,
                            const DetectionParameters& p, std::span<const PaintStroke> strokes)
{
    if (diffused.size() != mesh.vertex_count() || adjacency.vertex_count() != mesh.vertex_count())
        throw UsageError("detection_region: " + std::to_string(diffused.size()) + " curvature values and " +
                         std::to_string(adjacency.vertex_count()) + " adjacency rows for a mesh of " +
                         std::to_string(mesh.vertex_count()) + " vertices");
    VertexMask mask = curvature_region(diffused, {.gamma = p.gamma, .mode = p.threshold_mode});
    if (!p.morphology.empty()) mask = apply_morphology(mask, adjacency, p.morphology);
    apply_strokes(mask, mesh, strokes);
    return mask;
}

struct FeatureDetector::State {
    explicit State(FrameStore& s) : store(s) {}

    FrameStore& store;
    float l = 0;  ///< L(M), fixed by the first run from the input frames
    BoundingBox domain;  ///< the box L(M) is the diagonal of, fixed with it
    bool has_result = false;
    DetectionParameters parameters;
    std::vector<FrameResult> frames;
    std::vector<FrameFeatures> frame_features;
    std::vector<std::vector<PaintStroke>> strokes;
    Aggregation aggregation;
    std::vector<FeatureSummary> summaries;  ///< per feature of `aggregation`
    std::vector<std::string> names;  ///< per feature of `aggregation`; empty: none given
    std::unordered_map<std::uint32_t, std::size_t> index_of_id;
    CurvatureColorRange color_range;

    /// Atomic: set_cache_budget() may come from another thread; it is applied by the next trim().
    std::atomic<std::size_t> cache_budget = std::numeric_limits<std::size_t>::max();
    std::uint64_t use_clock = 0;

    std::mutex stats_mutex;
    DetectorStats stats;

    void count(std::uint64_t DetectorStats::*field, std::uint64_t n = 1)
    {
        std::lock_guard lock(stats_mutex);
        stats.*field += n;
    }

    void index_features()
    {
        index_of_id.clear();
        for (std::size_t i = 0; i < aggregation.features.size(); ++i) index_of_id[aggregation.features[i].id] = i;
        summaries = summarize_features(aggregation.features, frames.size(), l);
    }

    const FrameResult& result(std::size_t t) const
    {
        if (!has_result) throw UsageError("no detection result yet: run detection first");
        if (t >= frames.size())
            throw NotFoundError("frame " + std::to_string(t) + " out of range (the animation has " +
                                std::to_string(frames.size()) + " frames)");
        return frames[t];
    }

    /// Frame t as detection saw it. A frame replaced since (a new revision) would be painted or
    /// picked against stale adjacency and curvature, so it is refused until detection runs again.
    std::shared_ptr<const Frame> detected_frame(std::size_t t) const
    {
        const FrameResult& r = result(t);
        std::shared_ptr<const Frame> frame = store.frame(t);
        if (frame->revision != r.revision)
            throw UsageError("frame " + std::to_string(t) + " changed since detection ran; run detection again");
        return frame;
    }

    /// Computes what r lacks: the adjacency and wall band (`geometry`), the diffused curvature
    /// with r's parameters, from the raw curvature (`diffusion`), and with `field_for`, when
    /// anything had to be made again, the region field for those parameters. A released piece
    /// counts as a refill. \pre `mesh` is the frame at r.revision.
    void refill(FrameResult& r, const TriangleMesh& mesh, bool geometry, bool diffusion,
                const DetectionParameters* field_for = nullptr)
    {
        bool refilled = false;
        if ((geometry || (diffusion && !r.diffused)) && !r.adjacency) {
            r.adjacency = std::make_shared<const VertexAdjacency>(vertex_adjacency(mesh));
            refilled = true;
        }
        if (geometry && !r.wall_band) {
            r.wall_band = std::make_shared<const VertexMask>(domain_wall_band(mesh, domain));
            refilled = true;
        }
        if (diffusion && !r.diffused) {
            if (!r.raw) {
                r.raw = std::make_shared<const std::vector<float>>(vertex_curvature(mesh, {.length_scale = l}));
                refilled = true;
            }
            r.diffused = std::make_shared<const std::vector<float>>(
                diffuse_curvature(*r.raw, *r.adjacency, {.iterations = r.diffused_beta, .lambda = r.diffused_lambda}));
        }
        if (field_for && refilled && r.diffused && r.adjacency && !r.has_region_field(*field_for)) {
            if (!r.wall_band) r.wall_band = std::make_shared<const VertexMask>(domain_wall_band(mesh, domain));
            make_region_field(r, *field_for);
        }
        if (refilled) count(&DetectorStats::refilled_frames);
    }

    /// What p's threshold compares with gamma (the diffused curvature, or its magnitude), after
    /// p's morphology as grey-level filters (FrameResult::region_field).
    /// \pre r holds its adjacency, and its diffused curvature with p's beta and lambda.
    static void make_region_field(FrameResult& r, const DetectionParameters& p)
    {
        std::vector<float> magnitude;
        if (p.threshold_mode == CurvatureThresholdMode::magnitude) {
            magnitude.resize(r.diffused->size());
            for (std::size_t v = 0; v < magnitude.size(); ++v) magnitude[v] = std::fabs((*r.diffused)[v]);
        }
        const std::span<const float> values = magnitude.empty() ? std::span<const float>(*r.diffused) : magnitude;
        r.region_field = std::make_shared<const std::vector<float>>(apply_morphology_to_field(values, *r.adjacency, p.morphology));
        r.field_key = {p.threshold_mode, p.morphology};
    }

    /// Guards `frames`' cached pieces, `use_clock` and the published bytes in cached(): copy
    /// reads several frames' adjacency from its worker threads at once.
    std::mutex cache_mutex;

    /// The pieces cached() hands out, held by the caller: another thread's trim() may release
    /// the detector's own copy meanwhile.
    struct Pieces {
        std::shared_ptr<const VertexAdjacency> adjacency;
        std::shared_ptr<const std::vector<float>> diffused;
    };

    /// Frame t's adjacency (`geometry`, with its wall band) or diffused curvature (`diffusion`),
    /// computed again when released (outside the lock, so that threads refill frames at once),
    /// marked as the most recently used; other frames' cached pieces are then released, least
    /// recently used first, down to the budget. Safe to call from several threads at once.
    /// \throw as result(), and as detected_frame() when a piece must be computed again.
    Pieces cached(std::size_t t, bool geometry, bool diffusion)
    {
        result(t);
        FrameResult& r = frames[t];
        const auto missing = [&](const FrameResult& x) {
            return (geometry && (!x.adjacency || !x.wall_band)) || (diffusion && !x.diffused);
        };
        std::unique_lock lock(cache_mutex);
        if (missing(r)) {
            FrameResult copy = r;
            lock.unlock();
            // Under a budget with room for a frame's gamma pieces, a frame whose pieces are made
            // again also gets its region field: its adjacency is likely to go again, and a gamma
            // change then needs only the field.
            const std::shared_ptr<const Frame> frame = detected_frame(t);
            const std::size_t budget = cache_budget.load();
            const bool field = budget != std::numeric_limits<std::size_t>::max() &&
                               detail::gamma_bytes_per_vertex * frame->mesh->vertex_count() <= budget;
            refill(copy, *frame->mesh, geometry, diffusion, field ? &parameters : nullptr);
            lock.lock();
            if (!r.adjacency) r.adjacency = copy.adjacency;
            if (!r.wall_band) r.wall_band = copy.wall_band;
            if (!r.raw) r.raw = copy.raw;
            if (!r.diffused) r.diffused = copy.diffused;
            if (!r.region_field && copy.region_field) r.region_field = copy.region_field, r.field_key = copy.field_key;
        }
        r.last_use = ++use_clock;
        Pieces pieces{r.adjacency, r.diffused};
        published_cached_bytes = trim(t);
        return pieces;
    }

    std::size_t count_cached_bytes() const
    {
        std::size_t bytes = 0;
        for (const FrameResult& r : frames) bytes += r.cached_bytes();
        return bytes;
    }

    /// What the pieces take at the end of a call, readable from any thread (memory reports).
    std::atomic<std::size_t> published_cached_bytes = 0, published_result_bytes = 0;
    /// Trims, and publishes both; after a call that changed the results (detect, paint).
    void publish()
    {
        std::size_t results = 0;
        for (const FrameResult& r : frames) results += r.result_bytes();
        published_cached_bytes = trim();
        published_result_bytes = results;
    }

    /// Releases cached pieces until they fit the budget, never those of frame `keep`: first the
    /// geometry pieces, least recently used frame first, then the diffused curvature in the same
    /// order. The diffused curvature is a tenth of a frame's pieces, and a frame that keeps it costs
    /// a gamma change its adjacency and wall band only. Returns what the pieces take then.
    std::size_t trim(std::size_t keep = std::numeric_limits<std::size_t>::max())
    {
        const std::size_t budget = cache_budget.load();
        std::size_t bytes = count_cached_bytes();
        if (bytes <= budget) return bytes;
        std::vector<std::size_t> order;
        for (std::size_t t = 0; t < frames.size(); ++t)
            if (t != keep && frames[t].cached_bytes() > 0) order.push_back(t);
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return frames[a].last_use < frames[b].last_use; });
        for (std::size_t t : order) {
            if (bytes <= budget) break;
            bytes -= frames[t].geometry_bytes();
            frames[t].release_geometry();
        }
        for (std::size_t t : order) {
            if (bytes <= budget) break;
            bytes -= frames[t].cached_bytes();
            frames[t].release_cached();
        }
        return bytes;
    }

    /// Region, components and statistics of one frame from its diffused curvature; returns the
    /// region.
    /// \pre `frame` is the frame at r.revision, r's pieces are present.
    VertexMask compute_region(FrameResult& r, const Frame& frame, const DetectionParameters& p,
                              std::span<const PaintStroke> frame_strokes, FrameFeatures& features_out)
    {
        VertexMask mask;
        VertexComponents components;
        const FrameFeatureInputs inputs{.curvature = *r.diffused, .wall_band = *r.wall_band};
        if (r.has_region_field(p)) {
            // The same region as detection_region() (threshold decomposition), without the adjacency.
            mask = curvature_region(*r.region_field, {.gamma = p.gamma, .mode = CurvatureThresholdMode::signed_value});
            apply_strokes(mask, *frame.mesh, frame_strokes);
            features_out = stsculpt::frame_features(*frame.mesh, mask, &components, inputs);
            count(&DetectorStats::field_region_frames);
        } else {
            mask = detection_region(*r.diffused, *frame.mesh, *r.adjacency, p, frame_strokes);
            features_out = stsculpt::frame_features(*frame.mesh, *r.adjacency, mask, &components, inputs);
        }
        r.components = std::make_shared<const CompactLabels>(components.labels);
        r.region_key = {p.gamma, p.threshold_mode, p.morphology, frame_strokes.size()};
        count(&DetectorStats::region_frames);
        return mask;
    }
};

FeatureDetector::FeatureDetector(FrameStore& frames) : state_(std::make_unique<State>(frames))
{
    state_->strokes.resize(frames.frame_count());
}

FeatureDetector::~FeatureDetector() = default;

void FeatureDetector::detect(const DetectionParameters& p, const ProgressControl& control, const DetectionSchedule& schedule)
{
    validate(p);
    State& s = *state_;
    const std::size_t n = s.store.frame_count();
    // The pass's order: the schedule's first frames (repeats dropped), then the others in order.
    std::vector<std::size_t> order;
    order.reserve(n);
    std::vector<std::uint8_t> placed(n, 0);
    for (const std::size_t t : schedule.first_frames) {
        if (t >= n)
            throw NotFoundError("detection: first frame " + std::to_string(t) + " is out of range: the animation has " +
                                std::to_string(n) + " frames");
        if (!placed[t]) order.push_back(t), placed[t] = 1;
    }
    const std::size_t first_count = order.size();
    for (std::size_t t = 0; t < n; ++t)
        if (!placed[t]) order.push_back(t);
    // What on_first_frames is given, filled by the pass over the first frames.
    std::vector<DetectedFrame> first(first_count);
    std::vector<FrameResult> next = s.frames;
    next.resize(n);
    std::vector<FrameFeatures> next_features = s.frame_features;
    next_features.resize(n);

    // Progress: one step per frame, then one for aggregation.
    std::mutex progress_mutex;
    std::size_t steps_done = 0;
    const std::size_t steps_total = n + 1;
    auto step = [&](std::size_t, std::size_t) {
        if (!control.on_progress) return;
        std::lock_guard lock(progress_mutex);
        control.on_progress(++steps_done, steps_total);
    };
    ProgressControl pass_control{.on_progress = step, .cancel = control.cancel, .threads = control.threads};

    // L(M) is fixed by the first run, from the bounding boxes of all input frames, so that raw
    // curvature can be computed scale-free directly.
    float l = s.l;
    BoundingBox domain = s.domain;
    if (l <= 0) {
        std::vector<BoundingBox> boxes(n);
        parallel_for(n, [&](std::size_t t) { boxes[t] = s.store.frame(t)->mesh->bounding_box(); },
                     {.cancel = control.cancel, .threads = control.threads});
        for (const BoundingBox& b : boxes) domain.add(b);
        l = domain.diagonal();
        if (!(l > 0) || !std::isfinite(l)) l = 1.0f;  // a single point: no scale to normalise by
    }

    // One pass over the frames, each frame's steps one after another while its mesh and adjacency
    // are in cache: geometry-dependent work (adjacency, raw curvature) for frames that are new or
    // whose geometry changed, then diffusion, region, components and statistics, each only when
    // what it depends on changed. A frame that is not resident was never replaced (replaced frames
    // are pinned), so its revision is unchanged.
    //
    // The cache budget holds in the pass too: a frame whose cached pieces would take the pieces of
    // `next` past it keeps its result only.
    std::vector<std::uint8_t> new_raw(n, 0);
    std::vector<std::uint8_t> rediffused(n, 0);
    std::vector<std::uint8_t> region_changed(n, 0);
    // What the frames' pieces in `next` take, each frame counted by what it keeps once done.
    std::size_t pass_bytes = 0;
    std::mutex pass_mutex;
    const std::size_t budget = s.cache_budget.load();
    for (const FrameResult& r : next) pass_bytes += r.cached_bytes();
    const std::size_t quota = std::max<std::size_t>(1, ColorRangeOptions{}.max_samples / std::max<std::size_t>(n, 1));
    // `slot`: where the frame's DetectedFrame goes in `first`, or null.
    auto pass = [&](std::size_t t, DetectedFrame* slot) {
        FrameResult& r = next[t];
        // The current result's copy of the pieces goes now rather than at the commit, so that
        // old and new pieces do not take twice the budget; a cancelled run leaves that frame
        // to compute them again when they are next read.
        if (budget != std::numeric_limits<std::size_t>::max() && t < s.frames.size()) s.frames[t].release_cached();
        const std::size_t bytes_before = r.cached_bytes();
        std::shared_ptr<const Frame> frame = r.computed ? s.store.resident_frame(t) : s.store.frame(t);
        if (frame && (!r.computed || frame->revision != r.revision)) {
            const TriangleMesh& mesh = *frame->mesh;
            r.adjacency = std::make_shared<const VertexAdjacency>(vertex_adjacency(mesh));
            r.raw = std::make_shared<const std::vector<float>>(vertex_curvature(mesh, {.length_scale = l}));
            r.wall_band = std::make_shared<const VertexMask>(domain_wall_band(mesh, domain));
            r.revision = frame->revision;
            r.computed = true;
            new_raw[t] = 1;
            s.count(&DetectorStats::curvature_frames);
        }
        const bool diffuse = new_raw[t] || !r.diffused_with(p);
        const RegionKey key{p.gamma, p.threshold_mode, p.morphology, s.strokes[t].size()};
        const bool region = diffuse || !r.components || !(r.region_key == key);
        if (!region) {
            if (slot) *slot = {t, region_mask(*r.components), r.diffused};
            return;
        }
        // A frame that is not resident was never replaced, so it loads at r.revision.
        if (!frame) frame = s.store.frame(t);
        if (diffuse) {
            r.release_diffused();
            r.diffused_beta = p.beta;
            r.diffused_lambda = p.lambda;
        }
        // A gamma change on a frame with its region field needs nothing made from the geometry;
        // a field made for another threshold mode or morphology is of no use.
        const bool from_field = r.has_region_field(p);
        if (!from_field) {
            r.region_field.reset();
            s.refill(r, *frame->mesh, true, true);
        }
        if (diffuse) {
            r.color_sample = std::make_shared<const std::vector<float>>(color_sample(*r.diffused, quota));
            rediffused[t] = 1;
            s.count(&DetectorStats::diffusion_frames);
        }
        VertexMask mask = s.compute_region(r, *frame, p, s.strokes[t], next_features[t]);
        region_changed[t] = 1;
        if (slot) *slot = {t, std::move(mask), r.diffused};
        // Past the budget, the geometry pieces go first, as in trim(). Frames still being worked
        // on count what they held before, so that they do not crowd out this one's. A frame that
        // keeps its diffused curvature but not its adjacency gets its region field first, while
        // the adjacency is at hand, when the field fits too and the budget has room for every
        // frame's gamma pieces: fields must not crowd out the diffused curvature of the frames
        // that come later. Frames refilled when read get theirs in cached().
        if (budget != std::numeric_limits<std::size_t>::max() && !from_field && r.adjacency &&
            detail::gamma_bytes_per_vertex * r.diffused->size() * n <= budget) {
            std::unique_lock lock(pass_mutex);
            const std::size_t others = pass_bytes - bytes_before;
            const std::size_t field_bytes = r.diffused->size() * sizeof(float);
            const bool field = others + r.cached_bytes() > budget && others + r.gamma_bytes() + field_bytes <= budget;
            lock.unlock();
            if (field) State::make_region_field(r, p);
        }
        std::lock_guard lock(pass_mutex);
        const std::size_t others = pass_bytes - bytes_before;
        if (others + r.cached_bytes() > budget) r.release_geometry();
        if (others + r.cached_bytes() > budget) r.release_cached();
        pass_bytes = others + r.cached_bytes();
    };
    if (first_count) {
        parallel_for(first_count, [&](std::size_t i) { pass(order[i], &first[i]); }, pass_control);
        if (schedule.on_first_frames) schedule.on_first_frames(std::move(first));
        first = {};
    }
    parallel_for(n - first_count, [&](std::size_t i) { pass(order[first_count + i], nullptr); }, pass_control);

    const bool any_region_changed = std::any_of(region_changed.begin(), region_changed.end(), [](auto c) { return c; });
    const AggregationOptions& a = p.aggregation;
    const AggregationOptions& old = s.parameters.aggregation;
    const bool aggregation_changed = !(a == old);
    Aggregation aggregation;
    const bool reaggregate = !s.has_result || any_region_changed || aggregation_changed;
    if (reaggregate) {
        aggregation = aggregate(next_features, l, a);
        s.count(&DetectorStats::aggregations);
    }
    if (control.cancel && control.cancel->load()) throw CancelledError();

    // The colour range is taken over every frame's sample, so it needs no frame's curvature.
    const bool color_range_stale = !s.has_result || std::any_of(rediffused.begin(), rediffused.end(), [](auto c) { return c; });
    CurvatureColorRange range = s.color_range;
    if (color_range_stale) {
        std::vector<std::span<const float>> samples;
        samples.reserve(n);
        for (const FrameResult& r : next) samples.emplace_back(*r.color_sample);
        range = curvature_color_range(std::span<const std::span<const float>>(samples));
    }
    step(0, 0);

    std::vector<std::string> names;
    if (reaggregate) names = carried_names(s.aggregation, s.frames, s.names, aggregation, next, new_raw);

    // Commit.
    s.frames = std::move(next);
    s.frame_features = std::move(next_features);
    s.l = l;
    s.domain = domain;
    if (reaggregate) {
        s.aggregation = std::move(aggregation);
        s.names = std::move(names);
        s.index_features();
    }
    s.color_range = range;
    s.parameters = p;
    s.has_result = true;
    s.publish();
}

void FeatureDetector::paint(std::size_t t, const PaintStroke& stroke)
{
    State& s = *state_;
    const std::shared_ptr<const Frame> frame = s.detected_frame(t);
    if (stroke.center && (!is_finite(*stroke.center) || !(stroke.radius >= 0) || !std::isfinite(stroke.radius)))
        throw UsageError("paint sphere needs a finite center and a finite radius >= 0");
    std::vector<PaintStroke> strokes = s.strokes[t];
    strokes.push_back(stroke);
    s.cached(t, true, true);
    FrameResult r = s.frames[t];
    std::vector<FrameFeatures> features = s.frame_features;
    s.compute_region(r, *frame, s.parameters, strokes, features[t]);  // throws on out-of-range vertices
    Aggregation aggregation = s.aggregation;
    relink_frame(aggregation, features, t, s.l, s.parameters.aggregation);
    s.count(&DetectorStats::relinks);
    std::vector<FrameResult> frames = s.frames;
    frames[t] = std::move(r);
    std::vector<std::string> names = carried_names(s.aggregation, s.frames, s.names, aggregation, frames, {});

    s.strokes[t] = std::move(strokes);
    s.frames = std::move(frames);
    s.frame_features = std::move(features);
    s.aggregation = std::move(aggregation);
    s.names = std::move(names);
    s.index_features();
    s.publish();
}

void FeatureDetector::clear_paint(std::optional<std::size_t> frame)
{
    State& s = *state_;
    if (frame && *frame >= s.strokes.size())
        throw NotFoundError("frame " + std::to_string(*frame) + " out of range");
    for (std::size_t t = 0; t < s.strokes.size(); ++t)
        if (!frame || *frame == t) s.strokes[t].clear();
    if (s.has_result) detect(s.parameters);
}

void FeatureDetector::restore_paint(std::vector<std::vector<PaintStroke>> strokes)
{
    State& s = *state_;
    if (s.has_result) throw UsageError("paint strokes are restored before the first detection only");
    if (strokes.size() != s.store.frame_count())
        throw UsageError("restored paint has " + std::to_string(strokes.size()) + " frames, the animation " +
                         std::to_string(s.store.frame_count()));
    s.strokes = std::move(strokes);
}

bool FeatureDetector::has_result() const { return state_->has_result; }
const DetectionParameters& FeatureDetector::parameters() const { return state_->parameters; }
float FeatureDetector::characteristic_length() const { return state_->l; }
std::size_t FeatureDetector::frame_count() const { return state_->store.frame_count(); }
const Aggregation& FeatureDetector::aggregation() const { return state_->aggregation; }
std::span<const SpaceTimeFeature> FeatureDetector::features() const { return state_->aggregation.features; }

std::span<const FeatureSummary> FeatureDetector::summaries() const { return state_->summaries; }

const std::string& FeatureDetector::feature_name(std::size_t index) const
{
    if (index >= state_->names.size())
        throw NotFoundError("feature index " + std::to_string(index) + " out of range (" +
                            std::to_string(state_->names.size()) + " features)");
    return state_->names[index];
}

void FeatureDetector::set_feature_name(std::uint32_t id, std::string name)
{
    const auto index = find_feature(id);
    if (!index) throw NotFoundError("no feature " + std::to_string(id));
    if (name.size() > max_feature_name_bytes)
        throw UsageError("a feature name has at most " + std::to_string(max_feature_name_bytes) + " bytes, got " +
                         std::to_string(name.size()));
    state_->names[*index] = std::move(name);
}

std::span<const FrameFeatureStats> FeatureDetector::frame_features(std::size_t t) const
{
    state_->result(t);
    return state_->frame_features[t];
}

std::optional<std::size_t> FeatureDetector::find_feature(std::uint32_t id) const
{
    auto it = state_->index_of_id.find(id);
    if (it == state_->index_of_id.end()) return std::nullopt;
    return it->second;
}

std::shared_ptr<const std::vector<float>> FeatureDetector::diffused_curvature(std::size_t t) const
{
    return state_->cached(t, false, true).diffused;
}
VertexMask FeatureDetector::region(std::size_t t) const
{
    return region_mask(*state_->result(t).components);
}
std::vector<std::int32_t> FeatureDetector::components(std::size_t t) const
{
    return state_->result(t).components->expanded();
}

std::shared_ptr<const VertexAdjacency> FeatureDetector::adjacency(std::size_t t) const
{
    return state_->cached(t, true, false).adjacency;
}

void FeatureDetector::set_cache_budget(std::size_t bytes) { state_->cache_budget = bytes; }

std::size_t FeatureDetector::cache_budget() const { return state_->cache_budget; }
std::size_t FeatureDetector::cached_bytes() const { return state_->published_cached_bytes; }
std::size_t FeatureDetector::result_bytes() const { return state_->published_result_bytes; }

std::vector<std::int32_t> FeatureDetector::feature_labels(std::size_t t) const
{
    const CompactLabels& labels = *state_->result(t).components;
    const std::vector<std::int32_t>& feature_of = state_->aggregation.feature_of[t];
    std::vector<std::int32_t> result(labels.size(), -1);
    labels.for_each_member([&](std::size_t v, std::int32_t c) { result[v] = feature_of[static_cast<std::size_t>(c)]; });
    return result;
}

std::span<const PaintStroke> FeatureDetector::paint_strokes(std::size_t t) const
{
    if (t >= state_->strokes.size())
        throw NotFoundError("frame " + std::to_string(t) + " out of range (the animation has " +
                            std::to_string(state_->strokes.size()) + " frames)");
    return state_->strokes[t];
}

CurvatureColorRange FeatureDetector::color_range() const
{
    state_->result(0);
    return state_->color_range;
}

PickResult FeatureDetector::pick_vertex(std::size_t t, std::uint32_t vertex) const
{
    const FrameResult& r = state_->result(t);
    const CompactLabels& labels = *r.components;
    if (vertex >= labels.size())
        throw NotFoundError("vertex " + std::to_string(vertex) + " out of range (frame " + std::to_string(t) + " has " +
                            std::to_string(labels.size()) + " vertices)");
    PickResult result;
    result.vertex = vertex;
    const std::int32_t component = labels[vertex];
    if (component >= 0) {
        const std::int32_t f = state_->aggregation.feature_of[t][static_cast<std::size_t>(component)];
        if (f >= 0) result.feature = static_cast<std::size_t>(f);
    }
    return result;
}

PickResult FeatureDetector::pick_ray(std::size_t t, Vec3f origin, Vec3f direction)
{
    const std::shared_ptr<const Frame> frame = state_->detected_frame(t);
    if (!is_finite(origin) || !is_finite(direction) || !(sqrnorm(direction) > 0))
        throw UsageError("a pick ray needs a finite origin and a finite non-zero direction");
    state_->cached(t, false, false);
    FrameResult& r = state_->frames[t];
    const TriangleMesh& mesh = *frame->mesh;
    if (!r.pick_boxes) {
        r.pick_boxes = std::make_shared<const std::vector<BoundingBox>>(detail::ray_pick_boxes(mesh));
        state_->published_cached_bytes = state_->trim(t);
    }
    const std::optional<std::uint32_t> nearest = detail::nearest_hit_corner(mesh, *r.pick_boxes, origin, direction);
    if (!nearest) return {};
    return pick_vertex(t, *nearest);
}

DetectorStats FeatureDetector::stats() const
{
    std::lock_guard lock(state_->stats_mutex);
    return state_->stats;
}

} // namespace stsculpt
