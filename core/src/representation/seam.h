#pragma once
// The seam of a seated piece (seating.h, step 3): the target taken out under the piece's
// footprint and the ring between the hole and the piece triangulated. Private to the core library.

#include <vector>

#include "representation/insertion_detail.h"
#include "representation/surface_probe.h"

namespace stsculpt::detail {

/// A piece ready to be seated: final positions, triangles and boundary loops (the piece on their
/// left, their vertices on the target surface).
struct Piece {
    std::vector<Vec3f> positions;
    std::vector<Triangle> triangles;
    std::vector<std::vector<std::uint32_t>> loops;
};

/// Takes out the layer's triangles under the piece's footprint, adds the piece and closes the
/// ring between them; target vertices that stay keep their positions and order, the piece's are
/// appended (then any centre a fan needed). Reports where the vertices went through `map`.
InsertionReport seat_piece(InsertionTarget& target, const SurfaceProbe& probe, const std::vector<std::uint8_t>& layer,
                           const Piece& piece, PieceMap* map);

} // namespace stsculpt::detail
