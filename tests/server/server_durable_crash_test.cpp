// Durable editing sessions through kill -9 (issue 18): the built stsculpt-server is killed with
// SIGKILL at random moments while a writer makes random acknowledged edits of a detected
// splash-flip-32 (load, detection change, paint, copy, cut, paste, PATCH of fields, keys and
// trajectory, delete paste, undo, redo, delete clip), then started again on the same state,
// round after round (STSCULPT_CRASH_ROUNDS, default 20), on SQLite and on PostgreSQL. After every
// kill the database passes its own check (SQLite `PRAGMA integrity_check`) and the session
// store's (rows and files agree, usage sums); after every restart:
// - every acknowledged change is there: the animation's revision is the last one answered, and
//   its pastes, history, detection and features are what the writer read at that revision;
//   every acknowledged clip downloads with the bytes read after its 201, deleted ones are 404;
//   every acknowledged load is listed;
// - a change cut off before its answer is either absent or whole (one revision on, and the
//   effect its kind has: one paste more or less, the history position moved by one, the
//   parameters sent), never half applied;
// - the frames the writer read at that revision (Draco, with and without attributes) are
//   served byte-identical, under the same ETag.
// Two replicas on one PostgreSQL database: an edit made through one is seen through the other
// once it opens that animation again; a replica that edits a stale copy is answered 409; a clip
// deleted through one is gone through the other.
#include "server_fixture.h"

#include <condition_variable>
#include <map>
#include <mutex>
#include <random>
#include <set>

#include "server_process.h"
#include "storage/database.h"
#include "storage/session_store.h"
#include "test_data.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

constexpr const char* token = "durable-crash-admin-token-0123456789";

/// What a client can read of the animation at one revision, and the frames read at it (path ->
/// "ETag SHA-256 of the body").
struct Seen {
    json state;
    std::map<std::string, std::string> frames;
};

/// The change a request makes when it is applied: what a restart may find if it was cut off.
enum class Op { load, detect, paint, copy, cut, paste, patch, delete_paste, undo, redo, delete_clip };

struct Pending {
    Op op;
    json sent;  ///< the body (PATCH: {"paste": id, "body": ...})
};

/// What the writer was told, shared with the checks (one writer; the mutex is for the killer).
struct Ledger {
    std::mutex mutex;
    std::condition_variable acknowledged;
    int acks_this_round = 0;
    std::string animation;
    std::uint64_t revision = 0;  ///< the last revision answered
    std::map<std::uint64_t, Seen> seen;  ///< per revision answered
    std::optional<Pending> pending;  ///< sent, not answered
    std::map<std::string, std::string> clips;  ///< acknowledged clip -> SHA-256 of its file ("" unread)
    std::set<std::string> deleted_clips;
    std::set<std::string> loads;  ///< acknowledged extra animations
    int acknowledged_total = 0;
    int adopted = 0;  ///< cut-off changes found applied after a restart
    int in_flight = 0;  ///< kills that cut a change off before its answer
};

std::string describe(const httplib::Result& r) { return r ? std::to_string(r->status) + " " + r->body.substr(0, 300) : "no answer"; }

/// The animation's readable state, or nullopt when the server went away mid-way.
std::optional<json> read_state(httplib::Client& c, const std::string& id)
{
    const std::string base = "/api/v1/animations/" + id;
    json out;
    for (const char* part : {"", "/pastes", "/history", "/detection", "/features"}) {
        const auto r = c.Get((base + part).c_str());
        if (!r) return std::nullopt;
        EXPECT_EQ(r->status, 200) << base << part << ": " << r->body.substr(0, 300);
        out[*part ? part + 1 : "animation"] = json::parse(r->body, nullptr, false);
    }
    return out;
}

/// "ETag sha" of a frame at the current revision, or nullopt when the server went away.
std::optional<std::string> read_frame(httplib::Client& c, const std::string& path)
{
    const auto r = c.Get(path.c_str());
    if (!r) return std::nullopt;
    EXPECT_EQ(r->status, 200) << path << ": " << r->body.substr(0, 300);
    return r->get_header_value("ETag") + " " + sha256_hex(r->body);
}

std::uint64_t revision_of(const json& state) { return state["animation"].value("revision", std::uint64_t{0}); }

/// A random vector near the clip's place (the splash's scale is about a unit).
json random_position(std::mt19937& rng)
{
    std::uniform_real_distribution<float> d(-0.2f, 0.2f);
    return {d(rng), d(rng), d(rng)};
}

/// Random acknowledged edits until the server goes away; any answer but the expected one fails.
void write_until_killed(int port, Ledger& ledger, unsigned seed)
{
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
    c->set_read_timeout(60, 0);
    c->set_connection_timeout(5, 0);
    c->set_default_headers({{"Authorization", std::string("Bearer ") + token}});
    std::mt19937 rng(seed);
    std::string id;
    {
        std::lock_guard lock(ledger.mutex);
        id = ledger.animation;
    }
    const std::string base = "/api/v1/animations/" + id;
    std::optional<json> state = read_state(*c, id);
    if (!state) return;
    for (;;) {
        const json& pastes = (*state)["pastes"];
        const json& history = (*state)["history"];
        const json& features = (*state)["features"];
        const unsigned frames = static_cast<unsigned>((*state)["animation"]["frame_info"].size());
        std::vector<std::string> clips;
        {
            std::lock_guard lock(ledger.mutex);
            for (const auto& [clip, sha] : ledger.clips) clips.push_back(clip);
        }
        // Pick an op that applies (a paste needs a clip, undo a step to undo...).
        Op op = Op::paste;
        for (;;) {
            const unsigned k = rng() % 100;
            op = k < 2 ? Op::load : k < 6 ? Op::detect : k < 16 ? Op::paint : k < 24 ? Op::copy : k < 28 ? Op::cut
               : k < 44 ? Op::paste : k < 60 ? Op::patch : k < 66 ? Op::delete_paste : k < 78 ? Op::undo
               : k < 90 ? Op::redo : Op::delete_clip;
            if ((op == Op::paste || op == Op::delete_clip) && clips.empty()) continue;
            if ((op == Op::patch || op == Op::delete_paste) && pastes.empty()) continue;
            if ((op == Op::copy || op == Op::cut) && features.empty()) continue;
            if (op == Op::undo && !history.value("can_undo", false)) continue;
            if (op == Op::redo && !history.value("can_redo", false)) continue;
            if (op == Op::load && ledger.loads.size() >= 2) continue;
            break;
        }
        json body;
        std::string method = "POST", path;
        int expected = 200;
        switch (op) {
        case Op::load:
            path = "/api/v1/animations";
            body = {{"name", "extra " + std::to_string(rng() % 1000)}, {"source", "splash-flip-32"}};
            expected = 202;
            break;
        case Op::detect:
            method = "PUT";
            path = base + "/detection";
            body = {{"gamma", 20.0 + 5.0 * double(rng() % 3)}};
            break;
        case Op::paint: {
            path = base + "/paint";
            json vertices = json::array();
            for (int v = 0; v < 3; ++v) vertices.push_back(rng() % 200);  // every frame has more
            body = {{"frame", rng() % frames}, {"mode", rng() % 2 ? "add" : "remove"}, {"vertices", vertices}};
            break;
        }
        case Op::copy:
        case Op::cut: {
            path = "/api/v1/clips";
            const json& f = features[rng() % features.size()];
            body = {{"animation", id}, {"features", {f["id"]}}, {"name", "crash clip"}};
            if (op == Op::cut) body["mode"] = "cut";
            expected = 201;
            break;
        }
        case Op::paste:
            path = base + "/pastes";
            body = {{"clip", clips[rng() % clips.size()]}, {"start_frame", rng() % 24}, {"position", random_position(rng)}};
            expected = 201;
            break;
        case Op::patch: {
            method = "PATCH";
            const std::string pid = pastes[rng() % pastes.size()]["id"];
            path = base + "/pastes/" + pid;
            const unsigned kind = rng() % 3;
            if (kind == 0) body = {{"position", random_position(rng)}};
            else if (kind == 1)
                body = {{"keys", {{"position", {{"interpolation", rng() % 2 ? "smooth" : "linear"},
                                                {"keys", {{0, random_position(rng)}, {1 + rng() % 8, random_position(rng)}}}}}}}};
            else body = {{"trajectory", {{std::to_string(rng() % 3), random_position(rng)}}}};
            break;
        }
        case Op::delete_paste:
            method = "DELETE";
            path = base + "/pastes/" + pastes[rng() % pastes.size()]["id"].get<std::string>();
            break;
        case Op::undo: path = base + "/undo"; break;
        case Op::redo: path = base + "/redo"; break;
        case Op::delete_clip:
            method = "DELETE";
            path = "/api/v1/clips/" + clips[rng() % clips.size()];
            expected = 204;
            break;
        }
        {
            std::lock_guard lock(ledger.mutex);
            ledger.pending = Pending{op, {{"path", path}, {"body", body}}};
        }
        ledger.acknowledged.notify_all();  // the killer waits for a change in flight
        httplib::Result r = method == "POST"    ? c->Post(path.c_str(), body.is_null() ? "" : body.dump(), "application/json")
                            : method == "PUT"   ? c->Put(path.c_str(), body.dump(), "application/json")
                            : method == "PATCH" ? c->Patch(path.c_str(), body.dump(), "application/json")
                                                : c->Delete(path.c_str());
        if (!r) return;  // killed: the change stays pending
        json answer = json::parse(r->body, nullptr, false);
        if (op == Op::detect && r->status == 202) {
            // Acknowledged once its job is done (the job's end and the detection are one commit).
            const std::string job = answer.value("job", "");
            for (;;) {
                const auto j = c->Get(("/api/v1/jobs/" + job).c_str());
                if (!j) return;
                answer = json::parse(j->body, nullptr, false);
                const std::string s = answer.value("state", "");
                if (s == "done") {
                    answer = answer["result"];
                    r->status = 200;
                    break;
                }
                ASSERT_TRUE(s == "running" || s == "queued") << j->body;
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
            }
        }
        if (op == Op::delete_clip && r->status == 409) {
            // Pasted in the stack: refused, nothing changed.
            std::lock_guard lock(ledger.mutex);
            ledger.pending.reset();
            continue;
        }
        ASSERT_EQ(r->status, expected) << method << " " << path << " " << body.dump() << ": " << describe(r);
        {
            std::lock_guard lock(ledger.mutex);
            ledger.pending.reset();
            if (answer.contains("revision")) ledger.revision = answer["revision"];
            if (op == Op::copy || op == Op::cut) ledger.clips[answer["id"]] = "";
            if (op == Op::delete_clip) {
                const std::string clip = path.substr(path.rfind('/') + 1);
                ledger.clips.erase(clip);
                ledger.deleted_clips.insert(clip);
            }
            if (op == Op::load) ledger.loads.insert(answer["id"]);
            ++ledger.acks_this_round;
            ++ledger.acknowledged_total;
        }
        ledger.acknowledged.notify_all();
        if (op == Op::copy || op == Op::cut) {
            const auto file = c->Get(("/api/v1/clips/" + answer["id"].get<std::string>() + "/file").c_str());
            if (!file) return;
            ASSERT_EQ(file->status, 200);
            std::lock_guard lock(ledger.mutex);
            ledger.clips[answer["id"]] = sha256_hex(file->body);
        }
        // What the client now reads, and a frame or two.
        state = read_state(*c, id);
        if (!state) return;
        const std::uint64_t at = revision_of(*state);
        {
            std::lock_guard lock(ledger.mutex);
            ASSERT_EQ(at, ledger.revision) << "the animation's revision after " << path;
            ledger.seen[at].state = *state;
        }
        for (int k = 0; k < 2; ++k) {
            const std::string frame = frame_path(id, int(rng() % frames), k == 0 ? "" : "attributes=feature");
            const std::optional<std::string> got = read_frame(*c, frame);
            if (!got) return;
            std::lock_guard lock(ledger.mutex);
            ledger.seen[at].frames[frame] = *got;
        }
    }
}

/// The effect a cut-off change has when it was applied (a restart found it one revision on).
void expect_whole(const Pending& p, const json& before, const json& after, const std::string& where)
{
    const std::string what = where + ": cut-off " + p.sent.dump();
    const auto pastes = [](const json& s) { return s["pastes"].size(); };
    const auto position = [](const json& s) { return s["history"].value("position", 0); };
    switch (p.op) {
    case Op::paste: EXPECT_EQ(pastes(after), pastes(before) + 1) << what; break;
    case Op::delete_paste: EXPECT_EQ(pastes(after) + 1, pastes(before)) << what; break;
    case Op::patch:
    case Op::cut: EXPECT_EQ(position(after), position(before) + 1) << what; break;
    case Op::undo: EXPECT_EQ(position(after) + 1, position(before)) << what; break;
    case Op::redo: EXPECT_EQ(position(after), position(before) + 1) << what; break;
    case Op::detect:
        EXPECT_EQ(after["detection"].value("gamma", 0.0), p.sent["body"]["gamma"].get<double>()) << what;
        break;
    case Op::paint:  // the history's steps stay (its "revision" is the animation's, one on)
        EXPECT_EQ(after["history"]["entries"], before["history"]["entries"]) << what;
        EXPECT_EQ(position(after), position(before)) << what;
        break;
    default: ADD_FAILURE() << what << " changed the animation's revision";
    }
    if (p.op != Op::paint && p.op != Op::detect) {
        EXPECT_EQ(after["detection"], before["detection"]) << what;
    }
}

/// The database's own check and the session store's, on the state a killed server left.
void check_database(const fs::path& state, const std::string& library, const std::string& where)
{
    if (library.empty()) {
        EXPECT_EQ(sqlite_integrity(state / "library.sqlite3"), "ok") << where;
    }
    const auto database = library.empty() ? server::storage::open_sqlite_database(state)
                                          : server::storage::open_postgres_database(library, state);
    server::storage::SessionStore sessions(database);
    EXPECT_TRUE(sessions.check_integrity()) << where << ": the session store's rows and files disagree";
}

void check_after_restart(ServerProcess& server, Ledger& ledger, const std::string& where)
{
    auto c = server.client();
    std::lock_guard lock(ledger.mutex);
    const std::string& id = ledger.animation;
    const auto listed = c->Get("/api/v1/animations");
    ASSERT_TRUE(listed && listed->status == 200) << where;
    std::set<std::string> ids;
    for (const json& a : json::parse(listed->body)) ids.insert(a["id"]);
    EXPECT_TRUE(ids.count(id)) << where << ": the edited animation is gone";
    for (const std::string& load : ledger.loads) EXPECT_TRUE(ids.count(load)) << where << ": acknowledged load " << load << " is gone";
    if (ledger.pending && ledger.pending->op == Op::load)
        for (const std::string& a : ids)
            if (a != id && !ledger.loads.count(a)) ledger.loads.insert(a);  // cut off yet committed: whole, listed

    const std::optional<json> state = read_state(*c, id);
    ASSERT_TRUE(state) << where;
    const std::uint64_t now = revision_of(*state);
    const bool may_have_moved = ledger.pending && ledger.pending->op != Op::load && ledger.pending->op != Op::copy &&
                                ledger.pending->op != Op::delete_clip;
    const auto seen = ledger.seen.find(ledger.revision);
    if (now == ledger.revision) {
        if (seen != ledger.seen.end()) {
            EXPECT_EQ(*state, seen->second.state) << where << ": the state at revision " << now << " differs from what was answered";
            for (const auto& [frame, answer] : seen->second.frames)
                EXPECT_EQ(read_frame(*c, frame).value_or(""), answer) << where << ": " << frame << " at revision " << now;
        }
    } else {
        EXPECT_TRUE(may_have_moved && now == ledger.revision + 1)
            << where << ": revision " << now << " after the restart, " << ledger.revision << " answered last"
            << (ledger.pending ? ", one change cut off" : ", nothing in flight");
        if (may_have_moved && seen != ledger.seen.end()) expect_whole(*ledger.pending, seen->second.state, *state, where);
        ++ledger.adopted;
    }
    ledger.revision = now;
    ledger.seen[now].state = *state;

    // Clips: acknowledged ones whole, deleted ones gone; a cut-off delete either way.
    std::optional<std::string> deleting;
    if (ledger.pending && ledger.pending->op == Op::delete_clip) {
        const std::string path = ledger.pending->sent["path"];
        deleting = path.substr(path.rfind('/') + 1);
    }
    for (auto it = ledger.clips.begin(); it != ledger.clips.end();) {
        const auto file = c->Get(("/api/v1/clips/" + it->first + "/file").c_str());
        ASSERT_TRUE(file) << where;
        if (deleting == it->first && file->status == 404) {
            ledger.deleted_clips.insert(it->first);
            it = ledger.clips.erase(it);
            continue;
        }
        EXPECT_EQ(file->status, 200) << where << ": acknowledged clip " << it->first;
        if (it->second.empty()) it->second = sha256_hex(file->body);
        EXPECT_EQ(sha256_hex(file->body), it->second) << where << ": clip " << it->first << " differs from what was served";
        ++it;
    }
    for (const std::string& clip : ledger.deleted_clips) {
        const auto r = c->Get(("/api/v1/clips/" + clip).c_str());
        ASSERT_TRUE(r) << where;
        EXPECT_EQ(r->status, 404) << where << ": deleted clip " << clip << " is back";
    }
    ledger.pending.reset();
}

/// One crash loop on `library` (empty: SQLite in the state directory).
void crash_loop(const std::string& backend, const std::string& library)
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    const fs::path root = fs::temp_directory_path() / ("stsculpt_durable_crash_" + backend + "_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "data");
    fs::copy(repo_data("splash-flip-32"), root / "data" / "splash-flip-32", fs::copy_options::recursive);
    const fs::path state = root / "state";
    std::vector<std::string> extra{"--jobs", "2"};
    if (!library.empty()) extra.insert(extra.end(), {"--library", library});

    Ledger ledger;
    {
        ServerProcess first(root / "data", state, token, root / "server-0.log", extra);
        auto c = first.client();
        const Detected d = load_and_detect(*c);
        ASSERT_FALSE(::testing::Test::HasFailure());
        ledger.animation = d.id;
        const auto a = c->Get(("/api/v1/animations/" + d.id).c_str());
        ledger.revision = json::parse(a->body).value("revision", std::uint64_t{0});
    }
    const int rounds = env_int("STSCULPT_CRASH_ROUNDS", 20);
    std::mt19937 rng(18);
    int passed = 0;
    for (int round = 1; round <= rounds && !::testing::Test::HasFatalFailure(); ++round) {
        const std::string where = backend + " round " + std::to_string(round);
        ServerProcess server(root / "data", state, token, root / ("server-" + std::to_string(round) + ".log"), extra);
        if (round > 1) check_after_restart(server, ledger, "after kill " + std::to_string(round - 1));
        if (::testing::Test::HasFailure()) break;
        {
            std::lock_guard lock(ledger.mutex);
            ledger.acks_this_round = 0;
        }
        std::thread writer([&] { write_until_killed(server.port(), ledger, 1000 * unsigned(round) + 7); });
        const int wanted = 1 + static_cast<int>(rng() % 6);
        {
            std::unique_lock lock(ledger.mutex);
            // Then while a change is in flight, at a varying moment inside it (a PATCH takes a few
            // ms: before its commit, between the commit and the answer, or just after).
            ledger.acknowledged.wait_for(lock, std::chrono::seconds(120),
                                         [&] { return ledger.acks_this_round >= wanted && ledger.pending; });
        }
        std::this_thread::sleep_for(std::chrono::microseconds(rng() % 4000));
        server.kill9();
        writer.join();
        {
            std::lock_guard lock(ledger.mutex);
            if (ledger.pending) ++ledger.in_flight;
        }
        check_database(state, library, where);
        ++passed;
    }
    {
        ServerProcess last(root / "data", state, token, root / "server-last.log", extra);
        check_after_restart(last, ledger, "after the last kill");
    }
    std::lock_guard lock(ledger.mutex);
    std::cout << "[ crash    ] " << backend << ": " << passed << " kill -9 rounds, " << ledger.acknowledged_total
              << " acknowledged changes, revision " << ledger.revision << ", " << ledger.clips.size() << " clips kept, "
              << ledger.deleted_clips.size() << " deleted; " << ledger.in_flight << " kills cut a change off, "
              << ledger.adopted << " of those changes were found applied\n";
    EXPECT_EQ(passed, rounds);
    if (!::testing::Test::HasFailure()) fs::remove_all(root);
}

/// The PostgreSQL test cluster's database, or the reason there is none (the test then skips).
std::string postgres_or_skip_reason(std::string& uri)
{
    const std::string& why = PgCluster::instance().failure();
    if (!why.empty()) return why;
    uri = PgCluster::instance().new_database();
    return {};
}

} // namespace

class ServerDurableCrash : public ::testing::Test {
protected:
    static void TearDownTestSuite() { PgCluster::instance().stop(); }
};

TEST_F(ServerDurableCrash, KilledDuringRandomEditsOnSqliteLosesNothingAcknowledged) { crash_loop("sqlite", ""); }

TEST_F(ServerDurableCrash, KilledDuringRandomEditsOnPostgresLosesNothingAcknowledged)
{
    std::string uri;
    if (const std::string why = postgres_or_skip_reason(uri); !why.empty())
        GTEST_SKIP() << "no PostgreSQL server can be run here, so this variant does not run: " << why;
    crash_loop("postgres", uri);
}

TEST_F(ServerDurableCrash, TwoReplicasOnOnePostgresDatabaseSeeEachOthersEdits)
{
    std::string uri;
    if (const std::string why = postgres_or_skip_reason(uri); !why.empty())
        GTEST_SKIP() << "no PostgreSQL server can be run here, so the replica test does not run: " << why;
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    const fs::path root = fs::temp_directory_path() / ("stsculpt_replicas_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "data");
    fs::copy(repo_data("splash-flip-32"), root / "data" / "splash-flip-32", fs::copy_options::recursive);
    const std::vector<std::string> extra{"--library", uri};
    ServerProcess one(root / "data", root / "state", token, root / "one.log", extra);
    ServerProcess two(root / "data", root / "state", token, root / "two.log", extra);
    auto a = one.client();
    auto b = two.client();

    const Detected d = load_and_detect(*a);
    const std::string base = "/api/v1/animations/" + d.id;
    const Reply clip = post(*a, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const Reply paste = post(*a, base + "/pastes", json{{"clip", clip.body["id"]}, {"start_frame", 4}});
    ASSERT_EQ(paste.status, 201) << paste.raw;

    // The second replica lists it and, opening it, has the first one's edits, frames and all.
    const Reply listed = get(*b, "/api/v1/animations");
    ASSERT_EQ(listed.body.size(), 1u) << listed.raw;
    const Reply shown = get(*b, base);
    EXPECT_EQ(shown.body.value("revision", 0), paste.body.value("revision", -1)) << shown.raw;
    EXPECT_EQ(get(*b, base + "/pastes").body, get(*a, base + "/pastes").body);
    for (int t : {3, 6})
        for (const char* q : {"", "attributes=feature"}) {
            const Reply fa = get(*a, frame_path(d.id, t, q));
            const Reply fb = get(*b, frame_path(d.id, t, q));
            EXPECT_EQ(fb.status, 200) << fb.raw.substr(0, 200);
            EXPECT_TRUE(fa.raw == fb.raw) << "frame " << t << " " << q << " differs between the replicas";
        }

    // An edit through the second; the first edits its stale copy: 409, then sees the edit.
    const Reply moved = patch(*b, base + "/pastes/" + paste.body["id"].get<std::string>(), json{{"start_frame", 9}});
    ASSERT_EQ(moved.status, 200) << moved.raw;
    const Reply stale = patch(*a, base + "/pastes/" + paste.body["id"].get<std::string>(), json{{"start_frame", 2}});
    expect_problem(stale, 409, "an edit of a copy another replica changed");
    EXPECT_NE(stale.body.value("detail", "").find("another server"), std::string::npos) << stale.raw;
    const Reply again = get(*a, base);
    EXPECT_EQ(again.body.value("revision", 0), moved.body.value("revision", -1)) << again.raw;
    EXPECT_EQ(get(*a, base + "/pastes").body, get(*b, base + "/pastes").body);
    EXPECT_EQ(get(*a, base + "/pastes").body[0].value("start_frame", 0.0), 9.0);
    // And the repeated change goes through.
    EXPECT_EQ(patch(*a, base + "/pastes/" + paste.body["id"].get<std::string>(), json{{"start_frame", 2}}).status, 200);
    // A clip deleted through one replica is gone through the other.
    const std::string spare = post(*a, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}}).body.value("id", "");
    ASSERT_EQ(get(*b, "/api/v1/clips/" + spare).status, 200);
    ASSERT_EQ(del(*a, "/api/v1/clips/" + spare).status, 204);
    expect_problem(get(*b, "/api/v1/clips/" + spare), 404, "a clip deleted through the other replica");
    one.stop();
    two.stop();
    fs::remove_all(root);
}
