#pragma once
/// \file insertion.h
/// \brief Inserting frame-feature representations into a target frame (paper section 5.2), and
///        cutting a frame feature out of its frame.
///
/// Differential insertion, following the paper: the target vertex n0 nearest to the placed stamp's
/// centre p (a k-d tree, not a scan); Pi grown breadth-first from n0 over the vertices inside the
/// box of size L(F) centred at p, oriented like the placed stamp; Pi' = Pi smoothed with its
/// border fixed (smooth_interior); at each vertex of Pi, its projection onto the stamp plane
/// samples both textures bilinearly; the rotation taking the stored normal of S' onto the normal
/// of Pi' orients the displacement, which is added to the vertex.
/// Readings and choices: the displacement is added to Pi (the target as it is), not to Pi', so the
/// target keeps its own detail under the feature and no vertex outside the stamp's support moves;
/// the displacement is 0 on the support's border (S' shares its border with S), and bilinear
/// sampling against the zero texels outside the support brings it to 0 continuously there, so no
/// step or crack appears. Vertices are looked up by their Pi' position (the paper's choice, which
/// counters the target's small-scale relief) only for normals; the projection uses Pi so that a
/// feature cut and pasted back in place lands exactly where it was.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/representation.h"

namespace stsculpt {

/// A similarity-like placement: world = rotation(scale * (x - pivot)) + pivot + translation, with
/// a non-uniform scale along the source axes.
struct Placement {
    Vec3f pivot{};
    Vec3f translation{};
    Quat rotation{};
    Vec3f scale{1, 1, 1};

    Vec3f apply(const Vec3f& x) const
    {
        const Vec3f d = x - pivot;
        return rotation.rotate({d.x * scale.x, d.y * scale.y, d.z * scale.z}) + pivot + translation;
    }
    /// A direction (no translation), scaled then rotated; not normalised.
    Vec3f apply_direction(const Vec3f& d) const { return rotation.rotate({d.x * scale.x, d.y * scale.y, d.z * scale.z}); }
    bool is_identity() const { return translation == Vec3f{} && rotation == Quat{} && scale == Vec3f{1, 1, 1}; }
};

/// A target frame prepared for insertions: its adjacency and a k-d tree over its positions (the
/// index). Positions may be changed by insertions; the index keeps the positions it was built from,
/// which is what nearest-vertex lookups of later pastes into the same evaluated frame should use.
/// The index is immutable once built and can be shared: a target constructed from the same mesh
/// with an earlier target's index() skips building it (an edited frame evaluated again).
/// Not thread-safe while an append() is pending (see append()).
class InsertionTarget {
public:
    struct Index;

    /// The index of `mesh` is built when first needed (adjacency(), nearest_vertex(), index()):
    /// appending meshes alone (closed droplets) needs none.
    explicit InsertionTarget(TriangleMesh mesh);
    /// Reuses `index`. \pre index is not null and was built from a mesh identical to `mesh`
    /// (the index() of a target constructed from it, before any append).
    InsertionTarget(TriangleMesh mesh, std::shared_ptr<const Index> index);
    ~InsertionTarget();
    InsertionTarget(InsertionTarget&&) noexcept;
    InsertionTarget& operator=(InsertionTarget&&) noexcept;

    TriangleMesh& mesh() { return mesh_; }
    const TriangleMesh& mesh() const { return mesh_; }
    const VertexAdjacency& adjacency() const;
    /// The vertex nearest to p (in the positions the index was built from). \pre the mesh has vertices.
    std::uint32_t nearest_vertex(const Vec3f& p) const;
    /// The index, for sharing with later targets over the same mesh.
    std::shared_ptr<const Index> index() const;
    /// Bytes the index holds (adjacency, k-d tree and its copy of the positions).
    std::size_t index_memory_bytes() const;
    /// Appends a mesh (a mesh representation). The index is rebuilt when next needed (adjacency(),
    /// nearest_vertex(), index()), from the mesh as it is then, so that a series of appends with
    /// no lookup in between (the mesh pastes of a frame) builds it at most once.
    void append(const TriangleMesh& piece);
    /// Replaces the mesh (an insertion that changed its topology); adjacency and index are rebuilt when next needed.
    void replace_mesh(TriangleMesh mesh);

private:
    const Index& built_index() const;
    TriangleMesh mesh_;
    mutable std::shared_ptr<const Index> index_;  ///< null after append() until next needed
};

struct InsertionReport {
    std::size_t region_vertices = 0;  ///< |Pi|
    std::size_t moved_vertices = 0;  ///< vertices whose position changed
    float max_displacement = 0;
    // Stitched meshes only:
    std::size_t removed_vertices = 0;  ///< target vertices taken out under the part
    std::size_t stitched_loops = 0;  ///< boundary loops of the part zipped to a loop of the hole (or welded whole)
    std::size_t open_loops = 0;  ///< boundary loops left open: no hole loop to zip them to, not welded whole
    std::size_t capped_holes = 0;  ///< hole loops no loop of the part matched, closed by a fan
};

/// Inserts a differential representation, placed, with its displacement multiplied by `weight`
/// (fades). \param feature_length L(F) of the frame feature, before scaling.
/// \throw UsageError for a non-finite weight or an empty target.
InsertionReport insert_differential(InsertionTarget& target, const DifferentialRepresentation& stamp,
                                    const Placement& placement, float feature_length, float weight = 1.0f);

/// Inserts a mesh representation: M(F^t) copied into the target, placed (the paper's "trivially
/// inserted by copying"). Per-vertex attributes of the piece are dropped.
void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement);

/// Inserts a stitched mesh representation: the part S, placed, replaces the target region that its
/// boundary loops enclose, and each of its loops is zipped to a loop of the hole left behind.
///  1. The placed loops are projected on their mean plane (centre: the loops' centroid; normal: the
///     sum of S's triangle normals, which equals the loops' vector area); the box is the loops'
///     extent in that plane and L(S)/2 along the normal.
///  2. Anchors: the target vertex nearest to each loop vertex, chained along each loop by shortest
///     target edge paths into a barrier. S lies to the left of its loops, so a target triangle
///     holding a barrier edge in the loop's direction votes for the piece of its third vertex, one
///     holding it backwards against. Taken out: the pieces of the box that the barrier cuts off
///     (they never reach out of it) and that win their vote (a part cut and put back where it was
///     is found exactly, however it folds); where there is none (the barrier leaks), the target
///     vertices inside the loops' projection (even-odd rule), grown from the barrier through such
///     vertices. Every triangle touching them goes, and so does a triangle of barrier vertices on
///     S's side.
///  3. The hole's boundary (edges of removed triangles whose other side stays) is chained into
///     loops; each loop of S is matched to the hole loop nearest to it (centroids, greedily).
///  4. Zipping: a loop vertex of S within 1e-5 L(S) of its anchor on the matched hole loop is
///     welded to it (for a loop that no hole loop matches, to an anchor that stays: a loop along
///     the target's own open boundary, as where the input mesh is open); the two loops, walked
///     the same way round from their closest pair of vertices, are joined by a triangle strip
///     that advances along whichever loop is behind in arc-length fraction; triangles that
///     welding made degenerate are dropped. Cut and inserted back where
///     it was, every loop vertex welds and the input comes back exactly.
///  5. A hole loop that no loop of S matched is capped by a fan about its centroid (one vertex
///     added), so that the result has no crack where the target was closed.
/// Target vertices that are not taken out keep their positions and their order (the ones removed
/// are compacted away); S's vertices are appended. Per-vertex attributes are dropped.
/// \pre every loop index < part.vertex_count(). \throw UsageError for an empty target.
InsertionReport insert_stitched_mesh(InsertionTarget& target, const TriangleMesh& part,
                                     std::span<const std::vector<std::uint32_t>> boundary_loops, const Placement& placement);

/// The boundary loops of a mesh with boundary: its edges used by one triangle, directed as that
/// triangle orients them, chained into simple closed cycles (a walk through a vertex where loops
/// touch is split there). Loops of fewer than 3 vertices are dropped.
std::vector<std::vector<std::uint32_t>> boundary_loops(const TriangleMesh& mesh);

/// The round trip of an open part's representation (ClipFrame::stamp_error): `part` cut out of
/// `frame` (cut_part), `representation` inserted back in place, and the largest distance from an
/// input vertex to where it ended up (or, for one no longer in the result, to the nearest result
/// vertex), relative to L(F). \pre representation.kind is differential or stitched_mesh and was
/// built from this part of this frame.
float round_trip_error(const TriangleMesh& frame, const MeshPart& part, const ClipFrame& representation);

/// Inserts one clip frame of any kind. \param feature_length as above (ignored for meshes).
/// A stitched mesh, like a mesh, cannot fade: it is present at any weight > 0.
InsertionReport insert_clip_frame(InsertionTarget& target, const ClipFrame& frame, const Placement& placement,
                                  float weight = 1.0f);

/// Cuts a frame feature out of its frame (paper section 6, "cut"): a closed part's vertices and
/// triangles are deleted (the remaining vertices keep their order), a part with a boundary has its
/// free vertices moved to S' (smooth_interior), for either of its representations. Returns the new frame; the input is untouched, so it
/// stays recoverable.
TriangleMesh cut_part(const TriangleMesh& frame, const MeshPart& part, RepresentationKind kind);

} // namespace stsculpt
