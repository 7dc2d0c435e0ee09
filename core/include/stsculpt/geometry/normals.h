#pragma once
/// \file normals.h
/// \brief Area-weighted vertex normals: the paper's norm(n, M^t) (section 4.1, equation 1).

#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// \brief Unit vertex normals, each the normalised sum of the unnormalised normals
///        cross(b - a, c - a) of the triangles (a, b, c) incident to the vertex.
///
/// Weighting by area (the cross product's length is twice the triangle's area) lets large faces
/// dominate the small slivers that marching-cubes output is full of, and costs no trigonometry.
/// For a consistently oriented mesh whose triangles run counter-clockwise seen from outside, the
/// normals point outward.
///
/// \pre the mesh's indices are in range (TriangleMesh invariant).
/// \post result.size() == mesh.vertex_count(); every entry is finite and has length 1 or 0. It is
///       the zero vector for an isolated vertex, for a vertex whose incident triangles all have
///       zero area, and where the incident normals cancel exactly (two faces glued back to back).
///       O(V + F) time, one pass over the triangle list.
std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh);

/// \brief The same as vertex_normals(mesh), written into `normals` (resized), so that a caller
///        processing a sequence frame after frame can reuse one buffer.
void vertex_normals(const TriangleMesh& mesh, std::vector<Vec3f>& normals);

} // namespace stsculpt
