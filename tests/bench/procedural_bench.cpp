// Procedural targets: one Tessendorf ocean frame alone (spectrum, plan, three inverse FFTs, grid)
// at 128^2 and 512^2, a 48-frame ocean sequence on every core, and a plane sequence.
#include <benchmark/benchmark.h>

#include "stsculpt/procedural/procedural.h"

namespace {

using namespace stsculpt;

void BM_OceanFrame(benchmark::State& state)
{
    OceanOptions o;
    o.resolution = static_cast<int>(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(ocean_frame(o, 10));
    state.counters["vertices"] = static_cast<double>((o.resolution + 1) * (o.resolution + 1));
}
BENCHMARK(BM_OceanFrame)->Arg(128)->Arg(512)->Unit(benchmark::kMillisecond);

void BM_OceanSequence48(benchmark::State& state)
{
    OceanOptions o;
    o.resolution = static_cast<int>(state.range(0));
    o.frames = 48;
    for (auto _ : state) benchmark::DoNotOptimize(generate_ocean(o));
}
BENCHMARK(BM_OceanSequence48)->Arg(128)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Plane48(benchmark::State& state)
{
    for (auto _ : state) benchmark::DoNotOptimize(generate_plane({.resolution = 129, .frames = 48}));
}
BENCHMARK(BM_Plane48)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
