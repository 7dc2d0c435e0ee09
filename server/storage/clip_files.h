#pragma once
/// \file clip_files.h
/// \brief Content-addressed blobs of the feature library in the state directory:
///        `clips/<sha256>.stsclip` and `thumbnails/<sha256>.png`.
///
/// A blob's name is the SHA-256 of its bytes, so equal clips share one file and a reader can tell a
/// damaged file from a good one. Writes are atomic (temporary file in the same folder, fsync,
/// rename, fsync of the folder): after a crash a name holds either nothing or all of its bytes.
/// Deciding when a blob is unreferenced is the database's job; see blob_reference_mutex().

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <span>
#include <string>
#include <vector>

namespace stsculpt::server::storage {

/// The two kinds of blob, each in its own folder with its own extension.
enum class BlobKind { clip, thumbnail };

class ClipFiles {
public:
    /// Creates `state_dir/clips` and `state_dir/thumbnails` when missing and removes the temporary
    /// files a crashed writer left there that are older than `stale_after`: zero (all of them)
    /// when this process alone writes the folder, longer than any write takes when other
    /// processes may be writing it too (see stale_temporaries_after()). \throw stsculpt::IoError.
    explicit ClipFiles(const std::filesystem::path& state_dir, std::chrono::seconds stale_after);

    /// Writes `bytes` under their SHA-256 (atomically; an existing file of that name is replaced by
    /// identical bytes) and returns the hex digest. \throw stsculpt::IoError.
    std::string store(BlobKind kind, std::span<const std::byte> bytes) const;

    /// The blob's bytes. \throw stsculpt::IoError when it is missing, unreadable, or its bytes no
    /// longer hash to its name (a damaged file is never served). \throw stsculpt::UsageError when
    /// `sha256` is not 64 lowercase hex characters.
    std::vector<std::byte> read(BlobKind kind, const std::string& sha256) const;

    /// True when the blob exists with exactly `size` bytes (a cheap check, no hashing).
    bool present(BlobKind kind, const std::string& sha256, std::uint64_t size) const;

    /// Removes the blob; a missing file is not an error. \throw stsculpt::IoError.
    void remove(BlobKind kind, const std::string& sha256) const;

    /// Where the blob lives. \throw stsculpt::UsageError for a malformed digest, so that a value read
    /// from a database can never name a path outside the folder.
    std::filesystem::path path(BlobKind kind, const std::string& sha256) const;

    /// Number of blobs of this kind (temporary files excluded); for tests and diagnostics.
    std::size_t count(BlobKind kind) const;

private:
    std::filesystem::path clips_;
    std::filesystem::path thumbnails_;
};

/// Writes `bytes` to `path` so that after a crash the name holds nothing, its old bytes or all of
/// the new ones: a temporary `.tmp-*` file in the same folder, fsync, rename over `path`, fsync of
/// the folder. \throw stsculpt::IoError (the temporary is removed).
void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

/// A fresh `.tmp-*` name in `dir`, for a file written bit by bit and then given its name with
/// move_file_atomically(); a starting server removes such files left behind.
std::filesystem::path temporary_path_in(const std::filesystem::path& dir);

/// Gives the written file `from` the name `to` (same folder or file system) so that after a crash
/// the name holds nothing or all of it: fsync, rename, fsync of the folder. 	hrow stsculpt::IoError.
void move_file_atomically(const std::filesystem::path& from, const std::filesystem::path& to);

/// True when `text` is 64 lowercase hex characters (the form store() returns).
bool is_sha256_hex(const std::string& text);

/// How old a file left behind in a shared state directory (PostgreSQL replicas) must be before a
/// starting server removes it: an hour, far longer than any write, so that a live writer's file in
/// another process is never touched. A state directory that one process owns (SQLite, which locks
/// it) is cleaned of every such file.
inline constexpr std::chrono::seconds stale_temporaries_after{std::chrono::hours(1)};

/// Removes the regular files in `dir` whose names start with `prefix` (every file for an empty
/// prefix) and that were last written more than `older_than` ago; errors are ignored (a file that
/// cannot be removed now is tried again at the next start).
void remove_old_files(const std::filesystem::path& dir, const std::string& prefix, std::chrono::seconds older_than);

/// Serialises, within this process, "write a blob and commit the row naming it" against "find a blob
/// unreferenced and delete it". Without it a delete could remove a file between a concurrent add's
/// write and its commit, leaving a row that names a missing file. (The PostgreSQL store also takes
/// an advisory lock, for replicas in other processes.)
std::mutex& blob_reference_mutex();

} // namespace stsculpt::server::storage
