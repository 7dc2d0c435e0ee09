#pragma once
// Where the tests' data lives. Sequences shipped with the repository are always there; the full
// real data of ../shared/data (or $STSCULPT_SHARED_DATA) may not be, and a test that needs it
// skips with a message naming the folder (GTEST_SKIP; CTest reports the test as skipped).
// No gtest include: the benchmarks use the paths too.

#include <cstdlib>
#include <filesystem>
#include <string>

namespace stsculpt::test {

/// The folder of the full real sequences: $STSCULPT_SHARED_DATA, else ../shared/data beside the
/// checkout.
inline std::filesystem::path shared_data_root()
{
    const char* env = std::getenv("STSCULPT_SHARED_DATA");
    return env && *env ? std::filesystem::path(env) : std::filesystem::path(STSCULPT_SHARED_DATA);
}

/// A sequence (or file) of the full real data; it may be absent (see STSCULPT_NEEDS_SHARED_DATA).
inline std::filesystem::path shared_data(const std::string& name = {})
{
    return name.empty() ? shared_data_root() : shared_data_root() / name;
}

inline bool shared_data_present(const std::string& name) { return std::filesystem::exists(shared_data(name)); }

/// Data committed with the repository: "splash-flip-32" is the demo sequence (deploy/demo,
/// byte-identical to ../shared/data/splash-flip-32); every other name is a folder of tests/data
/// ("splash-flip-64-excerpt": frames 10, 26 and 36 of splash-flip-64, under their own names).
inline std::filesystem::path repo_data(const std::string& name)
{
    if (name == "splash-flip-32") return std::filesystem::path(STSCULPT_SOURCE_DIR) / "deploy" / "demo" / "splash-flip-32";
    return std::filesystem::path(STSCULPT_TEST_DATA) / name;
}

} // namespace stsculpt::test

/// Skips the current test when ../shared/data/<name> is absent, naming the folder and where it
/// was looked for. Use in a test body or a fixture's SetUp().
#define STSCULPT_NEEDS_SHARED_DATA(name)                                                                         \
    do {                                                                                                        \
        if (!::stsculpt::test::shared_data_present(name))                                                       \
            GTEST_SKIP() << "needs ../shared/data/" << (name) << " (not found at "                              \
                         << ::stsculpt::test::shared_data(name).string() << "; set STSCULPT_SHARED_DATA)";      \
    } while (0)
