// Fuzz target of the feature file decoder (feature_file.h): any byte string either decodes or
// throws InputError; a decoded clip meets every precondition of encode_clip, and re-encoding what
// that encoding decodes to gives the same bytes. Each input is decoded twice: as it is, and
// "sealed" (the header's body length and CRC-32 rewritten to match), since a random mutation
// almost never keeps the checksum right and the sections behind it would otherwise go unfuzzed.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/representation/feature_file.h"

namespace {

using namespace stsculpt;

void decode_and_reencode(std::span<const std::byte> bytes)
{
    Clip clip;
    try {
        clip = decode_clip(bytes, "fuzz");
    } catch (const InputError&) {
        return;
    }
    const std::vector<std::byte> once = encode_clip(clip);  // throws (and fails the run) if \post is broken
    const std::vector<std::byte> twice = encode_clip(decode_clip(once, "re-encoded"));
    if (once != twice) std::abort();
}

/// The input with body_length (u64 at 16) and crc (u32 at 24, over bytes 0..23 and the body) set
/// as proto/feature-file.md specifies, little endian.
std::vector<std::byte> sealed(const std::uint8_t* data, std::size_t size)
{
    std::vector<std::byte> b(reinterpret_cast<const std::byte*>(data), reinterpret_cast<const std::byte*>(data) + size);
    const std::uint64_t body = size - 28;
    for (int i = 0; i < 8; ++i) b[16 + i] = std::byte((body >> (8 * i)) & 0xff);
    const auto* p = reinterpret_cast<const Bytef*>(b.data());
    uLong crc = crc32(0L, p, 24);
    crc = crc32(crc, p + 28, static_cast<uInt>(body));
    for (int i = 0; i < 4; ++i) b[24 + i] = std::byte((crc >> (8 * i)) & 0xff);
    return b;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    decode_and_reencode(std::span(reinterpret_cast<const std::byte*>(data), size));
    if (size >= 28) decode_and_reencode(sealed(data, size));
    return 0;
}
