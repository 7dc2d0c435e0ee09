// Stamping and insertion on the real splash (../shared/data/splash-flip-64): the 48-frame wall
// feature and the crown stamped with headless EGL and with the CPU reference, and one insertion
// of a crown frame into a 50k-vertex frame.
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/insertion.h"

using namespace stsculpt;

namespace {

struct Splash {
    FrameStore store{list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64")};
    FeatureDetector detector{store};
    std::uint32_t longest = 0, crown = 0;

    Splash()
    {
        detector.detect({});
        const SpaceTimeFeature* best = &detector.features()[0];
        for (const SpaceTimeFeature& f : detector.features())
            if (f.end - f.start > best->end - best->start) best = &f;
        longest = best->id;
        const TriangleMesh& frame = *store.frame(10)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        crown = detector.features()[*detector.pick_vertex(10, top).feature].id;
    }
};

Splash& splash()
{
    static Splash s;
    return s;
}

void stamp(benchmark::State& state, bool egl, bool crown)
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    Splash& s = splash();
    std::unique_ptr<Rasterizer> rasterizer = egl ? egl_rasterizer() : cpu_rasterizer();
    const std::uint32_t id = crown ? s.crown : s.longest;
    std::size_t frames = 0, texels = 0;
    for (auto _ : state) {
        const Clip clip = copy_features(s.detector, s.store, std::vector<std::uint32_t>{id}, *rasterizer);
        frames = clip.frame_count();
        texels = clip_size(clip).texels;
    }
    state.counters["frames"] = double(frames);
    state.counters["texels"] = double(texels);
}

void BM_StampLongestFeatureCpu(benchmark::State& state) { stamp(state, false, false); }
void BM_StampLongestFeatureEgl(benchmark::State& state) { stamp(state, true, false); }
void BM_StampCrownCpu(benchmark::State& state) { stamp(state, false, true); }
void BM_StampCrownEgl(benchmark::State& state) { stamp(state, true, true); }
BENCHMARK(BM_StampLongestFeatureCpu)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StampLongestFeatureEgl)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StampCrownCpu)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StampCrownEgl)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_InsertCrownFrame(benchmark::State& state)
{
    Splash& s = splash();
    auto cpu = cpu_rasterizer();
    const Clip clip = copy_features(s.detector, s.store, std::vector<std::uint32_t>{s.crown}, *cpu);
    const ClipFrame* frame = nullptr;
    for (const ClipFrame& f : clip.features[0].frames)
        if (f.source_frame == 10) frame = &f;
    const TriangleMesh target_mesh = *s.store.frame(30)->mesh;
    const bool with_index = state.range(0) == 1;
    for (auto _ : state) {
        if (with_index) {
            // A fresh target each time: the k-d tree and adjacency are part of the cost.
            InsertionTarget target(target_mesh);
            benchmark::DoNotOptimize(insert_clip_frame(target, *frame, {}));
        } else {
            state.PauseTiming();
            InsertionTarget target = InsertionTarget(target_mesh);
            state.ResumeTiming();
            benchmark::DoNotOptimize(insert_clip_frame(target, *frame, {}));
        }
    }
    state.counters["target_vertices"] = double(target_mesh.vertex_count());
}
BENCHMARK(BM_InsertCrownFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
