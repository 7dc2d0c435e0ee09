// What durable editing (issue 18) costs:
//   BM_SaveChange   the work persistence adds to one acknowledged edit: the undo step as the
//                   project file's edit list (api::change_record of a paste with keys and a
//                   trajectory) plus its transaction in the session store (SessionStore::
//                   update_animation: compare-and-set of the revision, the change row, usage),
//                   on SQLite, --edit-sync normal (arg 0) and full (arg 1), and on PostgreSQL
//                   (arg 2, a local cluster started for the run): p50 / p99 in ms
//   BM_PatchOverHttp  a whole acknowledged edit for context: PATCH of a paste through HTTP on an
//                   in-process server (in-memory edit, save, answer): p50 / p99 in ms
//   BM_Restart      a server with 20 animations (splash-flip-32) and 200 pastes stopped and started
//                   again on its state: seconds until GET /animations answers, and until the
//                   first edited frame is served
// Goals (issue 18): added latency p99 <= 2 ms on SQLite; the list within 1 s of a restart.
#include <benchmark/benchmark.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "api/session_json.h"
#include "http/server_app.h"
#include "storage/database.h"
#include "storage/session_store.h"
#include "pg_cluster.h"
#include "test_data.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace stsculpt;

namespace {

constexpr const char* token = "bench-admin-token-0123456789";

[[noreturn]] void die(const std::string& why)
{
    std::cerr << "durable_bench: " << why << "\n";
    std::exit(1);
}

void percentiles(benchmark::State& state, std::vector<double> ms)
{
    if (ms.empty()) return;
    std::sort(ms.begin(), ms.end());
    const auto pct = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * double(ms.size())))]; };
    state.counters["p50_ms"] = pct(0.50);
    state.counters["p99_ms"] = pct(0.99);
    state.counters["max_ms"] = ms.back();
    state.counters["over_2ms"] = double(std::count_if(ms.begin(), ms.end(), [](double v) { return v > 2.0; }));
}

fs::path scratch(const std::string& tag)
{
    const fs::path p = fs::temp_directory_path() / ("stsculpt_durable_bench_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

/// The session database of BM_SaveChange's argument: SQLite with --edit-sync normal (0) or full
/// (1), or PostgreSQL (2: a new database on the test cluster, pg_cluster.h).
std::shared_ptr<const server::storage::Database> bench_database(std::int64_t kind, const fs::path& dir)
{
    using server::storage::CommitSync;
    if (kind < 2) return server::storage::open_sqlite_database(dir, kind ? CommitSync::full : CommitSync::normal);
    const std::string& why = test::PgCluster::instance().failure();
    if (!why.empty()) die("cannot start the PostgreSQL test cluster: " + why);
    return server::storage::open_postgres_database(test::PgCluster::instance().new_database(), dir);
}

void BM_SaveChange(benchmark::State& state)
{
    const fs::path dir = scratch("store");
    {
        server::storage::SessionStore store(bench_database(state.range(0), dir));
        store.add_animation({.id = "abench", .owner = "admin", .name = "bench", .source = "splash-flip-32",
                             .origin = R"({"source":"splash-flip-32"})", .created_unix = 0, .state = "ready"});
        // A paste as the server records it: fields, keys and a trajectory.
        PasteEdit paste;
        paste.clip = ClipReference{nullptr, "c0123456789ab", 0x1234abcd};
        paste.id = "p7";
        paste.parameters.position = {0.1f, 0.2f, 0.3f};
        paste.parameters.start_frame = 4;
        paste.parameters.trajectory[2] = {0.0f, 0.01f, 0.0f};
        std::vector<double> ms;
        std::uint64_t revision = 0;
        for (auto _ : state) {
            const auto a = std::chrono::steady_clock::now();
            paste.parameters.position.x += 0.001f;
            const EditChange change{EditChange::Kind::add, 0, std::nullopt, Edit(paste)};
            server::storage::AnimationUpdate u{.id = "abench", .expected_revision = revision};
            u.counters = {.revision = revision + 1, .edit_revision = revision + 1, .next_paste = 8, .history_position = revision + 1};
            u.add_changes.push_back({.seq = revision, .change = api::change_record(change), .description = "edit paste p7",
                                     .revision = revision + 1, .clips = {"c0123456789ab"}});
            store.update_animation(u);
            ++revision;
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
        }
        percentiles(state, std::move(ms));
    }
    fs::remove_all(dir);
}
BENCHMARK(BM_SaveChange)->Arg(0)->Iterations(2000)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_SaveChange)->Arg(1)->Iterations(500)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_SaveChange)->Arg(2)->Iterations(2000)->Unit(benchmark::kMicrosecond)->UseRealTime();

/// An in-process server on `root/state` with `root/data` as its data root.
struct Server {
    std::unique_ptr<server::ServerApp> app;
    std::thread thread;
    int port = 0;

    explicit Server(const fs::path& root)
    {
        server::ServerConfig c;
        c.host = "127.0.0.1";
        c.port = 0;
        c.data_root = root / "data";
        c.state_dir = root / "state";
        c.admin_token = token;
        c.access_log = false;
        c.web_root.clear();
        app = std::make_unique<server::ServerApp>(c);
        port = app->bind();
        thread = std::thread([this] { app->listen(); });
    }
    ~Server()
    {
        app->stop();
        thread.join();
    }
    std::unique_ptr<httplib::Client> client() const
    {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
        c->set_keep_alive(true);
        c->set_tcp_nodelay(true);
        c->set_read_timeout(120, 0);
        c->set_default_headers({{"Authorization", std::string("Bearer ") + token}});
        return c;
    }
};

json must(const httplib::Result& r, int status, const std::string& what)
{
    if (!r || r->status != status) die(what + ": " + (r ? std::to_string(r->status) + " " + r->body : std::string("no answer")));
    return json::parse(r->body, nullptr, false);
}

void wait_job(httplib::Client& c, const std::string& job)
{
    for (;;) {
        const json j = must(c.Get(("/api/v1/jobs/" + job).c_str()), 200, "job");
        if (j["state"] == "done") return;
        if (j["state"] != "running" && j["state"] != "queued") die("job " + j.dump());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
}

fs::path with_splash(const std::string& tag)
{
    const fs::path root = scratch(tag);
    fs::create_directories(root / "data");
    fs::copy(test::repo_data("splash-flip-32"), root / "data" / "splash-flip-32", fs::copy_options::recursive);
    return root;
}

std::string clip_file()
{
    std::ifstream in(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip", std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Loads splash-flip-32 and pastes `pastes` copies of the small test clip; returns the id.
std::string edited_splash(httplib::Client& c, const std::string& clip, int pastes)
{
    const json load = must(c.Post("/api/v1/animations", R"({"source":"splash-flip-32"})", "application/json"), 202, "load");
    wait_job(c, load["job"]);
    const std::string id = load["id"];
    for (int k = 0; k < pastes; ++k)
        must(c.Post(("/api/v1/animations/" + id + "/pastes").c_str(), json{{"clip", clip}, {"start_frame", k % 20}}.dump(),
                    "application/json"),
             201, "paste");
    return id;
}

void BM_PatchOverHttp(benchmark::State& state)
{
    const fs::path root = with_splash("patch");
    {
        Server s(root);
        auto c = s.client();
        const std::string clip = must(c->Post("/api/v1/clips/import", clip_file(), "application/octet-stream"), 201, "import")["id"];
        const std::string id = edited_splash(*c, clip, 1);
        const std::string path = "/api/v1/animations/" + id + "/pastes/" +
                                 must(c->Get(("/api/v1/animations/" + id + "/pastes").c_str()), 200, "pastes")[0]["id"].get<std::string>();
        std::vector<double> ms;
        double x = 0;
        for (auto _ : state) {
            x += 0.001;
            const std::string body = json{{"position", {x, 0.0, 0.0}}}.dump();
            const auto a = std::chrono::steady_clock::now();
            must(c->Patch(path.c_str(), body, "application/json"), 200, "patch");
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
        }
        percentiles(state, std::move(ms));
    }
    fs::remove_all(root);
}
BENCHMARK(BM_PatchOverHttp)->Iterations(1000)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_Restart(benchmark::State& state)
{
    const fs::path root = with_splash("restart");
    std::string first;
    {
        Server s(root);
        auto c = s.client();
        const std::string clip = must(c->Post("/api/v1/clips/import", clip_file(), "application/octet-stream"), 201, "import")["id"];
        for (int a = 0; a < 20; ++a) {
            const std::string id = edited_splash(*c, clip, 10);
            if (a == 0) first = id;
        }
    }
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        Server s(root);
        auto c = s.client();
        const json list = must(c->Get("/api/v1/animations"), 200, "list");
        const auto t1 = std::chrono::steady_clock::now();
        must(c->Get(("/api/v1/animations/" + first + "/frames/10").c_str()), 200, "frame");
        const auto t2 = std::chrono::steady_clock::now();
        if (list.size() != 20) die("the list after a restart has " + std::to_string(list.size()) + " animations");
        state.counters["list_s"] = std::chrono::duration<double>(t1 - t0).count();
        state.counters["first_frame_s"] = std::chrono::duration<double>(t2 - t0).count();
    }
    fs::remove_all(root);
}
BENCHMARK(BM_Restart)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    stsculpt::test::PgCluster::instance().stop();
    return 0;
}
