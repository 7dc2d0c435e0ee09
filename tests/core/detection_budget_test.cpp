// The detector's cache budget (detection.h, "Memory"): with room for about two frames' cached
// pieces, every answer equals an unlimited detector's, through gamma, beta and paint changes, and
// the cached bytes never pass the budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "stsculpt/features/detection.h"
#include "stsculpt/features/segmentation.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

// Eight frames of two bumps of different heights moving across a 41 x 41 grid: several features,
// and a colour range that no single frame gives.
std::vector<TriangleMesh> two_bumps(int frames)
{
    std::vector<TriangleMesh> result;
    for (int t = 0; t < frames; ++t)
        result.push_back(test::grid(41, 2.0f, [t](float x, float y) {
            auto bump = [](float dx, float dy, float h) { return h * std::exp(-(dx * dx + dy * dy) / (2 * 0.12f * 0.12f)); };
            return bump(x + 0.5f - 0.15f * float(t), y - 0.4f, 0.15f) + bump(x - 0.4f, y + 0.5f - 0.1f * float(t), 0.1f + 0.01f * float(t));
        }));
    return result;
}

// As detection_test.cpp's bump parameters: beta 2, gamma 10 keep a disc around each peak.
const DetectionParameters& parameters()
{
    static const DetectionParameters p = [] {
        DetectionParameters q;
        q.beta = 2;
        q.gamma = 10.0f;
        return q;
    }();
    return p;
}

// `frame_bytes`: what one frame's cached pieces take; a frame being read keeps them even when the
// budget is smaller.
void expect_same_answers(FeatureDetector& small, FeatureDetector& big, FrameStore& frames, std::size_t frame_bytes = 0)
{
    const std::size_t bound = std::max(small.cache_budget(), frame_bytes);
    ASSERT_EQ(small.frame_count(), big.frame_count());
    ASSERT_EQ(small.features().size(), big.features().size());
    for (std::size_t f = 0; f < big.features().size(); ++f) {
        EXPECT_EQ(small.features()[f].start, big.features()[f].start) << f;
        EXPECT_EQ(small.features()[f].end, big.features()[f].end) << f;
    }
    for (std::size_t t = 0; t < big.frame_count(); ++t) {
        EXPECT_EQ(small.region(t), big.region(t)) << t;
        // The region the components hold is the one the threshold, morphology and paint give.
        EXPECT_EQ(small.region(t), detection_region(*big.diffused_curvature(t), *frames.frame(t)->mesh, *big.adjacency(t),
                                                    big.parameters(), big.paint_strokes(t)))
            << t;
        EXPECT_TRUE(std::ranges::equal(small.components(t), big.components(t))) << t;
        EXPECT_EQ(small.feature_labels(t), big.feature_labels(t)) << t;
        // Computed again when released: the same values, bit for bit.
        EXPECT_EQ(*small.diffused_curvature(t), *big.diffused_curvature(t)) << t;
        EXPECT_LE(small.cached_bytes(), bound) << t;
        const std::shared_ptr<const VertexAdjacency> a = small.adjacency(t), b = big.adjacency(t);
        EXPECT_EQ(a->offsets, b->offsets) << t;
        EXPECT_EQ(a->neighbors, b->neighbors) << t;
        EXPECT_LE(small.cached_bytes(), bound) << t;
    }
    const CurvatureColorRange x = small.color_range(), y = big.color_range();
    EXPECT_EQ(x.signed_values.low, y.signed_values.low);
    EXPECT_EQ(x.signed_values.high, y.signed_values.high);
    EXPECT_EQ(x.magnitude.high, y.magnitude.high);
}

} // namespace

TEST(DetectionBudget, AnswersEqualAnUnlimitedDetectorsWithinTheBudget)
{
    FrameStore small_store("bumps", two_bumps(8)), big_store("bumps", two_bumps(8));
    FeatureDetector small(small_store), big(big_store);
    DetectionParameters p = parameters();
    big.detect(p);
    // One frame's cached pieces, measured on the unlimited detector; room for two and a half.
    const std::size_t per_frame = big.cached_bytes() / 8;
    ASSERT_GT(per_frame, 41u * 41u * 30u) << "adjacency, wall band, raw and diffused curvature: about 40 bytes per vertex";
    small.set_cache_budget(per_frame * 5 / 2);
    small.detect(p);
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
    EXPECT_GT(small.cached_bytes(), 0u);
    EXPECT_EQ(small.stats().refilled_frames, 0u) << "a first detection computes every piece once";
    ASSERT_GT(big.features().size(), 1u);
    EXPECT_EQ(small.result_bytes(), big.result_bytes());
    expect_same_answers(small, big, big_store);
    EXPECT_GT(small.stats().refilled_frames, 0u) << "reading every frame's curvature computes released pieces again";

    // A gamma change recomputes regions from diffused curvature that was released.
    p.gamma = 14.0f;
    big.detect(p);
    const std::uint64_t refilled = small.stats().refilled_frames;
    small.detect(p);
    EXPECT_GT(small.stats().refilled_frames, refilled);
    EXPECT_EQ(small.stats().curvature_frames, 8u) << "no frame is new: refills are counted apart";
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
    expect_same_answers(small, big, big_store);

    // A beta change diffuses again, from raw curvature computed again where it was released.
    p.beta = 4;
    big.detect(p);
    small.detect(p);
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
    expect_same_answers(small, big, big_store);

    // Paint on a frame whose pieces were released, and a ray pick.
    const PaintStroke stroke{.mode = PaintMode::add, .vertices = {0, 1, 2, 41, 42}};
    big.paint(0, stroke);
    small.paint(0, stroke);
    expect_same_answers(small, big, big_store);
    const Vec3f origin{-0.5f, 0.4f, 2.0f}, down{0, 0, -1};
    EXPECT_EQ(small.pick_ray(1, origin, down).vertex, big.pick_ray(1, origin, down).vertex);
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
}

TEST(DetectionBudget, ABudgetOfZeroKeepsOnlyTheResults)
{
    FrameStore small_store("bumps", two_bumps(4)), big_store("bumps", two_bumps(4));
    FeatureDetector small(small_store), big(big_store);
    small.set_cache_budget(0);
    small.detect(parameters());
    big.detect(parameters());
    EXPECT_EQ(small.cached_bytes(), 0u);
    // Per frame, the component labels (which hold the region): a bit per vertex, a 4-byte count
    // per 64 vertices and 2 bytes per member with so few components; and the colour sample, here
    // every value, 4 bytes per vertex.
    constexpr std::size_t vertices = 41 * 41, words = (vertices + 63) / 64;
    std::size_t expected = 0;
    for (std::size_t t = 0; t < 4; ++t) {
        const VertexMask region = small.region(t);
        const auto members = static_cast<std::size_t>(std::count(region.begin(), region.end(), 1));
        EXPECT_GT(members, 0u) << t;
        EXPECT_LT(members, vertices / 4) << t;
        expected += words * (8 + 4) + 2 * members + 4 * vertices;
    }
    EXPECT_GE(small.result_bytes(), expected);
    EXPECT_LE(small.result_bytes(), expected + 4 * 64);
    // What the compact form gives back is what segmentation computes from the region (the bumps
    // are far from the walls, whose band would split a component).
    for (std::size_t t = 0; t < 4; ++t) {
        const auto mesh = big_store.frame(t)->mesh;
        const auto adjacency = big.adjacency(t);
        const VertexMask region = detection_region(*big.diffused_curvature(t), *mesh, *adjacency, parameters());
        EXPECT_EQ(small.components(t), connected_components(region, *adjacency).labels) << t;
    }
    expect_same_answers(small, big, big_store, big.cached_bytes() / 4);

    // Lowering the budget of a detector that kept everything releases all but the frame read next.
    const std::size_t frame_bytes = big.cached_bytes() / 4;
    big.set_cache_budget(0);
    EXPECT_EQ(big.cached_bytes(), 4 * frame_bytes) << "applied at the next call";
    (void)big.diffused_curvature(2);
    EXPECT_EQ(big.cached_bytes(), frame_bytes);
}

TEST(DetectionBudget, TheGeometryPiecesGoFirstSoAGammaChangeNeedsNoAdjacency)
{
    // Room for every frame's gamma pieces (diffused curvature and region field, 4 bytes per vertex
    // each, and the wall band, 1) and less than one frame's pieces (about 40 bytes per vertex).
    constexpr std::size_t frames = 3, vertices = 41 * 41, gamma_bytes = frames * vertices * (4 + 4 + 1);
    FrameStore small_store("bumps", two_bumps(frames)), big_store("bumps", two_bumps(frames));
    FeatureDetector small(small_store), big(big_store);
    small.set_cache_budget(gamma_bytes + 1000);
    small.detect(parameters());
    big.detect(parameters());
    EXPECT_EQ(small.cached_bytes(), gamma_bytes) << "each frame keeps its gamma pieces and nothing else";
    std::vector<std::shared_ptr<const std::vector<float>>> before;
    for (std::size_t t = 0; t < frames; ++t) before.push_back(small.diffused_curvature(t));
    EXPECT_EQ(small.cached_bytes(), gamma_bytes) << "reading the curvature computes nothing";

    // A gamma change thresholds the kept region fields: nothing is made from the geometry again,
    // and every region equals the unlimited detector's, which thresholds and closes.
    DetectionParameters p = parameters();
    for (const float gamma : {12.0f, 6.0f, 18.0f}) {
        p.gamma = gamma;
        const DetectorStats stats = small.stats();
        small.detect(p);
        big.detect(p);
        EXPECT_EQ(small.stats().refilled_frames, stats.refilled_frames) << gamma;
        EXPECT_EQ(small.stats().field_region_frames - stats.field_region_frames, frames) << gamma;
        EXPECT_EQ(big.stats().field_region_frames, 0u) << "without a budget the adjacency stays, and no field is made";
        EXPECT_EQ(small.cached_bytes(), gamma_bytes) << gamma;
        for (std::size_t t = 0; t < frames; ++t) {
            EXPECT_EQ(small.diffused_curvature(t).get(), before[t].get()) << t;
            EXPECT_EQ(small.region(t), big.region(t)) << gamma << " " << t;
            EXPECT_TRUE(std::ranges::equal(small.components(t), big.components(t))) << gamma << " " << t;
        }
        ASSERT_EQ(small.features().size(), big.features().size()) << gamma;
    }
    // A threshold mode change needs a new field: the adjacency comes again for every frame, and
    // the fields made then serve the next gamma change.
    p.threshold_mode = CurvatureThresholdMode::magnitude;
    DetectorStats stats = small.stats();
    small.detect(p);
    big.detect(p);
    EXPECT_EQ(small.stats().refilled_frames - stats.refilled_frames, frames);
    EXPECT_EQ(small.cached_bytes(), gamma_bytes);
    p.gamma = 9.0f;
    stats = small.stats();
    small.detect(p);
    big.detect(p);
    EXPECT_EQ(small.stats().field_region_frames - stats.field_region_frames, frames);
    // Everything else as the unlimited detector's; a frame being read keeps all of its pieces,
    // past the budget.
    const std::size_t frame_bytes = big.cached_bytes() / frames + vertices * 4;
    expect_same_answers(small, big, big_store, gamma_bytes + frame_bytes);

    // A beta change needs the raw curvature, released with the geometry: computed again, right.
    p.beta = 3;
    small.detect(p);
    big.detect(p);
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
    expect_same_answers(small, big, big_store, gamma_bytes + frame_bytes);
}

TEST(DetectionBudget, WithoutRoomForTheRegionFieldAGammaChangeMakesTheAdjacencyAgain)
{
    // Room for every frame's diffused curvature and wall band (5 bytes per vertex), not for the
    // region fields besides: the first frames' fields would crowd out the last ones' curvature.
    constexpr std::size_t frames = 6, vertices = 41 * 41, kept_bytes = frames * vertices * (4 + 1);
    FrameStore small_store("bumps", two_bumps(frames)), big_store("bumps", two_bumps(frames));
    FeatureDetector small(small_store), big(big_store);
    small.set_cache_budget(kept_bytes + 1000);
    small.detect(parameters());
    big.detect(parameters());
    EXPECT_EQ(small.cached_bytes(), kept_bytes) << "each frame keeps its diffused curvature and wall band";
    DetectionParameters p = parameters();
    p.gamma = 12.0f;
    const DetectorStats stats = small.stats();
    small.detect(p);
    big.detect(p);
    EXPECT_EQ(small.stats().refilled_frames - stats.refilled_frames, frames);
    EXPECT_EQ(small.stats().field_region_frames, stats.field_region_frames);
    EXPECT_EQ(small.cached_bytes(), kept_bytes);
    expect_same_answers(small, big, big_store, kept_bytes + big.cached_bytes() / frames + vertices * 4);
}

TEST(DetectionBudget, ThreadsReadingReleasedPiecesAtOnceGetTheRightOnes)
{
    // As copy's workers do: several threads ask for different frames' adjacency and curvature
    // while the budget, room for one and a half frames, releases what the others read.
    FrameStore small_store("bumps", two_bumps(8)), big_store("bumps", two_bumps(8));
    FeatureDetector small(small_store), big(big_store);
    big.detect(parameters());
    small.set_cache_budget(big.cached_bytes() / 8 * 3 / 2);
    small.detect(parameters());
    std::vector<std::thread> threads;
    std::vector<int> wrong(4, 0);
    for (int k = 0; k < 4; ++k)
        threads.emplace_back([&, k] {
            for (int round = 0; round < 5; ++round)
                for (std::size_t i = 0; i < 8; ++i) {
                    const std::size_t t = (i * 3 + std::size_t(k)) % 8;
                    const std::shared_ptr<const VertexAdjacency> a = small.adjacency(t);
                    const std::shared_ptr<const std::vector<float>> d = small.diffused_curvature(t);
                    wrong[std::size_t(k)] += a->neighbors != big.adjacency(t)->neighbors || *d != *big.diffused_curvature(t);
                }
        });
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(wrong, std::vector<int>(4, 0));
    EXPECT_GT(small.stats().refilled_frames, 8u);
    EXPECT_LE(small.cached_bytes(), small.cache_budget());
}

TEST(DetectionBudget, AFrameWithMoreComponentsThanTwoBytesNumberKeepsThemAll)
{
    // 70000 separate triangles painted into the region: 70000 components, past the 65535 that
    // two-byte labels hold. Components are numbered by their lowest vertex, so triangle i is i.
    constexpr std::uint32_t triangles = 70000;
    TriangleMesh mesh;
    for (std::uint32_t i = 0; i < triangles; ++i) {
        const float x = float(i % 280), y = float(i / 280);
        mesh.positions.insert(mesh.positions.end(), {{x, y, 0}, {x + 0.5f, y, 0}, {x, y + 0.5f, 0}});
        mesh.triangles.push_back({3 * i, 3 * i + 1, 3 * i + 2});
    }
    FrameStore store("triangles", std::vector<TriangleMesh>{mesh});
    FeatureDetector detector(store);
    DetectionParameters p = parameters();
    p.morphology.clear();
    detector.detect(p);
    detector.paint(0, {.mode = PaintMode::add, .center = Vec3f{140, 125, 0}, .radius = 1000});

    const std::vector<std::int32_t> labels = detector.components(0);
    ASSERT_EQ(labels.size(), 3u * triangles);
    for (std::uint32_t v = 0; v < labels.size(); ++v) ASSERT_EQ(labels[v], std::int32_t(v / 3)) << "vertex " << v;
    EXPECT_GE(detector.result_bytes(), 4u * 3 * triangles) << "four bytes per vertex";
    const VertexMask region = detector.region(0);
    EXPECT_EQ(std::count(region.begin(), region.end(), 1), std::ptrdiff_t(3 * triangles));
    // A pick past the 65536th component reads its label from the 32-bit list: the last
    // triangle's corners are one feature, and not the first triangle's.
    const PickResult last = detector.pick_vertex(0, 3 * triangles - 1), first = detector.pick_vertex(0, 0);
    ASSERT_TRUE(last.feature.has_value());
    ASSERT_TRUE(first.feature.has_value());
    EXPECT_EQ(detector.pick_vertex(0, 3 * triangles - 3).feature, last.feature);
    EXPECT_NE(*last.feature, *first.feature);
    EXPECT_EQ(detector.feature_labels(0)[3 * triangles - 1], std::int32_t(*last.feature));
}
