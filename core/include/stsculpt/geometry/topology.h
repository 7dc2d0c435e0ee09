#pragma once
/// \file topology.h
/// \brief Vertex adjacency built from a face list, tolerant of non-manifold meshes.
///
/// The paper's neib(n) (appendix B, equation 9): the vertices sharing a face with n. Stored as
/// compressed rows (CSR) so that every algorithm walking one-rings (curvature, diffusion,
/// morphology, segmentation, insertion) shares one cache-friendly structure.

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// neighbors[offsets[v] .. offsets[v + 1]) are v's neighbours, unique, v excluded, in the order
/// of the first face that lists each (not sorted).
struct VertexAdjacency {
    std::vector<std::uint32_t> offsets;  ///< vertex_count + 1 entries
    std::vector<std::uint32_t> neighbors;

    std::size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    std::span<const std::uint32_t> neighbors_of(std::uint32_t v) const
    {
        return {neighbors.data() + offsets[v], neighbors.data() + offsets[v + 1]};
    }
};

/// faces[offsets[v] .. offsets[v + 1]) are the indices of the triangles incident to v.
struct VertexFaces {
    std::vector<std::uint32_t> offsets;
    std::vector<std::uint32_t> faces;

    std::span<const std::uint32_t> faces_of(std::uint32_t v) const
    {
        return {faces.data() + offsets[v], faces.data() + offsets[v + 1]};
    }
};

/// \pre the mesh's indices are in range (TriangleMesh invariant). O(V + F) time. vertex_adjacency
///      keeps a scratch of about 6 F + 2 V integers per calling thread between calls, so that a
///      sequence's frames reuse it instead of faulting in fresh pages for each.
VertexAdjacency vertex_adjacency(const TriangleMesh& mesh);
VertexFaces vertex_faces(const TriangleMesh& mesh);

/// A directed edge (from, to).
using DirectedEdge = std::pair<std::uint32_t, std::uint32_t>;

/// Chains directed edges into simple closed cycles: from each unused edge, the walk follows an
/// unused edge leaving the vertex it arrived at until it is back where it started; a walk through
/// a vertex it visits twice (where two loops touch) is split there. Cycles of fewer than 3
/// vertices are dropped; a walk that finds no edge to go on with (the edges do not all form
/// cycles) is kept as the open chain it walked.
std::vector<std::vector<std::uint32_t>> chain_loops(std::vector<DirectedEdge> edges);

/// The boundary loops of a mesh: its edges used by one triangle, directed as that triangle
/// orients them (the mesh lies to the left), chained by chain_loops.
std::vector<std::vector<std::uint32_t>> boundary_loops(const TriangleMesh& mesh);

} // namespace stsculpt
