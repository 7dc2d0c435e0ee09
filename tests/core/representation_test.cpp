// Feature representations and insertion (paper section 5) on analytic meshes with known answers:
// a Gaussian bump on a plane, inserted on a flat plane; cut and insert back in place.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "stsculpt/error.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/seating.h"
#include "hausdorff.h"
#include "mesh_checks.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

constexpr float h = 0.2f, sigma = 0.15f;
constexpr int n = 81;
constexpr float size = 2.0f;

float bump(float x, float y) { return h * std::exp(-(x * x + y * y) / (2 * sigma * sigma)); }

TriangleMesh bump_plane() { return test::grid(n, size, bump); }

/// Labels: component 0 = every vertex within `radius` of the origin (in x, y).
std::vector<std::int32_t> disc_labels(const TriangleMesh& m, float radius)
{
    std::vector<std::int32_t> labels(m.vertex_count(), -1);
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
        if (std::hypot(m.positions[v].x, m.positions[v].y) <= radius) labels[v] = 0;
    return labels;
}

struct BumpStamp {
    TriangleMesh mesh = bump_plane();
    VertexAdjacency adjacency = vertex_adjacency(mesh);
    std::vector<std::int32_t> labels = disc_labels(mesh, 3.5f * sigma);
    MeshPart part = extract_part(mesh, adjacency, labels, 0);
    std::vector<Vec3f> smoothed = smooth_interior(part.mesh, part.fixed);
};

} // namespace

TEST(Representation, SmoothedPartIsTheMembraneOfItsBorder)
{
    BumpStamp s;
    // The border of a disc on a Gaussian bump lies at height bump(3.5 sigma) ~ 0.0022 h: the
    // membrane through it is flat at that height (to the border's own variation).
    const float border_height = bump(3.5f * sigma, 0);
    for (std::size_t i = 0; i < s.smoothed.size(); ++i) {
        if (s.part.fixed[i]) {
            EXPECT_EQ(s.smoothed[i], s.part.mesh.positions[i]);
        } else {
            EXPECT_NEAR(s.smoothed[i].z, border_height, 0.01f * h) << i;
        }
    }
}

TEST(Representation, BumpDisplacementPeakMatchesItsHeight)
{
    BumpStamp s;
    auto raster = cpu_rasterizer();
    const DifferentialRepresentation rep = build_differential(s.part, s.smoothed, *raster, 2.83f);
    float peak = 0;
    for (std::size_t i = 0; i < std::size_t(rep.displacement.width) * rep.displacement.height; ++i)
        peak = std::max(peak, rep.displacement.texels[i * 3 + 2]);
    EXPECT_NEAR(peak, h, 0.01f * h);
    EXPECT_NEAR(rep.frame.normal.z, 1.0f, 1e-5f);
    EXPECT_EQ(rep.fold_fraction, 0.0f);
    // Every edge covers at least two texels (the 10% shortest projected edges aside).
    const float texel = 2 * rep.frame.half_u / float(rep.displacement.width);
    EXPECT_LE(texel, (size / float(n - 1)) / 2 * 1.05f);
}

TEST(Representation, PlaneNormalTextureIsConstant)
{
    TriangleMesh plane = test::flat_grid(41, 1.0f);
    const VertexAdjacency adjacency = vertex_adjacency(plane);
    const MeshPart part = extract_part(plane, adjacency, disc_labels(plane, 0.3f), 0);
    auto raster = cpu_rasterizer();
    const DifferentialRepresentation rep = build_differential(part, smooth_interior(part.mesh, part.fixed), *raster, 1.41f);
    std::size_t covered = 0;
    for (std::size_t i = 0; i < std::size_t(rep.normal.width) * rep.normal.height; ++i) {
        if (rep.support.texels[i] == 0) continue;
        ++covered;
        EXPECT_NEAR(rep.normal.texels[i * 3 + 0], 0.0f, 1e-6f);
        EXPECT_NEAR(rep.normal.texels[i * 3 + 1], 0.0f, 1e-6f);
        EXPECT_NEAR(rep.normal.texels[i * 3 + 2], 1.0f, 1e-6f);
        EXPECT_NEAR(rep.displacement.texels[i * 3 + 2], 0.0f, 1e-6f);
    }
    EXPECT_GT(covered, 100u);
}

TEST(Insertion, BumpOnAFlatPlaneRisesAsTheStampSaysAndNothingElseMoves)
{
    BumpStamp s;
    auto raster = cpu_rasterizer();
    const DifferentialRepresentation rep = build_differential(s.part, s.smoothed, *raster, 2.83f);
    const float feature_length = s.part.mesh.bounding_box().diagonal();

    // Target: a flat plane with another resolution, stamp placed at (0.4, -0.3).
    const TriangleMesh flat = test::flat_grid(101, size);
    InsertionTarget target(flat);
    Placement placement;
    placement.pivot = rep.frame.origin;
    placement.translation = Vec3f{0.4f, -0.3f, 0.0f} - Vec3f{rep.frame.origin.x, rep.frame.origin.y, 0};
    const InsertionReport report = insert_differential(target, rep, placement, feature_length);
    EXPECT_GT(report.moved_vertices, 50u);

    const TriangleMesh& out = target.mesh();
    ASSERT_EQ(out.vertex_count(), flat.vertex_count());
    validate(out, "inserted");
    const float spacing = size / 100.0f;
    const float support = 3.5f * sigma * 1.02f;
    float peak = 0;
    for (std::size_t v = 0; v < out.vertex_count(); ++v) {
        const Vec3f& p = out.positions[v];
        const Vec3f& q = flat.positions[v];
        const float r = std::hypot(q.x - 0.4f, q.y + 0.3f);
        if (r > support + spacing) { EXPECT_EQ(p, q) << "moved outside the pasted box plus one ring: " << v; }
        // Heights as the stamp says: the bump's own profile about the new centre (the stamp
        // stores it above the membrane at border height, so subtract that).
        if (r < 2 * sigma) { EXPECT_NEAR(p.z, bump(q.x - 0.4f, q.y + 0.3f) - bump(3.5f * sigma, 0), 0.03f * h) << v; }
        peak = std::max(peak, p.z);
    }
    EXPECT_NEAR(peak, h, 0.02f * h);
}

TEST(Insertion, ScaleTwoDoublesTheHeight)
{
    BumpStamp s;
    auto raster = cpu_rasterizer();
    const DifferentialRepresentation rep = build_differential(s.part, s.smoothed, *raster, 2.83f);
    InsertionTarget target(test::flat_grid(161, 4.0f));
    Placement placement;
    placement.pivot = rep.frame.origin;
    placement.translation = Vec3f{0, 0, -rep.frame.origin.z};
    placement.scale = {2, 2, 2};
    insert_differential(target, rep, placement, s.part.mesh.bounding_box().diagonal());
    float peak = 0, extent = 0;
    for (const Vec3f& p : target.mesh().positions) {
        peak = std::max(peak, p.z);
        if (p.z > 0.01f * h) extent = std::max(extent, std::hypot(p.x, p.y));
    }
    EXPECT_NEAR(peak, 2 * h, 0.03f * h);
    // The displaced disc doubles too (where the bump exceeds 1% of its height: r = sigma sqrt(2 ln 100)).
    EXPECT_NEAR(extent, 2 * sigma * std::sqrt(2 * std::log(100.0f)), 0.1f);
}

TEST(Insertion, CutThenInsertInPlaceRestoresTheBump)
{
    BumpStamp s;
    auto raster = cpu_rasterizer();
    const DifferentialRepresentation rep = build_differential(s.part, s.smoothed, *raster, 2.83f);
    const TriangleMesh cut = cut_part(s.mesh, s.part, RepresentationKind::differential);
    float cut_peak = 0;
    for (const Vec3f& p : cut.positions) cut_peak = std::max(cut_peak, p.z);
    EXPECT_LT(cut_peak, 0.01f * h);  // the bump is gone
    InsertionTarget target(cut);
    insert_differential(target, rep, {}, s.part.mesh.bounding_box().diagonal());
    float worst = 0;
    for (std::size_t v = 0; v < cut.vertex_count(); ++v) worst = std::max(worst, distance(target.mesh().positions[v], s.mesh.positions[v]));
    EXPECT_LT(worst, 0.01f * s.part.mesh.bounding_box().diagonal());
}

TEST(Insertion, ClosedDropletIsCutAndCopiedBack)
{
    TriangleMesh scene = test::flat_grid(21, 2.0f);
    const TriangleMesh drop = test::icosphere(3, 0.1f, {0.2f, 0.1f, 0.5f});
    InsertionTarget with_drop(scene);
    insert_mesh(with_drop, drop, {});
    const TriangleMesh frame = with_drop.mesh();
    const VertexAdjacency adjacency = vertex_adjacency(frame);
    std::vector<std::int32_t> labels(frame.vertex_count(), -1);
    for (std::size_t v = scene.vertex_count(); v < frame.vertex_count(); ++v) labels[v] = 0;
    const MeshPart part = extract_part(frame, adjacency, labels, 0);
    EXPECT_EQ(part.mesh.vertex_count(), drop.vertex_count());
    const TriangleMesh cut = cut_part(frame, part, RepresentationKind::mesh);
    EXPECT_EQ(cut.vertex_count(), scene.vertex_count());
    EXPECT_EQ(cut.positions, scene.positions);
    EXPECT_EQ(cut.triangles, scene.triangles);
    InsertionTarget back(cut);
    insert_mesh(back, part.mesh, {});
    EXPECT_EQ(back.mesh().positions, frame.positions);
    EXPECT_EQ(back.mesh().triangles, frame.triangles);
}

TEST(Insertion, NearestVertexUsesTheIndex)
{
    const TriangleMesh plane = test::flat_grid(11, 1.0f);
    InsertionTarget target(plane);
    for (std::uint32_t v = 0; v < plane.vertex_count(); v += 7)
        EXPECT_EQ(target.nearest_vertex(plane.positions[v] + Vec3f{0.01f, -0.01f, 0.2f}), v);
}

TEST(Placement, InverseAndRotation)
{
    Placement p;
    p.pivot = {1, 2, 3};
    p.translation = {0.5f, 0, -1};
    const float c = std::cos(0.3f), s = std::sin(0.3f);
    p.rotation = normalized(Quat{c, 0, 0, s});
    p.scale = {2, 1, 0.5f};
    const Vec3f x{0.3f, -0.7f, 2.0f};
    const Vec3f y = p.apply(x);
    // Rotation by 0.6 rad about z of the scaled offset, computed by hand.
    const Vec3f d{(x.x - 1) * 2, (x.y - 2) * 1, (x.z - 3) * 0.5f};
    const float a = 0.6f;
    const Vec3f expected{std::cos(a) * d.x - std::sin(a) * d.y + 1.5f, std::sin(a) * d.x + std::cos(a) * d.y + 2, d.z + 2};
    EXPECT_NEAR(y.x, expected.x, 1e-5f);
    EXPECT_NEAR(y.y, expected.y, 1e-5f);
    EXPECT_NEAR(y.z, expected.z, 1e-5f);
    const Quat r = rotation_between(normalized(Vec3f{1, 2, 3}), normalized(Vec3f{-2, 0.5f, 1}));
    const Vec3f rotated = r.rotate(normalized(Vec3f{1, 2, 3}));
    EXPECT_NEAR(distance(rotated, normalized(Vec3f{-2, 0.5f, 1})), 0.0f, 1e-5f);
    EXPECT_NEAR(distance(rotation_between({0, 0, 1}, {0, 0, -1}).rotate({0, 0, 1}), {0, 0, -1}), 0.0f, 1e-5f);
}

// ---- overhangs: the relative mesh, and the stitched mesh of version 1.1 files ----------------

namespace {

/// The bump with its sides pushed outward in proportion to its height, r -> r (1 + 4 bump / h):
/// beyond r = sigma the radius shrinks again as it rises, so the sides overhang the plane. (The
/// stamp holds vector displacements from the flat S', so it can follow such an overhang given
/// texels enough; represent() gives it 8 a side, which it cannot, so that the per-frame choice
/// falls back to the relative mesh.)
struct Mushroom {
    TriangleMesh mesh;
    VertexAdjacency adjacency;
    std::vector<std::int32_t> labels;
    Mushroom()
    {
        mesh = bump_plane();
        labels = disc_labels(mesh, 3.5f * sigma);  // on the plane's own (x, y), before the warp
        for (Vec3f& p : mesh.positions) {
            const float k = 1 + 4 * p.z / h;
            p = {p.x * k, p.y * k, p.z};
        }
        adjacency = vertex_adjacency(mesh);
    }
    /// The part as copy takes it (feature_part: the disc is convex, so nothing is added).
    MeshPart part() const { return feature_part(mesh, adjacency, labels, 0); }
    /// The same part as a version 1.1 stitched mesh frame.
    ClipFrame stitched() const
    {
        const MeshPart p = part();
        ClipFrame fr;
        fr.kind = RepresentationKind::stitched_mesh;
        fr.mesh = p.mesh;
        fr.boundary_loops = boundary_loops(p.mesh);
        fr.bbox = p.mesh.bounding_box();
        fr.stats.center = {0, 0, 0};
        return fr;
    }
    ClipFrame represent() const
    {
        auto raster = cpu_rasterizer();
        RepresentationOptions coarse;
        coarse.stamp.max_resolution = 8;
        return represent_frame_feature(mesh, adjacency, labels, 0, {}, 0, *raster, 2.83f, ClipBase{}, coarse);
    }
};

/// Every vertex of `before` that is farther than `margin` (in x, y) from the box is in `after` at
/// the same place.
void expect_kept_outside(const TriangleMesh& before, const TriangleMesh& after, const BoundingBox& box, float margin)
{
    InsertionTarget index(after);
    std::size_t checked = 0;
    for (const Vec3f& p : before.positions) {
        const float dx = std::max({box.min.x - p.x, p.x - box.max.x, 0.0f});
        const float dy = std::max({box.min.y - p.y, p.y - box.max.y, 0.0f});
        if (std::hypot(dx, dy) <= margin) continue;
        ASSERT_EQ(after.positions[index.nearest_vertex(p)], p) << "a vertex outside the pasted box plus one ring changed";
        ++checked;
    }
    EXPECT_GT(checked, before.vertex_count() / 4);
}

} // namespace

TEST(RelativeMesh, AnOverhangIsARelativeMeshAndComesBackExactly)
{
    const Mushroom m;
    const ClipFrame fr = m.represent();
    ASSERT_EQ(fr.kind, RepresentationKind::relative_mesh) << fr.stamp_error << " " << fr.round_trip_error;
    EXPECT_GT(fr.stamp_error, 0.01f) << "8 texels a side cannot hold the overhang";
    EXPECT_LE(fr.round_trip_error, 1e-6f);
    ASSERT_EQ(fr.boundary_loops.size(), 1u);
    const MeshPart part = m.part();
    EXPECT_EQ(fr.mesh.positions, part.mesh.positions);
    ASSERT_EQ(fr.base_positions.size(), fr.mesh.vertex_count());
    // The base: the border's own vertices (on the bump's tail, below h / 100), and inside the
    // membrane they span lowered onto the calm plane around the bump (z = 0 to float precision:
    // the Gaussian is below 1e-9 at the grid's flat part), fully from base_blend_rings rings in.
    // So every base height lies between 0 and the border's highest (the membrane's maximum
    // principle), and the bump's centre stands on z = 0.
    float high = -INFINITY;
    for (std::uint32_t v : fr.boundary_loops[0]) {
        EXPECT_TRUE(part.fixed[v]);
        EXPECT_EQ(fr.base_positions[v], fr.mesh.positions[v]);
        high = std::max(high, fr.mesh.positions[v].z);
    }
    EXPECT_LT(high, h / 100);
    std::size_t centre = 0;
    for (std::size_t i = 0; i < fr.mesh.vertex_count(); ++i) {
        const Vec3f& b = fr.base_positions[i];
        EXPECT_GE(b.z, -1e-6f);
        EXPECT_LE(b.z, high + 1e-6f);
        auto radius = [&](std::size_t k) { return std::hypot(fr.mesh.positions[k].x, fr.mesh.positions[k].y); };
        if (radius(i) < radius(centre)) centre = i;
    }
    EXPECT_NEAR(fr.base_positions[centre].z, 0.0f, 1e-6f);

    InsertionTarget target(cut_part(m.mesh, part, fr.kind));
    const InsertionReport report = insert_clip_frame(target, fr, {});
    EXPECT_EQ(report.stitched_loops, 1u);
    EXPECT_EQ(report.open_loops, 0u);
    const TriangleMesh& out = target.mesh();
    validate(out, "restored");
    const test::MeshCheck before = test::check_mesh(m.mesh), after = test::check_mesh(out);
    EXPECT_EQ(after.boundary_loops, before.boundary_loops) << "no crack, no gap";
    EXPECT_EQ(after.non_manifold_edges, 0u);
    EXPECT_EQ(after.inconsistent_edges, 0u);
    EXPECT_EQ(after.degenerate_triangles, 0u);
    EXPECT_LE(test::symmetric_hausdorff(out, m.mesh), 1e-5f * fr.bbox.diagonal());
}

TEST(RelativeMesh, PastedOnAWavyTargetItFollowsTheSurfaceAndKeepsItsOverhang)
{
    // A plane with a long wave z = a sin(k x) (wavelength 2, amplitude 0.15, grid spacing 0.025):
    // seated where the surface rises, the border lies on the wave and the mushroom stands on it,
    // its cap as far above the surface as on the flat plane it came from.
    const Mushroom m;
    const ClipFrame fr = m.represent();
    ASSERT_EQ(fr.kind, RepresentationKind::relative_mesh);
    TriangleMesh wave = test::flat_grid(121, 3.0f);
    const float a = 0.15f, k = 3.14159265f;
    auto height = [&](float x) { return a * std::sin(k * x); };
    for (Vec3f& p : wave.positions) p.z = height(p.x);
    for (float x0 : {0.0f, 0.5f, -0.4f}) {
        SCOPED_TRACE("at x = " + std::to_string(x0));
        Placement placement;
        placement.translation = {x0, 0.1f, 0};
        InsertionTarget target(wave);
        const InsertionReport report = insert_clip_frame(target, fr, placement);
        EXPECT_EQ(report.open_loops, 0u);
        const TriangleMesh& out = target.mesh();
        const test::MeshCheck c = test::check_mesh(out);
        EXPECT_EQ(c.boundary_loops, 1u) << "the wave's own border only";
        EXPECT_EQ(c.non_manifold_edges, 0u);
        EXPECT_EQ(c.inconsistent_edges, 0u);
        EXPECT_EQ(c.degenerate_triangles, 0u);
        // Every vertex of the result lies on the wave, or as far above the wave under the placed
        // base point as the source vertex was above its own base (the plane, z = 0), within the
        // tilt the surface gives the offsets (the wave's slope under the footprint is at most ak).
        std::size_t feature = 0;
        float worst = 0;
        for (std::size_t i = 0; i < fr.mesh.vertex_count(); ++i) {
            const Vec3f base = placement.apply(fr.base_positions[i]);
            const Vec3f offset = fr.mesh.positions[i] - fr.base_positions[i];
            const Vec3f expected = Vec3f{base.x, base.y, height(base.x)} + offset;
            // Find the vertex appended for i: the nearest result vertex to where it should be.
            float best = INFINITY;
            for (const Vec3f& p : out.positions) best = std::min(best, distance(p, expected));
            worst = std::max(worst, best / std::max(norm(offset), 0.05f * h));  // tiny offsets against a twentieth of the bump
            ++feature;
        }
        EXPECT_GT(feature, 100u);
        // The slope bounds it, plus the grid's linear interpolation of the sine (a k^2 s^2 / 8 =
        // 1.2e-4 at spacing s = 0.025, over the smallest offset measured, h / 20).
        const float interpolation = a * k * k * 0.025f * 0.025f / 8 / (0.05f * h);
        EXPECT_LE(worst, a * k + interpolation) << "an offset turned by more than the surface's slope";
        // The cap keeps its overhang: some vertices lie outside the footprint and above the
        // surface by more than half the cap's height.
        const float cap = fr.bbox.max.z;
        std::size_t overhanging = 0;
        for (const Vec3f& p : out.positions) overhanging += p.z - height(p.x) > 0.5f * cap && std::hypot(p.x - x0, p.y - 0.1f) > 3.5f * sigma * 0.9f;
        EXPECT_GT(overhanging, 0u);
    }
}

TEST(RelativeMesh, PastedElsewhereWithTransformsItIsWatertightAndConfined)
{
    const Mushroom m;
    const ClipFrame fr = m.represent();
    ASSERT_EQ(fr.kind, RepresentationKind::relative_mesh);
    const TriangleMesh flat = test::flat_grid(121, 3.0f);
    const float spacing = 3.0f / 120;
    const float c = std::cos(0.2618f), s = std::sin(0.2618f);  // 30 degrees, halved
    struct Case {
        const char* name;
        Vec3f translation;
        Quat rotation;
        Vec3f scale;
    };
    const Case cases[] = {
        {"translated", {0.5f, -0.4f, 0}, {}, {1, 1, 1}},
        {"rotated about z", {-0.3f, 0.2f, 0}, {c, 0, 0, s}, {1, 1, 1}},
        {"scaled by 2", {0, 0, 0}, {}, {2, 2, 2}},
        {"scaled non-uniformly", {0.2f, 0, 0}, {}, {1.5f, 0.7f, 1.2f}},
        {"mirrored", {0, 0.3f, 0}, {}, {-1, 1, 1}},
        {"based above the plane", {0, 0, 0.05f}, {}, {0.6f, 0.6f, 0.6f}},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.name);
        Placement placement{{}, k.translation, k.rotation, k.scale};
        InsertionTarget target(flat);
        const InsertionReport report = insert_clip_frame(target, fr, placement);
        const TriangleMesh& out = target.mesh();
        validate(out, k.name);
        EXPECT_EQ(report.open_loops, 0u);
        EXPECT_EQ(report.stitched_loops, 1u);
        EXPECT_GT(report.removed_vertices, 10u);
        const test::MeshCheck check = test::check_mesh(out);
        EXPECT_EQ(check.boundary_loops, 1u) << "the plane's own border is the only boundary";
        EXPECT_EQ(check.boundary_edges, test::boundary_edge_count(flat));
        EXPECT_EQ(check.non_manifold_edges, 0u);
        EXPECT_EQ(check.inconsistent_edges, 0u);
        EXPECT_EQ(check.degenerate_triangles, 0u);
        // Seated: the border lies on the plane (z = 0) wherever the base was placed, and nothing
        // of the plane moves beyond the placed footprint and one ring.
        for (std::uint32_t v : fr.boundary_loops[0]) {
            const Vec3f b = placement.apply(fr.base_positions[v]);
            float best = INFINITY;
            for (const Vec3f& p : out.positions) best = std::min(best, distance(p, Vec3f{b.x, b.y, 0}));
            EXPECT_LE(best, 1e-5f);
        }
        BoundingBox box;
        for (const Vec3f& p : fr.base_positions) box.add(placement.apply(p));
        expect_kept_outside(flat, out, box, 2 * spacing);
    }
}

TEST(StitchedMesh, AnOverhangComesBackExactly)
{
    // Version 1.1 clips hold stitched meshes; they still paste as before.
    const Mushroom m;
    const ClipFrame fr = m.stitched();
    ASSERT_EQ(fr.boundary_loops.size(), 1u);
    const MeshPart part = m.part();
    for (std::uint32_t v : fr.boundary_loops[0]) EXPECT_TRUE(part.fixed[v]);
    const TriangleMesh cut = cut_part(m.mesh, part, fr.kind);
    InsertionTarget target(cut);
    const InsertionReport report = insert_clip_frame(target, fr, {});
    EXPECT_EQ(report.stitched_loops, 1u);
    EXPECT_EQ(report.open_loops, 0u);
    const TriangleMesh& out = target.mesh();
    validate(out, "restored");
    EXPECT_EQ(out.vertex_count(), m.mesh.vertex_count());
    EXPECT_EQ(out.triangles.size(), m.mesh.triangles.size());
    EXPECT_EQ(test::boundary_edge_count(out), test::boundary_edge_count(m.mesh)) << "no crack, no gap";
    EXPECT_LE(test::symmetric_hausdorff(out, m.mesh), 1e-5f * fr.bbox.diagonal());
}

TEST(StitchedMesh, PastedElsewhereWithTransformsItIsWatertightAndConfined)
{
    const Mushroom m;
    const ClipFrame fr = m.stitched();
    const TriangleMesh flat = test::flat_grid(121, 3.0f);
    const float spacing = 3.0f / 120;
    const Vec3f pivot = fr.stats.center;
    struct Case {
        const char* name;
        Vec3f translation;
        Quat rotation;
        Vec3f scale;
    };
    const float c = std::cos(0.2618f), s = std::sin(0.2618f);  // 30 degrees, halved
    const Case cases[] = {
        {"translated", {0.5f, -0.4f, 0}, {}, {1, 1, 1}},
        {"rotated about z", {-0.3f, 0.2f, 0}, {c, 0, 0, s}, {1, 1, 1}},
        {"tilted 10 degrees", {0.1f, 0.1f, 0}, normalized(Quat{std::cos(0.0873f), std::sin(0.0873f), 0, 0}), {1, 1, 1}},
        {"scaled by 2", {0, 0, 0}, {}, {2, 2, 2}},
        {"scaled non-uniformly", {0.2f, 0, 0}, {}, {1.5f, 0.7f, 1.2f}},
        {"mirrored", {0, 0.3f, 0}, {}, {-1, 1, 1}},
        {"lifted above the plane", {0, 0, 0.05f}, {}, {0.6f, 0.6f, 0.6f}},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.name);
        Placement placement{pivot, k.translation, k.rotation, k.scale};
        InsertionTarget target(flat);
        const InsertionReport report = insert_clip_frame(target, fr, placement);
        const TriangleMesh& out = target.mesh();
        validate(out, k.name);  // indices in range, positions finite
        EXPECT_EQ(report.open_loops, 0u);
        EXPECT_EQ(report.stitched_loops, 1u);
        EXPECT_GT(report.removed_vertices, 10u);
        // Watertight where the input was: the plane's own border is the only boundary left.
        EXPECT_EQ(test::boundary_edge_count(out), test::boundary_edge_count(flat));
        // No two triangles of the result hold the same directed edge (a consistent orientation).
        std::vector<std::uint64_t> directed;
        for (const Triangle& t : out.triangles)
            for (int e = 0; e < 3; ++e) directed.push_back(std::uint64_t(t[e]) << 32 | t[(e + 1) % 3]);
        std::sort(directed.begin(), directed.end());
        EXPECT_EQ(std::adjacent_find(directed.begin(), directed.end()), directed.end());
        // Nothing moves beyond the placed part's extent, widened by its tilt (the region is taken
        // along the loops' normal, up to L/2 from their plane) and one ring.
        BoundingBox box;
        Vec3f area{};
        for (const Vec3f& p : fr.mesh.positions) box.add(placement.apply(p));
        for (const Triangle& t : fr.mesh.triangles)
            area += cross(placement.apply(fr.mesh.positions[t[1]]) - placement.apply(fr.mesh.positions[t[0]]),
                          placement.apply(fr.mesh.positions[t[2]]) - placement.apply(fr.mesh.positions[t[0]]));
        const float tilt = std::sqrt(std::max(0.0f, 1 - normalized(area).z * normalized(area).z));
        expect_kept_outside(flat, out, box, 0.5f * box.diagonal() * tilt + 2 * spacing);
    }
}

TEST(Clip, MemoryBytesCountEveryFramesMeshLoopsBaseAndStamps)
{
    Clip clip;
    const std::size_t empty = clip.memory_bytes();
    EXPECT_GE(empty, sizeof(Clip));

    ClipFeature f;
    f.frames.resize(2);
    f.frames[0].mesh.positions.resize(1000);
    f.frames[0].mesh.triangles.resize(500);
    f.frames[0].boundary_loops = {std::vector<std::uint32_t>(100)};
    f.frames[0].base_positions.resize(1000);
    f.frames[1].kind = RepresentationKind::differential;
    f.frames[1].differential.displacement.texels.resize(64 * 64 * 3);
    f.frames[1].differential.normal.texels.resize(64 * 64 * 3);
    f.frames[1].differential.support.texels.resize(64 * 64);
    clip.features.push_back(f);
    // The payloads alone, each counted once: positions and base points (12 B), triangles (12 B),
    // the loop's indices (4 B) and the stamp's seven channels of floats.
    const std::size_t payload = 1000 * 12 * 2 + 500 * 12 + 100 * 4 + 64 * 64 * 7 * 4;
    EXPECT_GE(clip.memory_bytes() - empty, payload);
    EXPECT_LE(clip.memory_bytes() - empty, payload + 4 * sizeof(ClipFrame) + 1024) << "no more than the frames' own structs";
}
