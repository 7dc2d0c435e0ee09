// The driver of the fuzz targets when the compiler has no libFuzzer (gcc): runs the target once on
// every file named on the command line, or on every file in a named folder, so that a sanitizer
// build replays the seed corpora and the crash inputs kept as regression files.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

void run_file(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.eof() && in.fail()) {
        std::cerr << "cannot read " << file << "\n";
        std::exit(1);
    }
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

} // namespace

int main(int argc, char** argv)
{
    std::size_t runs = 0;
    for (int i = 1; i < argc; ++i) {
        const std::filesystem::path arg(argv[i]);
        if (arg.string().rfind("-", 0) == 0) continue;  // libFuzzer flags, meaningless here
        if (std::filesystem::is_directory(arg)) {
            for (const auto& entry : std::filesystem::recursive_directory_iterator(arg))
                if (entry.is_regular_file()) run_file(entry.path()), ++runs;
        } else {
            run_file(arg), ++runs;
        }
    }
    std::cout << "replayed " << runs << " inputs\n";
    return 0;
}
