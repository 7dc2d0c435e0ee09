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
// Clips themselves (POST /clips, /clips/import) are session state held in memory, like loaded
// animations: a restart forgets them by design, and an old clip id then answers 404.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <openssl/evp.h>
#include <sqlite3.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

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

#include "pg_cluster.h"
#include "storage/library_store.h"
#include "stsculpt/representation/feature_file.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* token = "crash-test-admin-token-0123456789";

int env_int(const char* name, int fallback)
{
    const char* v = std::getenv(name);
    return v && *v ? std::atoi(v) : fallback;
}

using stsculpt::test::read_text;

/// SHA-256 through OpenSSL's one-shot EVP_Digest, not through the server's own hashing code.
std::string sha256(const std::string& bytes)
{
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (unsigned int i = 0; i < length; ++i) {
        out += hex[digest[i] >> 4];
        out += hex[digest[i] & 15];
    }
    return out;
}

/// The database's own check, on a read-only connection beside the running server.
std::string sqlite_integrity(const fs::path& file)
{
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
        sqlite3_close(db);
        return "cannot open " + file.string();
    }
    std::string result;
    const auto collect = [](void* out, int columns, char** values, char**) {
        for (int i = 0; i < columns; ++i) *static_cast<std::string*>(out) += values[i] ? values[i] : "NULL";
        return 0;
    };
    char* error = nullptr;
    if (sqlite3_exec(db, "PRAGMA integrity_check", collect, &result, &error) != SQLITE_OK) result = error ? error : "error";
    std::string foreign;
    sqlite3_exec(db, "PRAGMA foreign_key_check", collect, &foreign, nullptr);
    sqlite3_free(error);
    sqlite3_close(db);
    return foreign.empty() ? result : result + "; foreign keys: " + foreign;
}

/// stsculpt-server as a child process on a free port (it prints the port it bound).
class ServerProcess {
public:
    /// `library`: empty for SQLite in the state directory, else a postgresql:// URI.
    ServerProcess(const fs::path& data_root, const fs::path& state_dir, const std::string& library, const fs::path& log)
    {
        std::vector<std::string> args{std::string(STSCULPT_BIN_DIR) + "/stsculpt-server",
                                      "--host", "127.0.0.1", "--port", "0", "--data-root", data_root.string(),
                                      "--state-dir", state_dir.string(), "--admin-token", token, "--threads", "8"};
        if (!library.empty()) args.insert(args.end(), {"--library", library});
        std::vector<char*> argv;
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) throw std::runtime_error("cannot start " + args[0]);
        // Wait for "listening on http://127.0.0.1:PORT/" (or for the process to end).
        const std::string marker = "listening on http://127.0.0.1:";
        for (const auto deadline = std::chrono::steady_clock::now() + 60s; std::chrono::steady_clock::now() < deadline;) {
            const std::string text = read_text(log);
            if (const auto at = text.find(marker); at != std::string::npos && text.find('/', at + marker.size()) != std::string::npos) {
                port_ = std::stoi(text.substr(at + marker.size()));
                return;
            }
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                throw std::runtime_error("stsculpt-server exited at start: " + text);
            }
            std::this_thread::sleep_for(10ms);
        }
        throw std::runtime_error("stsculpt-server did not report its port: " + read_text(log));
    }
    ~ServerProcess()
    {
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            ::waitpid(pid_, nullptr, 0);
        }
    }
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    int port() const { return port_; }
    void kill9()
    {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        pid_ = -1;
    }

private:
    pid_t pid_ = -1;
    int port_ = 0;
};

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
    std::vector<std::string> clip_ids;  ///< clips uploaded before a restart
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
            ledger.clip_ids.push_back(clip_id);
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
            EXPECT_EQ(sha256(read_text(entry.path())), file.substr(0, file.find('.'))) << where << ": " << folder << "/" << file;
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
        EXPECT_EQ(item.at("clip_sha256"), sha256(sent->second)) << where << ": " << name;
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
    // Session clips do not outlive the process.
    for (std::size_t i = 0; i < ledger.clip_ids.size(); i += std::max<std::size_t>(1, ledger.clip_ids.size() / 3)) {
        const auto old = c->Get(("/api/v1/clips/" + ledger.clip_ids[i]).c_str());
        ASSERT_TRUE(old) << where;
        EXPECT_EQ(old->status, 404) << where << ": clip " << ledger.clip_ids[i] << " after a restart";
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
            std::make_unique<ServerProcess>(root / "data", state, library, root / ("server-" + std::to_string(round) + ".log"));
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
        ServerProcess last(root / "data", state, library, root / "server-last.log");
        check_after_restart(last.port(), state, library, ledger, rounds);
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
