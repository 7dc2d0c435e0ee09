// Longest-edge refinement (geometry/refinement.h) on grids with known answers: where it is asked
// for every edge ends up short enough, nothing else moves, the mesh stays conforming and its
// triangles well shaped; and a stamp pasted on a target four times coarser than its source.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mesh_checks.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/refinement.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/representation.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

constexpr float h = 0.2f, sigma = 0.15f;
float bump(float x, float y) { return h * std::exp(-(x * x + y * y) / (2 * sigma * sigma)); }

/// A Gaussian bump (h 0.2, sigma 0.15) on a 0.025 grid, copied as a stamp, and L(F).
std::pair<DifferentialRepresentation, float> bump_stamp()
{
    const TriangleMesh source = test::grid(81, 2.0f, bump);
    std::vector<std::int32_t> labels(source.vertex_count(), -1);
    for (std::size_t v = 0; v < source.vertex_count(); ++v)
        if (std::hypot(source.positions[v].x, source.positions[v].y) <= 3.5f * sigma) labels[v] = 0;
    const VertexAdjacency adjacency = vertex_adjacency(source);
    const MeshPart part = extract_part(source, adjacency, labels, 0);
    auto raster = cpu_rasterizer();
    return {build_differential(part, smooth_interior(part.mesh, part.fixed), *raster, 2.83f), part.mesh.bounding_box().diagonal()};
}

/// The smallest angle of a triangle, in degrees.
float smallest_angle(const TriangleMesh& m, const Triangle& t)
{
    float smallest = 180;
    for (int c = 0; c < 3; ++c) {
        const Vec3f a = m.positions[t[(c + 1) % 3]] - m.positions[t[c]], b = m.positions[t[(c + 2) % 3]] - m.positions[t[c]];
        const float cosine = dot(a, b) / (norm(a) * norm(b));
        smallest = std::min(smallest, std::acos(std::clamp(cosine, -1.0f, 1.0f)) * 180 / 3.14159265f);
    }
    return smallest;
}

} // namespace

TEST(Refinement, EdgesInsideADiscBecomeShortAndTheRestStays)
{
    // A 21 x 21 grid of spacing 0.1 (diagonals 0.14); inside a disc of radius 0.4 edges are to be
    // at most 0.02.
    const TriangleMesh before = test::flat_grid(21, 2.0f);
    TriangleMesh mesh = before;
    auto inside = [](const Vec3f& p) { return std::hypot(p.x, p.y) <= 0.4f; };
    RefinementOptions options;
    options.max_edge = [&](const Vec3f& p) { return inside(p) ? 0.02f : INFINITY; };
    const RefinementReport report = refine(mesh, options);
    EXPECT_FALSE(report.budget_reached);
    EXPECT_GT(report.new_vertices, 500u);
    EXPECT_EQ(mesh.vertex_count(), before.vertex_count() + report.new_vertices);
    for (std::size_t v = 0; v < before.vertex_count(); ++v) ASSERT_EQ(mesh.positions[v], before.positions[v]);

    float worst_inside = 0, smallest = 180;
    for (const Triangle& t : mesh.triangles) {
        for (int c = 0; c < 3; ++c) {
            const Vec3f &a = mesh.positions[t[c]], &b = mesh.positions[t[(c + 1) % 3]];
            if (inside((a + b) * 0.5f)) worst_inside = std::max(worst_inside, distance(a, b));
        }
        smallest = std::min(smallest, smallest_angle(mesh, t));
        // Counter-clockwise seen from +z, as the grid's were.
        const Vec3f n = cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
        ASSERT_GT(n.z, 0);
    }
    EXPECT_LE(worst_inside, 0.02f);
    // Longest-edge bisection of right isosceles triangles makes only right isosceles ones.
    EXPECT_GE(smallest, 44.9f);
    const test::MeshCheck c = test::check_mesh(mesh);
    EXPECT_EQ(c.boundary_loops, 1u) << "conforming: no T-junction opens a crack";
    EXPECT_EQ(c.non_manifold_edges, 0u);
    EXPECT_EQ(c.inconsistent_edges, 0u);
    EXPECT_EQ(c.degenerate_triangles, 0u);
    // Far from the disc the triangles are the grid's own (beyond the propagation: a corner cell).
    std::size_t kept = 0;
    for (const Triangle& t : before.triangles)
        if (std::hypot(before.positions[t[0]].x, before.positions[t[0]].y) > 0.9f)
            kept += std::find(mesh.triangles.begin(), mesh.triangles.end(), t) != mesh.triangles.end();
    EXPECT_GT(kept, 100u);
}

TEST(Refinement, AttributesAreInterpolatedAndTheBudgetHolds)
{
    TriangleMesh mesh = test::flat_grid(11, 1.0f);
    VertexAttribute x{"x", 1, {}};
    for (const Vec3f& p : mesh.positions) x.values.push_back(p.x);
    mesh.attributes.push_back(x);
    RefinementOptions options;
    options.max_edge = [](const Vec3f&) { return 0.01f; };
    options.max_new_vertices = 100;
    const RefinementReport report = refine(mesh, options);
    EXPECT_TRUE(report.budget_reached);
    EXPECT_EQ(report.new_vertices, 100u);
    ASSERT_EQ(mesh.attributes[0].values.size(), mesh.vertex_count());
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) EXPECT_NEAR(mesh.attributes[0].values[v], mesh.positions[v].x, 1e-6f);
    EXPECT_EQ(test::check_mesh(mesh).boundary_loops, 1u) << "stopped at the budget, still conforming";
}

TEST(Refinement, RefusesANonPositiveEdgeLength)
{
    TriangleMesh mesh = test::flat_grid(3, 1.0f);
    RefinementOptions options;
    options.max_edge = [](const Vec3f&) { return 0.0f; };
    EXPECT_THROW(refine(mesh, options), UsageError);
    options.max_edge = nullptr;
    EXPECT_THROW(refine(mesh, options), UsageError);
}

TEST(Refinement, AStampOnACoarseTargetFindsVerticesToMove)
{
    // The bump stamp pasted on a plane of spacing 0.1 offset by half a cell: the plane's own
    // vertices miss the peak by 0.07, where the bump is 10% lower; refined, the pasted bump
    // matches the analytic one.
    const auto [stamp, length] = bump_stamp();
    Placement placement;
    placement.translation = {0.05f, 0.05f, 0};
    InsertionTarget target(test::flat_grid(21, 2.0f));
    const std::size_t coarse = target.mesh().vertex_count();
    insert_differential(target, stamp, placement, length);
    const TriangleMesh& out = target.mesh();
    EXPECT_GT(out.vertex_count(), coarse + 500) << "the plane was refined under the stamp";
    float peak = 0, worst = 0;
    for (const Vec3f& p : out.positions) {
        peak = std::max(peak, p.z);
        if (std::hypot(p.x - 0.05f, p.y - 0.05f) < 2.5f * sigma) worst = std::max(worst, std::fabs(p.z - bump(p.x - 0.05f, p.y - 0.05f)));
    }
    std::printf("refined to %zu vertices (from %zu): peak %.4f of h %.3f, worst %.5f\n", out.vertex_count(), coarse, peak, h, worst);
    EXPECT_GT(peak, 0.98f * h);
    EXPECT_LT(worst, 0.03f * h);
    const test::MeshCheck c = test::check_mesh(out);
    EXPECT_EQ(c.boundary_loops, 1u);
    EXPECT_EQ(c.non_manifold_edges, 0u);
    EXPECT_EQ(c.degenerate_triangles, 0u);

    // A target as fine as the source is left as it is (a paste back in place keeps its vertices).
    InsertionTarget same(test::flat_grid(81, 2.0f));
    insert_differential(same, stamp, placement, length);
    EXPECT_EQ(same.mesh().vertex_count(), std::size_t(81 * 81));
}

TEST(Refinement, OverlappingStampsOnACoarseTargetAddUpOnOneRefinedMesh)
{
    // Two pastes of the bump 0.3 apart on the coarse plane, through the edit model: the plane is
    // refined under both before either moves it, and the result is the sum of the two bumps.
    const auto [stamp, length] = bump_stamp();
    auto clip = std::make_shared<Clip>();
    ClipFrame frame;
    frame.kind = RepresentationKind::differential;
    frame.differential = stamp;
    frame.bbox.add(Vec3f{-0.5f, -0.5f, 0});
    frame.bbox.add(Vec3f{0.5f, 0.5f, h});
    clip->features.push_back({0, 0, 0, {frame}});
    FrameStore plane("plane", {test::flat_grid(21, 2.0f)});
    EditModel model(plane);
    const Vec3f centres[] = {{-0.15f, 0.05f, 0}, {0.15f, 0.05f, 0}};
    for (const Vec3f& c : centres) {
        PasteParameters p;
        p.position = c;
        model.add(PasteEdit{{clip, "bump", 0}, p});
    }
    const TriangleMesh& out = *model.frame(0);
    EXPECT_GT(out.vertex_count(), std::size_t(21 * 21 + 500));
    float worst = 0;
    for (const Vec3f& p : out.positions)
        if (std::fabs(p.x) < 0.4f && std::fabs(p.y - 0.05f) < 0.3f)
            worst = std::max(worst, std::fabs(p.z - bump(p.x - centres[0].x, p.y - centres[0].y) - bump(p.x - centres[1].x, p.y - centres[1].y)));
    EXPECT_LT(worst, 0.04f * h);
    const test::MeshCheck c = test::check_mesh(out);
    EXPECT_EQ(c.boundary_loops, 1u);
    EXPECT_EQ(c.non_manifold_edges, 0u);
    EXPECT_EQ(c.degenerate_triangles, 0u);
}
