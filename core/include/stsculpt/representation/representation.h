#pragma once
/// \file representation.h
/// \brief Space-time feature representations (paper section 5.1): a closed frame feature becomes
///        an independent mesh, one with a boundary a pair of float textures (displacement and
///        normal of the smoothed part S') rasterised in a local orthographic frame.
///
/// Reading of the paper: "single step Laplacian canceling on the inner part" is taken as solving
/// Laplace's equation on the interior of S with its border fixed (uniform weights): S' is the
/// membrane spanned by the border, so disp = S - S' (equation 6) holds the whole feature, and the
/// same operator smooths the target part Pi at insertion. Solved exactly (sparse Cholesky), not
/// iterated, so the result does not depend on an iteration count.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/features/morphology.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/rasterizer.h"

namespace stsculpt {

/// The part S(F^t) of a frame: the triangles whose three corners are in one component, as an
/// independent mesh, with the map back to the frame's vertices.
struct MeshPart {
    TriangleMesh mesh;
    std::vector<std::uint32_t> source_vertex;  ///< part vertex -> frame vertex
    /// Per part vertex, 1 when it stays fixed while smoothing: it has a frame neighbour outside the
    /// part (the border of equation 8) or lies on a boundary edge of the part's own triangles.
    VertexMask fixed;
};

/// \pre labels.size() == frame.vertex_count(); adjacency is the frame's.
/// \post part vertices are in increasing frame-vertex order; a component vertex without a
///       triangle of the part is left out.
MeshPart extract_part(const TriangleMesh& frame, const VertexAdjacency& adjacency,
                      std::span<const std::int32_t> labels, std::int32_t component);

/// The part of an open frame feature as copy and cut take it: extract_part of the component with
/// what it encloses, grown ring by ring (at most 8) until its border lies on the surface it stands
/// on.
/// - What it encloses: for each connected piece of the component, the frame's vertices that, seen
///   along the normal of the piece's area (+z for a closed-looking one), lie inside its convex
///   hull, on its sheet (no face around them looking down, no deeper below it than a quarter of
///   the hull's width) and joined to it through such vertices: the crater inside a crown's rim,
///   the water between a bow wave's arms; not where that would take more than 8 times the piece's
///   vertices (a ring along the walls encloses the whole pool). Then the holes left: a hole is a
///   connected piece of other frame vertices that the component encloses: every neighbour
///   outside the piece is a component vertex, the piece lies within the component's extent
///   across the normal of its area (1% of slack), at any depth, and it has at most 8 times the
///   component's vertices. Filled, the feature's base is spanned by its outer border alone and
///   the crater's depth stays part of the feature.
/// - The border lies on the surface when, seen along the normal of the area its loops enclose, no
///   loop crosses itself, no triangle with two corners on it is steeper than 60 degrees, and the
///   frame's normals at its vertices lean from that axis by less than 30 degrees on average. A
///   drop that has just touched the pool is a feature whose border runs up its neck: grown, the
///   border reaches the pool, where a paste can seat it.
/// - Where the frame has a calm plane (feature_base), grown on (at most 24 rings, while the
///   border still seats) until the border's mean height is within 0.25% of the part's diagonal of
///   that plane: the swell a crown raises around it, the flanks of a bow wave come with it.
/// - Where its border pinches (two loops meet at a vertex, or one passes a vertex twice: a
///   triangle hanging from the rest by a corner), the one-ring of that vertex, up to 4 times, so
///   that every border has one way round for a seam.
/// \pre as extract_part.
MeshPart feature_part(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::span<const std::int32_t> labels,
                      std::int32_t component);

/// The rings inside a part's border over which feature_base blends from the calm plane to the frame.
inline constexpr int base_blend_rings = 4;

/// The base S' of a feature part as the relative mesh stores it and a cut leaves it: what the
/// frame would be without the feature. The paper's membrane (smooth_interior: the Laplace
/// solution spanned by the border), and where the frame has a calm plane (a tenth of its
/// vertices face within 2.5 degrees of one normal, the mean of those facing within 10 degrees of
/// the part's axis: a tank's pool; the plane through their median height) that membrane lowered
/// or raised along the plane's normal onto it: in full from base_blend_rings rings inside the
/// border on, by a share of ring/base_blend_rings nearer it, not at all on the border. The
/// feature is then its height above the calm surface (a crown's swell and its crater's depth
/// included, where the membrane of a border up a drop's neck would float above the pool), and
/// the base keeps the membrane's spread (a column does not collapse onto one point).
/// \pre part.fixed.size() == part.mesh.vertex_count().
/// \post one position per part vertex; border vertices keep theirs.
std::vector<Vec3f> feature_base(const TriangleMesh& frame, const MeshPart& part);

/// S' or Pi': positions of `mesh` with every vertex not `fixed` replaced by the solution of the
/// uniform Laplace equation (each free vertex at the mean of its neighbours) given the fixed ones.
/// A connected piece with no fixed vertex keeps its positions (nothing anchors the membrane).
/// \pre fixed.size() == mesh.vertex_count().
std::vector<Vec3f> smooth_interior(const TriangleMesh& mesh, const VertexMask& fixed);

/// The local frame of a smoothed part: origin at its area-weighted centre of mass, normal the
/// normalised area-weighted mean of its face normals (falls back to +z when they cancel), tangent
/// the world x axis (or y when x is nearly parallel to the normal) made orthogonal; half extents
/// cover every vertex's projection.
LocalFrame fit_local_frame(const TriangleMesh& smoothed);

struct StampOptions {
    /// Texels per (robust shortest) projected edge: the paper's Nyquist rule, at least 2.
    float texels_per_edge = 2.0f;
    /// The edge length the rule uses: this quantile of the projected edge lengths, so that a few
    /// sliver triangles of the mesher do not blow up the resolution.
    float edge_quantile = 0.1f;
    /// The paper's cap: resolution factor 1000 over the feature's extent normalised by L(M).
    float resolution_factor = 1000.0f;
    /// A configurable maximum side in texels.
    std::uint32_t max_resolution = 512;
    /// Share of overlapping projected area above which a frame is reported as folded.
    float fold_report_threshold = 0.01f;
};

/// The differential representation of a part with a boundary: S' (smooth_interior), its local
/// frame, disp = S - S' and the normals of S', rasterised (orthographic, texel size from the
/// resolution rule) into displacement, normal and support stamps.
/// \param characteristic_length L(M) of the source animation, for the resolution cap.
/// \throw UsageError for an empty part; errors of the rasterizer.
DifferentialRepresentation build_differential(const MeshPart& part, std::span<const Vec3f> smoothed,
                                              Rasterizer& rasterizer, float characteristic_length,
                                              const StampOptions& options = {});

/// The stamp side lengths the resolution rule gives for a part seen in `frame`.
std::array<std::uint32_t, 2> stamp_resolution(const TriangleMesh& smoothed, const LocalFrame& frame,
                                              float characteristic_length, const StampOptions& options = {});

/// Bilinear sample of a stamp at local coordinates (u, v) (texel centres as in clip.h; clamped to
/// the border texels; 0 outside the window). Writes `image.channels` values to `out`.
void sample_bilinear(const StampImage& image, const LocalFrame& frame, float u, float v, float* out);

/// The relative mesh representation of an open part (seating.h): S with its boundary loops and,
/// per vertex, its point on S' (`smoothed`). \pre smoothed.size() == part.mesh.vertex_count().
ClipFrame build_relative(const MeshPart& part, std::span<const Vec3f> smoothed);

} // namespace stsculpt
