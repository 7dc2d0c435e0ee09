#pragma once
/// \file seating.h
/// \brief Seating pasted geometry on the target surface: the relative mesh representation of an
///        open frame feature, and closed parts that touch or enter the surface (transfer, paper
///        sections 5.2 and 6: "seamless adaptation of the pasted fluid effect to the destination
///        surface").
///
/// A relative mesh (RepresentationKind::relative_mesh) is the part S of an open frame feature
/// (inner holes filled, feature_part in representation.h) with, per vertex, its position on the
/// smoothed base S' (the paper's S', equation 6): the feature is stored as offsets d = S - S' from
/// its base rather than as absolute positions. Inserting it re-seats it on the target:
///  1. Each base point, placed, is projected along the paste's up axis onto the target surface Pi
///     (the layer nearest to the placed base; linear interpolation inside the target triangle it
///     meets), so S' is replaced by the target surface under it: the feature follows the target's
///     waves point by point and its boundary, where d = 0, lies on the target surface.
///  2. The offsets are placed (scaled and rotated with the paste) and turned by the rotation taking
///     the source's footprint normal onto the target's (each the area-weighted mean normal of the
///     surface triangles inside the footprint, the source's measured on its own frame at copy
///     time), then multiplied by the paste's weight (fades: at weight 0 the feature lies flat on
///     the target).
///  3. The seam: the target triangles whose projection overlaps the footprint (the region the
///     boundary loops enclose) are taken out, and the ring between the hole's border and the
///     feature's boundary is triangulated in the projection plane (polygon_triangulation.h:
///     constrained Delaunay), so no crack, no new boundary loop and no long strip is left, and
///     the target keeps its own resolution around the feature while the feature brings its own
///     inside the footprint.
/// Put back in place on the frame it was cut from (cut_part), every base point meets the S' vertex
/// it came from and both footprint normals are the same, so the feature comes back exactly.

#include "stsculpt/representation/insertion.h"

namespace stsculpt {

/// \brief Inserts a relative mesh frame (kind relative_mesh), placed, its offsets times `weight`.
/// \pre frame.kind == relative_mesh: frame.mesh is S with frame.base_positions (one per vertex) and
///      frame.boundary_loops (S on their left).
/// \post target vertices that stay keep their positions and order, S's vertices are appended;
///       per-vertex attributes are dropped. Where the projection finds no target surface, a vertex
///       keeps its placed base point. Where the ring cannot be triangulated (the footprint reaches
///       past the target's border, a target that folds over itself in projection), the loops are
///       joined to the hole by a strip instead, counted in report.open_loops when even that fails.
/// \throw UsageError for a non-finite weight or an empty target.
InsertionReport insert_relative_mesh(InsertionTarget& target, const ClipFrame& frame, const Placement& placement,
                                     float weight = 1.0f);

/// \brief The target's footprint normal for a relative mesh frame placed so (step 2 above); the
///        placement's up axis when no target triangle lies inside the footprint. At copy time, on
///        the source frame with the feature cut, it gives ClipFrame::base_normal.
/// \pre as insert_relative_mesh (base_normal is not read).
Vec3f footprint_normal(const InsertionTarget& target, const ClipFrame& frame, const Placement& placement);

/// \brief Inserts a closed mesh (kind mesh), placed, merging it with the target surface where it
///        touches or enters it: its vertices below the surface (along the paste's up axis) and the
///        triangles using them are dropped, the rest is seated like a relative mesh (its new border
///        snapped onto the surface, the target taken out under it and the ring triangulated), so
///        the union shows no crack. A mesh wholly above the surface is appended as it is; one
///        wholly below it adds nothing.
void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement,
                 InsertionReport* report = nullptr);

} // namespace stsculpt
