#pragma once
/// \file insertion.h
/// \brief Inserting frame-feature representations into a target frame (paper section 5.2).
///
/// The differential representation (the stamp) follows the paper: Pi grown from the target vertex
/// n0 nearest to the placed stamp's centre over the vertices inside the box of size L(F) oriented
/// like the placed stamp (centred on the target surface at n0's height along the stamp's normal); Pi' = Pi smoothed with its border fixed (smooth_interior); each vertex of
/// Pi samples both textures at its projection onto the stamp plane, and the rotation taking the
/// stored normal of S' onto the normal of Pi' orients the displacement. The relative mesh and
/// closed meshes are seated on the target surface (seating.h); the stitched mesh of version 1.1
/// files is placed rigidly and zipped to the hole it cuts (stitching.cpp).

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "stsculpt/geometry/topology.h"
#include "stsculpt/representation/clip.h"

namespace stsculpt {

/// A similarity-like placement: world = rotation(scale * (x - pivot)) + pivot + translation, with
/// a non-uniform scale along the source axes. `up` is the direction, in source coordinates, that
/// the placed geometry stands along (the clip's Clip::up): seating projects along it, placed.
struct Placement {
    Vec3f pivot{};
    Vec3f translation{};
    Quat rotation{};
    Vec3f scale{1, 1, 1};
    Vec3f up{0, 0, 1};

    Vec3f apply(const Vec3f& x) const
    {
        const Vec3f d = x - pivot;
        return rotation.rotate({d.x * scale.x, d.y * scale.y, d.z * scale.z}) + pivot + translation;
    }
    /// A direction (no translation), scaled then rotated; not normalised.
    Vec3f apply_direction(const Vec3f& d) const { return rotation.rotate({d.x * scale.x, d.y * scale.y, d.z * scale.z}); }
    /// A normal: by the inverse transpose (rotation of the inversely scaled vector), normalised.
    Vec3f apply_normal(const Vec3f& n) const
    {
        return normalized(rotation.rotate({n.x / scale.x, n.y / scale.y, n.z / scale.z}));
    }
    /// The placed up direction, unit length.
    Vec3f placed_up() const { return apply_normal(up); }
    /// An odd number of negative scale factors mirrors the geometry (and flips its orientation).
    bool mirrors() const { return scale.x * scale.y * scale.z < 0; }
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
    std::size_t region_vertices = 0;  ///< |Pi|, or the target vertices under a seated or stitched piece
    std::size_t moved_vertices = 0;  ///< vertices whose position changed (appended ones included)
    float max_displacement = 0;
    // Pieces that change the topology (stitched, relative and merging meshes):
    std::size_t removed_vertices = 0;  ///< target vertices taken out under the piece
    std::size_t stitched_loops = 0;  ///< boundary loops of the piece joined to the target
    std::size_t open_loops = 0;  ///< boundary loops left open: nothing to join them to
    std::size_t capped_holes = 0;  ///< hole loops no loop of the piece matched, closed by a fan
    std::size_t seam_triangles = 0;  ///< triangles made between the piece's border and the target
};

/// Refines the target where a placed stamp lands if it is much coarser there than the stamp
/// (the 10th percentile of its edges inside the stamp's window, projected on the stamp's plane,
/// more than three times the scaled source's edge: two texels, the stamp's resolution rule, times
/// the placement's smallest scale): to that edge inside the window, graded back
/// to the target's own size around it (an edge may grow by half of its distance from the window;
/// geometry/refinement.h). New vertices are appended; the others keep their indices and positions.
/// Returns whether it refined. insert_differential does this first; a caller applying several
/// stamps against one base (overlapping pastes) does it for all of them before any.
bool refine_under_stamp(InsertionTarget& target, const DifferentialRepresentation& stamp, const Placement& placement,
                        float feature_length);

/// Inserts a differential representation, placed, with its displacement multiplied by `weight`
/// (fades), after refine_under_stamp. \param feature_length L(F) of the frame feature, before scaling.
/// \throw UsageError for a non-finite weight or an empty target.
InsertionReport insert_differential(InsertionTarget& target, const DifferentialRepresentation& stamp,
                                    const Placement& placement, float feature_length, float weight = 1.0f);

/// Inserts a stitched mesh representation (version 1.1 files): the part S, placed rigidly,
/// replaces the target region that its boundary loops enclose (found by a barrier of target edges
/// along the placed loops and a vote on which side S lies, else by projection), and each loop is
/// zipped to the loop of the hole nearest to it by a triangle strip (welded where it meets the
/// hole's vertices: cut and put back in place, the input comes back exactly); a hole loop no loop
/// matched is capped by a fan. Target vertices that stay keep their positions and order, S's are
/// appended; per-vertex attributes are dropped.
/// \pre every loop index < part.vertex_count(). \throw UsageError for an empty target.
InsertionReport insert_stitched_mesh(InsertionTarget& target, const TriangleMesh& part,
                                     std::span<const std::vector<std::uint32_t>> boundary_loops, const Placement& placement);

/// Inserts one clip frame of any kind (relative and closed meshes: seating.h). Stitched and closed
/// meshes cannot fade: they are present at any weight > 0. \param frame.bbox gives L(F) for stamps.
InsertionReport insert_clip_frame(InsertionTarget& target, const ClipFrame& frame, const Placement& placement,
                                  float weight = 1.0f);

} // namespace stsculpt
