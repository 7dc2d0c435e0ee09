// The whole editing path through HTTP only, on ../shared/data/splash-flip-32: load, detect,
// pick, copy, paste twice, read the edited frame as PLY and as Draco and compare them, undo,
// ETag/304, SSE, export, the library, a cut; then 16 readers against a writer.
#include "server_fixture.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "api/draco_frame.h"
#include "api/project_json.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/sequence/sequence.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/representation/feature_file.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

/// Copies the detected feature into a clip (default mode); returns the clip's JSON, {} on failure.
json copy_detected(httplib::Client& c, const Detected& d)
{
    const Reply clip = post(c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}});
    EXPECT_EQ(clip.status, 201) << clip.raw;
    return clip.status == 201 ? clip.body : json::object();
}

/// Largest distance from a Draco vertex to its nearest PLY vertex, over a sample.
float draco_to_ply_distance(const TriangleMesh& draco, const TriangleMesh& ply)
{
    float worst = 0;
    const std::size_t step = std::max<std::size_t>(1, draco.vertex_count() / 400);
    for (std::size_t i = 0; i < draco.vertex_count(); i += step) {
        float best = INFINITY;
        for (const Vec3f& q : ply.positions) best = std::min(best, sqrnorm(q - draco.positions[i]));
        worst = std::max(worst, std::sqrt(best));
    }
    return worst;
}

/// Reads an SSE stream until `want` events named `name` arrived (or `timeout`); returns their data.
std::vector<json> read_events(int port, const std::string& path, const std::string& name, std::size_t want,
                              std::atomic<bool>& connected, double timeout_s = 20)
{
    std::vector<json> out;
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(static_cast<time_t>(timeout_s), 0);
    std::string buffer;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    c.Get(path.c_str(), {{"Authorization", std::string("Bearer ") + admin_token}}, [&](const char* data, std::size_t n) {
        buffer.append(data, n);
        if (buffer.find("\n\n") != std::string::npos) connected = true;
        for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos;) {
            const std::string event = buffer.substr(0, end);
            buffer.erase(0, end + 2);
            if (event.find("event: " + name + "\n") == std::string::npos) continue;
            const auto d = event.find("data: ");
            out.push_back(json::parse(event.substr(d + 6)));
        }
        return out.size() < want && std::chrono::steady_clock::now() < deadline;
    });
    return out;
}

} // namespace

TEST(ServerFlow, LoadDetectPickCopyPasteUndoEtagSseExportLibraryCut)
{
    TestServer s("flow");
    auto c = s.client();
    const auto t0 = std::chrono::steady_clock::now();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    std::cerr << "load + detect: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";

    // Detection parameters in force; bad ones are 400 and change nothing.
    const Reply params = get(*c, base + "/detection");
    EXPECT_EQ(params.status, 200);
    EXPECT_EQ(params.body["beta"], 10);
    // The colour-map range is the percentiles of the curvature the frames serve, over all frames.
    {
        std::vector<std::vector<float>> curvature;
        for (int t = 0; t < get(*c, base).body["frames"].get<int>(); ++t) {
            const Reply ply = get(*c, frame_path(d.id, t, "edited=0&attributes=curvature"), {{"Accept", "application/ply"}});
            ASSERT_EQ(ply.status, 200);
            const TriangleMesh m = parse_ply(ply.raw);
            ASSERT_NE(m.find_attribute("curvature"), nullptr);
            curvature.push_back(m.find_attribute("curvature")->values);
        }
        const CurvatureColorRange want = curvature_color_range(std::span<const std::vector<float>>(curvature));
        const json& range = params.body["color_range"];
        ASSERT_TRUE(range.is_object()) << params.raw;
        EXPECT_EQ(range["signed"], json({want.signed_values.low, want.signed_values.high}));
        EXPECT_EQ(range["magnitude"], json({want.magnitude.low, want.magnitude.high}));
        EXPECT_EQ(range["samples"], want.sample_count);
        EXPECT_LT(want.signed_values.low, 0.0f);
        EXPECT_GT(want.signed_values.high, params.body["gamma"].get<float>()) << "the splash has features above gamma";
    }
    const std::uint64_t rev0 = get(*c, base).body["revision"];
    expect_problem(put(*c, base + "/detection", json{{"beta", "ten"}}), 400, "wrong type");
    expect_problem(put(*c, base + "/detection", json{{"gamma", 1}, {"typo", 1}}), 400, "unknown field");
    expect_problem(put(*c, base + "/detection", json{{"lambda", 3}}), 400, "lambda out of range");

    // Pick by vertex and by a ray through that vertex.
    const Reply pick = post(*c, base + "/pick", json{{"frame", d.frame}, {"vertex", d.vertex}});
    ASSERT_EQ(pick.status, 200) << pick.raw;
    EXPECT_EQ(pick.body["feature"], d.feature);
    expect_problem(post(*c, base + "/pick", json{{"frame", 30}, {"vertex", 0}}), 404, "frame out of range");
    expect_problem(post(*c, base + "/pick", json{{"frame", 0}, {"vertex", 100000000}}), 400, "vertex out of range");
    expect_problem(post(*c, base + "/pick", json{{"frame", 0}}), 400, "neither vertex nor ray");
    expect_problem(post(*c, base + "/pick", json{{"frame", 0}, {"ray", {{"origin", {0, 0, 5}}, {"direction", {0, 0, 0}}}}}),
                   400, "zero ray");
    const Reply ray = post(*c, base + "/pick", json{{"frame", 0}, {"ray", {{"origin", {0, 0, 50}}, {"direction", {0, 0, -1}}}}});
    EXPECT_EQ(ray.status, 200) << ray.raw;

    // The domain's boundary (the tank's meniscus) is left out of the list and of pick unless asked
    // for; the list is in salience order, and noise is folded the same way.
    {
        const Reply offered = get(*c, base + "/features");
        const Reply everything = get(*c, base + "/features?include_boundary=1&include_noise=1");
        ASSERT_EQ(everything.status, 200) << everything.raw;
        EXPECT_LT(offered.body.size(), everything.body.size());
        for (const json& f : offered.body) {
            EXPECT_FALSE(f["boundary"].get<bool>()) << f["id"];
            EXPECT_FALSE(f["noise"].get<bool>()) << f["id"];
        }
        for (std::size_t i = 1; i < everything.body.size(); ++i) EXPECT_LT(everything.body[i - 1]["rank"], everything.body[i]["rank"]);
        const auto wall = std::ranges::find_if(everything.body, [](const json& f) { return f["boundary"].get<bool>(); });
        ASSERT_NE(wall, everything.body.end()) << "the demo's meniscus is a boundary feature";
        EXPECT_EQ((*wall)["label"], "boundary");
        const Reply ply = get(*c, frame_path(d.id, 0, "edited=0&attributes=feature"), {{"Accept", "application/ply"}});
        const TriangleMesh m = parse_ply(ply.raw);
        const VertexAttribute* attribute = m.find_attribute("feature");
        ASSERT_NE(attribute, nullptr);
        const auto v = std::ranges::find(attribute->values, (*wall)["index"].get<float>());
        ASSERT_NE(v, attribute->values.end());
        const json at = {{"frame", 0}, {"vertex", v - attribute->values.begin()}};
        const Reply hidden = post(*c, base + "/pick", at);
        EXPECT_TRUE(hidden.body["feature"].is_null()) << hidden.raw;
        EXPECT_EQ(hidden.body["hidden"]["feature"], (*wall)["id"]);
        json with = at;
        with["include_boundary"] = true;
        EXPECT_EQ(post(*c, base + "/pick", with).body["feature"], (*wall)["id"]);
        expect_problem(get(*c, base + "/features?include_boundary=yes"), 400, "include_boundary");
    }

    // Paint: a stroke bumps the revision; a bad one is 400.
    expect_problem(post(*c, base + "/paint", json{{"frame", 0}, {"vertices", {-1}}}), 400, "negative vertex");
    expect_problem(post(*c, base + "/paint", json{{"frame", 0}, {"vertices", {0}}, {"mode", "xor"}}), 400, "bad mode");
    EXPECT_EQ(get(*c, base).body["revision"], rev0);
    const Reply paint = post(*c, base + "/paint", json{{"frame", 1}, {"vertices", {0, 1, 2}}, {"mode", "remove"}});
    ASSERT_EQ(paint.status, 200) << paint.raw;
    EXPECT_EQ(paint.body["revision"], rev0 + 1);

    // Copy.
    expect_problem(post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", json::array()}}), 400, "no features");
    expect_problem(post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {2147483647}}}), 404, "unknown feature");
    expect_problem(post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "move"}}), 400,
                   "bad mode");
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "copy"}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const std::string cid = clip.body["id"];
    EXPECT_EQ(get(*c, "/api/v1/clips/" + cid).body["id"], cid);
    expect_problem(get(*c, "/api/v1/clips/cnope"), 404, "unknown clip");
    const Reply file = get(*c, "/api/v1/clips/" + cid + "/file");
    ASSERT_EQ(file.status, 200);
    EXPECT_EQ(file.raw.substr(0, 7), "STSCLIP");
    const Reply imported = post(*c, "/api/v1/clips/import", file.raw, "application/octet-stream");
    ASSERT_EQ(imported.status, 201) << imported.raw;
    EXPECT_EQ(imported.body["frames"], clip.body["frames"]);
    std::string corrupt = file.raw;
    corrupt[corrupt.size() / 2] ^= 0x5a;
    expect_problem(post(*c, "/api/v1/clips/import", corrupt, "application/octet-stream"), 400, "corrupt clip");
    expect_problem(post(*c, "/api/v1/clips/import", std::string("hello"), "application/octet-stream"), 400, "random bytes");
    const Reply thumb = get(*c, "/api/v1/clips/" + cid + "/thumbnail.png");
    EXPECT_EQ(thumb.status, 200);
    EXPECT_EQ(thumb.raw.substr(1, 3), "PNG");
    const int differential = clip.body["representations"]["differential"];
    // The first stamp with images: a differential frame of a part without a triangle of its own
    // is an empty stamp (no stamp_error, no image).
    std::optional<int> stamped;
    int k = 0;
    for (const json& f : clip.body["features"])
        for (const json& fr : f["frames"])
            if (fr["kind"] == "differential") {
                if (!stamped && !fr["stamp_error"].is_null()) stamped = k;
                ++k;
            }
    EXPECT_EQ(k, differential);
    if (stamped) {
        const std::string at = "/api/v1/clips/" + cid + "/stamps/" + std::to_string(*stamped);
        const Reply exr = get(*c, at + "/displacement.exr");
        EXPECT_EQ(exr.status, 200);
        EXPECT_EQ(static_cast<unsigned char>(exr.raw[0]), 0x76u);  // OpenEXR magic 76 2f 31 01
        EXPECT_EQ(get(*c, at + "/normal.exr").status, 200);
    }
    expect_problem(get(*c, "/api/v1/clips/" + cid + "/stamps/" + std::to_string(differential) + "/normal.exr"), 404,
                   "stamp beyond the last");
    expect_problem(get(*c, "/api/v1/clips/" + cid + "/stamps/x/normal.exr"), 400, "stamp not a number");

    // Paste twice with different transforms; the frame is read as PLY before, between and after.
    const int t = clip.body["start"].get<int>() + 1;
    const httplib::Headers ply_accept{{"Accept", "application/ply"}};
    const std::string input_ply = get(*c, frame_path(d.id, t), ply_accept).raw;
    expect_problem(post(*c, base + "/pastes", json{{"clip", cid}, {"scale", {0, 1, 1}}}), 400, "zero scale");
    expect_problem(post(*c, base + "/pastes", json{{"clip", cid}, {"time_scale", -1}}), 400, "negative time scale");
    expect_problem(post(*c, base + "/pastes", json{{"clip", cid}, {"position", {1, 2}}}), 400, "short position");
    expect_problem(post(*c, base + "/pastes", json{{"clip", "cnope"}}), 404, "unknown clip");
    expect_problem(post(*c, base + "/pastes", json{{"position", {0, 0, 0}}}), 400, "no clip");
    const std::uint64_t before_pastes = get(*c, base).body["revision"];
    EXPECT_EQ(before_pastes, rev0 + 1) << "malformed requests changed the revision";

    std::atomic<bool> connected{false};
    std::vector<json> sse;
    std::thread listener([&] { sse = read_events(s.port(), base + "/events", "revision", 2, connected); });
    // The stream's first event (hello) arrives once the server holds the stream.
    while (!connected) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const Vec3f anchor{clip.body["anchor"][0], clip.body["anchor"][1], clip.body["anchor"][2]};
    const Reply p1 = post(*c, base + "/pastes",
                          json{{"clip", cid}, {"position", {anchor.x + 0.3f, anchor.y, anchor.z}}, {"start_frame", t - 1}});
    ASSERT_EQ(p1.status, 201) << p1.raw;
    const std::string one_ply = get(*c, frame_path(d.id, t), ply_accept).raw;
    const Reply p2 = post(*c, base + "/pastes",
                          json{{"clip", cid},
                               {"position", {anchor.x, anchor.y, anchor.z}},
                               {"rotation", {0.7071068, 0, 0, 0.7071068}},
                               {"scale", 0.8},
                               {"start_frame", t - 1}});
    ASSERT_EQ(p2.status, 201) << p2.raw;
    EXPECT_GT(p2.body["revision"].get<std::uint64_t>(), p1.body["revision"].get<std::uint64_t>());
    EXPECT_NE(p1.body["id"], p2.body["id"]);
    listener.join();
    ASSERT_EQ(sse.size(), 2u);
    EXPECT_EQ(sse[0]["revision"], p1.body["revision"]);
    EXPECT_EQ(sse[1]["revision"], p2.body["revision"]);
    EXPECT_TRUE(std::find(sse[1]["frames"].begin(), sse[1]["frames"].end(), json(t)) != sse[1]["frames"].end());

    const Reply two = get(*c, frame_path(d.id, t), ply_accept);
    ASSERT_EQ(two.status, 200);
    EXPECT_EQ(two.content_type, "application/ply");
    EXPECT_TRUE(two.raw != one_ply) << "the second paste did not change frame " << t;
    EXPECT_TRUE(one_ply != input_ply) << "the first paste did not change frame " << t;
    const TriangleMesh ply = parse_ply(two.raw);
    const Reply draco = get(*c, frame_path(d.id, t));
    ASSERT_EQ(draco.status, 200);
    EXPECT_EQ(draco.content_type, "application/vnd.google.draco");
    const TriangleMesh dm = api::decode_draco_frame(std::vector<std::byte>(reinterpret_cast<const std::byte*>(draco.raw.data()),
                                                                           reinterpret_cast<const std::byte*>(draco.raw.data()) + draco.raw.size()),
                                                    draco.headers.count("X-Attributes") ? draco.headers.find("X-Attributes")->second : "");
    EXPECT_EQ(dm.face_count(), ply.face_count());
    const BoundingBox box = ply.bounding_box();
    const float extent = std::max({box.max.x - box.min.x, box.max.y - box.min.y, box.max.z - box.min.z});
    EXPECT_LE(draco_to_ply_distance(dm, ply), extent / float((1 << 14) - 1) * 1.5f);

    // Pastes listed, patched; history; undo restores the previous bytes, redo the later ones.
    const Reply pastes = get(*c, base + "/pastes");
    ASSERT_EQ(pastes.body.size(), 2u);
    EXPECT_NEAR(pastes.body[1]["scale"][0].get<double>(), 0.8, 1e-6);
    EXPECT_EQ(pastes.body[0]["clip"], cid);
    expect_problem(patch(*c, base + "/pastes/pnope", json{{"fade_in", 1}}), 404, "unknown paste");
    expect_problem(patch(*c, base + "/pastes/" + p2.body["id"].get<std::string>(), json{{"fade_in", -1}}), 400, "negative fade");
    const Reply patched = patch(*c, base + "/pastes/" + p2.body["id"].get<std::string>(), json{{"fade_in", 2}});
    ASSERT_EQ(patched.status, 200) << patched.raw;
    const Reply hist = get(*c, base + "/history");
    EXPECT_EQ(hist.body["entries"].size(), 3u);
    ASSERT_EQ(post(*c, base + "/undo", std::string()).status, 200);  // the patch
    EXPECT_TRUE(get(*c, frame_path(d.id, t), ply_accept).raw == two.raw);
    ASSERT_EQ(post(*c, base + "/undo", std::string()).status, 200);  // the second paste
    EXPECT_TRUE(get(*c, frame_path(d.id, t), ply_accept).raw == one_ply);
    ASSERT_EQ(post(*c, base + "/redo", std::string()).status, 200);
    EXPECT_TRUE(get(*c, frame_path(d.id, t), ply_accept).raw == two.raw);
    EXPECT_TRUE(get(*c, frame_path(d.id, t, "edited=0"), ply_accept).raw == input_ply);

    // ETag and 304; a new revision gives a new ETag.
    const Reply e1 = get(*c, frame_path(d.id, t));
    const std::string etag = e1.headers.find("ETag")->second;
    EXPECT_EQ(etag_revision(etag), get(*c, base).body["revision"].get<std::uint64_t>());
    const auto not_modified = c->Get(frame_path(d.id, t).c_str(), {{"If-None-Match", etag}});
    ASSERT_TRUE(not_modified);
    EXPECT_EQ(not_modified->status, 304);
    EXPECT_TRUE(not_modified->body.empty());
    ASSERT_EQ(post(*c, base + "/redo", std::string()).status, 200);  // the patch again
    const auto modified = c->Get(frame_path(d.id, t).c_str(), {{"If-None-Match", etag}});
    EXPECT_EQ(modified->status, 200);
    EXPECT_NE(modified->get_header_value("ETag"), etag);
    expect_problem(post(*c, base + "/redo", std::string()), 409, "nothing to redo");

    // Attributes on an edited frame whose vertex count is the input's.
    const Reply attrs = get(*c, frame_path(d.id, t, "edited=0&attributes=curvature,region,feature"));
    EXPECT_EQ(attrs.status, 200);
    EXPECT_NE(attrs.headers.find("X-Attributes")->second.find("curvature"), std::string::npos);

    // Export as a job, watched over SSE; the result is a zip with one entry per frame.
    expect_problem(post(*c, base + "/export", json{{"format", "stl"}}), 400, "format without writer");
    expect_problem(post(*c, base + "/export", json{{"format", "ply"}, {"frames", {5, 2}}}), 400, "reversed range");
    expect_problem(post(*c, base + "/export", json{{"format", "ply"}, {"frames", {0, 30}}}), 400, "range out of frames");
    const Reply ex = post(*c, base + "/export", json{{"format", "obj"}, {"frames", {t - 1, t + 1}}, {"edited", true}});
    ASSERT_EQ(ex.status, 202) << ex.raw;
    const std::string job = ex.body["job"];
    std::atomic<bool> job_connected{false};
    const std::vector<json> ends = read_events(s.port(), "/api/v1/jobs/" + job + "/events", "end", 1, job_connected);
    ASSERT_EQ(ends.size(), 1u);
    EXPECT_EQ(ends[0]["state"], "done");
    const Reply zip = get(*c, "/api/v1/jobs/" + job + "/result");
    ASSERT_EQ(zip.status, 200);
    EXPECT_EQ(zip.content_type, "application/zip");
    ASSERT_GT(zip.raw.size(), 22u);
    EXPECT_EQ(zip.raw.substr(0, 4), std::string("PK\x03\x04", 4));
    const std::string eocd = zip.raw.substr(zip.raw.size() - 22);
    EXPECT_EQ(eocd.substr(0, 4), std::string("PK\x05\x06", 4));
    EXPECT_EQ(static_cast<unsigned char>(eocd[10]), 3u);  // entries
    EXPECT_NE(zip.raw.find("frame_" + std::string(4 - std::to_string(t).size(), '0') + std::to_string(t) + ".obj"),
              std::string::npos);
    expect_problem(get(*c, "/api/v1/jobs/jnope"), 404, "unknown job");

    // The library: add, list, search, share, thumbnail, make a clip, delete.
    const std::string bob_token = post(*c, "/api/v1/users", json{{"name", "bob"}}).body["token"];
    auto bob = s.client(bob_token);
    expect_problem(get(*bob, base), 403, "bob reads the admin's animation");
    expect_problem(get(*bob, "/api/v1/clips/" + cid), 403, "bob reads the admin's clip");
    expect_problem(get(*bob, "/api/v1/jobs/" + job), 403, "bob reads the admin's job");
    expect_problem(post(*c, "/api/v1/library", json{{"clip", cid}, {"visibility", "public"}}), 400, "bad visibility");
    const Reply item = post(*c, "/api/v1/library", json{{"clip", cid}, {"name", "crown splash"}, {"tags", {"splash"}}});
    ASSERT_EQ(item.status, 201) << item.raw;
    const std::string iid = item.body["id"];
    EXPECT_EQ(get(*c, "/api/v1/library?q=crown").body.size(), 1u);
    EXPECT_EQ(get(*c, "/api/v1/library?tag=wave").body.size(), 0u);
    expect_problem(get(*bob, "/api/v1/library/" + iid), 403, "bob reads a private item");
    EXPECT_EQ(get(*bob, "/api/v1/library").body.size(), 0u);
    const Reply shared = post(*c, "/api/v1/library", json{{"clip", cid}, {"name", "shared splash"}, {"visibility", "shared"}});
    ASSERT_EQ(shared.status, 201);
    const std::string sid = shared.body["id"];
    EXPECT_EQ(get(*bob, "/api/v1/library/" + sid).status, 200);
    EXPECT_EQ(get(*bob, "/api/v1/library/" + sid + "/thumbnail.png").raw.substr(1, 3), "PNG");
    const Reply bob_clip = post(*bob, "/api/v1/library/" + sid + "/clip", std::string());
    ASSERT_EQ(bob_clip.status, 201) << bob_clip.raw;
    EXPECT_EQ(bob_clip.body["frames"], clip.body["frames"]);
    // Tags and visibility change after saving: the owner only, a bad field changes nothing.
    const Reply retagged = patch(*c, "/api/v1/library/" + iid, json{{"tags", {"crown", "e2e"}}, {"visibility", "shared"}});
    ASSERT_EQ(retagged.status, 200) << retagged.raw;
    EXPECT_EQ(retagged.body["tags"], json({"crown", "e2e"}));
    EXPECT_EQ(retagged.body["name"], "crown splash");
    EXPECT_EQ(get(*bob, "/api/v1/library/" + iid).body["visibility"], "shared");
    EXPECT_EQ(get(*bob, "/api/v1/library?tag=e2e").body.size(), 1u);
    expect_problem(patch(*bob, "/api/v1/library/" + iid, json{{"name", "mine now"}}), 403, "bob renames the admin's item");
    expect_problem(patch(*c, "/api/v1/library/" + iid, json{{"name", "renamed"}, {"visibility", "public"}}), 400, "bad visibility");
    expect_problem(patch(*c, "/api/v1/library/" + iid, json{{"name", "renamed"}, {"tags", {""}}}), 400, "empty tag");
    expect_problem(patch(*c, "/api/v1/library/" + iid, json{{"owner", "bob"}}), 400, "unknown field");
    expect_problem(patch(*c, "/api/v1/library/" + iid, json::object()), 400, "nothing to change");
    expect_problem(patch(*c, "/api/v1/library/lnope", json{{"name", "x"}}), 404, "unknown item");
    const Reply unchanged = get(*c, "/api/v1/library/" + iid);
    EXPECT_EQ(unchanged.body["name"], "crown splash");
    EXPECT_EQ(unchanged.body["tags"], json({"crown", "e2e"}));
    EXPECT_EQ(patch(*c, "/api/v1/library/" + iid, json{{"visibility", "private"}}).body["visibility"], "private");
    expect_problem(get(*bob, "/api/v1/library/" + iid), 403, "private again");
    expect_problem(del(*bob, "/api/v1/library/" + sid), 403, "bob deletes the admin's item");
    EXPECT_EQ(del(*c, "/api/v1/library/" + iid).status, 204);
    expect_problem(get(*c, "/api/v1/library/" + iid), 404, "deleted item");

    // A cut: the features leave the edited frames; the attributes describe the cut frame's own vertices.
    const Reply cut = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "cut"}});
    ASSERT_EQ(cut.status, 201) << cut.raw;
    EXPECT_TRUE(cut.body.contains("revision"));
    const Reply cut_frame = get(*c, frame_path(d.id, d.frame), ply_accept);
    const Reply input_frame = get(*c, frame_path(d.id, d.frame, "edited=0"), ply_accept);
    const std::size_t cut_vertices = parse_ply(cut_frame.raw).vertex_count();
    const std::size_t input_vertices = parse_ply(input_frame.raw).vertex_count();
    EXPECT_TRUE(cut_frame.raw != input_frame.raw);
    const Reply cut_attrs = get(*c, frame_path(d.id, d.frame, "attributes=region"), ply_accept);
    ASSERT_EQ(cut_attrs.status, 200) << cut_attrs.raw.substr(0, 300) << " (cut " << cut_vertices << " of " << input_vertices << " vertices)";
    const TriangleMesh cut_mesh = parse_ply(cut_attrs.raw);
    EXPECT_EQ(cut_mesh.vertex_count(), cut_vertices);
    ASSERT_NE(cut_mesh.find_attribute("region"), nullptr);
    EXPECT_EQ(cut_mesh.find_attribute("region")->values.size(), cut_vertices);
}

TEST(ServerConcurrency, ReadersSeeConsistentRevisionsWhileAWriterPastesAndUndoes)
{
    // cpp-httplib serves a keep-alive connection on one worker until it closes: 18 connections
    // (16 readers, the writer, this test) need more workers than that, as a deployment would
    // size --threads for its clients; with fewer, the last ones queue until a reader's
    // connection ends and can time out.
    TestServer s("conc", 24);
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const json clip = copy_detected(*c, d);
    ASSERT_TRUE(clip.contains("id"));
    const std::string cid = clip["id"];
    const int t = clip["start"].get<int>() + 1;

    // The revisions that exist, and the bytes of frame t at each, recorded by the writer itself
    // (it reads the frame after each of its changes, alone in its lock order: the truth).
    std::mutex m;
    std::set<std::uint64_t> revisions{get(*c, base).body["revision"].get<std::uint64_t>()};
    std::atomic<bool> done{false};
    std::map<std::uint64_t, std::string> seen;  // revision -> bytes, as the readers got them
    std::atomic<int> answers{0}, inconsistent{0}, unknown_revision{0}, failures{0};

    // The writer waits for the readers to answer a few times between its changes, so the readers
    // overlap every revision however the scheduler runs the threads (a loaded CI machine can
    // otherwise let the writer finish before most readers have started).
    const auto wait_for_answers = [&](int at_least) {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (answers < at_least && std::chrono::steady_clock::now() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
    };
    std::thread writer([&] {
        auto w = s.client();
        for (int i = 0; i < 6; ++i) {
            wait_for_answers(8 * i + 4);
            const Reply p = post(*w, base + "/pastes",
                                 json{{"clip", cid}, {"start_frame", t - 1}, {"position", {0.1 * i, 0.0, 0.0}}});
            if (p.status != 201) ++failures;
            {
                std::lock_guard lock(m);
                revisions.insert(p.body.value("revision", std::uint64_t{0}));
            }
            wait_for_answers(8 * i + 8);
            const Reply u = post(*w, base + "/undo", std::string());
            if (u.status != 200) ++failures;
            std::lock_guard lock(m);
            revisions.insert(u.body.value("revision", std::uint64_t{0}));
        }
        done = true;
    });
    std::vector<std::thread> readers;
    for (int r = 0; r < 16; ++r)
        readers.emplace_back([&, r] {
            auto rc = s.client();
            const std::string query = r % 2 ? "" : "format=ply";
            while (!done) {
                const auto res = rc->Get(frame_path(d.id, t, query).c_str());
                if (!res || res->status != 200) {
                    ++failures;
                    continue;
                }
                ++answers;
                const std::uint64_t rev = etag_revision(res->get_header_value("ETag"));
                if (std::to_string(rev) != res->get_header_value("X-Revision")) ++inconsistent;
                if (r % 2) continue;  // Draco: checked for its revision only
                std::lock_guard lock(m);
                const auto [it, inserted] = seen.emplace(rev, res->body);
                if (!inserted && it->second != res->body) ++inconsistent;
            }
        });
    writer.join();
    for (auto& th : readers) th.join();
    EXPECT_EQ(failures, 0);
    EXPECT_GE(answers, 48);  // the writer waited for them
    EXPECT_EQ(inconsistent, 0);
    for (const auto& [rev, bytes] : seen) EXPECT_TRUE(revisions.count(rev)) << "revision " << rev << " never existed";
    // Bytes match revision: every revision after an undo shows the input frame (no paste left);
    // every revision after a paste shows that paste. Check the undo ones against the input bytes.
    const std::string input = get(*c, frame_path(d.id, t, "edited=0"), {{"Accept", "application/ply"}}).raw;
    const std::uint64_t last = get(*c, base).body["revision"];
    EXPECT_TRUE(get(*c, frame_path(d.id, t), {{"Accept", "application/ply"}}).raw == input);
    if (seen.count(last)) {
        EXPECT_TRUE(seen[last] == input);
    }
    std::cerr << answers << " frame answers over " << revisions.size() << " revisions, " << seen.size()
              << " revisions seen as PLY\n";

    // Malformed requests never change the revision.
    const std::uint64_t before = get(*c, base).body["revision"];
    for (const std::string& body : {std::string("{"), std::string("[]"), std::string("{\"clip\":5}"),
                                    std::string("{\"clip\":\"" + cid + "\",\"rotation\":[0,0,0,0]}"),
                                    std::string("{\"clip\":\"" + cid + "\",\"trajectory\":{\"x\":[1,2,3]}}")})
        EXPECT_EQ(post(*c, base + "/pastes", body).status, 400) << body;
    EXPECT_EQ(post(*c, base + "/paint", std::string("{\"frame\":99,\"vertices\":[1]}")).status, 404);
    EXPECT_EQ(put(*c, base + "/detection", json{{"morphology", "close"}}).status, 400);
    EXPECT_NE(patch(*c, base + "/pastes/p1", json{{"scale", "big"}}).status, 200);
    EXPECT_EQ(get(*c, base).body["revision"], before);
}

// The paste routes take and return keyframed parameters ("keys", proto/openapi.yaml PasteKeys):
// a position curve moves the pasted feature where it is keyed away from the constant position.
TEST(ServerPastes, KeyframedPositionIsAcceptedListedAndMovesTheKeyedFrames)
{
    TestServer s("keys");
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const json clip = copy_detected(*c, d);
    ASSERT_TRUE(clip.contains("id"));
    const std::string cid = clip["id"];
    ASSERT_GE(clip["frames"].get<int>(), 2);
    const int t0 = clip["start"].get<int>();  // clip time 0 under the default start_frame
    const int t1 = t0 + 1;                       // clip time 1
    const json anchor = clip["anchor"];
    const json moved = {anchor[0].get<double>() + 2.0, anchor[1], anchor[2]};
    const json keys = {{"position", {{"interpolation", "linear"}, {"keys", {{0, anchor}, {1, moved}}}}}};

    expect_problem(post(*c, base + "/pastes", json{{"clip", cid}, {"keys", {{"position", {{"keys", {{0, {1, 2}}}}}}}}}), 400,
                   "short key value");
    expect_problem(post(*c, base + "/pastes", json{{"clip", cid}, {"keys", {{"speed", {{"keys", json::array()}}}}}}), 400,
                   "unknown curve");
    const Reply p = post(*c, base + "/pastes", json{{"clip", cid}, {"keys", keys}});
    ASSERT_EQ(p.status, 201) << p.raw;
    const std::string pid = p.body["id"];

    const Reply listed = get(*c, base + "/pastes");
    ASSERT_EQ(listed.status, 200);
    ASSERT_EQ(listed.body.size(), 1u);
    ASSERT_TRUE(listed.body[0].contains("keys")) << listed.raw;
    const json& position_keys = listed.body[0]["keys"]["position"];
    EXPECT_EQ(position_keys["interpolation"], "linear");
    ASSERT_EQ(position_keys["keys"].size(), 2u);
    EXPECT_EQ(position_keys["keys"][1][0].get<double>(), 1.0);
    EXPECT_NEAR(position_keys["keys"][1][1][0].get<double>(), moved[0].get<double>(), 1e-5);
    EXPECT_FALSE(listed.body[0]["keys"].contains("rotation")) << "curves without keys are not listed";

    const httplib::Headers ply{{"Accept", "application/ply"}};
    const std::string keyed_t0 = get(*c, frame_path(d.id, t0), ply).raw;
    const std::string keyed_t1 = get(*c, frame_path(d.id, t1), ply).raw;
    EXPECT_TRUE(keyed_t1 != keyed_t0);

    // The same paste without the curve: at clip time 0 the key equals the constant position (the
    // anchor), at clip time 1 the key moved the feature 2 units away.
    const Reply cleared = patch(*c, base + "/pastes/" + pid, json{{"keys", {{"position", {{"keys", json::array()}}}}}});
    ASSERT_EQ(cleared.status, 200) << cleared.raw;
    EXPECT_FALSE(get(*c, base + "/pastes").body[0].contains("keys"));
    EXPECT_TRUE(get(*c, frame_path(d.id, t0), ply).raw == keyed_t0) << "the key at clip time 0 is the constant position";
    EXPECT_TRUE(get(*c, frame_path(d.id, t1), ply).raw != keyed_t1) << "the key at clip time 1 did not move frame " << t1;

    // A PATCH of other fields keeps the keys.
    ASSERT_EQ(patch(*c, base + "/pastes/" + pid, json{{"keys", keys}}).status, 200);
    ASSERT_EQ(patch(*c, base + "/pastes/" + pid, json{{"fade_out", 1}}).status, 200);
    const Reply after = get(*c, base + "/pastes");
    EXPECT_EQ(after.body[0]["keys"]["position"]["keys"].size(), 2u);
    EXPECT_EQ(after.body[0]["fade_out"].get<double>(), 1.0);
}

TEST(ServerProject, TheEditStackExportsAsAProjectFileThatRendersTheSameFrames)
{
    TestServer s("project");
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const json clip = copy_detected(*c, d);
    ASSERT_TRUE(clip.contains("id"));
    const std::string cid = clip["id"];
    const json anchor = clip["anchor"];
    const Reply paste = post(*c, base + "/pastes",
                             json{{"clip", cid}, {"position", {anchor[0].get<double>() + 0.1, anchor[1], anchor[2]}}, {"time_scale", 0.5}});
    ASSERT_EQ(paste.status, 201) << paste.raw;

    const Reply project = get(*c, base + "/project");
    ASSERT_EQ(project.status, 200) << project.raw;
    const json& j = project.body;
    EXPECT_EQ(j["format"], "stsculpt-project");
    EXPECT_EQ(j["target"]["sequence"], "splash-flip-32");
    ASSERT_EQ(j["clips"].size(), 1u);
    EXPECT_EQ(j["clips"][0]["file"], cid + ".stsclip");
    ASSERT_EQ(j["edits"].size(), 1u);
    EXPECT_EQ(j["edits"][0]["type"], "paste");
    EXPECT_EQ(j["edits"][0]["time_scale"].get<double>(), 0.5);

    // Saved beside the data with its clip downloaded from the clip file route, it reads back (the
    // checksum matches those bytes) and evaluates to the frames the server serves.
    const fs::path dir = s.root() / "data";
    const Reply bytes = get(*c, "/api/v1/clips/" + cid + "/file");
    ASSERT_EQ(bytes.status, 200);
    std::ofstream(dir / (cid + ".stsclip"), std::ios::binary) << bytes.raw;
    const api::Project reread = api::parse_project(j, dir / "project.json");
    ASSERT_EQ(reread.edits.size(), 1u);
    FrameStore store(list_sequence(reread.target.string()));
    ASSERT_EQ(store.frame_count(), reread.frames);
    EditModel model(store);
    model.add(reread.edits[0]);
    const std::size_t t = std::size_t(clip["start"].get<int>()) + 1;
    const Reply served = get(*c, frame_path(d.id, int(t)), {{"Accept", "application/ply"}});
    ASSERT_EQ(served.status, 200);
    const fs::path ply = s.root() / "served.ply";
    std::ofstream(ply, std::ios::binary) << served.raw;
    const TriangleMesh from_server = read_mesh(ply);
    const TriangleMesh& from_project = *model.frame(t);
    EXPECT_EQ(from_server.positions, from_project.positions);
    EXPECT_EQ(from_server.triangles, from_project.triangles);
    EXPECT_NE(from_project.positions, store.frame(t)->mesh->positions) << "the paste shows at frame " << t;

    expect_problem(get(*c, "/api/v1/animations/nope/project"), 404, "");
}
