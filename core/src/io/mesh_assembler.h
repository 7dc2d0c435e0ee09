#pragma once
// The part every reader shares once it has indices: fan triangulation, dropping faces with a
// repeated corner, the report, and the final checks (non-empty, capacities trimmed).

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt::io_detail {

/// The largest element count a reader accepts: the caller's limit, and never more than 32-bit
/// indices can address.
inline std::size_t element_limit(const ReadOptions& options)
{
    return std::min<std::size_t>(options.max_elements, std::numeric_limits<std::uint32_t>::max());
}

class MeshAssembler {
public:
    MeshAssembler(std::string_view source, const ReadOptions& options, ReadReport* report)
        : source_(source), limit_(element_limit(options)), report_(report ? report : &local_report_)
    {
        *report_ = {};
    }

    TriangleMesh mesh;

    /// Appends a triangle unless two corners coincide. Indices must have been range-checked.
    void add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, InputLocation where)
    {
        if (a == b || b == c || a == c) {
            ++report_->degenerate_faces_dropped;
            return;
        }
        if (mesh.triangles.size() >= limit_) too_many_faces(where);
        mesh.triangles.push_back({a, b, c});
    }

    /// Fan-triangulates a polygon of at least three range-checked corners; each fan triangle with a
    /// repeated corner is dropped on its own, so a quad with one doubled corner keeps its triangle.
    void add_polygon(std::span<const std::uint32_t> corners, InputLocation where)
    {
        if (corners.size() > 3) ++report_->polygons_triangulated;
        for (std::size_t i = 1; i + 1 < corners.size(); ++i) add_triangle(corners[0], corners[i], corners[i + 1], where);
    }

    ReadReport& report() { return *report_; }

    /// How many more triangles the limit allows.
    std::size_t face_room() const { return limit_ - std::min(limit_, mesh.triangles.size()); }

    /// Checks the mesh is not empty and trims capacities so a resident frame costs its raw size.
    TriangleMesh finish(InputLocation where)
    {
        if (mesh.positions.empty()) throw InputError(std::string(source_), where, "the mesh has no vertices");
        if (mesh.triangles.empty())
            throw InputError(std::string(source_), where,
                             report_->degenerate_faces_dropped > 0
                                 ? "the mesh has no faces (every face repeats a vertex index)"
                                 : "the mesh has no faces");
        mesh.positions.shrink_to_fit();
        mesh.triangles.shrink_to_fit();
        for (auto& a : mesh.attributes) a.values.shrink_to_fit();
        mesh.attributes.shrink_to_fit();
        return std::move(mesh);
    }

private:
    [[noreturn]] void too_many_faces(InputLocation where) const
    {
        throw InputError(std::string(source_), where,
                         "more than " + std::to_string(limit_) + " triangles (ReadOptions::max_elements)");
    }

    std::string_view source_;
    std::size_t limit_;
    ReadReport local_report_;
    ReadReport* report_;
};

} // namespace stsculpt::io_detail
