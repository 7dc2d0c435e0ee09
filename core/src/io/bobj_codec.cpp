// Mantaflow's `.bobj.gz` (writeBobjFile): a gzip stream of little-endian int32 nV, nV float3
// positions, int32 nN, nN float3 normals, int32 nT, nT int3 triangles.

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "io/byte_reader.h"
#include "io/format_codecs.h"
#include "io/mesh_assembler.h"
#include "stsculpt/geometry/normals.h"

namespace stsculpt::io_detail {
namespace {

constexpr std::string_view decompressed_note = "offset in the decompressed stream";

bool has_gzip_magic(Bytes b, std::size_t at)
{
    return b.size() >= at + 2 && b[at] == std::byte{0x1f} && b[at + 1] == std::byte{0x8b};
}

struct InflateStream {
    z_stream zs{};
    InflateStream()
    {
        if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) throw std::bad_alloc();
    }
    ~InflateStream() { inflateEnd(&zs); }
    InflateStream(const InflateStream&) = delete;
    InflateStream& operator=(const InflateStream&) = delete;
};

/// The decompressed bytes of a (possibly multi-member) gzip stream. The buffer grows only as data
/// actually comes out of zlib, so a hostile header cannot make it allocate ahead of the data.
std::vector<std::byte> gunzip(Bytes in, std::string_view source, std::size_t max_bytes)
{
    auto fail = [&](std::size_t offset, std::string problem) {
        throw InputError(std::string(source), InputLocation::byte(offset), std::move(problem));
    };
    if (!has_gzip_magic(in, 0)) fail(0, "not a gzip stream (a .bobj.gz frame starts with bytes 1f 8b)");

    InflateStream stream;
    z_stream& zs = stream.zs;
    // Liquid meshes compress about 2-3x; starting at 4x usually avoids any regrowth.
    std::vector<std::byte> out;
    out.resize(std::min<std::size_t>(max_bytes + 1, std::max<std::size_t>(in.size() * 4, 1 << 16)));
    std::size_t produced = 0, consumed = 0;
    for (;;) {
        if (produced == out.size()) {
            if (produced > max_bytes)
                fail(consumed, "decompresses to more than " + std::to_string(max_bytes) +
                                   " bytes (ReadOptions::max_decompressed_bytes)");
            out.resize(std::min<std::size_t>(max_bytes + 1, out.size() * 2));
        }
        const std::size_t in_chunk = std::min<std::size_t>(in.size() - consumed, UINT_MAX);
        const std::size_t out_chunk = std::min<std::size_t>(out.size() - produced, UINT_MAX);
        zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data() + consumed));
        zs.avail_in = static_cast<uInt>(in_chunk);
        zs.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
        zs.avail_out = static_cast<uInt>(out_chunk);
        const int ret = inflate(&zs, Z_NO_FLUSH);
        consumed += in_chunk - zs.avail_in;
        produced += out_chunk - zs.avail_out;
        if (ret == Z_STREAM_END) {
            if (consumed == in.size()) break;
            if (!has_gzip_magic(in, consumed))
                fail(consumed, std::to_string(in.size() - consumed) + " bytes after the end of the gzip stream");
            if (inflateReset(&zs) != Z_OK) throw std::bad_alloc();
            continue;
        }
        if (ret == Z_MEM_ERROR) throw std::bad_alloc();
        if (ret == Z_DATA_ERROR || ret == Z_NEED_DICT || ret == Z_STREAM_ERROR)
            fail(consumed, std::string("corrupt gzip data: ") + (zs.msg ? zs.msg : "invalid deflate stream"));
        if (consumed == in.size() && zs.avail_out != 0) fail(in.size(), "truncated gzip stream");
        if (produced > max_bytes)
            fail(consumed, "decompresses to more than " + std::to_string(max_bytes) +
                               " bytes (ReadOptions::max_decompressed_bytes)");
    }
    if (produced > max_bytes)
        fail(consumed, "decompresses to more than " + std::to_string(max_bytes) + " bytes (ReadOptions::max_decompressed_bytes)");
    out.resize(produced);
    return out;
}

/// Reads an int32 count and checks it against the limit and the bytes left for `item_bytes` each.
std::size_t read_count(ByteReader& r, std::string_view what, std::size_t item_bytes, std::size_t limit)
{
    const std::size_t at = r.offset();
    const auto n = r.read<std::int32_t>(std::string(what) + " count");
    if (n < 0) r.fail_at(at, "negative " + std::string(what) + " count " + std::to_string(n));
    const auto count = static_cast<std::size_t>(n);
    if (count > limit)
        r.fail_at(at, std::string(what) + " count " + std::to_string(count) + " exceeds ReadOptions::max_elements (" +
                          std::to_string(limit) + ")");
    if (count > r.remaining() / item_bytes)
        r.fail_at(at, "truncated: the header claims " + std::to_string(count) + " " + std::string(what) + ", which need " +
                          std::to_string(count * item_bytes) + " bytes, only " + std::to_string(r.remaining()) + " remain");
    return count;
}

template <class T>
void copy_le_array(T* dst, const std::byte* src, std::size_t count)
{
    if (count == 0) return;  // dst may be null then, which memcpy does not allow
    std::memcpy(dst, src, count * sizeof(T));
    if constexpr (std::endian::native == std::endian::big) {
        auto* words = reinterpret_cast<std::uint32_t*>(dst);
        for (std::size_t i = 0; i < count * sizeof(T) / 4; ++i) words[i] = byteswapped(words[i]);
    }
}

void store_le_u32(std::byte* p, std::uint32_t v)
{
    if constexpr (std::endian::native == std::endian::big) v = byteswapped(v);
    std::memcpy(p, &v, 4);
}

} // namespace

TriangleMesh read_bobj(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    const std::vector<std::byte> raw = gunzip(bytes, source, options.max_decompressed_bytes);
    MeshAssembler out(source, options, report);
    ByteReader r(raw, source, 0, decompressed_note);
    const std::size_t limit = element_limit(options);

    const std::size_t nv = read_count(r, "vertices", 12, limit);
    if (nv == 0) r.fail_at(0, "the mesh has no vertices");
    std::vector<Vec3f>& positions = out.mesh.positions;
    const std::size_t positions_at = r.offset();
    positions.resize(nv);
    copy_le_array(positions.data(), r.here(), nv);
    r.skip(nv * 12, "positions");
    for (std::size_t v = 0; v < nv; ++v)
        if (!is_finite(positions[v]))
            r.fail_at(positions_at + 12 * v, "vertex " + std::to_string(v) + " has a non-finite coordinate");

    const std::size_t normals_at = r.offset();
    const std::size_t nn = read_count(r, "normals", 12, limit);
    if (nn != 0 && nn != nv)
        r.fail_at(normals_at, "normal count " + std::to_string(nn) + " disagrees with vertex count " + std::to_string(nv));
    if (nn != 0) {
        VertexAttribute normal{"normal", 3, {}};
        normal.values.resize(nn * 3);
        copy_le_array(normal.values.data(), r.here(), nn * 3);
        r.skip(nn * 12, "normals");
        out.mesh.attributes.push_back(std::move(normal));
    }

    const std::size_t nt = read_count(r, "triangles", 12, limit);
    const std::size_t triangles_at = r.offset();
    std::vector<Triangle>& triangles = out.mesh.triangles;
    triangles.resize(nt);
    copy_le_array(triangles.data(), r.here(), nt);
    r.skip(nt * 12, "triangles");
    std::size_t kept = 0;
    for (std::size_t t = 0; t < nt; ++t) {
        const Triangle tri = triangles[t];
        for (int c = 0; c < 3; ++c)
            // A negative int32 reads as a huge uint32, so one comparison covers both ends.
            if (tri[c] >= nv)
                r.fail_at(triangles_at + 12 * t + 4 * c,
                          "triangle " + std::to_string(t) + " references vertex " +
                              std::to_string(static_cast<std::int32_t>(tri[c])) + " but the mesh has " +
                              std::to_string(nv) + " vertices");
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
            ++out.report().degenerate_faces_dropped;
            continue;
        }
        triangles[kept++] = tri;
    }
    triangles.resize(kept);
    if (r.remaining() != 0)
        r.fail(std::to_string(r.remaining()) + " bytes after the last triangle: the counts disagree with the data");
    return out.finish(InputLocation::byte(r.offset()));
}

std::vector<std::byte> encode_bobj(const TriangleMesh& mesh)
{
    const VertexAttribute* given = mesh.find_attribute("normal");
    std::vector<Vec3f> computed;
    const float* normals = nullptr;
    if (given && given->components == 3 && given->values.size() == mesh.positions.size() * 3) {
        normals = given->values.data();
    } else {
        computed = vertex_normals(mesh);
        normals = computed.empty() ? nullptr : &computed.front().x;
    }
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    // zlib's avail_in is 32-bit; 2^32 bytes is far beyond any liquid frame.
    if (12 + 24 * nv + 12 * nt > std::numeric_limits<uInt>::max())
        throw UsageError("a mesh this large (" + std::to_string(nv) + " vertices) does not fit one .bobj.gz stream");

    std::vector<std::byte> raw(12 + 24 * nv + 12 * nt);
    std::byte* p = raw.data();
    auto put_words = [&](const void* src, std::size_t words) {
        if (words == 0) return;
        std::memcpy(p, src, words * 4);
        if constexpr (std::endian::native == std::endian::big)
            for (std::size_t i = 0; i < words; ++i) {
                std::uint32_t w;
                std::memcpy(&w, p + 4 * i, 4);
                store_le_u32(p + 4 * i, w);
            }
        p += words * 4;
    };
    store_le_u32(p, static_cast<std::uint32_t>(nv)), p += 4;
    put_words(mesh.positions.data(), 3 * nv);
    store_le_u32(p, static_cast<std::uint32_t>(nv)), p += 4;
    put_words(normals, 3 * nv);
    store_le_u32(p, static_cast<std::uint32_t>(nt)), p += 4;
    put_words(mesh.triangles.data(), 3 * nt);

    z_stream zs{};
    // Fastest level: float data barely compresses better at higher levels, and export speed matters.
    if (deflateInit2(&zs, Z_BEST_SPEED, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw std::bad_alloc();
    std::vector<std::byte> gz(deflateBound(&zs, static_cast<uLong>(raw.size())));
    zs.next_in = reinterpret_cast<Bytef*>(raw.data());
    zs.avail_in = static_cast<uInt>(raw.size());
    zs.next_out = reinterpret_cast<Bytef*>(gz.data());
    zs.avail_out = static_cast<uInt>(gz.size());
    const int ret = deflate(&zs, Z_FINISH);
    const std::size_t written = gz.size() - zs.avail_out;
    deflateEnd(&zs);
    if (ret != Z_STREAM_END) throw Error("gzip compression failed");
    gz.resize(written);
    return gz;
}

} // namespace stsculpt::io_detail
