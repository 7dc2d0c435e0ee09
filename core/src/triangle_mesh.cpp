#include "stsculpt/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt {

InputError::InputError(std::string source, InputLocation location, std::string problem)
    : Error([&] {
          std::string m = source + ": ";
          if (location.kind == InputLocation::Kind::line)
              m += "line " + std::to_string(location.value) + ": ";
          else if (location.kind == InputLocation::Kind::byte_offset)
              m += "byte " + std::to_string(location.value) + ": ";
          return m + problem;
      }()),
      source_(std::move(source)), location_(location), problem_(std::move(problem))
{
}

std::string format_number(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

const VertexAttribute* TriangleMesh::find_attribute(std::string_view name) const
{
    for (const auto& a : attributes)
        if (a.name == name) return &a;
    return nullptr;
}

VertexAttribute* TriangleMesh::find_attribute(std::string_view name)
{
    for (auto& a : attributes)
        if (a.name == name) return &a;
    return nullptr;
}

void TriangleMesh::set_attribute(VertexAttribute attribute)
{
    if (attribute.components <= 0 ||
        attribute.values.size() != positions.size() * static_cast<std::size_t>(attribute.components))
        throw UsageError("attribute '" + attribute.name + "' has " + std::to_string(attribute.values.size()) +
                         " values, expected " + std::to_string(positions.size()) + " x " +
                         std::to_string(attribute.components));
    if (VertexAttribute* existing = find_attribute(attribute.name))
        *existing = std::move(attribute);
    else
        attributes.push_back(std::move(attribute));
}

BoundingBox TriangleMesh::bounding_box() const
{
    BoundingBox box;
    for (const Vec3f& p : positions) box.add(p);
    return box;
}

std::size_t TriangleMesh::memory_bytes() const
{
    std::size_t bytes = sizeof(*this) + positions.capacity() * sizeof(Vec3f) + triangles.capacity() * sizeof(Triangle) +
                        attributes.capacity() * sizeof(VertexAttribute);
    for (const auto& a : attributes) bytes += a.values.capacity() * sizeof(float) + a.name.capacity();
    return bytes;
}

std::size_t TriangleMesh::raw_bytes() const
{
    std::size_t bytes = positions.size() * 12 + triangles.size() * 12;
    for (const auto& a : attributes) bytes += a.values.size() * 4;
    return bytes;
}

void validate(const TriangleMesh& mesh, std::string_view source)
{
    const std::string src(source);
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
        if (!is_finite(mesh.positions[v]))
            throw InputError(src, {}, "vertex " + std::to_string(v) + " has a non-finite coordinate");
    const std::size_t n = mesh.positions.size();
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        for (std::uint32_t i : mesh.triangles[f])
            if (i >= n)
                throw InputError(src, {}, "face " + std::to_string(f) + " references vertex " + std::to_string(i) +
                                              " but the mesh has " + std::to_string(n) + " vertices");
    for (const auto& a : mesh.attributes)
        if (a.components <= 0 || a.values.size() != n * static_cast<std::size_t>(a.components))
            throw InputError(src, {}, "attribute '" + a.name + "' does not have one value per vertex");
}

} // namespace stsculpt
