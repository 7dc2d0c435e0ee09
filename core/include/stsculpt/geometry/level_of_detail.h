#pragma once
/// \file level_of_detail.h
/// \brief Simplified proxies of a frame, for the browser while it plays or scrubs: a triangle
///        budget the client asks for, met by meshoptimizer's simplifier (quadric edge collapse,
///        Garland & Heckbert 1997; meshopt_simplify). Its collapses keep the proxy's vertices a
///        subset of the frame's, so every proxy vertex names a full-resolution vertex and carries
///        that vertex's attributes exactly.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct ProxyOptions {
    /// The most triangles the proxy may have. \pre >= 1.
    std::size_t max_triangles = 50000;
    /// Frames of at most this many triangles are simplified by edge collapse, larger ones by the
    /// grid alone: edge collapse runs at about 1M triangles per second here (1.7 s for a 1.7M
    /// triangle frame), the grid at about 20M (88 ms), with about 8 times its error.
    std::size_t collapse_limit = 200000;
    /// Frame vertices the reported distance is measured from (evenly strided; all when fewer).
    std::size_t distance_samples = 4096;
};

struct MeshProxy {
    /// The frame's positions at the kept vertices, compacted; the frame's attributes likewise.
    TriangleMesh mesh;
    /// Per proxy vertex, the frame's vertex it is.
    std::vector<std::uint32_t> source_vertex;
    std::size_t source_triangles = 0;
    /// The largest distance from the sampled frame vertices to the proxy's surface, in the frame's
    /// units: the one-sided Hausdorff distance of the samples, exact (a bounding-volume hierarchy
    /// over the proxy's triangles finds each vertex's nearest). The other side is 0, every proxy
    /// vertex being a frame vertex. 0 when the frame was within the budget already (the proxy is
    /// the frame).
    float distance = 0;
};

/// \brief A proxy of `mesh` within `options.max_triangles` triangles.
///
/// A frame within the budget is its own proxy (source_vertex the identity). Otherwise, on a frame
/// within options.collapse_limit, meshopt_simplify collapses edges, borders free to move, until
/// the budget is met; when the mesh's topology stops it short (liquid caches hold many tiny closed
/// parts, each of which keeps a few triangles), and on larger frames from the start,
/// meshopt_simplifySloppy, which merges vertices on a grid regardless of topology, takes the
/// result the rest of the way. Vertices no proxy triangle uses are dropped.
/// \pre validate(mesh) passes, options.max_triangles >= 1.
/// \post mesh.face_count() <= options.max_triangles (for a frame with at least one triangle, the
///       proxy keeps at least one); every proxy triangle's corners are distinct proxy vertices;
///       mesh.positions[i] == input.positions[source_vertex[i]].
/// \throw UsageError when options.max_triangles is 0.
MeshProxy simplify_to_budget(const TriangleMesh& mesh, const ProxyOptions& options = {});

/// A per-vertex attribute of the proxy's frame, at the proxy's vertices (what simplify_to_budget
/// does with the frame's own attributes, for arrays kept beside the mesh).
/// \pre attribute.values holds attribute.components values for every frame vertex.
VertexAttribute carry_to_proxy(const MeshProxy& proxy, const VertexAttribute& attribute);

} // namespace stsculpt
