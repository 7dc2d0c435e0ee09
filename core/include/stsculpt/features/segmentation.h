#pragma once
/// \file segmentation.h
/// \brief Segmentation (paper section 4.2): the connected components C_k^t of a frame's region of
///        interest R^t, and the geometric statistics of each (its frame feature).
///
/// Frames are independent, so callers parallelise across frames; every function here is reentrant
/// (no global or static state) and runs in O(V + F).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/features/frame_feature.h"
#include "stsculpt/features/morphology.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// The label a vertex outside R carries.
inline constexpr std::int32_t no_component = -1;

/// Connected components of a mask: labels[v] is v's component in [0, count), or no_component.
struct VertexComponents {
    std::vector<std::int32_t> labels;
    std::size_t count = 0;
};

/// \brief Connected components of R: breadth-first search over the adjacency restricted to R (two
///        members are connected when they share a face, equation 9).
/// \param sides when not empty, a per-vertex side (0 or nonzero): two members are connected only
///        when they are also on the same side. Detection passes the band along the domain's walls
///        (domain_walls.h), so that a wall's meniscus and a feature touching it are two
///        components.
/// \post Components are numbered by their lowest vertex index: if u < v are the lowest vertices of
///       components a and b, then a < b. The numbering is therefore deterministic and stable for
///       the same frame and mask.
/// \throw UsageError when region.size() != adjacency.vertex_count() or sides is neither empty nor
///        of that size.
VertexComponents connected_components(const VertexMask& region, const VertexAdjacency& adjacency,
                                      std::span<const std::uint8_t> sides = {});

/// \brief The same components from the mesh's faces alone (union-find over their edges), for a
///        caller that does not hold the adjacency: building it costs more than the search.
/// \post labels and count equal those of the adjacency form on the same mesh.
/// \throw UsageError when region.size() != mesh.vertex_count(), sides is neither empty nor of that
///        size, or a face names a vertex out of range.
VertexComponents connected_components(const VertexMask& region, const TriangleMesh& mesh,
                                      std::span<const std::uint8_t> sides = {});

/// What frame_feature_stats() may measure beyond the geometry.
struct FrameFeatureInputs {
    /// Per vertex, the curvature whose mean over each part is FrameFeatureStats::mean_curvature.
    std::span<const float> curvature;
    /// Per vertex, nonzero in the band along the domain's walls (FrameFeatureStats::wall_vertex_count).
    std::span<const std::uint8_t> wall_band;
};

/// \brief The statistics of every component, in component order, from one pass over the vertices
///        and one over the faces (O(V + F); the only allocations are O(components) and one byte
///        per adjacency entry for edge parity).
///
/// Definitions (S is the part: the faces whose three corners carry label k):
/// - vertex_count, first_vertex: the number and the lowest index of vertices labelled k.
/// - area: the sum of S's triangle areas.
/// - center: the area-weighted mean of S's triangle centroids; the mean of the component's vertex
///   positions when the area is 0.
/// - closed: the component has no border in the mask sense (no face joins one of its vertices to a
///   vertex outside it) AND every edge of S is shared by an even number (>= 2) of S's faces, i.e.
///   no mesh-boundary edge. A whole droplet is closed, a patch of the pool is not; two closed
///   pieces glued along a non-manifold edge (4 faces) are closed; a component with no face at all
///   (an isolated vertex) is not.
/// - volume: |Σ a·(b×c) / 6| over S's faces (divergence theorem) when closed, 0 otherwise.
/// - wall_vertex_count, mean_curvature: from `inputs` (0 without them).
/// Sums are accumulated in double precision.
///
/// \pre labels come from connected_components() on the same mesh (any labelling in which faces
///      never join two different labels gives the same definitions, except that a face joining
///      two labels makes both parts open).
/// \throw UsageError when labels.size() != mesh.vertex_count(), adjacency does not match the mesh,
///        a label is neither no_component nor in [0, component_count), or an input is neither
///        empty nor one value per vertex.
FrameFeatures frame_feature_stats(const TriangleMesh& mesh, const VertexAdjacency& adjacency,
                                  std::span<const std::int32_t> labels, std::size_t component_count,
                                  const FrameFeatureInputs& inputs = {});

/// \brief Segmentation and statistics in one call: connected_components() (inputs.wall_band as
///        the sides) then frame_feature_stats().
/// \param components when not null, receives the labels.
/// \throw UsageError as the two functions do.
FrameFeatures frame_features(const TriangleMesh& mesh, const VertexAdjacency& adjacency,
                             const VertexMask& region, VertexComponents* components = nullptr,
                             const FrameFeatureInputs& inputs = {});

/// \brief The same, without the adjacency: the components from the faces, and the edge parity of
///        border-free parts from the XOR of 64-bit hashes of their edges (O(V + F), no allocation
///        per edge). The result equals the adjacency form's, but that an odd edge may go unseen
///        with a probability of about 2^-64 per part.
FrameFeatures frame_features(const TriangleMesh& mesh, const VertexMask& region, VertexComponents* components = nullptr,
                             const FrameFeatureInputs& inputs = {});

} // namespace stsculpt
