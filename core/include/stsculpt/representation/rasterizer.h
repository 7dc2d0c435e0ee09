#pragma once
/// \file rasterizer.h
/// \brief The one interface GL hides behind: orthographic rasterisation of a triangle mesh with
///        per-vertex float attributes into float images (paper section 5.1, "sampled on the GPU
///        using the standard off-screen rasterization pipeline").
///
/// Two implementations give the same output: the CPU reference (cpu_rasterizer(), here) and the
/// headless EGL one (stsculpt_gl target, gl/egl_rasterizer.h). Conventions, shared by both:
/// - vertex positions are given in texel units: x in [0, width], y in [0, height]; texel (i, j)
///   covers [i, i+1] x [j, j+1] and is sampled at its centre (i + 0.5, j + 0.5);
/// - a texel is covered by a triangle when its centre is inside it; centres exactly on an edge
///   follow the top-left rule, as GL does, so two triangles sharing an edge never both cover it;
///   as GL applies it with row 0 at the bottom (checked against Mesa by rasterizer_test), a
///   centre on an edge belongs to the triangle when the edge is a left edge (the triangle lies to
///   its right) or a horizontal edge with the triangle above it;
/// - attributes are interpolated linearly (barycentrically) at the texel centre;
/// - where several triangles cover a texel, the one with the largest depth wins (z is "height
///   along the stamp normal": the layer seen from above);
/// - both orientations are rasterised (no culling).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "stsculpt/representation/clip.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

struct RasterInput {
    /// x, y in texel units, z the depth (larger wins).
    std::vector<Vec3f> positions;
    std::vector<Triangle> triangles;
    /// channels floats per vertex, vertex-major; 1 to 8 channels.
    std::uint32_t channels = 0;
    std::vector<float> attributes;
};

struct RasterOutput {
    /// `channels` interpolated attributes per texel (0 where not covered).
    StampImage image;
    /// 1 channel: 1 where covered, else 0.
    StampImage coverage;
    /// Texels covered by more than one triangle (overlapping layers: a fold).
    std::uint64_t overlapping_texels = 0;
    /// Texels covered at all.
    std::uint64_t covered_texels = 0;
};

class Rasterizer {
public:
    virtual ~Rasterizer() = default;
    /// "cpu" or "egl (<GL renderer string>)".
    virtual std::string name() const = 0;
    /// \pre width, height in [1, 16384]; every index in range; channels in [1, 8];
    ///      attributes.size() == positions.size() * channels.
    /// \throw UsageError when the preconditions do not hold; Error when the GPU path fails.
    virtual RasterOutput rasterize(const RasterInput& input, std::uint32_t width, std::uint32_t height) = 0;
};

/// The CPU reference rasteriser. Thread-safe (no state).
std::unique_ptr<Rasterizer> cpu_rasterizer();

/// Checks the preconditions of Rasterizer::rasterize, so that every implementation rejects the
/// same inputs with the same message. Also rejects non-finite positions (no texel could be
/// assigned to them, and GL's behaviour on them is undefined).
/// \throw UsageError naming the first violated precondition.
void check_raster_input(const RasterInput& input, std::uint32_t width, std::uint32_t height);

} // namespace stsculpt
