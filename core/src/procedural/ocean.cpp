// Tessendorf, "Simulating Ocean Water" (SIGGRAPH course notes 2001), section 4: Phillips spectrum,
// Gaussian amplitudes, dispersion, heights and the choppy displacement by inverse FFT (FFTW).
#include <cmath>
#include <complex>
#include <cstdint>
#include <memory>
#include <mutex>
#include <random>
#include <utility>

#include <fftw3.h>

#include "procedural/procedural_detail.h"
#include "stsculpt/procedural/procedural.h"

namespace stsculpt {

using namespace procedural_detail;

namespace {

constexpr double gravity = 9.81;
// Phillips' equilibrium-range constant (Phillips 1958; the Pierson-Moskowitz alpha).
constexpr double phillips_alpha = 0.0081;
constexpr double pi = 3.14159265358979323846;

void validate(const OceanOptions& o)
{
    require_positive(o.size, "size");
    if (o.resolution < 4 || o.resolution > 2048 || (o.resolution & (o.resolution - 1)) != 0)
        throw UsageError("resolution must be a power of two in [4, 2048], got " + std::to_string(o.resolution));
    require_range(o.frames, 1, max_frames, "frames");
    require_positive(o.fps, "fps");
    require_positive(o.wind_speed, "wind_speed");
    if (!std::isfinite(o.wind_direction_degrees))
        throw UsageError("wind_direction_degrees must be finite, got " + std::to_string(o.wind_direction_degrees));
    require_non_negative(o.choppiness, "choppiness");
    require_non_negative(o.amplitude, "amplitude");
    require_non_negative(o.small_wave_cutoff, "small_wave_cutoff");
    // Infinity is allowed and meaningful: tanh(k d) -> 1, deep water.
    if (!(o.depth > 0)) throw UsageError("depth must be > 0, got " + std::to_string(o.depth));
}

// FFTW's planner and plan destruction share global state and are not thread-safe; execution with
// the new-array interface is. Every plan in this file is made and destroyed under this mutex.
std::mutex& fftw_planner_mutex()
{
    static std::mutex m;
    return m;
}

struct FftwFree {
    void operator()(void* p) const { fftwf_free(p); }
};
template <class T> using FftwBuffer = std::unique_ptr<T[], FftwFree>;

template <class T> FftwBuffer<T> fftw_buffer(std::size_t count)
{
    auto* p = static_cast<T*>(fftwf_malloc(sizeof(T) * count));
    if (!p) throw std::bad_alloc();
    return FftwBuffer<T>(p);
}

// A 2D complex-to-real inverse transform of size r x r, out of place, reusable from any thread with
// fftwf_execute_dft_c2r on buffers from fftwf_malloc.
class C2rPlan {
public:
    explicit C2rPlan(int r)
    {
        auto in = fftw_buffer<fftwf_complex>(static_cast<std::size_t>(r) * (r / 2 + 1));
        auto out = fftw_buffer<float>(static_cast<std::size_t>(r) * r);
        std::lock_guard lock(fftw_planner_mutex());
        // ESTIMATE: no timing runs, so the plan (and its rounding) does not depend on machine load;
        // NO_SIMD: nor on which vector instructions this CPU has.
        plan_ = fftwf_plan_dft_c2r_2d(r, r, in.get(), out.get(), FFTW_ESTIMATE | FFTW_NO_SIMD);
        if (!plan_) throw Error("FFTW could not plan a " + std::to_string(r) + "^2 transform");
    }
    ~C2rPlan()
    {
        std::lock_guard lock(fftw_planner_mutex());
        fftwf_destroy_plan(plan_);
    }
    C2rPlan(const C2rPlan&) = delete;
    C2rPlan& operator=(const C2rPlan&) = delete;

    void execute(fftwf_complex* in, float* out) const { fftwf_execute_dft_c2r(plan_, in, out); }

private:
    fftwf_plan plan_ = nullptr;
};

// The time-independent part: h0(k) and w(k) on the full r x r grid in FFT order (index
// iy * r + ix, signed wave numbers m = iy or iy - r, n = ix or ix - r).
struct Spectrum {
    int r = 0;
    double dk = 0;
    std::vector<std::complex<float>> h0;
    std::vector<double> omega;
};

int signed_index(int i, int r) { return i < r / 2 ? i : i - r; }

// Uniform in the open interval (0, 1) from 32 random bits, so log() never sees 0.
double open_uniform(std::mt19937& rng) { return (static_cast<double>(rng()) + 0.5) * (1.0 / 4294967296.0); }

Spectrum make_spectrum(const OceanOptions& o)
{
    Spectrum s;
    s.r = o.resolution;
    s.dk = 2 * pi / static_cast<double>(o.size);
    const std::size_t count = static_cast<std::size_t>(s.r) * static_cast<std::size_t>(s.r);
    s.h0.resize(count);
    s.omega.resize(count);

    const double big_l = static_cast<double>(o.wind_speed) * o.wind_speed / gravity;
    const double small_l = o.small_wave_cutoff;
    const double angle = static_cast<double>(o.wind_direction_degrees) * pi / 180.0;
    const double wx = std::cos(angle), wy = std::sin(angle);
    // The area per wave vector dk^2 makes the discrete sum approximate the continuous spectrum's
    // integral; alpha / (4 pi) makes that spectrum Phillips' saturation range (see the header).
    const double a = static_cast<double>(o.amplitude) * phillips_alpha / (4 * pi) * s.dk * s.dk;

    std::mt19937 rng(o.seed);
    for (int iy = 0; iy < s.r; ++iy)
        for (int ix = 0; ix < s.r; ++ix) {
            // Two Gaussians per grid node by Box-Muller, drawn for every node (zero-energy ones
            // included) in a fixed order, so a node's phase depends only on the seed and r.
            const double u1 = open_uniform(rng), u2 = open_uniform(rng);
            const double radius = std::sqrt(-2.0 * std::log(u1));
            const double xi_r = radius * std::cos(2 * pi * u2), xi_i = radius * std::sin(2 * pi * u2);

            const int n = signed_index(ix, s.r), m = signed_index(iy, s.r);
            const double kx = n * s.dk, ky = m * s.dk;
            const double k2 = kx * kx + ky * ky, k = std::sqrt(k2);
            const std::size_t idx = static_cast<std::size_t>(iy) * s.r + ix;
            s.omega[idx] = std::sqrt(gravity * k * std::tanh(k * static_cast<double>(o.depth)));
            // k = 0 and the self-mirrored Nyquist row and column carry nothing (see the header).
            if (k2 == 0 || n == -s.r / 2 || m == -s.r / 2) continue;
            const double cos_wind = (kx * wx + ky * wy) / k;
            const double p = a * std::exp(-1.0 / (k2 * big_l * big_l)) / (k2 * k2) * cos_wind * cos_wind *
                             std::exp(-k2 * small_l * small_l);
            const double amp = std::sqrt(p / 2);
            s.h0[idx] = {static_cast<float>(xi_r * amp), static_cast<float>(xi_i * amp)};
        }
    return s;
}

// One frame: h(k, t) and the two displacement spectra on the half grid FFTW's c2r expects, three
// inverse transforms, then the (r + 1)^2 vertex grid.
TriangleMesh compute_frame(const OceanOptions& o, const Spectrum& s, const C2rPlan& plan,
                           const std::vector<float>& coordinate, const std::vector<Triangle>& triangles, int frame)
{
    const int r = s.r, half = r / 2 + 1;
    const std::size_t spectral = static_cast<std::size_t>(r) * half, spatial = static_cast<std::size_t>(r) * r;
    auto h_in = fftw_buffer<fftwf_complex>(spectral), dx_in = fftw_buffer<fftwf_complex>(spectral),
         dy_in = fftw_buffer<fftwf_complex>(spectral);
    auto h = fftw_buffer<float>(spatial), dx = fftw_buffer<float>(spatial), dy = fftw_buffer<float>(spatial);

    const double t = frame / static_cast<double>(o.fps);
    for (int iy = 0; iy < r; ++iy)
        for (int ix = 0; ix < half; ++ix) {
            const std::size_t idx = static_cast<std::size_t>(iy) * r + ix;
            const std::size_t mirror = static_cast<std::size_t>((r - iy) % r) * r + static_cast<std::size_t>((r - ix) % r);
            const std::complex<double> h0(s.h0[idx]), h0_mirror(s.h0[mirror]);
            const std::complex<double> phase(std::cos(s.omega[idx] * t), std::sin(s.omega[idx] * t));
            // omega(-k) == omega(k), so conj(h0(-k)) e^{-iwt} is conj(h0(-k) e^{iwt}).
            const std::complex<double> hk = h0 * phase + std::conj(h0_mirror * phase);
            const int n = signed_index(ix, r), m = signed_index(iy, r);
            const double k = std::hypot(static_cast<double>(n), static_cast<double>(m));
            // -i k/|k| h: zero where h is (k = 0 and the Nyquist lines).
            const std::complex<double> minus_i_h = k > 0 ? std::complex<double>(hk.imag(), -hk.real()) / k
                                                         : std::complex<double>();
            const std::size_t out = static_cast<std::size_t>(iy) * half + ix;
            h_in[out][0] = static_cast<float>(hk.real());
            h_in[out][1] = static_cast<float>(hk.imag());
            dx_in[out][0] = static_cast<float>(n * minus_i_h.real());
            dx_in[out][1] = static_cast<float>(n * minus_i_h.imag());
            dy_in[out][0] = static_cast<float>(m * minus_i_h.real());
            dy_in[out][1] = static_cast<float>(m * minus_i_h.imag());
        }
    plan.execute(h_in.get(), h.get());
    plan.execute(dx_in.get(), dx.get());
    plan.execute(dy_in.get(), dy.get());

    TriangleMesh mesh;
    const int v = r + 1;
    const float lambda = o.choppiness;
    mesh.positions.reserve(static_cast<std::size_t>(v) * v);
    for (int j = 0; j < v; ++j)
        for (int i = 0; i < v; ++i) {
            // The last row and column sample the first again: the field is periodic.
            const std::size_t f = static_cast<std::size_t>(j % r) * r + static_cast<std::size_t>(i % r);
            mesh.positions.push_back({coordinate[static_cast<std::size_t>(i)] - lambda * dx[f],
                                      coordinate[static_cast<std::size_t>(j)] - lambda * dy[f], h[f]});
        }
    mesh.triangles = triangles;
    return mesh;
}

} // namespace

void generate_ocean(const OceanOptions& options, const FrameSink& sink, const ProgressControl& control)
{
    validate(options);
    const Spectrum spectrum = make_spectrum(options);
    const C2rPlan plan(options.resolution);
    const std::vector<float> coordinate = grid_coordinates(options.size, options.resolution + 1);
    const std::vector<Triangle> triangles = grid_triangles(options.resolution + 1);
    parallel_for(
        static_cast<std::size_t>(options.frames),
        [&](std::size_t t) {
            const int frame = static_cast<int>(t);
            sink(frame, compute_frame(options, spectrum, plan, coordinate, triangles, frame));
        },
        control);
}

std::vector<TriangleMesh> generate_ocean(const OceanOptions& options, const ProgressControl& control)
{
    validate(options);
    std::vector<TriangleMesh> frames(static_cast<std::size_t>(options.frames));
    generate_ocean(
        options, [&](int t, TriangleMesh&& mesh) { frames[static_cast<std::size_t>(t)] = std::move(mesh); }, control);
    return frames;
}

TriangleMesh ocean_frame(const OceanOptions& options, int frame)
{
    validate(options);
    if (frame < 0 || frame >= options.frames)
        throw UsageError("frame must be in [0, " + std::to_string(options.frames) + "), got " + std::to_string(frame));
    const Spectrum spectrum = make_spectrum(options);
    const C2rPlan plan(options.resolution);
    return compute_frame(options, spectrum, plan, grid_coordinates(options.size, options.resolution + 1),
                         grid_triangles(options.resolution + 1), frame);
}

} // namespace stsculpt
