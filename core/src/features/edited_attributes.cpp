#include "stsculpt/features/edited_attributes.h"

#include <cmath>
#include <optional>
#include <string>

#include "geometry/point_kd_tree.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/topology.h"

namespace stsculpt {

bool same_geometry(const TriangleMesh& a, const TriangleMesh& b)
{
    return a.positions == b.positions && a.triangles == b.triangles;
}

std::vector<std::int32_t> coincident_vertices(const TriangleMesh& edited, const TriangleMesh& input, float tolerance)
{
    if (!(tolerance >= 0) || !std::isfinite(tolerance))
        throw UsageError("the coincidence tolerance must be finite and >= 0, got " + std::to_string(tolerance));
    std::vector<std::int32_t> result(edited.vertex_count(), -1);
    const std::size_t n_input = input.vertex_count();
    if (n_input == 0) return result;
    // Edits keep the input's untouched vertices in their order (cuts and stitched insertions
    // compact the removed ones away, meshes are appended), so a cursor walking the input in step
    // with the edited vertices finds most of them at distance 0 without a query; the tree answers
    // the others and moves the cursor past a compacted gap.
    const detail::PointCloud cloud{&input.positions};
    std::optional<detail::KdTree> tree;
    const float squared_tolerance = tolerance * tolerance;
    std::size_t cursor = 0;
    for (std::size_t v = 0; v < edited.vertex_count(); ++v) {
        const Vec3f& p = edited.positions[v];
        if (cursor < n_input && p == input.positions[cursor]) {
            result[v] = static_cast<std::int32_t>(cursor++);
            continue;
        }
        if (!tree) tree.emplace(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(detail::kd_tree_leaf_size));
        const detail::NearestPoint n = detail::nearest_point(*tree, p);
        if (n.squared_distance > squared_tolerance) continue;
        result[v] = static_cast<std::int32_t>(n.index);
        if (n.squared_distance == 0 && n.index >= cursor) cursor = n.index + std::size_t{1};
    }
    return result;
}

namespace {

/// The input frame's strokes restated for the edited frame: spheres as they are, vertex lists
/// through the correspondence (every edited vertex coinciding with a listed input vertex).
std::vector<PaintStroke> edited_strokes(std::span<const PaintStroke> strokes, std::span<const std::int32_t> input_of,
                                        std::size_t input_vertices)
{
    std::vector<PaintStroke> result;
    result.reserve(strokes.size());
    std::vector<std::uint8_t> listed;
    for (const PaintStroke& s : strokes) {
        if (s.center) {
            result.push_back(s);
            continue;
        }
        listed.assign(input_vertices, 0);
        for (std::uint32_t v : s.vertices) {
            if (v >= input_vertices)
                throw UsageError("paint stroke vertex " + std::to_string(v) + " is out of range (the input frame has " +
                                 std::to_string(input_vertices) + " vertices)");
            listed[v] = 1;
        }
        PaintStroke mapped{.mode = s.mode, .vertices = {}, .center = std::nullopt, .radius = 0};
        for (std::size_t e = 0; e < input_of.size(); ++e)
            if (input_of[e] >= 0 && listed[static_cast<std::size_t>(input_of[e])])
                mapped.vertices.push_back(static_cast<std::uint32_t>(e));
        result.push_back(std::move(mapped));
    }
    return result;
}

bool has_vertex_stroke(std::span<const PaintStroke> strokes)
{
    for (const PaintStroke& s : strokes)
        if (!s.center) return true;
    return false;
}

} // namespace

EditedAttributes edited_frame_attributes(const TriangleMesh& edited, const TriangleMesh& input,
                                         std::span<const std::int32_t> input_features,
                                         std::span<const PaintStroke> input_strokes, const EditedAttributeOptions& o)
{
    validate(o.detection);
    const float l = o.characteristic_length;
    if (!(l > 0) || !std::isfinite(l))
        throw UsageError("the characteristic length L(M) must be positive and finite, got " + std::to_string(l));
    if (!(o.coincidence_tolerance >= 0) || !std::isfinite(o.coincidence_tolerance))
        throw UsageError("the coincidence tolerance must be finite and >= 0, got " + std::to_string(o.coincidence_tolerance));
    if (o.with_feature && input_features.size() != input.vertex_count())
        throw UsageError("edited_frame_attributes: " + std::to_string(input_features.size()) +
                         " feature labels for an input frame of " + std::to_string(input.vertex_count()) + " vertices");

    const bool need_correspondence = o.with_feature || (o.with_region && has_vertex_stroke(input_strokes));
    const std::vector<std::int32_t> input_of =
        need_correspondence ? coincident_vertices(edited, input, o.coincidence_tolerance * l) : std::vector<std::int32_t>{};

    EditedAttributes result;
    if (o.with_curvature || o.with_region) {
        const VertexAdjacency adjacency = vertex_adjacency(edited);
        result.curvature = diffuse_curvature(vertex_curvature(edited, {.length_scale = l}), adjacency,
                                             {.iterations = o.detection.beta, .lambda = o.detection.lambda});
        if (o.with_region)
            result.region = detection_region(result.curvature, edited, adjacency, o.detection,
                                             edited_strokes(input_strokes, input_of, input.vertex_count()));
        if (!o.with_curvature) result.curvature = {};
    }
    if (o.with_feature) {
        result.feature.assign(edited.vertex_count(), -1);
        for (std::size_t v = 0; v < input_of.size(); ++v)
            if (input_of[v] >= 0) result.feature[v] = input_features[static_cast<std::size_t>(input_of[v])];
    }
    return result;
}

} // namespace stsculpt
