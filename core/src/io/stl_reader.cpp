// STL, ascii and binary. STL stores three positions per facet; corners are welded by exact position
// so the result is an indexed mesh with shared vertices.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/byte_reader.h"
#include "io/format_codecs.h"
#include "io/mesh_assembler.h"
#include "io/text_scanner.h"

namespace stsculpt::io_detail {
namespace {

struct PositionKey {
    std::uint32_t x, y, z;
    bool operator==(const PositionKey&) const = default;
};

struct PositionKeyHash {
    std::size_t operator()(const PositionKey& k) const noexcept
    {
        std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
        h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ull;
        h ^= (h >> 31) + k.z * 0x94D049BB133111EBull;
        return static_cast<std::size_t>(h ^ (h >> 32));
    }
};

/// Merges corners with bitwise-equal coordinates (after folding -0 into +0, which compare equal).
class Welder {
public:
    Welder(MeshAssembler& out, std::size_t expected_corners) : out_(out) { index_.reserve(expected_corners / 4 + 16); }

    std::uint32_t add(Vec3f p)
    {
        const PositionKey key{bits(p.x), bits(p.y), bits(p.z)};
        auto [it, inserted] = index_.try_emplace(key, static_cast<std::uint32_t>(out_.mesh.positions.size()));
        if (inserted) out_.mesh.positions.push_back(p);
        else ++out_.report().duplicate_vertices_welded;
        return it->second;
    }

private:
    static std::uint32_t bits(float f)
    {
        if (f == 0.0f) f = 0.0f;
        std::uint32_t b;
        std::memcpy(&b, &f, 4);
        return b;
    }

    MeshAssembler& out_;
    std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> index_;
};

TriangleMesh read_binary_stl(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    ByteReader r(bytes, source);
    r.require(84, "the 80-byte header and the triangle count");
    r.skip(80, "header");
    const std::size_t n = r.read<std::uint32_t>("triangle count");
    if (n > element_limit(options))
        r.fail_at(80, "binary STL claims " + std::to_string(n) + " triangles, more than ReadOptions::max_elements");
    if (n > r.remaining() / 50 || r.remaining() != n * 50) {
        const std::string claim = "binary STL claims " + std::to_string(n) + " triangles (" +
                                  std::to_string(84 + 50 * static_cast<std::uint64_t>(n)) + " bytes), but the file has " +
                                  std::to_string(bytes.size()) + " bytes";
        if (r.remaining() > n * 50) r.fail_at(80, claim + ": the count disagrees with the data");
        r.fail_at(80, "truncated: " + claim + ": it ends inside triangle " + std::to_string(r.remaining() / 50));
    }
    Welder welder(out, 3 * n);
    out.mesh.triangles.reserve(n);
    for (std::size_t t = 0; t < n; ++t) {
        const std::byte* facet = r.here() + 12;  // the stored facet normal is recomputable, skip it
        std::uint32_t corner[3];
        for (int c = 0; c < 3; ++c) {
            const Vec3f p{load<float>(facet + 12 * c, false), load<float>(facet + 12 * c + 4, false),
                          load<float>(facet + 12 * c + 8, false)};
            if (!is_finite(p))
                r.fail_at(r.offset() + 12 + 12 * static_cast<std::size_t>(c),
                          "triangle " + std::to_string(t) + " has a non-finite coordinate");
            corner[c] = welder.add(p);
        }
        out.add_triangle(corner[0], corner[1], corner[2], InputLocation::byte(r.offset()));
        r.skip(50, "triangle");
    }
    return out.finish(InputLocation::byte(r.offset()));
}

TriangleMesh read_ascii_stl(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    TextScanner s(bytes, source);
    const std::size_t limit = element_limit(options);
    // "vertex x y z" takes at least 14 bytes: bounds the welding table.
    Welder welder(out, std::min<std::size_t>(bytes.size() / 14, limit));
    std::vector<std::uint32_t> corners;
    enum class State { outside_solid, in_solid, in_facet, in_loop, after_loop } state = State::outside_solid;
    bool saw_solid = false;

    while (s.next_line()) {
        const std::string_view key = s.word();
        if (key.empty()) continue;
        switch (state) {
        case State::outside_solid:
            if (key != "solid") s.fail("expected 'solid', found " + printable_quote(key));
            saw_solid = true;
            state = State::in_solid;
            continue;  // the solid's name is free text
        case State::in_solid:
            if (key == "endsolid") { state = State::outside_solid; continue; }
            if (key != "facet") s.fail("expected 'facet' or 'endsolid', found " + printable_quote(key));
            state = State::in_facet;
            continue;  // the facet normal is recomputable; it is not even checked to be a number
        case State::in_facet:
            if (key != "outer" || s.word() != "loop") s.fail("expected 'outer loop'");
            corners.clear();
            state = State::in_loop;
            break;
        case State::in_loop:
            if (key == "endloop") {
                if (corners.size() < 3) s.fail("a facet needs 3 vertices, this one has " + std::to_string(corners.size()));
                out.add_polygon(corners, InputLocation::line(s.line()));
                state = State::after_loop;
                break;
            }
            if (key != "vertex") s.fail("expected 'vertex' or 'endloop', found " + printable_quote(key));
            {
                const float x = s.expect_float("x coordinate");
                const float y = s.expect_float("y coordinate");
                const float z = s.expect_float("z coordinate");
                if (corners.size() >= limit || out.mesh.positions.size() >= limit)
                    s.fail("more than " + std::to_string(limit) + " vertices (ReadOptions::max_elements)");
                corners.push_back(welder.add({x, y, z}));
            }
            break;
        case State::after_loop:
            if (key != "endfacet") s.fail("expected 'endfacet', found " + printable_quote(key));
            state = State::in_solid;
            break;
        }
        if (!s.at_line_end('\0')) s.fail("unexpected " + s.describe_here() + " at the end of the line");
    }
    if (!saw_solid) s.fail("empty file: expected 'solid'");
    if (state != State::outside_solid && state != State::in_solid)
        s.fail("truncated: the file ends inside a facet");
    if (state == State::in_solid) s.fail("truncated: the file ends without 'endsolid'");
    return out.finish(InputLocation::line(s.line()));
}

} // namespace

TriangleMesh read_stl(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    // "solid" opens many binary headers too; only the size rule identifies binary reliably.
    if (bytes.size() >= 84) {
        const auto n = load<std::uint32_t>(bytes.data() + 80, false);
        if (bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n)) return read_binary_stl(bytes, source, options, report);
    }
    std::size_t i = 0;
    while (i < bytes.size() && (is_blank(static_cast<char>(bytes[i])) || bytes[i] == std::byte{'\n'})) ++i;
    const std::string_view head(reinterpret_cast<const char*>(bytes.data()) + i, std::min<std::size_t>(bytes.size() - i, 5));
    if (head == "solid") return read_ascii_stl(bytes, source, options, report);
    if (bytes.size() >= 84) return read_binary_stl(bytes, source, options, report);  // reports the size mismatch
    throw InputError(std::string(source), InputLocation::byte(0),
                     "not an STL file: too short for binary STL (" + std::to_string(bytes.size()) +
                         " bytes, 84 needed) and no 'solid' keyword");
}

} // namespace stsculpt::io_detail
