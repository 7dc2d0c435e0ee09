#pragma once
/// \file polygon_triangulation.h
/// \brief Triangulating a planar polygon with holes: the holes are bridged into the outer boundary
///        and the resulting polygon is ear-clipped (D. Eberly, "Triangulation by Ear Clipping",
///        Geometric Tools, 2002), then Lawson's edge flips make the result the constrained Delaunay
///        triangulation of the polygon (every polygon edge stays a triangle edge).
///
/// Used where a pasted feature meets the target surface (seating.h): the ring between the
/// feature's boundary loop and the border of the hole cut for it, seen along the paste's up axis.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

using Point2 = std::array<double, 2>;

/// \brief Triangulates the polygon `outer` minus the polygons `holes`.
/// \param points 2D positions; the loops below are indices into it.
/// \param outer a simple polygon, counter-clockwise, at least 3 vertices.
/// \param holes simple polygons, clockwise, inside `outer` and disjoint from each other and from
///        its boundary; each at least 3 vertices.
/// \post triangles counter-clockwise in 2D, using only the loops' vertices, covering the polygon
///       exactly; every loop edge is an edge of one triangle; no other edge is crossed by a loop;
///       the triangulation is constrained Delaunay (no flip of a non-loop edge improves it).
/// \return nullopt when no triangulation was found (the loops are not as required: crossing,
///         wrongly oriented, a hole outside).
std::optional<std::vector<Triangle>> triangulate_polygon(std::span<const Point2> points, std::span<const std::uint32_t> outer,
                                                         std::span<const std::vector<std::uint32_t>> holes = {});

/// Twice the signed area of a 2D polygon (positive: counter-clockwise).
double signed_area2(std::span<const Point2> points, std::span<const std::uint32_t> loop);

} // namespace stsculpt
