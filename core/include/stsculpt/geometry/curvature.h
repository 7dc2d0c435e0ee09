#pragma once
/// \file curvature.h
/// \brief Curvature analysis for feature detection (paper section 4.1, equations 1-3): per-vertex
///        mean curvature, its Laplacian diffusion, the threshold that initialises the region of
///        interest R^t, and a robust colour-map range for displaying curvature over a sequence.
///
/// Typical use on one frame M^t of a sequence M with characteristic length l = L(M):
///
///     CurvatureOptions c;  c.length_scale = l;            // scale-free values, units of 1/L(M)
///     auto curv = vertex_curvature(frame, c);             // equation 1
///     auto diffused = diffuse_curvature(curv, vertex_adjacency(frame));  // equation 2, beta = 10
///     auto region = curvature_region(diffused);           // equation 3, gamma = default
///
/// The defaults (beta, gamma) are meant for scale-free values (units of 1/L(M)) and are the
/// detection pipeline's (DetectionParameters); what they select on real sequences is in
/// core/README.md, "Detection defaults".

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/geometry/topology.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// What vertex_curvature() reports at a vertex whose fan of triangles does not close up.
enum class BoundaryCurvature {
    /// 0. The one-sided cotangent sum at such a vertex is dominated by a tangential term of order
    ///    1/edge-length that any tilt of the normal turns into a large spurious value (on an open
    ///    patch such as a procedural ocean it would outline the whole border as a "feature").
    zero,
    /// The same formula over the incident triangles: finite but biased (the one-ring is cut).
    one_sided,
};

struct CurvatureOptions {
    /// Every value is multiplied by this length. Pass L(M), the diagonal of the bounding box of
    /// the whole sequence (BoundingBox::diagonal()), to express curvature in units of 1/L(M), so
    /// that one threshold serves sequences in metres and in normalised units alike. 1 gives values
    /// in the mesh's own inverse length unit.
    float length_scale = 1.0f;
    BoundaryCurvature boundary = BoundaryCurvature::zero;
    /// Cotangent weights are clamped to [-max_cotangent, max_cotangent]; the default, cot(3 deg),
    /// is pmp-library's bound. Without it the needles and caps of marching-cubes output give
    /// weights in the thousands and one bad triangle decides its corners' values.
    float max_cotangent = 19.1f;
};

/// \brief The paper's curv(n, M^t) = norm(n, M^t) . Delta_pos(n, M^t) (equation 1): the mean
///        curvature normal of the cotangent Laplace-Beltrami operator with mixed Voronoi areas
///        (Meyer et al. 2003), projected on the area-weighted vertex normal (normals.h).
///
/// Sign convention: positive where the surface is convex seen from the side the normals point to.
/// With Delta_pos(i) = 1/(2 A_i) sum_j (cot a_ij + cot b_ij)(p_j - p_i), the vector Delta_pos
/// points to the inside of a sphere (it is -2 H n for outward n), so this function returns
/// -n . Delta_pos = 2H: +2/r on a sphere of radius r with outward normals, -2/r with inward ones,
/// 0 on a plane. Droplets, jets and wave crests of a consistently oriented liquid surface (normals
/// out of the liquid) are positive, troughs negative. (Equation 1 read literally with the
/// geometry-processing Laplacian would make droplets negative; "curvature above gamma" in
/// equation 3 only selects features under this sign.)
///
/// Mixed areas A_i: the Voronoi area of i's corner in a non-obtuse triangle; in an obtuse
/// triangle half its area at the obtuse corner and a quarter at the two others.
///
/// Robustness: a triangle of zero (or non-finite) area contributes nothing; cotangents are clamped
/// (CurvatureOptions::max_cotangent); an isolated vertex, a vertex whose incident triangles all
/// have zero area, and a vertex without a normal get 0. A non-manifold vertex (several fans, or an
/// edge with three or more triangles) sums over all its incident triangles. Boundary vertices
/// (and fans whose orientation is inconsistent, which cannot be told apart from a cut fan) follow
/// CurvatureOptions::boundary.
///
/// \pre the mesh's indices are in range (TriangleMesh invariant).
/// \post result.size() == mesh.vertex_count() and every value is finite. O(V + F) time: one pass
///       over the triangle list, one over the vertices.
/// \throw UsageError when length_scale is not finite or max_cotangent is not positive.
std::vector<float> vertex_curvature(const TriangleMesh& mesh, const CurvatureOptions& options = {});

/// \brief vertex_curvature() into `curvature` (resized), reusing the caller's buffer.
void vertex_curvature(const TriangleMesh& mesh, std::vector<float>& curvature, const CurvatureOptions& options = {});

struct CurvatureDiffusionOptions {
    /// beta, the number of diffusion steps; each widens the averaging footprint by one ring.
    int iterations = 10;
    /// The diffusion factor; the paper uses 1, which replaces a value by its neighbours' mean.
    float lambda = 1.0f;
};

/// \brief Laplacian diffusion of a per-vertex scalar (equation 2), the smoothing reading:
///        curv^{i+1}(n) = curv^i(n) + lambda (mean of curv^i over neib(n) - curv^i(n)).
///
/// The paper prints curv^{i+1} = curv^i - lambda Delta curv^i; with the geometry-processing sign
/// of Delta (neighbour mean minus centre, as used for Delta_pos above) that update would sharpen
/// the field, contrary to the stated purpose of decreasing its spatial frequency. We therefore
/// take Delta in equation 2 with the opposite (positive semi-definite) sign, which is the only
/// reading that matches the text and Figure 4(b). Delta is the uniform ("umbrella") Laplacian over
/// neib(n), the paper's neighbourhood (appendix B): on liquid meshes the cotangent weights can be
/// negative and would not keep the result inside the input range.
///
/// For 0 < lambda <= 1 every step is a convex combination: a constant field is kept exactly and
/// the range [min, max] never widens. Vertices without neighbours keep their value.
///
/// \pre `values` is finite (non-finite values spread to their neighbours' results).
/// \post result.size() == values.size(). O(iterations (V + E)) time, two buffers of V floats (the
///       second kept per calling thread between calls, as vertex_curvature's sums are).
/// \throw UsageError when values.size() != adjacency.vertex_count(), iterations < 0, or lambda is
///        not in (0, 1].
std::vector<float> diffuse_curvature(std::span<const float> values, const VertexAdjacency& adjacency,
                                     const CurvatureDiffusionOptions& options = {});

/// Which value equation 3 compares with gamma.
enum class CurvatureThresholdMode {
    signed_value,  ///< curv > gamma, as the paper says: convex features (crests, jets, droplets)
    magnitude,     ///< |curv| > gamma: troughs and the inside of a crown's rim too
};

struct CurvatureThresholdOptions {
    /// gamma (equation 3), in the units of the values given; the default is meant for scale-free
    /// values (units of 1/L(M)) after beta = 10 diffusion, and is the pipeline's
    /// (DetectionParameters, which adds a closing of order 4). 25 is the curvature 2/r of a sphere
    /// of radius L/12.5. Curvature still depends on the simulation's resolution in these units
    /// (measurements: core/README.md, "Detection defaults").
    float gamma = 25.0f;
    CurvatureThresholdMode mode = CurvatureThresholdMode::signed_value;
};

/// \brief The region of interest of equation 3, R = { n | curv^beta(n) > gamma }, as a mask.
/// \post result.size() == values.size(); result[n] is 1 when n is in R, 0 otherwise. A NaN value
///       is never in R.
std::vector<std::uint8_t> curvature_region(std::span<const float> values,
                                           const CurvatureThresholdOptions& options = {});

/// [low, high] of a colour map.
struct ValueRange {
    float low = 0;
    float high = 0;
};

/// Colour-map ranges for a set of per-vertex arrays (typically every frame of a sequence, so that
/// a colour means the same curvature in every frame).
struct CurvatureColorRange {
    ValueRange signed_values;  ///< p-th and (100 - p)-th percentiles of the values
    ValueRange magnitude;      ///< the same percentiles of |value|
    std::size_t sample_count = 0;  ///< finite values the percentiles were taken from
};

struct ColorRangeOptions {
    /// p, in percent. Percentiles rather than min/max because a handful of sliver triangles
    /// produce values hundreds of times the typical ones and would wash the colour map out.
    float percentile = 2.0f;
    /// Above this many values in total, a regular subsample (every k-th value across all arrays)
    /// of at most this size is used, keeping the cost bounded for long sequences.
    std::size_t max_samples = std::size_t{1} << 20;
};

/// \brief Robust colour-map ranges (nearest-rank percentiles) of the finite values of `arrays`.
/// \post ranges are {0, 0} and sample_count is 0 when there is no finite value.
///       low <= high in both ranges.
/// \throw UsageError when percentile is not in [0, 50] or max_samples is 0.
CurvatureColorRange curvature_color_range(std::span<const std::vector<float>> arrays,
                                          const ColorRangeOptions& options = {});
/// \brief The same over views of the arrays (a caller holding its arrays elsewhere copies none).
CurvatureColorRange curvature_color_range(std::span<const std::span<const float>> arrays,
                                          const ColorRangeOptions& options = {});
/// \brief The same for one array.
CurvatureColorRange curvature_color_range(std::span<const float> values,
                                          const ColorRangeOptions& options = {});

} // namespace stsculpt
