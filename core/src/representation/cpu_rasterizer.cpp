// The CPU reference rasteriser: edge functions over each triangle's bounding box of texel centres
// (Pineda 1988), evaluated in double, with the same tie rule as GL so that the EGL rasteriser
// and this one agree texel by texel.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "stsculpt/error.h"
#include "stsculpt/representation/rasterizer.h"

namespace stsculpt {

namespace {

constexpr std::uint32_t kMaxSize = 16384;

struct Point {
    double x, y;
};

/// Twice the signed area of (a, b, p), positive when p is left of a->b (y up). The two endpoints
/// are put in a canonical order first, so that the triangles on both sides of a shared edge get
/// exactly opposite values whatever the rounding: a centre can then never be in both, or in
/// neither, of two triangles that share an edge.
double edge_function(Point a, Point b, Point p)
{
    const bool swapped = (b.x < a.x) || (b.x == a.x && b.y < a.y);
    if (swapped) std::swap(a, b);
    const double e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    return swapped ? -e : e;
}

/// Whether a centre exactly on edge a->b of a counter-clockwise triangle (y up) belongs to it.
/// GL's rule as Mesa applies it to framebuffer objects: the rule Direct3D calls "top-left", taken
/// in the order rows are stored (row 0 first, which is the bottom here): left edges (the interior
/// to their right, so the edge runs downwards) and horizontal edges with the interior above them.
/// The opposite edge direction never qualifies, so exactly one of two triangles sharing an edge
/// takes the centres on it. Verified against llvmpipe by rasterizer_test.
bool owns_ties(Point a, Point b)
{
    const double dx = b.x - a.x, dy = b.y - a.y;
    return dy < 0 || (dy == 0 && dx > 0);
}

/// First and last texel index whose centre (k + 0.5) lies in [lo, hi], clamped to [0, size - 1];
/// first > last when there is none.
void centre_range(double lo, double hi, std::uint32_t size, long& first, long& last)
{
    // Clamp in double before converting: coordinates far outside the window are legal.
    const double f = std::clamp(std::ceil(lo - 0.5), 0.0, double(size));
    const double l = std::clamp(std::floor(hi - 0.5), -1.0, double(size) - 1.0);
    first = long(f);
    last = long(l);
}

class CpuRasterizer final : public Rasterizer {
public:
    std::string name() const override { return "cpu"; }

    RasterOutput rasterize(const RasterInput& input, std::uint32_t width, std::uint32_t height) override
    {
        check_raster_input(input, width, height);
        const std::uint32_t channels = input.channels;
        const std::size_t texels = std::size_t(width) * height;

        RasterOutput out;
        out.image = {width, height, channels, std::vector<float>(texels * channels, 0.0f)};
        out.coverage = {width, height, 1, std::vector<float>(texels, 0.0f)};
        // Fragments per texel, saturating: only 0, 1 and "2 or more" matter.
        std::vector<std::uint8_t> layers(texels, 0);
        std::vector<double> depth(texels, 0.0);

        const float* attributes = input.attributes.data();
        for (const Triangle& t : input.triangles) {
            std::uint32_t v[3] = {t[0], t[1], t[2]};
            Point p[3];
            for (int k = 0; k < 3; ++k) p[k] = {input.positions[v[k]].x, input.positions[v[k]].y};
            // Normalise to counter-clockwise so one tie rule serves both orientations (no culling).
            const double area2 = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
            if (area2 == 0 || !std::isfinite(area2)) continue;  // GL draws no fragment for zero area
            if (area2 < 0) {
                std::swap(v[1], v[2]);
                std::swap(p[1], p[2]);
            }
            long i0, i1, j0, j1;
            centre_range(std::min({p[0].x, p[1].x, p[2].x}), std::max({p[0].x, p[1].x, p[2].x}), width, i0, i1);
            centre_range(std::min({p[0].y, p[1].y, p[2].y}), std::max({p[0].y, p[1].y, p[2].y}), height, j0, j1);
            if (i0 > i1 || j0 > j1) continue;

            const bool tie0 = owns_ties(p[1], p[2]), tie1 = owns_ties(p[2], p[0]), tie2 = owns_ties(p[0], p[1]);
            const double z0 = input.positions[v[0]].z;
            const double dz1 = double(input.positions[v[1]].z) - z0, dz2 = double(input.positions[v[2]].z) - z0;
            const float* a0 = attributes + std::size_t(v[0]) * channels;
            const float* a1 = attributes + std::size_t(v[1]) * channels;
            const float* a2 = attributes + std::size_t(v[2]) * channels;

            for (long j = j0; j <= j1; ++j) {
                for (long i = i0; i <= i1; ++i) {
                    const Point c{double(i) + 0.5, double(j) + 0.5};
                    // e_k is the weight of vertex k (twice the area opposite it).
                    const double e0 = edge_function(p[1], p[2], c);
                    const double e1 = edge_function(p[2], p[0], c);
                    const double e2 = edge_function(p[0], p[1], c);
                    if (e0 < 0 || e1 < 0 || e2 < 0) continue;
                    if ((e0 == 0 && !tie0) || (e1 == 0 && !tie1) || (e2 == 0 && !tie2)) continue;
                    const std::size_t idx = std::size_t(j) * width + std::size_t(i);
                    // Relative to vertex 0, so a constant field interpolates to itself exactly:
                    // coplanar layers of equal z then tie exactly, and the first drawn keeps the
                    // texel (GL_GREATER).
                    const double sum = e0 + e1 + e2;
                    const double w1 = e1 / sum, w2 = e2 / sum;
                    const double z = z0 + w1 * dz1 + w2 * dz2;
                    if (layers[idx] < 2) ++layers[idx];
                    if (layers[idx] > 1 && !(z > depth[idx])) continue;
                    depth[idx] = z;
                    float* dst = out.image.texels.data() + idx * channels;
                    for (std::uint32_t ch = 0; ch < channels; ++ch) {
                        const double base = a0[ch];
                        dst[ch] = float(base + w1 * (double(a1[ch]) - base) + w2 * (double(a2[ch]) - base));
                    }
                }
            }
        }

        for (std::size_t idx = 0; idx < texels; ++idx) {
            if (layers[idx] == 0) continue;
            out.coverage.texels[idx] = 1.0f;
            ++out.covered_texels;
            if (layers[idx] > 1) ++out.overlapping_texels;
        }
        return out;
    }
};

} // namespace

void check_raster_input(const RasterInput& input, std::uint32_t width, std::uint32_t height)
{
    if (width < 1 || width > kMaxSize || height < 1 || height > kMaxSize)
        throw UsageError("rasterize: size " + std::to_string(width) + " x " + std::to_string(height) +
                         " outside [1, " + std::to_string(kMaxSize) + "]");
    if (input.channels < 1 || input.channels > 8)
        throw UsageError("rasterize: " + std::to_string(input.channels) + " channels, expected 1 to 8");
    if (input.attributes.size() != input.positions.size() * input.channels)
        throw UsageError("rasterize: " + std::to_string(input.attributes.size()) + " attribute values for " +
                         std::to_string(input.positions.size()) + " vertices x " + std::to_string(input.channels) +
                         " channels");
    for (std::size_t k = 0; k < input.positions.size(); ++k) {
        const Vec3f& p = input.positions[k];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw UsageError("rasterize: vertex " + std::to_string(k) + " has a non-finite position");
    }
    const std::size_t n = input.positions.size();
    for (std::size_t f = 0; f < input.triangles.size(); ++f)
        for (std::uint32_t index : input.triangles[f])
            if (index >= n)
                throw UsageError("rasterize: triangle " + std::to_string(f) + " has vertex index " +
                                 std::to_string(index) + ", only " + std::to_string(n) + " vertices");
}

std::unique_ptr<Rasterizer> cpu_rasterizer() { return std::make_unique<CpuRasterizer>(); }

} // namespace stsculpt
