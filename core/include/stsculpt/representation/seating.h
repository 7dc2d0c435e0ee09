#pragma once
/// \file seating.h
/// \brief Seating pasted geometry on the target surface: the relative mesh representation of an
///        open frame feature, and closed parts that touch or enter the surface (transfer, paper
///        sections 5.2 and 6: "seamless adaptation of the pasted fluid effect to the destination
///        surface").
///
/// A relative mesh (RepresentationKind::relative_mesh) is the part S of an open frame feature
/// (feature_part in representation.h: what it encloses filled, grown to where it stands) with,
/// per vertex, its point on the smoothed base S' (the paper's S', equation 6): the feature is kept
/// relative to its base rather than as absolute positions. Inserting it re-seats it on the target:
///  1. Each vertex, placed, keeps its height above the placed base S' under it, now above the
///     target surface Pi under it (both seen along the paste's up axis, the layer of Pi nearest to
///     the base): it moves along that axis by the difference between the two surfaces there. So
///     the feature follows the target's waves point by point, its boundary (on S') lies on the
///     target surface, and crowns, folds and overhangs keep their shape. A vertex beyond the
///     base's footprint (an overhang's lip) takes the target under its own base point instead.
///  2. The paste's weight scales each vertex's height above the target (fades: at weight 0 the
///     feature lies flat on it).
///  3. The seam: the target triangles whose projection overlaps the footprint (the region the
///     boundary loops enclose) are taken out, and the ring between the hole's border and the
///     feature's boundary is triangulated in the projection plane (polygon_triangulation.h:
///     constrained Delaunay), so no crack, no new boundary loop and no long strip is left, and
///     the target keeps its own resolution around the feature while the feature brings its own
///     inside the footprint. Where the ring folds over itself in projection (a choppy crest), it
///     is triangulated in its own plane, closed by a fan, or the piece's loop joined to it by a
///     strip; islands of the target it cannot go round are taken out too.
/// Put back in place on the frame it was cut from (cut_part), the target under every vertex is
/// S' itself, so the feature comes back exactly.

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

/// \brief Inserts a closed mesh (kind mesh), placed, merging it with the target surface where it
///        touches or enters it: its vertices below the surface (along the paste's up axis) and the
///        triangles using them are dropped, the rest is seated like a relative mesh (its new border
///        snapped onto the surface, the target taken out under it and the ring triangulated), so
///        the union shows no crack. A mesh wholly above the surface is appended as it is; one
///        wholly below it adds nothing; one whose new border cannot be joined to the surface
///        (it folds in projection) is appended whole.
void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement,
                 InsertionReport* report = nullptr);

} // namespace stsculpt
