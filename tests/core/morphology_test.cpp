// Mathematical morphology on vertex sets (appendix B), set operations and painting. Expected sets are
// derived in the tests themselves from the triangle list or from the grid's closed-form hop distance.

#include "stsculpt/features/morphology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <set>
#include <string>

#include "stsculpt/error.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace stsculpt {
namespace {

// Deterministic pseudo-random mask with roughly `percent` % members.
VertexMask scattered_mask(std::size_t n, unsigned percent, std::uint32_t seed)
{
    VertexMask mask(n);
    std::uint32_t state = seed;
    for (auto& m : mask) {
        state = state * 1664525u + 1013904223u;
        m = (state >> 8) % 100 < percent ? 1 : 0;
    }
    return mask;
}

bool is_subset(const VertexMask& a, const VertexMask& b)
{
    for (std::size_t v = 0; v < a.size(); ++v)
        if (a[v] != 0 && b[v] == 0) return false;
    return true;
}

VertexMask complement(const VertexMask& a)
{
    VertexMask out(a.size());
    for (std::size_t v = 0; v < a.size(); ++v) out[v] = a[v] != 0 ? 0 : 1;
    return out;
}

// Border from the face list: a member is on the border when some triangle joins it to a non-member.
VertexMask border_from_triangles(const TriangleMesh& mesh, const VertexMask& region)
{
    VertexMask out(region.size(), 0);
    for (const Triangle& t : mesh.triangles) {
        const bool mixed = !(region[t[0]] == region[t[1]] && region[t[1]] == region[t[2]]);
        if (mixed)
            for (std::uint32_t v : t)
                if (region[v] != 0) out[v] = 1;
    }
    return out;
}

// Graph hops between grid points (i, j) of flat_grid, whose cells are split along the (1, 1)
// diagonal: steps are (±1, 0), (0, ±1) and ±(1, 1), so a displacement whose components share a sign
// takes max(|dx|, |dy|) steps and one with opposite signs |dx| + |dy|.
int grid_hops(int dx, int dy)
{
    if ((dx >= 0) == (dy >= 0) || dx == 0 || dy == 0) return std::max(std::abs(dx), std::abs(dy));
    return std::abs(dx) + std::abs(dy);
}

TEST(Morphology, BorderMatchesTrianglesAndErosionRemovesIt)
{
    const TriangleMesh mesh = test::icosphere(3);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    for (unsigned percent : {10u, 50u, 90u}) {
        const VertexMask region = scattered_mask(mesh.vertex_count(), percent, percent);
        const VertexMask expected_border = border_from_triangles(mesh, region);
        EXPECT_EQ(border(region, adj), expected_border);
        VertexMask region_minus_border(region.size());
        for (std::size_t v = 0; v < region.size(); ++v)
            region_minus_border[v] = region[v] != 0 && expected_border[v] == 0 ? 1 : 0;
        EXPECT_EQ(erosion(region, adj), region_minus_border) << percent << "%";
    }
}

TEST(Morphology, DilatingOneVertexGivesItsOneRing)
{
    const TriangleMesh mesh = test::icosphere(2);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    for (std::uint32_t seed : {0u, 5u, 17u, 100u, 161u}) {
        VertexMask region(mesh.vertex_count(), 0);
        region[seed] = 1;
        std::set<std::uint32_t> expected{seed};
        for (const Triangle& t : mesh.triangles)
            if (t[0] == seed || t[1] == seed || t[2] == seed) expected.insert(t.begin(), t.end());
        const VertexMask grown = dilation(region, adj);
        std::set<std::uint32_t> got;
        for (std::uint32_t v = 0; v < grown.size(); ++v)
            if (grown[v] != 0) got.insert(v);
        EXPECT_EQ(got, expected) << "seed " << seed;
        // An icosphere vertex has 5 (original corners) or 6 neighbours.
        EXPECT_TRUE(got.size() == 6 || got.size() == 7);
    }
}

TEST(Morphology, DilationOfOrderKOnGridIsTheHexagonOfRadiusK)
{
    const int n = 31;
    const TriangleMesh mesh = test::flat_grid(n, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const int ci = 15, cj = 15;
    VertexMask region(mesh.vertex_count(), 0);
    region[std::size_t(cj * n + ci)] = 1;
    for (int k = 0; k <= 10; ++k) {
        const VertexMask grown = dilation(region, adj, k);
        // Closed form for this triangulation: 1 + 6 + 12 + ... = 3k(k + 1) + 1 vertices.
        EXPECT_EQ(member_count(grown), std::size_t(3 * k * (k + 1) + 1)) << "k = " << k;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                ASSERT_EQ(grown[std::size_t(j * n + i)] != 0, grid_hops(i - ci, j - cj) <= k)
                    << "k = " << k << " at (" << i << ", " << j << ")";
    }
}

TEST(Morphology, ErosionOfOrderKOnGridRemovesTheHexagonAroundAHole)
{
    const int n = 25;
    const TriangleMesh mesh = test::flat_grid(n, 2.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const int hi = 9, hj = 14;
    VertexMask region(mesh.vertex_count(), 1);
    region[std::size_t(hj * n + hi)] = 0;
    for (int k = 0; k <= 6; ++k) {
        const VertexMask eroded = erosion(region, adj, k);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                ASSERT_EQ(eroded[std::size_t(j * n + i)] != 0, grid_hops(i - hi, j - hj) > k)
                    << "k = " << k << " at (" << i << ", " << j << ")";
    }
}

TEST(Morphology, OrderKEqualsKSingleSteps)
{
    const TriangleMesh mesh = test::icosphere(3);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexMask region = scattered_mask(mesh.vertex_count(), 40, 7);
    VertexMask dil = region, ero = region;
    for (int k = 1; k <= 4; ++k) {
        dil = dilation(dil, adj);
        ero = erosion(ero, adj);
        EXPECT_EQ(dilation(region, adj, k), dil) << k;
        EXPECT_EQ(erosion(region, adj, k), ero) << k;
    }
}

TEST(Morphology, OpeningAndClosingBracketTheRegion)
{
    for (const TriangleMesh& mesh : {test::icosphere(3), test::flat_grid(40, 1.0f)}) {
        const VertexAdjacency adj = vertex_adjacency(mesh);
        for (unsigned percent : {20u, 60u, 85u}) {
            const VertexMask region = scattered_mask(mesh.vertex_count(), percent, 3 * percent);
            for (int k = 1; k <= 3; ++k) {
                const VertexMask opened = opening(region, adj, k), closed = closing(region, adj, k);
                EXPECT_TRUE(is_subset(opened, region)) << percent << "% k = " << k;
                EXPECT_TRUE(is_subset(region, closed)) << percent << "% k = " << k;
                // Idempotence, a defining property of openings and closings.
                EXPECT_EQ(opening(opened, adj, k), opened);
                EXPECT_EQ(closing(closed, adj, k), closed);
                EXPECT_TRUE(is_subset(erosion(region, adj, k), region));
                EXPECT_TRUE(is_subset(region, dilation(region, adj, k)));
            }
        }
    }
}

TEST(Morphology, OpeningAndClosingAreTheComposedSweeps)
{
    // Their definitions, dil^k(ero^k(R)) and ero^k(dil^k(R)): the fused forms only look at the
    // first sweep's outermost level. Orders up to 12 on the 642-vertex sphere let the first sweep
    // fill the whole mesh or empty it, which leaves no border for the second.
    for (const TriangleMesh& mesh : {test::icosphere(3), test::flat_grid(40, 1.0f)}) {
        const VertexAdjacency adj = vertex_adjacency(mesh);
        for (unsigned percent : {0u, 3u, 20u, 60u, 97u, 100u}) {
            const VertexMask region = scattered_mask(mesh.vertex_count(), percent, 5 * percent + 1);
            for (int k : {0, 1, 2, 4, 12}) {
                EXPECT_EQ(opening(region, adj, k), dilation(erosion(region, adj, k), adj, k)) << percent << "% k = " << k;
                EXPECT_EQ(closing(region, adj, k), erosion(dilation(region, adj, k), adj, k)) << percent << "% k = " << k;
            }
        }
    }
}

TEST(Morphology, ErosionIsDualToDilation)
{
    const TriangleMesh mesh = test::flat_grid(30, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexMask region = scattered_mask(mesh.vertex_count(), 55, 11);
    for (int k = 1; k <= 3; ++k)
        EXPECT_EQ(erosion(region, adj, k), complement(dilation(complement(region), adj, k)));
}

TEST(Morphology, ErodingTheWholeMeshKeepsItWhole)
{
    // Closed sphere: nothing outside. Open grid: the mesh boundary is not a non-member neighbour.
    for (const TriangleMesh& mesh : {test::icosphere(2), test::flat_grid(10, 1.0f)}) {
        const VertexAdjacency adj = vertex_adjacency(mesh);
        const VertexMask all(mesh.vertex_count(), 1);
        EXPECT_EQ(erosion(all, adj, 5), all);
        EXPECT_EQ(member_count(border(all, adj)), 0u);
    }
}

TEST(Morphology, IsolatedMemberSurvivesDilationAndErosion)
{
    TriangleMesh mesh = test::flat_grid(4, 1.0f);
    mesh.positions.push_back({5, 5, 5});  // a vertex no face uses
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexMask region(mesh.vertex_count(), 0);
    region.back() = 1;
    EXPECT_EQ(dilation(region, adj, 3), region);
    EXPECT_EQ(erosion(region, adj, 3), region);
}

TEST(Morphology, NonBinaryMaskValuesAreMembers)
{
    const TriangleMesh mesh = test::flat_grid(5, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexMask region(mesh.vertex_count(), 0), binary(mesh.vertex_count(), 0);
    region[12] = 255;
    binary[12] = 1;
    EXPECT_EQ(dilation(region, adj, 0), binary);
    EXPECT_EQ(apply_morphology(region, adj, {}), binary);
}

TEST(Morphology, SetOperations)
{
    const VertexMask a{1, 1, 0, 0, 7}, b{1, 0, 1, 0, 0};
    EXPECT_EQ(mask_union(a, b), (VertexMask{1, 1, 1, 0, 1}));
    EXPECT_EQ(mask_intersection(a, b), (VertexMask{1, 0, 0, 0, 0}));
    EXPECT_EQ(mask_difference(a, b), (VertexMask{0, 1, 0, 0, 1}));
    EXPECT_EQ(mask_difference(b, a), (VertexMask{0, 0, 1, 0, 0}));
    EXPECT_EQ(member_count(a), 3u);
    EXPECT_THROW(mask_union(a, VertexMask{1, 0}), UsageError);
    EXPECT_THROW(mask_intersection(a, VertexMask{}), UsageError);
    EXPECT_THROW(mask_difference(a, VertexMask(6, 0)), UsageError);
}

TEST(Morphology, ApplyRunsStepsInOrder)
{
    const TriangleMesh mesh = test::icosphere(3);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexMask region = scattered_mask(mesh.vertex_count(), 50, 21);
    const std::array<MorphologyStep, 3> steps{{{MorphologyOp::close, 2}, {MorphologyOp::erode, 1}, {MorphologyOp::open, 1}}};
    const VertexMask by_hand = opening(erosion(erosion(dilation(region, adj, 2), adj, 2), adj, 1), adj, 1);
    EXPECT_EQ(apply_morphology(region, adj, steps), by_hand);
    const std::array<MorphologyStep, 1> dilate{{{MorphologyOp::dilate, 2}}};
    EXPECT_EQ(apply_morphology(region, adj, dilate), dilation(dilation(region, adj), adj));

    const std::array<MorphologyStep, 2> bad{{{MorphologyOp::close, 1}, {MorphologyOp::erode, -1}}};
    EXPECT_THROW(apply_morphology(region, adj, bad), UsageError);
}

TEST(Morphology, OpNamesRoundTrip)
{
    for (MorphologyOp op : {MorphologyOp::erode, MorphologyOp::dilate, MorphologyOp::open, MorphologyOp::close})
        EXPECT_EQ(parse_morphology_op(morphology_op_name(op)), op);
    EXPECT_EQ(parse_morphology_op("close"), MorphologyOp::close);
    EXPECT_THROW(parse_morphology_op("blur"), UsageError);
    EXPECT_THROW(parse_morphology_op(""), UsageError);
}

TEST(Morphology, BadArgumentsThrowUsageError)
{
    const TriangleMesh mesh = test::flat_grid(5, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexMask wrong_size(mesh.vertex_count() + 1, 0), region(mesh.vertex_count(), 1);
    EXPECT_THROW(border(wrong_size, adj), UsageError);
    EXPECT_THROW(erosion(wrong_size, adj), UsageError);
    EXPECT_THROW(dilation(wrong_size, adj), UsageError);
    EXPECT_THROW(opening(wrong_size, adj), UsageError);
    EXPECT_THROW(closing(wrong_size, adj), UsageError);
    EXPECT_THROW(apply_morphology(wrong_size, adj, {}), UsageError);
    EXPECT_THROW(erosion(region, adj, -1), UsageError);
    EXPECT_THROW(dilation(region, adj, -2), UsageError);
}

// The grey-level filters on the grid, from the closed form of its hops: two peaks and a NaN.
TEST(MorphologyField, DilationAndErosionAreTheMaximumAndMinimumOverTheHexagon)
{
    const int n = 21;
    const TriangleMesh mesh = test::flat_grid(n, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const auto at = [n](int i, int j) { return std::size_t(j * n + i); };
    std::vector<float> field(mesh.vertex_count(), 1.0f);
    field[at(5, 5)] = 3.0f;
    field[at(14, 12)] = 2.0f;
    field[at(10, 16)] = NAN;
    for (int k = 0; k <= 4; ++k) {
        const std::vector<float> grown = apply_morphology_to_field(field, adj, std::vector<MorphologyStep>{{MorphologyOp::dilate, k}});
        const std::vector<float> shrunk = apply_morphology_to_field(field, adj, std::vector<MorphologyStep>{{MorphologyOp::erode, k}});
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                // Order 0 leaves the field as it is, the NaN as minus infinity.
                const float own = std::isnan(field[at(i, j)]) ? -INFINITY : field[at(i, j)];
                const float max = grid_hops(i - 5, j - 5) <= k ? 3.0f : grid_hops(i - 14, j - 12) <= k ? 2.0f : k == 0 ? own : 1.0f;
                const float min = grid_hops(i - 10, j - 16) <= k ? -INFINITY : k == 0 ? own : 1.0f;
                ASSERT_EQ(grown[at(i, j)], max) << "k = " << k << " at (" << i << ", " << j << ")";
                ASSERT_EQ(shrunk[at(i, j)], min) << "k = " << k << " at (" << i << ", " << j << ")";
            }
    }
    EXPECT_THROW(apply_morphology_to_field(std::vector<float>(3), adj, {}), UsageError);
    EXPECT_THROW(apply_morphology_to_field(field, adj, std::vector<MorphologyStep>{{MorphologyOp::close, -1}}), UsageError);
}

TEST(Painting, AddsAndRemovesListedVertices)
{
    VertexMask mask(10, 0);
    const std::array<std::uint32_t, 4> add{2, 5, 5, 9};
    EXPECT_EQ(paint_vertices(mask, add, PaintMode::add), 3u);
    EXPECT_EQ(mask, (VertexMask{0, 0, 1, 0, 0, 1, 0, 0, 0, 1}));
    const std::array<std::uint32_t, 3> remove{5, 0, 9};
    EXPECT_EQ(paint_vertices(mask, remove, PaintMode::remove), 2u);
    EXPECT_EQ(mask, (VertexMask{0, 0, 1, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(Painting, OutOfRangeIndexThrowsNamingItAndChangesNothing)
{
    VertexMask mask(10, 0);
    const std::array<std::uint32_t, 3> add{1, 12345, 3};
    try {
        paint_vertices(mask, add, PaintMode::add);
        FAIL() << "expected UsageError";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("12345"), std::string::npos) << e.what();
    }
    EXPECT_EQ(mask, VertexMask(10, 0));
    const std::array<std::uint32_t, 1> just_past{10};
    EXPECT_THROW(paint_vertices(mask, just_past, PaintMode::remove), UsageError);
}

TEST(Painting, SphereSelectsExactlyTheVerticesWithinRadius)
{
    const TriangleMesh mesh = test::grid(41, 2.0f, [](float x, float y) { return 0.3f * x * y; });
    const Vec3f center{0.1f, -0.2f, 0.05f};
    for (float radius : {0.0f, 0.13f, 0.5f, 1.1f}) {
        VertexMask mask(mesh.vertex_count(), 0);
        const std::size_t changed = paint_sphere(mask, mesh, center, radius, PaintMode::add);
        std::size_t inside = 0;
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
            const Vec3f& p = mesh.positions[v];
            const double dx = double(p.x) - center.x, dy = double(p.y) - center.y, dz = double(p.z) - center.z;
            const bool expected = std::sqrt(dx * dx + dy * dy + dz * dz) <= double(radius);
            inside += expected ? 1 : 0;
            ASSERT_EQ(mask[v] != 0, expected) << "vertex " << v << " radius " << radius;
        }
        EXPECT_EQ(changed, inside);
        if (radius > 0.4f) {
            EXPECT_GT(inside, 10u);
        }
        // Removing with a smaller concentric sphere leaves the shell.
        VertexMask shell = mask;
        paint_sphere(shell, mesh, center, radius / 2, PaintMode::remove);
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
            const double d = distance(mesh.positions[v], center);
            if (d < radius / 2 - 1e-5) {
                ASSERT_EQ(shell[v], 0);
            }
            if (d > radius / 2 + 1e-5) {
                ASSERT_EQ(shell[v], mask[v]);
            }
        }
    }
}

TEST(Painting, SphereOnAGridVertexWithZeroRadiusSelectsIt)
{
    const TriangleMesh mesh = test::flat_grid(5, 4.0f);  // vertices at integer coordinates
    VertexMask mask(mesh.vertex_count(), 0);
    EXPECT_EQ(paint_sphere(mask, mesh, {0, 0, 0}, 0.0f, PaintMode::add), 1u);
    EXPECT_EQ(mask[12], 1);
    // Radius 1 around the centre: the centre and its four axis neighbours (diagonals are sqrt 2).
    EXPECT_EQ(paint_sphere(mask, mesh, {0, 0, 0}, 1.0f, PaintMode::add), 4u);
    EXPECT_EQ(member_count(mask), 5u);
}

TEST(Painting, SphereRejectsBadArguments)
{
    const TriangleMesh mesh = test::flat_grid(5, 1.0f);
    VertexMask mask(mesh.vertex_count(), 0);
    EXPECT_THROW(paint_sphere(mask, mesh, {}, -0.1f, PaintMode::add), UsageError);
    EXPECT_THROW(paint_sphere(mask, mesh, {}, INFINITY, PaintMode::add), UsageError);
    EXPECT_THROW(paint_sphere(mask, mesh, {}, NAN, PaintMode::add), UsageError);
    EXPECT_THROW(paint_sphere(mask, mesh, {NAN, 0, 0}, 1.0f, PaintMode::add), UsageError);
    VertexMask wrong(3, 0);
    EXPECT_THROW(paint_sphere(wrong, mesh, {}, 1.0f, PaintMode::add), UsageError);
    EXPECT_EQ(member_count(mask), 0u);
}

// A real Mantaflow frame: identities on an irregular marching-cubes mesh and a curvature-like
// threshold region (everything above the pool surface, README: near z = -0.25).
TEST(MorphologyRealData, IdentitiesHoldOnASplashFrame)
{
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0026.bobj.gz");
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexMask region(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) region[v] = mesh.positions[v].z > -0.22f ? 1 : 0;
    ASSERT_GT(member_count(region), 100u);
    ASSERT_LT(member_count(region), mesh.vertex_count());

    const VertexMask expected_border = border_from_triangles(mesh, region);
    EXPECT_EQ(border(region, adj), expected_border);
    EXPECT_EQ(erosion(region, adj), mask_difference(region, expected_border));
    for (int k : {1, 3}) {
        EXPECT_TRUE(is_subset(opening(region, adj, k), region)) << k;
        EXPECT_TRUE(is_subset(region, closing(region, adj, k))) << k;
        EXPECT_EQ(erosion(region, adj, k), complement(dilation(complement(region), adj, k))) << k;
    }
    VertexMask twice = dilation(dilation(region, adj), adj);
    EXPECT_EQ(dilation(region, adj, 2), twice);
    const VertexMask all(mesh.vertex_count(), 1);
    EXPECT_EQ(erosion(all, adj, 2), all);
}

// Threshold decomposition on a real frame's diffused curvature: for each list of steps and every
// gamma tried, the vertices above gamma in the filtered field are the binary filters' region.
TEST(MorphologyRealData, ThresholdsOfTheFilteredFieldAreTheFilteredRegions)
{
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0026.bobj.gz");
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const std::vector<float> curvature =
        diffuse_curvature(vertex_curvature(mesh, {.length_scale = mesh.bounding_box().diagonal()}), adj, {.iterations = 10});
    std::vector<float> sorted = curvature;
    std::sort(sorted.begin(), sorted.end());
    const std::vector<std::vector<MorphologyStep>> step_lists = {
        {},
        {{MorphologyOp::close, 4}},
        {{MorphologyOp::open, 2}},
        {{MorphologyOp::erode, 1}, {MorphologyOp::dilate, 3}, {MorphologyOp::close, 1}},
    };
    for (const std::vector<MorphologyStep>& steps : step_lists) {
        const std::vector<float> field = apply_morphology_to_field(curvature, adj, steps);
        for (const double quantile : {0.05, 0.5, 0.8, 0.95, 0.99}) {
            const float gamma = sorted[std::size_t(quantile * double(sorted.size() - 1))];
            VertexMask thresholded(mesh.vertex_count()), field_region(mesh.vertex_count());
            for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
                thresholded[v] = curvature[v] > gamma ? 1 : 0;
                field_region[v] = field[v] > gamma ? 1 : 0;
            }
            const VertexMask expected = apply_morphology(thresholded, adj, steps);
            ASSERT_GT(member_count(expected), 0u) << quantile;
            EXPECT_EQ(field_region, expected) << steps.size() << " steps, quantile " << quantile;
        }
    }
}

} // namespace
} // namespace stsculpt
