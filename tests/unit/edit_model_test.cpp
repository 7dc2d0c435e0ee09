// The edit model on analytic sequences: pastes in space and time against the representation's
// own insertion, retiming, fades, keyframes, overlapping pastes, cuts, undo and redo, the cache.
#include <gtest/gtest.h>

#include <cmath>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"
#include "stsculpt/representation/representation.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

constexpr float h = 0.2f, sigma = 0.12f;
constexpr int n = 81;
constexpr float size = 2.0f;
constexpr float spacing = size / float(n - 1);

/// A bump of height h (1 + 0.25 k) at x = -0.3 + 0.05 k: clip frame k of a growing, moving bump.
TriangleMesh bump_frame(int k)
{
    const float cx = -0.3f + 0.05f * float(k), height = h * (1 + 0.25f * float(k));
    return test::grid(n, size, [&](float x, float y) {
        return height * std::exp(-((x - cx) * (x - cx) + y * y) / (2 * sigma * sigma));
    });
}

/// A clip of `frames` frames of the bump, represented from a disc of radius 3.5 sigma around each peak.
std::shared_ptr<const Clip> bump_clip(int frames)
{
    auto clip = std::make_shared<Clip>();
    clip->name = "bump";
    clip->source_characteristic_length = 2.83f;
    ClipFeature feature{7, 0, std::uint32_t(frames - 1), {}};
    auto raster = cpu_rasterizer();
    for (int k = 0; k < frames; ++k) {
        const TriangleMesh m = bump_frame(k);
        const float cx = -0.3f + 0.05f * float(k);
        std::vector<std::int32_t> labels(m.vertex_count(), -1);
        for (std::size_t v = 0; v < m.vertex_count(); ++v)
            if (std::hypot(m.positions[v].x - cx, m.positions[v].y) <= 3.5f * sigma) labels[v] = 0;
        FrameFeatureStats stats;
        stats.center = {cx, 0, 0};
        feature.frames.push_back(represent_frame_feature(m, vertex_adjacency(m), labels, 0, stats, std::uint32_t(k), *raster, 2.83f));
    }
    clip->features.push_back(std::move(feature));
    return clip;
}

std::vector<TriangleMesh> flat_sequence(int frames)
{
    return std::vector<TriangleMesh>(std::size_t(frames), test::flat_grid(n, size));
}

PasteEdit paste_of(std::shared_ptr<const Clip> clip, PasteParameters p = {})
{
    return PasteEdit{{std::move(clip), "bump.stsclip", 0}, std::move(p)};
}

/// What inserting one clip frame alone into a flat frame does (the representation's insertion).
TriangleMesh inserted_alone(const ClipFrame& frame, const Placement& placement, float weight = 1)
{
    InsertionTarget target(test::flat_grid(n, size));
    insert_clip_frame(target, frame, placement, weight);
    return target.mesh();
}

/// Bit-identical positions, without printing whole meshes on failure.
bool same_positions(const TriangleMesh& a, const TriangleMesh& b) { return a.positions == b.positions; }

float max_difference(const TriangleMesh& a, const TriangleMesh& b)
{
    EXPECT_EQ(a.vertex_count(), b.vertex_count());
    float worst = 0;
    for (std::size_t v = 0; v < std::min(a.vertex_count(), b.vertex_count()); ++v)
        worst = std::max(worst, distance(a.positions[v], b.positions[v]));
    return worst;
}

/// Height-weighted centre of what was raised above the flat plane.
Vec3f raised_centre(const TriangleMesh& m)
{
    Vec3f sum{};
    float weight = 0;
    for (const Vec3f& p : m.positions)
        if (p.z > 1e-4f) {
            sum += p * p.z;
            weight += p.z;
        }
    return sum / weight;
}

} // namespace

TEST(EditModel, IdentityPasteEqualsTheInsertion)
{
    const auto clip = bump_clip(3);
    FrameStore store("plane", flat_sequence(4));
    EditModel model(store);
    PasteParameters p;
    p.position = clip->anchor();
    model.add(paste_of(clip, p));
    for (std::size_t t = 0; t < 3; ++t)
        EXPECT_TRUE(same_positions(*model.frame(t), inserted_alone(clip->features[0].frames[t], {}))) << t;
    EXPECT_TRUE(same_positions(*model.frame(3), test::flat_grid(n, size)));  // the clip has ended
    EXPECT_GT(max_difference(*model.frame(1), test::flat_grid(n, size)), 0.1f);
}

TEST(EditModel, TranslationMovesTheDisplacedRegionByTheOffset)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(1));
    EditModel model(store);
    PasteParameters p;
    p.position = clip->anchor();
    model.add(paste_of(clip, p));
    const TriangleMesh here = *model.frame(0);
    const int di = 6, dj = -4;  // a whole number of grid cells
    p.position = clip->anchor() + Vec3f{di * spacing, dj * spacing, 0};
    model.replace(0, paste_of(clip, p));
    const TriangleMesh there = *model.frame(0);
    std::size_t raised = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const float z = here.positions[std::size_t(j * n + i)].z;
            if (z <= 1e-6f) continue;
            ++raised;
            ASSERT_TRUE(i + di < n && j + dj >= 0);
            EXPECT_NEAR(there.positions[std::size_t((j + dj) * n + i + di)].z, z, 1e-5f) << i << "," << j;
        }
    EXPECT_GT(raised, 50u);
    const Vec3f shift = raised_centre(there) - raised_centre(here);
    EXPECT_NEAR(shift.x, di * spacing, 1e-4f);
    EXPECT_NEAR(shift.y, dj * spacing, 1e-4f);
}

TEST(EditModel, ScaleTwoDoublesTheDisplacedBoxAndHeights)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", std::vector<TriangleMesh>(1, test::flat_grid(161, 4.0f)));
    EditModel model(store);
    PasteParameters p;
    p.position = {0, 0, 0};
    model.add(paste_of(clip, p));
    auto extent = [](const TriangleMesh& m) {
        float peak = 0, radius = 0;
        for (const Vec3f& q : m.positions) {
            peak = std::max(peak, q.z);
            if (q.z > 0.02f * h) radius = std::max(radius, std::hypot(q.x, q.y));
        }
        return std::pair{peak, radius};
    };
    const auto [peak1, radius1] = extent(*model.frame(0));
    p.scale = {2, 2, 2};
    model.replace(0, paste_of(clip, p));
    const auto [peak2, radius2] = extent(*model.frame(0));
    EXPECT_NEAR(peak2, 2 * peak1, 0.03f * peak1);
    EXPECT_NEAR(radius2, 2 * radius1, 2 * 0.025f + 0.02f);  // within a grid cell of the target
}

TEST(EditModel, HalfTimeScaleDoublesTheDurationAndBlendsNeighbouringStamps)
{
    const auto clip = bump_clip(5);
    FrameStore store("plane", flat_sequence(12));
    EditModel model(store);
    PasteParameters p;
    p.position = clip->anchor();
    p.start_frame = 2;
    p.time_scale = 0.5f;
    model.add(paste_of(clip, p));
    // Five clip frames at half speed: target frames 2 .. 10.
    EXPECT_EQ(frames_touched(model.edits()[0], 12), (std::vector<std::size_t>{2, 3, 4, 5, 6, 7, 8, 9, 10}));
    EXPECT_TRUE(same_positions(*model.frame(1), test::flat_grid(n, size)));
    EXPECT_TRUE(same_positions(*model.frame(11), test::flat_grid(n, size)));
    EXPECT_TRUE(same_positions(*model.frame(6), inserted_alone(clip->features[0].frames[2], {})));
    // Frame 5 shows clip time 1.5: the average of clip frames 1 and 2's displacements.
    const TriangleMesh one = inserted_alone(clip->features[0].frames[1], {});
    const TriangleMesh two = inserted_alone(clip->features[0].frames[2], {});
    const TriangleMesh& blended = *model.frame(5);
    for (std::size_t v = 0; v < blended.vertex_count(); ++v)
        EXPECT_NEAR(blended.positions[v].z, 0.5f * (one.positions[v].z + two.positions[v].z), 1e-6f) << v;
}

TEST(EditModel, FadeWeightsAreLinear)
{
    const auto clip = bump_clip(9);
    PasteParameters p;
    p.start_frame = 10;
    p.fade_in = 4;
    p.fade_out = 2;
    const PasteEdit paste = paste_of(clip, p);
    auto weight = [&](std::size_t t) {
        const auto s = sample_paste(paste, t);
        EXPECT_TRUE(s.has_value());
        float w = 0;
        for (const auto& layer : s->layers) w += layer.weight;
        return w;
    };
    EXPECT_FLOAT_EQ(weight(10), 0.0f);  // the first frame of the fade in
    EXPECT_FLOAT_EQ(weight(11), 0.25f);
    EXPECT_FLOAT_EQ(weight(12), 0.5f);
    EXPECT_FLOAT_EQ(weight(14), 1.0f);
    EXPECT_FLOAT_EQ(weight(15), 1.0f);
    EXPECT_FLOAT_EQ(weight(17), 0.5f);
    EXPECT_FLOAT_EQ(weight(18), 0.0f);  // the last frame of the fade out
    EXPECT_FALSE(sample_paste(paste, 9).has_value());
    EXPECT_FALSE(sample_paste(paste, 19).has_value());
}

TEST(EditModel, KeyframedPositionFollowsItsCurve)
{
    const auto clip = bump_clip(1);
    // A one-frame clip held over clip time 0 only: use a five-frame clip of the same frame.
    auto held = std::make_shared<Clip>(*clip);
    for (int k = 1; k < 5; ++k) held->features[0].frames.push_back(held->features[0].frames[0]);
    held->features[0].end = 4;
    FrameStore store("plane", flat_sequence(5));
    EditModel model(store);
    PasteParameters keyed;
    keyed.position_curve.keys = {{0, Vec3f{-0.4f, -0.2f, 0}}, {4, Vec3f{0.4f, 0.2f, 0}}};
    model.add(paste_of(held, keyed));
    PasteParameters fixed;
    fixed.position = {0.2f, 0.1f, 0};  // where the linear curve is at clip time 3
    FrameStore store2("plane", flat_sequence(5));
    EditModel reference(store2);
    reference.add(paste_of(held, fixed));
    EXPECT_LT(max_difference(*model.frame(3), *reference.frame(3)), 1e-5f);
    EXPECT_GT(max_difference(*model.frame(3), *model.frame(1)), 0.05f);  // it did move
    // Smooth interpolation passes through the keys and differs from linear in between.
    keyed.position_curve.interpolation = Interpolation::smooth;
    keyed.position_curve.keys.insert(keyed.position_curve.keys.begin() + 1, {1, Vec3f{0.3f, 0, 0}});
    EXPECT_EQ(keyed.position_curve.at(1), (Vec3f{0.3f, 0, 0}));
    EXPECT_NE(keyed.position_curve.at(2.5f), (Vec3f{0.3f, 0, 0} + Vec3f{0.4f, 0.2f, 0}) * 0.5f);
}

TEST(EditModel, OverlappingPastesAdd)
{
    const auto clip = bump_clip(1);
    PasteParameters a, b;
    a.position = {0.0f, 0.0f, 0};
    b.position = {0.1f, 0.05f, 0};
    FrameStore store("plane", flat_sequence(1));
    EditModel both(store), only_a(store), only_b(store);
    both.add(paste_of(clip, a));
    both.add(paste_of(clip, b));
    only_a.add(paste_of(clip, a));
    only_b.add(paste_of(clip, b));
    const TriangleMesh flat = test::flat_grid(n, size);
    const auto &ab = *both.frame(0), &pa = *only_a.frame(0), &pb = *only_b.frame(0);
    for (std::size_t v = 0; v < flat.vertex_count(); ++v)
        EXPECT_NEAR(ab.positions[v].z, pa.positions[v].z + pb.positions[v].z, 1e-6f) << v;
}

TEST(EditModel, UndoRedoAreBitIdenticalAndTheCacheIsInvalidatedExactly)
{
    const auto clip = bump_clip(3);
    FrameStore store("plane", flat_sequence(10));
    EditModel model(store);
    std::vector<std::vector<Vec3f>> before;
    for (std::size_t t = 0; t < 10; ++t) before.push_back(model.frame(t)->positions);
    EXPECT_EQ(model.stats().evaluations, 10u);

    PasteParameters p;
    p.start_frame = 4;
    model.add(paste_of(clip, p), "paste bump");
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{4, 5, 6}));
    std::vector<std::vector<Vec3f>> after;
    for (std::size_t t = 0; t < 10; ++t) after.push_back(model.frame(t)->positions);
    EXPECT_EQ(model.stats().evaluations, 13u);  // only frames 4-6 were evaluated again
    EXPECT_TRUE(after[5] != before[5]);
    EXPECT_TRUE(after[2] == before[2]);

    const std::uint64_t r = model.revision();
    model.undo();
    EXPECT_GT(model.revision(), r);
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(model.frame(t)->positions == before[t]) << t;
    model.redo();
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(model.frame(t)->positions == after[t]) << t;

    p.start_frame = 6;
    model.replace(0, paste_of(clip, p), "retime");
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{4, 5, 6, 7, 8}));
    ASSERT_EQ(model.history().size(), 2u);
    EXPECT_EQ(model.history()[0].description, "paste bump");
    model.undo();
    model.undo();
    EXPECT_FALSE(model.can_undo());
    EXPECT_THROW(model.undo(), UsageError);
    model.redo();
    model.add(paste_of(clip, {}));  // a new change drops the redo tail
    EXPECT_FALSE(model.can_redo());
    EXPECT_EQ(model.history().size(), 2u);
}

TEST(EditModel, CutThenPasteInPlaceReproducesTheInput)
{
    // Frame: a bump plus a droplet. Cut both, then paste their clip back in place.
    TriangleMesh frame = bump_frame(0);
    const std::size_t plane_vertices = frame.vertex_count();
    const TriangleMesh drop = test::icosphere(2, 0.08f, {0.5f, 0.4f, 0.5f});
    InsertionTarget with_drop(frame);
    insert_mesh(with_drop, drop, {});
    frame = with_drop.mesh();
    FrameStore store("scene", std::vector<TriangleMesh>{frame});

    CutEdit cut;
    CutEdit::Part bump_part{0, false, {}}, drop_part{0, true, {}};
    std::vector<std::int32_t> labels(frame.vertex_count(), -1);
    for (std::uint32_t v = 0; v < plane_vertices; ++v)
        if (std::hypot(frame.positions[v].x + 0.3f, frame.positions[v].y) <= 3.5f * sigma) {
            bump_part.vertices.push_back(v);
            labels[v] = 0;
        }
    for (std::uint32_t v = std::uint32_t(plane_vertices); v < frame.vertex_count(); ++v) {
        drop_part.vertices.push_back(v);
        labels[v] = 1;
    }
    cut.parts = {bump_part, drop_part};
    auto clip = std::make_shared<Clip>();
    auto raster = cpu_rasterizer();
    const VertexAdjacency adjacency = vertex_adjacency(frame);
    FrameFeatureStats open_stats, closed_stats;
    open_stats.center = {-0.3f, 0, 0};
    closed_stats.closed = true;
    clip->features.push_back({1, 0, 0, {represent_frame_feature(frame, adjacency, labels, 0, open_stats, 0, *raster, 2.83f)}});
    clip->features.push_back({2, 0, 0, {represent_frame_feature(frame, adjacency, labels, 1, closed_stats, 0, *raster, 2.83f)}});

    EditModel model(store);
    model.add(cut, "cut");
    const TriangleMesh& cut_frame = *model.frame(0);
    EXPECT_EQ(cut_frame.vertex_count(), plane_vertices);
    PasteParameters in_place;
    in_place.position = clip->anchor();
    model.add(paste_of(clip, in_place), "paste in place");
    const TriangleMesh& restored = *model.frame(0);
    ASSERT_EQ(restored.vertex_count(), frame.vertex_count());
    float worst = 0;
    for (std::size_t v = 0; v < frame.vertex_count(); ++v) worst = std::max(worst, distance(restored.positions[v], frame.positions[v]));
    EXPECT_LT(worst, 0.01f * 3.5f * sigma * 2.0f);
}

TEST(EditModel, AMovedPasteReusesThePreparedTargetAndGivesTheFrameEvaluatedFromScratch)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(1));
    EditModel model(store);
    PasteParameters a, b;
    a.position = clip->anchor();
    b.position = clip->anchor() + Vec3f{0.2f, 0.1f, 0};
    model.add(paste_of(clip, a));
    model.add(paste_of(clip, b));  // overlapping, so both insertions run on the reused target
    model.frame(0);
    EXPECT_EQ(model.stats().targets_prepared, 1u);

    PasteParameters moved = a;
    moved.position += Vec3f{0.07f, -0.05f, 0};  // a gizmo drag
    model.replace(0, paste_of(clip, moved));
    const std::vector<Vec3f> reused = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 1u);
    EXPECT_EQ(model.stats().targets_reused, 1u);

    EditModel fresh(store);
    fresh.add(paste_of(clip, moved));
    fresh.add(paste_of(clip, b));
    EXPECT_TRUE(fresh.frame(0)->positions == reused);
    EXPECT_GT(max_difference(*model.frame(0), test::flat_grid(n, size)), 0.1f);
}

TEST(EditModel, ACutOrANewInputFrameInvalidatesThePreparedTarget)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(1));
    EditModel model(store);
    PasteParameters p;
    p.position = clip->anchor();
    model.add(paste_of(clip, p));
    const std::vector<Vec3f> pasted = model.frame(0)->positions;

    // A closed cut of the first rows deletes vertices: the paste must land on the cut frame.
    CutEdit cut;
    CutEdit::Part part{0, true, {}};
    for (std::uint32_t v = 0; v < std::uint32_t(3 * n); ++v) part.vertices.push_back(v);
    cut.parts = {part};
    model.add(cut);
    const std::vector<Vec3f> cut_and_pasted = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 2u);
    EXPECT_EQ(cut_and_pasted.size(), std::size_t(n * n - 3 * n));
    EditModel fresh(store);
    fresh.add(paste_of(clip, p));
    fresh.add(cut);
    EXPECT_TRUE(fresh.frame(0)->positions == cut_and_pasted);

    model.undo();
    EXPECT_TRUE(model.frame(0)->positions == pasted);
    EXPECT_EQ(model.stats().targets_prepared, 3u);

    // A new input geometry (the store's revision moves on): prepared again from the new frame.
    store.replace_frame(0, test::grid(n, size, [](float x, float) { return 0.05f * x; }));
    model.replace(0, paste_of(clip, p));  // drops the evaluated frame
    const std::vector<Vec3f> on_new_input = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 4u);
    EditModel on_new_store(store);
    on_new_store.add(paste_of(clip, p));
    EXPECT_TRUE(on_new_store.frame(0)->positions == on_new_input);
}

TEST(EditModel, PreparedTargetsOverTheBudgetAreDroppedLeastRecentlyUsedFirst)
{
    const auto clip = bump_clip(2);
    FrameStore store("plane", flat_sequence(2));
    EditModel model(store, {.prepared_target_budget_bytes = 1});  // room for the last one only
    PasteParameters p;
    p.position = clip->anchor();
    model.add(paste_of(clip, p));
    model.frame(0);
    model.frame(1);
    EXPECT_EQ(model.stats().targets_prepared, 2u);
    p.position += Vec3f{0.05f, 0, 0};
    model.replace(0, paste_of(clip, p));
    model.frame(1);
    EXPECT_EQ(model.stats().targets_reused, 1u);
    model.frame(0);
    EXPECT_EQ(model.stats().targets_prepared, 3u);
}

TEST(EditModel, InvalidEditsAreRefusedAndChangeNothing)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(2));
    EditModel model(store);
    PasteParameters p;
    p.time_scale = 0;
    EXPECT_THROW(model.add(paste_of(clip, p)), UsageError);
    p = {};
    p.scale = {1, 0, 1};
    EXPECT_THROW(model.add(paste_of(clip, p)), UsageError);
    p = {};
    p.position_curve.keys = {{2, {}}, {1, {}}};
    EXPECT_THROW(model.add(paste_of(clip, p)), UsageError);
    EXPECT_THROW(model.replace(3, paste_of(clip, {})), NotFoundError);
    EXPECT_THROW(model.frame(2), NotFoundError);
    EXPECT_EQ(model.revision(), 0u);
    EXPECT_TRUE(model.edits().empty());
    CutEdit bad;
    bad.parts = {{0, true, {999999}}};
    model.add(bad);
    EXPECT_THROW(model.frame(0), UsageError);
}
