#pragma once
/// \file openmesh_bridge.h
/// \brief Conversions between TriangleMesh and OpenMesh's halfedge triangle mesh.
///
/// OpenMesh serves as an independent reference (tests, benchmarks) and for algorithms that want a
/// halfedge structure. Its halfedge kernel cannot hold non-manifold ("complex") edges, which liquid
/// caches routinely contain, so to_openmesh() reports the faces it had to leave out.

#include <cstddef>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// OpenMesh's default triangle mesh (float positions).
using OpenMeshTriMesh = OpenMesh::TriMesh_ArrayKernelT<>;

/// Copies positions, triangles and a 3-component "normal" attribute (as vertex normals). Vertex i
/// becomes vertex handle i.
/// \pre validate(mesh) passes.
/// \post The result has mesh.vertex_count() vertices and mesh.face_count() - *faces_refused faces.
/// \param faces_refused when not null, receives the number of triangles OpenMesh refused (complex
///        edges or vertices; OpenMesh also prints a warning for each).
OpenMeshTriMesh to_openmesh(const TriangleMesh& mesh, std::size_t* faces_refused = nullptr);

/// Copies the non-deleted vertices and faces (renumbered densely in handle order) and, when the
/// mesh has vertex normals, a "normal" attribute.
/// \post validate(result) passes when every position is finite.
TriangleMesh from_openmesh(const OpenMeshTriMesh& mesh);

} // namespace stsculpt
