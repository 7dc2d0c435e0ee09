// `stsculpt generate plane|ocean`: procedural targets written as a numbered frame sequence.
#include <cstdio>
#include <filesystem>
#include <utility>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/parallel.h"
#include "stsculpt/procedural/procedural.h"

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

} // namespace

int generate_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(
        args, {"json"},
        {"frames", "out", "size", "resolution", "format", "wind-speed", "wind-direction", "choppiness", "seed", "fps"});
    if (a.positionals().size() != 1 || (a.positionals()[0] != "plane" && a.positionals()[0] != "ocean"))
        throw UsageError("expected the kind to generate: plane or ocean");
    const bool ocean = a.positionals()[0] == "ocean";
    if (!ocean)
        for (const char* name : {"wind-speed", "wind-direction", "choppiness", "seed", "fps"})
            if (a.has(name)) throw UsageError(std::string("option --") + name + " applies to ocean only");

    const int frames = static_cast<int>(a.required_integer("frames", 1, 100000));
    const std::filesystem::path dir = a.required("out");
    const MeshFormat format = parse_format_name(a.value("format").value_or("ply"));
    if (format != MeshFormat::obj && format != MeshFormat::ply && format != MeshFormat::bobj)
        throw UsageError("option --format must be obj, ply or bobj");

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

    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError(dir.string() + ": cannot create the folder: " + ec.message());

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
