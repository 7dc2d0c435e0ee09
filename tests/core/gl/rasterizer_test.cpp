// The rasteriser interface (representation/rasterizer.h): the CPU reference on analytic cases
// whose answers are counted here from the texel-centre predicates directly, then the headless EGL
// implementation against the CPU texel by texel. EGL must initialise on this machine (Mesa
// llvmpipe on the surfaceless or device platform); if it does not, the EGL tests fail with the
// reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <tuple>

#include <unistd.h>

#include "stsculpt/error.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/representation/rasterizer.h"

namespace {

using namespace stsculpt;

// Before anything loads Mesa: no shader cache in $HOME.
const bool no_shader_cache = [] { return setenv("MESA_SHADER_CACHE_DISABLE", "true", 1) == 0; }();

/// One EGL rasteriser for the whole program (the first context costs ~0.1 s); fails the calling
/// test with EGL's reason when it cannot be created.
Rasterizer* egl_or_fail()
{
    static std::string reason;
    static std::unique_ptr<Rasterizer> egl = [] {
        try {
            return egl_rasterizer();
        } catch (const Error& e) {
            reason = e.what();
            return std::unique_ptr<Rasterizer>();
        }
    }();
    if (!egl) ADD_FAILURE() << "EGL did not initialise: " << reason;
    return egl.get();
}

bool covered(const RasterOutput& o, std::uint32_t i, std::uint32_t j) { return o.coverage.at(i, j, 0) != 0.0f; }

RasterInput single_channel(std::vector<Vec3f> positions, std::vector<Triangle> triangles, std::vector<float> values)
{
    RasterInput in;
    in.positions = std::move(positions);
    in.triangles = std::move(triangles);
    in.channels = 1;
    in.attributes = std::move(values);
    return in;
}

/// The window [0, w] x [0, h] as two triangles sharing the diagonal, with attributes x and y.
RasterInput full_window(std::uint32_t w, std::uint32_t h)
{
    RasterInput in;
    const float fw = float(w), fh = float(h);
    in.positions = {{0, 0, 0}, {fw, 0, 0}, {fw, fh, 0}, {0, fh, 0}};
    in.triangles = {{0, 1, 2}, {0, 2, 3}};
    in.channels = 2;
    for (const Vec3f& p : in.positions) in.attributes.insert(in.attributes.end(), {p.x, p.y});
    return in;
}

/// The analytic attribute fields of jittered_grid: channel c at texel-unit point (x, y), and a
/// bound on its gradient's length (per texel).
double field(std::uint32_t c, double x, double y, double w, double h)
{
    const double k = 2 * M_PI * (1 + c % 3);
    return (c + 1.0) * std::sin(k * x / w + c) * std::cos(2 * M_PI * y / h + 0.5 * c) + c;
}
double field_range(std::uint32_t c) { return 2 * (c + 1.0); }

/// A jittered grid of nx x ny cells over [x0, x1] x [y0, y1] (the outline stays exact), each cell
/// split along a random diagonal, about a third of the triangles given clockwise. `quantum` > 0
/// rounds interior vertices to multiples of it. z = `z0` + a gentle slope; channel 0 may be
/// replaced by a constant (`layer`, for telling layers apart).
RasterInput jittered_grid(int nx, int ny, double x0, double y0, double x1, double y1, std::uint32_t channels,
                          std::uint32_t seed, double w, double h, double quantum = 0, double z0 = 0,
                          float layer = std::numeric_limits<float>::quiet_NaN())
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.2, 0.2);
    std::uniform_int_distribution<int> coin(0, 2);
    RasterInput in;
    in.channels = channels;
    const double dx = (x1 - x0) / nx, dy = (y1 - y0) / ny;
    for (int b = 0; b <= ny; ++b) {
        for (int a = 0; a <= nx; ++a) {
            double x = x0 + a * dx, y = y0 + b * dy;
            if (a > 0 && a < nx) x += jitter(rng) * dx;
            if (b > 0 && b < ny) y += jitter(rng) * dy;
            if (quantum > 0) {
                if (a > 0 && a < nx) x = std::round(x / quantum) * quantum;
                if (b > 0 && b < ny) y = std::round(y / quantum) * quantum;
            }
            const double z = z0 + 0.001 * x + 0.002 * y;
            in.positions.push_back({float(x), float(y), float(z)});
            for (std::uint32_t c = 0; c < channels; ++c)
                in.attributes.push_back(c == 0 && !std::isnan(layer) ? layer : float(field(c, x, y, w, h)));
        }
    }
    auto v = [&](int a, int b) { return std::uint32_t(b * (nx + 1) + a); };
    for (int b = 0; b < ny; ++b) {
        for (int a = 0; a < nx; ++a) {
            Triangle t1, t2;
            if (coin(rng) & 1) {
                t1 = {v(a, b), v(a + 1, b), v(a + 1, b + 1)};
                t2 = {v(a, b), v(a + 1, b + 1), v(a, b + 1)};
            } else {
                t1 = {v(a, b), v(a + 1, b), v(a, b + 1)};
                t2 = {v(a + 1, b), v(a + 1, b + 1), v(a, b + 1)};
            }
            if (coin(rng) == 0) std::swap(t1[1], t1[2]);
            if (coin(rng) == 0) std::swap(t2[1], t2[2]);
            in.triangles.push_back(t1);
            in.triangles.push_back(t2);
        }
    }
    return in;
}

/// The same triangles with three vertices each and channel 0 replaced by the triangle's number
/// (exact in float below 2^24): a centre that changes owner between two neighbours then shows.
RasterInput unshared(const RasterInput& in)
{
    RasterInput out;
    out.channels = in.channels;
    for (std::size_t f = 0; f < in.triangles.size(); ++f) {
        Triangle t;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = in.triangles[f][k];
            t[k] = std::uint32_t(out.positions.size());
            out.positions.push_back(in.positions[v]);
            out.attributes.push_back(float(f));
            for (std::uint32_t c = 1; c < in.channels; ++c) out.attributes.push_back(in.attributes[v * in.channels + c]);
        }
        out.triangles.push_back(t);
    }
    return out;
}

double signed_area(const RasterInput& in, const Triangle& t)
{
    const Vec3f &a = in.positions[t[0]], &b = in.positions[t[1]], &c = in.positions[t[2]];
    return (double(b.x) - a.x) * (double(c.y) - a.y) - (double(b.y) - a.y) * (double(c.x) - a.x);
}

/// The fixture must be a valid flat triangulation: no triangle folded over by the jitter.
void expect_unfolded(const RasterInput& in, double cell_area)
{
    for (const Triangle& t : in.triangles) ASSERT_GT(std::abs(signed_area(in, t)), 0.05 * cell_area);
}

/// Distance from the centre of texel (i, j) to the nearest triangle edge of `in`.
double distance_to_edges(const RasterInput& in, std::uint32_t i, std::uint32_t j)
{
    const double px = i + 0.5, py = j + 0.5;
    double best = std::numeric_limits<double>::max();
    for (const Triangle& t : in.triangles) {
        for (int k = 0; k < 3; ++k) {
            const Vec3f &a = in.positions[t[k]], &b = in.positions[t[(k + 1) % 3]];
            const double ex = double(b.x) - a.x, ey = double(b.y) - a.y;
            const double len2 = ex * ex + ey * ey;
            const double s = len2 > 0 ? std::clamp(((px - a.x) * ex + (py - a.y) * ey) / len2, 0.0, 1.0) : 0.0;
            best = std::min(best, std::hypot(px - (a.x + s * ex), py - (a.y + s * ey)));
        }
    }
    return best;
}

struct Agreement {
    std::uint64_t differing = 0;        ///< texels whose coverage or winning layer differ
    double farthest_from_edge = 0;      ///< largest edge distance of those texels' centres
    double max_attribute_error = 0;     ///< elsewhere, relative to the channel's range
};

/// Compares two outputs of the same input. A texel "differs" when its coverage differs, or, with
/// `layer_channel0`, when channel 0 (a constant per layer) names another winner.
Agreement compare(const RasterInput& in, const RasterOutput& a, const RasterOutput& b, bool layer_channel0)
{
    Agreement r;
    const StampImage& ia = a.image;
    for (std::uint32_t j = 0; j < ia.height; ++j) {
        for (std::uint32_t i = 0; i < ia.width; ++i) {
            const bool ca = covered(a, i, j), cb = covered(b, i, j);
            const bool differs =
                ca != cb || (ca && layer_channel0 && a.image.at(i, j, 0) != b.image.at(i, j, 0));
            if (differs) {
                ++r.differing;
                r.farthest_from_edge = std::max(r.farthest_from_edge, distance_to_edges(in, i, j));
                continue;
            }
            if (!ca) continue;
            for (std::uint32_t c = layer_channel0 ? 1 : 0; c < ia.channels; ++c)
                r.max_attribute_error = std::max(
                    r.max_attribute_error, std::abs(double(a.image.at(i, j, c)) - b.image.at(i, j, c)) / field_range(c));
        }
    }
    return r;
}

// ---------------------------------------------------------------------------------------------
// CPU reference, analytic cases

TEST(CpuRasterizer, FullWindowQuadCoversEveryTexelOnceAndInterpolatesCentres)
{
    for (auto [w, h] : {std::pair<std::uint32_t, std::uint32_t>{64, 64}, {37, 91}, {1, 1}, {1000, 3}}) {
        const RasterOutput out = cpu_rasterizer()->rasterize(full_window(w, h), w, h);
        EXPECT_EQ(out.covered_texels, std::uint64_t(w) * h);
        EXPECT_EQ(out.overlapping_texels, 0u);
        ASSERT_EQ(out.image.channels, 2u);
        ASSERT_EQ(out.image.texels.size(), std::size_t(w) * h * 2);
        std::uint64_t exact = 0;
        for (std::uint32_t j = 0; j < h; ++j)
            for (std::uint32_t i = 0; i < w; ++i)
                exact += covered(out, i, j) && out.image.at(i, j, 0) == i + 0.5f && out.image.at(i, j, 1) == j + 0.5f;
        EXPECT_EQ(exact, std::uint64_t(w) * h) << w << " x " << h;
    }
}

TEST(CpuRasterizer, HalfWindowTriangleFollowsTheTieRule)
{
    // The diagonal of an n x n window passes through the centres (k + 0.5, k + 0.5). It is a left
    // edge of the lower-right triangle, which therefore keeps them: n(n+1)/2 texels, counted here
    // from the predicate "centre on or below the diagonal"; the upper-left one gets the rest.
    const std::uint32_t n = 50;
    const float fn = float(n);
    for (bool clockwise : {false, true}) {
        Triangle lower{0, 1, 2}, upper{0, 2, 3};
        if (clockwise) {
            std::swap(lower[1], lower[2]);
            std::swap(upper[1], upper[2]);
        }
        const auto in_lower = single_channel({{0, 0, 0}, {fn, 0, 0}, {fn, fn, 0}, {0, fn, 0}}, {lower}, {0, 0, 0, 0});
        const auto in_upper = single_channel({{0, 0, 0}, {fn, 0, 0}, {fn, fn, 0}, {0, fn, 0}}, {upper}, {0, 0, 0, 0});
        const RasterOutput lo = cpu_rasterizer()->rasterize(in_lower, n, n);
        const RasterOutput up = cpu_rasterizer()->rasterize(in_upper, n, n);
        std::uint64_t expected_lower = 0, mismatches = 0;
        for (std::uint32_t j = 0; j < n; ++j) {
            for (std::uint32_t i = 0; i < n; ++i) {
                const bool below = j + 0.5 <= i + 0.5;
                expected_lower += below;
                mismatches += covered(lo, i, j) != below || covered(up, i, j) == below;
            }
        }
        EXPECT_EQ(expected_lower, n * (n + 1) / 2);
        EXPECT_EQ(lo.covered_texels, expected_lower);
        EXPECT_EQ(up.covered_texels, n * (n - 1) / 2);
        EXPECT_EQ(mismatches, 0u);
    }
}

/// Two triangles sharing the horizontal edge y = 2.5, which runs through the centres of row 2.
RasterInput horizontal_tie(std::uint32_t w)
{
    const float fw = float(w);
    return single_channel({{-10, 2.5f, 0}, {fw + 10, 2.5f, 0}, {fw / 2, -30, 0}, {-10, 2.5f, 0}, {fw + 10, 2.5f, 0}, {fw / 2, 40, 0}},
                          {{0, 2, 1}, {3, 4, 5}}, {1, 1, 1, 2, 2, 2});
}

void expect_horizontal_tie(const RasterOutput& out, std::uint32_t w, std::uint32_t h)
{
    // GL (as Mesa draws framebuffer objects, and as stated in rasterizer.h) gives a centre on a
    // horizontal edge to the triangle above it: row 2 reads 2 (the upper triangle's value), row 1
    // reads 1.
    for (std::uint32_t i = 0; i < w; ++i) {
        EXPECT_EQ(out.image.at(i, 1, 0), 1.0f) << i;
        EXPECT_EQ(out.image.at(i, 2, 0), 2.0f) << i;
    }
    EXPECT_EQ(out.covered_texels, std::uint64_t(w) * h);
    EXPECT_EQ(out.overlapping_texels, 0u);
}

TEST(CpuRasterizer, HorizontalSharedEdgeGoesToTheTriangleAbove)
{
    expect_horizontal_tie(cpu_rasterizer()->rasterize(horizontal_tie(16), 16, 6), 16, 6);
}

TEST(CpuRasterizer, RandomTriangulationsOfASquareNeverDoubleCover)
{
    // Vertices on multiples of 0.5 put many centres exactly on edges and vertices. The square
    // [3.25, 60.75] x [2.75, 44.25] has no centre on its outline, so the covered texels are
    // exactly those with i in [3, 60] and j in [3, 43].
    const std::uint32_t w = 64, h = 48;
    for (std::uint32_t seed = 1; seed <= 20; ++seed) {
        const RasterInput in = jittered_grid(9 + seed % 5, 7 + seed % 3, 3.25, 2.75, 60.75, 44.25, 1, seed, w, h, 0.5);
        expect_unfolded(in, 1.0);
        const RasterOutput out = cpu_rasterizer()->rasterize(in, w, h);
        EXPECT_EQ(out.overlapping_texels, 0u) << seed;
        EXPECT_EQ(out.covered_texels, 58u * 41u) << seed;
        std::uint64_t wrong = 0;
        for (std::uint32_t j = 0; j < h; ++j)
            for (std::uint32_t i = 0; i < w; ++i) wrong += covered(out, i, j) != (i >= 3 && i <= 60 && j >= 3 && j <= 43);
        EXPECT_EQ(wrong, 0u) << seed;
    }
}

/// T1 = (0,0) (16,0) (0,16) and T2 = (4,4) (20,4) (4,20), channel 0 = the triangle's number.
RasterInput two_overlapping(float z1, float z2, bool t2_first)
{
    RasterInput in = single_channel({{0, 0, z1}, {16, 0, z1}, {0, 16, z1}, {4, 4, z2}, {20, 4, z2}, {4, 20, z2}}, {},
                                    {1, 1, 1, 2, 2, 2});
    in.triangles = t2_first ? std::vector<Triangle>{{3, 4, 5}, {0, 1, 2}} : std::vector<Triangle>{{0, 1, 2}, {3, 4, 5}};
    return in;
}

/// Membership from the centre predicates: no centre lies on x = 4 or y = 4, and centres on the
/// hypotenuses x + y = 16 or 24 are on right edges, which the tie rule excludes.
bool in_t1(double x, double y) { return x + y < 16; }
bool in_t2(double x, double y) { return x > 4 && y > 4 && x + y < 24; }

void expect_overlap_case(Rasterizer& r)
{
    const std::uint32_t w = 24, h = 24;
    for (bool t2_first : {false, true}) {
        for (auto [z1, z2, winner] : {std::tuple{1.0f, 2.0f, 2.0f}, {2.0f, 1.0f, 1.0f}, {-5.0f, 7.0f, 2.0f}}) {
            const RasterOutput out = r.rasterize(two_overlapping(z1, z2, t2_first), w, h);
            std::uint64_t both = 0, any = 0, wrong = 0;
            for (std::uint32_t j = 0; j < h; ++j) {
                for (std::uint32_t i = 0; i < w; ++i) {
                    const double x = i + 0.5, y = j + 0.5;
                    const bool a = in_t1(x, y), b = in_t2(x, y);
                    both += a && b;
                    any += a || b;
                    const float expected = a && b ? winner : (a ? 1.0f : (b ? 2.0f : 0.0f));
                    wrong += out.image.at(i, j, 0) != expected || covered(out, i, j) != (a || b);
                }
            }
            // i, j >= 4 with i + j <= 14: (i - 4) + (j - 4) <= 6, 7 + 6 + ... + 1 = 28 texels.
            EXPECT_EQ(both, 28u);
            EXPECT_EQ(out.overlapping_texels, both) << r.name();
            EXPECT_EQ(out.covered_texels, any) << r.name();
            EXPECT_EQ(wrong, 0u) << r.name() << " z1 " << z1 << " z2 " << z2 << " t2 first " << t2_first;
        }
    }
    // Equal depths: the triangle drawn first keeps the shared texels (GL_GREATER).
    for (bool t2_first : {false, true}) {
        const RasterOutput out = r.rasterize(two_overlapping(3.0f, 3.0f, t2_first), w, h);
        std::uint64_t wrong = 0;
        for (std::uint32_t j = 0; j < h; ++j)
            for (std::uint32_t i = 0; i < w; ++i)
                if (in_t1(i + 0.5, j + 0.5) && in_t2(i + 0.5, j + 0.5)) wrong += out.image.at(i, j, 0) != (t2_first ? 2.0f : 1.0f);
        EXPECT_EQ(wrong, 0u) << r.name() << " t2 first " << t2_first;
    }
}

TEST(CpuRasterizer, HigherLayerWinsAndOverlapIsTheIntersection) { expect_overlap_case(*cpu_rasterizer()); }

TEST(CpuRasterizer, ClockwiseRasterisesLikeCounterClockwise)
{
    const std::uint32_t w = 37, h = 29;
    RasterInput in = jittered_grid(6, 5, -3.3, 1.1, 40.2, 27.9, 3, 7, w, h);
    for (Triangle& t : in.triangles)
        if (signed_area(in, t) < 0) std::swap(t[1], t[2]);
    RasterInput flipped = in;
    for (Triangle& t : flipped.triangles) std::swap(t[0], t[1]);
    const RasterOutput a = cpu_rasterizer()->rasterize(in, w, h);
    const RasterOutput b = cpu_rasterizer()->rasterize(flipped, w, h);
    EXPECT_GT(a.covered_texels, 0u);
    EXPECT_EQ(a.image, b.image);
    EXPECT_EQ(a.coverage, b.coverage);
}

TEST(CpuRasterizer, DegenerateAndOutsideTrianglesDrawNothing)
{
    const auto in = single_channel({{1, 1, 0}, {5, 5, 0}, {9, 9, 0}, {-10, -10, 0}, {-2, -10, 0}, {-2, -1, 0}},
                                   {{0, 1, 2}, {3, 4, 5}, {0, 0, 0}}, {1, 1, 1, 1, 1, 1});
    const RasterOutput out = cpu_rasterizer()->rasterize(in, 10, 10);
    EXPECT_EQ(out.covered_texels, 0u);
    EXPECT_EQ(out.image.texels, std::vector<float>(100, 0.0f));
}

void expect_precondition_checks(Rasterizer& r)
{
    const RasterInput good = full_window(4, 4);
    EXPECT_NO_THROW(r.rasterize(good, 4, 4));
    EXPECT_THROW(r.rasterize(good, 0, 4), UsageError);
    EXPECT_THROW(r.rasterize(good, 4, 0), UsageError);
    EXPECT_THROW(r.rasterize(good, 16385, 4), UsageError);
    RasterInput bad = good;
    bad.channels = 0;
    bad.attributes.clear();
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
    bad = good;
    bad.channels = 9;
    bad.attributes.assign(bad.positions.size() * 9, 0.0f);
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
    bad = good;
    bad.attributes.pop_back();
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
    bad = good;
    bad.triangles.push_back({0, 1, 4});
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
    bad = good;
    bad.positions[2].x = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
    bad = good;
    bad.positions[1].z = std::numeric_limits<float>::infinity();
    EXPECT_THROW(r.rasterize(bad, 4, 4), UsageError);
}

TEST(CpuRasterizer, PreconditionViolationsThrowUsageError) { expect_precondition_checks(*cpu_rasterizer()); }

// ---------------------------------------------------------------------------------------------
// EGL against the CPU reference

TEST(EglRasterizer, InitialisesHeadless)
{
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    EXPECT_EQ(egl->name().rfind("egl (", 0), 0u) << egl->name();
    std::string chosen;
    const auto r = default_rasterizer(&chosen);
    ASSERT_NE(r, nullptr);
    EXPECT_EQ(chosen.rfind("egl (", 0), 0u) << chosen;
    EXPECT_EQ(chosen, r->name());
    std::printf("[ info     ] %s\n", chosen.c_str());
}

TEST(EglRasterizer, AnalyticCasesMatchTheReference)
{
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    for (auto [w, h] : {std::pair<std::uint32_t, std::uint32_t>{64, 64}, {37, 91}, {1, 1}, {1000, 3}}) {
        const RasterOutput out = egl->rasterize(full_window(w, h), w, h);
        EXPECT_EQ(out.covered_texels, std::uint64_t(w) * h);
        EXPECT_EQ(out.overlapping_texels, 0u);
        double error = 0;
        for (std::uint32_t j = 0; j < h; ++j)
            for (std::uint32_t i = 0; i < w; ++i)
                error = std::max({error, std::abs(out.image.at(i, j, 0) - (i + 0.5)), std::abs(out.image.at(i, j, 1) - (j + 0.5))});
        // Single-precision plane equations: a few ulp of the coordinate.
        EXPECT_LE(error, 1e-6 * std::max(w, h)) << w << " x " << h;
    }
    const std::uint32_t n = 50;
    const float fn = float(n);
    const auto lower = egl->rasterize(single_channel({{0, 0, 0}, {fn, 0, 0}, {fn, fn, 0}}, {{0, 1, 2}}, {0, 0, 0}), n, n);
    EXPECT_EQ(lower.covered_texels, n * (n + 1) / 2);
    expect_horizontal_tie(egl->rasterize(horizontal_tie(16), 16, 6), 16, 6);
    expect_overlap_case(*egl);
    EXPECT_EQ(egl->rasterize(single_channel({{1, 1, 0}, {5, 5, 0}, {9, 9, 0}}, {{0, 1, 2}}, {1, 1, 1}), 10, 10).covered_texels, 0u);
}

TEST(EglRasterizer, PreconditionViolationsThrowUsageError)
{
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    expect_precondition_checks(*egl);
}

struct GridCase {
    std::uint32_t w, h, channels;
    int nx, ny;
};

TEST(EglRasterizer, JitteredGridsOnTheSubpixelGridMatchExactly)
{
    // Vertices on multiples of 1/256 texel are where GL's 8-bit sub-pixel snapping (llvmpipe, and
    // most GPUs) leaves them: then coverage must match the reference for every texel, and the
    // attributes up to single-precision rounding.
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    for (const GridCase& g : {GridCase{37, 91, 3, 7, 15}, {512, 256, 8, 90, 45}, {64, 64, 8, 16, 16}, {100, 30, 3, 33, 9}}) {
        const RasterInput in =
            unshared(jittered_grid(g.nx, g.ny, 0.0, 0.0, g.w, g.h, g.channels, g.w * 7 + g.h, g.w, g.h, 1.0 / 256));
        const RasterOutput cpu = cpu_rasterizer()->rasterize(in, g.w, g.h);
        const RasterOutput gl = egl->rasterize(in, g.w, g.h);
        const Agreement a = compare(in, cpu, gl, true);
        EXPECT_EQ(gl.covered_texels, std::uint64_t(g.w) * g.h);
        EXPECT_EQ(cpu.covered_texels, std::uint64_t(g.w) * g.h);
        EXPECT_EQ(gl.overlapping_texels, 0u);
        EXPECT_EQ(a.differing, 0u) << g.w << " x " << g.h;
        EXPECT_LE(a.max_attribute_error, 1e-5) << g.w << " x " << g.h;
        std::printf("[ info     ] %u x %u, %u channels, %zu triangles: %llu differing, attribute error %.2e of range\n",
                    g.w, g.h, g.channels, in.triangles.size(), (unsigned long long)a.differing, a.max_attribute_error);
    }
}

TEST(EglRasterizer, CentresExactlyOnEdgesGoWhereGLPutsThem)
{
    // Vertices on half-integers put many centres exactly on edges and vertices: each must go to
    // the same one of its triangles as in GL.
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    const std::uint32_t w = 64, h = 48;
    std::uint64_t on_edges = 0;
    for (std::uint32_t seed = 1; seed <= 5; ++seed) {
        const RasterInput in = unshared(jittered_grid(10, 8, 0, 0, w, h, 1, seed, w, h, 0.5));
        const RasterOutput cpu = cpu_rasterizer()->rasterize(in, w, h);
        const RasterOutput gl = egl->rasterize(in, w, h);
        EXPECT_EQ(compare(in, cpu, gl, true).differing, 0u) << seed;
        EXPECT_EQ(gl.covered_texels, std::uint64_t(w) * h);
        for (std::uint32_t j = 0; j < h; ++j)
            for (std::uint32_t i = 0; i < w; ++i) on_edges += distance_to_edges(in, i, j) == 0;
    }
    EXPECT_GT(on_edges, 500u);  // the case is not vacuous
    std::printf("[ info     ] %llu centres exactly on an edge, all assigned as GL does\n", (unsigned long long)on_edges);
}

TEST(EglRasterizer, JitteredGridsOffTheGridDifferOnlyBesideEdges)
{
    // Arbitrary float vertices: GL snaps each to 1/256 texel (it moves by at most 1/512 in x and
    // y), so only centres within about sqrt(2)/512 of an edge may change owner. The window is
    // partly uncovered (the grid starts off-window on the left) to exercise clipping.
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    for (const GridCase& g : {GridCase{37, 91, 3, 7, 15}, {512, 256, 8, 90, 45}, {256, 256, 3, 40, 40}}) {
        const RasterInput in =
            unshared(jittered_grid(g.nx, g.ny, -3.3, 1.7, g.w - 2.1, g.h + 5.3, g.channels, g.w + g.h, g.w, g.h));
        const RasterOutput cpu = cpu_rasterizer()->rasterize(in, g.w, g.h);
        const RasterOutput gl = egl->rasterize(in, g.w, g.h);
        const Agreement a = compare(in, cpu, gl, true);
        EXPECT_LE(a.farthest_from_edge, 1.0 / 256) << g.w << " x " << g.h;
        // Cells of 5 to 6 texels: about 0.05% of the texels lie that close to an edge here.
        EXPECT_LE(double(a.differing), 1e-3 * double(cpu.covered_texels)) << g.w << " x " << g.h;
        // Attribute planes: the snapped vertices shift them by up to |grad| * 1/512 texel, with
        // |grad| <= 2 pi * 3 * range / w; a margin of 2 for the triangle's shape.
        EXPECT_LE(a.max_attribute_error, 1e-5 + 2 * 2 * M_PI * 3 / std::min(g.w, g.h) / 512) << g.w << " x " << g.h;
        std::printf("[ info     ] %u x %u, %u channels: %llu of %llu covered differ (farthest %.2e texel from an edge), "
                    "attribute error %.2e of range\n",
                    g.w, g.h, g.channels, (unsigned long long)a.differing, (unsigned long long)cpu.covered_texels,
                    a.farthest_from_edge, a.max_attribute_error);
    }
}

TEST(EglRasterizer, OverlappingLayersPickTheSameWinner)
{
    // Two grids over overlapping rectangles, the second 1 higher: channel 0 names the layer.
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    const std::uint32_t w = 200, h = 120;
    for (bool high_first : {false, true}) {
        RasterInput low = jittered_grid(20, 12, 10.3, 5.2, 150.7, 100.1, 4, 11, w, h, 1.0 / 256, 0.0, 0.0f);
        RasterInput high = jittered_grid(15, 11, 60.6, 30.4, 190.2, 115.9, 4, 12, w, h, 1.0 / 256, 1.0, 1.0f);
        RasterInput& first = high_first ? high : low;
        RasterInput& second = high_first ? low : high;
        const auto offset = std::uint32_t(first.positions.size());
        for (Triangle t : second.triangles) first.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
        first.positions.insert(first.positions.end(), second.positions.begin(), second.positions.end());
        first.attributes.insert(first.attributes.end(), second.attributes.begin(), second.attributes.end());
        const RasterOutput cpu = cpu_rasterizer()->rasterize(first, w, h);
        const RasterOutput gl = egl->rasterize(first, w, h);
        // Independently: the rectangles' intersection [60.6, 150.7] x [30.4, 100.1] holds centres
        // i in [61, 150], j in [30, 99].
        EXPECT_EQ(cpu.overlapping_texels, 90u * 70u);
        EXPECT_EQ(gl.overlapping_texels, 90u * 70u);
        EXPECT_EQ(gl.covered_texels, cpu.covered_texels);
        const Agreement a = compare(first, cpu, gl, true);
        EXPECT_EQ(a.differing, 0u);
        EXPECT_LE(a.max_attribute_error, 1e-5);
        std::uint64_t high_wins = 0;
        for (std::uint32_t j = 30; j <= 99; ++j)
            for (std::uint32_t i = 61; i <= 150; ++i) high_wins += gl.image.at(i, j, 0) == 1.0f;
        EXPECT_EQ(high_wins, 90u * 70u);
    }
}

TEST(EglRasterizer, ReusesTheFramebufferAcrossSizesAndChannelCounts)
{
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    for (const GridCase& g : {GridCase{64, 64, 8, 8, 8}, {64, 64, 3, 8, 8}, {64, 64, 8, 8, 8}, {17, 5, 1, 3, 2}, {64, 64, 5, 8, 8}}) {
        const RasterInput in = jittered_grid(g.nx, g.ny, 0, 0, g.w, g.h, g.channels, 3, g.w, g.h, 1.0 / 256);
        const RasterOutput cpu = cpu_rasterizer()->rasterize(in, g.w, g.h);
        const RasterOutput gl = egl->rasterize(in, g.w, g.h);
        ASSERT_EQ(gl.image.channels, g.channels);
        ASSERT_EQ(gl.image.texels.size(), std::size_t(g.w) * g.h * g.channels);
        const Agreement a = compare(in, cpu, gl, false);
        EXPECT_EQ(a.differing, 0u);
        EXPECT_LE(a.max_attribute_error, 1e-5);
    }
}

TEST(EglRasterizer, SharedBetweenThreadsAndBesideASecondContext)
{
    Rasterizer* egl = egl_or_fail();
    ASSERT_NE(egl, nullptr);
    const RasterInput in = jittered_grid(10, 10, 0, 0, 80, 80, 3, 5, 80, 80, 1.0 / 256);
    const RasterOutput expected = cpu_rasterizer()->rasterize(in, 80, 80);
    {
        // A second context on the same display; destroying it must leave the first usable.
        auto second = egl_rasterizer();
        EXPECT_EQ(compare(in, expected, second->rasterize(in, 80, 80), false).differing, 0u);
    }
    std::vector<RasterOutput> outputs(4);
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < outputs.size(); ++t)
        threads.emplace_back([&, t] { outputs[t] = egl->rasterize(in, 80, 80); });
    for (std::thread& t : threads) t.join();
    for (const RasterOutput& o : outputs) {
        EXPECT_EQ(o.coverage, expected.coverage);
        EXPECT_LE(compare(in, expected, o, false).max_attribute_error, 1e-5);
    }
}

} // namespace

namespace {

TEST(DefaultRasterizer, FallsBackToTheCpuWhenEglCannotInitialise)
{
    // In a child process with no EGL vendor library for glvnd to load, so that this process's
    // working EGL is not disturbed.
    if (std::getenv("STSCULPT_TEST_NO_EGL_CHILD")) {
        std::string chosen;
        const auto r = stsculpt::default_rasterizer(&chosen);
        ASSERT_NE(r, nullptr);
        EXPECT_EQ(r->name(), "cpu");
        EXPECT_EQ(chosen.rfind("cpu (EGL unavailable: ", 0), 0u) << chosen;
        EXPECT_THROW(stsculpt::egl_rasterizer(), stsculpt::Error);
        std::printf("[ info     ] %s\n", chosen.c_str());
        return;
    }
    const std::string command =
        "STSCULPT_TEST_NO_EGL_CHILD=1 __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json "
        "/proc/" + std::to_string(getpid()) + "/exe --gtest_filter=DefaultRasterizer.FallsBackToTheCpuWhenEglCannotInitialise";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
}

} // namespace
