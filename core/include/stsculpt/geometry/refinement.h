#pragma once
/// \file refinement.h
/// \brief Refining a triangle mesh where a finer resolution is wanted: longest-edge bisection
///        along the longest-edge propagation path (M.-C. Rivara, "New longest-edge algorithms for
///        the refinement and/or improvement of unstructured triangulations", IJNME 40, 1997).
///
/// Used where a stamp lands on a coarser target (insertion.h): the target is refined inside the
/// stamp's window to the scaled source's resolution and graded back to its own resolution around
/// it, so that the stamp's detail has vertices to move. Each split bisects an edge that is the
/// longest of both triangles sharing it (the path is followed until such a pair is found), so the
/// mesh stays conforming (no vertex in the middle of another triangle's edge) and the smallest
/// angles stay bounded away from zero.

#include <cstddef>
#include <functional>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct RefinementOptions {
    /// The longest wanted edge at a point (an edge's midpoint): INFINITY where the mesh stays as
    /// it is. Must be positive.
    std::function<float(const Vec3f&)> max_edge;
    /// At most this many vertices are added; refinement stops there (the budget of a paste).
    std::size_t max_new_vertices = 1u << 20;
};

struct RefinementReport {
    std::size_t new_vertices = 0;
    bool budget_reached = false;
};

/// \brief Splits, at their midpoints, edges longer than options.max_edge there, until none is (or
///        the budget is spent).
/// \pre mesh is edge-manifold where it is refined (an edge used by at most two triangles, in
///      opposite directions); max_edge is positive everywhere.
/// \post the old vertices keep their indices and positions, new ones are appended at edge
///       midpoints; triangles keep their orientation; no T-junction is made; per-vertex attributes
///       get the mean of the edge's two ends.
/// \throw UsageError when max_edge gives a value that is not positive.
RefinementReport refine(TriangleMesh& mesh, const RefinementOptions& options);

} // namespace stsculpt
