// Per-frame detection broken down by step (adjacency, raw curvature, the wall band, diffusion, the
// region, components with statistics) and all of them in a row on one frame of wake-diag-flip (~25k vertices) and of
// splash-flip-64 (~50k), one core (every step also on that frame after two levels of Loop
// subdivision, ~830k vertices, but the aggregation and the sequence); a gamma change's frame with and without the adjacency, and the
// region field that spares it; aggregation of the whole wake sequence per method; and the whole
// wake sequence detected from scratch. Arg 0: wake-diag-flip, 1: splash-flip-64, 2: subdivided.
#include <benchmark/benchmark.h>

#include "stsculpt/features/detection.h"
#include "stsculpt/features/domain_walls.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/subdivision.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/sequence/frame_store.h"

using namespace stsculpt;

namespace {

/// One frame (24 of 48) and what the steps before each one produce, computed once.
struct StepInputs {
    std::unique_ptr<FrameStore> store;
    BoundingBox domain;
    float l = 1;
    std::shared_ptr<const TriangleMesh> mesh;
    VertexAdjacency adjacency;
    std::vector<float> raw, diffused;
    VertexMask band, region;

    explicit StepInputs(const char* name, int subdivision_levels = 0)
    {
        store = std::make_unique<FrameStore>(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/" + name));
        for (std::size_t t = 0; t < store->frame_count(); ++t) domain.add(store->frame(t)->mesh->bounding_box());
        l = domain.diagonal();
        mesh = store->frame(24)->mesh;
        if (subdivision_levels > 0)
            mesh = std::make_shared<const TriangleMesh>(loop_subdivide(*mesh, subdivision_levels).mesh);
        adjacency = vertex_adjacency(*mesh);
        raw = vertex_curvature(*mesh, {.length_scale = l});
        band = domain_wall_band(*mesh, domain);
        const DetectionParameters p;
        diffused = diffuse_curvature(raw, adjacency, {.iterations = p.beta, .lambda = p.lambda});
        region = detection_region(diffused, *mesh, adjacency, p);
    }
};

StepInputs& frame(std::int64_t which)
{
    static StepInputs wake("wake-diag-flip"), splash("splash-flip-64");
    if (which == 2) {
        // Production size: the splash frame after two levels of Loop subdivision (~830k vertices).
        static StepInputs large("splash-flip-64", 2);
        return large;
    }
    return which == 0 ? wake : splash;
}

void BM_Adjacency(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(vertex_adjacency(*f.mesh));
    state.counters["vertices"] = double(f.mesh->vertex_count());
}
void BM_RawCurvature(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(vertex_curvature(*f.mesh, {.length_scale = f.l}));
}
void BM_WallBand(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(domain_wall_band(*f.mesh, f.domain));
}
void BM_Diffusion(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    const DetectionParameters p;
    for (auto _ : state) benchmark::DoNotOptimize(diffuse_curvature(f.raw, f.adjacency, {.iterations = p.beta, .lambda = p.lambda}));
}
void BM_Region(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    const DetectionParameters p;
    for (auto _ : state) benchmark::DoNotOptimize(detection_region(f.diffused, *f.mesh, f.adjacency, p));
}
void BM_ComponentsAndStats(benchmark::State& state)
{
    StepInputs& f = frame(state.range(0));
    for (auto _ : state)
        benchmark::DoNotOptimize(frame_features(*f.mesh, f.adjacency, f.region, nullptr, {.curvature = f.diffused, .wall_band = f.band}));
}
void BM_RegionField(benchmark::State& state)
{
    // What a detector under a cache budget adds to a frame whose adjacency it will release: the
    // closing of order 4 as grey-level filters of the diffused curvature.
    StepInputs& f = frame(state.range(0));
    const DetectionParameters p;
    for (auto _ : state) benchmark::DoNotOptimize(apply_morphology_to_field(f.diffused, f.adjacency, p.morphology));
}
void BM_GammaFrame(benchmark::State& state)
{
    // One frame of a gamma change whose adjacency was released: arg 1 0 makes the adjacency again
    // (threshold, closing, components, statistics); 1 thresholds the region field and finds the
    // components from the faces.
    StepInputs& f = frame(state.range(0));
    const DetectionParameters p;
    const std::vector<float> field = apply_morphology_to_field(f.diffused, f.adjacency, p.morphology);
    const FrameFeatureInputs inputs{.curvature = f.diffused, .wall_band = f.band};
    for (auto _ : state) {
        if (state.range(1) == 0) {
            const VertexAdjacency adjacency = vertex_adjacency(*f.mesh);
            const VertexMask region = detection_region(f.diffused, *f.mesh, adjacency, p);
            benchmark::DoNotOptimize(frame_features(*f.mesh, adjacency, region, nullptr, inputs));
        } else {
            const VertexMask region = curvature_region(field, {.gamma = p.gamma});
            benchmark::DoNotOptimize(frame_features(*f.mesh, region, nullptr, inputs));
        }
    }
}
void BM_WholeFrame(benchmark::State& state)
{
    // Every step above on the frame, one after another, as the detector runs them on a new frame.
    StepInputs& f = frame(state.range(0));
    const DetectionParameters p;
    for (auto _ : state) {
        const VertexAdjacency adjacency = vertex_adjacency(*f.mesh);
        const std::vector<float> raw = vertex_curvature(*f.mesh, {.length_scale = f.l});
        const VertexMask band = domain_wall_band(*f.mesh, f.domain);
        const std::vector<float> diffused = diffuse_curvature(raw, adjacency, {.iterations = p.beta, .lambda = p.lambda});
        const VertexMask region = detection_region(diffused, *f.mesh, adjacency, p);
        benchmark::DoNotOptimize(frame_features(*f.mesh, adjacency, region, nullptr, {.curvature = diffused, .wall_band = band}));
    }
}

BENCHMARK(BM_Adjacency)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RawCurvature)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WallBand)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Diffusion)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Region)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ComponentsAndStats)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RegionField)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GammaFrame)->Args({1, 0})->Args({1, 1})->Args({2, 0})->Args({2, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeFrame)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_AggregateWake(benchmark::State& state)
{
    // Arg: 0 greedy, 1 optimal, 2 connected.
    static const auto [frames, l] = [] {
        StepInputs& f = frame(0);
        FeatureDetector d(*f.store);
        d.detect({});
        std::vector<FrameFeatures> all;
        for (std::size_t t = 0; t < f.store->frame_count(); ++t) {
            const auto s = d.frame_features(t);
            all.emplace_back(s.begin(), s.end());
        }
        return std::pair{all, d.characteristic_length()};
    }();
    AggregationOptions o;
    o.method = AggregationMethod(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(aggregate(frames, l, o).features.size());
    state.SetLabel(to_string(o.method));
}
BENCHMARK(BM_AggregateWake)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

void BM_DetectWakeSequence(benchmark::State& state)
{
    // Args: threads, and 1 for a cache budget of a tenth of what detection keeps (the pieces of
    // about 5 frames of 48). Counters: what the detector keeps per vertex of the sequence.
    FrameStore& store = *frame(0).store;
    std::size_t vertices = 0;
    for (std::size_t t = 0; t < store.frame_count(); ++t) vertices += store.frame(t)->mesh->vertex_count();
    std::size_t cached = 0, results = 0;
    for (auto _ : state) {
        FeatureDetector detector(store);
        if (state.range(1)) detector.set_cache_budget(vertices * 4);
        detector.detect({}, {.threads = unsigned(state.range(0))});
        benchmark::DoNotOptimize(detector.features().size());
        cached = detector.cached_bytes(), results = detector.result_bytes();
    }
    state.counters["cached_B_per_vertex"] = double(cached) / double(vertices);
    state.counters["result_B_per_vertex"] = double(results) / double(vertices);
}
BENCHMARK(BM_DetectWakeSequence)->Args({1, 0})->Args({2, 0})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
