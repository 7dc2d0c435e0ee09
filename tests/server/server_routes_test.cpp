// The REST server's start-up flags, route table, auth, users, animations (loading, procedural,
// data-root confinement) and the frame route's validation, through HTTP on a real server.
#include "server_fixture.h"

#include <fstream>
#include <set>

#include "http/route_table.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/sequence/sequence.h"

using namespace stsculpt;
using namespace stsculpt::test;

TEST(ServerFlags, ParsesEveryFlagAndRefusesBadOnes)
{
    const server::ServerConfig c = server::parse_server_flags(
        {"--host", "0.0.0.0", "--port", "9000", "--data-root", "/d", "--state-dir", "/s", "--admin-token", "T", "--demo",
         "--threads", "4", "--jobs", "3", "--library", "postgresql://u@h/db"});
    EXPECT_EQ(c.host, "0.0.0.0");
    EXPECT_EQ(c.port, 9000);
    EXPECT_EQ(c.data_root, "/d");
    EXPECT_EQ(c.state_dir, "/s");
    EXPECT_EQ(c.admin_token, "T");
    EXPECT_TRUE(c.demo);
    EXPECT_EQ(c.worker_threads, 4u);
    EXPECT_EQ(c.job_threads, 3u);
    EXPECT_EQ(c.library_uri, "postgresql://u@h/db");
    EXPECT_EQ(server::parse_server_flags({"--data-root", "/d", "--state-dir", "/s"}).host, "127.0.0.1");
    EXPECT_TRUE(server::parse_server_flags({"--print-routes"}).print_routes);
    EXPECT_THROW(server::parse_server_flags({"--port", "70000", "--data-root", "/d", "--state-dir", "/s"}), UsageError);
    EXPECT_THROW(server::parse_server_flags({"--port"}), UsageError);
    EXPECT_THROW(server::parse_server_flags({"--bogus"}), UsageError);
    EXPECT_THROW(server::parse_server_flags({"--state-dir", "/s"}), UsageError);
    EXPECT_THROW(server::parse_server_flags({"--data-root", "/d", "--state-dir", "/s", "--library", "mysql://x"}), UsageError);
}

TEST(ServerFlags, SourceLimitsHaveDefaultsAndTakeByteSuffixes)
{
    const auto with = [](std::vector<std::string> flags) {
        flags.insert(flags.end(), {"--data-root", "/d", "--state-dir", "/s"});
        return server::parse_server_flags(flags).source_limits;
    };
    const SequenceLimits defaults = with({});
    EXPECT_EQ(defaults.max_frames, 10000u);
    EXPECT_EQ(defaults.max_total_bytes, std::uintmax_t{16} << 30);
    EXPECT_EQ(with({"--max-frames", "30"}).max_frames, 30u);
    EXPECT_EQ(with({"--max-source-bytes", "1000"}).max_total_bytes, 1000u);
    EXPECT_EQ(with({"--max-source-bytes", "3K"}).max_total_bytes, 3u * 1024);
    EXPECT_EQ(with({"--max-source-bytes", "2G"}).max_total_bytes, std::uintmax_t{2} << 30);
    for (const char* bad : {"0", "-1", "1X", "K", "", "2.5G"})
        EXPECT_THROW(with({"--max-source-bytes", bad}), UsageError) << bad;
    try {
        with({"--max-source-bytes", "2.5G"});
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("got '2.5G'"), std::string::npos) << e.what();
    }
    EXPECT_THROW(with({"--max-frames", "0"}), UsageError);
    EXPECT_NE(server::server_usage().find("--max-frames"), std::string::npos);
    EXPECT_NE(server::server_usage().find("--max-source-bytes"), std::string::npos);
}

TEST(ServerFlags, FrameMemoryBudgetTakesByteSuffixesAndRefusesBadValues)
{
    const auto with = [](std::vector<std::string> flags) {
        flags.insert(flags.end(), {"--data-root", "/d", "--state-dir", "/s"});
        return server::parse_server_flags(flags).frame_memory_budget;
    };
    EXPECT_EQ(with({}), std::size_t{2} << 30);
    EXPECT_EQ(with({"--frame-memory-budget", "123456"}), 123456u);
    EXPECT_EQ(with({"--frame-memory-budget", "512M"}), std::size_t{512} << 20);
    EXPECT_EQ(with({"--frame-memory-budget", "1T"}), std::size_t{1} << 40);
    for (const char* bad : {"0", "-5", "12Q", "M", "", "1.5G", "99999999999999999999"})
        EXPECT_THROW(with({"--frame-memory-budget", bad}), UsageError) << bad;
    EXPECT_THROW(with({"--frame-memory-budget"}), UsageError);
    EXPECT_NE(server::server_usage().find("--frame-memory-budget"), std::string::npos);
}

TEST(ServerAnimations, SourceOverAFrameOrByteLimitIsRefusedBeforeAnyFrameIsRead)
{
    std::uintmax_t splash_bytes = 0;
    std::size_t splash_frames = 0;
    for (const auto& entry : fs::directory_iterator(repo_data("splash-flip-32")))
        if (entry.path().filename().string().find("fluid_mesh_") == 0) {
            splash_bytes += entry.file_size();
            ++splash_frames;
        }
    ASSERT_EQ(splash_frames, 30u);
    TestServer s("limits", 8, {}, [&](server::ServerConfig& c) {
        c.source_limits = {.max_frames = 29, .max_total_bytes = splash_bytes};
    });
    auto c = s.client();
    const Reply frames = post(*c, "/api/v1/animations", json{{"source", "splash-flip-32"}});
    expect_problem(frames, 400, "30 frames over --max-frames 29");
    EXPECT_NE(frames.body.value("detail", "").find("--max-frames 29"), std::string::npos) << frames.raw;
    EXPECT_NE(frames.body.value("detail", "").find("more than 29 frame files"), std::string::npos) << frames.raw;
    const Reply pattern = post(*c, "/api/v1/animations", json{{"source", "splash-flip-32/fluid_mesh_%04d.bobj.gz"}});
    expect_problem(pattern, 400, "a pattern source over the same limit");
    EXPECT_TRUE(get(*c, "/api/v1/animations").body.empty()) << "a refused source registered an animation";

    // Frame files that do not parse: over the limit the answer is the limit (nothing was read);
    // within it the load is accepted and its job fails on the first frame.
    const fs::path junk = s.root() / "data" / "junk";
    fs::create_directories(junk);
    for (int i = 0; i < 30; ++i) std::ofstream(junk / ("frame_" + std::to_string(i) + ".obj")) << "not an obj\n";
    const Reply refused = post(*c, "/api/v1/animations", json{{"source", "junk"}});
    expect_problem(refused, 400, "junk over the frame limit");
    EXPECT_NE(refused.body.value("detail", "").find("--max-frames"), std::string::npos) << refused.raw;
    fs::remove(junk / "frame_29.obj");
    const Reply accepted = post(*c, "/api/v1/animations", json{{"source", "junk"}});
    ASSERT_EQ(accepted.status, 202) << accepted.raw;
    EXPECT_EQ(wait_job(*c, accepted.body["job"])["state"], "failed");
}

TEST(ServerAnimations, SourceOverTheByteLimitIsRefusedAndOneAtItIsLoaded)
{
    std::uintmax_t splash_bytes = 0;
    for (const auto& entry : fs::directory_iterator(repo_data("splash-flip-32")))
        if (entry.path().filename().string().find("fluid_mesh_") == 0) splash_bytes += entry.file_size();
    TestServer s("bytes", 8, {}, [&](server::ServerConfig& c) { c.source_limits.max_total_bytes = splash_bytes - 1; });
    auto c = s.client();
    const Reply over = post(*c, "/api/v1/animations", json{{"source", "splash-flip-32"}});
    expect_problem(over, 400, "one byte over --max-source-bytes");
    EXPECT_NE(over.body.value("detail", "").find("--max-source-bytes " + std::to_string(splash_bytes - 1)), std::string::npos)
        << over.raw;
    TestServer at("bytes_at", 8, {}, [&](server::ServerConfig& cfg) {
        cfg.source_limits = {.max_frames = 30, .max_total_bytes = splash_bytes};
    });
    EXPECT_EQ(load_splash(*at.client()).empty(), false) << "a source exactly at both limits is loaded";
}

TEST(ServerRoutes, TableIsWhatIsRegisteredAndUsesSpecNames)
{
    TestServer s("routes");
    std::vector<std::string> table;
    std::set<std::string> unique;
    for (const auto& r : server::route_table()) {
        table.push_back(r.method + " " + r.path);
        unique.insert(r.method + " " + r.path);
        EXPECT_EQ(r.path.rfind("/api/v1/", 0), 0u) << r.path;
        for (std::size_t i = r.path.find('{'); i != std::string::npos; i = r.path.find('{', i + 1)) {
            const std::string name = r.path.substr(i, r.path.find('}', i) - i + 1);
            EXPECT_TRUE(name == "{id}" || name == "{t}" || name == "{job}" || name == "{pid}" || name == "{fid}" || name == "{k}") << r.path;
        }
    }
    EXPECT_EQ(unique.size(), table.size());
    EXPECT_EQ(s.app().registered_routes(), table);
    for (const char* must : {"GET /api/v1/animations/{id}/frames/{t}", "PATCH /api/v1/animations/{id}/pastes/{pid}",
                             "GET /api/v1/clips/{id}/stamps/{k}/normal.exr", "GET /api/v1/jobs/{job}/events",
                             "POST /api/v1/library/{id}/clip"})
        EXPECT_TRUE(unique.count(must)) << must;
}

TEST(ServerAuth, TokensUsersAndProblems)
{
    TestServer s("auth");
    auto anon = s.client("");
    auto admin = s.client();
    auto wrong = s.client("not-a-token");

    const Reply health = get(*anon, "/api/v1/health");
    EXPECT_EQ(health.status, 200);
    EXPECT_EQ(health.body["status"], "ok");

    expect_problem(get(*anon, "/api/v1/me"), 401, "no token");
    expect_problem(get(*wrong, "/api/v1/me"), 401, "wrong token");
    expect_problem(get(*anon, "/api/v1/animations"), 401, "no token on a list");
    expect_problem(get(*anon, "/api/v1/jobs/jx"), 401, "no token on a job");

    const Reply me = get(*admin, "/api/v1/me");
    ASSERT_EQ(me.status, 200);
    EXPECT_EQ(me.body["admin"], true);
    const std::string admin_name = me.body["user"];
    // ?token= authenticates only where a browser cannot set headers (event streams, images,
    // downloads): elsewhere it is ignored, as if absent.
    expect_problem(get(*anon, std::string("/api/v1/me?token=") + admin_token), 401, "?token= on /me");
    expect_problem(get(*anon, std::string("/api/v1/jobs/jx/result?token=") + admin_token), 404, "?token= on a download");
    // The scheme's name is case-insensitive (RFC 7235).
    auto lower = s.client("");
    lower->set_default_headers({{"Authorization", std::string("bearer ") + admin_token}});
    EXPECT_EQ(get(*lower, "/api/v1/me").body.value("user", ""), admin_name);
    lower->set_default_headers({{"Authorization", std::string("BEARER ") + admin_token}});
    EXPECT_EQ(get(*lower, "/api/v1/me").body.value("user", ""), admin_name);

    const Reply bob = post(*admin, "/api/v1/users", json{{"name", "bob"}});
    ASSERT_EQ(bob.status, 201) << bob.raw;
    EXPECT_EQ(bob.body["name"], "bob");
    const std::string bob_token = bob.body["token"];
    auto b = s.client(bob_token);
    EXPECT_EQ(get(*b, "/api/v1/me").body.value("user", ""), "bob");
    expect_problem(post(*b, "/api/v1/users", json{{"name", "eve"}}), 403, "non-admin creates a user");
    expect_problem(post(*admin, "/api/v1/users", json{{"name", 7}}), 400, "wrong type");
    expect_problem(post(*admin, "/api/v1/users", std::string("{\"name\":")), 400, "bad JSON");
    expect_problem(post(*admin, "/api/v1/users", json{{"name", "bob"}}), 409, "taken name");
    expect_problem(get(*admin, "/api/v1/no/such/route"), 404, "unknown route");
}

TEST(ServerAnimations, LoadListConfineAndProcedural)
{
    TestServer s("anim");
    auto admin = s.client();
    const std::string bob_token = post(*admin, "/api/v1/users", json{{"name", "bob"}}).body["token"];
    auto bob = s.client(bob_token);

    const std::string id = load_splash(*admin);
    const Reply a = get(*admin, "/api/v1/animations/" + id);
    ASSERT_EQ(a.status, 200) << a.raw;
    EXPECT_EQ(a.body["frames"], 30);
    EXPECT_EQ(a.body["frame_info"].size(), 30u);
    EXPECT_GT(a.body["frame_info"][0]["vertices"].get<int>(), 1000);
    EXPECT_EQ(a.body["revision"], 0);
    EXPECT_EQ(a.body["bbox"]["min"].size(), 3u);

    // Listing: own animations; the admin sees all.
    const std::string bobs = load_splash(*bob, "bob's");
    EXPECT_EQ(get(*bob, "/api/v1/animations").body.size(), 1u);
    EXPECT_EQ(get(*admin, "/api/v1/animations").body.size(), 2u);
    expect_problem(get(*bob, "/api/v1/animations/" + id), 403, "another user's animation");
    expect_problem(get(*bob, "/api/v1/animations/" + id + "/frames/0"), 403, "another user's frame");
    expect_problem(del(*bob, "/api/v1/animations/" + id), 403, "deleting another user's animation");
    expect_problem(get(*admin, "/api/v1/animations/anope"), 404, "unknown id");
    EXPECT_EQ(get(*admin, "/api/v1/animations/" + bobs).status, 200);

    // Confinement to the data root.
    expect_problem(post(*admin, "/api/v1/animations", json{{"source", "../outside"}}), 403, "dot-dot");
    expect_problem(post(*admin, "/api/v1/animations", json{{"source", "/etc"}}), 403, "absolute");
    expect_problem(post(*admin, "/api/v1/animations", json{{"source", "escape/splash-flip-64"}}), 403, "symlink out");
    const Reply missing = post(*admin, "/api/v1/animations", json{{"source", "no-such-folder"}});
    expect_problem(missing, 400, "missing folder");
    EXPECT_NE(missing.body.value("detail", "").find("no-such-folder"), std::string::npos);
    expect_problem(post(*admin, "/api/v1/animations", json{{"source", 3}}), 400, "wrong type");
    expect_problem(post(*admin, "/api/v1/animations", json{{"name", "x"}}), 400, "no source");
    expect_problem(post(*admin, "/api/v1/animations", json{{"source", "splash-flip-32"}, {"colour", 1}}), 400, "unknown field");
    expect_problem(post(*admin, "/api/v1/animations", std::string("[1,2")), 400, "bad JSON");

    // A pattern source.
    const Reply pattern = post(*admin, "/api/v1/animations", json{{"source", "splash-flip-32/fluid_mesh_%04d.bobj.gz"}});
    ASSERT_EQ(pattern.status, 202) << pattern.raw;
    EXPECT_EQ(wait_job(*admin, pattern.body["job"])["state"], "done");

    // Procedural targets.
    const Reply plane = post(*admin, "/api/v1/animations",
                             json{{"name", "plane"}, {"procedural", {{"kind", "plane"}, {"resolution", 9}, {"frames", 4}}}});
    ASSERT_EQ(plane.status, 202) << plane.raw;
    EXPECT_EQ(wait_job(*admin, plane.body["job"])["state"], "done");
    const Reply pa = get(*admin, "/api/v1/animations/" + plane.body["id"].get<std::string>());
    EXPECT_EQ(pa.body["frames"], 4);
    EXPECT_EQ(pa.body["frame_info"][0]["vertices"], 81);
    const Reply ocean = post(*admin, "/api/v1/animations",
                             json{{"procedural", {{"kind", "ocean"}, {"resolution", 16}, {"frames", 3}, {"seed", 2}}}});
    ASSERT_EQ(ocean.status, 202) << ocean.raw;
    EXPECT_EQ(wait_job(*admin, ocean.body["job"])["state"], "done");
    expect_problem(post(*admin, "/api/v1/animations", json{{"procedural", {{"kind", "torus"}}}}), 400, "bad kind");
    expect_problem(post(*admin, "/api/v1/animations", json{{"procedural", {{"kind", "ocean"}, {"resolution", 12}}}}), 400,
                   "not a power of two");
    expect_problem(post(*admin, "/api/v1/animations",
                        json{{"procedural", {{"kind", "plane"}, {"resolution", 4097}, {"frames", 100000}}}}),
                   400, "too large");
    expect_problem(post(*admin, "/api/v1/animations", json{{"procedural", {{"kind", "ocean"}, {"depth", -1}}}}), 400,
                   "bad depth");

    // Frames: validation.
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/30"), 404, "t out of range");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/-1"), 400, "negative t");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/x"), 400, "t not a number");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/0?attributes=colour"), 400, "bad attribute");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/0?attributes=region,region"), 400, "repeated attribute");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/0?edited=2"), 400, "bad edited");
    expect_problem(get(*admin, "/api/v1/animations/" + id + "/frames/0?attributes=region"), 409, "no detection yet");
    const Reply undetected = get(*admin, "/api/v1/animations/" + id + "/detection");
    EXPECT_EQ(undetected.body["detected"], false);
    EXPECT_TRUE(undetected.body["color_range"].is_null()) << undetected.raw;
    const Reply obj = get(*admin, "/api/v1/animations/" + id + "/frames/0", {{"Accept", "model/obj"}});
    EXPECT_EQ(obj.status, 200);
    EXPECT_EQ(obj.content_type, "model/obj");
    const TriangleMesh m = read_mesh(std::as_bytes(std::span(obj.raw.data(), obj.raw.size())), MeshFormat::obj, "obj");
    EXPECT_EQ(m.vertex_count(), a.body["frame_info"][0]["vertices"].get<std::size_t>());

    // Delete.
    EXPECT_EQ(del(*admin, "/api/v1/animations/" + bobs).status, 204);
    expect_problem(get(*bob, "/api/v1/animations/" + bobs), 404, "deleted");
}

// Found while writing the request-body fuzz targets: an error message quoting bytes that are not
// UTF-8 (an id from the URL path, or one cut at 64 bytes inside a character) made the problem+json
// encoder throw, and the request was answered 400 "malformed JSON value: invalid UTF-8 byte"
// instead of its own status and message.
TEST(ServerProblems, MessagesQuotingBytesThatAreNotUtf8StillAnswerAProblem)
{
    TestServer s("utf8");
    auto admin = s.client();
    const Reply raw_byte = get(*admin, "/api/v1/clips/c%FF%FE");
    expect_problem(raw_byte, 404, "an id that is not UTF-8");
    EXPECT_NE(raw_byte.body.value("detail", "").find("no clip 'c"), std::string::npos) << raw_byte.raw;
    // 63 ASCII bytes then a 2-byte character: the 64-byte cut in the message splits the character.
    const std::string long_id = std::string(63, 'c') + "%C3%A9";
    expect_problem(get(*admin, "/api/v1/clips/" + long_id), 404, "an id cut inside a character");
    // The server still answers.
    EXPECT_EQ(get(*admin, "/api/v1/health").status, 200);
}

TEST(ServerStatic, FilesAndJsonAreSentAsTheyAreWhateverTheBrowserAcceptsAndRangesStillWork)
{
    const fs::path web = fs::temp_directory_path() / ("stsculpt_static_" + std::to_string(::getpid()));
    fs::create_directories(web);
    // Compressible text: httplib would compress it for a client that accepts br or gzip.
    std::string script;
    for (int i = 0; i < 20000; ++i) script += "export const value" + std::to_string(i) + " = " + std::to_string(i) + ";\n";
    {
        std::ofstream(web / "module.js", std::ios::binary) << script;
    }
    {
        TestServer s("static", 4, {}, [&](server::ServerConfig& c) { c.web_root = web; });
        auto client = s.client("");
        client->set_decompress(false);
        for (const char* accepted : {"br", "gzip, deflate, br", "identity"}) {
            const auto r = client->Get("/module.js", {{"Accept-Encoding", accepted}});
            ASSERT_TRUE(r) << accepted;
            EXPECT_EQ(r->status, 200) << accepted;
            EXPECT_FALSE(r->has_header("Content-Encoding")) << accepted << ": " << r->get_header_value("Content-Encoding");
            EXPECT_EQ(r->get_header_value("Content-Length"), std::to_string(script.size())) << accepted;
            EXPECT_EQ(r->get_header_value("Content-Type"), "text/javascript") << accepted;
            EXPECT_EQ(r->body, script) << accepted;
        }
        const auto part = client->Get("/module.js", {{"Range", "bytes=100-199"}});
        ASSERT_TRUE(part);
        EXPECT_EQ(part->status, 206);
        EXPECT_EQ(part->body, script.substr(100, 100));
        const auto head = client->Head("/module.js");
        ASSERT_TRUE(head);
        EXPECT_EQ(head->status, 200);
        EXPECT_EQ(head->get_header_value("Content-Length"), std::to_string(script.size()));
        EXPECT_EQ(client->Get("/missing.js")->status, 404);

        // JSON too: the feature list of a long sequence is large, and compressing it per request
        // cost more than it saved on loopback.
        auto admin = s.client();
        admin->set_decompress(false);
        const auto health = admin->Get("/api/v1/health", {{"Accept-Encoding", "gzip, deflate, br"}});
        ASSERT_TRUE(health);
        EXPECT_EQ(health->status, 200);
        EXPECT_FALSE(health->has_header("Content-Encoding"));
        EXPECT_EQ(health->get_header_value("Content-Type"), "application/json");
        EXPECT_EQ(nlohmann::json::parse(health->body)["status"], "ok");
    }
    fs::remove_all(web);
}
