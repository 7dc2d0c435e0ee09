// Procedural targets: the plane by construction, the Tessendorf ocean against its spectrum.
// Expected statistics are computed here from the Phillips formula as the header documents it,
// independently of the generator's code path (no FFT here: the test sums the spectrum directly).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <filesystem>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/procedural/procedural.h"
#include "test_data.h"

using namespace stsculpt;

namespace {

constexpr double g = 9.81;
constexpr double pi = 3.14159265358979323846;
constexpr double alpha = 0.0081;

// The documented discrete Phillips spectrum P(k) at wave numbers (n, m) of the patch.
double phillips(const OceanOptions& o, int n, int m)
{
    const double dk = 2 * pi / o.size;
    const double kx = n * dk, ky = m * dk, k2 = kx * kx + ky * ky;
    if (k2 == 0) return 0;
    const double big_l = double(o.wind_speed) * o.wind_speed / g, l = o.small_wave_cutoff;
    const double w = o.wind_direction_degrees * pi / 180;
    const double c = (kx * std::cos(w) + ky * std::sin(w)) / std::sqrt(k2);
    const double a = o.amplitude * alpha / (4 * pi) * dk * dk;
    return a * std::exp(-1 / (k2 * big_l * big_l)) / (k2 * k2) * c * c * std::exp(-k2 * l * l);
}

// E[h^2] = 2 sum P over the modes that carry energy (k = 0 and the Nyquist lines excluded), and
// the standard deviation of one frame's mean h^2 over the grid: each mirror pair (k, -k)
// contributes 2 |h(k)|^2, |h(k)|^2 exponential with mean 2 P(k), so the pair's variance is 16 P^2.
struct ExpectedVariance {
    double mean = 0, stddev = 0;
};
ExpectedVariance expected_height_variance(const OceanOptions& o)
{
    const int r = o.resolution;
    double sum = 0, sum_sq = 0;
    for (int m = -r / 2 + 1; m < r / 2; ++m)
        for (int n = -r / 2 + 1; n < r / 2; ++n) {
            const double p = phillips(o, n, m);
            sum += p;
            sum_sq += p * p;
        }
    // sum_sq counts every pair twice: 16 P^2 per pair = 8 P^2 per wave vector.
    return {2 * sum, std::sqrt(8 * sum_sq)};
}

// Mean of z^2 over the r x r distinct samples (the repeated last row and column left out).
double mean_square_height(const TriangleMesh& mesh, int r)
{
    double s = 0;
    for (int j = 0; j < r; ++j)
        for (int i = 0; i < r; ++i) {
            const double z = mesh.positions[static_cast<std::size_t>(j * (r + 1) + i)].z;
            s += z * z;
        }
    return s / (double(r) * r);
}

OceanOptions small_ocean()
{
    OceanOptions o;
    o.resolution = 32;
    o.frames = 4;
    return o;
}

bool bit_identical(const TriangleMesh& a, const TriangleMesh& b)
{
    if (a.positions.size() != b.positions.size() || a.triangles != b.triangles) return false;
    // Bytes, not ==: "bit for bit" also tells -0 from +0 and would catch a NaN.
    return std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(Vec3f)) == 0;
}

} // namespace

TEST(Plane, CountsExtentAndNormalsByConstruction)
{
    const PlaneOptions o{.size = 3, .resolution = 17, .frames = 5};
    const std::vector<TriangleMesh> frames = generate_plane(o);
    ASSERT_EQ(frames.size(), 5u);
    const TriangleMesh& m = frames[0];
    EXPECT_EQ(m.vertex_count(), 17u * 17u);
    EXPECT_EQ(m.face_count(), 2u * 16u * 16u);
    EXPECT_NO_THROW(validate(m, "plane"));
    const BoundingBox box = m.bounding_box();
    EXPECT_EQ(box.min.x, -1.5f);
    EXPECT_EQ(box.min.y, -1.5f);
    EXPECT_EQ(box.max.x, 1.5f);
    EXPECT_EQ(box.max.y, 1.5f);
    for (const Vec3f& p : m.positions) EXPECT_EQ(p.z, 0.0f);
    // Grid spacing 3/16, every cell area (3/16)^2 / 2 per triangle.
    const float cell = 3.0f / 16.0f;
    for (const Triangle& t : m.triangles) {
        const Vec3f n = cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
        EXPECT_EQ(n.x, 0.0f);
        EXPECT_EQ(n.y, 0.0f);
        EXPECT_NEAR(n.z, cell * cell, 1e-5f);
    }
    for (const TriangleMesh& f : frames) EXPECT_TRUE(bit_identical(f, m));
}

TEST(Plane, ConsistentlyOrientedDisc)
{
    const int n = 5;
    const TriangleMesh m = generate_plane({.size = 1, .resolution = n, .frames = 1})[0];
    std::vector<int> used(m.vertex_count(), 0);
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const Triangle& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            ++used[t[c]];
            ++directed[{t[c], t[(c + 1) % 3]}];
        }
    for (int u : used) EXPECT_GT(u, 0);
    // Consistent orientation: no directed edge twice. Boundary: the 4 (n - 1) edges whose reverse
    // is absent. Euler characteristic of a disc: V - E + F = 1.
    std::size_t boundary = 0, undirected = 0;
    for (const auto& [edge, count] : directed) {
        EXPECT_EQ(count, 1);
        const bool has_twin = directed.count({edge.second, edge.first}) > 0;
        boundary += has_twin ? 0 : 1;
        undirected += has_twin ? (edge.first < edge.second ? 1 : 0) : 1;
    }
    EXPECT_EQ(boundary, 4u * (n - 1));
    EXPECT_EQ(static_cast<long long>(m.vertex_count()) - static_cast<long long>(undirected) +
                  static_cast<long long>(m.face_count()),
              1);
}

TEST(Plane, RejectsBadOptions)
{
    EXPECT_THROW(generate_plane({.size = 0}), UsageError);
    EXPECT_THROW(generate_plane({.size = -1}), UsageError);
    EXPECT_THROW(generate_plane({.size = INFINITY}), UsageError);
    EXPECT_THROW(generate_plane({.size = NAN}), UsageError);
    EXPECT_THROW(generate_plane({.resolution = 1}), UsageError);
    EXPECT_THROW(generate_plane({.frames = 0}), UsageError);
    EXPECT_THROW(generate_plane({.frames = 100001}), UsageError);
}

TEST(Ocean, CountsAndTriangulation)
{
    OceanOptions o = small_ocean();
    const std::vector<TriangleMesh> frames = generate_ocean(o);
    ASSERT_EQ(frames.size(), 4u);
    for (const TriangleMesh& m : frames) {
        EXPECT_EQ(m.vertex_count(), 33u * 33u);
        EXPECT_EQ(m.face_count(), 2u * 32u * 32u);
        EXPECT_NO_THROW(validate(m, "ocean"));
    }
    // Same connectivity as a plane of 33 x 33 vertices.
    EXPECT_EQ(frames[0].triangles, generate_plane({.size = 20, .resolution = 33, .frames = 1})[0].triangles);
}

TEST(Ocean, DeterministicPerSeedAndDifferentAcrossSeeds)
{
    OceanOptions o = small_ocean();
    const auto a = generate_ocean(o), b = generate_ocean(o);
    for (std::size_t t = 0; t < a.size(); ++t) EXPECT_TRUE(bit_identical(a[t], b[t])) << t;
    o.seed = 1;
    const auto c = generate_ocean(o);
    EXPECT_FALSE(bit_identical(a[0], c[0]));
}

TEST(Ocean, SingleFrameEqualsSequenceFrame)
{
    OceanOptions o = small_ocean();
    o.frames = 6;
    const auto all = generate_ocean(o);
    for (int t : {0, 3, 5}) EXPECT_TRUE(bit_identical(ocean_frame(o, t), all[static_cast<std::size_t>(t)])) << t;
    EXPECT_THROW(ocean_frame(o, 6), UsageError);
    EXPECT_THROW(ocean_frame(o, -1), UsageError);
}

TEST(Ocean, PeriodicBorders)
{
    const OceanOptions o = small_ocean();
    const TriangleMesh m = ocean_frame(o, 2);
    const int v = o.resolution + 1;
    for (int j = 0; j < v; ++j) {
        const Vec3f& first = m.positions[static_cast<std::size_t>(j * v)];
        const Vec3f& last = m.positions[static_cast<std::size_t>(j * v + v - 1)];
        EXPECT_EQ(first.z, last.z);
        EXPECT_NEAR(last.x - first.x, o.size, 1e-4);
        EXPECT_EQ(first.y, last.y);
    }
    for (int i = 0; i < v; ++i) {
        const Vec3f& first = m.positions[static_cast<std::size_t>(i)];
        const Vec3f& last = m.positions[static_cast<std::size_t>((v - 1) * v + i)];
        EXPECT_EQ(first.z, last.z);
        EXPECT_NEAR(last.y - first.y, o.size, 1e-4);
        EXPECT_EQ(first.x, last.x);
    }
}

TEST(Ocean, NoChoppinessLiesExactlyOnThePlaneGrid)
{
    OceanOptions o = small_ocean();
    o.choppiness = 0;
    const TriangleMesh m = ocean_frame(o, 1);
    const TriangleMesh p = generate_plane({.size = o.size, .resolution = o.resolution + 1, .frames = 1})[0];
    ASSERT_EQ(m.vertex_count(), p.vertex_count());
    for (std::size_t i = 0; i < m.vertex_count(); ++i) {
        EXPECT_EQ(m.positions[i].x, p.positions[i].x);
        EXPECT_EQ(m.positions[i].y, p.positions[i].y);
    }
    // Choppiness moves points sideways only: the heights are the same.
    o.choppiness = 1.2f;
    const TriangleMesh c = ocean_frame(o, 1);
    for (std::size_t i = 0; i < m.vertex_count(); ++i) EXPECT_EQ(c.positions[i].z, m.positions[i].z);
}

TEST(Ocean, HeightVarianceMatchesTheSpectrum)
{
    // Per frame, mean z^2 over the grid is exactly sum |h(k)|^2 (Parseval), whose expectation is
    // 2 sum P(k). Averaged over independent seeds the estimate's standard deviation shrinks as
    // 1/sqrt(seeds); the tolerance is four of those (and never below 5%). A few long waves hold
    // most of the energy (one frame's estimate scatters by about 70%), hence many seeds.
    OceanOptions o;
    o.resolution = 32;
    o.frames = 100;
    const ExpectedVariance expected = expected_height_variance(o);
    const int seeds = 1024;
    double sum = 0, mean_sum = 0;
    for (int s = 0; s < seeds; ++s) {
        o.seed = static_cast<std::uint32_t>(1000 + s);
        const TriangleMesh m = ocean_frame(o, (s * 37) % o.frames);
        sum += mean_square_height(m, o.resolution);
        double mean = 0;
        for (int j = 0; j < o.resolution; ++j)
            for (int i = 0; i < o.resolution; ++i) mean += m.positions[static_cast<std::size_t>(j * (o.resolution + 1) + i)].z;
        mean_sum += std::abs(mean / (o.resolution * o.resolution));
    }
    const double measured = sum / seeds;
    const double tolerance = std::max(0.05, 4 * expected.stddev / expected.mean / std::sqrt(double(seeds)));
    std::printf("height variance: measured %.5f m^2, spectrum %.5f m^2 (sigma %.3f m), tolerance %.1f%%\n", measured,
                expected.mean, std::sqrt(expected.mean), 100 * tolerance);
    EXPECT_NEAR(measured / expected.mean, 1.0, tolerance);
    // The k = 0 mode is empty: the mean height is zero up to rounding.
    EXPECT_LT(mean_sum / seeds, 1e-4 * std::sqrt(expected.mean));
}

TEST(Ocean, SpectrumNormalisationTendsToPhillipsSaturationRange)
{
    // The documented limit: for a patch much larger than L = V^2/g and fine enough, 2 sum P tends
    // to alpha L^2 / 4 (the integral of alpha/2 k^-3 exp(-1/(kL)^2) dk). Checks the test's own
    // spectrum (and the header's claim), which the variance test then compares with the generator.
    OceanOptions o;
    o.size = 2000;
    o.resolution = 1024;
    o.small_wave_cutoff = 0;
    const double big_l = 12.0 * 12.0 / g;
    const double limit = alpha * big_l * big_l / 4;
    EXPECT_NEAR(expected_height_variance(o).mean / limit, 1.0, 0.03);
    EXPECT_NEAR(std::sqrt(limit), 0.66, 0.01);
}

TEST(Ocean, AmplitudeScalesVarianceLinearly)
{
    OceanOptions o = small_ocean();
    const TriangleMesh a = ocean_frame(o, 1);
    o.amplitude = 4;
    const TriangleMesh b = ocean_frame(o, 1);
    // Same seed, same phases: every height doubles (sqrt of 4), up to float rounding.
    for (std::size_t i = 0; i < a.vertex_count(); ++i)
        EXPECT_NEAR(b.positions[i].z, 2 * a.positions[i].z, 1e-5f + 1e-5f * std::abs(a.positions[i].z));
}

TEST(Ocean, WavesTravelWithTheDispersionRelation)
{
    // Shallow water, so tanh(k d) matters. The DFT of the heights at one wave vector k is
    // H(t) = a e^{iwt} + b e^{-iwt}; solve a, b from frames 0 and 1 with the analytic
    // w = sqrt(g k tanh(k d)) and predict frame 7.
    OceanOptions o = small_ocean();
    o.depth = 0.5f;
    o.frames = 8;
    o.choppiness = 0;
    const auto frames = generate_ocean(o);
    EXPECT_FALSE(bit_identical(frames[0], frames[1]));
    const int r = o.resolution, n = 2, m = 1;
    auto dft = [&](const TriangleMesh& mesh) {
        std::complex<double> s = 0;
        for (int j = 0; j < r; ++j)
            for (int i = 0; i < r; ++i)
                s += double(mesh.positions[static_cast<std::size_t>(j * (r + 1) + i)].z) *
                     std::polar(1.0, -2 * pi * (n * i + m * j) / r);
        return s / double(r * r);
    };
    const double k = 2 * pi / o.size * std::hypot(n, m);
    const double w = std::sqrt(g * k * std::tanh(k * o.depth));
    const double dt = 1 / double(o.fps);
    const std::complex<double> h0 = dft(frames[0]), h1 = dft(frames[1]);
    const std::complex<double> e = std::polar(1.0, w * dt);
    // a + b = h0, a e + b / e = h1.
    const std::complex<double> a = (h1 - h0 / e) / (e - 1.0 / e), b = h0 - a;
    const double t7 = 7 * dt;
    const std::complex<double> predicted = a * std::polar(1.0, w * t7) + b * std::polar(1.0, -w * t7);
    const std::complex<double> measured = dft(frames[7]);
    ASSERT_GT(std::abs(h0), 1e-6);
    EXPECT_LT(std::abs(predicted - measured), 1e-3 * std::abs(h0)) << predicted << " vs " << measured;
    // A wrong (deep-water) dispersion would not match.
    const double w_deep = std::sqrt(g * k);
    const std::complex<double> ed = std::polar(1.0, w_deep * dt);
    const std::complex<double> ad = (h1 - h0 / ed) / (ed - 1.0 / ed), bd = h0 - ad;
    const std::complex<double> wrong = ad * std::polar(1.0, w_deep * t7) + bd * std::polar(1.0, -w_deep * t7);
    EXPECT_GT(std::abs(wrong - measured), 1e-2 * std::abs(h0));
}

namespace {
// Mean squared finite-difference slopes of the heights along x and along y (choppiness 0).
std::pair<double, double> slope_variances(const TriangleMesh& m, int r, float size)
{
    const double h = size / r;
    double sx = 0, sy = 0;
    const int v = r + 1;
    for (int j = 0; j < r; ++j)
        for (int i = 0; i < r; ++i) {
            const double z = m.positions[static_cast<std::size_t>(j * v + i)].z;
            const double gx = (m.positions[static_cast<std::size_t>(j * v + i + 1)].z - z) / h;
            const double gy = (m.positions[static_cast<std::size_t>((j + 1) * v + i)].z - z) / h;
            sx += gx * gx;
            sy += gy * gy;
        }
    return {sx, sy};
}
} // namespace

TEST(Ocean, WindDirectionRotatesTheAnisotropy)
{
    // |k̂.ŵ|^2 puts the energy in waves travelling along the wind: slopes are steeper along it.
    OceanOptions o = small_ocean();
    o.resolution = 64;
    o.choppiness = 0;
    double along_x = 0, across_x = 0, along_y = 0, across_y = 0;
    for (std::uint32_t s = 0; s < 6; ++s) {
        o.seed = s;
        o.wind_direction_degrees = 0;
        auto [x0, y0] = slope_variances(ocean_frame(o, 0), o.resolution, o.size);
        along_x += x0;
        across_x += y0;
        o.wind_direction_degrees = 90;
        auto [x1, y1] = slope_variances(ocean_frame(o, 0), o.resolution, o.size);
        along_y += y1;
        across_y += x1;
    }
    std::printf("slope variance along/across the wind: %.2f (wind +x), %.2f (wind +y)\n", along_x / across_x,
                along_y / across_y);
    // Expected ratio for the continuous spectrum: E[cos^4]/E[cos^2 sin^2] = (3/8)/(1/8) = 3.
    EXPECT_GT(along_x / across_x, 2.0);
    EXPECT_GT(along_y / across_y, 2.0);
}

TEST(Ocean, ChoppinessSharpensCrests)
{
    // x - lambda D compresses the grid where the surface is high (crests) and stretches it in the
    // troughs: cell area and cell height are anti-correlated (Blender's ocean: about -0.66).
    OceanOptions o = small_ocean();
    o.resolution = 64;
    const TriangleMesh m = ocean_frame(o, 0);
    const int v = o.resolution + 1;
    std::vector<double> area, height;
    for (int j = 0; j < o.resolution; ++j)
        for (int i = 0; i < o.resolution; ++i) {
            const Vec3f& a = m.positions[static_cast<std::size_t>(j * v + i)];
            const Vec3f& b = m.positions[static_cast<std::size_t>(j * v + i + 1)];
            const Vec3f& c = m.positions[static_cast<std::size_t>((j + 1) * v + i + 1)];
            const Vec3f& d = m.positions[static_cast<std::size_t>((j + 1) * v + i)];
            area.push_back(0.5 * ((c.x - a.x) * (d.y - b.y) - (d.x - b.x) * (c.y - a.y)));
            height.push_back((a.z + b.z + c.z + d.z) / 4.0);
        }
    double ma = 0, mh = 0;
    for (std::size_t i = 0; i < area.size(); ++i) ma += area[i], mh += height[i];
    ma /= area.size();
    mh /= area.size();
    double cov = 0, va = 0, vh = 0;
    for (std::size_t i = 0; i < area.size(); ++i) {
        cov += (area[i] - ma) * (height[i] - mh);
        va += (area[i] - ma) * (area[i] - ma);
        vh += (height[i] - mh) * (height[i] - mh);
    }
    const double corr = cov / std::sqrt(va * vh);
    std::printf("corr(cell area, cell height) with choppiness 1.2: %.3f\n", corr);
    EXPECT_LT(corr, -0.3);
    // Total area is preserved: the displacement is periodic, so the tiles still cover the patch.
    EXPECT_NEAR(ma * area.size(), double(o.size) * o.size, 1e-2);
}

TEST(Ocean, RejectsBadOptions)
{
    auto bad = [](auto change) {
        OceanOptions o = small_ocean();
        change(o);
        return o;
    };
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.size = 0; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.size = NAN; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.resolution = 48; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.resolution = 2; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.resolution = 4096; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.frames = 0; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.fps = 0; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.wind_speed = 0; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.choppiness = -0.1f; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.amplitude = -1; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.depth = 0; })), UsageError);
    EXPECT_THROW(generate_ocean(bad([](OceanOptions& o) { o.wind_direction_degrees = INFINITY; })), UsageError);
    OceanOptions deep = small_ocean();
    deep.depth = INFINITY;
    EXPECT_NO_THROW(ocean_frame(deep, 0));
}

TEST(OceanReal, GrossStatisticsBesideBlendersOcean)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    // Report only: Blender's Ocean modifier normalises its spectrum its own way, so only the order
    // of magnitude is asserted (both are wind-driven seas of 12 m/s on a 20 m patch).
    const std::filesystem::path file = test::shared_data("ocean-tessendorf") / "frame_0001.ply";
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    auto stddev = [](const TriangleMesh& m) {
        double s = 0, s2 = 0;
        for (const Vec3f& p : m.positions) s += p.z, s2 += double(p.z) * p.z;
        const double n = double(m.vertex_count());
        return std::sqrt(s2 / n - (s / n) * (s / n));
    };
    const double blender = stddev(read_mesh(file));
    OceanOptions o;
    const double ours = stddev(ocean_frame(o, 0));
    std::printf("height std: Blender %.3f m, stsculpt %.3f m (amplitude 1)\n", blender, ours);
    EXPECT_GT(ours, blender / 10);
    EXPECT_LT(ours, blender * 10);
}
