// `stsculpt generate plane|ocean|subdivided`: procedural targets, or a sequence's frames refined by
// Loop subdivision (production-size test data), written as a numbered frame sequence.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <utility>

#include <OpenMesh/Core/System/omstream.hh>
#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/subdivision.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/parallel.h"
#include "stsculpt/procedural/procedural.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::cli {

namespace {

std::optional<float> float_option(const Arguments& a, const std::string& name)
{
    const auto v = a.value(name);
    if (!v) return std::nullopt;
    return parse_float_value(name, *v);
}

// The file name `info` and `render` read back: frame_0000.ply ...; bobj gets its .bobj.gz.
std::filesystem::path frame_path(const std::filesystem::path& dir, std::size_t frame, MeshFormat format)
{
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu", frame);
    std::string file = name;
    file += '.';
    file += format == MeshFormat::bobj ? std::string_view("bobj.gz") : format_name(format);
    return dir / file;
}

MeshFormat output_format(const Arguments& a)
{
    const MeshFormat format = parse_format_name(a.value("format").value_or("ply"));
    if (format != MeshFormat::obj && format != MeshFormat::ply && format != MeshFormat::bobj)
        throw UsageError("option --format must be obj, ply or bobj");
    return format;
}

void create_folder(const std::filesystem::path& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError(dir.string() + ": cannot create the folder: " + ec.message());
}

/// `generate subdivided`: each frame of --source refined --levels times; with --frames above the
/// source's count, the sequence repeats, its repeats hard links to the frames written first (so a
/// 300-frame sequence of 1M-vertex frames costs the disk of the distinct ones).
int generate_subdivided(const Arguments& a, std::ostream& out, std::ostream& err)
{
    for (const char* name : {"size", "resolution", "wind-speed", "wind-direction", "choppiness", "seed", "fps"})
        if (a.has(name)) throw UsageError(std::string("option --") + name + " does not apply to subdivided");
    const SequenceListing source = list_sequence(a.required("source"));
    const auto levels = static_cast<int>(a.required_integer("levels", 0, 6));
    const std::size_t frames = a.has("frames") ? static_cast<std::size_t>(a.required_integer("frames", 1, 100000))
                                               : source.frames.size();
    const std::filesystem::path dir = a.required("out");
    const MeshFormat format = output_format(a);
    create_folder(dir);

    const std::size_t distinct = std::min(frames, source.frames.size());
    std::vector<std::size_t> vertices(distinct), faces(distinct), refused(distinct);
    // OpenMesh reports each face it refuses on its error stream; they are counted instead.
    omerr().disable();
    ProgressPrinter progress(err, "subdividing frames");
    try {
        parallel_for(
            distinct,
            [&](std::size_t t) {
                const SubdivisionResult r = loop_subdivide(read_mesh(source.frames[t].path), levels);
                vertices[t] = r.mesh.vertex_count();
                faces[t] = r.mesh.face_count();
                refused[t] = r.faces_refused;
                write_mesh(frame_path(dir, t, format), r.mesh, format);
            },
            {.on_progress = progress.callback()});
    } catch (...) {
        omerr().enable();
        throw;
    }
    omerr().enable();
    progress.finish();
    for (std::size_t t = distinct; t < frames; ++t) {
        const std::filesystem::path first = frame_path(dir, t % distinct, format), copy = frame_path(dir, t, format);
        std::error_code ec;
        std::filesystem::remove(copy, ec);
        std::filesystem::create_hard_link(first, copy, ec);
        if (ec && !std::filesystem::copy_file(first, copy, ec))
            throw IoError(copy.string() + ": cannot write the repeated frame: " + ec.message());
    }

    const std::size_t most = *std::max_element(vertices.begin(), vertices.end());
    std::size_t refused_total = 0;
    for (std::size_t r : refused) refused_total += r;
    if (a.has("json")) {
        const nlohmann::json j = {{"frames", frames},         {"distinct_frames", distinct}, {"out", dir.string()},
                                  {"format", std::string(format_name(format))},
                                  {"levels", levels},         {"vertices", vertices},      {"faces", faces},
                                  {"faces_refused", refused_total}};
        out << j.dump(2) << "\n";
        return exit_ok;
    }
    out << "wrote " << frames << " frames (" << distinct << " distinct, up to " << most << " vertices; " << refused_total
        << " input faces refused at complex edges) to " << dir.string() << " as " << format_name(format) << "\n";
    return exit_ok;
}

} // namespace

int generate_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json"},
                                         {"frames", "out", "size", "resolution", "format", "wind-speed", "wind-direction",
                                          "choppiness", "seed", "fps", "source", "levels"});
    const std::string kind = a.positionals().size() == 1 ? a.positionals()[0] : "";
    if (kind != "plane" && kind != "ocean" && kind != "subdivided")
        throw UsageError("expected the kind to generate: plane, ocean or subdivided");
    if (kind == "subdivided") return generate_subdivided(a, out, err);
    for (const char* name : {"source", "levels"})
        if (a.has(name)) throw UsageError(std::string("option --") + name + " applies to subdivided only");
    const bool ocean = kind == "ocean";
    if (!ocean)
        for (const char* name : {"wind-speed", "wind-direction", "choppiness", "seed", "fps"})
            if (a.has(name)) throw UsageError(std::string("option --") + name + " applies to ocean only");

    const int frames = static_cast<int>(a.required_integer("frames", 1, 100000));
    const std::filesystem::path dir = a.required("out");
    const MeshFormat format = output_format(a);

    // Everything is validated (by the core's option checks too) before the folder is touched.
    OceanOptions ocean_options;
    PlaneOptions plane_options;
    TriangleMesh plane;
    std::size_t vertices = 0, faces = 0;
    if (ocean) {
        ocean_options.frames = frames;
        if (auto v = float_option(a, "size")) ocean_options.size = *v;
        if (auto v = a.integer("resolution", 4, 2048)) ocean_options.resolution = static_cast<int>(*v);
        if (auto v = float_option(a, "wind-speed")) ocean_options.wind_speed = *v;
        if (auto v = float_option(a, "wind-direction")) ocean_options.wind_direction_degrees = *v;
        if (auto v = float_option(a, "choppiness")) ocean_options.choppiness = *v;
        if (auto v = float_option(a, "fps")) ocean_options.fps = *v;
        if (auto v = a.integer("seed", 0, 4294967295LL)) ocean_options.seed = static_cast<std::uint32_t>(*v);
        if ((ocean_options.resolution & (ocean_options.resolution - 1)) != 0)
            throw UsageError("option --resolution must be a power of two for ocean, got " +
                             std::to_string(ocean_options.resolution));
        // The core's checks of the float options, run on a 4 x 4 grid (microseconds).
        OceanOptions probe = ocean_options;
        probe.resolution = 4;
        probe.frames = 1;
        ocean_frame(probe, 0);
        const std::size_t n = static_cast<std::size_t>(ocean_options.resolution) + 1;
        vertices = n * n;
        faces = 2 * (n - 1) * (n - 1);
    } else {
        plane_options.frames = 1;  // one mesh, written `frames` times
        if (auto v = float_option(a, "size")) plane_options.size = *v;
        if (auto v = a.integer("resolution", 2, 4097)) plane_options.resolution = static_cast<int>(*v);
        plane = std::move(generate_plane(plane_options).front());
        const std::size_t n = static_cast<std::size_t>(plane_options.resolution);
        vertices = n * n;
        faces = 2 * (n - 1) * (n - 1);
    }

    create_folder(dir);

    ProgressPrinter progress(err, ocean ? "generating ocean frames" : "writing plane frames");
    if (ocean) {
        generate_ocean(
            ocean_options,
            [&](int t, TriangleMesh&& mesh) { write_mesh(frame_path(dir, static_cast<std::size_t>(t), format), mesh, format); },
            {.on_progress = progress.callback()});
    } else {
        parallel_for(
            static_cast<std::size_t>(frames),
            [&](std::size_t t) { write_mesh(frame_path(dir, t, format), plane, format); },
            {.on_progress = progress.callback()});
    }
    progress.finish();

    if (a.has("json")) {
        const nlohmann::json j = {{"frames", frames},     {"out", dir.string()}, {"format", std::string(format_name(format))},
                                  {"vertices", vertices}, {"faces", faces}};
        out << j.dump(2) << "\n";
        return exit_ok;
    }
    out << "wrote " << frames << " " << a.positionals()[0] << " frames (" << vertices << " vertices, " << faces
        << " faces each) to " << dir.string() << " as " << format_name(format) << "\n";
    return exit_ok;
}

} // namespace stsculpt::cli
