#pragma once
// The CLI tests' harness: cli::run in-process with its output captured, and a temporary folder
// removed with everything in it at the end of its scope.
#include <filesystem>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "cli/cli.h"

namespace stsculpt::test {

/// Exit code, stdout and stderr of one `stsculpt` command line.
struct CliResult {
    int code;
    std::string out, err;
};

/// Runs `stsculpt ARGS...` in-process (no program name in `args`).
inline CliResult run_cli(std::vector<std::string> args)
{
    std::ostringstream out, err;
    const int code = cli::run(args, out, err);
    return {code, out.str(), err.str()};
}

/// A fresh empty folder under the system temporary folder, "<prefix><pid>_<n>", removed (with its
/// contents) by the destructor.
class TempDir {
public:
    explicit TempDir(std::string_view prefix = "stsculpt_cli_")
    {
        path_ = std::filesystem::temp_directory_path() /
                (std::string(prefix) + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~TempDir()
    {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }

private:
    static inline int counter_ = 0;
    std::filesystem::path path_;
};

} // namespace stsculpt::test
