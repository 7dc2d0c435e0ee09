// `stsculpt paste` and `stsculpt render` (spec cli.md): edits kept in a project file, evaluated
// into frames on disk.
#include <filesystem>
#include <limits>

#include "api/project_json.h"
#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/detection_input.h"
#include "cli/progress.h"
#include "cli/project_target.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/error.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::cli {

namespace fs = std::filesystem;

namespace {

fs::path absolute_normal(const fs::path& p) { return fs::absolute(p).lexically_normal(); }

struct VecText {
    const Vec3f& v;
    friend std::ostream& operator<<(std::ostream& o, const VecText& t) { return o << "(" << t.v.x << ", " << t.v.y << ", " << t.v.z << ")"; }
};

template <class Parse>
auto optional_value(const Arguments& a, const char* name, Parse parse) -> std::optional<decltype(parse(name, std::string()))>
{
    const auto v = a.value(name);
    if (!v) return std::nullopt;
    return parse(name, *v);
}

} // namespace

int paste_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"in-place", "json"},
                                         {"project", "target", "clip", "position", "rotation", "scale", "height", "start-frame",
                                          "time-scale", "fade-in", "fade-out", "params"});
    if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals()[0] + "'");
    const fs::path project_file = a.required("project");
    const fs::path clip_file = a.required("clip");
    if (a.has("in-place"))
        for (const char* o : {"position", "rotation", "scale", "height", "start-frame", "time-scale"})
            if (a.has(o)) throw UsageError(std::string("--in-place pastes the clip exactly where and when it was taken from; it cannot take --") + o);

    // Every option is parsed before anything is read, so that a typo costs nothing.
    const auto position = optional_value(a, "position", parse_vec3_value);
    const auto rotation = optional_value(a, "rotation", parse_quat_value);
    const auto scale = optional_value(a, "scale", parse_vec3_value);
    const auto height = optional_value(a, "height", parse_float_value);
    const auto start = optional_value(a, "start-frame", parse_float_value);
    const auto time_scale = optional_value(a, "time-scale", parse_float_value);
    const auto fade_in = optional_value(a, "fade-in", parse_float_value);
    const auto fade_out = optional_value(a, "fade-out", parse_float_value);
    // The detection parameters the project records (PUT /detection's body), for whoever detects
    // features on its target again; they do not change how the edits evaluate.
    const std::optional<DetectionParameters> detection =
        a.has("params") ? std::optional(load_detection_parameters(a)) : std::nullopt;

    api::Project project;
    const bool exists = fs::exists(project_file);
    if (exists) {
        project = api::read_project(project_file);
        if (a.has("target") && absolute_normal(*a.value("target")) != absolute_normal(project.target))
            throw UsageError("--target " + *a.value("target") + " is not the project's target " + project.target.string());
    } else {
        if (!a.has("target")) throw UsageError(project_file.string() + " does not exist yet: give --target SEQ to create it");
        project.target = *a.value("target");
        const SequenceListing listing = list_sequence(project.target.string());
        project.frames = listing.frames.size();
        project.target_checksum = api::listing_checksum(listing);
    }

    ClipReference clip = api::load_clip_reference(clip_file);
    if (clip.clip->frame_count() == 0) throw InputError(clip_file.string(), {}, "the clip has no frames");
    PasteParameters p;
    // Defaults: where and when the clip was taken from (its base, its first source frame).
    p.position = position.value_or(clip.clip->base);
    p.height = height.value_or(0.0f);
    p.start_frame = start.value_or(static_cast<float>(clip.clip->start()));
    p.rotation = rotation ? normalized(*rotation) : Quat{};
    p.scale = scale.value_or(Vec3f{1, 1, 1});
    p.time_scale = time_scale.value_or(1.0f);
    p.fade_in = fade_in.value_or(0.0f);
    p.fade_out = fade_out.value_or(0.0f);
    validate(p);

    if (detection) project.detection = detection;
    const Edit edit = PasteEdit{clip, p};
    const std::vector<std::size_t> touched = frames_touched(edit, project.frames);
    project.edits.push_back(edit);
    api::write_project(project_file, project.target, project.frames, project.detection, project.edits, project.target_checksum);

    const std::size_t id = project.edits.size() - 1;
    if (touched.empty())
        err << "warning: paste " << id << " shows in none of the target's " << project.frames << " frames\n";
    if (a.has("json")) {
        out << nlohmann::json{{"id", id}, {"revision", project.edits.size()}}.dump(2) << "\n";
        return exit_ok;
    }
    out << (exists ? "" : "created ") << project_file.string() << ": paste " << id << " of " << clip_file.string() << " at "
        << VecText{p.position};
    if (!touched.empty()) out << ", target frames " << touched.front() << "-" << touched.back();
    out << "\n";
    return exit_ok;
}

SequenceListing project_target(const api::Project& project, const fs::path& project_file, const std::optional<std::string>& other_target)
{
    // --target renders the project's edits onto another sequence of as many frames (a full
    // resolution one, edited as a low resolution proxy): pastes place clips in space and time,
    // which transfers; cuts name vertex indices of the project's own frames, which do not.
    if (other_target) {
        for (const Edit& e : project.edits)
            if (std::holds_alternative<CutEdit>(e))
                throw UsageError("--target: the project's cuts name vertices of its own target " + project.target.string() +
                                 " and do not transfer to another sequence; render it without --target");
    }
    SequenceListing listing = list_sequence(other_target ? *other_target : project.target.string());
    if (listing.frames.size() != project.frames) {
        if (other_target)
            throw UsageError("--target " + *other_target + " has " + std::to_string(listing.frames.size()) +
                             " frames; the project's edits were made for " + std::to_string(project.frames));
        throw InputError(project_file.string(), {},
                         "field target.frames: the project was saved for " + std::to_string(project.frames) + " frames, " +
                             project.target.string() + " has " + std::to_string(listing.frames.size()));
    }
    if (!other_target && project.target_checksum && *project.target_checksum != api::listing_checksum(listing))
        throw InputError(project_file.string(), {},
                         "field target.checksum: target " + project.target.string() +
                             " changed since the project was saved (its frame files' names or sizes differ); "
                             "render --target SEQ renders the edits onto another sequence deliberately");
    return listing;
}

int render_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json"}, {"project", "frames", "format", "out", "target"});
    if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals()[0] + "'");
    const fs::path project_file = a.required("project");
    const MeshFormat format = parse_format_name(a.required("format"));
    if (format != MeshFormat::obj && format != MeshFormat::ply && format != MeshFormat::bobj)
        throw UsageError("--format must be obj, ply or bobj (no writer for " + std::string(format_name(format)) + ")");
    const fs::path dir = a.required("out");
    const auto range = optional_value(a, "frames", parse_range_value);

    const api::Project project = api::read_project(project_file);
    FrameStore store(project_target(project, project_file, a.value("target")));
    const std::size_t first = range ? range->first : 0;
    const std::size_t last = range ? range->second : store.frame_count() - 1;
    if (last >= store.frame_count())
        throw UsageError("--frames " + *a.value("frames") + " is beyond the target's frames 0-" + std::to_string(store.frame_count() - 1));

    EditModel model(store);
    ProgressPrinter progress(err, "writing frames");
    try {
        for (std::size_t i = 0; i < project.edits.size(); ++i) model.add(project.edits[i]);
        export_frames(model, first, last, format, dir, {.on_progress = progress.callback()});
    } catch (const UsageError& e) {
        // The range and format are checked above: what is left is the project's own content (a
        // cut vertex beyond its frame, say).
        throw InputError(project_file.string(), {}, e.what());
    }
    progress.finish();

    if (a.has("json")) {
        nlohmann::json files = nlohmann::json::array();
        for (std::size_t t = first; t <= last; ++t) files.push_back(export_file_name(t, format));
        out << nlohmann::json{{"format", format_name(format)}, {"frames", {first, last}}, {"files", files}}.dump(2) << "\n";
        return exit_ok;
    }
    out << "frames " << first << "-" << last << " (" << (last - first + 1) << ") written to " << dir.string() << "\n";
    return exit_ok;
}

} // namespace stsculpt::cli
