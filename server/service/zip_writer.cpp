// A minimal zip writer for export results (proto/openapi.yaml, exportAnimation: "a job whose result is a zip").
//
// Why our own: libzip is not among the project's Debian packages, and an export only needs the
// simplest form of the format (PKWARE APPNOTE 6.3.x): "stored" entries (method 0, no
// compression; the frames are float arrays that deflate poorly, and bobj frames are gzip already),
// no encryption, no zip64, no data descriptors. Each entry is a local file header + its bytes; a
// central directory and the end-of-central-directory record follow. Every size and offset is
// 32 bit, so the whole archive is refused beyond 4 GiB - 1 and beyond 65535 entries. Timestamps
// are fixed to 1980-01-01 00:00 (the DOS epoch) so that the same frames give the same bytes.
// File names are flagged UTF-8 (general purpose bit 11).

#include "service/zip_writer.h"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <zlib.h>

#include "stsculpt/error.h"

namespace stsculpt::server {

namespace {

void put16(std::vector<std::byte>& out, std::uint32_t v)
{
    out.push_back(std::byte(v & 0xff));
    out.push_back(std::byte((v >> 8) & 0xff));
}

void put32(std::vector<std::byte>& out, std::uint32_t v)
{
    put16(out, v & 0xffff);
    put16(out, v >> 16);
}

void put_name(std::vector<std::byte>& out, const std::string& name)
{
    for (char c : name) out.push_back(std::byte(static_cast<unsigned char>(c)));
}

} // namespace

std::vector<std::byte> make_stored_zip(const std::vector<std::pair<std::string, std::vector<std::byte>>>& files)
{
    constexpr std::uint64_t limit = std::numeric_limits<std::uint32_t>::max();
    if (files.size() > 0xffff) throw UsageError("a zip without zip64 holds at most 65535 files");
    std::uint64_t total = 22;
    for (const auto& [name, data] : files) {
        if (name.empty() || name.size() > 0xffff) throw UsageError("bad zip entry name");
        total += 30 + 46 + 2 * name.size() + data.size();
    }
    if (total > limit) throw UsageError("the export is larger than 4 GiB: export a smaller frame range");

    constexpr std::uint32_t version = 20, flags = 0x0800, method = 0, dos_time = 0, dos_date = (0 << 9) | (1 << 5) | 1;
    std::vector<std::byte> out;
    out.reserve(static_cast<std::size_t>(total));
    std::vector<std::byte> central;
    for (const auto& [name, data] : files) {
        const auto offset = static_cast<std::uint32_t>(out.size());
        const auto crc = static_cast<std::uint32_t>(
            crc32(0L, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
        const auto size = static_cast<std::uint32_t>(data.size());
        put32(out, 0x04034b50);  // local file header
        put16(out, version);
        put16(out, flags);
        put16(out, method);
        put16(out, dos_time);
        put16(out, dos_date);
        put32(out, crc);
        put32(out, size);  // compressed = uncompressed (stored)
        put32(out, size);
        put16(out, static_cast<std::uint32_t>(name.size()));
        put16(out, 0);  // extra field length
        put_name(out, name);
        out.insert(out.end(), data.begin(), data.end());

        put32(central, 0x02014b50);  // central directory header
        put16(central, version);  // made by (MS-DOS attributes, spec 2.0)
        put16(central, version);  // needed to extract
        put16(central, flags);
        put16(central, method);
        put16(central, dos_time);
        put16(central, dos_date);
        put32(central, crc);
        put32(central, size);
        put32(central, size);
        put16(central, static_cast<std::uint32_t>(name.size()));
        put16(central, 0);  // extra
        put16(central, 0);  // comment
        put16(central, 0);  // disk number start
        put16(central, 0);  // internal attributes
        put32(central, 0);  // external attributes
        put32(central, offset);
        put_name(central, name);
    }
    const auto central_offset = static_cast<std::uint32_t>(out.size());
    out.insert(out.end(), central.begin(), central.end());
    put32(out, 0x06054b50);  // end of central directory
    put16(out, 0);
    put16(out, 0);
    put16(out, static_cast<std::uint32_t>(files.size()));
    put16(out, static_cast<std::uint32_t>(files.size()));
    put32(out, static_cast<std::uint32_t>(central.size()));
    put32(out, central_offset);
    put16(out, 0);  // comment length
    return out;
}

} // namespace stsculpt::server
