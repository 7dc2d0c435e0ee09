// Draco frames (server/api/draco_frame.h): encode and decode time and payload size for frame 26 of
// splash-flip-64 (about 52k vertices) with no attributes and with three (curvature, region,
// feature: what the Frames route sends), at compression levels 5, 7 and 10; and Debian's
// `draco_encoder -cl 7 -qp 14` on the same frame as a binary PLY, timed as a whole process through
// std::system, against our in-process encode of the same geometry (counter `ours_over_cli`; the goal
// is <= 1).
//
// Attributes: curvature is the real per-vertex curvature (so its size is representative, unlike a
// linear function Draco's prediction would make nearly free), region its sign (0 or 1), feature
// floor(10 z) as a stand-in id.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "api/draco_frame.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace {

using namespace stsculpt;

const TriangleMesh& geometry()
{
    static const TriangleMesh frame = [] {
        TriangleMesh m = read_mesh(test::shared_data("splash-flip-64") / "fluid_mesh_0026.bobj.gz");
        m.attributes.clear();  // the reader keeps bobj normals; the frames carry their own
        return m;
    }();
    return frame;
}

const TriangleMesh& with_attributes()
{
    static const TriangleMesh frame = [] {
        TriangleMesh m = geometry();
        CurvatureOptions options;
        options.length_scale = m.bounding_box().diagonal();
        VertexAttribute curvature{"curvature", 1, vertex_curvature(m, options)};
        VertexAttribute region{"region", 1, {}}, feature{"feature", 1, {}};
        for (std::size_t i = 0; i < m.vertex_count(); ++i) {
            region.values.push_back(curvature.values[i] > 0 ? 1.0f : 0.0f);
            feature.values.push_back(std::floor(10.0f * m.positions[i].z));
        }
        m.attributes = {curvature, region, feature};
        return m;
    }();
    return frame;
}

std::vector<const VertexAttribute*> attributes_of(const TriangleMesh& m)
{
    std::vector<const VertexAttribute*> out;
    for (const VertexAttribute& a : m.attributes) out.push_back(&a);
    return out;
}

double raw_bytes(const TriangleMesh& m, std::size_t attribute_floats_per_vertex)
{
    return double(m.vertex_count() * (12 + 4 * attribute_floats_per_vertex) + m.face_count() * 12);
}

// state.range(0): attribute count (0 or 3); state.range(1): compression level.
void BM_Encode(benchmark::State& state)
{
    const TriangleMesh& m = state.range(0) == 0 ? geometry() : with_attributes();
    const auto attributes = state.range(0) == 0 ? std::vector<const VertexAttribute*>{} : attributes_of(m);
    const api::DracoOptions options{.compression_level = int(state.range(1))};
    std::size_t bytes = 0;
    for (auto _ : state) {
        const api::DracoFrame frame = api::encode_draco_frame(m, attributes, options);
        bytes = frame.bytes.size();
        benchmark::DoNotOptimize(frame.bytes.data());
    }
    state.counters["vertices"] = double(m.vertex_count());
    state.counters["bytes"] = double(bytes);
    state.counters["raw_over_bytes"] = raw_bytes(m, attributes.size()) / double(bytes);
}
BENCHMARK(BM_Encode)->ArgsProduct({{0, 3}, {5, 7, 10}})->ArgNames({"attrs", "level"})->Unit(benchmark::kMillisecond);

void BM_Decode(benchmark::State& state)
{
    const TriangleMesh& m = state.range(0) == 0 ? geometry() : with_attributes();
    const auto attributes = state.range(0) == 0 ? std::vector<const VertexAttribute*>{} : attributes_of(m);
    const api::DracoFrame frame =
        api::encode_draco_frame(m, attributes, {.compression_level = int(state.range(1))});
    for (auto _ : state) {
        TriangleMesh decoded = api::decode_draco_frame(frame.bytes, frame.attributes_header);
        benchmark::DoNotOptimize(decoded.positions.data());
    }
    state.counters["bytes"] = double(frame.bytes.size());
}
BENCHMARK(BM_Decode)->ArgsProduct({{0, 3}, {5, 7, 10}})->ArgNames({"attrs", "level"})->Unit(benchmark::kMillisecond);

/// The CLI as a whole process (start-up, PLY parsing, encode, file write), each iteration timed
/// with a wall clock around std::system; then our encode of the same geometry at the same settings.
void BM_CliEncodeVersusOurs(benchmark::State& state)
{
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("stsculpt-draco-bench-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    write_mesh(dir / "frame.ply", geometry(), MeshFormat::ply);
    const std::string command = "draco_encoder -i '" + (dir / "frame.ply").string() + "' -o '" +
                                (dir / "out.drc").string() + "' -cl 7 -qp 14 > '" + (dir / "log.txt").string() +
                                "' 2>&1";
    double cli_seconds = 0;
    std::int64_t runs = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        const int rc = std::system(command.c_str());
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (rc != 0) {
            state.SkipWithError("draco_encoder failed (is the Debian package `draco` installed?)");
            break;
        }
        state.SetIterationTime(s);
        cli_seconds += s;
        ++runs;
    }
    if (runs == 0) return;
    // The CLI's own report of its encode step, without process start-up and PLY parsing.
    std::ifstream log(dir / "log.txt");
    std::stringstream text;
    text << log.rdbuf();
    std::smatch match;
    const std::string log_text = text.str();
    if (std::regex_search(log_text, match, std::regex(R"(\((\d+) ms to encode\))")))
        state.counters["cli_self_reported_ms"] = std::stod(match[1]);
    state.counters["cli_bytes"] = double(std::filesystem::file_size(dir / "out.drc"));

    constexpr int kOurRuns = 10;
    std::size_t our_bytes = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kOurRuns; ++i) {
        const api::DracoFrame frame = api::encode_draco_frame(geometry(), {}, {.position_bits = 14, .compression_level = 7});
        our_bytes = frame.bytes.size();
        benchmark::DoNotOptimize(frame.bytes.data());
    }
    const double ours = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kOurRuns;
    const double cli = cli_seconds / double(runs);
    state.counters["cli_ms"] = cli * 1e3;
    state.counters["ours_ms"] = ours * 1e3;
    state.counters["ours_over_cli"] = ours / cli;
    state.counters["our_bytes"] = double(our_bytes);
    std::filesystem::remove_all(dir);
}
BENCHMARK(BM_CliEncodeVersusOurs)->UseManualTime()->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
