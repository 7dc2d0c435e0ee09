#include "stsculpt/features/detection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>
#include <unordered_map>

#include "stsculpt/error.h"
#include "stsculpt/features/domain_walls.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/topology.h"

namespace stsculpt {

namespace {

/// What a frame's cached region was computed from; a region is reused only when all of it matches.
struct RegionKey {
    float gamma = std::numeric_limits<float>::quiet_NaN();
    CurvatureThresholdMode mode = CurvatureThresholdMode::signed_value;
    std::vector<MorphologyStep> morphology;
    std::size_t strokes = 0;

    bool operator==(const RegionKey& o) const
    {
        if (gamma != o.gamma || mode != o.mode || strokes != o.strokes || morphology.size() != o.morphology.size())
            return false;
        for (std::size_t i = 0; i < morphology.size(); ++i)
            if (morphology[i].op != o.morphology[i].op || morphology[i].order != o.morphology[i].order) return false;
        return true;
    }
};

/// The cached results of one frame. Pieces are shared_ptr<const> so that a run can start from a
/// cheap copy of the current result and replace only what it recomputes; the copy is committed
/// when the whole run succeeded.
struct FrameResult {
    bool computed = false;
    std::uint64_t revision = 0;
    std::shared_ptr<const VertexAdjacency> adjacency;
    std::shared_ptr<const VertexMask> wall_band;  ///< domain_wall_band() of the frame
    std::shared_ptr<const std::vector<float>> raw;  ///< scale-free (units of 1 / L(M))
    std::shared_ptr<const std::vector<float>> diffused;
    int diffused_beta = -1;
    float diffused_lambda = std::numeric_limits<float>::quiet_NaN();
    std::shared_ptr<const VertexMask> region;
    std::shared_ptr<const VertexComponents> components;
    RegionKey region_key;
    /// Boxes of consecutive runs of pick_chunk triangles, built by the first ray pick.
    std::shared_ptr<const std::vector<BoundingBox>> pick_boxes;
};

/// Triangles per box of the ray-pick prefilter: mesher output is spatially coherent in face order,
/// so runs of consecutive faces have tight boxes (a one-level bounding volume hierarchy).
constexpr std::size_t pick_chunk = 64;

std::vector<BoundingBox> chunk_boxes(const TriangleMesh& mesh)
{
    const std::size_t faces = mesh.triangles.size();
    std::vector<BoundingBox> boxes((faces + pick_chunk - 1) / pick_chunk);
    for (std::size_t b = 0; b < boxes.size(); ++b) {
        // A local box per chunk: accumulating into boxes[b] through memory would store it after
        // every corner.
        BoundingBox box;
        const std::size_t last = std::min(faces, (b + 1) * pick_chunk);
        for (std::size_t f = b * pick_chunk; f < last; ++f)
            for (std::uint32_t v : mesh.triangles[f]) box.add(mesh.positions[v]);
        boxes[b] = box;
    }
    return boxes;
}

bool ray_hits_box(const Vec3f& o, const Vec3f& inv_d, const BoundingBox& b, float t_max)
{
    float t0 = 0, t1 = t_max;
    for (int a = 0; a < 3; ++a) {
        float near = (b.min[a] - o[a]) * inv_d[a], far = (b.max[a] - o[a]) * inv_d[a];
        if (near > far) std::swap(near, far);
        // NaN (0 * inf on a slab the ray lies in) must not reject the box.
        if (near > t0) t0 = near;
        if (far < t1) t1 = far;
        if (t0 > t1) return false;
    }
    return true;
}

bool ray_triangle(const Vec3f& o, const Vec3f& d, const Vec3f& a, const Vec3f& b, const Vec3f& c, float& t_hit)
{
    // Moller-Trumbore, both faces: liquid surfaces are picked from either side.
    const Vec3f e1 = b - a, e2 = c - a;
    const Vec3f p = cross(d, e2);
    const float det = dot(e1, p);
    if (std::fabs(det) < 1e-20f) return false;
    const float inv = 1.0f / det;
    const Vec3f s = o - a;
    const float u = dot(s, p) * inv;
    if (u < 0 || u > 1) return false;
    const Vec3f q = cross(s, e1);
    const float v = dot(d, q) * inv;
    if (v < 0 || u + v > 1) return false;
    const float t = dot(e2, q) * inv;
    if (t <= 0) return false;
    t_hit = t;
    return true;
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
            const std::vector<std::int32_t>& was = before_frames[t].components->labels;
            const std::vector<std::int32_t>& now = after_frames[t].components->labels;
            if (was.size() != now.size()) continue;
            const std::vector<std::int32_t>& now_feature = after.feature_of[t];
            for (std::size_t v = 0; v < was.size(); ++v) {
                if (was[v] < 0 || before.feature_of[t][std::size_t(was[v])] != std::int32_t(f)) continue;
                ++members;
                if (now[v] >= 0) ++overlap[now_feature[std::size_t(now[v])]];
            }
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
    for (const PaintStroke& s : strokes) {
        if (s.center)
            paint_sphere(mask, mesh, *s.center, s.radius, s.mode);
        else
            paint_vertices(mask, s.vertices, s.mode);
    }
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

    /// Region, components and statistics of one frame from its diffused curvature.
    /// \pre `frame` is the frame at r.revision.
    void compute_region(FrameResult& r, const Frame& frame, const DetectionParameters& p,
                        std::span<const PaintStroke> frame_strokes, FrameFeatures& features_out)
    {
        VertexMask mask = detection_region(*r.diffused, *frame.mesh, *r.adjacency, p, frame_strokes);
        auto components = std::make_shared<VertexComponents>();
        features_out = stsculpt::frame_features(*frame.mesh, *r.adjacency, mask, components.get(),
                                                {.curvature = *r.diffused, .wall_band = *r.wall_band});
        r.region = std::make_shared<const VertexMask>(std::move(mask));
        r.components = std::move(components);
        r.region_key = {p.gamma, p.threshold_mode, p.morphology, frame_strokes.size()};
        count(&DetectorStats::region_frames);
    }
};

FeatureDetector::FeatureDetector(FrameStore& frames) : state_(std::make_unique<State>(frames))
{
    state_->strokes.resize(frames.frame_count());
}

FeatureDetector::~FeatureDetector() = default;

void FeatureDetector::detect(const DetectionParameters& p, const ProgressControl& control)
{
    validate(p);
    State& s = *state_;
    const std::size_t n = s.store.frame_count();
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
    std::vector<std::uint8_t> new_raw(n, 0);
    std::vector<std::uint8_t> region_changed(n, 0);
    parallel_for(
        n,
        [&](std::size_t t) {
            FrameResult& r = next[t];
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
            const bool diffuse = new_raw[t] || r.diffused_beta != p.beta || r.diffused_lambda != p.lambda;
            if (diffuse) {
                r.diffused = std::make_shared<const std::vector<float>>(
                    diffuse_curvature(*r.raw, *r.adjacency, {.iterations = p.beta, .lambda = p.lambda}));
                r.diffused_beta = p.beta;
                r.diffused_lambda = p.lambda;
                s.count(&DetectorStats::diffusion_frames);
            }
            const RegionKey key{p.gamma, p.threshold_mode, p.morphology, s.strokes[t].size()};
            if (diffuse || !r.region || !(r.region_key == key)) {
                if (!frame) frame = s.store.frame(t);
                s.compute_region(r, *frame, p, s.strokes[t], next_features[t]);
                region_changed[t] = 1;
            }
        },
        pass_control);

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

    std::vector<std::span<const float>> diffused;
    const bool color_range_stale = !s.has_result || std::any_of(new_raw.begin(), new_raw.end(), [](auto c) { return c; }) ||
                                   p.beta != s.parameters.beta || p.lambda != s.parameters.lambda;
    CurvatureColorRange range = s.color_range;
    if (color_range_stale) {
        diffused.reserve(n);
        for (const FrameResult& r : next) diffused.emplace_back(*r.diffused);
        range = curvature_color_range(std::span<const std::span<const float>>(diffused));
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
}

void FeatureDetector::paint(std::size_t t, const PaintStroke& stroke)
{
    State& s = *state_;
    const std::shared_ptr<const Frame> frame = s.detected_frame(t);
    if (stroke.center && (!is_finite(*stroke.center) || !(stroke.radius >= 0) || !std::isfinite(stroke.radius)))
        throw UsageError("paint sphere needs a finite center and a finite radius >= 0");
    std::vector<PaintStroke> strokes = s.strokes[t];
    strokes.push_back(stroke);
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

std::span<const float> FeatureDetector::diffused_curvature(std::size_t t) const { return *state_->result(t).diffused; }
const VertexMask& FeatureDetector::region(std::size_t t) const { return *state_->result(t).region; }
std::span<const std::int32_t> FeatureDetector::components(std::size_t t) const
{
    return state_->result(t).components->labels;
}

const VertexAdjacency& FeatureDetector::adjacency(std::size_t t) const { return *state_->result(t).adjacency; }

std::vector<std::int32_t> FeatureDetector::feature_labels(std::size_t t) const
{
    const std::vector<std::int32_t>& labels = state_->result(t).components->labels;
    const std::vector<std::int32_t>& feature_of = state_->aggregation.feature_of[t];
    std::vector<std::int32_t> result(labels.size(), -1);
    for (std::size_t v = 0; v < labels.size(); ++v)
        if (labels[v] >= 0) result[v] = feature_of[static_cast<std::size_t>(labels[v])];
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
    const std::vector<std::int32_t>& labels = r.components->labels;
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
    FrameResult& r = state_->frames[t];
    const TriangleMesh& mesh = *frame->mesh;
    if (!r.pick_boxes) r.pick_boxes = std::make_shared<const std::vector<BoundingBox>>(chunk_boxes(mesh));
    const Vec3f inv_d{1.0f / direction.x, 1.0f / direction.y, 1.0f / direction.z};
    float best = std::numeric_limits<float>::infinity();
    std::size_t best_face = mesh.triangles.size();
    const std::vector<BoundingBox>& boxes = *r.pick_boxes;
    for (std::size_t b = 0; b < boxes.size(); ++b) {
        if (!ray_hits_box(origin, inv_d, boxes[b], best)) continue;
        const std::size_t last = std::min(mesh.triangles.size(), (b + 1) * pick_chunk);
        for (std::size_t f = b * pick_chunk; f < last; ++f) {
            const Triangle& tri = mesh.triangles[f];
            float hit = 0;
            if (ray_triangle(origin, direction, mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]],
                             hit) &&
                hit < best) {
                best = hit;
                best_face = f;
            }
        }
    }
    if (best_face == mesh.triangles.size()) return {};
    const Vec3f point = origin + direction * best;
    const Triangle& tri = mesh.triangles[best_face];
    std::uint32_t nearest = tri[0];
    for (std::uint32_t v : tri)
        if (sqrnorm(mesh.positions[v] - point) < sqrnorm(mesh.positions[nearest] - point)) nearest = v;
    return pick_vertex(t, nearest);
}

DetectorStats FeatureDetector::stats() const
{
    std::lock_guard lock(state_->stats_mutex);
    return state_->stats;
}

} // namespace stsculpt
