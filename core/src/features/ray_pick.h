#pragma once
// Ray picking on a frame for FeatureDetector::pick_ray(): a one-level box prefilter over runs of
// consecutive triangles, then Moller-Trumbore on the triangles of the boxes the ray meets. Private
// to the core library.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt::detail {

/// Boxes of consecutive runs of 64 triangles: mesher output is spatially coherent in face order,
/// so such runs have tight boxes (a one-level bounding volume hierarchy).
std::vector<BoundingBox> ray_pick_boxes(const TriangleMesh& mesh);

/// The corner nearest to where the ray (origin, direction) first meets a triangle of `mesh`,
/// either side facing; nullopt when it meets none. \pre `boxes` is ray_pick_boxes(mesh), the ray
/// finite with a non-zero direction.
std::optional<std::uint32_t> nearest_hit_corner(const TriangleMesh& mesh, std::span<const BoundingBox> boxes, Vec3f origin,
                                                Vec3f direction);

} // namespace stsculpt::detail
