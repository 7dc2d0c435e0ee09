// Fuzz target of one mesh reader (STSCULPT_FUZZ_FORMAT: obj, ply, off, stl, bobj), through the
// in-memory entry point the frame store and the uploads use. Contract (mesh_io.h): any byte string
// either reads as a mesh that validate() accepts, or throws InputError. For bobj each input is
// read twice: as the file, and gzip-compressed first as the stream inside the file, since a random
// mutation of a gzip file almost never gets past its CRC and the layout behind it would otherwise
// go unfuzzed.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"

namespace {

using namespace stsculpt;

void read(std::span<const std::byte> bytes)
{
    // Small limits keep each run fast; hostile counts are refused against the bytes anyway.
    const ReadOptions options{.max_elements = std::size_t{1} << 20, .max_decompressed_bytes = std::size_t{64} << 20};
    try {
        const TriangleMesh mesh = read_mesh(bytes, MeshFormat::STSCULPT_FUZZ_FORMAT, "fuzz", options);
        validate(mesh, "fuzz");  // a read mesh keeps the TriangleMesh invariant
    } catch (const InputError&) {
    }
}

[[maybe_unused]] std::vector<std::byte> gzipped(const std::uint8_t* data, std::size_t size)
{
    z_stream z{};
    if (deflateInit2(&z, 1, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) std::abort();
    std::vector<std::byte> out(deflateBound(&z, static_cast<uLong>(size)) + 32);
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = static_cast<uInt>(size);
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) std::abort();
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    read(std::span(reinterpret_cast<const std::byte*>(data), size));
    if (MeshFormat::STSCULPT_FUZZ_FORMAT == MeshFormat::bobj) read(gzipped(data, size));
    return 0;
}
