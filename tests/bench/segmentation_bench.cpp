// Segmentation and frame-feature statistics on ~50k-vertex frames (target: under ~1 ms per frame on
// one core), plus the morphology that usually precedes them.

#include <benchmark/benchmark.h>

#include <cmath>
#include <exception>

#include "stsculpt/features/morphology.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace {

using namespace stsculpt;

struct Frame {
    TriangleMesh mesh;
    VertexAdjacency adjacency;
    VertexMask mask;
    bool ok = false;
};

// 224 x 224 = 50,176 vertices of a wavy sheet; the mask is the crests, a few dozen blobs.
const Frame& synthetic_frame()
{
    static const Frame frame = [] {
        Frame f;
        f.mesh = test::grid(224, 1.0f, [](float x, float y) { return 0.02f * std::sin(25 * x) * std::cos(19 * y); });
        f.adjacency = vertex_adjacency(f.mesh);
        f.mask.resize(f.mesh.vertex_count());
        for (std::size_t v = 0; v < f.mask.size(); ++v) f.mask[v] = f.mesh.positions[v].z > 0.012f ? 1 : 0;
        f.ok = true;
        return f;
    }();
    return frame;
}

// splash-flip-64 frame 36 (51,882 vertices): everything above the pool surface, the jet and droplets.
const Frame& real_frame()
{
    static const Frame frame = [] {
        Frame f;
        try {
            f.mesh = read_mesh(STSCULPT_SHARED_DATA "/splash-flip-64/fluid_mesh_0036.bobj.gz");
        } catch (const std::exception&) {
            return f;
        }
        f.adjacency = vertex_adjacency(f.mesh);
        f.mask.resize(f.mesh.vertex_count());
        for (std::size_t v = 0; v < f.mask.size(); ++v) f.mask[v] = f.mesh.positions[v].z > -0.2f ? 1 : 0;
        f.ok = true;
        return f;
    }();
    return frame;
}

const Frame& frame_for(const benchmark::State& state) { return state.range(0) == 0 ? synthetic_frame() : real_frame(); }

void set_labels(benchmark::State& state, const Frame& f, const VertexMask& mask)
{
    state.SetLabel((state.range(0) == 0 ? "synthetic " : "splash-64 f36 ") + std::to_string(f.mesh.vertex_count()) +
                   " v, " + std::to_string(member_count(mask)) + " in mask");
}

void BM_ConnectedComponents(benchmark::State& state)
{
    const Frame& f = frame_for(state);
    if (!f.ok) return state.SkipWithError("frame not readable");
    for (auto _ : state) benchmark::DoNotOptimize(connected_components(f.mask, f.adjacency));
    set_labels(state, f, f.mask);
}

void BM_FrameFeatureStats(benchmark::State& state)
{
    const Frame& f = frame_for(state);
    if (!f.ok) return state.SkipWithError("frame not readable");
    const VertexComponents c = connected_components(f.mask, f.adjacency);
    for (auto _ : state) benchmark::DoNotOptimize(frame_feature_stats(f.mesh, f.adjacency, c.labels, c.count));
    state.counters["components"] = double(c.count);
    set_labels(state, f, f.mask);
}

void BM_FrameFeatures(benchmark::State& state)
{
    const Frame& f = frame_for(state);
    if (!f.ok) return state.SkipWithError("frame not readable");
    for (auto _ : state) benchmark::DoNotOptimize(frame_features(f.mesh, f.adjacency, f.mask));
    set_labels(state, f, f.mask);
}

void BM_WholeMeshFrameFeatures(benchmark::State& state)
{
    const Frame& f = frame_for(state);
    if (!f.ok) return state.SkipWithError("frame not readable");
    const VertexMask all(f.mesh.vertex_count(), 1);
    for (auto _ : state) benchmark::DoNotOptimize(frame_features(f.mesh, f.adjacency, all));
    set_labels(state, f, all);
}

void BM_Closing(benchmark::State& state)
{
    const Frame& f = frame_for(state);
    if (!f.ok) return state.SkipWithError("frame not readable");
    const int order = int(state.range(1));
    for (auto _ : state) benchmark::DoNotOptimize(closing(f.mask, f.adjacency, order));
    set_labels(state, f, f.mask);
}

BENCHMARK(BM_ConnectedComponents)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrameFeatureStats)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrameFeatures)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WholeMeshFrameFeatures)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Closing)->Args({0, 1})->Args({0, 4})->Args({1, 1})->Args({1, 4})->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
