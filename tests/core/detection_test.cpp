// The feature extraction pipeline on synthetic sequences with known answers: a Gaussian bump that
// moves across a plane, then the incremental contract of detection.h checked by its work counters.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "stsculpt/error.h"
#include "stsculpt/features/detection.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

constexpr int grid_n = 41;
constexpr float grid_size = 2.0f;
constexpr float bump_height = 0.15f;
constexpr float bump_sigma = 0.12f;

// A bump centred at x = -0.5 + 0.2 t on an n x n grid: frame t of the moving-bump sequence.
TriangleMesh bump_frame(int t, float cx0 = -0.5f)
{
    const float cx = cx0 + 0.2f * float(t);
    return test::grid(grid_n, grid_size, [cx](float x, float y) {
        const float r2 = (x - cx) * (x - cx) + y * y;
        return bump_height * std::exp(-r2 / (2 * bump_sigma * bump_sigma));
    });
}

std::vector<TriangleMesh> moving_bump(int frames)
{
    std::vector<TriangleMesh> result;
    for (int t = 0; t < frames; ++t) result.push_back(bump_frame(t));
    return result;
}

// The grid vertex nearest to (x, y): grids are row-major, x fastest.
std::uint32_t grid_vertex(float x, float y)
{
    auto index = [](float c) { return int(std::lround((c + grid_size / 2) / grid_size * (grid_n - 1))); };
    return std::uint32_t(index(y) * grid_n + index(x));
}

DetectionParameters bump_parameters()
{
    // The bump's peak has mean-curvature 2h/sigma^2 ~ 20.8 per unit length, ~59 in units of
    // 1/L(M) with L = 2 sqrt(2) (plus the bump's height); the flat plane has 0. A threshold of 10 after
    // two diffusion steps keeps a disc around each peak and nothing of the plane.
    DetectionParameters p;
    p.beta = 2;
    p.gamma = 10.0f;
    return p;
}

} // namespace

TEST(Detection, MovingBumpIsOneFeatureOverAllFrames)
{
    FrameStore store("bump", moving_bump(6));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    ASSERT_EQ(detector.features().size(), 1u);
    const SpaceTimeFeature& f = detector.features()[0];
    EXPECT_EQ(f.start, 0u);
    EXPECT_EQ(f.end, 5u);
    for (int t = 0; t < 6; ++t) {
        const FrameFeatureStats& s = f.frames[std::size_t(t)];
        // The region's centre sits under the bump's peak (symmetric about it) and it is open.
        EXPECT_NEAR(s.center.x, -0.5f + 0.2f * float(t), 0.02f) << t;
        EXPECT_NEAR(s.center.y, 0.0f, 0.02f) << t;
        EXPECT_FALSE(s.closed);
        EXPECT_GT(s.vertex_count, 4u);
    }
    EXPECT_NEAR(detector.characteristic_length(), std::sqrt(8.0f + bump_height * bump_height), 1e-3f);
}

TEST(Detection, CurvatureIsScaleFree)
{
    // The same sequence in units 100 times larger selects exactly the same vertices.
    std::vector<TriangleMesh> big = moving_bump(3);
    for (auto& m : big)
        for (auto& p : m.positions) p = p * 100.0f;
    FrameStore small_store("small", moving_bump(3)), big_store("big", std::move(big));
    FeatureDetector small_detector(small_store), big_detector(big_store);
    small_detector.detect(bump_parameters());
    big_detector.detect(bump_parameters());
    for (std::size_t t = 0; t < 3; ++t) EXPECT_EQ(small_detector.region(t), big_detector.region(t)) << t;
}

TEST(Detection, PickByVertexAndByRay)
{
    FrameStore store("bump", moving_bump(4));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    ASSERT_EQ(detector.features().size(), 1u);

    const std::uint32_t peak = grid_vertex(-0.5f + 0.2f * 2, 0.0f);
    const PickResult at_peak = detector.pick_vertex(2, peak);
    ASSERT_TRUE(at_peak.feature.has_value());
    EXPECT_EQ(*at_peak.feature, 0u);

    const PickResult on_plane = detector.pick_vertex(2, grid_vertex(0.9f, 0.9f));
    EXPECT_EQ(on_plane.vertex, grid_vertex(0.9f, 0.9f));
    EXPECT_FALSE(on_plane.feature.has_value());

    // A ray straight down onto the peak of frame 2 hits the bump near the peak vertex.
    const PickResult ray = detector.pick_ray(2, {-0.1f, 0.0f, 5.0f}, {0, 0, -1});
    ASSERT_TRUE(ray.vertex.has_value());
    EXPECT_EQ(*ray.vertex, peak);
    EXPECT_EQ(ray.feature, at_peak.feature);
    // From below as well (liquid surfaces are picked from either side).
    EXPECT_EQ(detector.pick_ray(2, {-0.1f, 0.0f, -5.0f}, {0, 0, 1}).vertex, peak);
    // A ray that misses the plane.
    const PickResult miss = detector.pick_ray(2, {5.0f, 5.0f, 5.0f}, {0, 0, 1});
    EXPECT_FALSE(miss.vertex.has_value());
    EXPECT_FALSE(miss.feature.has_value());

    EXPECT_THROW(detector.pick_vertex(4, 0), NotFoundError);
    EXPECT_THROW(detector.pick_vertex(0, grid_n * grid_n), NotFoundError);
    EXPECT_THROW(detector.pick_ray(0, {0, 0, 1}, {0, 0, 0}), UsageError);
}

TEST(Detection, GammaChangeReusesCurvatureAndDiffusion)
{
    FrameStore store("bump", moving_bump(5));
    FeatureDetector detector(store);
    DetectionParameters p = bump_parameters();
    detector.detect(p);
    const DetectorStats first = detector.stats();
    EXPECT_EQ(first.curvature_frames, 5u);
    EXPECT_EQ(first.diffusion_frames, 5u);
    EXPECT_EQ(first.region_frames, 5u);
    EXPECT_EQ(first.aggregations, 1u);
    const std::size_t members_before = member_count(detector.region(0));

    p.gamma = 20.0f;
    detector.detect(p);
    const DetectorStats second = detector.stats();
    EXPECT_EQ(second.curvature_frames, 5u);
    EXPECT_EQ(second.diffusion_frames, 5u);
    EXPECT_EQ(second.region_frames, 10u);
    EXPECT_EQ(second.aggregations, 2u);
    EXPECT_LT(member_count(detector.region(0)), members_before);  // a higher threshold keeps less

    p.beta = 4;  // reuses the raw curvature
    detector.detect(p);
    const DetectorStats third = detector.stats();
    EXPECT_EQ(third.curvature_frames, 5u);
    EXPECT_EQ(third.diffusion_frames, 10u);

    detector.detect(p);  // nothing changed: nothing recomputed
    const DetectorStats fourth = detector.stats();
    EXPECT_EQ(fourth.region_frames, third.region_frames);
    EXPECT_EQ(fourth.aggregations, third.aggregations);

    p.aggregation.method = AggregationMethod::optimal;  // aggregation only
    detector.detect(p);
    const DetectorStats fifth = detector.stats();
    EXPECT_EQ(fifth.region_frames, third.region_frames);
    EXPECT_EQ(fifth.aggregations, third.aggregations + 1);
}

TEST(Detection, ReplacedFrameRecomputesOnlyThatFrame)
{
    FrameStore store("bump", moving_bump(5));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    store.replace_frame(3, test::flat_grid(grid_n, grid_size));  // the bump vanishes at frame 3
    detector.detect(bump_parameters());
    const DetectorStats s = detector.stats();
    EXPECT_EQ(s.curvature_frames, 6u);
    EXPECT_EQ(s.region_frames, 6u);
    // The track is cut: frames 0-2 and frame 4 are now separate features.
    ASSERT_EQ(detector.features().size(), 2u);
    EXPECT_EQ(detector.features()[0].start, 0u);
    EXPECT_EQ(detector.features()[0].end, 2u);
    EXPECT_EQ(detector.features()[1].start, 4u);
    EXPECT_EQ(detector.features()[1].end, 4u);
}

TEST(Detection, PaintingRecomputesOneFrameAndItsLinks)
{
    FrameStore store("bump", moving_bump(5));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    ASSERT_EQ(detector.features().size(), 1u);
    const DetectorStats before = detector.stats();

    // Removing every vertex of frame 2 within 0.5 of its peak cuts the track in two.
    detector.paint(2, {.mode = PaintMode::remove, .center = Vec3f{-0.1f, 0.0f, 0.0f}, .radius = 0.5f});
    const DetectorStats after = detector.stats();
    EXPECT_EQ(after.region_frames, before.region_frames + 1);
    EXPECT_EQ(after.relinks, before.relinks + 1);
    EXPECT_EQ(after.aggregations, before.aggregations);
    EXPECT_EQ(after.curvature_frames, before.curvature_frames);
    ASSERT_EQ(detector.features().size(), 2u);
    EXPECT_EQ(detector.features()[0].end, 1u);
    EXPECT_EQ(detector.features()[1].start, 3u);

    // Adding a far corner of frame 0 makes a new one-frame feature there.
    const std::uint32_t corner = grid_vertex(0.95f, 0.95f);
    detector.paint(0, {.mode = PaintMode::add, .vertices = {corner}});
    ASSERT_TRUE(detector.pick_vertex(0, corner).feature.has_value());
    EXPECT_EQ(detector.features().size(), 3u);

    // Strokes persist when the threshold moves, and go with clear_paint().
    DetectionParameters p = bump_parameters();
    p.gamma = 12.0f;
    detector.detect(p);
    EXPECT_TRUE(detector.pick_vertex(0, corner).feature.has_value());
    detector.clear_paint();
    EXPECT_FALSE(detector.pick_vertex(0, corner).feature.has_value());
    EXPECT_EQ(detector.features().size(), 1u);

    EXPECT_THROW(detector.paint(0, {.mode = PaintMode::add, .vertices = {grid_n * grid_n}}), UsageError);
    EXPECT_THROW(detector.paint(9, {.mode = PaintMode::add, .vertices = {0}}), NotFoundError);
    EXPECT_EQ(detector.features().size(), 1u);  // failed strokes changed nothing
}

TEST(Detection, CancelledRunKeepsThePreviousResult)
{
    FrameStore store("bump", moving_bump(4));
    FeatureDetector detector(store);
    std::atomic<bool> cancel{true};
    EXPECT_THROW(detector.detect(bump_parameters(), {.cancel = &cancel}), CancelledError);
    EXPECT_FALSE(detector.has_result());

    detector.detect(bump_parameters());
    DetectionParameters p = bump_parameters();
    p.gamma = 1000.0f;
    EXPECT_THROW(detector.detect(p, {.cancel = &cancel}), CancelledError);
    EXPECT_EQ(detector.parameters().gamma, bump_parameters().gamma);
    EXPECT_EQ(detector.features().size(), 1u);
}

TEST(Detection, ProgressReachesTheEnd)
{
    FrameStore store("bump", moving_bump(4));
    FeatureDetector detector(store);
    std::size_t last_done = 0, last_total = 0, calls = 0;
    detector.detect(bump_parameters(), {.on_progress = [&](std::size_t d, std::size_t t) {
                                            EXPECT_GE(d, last_done);
                                            last_done = d;
                                            last_total = t;
                                            ++calls;
                                        }});
    EXPECT_GT(calls, 1u);
    EXPECT_EQ(last_total, 5u);  // one step per frame, then one for aggregation (detection.h)
    EXPECT_EQ(last_done, last_total);
}

TEST(Detection, ScheduledFirstFramesAreHandedOutBeforeTheOthersWithTheirNewRegions)
{
    FrameStore store("bump", moving_bump(8));
    FeatureDetector detector(store);
    DetectionParameters p = bump_parameters();
    detector.detect(p);
    const std::size_t members_before = member_count(detector.region(5));

    // A gamma change, the playhead on frame 5: frames 5, 4 and 6 first (5 again is a repeat).
    p.gamma = 20.0f;
    std::size_t steps = 0, steps_at_callback = 0, callbacks = 0;
    std::vector<DetectedFrame> handed;
    detector.detect(p, {.on_progress = [&](std::size_t, std::size_t) { ++steps; }, .threads = 1},
                    {.first_frames = {5, 4, 6, 5}, .on_first_frames = [&](std::span<const DetectedFrame> f) {
                         steps_at_callback = steps;
                         ++callbacks;
                         handed.assign(f.begin(), f.end());
                     }});
    EXPECT_EQ(callbacks, 1u);
    EXPECT_EQ(steps_at_callback, 3u) << "the other frames ran before the first ones were handed out";
    EXPECT_EQ(steps, 9u);
    ASSERT_EQ(handed.size(), 3u);
    EXPECT_EQ(handed[0].frame, 5u);
    EXPECT_EQ(handed[1].frame, 4u);
    EXPECT_EQ(handed[2].frame, 6u);

    // What was handed out is the new detection's, and the order changed nothing: a detector that
    // ran the same parameters in plain order gives the same regions, components and features.
    FeatureDetector plain(store);
    plain.detect(p);
    for (const DetectedFrame& f : handed) {
        EXPECT_TRUE(f.region == plain.region(f.frame)) << "frame " << f.frame;
        ASSERT_TRUE(f.diffused);
        EXPECT_TRUE(*f.diffused == *plain.diffused_curvature(f.frame)) << "frame " << f.frame;
    }
    EXPECT_LT(member_count(handed[0].region), members_before);  // the higher threshold, already
    for (std::size_t t = 0; t < store.frame_count(); ++t) EXPECT_TRUE(detector.components(t) == plain.components(t)) << t;
    ASSERT_EQ(detector.features().size(), plain.features().size());
    for (std::size_t i = 0; i < plain.features().size(); ++i) {
        EXPECT_EQ(detector.features()[i].start, plain.features()[i].start);
        EXPECT_EQ(detector.features()[i].end, plain.features()[i].end);
    }

    // Nothing to recompute: the first frames are still handed out, with the regions in force.
    handed.clear();
    const DetectorStats before = detector.stats();
    detector.detect(p, {}, {.first_frames = {7}, .on_first_frames = [&](std::span<const DetectedFrame> f) { handed.assign(f.begin(), f.end()); }});
    EXPECT_EQ(detector.stats().region_frames, before.region_frames);
    ASSERT_EQ(handed.size(), 1u);
    EXPECT_TRUE(handed[0].region == detector.region(7));

    // A first frame out of range is refused before any work; the result stays.
    p.gamma = 30.0f;
    EXPECT_THROW(detector.detect(p, {}, {.first_frames = {8}}), NotFoundError);
    EXPECT_EQ(detector.parameters().gamma, 20.0f);
    EXPECT_EQ(detector.stats().region_frames, before.region_frames);
}

TEST(Detection, CancelledMidRunKeepsThePreviousResult)
{
    FrameStore store("bump", moving_bump(4));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    const std::vector<float> diffused_before = *detector.diffused_curvature(0);
    const std::uint32_t id_before = detector.features()[0].id;
    const DetectorStats before = detector.stats();

    // A beta change re-diffuses every frame; one worker, cancelled as the first frame finishes.
    DetectionParameters p = bump_parameters();
    p.beta = 6;
    std::atomic<bool> cancel{false};
    std::size_t progress_calls = 0;
    EXPECT_THROW(detector.detect(p, {.on_progress = [&](std::size_t, std::size_t) {
                                         ++progress_calls;
                                         cancel = true;
                                     },
                                     .cancel = &cancel,
                                     .threads = 1}),
                 CancelledError);
    EXPECT_EQ(progress_calls, 1u);
    const DetectorStats after = detector.stats();
    EXPECT_GE(after.diffusion_frames - before.diffusion_frames, 1u);
    EXPECT_LT(after.diffusion_frames - before.diffusion_frames, 4u) << "the run went on after the cancel";
    EXPECT_EQ(after.aggregations, before.aggregations);

    // The previous result, whole: parameters, curvature, features.
    EXPECT_EQ(detector.parameters().beta, bump_parameters().beta);
    EXPECT_TRUE(*detector.diffused_curvature(0) == diffused_before);
    ASSERT_EQ(detector.features().size(), 1u);
    EXPECT_EQ(detector.features()[0].id, id_before);
    EXPECT_EQ(detector.features()[0].end, 3u);

    // And the next run does the whole change.
    detector.detect(p);
    EXPECT_EQ(detector.parameters().beta, 6);
    EXPECT_FALSE(*detector.diffused_curvature(0) == diffused_before);
}

TEST(Detection, ColorRangeIsThePercentilesOfEveryFrame)
{
    // Frames with different bumps, so that the range of all frames differs from any one frame's.
    std::vector<TriangleMesh> frames;
    for (int t = 0; t < 4; ++t)
        frames.push_back(test::grid(grid_n, grid_size, [t](float x, float y) {
            const float h = 0.05f * float(t + 1);
            return h * std::exp(-(x * x + y * y) / (2 * bump_sigma * bump_sigma)) -
                   0.5f * h * std::exp(-((x - 0.5f) * (x - 0.5f) + y * y) / (2 * bump_sigma * bump_sigma));
        }));
    FrameStore store("bumps", std::move(frames));
    FeatureDetector detector(store);
    DetectionParameters p = bump_parameters();
    detector.detect(p);

    auto expected = [&] {
        std::vector<std::vector<float>> all;
        for (std::size_t t = 0; t < 4; ++t)
            all.push_back(*detector.diffused_curvature(t));
        return curvature_color_range(std::span<const std::vector<float>>(all));
    };
    auto expect_range = [&](const CurvatureColorRange& want) {
        const CurvatureColorRange got = detector.color_range();
        EXPECT_EQ(got.signed_values.low, want.signed_values.low);
        EXPECT_EQ(got.signed_values.high, want.signed_values.high);
        EXPECT_EQ(got.magnitude.low, want.magnitude.low);
        EXPECT_EQ(got.magnitude.high, want.magnitude.high);
        EXPECT_EQ(got.sample_count, want.sample_count);
    };
    const CurvatureColorRange first = expected();
    EXPECT_EQ(first.sample_count, 4u * grid_n * grid_n);
    EXPECT_LT(first.signed_values.low, 0.0f);  // the dents
    EXPECT_GT(first.signed_values.high, 0.0f);  // the bumps
    const CurvatureColorRange last_frame = curvature_color_range(*detector.diffused_curvature(3));
    EXPECT_LT(first.signed_values.high, last_frame.signed_values.high) << "the range is not the last frame's";
    expect_range(first);

    // More diffusion flattens the values: the range follows; a gamma change keeps it.
    p.beta = 8;
    detector.detect(p);
    const CurvatureColorRange smoother = expected();
    EXPECT_LT(smoother.signed_values.high, first.signed_values.high);
    expect_range(smoother);
    p.gamma = 5;
    detector.detect(p);
    expect_range(smoother);
}

TEST(Detection, PaintingAReplacedFrameIsRefusedUntilDetectionRuns)
{
    FrameStore store("bump", moving_bump(3));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    const std::size_t features = detector.features().size();
    const VertexMask region = detector.region(1);
    // Same vertex count, other geometry: the stale adjacency and curvature would fit silently.
    store.replace_frame(1, bump_frame(1, 0.3f));
    const std::uint32_t v = grid_vertex(0.5f, 0.0f);
    EXPECT_THROW(detector.paint(1, {.mode = PaintMode::add, .vertices = {v}}), UsageError);
    EXPECT_THROW(detector.pick_ray(1, {0, 0, 5}, {0, 0, -1}), UsageError);
    EXPECT_TRUE(detector.paint_strokes(1).empty()) << "a refused stroke is not kept";
    EXPECT_EQ(detector.region(1), region);
    EXPECT_EQ(detector.features().size(), features);

    detector.detect(bump_parameters());
    detector.paint(1, {.mode = PaintMode::add, .vertices = {grid_vertex(0.9f, 0.9f)}});
    EXPECT_TRUE(detector.region(1)[grid_vertex(0.9f, 0.9f)]);
}

TEST(Detection, InvalidParametersAreRefused)
{
    FrameStore store("bump", moving_bump(2));
    FeatureDetector detector(store);
    DetectionParameters p;
    p.beta = -1;
    EXPECT_THROW(detector.detect(p), UsageError);
    p = {};
    p.lambda = 0;
    EXPECT_THROW(detector.detect(p), UsageError);
    p = {};
    p.gamma = NAN;
    EXPECT_THROW(detector.detect(p), UsageError);
    p = {};
    p.aggregation.epsilon = -1;
    EXPECT_THROW(detector.detect(p), UsageError);
    EXPECT_FALSE(detector.has_result());
    EXPECT_THROW(detector.pick_vertex(0, 0), UsageError);  // no result yet
}

TEST(Detection, FeatureLabelsMatchPicks)
{
    FrameStore store("bump", moving_bump(3));
    FeatureDetector detector(store);
    detector.detect(bump_parameters());
    for (std::size_t t = 0; t < 3; ++t) {
        const std::vector<std::int32_t> labels = detector.feature_labels(t);
        const VertexMask& region = detector.region(t);
        for (std::uint32_t v = 0; v < labels.size(); ++v) {
            const PickResult pick = detector.pick_vertex(t, v);
            EXPECT_EQ(labels[v] >= 0, pick.feature.has_value());
            if (!region[v]) {
                EXPECT_EQ(labels[v], -1);
            }
        }
    }
}

namespace {

/// Everything a client can read of a detection: features (ids and spans) and per-frame labels.
void expect_same_detection(const FeatureDetector& a, const FeatureDetector& b)
{
    ASSERT_EQ(a.features().size(), b.features().size());
    for (std::size_t i = 0; i < a.features().size(); ++i) {
        EXPECT_EQ(a.features()[i].id, b.features()[i].id) << i;
        EXPECT_EQ(a.features()[i].start, b.features()[i].start) << i;
        EXPECT_EQ(a.features()[i].end, b.features()[i].end) << i;
    }
    for (std::size_t t = 0; t < a.frame_count(); ++t) {
        EXPECT_EQ(a.feature_labels(t), b.feature_labels(t)) << t;
        EXPECT_TRUE(a.region(t) == b.region(t)) << t;
    }
}

} // namespace

TEST(DetectionRestore, RestoredStrokesThenTheSameDetectionThenTheLaterStrokesGiveTheSameResult)
{
    FrameStore store("bump", moving_bump(5));
    FeatureDetector original(store);
    original.detect(bump_parameters());
    // A stroke before the last full detection, then that detection, then a stroke after it (a
    // relink, which a full aggregation need not reproduce: why the order is kept).
    const PaintStroke cut_track{.mode = PaintMode::remove, .center = Vec3f{-0.1f, 0.0f, 0.0f}, .radius = 0.5f};
    original.paint(2, cut_track);
    DetectionParameters p = bump_parameters();
    p.gamma = 12.0f;
    const std::uint64_t aggregations = original.stats().aggregations;
    original.detect(p);
    ASSERT_GT(original.stats().aggregations, aggregations);
    std::vector<std::vector<PaintStroke>> at_detection;
    for (std::size_t t = 0; t < original.frame_count(); ++t) {
        const auto strokes = original.paint_strokes(t);
        at_detection.emplace_back(strokes.begin(), strokes.end());
    }
    const PaintStroke corner{.mode = PaintMode::add, .vertices = {grid_vertex(0.95f, 0.95f)}};
    original.paint(0, corner);

    FeatureDetector restored(store);
    restored.restore_paint(at_detection);
    restored.detect(p);
    restored.paint(0, corner);
    expect_same_detection(original, restored);
    EXPECT_EQ(restored.paint_strokes(2).size(), 1u);
    EXPECT_THROW(restored.restore_paint(at_detection), UsageError);  // only before a detection
    FeatureDetector wrong_length(store);
    EXPECT_THROW(wrong_length.restore_paint({{}, {}}), UsageError);
}
