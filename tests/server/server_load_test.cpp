// Load and soak: 64 concurrent keep-alive clients against one server for a bounded time, mixing
// frame reads, picks, pastes and undos on splash-flip-32 (four animations, sixteen clients each).
// Asserts that no request fails, that no budgeted part of the server's memory holds more than
// its budget (its memory report, sampled in process), and that after a warm-up the live heap
// (glibc's count) and the resident memory (/proc/self/status; the server runs in this process)
// grow by at most what those budgets left free then, plus stated allowances. Prints requests/s,
// p50/p99 latency per kind and the memory figures; no assertion depends on how fast the machine
// is. STSCULPT_SOAK_SECONDS sets the load time (default 12).
//
// Sizing: cpp-httplib 0.11.4 serves each keep-alive connection on one worker thread until it
// closes, so the server gets more workers (--threads) than clients, as a deployment must.
#include "server_fixture.h"

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <malloc.h>

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

constexpr int clients = 64;
constexpr int animations = 4;
constexpr std::size_t frame_cache_bytes = std::size_t{32} << 20;
constexpr std::size_t per_animation_bytes = std::size_t{8} << 20;  // prepared targets, edited frames
constexpr std::size_t input_frame_bytes = std::size_t{16} << 20;  // per animation: most of its 30 frames
/// Growth of the live heap allowed after the warm-up besides what the budgeted parts may still
/// take up to their caps (GET /api/v1/memory at the end of the warm-up), each named:
/// - SQLite's page caches, filling as the databases grow: 2 databases x 4 pooled connections x
///   2000 KiB (its default cache_size);
/// - per-thread scratch arrays of the detection and insertion code, sized to a frame, on worker
///   threads that first run such a request after the warm-up: 72 threads x 256 KiB;
/// - edit histories (a paste keeps its parameters) and event logs: 8 MiB.
/// A leak of one response per request (~100 kB) would exceed it within seconds.
constexpr long long unbudgeted_growth_kib = 2 * 4 * 2000 + (clients + 8) * 256 + (8 << 10);
/// Resident memory may also grow by what requests in flight hold and what the allocator keeps of
/// it: each request holds a transient working set (an evaluated frame, its encoding, Draco's
/// buffers: about 1 MiB on these 12k-vertex frames), and glibc's arenas (16 on 2 cores) keep
/// freed blocks for reuse rather than return them, so up to about two working sets per client.
constexpr long long in_flight_kib = clients * (2 << 10)
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer keeps freed blocks in a quarantine before reusing them (256 MiB, its
    // default, which tests/sanitizers/env.sh keeps), so in the asan stage resident memory grows by
    // up to that much with no leak of ours; LeakSanitizer checks for real leaks at exit there.
    + (256 << 10)
#endif
    ;

/// Bytes in use on the heap (glibc's mallinfo2: arena blocks in use plus mmapped ones), or -1
/// where the allocator is not glibc's own (the sanitizers replace it).
long long live_heap_kib()
{
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
    const struct mallinfo2 info = mallinfo2();
    return static_cast<long long>((info.uordblks + info.hblkhd) >> 10);
#else
    return -1;
#endif
}

/// Bytes the budgeted parts may still grow by: each part's budget less what it holds now.
/// Asserts that none holds more than its budget.
long long budget_headroom_kib(const json& memory, const std::string& when)
{
    long long headroom = 0;
    for (const char* name : {"input_frames", "edited_frames", "prepared_targets", "encoded_frames"}) {
        const json& part = memory["parts"][name];
        const long long bytes = part["bytes"], budget = part["budget"];
        EXPECT_LE(bytes, budget) << name << " over its budget " << when;
        headroom += std::max(0LL, budget - bytes);
    }
    return headroom >> 10;
}

long long resident_kib()
{
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
    return -1;
}

enum Kind { frame, pick, paste, undo, kinds };
const char* const kind_names[kinds] = {"frame", "pick", "paste", "undo"};

struct Target {
    std::string id;
    std::string clip;
    std::vector<std::size_t> vertices;  ///< per frame
};

/// Loads an animation, detects, and copies its longest feature into a clip for the pastes.
Target prepare(httplib::Client& c, int n)
{
    Target t;
    t.id = load_splash(c, "load-" + std::to_string(n));
    detect_with_defaults(c, t.id);
    const Reply features = get(c, "/api/v1/animations/" + t.id + "/features");
    EXPECT_EQ(features.status, 200);
    std::uint32_t longest = 0;
    int length = -1;
    for (const json& f : features.body)
        if (f["end"].get<int>() - f["start"].get<int>() > length) {
            length = f["end"].get<int>() - f["start"].get<int>();
            longest = f["id"];
        }
    const Reply clip = post(c, "/api/v1/clips", json{{"animation", t.id}, {"features", {longest}}});
    EXPECT_EQ(clip.status, 201) << clip.raw;
    t.clip = clip.body.value("id", "");
    const Reply animation = get(c, "/api/v1/animations/" + t.id);
    for (const json& info : animation.body["frame_info"]) t.vertices.push_back(info["vertices"]);
    EXPECT_FALSE(t.vertices.empty()) << animation.raw;
    return t;
}

double percentile(std::vector<double>& v, double p)
{
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * double(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

} // namespace

TEST(ServerLoad, SixtyFourClientsMixedTrafficNoErrorsBoundedMemory)
{
    const char* env = std::getenv("STSCULPT_SOAK_SECONDS");
    const double seconds = env && *env ? std::max(2.0, std::atof(env)) : 12.0;
    const double warm_up = std::max(2.0, seconds / 4);

    TestServer s("load", clients + 8, {}, [](server::ServerConfig& c) {
        c.frame_cache_bytes = frame_cache_bytes;
        c.prepared_target_bytes = per_animation_bytes;
        c.edited_frame_bytes = per_animation_bytes;
        c.frame_memory_budget = input_frame_bytes;
    });
    server::Services& services = s.app().services();
    const server::Principal admin_principal{"admin", true};
    auto admin = s.client();
    std::vector<Target> targets;
    for (int a = 0; a < animations; ++a) targets.push_back(prepare(*admin, a));
    ASSERT_FALSE(::testing::Test::HasFailure()) << "setup failed";

    std::atomic<bool> stop{false};
    std::atomic<int> errors{0};
    std::mutex report_mutex;
    std::string first_error;
    std::vector<std::vector<double>> latency_ms(kinds);
    std::array<std::atomic<long>, kinds> done{};
    std::atomic<long> conflicts{0}, not_modified{0};

    // One phase: every client runs until `stop`; memory is sampled meanwhile.
    const auto client_loop = [&](int i) {
            auto c = s.client();
            c->set_connection_timeout(30, 0);
            const Target& t = targets[static_cast<std::size_t>(i % animations)];
            const std::string base = "/api/v1/animations/" + t.id;
            std::mt19937 rng(1000u + static_cast<unsigned>(i));
            std::map<int, std::string> etags;
            std::vector<std::vector<double>> mine(kinds);
            const auto fail = [&](const std::string& what) {
                ++errors;
                std::lock_guard lock(report_mutex);
                if (first_error.empty()) first_error = what;
            };
            while (!stop) {
                const unsigned roll = rng() % 100;
                const Kind kind = roll < 60 ? frame : roll < 80 ? pick : roll < 88 ? paste : undo;
                const int t_frame = static_cast<int>(rng() % t.vertices.size());
                httplib::Headers headers;
                if (kind == frame && etags.count(t_frame) && rng() % 2) headers.emplace("If-None-Match", etags[t_frame]);
                const auto start = std::chrono::steady_clock::now();
                const httplib::Result r = [&] {
                    switch (kind) {
                    case frame: return c->Get(frame_path(t.id, t_frame).c_str(), headers);
                    case pick:
                        return c->Post(
                            (base + "/pick").c_str(),
                            json{{"frame", t_frame}, {"vertex", rng() % t.vertices[static_cast<std::size_t>(t_frame)]}}.dump(),
                            "application/json");
                    case paste:
                        return c->Post((base + "/pastes").c_str(),
                                       json{{"clip", t.clip},
                                            {"position", {0.01 * double(rng() % 50), 0.0, 0.01 * double(rng() % 50)}},
                                            {"start_frame", rng() % 20}}
                                           .dump(),
                                       "application/json");
                    default: return c->Post((base + "/undo").c_str(), "", "application/json");
                    }
                }();
                const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
                if (!r) {
                    fail(std::string(kind_names[kind]) + ": transport error " + std::to_string(static_cast<int>(r.error())));
                    continue;
                }
                const int st = r->status;
                const bool ok = (kind == frame && (st == 200 || st == 304)) || (kind == pick && st == 200) ||
                                (kind == paste && st == 201) || (kind == undo && (st == 200 || st == 409));
                if (!ok) {
                    fail(std::string(kind_names[kind]) + ": " + std::to_string(st) + " " + r->body.substr(0, 200));
                    continue;
                }
                if (st == 304) ++not_modified;
                if (st == 409) ++conflicts;  // nothing left to undo: a correct answer
                if (kind == frame && st == 200) etags[t_frame] = r->get_header_value("ETag");
                mine[kind].push_back(ms);
                ++done[kind];
            }
            std::lock_guard lock(report_mutex);
            for (int k = 0; k < kinds; ++k) latency_ms[k].insert(latency_ms[k].end(), mine[k].begin(), mine[k].end());
    };

    // Two phases: the warm-up, then the load. Between them, and after the load, no request is in
    // flight, so the live heap holds only what the server keeps; those two samples are the
    // heap's baseline and end. Resident memory and the parts' budgets are sampled all along.
    const auto begin = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count(); };
    long long rss_peak = 0;
    const auto run_phase = [&](double until) {
        stop = false;
        std::vector<std::thread> threads;
        for (int i = 0; i < clients; ++i) threads.emplace_back(client_loop, i);
        while (elapsed() < until) {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            rss_peak = std::max(rss_peak, resident_kib());
            budget_headroom_kib(services.memory(admin_principal), "at " + std::to_string(elapsed()) + " s");
        }
        stop = true;
        for (std::thread& t : threads) t.join();
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the server closes the connections
    };
    const long long rss_start = resident_kib();
    run_phase(warm_up);
    long warm_requests = 0;
    for (const auto& d : done) warm_requests += d;
    const long long rss_warm = resident_kib(), heap_warm = live_heap_kib();
    const long long headroom_warm = budget_headroom_kib(services.memory(admin_principal), "after the warm-up");
    rss_peak = 0;
    run_phase(seconds);
    const double load_seconds = elapsed();
    const long long rss_end = resident_kib(), heap_end = live_heap_kib();
    const long long rss_bound = headroom_warm + unbudgeted_growth_kib + in_flight_kib;
    const long long heap_bound = headroom_warm + unbudgeted_growth_kib;

    long total = 0;
    for (const auto& d : done) total += d;
    std::ostringstream out;
    out << std::fixed << std::setprecision(1) << "[ load     ] " << clients << " clients, " << load_seconds << " s: " << total
        << " requests, " << double(total) / load_seconds << " req/s (" << not_modified << " x 304, " << conflicts
        << " undo 409)\n";
    for (int k = 0; k < kinds; ++k)
        out << "[ load     ]   " << std::setw(5) << kind_names[k] << ": " << std::setw(6) << done[k] << " ok, p50 "
            << percentile(latency_ms[k], 0.5) << " ms, p99 " << percentile(latency_ms[k], 0.99) << " ms\n";
    out << "[ load     ] RSS start " << rss_start / 1024 << " MiB, after warm-up (" << warm_up << " s, " << warm_requests
        << " requests) " << rss_warm / 1024 << " MiB, peak after " << rss_peak / 1024 << " MiB, end " << rss_end / 1024
        << " MiB; growth bound " << rss_bound / 1024 << " MiB (" << headroom_warm / 1024
        << " MiB of budgets still free after the warm-up)\n"
        << "[ load     ] live heap with nothing in flight: after warm-up " << heap_warm / 1024 << " MiB, end "
        << heap_end / 1024 << " MiB; growth bound " << heap_bound / 1024 << " MiB\n";
    std::cout << out.str();

    EXPECT_EQ(errors.load(), 0) << "first: " << first_error;
    for (int k = 0; k < kinds; ++k) EXPECT_GT(done[k].load(), 0) << kind_names[k] << " never succeeded";
    ASSERT_GE(rss_warm, 0);
#if defined(__SANITIZE_THREAD__)
    // Under ThreadSanitizer (tests/run.sh's tsan stage: races under 64 clients) resident memory
    // is mostly TSan's: shadow cells for every byte touched and its allocator's per-thread caches,
    // 250 MiB of growth here. The bound is checked in the main and asan stages.
    std::cout << "[ load     ] memory bound not checked under ThreadSanitizer\n";
    (void)rss_bound, (void)heap_bound;
#else
    EXPECT_LE(rss_peak - rss_warm, rss_bound)
        << "resident memory grew after the warm-up by more than the budgets left free and the allowances";
    if (heap_warm >= 0) {
        EXPECT_LE(heap_end - heap_warm, heap_bound)
            << "the live heap grew after the warm-up by more than the budgets left free and the allowance";
    }
#endif
}
