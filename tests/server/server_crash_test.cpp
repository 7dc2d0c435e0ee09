// Crash safety of the library: the real stsculpt-server process is killed with SIGKILL while
// writers add items (each from a freshly uploaded clip) and delete them, then restarted on the
// same state directory, round after round. After every restart: SQLite's own integrity check
// passes; every item acknowledged before the kill (a 201) is listed and its clip downloads
// bit-identical; every acknowledged delete (a 204) stays deleted; items whose request was cut off
// are either whole or absent; no temporary or partial file is left in the blob folders, and every
// content-addressed file hashes to its name. STSCULPT_CRASH_ROUNDS sets the rounds (default 20).
// The same rounds run against the SQLite library and against a PostgreSQL library in a throwaway
// cluster (pg_cluster.h; only stsculpt-server is killed). With PostgreSQL the state directory may
// be shared by replicas, so a starting server removes only temporaries older than an hour: there
// the check is that temporaries never carry a digest name (nothing ever serves them).
//
// Clips imported with a 201 are saved sessions' state (issue 18): a sample of them is checked to
// download bit-identical after every restart (server_durable_crash_test.cpp covers the rest of an
// editing session).
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "server_process.h"
#include "storage/library_store.h"
#include "stsculpt/representation/feature_file.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* token = "crash-test-admin-token-0123456789";

using stsculpt::test::env_int;
using stsculpt::test::read_text;
using stsculpt::test::sqlite_integrity;
using stsculpt::test::sha256_hex;

/// stsculpt-server on the state directory; `library` empty for SQLite, else a postgresql:// URI.
std::unique_ptr<stsculpt::test::ServerProcess> start_server(const fs::path& data_root, const fs::path& state_dir,
                                                            const std::string& library, const fs::path& log)
{
    std::vector<std::string> extra;
    if (!library.empty()) extra = {"--library", library};
    return std::make_unique<stsculpt::test::ServerProcess>(data_root, state_dir, token, log, extra);
}

std::unique_ptr<httplib::Client> client(int port)
{
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
    c->set_read_timeout(60, 0);
    c->set_connection_timeout(5, 0);
    c->set_default_headers({{"Authorization", std::string("Bearer ") + token}});
    return c;
}

/// A distinct, valid feature file per item: the committed small clip under another name, its
/// features repeated so that a file takes a few hundred kilobytes (long enough to be cut off).
std::string clip_variant(const stsculpt::Clip& base, int n)
{
    stsculpt::Clip c = base;
    c.name = "crash item " + std::to_string(n);
    const std::size_t original = base.features.size();
    for (std::uint32_t copy = 1; copy < 48; ++copy)
        for (std::size_t f = 0; f < original; ++f) {
            stsculpt::ClipFeature feature = base.features[f];
            feature.source_feature_id += 1000 * copy;
            c.features.push_back(feature);
        }
    const std::vector<std::byte> bytes = stsculpt::encode_clip(c);
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

/// What the writers were told, shared with the checks.
struct Ledger {
    std::mutex mutex;
    std::map<std::string, std::string> bytes_by_name;  ///< every item name ever sent, with its clip
    std::map<std::string, std::string> present;  ///< id -> name: acknowledged and not deleted
    std::set<std::string> deleting;  ///< delete sent, no 204 yet
    std::set<std::string> deleted;  ///< acknowledged deletes
    std::map<std::string, std::string> clip_ids;  ///< clip id -> item name, imports acknowledged this round
    int next_name = 0;
    int acknowledged_this_round = 0;
    std::condition_variable acknowledged;
};

/// Adds and deletes until the server goes away; any answer but the expected one fails the test.
void write_until_killed(int port, Ledger& ledger, const stsculpt::Clip& base, unsigned seed)
{
    auto c = client(port);
    std::mt19937 rng(seed);
    for (int op = 0;; ++op) {
        std::string victim;
        {
            std::lock_guard lock(ledger.mutex);
            if (op % 3 == 2 && !ledger.present.empty()) {
                auto it = ledger.present.begin();
                std::advance(it, rng() % ledger.present.size());
                victim = it->first;
                ledger.deleting.insert(victim);
                ledger.present.erase(it);
            }
        }
        if (!victim.empty()) {
            const auto r = c->Delete(("/api/v1/library/" + victim).c_str());
            if (!r) return;
            EXPECT_EQ(r->status, 204) << r->body;
            std::lock_guard lock(ledger.mutex);
            ledger.deleting.erase(victim);
            ledger.deleted.insert(victim);
            continue;
        }
        std::string name, bytes;
        {
            std::lock_guard lock(ledger.mutex);
            const int n = ledger.next_name++;
            name = "crash item " + std::to_string(n);
            bytes = clip_variant(base, n);
            ledger.bytes_by_name[name] = bytes;
        }
        const auto imported = c->Post("/api/v1/clips/import", bytes, "application/octet-stream");
        if (!imported) return;
        ASSERT_EQ(imported->status, 201) << imported->body;
        const std::string clip_id = json::parse(imported->body).at("id");
        {
            std::lock_guard lock(ledger.mutex);
            ledger.clip_ids[clip_id] = name;
        }
        const auto added = c->Post("/api/v1/library", json{{"clip", clip_id}, {"name", name}, {"tags", {"crash"}}}.dump(),
                                   "application/json");
        if (!added) return;
        ASSERT_EQ(added->status, 201) << added->body;
        {
            std::lock_guard lock(ledger.mutex);
            ledger.present[json::parse(added->body).at("id")] = name;
            ++ledger.acknowledged_this_round;
        }
        ledger.acknowledged.notify_all();
    }
}

/// Everything the header promises, checked against a freshly restarted server. Items whose
/// request was cut off are adopted into the ledger as whatever state they were found in.
void check_after_restart(int port, const fs::path& state_dir, const std::string& library, Ledger& ledger, int round)
{
    const std::string where = "after restart " + std::to_string(round);
    const bool sole_owner = library.empty();
    if (sole_owner) {
        EXPECT_EQ(sqlite_integrity(state_dir / "library.sqlite3"), "ok") << where;
    } else {
        // The store's own check (rows referring to users and items, every blob present with its
        // size), through a second connection beside the running server.
        EXPECT_TRUE(stsculpt::server::open_postgres_library(library, state_dir.string())->check_integrity()) << where;
    }

    for (const char* folder : {"clips", "thumbnails"})
        for (const auto& entry : fs::directory_iterator(state_dir / folder)) {
            const std::string file = entry.path().filename().string();
            if (file.rfind(".tmp-", 0) == 0) {
                EXPECT_FALSE(sole_owner) << where << ": temporary file left in " << folder << ": " << file;
                continue;
            }
            EXPECT_EQ(sha256_hex(read_text(entry.path())), file.substr(0, file.find('.'))) << where << ": " << folder << "/" << file;
        }
    if (sole_owner && fs::exists(state_dir / "tmp"))
        for (const auto& entry : fs::directory_iterator(state_dir / "tmp"))
            ADD_FAILURE() << where << ": scratch file left: " << entry.path();

    auto c = client(port);
    const auto listed = c->Get("/api/v1/library");
    ASSERT_TRUE(listed && listed->status == 200) << where;
    std::map<std::string, json> by_id;
    for (const json& item : json::parse(listed->body)) by_id[item.at("id")] = item;

    std::lock_guard lock(ledger.mutex);
    for (const auto& [id, name] : ledger.present)
        EXPECT_TRUE(by_id.count(id)) << where << ": acknowledged item " << id << " (" << name << ") is gone";
    for (const std::string& id : ledger.deleted) EXPECT_FALSE(by_id.count(id)) << where << ": deleted item " << id << " is back";
    for (const auto& [id, item] : by_id) {
        const std::string name = item.at("name");
        const auto sent = ledger.bytes_by_name.find(name);
        if (sent == ledger.bytes_by_name.end()) {
            ADD_FAILURE() << where << ": listed item " << id << " has a name no writer sent: " << name;
            continue;
        }
        EXPECT_EQ(item.at("clip_sha256"), sha256_hex(sent->second)) << where << ": " << name;
        const auto made = c->Post(("/api/v1/library/" + id + "/clip").c_str(), "", "application/json");
        ASSERT_TRUE(made && made->status == 201) << where << ": " << (made ? made->body : "no answer");
        const auto file = c->Get(("/api/v1/clips/" + json::parse(made->body).at("id").get<std::string>() + "/file").c_str());
        ASSERT_TRUE(file && file->status == 200) << where;
        EXPECT_TRUE(file->body == sent->second) << where << ": the clip of " << name << " differs from what was sent";
        // Cut off before its 201 yet committed, or its delete cut off before the 204: it is whole,
        // so it counts as present from now on.
        ledger.deleting.erase(id);
        ledger.present[id] = name;
    }
    // Deletes cut off that did happen.
    for (const std::string& id : ledger.deleting) ledger.deleted.insert(id);
    ledger.deleting.clear();
    // Acknowledged imports outlive the process, byte for byte (a sample: a third of them).
    std::size_t k = 0;
    for (const auto& [clip, name] : ledger.clip_ids) {
        if (k++ % 3 != 0) continue;
        const auto file = c->Get(("/api/v1/clips/" + clip + "/file").c_str());
        ASSERT_TRUE(file) << where;
        EXPECT_EQ(file->status, 200) << where << ": acknowledged clip " << clip << " after a restart";
        EXPECT_TRUE(file->body == ledger.bytes_by_name[name]) << where << ": clip " << clip << " differs from what was sent";
    }
    ledger.clip_ids.clear();
}

/// Files a killed server left that a restart must remove (for the report: how often a kill landed
/// inside a write).
int leftover_temporaries(const fs::path& state_dir)
{
    int n = 0;
    for (const char* folder : {"clips", "thumbnails", "tmp"}) {
        std::error_code ec;
        for (fs::directory_iterator it(state_dir / folder, ec), end; !ec && it != end; it.increment(ec))
            if (std::string(folder) == "tmp" || it->path().filename().string().rfind(".tmp", 0) == 0) ++n;
    }
    return n;
}

} // namespace

class ServerCrash : public ::testing::TestWithParam<std::string> {
protected:
    static void TearDownTestSuite() { stsculpt::test::PgCluster::instance().stop(); }
};

TEST_P(ServerCrash, KilledDuringLibraryWritesAndUploadsLosesNothingAcknowledged)
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    std::string library;
    if (GetParam() == "postgres") {
        const std::string& why = stsculpt::test::PgCluster::instance().failure();
        ASSERT_TRUE(why.empty()) << "cannot start the PostgreSQL test cluster: " << why;
        library = stsculpt::test::PgCluster::instance().new_database();
    }
    const fs::path root = fs::temp_directory_path() / ("stsculpt_crash_" + GetParam() + "_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "data");
    const fs::path state = root / "state";
    const std::string base_bytes = read_text(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip");
    const stsculpt::Clip base =
        stsculpt::decode_clip(std::as_bytes(std::span(base_bytes.data(), base_bytes.size())), "v1_0_small.stsclip");

    const int rounds = env_int("STSCULPT_CRASH_ROUNDS", 20);
    Ledger ledger;
    std::mt19937 rng(20161);
    int passed = 0;
    int cut_writes = 0;
    for (int round = 1; round <= rounds && !::testing::Test::HasFatalFailure(); ++round) {
        auto server =
            start_server(root / "data", state, library, root / ("server-" + std::to_string(round) + ".log"));
        if (round > 1) check_after_restart(server->port(), state, library, ledger, round - 1);
        if (::testing::Test::HasFailure()) break;
        const int left_before = leftover_temporaries(state);
        {
            std::lock_guard lock(ledger.mutex);
            ledger.acknowledged_this_round = 0;
        }
        std::vector<std::thread> writers;
        for (unsigned w = 0; w < 3; ++w)
            writers.emplace_back([&, w] { write_until_killed(server->port(), ledger, base, 97 * round + w); });
        // Kill once a few writes were acknowledged, at a varying moment inside the next ones.
        const int wanted = 1 + static_cast<int>(rng() % 6);
        {
            std::unique_lock lock(ledger.mutex);
            ledger.acknowledged.wait_for(lock, 120s, [&] { return ledger.acknowledged_this_round >= wanted; });
        }
        std::this_thread::sleep_for(std::chrono::microseconds(rng() % 20000));
        server->kill9();
        for (std::thread& w : writers) w.join();
        if (leftover_temporaries(state) > left_before) ++cut_writes;
        ++passed;
    }
    {
        const auto last = start_server(root / "data", state, library, root / "server-last.log");
        check_after_restart(last->port(), state, library, ledger, rounds);
    }
    std::lock_guard lock(ledger.mutex);
    std::cout << "[ crash    ] " << GetParam() << ": " << passed << " kill -9 rounds, " << ledger.present.size() << " items kept, "
              << ledger.deleted.size() << " deleted, " << ledger.next_name << " adds sent (clip files of "
              << clip_variant(base, 0).size() << " bytes); " << cut_writes << " kills left a temporary file behind\n";
    EXPECT_EQ(passed, rounds);
    if (!::testing::Test::HasFailure()) fs::remove_all(root);
}

INSTANTIATE_TEST_SUITE_P(Backends, ServerCrash, ::testing::Values("sqlite", "postgres"),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param; });
