#pragma once
/// \file detection.h
/// \brief The whole feature extraction of paper section 4 over an animation, kept up to date
///        incrementally: detection (curvature, diffusion, threshold, morphology, painting),
///        segmentation and aggregation; then picking.
///
/// Incremental contract (what each change recomputes):
/// - a new frame geometry (FrameStore revision): that frame's adjacency and curvature, and all that
///   depends on them;
/// - beta or lambda: the diffusion of every frame, from the cached raw curvature;
/// - gamma, the threshold mode or the morphology steps: regions, components and statistics of every
///   frame, from the cached diffused curvature (no curvature, no diffusion);
/// - a paint stroke on frame t: frame t's region, components and statistics and its links to t - 1
///   and t + 1 (relink_frame), nothing else;
/// - aggregation options alone: aggregation only.
/// Geometry-dependent work also finds the band along the domain's walls (domain_walls.h: the
/// walls are faces of the bounding box of the whole input sequence), which segmentation never
/// joins to the rest of the region. After any change of the features, their catalogue
/// (feature_catalog.h: kind, noise, salience, boundary) is rebuilt, and the names given with
/// set_feature_name() are carried to the new features that still match them.
/// Per-frame work runs on every core (parallel_for), reports progress and can be cancelled; a
/// cancelled run leaves the previous complete result in place.
///
/// Paint strokes are per-frame overrides applied after threshold and morphology, in the order they
/// were made; they persist when the sliders move (as a mask painted over an automatic selection
/// does in a sculpting tool), until clear_paint().
///
/// Grouping several features is a list of their ids (copy_features(), `POST /clips` "features",
/// which refuses unknown and repeated ids); the click / shift-click selection that builds the
/// list is client state (web_client Editor.select), so the library keeps none.
///
/// Memory: per frame, the result (the component labels, which hold the region: a bit per vertex
/// and 2 bytes per member of the region, and a colour sample) is always kept; what it was computed
/// from (adjacency, wall band, raw and diffused curvature, pick boxes: about 40 bytes per vertex)
/// is a cache under set_cache_budget(). The budget holds during detect() too. Past it, the pieces
/// made from the geometry alone (adjacency, raw curvature, pick boxes) go first (least recently
/// used frame first), then what a gamma change and the colour map read: the diffused curvature
/// (4 bytes per vertex), the wall band (1) and, where made, the region field (4). A released piece
/// is computed again from the frame's geometry when it is next needed.
///
/// The region field is the threshold's value after the morphology steps as grey-level filters
/// (apply_morphology_to_field()): the region of any gamma is the vertices above it, so a gamma
/// change on a frame that kept its field needs neither the adjacency nor the morphology, and finds
/// the components from the faces (DetectorStats::field_region_frames); the result is the same.
/// Under a budget, a frame gets its field while its adjacency is at hand: when its pieces are made
/// again to be read (the colour map, a pick), if the budget has room for one frame's field, and in
/// detect(), when the frame releases its adjacency and the budget has room for every frame's.
/// A gamma change costs a frame that kept its field only the threshold, the components and their
/// statistics, one that kept its diffused curvature the adjacency again, and one that did not its
/// curvature and diffusion too. Without a budget no field is made: the adjacency stays.
///
/// Not thread-safe, but for set_cache_budget(), cache_budget(), cached_bytes() and result_bytes(),
/// and adjacency() and diffused_curvature() among themselves: callers serialise calls on one
/// detector (the server holds a lock per animation).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stsculpt/features/aggregation.h"
#include "stsculpt/features/feature_catalog.h"
#include "stsculpt/features/morphology.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/parallel.h"
#include "stsculpt/sequence/frame_store.h"

namespace stsculpt {

/// The parameters of `PUT /animations/{id}/detection`. Curvature is scale-free: in units of
/// 1 / L(M), with L(M) the diagonal of the bounding box of the whole input sequence, so the same
/// gamma serves sequences in metres and in normalised units.
///
/// Defaults (paper section 4.1, equations 2-3, and section 4.3, equation 5): beta = 10,
/// lambda = 1, gamma = 25 with the signed threshold, then a closing of order 4, and the
/// AggregationOptions defaults (connected: greedy's paths with split and merge links within
/// 0.001, weights (0.6, 0.2, 0.2), epsilon = 0.003). They were chosen on real splash, wake and
/// ocean simulations; what they select there is in core/README.md, "Detection defaults".
struct DetectionParameters {
    int beta = 10;  ///< diffusion iterations (equation 2), >= 0
    float lambda = 1.0f;  ///< diffusion factor, in (0, 1]
    float gamma = CurvatureThresholdOptions{}.gamma;  ///< threshold (equation 3), finite: 25
    CurvatureThresholdMode threshold_mode = CurvatureThresholdMode::signed_value;
    /// Applied in order after the threshold.
    std::vector<MorphologyStep> morphology{{MorphologyOp::close, 4}};
    AggregationOptions aggregation;

    friend bool operator==(const DetectionParameters&, const DetectionParameters&) = default;
};

/// \throw UsageError naming the first parameter out of range.
void validate(const DetectionParameters& parameters);

/// One paint stroke on one frame: a list of vertices, or every vertex within a sphere.
struct PaintStroke {
    PaintMode mode = PaintMode::add;
    std::vector<std::uint32_t> vertices;
    std::optional<Vec3f> center;  ///< when set, the sphere (center, radius) instead of `vertices`
    float radius = 0;
};

/// \brief The region R^t the detector gives one frame, from its diffused curvature: the threshold
///        (gamma, threshold mode), the morphology steps in order, then the paint strokes in order.
///        The detector computes every frame's region with it; so does edited_frame_attributes().
/// \pre diffused.size() == mesh.vertex_count() == adjacency.vertex_count().
/// \post result.size() == mesh.vertex_count(), values 0 or 1.
/// \throw UsageError when the sizes differ, a morphology order is negative, or a stroke names a
///        vertex out of range or an invalid sphere.
VertexMask detection_region(std::span<const float> diffused, const TriangleMesh& mesh, const VertexAdjacency& adjacency,
                            const DetectionParameters& parameters, std::span<const PaintStroke> strokes = {});

/// Counters of the work done, for tests and benchmarks of the incremental contract.
struct DetectorStats {
    std::uint64_t curvature_frames = 0;  ///< frames whose adjacency and raw curvature were computed
    std::uint64_t diffusion_frames = 0;
    std::uint64_t region_frames = 0;  ///< frames whose region, components and statistics were computed
    /// Of those, the frames whose region came from their region field (a gamma change on a frame
    /// whose adjacency the cache budget had released), without the adjacency.
    std::uint64_t field_region_frames = 0;
    std::uint64_t aggregations = 0;  ///< full aggregate() calls
    std::uint64_t relinks = 0;  ///< relink_frame() calls
    /// Frames whose cached pieces, released by the cache budget, were computed again.
    std::uint64_t refilled_frames = 0;
};

/// One frame's new region, handed out before the whole detection is done (DetectionSchedule).
struct DetectedFrame {
    std::size_t frame = 0;
    VertexMask region;  ///< R^t with the new parameters: what region() gives once detect() returns
    /// The frame's diffused curvature with the new parameters, or null when the frame needed no
    /// new region and the cache budget had released it.
    std::shared_ptr<const std::vector<float>> diffused;
};

/// The order of detect()'s per-frame pass, for an editor that shows a change at the playhead
/// first: the first frames are computed before the others, and on_first_frames hears of them
/// while the rest is computed.
struct DetectionSchedule {
    /// Frames to compute first, in this order (for example the playhead, then its neighbours
    /// nearest first). Repeats are ignored.
    std::vector<std::size_t> first_frames;
    /// Called once, on the thread that called detect(), when every first frame's region is
    /// computed and before the other frames are: one DetectedFrame per first frame, in order (the
    /// callee may keep them: they are its own). Not called when first_frames is empty or the run
    /// is cancelled before. What it throws ends the run as any error does.
    std::function<void(std::vector<DetectedFrame>)> on_first_frames;
};

/// What a click hit.
struct PickResult {
    std::optional<std::uint32_t> vertex;  ///< the picked vertex (for a ray: the hit triangle's nearest corner)
    std::optional<std::size_t> feature;  ///< index into features(), when the vertex is in one
};

class FeatureDetector {
public:
    /// \pre `frames` outlives the detector.
    explicit FeatureDetector(FrameStore& frames);
    ~FeatureDetector();
    FeatureDetector(const FeatureDetector&) = delete;
    FeatureDetector& operator=(const FeatureDetector&) = delete;

    /// Brings the result up to date with `parameters` and the frames' current revisions, doing
    /// only the work the change needs (see the file comment).
    /// Progress counts one step per frame, then one for aggregation: total frame_count() + 1.
    /// `schedule` orders the per-frame pass (the result does not depend on it).
    /// \throw UsageError (invalid parameters), NotFoundError (a first frame out of range), errors of
    ///        the frame readers, CancelledError; the previous result stays in place on any throw.
    void detect(const DetectionParameters& parameters, const ProgressControl& control = {},
                const DetectionSchedule& schedule = {});

    /// Adds a stroke to frame t and updates that frame and its links.
    /// \pre detect() has completed. \throw UsageError (bad stroke, no detection yet, or frame t
    ///        replaced since detection ran), NotFoundError; a refused stroke changes nothing.
    void paint(std::size_t frame, const PaintStroke& stroke);
    /// Removes frame t's strokes (or every frame's when frame is nullopt) and updates.
    void clear_paint(std::optional<std::size_t> frame = std::nullopt);
    /// Gives a detector that has not run yet the strokes of another one (its paint_strokes() of
    /// every frame, as they were when that one's last full aggregation ran), so that the next
    /// detect() computes every region with them, as that detection did: a saved session is made
    /// again by restore_paint, detect with the same parameters, then paint() of the strokes made
    /// after that detection, in order.
    /// \pre !has_result(). \throw UsageError when a detection ran already or `strokes` does not
    ///        hold one list per frame; a stroke naming a vertex out of range makes detect() throw.
    void restore_paint(std::vector<std::vector<PaintStroke>> strokes);

    /// The longest name set_feature_name() accepts, in bytes.
    static constexpr std::size_t max_feature_name_bytes = 200;
    /// Names the feature with this id (an empty name removes it). The name stays with the feature
    /// through later detections, paint and clear_paint while a new feature still matches it
    /// (most of its vertices in most of the old one's, and the other way round; frames whose
    /// geometry changed are not compared). \throw NotFoundError for an unknown id; UsageError for
    /// a name longer than max_feature_name_bytes.
    void set_feature_name(std::uint32_t id, std::string name);
    /// The name of features()[index], empty when it has none. \throw NotFoundError.
    const std::string& feature_name(std::size_t index) const;

    bool has_result() const;
    const DetectionParameters& parameters() const;
    /// L(M): the diagonal of the input sequence's bounding box.
    float characteristic_length() const;
    std::size_t frame_count() const;

    const Aggregation& aggregation() const;
    std::span<const SpaceTimeFeature> features() const;
    /// summaries()[i] describes features()[i] (summarize_features() with the defaults).
    std::span<const FeatureSummary> summaries() const;
    /// Index into features() of the feature with this id, or nullopt.
    std::optional<std::size_t> find_feature(std::uint32_t id) const;

    /// Per-frame results, valid until the next non-const call. \throw NotFoundError.
    ///
    /// The diffused curvature and the adjacency are cached pieces (see the file comment): each
    /// call hands out shares of them, computed again if the budget released them. These two
    /// may be called from several threads at once (copy reads adjacency from its workers).
    /// \throw also UsageError when the piece was released and the frame changed since detection
    ///        ran.
    std::shared_ptr<const std::vector<float>> diffused_curvature(std::size_t frame) const;  ///< scale-free, after beta steps
    VertexMask region(std::size_t frame) const;  ///< R^t, after morphology and painting (from the components)
    std::vector<std::int32_t> components(std::size_t frame) const;  ///< per vertex, -1 outside R^t
    /// The statistics of frame t's frame features, in component order (what aggregation read).
    std::span<const FrameFeatureStats> frame_features(std::size_t frame) const;
    /// The frame's vertex adjacency, as detection computed it (callers reuse it rather than
    /// building it again).
    std::shared_ptr<const VertexAdjacency> adjacency(std::size_t frame) const;
    /// Per vertex: the index into features() of the vertex's space-time feature, or -1.
    std::vector<std::int32_t> feature_labels(std::size_t frame) const;
    /// The paint strokes of frame t, in the order they were made (input vertex indices).
    /// \throw NotFoundError for a frame out of range.
    std::span<const PaintStroke> paint_strokes(std::size_t frame) const;
    /// Robust colour-map range of the diffused curvature over the whole sequence:
    /// curvature_color_range() of a sample of every frame's diffused_curvature() (each frame
    /// gives every k-th value, k the smallest stride that keeps at most
    /// ColorRangeOptions::max_samples / frame_count() of them: all of them when no
    /// frame has more than that), recomputed when beta, lambda or a frame's geometry change (not
    /// gamma, morphology or paint). \throw UsageError before any detection.
    CurvatureColorRange color_range() const;

    /// (frame, vertex) -> feature: O(1). \throw NotFoundError for a frame or vertex out of range.
    PickResult pick_vertex(std::size_t frame, std::uint32_t vertex) const;
    /// (frame, ray) -> nearest hit triangle -> its corner nearest to the hit -> pick_vertex.
    /// No hit gives an empty result. \throw NotFoundError; UsageError for a zero or non-finite ray
    ///        or a frame replaced since detection ran. The first ray pick of a frame builds its
    ///        box prefilter (one pass over the triangles); later ones reuse it.
    PickResult pick_ray(std::size_t frame, Vec3f origin, Vec3f direction);

    DetectorStats stats() const;

    /// The bytes the cached pieces of all frames may take (see the file comment); unlimited by
    /// default. The one call that may come from any thread, while another runs: a lower budget
    /// releases the least recently used frames' pieces at the next detect(), paint(), pick_ray(),
    /// adjacency() or diffused_curvature().
    void set_cache_budget(std::size_t bytes);
    std::size_t cache_budget() const;
    /// What the cached pieces take, and what the kept results take, as of the end of the last
    /// call; readable from any thread, while another call runs.
    std::size_t cached_bytes() const;
    std::size_t result_bytes() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

} // namespace stsculpt
