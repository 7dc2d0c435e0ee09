#pragma once
/// \file domain_walls.h
/// \brief The band of a frame along the walls of the simulation domain, so that the meniscus where
///        the liquid meets a tank's walls stays apart from the features beside it.
///
/// A simulated liquid in a tank is a closed surface whose sides and floor lie on the domain's
/// walls; where two walls meet, and where the free surface climbs a wall (the meniscus), the
/// surface is sharply curved in every frame, so detection selects it at any useful gamma. It is no
/// feature anyone wants to edit, and where a wave or a hull comes close to a wall the region joins
/// it, so that one component holds both. Segmentation (segmentation.h) therefore never joins a
/// vertex of this band to one outside it; the frame features in the band are the domain's
/// boundary (features/feature_catalog.h marks the space-time features made of them).
///
/// The walls are faces of the bounding box of the whole sequence (the box L(M) is the diagonal
/// of) that the liquid touches in this frame over a real area: a share of the frame's vertices
/// lies on the face. A face only a crest or a drop reaches (the top of the box) touches a few
/// vertices and is no wall. Distances are in units of the frame's typical edge length, so the
/// band keeps its width in rings at any simulation resolution.

#include <cstdint>

#include "stsculpt/features/morphology.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct DomainWallOptions {
    /// A vertex lies on a face of the box when it is within this many typical edges of it (liquid
    /// meshers put the surface about half a cell inside the domain).
    float contact_edges = 0.5f;
    /// A face is a wall of the frame when at least this share of the frame's vertices lie on it.
    float min_contact_share = 0.01f;
    /// The band: vertices within this many typical edges of a wall (the meniscus of the real
    /// tanks reaches three to four edges from the wall after the default diffusion).
    float band_edges = 5.0f;
};

/// \brief The typical edge length of a mesh: the root mean square length of the edges of every
///        16th triangle (a deterministic sample; 0 for a mesh without triangles).
float typical_edge_length(const TriangleMesh& mesh);

/// \brief Per vertex, 1 when the vertex lies within options.band_edges typical edges of a wall of
///        `domain` (see the file comment), else 0.
/// \param domain the bounding box of the whole sequence.
/// \post result.size() == mesh.vertex_count(); all 0 when no face of the box is a wall of this
///       frame (an ocean patch, a splash in the open) or the mesh has no triangles. O(V + F / 16).
/// \throw UsageError when an option is negative or not finite.
VertexMask domain_wall_band(const TriangleMesh& mesh, const BoundingBox& domain, const DomainWallOptions& options = {});

} // namespace stsculpt
