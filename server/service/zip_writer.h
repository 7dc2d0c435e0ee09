#pragma once
/// \file zip_writer.h
/// \brief The zip archive of an export's result, written to a file entry by entry: "stored"
///        entries only (PKWARE APPNOTE 6.3.x, method 0), fixed timestamps, so that the same frames
///        always give the same bytes; zip64 records (APPNOTE 4.3.14, 4.5.3) for what passes the
///        32-bit fields, so an archive has no size or entry limit.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <vector>

namespace stsculpt::server {

/// Entries whose size or offset reaches `zip64_from`, and an archive whose entry count or central
/// directory does, get zip64 records. The format's own limits (0xffffffff sizes, 0xffff entries)
/// are the defaults; tests lower them to check zip64 archives on small files.
struct StoredZipOptions {
    std::uint64_t zip64_from = 0xffffffff;
    std::uint64_t zip64_entries_from = 0xffff;
};

class StoredZipWriter {
public:
    using Options = StoredZipOptions;

    /// Creates (truncates) `path`. \throw IoError when it cannot be written.
    explicit StoredZipWriter(const std::filesystem::path& path, Options options = {});
    StoredZipWriter(const StoredZipWriter&) = delete;
    StoredZipWriter& operator=(const StoredZipWriter&) = delete;

    /// Appends an entry named `name` (UTF-8, 1 to 65535 bytes) holding `data`. Memory: the
    /// central directory (about 50 bytes per entry), never the entries' bytes.
    /// \throw UsageError for a bad name, IoError when the file cannot be written.
    void add(const std::string& name, std::span<const std::byte> data);

    /// What the file holds so far.
    std::uint64_t bytes_written() const { return written_; }

    /// Writes the central directory and closes the file; the archive's size in bytes.
    /// \pre add() is not called after it. \throw IoError.
    std::uint64_t finish();

private:
    struct Entry {
        std::string name;
        std::uint32_t crc = 0;
        std::uint64_t size = 0, offset = 0;
    };
    void write(std::span<const std::byte> bytes);

    std::filesystem::path path_;
    Options options_;
    std::ofstream out_;
    std::uint64_t written_ = 0;
    std::vector<Entry> entries_;
};

} // namespace stsculpt::server
