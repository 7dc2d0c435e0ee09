// Edit fidelity on the real splash (../shared/data/splash-flip-64): a feature cut from its frames
// and inserted back where and when it was. A closed droplet comes back exactly; the crown and the
// jet (open features) within 1% of L(F) in symmetric Hausdorff distance (hausdorff.h) on every
// frame, with the per-frame choice between the stamp and the stitched mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/copy.h"
#include "hausdorff.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

class SplashRoundTrip : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("splash-flip-64")) return;  // every test skips (SetUp)
        store_ = new FrameStore(list_sequence(test::shared_data("splash-flip-64").string()));
        detector_ = new FeatureDetector(*store_);
        // The paper's aggregation (greedy, epsilon 0.3), not the default: its crown goes on past
        // the sheet's break-up through the small parts it leaves (frames 6-43), so that one
        // feature has both the frames a relative mesh takes and the small late parts a stamp
        // keeps. The default's crown ends with the sheet (frame 13; detection_real_test).
        DetectionParameters paper;
        paper.aggregation.method = AggregationMethod::greedy;
        paper.aggregation.epsilon = 0.3f;
        detector_->detect(paper);
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("splash-flip-64"); }
    static void TearDownTestSuite()
    {
        delete detector_;
        delete store_;
    }

    /// Cuts frame feature (t, component) and inserts its representation back in place; returns the
    /// largest vertex error relative to L(F), and the kind used.
    struct RoundTrip {
        float error = 0;  ///< restored vs input, per vertex, relative to L(F)
        float cut_error = 0;  ///< cut vs input, per vertex, relative to L(F)
        float hausdorff = 0;  ///< restored vs input, symmetric Hausdorff, relative to L(F)
        float fold = 0;  ///< the stamp's fold_fraction
        RepresentationKind kind = RepresentationKind::mesh;
        float stamp_error = -1;  ///< as measured at copy time
    };

    static float largest_distance(const TriangleMesh& a, const TriangleMesh& b, bool same_vertices)
    {
        if (same_vertices) {
            float worst = 0;
            for (std::size_t v = 0; v < a.vertex_count(); ++v) worst = std::max(worst, distance(a.positions[v], b.positions[v]));
            return worst;
        }
        // Different vertex sets (a droplet removed or appended): nearest vertices, both ways.
        float worst = 0;
        InsertionTarget index_a(a), index_b(b);
        for (const Vec3f& p : b.positions) worst = std::max(worst, distance(p, a.positions[index_a.nearest_vertex(p)]));
        for (const Vec3f& p : a.positions) worst = std::max(worst, distance(p, b.positions[index_b.nearest_vertex(p)]));
        return worst;
    }

    /// Cuts frame feature (t, component) and inserts its representation back in place.
    static RoundTrip round_trip(std::size_t t, std::int32_t component, const RepresentationOptions& options = {})
    {
        const TriangleMesh& frame = *store_->frame(t)->mesh;
        const VertexAdjacency adjacency = vertex_adjacency(frame);
        const std::vector<std::int32_t> labels = detector_->components(t);
        const SpaceTimeFeature& f = detector_->features()[std::size_t(detector_->aggregation().feature_of[t][std::size_t(component)])];
        auto raster = cpu_rasterizer();
        const SpaceTimeFeature* feature = &f;
        const ClipBase base = clip_base(*detector_, *store_, std::span<const SpaceTimeFeature* const>(&feature, 1));
        const ClipFrame clip = represent_frame_feature(frame, adjacency, labels, component, detector_->frame_features(t)[std::size_t(component)],
                                                       std::uint32_t(t), *raster, detector_->characteristic_length(), base, options);
        const MeshPart part = clip.kind == RepresentationKind::mesh ? extract_part(frame, adjacency, labels, component)
                                                                    : feature_part(frame, adjacency, labels, component);
        const TriangleMesh cut = cut_part(frame, part, clip.kind);
        InsertionTarget target(cut);
        Placement in_place;
        in_place.pivot = base.point;
        in_place.up = base.up;
        const InsertionReport report = insert_clip_frame(target, clip, in_place);
        if (clip.kind == RepresentationKind::stitched_mesh)
            std::printf("  stitched: %zu loops, region %zu, removed %zu, appended %zu, loops stitched %zu open %zu, copy-time error %.3f%%\n",
                        clip.boundary_loops.size(), report.region_vertices, report.removed_vertices, report.moved_vertices,
                        report.stitched_loops, report.open_loops, 100 * clip.round_trip_error);
        EXPECT_NO_THROW(validate(target.mesh(), "restored frame"));
        const float length = std::max(clip.bbox.diagonal(), 1e-30f);
        const bool same_vertices = clip.kind == RepresentationKind::differential;
        return {largest_distance(target.mesh(), frame, same_vertices) / length, largest_distance(cut, frame, clip.kind != RepresentationKind::mesh) / length,
                (clip.kind == RepresentationKind::differential ? test::symmetric_hausdorff_of_moved(target.mesh(), frame)
                                                               : test::symmetric_hausdorff(target.mesh(), frame)) /
                    length,
                clip.differential.fold_fraction, clip.kind, clip.stamp_error};
    }

    /// Every open frame of feature f cut and inserted back, with the per-frame choice and with the
    /// stamp alone (the paper's representation), printed for the README.
    static std::vector<RoundTrip> round_trip_feature(const SpaceTimeFeature& f, const char* name)
    {
        const RepresentationOptions stamp_only{.mode = RepresentationMode::stamps};
        std::vector<RoundTrip> result;
        for (std::uint32_t t = f.start; t <= f.end; ++t)
            for (std::uint32_t part : f.parts[t - f.start]) {
                // A frame with several parts (connected features) round-trips each open one.
                if (detector_->frame_features(t)[part].closed) continue;
                const auto component = std::int32_t(part);
                const RoundTrip r = round_trip(t, component);
                const RoundTrip before = round_trip(t, component, stamp_only);
                std::printf("%s frame %u: %s, Hausdorff %.3f%% of L(F), per vertex %.3f%% (stamp alone %.2f%%, its per-vertex error %.2f%%), fold %.3f\n",
                            name, t, to_string(r.kind), 100 * r.hausdorff, 100 * r.error, 100 * before.hausdorff, 100 * r.stamp_error, r.fold);
                EXPECT_LE(r.hausdorff, before.hausdorff + 1e-6f) << name << " frame " << t << ": the choice is never worse than the stamp";
                result.push_back(r);
            }
        return result;
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
};

} // namespace

TEST_F(SplashRoundTrip, CrownComesBackWithin1PercentOnEveryFrame)
{
    // The crown (frame 10, four frames after the drop lands): the liquid is one piece and its
    // highest vertex is on the feature (see detection_real_test). Every open frame of the feature
    // is cut and inserted back. The stamp alone misses by up to about 5% of L(F) where the crown's
    // wall folds over the pool or the pool around its base lies under its leaning wall; those
    // frames are relative meshes, so that every frame comes back within 1% of L(F), and the stamp
    // is kept where both its round trip and its paste on a flat target are within that.
    const TriangleMesh& probe = *store_->frame(10)->mesh;
    std::uint32_t top = 0;
    for (std::uint32_t v = 0; v < probe.vertex_count(); ++v)
        if (probe.positions[v].z > probe.positions[top].z) top = v;
    const PickResult pick = detector_->pick_vertex(10, top);
    ASSERT_TRUE(pick.feature.has_value());
    const std::vector<RoundTrip> frames = round_trip_feature(detector_->features()[*pick.feature], "crown");
    ASSERT_GE(frames.size(), 20u);
    std::size_t stamps = 0, relative = 0;
    for (const RoundTrip& r : frames) {
        EXPECT_LE(r.hausdorff, 0.01f);
        EXPECT_NE(r.kind, RepresentationKind::mesh);
        // A component with no triangle of its own (a strip one vertex wide, late in the feature)
        // has nothing to stamp or stitch: empty, unmeasured, and the frame comes back as it was.
        if (r.kind == RepresentationKind::differential && r.stamp_error < 0) continue;
        EXPECT_GE(r.stamp_error, 0.0f);
        EXPECT_NE(r.kind, RepresentationKind::stitched_mesh);
        relative += r.kind == RepresentationKind::relative_mesh;
        if (r.kind == RepresentationKind::differential) {
            ++stamps;
            // The copy-time measure bounds the round trip's Hausdorff distance.
            EXPECT_LE(r.stamp_error, 0.01f);
            EXPECT_LE(r.hausdorff, r.stamp_error + 1e-6f);
        }
    }
    // Both occur: the stamp is kept where it is within 1% of L(F) in place and on a flat target
    // (the small parts late in the feature), the relative mesh takes the crown's frames.
    std::printf("crown: %zu stamp frames, %zu relative mesh frames\n", stamps, relative);
    EXPECT_GE(stamps, 1u);
    EXPECT_GE(relative, 20u);
}

TEST_F(SplashRoundTrip, JetComesBackWithin1PercentOnEveryFrame)
{
    // The Worthington jet (detection_real_test): the open feature holding the highest vertex of
    // frame 26 not on a closed piece. A height-field stamp collapses the column; relative meshes
    // keep it.
    const std::size_t t = 26;
    const TriangleMesh& probe = *store_->frame(t)->mesh;
    std::vector<std::uint32_t> order(probe.vertex_count());
    for (std::uint32_t v = 0; v < order.size(); ++v) order[v] = v;
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return probe.positions[a].z > probe.positions[b].z; });
    const SpaceTimeFeature* jet = nullptr;
    for (std::uint32_t v : order) {
        const PickResult pick = detector_->pick_vertex(t, v);
        if (!pick.feature) continue;
        const SpaceTimeFeature& f = detector_->features()[*pick.feature];
        if (f.frames[t - f.start].closed) continue;
        jet = &f;
        break;
    }
    ASSERT_NE(jet, nullptr);
    const std::vector<RoundTrip> frames = round_trip_feature(*jet, "jet");
    ASSERT_GE(frames.size(), 8u);
    for (const RoundTrip& r : frames) EXPECT_LE(r.hausdorff, 0.01f);
}

TEST_F(SplashRoundTrip, ClosedDropletComesBackExactly)
{
    // The falling drop of frame 0 is a closed feature (see detection_real_test).
    for (std::uint32_t c = 0; c < detector_->aggregation().feature_of[0].size(); ++c) {
        const std::int32_t fi = detector_->aggregation().feature_of[0][c];
        if (fi < 0) continue;
        const SpaceTimeFeature& f = detector_->features()[std::size_t(fi)];
        if (!f.frames[0].closed) continue;
        const RoundTrip r = round_trip(0, std::int32_t(c));
        EXPECT_EQ(r.kind, RepresentationKind::mesh);
        // Placed about the clip's base: (x - base) + base rounds, within float precision.
        EXPECT_LE(r.error, 1e-6f);
        EXPECT_GT(r.cut_error, 0.0f);
        return;
    }
    FAIL() << "no closed feature in frame 0";
}
