// The REST server through HTTP, in-process on a free localhost port with ../shared/data as its
// data root and splash-flip-64 loaded and detected (defaults):
//   BM_FrameCold        first request of a frame (Draco encode, nothing cached), plain and with
//                       curvature,region,feature attributes
//   BM_FrameCached      the same frames again: ETag LRU hit, full body (no If-None-Match)
//   BM_FrameThroughput  cached frames with 4 concurrent keep-alive clients (items_per_second = frames/s)
//   BM_DracoPayload     Draco bytes against raw float32 positions + uint32 triangles (+ float32 attributes)
//   BM_Pick             1000 POST .../pick by vertex and by ray: p50 / p99 latency in ms
// Goals (issue): payload <= 1/25 raw, >= 1000 cached frames/s, pick p99 <= 5 ms.
// The clients set TCP_NODELAY (as browsers do). While the server's sockets do not, every small
// response waits out a delayed ACK (~40 ms): cached frames and picks then measure ~40 ms each.
#include <benchmark/benchmark.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "http/server_app.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace stsculpt;

namespace {

constexpr const char* token = "bench-admin-token-0123456789";

struct Env {
    fs::path state;
    std::unique_ptr<server::ServerApp> app;
    std::thread thread;
    int port = 0;
    std::string id;
    std::vector<std::size_t> vertices, faces;
    std::vector<std::vector<Vec3f>> positions;  ///< per frame, from the PLY route (for ray picks)

    std::unique_ptr<httplib::Client> client() const
    {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
        c->set_keep_alive(true);
        c->set_tcp_nodelay(true);  // as browsers do; the server side is left as the server sets it
        c->set_read_timeout(120, 0);
        c->set_default_headers({{"Authorization", std::string("Bearer ") + token}});
        return c;
    }
    std::string frame(int t, bool edited, bool attributes) const
    {
        return "/api/v1/animations/" + id + "/frames/" + std::to_string(t) + "?edited=" + (edited ? "1" : "0") +
               (attributes ? "&attributes=curvature,region,feature" : "");
    }
    int frames() const { return static_cast<int>(vertices.size()); }
};

Env* env = nullptr;

[[noreturn]] void die(const std::string& what)
{
    std::cerr << "server_bench: " << what << "\n";
    std::exit(1);
}

json must_json(const httplib::Result& r, int status, const std::string& what)
{
    if (!r) die(what + ": transport error");
    if (r->status != status) die(what + ": HTTP " + std::to_string(r->status) + " " + r->body);
    return r->body.empty() ? json() : json::parse(r->body);
}

void wait_job(httplib::Client& c, const std::string& job, const std::string& what)
{
    for (;;) {
        const json j = must_json(c.Get(("/api/v1/jobs/" + job).c_str()), 200, what);
        const std::string s = j.value("state", "");
        if (s == "done") return;
        if (s == "failed" || s == "cancelled") die(what + ": " + j.dump());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

void start(Env& e)
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    e.state = fs::temp_directory_path() / ("stsculpt_srvbench_" + std::to_string(::getpid()));
    fs::remove_all(e.state);
    server::ServerConfig c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.data_root = test::shared_data();
    c.state_dir = e.state;
    c.admin_token = token;
    c.access_log = false;
    c.web_root.clear();
    e.app = std::make_unique<server::ServerApp>(c);
    e.port = e.app->bind();
    e.thread = std::thread([&e] { e.app->listen(); });

    const auto t0 = std::chrono::steady_clock::now();
    auto cl = e.client();
    const json load = must_json(cl->Post("/api/v1/animations", json{{"name", "splash"}, {"source", "splash-flip-64"}}.dump(),
                                         "application/json"),
                                202, "load");
    e.id = load["id"];
    wait_job(*cl, load["job"], "load");
    const auto t1 = std::chrono::steady_clock::now();
    const auto det = cl->Put(("/api/v1/animations/" + e.id + "/detection").c_str(), "{}", "application/json");
    if (det && det->status == 202) wait_job(*cl, json::parse(det->body)["job"], "detect");
    else must_json(det, 200, "detect");
    const auto t2 = std::chrono::steady_clock::now();
    const json info = must_json(cl->Get(("/api/v1/animations/" + e.id).c_str()), 200, "info");
    for (const json& f : info["frame_info"]) {
        e.vertices.push_back(f["vertices"]);
        e.faces.push_back(f["faces"]);
    }
    const json features = must_json(cl->Get(("/api/v1/animations/" + e.id + "/features").c_str()), 200, "features");
    std::cerr << "splash-flip-64: " << e.frames() << " frames, load " << std::chrono::duration<double>(t1 - t0).count()
              << " s, detect " << std::chrono::duration<double>(t2 - t1).count() << " s, " << features.size()
              << " features\n";
}

void stop(Env& e)
{
    e.app->stop();
    e.thread.join();
    e.app.reset();
    std::error_code ec;
    fs::remove_all(e.state, ec);
}

std::size_t get_frame(httplib::Client& c, const std::string& path)
{
    const auto r = c.Get(path.c_str(), {{"Accept", "application/vnd.google.draco"}});
    if (!r || r->status != 200) die("GET " + path + (r ? ": HTTP " + std::to_string(r->status) : ": transport error"));
    return r->body.size();
}

// ---- cold: the first request of each (frame, edited, attributes); run first, nothing cached yet.

void BM_FrameCold(benchmark::State& state)
{
    const bool attributes = state.range(0) != 0;
    auto c = env->client();
    // Plain: every frame as edited=0 then edited=1 (two cache entries each): 2 x frames requests.
    // With attributes: every frame once, edited=1.
    const int n = attributes ? env->frames() : 2 * env->frames();
    int k = 0;
    std::size_t bytes = 0;
    for (auto _ : state) {
        if (k >= n) {
            state.SkipWithError("ran out of uncached frames");
            break;
        }
        const int t = attributes ? k : k / 2;
        const bool edited = attributes || (k % 2 == 1);
        bytes += get_frame(*c, env->frame(t, edited, attributes));
        ++k;
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FrameCold)->Arg(0)->Iterations(96)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FrameCold)->Arg(1)->Iterations(48)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---- cached: one keep-alive client cycling through the (now cached) frames, full bodies.

void BM_FrameCached(benchmark::State& state)
{
    auto c = env->client();
    int t = 0;
    std::size_t bytes = 0;
    for (auto _ : state) {
        bytes += get_frame(*c, env->frame(t, true, false));
        t = (t + 1) % env->frames();
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FrameCached)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(2.0);

// ---- throughput: 4 concurrent keep-alive clients, each cycling from its own starting frame.

void BM_FrameThroughput(benchmark::State& state)
{
    auto c = env->client();
    int t = (state.thread_index() * 12) % env->frames();
    std::size_t bytes = 0;
    for (auto _ : state) {
        bytes += get_frame(*c, env->frame(t, true, false));
        t = (t + 1) % env->frames();
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FrameThroughput)->Threads(4)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(3.0);

// ---- payload: Draco bytes against the raw arrays, over every frame.

void BM_DracoPayload(benchmark::State& state)
{
    auto c = env->client();
    for (auto _ : state) {
        double draco = 0, raw = 0, draco_attr = 0, raw_attr = 0, worst = 0, worst_attr = 0;
        for (int t = 0; t < env->frames(); ++t) {
            const double d = static_cast<double>(get_frame(*c, env->frame(t, true, false)));
            const double da = static_cast<double>(get_frame(*c, env->frame(t, true, true)));
            const double r = 12.0 * static_cast<double>(env->vertices[t]) + 12.0 * static_cast<double>(env->faces[t]);
            const double ra = r + 3 * 4.0 * static_cast<double>(env->vertices[t]);
            draco += d;
            raw += r;
            draco_attr += da;
            raw_attr += ra;
            worst = std::max(worst, d / r);
            worst_attr = std::max(worst_attr, da / ra);
        }
        const double n = env->frames();
        state.counters["draco_KB"] = draco / n / 1024;
        state.counters["raw_KB"] = raw / n / 1024;
        state.counters["raw_over_draco"] = raw / draco;
        state.counters["worst_frame_raw_over_draco"] = 1 / worst;
        state.counters["attr_draco_KB"] = draco_attr / n / 1024;
        state.counters["attr_raw_over_draco"] = raw_attr / draco_attr;
        state.counters["attr_worst_frame_raw_over_draco"] = 1 / worst_attr;
    }
}
BENCHMARK(BM_DracoPayload)->Iterations(1)->Unit(benchmark::kMillisecond);

// ---- pick: 1000 picks at random frames, by vertex (arg 0) or by a ray down onto a vertex (arg 1).

void BM_Pick(benchmark::State& state)
{
    const bool ray = state.range(0) != 0;
    auto c = env->client();
    if (ray && env->positions.empty()) {
        for (int t = 0; t < env->frames(); ++t) {
            const auto r = c->Get(env->frame(t, false, false).c_str(), {{"Accept", "application/ply"}});
            if (!r || r->status != 200) die("PLY frame");
            env->positions.push_back(
                read_mesh(std::as_bytes(std::span(r->body.data(), r->body.size())), MeshFormat::ply, "bench").positions);
        }
    }
    std::mt19937 rng(42);
    const std::string path = "/api/v1/animations/" + env->id + "/pick";
    std::vector<double> ms;
    ms.reserve(1000);
    std::size_t hits = 0;
    for (auto _ : state) {
        const int t = std::uniform_int_distribution<int>(0, env->frames() - 1)(rng);
        const auto v = std::uniform_int_distribution<std::size_t>(0, env->vertices[t] - 1)(rng);
        json body{{"frame", t}};
        if (ray) {
            const Vec3f p = env->positions[t][v];
            body["ray"] = {{"origin", {p.x, p.y, p.z + 2.0f}}, {"direction", {0, 0, -1}}};
        } else {
            body["vertex"] = v;
        }
        const std::string text = body.dump();
        const auto a = std::chrono::steady_clock::now();
        const auto r = c->Post(path.c_str(), text, "application/json");
        const auto b = std::chrono::steady_clock::now();
        if (!r || r->status != 200) {
            state.SkipWithError(("pick failed: " + (r ? r->body : std::string("transport"))).c_str());
            break;
        }
        if (r->body.find("\"feature\":null") == std::string::npos) ++hits;
        ms.push_back(std::chrono::duration<double, std::milli>(b - a).count());
    }
    if (ms.empty()) return;
    std::sort(ms.begin(), ms.end());
    auto pct = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * static_cast<double>(ms.size())))]; };
    state.counters["p50_ms"] = pct(0.50);
    state.counters["p99_ms"] = pct(0.99);
    state.counters["max_ms"] = ms.back();
    state.counters["in_feature"] = static_cast<double>(hits) / static_cast<double>(ms.size());
}
BENCHMARK(BM_Pick)->Arg(0)->Iterations(1000)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Pick)->Arg(1)->Iterations(1000)->Unit(benchmark::kMicrosecond)->UseRealTime();

} // namespace

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    Env e;
    start(e);
    env = &e;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    stop(e);
    return 0;
}
