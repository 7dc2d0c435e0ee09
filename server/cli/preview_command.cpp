// `stsculpt preview`: a contact sheet of a project's edited frames, drawn through the library's
// rasterizer (headless EGL where it initialises, the CPU reference otherwise) so that a paste is
// judged by looking at it (proto/cli.md).

#include <algorithm>
#include <filesystem>
#include <tuple>

#include "api/project_json.h"
#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/project_target.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/render/preview.h"

namespace stsculpt::cli {

namespace fs = std::filesystem;

namespace {

/// Where the pastes of frames first..last stand: the boxes of the clip frames each frame shows,
/// as it places them.
BoundingBox pasted_box(const std::vector<Edit>& edits, std::size_t first, std::size_t last)
{
    BoundingBox box;
    for (const Edit& e : edits) {
        const auto* paste = std::get_if<PasteEdit>(&e);
        if (!paste) continue;
        for (std::size_t t = first; t <= last; ++t) {
            const std::optional<PasteSample> sample = sample_paste(*paste, t);
            if (!sample) continue;
            for (const PasteSample::Layer& layer : sample->layers) {
                const BoundingBox& b = paste->clip.clip->features[layer.feature].frames[layer.frame].bbox;
                if (b.empty()) continue;
                for (int corner = 0; corner < 8; ++corner)
                    box.add(sample->placement.apply(
                        {corner & 1 ? b.max.x : b.min.x, corner & 2 ? b.max.y : b.min.y, corner & 4 ? b.max.z : b.min.z}));
            }
        }
    }
    return box;
}

/// "WIDTHxHEIGHT", each 16 to 4096.
std::pair<std::uint32_t, std::uint32_t> parse_size(const std::string& text)
{
    const auto x = text.find('x');
    std::size_t used_w = 0, used_h = 0;
    long w = 0, h = 0;
    try {
        if (x != std::string::npos) {
            w = std::stol(text.substr(0, x), &used_w);
            h = std::stol(text.substr(x + 1), &used_h);
        }
    } catch (const std::exception&) {
        w = h = 0;
    }
    if (x == std::string::npos || used_w != x || used_h != text.size() - x - 1 || w < 16 || h < 16 || w > 4096 || h > 4096)
        throw UsageError("--size must be WIDTHxHEIGHT, each 16 to 4096 (e.g. 320x240), got \"" + text + "\"");
    return {std::uint32_t(w), std::uint32_t(h)};
}

} // namespace

int preview_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"whole"},
                                         {"project", "target", "frames", "every", "out", "columns", "size", "elevation", "azimuth", "zoom"});
    if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals()[0] + "'");
    const fs::path project_file = a.required("project");
    const fs::path sheet = a.required("out");
    const long long every = a.has("every") ? a.required_integer("every", 1, 100000) : 1;
    const long long columns = a.has("columns") ? a.required_integer("columns", 1, 64) : 4;
    const auto [width, height] = a.has("size") ? parse_size(a.required("size")) : std::pair<std::uint32_t, std::uint32_t>{320, 240};
    const float elevation = a.has("elevation") ? parse_float_value("elevation", a.required("elevation")) : 35.0f;
    const float azimuth = a.has("azimuth") ? parse_float_value("azimuth", a.required("azimuth")) : -30.0f;
    const float zoom = a.has("zoom") ? parse_float_value("zoom", a.required("zoom")) : 1.0f;
    if (!(zoom >= 0.1f && zoom <= 100.0f)) throw UsageError("--zoom must be within 0.1-100, got " + a.required("zoom"));

    const api::Project project = api::read_project(project_file);
    FrameStore store(project_target(project, project_file, a.value("target")));
    std::size_t first = 0, last = store.frame_count() - 1;
    if (a.value("frames")) std::tie(first, last) = parse_range_value("frames", *a.value("frames"));
    if (last >= store.frame_count())
        throw UsageError("--frames " + *a.value("frames") + " is beyond the target's frames 0-" + std::to_string(store.frame_count() - 1));
    const std::size_t pictures = (last - first) / std::size_t(every) + 1;
    if (pictures > 256) throw UsageError("the sheet would hold " + std::to_string(pictures) + " pictures (256 at most): use --every");

    EditModel model(store);
    try {
        for (const Edit& e : project.edits) model.add(e);
    } catch (const UsageError& e) {
        throw InputError(project_file.string(), {}, e.what());
    }
    // The camera looks at the pastes (widened by half), or at the whole first target frame (as it
    // is before the edits) with --whole or when nothing is pasted.
    BoundingBox box = a.has("whole") ? BoundingBox{} : pasted_box(project.edits, first, last);
    if (box.empty()) {
        box = store.frame(first)->mesh->bounding_box();
    } else {
        const Vec3f half = (box.max - box.min) * 0.25f;
        box.min -= half;
        box.max += half;
    }
    PreviewCamera camera = framing_camera(box, elevation, azimuth);
    camera.eye = camera.target + (camera.eye - camera.target) * (1 / zoom);  // closer by the factor
    std::string chosen;
    const std::unique_ptr<Rasterizer> rasterizer = default_rasterizer(&chosen);
    ProgressPrinter progress(err, "drawing frames");
    std::vector<StampImage> images;
    const auto report = progress.callback();
    for (std::size_t t = first; t <= last; t += std::size_t(every)) {
        images.push_back(render_preview(*model.frame(t), camera, width, height, *rasterizer));
        report(images.size(), pictures);
    }
    progress.finish();
    write_png(sheet, contact_sheet(images, std::uint32_t(columns)));
    out << images.size() << " frames (" << first << "-" << last << " every " << every << ") drawn by " << chosen << " -> "
        << sheet.string() << "\n";
    return exit_ok;
}

} // namespace stsculpt::cli
