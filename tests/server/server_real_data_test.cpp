// The whole path on the real data, through HTTP only: a server whose data root is ../shared/data
// loads splash-flip-64 and ocean-tessendorf, detects on the splash, picks the highest vertex of
// frame 10, copies its feature, pastes it three times onto the 20 m ocean (different positions,
// scales 5-10, one rotated, different start frames), reads an edited ocean frame as PLY and as
// Draco and compares them, checks that the frame changed near the pastes and nowhere else,
// exports a zip, and shares the clip through the library from one user to another.
#include "server_fixture.h"

#include <optional>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "api/draco_frame.h"
#include "point_grid.h"
#include "stsculpt/io/mesh_io.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

/// Starts loading `source`; returns (animation id, job id).
std::pair<std::string, std::string> start_load(httplib::Client& c, const std::string& name, const std::string& source)
{
    const Reply r = post(c, "/api/v1/animations", json{{"name", name}, {"source", source}});
    EXPECT_EQ(r.status, 202) << r.raw;
    return {r.body.value("id", ""), r.body.value("job", "")};
}

float horizontal_distance(const Vec3f& a, const Vec3f& b) { return std::hypot(a.x - b.x, a.y - b.y); }

} // namespace

TEST(ServerRealData, SplashFeaturePastedThriceOnTheOceanThroughHttp)
{
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    TestServer s("real", 8, shared_data());  // reads ../shared/data itself, nothing copied
    auto c = s.client();

    // Load both sequences (two jobs running side by side), poll them.
    const auto [splash, splash_job] = start_load(*c, "splash", "splash-flip-64");
    const auto [ocean, ocean_job] = start_load(*c, "ocean", "ocean-tessendorf");
    ASSERT_EQ(wait_job(*c, splash_job, 120).value("state", ""), "done");
    ASSERT_EQ(wait_job(*c, ocean_job, 120).value("state", ""), "done");
    const Reply splash_info = get(*c, "/api/v1/animations/" + splash);
    const Reply ocean_info = get(*c, "/api/v1/animations/" + ocean);
    ASSERT_EQ(splash_info.status, 200);
    ASSERT_EQ(ocean_info.status, 200);
    EXPECT_EQ(splash_info.body["frames"], 48);
    EXPECT_EQ(ocean_info.body["frames"], 48);
    EXPECT_EQ(ocean_info.body["frame_info"][0]["vertices"], 21025);
    std::cerr << "load: " << elapsed() << " s\n";

    // Detect on the splash (defaults).
    const std::string sbase = "/api/v1/animations/" + splash;
    const Reply det = put(*c, sbase + "/detection", json::object());
    ASSERT_TRUE(det.status == 200 || det.status == 202) << det.raw;
    if (det.status == 202) {
        ASSERT_EQ(wait_job(*c, det.body["job"], 120).value("state", ""), "done");
    }
    const Reply features = get(*c, sbase + "/features");
    ASSERT_EQ(features.status, 200);
    ASSERT_FALSE(features.body.empty());
    std::cerr << "detect: " << elapsed() << " s, " << features.body.size() << " features\n";

    // The highest vertex of frame 10, from the frame read as PLY through the API.
    const int pick_frame = 10;
    const Reply f10 = get(*c, frame_path(splash, pick_frame, "edited=0&attributes=feature"), {{"Accept", "application/ply"}});
    ASSERT_EQ(f10.status, 200);
    const TriangleMesh m10 = parse_ply(f10.raw);
    EXPECT_EQ(m10.vertex_count(), splash_info.body["frame_info"][pick_frame]["vertices"].get<std::size_t>());
    std::uint32_t top = 0;
    for (std::uint32_t v = 1; v < m10.vertex_count(); ++v)
        if (m10.positions[v].z > m10.positions[top].z) top = v;
    Reply pick = post(*c, sbase + "/pick", json{{"frame", pick_frame}, {"vertex", top}});
    ASSERT_EQ(pick.status, 200) << pick.raw;
    EXPECT_EQ(pick.body["vertex"], top);
    const VertexAttribute* fattr = m10.find_attribute("feature");
    ASSERT_NE(fattr, nullptr);
    if (pick.body["feature"].is_null()) {
        // The very top may be a droplet left out of every feature: take the highest vertex that is in one.
        std::optional<std::uint32_t> best;
        for (std::uint32_t v = 0; v < m10.vertex_count(); ++v)
            if (fattr->values[v] >= 0 && (!best || m10.positions[v].z > m10.positions[*best].z)) best = v;
        ASSERT_TRUE(best.has_value()) << "no feature at frame " << pick_frame;
        std::cerr << "highest vertex " << top << " (z " << m10.positions[top].z << ") is in no feature; using " << *best
                  << " (z " << m10.positions[*best].z << ")\n";
        top = *best;
        pick = post(*c, sbase + "/pick", json{{"frame", pick_frame}, {"vertex", top}});
        ASSERT_EQ(pick.status, 200) << pick.raw;
    }
    ASSERT_FALSE(pick.body["feature"].is_null()) << pick.raw;
    const std::uint32_t feature = pick.body["feature"];
    // The frame route's feature attribute is the feature's "index" in the features list (noise
    // is listed on request: a click may pick it).
    const Reply feature_list = get(*c, sbase + "/features?include_noise=1");
    ASSERT_EQ(feature_list.status, 200);
    std::optional<std::size_t> index;
    for (std::size_t i = 0; i < feature_list.body.size(); ++i)
        if (feature_list.body[i]["id"] == feature) index = feature_list.body[i]["index"].get<std::size_t>();
    ASSERT_TRUE(index.has_value());
    EXPECT_EQ(fattr->values[top], static_cast<float>(*index));
    EXPECT_LE(pick.body["start"].get<int>(), pick_frame);
    EXPECT_GE(pick.body["end"].get<int>(), pick_frame);

    // Copy it into a clip.
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", splash}, {"features", {feature}}, {"mode", "copy"}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const std::string cid = clip.body["id"];
    const int clip_frames = clip.body["frames"];
    ASSERT_GE(clip_frames, 1);
    const Vec3f anchor{clip.body["anchor"][0], clip.body["anchor"][1], clip.body["anchor"][2]};
    const Vec3f bmin{clip.body["bbox"]["min"][0], clip.body["bbox"]["min"][1], clip.body["bbox"]["min"][2]};
    const Vec3f bmax{clip.body["bbox"]["max"][0], clip.body["bbox"]["max"][1], clip.body["bbox"]["max"][2]};
    float reach = 0;  // farthest the clip gets from its anchor (before scaling)
    for (int k = 0; k < 8; ++k)
        reach = std::max(reach, norm(Vec3f{k & 1 ? bmax.x : bmin.x, k & 2 ? bmax.y : bmin.y, k & 4 ? bmax.z : bmin.z} - anchor));
    std::cerr << "clip " << cid << ": " << clip_frames << " frames from " << clip.body["start"] << ", reach " << reach
              << ", representations " << clip.body["representations"].dump() << "\n";

    // Paste three times on the ocean: different positions, scales 5-10, one rotated, staggered starts,
    // all three present at frame t. The feature's first clip frames are whole meshes (clearly visible
    // on the 0.14 m ocean grid); its later differential frames move only a handful of ocean
    // vertices, so t shows clip frames 4, 2 and 0.
    ASSERT_GE(clip.body["representations"]["mesh"].get<int>(), 5) << clip.raw;
    const std::string obase = "/api/v1/animations/" + ocean;
    const int stagger = std::min(2, (clip_frames - 1) / 2);
    const int t = 20;
    struct Paste {
        Vec3f position;
        float scale;
        bool rotated;
        int start;
    };
    const std::vector<Paste> pastes{{{-5.0f, -4.5f, 0.0f}, 5.0f, false, t - 2 * stagger},
                                    {{5.0f, -3.0f, 0.0f}, 7.5f, true, t - stagger},
                                    {{0.5f, 5.0f, 0.0f}, 10.0f, false, t}};
    std::uint64_t last_revision = 0;
    for (const Paste& p : pastes) {
        json body{{"clip", cid},
                  {"position", {p.position.x, p.position.y, p.position.z}},
                  {"scale", {p.scale, p.scale, p.scale}},
                  {"start_frame", p.start}};
        if (p.rotated) body["rotation"] = {0.9238795, 0, 0, 0.3826834};  // 45 degrees about z
        const Reply r = post(*c, obase + "/pastes", body);
        ASSERT_EQ(r.status, 201) << r.raw;
        EXPECT_GT(r.body["revision"].get<std::uint64_t>(), last_revision);
        last_revision = r.body["revision"];
    }
    const Reply listed = get(*c, obase + "/pastes");
    ASSERT_EQ(listed.body.size(), 3u);
    EXPECT_NEAR(listed.body[1]["scale"][0].get<double>(), 7.5, 1e-6);
    EXPECT_EQ(listed.body[2]["start_frame"], t);

    // The edited frame as PLY and as Draco: the same faces over positions within quantisation.
    const httplib::Headers ply_accept{{"Accept", "application/ply"}};
    const Reply edited_ply = get(*c, frame_path(ocean, t), ply_accept);
    ASSERT_EQ(edited_ply.status, 200);
    EXPECT_EQ(edited_ply.content_type, "application/ply");
    const Reply input_ply = get(*c, frame_path(ocean, t, "edited=0"), ply_accept);
    ASSERT_EQ(input_ply.status, 200);
    const TriangleMesh edited = parse_ply(edited_ply.raw);
    const TriangleMesh input = parse_ply(input_ply.raw);
    EXPECT_EQ(input.vertex_count(), 21025u);
    const Reply draco = get(*c, frame_path(ocean, t), {{"Accept", "application/vnd.google.draco"}});
    ASSERT_EQ(draco.status, 200);
    EXPECT_EQ(draco.content_type, "application/vnd.google.draco");
    const auto* db = reinterpret_cast<const std::byte*>(draco.raw.data());
    const TriangleMesh dm = api::decode_draco_frame(std::vector<std::byte>(db, db + draco.raw.size()),
                                                    draco.headers.count("X-Attributes") ? draco.headers.find("X-Attributes")->second : "");
    EXPECT_EQ(dm.face_count(), edited.face_count());
    const BoundingBox box = edited.bounding_box();
    const float extent = std::max({box.max.x - box.min.x, box.max.y - box.min.y, box.max.z - box.min.z});
    const float step = extent / float((1 << 14) - 1);
    {
        const PointGrid grid(edited.positions, 4 * step);
        float worst = 0;
        for (const Vec3f& q : dm.positions) worst = std::max(worst, grid.nearest(q));
        EXPECT_LE(worst, 1.5f * step) << "a Draco vertex is not within quantisation of a PLY vertex";
        std::cerr << "draco " << draco.raw.size() << " bytes vs ply " << edited_ply.raw.size() << ", worst " << worst
                  << " (step " << step << ")\n";
    }
    EXPECT_GT(edited.vertex_count() + edited.face_count(), 0u);

    // Changed near each paste, unchanged far from all of them.
    const float moved = 1e-4f;
    auto near_radius = [&](const Paste& p) { return p.scale * reach + 1.0f; };
    auto near_some_paste = [&](const Vec3f& q, float margin) {
        for (const Paste& p : pastes)
            if (horizontal_distance(q, p.position) <= near_radius(p) + margin) return true;
        return false;
    };
    const PointGrid input_grid(input.positions, 0.25f);
    const PointGrid edited_grid(edited.positions, 0.25f);
    std::vector<std::size_t> changed_near(pastes.size(), 0);
    std::size_t changed_far = 0, unchanged = 0;
    for (const Vec3f& q : edited.positions) {
        if (input_grid.nearest(q) <= moved) {
            ++unchanged;
            continue;
        }
        if (!near_some_paste(q, 0.0f)) ++changed_far;
        for (std::size_t i = 0; i < pastes.size(); ++i)
            if (horizontal_distance(q, pastes[i].position) <= near_radius(pastes[i])) ++changed_near[i];
    }
    std::size_t lost_far = 0;  // input vertices far from every paste that the edited frame lacks
    for (const Vec3f& q : input.positions)
        if (!near_some_paste(q, 0.5f) && edited_grid.nearest(q) > moved) ++lost_far;
    for (std::size_t i = 0; i < pastes.size(); ++i)
        EXPECT_GT(changed_near[i], 20u) << "paste " << i << " does not show at frame " << t;
    EXPECT_EQ(changed_far, 0u);
    EXPECT_EQ(lost_far, 0u);
    EXPECT_GT(unchanged, input.vertex_count() / 2);
    std::cerr << "frame " << t << ": " << edited.vertex_count() << " vertices (input " << input.vertex_count()
              << "), changed near pastes " << changed_near[0] << "/" << changed_near[1] << "/" << changed_near[2] << "\n";
    // An unedited frame before every paste is the input.
    EXPECT_TRUE(get(*c, frame_path(ocean, 0), ply_accept).raw == get(*c, frame_path(ocean, 0, "edited=0"), ply_accept).raw);

    // Export the edited frames t-1..t+1 as a job; the zip has three entries.
    const Reply ex = post(*c, obase + "/export", json{{"format", "ply"}, {"frames", {t - 1, t + 1}}, {"edited", true}});
    ASSERT_EQ(ex.status, 202) << ex.raw;
    const json ejob = wait_job(*c, ex.body["job"], 120);
    ASSERT_EQ(ejob.value("state", ""), "done") << ejob.dump();
    const Reply zip = get(*c, "/api/v1/jobs/" + ex.body["job"].get<std::string>() + "/result");
    ASSERT_EQ(zip.status, 200);
    EXPECT_EQ(zip.content_type, "application/zip");
    ASSERT_GT(zip.raw.size(), 22u);
    EXPECT_EQ(zip.raw.substr(0, 4), std::string("PK\x03\x04", 4));
    const std::string eocd = zip.raw.substr(zip.raw.size() - 22);
    ASSERT_EQ(eocd.substr(0, 4), std::string("PK\x05\x06", 4));
    EXPECT_EQ(static_cast<unsigned char>(eocd[10]) | static_cast<unsigned char>(eocd[11]) << 8, 3);
    EXPECT_NE(zip.raw.find("frame_00" + std::to_string(t) + ".ply"), std::string::npos);
    // The exported edited frame t is the bytes the frame route gives.
    EXPECT_NE(zip.raw.find(edited_ply.raw), std::string::npos);

    // The library: the admin (user A) shares the clip, bob (user B) takes it; a private item is 403 to bob.
    const Reply bob_user = post(*c, "/api/v1/users", json{{"name", "bob"}});
    ASSERT_EQ(bob_user.status, 201) << bob_user.raw;
    auto bob = s.client(bob_user.body["token"]);
    const Reply shared = post(*c, "/api/v1/library", json{{"clip", cid}, {"name", "splash crown 64"}, {"tags", {"splash"}},
                                                          {"visibility", "shared"}});
    ASSERT_EQ(shared.status, 201) << shared.raw;
    const std::string sid = shared.body["id"];
    const Reply bob_clip = post(*bob, "/api/v1/library/" + sid + "/clip", std::string());
    ASSERT_EQ(bob_clip.status, 201) << bob_clip.raw;
    EXPECT_EQ(bob_clip.body["frames"], clip_frames);
    EXPECT_NE(bob_clip.body["id"], cid);
    const Reply bob_view = get(*bob, "/api/v1/clips/" + bob_clip.body["id"].get<std::string>());
    EXPECT_EQ(bob_view.status, 200) << bob_view.raw;
    const Reply priv = post(*c, "/api/v1/library", json{{"clip", cid}, {"name", "mine"}, {"visibility", "private"}});
    ASSERT_EQ(priv.status, 201) << priv.raw;
    const std::string pid = priv.body["id"];
    expect_problem(get(*bob, "/api/v1/library/" + pid), 403, "bob reads a private item");
    expect_problem(post(*bob, "/api/v1/library/" + pid + "/clip", std::string()), 403, "bob takes a private item");
    EXPECT_EQ(get(*c, "/api/v1/library/" + pid).status, 200);

    const double total = elapsed();
    std::cerr << "total: " << total << " s\n";
    EXPECT_LT(total, 60.0) << "the real-data flow should stay well under a minute";
}
