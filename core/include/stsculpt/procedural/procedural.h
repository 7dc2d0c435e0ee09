#pragma once
/// \file procedural.h
/// \brief Procedural target sequences to paste features onto: a flat plane and a Tessendorf FFT
///        ocean (paper section 6, "Boat wake": a FLIP wake pasted onto a procedural ocean).
///
/// Both return one TriangleMesh per frame with the same connectivity in every frame: a regular
/// grid, each cell split along its (i, j)-(i+1, j+1) diagonal into two triangles that run
/// counter-clockwise seen from +z, so that vertex normals point up. Vertex (i, j) (column i along
/// x, row j along y) has index j * n + i for an n x n vertex grid.

#include <cstdint>
#include <functional>
#include <vector>

#include "stsculpt/parallel.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// Parameters of generate_plane().
struct PlaneOptions {
    float size = 2;        ///< side of the square, in scene units
    int resolution = 129;  ///< vertices along each side (>= 2)
    int frames = 48;       ///< frames in the sequence, in [1, 100000]
};

/// \brief A still, flat square: resolution x resolution vertices over [-size/2, size/2]^2 at z = 0,
///        the same mesh in every frame.
///
/// Vertex (i, j) lies at (-size/2 + i * size / (n - 1), -size/2 + j * size / (n - 1), 0), except
/// that the last column and row are set to size/2 exactly, so the extent is exactly the square.
///
/// \param control progress over the frames, and cancellation (CancelledError).
/// \pre none (options are validated).
/// \post result.size() == frames; every frame has resolution^2 vertices and
///       2 (resolution - 1)^2 triangles, every triangle's normal is +z, and all frames are equal.
/// \throw UsageError when size is not finite and > 0, resolution is outside [2, 4097] (the ocean's
///        largest grid is 2049 vertices a side; a bound keeps a hostile request from asking for
///        terabytes), or frames is outside [1, 100000].
std::vector<TriangleMesh> generate_plane(const PlaneOptions& options, const ProgressControl& control = {});

/// Parameters of generate_ocean() (Tessendorf 2001, "Simulating Ocean Water", section 4).
struct OceanOptions {
    float size = 20;                     ///< side of the periodic patch, metres
    int resolution = 128;                ///< FFT grid per side, a power of two in [4, 2048]
    int frames = 48;                     ///< frames in the sequence, in [1, 100000]
    float fps = 24;                      ///< frame t is at time t / fps seconds
    float wind_speed = 12;               ///< V, m/s; sets the largest wave L = V^2 / g
    float wind_direction_degrees = 0;    ///< the wind blows along (cos, sin) of this, from +x to +y
    float choppiness = 1.2f;             ///< lambda of the choppy displacement, >= 0 (0: heights only)
    /// Multiplier of the Phillips constant (see generate_ocean() for the normalisation): 1 gives
    /// the equilibrium sea of Phillips' saturation range; heights scale with sqrt(amplitude).
    float amplitude = 1;
    float small_wave_cutoff = 0.001f;    ///< l, metres: waves much shorter than this are damped
    float depth = 200;                   ///< water depth d, metres, in the dispersion relation
    std::uint32_t seed = 0;              ///< the random phases; the same seed gives the same ocean
};

/// \brief A Tessendorf FFT ocean: a (resolution + 1)^2 vertex grid over [-size/2, size/2]^2 per
///        frame, displaced to (x - lambda Dx, y - lambda Dy, h).
///
/// The spectrum: the Phillips spectrum
///     P(k) = A exp(-1 / (k L)^2) / k^4 |k̂ . ŵ|^2 exp(-k^2 l^2),  L = V^2 / g,  g = 9.81,
/// on the patch's wave vectors k = 2 pi (n, m) / size, n, m in [-R/2, R/2). The amplitudes
/// h0(k) = (xi_r + i xi_i) sqrt(P(k) / 2), with standard Gaussian xi drawn by Box-Muller from
/// std::mt19937(seed) (both specified to the bit by the standard, unlike std::normal_distribution),
/// evolve as h(k, t) = h0(k) e^{i w t} + conj(h0(-k)) e^{-i w t}, w = sqrt(g k tanh(k d)); the heights
/// are h(x, t) = sum_k h(k, t) e^{i k.x} (an inverse FFT, no 1/R^2 factor), and the choppy
/// displacement D(x, t) = sum_k -i (k / |k|) h(k, t) e^{i k.x}.
///
/// Normalisation of A: A = amplitude * alpha / (4 pi) * (2 pi / size)^2 with Phillips' constant
/// alpha = 0.0081. The factor (2 pi / size)^2 is the area per discrete wave vector, so the sum over
/// the grid approximates the integral of the continuous spectrum whatever the patch size and
/// resolution; alpha / (4 pi) makes that continuous spectrum Phillips' k^-3 saturation range
/// alpha / 2 k^-3 (the 4 pi rather than 2 pi because h(k, t) carries energy from both k and -k).
/// The expected height variance is therefore E[h^2] = 2 sum_k P(k), which tends to
/// amplitude * alpha L^2 / 4 for an infinite patch (sigma = 0.66 m at 12 m/s); a 20 m patch holds
/// only waves shorter than 20 m, about sigma = 0.14 m at 12 m/s.
///
/// Conventions worth knowing:
/// - Tessendorf writes x + lambda D; with his own Fourier sign convention that flattens crests for
///   lambda > 0, so the positions here are x - choppiness * D: crests sharpen and troughs widen,
///   as in Blender's Ocean modifier.
/// - k = 0 and the Nyquist row and column (n = -R/2 or m = -R/2) carry no energy: a Nyquist wave is
///   its own mirror image -k, so a real field can hold only half of it and the odd displacement
///   operator none, which would bias the statistics above.
/// - The last column and row of vertices repeat the first ones shifted by size: the FFT is
///   periodic, so the patch tiles seamlessly.
///
/// Reproducibility: the random stream, the spectrum and the phases are computed in double and
/// rounded to float, and the FFT plans are made with FFTW_ESTIMATE | FFTW_NO_SIMD (no timing
/// measurements, no CPU-dependent vector code paths), so a seed gives bit-identical frames on
/// every run; frames are independent of each other and of the number of threads.
///
/// Frames are computed in parallel (parallel_for with `control`: progress and cancellation).
/// \post result.size() == frames; every frame has (resolution + 1)^2 vertices and
///       2 resolution^2 triangles; with choppiness == 0 the x, y of every vertex lie exactly on
///       the grid of generate_plane() with size and resolution + 1.
/// \throw UsageError when size, fps or wind_speed is not finite and > 0, resolution is not a power of
///        two in [4, 2048], frames is outside [1, 100000], choppiness, amplitude or
///        small_wave_cutoff is negative or not finite, depth is not > 0 (infinity is deep water),
///        or wind_direction_degrees is not finite. CancelledError when cancelled.
std::vector<TriangleMesh> generate_ocean(const OceanOptions& options, const ProgressControl& control = {});

/// Receives one frame of a generated sequence; called from worker threads, concurrently, in no
/// particular order.
using FrameSink = std::function<void(int frame, TriangleMesh&& mesh)>;

/// \brief generate_ocean() without holding the whole sequence in memory: each frame is handed to
///        `sink` as soon as it is computed (a 2048^2 ocean is about 50 MB a frame).
/// \post sink was called once for every frame in [0, frames) with the mesh generate_ocean() returns
///       for it, or the call threw (an exception from `sink` is rethrown, see parallel_for()).
/// \throw as generate_ocean().
void generate_ocean(const OceanOptions& options, const FrameSink& sink, const ProgressControl& control = {});

/// \brief Frame `frame` of generate_ocean(options) alone, bit-identical to it.
/// \pre none.
/// \throw UsageError as generate_ocean(), and when frame is outside [0, frames).
TriangleMesh ocean_frame(const OceanOptions& options, int frame);

/// \brief The grid triangulation shared by both generators: 2 (n - 1)^2 triangles over an n x n
///        vertex grid indexed j * n + i, counter-clockwise seen from +z.
/// \throw UsageError when n is outside [2, 4097].
std::vector<Triangle> grid_triangles(int n);

} // namespace stsculpt
