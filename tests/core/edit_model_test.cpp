// The edit model on analytic sequences (edit_model_fixtures.h): pastes in space and time against
// the representation's own insertion, retiming, fades, keyframes, overlapping pastes, cuts, undo
// and redo, and which frames a change invalidates. What the model keeps is in
// edit_model_retention_test.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "edit_model_fixtures.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/seating.h"
#include "test_meshes.h"

using namespace stsculpt;
using namespace stsculpt::test::edit_model;

namespace {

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
    PasteParameters p = at_base(*clip);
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
    PasteParameters p = at_base(*clip);
    model.add(paste_of(clip, p));
    const TriangleMesh here = *model.frame(0);
    const int di = 6, dj = -4;  // a whole number of grid cells
    p.position = clip->base + Vec3f{di * spacing, dj * spacing, 0};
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
    PasteParameters p = at_base(*clip, 2);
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
    clip->features.push_back({1, 0, 0, {represent_frame_feature(frame, adjacency, labels, 0, open_stats, 0, *raster, 2.83f, ClipBase{})}});
    clip->features.push_back({2, 0, 0, {represent_frame_feature(frame, adjacency, labels, 1, closed_stats, 0, *raster, 2.83f, ClipBase{})}});

    EditModel model(store);
    model.add(cut, "cut");
    const TriangleMesh& cut_frame = *model.frame(0);
    EXPECT_EQ(cut_frame.vertex_count(), plane_vertices);
    PasteParameters in_place;
    in_place.position = clip->base;
    model.add(paste_of(clip, in_place), "paste in place");
    const TriangleMesh& restored = *model.frame(0);
    ASSERT_EQ(restored.vertex_count(), frame.vertex_count());
    float worst = 0;
    for (std::size_t v = 0; v < frame.vertex_count(); ++v) worst = std::max(worst, distance(restored.positions[v], frame.positions[v]));
    EXPECT_LT(worst, 0.01f * 3.5f * sigma * 2.0f);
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

namespace {

/// A clip of `frames` copies of the bump's clip frame 0: the same stamp over clip time.
std::shared_ptr<const Clip> held_clip(int frames)
{
    auto held = std::make_shared<Clip>(*bump_clip(1));
    for (int k = 1; k < frames; ++k) held->features[0].frames.push_back(held->features[0].frames[0]);
    held->features[0].end = std::uint32_t(frames - 1);
    return held;
}

/// Width along x and y, and peak, of what a paste raised above a flat frame.
struct RaisedExtent {
    float x = 0, y = 0, peak = 0;
};
RaisedExtent raised_extent(const TriangleMesh& m, float threshold)
{
    float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f, peak = 0;
    for (const Vec3f& q : m.positions) {
        peak = std::max(peak, q.z);
        if (q.z <= threshold) continue;
        lo_x = std::min(lo_x, q.x), hi_x = std::max(hi_x, q.x);
        lo_y = std::min(lo_y, q.y), hi_y = std::max(hi_y, q.y);
    }
    return {hi_x - lo_x, hi_y - lo_y, peak};
}

/// Every frame a fresh model (no cache) evaluates with `edits`, bit for bit.
std::vector<std::vector<Vec3f>> evaluated_fresh(FrameStore& store, const std::vector<Edit>& edits)
{
    EditModel fresh(store);
    for (const Edit& e : edits) fresh.add(e);
    std::vector<std::vector<Vec3f>> frames;
    for (std::size_t t = 0; t < fresh.frame_count(); ++t) frames.push_back(fresh.frame(t)->positions);
    return frames;
}

} // namespace

TEST(EditModel, AStartJustOffAWholeFrameInvalidatesEveryFrameItShowsOn)
{
    // Start 3.00005: frame 3 shows clip time -0.00005, within the rounding slack, so clip frame 0
    // shows there. Start 2.99995: frame 5 shows clip time 2.00005, the last clip frame. Either
    // way frames 3-5 show the clip and must be invalidated.
    const auto clip = bump_clip(3);
    for (const auto& [start, edge] : {std::pair{3.00005f, std::size_t{3}}, std::pair{2.99995f, std::size_t{5}}}) {
        SCOPED_TRACE("start frame " + std::to_string(start));
        FrameStore store("plane", flat_sequence(8));
        EditModel model(store);
        for (std::size_t t = 0; t < 8; ++t) model.frame(t);
        PasteParameters p = at_base(*clip, start);
        model.add(paste_of(clip, p));
        EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{3, 4, 5}));
        EXPECT_EQ(frames_touched(model.edits()[0], 8), (std::vector<std::size_t>{3, 4, 5}));
        EXPECT_FALSE(same_positions(*model.frame(edge), test::flat_grid(n, size)));
        EXPECT_TRUE(model.frame(edge)->positions == evaluated_fresh(store, model.edits())[edge]);
    }
}

TEST(EditModel, EveryFrameAChangeAltersIsInvalidated)
{
    // Random starts near whole frames and random time scales: after each change, every cached
    // frame must equal a fresh evaluation, and every frame that changed must be announced.
    const auto clip = bump_clip(3);
    constexpr std::size_t frames = 10;
    FrameStore store("plane", flat_sequence(int(frames)));
    EditModel model(store);
    std::uint32_t state = 12345;
    auto uniform = [&] {  // deterministic LCG in [0, 1)
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / float(1u << 24);
    };
    const float nudges[] = {0.0f, 5e-5f, -5e-5f, 9e-5f, -9e-5f, 2e-4f, -2e-4f};
    for (int step = 0; step < 24; ++step) {
        std::vector<std::vector<Vec3f>> before;
        for (std::size_t t = 0; t < frames; ++t) before.push_back(model.frame(t)->positions);
        PasteParameters p;
        p.position = clip->base + Vec3f{0.4f * uniform() - 0.2f, 0.4f * uniform() - 0.2f, 0};
        p.start_frame = std::floor(8 * uniform()) - 1 + nudges[std::size_t(7 * uniform()) % 7];
        const float scales[] = {1.0f, 0.5f, 2.0f, 1.0f / 3.0f, 0.7f};
        p.time_scale = scales[std::size_t(5 * uniform()) % 5];
        if (model.edits().size() < 3 || uniform() < 0.3f)
            model.add(paste_of(clip, p));
        else
            model.replace(std::size_t(uniform() * float(model.edits().size())) % model.edits().size(), paste_of(clip, p));
        const std::vector<std::size_t> announced = model.last_changed_frames();
        const auto fresh = evaluated_fresh(store, model.edits());
        for (std::size_t t = 0; t < frames; ++t) {
            ASSERT_TRUE(model.frame(t)->positions == fresh[t]) << "step " << step << " frame " << t << " start " << p.start_frame;
            if (fresh[t] != before[t]) {
                EXPECT_TRUE(std::find(announced.begin(), announced.end(), t) != announced.end())
                    << "step " << step << " frame " << t;
            }
        }
    }
}

TEST(EditModel, ATrajectoryOffsetMovesTheDisplacedRegionByTheInterpolatedOffset)
{
    const auto clip = held_clip(3);
    FrameStore store("plane", flat_sequence(3));
    EditModel plain(store), offset(store);
    PasteParameters p = at_base(*clip);
    plain.add(paste_of(clip, p));
    // Offsets at clip frames 0 and 2; frame 1 is halfway: (4, -2) grid cells.
    p.trajectory = {{0, Vec3f{0, 0, 0}}, {2, Vec3f{8 * spacing, -4 * spacing, 0}}};
    offset.add(paste_of(clip, p));
    const Vec3f expected[] = {{0, 0, 0}, {4 * spacing, -2 * spacing, 0}, {8 * spacing, -4 * spacing, 0}};
    for (std::size_t t = 0; t < 3; ++t) {
        const Vec3f shift = raised_centre(*offset.frame(t)) - raised_centre(*plain.frame(t));
        EXPECT_NEAR(shift.x, expected[t].x, 1e-4f) << t;
        EXPECT_NEAR(shift.y, expected[t].y, 1e-4f) << t;
    }
    // A single offset holds over the whole clip.
    EditModel held(store);
    p.trajectory = {{1, Vec3f{-6 * spacing, 0, 0}}};
    held.add(paste_of(clip, p));
    for (std::size_t t = 0; t < 3; ++t)
        EXPECT_NEAR((raised_centre(*held.frame(t)) - raised_centre(*plain.frame(t))).x, -6 * spacing, 1e-4f) << t;
}

TEST(EditModel, AWeightCurveOfOneHalfHalvesTheDisplacement)
{
    const auto clip = held_clip(2);
    FrameStore store("plane", flat_sequence(2));
    EditModel full(store), half(store);
    PasteParameters p = at_base(*clip);
    full.add(paste_of(clip, p));
    p.weight_curve.keys = {{0, 0.5f}};
    half.add(paste_of(clip, p));
    for (std::size_t t = 0; t < 2; ++t) {
        const TriangleMesh &a = *full.frame(t), &b = *half.frame(t);
        ASSERT_EQ(a.vertex_count(), b.vertex_count());
        float peak = 0;
        for (std::size_t v = 0; v < a.vertex_count(); ++v) {
            peak = std::max(peak, a.positions[v].z);
            EXPECT_NEAR(b.positions[v].z, 0.5f * a.positions[v].z, 1e-6f) << v;
        }
        EXPECT_GT(peak, 0.1f);
    }
}

TEST(EditModel, ScaleTwoAlongXDoublesOnlyTheXExtent)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", std::vector<TriangleMesh>(1, test::flat_grid(161, 4.0f)));
    const float cell = 4.0f / 160;
    EditModel unit(store), stretched(store);
    PasteParameters p;
    unit.add(paste_of(clip, p));
    p.scale = {2, 1, 1};
    stretched.add(paste_of(clip, p));
    const RaisedExtent a = raised_extent(*unit.frame(0), 0.02f * h), b = raised_extent(*stretched.frame(0), 0.02f * h);
    EXPECT_GT(a.x, 0.3f);
    EXPECT_NEAR(b.x, 2 * a.x, 2 * cell + 1e-3f);
    EXPECT_NEAR(b.y, a.y, 2 * cell + 1e-3f);
    EXPECT_NEAR(b.peak, a.peak, 0.03f * a.peak);  // heights along z are unscaled
}

TEST(EditModel, ANinetyDegreeRotationAboutZSwapsTheExtents)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", std::vector<TriangleMesh>(1, test::flat_grid(161, 4.0f)));
    const float cell = 4.0f / 160;
    EditModel along_x(store), turned(store);
    PasteParameters p;
    p.scale = {2, 1, 1};  // an elongated bump, so that the rotation shows
    along_x.add(paste_of(clip, p));
    p.rotation = {std::sqrt(0.5f), 0, 0, std::sqrt(0.5f)};  // 90 degrees about z
    turned.add(paste_of(clip, p));
    const RaisedExtent a = raised_extent(*along_x.frame(0), 0.02f * h), b = raised_extent(*turned.frame(0), 0.02f * h);
    EXPECT_GT(a.x, 1.5f * a.y);
    EXPECT_NEAR(b.x, a.y, 2 * cell + 1e-3f);
    EXPECT_NEAR(b.y, a.x, 2 * cell + 1e-3f);
}

TEST(EditModel, RotationAndScaleCurvesGiveTheirInterpolatedPlacement)
{
    const auto clip = held_clip(3);
    FrameStore store("plane", std::vector<TriangleMesh>(3, test::flat_grid(161, 4.0f)));
    EditModel keyed(store), fixed(store);
    PasteParameters p;
    p.scale_curve.keys = {{0, Vec3f{1, 1, 1}}, {2, Vec3f{3, 1, 1}}};  // {2, 1, 1} at clip time 1
    p.rotation_curve.keys = {{0, Quat{}}, {2, Quat{0, 0, 0, 1}}};  // 0 to 180 degrees about z: 90 at 1
    keyed.add(paste_of(clip, p));
    PasteParameters q;
    q.scale = {2, 1, 1};
    q.rotation = {std::sqrt(0.5f), 0, 0, std::sqrt(0.5f)};
    fixed.add(paste_of(clip, q));
    EXPECT_LT(max_difference(*keyed.frame(1), *fixed.frame(1)), 1e-4f);
    // And it is elongated along y at clip time 1, unscaled at 0.
    const RaisedExtent middle = raised_extent(*keyed.frame(1), 0.02f * h), first = raised_extent(*keyed.frame(0), 0.02f * h);
    EXPECT_GT(middle.y, 1.5f * middle.x);
    EXPECT_NEAR(first.x, first.y, 2 * 4.0f / 160 + 1e-3f);
}

TEST(EditModel, ASmoothPositionCurveFollowsTheCatmullRomHermiteFormula)
{
    // Keys at clip times 0, 1, 4. At time 3 (segment [1, 4], h = 3, s = 2/3), curves.h's smooth
    // interpolation is the cubic Hermite
    //   p(s) = (2s^3 - 3s^2 + 1) p1 + (s^3 - 2s^2 + s) h m1 + (-2s^3 + 3s^2) p2 + (s^3 - s^2) h m2
    // with Catmull-Rom tangents m1 = (p2 - p0) / (t2 - t0) at the inner key and the one-sided
    // m2 = (p2 - p1) / (t2 - t1) at the last key.
    const Vec3f k0{-0.4f, -0.2f, 0}, k1{0.3f, 0, 0}, k2{0.4f, 0.2f, 0};
    const float s = 2.0f / 3.0f, hh = 3;
    const Vec3f m1 = (k2 - k0) * (1.0f / 4), m2 = (k2 - k1) * (1.0f / 3);
    const Vec3f expected = k1 * (2 * s * s * s - 3 * s * s + 1) + m1 * (hh * (s * s * s - 2 * s * s + s)) +
                           k2 * (-2 * s * s * s + 3 * s * s) + m2 * (hh * (s * s * s - s * s));
    // By hand: s^3 = 8/27, s^2 = 4/9: (7/27) k1 + (2/9) m1 + (20/27) k2 - (4/9) m2; x = 0.3815, y = 0.1593.
    EXPECT_NEAR(expected.x, (7.0f / 27) * 0.3f + (2.0f / 9) * 0.2f + (20.0f / 27) * 0.4f - (4.0f / 9) * (0.1f / 3), 1e-6f);
    Vec3Curve curve{{{0, k0}, {1, k1}, {4, k2}}, Interpolation::smooth};
    EXPECT_NEAR(curve.at(3).x, expected.x, 1e-6f);
    EXPECT_NEAR(curve.at(3).y, expected.y, 1e-6f);

    const auto clip = held_clip(5);
    FrameStore store("plane", flat_sequence(5));
    EditModel keyed(store), fixed(store);
    PasteParameters p;
    p.position_curve = curve;
    keyed.add(paste_of(clip, p));
    PasteParameters q;
    q.position = expected;
    fixed.add(paste_of(clip, q));
    EXPECT_LT(max_difference(*keyed.frame(3), *fixed.frame(3)), 1e-5f);
}

TEST(EditModel, UndoAndRedoOfARemoveAreBitIdenticalAndInvalidateExactly)
{
    const auto clip = bump_clip(3);
    FrameStore store("plane", flat_sequence(10));
    EditModel model(store);
    PasteParameters a, b;
    a.position = clip->base;
    a.start_frame = 1;
    b.position = clip->base + Vec3f{0.1f, 0, 0};
    b.start_frame = 5;
    model.add(paste_of(clip, a));
    model.add(paste_of(clip, b));
    std::vector<std::vector<Vec3f>> with_both;
    for (std::size_t t = 0; t < 10; ++t) with_both.push_back(model.frame(t)->positions);
    const std::uint64_t evaluations = model.stats().evaluations;

    model.remove(0);
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{1, 2, 3}));
    ASSERT_EQ(model.edits().size(), 1u);
    std::vector<std::vector<Vec3f>> removed;
    for (std::size_t t = 0; t < 10; ++t) removed.push_back(model.frame(t)->positions);
    EXPECT_EQ(model.stats().evaluations, evaluations + 3);
    EXPECT_TRUE(removed[2] == test::flat_grid(n, size).positions);
    EXPECT_TRUE(removed[6] == with_both[6]);
    EXPECT_EQ(model.history().back().description, "remove edit 0");

    model.undo();
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{1, 2, 3}));
    ASSERT_EQ(model.edits().size(), 2u);
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(model.frame(t)->positions == with_both[t]) << t;
    EXPECT_EQ(model.stats().evaluations, evaluations + 6);

    model.redo();
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{1, 2, 3}));
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(model.frame(t)->positions == removed[t]) << t;
    EXPECT_EQ(model.stats().evaluations, evaluations + 9);
}

TEST(EditModel, RedoOfACutIsBitIdenticalAndInvalidatesOnlyItsFrames)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(4));
    EditModel model(store);
    PasteParameters p = at_base(*clip, 2);
    model.add(paste_of(clip, p));
    CutEdit cut;
    CutEdit::Part part{2, true, {}};
    for (std::uint32_t v = 0; v < std::uint32_t(3 * n); ++v) part.vertices.push_back(v);
    cut.parts = {part, {3, true, {0, 1, 2}}};
    model.add(cut);
    std::vector<std::vector<Vec3f>> cut_frames;
    for (std::size_t t = 0; t < 4; ++t) cut_frames.push_back(model.frame(t)->positions);
    EXPECT_EQ(cut_frames[2].size(), std::size_t(n * n - 3 * n));
    model.undo();
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{2, 3}));
    for (std::size_t t = 0; t < 4; ++t) model.frame(t);
    const std::uint64_t evaluations = model.stats().evaluations;
    model.redo();
    EXPECT_EQ(model.last_changed_frames(), (std::vector<std::size_t>{2, 3}));
    for (std::size_t t = 0; t < 4; ++t) EXPECT_TRUE(model.frame(t)->positions == cut_frames[t]) << t;
    EXPECT_EQ(model.stats().evaluations, evaluations + 2);
}

TEST(EditModel, RetimedMeshFramesShowTheNearestFrameAndTheLaterOneAtATie)
{
    // A closed feature of two mesh frames with different vertex counts, at half speed: clip time
    // 0.5 (target frame 1) is exactly halfway and shows the later frame.
    auto clip = std::make_shared<Clip>();
    ClipFeature feature{3, 0, 1, {}};
    for (int k = 0; k < 2; ++k) {
        ClipFrame f;
        f.source_frame = std::uint32_t(k);
        f.kind = RepresentationKind::mesh;
        f.mesh = test::icosphere(k + 1, 0.1f, {0, 0, 0.5f});
        f.stats.center = {0, 0, 0.5f};
        f.stats.closed = true;
        feature.frames.push_back(std::move(f));
    }
    clip->features.push_back(std::move(feature));
    const std::size_t plane = test::flat_grid(n, size).vertex_count();
    const std::size_t small = clip->features[0].frames[0].mesh.vertex_count();
    const std::size_t large = clip->features[0].frames[1].mesh.vertex_count();
    ASSERT_NE(small, large);

    FrameStore store("plane", flat_sequence(6));
    EditModel model(store);
    PasteParameters p = at_base(*clip);
    p.time_scale = 0.5f;
    model.add(paste_of(clip, p));
    EXPECT_EQ(model.frame(0)->vertex_count(), plane + small);  // clip time 0
    EXPECT_EQ(model.frame(1)->vertex_count(), plane + large);  // 0.5: the tie goes to the later frame
    EXPECT_EQ(model.frame(2)->vertex_count(), plane + large);  // 1
    EXPECT_EQ(model.frame(3)->vertex_count(), plane);  // ended
    p.time_scale = 0.4f;  // target frame 1 at clip time 0.4: the earlier frame is nearer
    model.replace(0, paste_of(clip, p));
    EXPECT_EQ(model.frame(1)->vertex_count(), plane + small);
    // Meshes are appended without any lookup into the frame: no insertion index was built.
    EXPECT_EQ(model.stats().targets_prepared, 0u);
}
