#pragma once
/// \file edited_attributes.h
/// \brief The detection's per-vertex attributes (curvature, region, feature) for an edited frame:
///        one whose geometry a paste or a cut changed, so that the detection's own arrays, which
///        describe the input frame's vertices, no longer apply.
///
/// - curvature and region are computed on the edited mesh with the detection's own steps
///   (vertex_curvature in units of 1/L(M), diffuse_curvature with beta and lambda,
///   detection_region with gamma, the threshold mode, the morphology and the frame's paint
///   strokes), so the colour map and the region show the edited surface.
/// - feature is transferred from the input frame only where the geometry is unchanged: an edited
///   vertex that coincides with an input vertex (within a tolerance relative to L(M), found with a
///   k-d tree over the input positions) takes that vertex's label; every other vertex gets -1.
///   An edited surface is not segmented or aggregated again: the feature list stays the input's.
/// - Paint strokes were made on the input frame: a sphere stroke is applied to the edited positions
///   as it is, a vertex stroke to the edited vertices that coincide with the listed input vertices.
///
/// Which paste produced a vertex is not reported: insertions drop per-vertex attributes and a
/// stitched insertion compacts the target's vertices, so the edit model does not know a vertex's
/// origin without threading one through every insertion.
///
/// An edited frame whose geometry equals its input frame's needs none of this: the caller serves
/// the detection's own arrays (same_geometry()).

#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/features/detection.h"
#include "stsculpt/features/morphology.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct EditedAttributeOptions {
    /// The detection the attributes follow (FeatureDetector::parameters()): beta and lambda for the
    /// curvature; gamma, the threshold mode and the morphology for the region. Aggregation is unused.
    DetectionParameters detection;
    /// L(M) of the input sequence (FeatureDetector::characteristic_length()): the curvature's unit
    /// and the scale of the coincidence tolerance.
    float characteristic_length = 1.0f;
    /// An edited vertex within coincidence_tolerance * L(M) of an input vertex coincides with it.
    /// 1e-5 is the weld tolerance of stitched insertion (relative to L(S) there): a part cut and
    /// pasted back in place comes back within it. It is far below the edge lengths of liquid
    /// meshes (core/README.md, "Attributes of edited frames"), so a vertex that truly moved is not
    /// taken for its old self; an unmoved vertex is at distance 0 from itself, so sliver edges
    /// never give it a neighbour's label.
    float coincidence_tolerance = 1e-5f;
    bool with_curvature = true;  ///< fill EditedAttributes::curvature
    bool with_region = true;     ///< fill EditedAttributes::region
    bool with_feature = true;    ///< fill EditedAttributes::feature
};

struct EditedAttributes {
    std::vector<float> curvature;  ///< diffused curvature of the edited mesh, units of 1/L(M)
    VertexMask region;  ///< R of the edited mesh: 0 or 1 per vertex
    std::vector<std::int32_t> feature;  ///< index into the detection's features, or -1
};

/// Whether two meshes have the same positions (bit for bit) and the same triangles in the same
/// order: then every per-vertex array of one describes the other.
bool same_geometry(const TriangleMesh& a, const TriangleMesh& b);

/// \brief Per vertex of `edited`, the index of the vertex of `input` nearest to it when that one is
///        within `tolerance` (absolute, in the meshes' length unit), else -1. Where several input
///        vertices share the edited vertex's position, any one of them.
/// \post result.size() == edited.vertex_count(). An empty input gives all -1. O(V_e + V_i) when
///       the edited vertices are the input's in order with pieces removed or appended, plus
///       O(V_i log V_i + k log V_i) for a k-d tree when k of them are not.
/// \throw UsageError when tolerance is negative or not finite.
std::vector<std::int32_t> coincident_vertices(const TriangleMesh& edited, const TriangleMesh& input, float tolerance);

/// \brief The attributes the options ask for, describing `edited`'s vertices (see the file comment).
/// \param input the input frame the edit started from.
/// \param input_features per input vertex, the index of its feature or -1
///        (FeatureDetector::feature_labels); only read when with_feature.
/// \param input_strokes the input frame's paint strokes (FeatureDetector::paint_strokes); only read
///        when with_region.
/// \pre the meshes satisfy the TriangleMesh invariant.
/// \post each requested array has edited.vertex_count() entries; the others are empty. Deterministic.
///       For an edited mesh that equals `input`, curvature equals the detection's diffused curvature
///       and feature equals input_features.
/// \throw UsageError for invalid detection parameters (validate()), a characteristic length that
///        is not positive and finite, a negative or non-finite tolerance, input_features of the
///        wrong size, or a stroke naming an input vertex out of range.
EditedAttributes edited_frame_attributes(const TriangleMesh& edited, const TriangleMesh& input,
                                         std::span<const std::int32_t> input_features,
                                         std::span<const PaintStroke> input_strokes,
                                         const EditedAttributeOptions& options = {});

} // namespace stsculpt
