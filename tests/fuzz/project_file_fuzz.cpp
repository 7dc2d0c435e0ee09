// Fuzz target of the project file reader (server/api/project_json.h: read_project), fed through a
// file as `stsculpt paste|render PROJECT` reads it. The file sits in a private folder next to
// `clip.stsclip` (the committed 1.0 test vector), so that clip references can resolve. Contract:
// InputError for anything malformed, IoError for a clip file that cannot be read; nothing else.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "api/project_json.h"
#include "stsculpt/error.h"

namespace {

namespace fs = std::filesystem;

/// The private folder, removed when the process exits.
struct ProjectFolder {
    fs::path path = fs::temp_directory_path() / ("stsculpt_project_fuzz_" + std::to_string(::getpid()));
    ProjectFolder()
    {
        fs::create_directories(path);
        fs::copy_file(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip", path / "clip.stsclip",
                      fs::copy_options::overwrite_existing);
    }
    ~ProjectFolder()
    {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

const fs::path& project_folder()
{
    static const ProjectFolder folder;
    return folder.path;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const fs::path file = project_folder() / "project.json";
    {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    }
    try {
        (void)stsculpt::api::read_project(file);
    } catch (const stsculpt::InputError&) {
    } catch (const stsculpt::IoError&) {
    }
    return 0;
}
