#pragma once
/// \file preview.h
/// \brief Shaded pictures of frames for looking at edits: a perspective view of a mesh drawn
///        through the Rasterizer interface (the CPU reference or headless EGL), and contact
///        sheets of several such pictures (`stsculpt preview`).
///
/// A picture is a 3-channel StampImage (linear RGB in [0, 1], row 0 at the bottom, as every image
/// of the library): the liquid in a light blue shaded by two directional lights (Lambert, both
/// sides lit, so that a hole shows as the background behind it and a crack as a dark line), its
/// tint darkening with height below the top of the camera's box (the same for every frame of a
/// sheet).

#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/rasterizer.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct PreviewCamera {
    Vec3f eye{0, -2, 1};
    Vec3f target{};
    Vec3f up{0, 0, 1};
    float fov_degrees = 30;
    /// Heights (z) the tint spans: darkest at `low`, lightest at `high`.
    float low = -1, high = 1;
};

/// A camera looking at the box's centre from `elevation` degrees above its horizontal (xy) plane
/// and `azimuth` degrees about z (0: from -y), far enough to see the whole box; the tint spans the
/// box's heights.
PreviewCamera framing_camera(const BoundingBox& box, float elevation_degrees = 35, float azimuth_degrees = -30,
                             float fov_degrees = 30);

/// \brief Draws `mesh` seen by `camera` into a width x height picture.
/// \pre 1 <= width, height <= 16384. Triangles with a corner behind the camera are left out.
/// \throw UsageError for sizes out of range; errors of the rasterizer.
StampImage render_preview(const TriangleMesh& mesh, const PreviewCamera& camera, std::uint32_t width, std::uint32_t height,
                          Rasterizer& rasterizer);

/// \brief Tiles pictures of one size into rows of `columns`, left to right then top to bottom,
///        with a `gap`-pixel dark border around each.
/// \pre every picture has the first one's size and 3 channels; columns >= 1.
/// \throw UsageError otherwise or for an empty list.
StampImage contact_sheet(std::span<const StampImage> pictures, std::uint32_t columns, std::uint32_t gap = 4);

} // namespace stsculpt
