// The server's memory budget (--memory-budget, service/memory_budget.h) and its report
// (GET /api/v1/memory): the shares, that each part stays within its cap while an edited
// animation is read frame by frame, and that frames evicted and made again are byte for byte
// what a server with room for everything answers.
#include "server_fixture.h"

#include "service/allocator_trimmer.h"
#include "service/memory_budget.h"

#include <limits>
#include <thread>

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

constexpr std::size_t mib = std::size_t{1} << 20;

/// Loads and detects splash-flip-32, copies its longest feature, pastes it twice (overlapping in
/// time) and cuts nothing; returns the animation id.
std::string edited_splash(httplib::Client& c)
{
    const Detected d = load_and_detect(c);
    const Reply clip = post(c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}});
    EXPECT_EQ(clip.status, 201) << clip.raw;
    for (const json& paste : {json{{"clip", clip.body["id"]}, {"position", {0.1, 0.0, 0.05}}, {"start_frame", 2}},
                              json{{"clip", clip.body["id"]}, {"position", {-0.1, 0.0, 0.1}}, {"start_frame", 9}}}) {
        const Reply r = post(c, "/api/v1/animations/" + d.id + "/pastes", paste);
        EXPECT_EQ(r.status, 201) << r.raw;
    }
    return d.id;
}

void expect_within(const json& part, const std::string& what)
{
    EXPECT_LE(part["bytes"].get<std::size_t>(), part["budget"].get<std::size_t>()) << what << ": " << part.dump();
}

} // namespace

TEST(ServerMemory, TheBudgetIsSharedAmongTheAnimationsAndTheFlagTakesByteSuffixes)
{
    server::ServerConfig c;
    c.memory_budget = 100 * mib;
    const server::MemoryShares one = server::memory_shares(c, 1), four = server::memory_shares(c, 4);
    EXPECT_EQ(one.input_frames, 40 * mib);
    EXPECT_EQ(one.detection_cache, 10 * mib);
    EXPECT_EQ(one.edited_frames, 15 * mib);
    EXPECT_EQ(one.prepared_targets, 15 * mib);
    EXPECT_EQ(one.encoded_frames, 10 * mib);
    EXPECT_EQ(one.clips, 5 * mib);
    EXPECT_EQ(four.clips, 5 * mib);  // server-wide
    EXPECT_EQ(four.input_frames, 40 * mib / 4);
    EXPECT_EQ(four.detection_cache, 10 * mib / 4);
    EXPECT_EQ(four.edited_frames, 15 * mib / 4);
    EXPECT_EQ(four.encoded_frames, 10 * mib);  // server-wide, not per animation
    EXPECT_EQ(server::memory_shares(c, 0).input_frames, one.input_frames);
    // The six shares leave a twentieth for what has no budget yet.
    EXPECT_LE(one.input_frames + one.detection_cache + one.edited_frames + one.prepared_targets + one.encoded_frames +
                  one.clips,
              95 * mib);

    server::ServerConfig parts;  // without the flag: each part as configured, per animation
    parts.frame_memory_budget = 7;
    parts.edited_frame_bytes = 8;
    parts.prepared_target_bytes = 9;
    parts.frame_cache_bytes = 10;
    parts.clip_memory_bytes = 11;
    const server::MemoryShares own = server::memory_shares(parts, 3);
    EXPECT_EQ(own.input_frames, 7u);
    EXPECT_EQ(own.edited_frames, 8u);
    EXPECT_EQ(own.prepared_targets, 9u);
    EXPECT_EQ(own.encoded_frames, 10u);
    EXPECT_EQ(own.clips, 11u);
    EXPECT_EQ(own.detection_cache, std::numeric_limits<std::size_t>::max()) << "no limit without the flag";

    const auto with = [](std::vector<std::string> flags) {
        flags.insert(flags.end(), {"--data-root", "/d", "--state-dir", "/s"});
        return server::parse_server_flags(flags).memory_budget;
    };
    EXPECT_EQ(with({}), 0u);
    EXPECT_EQ(with({"--memory-budget", "4G"}), std::size_t{4} << 30);
    for (const char* bad : {"0", "-1", "4X", ""}) EXPECT_THROW(with({"--memory-budget", bad}), UsageError) << bad;
    EXPECT_NE(server::server_usage().find("--memory-budget"), std::string::npos);
}

TEST(ServerMemory, SharesFollowWhatEachAnimationDemands)
{
    server::ServerConfig c;
    c.memory_budget = 1000;  // input frames 400, detection cache 100, edited frames 150
    // Demands 40 and 100 (50 and 125 with a quarter's headroom), one unknown, one of 1000: the
    // first is met (50 of 400); 350 is left for three, and 125 > 350 / 3, so those share it.
    const std::vector<std::size_t> demands{40, 0, 1000, 100};
    const std::vector<server::MemoryShares> s = server::memory_shares_by_demand(c, demands);
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s[0].input_frames, 50u);
    for (int i : {1, 2, 3}) EXPECT_EQ(s[i].input_frames, 116u) << i;  // 350 / 3
    EXPECT_EQ(s[0].detection_cache, 12u);  // 100 * 50 / 400
    EXPECT_EQ(s[0].edited_frames, 18u);  // 150 * 50 / 400
    EXPECT_EQ(s[2].detection_cache, 29u);  // 100 * 116.67 / 400
    EXPECT_EQ(s[0].encoded_frames, 100u) << "server-wide parts are not divided";
    EXPECT_EQ(s[0].clips, 50u);

    // All met: what they leave (400 - 50 - 100) is divided equally.
    const std::vector<std::size_t> small{40, 80};
    const std::vector<server::MemoryShares> met = server::memory_shares_by_demand(c, small);
    EXPECT_EQ(met[0].input_frames, 175u);
    EXPECT_EQ(met[1].input_frames, 225u);

    // Equal demands, or none known: equal shares, as memory_shares() gives.
    for (const std::vector<std::size_t>& same : {std::vector<std::size_t>{7, 7}, std::vector<std::size_t>{0, 0}})
        for (const server::MemoryShares& one : server::memory_shares_by_demand(c, same))
            EXPECT_EQ(one.input_frames, server::memory_shares(c, 2).input_frames);
    server::ServerConfig without;  // without --memory-budget: each part as configured
    EXPECT_EQ(server::memory_shares_by_demand(without, demands)[0].input_frames, without.frame_memory_budget);
}

TEST(ServerMemory, PartsStayWithinTheirCapsAndEvictedFramesComeBackByteForByte)
{
    constexpr std::size_t total = 12 * mib;
    TestServer small("memory_small", 8, {}, [](server::ServerConfig& c) { c.memory_budget = total; });
    TestServer roomy("memory_roomy");
    auto s = small.client();
    auto r = roomy.client();
    const std::string id = edited_splash(*s);
    const std::string reference = edited_splash(*r);
    ASSERT_FALSE(::testing::Test::HasFailure()) << "setup failed";

    const Reply first = get(*s, "/api/v1/memory");
    ASSERT_EQ(first.status, 200) << first.raw;
    EXPECT_EQ(first.body["budget"], total);
    EXPECT_GT(first.body["process_resident_bytes"].get<long long>(), 0);
    ASSERT_EQ(first.body["animations"].size(), 1u);
    const std::size_t input_share = std::size_t(double(total) * 0.40), detection_share = std::size_t(double(total) * 0.10);
    EXPECT_EQ(first.body["animations"][0]["input_frames"]["budget"], input_share);
    EXPECT_EQ(first.body["animations"][0]["detection_cache"]["budget"], detection_share);
    EXPECT_TRUE(get(*r, "/api/v1/memory").body["parts"]["detection_cache"]["budget"].is_null());
    EXPECT_EQ(first.body["parts"]["clips"]["count"], 1);

    // Every frame, edited and as input with the detection's attributes, twice: 30 frames of about
    // 0.5 MB do not fit in 4.8 MB of input frames or 1.8 MB of edited ones, nor their detection
    // pieces (about 0.5 MB each) in 1.2 MB, so the second pass makes evicted ones again.
    std::size_t most_input = 0, most_edited = 0, most_detection = 0;
    for (int pass = 0; pass < 2; ++pass)
        for (int t = 0; t < 30; ++t) {
            for (const char* query : {"format=ply", "format=ply&edited=0&attributes=curvature,region,feature"}) {
                const Reply a = get(*s, frame_path(id, t, query));
                const Reply b = get(*r, frame_path(reference, t, query));
                ASSERT_EQ(a.status, 200) << a.raw.substr(0, 200);
                ASSERT_EQ(b.status, 200);
                EXPECT_TRUE(a.raw == b.raw) << "frame " << t << ", pass " << pass << ", " << query
                                            << ": other bytes than with room for everything";
            }
            const Reply m = get(*s, "/api/v1/memory");
            ASSERT_EQ(m.status, 200);
            const std::string at = "frame " + std::to_string(t) + ", pass " + std::to_string(pass);
            for (const char* part : {"input_frames", "edited_frames", "prepared_targets", "detection_cache", "encoded_frames"})
                expect_within(m.body["parts"][part], at + ", " + part);
            most_detection = std::max(most_detection, m.body["parts"]["detection_cache"]["bytes"].get<std::size_t>());
            most_input = std::max(most_input, m.body["parts"]["input_frames"]["bytes"].get<std::size_t>());
            most_edited = std::max(most_edited, m.body["parts"]["edited_frames"]["bytes"].get<std::size_t>());
        }
    // The caps were reached (the frames did not all stay) and held something all along.
    EXPECT_GT(most_input, input_share / 2);
    EXPECT_GT(most_detection, detection_share / 2);
    EXPECT_GT(get(*r, "/api/v1/memory").body["parts"]["detection_cache"]["bytes"].get<std::size_t>(), 4 * detection_share)
        << "the roomy server keeps every frame's detection pieces";
    EXPECT_GT(most_edited, total * 15 / 100 / 2);
    EXPECT_GT(get(*r, "/api/v1/memory").body["parts"]["input_frames"]["bytes"].get<std::size_t>(), total / 2)
        << "the roomy server keeps more than the small one may";

    // A second animation halves each animation's shares at once.
    load_splash(*s, "second");
    const Reply two = get(*s, "/api/v1/memory");
    ASSERT_EQ(two.body["animations"].size(), 2u);
    for (const json& a : two.body["animations"]) {
        EXPECT_EQ(a["input_frames"]["budget"], input_share / 2) << a.dump();
        EXPECT_EQ(a["detection_cache"]["budget"], detection_share / 2) << a.dump();
        EXPECT_EQ(a["edited_frames"]["budget"], std::size_t(double(total) * 0.15 / 2)) << a.dump();
        for (const char* part : {"input_frames", "edited_frames", "prepared_targets"}) expect_within(a[part], part);
        if (a["id"] == id) {
            EXPECT_GT(a["detection_results"]["bytes"].get<std::size_t>(), 0u) << a.dump();
        }
    }

    // A small third animation gets what it demands and no more; the two splashes, which want more
    // than there is, share the rest.
    const Reply plane = post(*s, "/api/v1/animations",
                             json{{"name", "plane"}, {"procedural", {{"kind", "plane"}, {"resolution", 17}, {"frames", 4}}}});
    ASSERT_EQ(plane.status, 202) << plane.raw;
    ASSERT_EQ(wait_job(*s, plane.body["job"])["state"], "done");
    const Reply three = get(*s, "/api/v1/memory");
    ASSERT_EQ(three.body["animations"].size(), 3u);
    std::size_t splash_budgets = 0, plane_budget = 0, plane_bytes = 0;
    for (const json& a : three.body["animations"]) {
        const std::size_t budget = a["input_frames"]["budget"];
        if (a["id"] == plane.body["id"]) {
            plane_budget = budget;
            plane_bytes = a["input_frames"]["bytes"];
        } else {
            EXPECT_GT(budget, input_share / 3) << "more than an equal third";
            splash_budgets += budget;
        }
    }
    EXPECT_GT(plane_bytes, 0u);
    EXPECT_NEAR(double(plane_budget), 1.25 * double(plane_bytes), 1.0) << "its frames and a quarter's room";
    EXPECT_NEAR(double(splash_budgets), double(input_share - plane_budget), 2.0);

    // Only the admin reads it.
    const Reply user = post(*s, "/api/v1/users", json{{"name", "bob"}});
    ASSERT_EQ(user.status, 201);
    expect_problem(get(*small.client(user.body["token"]), "/api/v1/memory"), 403);
    expect_problem(get(*small.client(""), "/api/v1/memory"), 401);
}

TEST(ServerMemory, ClipsPastTheCapAreReleasedUnlessPastedAndComeBackByteForByte)
{
    // A cap of one byte: every clip that nothing holds is released as soon as another is used.
    TestServer small("clips_small", 8, {}, [](server::ServerConfig& c) { c.clip_memory_bytes = 1; });
    TestServer roomy("clips_roomy");
    auto s = small.client();
    auto r = roomy.client();
    const auto decoded = [](httplib::Client& c) {
        const Reply m = get(c, "/api/v1/memory");
        EXPECT_EQ(m.status, 200) << m.raw;
        return m.body["parts"]["clips"];
    };

    // Three clips of three features, made alike on both servers.
    std::string small_id, roomy_id;
    std::vector<std::string> small_clips, roomy_clips, files;
    std::vector<json> made;
    for (auto* side : {&s, &r}) {
        const Detected d = load_and_detect(**side);
        const Reply features = get(**side, "/api/v1/animations/" + d.id + "/features");
        ASSERT_GE(features.body.size(), 3u);
        (side == &s ? small_id : roomy_id) = d.id;
        for (int k = 0; k < 3; ++k) {
            const Reply clip = post(**side, "/api/v1/clips", json{{"animation", d.id}, {"features", {features.body[k]["id"]}}});
            ASSERT_EQ(clip.status, 201) << clip.raw;
            (side == &s ? small_clips : roomy_clips).push_back(clip.body["id"]);
            if (side != &s) continue;
            json without_id = clip.body;
            without_id.erase("id");
            made.push_back(without_id);
            const Reply file = get(**side, "/api/v1/clips/" + clip.body["id"].get<std::string>() + "/file");
            ASSERT_EQ(file.status, 200) << file.raw;
            files.push_back(file.raw);
        }
    }
    EXPECT_EQ(decoded(*s)["count"], 3);
    EXPECT_EQ(decoded(*s)["decoded"], 1) << "only the last one used stays";
    EXPECT_EQ(decoded(*s)["budget"], 1);
    EXPECT_EQ(decoded(*r)["decoded"], 3);
    const std::size_t roomy_bytes = decoded(*r)["bytes"];
    EXPECT_GT(roomy_bytes, 3 * 1000u) << "three clips' meshes and stamps";

    // Released clips are decoded again to what they were.
    for (int k = 0; k < 3; ++k) {
        const std::string path = "/api/v1/clips/" + small_clips[k];
        Reply clip = get(*s, path);
        ASSERT_EQ(clip.status, 200) << clip.raw;
        clip.body.erase("id");
        EXPECT_EQ(clip.body, made[k]) << "clip " << k;
        EXPECT_TRUE(get(*s, path + "/file").raw == files[k]) << "clip " << k;
        EXPECT_EQ(decoded(*s)["decoded"], 1);
    }

    // A pasted clip is held by the paste: it stays while others come and go, and the edited frames
    // equal the roomy server's.
    const json paste{{"position", {0.1, 0.0, 0.05}}, {"start_frame", 3}};
    json on_small = paste, on_roomy = paste;
    on_small["clip"] = small_clips[0];
    on_roomy["clip"] = roomy_clips[0];
    const Reply pasted = post(*s, "/api/v1/animations/" + small_id + "/pastes", on_small);
    ASSERT_EQ(pasted.status, 201) << pasted.raw;
    ASSERT_EQ(post(*r, "/api/v1/animations/" + roomy_id + "/pastes", on_roomy).status, 201);
    for (int k : {1, 2, 1}) {
        ASSERT_EQ(get(*s, "/api/v1/clips/" + small_clips[k]).status, 200);
        EXPECT_EQ(decoded(*s)["decoded"], 2) << "the pasted clip and the last one used";
    }
    for (int t = 0; t < 30; ++t) {
        const Reply a = get(*s, frame_path(small_id, t, "format=ply"));
        const Reply b = get(*r, frame_path(roomy_id, t, "format=ply"));
        ASSERT_EQ(a.status, 200) << a.raw.substr(0, 200);
        EXPECT_TRUE(a.raw == b.raw) << "frame " << t << ": other bytes than with every clip in memory";
    }

    // A deleted paste stays in the undo history, which still holds its clip.
    ASSERT_EQ(del(*s, "/api/v1/animations/" + small_id + "/pastes/" + pasted.body["id"].get<std::string>()).status, 200);
    ASSERT_EQ(get(*s, "/api/v1/clips/" + small_clips[2]).status, 200);
    EXPECT_EQ(decoded(*s)["decoded"], 2) << "the undo step's clip and the last one used";
    EXPECT_LE(decoded(*s)["bytes"].get<std::size_t>(), roomy_bytes);
}

TEST(ServerMemory, TheEventLogKeepsItsLastEventsAndAStreamBehindSkipsTheDroppedOnes)
{
    TestServer s("memory_events");
    auto c = s.client();
    const std::string id = edited_splash(*c);
    server::Services& services = s.app().services();
    const std::shared_ptr<server::Animation> a = services.animation({"admin", true}, id);
    std::size_t after = 0;  // a stream that has read nothing yet
    const std::size_t before = services.event_count(*a);
    const std::size_t changes = server::Animation::event_log_limit + 20;
    for (std::size_t i = 0; i < changes; ++i) {
        const Reply r = post(*c, "/api/v1/animations/" + id + (i % 2 ? "/redo" : "/undo"), std::string());
        ASSERT_EQ(r.status, 200) << r.raw;
    }
    EXPECT_EQ(services.event_count(*a), before + changes);
    const Reply m = get(*c, "/api/v1/memory");
    EXPECT_EQ(m.body["animations"][0]["events"], server::Animation::event_log_limit);

    const std::vector<json> events = services.wait_events(*a, after, std::chrono::milliseconds(0));
    ASSERT_EQ(events.size(), server::Animation::event_log_limit);
    EXPECT_EQ(after, before + changes);
    // The newest is the last change's, with the animation's revision now.
    EXPECT_EQ(events.back()["revision"], get(*c, "/api/v1/animations/" + id).body["revision"]);
    EXPECT_TRUE(services.wait_events(*a, after, std::chrono::milliseconds(0)).empty());
}

TEST(ServerMemory, TheTrimmerGivesMemoryBackOnlyWhenTheResidentSetPassesTheBudget)
{
    const long long resident = server::process_resident_bytes();
    ASSERT_GT(resident, 0);
    server::AllocatorTrimmer over(std::size_t(resident) / 2, 10), under(std::size_t(resident) * 64, 10);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
    EXPECT_GE(over.trims(), 1u);
    // Over a budget it cannot reach, it trims and then waits for the resident set to grow by a
    // sixteenth of the budget again: not at each of the 30 checks.
    EXPECT_LE(over.trims(), 3u);
#endif
    EXPECT_EQ(under.trims(), 0u);
}
