#pragma once
/// \file morphology.h
/// \brief Mathematical morphology on vertex sets of a triangle mesh, set operations and painting:
///        the topological filtering and painting tools of the paper (section 4.1, appendix B).
///
/// A mesh part R ⊂ N_X is a VertexMask: one byte per vertex, nonzero = member (every function
/// returns masks holding only 0 and 1). Neighbourhoods are neib(n) of equation 9, i.e. the rows of
/// a VertexAdjacency built from the same mesh.
///
/// Conventions, where the paper leaves room:
/// - Dilation. Equation 11 as printed, {n | ∃ n_i ∈ neib(n), n_i ∈ R}, would drop a member of R that
///   has no neighbour in R (an isolated vertex). We use the standard reading
///   dil(R) = R ∪ {n | ∃ n_i ∈ neib(n), n_i ∈ R}, so that R ⊆ dil(R) always holds.
/// - Erosion (equation 10) only looks at real neighbours: "outside the mesh" is not a neighbour, so
///   a vertex on the mesh boundary is kept as long as all its neighbours are in R. Eroding the whole
///   mesh, open or closed, gives the whole mesh; a vertex with no neighbours is never eroded.
/// - Orders. dil^k(R) is the set of vertices within k edges (graph hops) of R, and ero^k(R) the
///   members of R more than k hops away from every non-member; both are computed with one
///   breadth-first sweep bounded by k instead of k full passes. Order 0 is the identity.
///
/// \cite Serra 1986, Image Analysis and Mathematical Morphology.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "stsculpt/geometry/topology.h"
#include "stsculpt/triangle_mesh.h"
#include "stsculpt/vec3.h"

namespace stsculpt {

/// A mesh part R: one byte per vertex, nonzero = member. Same type the curvature threshold yields.
using VertexMask = std::vector<std::uint8_t>;

/// \brief The border ∂R (equation 8): members of R with at least one neighbour outside R.
/// \pre region.size() == adjacency.vertex_count().
/// \throw UsageError when the sizes differ.
VertexMask border(const VertexMask& region, const VertexAdjacency& adjacency);

/// \brief Erosion of order k (equations 10 and 13): ero^k(R).
/// \post ero^1(R) == R \ ∂R; ero^k(R) ⊆ R; ero^k(N_X) == N_X.
/// \throw UsageError when the sizes differ or order < 0.
VertexMask erosion(const VertexMask& region, const VertexAdjacency& adjacency, int order = 1);

/// \brief Dilation of order k (equations 11 and 12, read as R ∪ neighbours of R; see the file
///        comment): the vertices within `order` graph hops of R.
/// \post R ⊆ dil^k(R).
/// \throw UsageError when the sizes differ or order < 0.
VertexMask dilation(const VertexMask& region, const VertexAdjacency& adjacency, int order = 1);

/// \brief Opening of order k (equation 14): dil^k(ero^k(R)). Removes parts thinner than about 2k.
/// \post ope^k(R) ⊆ R.
/// \throw UsageError when the sizes differ or order < 0.
VertexMask opening(const VertexMask& region, const VertexAdjacency& adjacency, int order = 1);

/// \brief Closing of order k (equation 15): ero^k(dil^k(R)). Fills gaps narrower than about 2k.
/// \post R ⊆ clo^k(R).
/// \throw UsageError when the sizes differ or order < 0.
VertexMask closing(const VertexMask& region, const VertexAdjacency& adjacency, int order = 1);

/// \brief a ∪ b, a ∩ b and a \ b.
/// \throw UsageError when the sizes differ.
VertexMask mask_union(const VertexMask& a, const VertexMask& b);
VertexMask mask_intersection(const VertexMask& a, const VertexMask& b);
VertexMask mask_difference(const VertexMask& a, const VertexMask& b);

/// Number of members of a mask.
std::size_t member_count(const VertexMask& mask);

/// The morphology operators a filtering step can apply.
enum class MorphologyOp { erode, dilate, open, close };

/// "erode", "dilate", "open", "close".
std::string_view morphology_op_name(MorphologyOp op);
/// The inverse of morphology_op_name. \throw UsageError naming an unknown name.
MorphologyOp parse_morphology_op(std::string_view name);

/// One step of a topological filter, e.g. {close, 2} for the REST API's
/// `"morphology":[{"op":"close","order":2}]`.
struct MorphologyStep {
    MorphologyOp op = MorphologyOp::close;
    int order = 1;
};

/// \brief Applies `steps` to `region` in order (an empty list returns `region` as 0/1 values).
/// \throw UsageError when the sizes differ or a step's order is negative (before any work).
VertexMask apply_morphology(const VertexMask& region, const VertexAdjacency& adjacency,
                            std::span<const MorphologyStep> steps);

/// \brief The grey-level form of apply_morphology: erosion of order k takes each vertex's minimum
///        over its k-ring (the vertices within k edges, itself included), dilation the maximum.
///
/// Thresholding commutes with these flat operators (threshold decomposition), so for every gamma
///     { v | result[v] > gamma } == apply_morphology({ v | field[v] > gamma }, adjacency, steps).
/// A detector keeps this field in place of the adjacency: a gamma change then thresholds it,
/// without the mesh's neighbourhoods.
/// \post result.size() == field.size(); a NaN value counts as minus infinity (never above a
///       threshold) and comes out as one.
/// \throw UsageError when the sizes differ or a step's order is negative (before any work).
std::vector<float> apply_morphology_to_field(std::span<const float> field, const VertexAdjacency& adjacency,
                                             std::span<const MorphologyStep> steps);

/// Whether painting puts vertices into R or takes them out.
enum class PaintMode { add, remove };

/// \brief Paints the listed vertices into or out of one frame's mask (the paper's painting tool).
/// \return the number of vertices whose membership changed.
/// \post mask holds only 0 and 1 at the painted vertices; other entries are untouched.
/// \throw UsageError naming the first index >= mask.size(); the mask is then left unchanged.
std::size_t paint_vertices(VertexMask& mask, std::span<const std::uint32_t> vertices, PaintMode mode);

/// \brief Paints every vertex n with |pos(n) - center| <= radius (inclusive, evaluated in double
///        precision) into or out of the mask.
/// \pre mask.size() == mesh.vertex_count().
/// \return the number of vertices whose membership changed.
/// \throw UsageError when the sizes differ, radius is negative or not finite, or center is not
///        finite; the mask is then left unchanged.
std::size_t paint_sphere(VertexMask& mask, const TriangleMesh& mesh, Vec3f center, float radius,
                         PaintMode mode);

} // namespace stsculpt
