// The zip writer of export results (zip_writer.h; proto/openapi.yaml, exportAnimation: "a job whose
// result is a zip").
//
// Why our own: libzip is not among the project's Debian packages, and an export only needs the
// simplest form of the format (PKWARE APPNOTE 6.3.x): "stored" entries (method 0, no compression;
// the frames are float arrays that deflate poorly, and bobj frames are gzip already), no
// encryption, no data descriptors. Each entry is a local file header and its bytes, written as it
// comes; the central directory and the end records follow at finish(). Sizes and offsets that
// pass 32 bits, and entry counts past 16 bits, go in zip64 extra fields and the zip64 end records
// with the 32-bit fields set to all ones, as APPNOTE 4.4.8 and 4.5.3 say. Timestamps are fixed to
// 1980-01-01 00:00 (the DOS epoch) so that the same frames give the same bytes. File names are
// flagged UTF-8 (general purpose bit 11).

#include "service/zip_writer.h"

#include <zlib.h>

#include "stsculpt/error.h"

namespace stsculpt::server {

namespace {

constexpr std::uint32_t version_plain = 20, version_zip64 = 45, flags = 0x0800, method = 0, dos_time = 0,
                        dos_date = (0 << 9) | (1 << 5) | 1;
constexpr std::uint32_t all_ones32 = 0xffffffff;

struct Bytes {
    std::vector<std::byte> out;
    void u16(std::uint32_t v)
    {
        out.push_back(std::byte(v & 0xff));
        out.push_back(std::byte((v >> 8) & 0xff));
    }
    void u32(std::uint32_t v)
    {
        u16(v & 0xffff);
        u16(v >> 16);
    }
    void u64(std::uint64_t v)
    {
        u32(static_cast<std::uint32_t>(v));
        u32(static_cast<std::uint32_t>(v >> 32));
    }
    void text(const std::string& s)
    {
        for (char c : s) out.push_back(std::byte(static_cast<unsigned char>(c)));
    }
};

/// crc32_z takes a size_t length: a frame past 4 GiB needs no pieces.
std::uint32_t crc_of(std::span<const std::byte> data)
{
    return static_cast<std::uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(data.data()), data.size()));
}

} // namespace

StoredZipWriter::StoredZipWriter(const std::filesystem::path& path, Options options)
    : path_(path), options_(options), out_(path, std::ios::binary | std::ios::trunc)
{
    if (!out_) throw IoError("cannot write " + path.string());
}

void StoredZipWriter::write(std::span<const std::byte> bytes)
{
    out_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out_) throw IoError("cannot write " + path_.string() + " (disk full?)");
    written_ += bytes.size();
}

void StoredZipWriter::add(const std::string& name, std::span<const std::byte> data)
{
    if (name.empty() || name.size() > 0xffff) throw UsageError("bad zip entry name");
    Entry e{name, crc_of(data), data.size(), written_};
    // A local header's zip64 field holds both sizes (APPNOTE 4.5.3); the offset is the central
    // directory's business.
    const bool zip64 = e.size >= options_.zip64_from;
    Bytes h;
    h.u32(0x04034b50);  // local file header
    h.u16(zip64 ? version_zip64 : version_plain);
    h.u16(flags);
    h.u16(method);
    h.u16(dos_time);
    h.u16(dos_date);
    h.u32(e.crc);
    h.u32(zip64 ? all_ones32 : static_cast<std::uint32_t>(e.size));  // compressed = uncompressed (stored)
    h.u32(zip64 ? all_ones32 : static_cast<std::uint32_t>(e.size));
    h.u16(static_cast<std::uint32_t>(name.size()));
    h.u16(zip64 ? 20 : 0);  // extra field length
    h.text(name);
    if (zip64) {
        h.u16(0x0001);
        h.u16(16);
        h.u64(e.size);
        h.u64(e.size);
    }
    write(h.out);
    write(data);
    entries_.push_back(std::move(e));
}

std::uint64_t StoredZipWriter::finish()
{
    Bytes c;
    const std::uint64_t central_offset = written_;
    for (const Entry& e : entries_) {
        const bool big_size = e.size >= options_.zip64_from, big_offset = e.offset >= options_.zip64_from;
        const std::uint32_t extra = (big_size ? 16 : 0) + (big_offset ? 8 : 0);
        c.u32(0x02014b50);  // central directory header
        c.u16(extra ? version_zip64 : version_plain);  // made by (MS-DOS attributes)
        c.u16(extra ? version_zip64 : version_plain);  // needed to extract
        c.u16(flags);
        c.u16(method);
        c.u16(dos_time);
        c.u16(dos_date);
        c.u32(e.crc);
        c.u32(big_size ? all_ones32 : static_cast<std::uint32_t>(e.size));
        c.u32(big_size ? all_ones32 : static_cast<std::uint32_t>(e.size));
        c.u16(static_cast<std::uint32_t>(e.name.size()));
        c.u16(extra ? extra + 4 : 0);
        c.u16(0);  // comment
        c.u16(0);  // disk number start
        c.u16(0);  // internal attributes
        c.u32(0);  // external attributes
        c.u32(big_offset ? all_ones32 : static_cast<std::uint32_t>(e.offset));
        c.text(e.name);
        if (extra) {
            // Only the fields that overflowed, in this order (APPNOTE 4.5.3).
            c.u16(0x0001);
            c.u16(extra);
            if (big_size) c.u64(e.size), c.u64(e.size);
            if (big_offset) c.u64(e.offset);
        }
    }
    const std::uint64_t central_size = c.out.size();
    const std::uint64_t count = entries_.size();
    const bool zip64 = count >= options_.zip64_entries_from || central_size >= options_.zip64_from ||
                       central_offset >= options_.zip64_from;
    if (zip64) {
        const std::uint64_t record_offset = central_offset + central_size;
        c.u32(0x06064b50);  // zip64 end of central directory record
        c.u64(44);  // its size after this field
        c.u16(version_zip64);
        c.u16(version_zip64);
        c.u32(0);  // this disk
        c.u32(0);  // the disk with the central directory
        c.u64(count);
        c.u64(count);
        c.u64(central_size);
        c.u64(central_offset);
        c.u32(0x07064b50);  // zip64 end of central directory locator
        c.u32(0);
        c.u64(record_offset);
        c.u32(1);  // disks in all
    }
    c.u32(0x06054b50);  // end of central directory
    c.u16(0);
    c.u16(0);
    c.u16(zip64 ? 0xffff : static_cast<std::uint32_t>(count));
    c.u16(zip64 ? 0xffff : static_cast<std::uint32_t>(count));
    c.u32(zip64 ? all_ones32 : static_cast<std::uint32_t>(central_size));
    c.u32(zip64 ? all_ones32 : static_cast<std::uint32_t>(central_offset));
    c.u16(0);  // comment length
    write(c.out);
    out_.close();
    if (!out_) throw IoError("cannot write " + path_.string());
    return written_;
}

} // namespace stsculpt::server
