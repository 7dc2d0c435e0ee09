#include "stsculpt/io/mesh_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <memory>
#include <string>

#include "io/format_codecs.h"
#include "io/text_scanner.h"
#include "stsculpt/error.h"

namespace stsculpt {
namespace {

std::string lower(std::string s)
{
    for (char& c : s)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return s;
}

[[noreturn]] void throw_io(const std::string& what, const std::filesystem::path& path, int err)
{
    throw IoError(what + " " + path.string() + ": " + std::strerror(err));
}

class FileDescriptor {
public:
    explicit FileDescriptor(int fd) : fd_(fd) {}
    ~FileDescriptor()
    {
        if (fd_ >= 0) ::close(fd_);
    }
    FileDescriptor(const FileDescriptor&) = delete;
    FileDescriptor& operator=(const FileDescriptor&) = delete;
    int get() const { return fd_; }
    /// Closes now, so that a failing close (a deferred write error) is seen.
    int close()
    {
        const int r = ::close(fd_);
        fd_ = -1;
        return r;
    }

private:
    int fd_;
};

} // namespace

std::string_view format_name(MeshFormat format)
{
    switch (format) {
    case MeshFormat::obj: return "obj";
    case MeshFormat::ply: return "ply";
    case MeshFormat::off: return "off";
    case MeshFormat::stl: return "stl";
    case MeshFormat::bobj: return "bobj";
    }
    return "unknown";
}

std::optional<MeshFormat> format_from_path(const std::filesystem::path& path)
{
    const std::string name = lower(path.filename().string());
    auto ends_with = [&](std::string_view suffix) { return name.size() > suffix.size() && name.ends_with(suffix); };
    if (ends_with(".bobj.gz")) return MeshFormat::bobj;
    if (ends_with(".obj")) return MeshFormat::obj;
    if (ends_with(".ply")) return MeshFormat::ply;
    if (ends_with(".off")) return MeshFormat::off;
    if (ends_with(".stl")) return MeshFormat::stl;
    return std::nullopt;
}

MeshFormat parse_format_name(std::string_view name)
{
    const std::string n = lower(std::string(name));
    if (n == "obj") return MeshFormat::obj;
    if (n == "ply") return MeshFormat::ply;
    if (n == "off") return MeshFormat::off;
    if (n == "stl") return MeshFormat::stl;
    if (n == "bobj" || n == "bobj.gz") return MeshFormat::bobj;
    throw UsageError("unknown mesh format " + io_detail::printable_quote(name) + " (expected obj, ply, off, stl or bobj)");
}

namespace {

/// A whole file in a buffer that is not zeroed first: read_mesh's frame files are tens of
/// megabytes in fresh pages, and zeroing them was 2% of a detection pass over 820k-vertex frames.
struct FileBytes {
    std::unique_ptr<std::byte[]> data;
    std::size_t size = 0;
};

FileBytes read_whole_file(const std::filesystem::path& path)
{
    FileDescriptor fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) throw_io("cannot open", path, errno);
    struct stat st {};
    if (::fstat(fd.get(), &st) != 0) throw_io("cannot stat", path, errno);
    if (S_ISDIR(st.st_mode)) throw_io("cannot read", path, EISDIR);
    std::size_t capacity = S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) : 0;
    FileBytes file{std::unique_ptr<std::byte[]>(new std::byte[std::max<std::size_t>(capacity, 1)]), 0};
    for (;;) {
        if (file.size == capacity) {
            // Expected end of file, or a file that grew (or a pipe): probe before growing the buffer.
            std::byte probe[1 << 14];
            const ssize_t got = ::read(fd.get(), probe, sizeof probe);
            if (got < 0) {
                if (errno == EINTR) continue;
                throw_io("cannot read", path, errno);
            }
            if (got == 0) break;
            capacity = std::max(2 * capacity, file.size + static_cast<std::size_t>(got));
            std::unique_ptr<std::byte[]> grown(new std::byte[capacity]);
            std::memcpy(grown.get(), file.data.get(), file.size);
            std::memcpy(grown.get() + file.size, probe, static_cast<std::size_t>(got));
            file.data = std::move(grown);
            file.size += static_cast<std::size_t>(got);
            continue;
        }
        const ssize_t got = ::read(fd.get(), file.data.get() + file.size, capacity - file.size);
        if (got < 0) {
            if (errno == EINTR) continue;
            throw_io("cannot read", path, errno);
        }
        if (got == 0) break;
        file.size += static_cast<std::size_t>(got);
    }
    return file;
}

} // namespace

std::vector<std::byte> read_file_bytes(const std::filesystem::path& path)
{
    const FileBytes file = read_whole_file(path);
    return {file.data.get(), file.data.get() + file.size};
}

TriangleMesh read_mesh(std::span<const std::byte> bytes, MeshFormat format, std::string_view source,
                       const ReadOptions& options, ReadReport* report)
{
    // Said once here: otherwise each reader would report its own first missing token at "line 0".
    if (bytes.empty()) {
        if (report) *report = {};
        throw InputError(std::string(source), {}, "the file is empty");
    }
    switch (format) {
    case MeshFormat::obj: return io_detail::read_obj(bytes, source, options, report);
    case MeshFormat::ply: return io_detail::read_ply(bytes, source, options, report);
    case MeshFormat::off: return io_detail::read_off(bytes, source, options, report);
    case MeshFormat::stl: return io_detail::read_stl(bytes, source, options, report);
    case MeshFormat::bobj: return io_detail::read_bobj(bytes, source, options, report);
    }
    throw UsageError("unknown mesh format");
}

TriangleMesh read_mesh(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report)
{
    const std::optional<MeshFormat> format = format_from_path(path);
    if (!format)
        throw InputError(path.string(), {},
                         "unknown mesh file extension (expected .obj, .ply, .off, .stl or .bobj.gz)");
    const FileBytes file = read_whole_file(path);
    return read_mesh({file.data.get(), file.size}, *format, path.string(), options, report);
}

std::vector<std::byte> encode_mesh(const TriangleMesh& mesh, MeshFormat format)
{
    // The precondition is cheap to check, and an index out of range would otherwise be undefined
    // behaviour in the encoders.
    validate(mesh, "the mesh to encode");
    switch (format) {
    case MeshFormat::obj: return io_detail::encode_obj(mesh);
    case MeshFormat::ply: return io_detail::encode_ply(mesh);
    case MeshFormat::bobj: return io_detail::encode_bobj(mesh);
    case MeshFormat::off:
    case MeshFormat::stl: break;
    }
    throw UsageError("stsculpt writes obj, ply and bobj, not " + std::string(format_name(format)));
}

void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, MeshFormat format)
{
    const std::vector<std::byte> bytes = encode_mesh(mesh, format);

    // A reader (or a crash) never sees a half-written frame: write beside the target, then rename,
    // which replaces the file in one step on the same file system.
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    std::string temp_name = ".";
    temp_name += path.filename().string();
    temp_name += ".tmp";
    temp_name += std::to_string(::getpid());
    temp_name += '-';
    temp_name += std::to_string(counter++);
    const std::filesystem::path temp = dir / temp_name;
    FileDescriptor fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) throw_io("cannot create", temp, errno);
    auto fail = [&](const char* what) {
        const int err = errno;
        if (fd.get() >= 0) fd.close();
        ::unlink(temp.c_str());
        throw_io(what, path, err);
    };
    std::size_t written = 0;
    while (written < bytes.size()) {
        const ssize_t n = ::write(fd.get(), bytes.data() + written, bytes.size() - written);
        if (n < 0) {
            if (errno == EINTR) continue;
            fail("cannot write");
        }
        written += static_cast<std::size_t>(n);
    }
    if (::fsync(fd.get()) != 0) fail("cannot flush");
    if (fd.close() != 0) fail("cannot close");
    if (::rename(temp.c_str(), path.c_str()) != 0) fail("cannot rename the temporary file onto");
}

} // namespace stsculpt
