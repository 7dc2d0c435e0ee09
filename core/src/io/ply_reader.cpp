// Stanford PLY, ascii and binary in either byte order. Vertex properties other than x, y, z become
// attributes; faces come from the list property `vertex_indices` (or `vertex_index`); every other
// element is skipped, list properties included.

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "io/byte_reader.h"
#include "io/format_codecs.h"
#include "io/mesh_assembler.h"
#include "io/text_scanner.h"

namespace stsculpt::io_detail {
namespace {

enum class Scalar { i8, u8, i16, u16, i32, u32, f32, f64 };

std::optional<Scalar> parse_scalar(std::string_view t)
{
    if (t == "char" || t == "int8") return Scalar::i8;
    if (t == "uchar" || t == "uint8") return Scalar::u8;
    if (t == "short" || t == "int16") return Scalar::i16;
    if (t == "ushort" || t == "uint16") return Scalar::u16;
    if (t == "int" || t == "int32") return Scalar::i32;
    if (t == "uint" || t == "uint32") return Scalar::u32;
    if (t == "float" || t == "float32") return Scalar::f32;
    if (t == "double" || t == "float64") return Scalar::f64;
    return std::nullopt;
}

std::size_t scalar_size(Scalar s)
{
    switch (s) {
    case Scalar::i8: case Scalar::u8: return 1;
    case Scalar::i16: case Scalar::u16: return 2;
    case Scalar::i32: case Scalar::u32: case Scalar::f32: return 4;
    case Scalar::f64: return 8;
    }
    return 0;
}

bool is_integer(Scalar s) { return s != Scalar::f32 && s != Scalar::f64; }

double load_scalar(const std::byte* p, Scalar s, bool big)
{
    switch (s) {
    case Scalar::i8: return static_cast<double>(static_cast<std::int8_t>(p[0]));
    case Scalar::u8: return static_cast<double>(static_cast<std::uint8_t>(p[0]));
    case Scalar::i16: return load<std::int16_t>(p, big);
    case Scalar::u16: return load<std::uint16_t>(p, big);
    case Scalar::i32: return load<std::int32_t>(p, big);
    case Scalar::u32: return load<std::uint32_t>(p, big);
    case Scalar::f32: return load<float>(p, big);
    case Scalar::f64: return load<double>(p, big);
    }
    return 0;
}

std::int64_t load_integer(const std::byte* p, Scalar s, bool big)
{
    switch (s) {
    case Scalar::i8: return static_cast<std::int8_t>(p[0]);
    case Scalar::u8: return static_cast<std::uint8_t>(p[0]);
    case Scalar::i16: return load<std::int16_t>(p, big);
    case Scalar::u16: return load<std::uint16_t>(p, big);
    case Scalar::i32: return load<std::int32_t>(p, big);
    case Scalar::u32: return load<std::uint32_t>(p, big);
    default: return 0;  // the header check admits integer types only here
    }
}

struct Property {
    std::string name;
    std::string label;  // the name quoted for messages: names come from the file
    Scalar type = Scalar::f32;  // the value type (of the items, for a list)
    bool is_list = false;
    Scalar count_type = Scalar::u8;
};

struct Element {
    std::string name;
    std::string label;  // the name quoted for messages
    std::size_t count = 0;
    std::vector<Property> properties;
    std::uint64_t line = 0;

    /// Bytes of one item in binary when it has no list (and the least it can take otherwise).
    std::size_t min_item_bytes() const
    {
        std::size_t n = 0;
        for (const auto& p : properties) n += p.is_list ? scalar_size(p.count_type) : scalar_size(p.type);
        return n;
    }
    bool has_list() const
    {
        for (const auto& p : properties)
            if (p.is_list) return true;
        return false;
    }
};

enum class Encoding { ascii, little, big };

struct Header {
    Encoding encoding = Encoding::ascii;
    std::vector<Element> elements;
};

Header parse_header(TextScanner& s, std::size_t limit)
{
    if (!s.next_line() || s.word() != "ply" || !s.at_line_end('\0')) s.fail("not a PLY file (the first line must be 'ply')");
    Header h;
    bool have_format = false;
    for (;;) {
        if (!s.next_line()) s.fail("truncated header: no 'end_header' line");
        // A header line cut short would otherwise be reported as whatever its prefix spells.
        if (!s.line_is_complete()) s.fail("truncated header: the file ends inside a header line");
        const std::string_view key = s.word();
        if (key.empty() || key == "comment" || key == "obj_info") continue;
        if (key == "end_header") break;
        if (key == "format") {
            const std::string_view f = s.word();
            if (f == "ascii") h.encoding = Encoding::ascii;
            else if (f == "binary_little_endian") h.encoding = Encoding::little;
            else if (f == "binary_big_endian") h.encoding = Encoding::big;
            else s.fail("unknown PLY format " + printable_quote(f));
            have_format = true;
        } else if (key == "element") {
            Element e;
            e.name = std::string(s.word());
            if (e.name.empty()) s.fail("an element needs a name");
            e.label = printable_quote(e.name);
            const std::string_view count = s.word();
            std::uint64_t n = 0;
            auto [ptr, ec] = std::from_chars(count.data(), count.data() + count.size(), n);
            if (ec != std::errc{} || ptr != count.data() + count.size())
                s.fail("element " + e.label + " has a malformed count " + printable_quote(count));
            if (n > limit)
                s.fail("element " + e.label + " claims " + std::to_string(n) + " items, more than " +
                       std::to_string(limit) + " (ReadOptions::max_elements)");
            e.count = static_cast<std::size_t>(n);
            e.line = s.line();
            for (const auto& other : h.elements)
                if (other.name == e.name) s.fail("element " + e.label + " is declared twice");
            h.elements.push_back(std::move(e));
        } else if (key == "property") {
            if (h.elements.empty()) s.fail("a property before any element");
            Property p;
            std::string_view type = s.word();
            if (type == "list") {
                p.is_list = true;
                const std::string_view ct = s.word();
                const auto c = parse_scalar(ct);
                if (!c || !is_integer(*c)) s.fail("a list count must have an integer type, not " + printable_quote(ct));
                p.count_type = *c;
                type = s.word();
            }
            const auto t = parse_scalar(type);
            if (!t) s.fail("unknown property type " + printable_quote(type));
            p.type = *t;
            p.name = std::string(s.word());
            if (p.name.empty()) s.fail("a property needs a name");
            p.label = printable_quote(p.name);
            for (const auto& other : h.elements.back().properties)
                if (other.name == p.name) s.fail("property " + p.label + " is declared twice");
            h.elements.back().properties.push_back(std::move(p));
        } else {
            s.fail("unexpected header line starting with " + printable_quote(key));
        }
    }
    if (!have_format) s.fail("the header has no 'format' line");
    return h;
}

/// Where each vertex property goes: a float slot (position or attribute component) or nowhere.
struct VertexSlot {
    float* base = nullptr;
    std::size_t stride = 0;
};

/// Builds the mesh's positions and attributes for `e` and returns one slot per property.
/// Properties named `<base>_0` .. `<base>_{k-1}` in a row (k >= 2) become one k-component attribute,
/// the inverse of how encode_mesh writes multi-component attributes.
[[noreturn]] void element_fail(std::string_view source, const Element& e, std::string problem)
{
    throw InputError(std::string(source), InputLocation::line(e.line), std::move(problem));
}

std::vector<VertexSlot> plan_vertex_slots(const Element& e, TriangleMesh& mesh, std::string_view source)
{
    auto fail = [&](std::string problem) { element_fail(source, e, std::move(problem)); };
    const auto& props = e.properties;
    auto index_of = [&](std::string_view name) -> int {
        for (std::size_t i = 0; i < props.size(); ++i)
            if (props[i].name == name) return static_cast<int>(i);
        return -1;
    };
    const int px = index_of("x"), py = index_of("y"), pz = index_of("z");
    if (px < 0 || py < 0 || pz < 0) fail("the vertex element lacks one of the properties x, y, z");
    const int nx = index_of("nx"), ny = index_of("ny"), nz = index_of("nz");
    const bool has_normal = nx >= 0 && ny >= 0 && nz >= 0 && !props[nx].is_list && !props[ny].is_list && !props[nz].is_list;

    mesh.positions.resize(e.count);
    // (property index, attribute index, component) for every attribute component.
    struct Route { std::size_t prop, attribute; int component; };
    std::vector<Route> routes;
    auto add_attribute = [&](std::string name, int components) {
        for (const auto& a : mesh.attributes)
            if (a.name == name) fail("vertex attribute " + printable_quote(name) + " appears twice");
        mesh.attributes.push_back({std::move(name), components, {}});
        return mesh.attributes.size() - 1;
    };
    if (has_normal) {
        const std::size_t a = add_attribute("normal", 3);
        routes.push_back({static_cast<std::size_t>(nx), a, 0});
        routes.push_back({static_cast<std::size_t>(ny), a, 1});
        routes.push_back({static_cast<std::size_t>(nz), a, 2});
    }
    for (std::size_t i = 0; i < props.size();) {
        const auto& p = props[i];
        const bool taken = static_cast<int>(i) == px || static_cast<int>(i) == py || static_cast<int>(i) == pz ||
                           (has_normal && (static_cast<int>(i) == nx || static_cast<int>(i) == ny || static_cast<int>(i) == nz));
        if (p.is_list) {
            if (taken) fail("vertex property " + p.label + " must be a scalar, not a list");
            ++i;
            continue;
        }
        if (taken) { ++i; continue; }
        if (has_normal && (p.name == "normal" || p.name == "normal_0")) fail("vertex property " + p.label + " clashes with nx, ny, nz");
        std::size_t run = 0;
        if (p.name.size() > 2 && p.name.ends_with("_0")) {
            const std::string base = p.name.substr(0, p.name.size() - 2);
            while (i + run < props.size() && !props[i + run].is_list && props[i + run].name == base + "_" + std::to_string(run))
                ++run;
            if (run >= 2) {
                const std::size_t a = add_attribute(base, static_cast<int>(run));
                for (std::size_t k = 0; k < run; ++k) routes.push_back({i + k, a, static_cast<int>(k)});
                i += run;
                continue;
            }
        }
        routes.push_back({i, add_attribute(p.name, 1), 0});
        ++i;
    }
    for (auto& a : mesh.attributes) a.values.resize(e.count * static_cast<std::size_t>(a.components));

    std::vector<VertexSlot> slots(props.size());
    if (e.count == 0) return slots;  // nothing to fill, and no storage to point into
    float* xyz = &mesh.positions.front().x;
    slots[px] = {xyz, 3};
    slots[py] = {xyz + 1, 3};
    slots[pz] = {xyz + 2, 3};
    for (const Route& r : routes) {
        VertexAttribute& a = mesh.attributes[r.attribute];
        slots[r.prop] = {a.values.data() + r.component, static_cast<std::size_t>(a.components)};
    }
    return slots;
}

int face_list_index(const Element& e, std::string_view source)
{
    auto fail = [&](std::string problem) { element_fail(source, e, std::move(problem)); };
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const auto& p = e.properties[i];
        if (p.name == "vertex_indices" || p.name == "vertex_index") {
            if (!p.is_list) fail("face property " + p.label + " must be a list");
            if (!is_integer(p.type)) fail("face property " + p.label + " must have an integer index type");
            return static_cast<int>(i);
        }
    }
    element_fail(source, e, "the face element has no list property 'vertex_indices' or 'vertex_index'");
}

// ---------------------------------------------------------------------------------------------
// Binary body

class BinaryBody {
public:
    BinaryBody(Bytes data, std::size_t header_bytes, std::string_view source, bool big, std::size_t limit,
               MeshAssembler& out)
        : r_(data, source, header_bytes), source_(source), big_(big), limit_(limit), out_(out)
    {
    }

    void read(const Header& h)
    {
        std::size_t vertex_count = 0;
        for (const auto& e : h.elements)
            if (e.name == "vertex") vertex_count = e.count;
        for (const Element& e : h.elements) {
            check_fits(e);
            if (e.name == "vertex") read_vertices(e);
            else if (e.name == "face") read_faces(e, vertex_count);
            else skip_items(e);
        }
        if (r_.remaining() != 0)
            r_.fail(std::to_string(r_.remaining()) + " bytes after the last element: the counts disagree with the data");
    }

    std::size_t offset() const { return r_.offset(); }

private:
    void check_fits(const Element& e)
    {
        const std::size_t least = e.min_item_bytes();
        if (least > 0 && e.count > r_.remaining() / least)
            r_.fail("truncated: element " + e.label + " claims " + std::to_string(e.count) + " items of at least " +
                    std::to_string(least) + " bytes, only " + std::to_string(r_.remaining()) + " bytes remain");
    }

    std::size_t list_count(const Property& p)
    {
        const std::size_t at = r_.offset();
        const std::size_t size = scalar_size(p.count_type);
        r_.require(size, p.label);
        const std::int64_t n = load_integer(r_.here(), p.count_type, big_);
        r_.skip(size, p.label);
        if (n < 0) r_.fail_at(at, "negative list count " + std::to_string(n) + " in property " + p.label);
        if (static_cast<std::uint64_t>(n) > limit_)
            r_.fail_at(at, "list of " + std::to_string(n) + " items exceeds ReadOptions::max_elements");
        return static_cast<std::size_t>(n);
    }

    void skip_property(const Property& p)
    {
        if (!p.is_list) {
            r_.skip(scalar_size(p.type), p.label);
            return;
        }
        const std::size_t at = r_.offset();
        const std::size_t n = list_count(p);
        if (n > r_.remaining() / scalar_size(p.type))
            r_.fail_at(at, "truncated: list " + p.label + " claims " + std::to_string(n) + " items, only " +
                               std::to_string(r_.remaining()) + " bytes remain");
        r_.skip(n * scalar_size(p.type), p.label);
    }

    void skip_items(const Element& e)
    {
        if (!e.has_list()) {
            r_.skip(e.count * e.min_item_bytes(), e.label);  // check_fits bounded the product
            return;
        }
        for (std::size_t i = 0; i < e.count; ++i)
            for (const auto& p : e.properties) skip_property(p);
    }

    void read_vertices(const Element& e)
    {
        const std::vector<VertexSlot> slots = plan_vertex_slots(e, out_.mesh, source_);
        const std::size_t first = r_.offset();
        if (!e.has_list()) {
            // Fixed-size items: check_fits proved the whole element is present.
            struct Field { std::size_t offset; Scalar type; VertexSlot slot; };
            std::vector<Field> fields;
            std::size_t offset = 0;
            for (std::size_t i = 0; i < e.properties.size(); ++i) {
                if (slots[i].base) fields.push_back({offset, e.properties[i].type, slots[i]});
                offset += scalar_size(e.properties[i].type);
            }
            const std::byte* item = r_.here();
            const bool floats_in_host_order = big_ == (std::endian::native == std::endian::big) &&
                std::all_of(fields.begin(), fields.end(), [](const Field& f) { return f.type == Scalar::f32; });
            if (floats_in_host_order) {
                // The usual case, float32 properties in the host's byte order: copied, not converted.
                for (std::size_t v = 0; v < e.count; ++v, item += offset)
                    for (const Field& f : fields) std::memcpy(f.slot.base + v * f.slot.stride, item + f.offset, sizeof(float));
            } else {
                for (std::size_t v = 0; v < e.count; ++v, item += offset)
                    for (const Field& f : fields)
                        f.slot.base[v * f.slot.stride] = static_cast<float>(load_scalar(item + f.offset, f.type, big_));
            }
            r_.skip(e.count * offset, e.label);
        } else {
            for (std::size_t v = 0; v < e.count; ++v)
                for (std::size_t i = 0; i < e.properties.size(); ++i) {
                    const Property& p = e.properties[i];
                    if (p.is_list || !slots[i].base) {
                        skip_property(p);
                        continue;
                    }
                    r_.require(scalar_size(p.type), p.label);
                    slots[i].base[v * slots[i].stride] = static_cast<float>(load_scalar(r_.here(), p.type, big_));
                    r_.skip(scalar_size(p.type), p.label);
                }
        }
        const std::size_t stride = e.has_list() ? 0 : e.min_item_bytes();
        for (std::size_t v = 0; v < e.count; ++v)
            if (!is_finite(out_.mesh.positions[v]))
                // Offsets of variable-size items are not kept: the element's start is reported then.
                r_.fail_at(first + v * stride, "vertex " + std::to_string(v) + " has a non-finite coordinate");
        // Attributes too, as the ascii reader (and every other reader) refuses NaN and infinities.
        for (const VertexAttribute& a : out_.mesh.attributes)
            for (std::size_t i = 0; i < a.values.size(); ++i)
                if (!std::isfinite(a.values[i])) {
                    const std::size_t v = i / static_cast<std::size_t>(a.components);
                    r_.fail_at(first + v * stride, "vertex " + std::to_string(v) + " has a non-finite value in attribute " +
                                                       printable_quote(a.name));
                }
    }

    void read_faces(const Element& e, std::size_t vertex_count)
    {
        const int list = face_list_index(e, source_);
        const Property& lp = e.properties[static_cast<std::size_t>(list)];
        const std::size_t each = scalar_size(lp.type);
        out_.mesh.triangles.reserve(e.count);  // check_fits bounded the count by the bytes present
        for (std::size_t f = plain_triangles(e, lp, vertex_count); f < e.count; ++f) {
            for (std::size_t i = 0; i < e.properties.size(); ++i) {
                if (static_cast<int>(i) != list) {
                    skip_property(e.properties[i]);
                    continue;
                }
                const std::size_t at = r_.offset();
                const std::size_t n = list_count(lp);
                if (n < 3)
                    r_.fail_at(at, "face " + std::to_string(f) + " has " + std::to_string(n) + " corners, at least 3 needed");
                if (n > r_.remaining() / each)
                    r_.fail_at(at, "truncated: face " + std::to_string(f) + " claims " + std::to_string(n) +
                                       " corners, only " + std::to_string(r_.remaining()) + " bytes remain");
                corners_.resize(n);
                for (std::size_t c = 0; c < n; ++c) {
                    const std::int64_t idx = load_integer(r_.here() + c * each, lp.type, big_);
                    if (idx < 0 || static_cast<std::uint64_t>(idx) >= vertex_count)
                        r_.fail_at(r_.offset() + c * each, "face " + std::to_string(f) + " references vertex " +
                                                               std::to_string(idx) + " but the file has " +
                                                               std::to_string(vertex_count) + " vertices");
                    corners_[c] = static_cast<std::uint32_t>(idx);
                }
                out_.add_polygon(corners_, InputLocation::byte(at));
                r_.skip(n * each, lp.label);
            }
        }
    }

    /// The faces of the layout nearly every writer uses (a face element holding only its index list,
    /// a one-byte count, 32-bit indices in the host's byte order), read as long as each is a
    /// triangle with its indices in range; returns how many. Anything else (a polygon, a bad index,
    /// the end of the data) is left to the general reader, which reports it.
    std::size_t plain_triangles(const Element& e, const Property& list, std::size_t vertex_count)
    {
        const bool host_order = big_ == (std::endian::native == std::endian::big);
        if (e.properties.size() != 1 || scalar_size(list.count_type) != 1 || scalar_size(list.type) != 4 || !host_order)
            return 0;
        constexpr std::size_t item = 13;
        // Up to the face limit: the general reader reports a face past it.
        const std::size_t fit = std::min({e.count, r_.remaining() / item, out_.face_room()});
        const std::byte* at = r_.here();
        std::vector<Triangle>& triangles = out_.mesh.triangles;  // read_faces reserved the count
        std::size_t f = 0, degenerate = 0;
        for (; f < fit; ++f, at += item) {
            if (at[0] != std::byte{3}) break;
            Triangle t;
            std::memcpy(t.data(), at + 1, sizeof t);
            // A negative int32 index reads as at least 2^31, past any vertex count.
            if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count) break;
            if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ++degenerate;
            else triangles.push_back(t);
        }
        out_.report().degenerate_faces_dropped += degenerate;
        r_.skip(f * item, list.label);
        return f;
    }

    ByteReader r_;
    std::string_view source_;
    bool big_;
    std::size_t limit_;
    MeshAssembler& out_;
    std::vector<std::uint32_t> corners_;
};

// ---------------------------------------------------------------------------------------------
// Ascii body: whitespace-separated tokens; items need not sit one per line.

class AsciiBody {
public:
    AsciiBody(TextScanner& s, std::size_t limit, MeshAssembler& out) : s_(s), limit_(limit), out_(out) {}

    void read(const Header& h)
    {
        std::size_t vertex_count = 0;
        for (const auto& e : h.elements)
            if (e.name == "vertex") vertex_count = e.count;
        bool first = true;
        for (const Element& e : h.elements) {
            // Each value takes at least one character and one separator.
            const std::size_t left = first ? s_.bytes_after_line() : s_.bytes_left();
            first = false;
            if (!e.properties.empty() && e.count > (left + 1) / (2 * e.properties.size()))
                s_.fail("truncated: element " + e.label + " claims " + std::to_string(e.count) +
                        " items, more than the rest of the file can hold");
            if (e.name == "vertex") read_vertices(e);
            else if (e.name == "face") read_faces(e, vertex_count);
            else
                for (std::size_t i = 0; i < e.count; ++i)
                    for (const auto& p : e.properties) skip_property(p);
        }
        for (;;) {
            if (!s_.at_line_end('\0')) s_.fail("unexpected " + s_.describe_here() + " after the last element");
            if (!s_.next_line()) break;
        }
    }

private:
    /// Moves to the next token, across lines.
    void next_token(std::string_view what)
    {
        while (s_.at_line_end('\0'))
            if (!s_.next_line()) s_.fail("truncated: the file ends where " + std::string(what) + " should be");
    }

    double number(Scalar type, std::string_view what)
    {
        next_token(what);
        if (is_integer(type)) return static_cast<double>(s_.expect_whole_integer(what));
        return s_.expect_float(what);
    }

    std::size_t list_count(const Property& p)
    {
        next_token(p.label);
        const std::int64_t n = s_.expect_whole_integer(p.label);
        if (n < 0) s_.fail("negative list count " + std::to_string(n) + " in property " + p.label);
        if (static_cast<std::uint64_t>(n) > limit_)
            s_.fail("list of " + std::to_string(n) + " items exceeds ReadOptions::max_elements");
        return static_cast<std::size_t>(n);
    }

    void skip_property(const Property& p)
    {
        if (!p.is_list) {
            number(p.type, p.label);
            return;
        }
        const std::size_t n = list_count(p);
        for (std::size_t k = 0; k < n; ++k) number(p.type, p.label);
    }

    void read_vertices(const Element& e)
    {
        const std::vector<VertexSlot> slots = plan_vertex_slots(e, out_.mesh, s_.source());
        for (std::size_t v = 0; v < e.count; ++v)
            for (std::size_t i = 0; i < e.properties.size(); ++i) {
                const Property& p = e.properties[i];
                if (p.is_list || !slots[i].base) {
                    skip_property(p);
                    continue;
                }
                // expect_float refuses NaN and infinities, so positions come out finite.
                slots[i].base[v * slots[i].stride] = static_cast<float>(number(p.type, p.label));
            }
    }

    void read_faces(const Element& e, std::size_t vertex_count)
    {
        const int list = face_list_index(e, s_.source());
        const Property& lp = e.properties[static_cast<std::size_t>(list)];
        for (std::size_t f = 0; f < e.count; ++f)
            for (std::size_t i = 0; i < e.properties.size(); ++i) {
                if (static_cast<int>(i) != list) {
                    skip_property(e.properties[i]);
                    continue;
                }
                const std::size_t n = list_count(lp);
                if (n < 3) s_.fail("face " + std::to_string(f) + " has " + std::to_string(n) + " corners, at least 3 needed");
                corners_.clear();
                for (std::size_t c = 0; c < n; ++c) {
                    next_token("a vertex index");
                    const std::int64_t idx = s_.expect_whole_integer("vertex index");
                    if (idx < 0 || static_cast<std::uint64_t>(idx) >= vertex_count)
                        s_.fail("face " + std::to_string(f) + " references vertex " + std::to_string(idx) +
                                " but the file has " + std::to_string(vertex_count) + " vertices");
                    corners_.push_back(static_cast<std::uint32_t>(idx));
                }
                out_.add_polygon(corners_, InputLocation::line(s_.line()));
            }
    }

    TextScanner& s_;
    std::size_t limit_;
    MeshAssembler& out_;
    std::vector<std::uint32_t> corners_;
};

} // namespace

TriangleMesh read_ply(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    TextScanner s(bytes, source);
    const std::size_t limit = element_limit(options);
    const Header h = parse_header(s, limit);
    bool has_vertex = false;
    for (const auto& e : h.elements) has_vertex = has_vertex || e.name == "vertex";
    if (!has_vertex) s.fail("the header declares no 'vertex' element");

    if (h.encoding == Encoding::ascii) {
        AsciiBody body(s, limit, out);
        body.read(h);
        return out.finish(InputLocation::line(s.line()));
    }
    const std::size_t header_bytes = bytes.size() - s.bytes_after_line();
    BinaryBody body(bytes.subspan(header_bytes), header_bytes, source, h.encoding == Encoding::big, limit, out);
    body.read(h);
    return out.finish(InputLocation::byte(header_bytes + body.offset()));
}

} // namespace stsculpt::io_detail
