// The feature-extraction pipeline on the real splash-flip-64 (48 frames, ~50k vertices each), frames
// resident in memory: the whole sequence from scratch on every core, a gamma-only change, a
// beta change, the region and feature labels of a frame, picking by vertex and by ray (warm, and
// the first ray pick of a frame).
#include <benchmark/benchmark.h>

#include <memory>
#include <random>

#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/frame_store.h"

using namespace stsculpt;

namespace {

FrameStore& splash()
{
    static FrameStore store(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64"));
    static bool loaded = [] {
        for (std::size_t t = 0; t < store.frame_count(); ++t) store.frame(t);
        return true;
    }();
    (void)loaded;
    return store;
}

void BM_DetectWholeSequence(benchmark::State& state)
{
    FrameStore& store = splash();
    for (auto _ : state) {
        FeatureDetector detector(store);
        detector.detect({}, {.threads = unsigned(state.range(0))});
        benchmark::DoNotOptimize(detector.features().size());
    }
    state.counters["frames"] = double(store.frame_count());
}
BENCHMARK(BM_DetectWholeSequence)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GammaOnlyChange(benchmark::State& state)
{
    FrameStore& store = splash();
    FeatureDetector detector(store);
    DetectionParameters p;
    detector.detect(p);
    bool flip = false;
    for (auto _ : state) {
        p.gamma = flip ? DetectionParameters{}.gamma : DetectionParameters{}.gamma * 1.2f;
        flip = !flip;
        detector.detect(p, {.threads = 2});
    }
}
BENCHMARK(BM_GammaOnlyChange)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BetaChange(benchmark::State& state)
{
    FrameStore& store = splash();
    FeatureDetector detector(store);
    DetectionParameters p;
    detector.detect(p);
    bool flip = false;
    for (auto _ : state) {
        p.beta = flip ? 10 : 11;
        flip = !flip;
        detector.detect(p, {.threads = 2});
    }
}
BENCHMARK(BM_BetaChange)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PickVertex(benchmark::State& state)
{
    FrameStore& store = splash();
    FeatureDetector detector(store);
    detector.detect({});
    std::mt19937 rng(1);
    const std::size_t t = 26;
    std::uniform_int_distribution<std::uint32_t> vertex(0, std::uint32_t(store.frame(t)->mesh->vertex_count() - 1));
    for (auto _ : state) benchmark::DoNotOptimize(detector.pick_vertex(t, vertex(rng)));
}
BENCHMARK(BM_PickVertex)->Unit(benchmark::kMicrosecond);

// What the frame route reads for the region and feature attributes of one frame.
void BM_RegionAndFeatureLabels(benchmark::State& state)
{
    FrameStore& store = splash();
    FeatureDetector detector(store);
    detector.detect({});
    const std::size_t t = 26;
    for (auto _ : state) {
        benchmark::DoNotOptimize(detector.region(t).data());
        benchmark::DoNotOptimize(detector.feature_labels(t).data());
    }
    state.counters["vertices"] = double(store.frame(t)->mesh->vertex_count());
}
BENCHMARK(BM_RegionAndFeatureLabels)->Unit(benchmark::kMicrosecond);

void BM_PickRay(benchmark::State& state)
{
    FrameStore& store = splash();
    FeatureDetector detector(store);
    detector.detect({});
    for (auto _ : state) benchmark::DoNotOptimize(detector.pick_ray(26, {0.0f, -2.0f, 0.1f}, {0.0f, 1.0f, 0.0f}));
}
BENCHMARK(BM_PickRay)->Unit(benchmark::kMicrosecond);

void BM_PickRayCold(benchmark::State& state)
{
    // The first ray pick of each frame: it builds that frame's box prefilter (one pass over the
    // triangles) before testing the ray. Each iteration picks a frame not picked before; a fresh
    // detection (outside the timing) makes every frame cold again.
    FrameStore& store = splash();
    std::unique_ptr<FeatureDetector> detector;
    std::size_t t = store.frame_count();
    for (auto _ : state) {
        if (t == store.frame_count()) {
            state.PauseTiming();
            detector = std::make_unique<FeatureDetector>(store);
            detector->detect({});
            t = 0;
            state.ResumeTiming();
        }
        benchmark::DoNotOptimize(detector->pick_ray(t++, {0.0f, -2.0f, 0.1f}, {0.0f, 1.0f, 0.0f}));
    }
}
BENCHMARK(BM_PickRayCold)->Unit(benchmark::kMicrosecond)->Iterations(96);

} // namespace

BENCHMARK_MAIN();
