// Durable editing sessions across clean restarts of an in-process server on one state directory:
// what a user made (animation, detection, feature names, paint, clip, pastes with keys, a cut, undo
// and redo) is all there after the restart, under the same ids, revisions and ETags, and frames come back
// byte-identical; a source that vanished is reported on its animation and comes back with it;
// finished jobs and export results survive, cut-off jobs are reported failed with the reason;
// DELETE /clips/{id}; the per-user quota. Kill -9: server_durable_crash_test.cpp.
#include "server_fixture.h"

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "pg_cluster.h"
#include "server_process.h"
#include "test_data.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

/// A server on a state directory and data root that outlive it, started again at will.
class Restartable {
public:
    explicit Restartable(const std::string& tag, std::function<void(server::ServerConfig&)> configure = {})
        : tag_(tag), configure_(std::move(configure))
    {
        root_ = fs::temp_directory_path() / ("stsculpt_durable_" + tag + "_" + std::to_string(::getpid()));
        fs::remove_all(root_);
        fs::create_directories(root_ / "data");
        fs::copy(repo_data("splash-flip-32"), root_ / "data" / "splash-flip-32", fs::copy_options::recursive);
        start();
    }
    ~Restartable()
    {
        server_.reset();
        std::error_code ec;
        fs::remove_all(root_, ec);
    }

    void start()
    {
        server_ = std::make_unique<TestServer>(tag_ + std::to_string(++starts_), 8, root_ / "data", [this](server::ServerConfig& c) {
            c.state_dir = root_ / "state";
            if (configure_) configure_(c);
        });
    }
    void stop() { server_.reset(); }  // a clean stop, as SIGTERM makes it
    fs::path state_dir() const { return root_ / "state"; }
    void restart()
    {
        stop();
        start();
    }
    TestServer& server() { return *server_; }
    std::unique_ptr<httplib::Client> client() { return server_->client(); }
    const fs::path& root() const { return root_; }

private:
    std::string tag_;
    std::function<void(server::ServerConfig&)> configure_;
    fs::path root_;
    int starts_ = 0;
    std::unique_ptr<TestServer> server_;
};

/// A frame's answer: status, ETag and bytes.
struct FrameAnswer {
    int status = 0;
    std::string etag;
    std::string bytes;
    friend bool operator==(const FrameAnswer&, const FrameAnswer&) = default;
};

FrameAnswer frame(httplib::Client& c, const std::string& id, int t, const std::string& query)
{
    const Reply r = get(c, frame_path(id, t, query));
    return {r.status, r.headers.count("ETag") ? r.headers.find("ETag")->second : "", r.raw};
}

/// Everything a client can read of an animation but its frames.
json readable_state(httplib::Client& c, const std::string& id)
{
    const std::string base = "/api/v1/animations/" + id;
    return {{"animation", get(c, base).body}, {"pastes", get(c, base + "/pastes").body},
            {"history", get(c, base + "/history").body}, {"detection", get(c, base + "/detection").body},
            {"features", get(c, base + "/features").body}, {"project", get(c, base + "/project").body}};
}

} // namespace

TEST(ServerDurable, ACleanRestartKeepsTheSessionUnderTheSameIdsRevisionsEtagsAndFrameBytes)
{
    Restartable r("clean");
    auto c = r.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const Reply named = patch(*c, base + "/features/" + std::to_string(d.feature), json{{"name", "the crown"}});
    ASSERT_EQ(named.status, 200) << named.raw;
    // A stroke after the name: the name is carried through the re-aggregation, and saved with it.
    ASSERT_EQ(post(*c, base + "/paint", json{{"frame", d.frame}, {"mode", "add"}, {"vertices", {0, 1, 2}}}).status, 200);
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"name", "kept"}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const std::string cid = clip.body["id"];
    const Reply paste = post(*c, base + "/pastes", json{{"clip", cid}, {"start_frame", 4}, {"position", {0.1, 0.0, 0.05}}});
    ASSERT_EQ(paste.status, 201) << paste.raw;
    const std::string pid = paste.body["id"];
    ASSERT_EQ(patch(*c, base + "/pastes/" + pid,
                    json{{"keys", {{"position", {{"interpolation", "smooth"}, {"keys", {{0, {0.1, 0, 0.05}}, {5, {0.2, 0.1, 0.05}}}}}}}},
                         {"trajectory", {{"2", {0.0, 0.01, 0.0}}}}})
                  .status,
              200);
    ASSERT_EQ(post(*c, base + "/pastes", json{{"clip", cid}, {"start_frame", 12}}).status, 201);
    ASSERT_EQ(post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "cut"}}).status, 201);
    ASSERT_EQ(post(*c, base + "/undo", std::string()).status, 200);  // the cut, redoable after the restart

    const json before = readable_state(*c, d.id);
    const std::string clip_bytes = get(*c, "/api/v1/clips/" + cid + "/file").raw;
    std::vector<FrameAnswer> frames_before;
    for (int t : {0, d.frame, 6, 13})
        for (const char* q : {"", "attributes=curvature,region,feature", "format=ply&attributes=feature"})
            frames_before.push_back(frame(*c, d.id, t, q));
    const std::uint64_t revision = before["animation"]["revision"];

    r.restart();
    c = r.client();
    const Reply list = get(*c, "/api/v1/animations");
    ASSERT_EQ(list.status, 200);
    ASSERT_EQ(list.body.size(), 1u) << list.raw;
    EXPECT_EQ(list.body[0]["id"], d.id);
    EXPECT_EQ(list.body[0]["revision"], revision);
    EXPECT_EQ(list.body[0]["state"], "ready");
    // Frames first, attributes included: the detection is made again when first needed.
    std::size_t k = 0;
    for (int t : {0, d.frame, 6, 13})
        for (const char* q : {"", "attributes=curvature,region,feature", "format=ply&attributes=feature"}) {
            const FrameAnswer again = frame(*c, d.id, t, q);
            EXPECT_EQ(again.status, 200) << t << " " << q << ": " << again.bytes.substr(0, 200);
            EXPECT_EQ(again.etag, frames_before[k].etag) << t << " " << q;
            EXPECT_TRUE(again.bytes == frames_before[k].bytes) << "frame " << t << " " << q << " differs after the restart";
            ++k;
        }
    EXPECT_EQ(readable_state(*c, d.id), before);
    const json features = get(*c, base + "/features").body;
    EXPECT_TRUE(std::any_of(features.begin(), features.end(), [](const json& f) { return f["name"] == "the crown"; }))
        << "the feature's name is restored: " << features.dump().substr(0, 400);
    EXPECT_TRUE(get(*c, "/api/v1/clips/" + cid + "/file").raw == clip_bytes);
    // The 304 a browser's cache gets with the ETag it kept.
    const Reply cached = get(*c, frame_path(d.id, 6), {{"If-None-Match", frames_before[6].etag}});
    EXPECT_EQ(cached.status, 304);

    // Editing goes on where it was: the redo step, then new ids after the old ones.
    const Reply redo = post(*c, base + "/redo", std::string());
    ASSERT_EQ(redo.status, 200) << redo.raw;
    EXPECT_EQ(redo.body["revision"], revision + 1);
    const Reply third = post(*c, base + "/pastes", json{{"clip", cid}, {"start_frame", 20}});
    ASSERT_EQ(third.status, 201);
    EXPECT_EQ(third.body["id"], "p" + std::to_string(std::stoi(pid.substr(1)) + 3));  // p, p, the cut, this one
    EXPECT_EQ(patch(*c, base + "/pastes/" + pid, json{{"start_frame", 5}}).status, 200);
    const json after_edits = readable_state(*c, d.id);
    r.restart();
    c = r.client();
    EXPECT_EQ(readable_state(*c, d.id), after_edits);
}

TEST(ServerDurable, TheRestoredDetectionReportsItsProgressOnTheAnimationsEventsAndAJob)
{
    Restartable r("progress");
    auto c = r.client();
    const Detected d = load_and_detect(*c);
    r.restart();
    c = r.client();
    std::atomic<bool> connected{false};
    std::string events;
    std::thread reader([&] {
        httplib::Client sse("127.0.0.1", r.server().port());
        sse.set_read_timeout(20, 0);
        sse.Get(("/api/v1/animations/" + d.id + "/events").c_str(), {{"Authorization", std::string("Bearer ") + admin_token}},
                [&](const char* data, std::size_t n) {
                    events.append(data, n);
                    connected = true;
                    return events.find("\"state\":\"done\"") == std::string::npos && events.find("failed") == std::string::npos;
                });
    });
    while (!connected) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_EQ(get(*c, "/api/v1/animations/" + d.id + "/features").status, 200);
    reader.join();
    EXPECT_NE(events.find("event: restore\n"), std::string::npos) << events;
    const auto at = events.find("\"job\":\"");
    ASSERT_NE(at, std::string::npos) << events;
    const std::string job = events.substr(at + 7, events.find('"', at + 7) - at - 7);
    const Reply j = get(*c, "/api/v1/jobs/" + job);
    EXPECT_EQ(j.body.value("kind", ""), "restore") << j.raw;
    EXPECT_EQ(j.body.value("state", ""), "done") << j.raw;
}

TEST(ServerDurable, AVanishedSourceIsReportedOnItsAnimationAndComesBackWithIt)
{
    Restartable r("vanished");
    auto c = r.client();
    const std::string id = load_splash(*c);
    ASSERT_EQ(post(*c, "/api/v1/animations/" + id + "/pastes", json{{"clip", "cnone"}}).status, 404);
    const FrameAnswer before = frame(*c, id, 3, "");
    fs::rename(r.root() / "data" / "splash-flip-32", r.root() / "data" / "moved-away");
    r.restart();
    c = r.client();
    const Reply list = get(*c, "/api/v1/animations");
    ASSERT_EQ(list.body.size(), 1u) << "an animation whose source vanished is still listed: " << list.raw;
    EXPECT_EQ(list.body[0]["state"], "failed");
    const Reply shown = get(*c, "/api/v1/animations/" + id);
    EXPECT_NE(shown.body.value("error", "").find("splash-flip-32"), std::string::npos) << shown.raw;
    const Reply refused = get(*c, frame_path(id, 3));
    expect_problem(refused, 409, "a frame of an animation whose source vanished");
    EXPECT_NE(refused.body.value("detail", "").find("source 'splash-flip-32'"), std::string::npos) << refused.raw;
    EXPECT_NE(refused.body.value("detail", "").find("kept"), std::string::npos) << refused.raw;

    fs::rename(r.root() / "data" / "moved-away", r.root() / "data" / "splash-flip-32");
    FrameAnswer back;
    for (int i = 0; i < 60 && back.status != 200; ++i) {  // retried at most every 2 s
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        back = frame(*c, id, 3, "");
    }
    EXPECT_EQ(back, before);
}

TEST(ServerDurable, FinishedJobsAndExportResultsSurviveAndACutOffJobIsReportedFailed)
{
    Restartable r("jobs", [](server::ServerConfig& c) { c.export_ttl = std::chrono::seconds(3); });
    auto c = r.client();
    const std::string id = load_splash(*c);
    const Reply exported = post(*c, "/api/v1/animations/" + id + "/export", json{{"format", "ply"}, {"frames", {0, 2}}});
    ASSERT_EQ(exported.status, 202) << exported.raw;
    const std::string job = exported.body["job"];
    ASSERT_EQ(wait_job(*c, job)["state"], "done");
    const std::string zip = get(*c, "/api/v1/jobs/" + job + "/result").raw;
    ASSERT_GT(zip.size(), 1000u);
    // A load long enough to be stopped while it runs (a large generated ocean).
    const Reply ocean = post(*c, "/api/v1/animations",
                             json{{"name", "long"}, {"procedural", {{"kind", "ocean"}, {"resolution", 128}, {"frames", 200}}}});
    ASSERT_EQ(ocean.status, 202) << ocean.raw;
    const std::string cut_job = ocean.body["job"];

    r.restart();
    c = r.client();
    const Reply done = get(*c, "/api/v1/jobs/" + job);
    EXPECT_EQ(done.body.value("state", ""), "done") << done.raw;
    const Reply result = get(*c, "/api/v1/jobs/" + job + "/result");
    EXPECT_EQ(result.status, 200);
    EXPECT_TRUE(result.raw == zip) << "the export result differs after the restart";
    const Reply cut = get(*c, "/api/v1/jobs/" + cut_job);
    if (cut.body.value("state", "") != "done") {  // it may have finished before the stop
        EXPECT_EQ(cut.body.value("state", ""), "failed") << cut.raw;
        EXPECT_NE(cut.body.value("error", "").find("cut off"), std::string::npos) << cut.raw;
        // The animation it was loading is loaded again, by a new job.
        const Reply list = get(*c, "/api/v1/animations");
        bool found = false;
        for (const json& a : list.body) found = found || a["id"] == ocean.body["id"];
        EXPECT_TRUE(found) << list.raw;
        EXPECT_EQ(del(*c, "/api/v1/animations/" + ocean.body["id"].get<std::string>()).status, 204);
    }
    // Expiry: gone once its time has passed, said in words.
    std::this_thread::sleep_for(std::chrono::milliseconds(3100));
    r.restart();  // expiry runs at most once a minute; a start runs it first
    c = r.client();
    const Reply expired = get(*c, "/api/v1/jobs/" + job + "/result");
    expect_problem(expired, 404, "an expired result");
    EXPECT_NE(expired.body.value("detail", "").find("expired"), std::string::npos) << expired.raw;
    EXPECT_EQ(get(*c, "/api/v1/jobs/" + job).body.value("state", ""), "done");
}

TEST(ServerDurable, AClipIsDeletedOnceNoPasteUsesItAndUndoStepsThatNameItStillWork)
{
    Restartable r("clipdel");
    auto c = r.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const std::string cid = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}}).body.value("id", "");
    const std::string pid = post(*c, base + "/pastes", json{{"clip", cid}, {"start_frame", 3}}).body.value("id", "");
    const FrameAnswer pasted = frame(*c, d.id, 5, "");
    const Reply refused = del(*c, "/api/v1/clips/" + cid);
    expect_problem(refused, 409, "deleting a pasted clip");
    EXPECT_NE(refused.body.value("detail", "").find(pid), std::string::npos) << refused.raw;
    ASSERT_EQ(del(*c, base + "/pastes/" + pid).status, 200);
    ASSERT_EQ(del(*c, "/api/v1/clips/" + cid).status, 204);
    expect_problem(get(*c, "/api/v1/clips/" + cid), 404, "a deleted clip");
    expect_problem(del(*c, "/api/v1/clips/" + cid), 404, "deleting it again");
    r.restart();
    c = r.client();
    expect_problem(get(*c, "/api/v1/clips/" + cid), 404, "a deleted clip after a restart");
    // The undo step that brings the paste back still has the clip it names.
    ASSERT_EQ(post(*c, base + "/undo", std::string()).status, 200);
    EXPECT_EQ(frame(*c, d.id, 5, "").bytes, pasted.bytes);
    EXPECT_EQ(get(*c, base + "/pastes").body.size(), 1u);
}

TEST(ServerDurable, TheQuotaRefusesWhatWouldPassItWith403AndKeepsEverythingStored)
{
    const std::string clip_file = read_text(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip");
    Restartable r("quota", [&](server::ServerConfig& c) { c.user_quota_bytes = clip_file.size() * 2 + clip_file.size() / 2; });
    auto c = r.client();
    const Reply first = post(*c, "/api/v1/clips/import", clip_file, "application/octet-stream");
    ASSERT_EQ(first.status, 201) << first.raw;
    ASSERT_EQ(post(*c, "/api/v1/clips/import", clip_file, "application/octet-stream").status, 201);
    const Reply third = post(*c, "/api/v1/clips/import", clip_file, "application/octet-stream");
    expect_problem(third, 403, "over the quota");
    EXPECT_NE(third.body.value("detail", "").find("--user-quota"), std::string::npos) << third.raw;
    // Deleting frees room again.
    ASSERT_EQ(del(*c, "/api/v1/clips/" + first.body["id"].get<std::string>()).status, 204);
    EXPECT_EQ(post(*c, "/api/v1/clips/import", clip_file, "application/octet-stream").status, 201);
    EXPECT_TRUE(r.server().app().services().sessions().check_integrity());
}

TEST(ServerDurable, AnExportIsWrittenToDiskAndOneOverTheQuotaFailsLeavingNoFile)
{
    // 1.5 MB of quota: three PLY frames of splash-flip-32 (about 0.5 MB each) fit, thirty do not.
    Restartable r("export_quota", [](server::ServerConfig& c) { c.user_quota_bytes = 1500000; });
    auto c = r.client();
    const std::string id = load_splash(*c);
    const fs::path results = r.state_dir() / "results";
    const auto files = [&] {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(results)) names.push_back(e.path().filename().string());
        return names;
    };
    const Reply big = post(*c, "/api/v1/animations/" + id + "/export", json{{"format", "ply"}, {"frames", {0, 29}}});
    ASSERT_EQ(big.status, 202) << big.raw;
    const json failed = wait_job(*c, big.body["job"]);
    EXPECT_EQ(failed["state"], "failed") << failed.dump();
    EXPECT_NE(failed.value("error", "").find("--user-quota"), std::string::npos) << failed.dump();
    EXPECT_TRUE(files().empty()) << "the partial zip was left in " << results;

    const Reply small = post(*c, "/api/v1/animations/" + id + "/export", json{{"format", "ply"}, {"frames", {0, 1}}});
    const json done = wait_job(*c, small.body["job"]);
    ASSERT_EQ(done["state"], "done") << done.dump();
    EXPECT_EQ(files(), std::vector<std::string>{small.body["job"].get<std::string>()}) << "the zip under its job's name only";
    const Reply zip = get(*c, "/api/v1/jobs/" + small.body["job"].get<std::string>() + "/result");
    ASSERT_EQ(zip.status, 200);
    EXPECT_EQ(zip.raw.size(), done["result"]["bytes"].get<std::size_t>());
    EXPECT_EQ(zip.raw.size(), fs::file_size(results / small.body["job"].get<std::string>()));
    EXPECT_TRUE(r.server().app().services().sessions().check_integrity());
}

TEST(ServerDurable, TheBoundedHistoryFoldsIntoTheSavedStackAndComesBackTheSame)
{
    // 20 undo steps kept, the oldest 2 folded into the saved stack at once when a change passes it.
    Restartable r("fold", [](server::ServerConfig& c) { c.history_limit = 20; });
    auto c = r.client();
    const std::string id = load_splash(*c);
    const std::string base = "/api/v1/animations/" + id;
    const std::string clip_file = read_text(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip");
    const std::string clip = post(*c, "/api/v1/clips/import", clip_file, "application/octet-stream").body.value("id", "");
    for (int k = 0; k < 25; ++k)
        ASSERT_EQ(post(*c, base + "/pastes", json{{"clip", clip}, {"start_frame", k % 20}}).status, 201) << k;
    ASSERT_EQ(post(*c, base + "/undo", std::string()).status, 200);  // one redoable step kept too
    const json history = get(*c, base + "/history").body;
    // 25 changes against a bound of 20 folding 2 at a time: 19 or 20 kept, never more.
    ASSERT_GE(history["entries"].size(), 19u) << history.dump();
    ASSERT_LE(history["entries"].size(), 20u) << history.dump();
    const json before = readable_state(*c, id);
    const FrameAnswer frame_before = frame(*c, id, 6, "");

    r.restart();
    c = r.client();
    EXPECT_EQ(readable_state(*c, id), before);
    EXPECT_EQ(frame(*c, id, 6, ""), frame_before);
    EXPECT_TRUE(r.server().app().services().sessions().check_integrity());
    // Every kept step undoes after the restart, and the folded pastes stay.
    std::size_t undone = 0;
    while (post(*c, base + "/undo", std::string()).status == 200) ++undone;
    EXPECT_EQ(undone, history["position"].get<std::size_t>());
    EXPECT_EQ(get(*c, base + "/pastes").body.size(), 25u - history["entries"].size());
}

TEST(ServerDurable, AVersion2DatabaseIsMigratedAndKeepsItsSessionsThenTheFeatureNames)
{
    Restartable r("migrate");
    auto c = r.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const std::uint64_t revision = get(*c, base).body["revision"];
    // The database as a version 2 server left it: no feature_names column.
    r.stop();
    {
        sqlite3* db = nullptr;
        ASSERT_EQ(sqlite3_open((r.root() / "state" / "library.sqlite3").c_str(), &db), SQLITE_OK);
        char* error = nullptr;
        const int rc = sqlite3_exec(db, "ALTER TABLE session_animations DROP COLUMN feature_names; PRAGMA user_version = 2;",
                                    nullptr, nullptr, &error);
        const std::string why = error ? error : "";
        sqlite3_free(error);
        sqlite3_close(db);
        ASSERT_EQ(rc, SQLITE_OK) << why;
    }
    r.start();
    c = r.client();
    const Reply again = get(*c, base);
    ASSERT_EQ(again.status, 200) << again.raw;
    EXPECT_EQ(again.body["revision"], revision);
    ASSERT_EQ(patch(*c, base + "/features/" + std::to_string(d.feature), json{{"name", "after the upgrade"}}).status, 200);
    r.restart();
    c = r.client();
    const json features = get(*c, base + "/features").body;
    EXPECT_TRUE(std::any_of(features.begin(), features.end(), [](const json& f) { return f["name"] == "after the upgrade"; }))
        << features.dump().substr(0, 300);
    EXPECT_EQ(sqlite_integrity(r.root() / "state" / "library.sqlite3"), "ok");
}

TEST(ServerDurable, AProceduralTargetIsGeneratedAgainWhenFirstAskedForWithItsPastes)
{
    Restartable r("procedural");
    auto c = r.client();
    const Detected d = load_and_detect(*c);
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const Reply plane = post(*c, "/api/v1/animations",
                             json{{"name", "plane"}, {"procedural", {{"kind", "plane"}, {"size", 2}, {"resolution", 65}, {"frames", 30}}}});
    ASSERT_EQ(plane.status, 202) << plane.raw;
    const std::string id = plane.body["id"];
    ASSERT_EQ(wait_job(*c, plane.body["job"])["state"], "done");
    ASSERT_EQ(post(*c, "/api/v1/animations/" + id + "/pastes", json{{"clip", clip.body["id"]}, {"start_frame", 2}, {"position", {0, 0, 0}}}).status,
              201);
    const FrameAnswer before = frame(*c, id, 5, "");
    const std::uint64_t revision = get(*c, "/api/v1/animations/" + id).body["revision"];

    r.restart();
    c = r.client();
    // Listed at once, not generated before someone asks for it.
    const Reply list = get(*c, "/api/v1/animations");
    const auto listed = std::find_if(list.body.begin(), list.body.end(), [&](const json& a) { return a["id"] == id; });
    ASSERT_NE(listed, list.body.end()) << list.raw;
    EXPECT_EQ((*listed)["state"], "loading");
    // The first request starts it (409 while it runs), then it is back as it was.
    json a = get(*c, "/api/v1/animations/" + id).body;
    for (int i = 0; i < 600 && a.value("state", "") != "ready"; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        a = get(*c, "/api/v1/animations/" + id).body;
    }
    ASSERT_EQ(a.value("state", ""), "ready") << a.dump();
    EXPECT_EQ(a["revision"], revision);
    EXPECT_EQ(frame(*c, id, 5, ""), before) << "the pasted frame of the generated plane differs after the restart";
}
