// Edit fidelity on the real splash (../shared/data/splash-flip-64): a feature cut from its frames
// and inserted back where and when it was. A closed droplet comes back exactly; the crown (an open
// feature) within 1% of L(F) in symmetric Hausdorff distance (hausdorff.h) wherever its stamp
// does not fold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/representation.h"
#include "hausdorff.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

class SplashRoundTrip : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        store_ = new FrameStore(list_sequence(test::shared_data("splash-flip-64").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({});
    }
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
    };

    static float largest_distance(const TriangleMesh& a, const TriangleMesh& b)
    {
        if (a.vertex_count() == b.vertex_count()) {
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
    static RoundTrip round_trip(std::size_t t, std::int32_t component)
    {
        const TriangleMesh& frame = *store_->frame(t)->mesh;
        const VertexAdjacency adjacency = vertex_adjacency(frame);
        const std::span<const std::int32_t> labels = detector_->components(t);
        const SpaceTimeFeature& f = detector_->features()[std::size_t(detector_->aggregation().feature_of[t][std::size_t(component)])];
        auto raster = cpu_rasterizer();
        const ClipFrame clip = represent_frame_feature(frame, adjacency, labels, component, f.frames[t - f.start],
                                                       std::uint32_t(t), *raster, detector_->characteristic_length());
        const MeshPart part = extract_part(frame, adjacency, labels, component);
        const TriangleMesh cut = cut_part(frame, part, clip.kind);
        InsertionTarget target(cut);
        insert_clip_frame(target, clip, {});
        const float length = std::max(clip.bbox.diagonal(), 1e-30f);
        return {largest_distance(target.mesh(), frame) / length, largest_distance(cut, frame) / length,
                (clip.kind == RepresentationKind::differential ? test::symmetric_hausdorff_of_moved(target.mesh(), frame)
                                                               : test::symmetric_hausdorff(target.mesh(), frame)) /
                    length,
                clip.differential.fold_fraction, clip.kind};
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
};

} // namespace

TEST_F(SplashRoundTrip, CrownComesBackCloseToTheInputWhereItDoesNotFold)
{
    // The crown (frame 10, four frames after the drop lands): the liquid is one piece and its
    // highest vertex is on the feature (see detection_real_test). Every frame of the feature is cut
    // and inserted back. Where the stamp is one-to-one (no fold), the symmetric Hausdorff distance
    // to the input is within 1% of L(F); where it folds (the frames around impact, where the
    // crown's wall overhangs the pool) the stamp keeps the top layer and the frame is only asked
    // to come back closer than the cut left it. The median over the one-to-one frames is within
    // 1% of L(F); single frames reach about 2.8% where the pool around the crown's base lies under
    // its leaning wall (the surface around S folds in projection although S' does not), see the
    // README, "Representation fidelity".
    const TriangleMesh& probe = *store_->frame(10)->mesh;
    std::uint32_t top = 0;
    for (std::uint32_t v = 0; v < probe.vertex_count(); ++v)
        if (probe.positions[v].z > probe.positions[top].z) top = v;
    const PickResult pick = detector_->pick_vertex(10, top);
    ASSERT_TRUE(pick.feature.has_value());
    const SpaceTimeFeature& f = detector_->features()[*pick.feature];
    std::vector<float> unfolded;
    std::size_t folded = 0;
    for (std::uint32_t t = f.start; t <= f.end; ++t) {
        if (f.frames[t - f.start].closed) continue;
        const RoundTrip r = round_trip(t, std::int32_t(f.components[t - f.start]));
        if (!(r.cut_error >= 0.02f)) continue;  // too small or flat a part to tell insertion from none
        EXPECT_EQ(r.kind, RepresentationKind::differential);
        std::printf("crown frame %u: Hausdorff %.2f%% of L(F) (per vertex %.2f%%, cut %.2f%%), fold %.3f\n", t,
                    100 * r.hausdorff, 100 * r.error, 100 * r.cut_error, r.fold);
        EXPECT_LT(r.error, r.cut_error) << "frame " << t;
        if (r.fold == 0)
            unfolded.push_back(r.hausdorff);
        else
            ++folded;
    }
    ASSERT_GE(unfolded.size(), 5u);
    std::sort(unfolded.begin(), unfolded.end());
    EXPECT_LE(unfolded[unfolded.size() / 2], 0.01f) << "median Hausdorff distance of the one-to-one frames";
    EXPECT_LE(unfolded.back(), 0.03f);
    std::printf("%zu unfolded and %zu folded crown frames; median %.2f%%\n", unfolded.size(), folded,
                100 * unfolded[unfolded.size() / 2]);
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
        EXPECT_EQ(r.error, 0.0f);
        EXPECT_GT(r.cut_error, 0.0f);
        return;
    }
    FAIL() << "no closed feature in frame 0";
}
