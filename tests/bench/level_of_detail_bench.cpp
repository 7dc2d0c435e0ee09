// Level-of-detail proxies (geometry/level_of_detail.h) of a production-size frame: frame 24 of
// splash-flip-64 after two levels of Loop subdivision (about 830k vertices, 1.7M triangles),
// simplified to 100k, 50k and 20k triangles (the arg), with the sampled distance measured, and
// the proxy encoded as the server's Draco frame. Counters: the proxy's triangles and its distance
// as a fraction of the frame's diagonal. One core; what a cold `GET .../frames/{t}?lod=N` adds to
// evaluating the frame (goal: proxy encoded and served in <= 100 ms cold).
#include <benchmark/benchmark.h>

#include "api/draco_frame.h"
#include "stsculpt/geometry/level_of_detail.h"
#include "stsculpt/geometry/subdivision.h"
#include "stsculpt/sequence/frame_store.h"

using namespace stsculpt;

namespace {

const TriangleMesh& large_frame()
{
    static const TriangleMesh frame = [] {
        FrameStore store(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64"));
        TriangleMesh m = loop_subdivide(*store.frame(24)->mesh, 2).mesh;
        m.attributes.clear();
        return m;
    }();
    return frame;
}

void BM_Proxy(benchmark::State& state)
{
    const TriangleMesh& frame = large_frame();
    const std::size_t budget = static_cast<std::size_t>(state.range(0));
    MeshProxy proxy;
    for (auto _ : state) {
        proxy = simplify_to_budget(frame, {.max_triangles = budget});
        benchmark::DoNotOptimize(proxy.mesh.positions.data());
    }
    state.counters["source_triangles"] = double(frame.face_count());
    state.counters["triangles"] = double(proxy.mesh.face_count());
    state.counters["distance_of_diagonal"] = proxy.distance / frame.bounding_box().diagonal();
}

void BM_ProxyEncoded(benchmark::State& state)
{
    const TriangleMesh& frame = large_frame();
    const std::size_t budget = static_cast<std::size_t>(state.range(0));
    std::size_t bytes = 0;
    for (auto _ : state) {
        const MeshProxy proxy = simplify_to_budget(frame, {.max_triangles = budget});
        bytes = api::encode_draco_frame(proxy.mesh, {}, {}).bytes.size();
        benchmark::DoNotOptimize(bytes);
    }
    state.counters["bytes"] = double(bytes);
}

} // namespace

BENCHMARK(BM_Proxy)->Arg(100000)->Arg(50000)->Arg(20000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProxyEncoded)->Arg(100000)->Arg(50000)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
