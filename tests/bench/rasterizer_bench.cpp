// The rasterisers of representation/rasterizer.h, CPU reference against headless EGL:
// - 100k triangles (a jittered 224 x 224 grid) into 1024 x 1024 with 4 channels;
// - a feature's stamps: 48 frames of about 3k triangles (39 x 39 grids) into 256 x 256 with
//   6 channels (displacement and normal, paper section 5.1).
// The first EGL context of the process (driver load) is timed once in main(), before the
// benchmarks; BM_EglCreateAndFirstFrame then times later contexts.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "stsculpt/error.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/representation/rasterizer.h"

namespace {

using namespace stsculpt;

/// n x n jittered cells over the window [0, size]^2, a smooth field in every channel.
RasterInput jittered_grid(int n, float size, std::uint32_t channels, std::uint32_t seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
    RasterInput in;
    in.channels = channels;
    const float d = size / float(n);
    for (int b = 0; b <= n; ++b) {
        for (int a = 0; a <= n; ++a) {
            const float x = a * d + (a > 0 && a < n ? jitter(rng) * d : 0.0f);
            const float y = b * d + (b > 0 && b < n ? jitter(rng) * d : 0.0f);
            in.positions.push_back({x, y, 0.01f * std::sin(x / size * 6.0f + float(seed))});
            for (std::uint32_t c = 0; c < channels; ++c) in.attributes.push_back(std::sin(0.02f * x * (c + 1)) * std::cos(0.03f * y));
        }
    }
    auto v = [&](int a, int b) { return std::uint32_t(b * (n + 1) + a); };
    for (int b = 0; b < n; ++b) {
        for (int a = 0; a < n; ++a) {
            in.triangles.push_back({v(a, b), v(a + 1, b), v(a + 1, b + 1)});
            in.triangles.push_back({v(a, b), v(a + 1, b + 1), v(a, b + 1)});
        }
    }
    return in;
}

const RasterInput& big_mesh()
{
    static const RasterInput mesh = jittered_grid(224, 1024.0f, 4, 1);  // 100352 triangles
    return mesh;
}

const std::vector<RasterInput>& stamp_frames()
{
    static const std::vector<RasterInput> frames = [] {
        std::vector<RasterInput> f;
        for (std::uint32_t t = 0; t < 48; ++t) f.push_back(jittered_grid(39, 256.0f, 6, 100 + t));  // 3042 triangles
        return f;
    }();
    return frames;
}

Rasterizer& shared_egl()
{
    static std::unique_ptr<Rasterizer> egl = egl_rasterizer();
    return *egl;
}

void big(benchmark::State& state, Rasterizer& r)
{
    const RasterInput& mesh = big_mesh();
    for (auto _ : state) {
        RasterOutput out = r.rasterize(mesh, 1024, 1024);
        benchmark::DoNotOptimize(out.image.texels.data());
    }
    state.counters["triangles"] = double(mesh.triangles.size());
}

void stamps(benchmark::State& state, Rasterizer& r)
{
    for (auto _ : state) {
        for (const RasterInput& frame : stamp_frames()) {
            RasterOutput out = r.rasterize(frame, 256, 256);
            benchmark::DoNotOptimize(out.image.texels.data());
        }
    }
    state.counters["frames"] = 48;
}

void BM_Cpu100kInto1024(benchmark::State& state) { big(state, *cpu_rasterizer()); }
BENCHMARK(BM_Cpu100kInto1024)->Unit(benchmark::kMillisecond);

void BM_Egl100kInto1024(benchmark::State& state) { big(state, shared_egl()); }
BENCHMARK(BM_Egl100kInto1024)->Unit(benchmark::kMillisecond);

void BM_Cpu48StampsOf3kInto256(benchmark::State& state) { stamps(state, *cpu_rasterizer()); }
BENCHMARK(BM_Cpu48StampsOf3kInto256)->Unit(benchmark::kMillisecond);

void BM_Egl48StampsOf3kInto256(benchmark::State& state) { stamps(state, shared_egl()); }
BENCHMARK(BM_Egl48StampsOf3kInto256)->Unit(benchmark::kMillisecond);

/// A new context (not the first of the process) and its first 100k-triangle frame.
void BM_EglCreateAndFirstFrame(benchmark::State& state)
{
    for (auto _ : state) {
        auto r = egl_rasterizer();
        RasterOutput out = r->rasterize(big_mesh(), 1024, 1024);
        benchmark::DoNotOptimize(out.image.texels.data());
    }
}
BENCHMARK(BM_EglCreateAndFirstFrame)->Unit(benchmark::kMillisecond);

} // namespace

int main(int argc, char** argv)
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    big_mesh();
    using clock = std::chrono::steady_clock;
    try {
        const auto t0 = clock::now();
        Rasterizer& egl = shared_egl();
        const auto t1 = clock::now();
        egl.rasterize(big_mesh(), 1024, 1024);
        const auto t2 = clock::now();
        auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
        std::printf("%s: first context of the process %.1f ms, its first 100k-triangle frame %.1f ms\n",
                    egl.name().c_str(), ms(t1 - t0), ms(t2 - t1));
    } catch (const Error& e) {
        std::fprintf(stderr, "EGL unavailable: %s\n", e.what());
        return 1;
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
