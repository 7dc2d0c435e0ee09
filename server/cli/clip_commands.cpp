#include <cmath>
#include <filesystem>

#include "api/clip_json.h"
#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/detection_input.h"
#include "cli/progress.h"
#include "stsculpt/error.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/feature_file.h"

namespace stsculpt::cli {

namespace fs = std::filesystem;

namespace {

/// "3 mesh, 0 differential, 0 stitched mesh and 41 relative mesh".
std::string representation_counts(const Clip& clip)
{
    return std::to_string(clip.count(RepresentationKind::mesh)) + " mesh, " +
           std::to_string(clip.count(RepresentationKind::differential)) + " differential, " +
           std::to_string(clip.count(RepresentationKind::stitched_mesh)) + " stitched mesh and " +
           std::to_string(clip.count(RepresentationKind::relative_mesh)) + " relative mesh";
}

} // namespace

int copy_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a =
        Arguments::parse(args, {"cut", "json", "stamps-only", "include-boundary"},
                         {"feature", "frame", "vertex", "params", "out", "cut-out", "representation"});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const std::string clip_path = a.required("out");
    if (a.has("feature") == (a.has("frame") || a.has("vertex")))
        throw UsageError("give either --feature ID or --frame T --vertex I");
    if (a.has("cut") != a.has("cut-out")) throw UsageError("--cut needs --cut-out DIR (where the cut frames go), and only with --cut");
    // --stamps-only is --representation stamps: every open frame a stamp, as in the paper.
    if (a.has("stamps-only") && a.has("representation")) throw UsageError("give --representation or --stamps-only, not both");
    RepresentationOptions options;
    if (a.has("representation")) options.mode = representation_mode_from_string(a.required("representation"));
    if (a.has("stamps-only")) options.mode = RepresentationMode::stamps;
    const DetectionParameters p = load_detection_parameters(a);
    DetectedSequence d(a.positionals()[0]);
    const bool by_vertex = !a.has("feature");
    const long long frame = by_vertex ? a.required_integer("frame", 0, std::numeric_limits<std::int32_t>::max()) : 0;
    const long long vertex = by_vertex ? a.required_integer("vertex", 0, std::numeric_limits<std::int32_t>::max()) : 0;
    if (by_vertex) check_frame_and_vertex(d, frame, vertex);
    run_detection(d, p, err);

    std::uint32_t id = 0;
    if (!by_vertex) {
        id = static_cast<std::uint32_t>(a.required_integer("feature", 0, std::numeric_limits<std::uint32_t>::max()));
        if (!d.detector.find_feature(id)) throw NotFoundError("no feature " + std::to_string(id) + " in " + a.positionals()[0]);
    } else {
        const PickResult pick = d.detector.pick_vertex(static_cast<std::size_t>(frame), static_cast<std::uint32_t>(vertex));
        if (!pick.feature)
            throw NotFoundError("frame " + std::to_string(frame) + ", vertex " + std::to_string(vertex) + " is in no feature");
        id = d.detector.features()[*pick.feature].id;
        if (d.detector.summaries()[*pick.feature].boundary() && !a.has("include-boundary"))
            throw NotFoundError("frame " + std::to_string(frame) + ", vertex " + std::to_string(vertex) +
                                " is only in the domain's boundary (feature " + std::to_string(id) +
                                "); --include-boundary copies it");
    }

    std::string chosen;
    const std::unique_ptr<Rasterizer> rasterizer = default_rasterizer(&chosen);
    err << "stamps: " << chosen << "\n";
    ProgressPrinter progress(err, "representing frames");
    Clip clip = copy_features(d.detector, d.store, std::vector<std::uint32_t>{id}, *rasterizer, options,
                              {.on_progress = progress.callback()});
    clip.name = fs::path(clip_path).stem().string();
    write_clip_file(clip_path, clip);

    if (a.has("cut")) {
        const fs::path dir = a.required("cut-out");
        fs::create_directories(dir);
        const auto cut = cut_features(d.detector, d.store, std::vector<std::uint32_t>{id});
        std::size_t next = 0;
        for (std::size_t t = 0; t < d.store.frame_count(); ++t) {
            const fs::path source = d.store.listing().frames[t].path;
            const fs::path target = dir / source.filename();
            if (next < cut.size() && cut[next].first == t)
                write_mesh(target, cut[next++].second, d.store.listing().format);
            else
                fs::copy_file(source, target, fs::copy_options::overwrite_existing);
        }
    }
    if (a.has("json")) {
        out << api::clip_json(clip.name, clip).dump(2) << "\n";
        return exit_ok;
    }
    out << "feature " << id << ": frames " << clip.start() << "-" << clip.end() << ", " << representation_counts(clip) << " frames ("
        << to_string(clip.mode) << ") -> " << clip_path << "\n";
    return exit_ok;
}

int clip_command(const std::vector<std::string>& args, std::ostream& out, std::ostream&)
{
    if (args.empty()) throw UsageError("expected `clip info CLIP [--json]` or `clip stamps CLIP --out DIR`");
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "info") {
        const Arguments a = Arguments::parse(rest, {"json"}, {});
        if (a.positionals().size() != 1) throw UsageError("expected one CLIP argument");
        const Clip clip = read_clip_file(a.positionals()[0]);
        const nlohmann::json j = api::clip_json(fs::path(a.positionals()[0]).stem().string(), clip);
        if (a.has("json")) {
            out << j.dump(2) << "\n";
            return exit_ok;
        }
        out << a.positionals()[0] << ": " << clip.features.size() << " feature(s) from " << clip.source_animation
            << ", source frames " << clip.start() << "-" << clip.end() << " (" << clip.frame_count() << " frames), "
            << representation_counts(clip) << " (representation " << to_string(clip.mode) << "); base " << j["anchor"].dump()
            << ", up " << j["up"].dump() << "\n";
        // Per frame: its representation, why, and the errors measured at copy time.
        for (const ClipFeature& f : clip.features)
            for (const ClipFrame& fr : f.frames) {
                out << "  feature " << f.source_feature_id << " frame " << fr.source_frame << ": " << to_string(fr.kind) << " ("
                    << api::representation_reason(fr, clip.mode) << ")";
                if (fr.round_trip_error >= 0) out << ", round trip " << 100 * fr.round_trip_error << "% of L(F)";
                out << "\n";
            }
        return exit_ok;
    }
    if (args[0] == "stamps") {
        const Arguments a = Arguments::parse(rest, {}, {"out"});
        if (a.positionals().size() != 1) throw UsageError("expected one CLIP argument");
        const Clip clip = read_clip_file(a.positionals()[0]);
        const fs::path dir = a.required("out");
        fs::create_directories(dir);
        const auto written = write_clip_stamps(dir, clip);
        out << written.size() << " files written to " << dir.string() << "\n";
        return exit_ok;
    }
    throw UsageError("unknown clip subcommand '" + args[0] + "' (expected info or stamps)");
}

} // namespace stsculpt::cli
