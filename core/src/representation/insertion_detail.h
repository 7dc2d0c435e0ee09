#pragma once
// Shared by the insertions that change a target's topology (stitching.cpp, seating.cpp) and the
// round trip measurement (copy.cpp).

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "stsculpt/representation/insertion.h"

namespace stsculpt::detail {

inline constexpr std::uint32_t absent = ~0u;

/// Where the vertices went: per target vertex its index in the result (absent when taken out),
/// per piece vertex its index in the result (appended, or the target vertex it was welded to).
struct PieceMap {
    std::vector<std::uint32_t> target_to_result;
    std::vector<std::uint32_t> part_to_result;
};

/// insert_stitched_mesh, reporting where the vertices went.
InsertionReport stitch(InsertionTarget& target, const TriangleMesh& part, std::span<const std::vector<std::uint32_t>> part_loops,
                       const Placement& placement, PieceMap* map);

/// insert_relative_mesh, reporting where the vertices went.
InsertionReport seat_relative(InsertionTarget& target, const ClipFrame& frame, const Placement& placement, float weight,
                              PieceMap* map);

/// Joins two closed loops of result vertices by a triangle strip: walked from their closest pair
/// of vertices, the strip of least total edge length (dynamic programming). Both run
/// the way the piece's boundary does (the piece on the left of `inner`, the strip on the left of
/// `outer`). Degenerate triangles (a repeated vertex) are skipped.
void zip_loops(std::span<const std::uint32_t> inner, std::span<const std::uint32_t> outer,
               const std::function<Vec3f(std::uint32_t)>& position, std::vector<Triangle>& triangles);

} // namespace stsculpt::detail
