// Copy, cut and paste of a real feature: the crown of ../shared/data/splash-flip-64, stamped with
// the CPU reference and with headless EGL (compared texel by texel), cut from its frames, and
// pasted on a flat plane and on ../shared/data/ocean-tessendorf, as stamps and as stitched meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "stsculpt/error.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/insertion.h"
#include "mesh_checks.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

class CrownClip : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("splash-flip-64")) return;  // every test skips (SetUp)
        setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
        store_ = new FrameStore(list_sequence(test::shared_data("splash-flip-64").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({});
        // The crown: the feature of the highest vertex of frame 10 (see detection_real_test).
        const TriangleMesh& frame = *store_->frame(10)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        crown_ = detector_->features()[*detector_->pick_vertex(10, top).feature].id;
        auto cpu = cpu_rasterizer();
        clip_ = new Clip(copy_features(*detector_, *store_, std::vector<std::uint32_t>{crown_}, *cpu));
        stamps_ = new Clip(copy_features(*detector_, *store_, std::vector<std::uint32_t>{crown_}, *cpu, stamp_only()));
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("splash-flip-64"); }
    static void TearDownTestSuite()
    {
        delete stamps_;
        delete clip_;
        delete detector_;
        delete store_;
    }

    static const SpaceTimeFeature& crown() { return detector_->features()[*detector_->find_feature(crown_)]; }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
    static inline std::uint32_t crown_ = 0;
    static inline Clip* clip_ = nullptr;  ///< with the per-frame choice (stamps and stitched meshes)
    static inline Clip* stamps_ = nullptr;  ///< every open frame a stamp (the paper's representation)

    static RepresentationOptions stamp_only()
    {
        RepresentationOptions o;
        o.mode = RepresentationMode::stamps;
        return o;
    }
};

/// Vertices that moved between two frames with the same vertex order.
std::vector<std::uint32_t> moved(const TriangleMesh& before, const TriangleMesh& after)
{
    std::vector<std::uint32_t> result;
    for (std::uint32_t v = 0; v < before.vertex_count(); ++v)
        if (!(before.positions[v] == after.positions[v])) result.push_back(v);
    return result;
}

/// Checks a paste: valid, finite, and every moved vertex of the target inside the placed stamp's
/// box or one ring from it (neighbours found from the triangle list here). A target coarser than
/// the stamp is refined first (refine_under_stamp): its vertices keep their indices, new ones come
/// after them; else the triangles are the target's.
void expect_paste_confined(const TriangleMesh& before, const TriangleMesh& after, const DifferentialRepresentation& stamp,
                           const Placement& placement, float feature_length)
{
    ASSERT_GE(after.vertex_count(), before.vertex_count());
    if (after.vertex_count() == before.vertex_count()) {
        EXPECT_EQ(after.triangles, before.triangles);
    }
    EXPECT_NO_THROW(validate(after, "pasted frame"));
    const Quat inverse{placement.rotation.w, -placement.rotation.x, -placement.rotation.y, -placement.rotation.z};
    auto in_box = [&](const Vec3f& q) {
        Vec3f d = inverse.rotate(q - placement.pivot - placement.translation);
        d = {d.x / placement.scale.x, d.y / placement.scale.y, d.z / placement.scale.z};
        const Vec3f l = stamp.frame.to_local(d + placement.pivot);
        return std::fabs(l.x) <= stamp.frame.half_u && std::fabs(l.y) <= stamp.frame.half_v &&
               std::fabs(l.z) <= feature_length / 2;
    };
    std::vector<std::uint8_t> near_box(before.vertex_count(), 0);
    for (const Triangle& t : before.triangles) {
        const bool any = in_box(before.positions[t[0]]) || in_box(before.positions[t[1]]) || in_box(before.positions[t[2]]);
        if (any)
            for (std::uint32_t v : t) near_box[v] = 1;
    }
    const std::vector<std::uint32_t> m = moved(before, after);
    EXPECT_GT(m.size(), 10u);
    for (std::uint32_t v : m) EXPECT_TRUE(near_box[v]) << "vertex " << v << " moved outside the pasted box plus one ring";
}

} // namespace

TEST_F(CrownClip, ClipHoldsEveryFrameOfTheFeature)
{
    const SpaceTimeFeature& f = crown();
    ASSERT_EQ(clip_->features.size(), 1u);
    const ClipFeature& c = clip_->features[0];
    EXPECT_EQ(c.source_feature_id, f.id);
    EXPECT_EQ(clip_->start(), f.start);
    EXPECT_EQ(clip_->end(), f.end);
    ASSERT_EQ(c.frames.size(), f.frames.size());
    std::size_t closed = 0;
    for (std::size_t k = 0; k < c.frames.size(); ++k) {
        EXPECT_EQ(c.frames[k].source_frame, f.start + k);
        if (f.frames[k].closed)
            EXPECT_EQ(c.frames[k].kind, RepresentationKind::mesh);
        else
            EXPECT_NE(c.frames[k].kind, RepresentationKind::mesh);
        EXPECT_EQ(stamps_->features[0].frames[k].kind, f.frames[k].closed ? RepresentationKind::mesh : RepresentationKind::differential);
        closed += f.frames[k].closed;
    }
    EXPECT_EQ(clip_->count(RepresentationKind::mesh), closed);
    EXPECT_EQ(clip_->count(RepresentationKind::differential) + clip_->count(RepresentationKind::relative_mesh), f.frames.size() - closed);
    EXPECT_GT(clip_->count(RepresentationKind::relative_mesh), 0u);
    EXPECT_EQ(clip_->count(RepresentationKind::stitched_mesh), 0u);
    // The base is where the drop lands: on the pool (the data README: its surface near
    // z = -0.25), under the falling drop of the first frame, and the clip stands up (+z).
    const Vec3f drop = f.frames[0].center;
    std::printf("base (%g, %g, %g), up (%g, %g, %g), drop at (%g, %g, %g)\n", clip_->base.x, clip_->base.y, clip_->base.z,
                clip_->up.x, clip_->up.y, clip_->up.z, drop.x, drop.y, drop.z);
    EXPECT_NEAR(clip_->base.z, -0.25f, 0.015f);
    EXPECT_LT(std::hypot(clip_->base.x - drop.x, clip_->base.y - drop.y), 0.05f);
    EXPECT_GT(clip_->up.z, std::cos(5 * 3.14159265f / 180));
    const BoundingBox box = clip_->bbox();
    for (const ClipFrame& fr : c.frames) {
        if (fr.bbox.empty()) continue;
        EXPECT_LE(box.min.x, fr.bbox.min.x);
        EXPECT_GE(box.max.z, fr.bbox.max.z);
    }
}

TEST_F(CrownClip, EglAndCpuStampsAgree)
{
    std::unique_ptr<Rasterizer> egl;
    ASSERT_NO_THROW(egl = egl_rasterizer()) << "headless EGL (Mesa) must initialise on this machine";
    const SpaceTimeFeature& f = crown();
    const Clip gpu = copy_features(*detector_, *store_, std::vector<std::uint32_t>{f.id}, *egl, stamp_only());
    std::size_t compared = 0, covered = 0, coverage_differs = 0;
    float largest_difference = 0, range = 0;
    for (std::size_t k = 0; k < f.frames.size(); ++k) {
        const ClipFrame& a = stamps_->features[0].frames[k];
        const ClipFrame& b = gpu.features[0].frames[k];
        ASSERT_EQ(a.kind, b.kind);
        if (a.kind != RepresentationKind::differential) continue;
        ASSERT_EQ(a.differential.frame, b.differential.frame);
        ASSERT_EQ(a.differential.displacement.width, b.differential.displacement.width);
        ASSERT_EQ(a.differential.displacement.height, b.differential.displacement.height);
        const std::size_t texels = a.differential.support.texels.size();
        for (std::size_t i = 0; i < texels; ++i) {
            const bool ca = a.differential.support.texels[i] > 0, cb = b.differential.support.texels[i] > 0;
            covered += ca;
            if (ca != cb) {
                ++coverage_differs;
                continue;
            }
            if (!ca) continue;
            for (int c = 0; c < 3; ++c) {
                const float da = a.differential.displacement.texels[i * 3 + c];
                range = std::max(range, std::fabs(da));
                largest_difference = std::max(largest_difference, std::fabs(da - b.differential.displacement.texels[i * 3 + c]));
                largest_difference = std::max(largest_difference, std::fabs(a.differential.normal.texels[i * 3 + c] -
                                                                            b.differential.normal.texels[i * 3 + c]));
            }
            ++compared;
        }
    }
    ASSERT_GT(compared, 1000u);
    // Tolerance: GL snaps vertices to 1/256 texel, so texel centres within that of an edge may
    // change sides (rasterizer_test), and attributes agree to float rounding.
    EXPECT_LE(double(coverage_differs), 0.002 * double(covered));
    EXPECT_LE(largest_difference, 1e-3f * std::max(range, 1.0f));
    std::string chosen;
    default_rasterizer(&chosen);
    EXPECT_EQ(chosen.rfind("egl", 0), 0u) << chosen;
}

TEST_F(CrownClip, CutRemovesTheFeatureAndKeepsTheRest)
{
    const SpaceTimeFeature& f = crown();
    const auto cut = cut_features(*detector_, *store_, std::vector<std::uint32_t>{f.id});
    ASSERT_EQ(cut.size(), f.frames.size());
    for (const auto& [t, mesh] : cut) {
        const TriangleMesh& input = *store_->frame(t)->mesh;
        const FrameFeatureStats& s = f.frames[t - f.start];
        if (s.closed) {
            EXPECT_LT(mesh.vertex_count(), input.vertex_count());
            continue;
        }
        ASSERT_EQ(mesh.vertex_count(), input.vertex_count());
        // Only vertices of the part copy represents moved: the component with what it encloses.
        const auto labels = detector_->components(t);
        ASSERT_EQ(f.parts[t - f.start].size(), 1u) << "the crown is one part in every frame";
        const MeshPart part = feature_part(input, *detector_->adjacency(t), labels, std::int32_t(f.parts[t - f.start].front()));
        std::vector<std::uint8_t> in_part(input.vertex_count(), 0);
        for (std::uint32_t v : part.source_vertex) in_part[v] = 1;
        for (std::uint32_t v : moved(input, mesh)) EXPECT_TRUE(in_part[v]) << "frame " << t << " vertex " << v;
    }
    EXPECT_THROW(cut_features(*detector_, *store_, std::vector<std::uint32_t>{f.id, f.id}), UsageError);
    EXPECT_THROW(cut_features(*detector_, *store_, std::vector<std::uint32_t>{}), UsageError);
}

TEST_F(CrownClip, PasteOnAFlatPlane)
{
    // The crown's largest differential frame, pasted at the plane's centre at its own size.
    const ClipFrame* largest = nullptr;
    for (const ClipFrame& fr : stamps_->features[0].frames)
        if (fr.kind == RepresentationKind::differential &&
            (!largest || fr.differential.support.texels.size() > largest->differential.support.texels.size()))
            largest = &fr;
    ASSERT_NE(largest, nullptr);
    const TriangleMesh plane = test::flat_grid(401, 2.0f);
    InsertionTarget target(plane);
    Placement placement;
    placement.pivot = largest->differential.frame.origin;
    placement.translation = -largest->differential.frame.origin;
    const InsertionReport report = insert_clip_frame(target, *largest, placement);
    expect_paste_confined(plane, target.mesh(), largest->differential, placement, largest->bbox.diagonal());
    // Heights as the stamp says: the highest point is the stamp's largest normal displacement
    // (the plane's normal matches the stamp's, so the rotation is the identity), to within the
    // target's sampling of the stamp.
    float stamp_peak = 0, pasted_peak = 0;
    const auto& d = largest->differential.displacement;
    for (std::size_t i = 0; i < std::size_t(d.width) * d.height; ++i) stamp_peak = std::max(stamp_peak, d.texels[i * 3 + 2]);
    for (const Vec3f& p : target.mesh().positions) pasted_peak = std::max(pasted_peak, p.z);
    std::printf("stamp peak %g, pasted peak %g\n", stamp_peak, pasted_peak);
    EXPECT_NEAR(pasted_peak, stamp_peak, 0.1f * stamp_peak);
    // No vertex moves further than the stamp's largest displacement (its tangential part too: the
    // membrane spanned by the outer border draws the crater's vertices toward its middle).
    float longest = 0;
    for (std::size_t i = 0; i < std::size_t(d.width) * d.height; ++i)
        longest = std::max(longest, norm({d.texels[i * 3], d.texels[i * 3 + 1], d.texels[i * 3 + 2]}));
    EXPECT_LE(report.max_displacement, longest * 1.001f);
    EXPECT_GE(report.max_displacement, stamp_peak);
}

TEST_F(CrownClip, PasteOnTheOcean)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    FrameStore ocean(list_sequence(test::shared_data("ocean-tessendorf").string()));
    const TriangleMesh& frame = *ocean.frame(10)->mesh;
    const ClipFrame* fr = nullptr;
    for (const ClipFrame& c : stamps_->features[0].frames)
        if (c.kind == RepresentationKind::differential && c.source_frame == 10) fr = &c;
    ASSERT_NE(fr, nullptr);
    // Scaled by 8 (the data README: splash features want 5-10x on the ocean), rotated 30 degrees
    // about z, placed at (2, -3) on the sea surface.
    Placement placement;
    placement.pivot = fr->differential.frame.origin;
    placement.scale = {8, 8, 8};
    placement.rotation = normalized(Quat{std::cos(0.2618f), 0, 0, std::sin(0.2618f)});
    placement.translation = Vec3f{2, -3, 0.2f} - fr->differential.frame.origin;
    InsertionTarget target(frame);
    const InsertionReport report = insert_clip_frame(target, *fr, placement);
    expect_paste_confined(frame, target.mesh(), fr->differential, placement, fr->bbox.diagonal());
    // The ocean (about 17 cm edges) is coarser than the crown's stamp scaled 8 times: refined under it.
    EXPECT_GT(target.mesh().vertex_count(), frame.vertex_count());
    float stamp_peak = 0;
    const auto& d = fr->differential.displacement;
    for (std::size_t i = 0; i < std::size_t(d.width) * d.height; ++i)
        stamp_peak = std::max(stamp_peak, norm({d.texels[i * 3], d.texels[i * 3 + 1], d.texels[i * 3 + 2]}));
    // Rotations preserve lengths: no vertex moves further than the scaled stamp's largest displacement.
    EXPECT_LE(report.max_displacement, 8 * stamp_peak * 1.001f);
    EXPECT_GT(report.max_displacement, 0.5f * 8 * stamp_peak);
}

/// Checks a seated paste: valid, finite, the target's own boundary loops only (no crack, no hole),
/// no non-manifold edge, no flip, no degenerate triangle, and every target vertex farther than
/// `margin` from the placed part's box (in x, y) kept.
void expect_seat_clean(const TriangleMesh& before, const TriangleMesh& after, const ClipFrame& fr, const Placement& placement,
                       const InsertionReport& report, float margin)
{
    EXPECT_NO_THROW(validate(after, "pasted frame"));
    std::printf("relative frame %u: %zu loops, region %zu, removed %zu, appended %zu, %zu seam triangles\n", fr.source_frame,
                fr.boundary_loops.size(), report.region_vertices, report.removed_vertices, report.moved_vertices, report.seam_triangles);
    EXPECT_EQ(report.open_loops, 0u);
    const test::MeshCheck b = test::check_mesh(before), a = test::check_mesh(after);
    EXPECT_EQ(a.boundary_loops, b.boundary_loops);
    EXPECT_EQ(a.non_manifold_edges, b.non_manifold_edges);
    EXPECT_EQ(a.inconsistent_edges, b.inconsistent_edges);
    // No degenerate triangle where the target was or where the seam joins it: the triangles with a
    // target vertex (kept target vertices come first in the result). The piece's own triangles are
    // the source's (marching cubes leaves a few slivers).
    const std::size_t kept = before.vertex_count() - report.removed_vertices;
    const float length = fr.bbox.diagonal() * std::max({std::fabs(placement.scale.x), std::fabs(placement.scale.y), std::fabs(placement.scale.z)});
    std::size_t degenerate = 0;
    for (const Triangle& t : after.triangles) {
        if (t[0] >= kept && t[1] >= kept && t[2] >= kept) continue;
        const Vec3f n = cross(after.positions[t[1]] - after.positions[t[0]], after.positions[t[2]] - after.positions[t[0]]);
        degenerate += 0.5f * norm(n) < 1e-10f * length * length;
    }
    EXPECT_EQ(degenerate, 0u);
    BoundingBox box;
    for (const Vec3f& p : fr.base_positions) box.add(placement.apply(p));
    InsertionTarget index(after);
    for (const Vec3f& p : before.positions) {
        const float dx = std::max({box.min.x - p.x, p.x - box.max.x, 0.0f});
        const float dy = std::max({box.min.y - p.y, p.y - box.max.y, 0.0f});
        if (std::hypot(dx, dy) > margin) { ASSERT_EQ(after.positions[index.nearest_vertex(p)], p); }
    }
}

const ClipFrame* largest_relative(const Clip& clip)
{
    const ClipFrame* best = nullptr;
    for (const ClipFrame& fr : clip.features[0].frames)
        if (fr.kind == RepresentationKind::relative_mesh && (!best || fr.mesh.vertex_count() > best->mesh.vertex_count())) best = &fr;
    return best;
}

TEST_F(CrownClip, RelativeFramePastedOnAFlatPlaneAndOnTheOcean)
{
    const ClipFrame* fr = largest_relative(*clip_);
    ASSERT_NE(fr, nullptr);
    ASSERT_FALSE(fr->boundary_loops.empty());
    {
        // On a plane (z = 0), at its own size, its base on the plane, turned 17 degrees about z.
        const TriangleMesh plane = test::flat_grid(401, 2.0f);
        Placement placement;
        placement.pivot = clip_->base;
        placement.up = clip_->up;
        placement.translation = -clip_->base;
        placement.rotation = normalized(Quat{std::cos(0.15f), 0, 0, std::sin(0.15f)});
        InsertionTarget target(plane);
        const InsertionReport report = insert_clip_frame(target, *fr, placement);
        EXPECT_GT(report.removed_vertices, 10u);
        expect_seat_clean(plane, target.mesh(), *fr, placement, report, 2 * 2.0f / 400);
    }
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    {
        // On the ocean: scaled by 8, rotated 30 degrees about z, its base at (2, -3) on the sea.
        FrameStore ocean(list_sequence(test::shared_data("ocean-tessendorf").string()));
        const TriangleMesh& frame = *ocean.frame(10)->mesh;
        Placement placement;
        placement.pivot = clip_->base;
        placement.up = clip_->up;
        placement.scale = {8, 8, 8};
        placement.rotation = normalized(Quat{std::cos(0.2618f), 0, 0, std::sin(0.2618f)});
        placement.translation = Vec3f{2, -3, 0} - clip_->base;
        InsertionTarget target(frame);
        const InsertionReport report = insert_clip_frame(target, *fr, placement);
        EXPECT_GT(report.removed_vertices, 10u);
        expect_seat_clean(frame, target.mesh(), *fr, placement, report, 0.5f);
    }
}
