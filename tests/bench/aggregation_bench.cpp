// Aggregation of 48 frames x 200 frame features: greedy (Algorithm 1) against the optimal
// per-pair assignment, at the paper's epsilon (nearly every pair is a candidate) and at a tight one.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "stsculpt/features/aggregation.h"

using namespace stsculpt;

namespace {

constexpr std::size_t frame_count = 48;
constexpr std::size_t per_frame = 200;

// 200 parts drifting in a 10 x 10 x 2 box with noise, in a shuffled order per frame.
const std::vector<FrameFeatures>& sequence()
{
    static const std::vector<FrameFeatures> frames = [] {
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> uni(0.0f, 1.0f);
        std::normal_distribution<float> gauss(0.0f, 0.02f);
        std::vector<Vec3f> p(per_frame), v(per_frame);
        std::vector<float> area(per_frame);
        for (std::size_t i = 0; i < per_frame; ++i) {
            p[i] = {uni(rng) * 10, uni(rng) * 10, uni(rng) * 2};
            v[i] = {(uni(rng) - 0.5f) * 0.2f, (uni(rng) - 0.5f) * 0.2f, (uni(rng) - 0.5f) * 0.05f};
            area[i] = 0.2f + uni(rng);
        }
        std::vector<FrameFeatures> out(frame_count);
        for (std::size_t t = 0; t < frame_count; ++t) {
            for (std::size_t i = 0; i < per_frame; ++i) {
                FrameFeatureStats f;
                f.center = p[i] + Vec3f{gauss(rng), gauss(rng), gauss(rng)};
                f.area = area[i];
                f.closed = i % 3 == 0;
                f.volume = f.closed ? 0.1f * area[i] : 0.0f;
                f.first_vertex = static_cast<std::uint32_t>(i * 1000 + t);
                out[t].push_back(f);
                p[i] += v[i];
            }
            std::shuffle(out[t].begin(), out[t].end(), rng);
        }
        return out;
    }();
    return frames;
}

constexpr float l = 14.3f;  // diagonal of the 10 x 10 x 2 box

void run(benchmark::State& state, AggregationMethod method, float epsilon, bool predict)
{
    const auto& frames = sequence();
    AggregationOptions o;
    o.method = method;
    o.epsilon = epsilon;
    o.predict_position = predict;
    std::size_t links = 0;
    for (auto _ : state) {
        const Aggregation a = aggregate(frames, l, o);
        links = a.links.size();
        benchmark::DoNotOptimize(a.features.data());
    }
    state.counters["links"] = static_cast<double>(links);
    state.counters["frame_features/s"] =
        benchmark::Counter(double(frame_count * per_frame), benchmark::Counter::kIsIterationInvariantRate);
}

void relink(benchmark::State& state, AggregationMethod method, float epsilon)
{
    std::vector<FrameFeatures> frames = sequence();
    AggregationOptions o;
    o.method = method;
    o.epsilon = epsilon;
    Aggregation a = aggregate(frames, l, o);
    std::size_t t = 0;
    for (auto _ : state) {
        t = (t + 7) % frame_count;
        frames[t][0].center += Vec3f{0.01f, 0, 0};
        relink_frame(a, frames, t, l, o);
        benchmark::DoNotOptimize(a.links.data());
    }
}

} // namespace

BENCHMARK_CAPTURE(run, greedy_eps_0_3, AggregationMethod::greedy, 0.3f, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, optimal_eps_0_3, AggregationMethod::optimal, 0.3f, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, greedy_eps_0_003, AggregationMethod::greedy, 0.003f, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, optimal_eps_0_003, AggregationMethod::optimal, 0.003f, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, optimal_predicted_eps_0_003, AggregationMethod::optimal, 0.003f, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(relink, greedy_eps_0_3, AggregationMethod::greedy, 0.3f)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(relink, optimal_eps_0_3, AggregationMethod::optimal, 0.3f)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
