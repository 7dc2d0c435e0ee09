// Mantaflow's `.bobj.gz` (writeBobjFile): a gzip stream of little-endian int32 nV, nV float3
// positions, int32 nN, nN float3 normals, int32 nT, nT int3 triangles.

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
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

/// deflate's largest expansion (zlib's technical notes): a count claiming more decompressed bytes
/// than this many times the compressed size cannot be backed by data, whatever the data are.
constexpr std::size_t max_deflate_ratio = 1032;

/// A (possibly multi-member) gzip stream inflated on demand, so that the reader takes exactly the
/// bytes its checked counts imply and stops at the first byte beyond them: a small file that
/// inflates to gigabytes costs no more than the mesh its header describes.
class GzipStream {
public:
    GzipStream(Bytes in, std::string_view source, std::size_t* inflated_counter)
        : in_(in), source_(source), counter_(inflated_counter)
    {
        if (!has_gzip_magic(in, 0)) fail_file(0, "not a gzip stream (a .bobj.gz frame starts with bytes 1f 8b)");
    }

    /// Inflates up to `n` bytes into `dst`; fewer only where the stream ends.
    std::size_t inflate_some(std::byte* dst, std::size_t n)
    {
        std::size_t got = 0;
        while (got < n && !ended_) {
            const std::size_t in_chunk = std::min<std::size_t>(in_.size() - consumed_, UINT_MAX);
            const std::size_t out_chunk = std::min<std::size_t>(n - got, UINT_MAX);
            zs_.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in_.data() + consumed_));
            zs_.avail_in = static_cast<uInt>(in_chunk);
            zs_.next_out = reinterpret_cast<Bytef*>(dst + got);
            zs_.avail_out = static_cast<uInt>(out_chunk);
            const int ret = inflate(&zs_, Z_NO_FLUSH);
            consumed_ += in_chunk - zs_.avail_in;
            got += out_chunk - zs_.avail_out;
            produced_ += out_chunk - zs_.avail_out;
            if (counter_) *counter_ = produced_;
            if (ret == Z_STREAM_END) {
                if (consumed_ == in_.size()) {
                    ended_ = true;
                } else {
                    if (!has_gzip_magic(in_, consumed_))
                        fail_file(consumed_, std::to_string(in_.size() - consumed_) + " bytes after the end of the gzip stream");
                    if (inflateReset(&zs_) != Z_OK) throw std::bad_alloc();
                }
                continue;
            }
            if (ret == Z_MEM_ERROR) throw std::bad_alloc();
            if (ret == Z_DATA_ERROR || ret == Z_NEED_DICT || ret == Z_STREAM_ERROR)
                fail_file(consumed_, std::string("corrupt gzip data: ") + (zs_.msg ? zs_.msg : "invalid deflate stream"));
            if (consumed_ == in_.size() && zs_.avail_out != 0) fail_file(in_.size(), "truncated gzip stream");
        }
        return got;
    }

    std::size_t produced() const { return produced_; }
    std::size_t compressed_size() const { return in_.size(); }

private:
    [[noreturn]] void fail_file(std::size_t offset, std::string problem) const
    {
        throw InputError(std::string(source_), InputLocation::byte(offset), std::move(problem));
    }

    Bytes in_;
    std::string_view source_;
    std::size_t* counter_;
    InflateStream stream_;
    z_stream& zs_ = stream_.zs;
    std::size_t consumed_ = 0, produced_ = 0;
    bool ended_ = false;
};

/// Reads the decompressed bobj layout from a GzipStream, checking every count before it sizes
/// anything: against the element limit, against ReadOptions::max_decompressed_bytes and against
/// what the compressed bytes can possibly expand to.
class BobjStream {
public:
    BobjStream(GzipStream& z, std::string_view source, const ReadOptions& options)
        : z_(z), source_(source), limit_(element_limit(options)), max_bytes_(options.max_decompressed_bytes)
    {
    }

    std::size_t offset() const { return z_.produced(); }

    [[noreturn]] void fail_at(std::size_t offset, std::string problem) const
    {
        throw InputError(std::string(source_), InputLocation::byte(offset),
                         std::move(problem) + " (" + std::string(decompressed_note) + ")");
    }

    /// Reads an int32 count of items of `item_bytes` each; `bytes_after` is what the layout needs
    /// after these items at least (the remaining count fields).
    std::size_t read_count(std::string_view what, std::size_t item_bytes, std::size_t bytes_after)
    {
        const std::size_t at = offset();
        std::byte word[4];
        const std::size_t got = z_.inflate_some(word, 4);
        if (got < 4)
            fail_at(at + got, "truncated: the " + std::string(what) + " count needs 4 bytes, the stream ends after " +
                                  std::to_string(got));
        std::int32_t n;
        std::memcpy(&n, word, 4);
        if constexpr (std::endian::native == std::endian::big) n = byteswapped(n);
        if (n < 0) fail_at(at, "negative " + std::string(what) + " count " + std::to_string(n));
        const auto count = static_cast<std::size_t>(n);
        if (count > limit_)
            fail_at(at, std::string(what) + " count " + std::to_string(count) + " exceeds ReadOptions::max_elements (" +
                            std::to_string(limit_) + ")");
        // count <= 2^31, so the product fits in 64 bits.
        const std::uint64_t implied = static_cast<std::uint64_t>(offset()) + count * item_bytes + bytes_after;
        if (implied > max_bytes_)
            fail_at(at, "the " + std::string(what) + " count " + std::to_string(count) + " implies a stream of " +
                            std::to_string(implied) + " bytes, more than " + std::to_string(max_bytes_) +
                            " (ReadOptions::max_decompressed_bytes)");
        if (implied > static_cast<std::uint64_t>(z_.compressed_size()) * max_deflate_ratio)
            fail_at(at, "truncated: the header claims " + std::to_string(count) + " " + std::string(what) +
                            ", which need " + std::to_string(count * item_bytes) + " bytes, more than " +
                            std::to_string(z_.compressed_size()) + " compressed bytes can hold");
        expected_size_ = implied;
        return count;
    }

    /// Inflates `count` items of T into `out`, growing it only as the data actually arrive.
    template <class T>
    void read_array(std::vector<T>& out, std::size_t count, std::string_view what)
    {
        const std::size_t at = offset();
        // Start at what the compressed size suggests (liquid frames compress 2-3x), then double:
        // a count that the data do not back never costs more than twice the data that came.
        std::size_t capacity = std::min(count, std::max<std::size_t>(4096, 4 * z_.compressed_size() / sizeof(T)));
        std::size_t filled = 0;
        out.clear();
        while (filled < count) {
            out.resize(capacity);
            const std::size_t want = (capacity - filled) * sizeof(T);
            const std::size_t got = z_.inflate_some(reinterpret_cast<std::byte*>(out.data() + filled), want);
            if (got < want)
                fail_at(offset(), "truncated: the header claims " + std::to_string(count) + " " + std::string(what) + " (" +
                                      std::to_string(count * sizeof(T)) + " bytes from byte " + std::to_string(at) +
                                      "), the stream ends after " + std::to_string(filled * sizeof(T) + got));
            filled = capacity;
            capacity = std::min(count, capacity * 2);
        }
        if constexpr (std::endian::native == std::endian::big) {
            auto* words = reinterpret_cast<std::uint32_t*>(out.data());
            for (std::size_t i = 0; i < count * sizeof(T) / 4; ++i) words[i] = byteswapped(words[i]);
        }
    }

    /// Checks that the stream ends where the counts say it does, looking at most a bounded number
    /// of bytes past that point (so a bomb appended to a valid frame costs no more than that).
    void expect_end()
    {
        constexpr std::size_t look_ahead = std::size_t{1} << 16;
        std::vector<std::byte> tail(look_ahead);
        const std::size_t extra = z_.inflate_some(tail.data(), look_ahead);
        if (extra == 0) return;
        std::byte one;
        const bool more = z_.inflate_some(&one, 1) != 0;
        fail_at(expected_size_, (more ? "more than " : "") + std::to_string(extra) +
                                    " bytes after the last triangle: the counts disagree with the data");
    }

private:
    GzipStream& z_;
    std::string_view source_;
    std::size_t limit_;
    std::size_t max_bytes_;
    std::size_t expected_size_ = 0;
};

void store_le_u32(std::byte* p, std::uint32_t v)
{
    if constexpr (std::endian::native == std::endian::big) v = byteswapped(v);
    std::memcpy(p, &v, 4);
}

} // namespace

TriangleMesh read_bobj(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report)
{
    MeshAssembler out(source, options, report);
    GzipStream z(bytes, source, &out.report().decompressed_bytes);
    BobjStream r(z, source, options);

    // Layout: nV, 12 nV, nN, 12 nN, nT, 12 nT; each count is checked against the rest it implies.
    const std::size_t nv = r.read_count("vertices", 12, 8);
    if (nv == 0) r.fail_at(0, "the mesh has no vertices");
    std::vector<Vec3f>& positions = out.mesh.positions;
    const std::size_t positions_at = r.offset();
    r.read_array(positions, nv, "vertices");
    for (std::size_t v = 0; v < nv; ++v)
        if (!is_finite(positions[v]))
            r.fail_at(positions_at + 12 * v, "vertex " + std::to_string(v) + " has a non-finite coordinate");

    const std::size_t normals_at = r.offset();
    const std::size_t nn = r.read_count("normals", 12, 4);
    if (nn != 0 && nn != nv)
        r.fail_at(normals_at, "normal count " + std::to_string(nn) + " disagrees with vertex count " + std::to_string(nv));
    if (nn != 0) {
        VertexAttribute normal{"normal", 3, {}};
        const std::size_t first = r.offset();
        r.read_array(normal.values, 3 * nn, "normal components");
        for (std::size_t i = 0; i < 3 * nn; ++i)
            if (!std::isfinite(normal.values[i]))
                r.fail_at(first + 4 * i, "normal " + std::to_string(i / 3) + " has a non-finite component");
        out.mesh.attributes.push_back(std::move(normal));
    }

    const std::size_t nt = r.read_count("triangles", 12, 0);
    const std::size_t triangles_at = r.offset();
    std::vector<Triangle>& triangles = out.mesh.triangles;
    r.read_array(triangles, nt, "triangles");
    r.expect_end();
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
