#include "stsculpt/edit/export.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt {

namespace fs = std::filesystem;

std::string export_file_name(std::size_t t, MeshFormat format)
{
    const char* ext = nullptr;
    switch (format) {
    case MeshFormat::obj: ext = "obj"; break;
    case MeshFormat::ply: ext = "ply"; break;
    case MeshFormat::bobj: ext = "bobj.gz"; break;
    default: throw UsageError("export: no writer for format " + std::string(format_name(format)) + " (use obj, ply or bobj)");
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%04zu.%s", t, ext);
    return name;
}

void export_frames(EditModel& model, std::size_t first, std::size_t last, MeshFormat format, const fs::path& dir,
                   const ProgressControl& control)
{
    export_file_name(0, format);  // refuses formats with no writer before any work
    if (first > last || last >= model.frame_count())
        throw UsageError("export: frame range " + std::to_string(first) + "-" + std::to_string(last) +
                         " is not within the animation's frames 0-" + std::to_string(model.frame_count() - 1));
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) throw IoError(dir.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));

    const unsigned threads = control.threads ? control.threads : std::max(1u, std::thread::hardware_concurrency());
    const std::size_t total = last - first + 1;
    std::size_t done = 0;
    std::vector<std::shared_ptr<const TriangleMesh>> batch;
    for (std::size_t begin = first; begin <= last; begin += threads) {
        if (control.cancel && control.cancel->load()) throw CancelledError();
        const std::size_t end = std::min<std::size_t>(last + 1, begin + threads);
        // Evaluation is sequential (the model is not thread-safe); writing is not.
        batch.clear();
        for (std::size_t t = begin; t < end; ++t) batch.push_back(model.frame(t));
        parallel_for(
            batch.size(), [&](std::size_t i) { write_mesh(dir / export_file_name(begin + i, format), *batch[i], format); },
            {.on_progress = {}, .cancel = nullptr, .threads = threads});
        done += batch.size();
        if (control.on_progress) control.on_progress(done, total);
    }
}

} // namespace stsculpt
