// Curvature (paper section 4.1, equations 1-3) against analytic answers: spheres (2/r), cylinders
// (1/r), planes (0), hand-computed diffusion steps and percentiles of known arrays.
#include "stsculpt/geometry/curvature.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/geometry/normals.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace stsculpt {
namespace {

constexpr float pi = 3.14159265358979f;

double median(std::vector<float> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double fraction_within(const std::vector<float>& v, double expected, double relative)
{
    const auto ok = std::count_if(v.begin(), v.end(),
                                  [&](float x) { return std::fabs(x - expected) <= relative * std::fabs(expected); });
    return double(ok) / double(v.size());
}

double variance(const std::vector<float>& v)
{
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    double s = 0;
    for (float x : v) s += (x - mean) * (x - mean);
    return s / double(v.size());
}

bool all_finite(const std::vector<float>& v)
{
    return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

TriangleMesh flipped(TriangleMesh m)
{
    for (Triangle& t : m.triangles) std::swap(t[1], t[2]);
    return m;
}

// An open tube of radius r around the z axis, outward-facing. With `staggered`, every other ring is
// rotated by half a step, so that with rings closer than half a chord every triangle is obtuse.
TriangleMesh cylinder(int segments, int rings, float radius, float height, bool staggered)
{
    TriangleMesh m;
    const float step = 2 * pi / float(segments);
    for (int k = 0; k < rings; ++k)
        for (int i = 0; i < segments; ++i) {
            const float angle = (float(i) + (staggered && k % 2 ? 0.5f : 0.0f)) * step;
            m.positions.push_back({radius * std::cos(angle), radius * std::sin(angle), height * float(k) / float(rings - 1)});
        }
    auto at = [&](int k, int i) { return std::uint32_t(k * segments + (i % segments)); };
    for (int k = 0; k + 1 < rings; ++k)
        for (int i = 0; i < segments; ++i) {
            if (!staggered) {
                m.triangles.push_back({at(k, i), at(k, i + 1), at(k + 1, i + 1)});
                m.triangles.push_back({at(k, i), at(k + 1, i + 1), at(k + 1, i)});
            } else if (k % 2 == 0) {  // top ring is rotated forward by half a step
                m.triangles.push_back({at(k, i), at(k, i + 1), at(k + 1, i)});
                m.triangles.push_back({at(k, i + 1), at(k + 1, i + 1), at(k + 1, i)});
            } else {  // bottom ring is rotated forward
                m.triangles.push_back({at(k, i), at(k + 1, i + 1), at(k + 1, i)});
                m.triangles.push_back({at(k, i), at(k, i + 1), at(k + 1, i + 1)});
            }
        }
    return m;
}

// ---------------------------------------------------------------------------------------------
// Normals

TEST(VertexNormals, PointOutwardOnASphere)
{
    const TriangleMesh sphere = test::icosphere(4, 2.0f, {1, -2, 3});
    const auto normals = vertex_normals(sphere);
    ASSERT_EQ(normals.size(), sphere.vertex_count());
    for (std::size_t v = 0; v < normals.size(); ++v) {
        EXPECT_NEAR(norm(normals[v]), 1.0f, 1e-5f);
        EXPECT_GT(dot(normals[v], normalized(sphere.positions[v] - Vec3f{1, -2, 3})), 0.99f) << v;
    }
}

TEST(VertexNormals, FlatGridPointsUp)
{
    for (const Vec3f& n : vertex_normals(test::flat_grid(8, 2.0f))) {
        EXPECT_FLOAT_EQ(n.z, 1.0f);
        EXPECT_FLOAT_EQ(n.x, 0.0f);
    }
}

TEST(VertexNormals, AreaWeightedOnAHandBuiltFan)
{
    // Vertex 0 shares a large triangle in the z = 0 plane (area 2, normal +z) and a small one in the
    // x = 0 plane (area 0.5, normal +x): the area-weighted sum is (0.5, 0, 2) up to a factor 2.
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 1, 0}, {0, 0, 1}};
    m.triangles = {{0, 1, 2}, {0, 3, 4}};
    const auto normals = vertex_normals(m);
    const Vec3f expected = normalized(Vec3f{0.5f, 0, 2});
    EXPECT_NEAR(normals[0].x, expected.x, 1e-6f);
    EXPECT_NEAR(normals[0].y, expected.y, 1e-6f);
    EXPECT_NEAR(normals[0].z, expected.z, 1e-6f);
}

TEST(VertexNormals, IsolatedAndZeroAreaVerticesGetZero)
{
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {5, 5, 5}};  // a collinear triangle, an isolated point
    m.triangles = {{0, 1, 2}};
    for (const Vec3f& n : vertex_normals(m)) EXPECT_EQ(n, Vec3f{});
}

// ---------------------------------------------------------------------------------------------
// Curvature

class SphereCurvature : public ::testing::TestWithParam<std::tuple<int, float>> {};

TEST_P(SphereCurvature, IsTwoOverRadiusAndPositiveOutward)
{
    const auto [levels, radius] = GetParam();
    const TriangleMesh sphere = test::icosphere(levels, radius, {0.3f, -0.2f, 0.1f});
    const auto curv = vertex_curvature(sphere);
    ASSERT_EQ(curv.size(), sphere.vertex_count());
    const double expected = 2.0 / radius;
    EXPECT_NEAR(median(curv), expected, 0.02 * expected);
    EXPECT_GE(fraction_within(curv, expected, 0.02), 0.95);
    EXPECT_GT(*std::min_element(curv.begin(), curv.end()), 0.0f);
}

TEST_P(SphereCurvature, InwardNormalsGiveMinusTwoOverRadius)
{
    const auto [levels, radius] = GetParam();
    const auto curv = vertex_curvature(flipped(test::icosphere(levels, radius)));
    const double expected = -2.0 / radius;
    EXPECT_NEAR(median(curv), expected, 0.02 * std::fabs(expected));
    EXPECT_GE(fraction_within(curv, expected, 0.02), 0.95);
    EXPECT_LT(*std::max_element(curv.begin(), curv.end()), 0.0f);
}

INSTANTIATE_TEST_SUITE_P(RadiiAndLevels, SphereCurvature,
                         ::testing::Combine(::testing::Values(4, 5), ::testing::Values(0.5f, 1.0f, 3.0f)));

TEST(Curvature, FlatGridIsZeroInside)
{
    // A plane, tilted so that no coordinate is trivially zero.
    const TriangleMesh plane = test::grid(21, 2.0f, [](float x, float y) { return 0.3f * x - 0.2f * y + 0.1f; });
    CurvatureOptions keep;
    keep.boundary = BoundaryCurvature::one_sided;
    const auto curv = vertex_curvature(plane, keep);
    // The tilted plane's float positions are only planar to half an ulp of the coordinates
    // (|coord| < 1.2, so 1.2 * 2^-24); the stencil turns that into about 8 * ulp / h^2 with
    // h = 0.1, which bounds the exact value on the stored mesh.
    const float tolerance = 8.0f * 1.2f * 0x1p-24f / (0.1f * 0.1f);
    for (int j = 1; j + 1 < 21; ++j)
        for (int i = 1; i + 1 < 21; ++i) EXPECT_NEAR(curv[std::size_t(j * 21 + i)], 0.0f, tolerance);
    // Exactly planar input (z = 0): 0 everywhere, boundary included.
    const auto flat = vertex_curvature(test::flat_grid(21, 2.0f));
    for (float c : flat) EXPECT_NEAR(c, 0.0f, 1e-5f);
}

TEST(Curvature, CylinderIsOneOverRadius)
{
    // Mean curvature of a cylinder is 1/(2r), so 2H = 1/r; only interior rings are checked.
    const float radius = 0.7f;
    const TriangleMesh tube = cylinder(96, 40, radius, 1.0f, false);
    const auto curv = vertex_curvature(tube);
    for (int k = 1; k + 1 < 40; ++k)
        for (int i = 0; i < 96; ++i) EXPECT_NEAR(curv[std::size_t(k * 96 + i)], 1.0f / radius, 0.02f / radius);
}

// A cone-like fan: apex (0, 0, h) over `ring` vertices on the unit circle, outward-facing.
TriangleMesh apex_fan(int ring, float h)
{
    TriangleMesh m;
    m.positions.push_back({0, 0, h});
    for (int i = 0; i < ring; ++i) {
        const float angle = 2 * pi * float(i) / float(ring);
        m.positions.push_back({std::cos(angle), std::sin(angle), 0});
    }
    for (int i = 0; i < ring; ++i)
        m.triangles.push_back({0, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % ring)});
    return m;
}

TEST(Curvature, VoronoiAreaAtAnAcuteApexByHand)
{
    // Square pyramid of height 1: four equilateral faces of side sqrt(2). Each spoke weighs
    // 2 cot 60 and points (0, 0, -1) on average, so Delta_pos = -8 cot60 z / (2 A); the apex's
    // Voronoi area is a third of each face, A = 4 (sqrt(3)/2) / 3 = 2 cot 60. Hence curv = 2.
    const auto curv = vertex_curvature(apex_fan(4, 1.0f));
    EXPECT_NEAR(curv[0], 2.0f, 1e-5f);
}

TEST(Curvature, MixedAreaAtAnObtuseApexByHand)
{
    // Three faces around a low apex (h = 0.2): the apex angle phi of every face exceeds 90
    // degrees, so the apex gets half of each face's area. By symmetry the normal is +z and each
    // spoke s weighs 2 cot psi (psi = base angle), so curv = 6 h cot psi / (2 * 3 T / 2) with
    // T = |s|^2 sin(phi) / 2. (Pure Voronoi areas would give |s|^2 cot psi / 4 per face instead,
    // 1.8 times more here.)
    const double h = 0.2;
    const double spoke2 = 1 + h * h;
    const double phi = std::acos((std::cos(2 * M_PI / 3) + h * h) / spoke2);
    ASSERT_GT(phi, M_PI / 2);
    const double psi = (M_PI - phi) / 2;
    const double face_area = 0.5 * spoke2 * std::sin(phi);
    const double expected = 6 * h / std::tan(psi) / (2 * 3 * face_area / 2);
    const auto curv = vertex_curvature(apex_fan(3, float(h)));
    EXPECT_NEAR(curv[0], expected, 1e-5 * expected);
}

TEST(Curvature, ObtuseCylinderIsStillOneOverRadius)
{
    // Rings 0.01 apart with a chord of about 0.046: every triangle has an obtuse apex (about 133
    // degrees), the case where mixed areas replace Voronoi areas.
    const float radius = 0.7f;
    const int segments = 96, rings = 41;
    const TriangleMesh tube = cylinder(segments, rings, radius, 0.4f, true);
    const Vec3f& a = tube.positions[0];
    const Vec3f& b = tube.positions[1];
    const Vec3f& apex = tube.positions[std::size_t(segments)];
    ASSERT_LT(dot(a - apex, b - apex), 0.0f) << "the test mesh must be obtuse";
    const auto curv = vertex_curvature(tube);
    for (int k = 1; k + 1 < rings; ++k)
        for (int i = 0; i < segments; ++i)
            EXPECT_NEAR(curv[std::size_t(k * segments + i)], 1.0f / radius, 0.02f / radius) << k << " " << i;
}

TEST(Curvature, BoundaryPolicy)
{
    const int segments = 48, rings = 12;
    const TriangleMesh tube = cylinder(segments, rings, 1.0f, 1.0f, false);
    const auto zeroed = vertex_curvature(tube);
    CurvatureOptions keep;
    keep.boundary = BoundaryCurvature::one_sided;
    const auto one_sided = vertex_curvature(tube, keep);
    for (int k = 0; k < rings; ++k)
        for (int i = 0; i < segments; ++i) {
            const std::size_t v = std::size_t(k * segments + i);
            const bool boundary = k == 0 || k == rings - 1;
            EXPECT_TRUE(std::isfinite(one_sided[v]));
            if (boundary) {
                EXPECT_EQ(zeroed[v], 0.0f);
                EXPECT_NE(one_sided[v], 0.0f);
            } else {
                EXPECT_EQ(zeroed[v], one_sided[v]);
            }
        }
}

TEST(Curvature, DegenerateTrianglesAndIsolatedVerticesAreFinite)
{
    TriangleMesh m = test::icosphere(3, 1.0f);
    const auto clean = vertex_curvature(m);
    const auto base = static_cast<std::uint32_t>(m.vertex_count());
    // Collinear corners, coincident corners, a repeated index, and an isolated vertex.
    m.positions.push_back({3, 0, 0});
    m.positions.push_back({4, 0, 0});
    m.positions.push_back({5, 0, 0});
    m.positions.push_back({6, 6, 6});
    m.positions.push_back({6, 6, 6});
    m.positions.push_back({-9, -9, -9});
    m.triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({base + 3, base + 4, base + 3});
    m.triangles.push_back({base + 3, base + 4, base + 4});
    // A zero-area triangle glued onto the sphere: two of its corners coincide with sphere vertex 0.
    m.positions.push_back(m.positions[0]);
    m.triangles.push_back({0, base + 6, base + 6});
    const auto curv = vertex_curvature(m);
    ASSERT_TRUE(all_finite(curv));
    for (std::uint32_t v = base; v < m.vertex_count(); ++v) EXPECT_EQ(curv[v], 0.0f) << v;
    for (std::uint32_t v = 0; v < base; ++v) EXPECT_FLOAT_EQ(curv[v], clean[v]);
}

TEST(Curvature, NearlyCollinearSliversStayFinite)
{
    // A fan around a centre with one needle and one cap triangle (angles near 0 and 180 degrees).
    TriangleMesh m;
    m.positions = {{0, 0, 0.01f}, {1, 0, 0}, {0, 1, 0}, {-1, 1e-6f, 0}, {-1, -1e-6f, 0}, {0, -1, 0}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}, {0, 5, 1}};
    EXPECT_TRUE(all_finite(vertex_curvature(m)));
    CurvatureOptions keep;
    keep.boundary = BoundaryCurvature::one_sided;
    EXPECT_TRUE(all_finite(vertex_curvature(m, keep)));
}

TEST(Curvature, NonManifoldVertexAndEdgeAreFinite)
{
    // Two spheres touching at one shared vertex (a non-manifold vertex with two closed fans).
    TriangleMesh m = test::icosphere(3, 1.0f);
    const TriangleMesh other = test::icosphere(3, 1.0f);
    const auto n = static_cast<std::uint32_t>(m.vertex_count());
    // Vertex 0 of `other` is placed onto vertex 0 of `m` by mirroring the copy through that point.
    const Vec3f touch = m.positions[0];
    for (const Vec3f& p : other.positions) m.positions.push_back(2.0f * touch - p);
    for (Triangle t : other.triangles) {
        for (auto& v : t) v = v == 0 ? 0 : v + n;
        std::swap(t[1], t[2]);  // mirroring flips orientation: restore outward normals
        m.triangles.push_back(t);
    }
    const auto curv = vertex_curvature(m);
    ASSERT_TRUE(all_finite(curv));
    // Away from the touching point both spheres still measure 2/r.
    for (std::uint32_t v = 1; v < n; ++v) {
        if (distance(m.positions[v], touch) > 0.5f) {
            EXPECT_NEAR(curv[v], 2.0f, 0.1f);
        }
    }

    // Three triangles on one edge.
    TriangleMesh fin;
    fin.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0.2f}, {0.5f, 0, 1}};
    fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    for (auto boundary : {BoundaryCurvature::zero, BoundaryCurvature::one_sided}) {
        CurvatureOptions o;
        o.boundary = boundary;
        const auto c = vertex_curvature(fin, o);
        ASSERT_EQ(c.size(), 5u);
        EXPECT_TRUE(all_finite(c));
    }
}

TEST(Curvature, ScaleFreeUnitsDoNotDependOnTheMeshScale)
{
    const TriangleMesh small = test::icosphere(3, 1.0f);
    TriangleMesh large = small;
    for (Vec3f& p : large.positions) p = p * 10.0f;
    CurvatureOptions small_options, large_options;
    small_options.length_scale = small.bounding_box().diagonal();
    large_options.length_scale = large.bounding_box().diagonal();
    ASSERT_NEAR(large_options.length_scale, 10.0f * small_options.length_scale, 1e-4f);
    const auto a = vertex_curvature(small, small_options);
    const auto b = vertex_curvature(large, large_options);
    for (std::size_t v = 0; v < a.size(); ++v) EXPECT_NEAR(b[v], a[v], 1e-4f * std::fabs(a[v]));
    // And the unit itself: 2/r times the diagonal 2 r sqrt(3) of the sphere's box.
    EXPECT_NEAR(median(a), 2.0 * small_options.length_scale, 0.02 * 2.0 * small_options.length_scale);
}

TEST(Curvature, RejectsBadOptions)
{
    const TriangleMesh sphere = test::icosphere(1);
    CurvatureOptions o;
    o.length_scale = INFINITY;
    EXPECT_THROW(vertex_curvature(sphere, o), UsageError);
    o = {};
    o.max_cotangent = 0;
    EXPECT_THROW(vertex_curvature(sphere, o), UsageError);
}

// ---------------------------------------------------------------------------------------------
// Diffusion (equation 2)

TEST(CurvatureDiffusion, KeepsAConstantField)
{
    const TriangleMesh sphere = test::icosphere(3);
    const VertexAdjacency adjacency = vertex_adjacency(sphere);
    for (float lambda : {1.0f, 0.5f}) {
        // 2.5 and any small multiple of it are exact in float, so the mean is exact too.
        const std::vector<float> field(sphere.vertex_count(), 2.5f);
        CurvatureDiffusionOptions o;
        o.lambda = lambda;
        for (float x : diffuse_curvature(field, adjacency, o)) EXPECT_EQ(x, 2.5f);
    }
    const std::vector<float> field(sphere.vertex_count(), 0.1f);
    for (float x : diffuse_curvature(field, adjacency)) EXPECT_NEAR(x, 0.1f, 1e-7f);
}

TEST(CurvatureDiffusion, LowersTheVarianceOfARandomFieldMonotonically)
{
    const TriangleMesh sphere = test::icosphere(3);
    const VertexAdjacency adjacency = vertex_adjacency(sphere);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
    std::vector<float> field(sphere.vertex_count());
    for (float& x : field) x = uniform(rng);
    for (float lambda : {1.0f, 0.5f}) {
        std::vector<float> current = field;
        CurvatureDiffusionOptions one_step;
        one_step.iterations = 1;
        one_step.lambda = lambda;
        for (int step = 0; step < 10; ++step) {
            const auto next = diffuse_curvature(current, adjacency, one_step);
            EXPECT_LT(variance(next), variance(current)) << "lambda " << lambda << " step " << step;
            EXPECT_GE(*std::min_element(next.begin(), next.end()), *std::min_element(current.begin(), current.end()));
            EXPECT_LE(*std::max_element(next.begin(), next.end()), *std::max_element(current.begin(), current.end()));
            current = next;
        }
        // Ten single steps are the same as one call with ten iterations.
        CurvatureDiffusionOptions ten;
        ten.lambda = lambda;
        const auto at_once = diffuse_curvature(field, adjacency, ten);
        for (std::size_t v = 0; v < field.size(); ++v) EXPECT_FLOAT_EQ(at_once[v], current[v]);
    }
}

TEST(CurvatureDiffusion, OneStepOnASmallMeshByHand)
{
    // Two triangles (0,1,2), (0,2,3) and an isolated vertex 4. Neighbours: 0:{1,2,3} 1:{0,2}
    // 2:{0,1,3} 3:{0,2} 4:{}.
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    const VertexAdjacency adjacency = vertex_adjacency(m);
    const std::vector<float> field = {1, 2, 4, 8, 16};
    CurvatureDiffusionOptions o;
    o.iterations = 1;
    const auto mean = diffuse_curvature(field, adjacency, o);
    EXPECT_FLOAT_EQ(mean[0], (2 + 4 + 8) / 3.0f);
    EXPECT_FLOAT_EQ(mean[1], (1 + 4) / 2.0f);
    EXPECT_FLOAT_EQ(mean[2], (1 + 2 + 8) / 3.0f);
    EXPECT_FLOAT_EQ(mean[3], (1 + 4) / 2.0f);
    EXPECT_FLOAT_EQ(mean[4], 16.0f);
    o.lambda = 0.5f;
    const auto half = diffuse_curvature(field, adjacency, o);
    EXPECT_FLOAT_EQ(half[0], 0.5f * 1 + 0.5f * (14 / 3.0f));
    EXPECT_FLOAT_EQ(half[1], 0.5f * 2 + 0.5f * 2.5f);
    EXPECT_FLOAT_EQ(half[4], 16.0f);
    // Two steps of lambda = 1: vertex 1 becomes the mean of step one's values at 0 and 2.
    o.lambda = 1.0f;
    o.iterations = 2;
    EXPECT_FLOAT_EQ(diffuse_curvature(field, adjacency, o)[1], (14 / 3.0f + 11 / 3.0f) / 2.0f);
    o.iterations = 0;
    EXPECT_EQ(diffuse_curvature(field, adjacency, o), field);
}

TEST(CurvatureDiffusion, RejectsBadArguments)
{
    const TriangleMesh sphere = test::icosphere(1);
    const VertexAdjacency adjacency = vertex_adjacency(sphere);
    const std::vector<float> field(sphere.vertex_count(), 1.0f);
    const std::vector<float> short_field(3, 1.0f);
    EXPECT_THROW(diffuse_curvature(short_field, adjacency), UsageError);
    CurvatureDiffusionOptions o;
    o.iterations = -1;
    EXPECT_THROW(diffuse_curvature(field, adjacency, o), UsageError);
    for (float lambda : {0.0f, -0.5f, 1.5f, NAN}) {
        o = {};
        o.lambda = lambda;
        EXPECT_THROW(diffuse_curvature(field, adjacency, o), UsageError) << lambda;
    }
}

// ---------------------------------------------------------------------------------------------
// Threshold (equation 3)

TEST(CurvatureRegion, PicksExactlyTheValuesAboveGamma)
{
    std::mt19937 rng(3);
    std::normal_distribution<float> normal(0.0f, 10.0f);
    std::vector<float> values(1000);
    for (float& x : values) x = normal(rng);
    values[5] = 4.0f;  // equal to gamma: not above it
    values[6] = NAN;
    CurvatureThresholdOptions o;
    o.gamma = 4.0f;
    const auto region = curvature_region(values, o);
    ASSERT_EQ(region.size(), values.size());
    std::size_t expected = 0, selected = 0;
    for (std::size_t v = 0; v < values.size(); ++v) {
        const bool above = values[v] > 4.0f;
        expected += above;
        selected += region[v];
        EXPECT_EQ(region[v], above ? 1 : 0) << v;
    }
    EXPECT_EQ(selected, expected);
    EXPECT_EQ(region[5], 0);
    EXPECT_EQ(region[6], 0);

    o.mode = CurvatureThresholdMode::magnitude;
    const auto both = curvature_region(values, o);
    for (std::size_t v = 0; v < values.size(); ++v) EXPECT_EQ(both[v], std::fabs(values[v]) > 4.0f ? 1 : 0);
}

TEST(CurvatureRegion, SphereAboveAndBelowItsCurvature)
{
    // Everything of a radius-1 sphere (curvature about 2) is above 1.5 and nothing above 2.5.
    const auto curv = vertex_curvature(test::icosphere(3));
    CurvatureThresholdOptions o;
    o.gamma = 1.5f;
    const auto all = curvature_region(curv, o);
    EXPECT_EQ(std::count(all.begin(), all.end(), 1), std::ptrdiff_t(curv.size()));
    o.gamma = 2.5f;
    const auto none = curvature_region(curv, o);
    EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
}

// ---------------------------------------------------------------------------------------------
// Colour range

TEST(CurvatureColorRange, PercentilesOfKnownArrays)
{
    // 0, 1, ..., 100: the nearest-rank 2nd and 98th percentiles are 2 and 98.
    std::vector<float> ramp(101);
    std::iota(ramp.begin(), ramp.end(), 0.0f);
    std::shuffle(ramp.begin(), ramp.end(), std::mt19937(1));
    const auto r = curvature_color_range(std::span<const float>(ramp));
    EXPECT_EQ(r.sample_count, 101u);
    EXPECT_EQ(r.signed_values.low, 2.0f);
    EXPECT_EQ(r.signed_values.high, 98.0f);

    // -50 .. 50: |values| sorted are 0, 1, 1, 2, 2, ..., 50, 50; ranks 2 and 98 hold 1 and 49.
    std::vector<float> centred(101);
    std::iota(centred.begin(), centred.end(), -50.0f);
    ColorRangeOptions o;
    const auto c = curvature_color_range(std::span<const float>(centred), o);
    EXPECT_EQ(c.signed_values.low, -48.0f);
    EXPECT_EQ(c.signed_values.high, 48.0f);
    EXPECT_EQ(c.magnitude.low, 1.0f);
    EXPECT_EQ(c.magnitude.high, 49.0f);

    o.percentile = 0;
    const auto extremes = curvature_color_range(std::span<const float>(centred), o);
    EXPECT_EQ(extremes.signed_values.low, -50.0f);
    EXPECT_EQ(extremes.signed_values.high, 50.0f);
}

TEST(CurvatureColorRange, SeveralArraysActAsOne)
{
    // 0..100 split into three frames, plus non-finite values that must be ignored.
    std::vector<std::vector<float>> frames(3);
    for (int i = 0; i <= 100; ++i) frames[std::size_t(i % 3)].push_back(float(i));
    frames[1].push_back(NAN);
    frames[2].push_back(INFINITY);
    const auto r = curvature_color_range(frames);
    EXPECT_EQ(r.sample_count, 101u);
    EXPECT_EQ(r.signed_values.low, 2.0f);
    EXPECT_EQ(r.signed_values.high, 98.0f);
}

TEST(CurvatureColorRange, SubsamplesLargeInputsRegularly)
{
    // 1,000,000 values 0..999999 across 7 arrays with at most 1000 samples: every 1000th value
    // (0, 1000, ..., 999000); ranks round(0.02 * 999) = 20 and round(0.98 * 999) = 979.
    std::vector<std::vector<float>> frames(7);
    const int total = 1000000;
    int next = 0;
    for (std::size_t f = 0; f < frames.size(); ++f) {
        const int count = f + 1 < frames.size() ? 142857 : total - next;
        for (int i = 0; i < count; ++i) frames[f].push_back(float(next++));
    }
    ColorRangeOptions o;
    o.max_samples = 1000;
    const auto r = curvature_color_range(frames, o);
    EXPECT_EQ(r.sample_count, 1000u);
    EXPECT_EQ(r.signed_values.low, 20000.0f);
    EXPECT_EQ(r.signed_values.high, 979000.0f);
}

TEST(CurvatureColorRange, EmptyAndBadOptions)
{
    const std::vector<float> empty;
    const auto r = curvature_color_range(std::span<const float>(empty));
    EXPECT_EQ(r.sample_count, 0u);
    EXPECT_EQ(r.signed_values.low, 0.0f);
    EXPECT_EQ(r.signed_values.high, 0.0f);
    ColorRangeOptions o;
    o.percentile = 60;
    EXPECT_THROW(curvature_color_range(std::span<const float>(empty), o), UsageError);
    o = {};
    o.max_samples = 0;
    EXPECT_THROW(curvature_color_range(std::span<const float>(empty), o), UsageError);
}

// ---------------------------------------------------------------------------------------------
// Real data

std::filesystem::path splash_frame(int number)
{
    char name[64];
    std::snprintf(name, sizeof name, "fluid_mesh_%04d.bobj.gz", number);
    return test::repo_data("splash-flip-64-excerpt") / name;
}

TEST(CurvatureRealData, SplashFramesAreFiniteEverywhere)
{
    std::vector<TriangleMesh> frames;
    BoundingBox box;
    for (int number : {10, 26, 36}) {
        frames.push_back(read_mesh(splash_frame(number)));
        box.add(frames.back().bounding_box());
    }
    CurvatureOptions o;
    o.length_scale = box.diagonal();
    ASSERT_GT(o.length_scale, 0.0f);
    for (const TriangleMesh& frame : frames) {
        std::vector<float> curv;
        vertex_curvature(frame, curv, o);
        ASSERT_EQ(curv.size(), frame.vertex_count());
        EXPECT_TRUE(all_finite(curv));
        const auto diffused = diffuse_curvature(curv, vertex_adjacency(frame));
        EXPECT_TRUE(all_finite(diffused));
        // The liquid is mostly a flat pool: the typical value is far below the droplets' and the
        // diffused field lies within the raw field's range.
        EXPECT_LT(std::fabs(median(curv)), 0.1 * o.length_scale / 0.01);
        EXPECT_GE(*std::min_element(diffused.begin(), diffused.end()), *std::min_element(curv.begin(), curv.end()));
        EXPECT_LE(*std::max_element(diffused.begin(), diffused.end()), *std::max_element(curv.begin(), curv.end()));
    }
}

TEST(CurvatureRealData, OceanBorderIsZeroAndValuesFinite)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    const TriangleMesh frame = read_mesh(test::shared_data("ocean-tessendorf") / "frame_0001.ply");
    const auto curv = vertex_curvature(frame);
    ASSERT_EQ(curv.size(), frame.vertex_count());
    EXPECT_TRUE(all_finite(curv));
    // The patch is a 145 x 145 vertex grid: its 4 * 144 border vertices are the ends of the
    // edges that only one face uses, counted here independently of the library.
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edge_uses;
    for (const Triangle& t : frame.triangles)
        for (int c = 0; c < 3; ++c) ++edge_uses[std::minmax(t[c], t[(c + 1) % 3])];
    std::vector<bool> on_border(frame.vertex_count(), false);
    for (const auto& [edge, uses] : edge_uses)
        if (uses == 1) on_border[edge.first] = on_border[edge.second] = true;
    std::size_t zeros_on_border = 0, border = 0;
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
        if (on_border[v]) {
            ++border;
            zeros_on_border += curv[v] == 0.0f;
        }
    EXPECT_EQ(border, 4u * 144u);
    EXPECT_EQ(zeros_on_border, border);
}

} // namespace
} // namespace stsculpt
