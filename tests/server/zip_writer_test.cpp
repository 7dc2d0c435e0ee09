// The export's zip writer (service/zip_writer.h), read back by a reader written here from the
// format's specification (PKWARE APPNOTE 6.3.x: end records, central directory, local headers,
// zip64 extra fields) and by Python's zipfile, an implementation of its own: plain archives, and
// zip64 ones made on small files by lowering the writer's thresholds.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>
#include <zlib.h>

#include "service/zip_writer.h"
#include "stsculpt/error.h"

using namespace stsculpt;
namespace fs = std::filesystem;

namespace {

struct ReadEntry {
    std::string name;
    std::string data;
};

std::uint64_t le(const std::string& z, std::size_t at, int bytes)
{
    if (at + std::size_t(bytes) > z.size()) throw std::runtime_error("read past the end at " + std::to_string(at));
    std::uint64_t v = 0;
    for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(z[at + std::size_t(k)]);
    return v;
}

/// The zip64 extended information field (header 0x0001) among `extra`'s fields, or -1.
std::size_t zip64_field(const std::string& z, std::size_t extra, std::size_t length)
{
    for (std::size_t at = extra; at + 4 <= extra + length;) {
        if (le(z, at, 2) == 0x0001) return at + 4;
        at += 4 + le(z, at + 2, 2);
    }
    return std::string::npos;
}

/// Every entry, from the end records through the central directory to the local headers; each
/// CRC checked. Fails the test on anything the specification does not allow.
std::vector<ReadEntry> read_zip(const std::string& z, bool* used_zip64)
{
    const std::size_t eocd = z.size() - 22;
    EXPECT_EQ(le(z, eocd, 4), 0x06054b50u);
    std::uint64_t count = le(z, eocd + 10, 2), central_size = le(z, eocd + 12, 4), central = le(z, eocd + 16, 4);
    *used_zip64 = false;
    if (eocd >= 20 && le(z, eocd - 20, 4) == 0x07064b50u) {
        // The locator, then the zip64 end record it points to (APPNOTE 4.3.14-15).
        *used_zip64 = true;
        const std::uint64_t record = le(z, eocd - 20 + 8, 8);
        EXPECT_EQ(le(z, record, 4), 0x06064b50u);
        EXPECT_EQ(le(z, record + 4, 8), 44u);
        count = le(z, record + 32, 8);
        central_size = le(z, record + 40, 8);
        central = le(z, record + 48, 8);
    }
    std::vector<ReadEntry> entries;
    std::size_t at = central;
    for (std::uint64_t i = 0; i < count; ++i) {
        EXPECT_EQ(le(z, at, 4), 0x02014b50u) << "central header " << i;
        EXPECT_EQ(le(z, at + 10, 2), 0u) << "stored";
        const std::uint32_t crc = std::uint32_t(le(z, at + 16, 4));
        std::uint64_t size = le(z, at + 24, 4), offset = le(z, at + 42, 4);
        const std::size_t name_length = le(z, at + 28, 2), extra_length = le(z, at + 30, 2), comment = le(z, at + 32, 2);
        const std::string name = z.substr(at + 46, name_length);
        std::size_t field = zip64_field(z, at + 46 + name_length, extra_length);
        if (size == 0xffffffff) {
            EXPECT_NE(field, std::string::npos);
            size = le(z, field, 8);
            EXPECT_EQ(le(z, field + 8, 8), size) << "compressed = uncompressed";
            field += 16;
        }
        if (offset == 0xffffffff) {
            EXPECT_NE(field, std::string::npos);
            offset = le(z, field, 8);
        }
        at += 46 + name_length + extra_length + comment;
        // The local header.
        EXPECT_EQ(le(z, offset, 4), 0x04034b50u) << name;
        const std::size_t local_name = le(z, offset + 26, 2), local_extra = le(z, offset + 28, 2);
        EXPECT_EQ(z.substr(offset + 30, local_name), name);
        if (le(z, offset + 22, 4) == 0xffffffff) {
            const std::size_t f = zip64_field(z, offset + 30 + local_name, local_extra);
            EXPECT_NE(f, std::string::npos);
            EXPECT_EQ(le(z, f, 8), size) << name;
        } else {
            EXPECT_EQ(le(z, offset + 22, 4), size) << name;
        }
        const std::string data = z.substr(offset + 30 + local_name + local_extra, size);
        EXPECT_EQ(crc32(0, reinterpret_cast<const Bytef*>(data.data()), uInt(data.size())), crc) << name;
        entries.push_back({name, data});
    }
    EXPECT_EQ(at, central + central_size);
    return entries;
}

std::string slurp(const fs::path& p)
{
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::span<const std::byte> bytes_of(const std::string& s) { return {reinterpret_cast<const std::byte*>(s.data()), s.size()}; }

/// Python's zipfile: lists names and sizes, and testzip() checks every CRC.
std::string python_listing(const fs::path& zip)
{
    const std::string command = "python3 -c 'import sys, zipfile; z = zipfile.ZipFile(sys.argv[1]); "
                                "assert z.testzip() is None; print(\";\".join(\"%s=%d\" % (i.filename, i.file_size) for i in z.infolist()))' " +
                                zip.string() + " 2>&1";
    std::string out;
    if (FILE* p = popen(command.c_str(), "r")) {
        char buffer[4096];
        while (std::size_t n = fread(buffer, 1, sizeof buffer, p)) out.append(buffer, n);
        pclose(p);
    }
    return out;
}

const std::vector<ReadEntry> sample = {{"frame_0000.ply", std::string(150, 'a') + "end"},
                                       {"frame_0001.ply", ""},
                                       {"frame_0002.ply", std::string("\0\x01\x02\xff binary", 11)},
                                       {"wide name \xc3\xa9.obj", std::string(300, 'z')}};

fs::path written(const std::string& file, server::StoredZipWriter::Options options, std::uint64_t* size)
{
    const fs::path path = fs::temp_directory_path() / ("stsculpt-zip-" + std::to_string(::getpid()) + "-" + file);
    server::StoredZipWriter zip(path, options);
    for (const ReadEntry& e : sample) zip.add(e.name, bytes_of(e.data));
    *size = zip.finish();
    return path;
}

} // namespace

TEST(ZipWriter, StoredEntriesReadBackAsWritten)
{
    std::uint64_t size = 0;
    const fs::path path = written("plain.zip", {}, &size);
    const std::string z = slurp(path);
    EXPECT_EQ(z.size(), size);
    bool zip64 = true;
    const std::vector<ReadEntry> got = read_zip(z, &zip64);
    EXPECT_FALSE(zip64) << "small archives keep the 32-bit records";
    ASSERT_EQ(got.size(), sample.size());
    for (std::size_t i = 0; i < sample.size(); ++i) {
        EXPECT_EQ(got[i].name, sample[i].name);
        EXPECT_TRUE(got[i].data == sample[i].data) << sample[i].name;
    }
    EXPECT_EQ(python_listing(path), "frame_0000.ply=153;frame_0001.ply=0;frame_0002.ply=11;wide name \xc3\xa9.obj=300\n");
    // The same entries give the same bytes (fixed timestamps).
    std::uint64_t again = 0;
    EXPECT_EQ(slurp(written("plain-again.zip", {}, &again)), z);
    fs::remove(path);
    fs::remove(fs::temp_directory_path() / ("stsculpt-zip-" + std::to_string(::getpid()) + "-plain-again.zip"));
}

TEST(ZipWriter, SizesOffsetsAndCountsPastTheThresholdsUseZip64Records)
{
    // Entries of 150 bytes and more, offsets past 100 and more than 2 entries: what 4 GiB and
    // 65535 entries do at full size.
    std::uint64_t size = 0;
    const fs::path path = written("zip64.zip", {.zip64_from = 100, .zip64_entries_from = 2}, &size);
    const std::string z = slurp(path);
    bool zip64 = false;
    const std::vector<ReadEntry> got = read_zip(z, &zip64);
    EXPECT_TRUE(zip64);
    ASSERT_EQ(got.size(), sample.size());
    for (std::size_t i = 0; i < sample.size(); ++i) EXPECT_TRUE(got[i].data == sample[i].data) << sample[i].name;
    EXPECT_EQ(python_listing(path), "frame_0000.ply=153;frame_0001.ply=0;frame_0002.ply=11;wide name \xc3\xa9.obj=300\n");
    fs::remove(path);
}

TEST(ZipWriter, BadNamesAndUnwritablePathsAreRefused)
{
    EXPECT_THROW(server::StoredZipWriter("/nonexistent-folder/x.zip"), IoError);
    std::uint64_t size = 0;
    const fs::path path = written("names.zip", {}, &size);
    server::StoredZipWriter zip(path);
    EXPECT_THROW(zip.add("", {}), UsageError);
    EXPECT_THROW(zip.add(std::string(70000, 'n'), {}), UsageError);
    zip.finish();
    fs::remove(path);
}
