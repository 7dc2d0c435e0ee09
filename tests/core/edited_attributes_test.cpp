// Attributes of edited frames (features/edited_attributes.h) on synthetic frames with known answers:
// a plane with a bump pasted (same vertices, moved), a plane with a piece appended and its vertices
// reordered (a topology change), and a plane left as it was (the detection's own arrays).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "stsculpt/error.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/features/edited_attributes.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/topology.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

constexpr int grid_n = 41;
constexpr float grid_size = 2.0f;
constexpr float bump_radius = 0.4f;

// A bump of compact support: vertices at r >= bump_radius keep z = 0 exactly (the plane's own
// position), as a displacement paste leaves every vertex outside its stamp untouched.
TriangleMesh plane_with_bump(float height)
{
    return test::grid(grid_n, grid_size, [height](float x, float y) {
        const float q = 1.0f - (x * x + y * y) / (bump_radius * bump_radius);
        return q > 0 ? height * q * q : 0.0f;
    });
}

// Input labels with a known pattern: the left third of the plane is feature 0, a band through the
// middle (where the bump goes) feature 1, the rest -1.
std::vector<std::int32_t> input_labels(const TriangleMesh& input)
{
    std::vector<std::int32_t> labels(input.vertex_count(), -1);
    for (std::size_t v = 0; v < labels.size(); ++v) {
        const Vec3f p = input.positions[v];
        if (p.x < -0.4f) labels[v] = 0;
        else if (std::fabs(p.y) < 0.2f) labels[v] = 1;
    }
    return labels;
}

float diagonal_of(const TriangleMesh& m) { return m.bounding_box().diagonal(); }

EditedAttributeOptions options_for(const TriangleMesh& input)
{
    EditedAttributeOptions o;
    o.characteristic_length = diagonal_of(input);
    return o;
}

} // namespace

TEST(EditedAttributes, ABumpPastedOnAPlaneHasTheBumpsCurvatureAndLosesLabelsOnlyWhereVerticesMoved)
{
    const TriangleMesh input = test::flat_grid(grid_n, grid_size);
    const TriangleMesh edited = plane_with_bump(0.2f);
    ASSERT_EQ(edited.vertex_count(), input.vertex_count());
    const std::vector<std::int32_t> labels = input_labels(input);
    const EditedAttributeOptions o = options_for(input);

    const EditedAttributes e = edited_frame_attributes(edited, input, labels, {}, o);

    // The curvature is the one computed directly on the edited mesh, by the same steps detection uses.
    const VertexAdjacency adjacency = vertex_adjacency(edited);
    const std::vector<float> direct = diffuse_curvature(
        vertex_curvature(edited, {.length_scale = o.characteristic_length}), adjacency,
        {.iterations = o.detection.beta, .lambda = o.detection.lambda});
    ASSERT_EQ(e.curvature.size(), edited.vertex_count());
    EXPECT_EQ(e.curvature, direct);
    // ... which is not the flat input's: the bump's top is convex (positive, normals up).
    const std::uint32_t centre = (grid_n / 2) * grid_n + grid_n / 2;
    EXPECT_GT(e.curvature[centre], 1.0f);
    EXPECT_EQ(e.region, detection_region(direct, edited, adjacency, o.detection));

    // Labels: kept where the vertex did not move (outside the bump, or by less than the
    // tolerance at its rim), -1 where it did. The bump only lifts vertices, so a moved vertex's
    // nearest input vertex is where it was.
    ASSERT_EQ(e.feature.size(), edited.vertex_count());
    const float tolerance = o.coincidence_tolerance * o.characteristic_length;
    std::size_t kept = 0, lost = 0;
    for (std::size_t v = 0; v < edited.vertex_count(); ++v) {
        if (distance(edited.positions[v], input.positions[v]) <= tolerance) {
            EXPECT_EQ(e.feature[v], labels[v]) << "vertex " << v;
            ++kept;
        } else {
            EXPECT_EQ(e.feature[v], -1) << "vertex " << v;
            ++lost;
        }
    }
    EXPECT_GT(kept, 1000u);
    EXPECT_GT(lost, 50u);
}

TEST(EditedAttributes, AnAppendedPieceAndReorderedVerticesFollowPositionsNotIndices)
{
    const TriangleMesh input = test::flat_grid(grid_n, grid_size);
    const std::vector<std::int32_t> labels = input_labels(input);
    // The plane's vertices in reverse order, then a sphere above it (a mesh paste): a different
    // vertex count, and no input index means the same vertex any more.
    TriangleMesh edited;
    const auto n = static_cast<std::uint32_t>(input.vertex_count());
    for (std::uint32_t v = 0; v < n; ++v) edited.positions.push_back(input.positions[n - 1 - v]);
    for (const Triangle& t : input.triangles) edited.triangles.push_back({n - 1 - t[0], n - 1 - t[1], n - 1 - t[2]});
    const TriangleMesh sphere = test::icosphere(2, 0.2f, {0.0f, 0.0f, 0.5f});
    for (const Vec3f& p : sphere.positions) edited.positions.push_back(p);
    for (const Triangle& t : sphere.triangles) edited.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});

    const EditedAttributeOptions o = options_for(input);
    const EditedAttributes e = edited_frame_attributes(edited, input, labels, {}, o);
    ASSERT_EQ(e.feature.size(), edited.vertex_count());
    ASSERT_EQ(e.curvature.size(), edited.vertex_count());
    ASSERT_EQ(e.region.size(), edited.vertex_count());
    for (std::uint32_t v = 0; v < n; ++v) EXPECT_EQ(e.feature[v], labels[n - 1 - v]) << "plane vertex " << v;
    for (std::size_t v = n; v < edited.vertex_count(); ++v) EXPECT_EQ(e.feature[v], -1) << "sphere vertex " << v;
    // The sphere's curvature is 2/r in units of 1/L(M) before diffusion, and diffusion over a
    // closed sphere of near-constant values keeps it close to that.
    const float expected = 2.0f / 0.2f * o.characteristic_length;
    for (std::size_t v = n; v < edited.vertex_count(); ++v) EXPECT_NEAR(e.curvature[v], expected, 0.05f * expected);
    EXPECT_EQ(std::count(e.region.begin() + n, e.region.end(), 1), std::ptrdiff_t(sphere.vertex_count()))
        << "the sphere is above gamma everywhere";
}

TEST(EditedAttributes, VerticesLeftByACutKeepTheirLabelsAcrossTheCompactedGap)
{
    // A closed cut deletes vertices and compacts the rest (their order kept); here the middle rows
    // of the plane go, then a moved copy of a few vertices is appended.
    const TriangleMesh input = test::flat_grid(grid_n, grid_size);
    const std::vector<std::int32_t> labels = input_labels(input);
    const auto first_removed = std::uint32_t(15 * grid_n), last_removed = std::uint32_t(25 * grid_n);
    std::vector<std::int32_t> new_index(input.vertex_count(), -1);
    TriangleMesh edited;
    for (std::uint32_t v = 0; v < input.vertex_count(); ++v)
        if (v < first_removed || v >= last_removed) {
            new_index[v] = std::int32_t(edited.positions.size());
            edited.positions.push_back(input.positions[v]);
        }
    for (const Triangle& t : input.triangles)
        if (new_index[t[0]] >= 0 && new_index[t[1]] >= 0 && new_index[t[2]] >= 0)
            edited.triangles.push_back({std::uint32_t(new_index[t[0]]), std::uint32_t(new_index[t[1]]), std::uint32_t(new_index[t[2]])});
    const std::size_t kept_vertices = edited.vertex_count();
    for (std::uint32_t v = 0; v < 30; ++v) edited.positions.push_back(input.positions[v] + Vec3f{0, 0, 0.3f});

    const EditedAttributes e = edited_frame_attributes(edited, input, labels, {}, options_for(input));
    ASSERT_EQ(e.feature.size(), edited.vertex_count());
    for (std::uint32_t v = 0; v < input.vertex_count(); ++v) {
        if (new_index[v] < 0) continue;
        EXPECT_EQ(e.feature[std::size_t(new_index[v])], labels[v]) << "input vertex " << v;
    }
    for (std::size_t v = kept_vertices; v < edited.vertex_count(); ++v) EXPECT_EQ(e.feature[v], -1) << "moved copy " << v;
    const std::vector<std::int32_t> input_of = coincident_vertices(edited, input, 0.0f);
    for (std::uint32_t v = 0; v < input.vertex_count(); ++v) {
        if (new_index[v] < 0) continue;
        EXPECT_EQ(input_of[std::size_t(new_index[v])], std::int32_t(v));
    }
}

TEST(EditedAttributes, CoincidenceIsWithinTheToleranceRelativeToTheCharacteristicLength)
{
    const TriangleMesh input = test::flat_grid(5, 1.0f);
    const float l = diagonal_of(input);
    TriangleMesh edited = input;
    const float tolerance = 1e-5f * l;
    edited.positions[3].z += 0.5f * tolerance;
    edited.positions[7].z += 2.0f * tolerance;
    const std::vector<std::int32_t> input_of = coincident_vertices(edited, input, tolerance);
    ASSERT_EQ(input_of.size(), edited.vertex_count());
    for (std::size_t v = 0; v < input_of.size(); ++v) EXPECT_EQ(input_of[v], v == 7 ? -1 : std::int32_t(v)) << v;
    EXPECT_EQ(coincident_vertices(edited, TriangleMesh{}, tolerance), std::vector<std::int32_t>(edited.vertex_count(), -1));
    EXPECT_THROW(coincident_vertices(edited, input, -1.0f), UsageError);
    EXPECT_THROW(coincident_vertices(edited, input, std::nanf("")), UsageError);
}

TEST(EditedAttributes, PaintStrokesOfTheInputFrameApplyToTheEditedFrame)
{
    const TriangleMesh input = test::flat_grid(grid_n, grid_size);
    TriangleMesh edited = input;
    std::reverse(edited.positions.begin(), edited.positions.end());
    const auto n = static_cast<std::uint32_t>(input.vertex_count());
    for (Triangle& t : edited.triangles) t = {n - 1 - t[0], n - 1 - t[1], n - 1 - t[2]};
    // A flat plane has no region: only the strokes put vertices in it.
    const std::vector<PaintStroke> strokes{{.mode = PaintMode::add, .vertices = {0, 5}},
                                           {.mode = PaintMode::add, .vertices = {}, .center = Vec3f{0, 0, 0}, .radius = 0.01f}};
    EditedAttributeOptions o = options_for(input);
    o.with_feature = false;
    const EditedAttributes e = edited_frame_attributes(edited, input, {}, strokes, o);
    ASSERT_EQ(e.region.size(), edited.vertex_count());
    EXPECT_TRUE(e.feature.empty());
    const std::uint32_t centre = (grid_n / 2) * grid_n + grid_n / 2;
    for (std::uint32_t v = 0; v < n; ++v) {
        const std::uint32_t was = n - 1 - v;
        EXPECT_EQ(e.region[v], was == 0 || was == 5 || was == centre ? 1 : 0) << "edited vertex " << v;
    }
    const std::vector<PaintStroke> bad{{.mode = PaintMode::add, .vertices = {n}}};
    EXPECT_THROW(edited_frame_attributes(edited, input, {}, bad, o), UsageError);
}

TEST(EditedAttributes, AnUneditedFrameGetsTheDetectionsOwnArrays)
{
    const TriangleMesh frame = plane_with_bump(0.2f);
    FrameStore store("bump", {frame});
    FeatureDetector detector(store);
    detector.detect({.gamma = 2.0f});  // low enough that the bump is a feature
    ASSERT_FALSE(detector.features().empty()) << "the bump should be a feature";
    EditedAttributeOptions o;
    o.detection = detector.parameters();
    o.characteristic_length = detector.characteristic_length();
    const std::vector<std::int32_t> labels = detector.feature_labels(0);
    const EditedAttributes e = edited_frame_attributes(frame, frame, labels, detector.paint_strokes(0), o);
    EXPECT_EQ(e.curvature, *detector.diffused_curvature(0));
    EXPECT_EQ(e.region, detector.region(0));
    EXPECT_EQ(e.feature, labels);
    EXPECT_TRUE(same_geometry(frame, frame));
    EXPECT_FALSE(same_geometry(frame, test::flat_grid(grid_n, grid_size)));
}

TEST(EditedAttributes, OnlyTheRequestedArraysAreFilled)
{
    const TriangleMesh input = test::flat_grid(9, 1.0f);
    const TriangleMesh edited = test::grid(9, 1.0f, [](float x, float) { return 0.1f * x * x; });
    EditedAttributeOptions o = options_for(input);
    o.with_curvature = false;
    o.with_region = false;
    const EditedAttributes e = edited_frame_attributes(edited, input, input_labels(input), {}, o);
    EXPECT_TRUE(e.curvature.empty());
    EXPECT_TRUE(e.region.empty());
    EXPECT_EQ(e.feature.size(), edited.vertex_count());
}

TEST(EditedAttributes, BadOptionsAndInputsAreUsageErrors)
{
    const TriangleMesh input = test::flat_grid(5, 1.0f);
    const std::vector<std::int32_t> labels(input.vertex_count(), -1);
    EditedAttributeOptions o = options_for(input);
    EXPECT_NO_THROW(edited_frame_attributes(input, input, labels, {}, o));
    EXPECT_THROW(edited_frame_attributes(input, input, std::vector<std::int32_t>(3, -1), {}, o), UsageError);
    EditedAttributeOptions bad = o;
    bad.characteristic_length = 0;
    EXPECT_THROW(edited_frame_attributes(input, input, labels, {}, bad), UsageError);
    bad = o;
    bad.coincidence_tolerance = -1;
    EXPECT_THROW(edited_frame_attributes(input, input, labels, {}, bad), UsageError);
    bad = o;
    bad.detection.beta = -1;
    EXPECT_THROW(edited_frame_attributes(input, input, labels, {}, bad), UsageError);
}
