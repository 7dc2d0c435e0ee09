#pragma once
/// \file inbetween.h
/// \brief In-between frames for retimed pastes of mesh representations (temporal coherence).
///
/// Stamps blend linearly between two clip frames (edit_model.h). Meshes cannot: neighbouring
/// frames have no correspondence and different topology. An in-between at clip time k + a is the
/// nearer of the two frames moved part of the way toward the other: each vertex goes a share of
/// the way to the closest point of the other frame's surface (closest_point.h). To first order
/// that moves a surface the way it moves between the frames (a translated sphere's points, moved
/// by the normal part of the translation, give the translated sphere), so a paste slowed down
/// changes a little on every output frame instead of holding a frame and then jumping.

#include <array>
#include <cstdint>
#include <vector>

#include "stsculpt/representation/clip.h"

namespace stsculpt {

/// Per vertex of one frame, the closest point of another frame's surface, as a triangle of that
/// frame and barycentric weights.
struct FrameCorrespondence {
    std::vector<std::uint32_t> triangle;  ///< ~0u: the other frame's nearest vertex `vertex`
    std::vector<std::uint32_t> vertex;
    std::vector<std::array<float, 3>> weights;
};

/// \pre from.kind == to.kind, a mesh, stitched or relative mesh; to.mesh has vertices.
FrameCorrespondence correspond(const ClipFrame& from, const ClipFrame& to);

/// `from` with every vertex moved `share` (0 to 1) of the way to its corresponding point on `to`;
/// for a relative mesh, its base point too (so a vertex on the boundary stays on its base).
/// \pre correspondence = correspond(from, to).
ClipFrame inbetween(const ClipFrame& from, const ClipFrame& to, const FrameCorrespondence& correspondence, float share);

} // namespace stsculpt
