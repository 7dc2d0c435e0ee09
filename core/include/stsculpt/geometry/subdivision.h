#pragma once
/// \file subdivision.h
/// \brief Loop subdivision (C. Loop, "Smooth Subdivision Surfaces Based on Triangles", 1987), for
///        production-size test frames made from the data's frames (about 1M vertices from a 50k
///        frame in two levels) without committing them. OpenMesh's uniform LoopT subdivider does
///        the work: its halfedge masks, boundaries included, are well tested.

#include <cstddef>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct SubdivisionResult {
    TriangleMesh mesh;
    /// Input faces OpenMesh's halfedge kernel refused (a complex edge or vertex, which liquid
    /// caches contain): they and what they would have become are missing from `mesh`.
    std::size_t faces_refused = 0;
};

/// \brief `levels` rounds of Loop subdivision: each splits every triangle into four at its edge
///        midpoints, then moves the vertices by Loop's masks (new edge vertices 3/8, 3/8, 1/8,
///        1/8; old vertices Warren's weights; boundary edges and vertices by the curve masks).
/// \pre validate(mesh) passes.
/// \post With (V, E, F) counted over the faces OpenMesh accepted, one level gives V + E vertices and
///       4 F faces. Vertices no input face uses are dropped; one that only refused faces used stays,
///       unconnected. Every new position is a convex combination of old ones, so the bounding box
///       never grows.
/// \throw UsageError when levels is outside [0, 6] or the result would pass 2^31 faces.
SubdivisionResult loop_subdivide(const TriangleMesh& mesh, int levels);

} // namespace stsculpt
