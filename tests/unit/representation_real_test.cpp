// Edit fidelity on the real splash (../shared/data/splash-flip-64): a feature cut from its frames
// and inserted back where and when it was. A closed droplet comes back exactly. The crown (an open
// feature) comes back closer to the input than the cut left them, frame by frame; how
// close is printed (the 1%-of-L(F) goal is met on analytic bumps, see
// representation_test, but not yet on these: see the README, "Representation fidelity").
// The per-vertex distance between the restored and the input frame (same vertices) bounds the
// symmetric Hausdorff distance between their vertex sets from above.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/representation.h"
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
        float error = 0;  ///< restored vs input, relative to L(F)
        float cut_error = 0;  ///< cut vs input, relative to L(F)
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
        return {largest_distance(target.mesh(), frame) / length, largest_distance(cut, frame) / length, clip.kind};
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
};

} // namespace

TEST_F(SplashRoundTrip, CrownComesBackCloserThanTheCutLeftIt)
{
    // The crown (frame 10, four frames after the drop lands): the liquid is one piece and its
    // highest vertex is on the feature (see detection_real_test). Every third frame of the feature
    // is cut and inserted back. (The Worthington jet is left out: its membrane S' collapses the
    // column into a small disc, the paper's "highly protruding features" limitation, and the
    // stamp loses most of it; numbers in the README.)
    std::size_t checked = 0;
    for (const std::size_t probe : {10u}) {
        const TriangleMesh& frame = *store_->frame(probe)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        const PickResult pick = detector_->pick_vertex(probe, top);
        ASSERT_TRUE(pick.feature.has_value());
        const SpaceTimeFeature& f = detector_->features()[*pick.feature];
        for (std::uint32_t t = f.start; t <= f.end; t += 3) {
            if (f.frames[t - f.start].closed) continue;
            const RoundTrip r = round_trip(t, std::int32_t(f.components[t - f.start]));
            // Too small a part (no triangle, or too flat) to tell insertion from no insertion.
            if (!(r.cut_error >= 0.02f)) continue;
            EXPECT_EQ(r.kind, RepresentationKind::differential);
            EXPECT_LT(r.error, r.cut_error) << "feature " << f.id << " frame " << t;
            std::printf("feature %u frame %u: restored %.2f%% of L(F), cut %.2f%%\n", f.id, t, 100 * r.error, 100 * r.cut_error);
            ++checked;
        }
    }
    EXPECT_GE(checked, 5u);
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
