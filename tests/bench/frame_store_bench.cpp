// Frame store costs on real data (splash-flip-64: 48 Mantaflow .bobj.gz frames, ~50k vertices).
// "Cold" means not resident in the store; the files themselves sit in the OS page cache after the
// first pass, so these are decode costs, not disk costs.

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "stsculpt/sequence/frame_store.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

SequenceListing splash()
{
    static const SequenceListing listing = list_sequence(stsculpt::test::shared_data("splash-flip-64").string());
    return listing;
}

/// Every frame once, from a store that holds none of them.
void BM_ScrubCold(benchmark::State& state)
{
    const SequenceListing listing = splash();
    for (auto _ : state) {
        FrameStore store(listing);
        for (std::size_t i = 0; i < store.frame_count(); ++i) benchmark::DoNotOptimize(store.frame(i));
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(listing.frames.size()));
}
BENCHMARK(BM_ScrubCold)->Unit(benchmark::kMillisecond)->Iterations(2);

/// Every frame once, all resident: the cost of the index and LRU bookkeeping alone.
void BM_ScrubWarm(benchmark::State& state)
{
    FrameStore store(splash());
    for (std::size_t i = 0; i < store.frame_count(); ++i) store.frame(i);
    for (auto _ : state)
        for (std::size_t i = 0; i < store.frame_count(); ++i) benchmark::DoNotOptimize(store.frame(i));
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(store.frame_count()));
    state.counters["loads"] = static_cast<double>(store.stats().loads);
}
BENCHMARK(BM_ScrubWarm)->Unit(benchmark::kMicrosecond);

/// Random frames with room for only 1/arg of the sequence: the hit rate and the cost of a miss.
void BM_RandomUnderBudget(benchmark::State& state)
{
    const SequenceListing listing = splash();
    std::size_t frame_bytes = 0;
    {
        FrameStore probe(listing);
        frame_bytes = probe.frame(listing.frames.size() / 2)->mesh->memory_bytes();
    }
    FrameStoreOptions options;
    options.memory_budget_bytes = frame_bytes * listing.frames.size() / static_cast<std::size_t>(state.range(0));
    FrameStore store(listing, options);
    std::mt19937 random(42);
    for (auto _ : state) benchmark::DoNotOptimize(store.frame(random() % store.frame_count()));
    const FrameStoreStats s = store.stats();
    state.counters["hit_rate"] = static_cast<double>(s.hits) / static_cast<double>(s.hits + s.loads);
    state.counters["resident_frames"] = static_cast<double>(s.resident_frames);
    state.counters["budget_MB"] = static_cast<double>(options.memory_budget_bytes) / 1e6;
    state.counters["resident_MB"] = static_cast<double>(s.resident_bytes) / 1e6;
}
BENCHMARK(BM_RandomUnderBudget)->Arg(4)->Arg(2)->Unit(benchmark::kMillisecond);

/// Bytes a resident frame costs against the same data as raw float32/uint32 arrays.
void BM_MemoryPerResidentFrame(benchmark::State& state)
{
    const SequenceListing listing = splash();
    for (auto _ : state) {
        FrameStore store(listing);
        std::size_t raw = 0;
        for (std::size_t i = 0; i < store.frame_count(); ++i) raw += store.frame(i)->mesh->raw_bytes();
        const FrameStoreStats s = store.stats();
        const double frames = static_cast<double>(s.resident_frames);
        state.counters["resident_MB_per_frame"] = static_cast<double>(s.resident_bytes) / frames / 1e6;
        state.counters["raw_MB_per_frame"] = static_cast<double>(raw) / frames / 1e6;
        state.counters["resident_over_raw"] = static_cast<double>(s.resident_bytes) / static_cast<double>(raw);
    }
}
BENCHMARK(BM_MemoryPerResidentFrame)->Unit(benchmark::kMillisecond)->Iterations(1);

/// Listing a 1000-frame folder and opening a store on it, reading no frame: what a client waits
/// for before the first frame of a long sequence is requested. Synthetic tiny OBJ frames, since
/// only the file count matters here.
void BM_OpenThousandFrames(benchmark::State& state)
{
    namespace fs = std::filesystem;
    const fs::path folder = fs::temp_directory_path() / ("stsculpt_bench_open_" + std::to_string(::getpid()));
    fs::remove_all(folder);
    fs::create_directories(folder);
    constexpr std::size_t frames = 1000;
    for (std::size_t i = 0; i < frames; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04zu.obj", i + 1);
        std::ofstream(folder / name) << "v 0 " << i << " 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    }
    std::uint64_t loads = 0;
    for (auto _ : state) {
        FrameStore store(list_sequence(folder.string()));
        benchmark::DoNotOptimize(store.frame_count());
        loads += store.stats().loads;
    }
    state.counters["frames"] = static_cast<double>(frames);
    state.counters["loads"] = static_cast<double>(loads);
    fs::remove_all(folder);
}
BENCHMARK(BM_OpenThousandFrames)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
