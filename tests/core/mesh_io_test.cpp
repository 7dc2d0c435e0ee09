// Readers and writers: every variant hand-made with its answer known, write-read round trips that
// must be bit exact, every malformed case with the message it must carry, every truncation of small
// binary files, random bytes, and every frame of the real sequences against counts read
// independently.

#include <zlib.h>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/io/openmesh_bridge.h"
#include "test_meshes.h"

namespace stsculpt {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::vector<std::byte> bytes_of(std::string_view s)
{
    const auto* p = reinterpret_cast<const std::byte*>(s.data());
    return {p, p + s.size()};
}

TriangleMesh read_text(std::string_view text, MeshFormat format, ReadReport* report = nullptr,
                       const ReadOptions& options = {})
{
    return read_mesh(bytes_of(text), format, "fixture", options, report);
}

/// The message of the InputError `f` throws; fails the test when it throws nothing or another type.
template <class F>
std::string input_error(F&& f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
        return {};
    }
    ADD_FAILURE() << "expected InputError, nothing was thrown";
    return {};
}

std::string text_error(std::string_view text, MeshFormat format, const ReadOptions& options = {})
{
    return input_error([&] { read_text(text, format, nullptr, options); });
}

std::string bytes_error(const std::vector<std::byte>& bytes, MeshFormat format, const ReadOptions& options = {})
{
    return input_error([&] { read_mesh(bytes, format, "fixture", options); });
}

bool printable_ascii(const std::string& s)
{
    for (const char c : s)
        if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) >= 127) return false;
    return true;
}

/// Checks that an error message names the fixture, then a line or a byte offset, then one of the
/// given problems, and that it is printable ASCII (it reaches JSON answers and terminals).
void expect_located_problem(const std::string& message, const std::vector<std::string>& problems, const std::string& context)
{
    EXPECT_THAT(message, ::testing::ContainsRegex("^fixture: (line|byte) [0-9]+: ")) << context;
    bool named = false;
    for (const std::string& p : problems) named = named || message.find(p) != std::string::npos;
    EXPECT_TRUE(named) << context << ": " << message;
    EXPECT_TRUE(printable_ascii(message)) << context << ": " << message;
}

/// Builds binary files in the test, independently of the library's encoders.
class ByteSink {
public:
    explicit ByteSink(bool big_endian = false) : big_(big_endian) {}
    template <class T>
    ByteSink& put(T v)
    {
        unsigned char b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        const bool swap = big_ != (std::endian::native == std::endian::big);
        for (std::size_t i = 0; i < sizeof(T); ++i) bytes.push_back(std::byte{b[swap ? sizeof(T) - 1 - i : i]});
        return *this;
    }
    ByteSink& text(std::string_view s)
    {
        for (char c : s) bytes.push_back(static_cast<std::byte>(c));
        return *this;
    }
    std::vector<std::byte> bytes;

private:
    bool big_;
};

std::vector<std::byte> gzip(const std::vector<std::byte>& raw)
{
    z_stream zs{};
    EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
    std::vector<std::byte> out(deflateBound(&zs, static_cast<uLong>(raw.size())) + 64);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(raw.data()));
    zs.avail_in = static_cast<uInt>(raw.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = static_cast<uInt>(out.size());
    EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
    out.erase(out.end() - static_cast<std::ptrdiff_t>(zs.avail_out), out.end());
    deflateEnd(&zs);
    return out;
}

std::vector<std::byte> gunzip_all(const std::vector<std::byte>& gz)
{
    z_stream zs{};
    EXPECT_EQ(inflateInit2(&zs, 16 + MAX_WBITS), Z_OK);
    std::vector<std::byte> out;
    std::byte chunk[1 << 15];
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(gz.data()));
    zs.avail_in = static_cast<uInt>(gz.size());
    int ret = Z_OK;
    while (ret != Z_STREAM_END) {
        zs.next_out = reinterpret_cast<Bytef*>(chunk);
        zs.avail_out = sizeof chunk;
        ret = inflate(&zs, Z_NO_FLUSH);
        if (ret != Z_OK && ret != Z_STREAM_END) break;
        out.insert(out.end(), chunk, chunk + (sizeof chunk - zs.avail_out));
    }
    inflateEnd(&zs);
    return out;
}

/// A bobj stream from explicit parts (no library code involved).
std::vector<std::byte> bobj_raw(const std::vector<Vec3f>& pos, const std::vector<Vec3f>& normals,
                                const std::vector<std::array<std::int32_t, 3>>& tris)
{
    ByteSink s;
    s.put(static_cast<std::int32_t>(pos.size()));
    for (const auto& p : pos) s.put(p.x).put(p.y).put(p.z);
    s.put(static_cast<std::int32_t>(normals.size()));
    for (const auto& n : normals) s.put(n.x).put(n.y).put(n.z);
    s.put(static_cast<std::int32_t>(tris.size()));
    for (const auto& t : tris) s.put(t[0]).put(t[1]).put(t[2]);
    return s.bytes;
}

std::uint32_t bits(float f)
{
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

void expect_same_bits(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b)
{
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(bits(a[i][c]), bits(b[i][c])) << "vertex " << i << " component " << c;
}

void expect_same_values(const std::vector<float>& a, const std::vector<float>& b)
{
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(bits(a[i]), bits(b[i])) << "value " << i;
}

const std::vector<Triangle> quad_fan = {{0, 1, 2}, {0, 2, 3}};
const std::vector<Vec3f> unit_square = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};

// ------------------------------------------------------------------------------------------------
// Format names

TEST(MeshFormatNames, NamesExtensionsAndParsing)
{
    EXPECT_EQ(format_name(MeshFormat::obj), "obj");
    EXPECT_EQ(format_name(MeshFormat::ply), "ply");
    EXPECT_EQ(format_name(MeshFormat::off), "off");
    EXPECT_EQ(format_name(MeshFormat::stl), "stl");
    EXPECT_EQ(format_name(MeshFormat::bobj), "bobj");
    EXPECT_EQ(format_from_path("a/fluid_mesh_0001.bobj.gz"), MeshFormat::bobj);
    EXPECT_EQ(format_from_path("A/FRAME.OBJ"), MeshFormat::obj);
    EXPECT_EQ(format_from_path("x.Ply"), MeshFormat::ply);
    EXPECT_EQ(format_from_path("x.off"), MeshFormat::off);
    EXPECT_EQ(format_from_path("x.stl"), MeshFormat::stl);
    EXPECT_EQ(format_from_path("x.gz"), std::nullopt);
    EXPECT_EQ(format_from_path("x.obj.txt"), std::nullopt);
    EXPECT_EQ(format_from_path(".obj"), std::nullopt);
    EXPECT_EQ(parse_format_name("bobj.gz"), MeshFormat::bobj);
    EXPECT_EQ(parse_format_name("PLY"), MeshFormat::ply);
    EXPECT_THROW(parse_format_name("fbx"), UsageError);
}

// ------------------------------------------------------------------------------------------------
// OBJ

TEST(ObjReader, TrianglesQuadsAndPolygonsAreFanTriangulated)
{
    ReadReport report;
    const TriangleMesh m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
                                     "f 1 2 3\nf 1 2 3 4\nf 1 2 3 5 4\n",
                                     MeshFormat::obj, &report);
    ASSERT_EQ(m.vertex_count(), 5u);
    const std::vector<Triangle> expected = {{0, 1, 2}, {0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 4}, {0, 4, 3}};
    EXPECT_EQ(m.triangles, expected);
    EXPECT_EQ(report.polygons_triangulated, 2u);
    EXPECT_EQ(report.degenerate_faces_dropped, 0u);
    EXPECT_TRUE(m.attributes.empty());
}

TEST(ObjReader, EveryCornerFormCommentsCrlfAndIgnoredStatements)
{
    const std::string text =
        "# a comment\r\n"
        "mtllib scene.mtl\r\n"
        "o liquid\r\n"
        "g surface\r\n"
        "v 0 0 0\r\nv 1 0 0 # trailing comment\r\nv\t1 1 0 0.2 0.4 0.6\r\nv 0 1 0 1.0\r\n"
        "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvn 0 0 1\r\n"
        "usemtl water\r\n"
        "s 1\r\n"
        "\r\n"
        "   \r\n"
        "f 1/1 2/2 3/3\r\n"
        "f 1//1 3//1 4//1\r\n"
        "f 1/1/1 2/2/1 3/3/1\r\n"
        "l 1 2\r\n";
    const TriangleMesh m = read_text(text, MeshFormat::obj);
    EXPECT_EQ(m.positions, unit_square);
    const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2}};
    EXPECT_EQ(m.triangles, expected);
    // Vertex 1 (index 2) gets no vn in the first face: normals are not per-vertex then.
    EXPECT_EQ(m.find_attribute("normal"), nullptr);
}

TEST(ObjReader, NegativeIndicesAreRelativeToTheVerticesSoFar)
{
    const TriangleMesh m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf -4 -2 -1\n", MeshFormat::obj);
    const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}};
    EXPECT_EQ(m.triangles, expected);
}

TEST(ObjReader, ConsistentPerVertexNormalsAreKept)
{
    const TriangleMesh m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                     "vn 0 0 1\nvn 0 0.6 0.8\nvn 1 0 0\nvn 0 -1 0\n"
                                     "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n",
                                     MeshFormat::obj);
    const VertexAttribute* n = m.find_attribute("normal");
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->components, 3);
    const std::vector<float> expected = {0, 0, 1, 0, 0.6f, 0.8f, 1, 0, 0, 0, -1, 0};
    EXPECT_EQ(n->values, expected);
}

TEST(ObjReader, InconsistentNormalsAreDropped)
{
    const TriangleMesh m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvn 1 0 0\n"
                                     "f 1//1 2//1 3//1\nf 1//2 3//1 4//1\n",
                                     MeshFormat::obj);
    EXPECT_EQ(m.find_attribute("normal"), nullptr);
    EXPECT_EQ(m.face_count(), 2u);
}

TEST(ObjReader, FacesWithARepeatedIndexAreDropped)
{
    ReadReport report;
    const TriangleMesh m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 2\nf 1 2 3\nf 1 1 1\nf 1 3 3 4\n",
                                     MeshFormat::obj, &report);
    // The quad 1 3 3 4 fans into (1 3 3), dropped, and (1 3 4), kept.
    const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}};
    EXPECT_EQ(m.triangles, expected);
    EXPECT_EQ(report.degenerate_faces_dropped, 3u);
    EXPECT_EQ(report.polygons_triangulated, 1u);
}

TEST(ObjReader, ParsesEveryFloatSpellingExactly)
{
    const TriangleMesh m = read_text("v 1e-3 -2.5E+2 +0.125\nv 3.4028235e38 1e-45 -0\nv .5 5. 1e-50\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_EQ(m.positions[0], (Vec3f{1e-3f, -250.0f, 0.125f}));
    EXPECT_EQ(m.positions[1].x, std::numeric_limits<float>::max());
    EXPECT_EQ(m.positions[1].y, std::numeric_limits<float>::denorm_min());
    EXPECT_EQ(m.positions[2], (Vec3f{0.5f, 5.0f, 0.0f}));
}

TEST(ObjReader, MalformedInputNamesTheLineAndTheProblem)
{
    std::string e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture: line 4:"));
    EXPECT_THAT(e, HasSubstr("vertex index 4 is out of range"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("index 0"));

    e = text_error("v 0 0 0\nv 1 0 0\nf -3 -2 -1\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 3"));
    EXPECT_THAT(e, HasSubstr("relative vertex index -3"));

    e = text_error("v 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture: line 2:"));
    EXPECT_THAT(e, HasSubstr("not finite"));

    e = text_error("v 0 0 0\nv 1 0 inf\nv 1 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("not finite"));

    e = text_error("v 0 0 0\nv 1 1e39 0\nv 1 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("out of float range"));

    e = text_error("v 0 0 0\nv 1 0\nv 1 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("expected z coordinate"));

    e = text_error("v 0 0 0\nv 1 0x 0\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("malformed y coordinate"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("at least 3 corners"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3x\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("malformed face corner"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1//7 2//7 3//7\nvn 0 0 1\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("normal index 7 is out of range"));

    e = text_error("v 0 0 0\n\x01\x02\x03\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("where an OBJ statement should start"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture"));
    EXPECT_THAT(e, HasSubstr("no faces"));

    e = text_error("# nothing\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("no vertices"));

    // An empty file is said to be empty, in every format, not reported at a "line 0".
    for (MeshFormat format : {MeshFormat::obj, MeshFormat::ply, MeshFormat::off, MeshFormat::stl, MeshFormat::bobj})
        EXPECT_EQ(text_error("", format), "fixture: the file is empty") << format_name(format);

    // Texture coordinate indices are range-checked although the coordinates are not kept.
    e = text_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/99 2/99 3/99\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture: line 4:"));
    EXPECT_THAT(e, HasSubstr("texture coordinate index 99 is out of range: the file defines 0 texture coordinates"));
    e = text_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/0 2/1 3/1\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture: line 5:"));
    EXPECT_THAT(e, HasSubstr("texture coordinate index 0 (OBJ indices start at 1)"));
    e = text_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-2 2/1 3/1\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("relative texture coordinate index -2"));

    // x y z, x y z w and x y z r g b are OBJ vertices; 5 or 7 numbers are not.
    e = text_error("v 0 0 0 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("fixture: line 1:"));
    EXPECT_THAT(e, HasSubstr("a vertex has 5 numbers"));
    e = text_error("v 0 0 0 1 0 0 0 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("a vertex has 7 or more numbers"));
    e = text_error("v 0 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 1"));
    EXPECT_THAT(e, HasSubstr("not finite"));

    e = text_error("v 0 0 0\nv 1 0 0\nf 1 2 2\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("every face repeats a vertex index"));

    ReadOptions small;
    small.max_elements = 2;
    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", MeshFormat::obj, small);
    EXPECT_THAT(e, HasSubstr("line 3"));
    EXPECT_THAT(e, HasSubstr("max_elements"));

    e = text_error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 99999999999999999999\n", MeshFormat::obj);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("out of range"));
}

TEST(ObjReader, AgreesWithOpenMeshOnAWrittenIcosphere)
{
    const TriangleMesh sphere = test::icosphere(2);
    const fs::path dir = fs::temp_directory_path() / ("stsculpt_mesh_io_om_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "sphere.obj";
    write_mesh(file, sphere, MeshFormat::obj);
    OpenMeshTriMesh om;
    ASSERT_TRUE(OpenMesh::IO::read_mesh(om, file.string()));
    const TriangleMesh ours = read_mesh(file);
    ASSERT_EQ(om.n_vertices(), ours.vertex_count());
    ASSERT_EQ(om.n_faces(), ours.face_count());
    for (std::size_t v = 0; v < ours.vertex_count(); ++v) {
        const auto& p = om.point(OpenMesh::VertexHandle(static_cast<int>(v)));
        EXPECT_EQ(ours.positions[v], (Vec3f{p[0], p[1], p[2]}));
    }
    fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------
// PLY

/// A PLY with properties in an unusual order, several scalar types, a skipped element with lists
/// between vertices and faces, and polygon faces; `encoding` "ascii", "binary_little_endian" or
/// "binary_big_endian".
std::vector<std::byte> tricky_ply(const std::string& encoding)
{
    const std::string header = "ply\n"
                               "format " + encoding + " 1.0\n"
                               "comment made by hand\n"
                               "obj_info nothing\n"
                               "element vertex 5\n"
                               "property double z\n"
                               "property uchar quality\n"
                               "property float nx\n"
                               "property float32 y\n"
                               "property float ny\n"
                               "property list uchar int unused_list\n"
                               "property int16 x\n"
                               "property float nz\n"
                               "element edge 2\n"
                               "property int vertex1\n"
                               "property list ushort uint8 flags\n"
                               "property int vertex2\n"
                               "element face 3\n"
                               "property uint8 material\n"
                               "property list ushort uint vertex_index\n"
                               "property list uchar float texcoord\n"
                               "end_header\n";
    // (x, y, z) = (i, 10 + i, 0.5 i); quality 7 i; normal (0, 0, 1).
    const bool binary = encoding != "ascii";
    if (!binary) {
        std::string body;
        for (int i = 0; i < 5; ++i)
            body += std::to_string(0.5 * i) + " " + std::to_string(7 * i) + " 0 " + std::to_string(10 + i) + " 0 2 9 9 " +
                    std::to_string(i) + " 1\n";
        body += "0 1 5\n1\n1 0 2\n";  // edges; the first spread over two lines
        body += "2 3 0 1 2 0\n";
        body += "3 4 0 1 2 3 2 0.5 0.5\n";
        body += "4 5 0 1 2\n  3 4 0\n";  // items need not sit one per line
        return bytes_of(header + body);
    }
    ByteSink s(encoding == "binary_big_endian");
    s.text(header);
    for (int i = 0; i < 5; ++i) {
        s.put(0.5 * i).put(static_cast<std::uint8_t>(7 * i)).put(0.0f).put(10.0f + i).put(0.0f);
        s.put(static_cast<std::uint8_t>(2)).put(std::int32_t{9}).put(std::int32_t{9});
        s.put(static_cast<std::int16_t>(i)).put(1.0f);
    }
    s.put(std::int32_t{0}).put(std::uint16_t{1}).put(std::uint8_t{5}).put(std::int32_t{1});
    s.put(std::int32_t{1}).put(std::uint16_t{0}).put(std::int32_t{2});
    s.put(std::uint8_t{2}).put(std::uint16_t{3}).put(std::uint32_t{0}).put(std::uint32_t{1}).put(std::uint32_t{2}).put(std::uint8_t{0});
    s.put(std::uint8_t{3}).put(std::uint16_t{4});
    for (std::uint32_t i : {0u, 1u, 2u, 3u}) s.put(i);
    s.put(std::uint8_t{2}).put(0.5f).put(0.5f);
    s.put(std::uint8_t{4}).put(std::uint16_t{5});
    for (std::uint32_t i : {0u, 1u, 2u, 3u, 4u}) s.put(i);
    s.put(std::uint8_t{0});
    return s.bytes;
}

void expect_tricky_ply_content(const TriangleMesh& m, const ReadReport& report)
{
    ASSERT_EQ(m.vertex_count(), 5u);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(m.positions[i], (Vec3f{float(i), 10.0f + i, 0.5f * i})) << i;
    const std::vector<Triangle> expected = {{0, 1, 2}, {0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
    EXPECT_EQ(m.triangles, expected);
    EXPECT_EQ(report.polygons_triangulated, 2u);
    ASSERT_EQ(m.attributes.size(), 2u);
    const VertexAttribute* normal = m.find_attribute("normal");
    ASSERT_NE(normal, nullptr);
    EXPECT_EQ(normal->components, 3);
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(normal->values[3 * i], 0.0f);
        EXPECT_EQ(normal->values[3 * i + 1], 0.0f);
        EXPECT_EQ(normal->values[3 * i + 2], 1.0f);
    }
    const VertexAttribute* quality = m.find_attribute("quality");
    ASSERT_NE(quality, nullptr);
    EXPECT_EQ(quality->components, 1);
    EXPECT_EQ(quality->values, (std::vector<float>{0, 7, 14, 21, 28}));
}

TEST(PlyReader, AsciiWithAnyPropertyOrderTypesListsAndSkippedElements)
{
    ReadReport report;
    const auto bytes = tricky_ply("ascii");
    const TriangleMesh m = read_mesh(bytes, MeshFormat::ply, "fixture", {}, &report);
    expect_tricky_ply_content(m, report);
}

TEST(PlyReader, BinaryLittleEndian)
{
    ReadReport report;
    const auto bytes = tricky_ply("binary_little_endian");
    expect_tricky_ply_content(read_mesh(bytes, MeshFormat::ply, "fixture", {}, &report), report);
}

TEST(PlyReader, BinaryBigEndian)
{
    ReadReport report;
    const auto bytes = tricky_ply("binary_big_endian");
    expect_tricky_ply_content(read_mesh(bytes, MeshFormat::ply, "fixture", {}, &report), report);
}

TEST(PlyReader, EveryScalarTypeAsCoordinateAndIndex)
{
    const std::vector<std::pair<std::string, std::string>> types = {
        {"char", "int8"}, {"uchar", "uint8"}, {"short", "int16"}, {"ushort", "uint16"},
        {"int", "int32"}, {"uint", "uint32"}, {"float", "float32"}, {"double", "float64"}};
    for (const auto& [classic, sized] : types) {
        for (const std::string& type : {classic, sized}) {
            const bool is_float = classic == "float" || classic == "double";
            ByteSink s;
            s.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty " + type + " x\nproperty " + type +
                   " y\nproperty " + type + " z\nelement face 1\nproperty list " + (is_float ? "uchar" : type) + " " +
                   (is_float ? "int" : type) + " vertex_indices\nend_header\n");
            auto put = [&](int v) {
                if (classic == "char") s.put(static_cast<std::int8_t>(v));
                else if (classic == "uchar") s.put(static_cast<std::uint8_t>(v));
                else if (classic == "short") s.put(static_cast<std::int16_t>(v));
                else if (classic == "ushort") s.put(static_cast<std::uint16_t>(v));
                else if (classic == "int") s.put(static_cast<std::int32_t>(v));
                else if (classic == "uint") s.put(static_cast<std::uint32_t>(v));
                else if (classic == "float") s.put(static_cast<float>(v));
                else s.put(static_cast<double>(v));
            };
            for (int i = 0; i < 9; ++i) put(i + 1);
            if (is_float) s.put(std::uint8_t{3}).put(std::int32_t{0}).put(std::int32_t{1}).put(std::int32_t{2});
            else put(3), put(0), put(1), put(2);
            const TriangleMesh m = read_mesh(s.bytes, MeshFormat::ply, "fixture");
            ASSERT_EQ(m.vertex_count(), 3u) << type;
            EXPECT_EQ(m.positions[2], (Vec3f{7, 8, 9})) << type;
            EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}})) << type;
        }
    }
}

TEST(PlyReader, MultiComponentAttributesWrittenAsSuffixesAreRegrouped)
{
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "property float uv_0\nproperty float uv_1\nproperty float lone_0\nproperty float red\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                             "0 0 0 0.25 0.5 1 9\n1 0 0 0.75 1 2 8\n0 1 0 1 0 3 7\n3 0 1 2\n";
    const TriangleMesh m = read_text(text, MeshFormat::ply);
    const VertexAttribute* uv = m.find_attribute("uv");
    ASSERT_NE(uv, nullptr);
    EXPECT_EQ(uv->components, 2);
    EXPECT_EQ(uv->values, (std::vector<float>{0.25f, 0.5f, 0.75f, 1, 1, 0}));
    // A single "_0" property is a plain attribute named as in the file.
    ASSERT_NE(m.find_attribute("lone_0"), nullptr);
    EXPECT_EQ(m.find_attribute("lone_0")->values, (std::vector<float>{1, 2, 3}));
    EXPECT_EQ(m.find_attribute("red")->values, (std::vector<float>{9, 8, 7}));
}

TEST(PlyReader, DegenerateFacesAreDroppedAndCounted)
{
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 3\nproperty list uchar int vertex_indices\nend_header\n"
                             "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 0 2\n3 2 2 2\n";
    ReadReport report;
    const TriangleMesh m = read_text(text, MeshFormat::ply, &report);
    EXPECT_EQ(m.face_count(), 1u);
    EXPECT_EQ(report.degenerate_faces_dropped, 2u);
}

/// A minimal binary PLY: 3 vertices, 1 triangle; header of known length.
std::vector<std::byte> small_binary_ply(std::size_t* header_size = nullptr, float y1 = 0.0f, std::int32_t last_index = 2)
{
    ByteSink s;
    s.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
    if (header_size) *header_size = s.bytes.size();
    s.put(0.0f).put(0.0f).put(0.0f).put(1.0f).put(y1).put(0.0f).put(0.0f).put(1.0f).put(0.0f);
    s.put(std::uint8_t{3}).put(std::int32_t{0}).put(std::int32_t{1}).put(last_index);
    return s.bytes;
}

TEST(PlyReader, ThePlainTriangleLayoutHandsOtherFacesToTheGeneralReader)
{
    // The layout most writers use (only the index list, uchar count, int indices, little endian)
    // is read on a fast path while faces are triangles in range: a degenerate triangle there is
    // dropped and counted, a quad goes to the general reader, which reads the rest.
    auto ply = [](const std::vector<std::vector<std::int32_t>>& faces) {
        ByteSink s;
        s.text("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
               "element face " + std::to_string(faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n");
        const std::size_t header = s.bytes.size();
        for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) s.put(v);
        for (const auto& f : faces) {
            s.put(static_cast<std::uint8_t>(f.size()));
            for (const std::int32_t v : f) s.put(v);
        }
        return std::make_pair(s.bytes, header);
    };
    ReadReport report;
    const auto [mixed, mixed_header] = ply({{0, 1, 2}, {0, 0, 2}, {0, 1, 2, 3}, {1, 2, 3}, {3, 2, 1}});
    const TriangleMesh m = read_mesh(mixed, MeshFormat::ply, "fixture", {}, &report);
    EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 1, 2}, {0, 2, 3}, {1, 2, 3}, {3, 2, 1}}));
    EXPECT_EQ(report.degenerate_faces_dropped, 1u);
    EXPECT_EQ(report.polygons_triangulated, 1u);
    // A bad index after good triangles: the general reader names its byte (4 faces of 13 bytes,
    // then the count byte and two indices).
    for (const std::int32_t bad : {4, -1}) {
        const auto [bytes, header] = ply({{0, 1, 2}, {1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, bad}});
        EXPECT_THAT(bytes_error(bytes, MeshFormat::ply),
                    HasSubstr("fixture: byte " + std::to_string(header + 48 + 4 * 13 + 1 + 8) + ": face 4 references vertex " +
                              std::to_string(bad)));
    }
    // Cut inside the last triangle: the general reader reports the truncation.
    auto [cut, cut_header] = ply({{0, 1, 2}, {1, 2, 3}});
    cut.resize(cut.size() - 2);
    EXPECT_THAT(bytes_error(cut, MeshFormat::ply), HasSubstr("truncated"));
}

TEST(PlyReader, MalformedInputNamesTheByteOrLineAndTheProblem)
{
    std::size_t header = 0;
    std::string e = bytes_error(small_binary_ply(&header, 0.0f, 3), MeshFormat::ply);
    // The bad index is the last int of the face: header + 36 vertex bytes + 1 count byte + 8.
    EXPECT_THAT(e, HasSubstr("fixture: byte " + std::to_string(header + 36 + 1 + 8) + ":"));
    EXPECT_THAT(e, HasSubstr("references vertex 3"));

    e = bytes_error(small_binary_ply(&header, 0.0f, -1), MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("references vertex -1"));

    e = bytes_error(small_binary_ply(&header, std::numeric_limits<float>::quiet_NaN()), MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("byte " + std::to_string(header + 12) + ":"));
    EXPECT_THAT(e, HasSubstr("vertex 1 has a non-finite coordinate"));

    e = bytes_error(small_binary_ply(&header, std::numeric_limits<float>::infinity()), MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("non-finite"));

    auto extra = small_binary_ply();
    extra.push_back(std::byte{0});
    e = bytes_error(extra, MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("1 bytes after the last element"));

    const std::string billions = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                                 "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    e = text_error(billions, MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("fixture: line 3:"));
    EXPECT_THAT(e, HasSubstr("claims 4000000000 items"));
    EXPECT_THAT(e, HasSubstr("max_elements"));

    const std::string many = "ply\nformat binary_little_endian 1.0\nelement vertex 100000\nproperty float x\n"
                             "property float y\nproperty float z\nend_header\n";
    e = text_error(many, MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("byte " + std::to_string(many.size()) + ":"));
    EXPECT_THAT(e, HasSubstr("truncated"));
    EXPECT_THAT(e, HasSubstr("100000 items"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("fixture: line 13:"));
    EXPECT_THAT(e, HasSubstr("references vertex 7"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n1 nan 0\n0 1 0\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 9"));
    EXPECT_THAT(e, HasSubstr("not finite"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("truncated"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n1 0 0\n0 1 0\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("no faces"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n", MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 3"));
    EXPECT_THAT(e, HasSubstr("lacks one of the properties x, y, z"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n", MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("no 'end_header'"));

    e = text_error("ply\nformat binary_middle_endian 1.0\nend_header\n", MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("unknown PLY format"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("unknown property type 'quad'"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int corners\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 7"));
    EXPECT_THAT(e, HasSubstr("no list property 'vertex_indices'"));

    e = text_error("ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                   "property float z\nproperty float quality\nend_header\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("no vertices"));

    e = text_error("solid x\n", MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("line 1"));
    EXPECT_THAT(e, HasSubstr("not a PLY file"));

    e = text_error("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n7 7\n",
                   MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("fixture: line 15:"));
    EXPECT_THAT(e, HasSubstr("unexpected '7' after the last element"));

    // Binary properties are refused when not finite, like ascii ones (expect_float), positions or not.
    ByteSink quality;
    quality.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nproperty double quality\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
    const std::size_t body = quality.bytes.size();
    quality.put(0.0f).put(0.0f).put(0.0f).put(1.0);
    quality.put(1.0f).put(0.0f).put(0.0f).put(std::numeric_limits<double>::infinity());
    quality.put(0.0f).put(1.0f).put(0.0f).put(1.0);
    quality.put(std::uint8_t{3}).put(std::int32_t{0}).put(std::int32_t{1}).put(std::int32_t{2});
    e = bytes_error(quality.bytes, MeshFormat::ply);
    EXPECT_THAT(e, HasSubstr("fixture: byte " + std::to_string(body + 20) + ":"));
    EXPECT_THAT(e, HasSubstr("vertex 1 has a non-finite value in attribute 'quality'"));
}

TEST(PlyReader, EveryTruncationOfASmallBinaryFileThrows)
{
    const auto full = small_binary_ply();
    ASSERT_NO_THROW(read_mesh(full, MeshFormat::ply, "fixture"));
    EXPECT_EQ(bytes_error({}, MeshFormat::ply), "fixture: the file is empty");
    for (std::size_t n = 1; n < full.size(); ++n) {
        const std::vector<std::byte> cut(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
        // Cut inside "ply\n" the first line is not the magic word; later it is a truncation.
        expect_located_problem(bytes_error(cut, MeshFormat::ply), {"truncated", "not a PLY file"},
                               "length " + std::to_string(n));
    }
}

// ------------------------------------------------------------------------------------------------
// OFF

TEST(OffReader, PlainOffWithCommentsAndPolygons)
{
    ReadReport report;
    const TriangleMesh m = read_text("OFF\n# a square and a triangle\n\n5 2 0\n0 0 0\n1 0 0\n1 1 0 # corner\n0 1 0\n"
                                     "0.5 2 0\n4 0 1 2 3\n3 3 2 4\n",
                                     MeshFormat::off, &report);
    ASSERT_EQ(m.vertex_count(), 5u);
    EXPECT_EQ(m.positions[4], (Vec3f{0.5f, 2, 0}));
    EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {3, 2, 4}}));
    EXPECT_EQ(report.polygons_triangulated, 1u);
}

TEST(OffReader, CountsOnTheHeaderLineAndColourAndNormalVariants)
{
    TriangleMesh m = read_text("OFF 3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n", MeshFormat::off);
    EXPECT_EQ(m.face_count(), 1u);

    m = read_text("COFF\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2 0.5 0.5 0.5\n", MeshFormat::off);
    EXPECT_EQ(m.positions[1], (Vec3f{1, 0, 0}));
    EXPECT_TRUE(m.attributes.empty());

    m = read_text("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 1 0\n0 1 0 1 0 0\n3 0 1 2\n", MeshFormat::off);
    const VertexAttribute* n = m.find_attribute("normal");
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->values, (std::vector<float>{0, 0, 1, 0, 1, 0, 1, 0, 0}));
}

TEST(OffReader, MalformedInputNamesTheLineAndTheProblem)
{
    std::string e = text_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("fixture: line 6:"));
    EXPECT_THAT(e, HasSubstr("references vertex 3"));

    e = text_error("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 # the face line is read as the fourth vertex\n",
                   MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 6"));
    EXPECT_THAT(e, HasSubstr("truncated: the header claims 1 faces"));

    e = text_error("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("more than the rest of the file can hold"));

    e = text_error("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("truncated"));
    EXPECT_THAT(e, HasSubstr("2 faces"));

    e = text_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 6"));
    EXPECT_THAT(e, HasSubstr("claims 4 corners"));

    e = text_error("OFF\n3000000000 1 0\n0 0 0\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("max_elements"));

    e = text_error("OFF\n3000 1 0\n0 0 0\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 2"));
    EXPECT_THAT(e, HasSubstr("more than the rest of the file can hold"));

    e = text_error("PLY\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 1"));
    EXPECT_THAT(e, HasSubstr("not an OFF file"));

    e = text_error("OFF\n3 1 0\n0 0 0\n1 -inf 0\n0 1 0\n3 0 1 2\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 4"));
    EXPECT_THAT(e, HasSubstr("not finite"));

    e = text_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("line 7"));
    EXPECT_THAT(e, HasSubstr("counts disagree"));

    e = text_error("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::off);
    EXPECT_THAT(e, HasSubstr("no faces"));
}

TEST(OffReader, FacesWithARepeatedIndexAreDroppedAndCounted)
{
    ReadReport report;
    const TriangleMesh m = read_text("OFF\n4 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 0 1\n4 0 2 2 3\n",
                                     MeshFormat::off, &report);
    // The quad 0 2 2 3 fans into 0 2 2 (dropped) and 0 2 3 (kept).
    EXPECT_EQ(m.triangles, quad_fan);
    EXPECT_EQ(report.degenerate_faces_dropped, 2u);
    EXPECT_EQ(report.polygons_triangulated, 1u);
}

// ------------------------------------------------------------------------------------------------
// STL

const char* const two_facets_ascii = "solid square\n"
                                     "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n"
                                     "      vertex 1 1 0\n    endloop\n  endfacet\n"
                                     "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n"
                                     "      vertex 0 1 0\n    endloop\n  endfacet\n"
                                     "endsolid square\n";

TEST(StlReader, AsciiCornersAreWeldedByExactPosition)
{
    ReadReport report;
    const TriangleMesh m = read_text(two_facets_ascii, MeshFormat::stl, &report);
    EXPECT_EQ(m.positions, (std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    EXPECT_EQ(m.triangles, quad_fan);
    EXPECT_EQ(report.duplicate_vertices_welded, 2u);
}

std::vector<std::byte> binary_stl(const std::vector<std::array<Vec3f, 3>>& facets, std::string header = "binary")
{
    ByteSink s;
    header.resize(80, ' ');
    s.text(header);
    s.put(static_cast<std::uint32_t>(facets.size()));
    for (const auto& f : facets) {
        s.put(0.0f).put(0.0f).put(1.0f);
        for (const Vec3f& p : f) s.put(p.x).put(p.y).put(p.z);
        s.put(std::uint16_t{0});
    }
    return s.bytes;
}

TEST(StlReader, BinaryIsDetectedBySizeEvenWithASolidHeader)
{
    const std::vector<std::array<Vec3f, 3>> facets = {{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}},
                                                      {{{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}},
                                                      {{{-0.0f, 0, 0}, {0, 1, 0}, {0, 0, 1}}}};
    for (const std::string header : {"binary", "solid but binary"}) {
        ReadReport report;
        const TriangleMesh m = read_mesh(binary_stl(facets, header), MeshFormat::stl, "fixture", {}, &report);
        EXPECT_EQ(m.positions, (std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}})) << header;
        EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}})) << header;
        // -0 and +0 are the same position: 9 corners, 5 distinct positions.
        EXPECT_EQ(report.duplicate_vertices_welded, 4u) << header;
    }
}

TEST(StlReader, MalformedInputNamesTheLineOrByteAndTheProblem)
{
    auto bytes = binary_stl({{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}});
    bytes.push_back(std::byte{1});
    std::string e = bytes_error(bytes, MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("fixture: byte 80:"));
    EXPECT_THAT(e, HasSubstr("claims 1 triangles"));
    EXPECT_THAT(e, HasSubstr("135 bytes"));

    auto nan_facet = binary_stl({{{{0, 0, 0}, {1, std::numeric_limits<float>::quiet_NaN(), 0}, {1, 1, 0}}}});
    e = bytes_error(nan_facet, MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("byte " + std::to_string(84 + 12 + 12) + ":"));
    EXPECT_THAT(e, HasSubstr("non-finite"));

    e = bytes_error(binary_stl({}), MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("no vertices"));

    e = text_error("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("truncated"));

    e = text_error("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 zero 0\n", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("fixture: line 5:"));
    EXPECT_THAT(e, HasSubstr("expected y coordinate"));

    e = text_error("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n  endloop\n", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("line 6"));
    EXPECT_THAT(e, HasSubstr("needs 3 vertices"));

    e = text_error("solid x\n facet normal 0 0 1\n  inner loop\n", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("line 3"));
    EXPECT_THAT(e, HasSubstr("expected 'outer loop'"));

    e = text_error("hello", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("not an STL file"));

    // Cut 20 bytes into the second triangle.
    auto two = binary_stl({{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}, {{{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}}});
    two.resize(84 + 50 + 20);
    e = bytes_error(two, MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("fixture: byte 80: truncated"));
    EXPECT_THAT(e, HasSubstr("claims 2 triangles (184 bytes), but the file has 154 bytes"));
    EXPECT_THAT(e, HasSubstr("ends inside triangle 1"));

    ByteSink billions;
    billions.text(std::string(80, ' ')).put(std::uint32_t{4000000000u}).put(0.0f).put(0.0f);
    e = bytes_error(billions.bytes, MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("fixture: byte 80:"));
    EXPECT_THAT(e, HasSubstr("claims 4000000000 triangles"));
    EXPECT_THAT(e, HasSubstr("max_elements"));

    e = text_error("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 nan 0\n", MeshFormat::stl);
    EXPECT_THAT(e, HasSubstr("fixture: line 5:"));
    EXPECT_THAT(e, HasSubstr("y coordinate is not finite"));
}

TEST(StlReader, FacetsWhoseCornersWeldTogetherAreDroppedAndCounted)
{
    // mesh_io.h: a face repeating a vertex is dropped and counted; in STL that is a facet with two
    // bitwise-equal corners, which welding turns into one vertex.
    const std::string text = std::string(two_facets_ascii).insert(
        std::string(two_facets_ascii).find("endsolid"),
        "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 0 0 0\n      vertex 1 0 0\n"
        "    endloop\n  endfacet\n");
    ReadReport report;
    const TriangleMesh m = read_text(text, MeshFormat::stl, &report);
    EXPECT_EQ(m.triangles, quad_fan);
    EXPECT_EQ(report.degenerate_faces_dropped, 1u);

    const auto bytes = binary_stl({{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}, {{{1, 1, 0}, {1, 1, 0}, {1, 1, 0}}}});
    const TriangleMesh b = read_mesh(bytes, MeshFormat::stl, "fixture", {}, &report);
    EXPECT_EQ(b.face_count(), 1u);
    EXPECT_EQ(report.degenerate_faces_dropped, 1u);
}

TEST(StlReader, EveryTruncationOfASmallBinaryFileThrows)
{
    const auto full = binary_stl({{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}, {{{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}}});
    ASSERT_NO_THROW(read_mesh(full, MeshFormat::stl, "fixture"));
    for (std::size_t n = 1; n < full.size(); ++n) {
        const std::vector<std::byte> cut(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
        expect_located_problem(bytes_error(cut, MeshFormat::stl), {"truncated", "not an STL file"},
                               "length " + std::to_string(n));
    }
}

// ------------------------------------------------------------------------------------------------
// bobj

TEST(BobjReader, PositionsNormalsAndTriangles)
{
    const std::vector<Vec3f> normals = {{0, 0, 1}, {0, 0, 1}, {0, 0.6f, 0.8f}, {1, 0, 0}};
    const auto gz = gzip(bobj_raw(unit_square, normals, {{0, 1, 2}, {0, 2, 3}}));
    const TriangleMesh m = read_mesh(gz, MeshFormat::bobj, "fixture");
    EXPECT_EQ(m.positions, unit_square);
    EXPECT_EQ(m.triangles, quad_fan);
    const VertexAttribute* n = m.find_attribute("normal");
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->values, (std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0.6f, 0.8f, 1, 0, 0}));
}

TEST(BobjReader, NoNormalsAndConcatenatedGzipMembers)
{
    const auto raw = bobj_raw(unit_square, {}, {{0, 1, 2}, {0, 2, 2}, {0, 2, 3}});
    ReadReport report;
    TriangleMesh m = read_mesh(gzip(raw), MeshFormat::bobj, "fixture", {}, &report);
    EXPECT_TRUE(m.attributes.empty());
    EXPECT_EQ(m.triangles, quad_fan);
    EXPECT_EQ(report.degenerate_faces_dropped, 1u);

    // gzip allows several members in one file: gunzip (and gzread) concatenate them.
    const std::vector<std::byte> first(raw.begin(), raw.begin() + 20), second(raw.begin() + 20, raw.end());
    auto gz = gzip(first);
    const auto tail = gzip(second);
    gz.insert(gz.end(), tail.begin(), tail.end());
    m = read_mesh(gz, MeshFormat::bobj, "fixture");
    EXPECT_EQ(m.positions, unit_square);
}

TEST(BobjReader, MalformedInputNamesTheOffsetAndTheProblem)
{
    const std::vector<std::array<std::int32_t, 3>> tris = {{0, 1, 2}, {0, 2, 3}};
    std::string e = bytes_error(gzip(bobj_raw(unit_square, {{0, 0, 1}}, tris)), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("fixture: byte 52:"));
    EXPECT_THAT(e, HasSubstr("normal count 1 disagrees with vertex count 4"));

    e = bytes_error(gzip(bobj_raw(unit_square, {}, {{0, 1, 2}, {0, 4, 3}})), MeshFormat::bobj);
    // 4 + 48 + 4 + 4 + 12 (first triangle) + 4 (first corner)
    EXPECT_THAT(e, HasSubstr("byte 76:"));
    EXPECT_THAT(e, HasSubstr("references vertex 4"));
    EXPECT_THAT(e, HasSubstr("decompressed"));

    e = bytes_error(gzip(bobj_raw(unit_square, {}, {{0, 1, 2}, {-1, 2, 3}})), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("references vertex -1"));

    std::vector<Vec3f> bad = unit_square;
    bad[2].y = std::numeric_limits<float>::infinity();
    e = bytes_error(gzip(bobj_raw(bad, {}, tris)), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("byte 28:"));
    EXPECT_THAT(e, HasSubstr("vertex 2 has a non-finite coordinate"));

    auto trailing = bobj_raw(unit_square, {}, tris);
    trailing.push_back(std::byte{0});
    e = bytes_error(gzip(trailing), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("1 bytes after the last triangle"));

    ByteSink huge;
    huge.put(std::int32_t{200000000});
    for (int i = 0; i < 30; ++i) huge.put(1.0f);
    e = bytes_error(gzip(huge.bytes), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("byte 0:"));
    EXPECT_THAT(e, HasSubstr("200000000 vertices"));
    EXPECT_THAT(e, HasSubstr("truncated"));

    ByteSink negative;
    negative.put(std::int32_t{-5});
    e = bytes_error(gzip(negative.bytes), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("negative vertices count -5"));

    e = bytes_error(gzip(bobj_raw(unit_square, {}, {})), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("no faces"));

    e = bytes_error(bobj_raw(unit_square, {}, tris), MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("byte 0:"));
    EXPECT_THAT(e, HasSubstr("not a gzip stream"));

    auto corrupt = gzip(bobj_raw(unit_square, {}, tris));
    corrupt[corrupt.size() - 8] ^= std::byte{0x55};  // the CRC-32 of the data
    e = bytes_error(corrupt, MeshFormat::bobj);
    EXPECT_THAT(e, HasSubstr("corrupt gzip data"));

    ReadOptions tight;
    tight.max_decompressed_bytes = 100;
    e = bytes_error(gzip(bobj_raw(unit_square, unit_square, tris)), MeshFormat::bobj, tight);
    EXPECT_THAT(e, HasSubstr("max_decompressed_bytes"));

    ReadOptions few;
    few.max_elements = 3;
    e = bytes_error(gzip(bobj_raw(unit_square, {}, tris)), MeshFormat::bobj, few);
    EXPECT_THAT(e, HasSubstr("byte 0:"));
    EXPECT_THAT(e, HasSubstr("max_elements"));
}

TEST(BobjReader, EveryTruncationOfTheStreamAndOfTheFileThrows)
{
    const auto raw = bobj_raw(unit_square, unit_square, {{0, 1, 2}, {0, 2, 3}});
    ASSERT_NO_THROW(read_mesh(gzip(raw), MeshFormat::bobj, "fixture"));
    for (std::size_t n = 0; n < raw.size(); ++n) {
        const std::vector<std::byte> cut(raw.begin(), raw.begin() + static_cast<std::ptrdiff_t>(n));
        const std::string e = bytes_error(gzip(cut), MeshFormat::bobj);
        expect_located_problem(e, {"truncated"}, "stream length " + std::to_string(n));
        EXPECT_THAT(e, HasSubstr("decompressed")) << "stream length " << n;
    }
    const auto gz = gzip(raw);
    for (std::size_t n = 1; n < gz.size(); ++n) {
        const std::vector<std::byte> cut(gz.begin(), gz.begin() + static_cast<std::ptrdiff_t>(n));
        // Cut inside the 2-byte magic number the file is not gzip at all.
        expect_located_problem(bytes_error(cut, MeshFormat::bobj), {"truncated", "not a gzip stream"},
                               "file length " + std::to_string(n));
    }
}

TEST(BobjReader, ABombInflatesNoFurtherThanItsCountsImply)
{
    // A 3-vertex header, then 16 MiB of zeros: the counts imply a 48-byte stream (4 + 36 + 4 + 4:
    // nN = nT = 0), so the reader must stop a bounded look-ahead after byte 48, not inflate it all.
    constexpr std::size_t zeros = std::size_t{16} << 20;
    ByteSink bomb;
    bomb.put(std::int32_t{3});
    bomb.bytes.resize(4 + zeros, std::byte{0});
    const auto gz = gzip(bomb.bytes);
    ASSERT_LT(gz.size(), zeros / 500);  // it is a bomb: under 34 KB of file

    ReadReport report;
    const std::string e = input_error([&] { read_mesh(gz, MeshFormat::bobj, "fixture", {}, &report); });
    EXPECT_THAT(e, HasSubstr("fixture: byte 48:"));
    EXPECT_THAT(e, HasSubstr("bytes after the last triangle"));
    EXPECT_LE(report.decompressed_bytes, 48u + (1u << 16) + 1u);

    // A header claiming far more than the compressed bytes can expand to fails on the count alone.
    ByteSink claim;
    claim.put(std::int32_t{100000000});
    claim.bytes.resize(4 + 4096, std::byte{0});
    const std::string c = input_error([&] { read_mesh(gzip(claim.bytes), MeshFormat::bobj, "fixture", {}, &report); });
    EXPECT_THAT(c, HasSubstr("fixture: byte 0:"));
    EXPECT_THAT(c, HasSubstr("100000000 vertices"));
    EXPECT_THAT(c, HasSubstr("compressed bytes can hold"));
    EXPECT_EQ(report.decompressed_bytes, 4u);

    // A valid frame inflates exactly its own size.
    const auto raw = bobj_raw(unit_square, unit_square, {{0, 1, 2}, {0, 2, 3}});
    read_mesh(gzip(raw), MeshFormat::bobj, "fixture", {}, &report);
    EXPECT_EQ(report.decompressed_bytes, raw.size());
}

TEST(BobjReader, NonFiniteNormalsAreRefusedAtTheirOffset)
{
    std::vector<Vec3f> normals = unit_square;
    normals[1].z = std::numeric_limits<float>::quiet_NaN();
    const std::string e = bytes_error(gzip(bobj_raw(unit_square, normals, {{0, 1, 2}})), MeshFormat::bobj);
    // 4 (nV) + 48 (positions) + 4 (nN) + 12 (normal 0) + 8 (x, y of normal 1)
    EXPECT_THAT(e, HasSubstr("fixture: byte 76:"));
    EXPECT_THAT(e, HasSubstr("normal 1 has a non-finite component"));
}

// ------------------------------------------------------------------------------------------------
// Non-manifold meshes load as they are (mesh_io.h: tolerated, not repaired)

/// A fin (three triangles on the edge 0-1) and a bowtie (two triangles sharing only vertex 5).
const std::vector<Vec3f> nonmanifold_positions = {{0, 0, 0}, {1, 0, 0},  {0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                                  {3, 0, 0}, {4, 0, 0},  {4, 1, 0}, {2, 0, 0},  {2, -1, 0}};
const std::vector<Triangle> nonmanifold_triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {5, 6, 7}, {5, 8, 9}};

void expect_nonmanifold_kept(const TriangleMesh& m, const std::string& context)
{
    EXPECT_EQ(m.positions, nonmanifold_positions) << context;
    EXPECT_EQ(m.triangles, nonmanifold_triangles) << context;
}

TEST(NonManifold, FinEdgesAndBowtieVerticesKeepEveryFaceInEveryFormat)
{
    std::string obj, ply = "ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 5\nproperty list uchar int vertex_indices\nend_header\n";
    for (const Vec3f& p : nonmanifold_positions) {
        const std::string xyz = std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
        obj += "v " + xyz;
        ply += xyz;
    }
    std::vector<std::array<std::int32_t, 3>> tris;
    for (const Triangle& t : nonmanifold_triangles) {
        obj += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
        ply += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
        tris.push_back({static_cast<std::int32_t>(t[0]), static_cast<std::int32_t>(t[1]), static_cast<std::int32_t>(t[2])});
    }
    expect_nonmanifold_kept(read_text(obj, MeshFormat::obj), "obj");
    expect_nonmanifold_kept(read_text(ply, MeshFormat::ply), "ascii ply");
    expect_nonmanifold_kept(read_mesh(gzip(bobj_raw(nonmanifold_positions, {}, tris)), MeshFormat::bobj, "fixture"),
                            "hand-made bobj");

    TriangleMesh mesh;
    mesh.positions = nonmanifold_positions;
    mesh.triangles = nonmanifold_triangles;
    for (MeshFormat format : {MeshFormat::obj, MeshFormat::ply, MeshFormat::bobj})
        expect_nonmanifold_kept(read_mesh(encode_mesh(mesh, format), format, "fixture"),
                                std::string("written ") + std::string(format_name(format)));
}

// ------------------------------------------------------------------------------------------------
// Hostile input in general

TEST(MeshReaders, RandomBytesThrowInputErrorInEveryFormat)
{
    std::mt19937 rng(12345);
    for (MeshFormat format : {MeshFormat::obj, MeshFormat::ply, MeshFormat::off, MeshFormat::stl, MeshFormat::bobj}) {
        for (int trial = 0; trial < 300; ++trial) {
            std::vector<std::byte> bytes(rng() % 600);
            for (auto& b : bytes) b = static_cast<std::byte>(rng());
            const std::string context = std::string(format_name(format)) + " trial " + std::to_string(trial);
            const std::string e = bytes_error(bytes, format);
            if (bytes.empty()) {
                EXPECT_EQ(e, "fixture: the file is empty") << context;
                continue;
            }
            // What random bytes break first: the magic word or header keyword of each format, a
            // statement that does not start like one (OBJ), or the binary STL size rule.
            expect_located_problem(e, {"not a PLY file", "not an OFF file", "not an STL file", "not a gzip stream",
                                       "where an OBJ statement should start", "expected", "malformed", "claims",
                                       "the mesh has no vertices"},
                                   context);
        }
    }
}

TEST(MeshReaders, QuotedFileTextIsPrintableAscii)
{
    // Binary bytes exactly where each reader quotes the file: a header word, a keyword, a name.
    const std::string binary = "\x01\xff\xfe\x80\x1b[31m";
    const std::vector<std::pair<MeshFormat, std::string>> cases = {
        {MeshFormat::off, binary + "OFF\n3 1 0\n"},
        {MeshFormat::stl, "solid s\n" + binary + "\n"},
        {MeshFormat::stl, "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n" + binary + "\n"},
        {MeshFormat::obj, "v 0 0 0\n" + binary + "\n"},
        {MeshFormat::obj, "v 0 0 0 " + binary + "\n"},
        {MeshFormat::ply, "ply\nformat " + binary + " 1.0\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\n" + binary + "\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\nelement vertex " + binary + "\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\nelement " + binary + " 1\nelement " + binary + " 1\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\nelement vertex 1\nproperty " + binary + " x\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\nelement vertex 1\nproperty list " + binary + " int x\n"},
        {MeshFormat::ply, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                          "property float " + binary + "\nproperty float " + binary + "\nend_header\n"},
        {MeshFormat::ply, "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                          "property float z\nproperty list uchar float " + binary + "\nend_header\n" + std::string(12, '\0') + "\xc8"},
    };
    for (const auto& [format, text] : cases) {
        const std::string e = text_error(text, format);
        EXPECT_TRUE(printable_ascii(e)) << e;
        EXPECT_THAT(e, HasSubstr("?")) << "the binary bytes were not quoted: " << e;
    }
}

TEST(MeshReaders, RandomBodiesAfterValidHeadersNeverCrash)
{
    // A random body may by chance decode (a binary PLY of the right size with in-range indices), so
    // only "InputError or a valid mesh" is required.
    const std::string ply_header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                   "property float y\nproperty float z\nelement face 2\nproperty list uchar uchar vertex_indices\n"
                                   "end_header\n";
    std::mt19937 rng(777);
    for (int trial = 0; trial < 2000; ++trial) {
        for (MeshFormat format : {MeshFormat::ply, MeshFormat::obj, MeshFormat::off, MeshFormat::stl}) {
            std::string head = format == MeshFormat::ply   ? ply_header
                               : format == MeshFormat::obj ? "v 0 0 0\nv 1 0 0\nv 0 1 0\nf "
                               : format == MeshFormat::off ? "OFF\n3 1 0\n"
                                                           : "solid s\nfacet normal 0 0 1\nouter loop\nvertex ";
            ByteSink s;
            s.text(head);
            const std::size_t n = rng() % 64;
            const char alphabet[] = "0123456789 -+.e\n/#nainf";
            for (std::size_t i = 0; i < n; ++i)
                s.bytes.push_back(trial % 2 ? static_cast<std::byte>(rng()) : static_cast<std::byte>(alphabet[rng() % (sizeof alphabet - 1)]));
            try {
                const TriangleMesh m = read_mesh(s.bytes, format, "fixture");
                EXPECT_NO_THROW(validate(m, "result"));
                EXPECT_GT(m.face_count(), 0u);
            } catch (const InputError&) {
            }
        }
    }
}

TEST(MeshReaders, MutatedValidFilesNeverCrash)
{
    // Flipped bytes in every format's valid encoding: either InputError or a mesh that validates.
    const TriangleMesh sphere = test::icosphere(1);
    const std::vector<std::pair<MeshFormat, std::vector<std::byte>>> inputs = {
        {MeshFormat::obj, encode_mesh(sphere, MeshFormat::obj)},
        {MeshFormat::ply, encode_mesh(sphere, MeshFormat::ply)},
        {MeshFormat::bobj, encode_mesh(sphere, MeshFormat::bobj)},
        {MeshFormat::bobj, gzip(gunzip_all(encode_mesh(sphere, MeshFormat::bobj)))},
        {MeshFormat::ply, tricky_ply("ascii")},
        {MeshFormat::ply, tricky_ply("binary_big_endian")},
        {MeshFormat::stl, bytes_of(two_facets_ascii)},
        {MeshFormat::off, bytes_of("OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n4 0 1 2 3\n3 3 2 4\n")}};
    std::mt19937 rng(4242);
    for (const auto& [format, valid] : inputs) {
        for (int trial = 0; trial < 400; ++trial) {
            std::vector<std::byte> bytes = valid;
            const int flips = 1 + static_cast<int>(rng() % 4);
            for (int k = 0; k < flips; ++k) bytes[rng() % bytes.size()] = static_cast<std::byte>(rng());
            try {
                const TriangleMesh m = read_mesh(bytes, format, "fixture");
                EXPECT_NO_THROW(validate(m, "result"));
            } catch (const InputError& e) {
                EXPECT_THAT(e.what(), HasSubstr("fixture"));
            }
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Writers

/// An icosphere with normals, a scalar and a 2-component attribute, and coordinates that stress
/// shortest float printing.
TriangleMesh rich_mesh()
{
    TriangleMesh m = test::icosphere(2, 1.0f / 3.0f, {0.1f, -7e-3f, 12345.678f});
    m.positions[0] = {std::numeric_limits<float>::denorm_min(), -0.0f, std::numeric_limits<float>::max()};
    m.positions[1] = {std::numeric_limits<float>::min(), -std::numeric_limits<float>::max(), 1e-38f};
    m.positions[2] = {0.1f, 16777217.0f, -3.4e-5f};
    VertexAttribute normal{"normal", 3, {}}, curvature{"curvature", 1, {}}, uv{"uv", 2, {}};
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        const Vec3f n = normalized(m.positions[v] - Vec3f{0.1f, -7e-3f, 12345.678f});
        normal.values.insert(normal.values.end(), {n.x, n.y, n.z});
        curvature.values.push_back(1.0f / (1.0f + float(v)));
        uv.values.insert(uv.values.end(), {float(v) / 7.0f, -float(v) * 1e-7f});
    }
    m.set_attribute(normal);
    m.set_attribute(curvature);
    m.set_attribute(uv);
    return m;
}

TEST(MeshWriters, ObjRoundTripIsBitExact)
{
    const TriangleMesh m = rich_mesh();
    const TriangleMesh back = read_mesh(encode_mesh(m, MeshFormat::obj), MeshFormat::obj, "written");
    expect_same_bits(back.positions, m.positions);
    EXPECT_EQ(back.triangles, m.triangles);
    ASSERT_NE(back.find_attribute("normal"), nullptr);
    expect_same_values(back.find_attribute("normal")->values, m.find_attribute("normal")->values);
    EXPECT_EQ(back.attributes.size(), 1u);  // OBJ carries normals only
}

TEST(MeshWriters, ObjWithoutNormalsWritesPlainFaces)
{
    const TriangleMesh m = test::icosphere(0);
    const auto bytes = encode_mesh(m, MeshFormat::obj);
    const std::string text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    EXPECT_THAT(text, HasSubstr("\nf 1 12 6\n"));
    EXPECT_EQ(text.find("vn"), std::string::npos);
    EXPECT_EQ(text.find("//"), std::string::npos);
}

TEST(MeshWriters, PlyRoundTripKeepsEveryAttributeExactly)
{
    const TriangleMesh m = rich_mesh();
    const auto bytes = encode_mesh(m, MeshFormat::ply);
    const std::string head(reinterpret_cast<const char*>(bytes.data()), 400);
    EXPECT_THAT(head, HasSubstr("format binary_little_endian 1.0\n"));
    EXPECT_THAT(head, HasSubstr("property float nx\nproperty float ny\nproperty float nz\n"));
    EXPECT_THAT(head, HasSubstr("property float curvature\n"));
    EXPECT_THAT(head, HasSubstr("property float uv_0\nproperty float uv_1\n"));
    const TriangleMesh back = read_mesh(bytes, MeshFormat::ply, "written");
    expect_same_bits(back.positions, m.positions);
    EXPECT_EQ(back.triangles, m.triangles);
    ASSERT_EQ(back.attributes.size(), 3u);
    for (const auto& a : m.attributes) {
        const VertexAttribute* b = back.find_attribute(a.name);
        ASSERT_NE(b, nullptr) << a.name;
        EXPECT_EQ(b->components, a.components) << a.name;
        expect_same_values(b->values, a.values);
    }
    // The binary layout: header, then 3 + 3 + 1 + 2 floats per vertex, then 13 bytes per face.
    const std::size_t header = std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()).find("end_header\n") + 11;
    EXPECT_EQ(bytes.size(), header + m.vertex_count() * 9 * 4 + m.face_count() * 13);
}

TEST(MeshWriters, BobjRoundTripIsExact)
{
    const TriangleMesh m = rich_mesh();
    const auto gz = encode_mesh(m, MeshFormat::bobj);
    const TriangleMesh back = read_mesh(gz, MeshFormat::bobj, "written");
    expect_same_bits(back.positions, m.positions);
    EXPECT_EQ(back.triangles, m.triangles);
    expect_same_values(back.find_attribute("normal")->values, m.find_attribute("normal")->values);

    // The layout checked byte by byte, independently of the reader.
    const auto raw = gunzip_all(gz);
    ASSERT_EQ(raw.size(), 12 + 24 * m.vertex_count() + 12 * m.face_count());
    std::int32_t nv = 0;
    std::memcpy(&nv, raw.data(), 4);
    EXPECT_EQ(static_cast<std::size_t>(nv), m.vertex_count());
}

TEST(MeshWriters, BobjComputesAreaWeightedNormalsWhenNoneExist)
{
    const TriangleMesh sphere = test::icosphere(2);
    const TriangleMesh back = read_mesh(encode_mesh(sphere, MeshFormat::bobj), MeshFormat::bobj, "written");
    const VertexAttribute* n = back.find_attribute("normal");
    ASSERT_NE(n, nullptr);
    for (std::size_t v = 0; v < sphere.vertex_count(); ++v) {
        const Vec3f nv{n->values[3 * v], n->values[3 * v + 1], n->values[3 * v + 2]};
        EXPECT_NEAR(norm(nv), 1.0f, 1e-5f);
        EXPECT_GT(dot(nv, sphere.positions[v]), 0.99f) << v;  // outward, close to the radial direction
    }
}

TEST(MeshWriters, WriteMeshIsAtomicAndReadable)
{
    const fs::path dir = fs::temp_directory_path() / ("stsculpt_mesh_io_write_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const TriangleMesh m = rich_mesh();
    for (MeshFormat f : {MeshFormat::obj, MeshFormat::ply, MeshFormat::bobj}) {
        const fs::path file = dir / (std::string("frame_0001.") + (f == MeshFormat::bobj ? "bobj.gz" : std::string(format_name(f))));
        write_mesh(file, test::icosphere(0), f);  // replaced by the next write
        write_mesh(file, m, f);
        const TriangleMesh back = read_mesh(file);
        expect_same_bits(back.positions, m.positions);
        EXPECT_EQ(back.triangles, m.triangles);
    }
    std::size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        ++files;
        EXPECT_EQ(entry.path().filename().string().front(), 'f') << "left over: " << entry.path();
    }
    EXPECT_EQ(files, 3u);
    EXPECT_THROW(write_mesh(dir / "missing" / "x.obj", m, MeshFormat::obj), IoError);
    EXPECT_THROW(encode_mesh(m, MeshFormat::off), UsageError);
    TriangleMesh broken = test::icosphere(0);
    broken.triangles[0][0] = 99;
    EXPECT_THROW(encode_mesh(broken, MeshFormat::ply), InputError);
    fs::remove_all(dir);
}

TEST(MeshFiles, ReadMeshByPathDispatchesAndReportsMissingFiles)
{
    const fs::path dir = fs::temp_directory_path() / ("stsculpt_mesh_io_path_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    {
        std::ofstream(dir / "square.OFF") << "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        std::ofstream(dir / "square.txt") << "OFF\n";
        std::ofstream(dir / "bad.obj") << "v 0 0 0\nf 1 2 3\n";
    }
    EXPECT_EQ(read_mesh(dir / "square.OFF").triangles, quad_fan);
    std::string e = input_error([&] { read_mesh(dir / "square.txt"); });
    EXPECT_THAT(e, HasSubstr("square.txt"));
    EXPECT_THAT(e, HasSubstr("unknown mesh file extension"));
    e = input_error([&] { read_mesh(dir / "bad.obj"); });
    EXPECT_THAT(e, HasSubstr((dir / "bad.obj").string() + ": line 2:"));
    EXPECT_THROW(read_mesh(dir / "absent.obj"), IoError);
    EXPECT_THROW(read_file_bytes(dir), IoError);
    EXPECT_EQ(read_file_bytes(dir / "square.txt").size(), 4u);
    fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------
// OpenMesh bridge

TEST(OpenMeshBridge, RoundTripAndRefusedNonManifoldFaces)
{
    TriangleMesh sphere = test::icosphere(1);
    VertexAttribute normal{"normal", 3, {}};
    for (const Vec3f& p : sphere.positions) normal.values.insert(normal.values.end(), {p.x, p.y, p.z});
    sphere.set_attribute(normal);
    std::size_t refused = 99;
    const OpenMeshTriMesh om = to_openmesh(sphere, &refused);
    EXPECT_EQ(refused, 0u);
    EXPECT_EQ(om.n_vertices(), sphere.vertex_count());
    EXPECT_EQ(om.n_faces(), sphere.face_count());
    EXPECT_EQ(om.n_edges(), sphere.face_count() * 3 / 2);  // closed: every edge has two faces
    const TriangleMesh back = from_openmesh(om);
    EXPECT_EQ(back.positions, sphere.positions);
    EXPECT_EQ(back.triangles, sphere.triangles);
    ASSERT_NE(back.find_attribute("normal"), nullptr);
    EXPECT_EQ(back.find_attribute("normal")->values, normal.values);

    // Three triangles on one edge: OpenMesh's halfedges hold two of them.
    TriangleMesh fin;
    fin.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
    fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    to_openmesh(fin, &refused);
    EXPECT_EQ(refused, 1u);
}

// ------------------------------------------------------------------------------------------------
// Real data

struct BobjCounts {
    std::size_t vertices = 0, triangles = 0, degenerate = 0;
};

/// Reads the counts with zlib's own gzread, independently of the library's reader.
BobjCounts bobj_counts(const fs::path& file)
{
    BobjCounts c;
    gzFile gz = gzopen(file.c_str(), "rb");
    EXPECT_NE(gz, nullptr);
    std::int32_t n = 0;
    gzread(gz, &n, 4);
    c.vertices = static_cast<std::size_t>(n);
    std::vector<char> skip(static_cast<std::size_t>(n) * 12);
    gzread(gz, skip.data(), static_cast<unsigned>(skip.size()));
    gzread(gz, &n, 4);
    skip.resize(static_cast<std::size_t>(n) * 12);
    gzread(gz, skip.data(), static_cast<unsigned>(skip.size()));
    gzread(gz, &n, 4);
    c.triangles = static_cast<std::size_t>(n);
    std::vector<std::int32_t> tris(c.triangles * 3);
    EXPECT_EQ(gzread(gz, tris.data(), static_cast<unsigned>(tris.size() * 4)), static_cast<int>(tris.size() * 4));
    for (std::size_t t = 0; t < c.triangles; ++t)
        if (tris[3 * t] == tris[3 * t + 1] || tris[3 * t + 1] == tris[3 * t + 2] || tris[3 * t] == tris[3 * t + 2]) ++c.degenerate;
    char extra;
    EXPECT_EQ(gzread(gz, &extra, 1), 0);
    gzclose(gz);
    return c;
}

void check_bobj_sequence(const fs::path& dir, std::size_t expected_frames)
{
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    std::size_t frames = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (format_from_path(entry.path()) != MeshFormat::bobj) continue;
        ++frames;
        const BobjCounts c = bobj_counts(entry.path());
        ReadReport report;
        const TriangleMesh m = read_mesh(entry.path(), {}, &report);
        EXPECT_EQ(m.vertex_count(), c.vertices) << entry.path();
        EXPECT_EQ(m.face_count(), c.triangles - c.degenerate) << entry.path();
        EXPECT_EQ(report.degenerate_faces_dropped, c.degenerate) << entry.path();
        const VertexAttribute* n = m.find_attribute("normal");
        ASSERT_NE(n, nullptr);
        EXPECT_EQ(n->vertex_count(), c.vertices);
        EXPECT_LE(m.memory_bytes(), m.raw_bytes() * 3 / 2) << entry.path();
    }
    EXPECT_EQ(frames, expected_frames);
}

TEST(RealData, EverySplashFlip64FrameReads)
{
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    check_bobj_sequence(test::shared_data("splash-flip-64"), 48);
}
TEST(RealData, EverySplashFlip32FrameReads) { check_bobj_sequence(test::repo_data("splash-flip-32"), 30); }

TEST(RealData, EveryOceanFrameReadsWithItsQuadsSplit)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    const fs::path dir = test::shared_data("ocean-tessendorf");
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    std::size_t frames = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".ply") continue;
        ++frames;
        // The header read textually, then the face lists walked by a minimal loop of our own.
        std::ifstream in(entry.path(), std::ios::binary);
        std::string line;
        std::size_t vertices = 0, faces = 0, vertex_props = 0;
        bool in_vertex = false;
        while (std::getline(in, line) && line != "end_header") {
            if (line.rfind("element vertex ", 0) == 0) { vertices = std::stoul(line.substr(15)); in_vertex = true; }
            else if (line.rfind("element face ", 0) == 0) { faces = std::stoul(line.substr(13)); in_vertex = false; }
            else if (line.rfind("property float ", 0) == 0 && in_vertex) ++vertex_props;
        }
        ASSERT_EQ(vertex_props, 3u) << "the test assumes x y z float vertices";
        std::vector<float> xyz(vertices * 3);
        in.read(reinterpret_cast<char*>(xyz.data()), static_cast<std::streamsize>(xyz.size() * 4));
        std::size_t expected_triangles = 0, quads = 0;
        for (std::size_t f = 0; f < faces; ++f) {
            unsigned char n = 0;
            in.read(reinterpret_cast<char*>(&n), 1);
            in.ignore(4 * n);
            expected_triangles += n - 2u;
            quads += n == 4;
        }
        ASSERT_TRUE(in.good());
        ReadReport report;
        const TriangleMesh m = read_mesh(entry.path(), {}, &report);
        EXPECT_EQ(m.vertex_count(), vertices);
        EXPECT_EQ(m.vertex_count(), 145u * 145u);
        EXPECT_EQ(m.face_count(), expected_triangles);
        EXPECT_EQ(report.polygons_triangulated, quads);
        EXPECT_EQ(m.positions.back(), (Vec3f{xyz[xyz.size() - 3], xyz[xyz.size() - 2], xyz[xyz.size() - 1]}));
    }
    EXPECT_EQ(frames, 48u);
}

} // namespace
} // namespace stsculpt
