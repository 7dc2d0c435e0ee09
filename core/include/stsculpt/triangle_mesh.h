#pragma once
/// \file triangle_mesh.h
/// \brief The compact indexed triangle mesh every frame is held in.
///
/// Why not OpenMesh's halfedge mesh: liquid caches are routinely non-manifold (OpenMesh refuses
/// "complex edges" and silently drops such faces) and a halfedge structure costs about three times
/// the raw float32/uint32 size per resident frame. Algorithms that need adjacency build it from the
/// face list (see topology.h); openmesh_bridge.h converts both ways where OpenMesh serves.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt {

using Triangle = std::array<std::uint32_t, 3>;

/// A named per-vertex attribute: `components` floats per vertex, vertex-major.
/// Examples: "normal" (3), "curvature" (1), "region" (1, 0 or 1), "feature" (1, id or -1).
struct VertexAttribute {
    std::string name;
    int components = 1;
    std::vector<float> values;

    std::size_t vertex_count() const { return components > 0 ? values.size() / static_cast<std::size_t>(components) : 0; }
};

/// Positions, triangles and per-vertex attributes.
/// \invariant every index in `triangles` is < positions.size(), and every attribute holds
///            positions.size() * components values (readers guarantee both; validate() checks them).
struct TriangleMesh {
    std::vector<Vec3f> positions;
    std::vector<Triangle> triangles;
    std::vector<VertexAttribute> attributes;

    std::size_t vertex_count() const { return positions.size(); }
    std::size_t face_count() const { return triangles.size(); }

    /// The attribute named `name`, or nullptr.
    const VertexAttribute* find_attribute(std::string_view name) const;
    VertexAttribute* find_attribute(std::string_view name);
    /// Adds or replaces the attribute with the same name.
    /// \throw UsageError when its size does not match vertex_count() * components.
    void set_attribute(VertexAttribute attribute);

    BoundingBox bounding_box() const;
    /// Heap bytes held (capacities, not sizes), for the frame store's memory budget.
    std::size_t memory_bytes() const;
    /// Bytes of the same data as raw float32/uint32 arrays (positions, triangles, attributes).
    std::size_t raw_bytes() const;
};

/// Checks the invariant above and that every position is finite.
/// \throw InputError naming `source` and the first offending vertex, face or attribute.
void validate(const TriangleMesh& mesh, std::string_view source);

} // namespace stsculpt
