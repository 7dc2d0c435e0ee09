// Load and soak: 64 concurrent keep-alive clients against one server for a bounded time, mixing
// frame reads, picks, pastes and undos on splash-flip-32 (four animations, sixteen clients each).
// Asserts that no request fails and that the process's resident memory, sampled from
// /proc/self/status (the server runs in this process), grows by at most a stated bound after a
// warm-up. Prints requests/s, p50/p99 latency per kind and the memory figures; no assertion
// depends on how fast the machine is. STSCULPT_SOAK_SECONDS sets the load time (default 12).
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

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

constexpr int clients = 64;
constexpr int animations = 4;
constexpr std::size_t frame_cache_bytes = std::size_t{32} << 20;
constexpr std::size_t prepared_target_bytes = std::size_t{8} << 20;  // per animation
/// Growth allowed after the warm-up: the frame cache may still fill to its cap (32 MiB, set
/// below) as pastes and undos create revisions never read before, plus as much again for the
/// edit histories (a paste keeps its parameters and its evaluated stamps) and allocator arenas
/// that 64 busy threads keep, plus each animation's prepared insertion targets filling to their
/// cap (8 MiB each, set below). A leak of one response per request (~100 kB) would exceed it
/// within seconds.
constexpr long long growth_bound_kib = 2 * (frame_cache_bytes >> 10) + animations * (prepared_target_bytes >> 10)
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer keeps freed blocks in a quarantine before reusing them (256 MiB, its
    // default, which tests/sanitizers/env.sh keeps), so in the asan stage resident memory grows by
    // up to that much with no leak of ours; LeakSanitizer checks for real leaks at exit there.
    + (256 << 10)
#endif
    ;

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
        c.prepared_target_bytes = prepared_target_bytes;
    });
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

    std::vector<std::thread> threads;
    for (int i = 0; i < clients; ++i)
        threads.emplace_back([&, i] {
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
        });

    // Memory, sampled until the end; the baseline is the sample at the end of the warm-up.
    const auto begin = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count(); };
    const long long rss_start = resident_kib();
    long long rss_warm = -1, rss_peak_after = 0, rss_end = 0;
    long warm_requests = 0;
    while (elapsed() < seconds) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        const long long rss = resident_kib();
        if (rss_warm < 0 && elapsed() >= warm_up) {
            rss_warm = rss;
            for (const auto& d : done) warm_requests += d;
        }
        if (rss_warm >= 0) rss_peak_after = std::max(rss_peak_after, rss);
        rss_end = rss;
    }
    const double load_seconds = elapsed();
    stop = true;
    for (std::thread& t : threads) t.join();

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
        << " requests) " << rss_warm / 1024 << " MiB, peak after " << rss_peak_after / 1024 << " MiB, end " << rss_end / 1024
        << " MiB; growth bound " << growth_bound_kib / 1024 << " MiB\n";
    std::cout << out.str();

    EXPECT_EQ(errors.load(), 0) << "first: " << first_error;
    for (int k = 0; k < kinds; ++k) EXPECT_GT(done[k].load(), 0) << kind_names[k] << " never succeeded";
    ASSERT_GE(rss_warm, 0);
#if defined(__SANITIZE_THREAD__)
    // Under ThreadSanitizer (tests/run.sh's tsan stage: races under 64 clients) resident memory
    // is mostly TSan's: shadow cells for every byte touched and its allocator's per-thread caches,
    // 250 MiB of growth here. The bound is checked in the main and asan stages.
    std::cout << "[ load     ] memory bound not checked under ThreadSanitizer\n";
#else
    EXPECT_LE(rss_peak_after - rss_warm, growth_bound_kib) << "resident memory grew after the warm-up";
#endif
}
