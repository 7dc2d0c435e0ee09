// OBJ and binary PLY encoders. Floats are written in their shortest round-tripping form, so a file
// written and read back reproduces every coordinate bit for bit.

#include <charconv>
#include <cstring>
#include <string>
#include <vector>

#include "io/byte_reader.h"
#include "io/format_codecs.h"

namespace stsculpt::io_detail {
namespace {

/// Writes into a buffer sized in advance from an upper bound on the output.
class TextWriter {
public:
    explicit TextWriter(std::size_t capacity) : buffer_(capacity), p_(reinterpret_cast<char*>(buffer_.data())) {}

    void text(std::string_view s)
    {
        std::memcpy(p_, s.data(), s.size());
        p_ += s.size();
    }
    void ch(char c) { *p_++ = c; }
    void number(float v) { p_ = std::to_chars(p_, end(), v).ptr; }
    void number(std::uint64_t v) { p_ = std::to_chars(p_, end(), v).ptr; }

    std::vector<std::byte> finish() &&
    {
        buffer_.resize(static_cast<std::size_t>(p_ - reinterpret_cast<char*>(buffer_.data())));
        buffer_.shrink_to_fit();
        return std::move(buffer_);
    }

private:
    char* end() { return reinterpret_cast<char*>(buffer_.data() + buffer_.size()); }
    std::vector<std::byte> buffer_;
    char* p_;
};

// The longest shortest-form float is "-1.17549435e-38" (15 characters); the longest index 10 digits.
constexpr std::size_t max_float_chars = 16;
constexpr std::size_t max_index_chars = 10;

const VertexAttribute* obj_normals(const TriangleMesh& mesh)
{
    const VertexAttribute* n = mesh.find_attribute("normal");
    return n && n->components == 3 && n->values.size() == mesh.positions.size() * 3 ? n : nullptr;
}

/// PLY property names cannot hold blanks: the header is split on them.
std::string ply_name(const std::string& name)
{
    std::string s = name.empty() ? std::string("attribute") : name;
    for (char& c : s)
        if (static_cast<unsigned char>(c) <= ' ' || static_cast<unsigned char>(c) >= 127) c = '_';
    return s;
}

template <class T>
void store_le(std::byte*& p, T value)
{
    if constexpr (std::endian::native == std::endian::big) value = byteswapped(value);
    std::memcpy(p, &value, sizeof(T));
    p += sizeof(T);
}

} // namespace

std::vector<std::byte> encode_obj(const TriangleMesh& mesh)
{
    const VertexAttribute* normals = obj_normals(mesh);
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    const std::size_t vertex_line = 2 + 3 * (max_float_chars + 1);
    const std::size_t face_line = 2 + 3 * ((normals ? 2 * max_index_chars + 2 : max_index_chars) + 1);
    TextWriter w(64 + nv * vertex_line * (normals ? 2 : 1) + nt * face_line);
    w.text("# stsculpt\n");
    for (const Vec3f& p : mesh.positions) {
        w.text("v ");
        w.number(p.x), w.ch(' '), w.number(p.y), w.ch(' '), w.number(p.z), w.ch('\n');
    }
    if (normals) {
        const float* n = normals->values.data();
        for (std::size_t v = 0; v < nv; ++v, n += 3) {
            w.text("vn ");
            w.number(n[0]), w.ch(' '), w.number(n[1]), w.ch(' '), w.number(n[2]), w.ch('\n');
        }
    }
    for (const Triangle& t : mesh.triangles) {
        w.ch('f');
        for (std::uint32_t i : t) {
            w.ch(' ');
            w.number(std::uint64_t{i} + 1);
            if (normals) {
                w.text("//");
                w.number(std::uint64_t{i} + 1);
            }
        }
        w.ch('\n');
    }
    return std::move(w).finish();
}

std::vector<std::byte> encode_ply(const TriangleMesh& mesh)
{
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment stsculpt\nelement vertex " + std::to_string(nv) +
                         "\nproperty float x\nproperty float y\nproperty float z\n";
    std::size_t floats_per_vertex = 3;
    for (const VertexAttribute& a : mesh.attributes) {
        if (a.components <= 0) continue;
        if (a.name == "normal" && a.components == 3) {
            header += "property float nx\nproperty float ny\nproperty float nz\n";
        } else if (a.components == 1) {
            header += "property float " + ply_name(a.name) + "\n";
        } else {
            for (int k = 0; k < a.components; ++k) header += "property float " + ply_name(a.name) + "_" + std::to_string(k) + "\n";
        }
        floats_per_vertex += static_cast<std::size_t>(a.components);
    }
    header += "element face " + std::to_string(nt) + "\nproperty list uchar int vertex_indices\nend_header\n";

    std::vector<std::byte> out(header.size() + nv * floats_per_vertex * 4 + nt * 13);
    std::memcpy(out.data(), header.data(), header.size());
    std::byte* p = out.data() + header.size();
    for (std::size_t v = 0; v < nv; ++v) {
        store_le(p, mesh.positions[v].x);
        store_le(p, mesh.positions[v].y);
        store_le(p, mesh.positions[v].z);
        for (const VertexAttribute& a : mesh.attributes) {
            if (a.components <= 0) continue;
            const std::size_t k = static_cast<std::size_t>(a.components);
            for (std::size_t c = 0; c < k; ++c) store_le(p, a.values[v * k + c]);
        }
    }
    for (const Triangle& t : mesh.triangles) {
        *p++ = std::byte{3};
        for (std::uint32_t i : t) store_le(p, static_cast<std::int32_t>(i));
    }
    return out;
}

} // namespace stsculpt::io_detail
