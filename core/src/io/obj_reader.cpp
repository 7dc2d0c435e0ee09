// Wavefront OBJ: `v` and `f` statements; groups, materials and smoothing groups are skipped, and
// texture coordinates are only counted (to range-check the faces' `vt` indices). Per-vertex
// normals survive only when the file indexes them per vertex.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io/format_codecs.h"
#include "io/mesh_assembler.h"
#include "io/text_scanner.h"

namespace stsculpt::io_detail {
namespace {

constexpr std::uint32_t no_normal = std::numeric_limits<std::uint32_t>::max();

bool is_keyword_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

/// A 1-based or negative (relative) OBJ index resolved to 0-based; forward references are allowed
/// for positive indices and checked once the whole file is read.
std::int64_t resolve_index(TextScanner& s, std::int64_t raw, std::size_t defined, std::size_t limit, const char* what)
{
    if (raw > 0) {
        if (static_cast<std::uint64_t>(raw) > limit)
            s.fail(std::string(what) + " " + std::to_string(raw) + " exceeds ReadOptions::max_elements");
        return raw - 1;
    }
    if (raw == 0) s.fail(std::string(what) + " 0 (OBJ indices start at 1)");
    const std::int64_t resolved = static_cast<std::int64_t>(defined) + raw;
    if (resolved < 0)
        s.fail("relative " + std::string(what) + " " + std::to_string(raw) + " reaches before the first of " +
               std::to_string(defined) + " defined");
    return resolved;
}

} // namespace

TriangleMesh read_obj(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    TextScanner s(bytes, source);
    const std::size_t limit = element_limit(options);
    std::vector<Vec3f>& positions = out.mesh.positions;

    std::vector<Vec3f> normals;
    std::vector<std::uint32_t> vertex_normal;  // per vertex, the vn it is given, while consistent
    bool normals_usable = true;

    std::vector<std::uint32_t> corners;
    std::size_t texcoord_count = 0;
    std::int64_t max_vertex = -1, max_normal = -1, max_texcoord = -1;
    std::uint64_t max_vertex_line = 0, max_normal_line = 0, max_texcoord_line = 0;

    while (s.next_line()) {
        s.skip_blanks();
        const char c = s.peek();
        if (c == 'v') {
            s.advance();
            const char d = s.peek();
            if (d == '\n') s.fail("a vertex needs 3 coordinates, this one has none");
            if (is_blank(d)) {
                if (positions.size() >= limit) s.fail("more than " + std::to_string(limit) + " vertices (ReadOptions::max_elements)");
                const float x = s.expect_float("x coordinate");
                const float y = s.expect_float("y coordinate");
                const float z = s.expect_float("z coordinate");
                positions.push_back({x, y, z});
                // OBJ allows a weight w after z, and common exporters (MeshLab, ZBrush) append a
                // colour r g b: both are read (checked, finite) and dropped. Other counts are not OBJ.
                int extra = 0;
                while (!s.at_line_end() && extra < 4) {
                    s.expect_float("vertex weight or colour component");
                    ++extra;
                }
                if (extra == 2 || extra > 3)
                    s.fail("a vertex has " + std::to_string(3 + extra) + (extra > 3 ? " or more" : "") +
                           " numbers: expected x y z, x y z w or x y z r g b");
                continue;
            }
            if (d == 't') {
                s.advance();
                // Texture coordinates are not kept, but counted: face corners must name existing ones.
                if (is_blank(s.peek()) || s.peek() == '\n') {
                    ++texcoord_count;
                    continue;
                }
            } else if (d == 'n') {
                s.advance();
                if (is_blank(s.peek())) {
                    if (normals.size() >= limit) s.fail("more than " + std::to_string(limit) + " normals (ReadOptions::max_elements)");
                    const float x = s.expect_float("normal x");
                    const float y = s.expect_float("normal y");
                    const float z = s.expect_float("normal z");
                    normals.push_back({x, y, z});
                    continue;
                }
            }
        } else if (c == 'f') {
            s.advance();
            if (is_blank(s.peek()) || s.peek() == '\n') {
                corners.clear();
                bool corner_without_normal = false;
                while (!s.at_line_end()) {
                    const std::int64_t v =
                        resolve_index(s, s.expect_integer("vertex index"), positions.size(), limit, "vertex index");
                    if (v > max_vertex) { max_vertex = v; max_vertex_line = s.line(); }
                    std::int64_t n = -1;
                    if (s.peek() == '/') {
                        s.advance();
                        if (s.peek() != '/') {
                            const std::int64_t t = resolve_index(s, s.expect_integer("texture coordinate index"), texcoord_count,
                                                                 limit, "texture coordinate index");
                            if (t > max_texcoord) { max_texcoord = t; max_texcoord_line = s.line(); }
                        }
                        if (s.peek() == '/') {
                            s.advance();
                            n = resolve_index(s, s.expect_integer("normal index"), normals.size(), limit, "normal index");
                            if (n > max_normal) { max_normal = n; max_normal_line = s.line(); }
                        }
                    }
                    const char after = s.peek();
                    if (!is_blank(after) && after != '\n' && after != '#') s.fail("malformed face corner at " + s.describe_here());
                    if (corners.size() >= limit) s.fail("a face with more than " + std::to_string(limit) + " corners");
                    corners.push_back(static_cast<std::uint32_t>(v));

                    if (n < 0) {
                        corner_without_normal = true;
                    } else if (normals_usable) {
                        // Only already-defined vertices may claim a normal: the table never grows
                        // beyond what the file has actually defined.
                        if (static_cast<std::size_t>(v) >= positions.size()) {
                            normals_usable = false;
                        } else {
                            if (vertex_normal.size() < positions.size()) vertex_normal.resize(positions.size(), no_normal);
                            std::uint32_t& slot = vertex_normal[static_cast<std::size_t>(v)];
                            if (slot == no_normal) slot = static_cast<std::uint32_t>(n);
                            else if (slot != static_cast<std::uint32_t>(n)) normals_usable = false;
                        }
                    }
                }
                if (corners.size() < 3)
                    s.fail("a face needs at least 3 corners, this one has " + std::to_string(corners.size()));
                if (corner_without_normal) normals_usable = false;
                out.add_polygon(corners, InputLocation::line(s.line()));
                continue;
            }
        } else if (c == '#' || c == '\n') {
            continue;
        }
        // Any other statement (vt, vp, g, o, s, usemtl, mtllib, l, p, curves...) carries nothing a
        // triangle mesh keeps; a line that is not a statement at all is not OBJ.
        s.skip_blanks();
        if (s.peek() != '\n' && !is_keyword_char(s.peek()))
            s.fail("unexpected " + s.describe_here() + " where an OBJ statement should start");
    }

    const InputLocation end = InputLocation::line(s.line());
    if (max_vertex >= static_cast<std::int64_t>(positions.size()))
        throw InputError(std::string(source), InputLocation::line(max_vertex_line),
                         "vertex index " + std::to_string(max_vertex + 1) + " is out of range: the file defines " +
                             std::to_string(positions.size()) + " vertices");
    if (max_normal >= static_cast<std::int64_t>(normals.size()))
        throw InputError(std::string(source), InputLocation::line(max_normal_line),
                         "normal index " + std::to_string(max_normal + 1) + " is out of range: the file defines " +
                             std::to_string(normals.size()) + " normals");
    if (max_texcoord >= static_cast<std::int64_t>(texcoord_count))
        throw InputError(std::string(source), InputLocation::line(max_texcoord_line),
                         "texture coordinate index " + std::to_string(max_texcoord + 1) +
                             " is out of range: the file defines " + std::to_string(texcoord_count) +
                             " texture coordinates");

    if (normals_usable && !normals.empty() && !vertex_normal.empty()) {
        VertexAttribute normal{"normal", 3, {}};
        normal.values.assign(positions.size() * 3, 0.0f);
        for (std::size_t v = 0; v < vertex_normal.size(); ++v) {
            if (vertex_normal[v] == no_normal) continue;
            const Vec3f& n = normals[vertex_normal[v]];
            normal.values[3 * v] = n.x;
            normal.values[3 * v + 1] = n.y;
            normal.values[3 * v + 2] = n.z;
        }
        out.mesh.attributes.push_back(std::move(normal));
    }
    return out.finish(end);
}

} // namespace stsculpt::io_detail
