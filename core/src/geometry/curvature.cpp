// Mean curvature: M. Meyer, M. Desbrun, P. Schroeder, A. H. Barr, "Discrete Differential-Geometry
// Operators for Triangulated 2-Manifolds", VisMath 2002 (cotangent Laplacian, mixed areas).
// Diffusion and threshold: the paper, section 4.1, equations 2 and 3.
#include "stsculpt/geometry/curvature.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stsculpt/error.h"
#include "../multiversion.h"
#include "../thread_scratch.h"

namespace stsculpt {
namespace {

// Four floats as one SSE register (GCC's and Clang's vector extension): a corner's sums are added
// with two vector read-modify-writes instead of eight scalar ones, which were most of the loop's
// instructions.
typedef float Float4 __attribute__((vector_size(16)));

// Everything one face pass accumulates for a vertex but the fan hash, kept together in 32 aligned
// bytes so that each triangle touches one cache line per corner.
struct alignas(32) VertexSums {
    Float4 normal_area{};  // area-weighted normal (x, y, z) and the vertex's mixed area
    Float4 laplacian{};  // sum over incident edges of cot weight * (p_j - p_i), and an unused lane
};
static_assert(sizeof(VertexSums) == 32);

// The fan sums (per vertex, beside VertexSums): the sum of hash(next corner) - hash(previous
// corner) over the incident triangles. In a closed, consistently oriented fan every neighbour is
// once "next" and once "previous", so the sum is zero; an open fan leaves hash(first) -
// hash(last), which is never zero because the hash is a bijection of 32-bit indices. Fans of
// several open pieces cancel by chance at ~2^-32.
constexpr std::uint32_t mix(std::uint32_t x)
{
    // MurmurHash3's 32-bit finaliser, a bijection: neighbouring indices get unrelated hashes.
    x ^= x >> 16;
    x *= 0x85ebca6bu;
    x ^= x >> 13;
    x *= 0xc2b2ae35u;
    return x ^ (x >> 16);
}

inline Float4 load4(const Vec3f& p) { return Float4{p.x, p.y, p.z, 0.0f}; }

template <bool track_fans>
[[gnu::always_inline]] inline void accumulate_faces(const TriangleMesh& mesh, float max_cot, VertexSums* s,
                                                    std::uint32_t* fan, const std::uint32_t* hash)
{
    const Vec3f* p = mesh.positions.data();
    for (const Triangle& t : mesh.triangles) {
        const std::uint32_t a = t[0], b = t[1], c = t[2];
        if constexpr (track_fans) {
            const std::uint32_t ha = hash[a], hb = hash[b], hc = hash[c];
            fan[a] += hb - hc;
            fan[b] += hc - ha;
            fan[c] += ha - hb;
        }
        const Vec3f pa = p[a], pb = p[b], pc = p[c];
        const Vec3f eab = pb - pa, ebc = pc - pb, eca = pa - pc;
        const Vec3f n = cross(eab, pc - pa);
        const float area2 = norm(n);
        if (!(area2 > 0.0f) || !std::isfinite(area2)) {
            const Float4 normal = load4(n);
            s[a].normal_area += normal;
            s[b].normal_area += normal;
            s[c].normal_area += normal;
            continue;
        }

        // dot of the two edges leaving a corner = |e1||e2| cos; area2 = |e1||e2| sin.
        const float da = -dot(eab, eca), db = -dot(ebc, eab), dc = -dot(eca, ebc);
        const float inv = 1.0f / area2;
        const float cota = da * inv, cotb = db * inv, cotc = dc * inv;
        const float wa = std::clamp(cota, -max_cot, max_cot);
        const float wb = std::clamp(cotb, -max_cot, max_cot);
        const float wc = std::clamp(cotc, -max_cot, max_cot);

        // Written without branches: whether a triangle of marching-cubes output is obtuse is close
        // to a coin toss, and the mispredictions cost more than computing both rules.
        const float area = 0.5f * area2;
        const float lab = sqrnorm(eab), lbc = sqrnorm(ebc), lca = sqrnorm(eca);
        // Voronoi areas use the unclamped cotangents, so that the three sum to the area.
        const float va = 0.125f * (lab * cotc + lca * cotb);
        const float vb = 0.125f * (lbc * cota + lab * cotc);
        const float vc = 0.125f * (lca * cotb + lbc * cota);
        const bool obtuse = da < 0 || db < 0 || dc < 0;
        const float quarter = 0.25f * area, half = 0.5f * area;
        const float aa = obtuse ? (da < 0 ? half : quarter) : va;
        const float ab = obtuse ? (db < 0 ? half : quarter) : vb;
        const float ac = obtuse ? (dc < 0 ? half : quarter) : vc;
        s[a].normal_area += Float4{n.x, n.y, n.z, aa};
        s[b].normal_area += Float4{n.x, n.y, n.z, ab};
        s[c].normal_area += Float4{n.x, n.y, n.z, ac};

        // Edge bc is opposite a, ca opposite b, ab opposite c.
        const Float4 vab = load4(eab), vbc = load4(ebc), vca = load4(eca);
        s[a].laplacian += wc * vab - wb * vca;
        s[b].laplacian += wa * vbc - wc * vab;
        s[c].laplacian += wb * vca - wa * vbc;
    }
}

// Nearest-rank percentile of `sample` (reordered), q in [0, 1].
float percentile_of(std::vector<float>& sample, double q)
{
    const auto k = static_cast<std::size_t>(std::llround(q * static_cast<double>(sample.size() - 1)));
    std::nth_element(sample.begin(), sample.begin() + static_cast<std::ptrdiff_t>(k), sample.end());
    return sample[k];
}

ValueRange percentile_range(std::vector<float>& sample, float percentile)
{
    if (sample.empty()) return {};
    const double q = percentile / 100.0;
    const float low = percentile_of(sample, q);
    const float high = percentile_of(sample, 1.0 - q);
    return {low, high};
}

} // namespace

STSCULPT_MULTIVERSION void vertex_curvature(const TriangleMesh& mesh, std::vector<float>& curvature,
                                            const CurvatureOptions& options)
{
    if (!std::isfinite(options.length_scale))
        throw UsageError("curvature: length_scale must be finite");
    if (!(options.max_cotangent > 0.0f))
        throw UsageError("curvature: max_cotangent must be positive");

    const std::size_t n = mesh.vertex_count();
    // Kept per thread, up to a cap (thread_scratch.h): over a sequence, fresh pages for each
    // frame's sums cost more in page faults than the zeroing.
    thread_local std::vector<VertexSums> sums;
    thread_local std::vector<std::uint32_t> fan, hash;
    const detail::ScratchRelease release(n, sums, fan, hash);
    sums.assign(n, VertexSums{});
    const bool zero_boundary = options.boundary == BoundaryCurvature::zero;
    if (zero_boundary) {
        // Each vertex's hash computed once rather than at each of its (about six) corners.
        hash.resize(n);
        for (std::size_t v = 0; v < n; ++v) hash[v] = mix(static_cast<std::uint32_t>(v));
        fan.assign(n, 0);
        accumulate_faces<true>(mesh, options.max_cotangent, sums.data(), fan.data(), hash.data());
    } else {
        accumulate_faces<false>(mesh, options.max_cotangent, sums.data(), nullptr, nullptr);
    }

    curvature.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        const VertexSums& s = sums[v];
        Vec3f unit = normalized(Vec3f{s.normal_area[0], s.normal_area[1], s.normal_area[2]});
        if (!is_finite(unit)) unit = Vec3f{};
        const float area = s.normal_area[3];
        // Delta_pos = laplacian / (2 area); see the header for the sign.
        float value = 0.0f;
        if (area > 0.0f && !(zero_boundary && fan[v] != 0))
            value = -dot(unit, Vec3f{s.laplacian[0], s.laplacian[1], s.laplacian[2]}) / (2.0f * area) * options.length_scale;
        curvature[v] = std::isfinite(value) ? value : 0.0f;
    }
}

std::vector<float> vertex_curvature(const TriangleMesh& mesh, const CurvatureOptions& options)
{
    std::vector<float> curvature;
    vertex_curvature(mesh, curvature, options);
    return curvature;
}

STSCULPT_MULTIVERSION std::vector<float> diffuse_curvature(std::span<const float> values, const VertexAdjacency& adjacency,
                                     const CurvatureDiffusionOptions& options)
{
    if (values.size() != adjacency.vertex_count())
        throw UsageError("curvature diffusion: " + std::to_string(values.size()) + " values for " +
                         std::to_string(adjacency.vertex_count()) + " vertices");
    if (options.iterations < 0) throw UsageError("curvature diffusion: iterations must be >= 0");
    if (!(options.lambda > 0.0f && options.lambda <= 1.0f))
        throw UsageError("curvature diffusion: lambda must be in (0, 1]");

    std::vector<float> result(values.begin(), values.end());
    // The steps alternate between the result and a scratch buffer kept per thread (see
    // vertex_curvature); an odd number of steps ends in the scratch and is copied back.
    thread_local std::vector<float> scratch;
    const detail::ScratchRelease release(values.size(), scratch);
    scratch.resize(values.size());
    const std::uint32_t* offsets = adjacency.offsets.data();
    const std::uint32_t* neighbors = adjacency.neighbors.data();
    const float lambda = options.lambda;
    const std::size_t n = values.size();
    float* in = result.data();
    float* out = scratch.data();
    for (int it = 0; it < options.iterations; ++it) {
        for (std::size_t v = 0; v < n; ++v) {
            const std::uint32_t first = offsets[v], last = offsets[v + 1];
            if (first == last) {
                out[v] = in[v];
                continue;
            }
            // Two running sums halve the chain of dependent additions that each row waits on.
            float even = 0.0f, odd = 0.0f;
            std::uint32_t k = first;
            for (; k + 1 < last; k += 2) {
                even += in[neighbors[k]];
                odd += in[neighbors[k + 1]];
            }
            if (k < last) even += in[neighbors[k]];
            out[v] = in[v] + lambda * ((even + odd) / static_cast<float>(last - first) - in[v]);
        }
        std::swap(in, out);
    }
    if (in != result.data()) std::copy(in, in + n, result.data());
    return result;
}

std::vector<std::uint8_t> curvature_region(std::span<const float> values,
                                           const CurvatureThresholdOptions& options)
{
    std::vector<std::uint8_t> region(values.size());
    const float gamma = options.gamma;
    if (options.mode == CurvatureThresholdMode::magnitude) {
        for (std::size_t v = 0; v < values.size(); ++v) region[v] = std::fabs(values[v]) > gamma ? 1 : 0;
    } else {
        for (std::size_t v = 0; v < values.size(); ++v) region[v] = values[v] > gamma ? 1 : 0;
    }
    return region;
}

CurvatureColorRange curvature_color_range(std::span<const std::vector<float>> arrays,
                                          const ColorRangeOptions& options)
{
    const std::vector<std::span<const float>> views(arrays.begin(), arrays.end());
    return curvature_color_range(std::span<const std::span<const float>>(views), options);
}

CurvatureColorRange curvature_color_range(std::span<const std::span<const float>> arrays,
                                          const ColorRangeOptions& options)
{
    if (!(options.percentile >= 0.0f && options.percentile <= 50.0f))
        throw UsageError("colour range: percentile must be in [0, 50]");
    if (options.max_samples == 0) throw UsageError("colour range: max_samples must be positive");

    std::size_t total = 0;
    for (const auto& a : arrays) total += a.size();
    const std::size_t stride = total <= options.max_samples ? 1 : (total + options.max_samples - 1) / options.max_samples;

    std::vector<float> sample;
    sample.reserve(std::min(total, options.max_samples));
    std::size_t index = 0;  // position in the concatenation of all arrays, for a stride across them
    for (const auto& a : arrays) {
        std::size_t k = (stride - index % stride) % stride;
        for (; k < a.size(); k += stride)
            if (std::isfinite(a[k])) sample.push_back(a[k]);
        index += a.size();
    }

    CurvatureColorRange result;
    result.sample_count = sample.size();
    result.signed_values = percentile_range(sample, options.percentile);
    for (float& x : sample) x = std::fabs(x);
    result.magnitude = percentile_range(sample, options.percentile);
    return result;
}

CurvatureColorRange curvature_color_range(std::span<const float> values, const ColorRangeOptions& options)
{
    return curvature_color_range(std::span<const std::span<const float>>(&values, 1), options);
}

} // namespace stsculpt
