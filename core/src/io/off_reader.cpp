// Geomview OFF with the optional ST / C / N header prefixes. One vertex and one face per line, as
// every writer in use emits them; per-vertex and per-face colours and texture coordinates are
// skipped, NOFF normals kept.

#include <cstdint>
#include <string>
#include <vector>

#include "io/format_codecs.h"
#include "io/mesh_assembler.h"
#include "io/text_scanner.h"

namespace stsculpt::io_detail {
namespace {

/// Moves to the next line holding anything but blanks and comments; false at the end.
bool next_content_line(TextScanner& s)
{
    while (s.next_line())
        if (!s.at_line_end('#')) return true;
    return false;
}

} // namespace

TriangleMesh read_off(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    TextScanner s(bytes, source);
    const std::size_t limit = element_limit(options);

    if (!next_content_line(s)) s.fail("empty file: expected an 'OFF' header");
    std::string_view keyword = s.word();
    bool has_normals = false;
    {
        std::string_view k = keyword;
        if (k.starts_with("ST")) k.remove_prefix(2);
        if (k.starts_with("C")) k.remove_prefix(1);
        if (k.starts_with("N")) { has_normals = true; k.remove_prefix(1); }
        if (k != "OFF")
            s.fail("not an OFF file: the header is " + printable_quote(keyword) + ", expected OFF, COFF, NOFF or STOFF");
    }
    // The counts may follow the keyword on the same line.
    if (s.at_line_end('#') && !next_content_line(s)) s.fail("truncated: expected the vertex and face counts");
    const std::int64_t nv = s.expect_whole_integer("vertex count");
    const std::int64_t nf = s.expect_whole_integer("face count");
    if (!s.at_line_end('#')) s.expect_whole_integer("edge count");
    if (nv < 0 || nf < 0) s.fail("negative vertex or face count");
    if (static_cast<std::uint64_t>(nv) > limit || static_cast<std::uint64_t>(nf) > limit)
        s.fail("the counts " + std::to_string(nv) + " and " + std::to_string(nf) + " exceed ReadOptions::max_elements (" +
               std::to_string(limit) + ")");
    const auto vertex_count = static_cast<std::size_t>(nv), face_count = static_cast<std::size_t>(nf);
    // A vertex line needs at least 6 bytes ("0 0 0\n"), a face line 8: bounds the reservations.
    if (vertex_count > s.bytes_after_line() / 6 || face_count > s.bytes_after_line() / 8 ||
        vertex_count * 6 + face_count * 8 > s.bytes_after_line())
        s.fail("truncated: the header claims " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
               " faces, more than the rest of the file can hold");

    out.mesh.positions.reserve(vertex_count);
    std::vector<float> normals;
    if (has_normals) normals.reserve(vertex_count * 3);
    for (std::size_t v = 0; v < vertex_count; ++v) {
        if (!next_content_line(s))
            s.fail("truncated: the header claims " + std::to_string(nv) + " vertices, the file ends after " + std::to_string(v));
        const float x = s.expect_float("x coordinate");
        const float y = s.expect_float("y coordinate");
        const float z = s.expect_float("z coordinate");
        out.mesh.positions.push_back({x, y, z});
        if (has_normals) {
            normals.push_back(s.expect_float("normal x"));
            normals.push_back(s.expect_float("normal y"));
            normals.push_back(s.expect_float("normal z"));
        }
    }

    out.mesh.triangles.reserve(face_count);
    std::vector<std::uint32_t> corners;
    for (std::size_t f = 0; f < face_count; ++f) {
        if (!next_content_line(s))
            s.fail("truncated: the header claims " + std::to_string(nf) + " faces, the file ends after " + std::to_string(f));
        const std::int64_t n = s.expect_whole_integer("corner count");
        if (n < 3) s.fail("face " + std::to_string(f) + " has " + std::to_string(n) + " corners, at least 3 needed");
        if (static_cast<std::uint64_t>(n) > limit) s.fail("a face with more than " + std::to_string(limit) + " corners");
        corners.clear();
        for (std::int64_t c = 0; c < n; ++c) {
            if (s.at_line_end('#'))
                s.fail("face " + std::to_string(f) + " claims " + std::to_string(n) + " corners, the line holds " + std::to_string(c));
            const std::int64_t idx = s.expect_whole_integer("vertex index");
            if (idx < 0 || static_cast<std::uint64_t>(idx) >= vertex_count)
                s.fail("face " + std::to_string(f) + " references vertex " + std::to_string(idx) + " but the file has " +
                       std::to_string(vertex_count) + " vertices");
            corners.push_back(static_cast<std::uint32_t>(idx));
        }
        out.add_polygon(corners, InputLocation::line(s.line()));
    }
    if (next_content_line(s)) s.fail("unexpected content after the last face: the counts disagree with the data");
    if (has_normals) out.mesh.attributes.push_back({"normal", 3, std::move(normals)});
    return out.finish(InputLocation::line(s.line()));
}

} // namespace stsculpt::io_detail
