#include "storage/clip_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <system_error>

#include "storage/token_hash.h"
#include "stsculpt/error.h"

namespace stsculpt::server::storage {
namespace fs = std::filesystem;
namespace {

constexpr const char* temp_prefix = ".tmp-";

std::string errno_text() { return std::strerror(errno); }

const char* extension(BlobKind kind) { return kind == BlobKind::clip ? ".stsclip" : ".png"; }

void fsync_path(const fs::path& path, int flags) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    if (fd < 0) throw IoError("cannot open " + path.string() + " to sync it: " + errno_text());
    const int rc = ::fsync(fd);
    const std::string why = rc != 0 ? errno_text() : std::string();
    ::close(fd);
    if (rc != 0) throw IoError("fsync of " + path.string() + " failed: " + why);
}

void write_all_and_sync(int fd, std::span<const std::byte> bytes, const fs::path& path) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw IoError("cannot write " + path.string() + ": " + errno_text());
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) throw IoError("fsync of " + path.string() + " failed: " + errno_text());
}

} // namespace

void remove_old_files(const fs::path& dir, const std::string& prefix, std::chrono::seconds older_than) {
    const auto cutoff = fs::file_time_type::clock::now() - older_than;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        if (it->path().filename().string().rfind(prefix, 0) != 0) continue;
        std::error_code file_ec;
        if (!it->is_regular_file(file_ec)) continue;
        const auto written = fs::last_write_time(it->path(), file_ec);
        if (!file_ec && (older_than.count() == 0 || written < cutoff)) fs::remove(it->path(), file_ec);
    }
}

bool is_sha256_hex(const std::string& text) {
    if (text.size() != 64) return false;
    for (const char c : text) {
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
    }
    return true;
}

std::mutex& blob_reference_mutex() {
    static std::mutex mutex;
    return mutex;
}

ClipFiles::ClipFiles(const fs::path& state_dir, std::chrono::seconds stale_after)
    : clips_(state_dir / "clips"), thumbnails_(state_dir / "thumbnails") {
    for (const fs::path& dir : {clips_, thumbnails_}) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
        // A writer killed between creating its temporary and renaming it leaves the temporary
        // behind (never a partial file under a digest name: those appear only by rename).
        remove_old_files(dir, temp_prefix, stale_after);
    }
}

fs::path ClipFiles::path(BlobKind kind, const std::string& sha256) const {
    if (!is_sha256_hex(sha256)) throw UsageError("not a SHA-256 digest: '" + sha256 + "'");
    return (kind == BlobKind::clip ? clips_ : thumbnails_) / (sha256 + extension(kind));
}

std::string ClipFiles::store(BlobKind kind, std::span<const std::byte> bytes) const {
    const std::string digest = sha256_hex(bytes);
    write_file_atomically(path(kind, digest), bytes);
    return digest;
}

void write_file_atomically(const fs::path& final_path, std::span<const std::byte> bytes) {
    const fs::path dir = final_path.parent_path();
    // The temporary lives in the destination folder so that rename() is atomic (same file system).
    const fs::path temp_path = dir / (temp_prefix + random_hex(8));
    const int fd = ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError("cannot create " + temp_path.string() + ": " + errno_text());
    try {
        write_all_and_sync(fd, bytes, temp_path);
        if (::close(fd) != 0) {
            throw IoError("cannot close " + temp_path.string() + ": " + errno_text());
        }
    } catch (...) {
        ::close(fd);
        ::unlink(temp_path.c_str());
        throw;
    }
    if (::rename(temp_path.c_str(), final_path.c_str()) != 0) {
        const std::string why = errno_text();
        ::unlink(temp_path.c_str());
        throw IoError("cannot rename " + temp_path.string() + " to " + final_path.string() + ": " + why);
    }
    // The rename is durable only once the folder's entry is on disk.
    fsync_path(dir, O_RDONLY | O_DIRECTORY);
}

fs::path temporary_path_in(const fs::path& dir) { return dir / (temp_prefix + random_hex(8)); }

void move_file_atomically(const fs::path& from, const fs::path& to) {
    fsync_path(from, O_RDONLY);
    if (::rename(from.c_str(), to.c_str()) != 0)
        throw IoError("cannot rename " + from.string() + " to " + to.string() + ": " + errno_text());
    fsync_path(to.parent_path(), O_RDONLY | O_DIRECTORY);
}

std::vector<std::byte> ClipFiles::read(BlobKind kind, const std::string& sha256) const {
    const fs::path file = path(kind, sha256);
    std::ifstream in(file, std::ios::binary);
    if (!in) throw IoError("library file missing: " + file.string());
    std::vector<std::byte> bytes;
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    in.seekg(0, std::ios::beg);
    if (size < 0) throw IoError("cannot read " + file.string());
    bytes.resize(static_cast<std::size_t>(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) {
        throw IoError("cannot read " + file.string());
    }
    if (sha256_hex(bytes) != sha256) throw IoError("library file damaged (hash mismatch): " + file.string());
    return bytes;
}

bool ClipFiles::present(BlobKind kind, const std::string& sha256, std::uint64_t size) const {
    std::error_code ec;
    const auto actual = fs::file_size(path(kind, sha256), ec);
    return !ec && actual == size;
}

void ClipFiles::remove(BlobKind kind, const std::string& sha256) const {
    const fs::path file = path(kind, sha256);
    if (::unlink(file.c_str()) != 0 && errno != ENOENT) {
        throw IoError("cannot remove " + file.string() + ": " + errno_text());
    }
}

std::size_t ClipFiles::count(BlobKind kind) const {
    const fs::path& dir = kind == BlobKind::clip ? clips_ : thumbnails_;
    std::size_t n = 0;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        if (it->path().filename().string().rfind(temp_prefix, 0) != 0) ++n;
    }
    return n;
}

} // namespace stsculpt::server::storage
