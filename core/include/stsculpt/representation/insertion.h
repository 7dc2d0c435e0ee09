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

    /// Builds the index of `mesh`.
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

private:
    const Index& built_index() const;
    TriangleMesh mesh_;
    mutable std::shared_ptr<const Index> index_;  ///< null after append() until next needed
};

struct InsertionReport {
    std::size_t region_vertices = 0;  ///< |Pi|
    std::size_t moved_vertices = 0;  ///< vertices whose position changed
    float max_displacement = 0;
};

/// Inserts a differential representation, placed, with its displacement multiplied by `weight`
/// (fades). \param feature_length L(F) of the frame feature, before scaling.
/// \throw UsageError for a non-finite weight or an empty target.
InsertionReport insert_differential(InsertionTarget& target, const DifferentialRepresentation& stamp,
                                    const Placement& placement, float feature_length, float weight = 1.0f);

/// Inserts a mesh representation: M(F^t) copied into the target, placed (the paper's "trivially
/// inserted by copying"). Per-vertex attributes of the piece are dropped.
void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement);

/// Inserts one clip frame of either kind. \param feature_length as above (ignored for meshes).
InsertionReport insert_clip_frame(InsertionTarget& target, const ClipFrame& frame, const Placement& placement,
                                  float weight = 1.0f);

/// Cuts a frame feature out of its frame (paper section 6, "cut"): a closed part's vertices and
/// triangles are deleted (the remaining vertices keep their order), a part with a boundary has its
/// free vertices moved to S' (smooth_interior). Returns the new frame; the input is untouched, so it
/// stays recoverable.
TriangleMesh cut_part(const TriangleMesh& frame, const MeshPart& part, RepresentationKind kind);

} // namespace stsculpt
