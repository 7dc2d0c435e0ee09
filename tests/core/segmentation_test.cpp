// Segmentation into connected components (section 4.2) and frame-feature statistics. Expected values
// are analytic (sphere, tetrahedra) or computed here from the face list, independently of the code.

#include "stsculpt/features/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <set>

#include "stsculpt/error.h"
#include "stsculpt/features/morphology.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace stsculpt {
namespace {

constexpr double pi = std::numbers::pi;

TriangleMesh appended(TriangleMesh a, const TriangleMesh& b)
{
    const auto offset = static_cast<std::uint32_t>(a.positions.size());
    a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
    for (Triangle t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    return a;
}

// The polyhedron's enclosed volume from tetrahedra fanned from `apex` (not the origin, unlike the
// code under test), and its area, both in double.
double polyhedron_volume(const TriangleMesh& mesh, Vec3f apex)
{
    double sum = 0;
    for (const Triangle& t : mesh.triangles) {
        const Vec3f a = mesh.positions[t[0]] - apex, b = mesh.positions[t[1]] - apex, c = mesh.positions[t[2]] - apex;
        sum += (double(a.x) * (double(b.y) * c.z - double(b.z) * c.y) - double(a.y) * (double(b.x) * c.z - double(b.z) * c.x) +
                double(a.z) * (double(b.x) * c.y - double(b.y) * c.x)) / 6.0;
    }
    return sum;
}

double triangle_area(const TriangleMesh& mesh, const Triangle& t)
{
    // Heron's formula: an independent route to the area.
    const double a = distance(mesh.positions[t[0]], mesh.positions[t[1]]);
    const double b = distance(mesh.positions[t[1]], mesh.positions[t[2]]);
    const double c = distance(mesh.positions[t[2]], mesh.positions[t[0]]);
    const double s = (a + b + c) / 2;
    return std::sqrt(std::max(0.0, s * (s - a) * (s - b) * (s - c)));
}

void expect_near_vec(const Vec3f& got, const Vec3f& expected, float tolerance)
{
    EXPECT_NEAR(got.x, expected.x, tolerance);
    EXPECT_NEAR(got.y, expected.y, tolerance);
    EXPECT_NEAR(got.z, expected.z, tolerance);
}

// The forms without the adjacency (union-find over the faces, edge parity by sorting) give the
// adjacency forms' components and statistics, bit for bit.
void expect_face_form_agrees(const TriangleMesh& mesh, const VertexMask& region, std::span<const std::uint8_t> sides = {})
{
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexComponents searched = connected_components(region, adj, sides);
    const VertexComponents unioned = connected_components(region, mesh, sides);
    ASSERT_EQ(unioned.count, searched.count);
    ASSERT_EQ(unioned.labels, searched.labels);
    VertexComponents with, without;
    const FrameFeatureInputs inputs{.wall_band = sides};
    const FrameFeatures a = frame_features(mesh, adj, region, &with, inputs);
    const FrameFeatures b = frame_features(mesh, region, &without, inputs);
    ASSERT_EQ(without.labels, with.labels);
    ASSERT_EQ(b.size(), a.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(b[k].vertex_count, a[k].vertex_count) << k;
        EXPECT_EQ(b[k].first_vertex, a[k].first_vertex) << k;
        EXPECT_EQ(b[k].closed, a[k].closed) << k;
        EXPECT_EQ(b[k].area, a[k].area) << k;
        EXPECT_EQ(b[k].volume, a[k].volume) << k;
        EXPECT_EQ(b[k].wall_vertex_count, a[k].wall_vertex_count) << k;
        EXPECT_EQ(b[k].center.x, a[k].center.x) << k;
        EXPECT_EQ(b[k].center.y, a[k].center.y) << k;
        EXPECT_EQ(b[k].center.z, a[k].center.z) << k;
    }
}

TEST(Segmentation, TwoDisjointSpheresAreTwoClosedComponents)
{
    const float ra = 1.0f, rb = 0.5f;
    const Vec3f ca{0, 0, 0}, cb{3, 1, -2};
    const TriangleMesh a = test::icosphere(3, ra, ca), b = test::icosphere(3, rb, cb);
    const TriangleMesh mesh = appended(a, b);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexMask all(mesh.vertex_count(), 1);

    const VertexComponents components = connected_components(all, adj);
    ASSERT_EQ(components.count, 2u);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        ASSERT_EQ(components.labels[v], v < a.vertex_count() ? 0 : 1) << v;

    const FrameFeatures features = frame_feature_stats(mesh, adj, components.labels, components.count);
    ASSERT_EQ(features.size(), 2u);
    const std::array<const TriangleMesh*, 2> parts{&a, &b};
    const std::array<float, 2> radii{ra, rb};
    const std::array<Vec3f, 2> centers{ca, cb};
    for (std::size_t k = 0; k < 2; ++k) {
        const FrameFeatureStats& f = features[k];
        const double r = radii[k];
        EXPECT_EQ(f.vertex_count, parts[k]->vertex_count());
        EXPECT_EQ(f.first_vertex, k == 0 ? 0u : a.vertex_count());
        EXPECT_TRUE(f.closed);
        // The inscribed polyhedron: exact against its own volume, within 2% of the sphere's.
        const double poly = polyhedron_volume(*parts[k], centers[k]);
        EXPECT_NEAR(f.volume, poly, 1e-5 * poly);
        EXPECT_NEAR(f.volume, 4.0 / 3.0 * pi * r * r * r, 0.02 * 4.0 / 3.0 * pi * r * r * r);
        double area = 0;
        for (const Triangle& t : parts[k]->triangles) area += triangle_area(*parts[k], t);
        EXPECT_NEAR(f.area, area, 1e-5 * area);
        EXPECT_NEAR(f.area, 4 * pi * r * r, 0.02 * 4 * pi * r * r);
        expect_near_vec(f.center, centers[k], 1e-4f);
    }
}

TEST(Segmentation, ComponentsAreOrderedByTheirLowestVertex)
{
    // Two spheres whose vertices are interleaved by a fixed permutation: the component holding
    // the lowest index must come first whatever the input order of the parts.
    const TriangleMesh a = test::icosphere(2, 1.0f, {-2, 0, 0}), b = test::icosphere(1, 0.7f, {2, 0, 0});
    const TriangleMesh joined = appended(a, b);
    const std::size_t n = joined.vertex_count();
    for (std::uint32_t shift : {1u, 7u, 100u}) {
        std::vector<std::uint32_t> new_index(n);
        std::iota(new_index.begin(), new_index.end(), 0u);
        std::rotate(new_index.begin(), new_index.begin() + shift, new_index.end());
        TriangleMesh mesh;
        mesh.positions.resize(n);
        for (std::size_t v = 0; v < n; ++v) mesh.positions[new_index[v]] = joined.positions[v];
        for (const Triangle& t : joined.triangles)
            mesh.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});

        std::uint32_t lowest_a = UINT32_MAX, lowest_b = UINT32_MAX;
        for (std::size_t v = 0; v < n; ++v) {
            std::uint32_t& lowest = v < a.vertex_count() ? lowest_a : lowest_b;
            lowest = std::min(lowest, new_index[v]);
        }

        const VertexAdjacency adj = vertex_adjacency(mesh);
        VertexComponents components;
        const FrameFeatures features = frame_features(mesh, adj, VertexMask(n, 1), &components);
        ASSERT_EQ(features.size(), 2u);
        const std::int32_t label_a = lowest_a < lowest_b ? 0 : 1;
        for (std::size_t v = 0; v < n; ++v)
            ASSERT_EQ(components.labels[new_index[v]], v < a.vertex_count() ? label_a : 1 - label_a);
        EXPECT_EQ(features[0].first_vertex, std::min(lowest_a, lowest_b));
        EXPECT_EQ(features[1].first_vertex, std::max(lowest_a, lowest_b));
        EXPECT_EQ(features[std::size_t(label_a)].vertex_count, a.vertex_count());
        expect_near_vec(features[std::size_t(label_a)].center, {-2, 0, 0}, 1e-4f);
    }
}

TEST(Segmentation, DiskOfAPlaneIsOneOpenComponent)
{
    const int n = 41;
    const float size = 2.0f, h = size / float(n - 1);
    const TriangleMesh mesh = test::flat_grid(n, size);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexMask disk(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) disk[v] = norm(mesh.positions[v]) <= 0.5f ? 1 : 0;
    std::size_t inner_triangles = 0;
    for (const Triangle& t : mesh.triangles) inner_triangles += disk[t[0]] && disk[t[1]] && disk[t[2]] ? 1 : 0;

    VertexComponents components;
    const FrameFeatures features = frame_features(mesh, adj, disk, &components);
    ASSERT_EQ(features.size(), 1u);
    const FrameFeatureStats& f = features[0];
    EXPECT_FALSE(f.closed);
    EXPECT_EQ(f.volume, 0.0f);
    EXPECT_EQ(f.vertex_count, member_count(disk));
    const double expected_area = double(inner_triangles) * h * h / 2;
    EXPECT_NEAR(f.area, expected_area, 1e-5 * expected_area);
    // The selected cells lie inside the disk and cover every point closer than 0.5 - sqrt(2) h.
    EXPECT_LE(f.area, pi * 0.25);
    EXPECT_GE(f.area, pi * std::pow(0.5 - std::sqrt(2.0) * h, 2));
    // The grid and the disk are symmetric under (x, y) -> (-x, -y), so the centre is the origin.
    expect_near_vec(f.center, {0, 0, 0}, 1e-5f);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        ASSERT_EQ(components.labels[v], disk[v] ? 0 : no_component);
}

TEST(Segmentation, WholeOpenGridIsNotClosed)
{
    const TriangleMesh mesh = test::flat_grid(10, 1.0f);
    const FrameFeatures features = frame_features(mesh, vertex_adjacency(mesh), VertexMask(mesh.vertex_count(), 1));
    ASSERT_EQ(features.size(), 1u);
    EXPECT_FALSE(features[0].closed);  // no mask border, but mesh-boundary edges
    EXPECT_NEAR(features[0].area, 1.0f, 1e-5f);
    EXPECT_EQ(features[0].volume, 0.0f);
}

TEST(Segmentation, TwoBlobsOnAGridGiveTwoConsistentLabels)
{
    const int n = 50;
    const TriangleMesh mesh = test::flat_grid(n, 1.0f);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const Vec3f low{0.2f, -0.25f, 0}, high{-0.2f, 0.25f, 0};  // "low" has lower y, hence lower indices
    VertexMask mask(mesh.vertex_count(), 0);
    std::vector<int> blob(mesh.vertex_count(), -1);
    std::array<std::uint32_t, 2> counts{0, 0};
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        for (int b = 0; b < 2; ++b)
            if (distance(mesh.positions[v], b == 0 ? low : high) <= 0.15f) {
                blob[v] = b;
                mask[v] = 1;
                ++counts[std::size_t(b)];
            }
    }
    VertexComponents components;
    const FrameFeatures features = frame_features(mesh, adj, mask, &components);
    ASSERT_EQ(components.count, 2u);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        ASSERT_EQ(components.labels[v], blob[v] < 0 ? no_component : blob[v]) << v;
    for (std::size_t k = 0; k < 2; ++k) {
        EXPECT_EQ(features[k].vertex_count, counts[k]);
        EXPECT_FALSE(features[k].closed);
    }
    EXPECT_LT(features[0].first_vertex, features[1].first_vertex);
    expect_near_vec(features[0].center, low, 0.02f);
    expect_near_vec(features[1].center, high, 0.02f);

    // Dilating enough merges the two blobs into one component.
    const FrameFeatures merged = frame_features(mesh, adj, dilation(mask, adj, 12));
    EXPECT_EQ(merged.size(), 1u);
}

TEST(Segmentation, EmptyMaskHasNoComponents)
{
    const TriangleMesh mesh = test::icosphere(2);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const VertexComponents components = connected_components(VertexMask(mesh.vertex_count(), 0), adj);
    EXPECT_EQ(components.count, 0u);
    EXPECT_EQ(components.labels, std::vector<std::int32_t>(mesh.vertex_count(), no_component));
    EXPECT_TRUE(frame_feature_stats(mesh, adj, components.labels, 0).empty());

    const TriangleMesh nothing;
    EXPECT_TRUE(frame_features(nothing, vertex_adjacency(nothing), {}).empty());
}

TEST(Segmentation, SphereWithAHoleOrABorderIsOpen)
{
    TriangleMesh mesh = test::icosphere(2, 2.0f);
    const double full_area = [&] {
        double s = 0;
        for (const Triangle& t : mesh.triangles) s += triangle_area(mesh, t);
        return s;
    }();
    // Mask one vertex out: the rest is a component with a border.
    {
        const VertexAdjacency adj = vertex_adjacency(mesh);
        VertexMask mask(mesh.vertex_count(), 1);
        mask[0] = 0;  // an original icosahedron corner: 5 faces go
        const FrameFeatures f = frame_features(mesh, adj, mask);
        ASSERT_EQ(f.size(), 1u);
        EXPECT_FALSE(f[0].closed);
        EXPECT_EQ(f[0].volume, 0.0f);
        EXPECT_EQ(f[0].vertex_count, mesh.vertex_count() - 1);
        double removed = 0;
        for (const Triangle& t : mesh.triangles)
            if (t[0] == 0 || t[1] == 0 || t[2] == 0) removed += triangle_area(mesh, t);
        EXPECT_NEAR(f[0].area, full_area - removed, 1e-5 * full_area);
    }
    // Drop one face: a mesh-boundary hole, no mask border.
    const Triangle dropped = mesh.triangles.back();
    const double dropped_area = triangle_area(mesh, dropped);
    mesh.triangles.pop_back();
    const FrameFeatures f = frame_features(mesh, vertex_adjacency(mesh), VertexMask(mesh.vertex_count(), 1));
    ASSERT_EQ(f.size(), 1u);
    EXPECT_FALSE(f[0].closed);
    EXPECT_EQ(f[0].volume, 0.0f);
    EXPECT_NEAR(f[0].area, full_area - dropped_area, 1e-5 * full_area);
}

// Appends a tetrahedron's four faces, each oriented away from the opposite corner.
void add_tetrahedron(TriangleMesh& mesh, std::array<std::uint32_t, 4> v)
{
    for (int skip = 0; skip < 4; ++skip) {
        std::array<std::uint32_t, 3> f{};
        int j = 0;
        for (int i = 0; i < 4; ++i)
            if (i != skip) f[std::size_t(j++)] = v[std::size_t(i)];
        const Vec3f &a = mesh.positions[f[0]], &b = mesh.positions[f[1]], &c = mesh.positions[f[2]];
        if (dot(cross(b - a, c - a), mesh.positions[v[std::size_t(skip)]] - a) > 0) std::swap(f[1], f[2]);
        mesh.triangles.push_back({f[0], f[1], f[2]});
    }
}

TEST(Segmentation, TetrahedraGluedAlongAnEdgeAreClosed)
{
    // Vertices 0 and 1 span the shared, non-manifold edge (four faces meet there).
    TriangleMesh mesh;
    mesh.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -2, 0}};
    add_tetrahedron(mesh, {0, 1, 2, 3});
    add_tetrahedron(mesh, {0, 1, 4, 5});
    const FrameFeatures f = frame_features(mesh, vertex_adjacency(mesh), VertexMask(mesh.vertex_count(), 1));
    ASSERT_EQ(f.size(), 1u);
    EXPECT_TRUE(f[0].closed);
    // Corner tetrahedra: (1 * 1 * 1) / 6 and (1 * 2 * 1) / 6.
    EXPECT_NEAR(f[0].volume, 1.0 / 6 + 2.0 / 6, 1e-6);
    // Areas: the first tetrahedron 3 * 1/2 + sqrt(3)/2; the second 1/2 + 1 + 1 + |(-1,0,-1) x (0,-2,-1)| / 2.
    double area = 0;
    for (const Triangle& t : mesh.triangles) area += triangle_area(mesh, t);
    EXPECT_NEAR(f[0].area, area, 1e-5);
    EXPECT_NEAR(f[0].area, 1.5 + std::sqrt(3.0) / 2 + 0.5 + 1 + 1 + 1.5, 1e-5);

    // Three faces on one edge: odd, so not closed.
    TriangleMesh fin = mesh;
    fin.positions.push_back({0.5f, 0.5f, 0.5f});
    fin.triangles.push_back({0, 1, 6});
    const FrameFeatures g = frame_features(fin, vertex_adjacency(fin), VertexMask(fin.vertex_count(), 1));
    ASSERT_EQ(g.size(), 1u);
    EXPECT_FALSE(g[0].closed);
}

TEST(Segmentation, FaceWithARepeatedCornerChangesNothing)
{
    TriangleMesh mesh = test::icosphere(2);
    const double volume = polyhedron_volume(mesh, {0, 0, 0});
    mesh.triangles.push_back({3, 3, 7});
    const FrameFeatures f = frame_features(mesh, vertex_adjacency(mesh), VertexMask(mesh.vertex_count(), 1));
    ASSERT_EQ(f.size(), 1u);
    EXPECT_TRUE(f[0].closed);
    EXPECT_NEAR(f[0].volume, volume, 1e-5 * volume);
}

TEST(Segmentation, IsolatedVertexIsAnOpenComponentWithoutArea)
{
    TriangleMesh mesh = test::icosphere(1);
    mesh.positions.push_back({4, 5, 6});
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexMask mask(mesh.vertex_count(), 0);
    mask.back() = 1;
    const FrameFeatures f = frame_features(mesh, adj, mask);
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].vertex_count, 1u);
    EXPECT_EQ(f[0].first_vertex, mesh.vertex_count() - 1);
    EXPECT_FALSE(f[0].closed);
    EXPECT_EQ(f[0].area, 0.0f);
    expect_near_vec(f[0].center, {4, 5, 6}, 0);
}

TEST(Segmentation, TheFormWithoutTheAdjacencyAgreesOnEveryKindOfPart)
{
    // Two closed spheres, an open grid, tetrahedra glued along a non-manifold edge (closed), the
    // same with a fin (three faces on an edge: open), a face with a repeated corner, an isolated
    // vertex; the whole mesh, scattered masks and a side split.
    TriangleMesh glued;
    glued.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -2, 0}};
    add_tetrahedron(glued, {0, 1, 2, 3});
    add_tetrahedron(glued, {0, 1, 4, 5});
    TriangleMesh fin = glued;
    fin.positions.push_back({0.5f, 0.5f, 0.5f});
    fin.triangles.push_back({0, 1, 6});
    TriangleMesh mesh = appended(appended(appended(test::icosphere(2), test::icosphere(1, 0.5f, {3, 0, 0})),
                                          test::grid(9, 1.0f, [](float x, float y) { return x * y; })),
                                 appended(glued, fin));
    mesh.triangles.push_back({5, 5, 9});
    mesh.positions.push_back({7, 7, 7});
    const std::size_t n = mesh.vertex_count();
    expect_face_form_agrees(mesh, VertexMask(n, 1));
    std::uint32_t state = 12345;
    for (const unsigned percent : {20u, 60u, 90u}) {
        VertexMask mask(n);
        std::vector<std::uint8_t> sides(n);
        for (std::size_t v = 0; v < n; ++v) {
            state = state * 1664525u + 1013904223u;
            mask[v] = (state >> 8) % 100 < percent ? 1 : 0;
            sides[v] = mesh.positions[v].x > 0.3f ? 1 : 0;
        }
        expect_face_form_agrees(mesh, mask);
        expect_face_form_agrees(mesh, mask, sides);
    }
    EXPECT_THROW(connected_components(VertexMask(n + 1, 1), mesh), UsageError);
    EXPECT_THROW(connected_components(VertexMask(n, 1), mesh, std::vector<std::uint8_t>(3)), UsageError);
    TriangleMesh broken = mesh;
    broken.triangles.push_back({0, 1, std::uint32_t(n)});
    EXPECT_THROW(connected_components(VertexMask(n, 1), broken), UsageError);
}

TEST(Segmentation, BadArgumentsThrowUsageError)
{
    const TriangleMesh mesh = test::icosphere(1);
    const VertexAdjacency adj = vertex_adjacency(mesh);
    EXPECT_THROW(connected_components(VertexMask(mesh.vertex_count() + 1, 1), adj), UsageError);
    EXPECT_THROW(frame_features(mesh, adj, VertexMask(3, 1)), UsageError);
    std::vector<std::int32_t> labels(mesh.vertex_count(), 0);
    EXPECT_THROW(frame_feature_stats(mesh, adj, std::span(labels).first(5), 1), UsageError);
    labels[7] = 2;
    EXPECT_THROW(frame_feature_stats(mesh, adj, labels, 2), UsageError);
    labels[7] = -2;
    EXPECT_THROW(frame_feature_stats(mesh, adj, labels, 2), UsageError);
    const TriangleMesh other = test::icosphere(0);
    labels.assign(mesh.vertex_count(), 0);
    EXPECT_THROW(frame_feature_stats(mesh, vertex_adjacency(other), labels, 1), UsageError);
}

// Real Mantaflow frames: the mesh's own pieces (mask = everything). An independent union-find over
// the raw .bobj.gz triangles (Python, not this code) found frame 10 to be one closed surface of
// 50,400 vertices (the pool, the falling drop already merged) and frame 36 twenty closed pieces:
// the pool and nineteen droplets, every edge shared by exactly two faces.
TEST(SegmentationRealData, FrameBeforeTheSplashIsOneClosedPool)
{
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0010.bobj.gz");
    const VertexAdjacency adj = vertex_adjacency(mesh);
    const FrameFeatures features = frame_features(mesh, adj, VertexMask(mesh.vertex_count(), 1));
    ASSERT_EQ(features.size(), 1u);
    EXPECT_EQ(features[0].vertex_count, mesh.vertex_count());
    EXPECT_EQ(features[0].first_vertex, 0u);
    EXPECT_TRUE(features[0].closed);
    const double volume = polyhedron_volume(mesh, {0, 0, 0});
    EXPECT_NEAR(features[0].volume, std::abs(volume), 1e-4 * std::abs(volume));
}

TEST(SegmentationRealData, SplashFrameSplitsIntoPoolAndClosedDroplets)
{
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0036.bobj.gz");
    const VertexAdjacency adj = vertex_adjacency(mesh);
    VertexComponents components;
    const FrameFeatures features = frame_features(mesh, adj, VertexMask(mesh.vertex_count(), 1), &components);
    EXPECT_EQ(features.size(), 20u);
    ASSERT_GE(features.size(), 2u);

    // Independent tallies from the labels and the face list.
    std::vector<std::uint32_t> counts(features.size(), 0);
    for (std::int32_t l : components.labels) {
        ASSERT_GE(l, 0);
        ++counts[std::size_t(l)];
    }
    double mesh_area = 0;
    for (const Triangle& t : mesh.triangles) mesh_area += triangle_area(mesh, t);
    double area_sum = 0, volume_sum = 0;
    std::size_t largest = 0;
    for (std::size_t k = 0; k < features.size(); ++k) {
        const FrameFeatureStats& f = features[k];
        EXPECT_EQ(f.vertex_count, counts[k]);
        EXPECT_EQ(components.labels[f.first_vertex], std::int32_t(k));
        if (k > 0) {
            EXPECT_LT(features[k - 1].first_vertex, f.first_vertex);
        }
        EXPECT_TRUE(f.closed) << "component " << k;
        EXPECT_GT(f.volume, 0.0f) << "component " << k;
        area_sum += f.area;
        volume_sum += f.volume;
        if (f.vertex_count > features[largest].vertex_count) largest = k;
    }
    // Every face lies in exactly one component when the mask is the whole mesh.
    EXPECT_NEAR(area_sum, mesh_area, 1e-4 * mesh_area);
    // All pieces are oriented the same way (outward), so their volumes add up to the whole mesh's.
    const double whole = std::abs(polyhedron_volume(mesh, {0, 0, 0}));
    EXPECT_NEAR(volume_sum, whole, 1e-4 * whole);
    // The pool dominates: most of the vertices and the largest volume; droplets are small.
    EXPECT_GT(features[largest].vertex_count, mesh.vertex_count() / 2);
    for (std::size_t k = 0; k < features.size(); ++k)
        if (k != largest) {
            EXPECT_LT(features[k].volume, 0.01f * features[largest].volume);
        }
}

TEST(SegmentationRealData, FilteredRegionSplitsIntoComponentsWithinTheRegion)
{
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0010.bobj.gz");
    const VertexAdjacency adj = vertex_adjacency(mesh);
    // Everything above the pool surface (README: near z = -0.25): the splash and its droplets.
    VertexMask above(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) above[v] = mesh.positions[v].z > -0.2f ? 1 : 0;
    const VertexMask region = closing(above, adj, 2);
    EXPECT_TRUE(std::equal(above.begin(), above.end(), region.begin(),
                           [](std::uint8_t a, std::uint8_t r) { return !a || r; }));
    VertexComponents components;
    const FrameFeatures features = frame_features(mesh, adj, region, &components);
    std::size_t labelled = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        ASSERT_EQ(components.labels[v] != no_component, region[v] != 0);
        labelled += region[v] != 0;
    }
    std::size_t total = 0;
    for (const FrameFeatureStats& f : features) total += f.vertex_count;
    EXPECT_EQ(total, labelled);
    // No two components share a face: faces are either inside one label or touch the outside.
    for (const Triangle& t : mesh.triangles) {
        const std::int32_t la = components.labels[t[0]], lb = components.labels[t[1]], lc = components.labels[t[2]];
        for (std::int32_t x : {la, lb, lc})
            for (std::int32_t y : {la, lb, lc})
                if (x != no_component && y != no_component) {
                    ASSERT_EQ(x, y);
                }
    }
}

// The face form on real frames: the pieces of frame 36 (twenty closed ones), and frame 10's region
// above the pool split by the band along the domain's walls.
TEST(SegmentationRealData, TheFormWithoutTheAdjacencyAgreesOnSplashFrames)
{
    const TriangleMesh droplets = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0036.bobj.gz");
    expect_face_form_agrees(droplets, VertexMask(droplets.vertex_count(), 1));
    const TriangleMesh mesh = read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0010.bobj.gz");
    VertexMask above(mesh.vertex_count(), 0);
    std::vector<std::uint8_t> band(mesh.vertex_count(), 0);
    const BoundingBox box = mesh.bounding_box();
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        above[v] = mesh.positions[v].z > -0.2f ? 1 : 0;
        band[v] = mesh.positions[v].x < box.min.x + 0.05f * (box.max.x - box.min.x) ? 1 : 0;
    }
    expect_face_form_agrees(mesh, closing(above, vertex_adjacency(mesh), 2), band);
}

} // namespace
} // namespace stsculpt
