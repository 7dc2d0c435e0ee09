// Level-of-detail frames (GET .../frames/{t}?lod=N): the budget holds, the proxy's vertices are
// full-resolution vertices with their exact attributes (on an input frame and on a pasted one), X-Lod says what was sent, proxies are
// cached and revalidated like any frame, a pick through a proxy vertex resolves to the
// full-resolution vertex there, and bad budgets are a 400.
#include "server_fixture.h"

#include <map>
#include <sstream>

#include "api/draco_frame.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

struct LodHeader {
    std::size_t triangles = 0, source_triangles = 0;
    double distance = -1;
};

LodHeader parse_lod(const std::string& header)
{
    LodHeader h;
    std::stringstream in(header);
    for (std::string field; std::getline(in, field, ';');) {
        const auto eq = field.find('=');
        if (eq == std::string::npos) continue;
        std::string key = field.substr(0, eq);
        key.erase(0, key.find_first_not_of(' '));
        const std::string value = field.substr(eq + 1);
        if (key == "triangles") h.triangles = std::stoul(value);
        else if (key == "source-triangles") h.source_triangles = std::stoul(value);
        else if (key == "distance") h.distance = std::stod(value);
    }
    return h;
}

struct PositionKey {
    float x, y, z;
    bool operator<(const PositionKey& o) const { return std::tie(x, y, z) < std::tie(o.x, o.y, o.z); }
};

/// Frame t of animation `id` whole and as proxies of two budgets, as PLY with every attribute:
/// each proxy within its budget, its X-Lod right, every proxy vertex a vertex of the whole frame
/// with that vertex's exact curvature, region and feature. Returns the whole frame's reply.
Reply expect_proxies_of_frame_vertices(httplib::Client& c, const std::string& id, int t)
{
    const std::string attrs = "attributes=curvature,region,feature&format=ply";
    const Reply full = get(c, frame_path(id, t, attrs));
    EXPECT_EQ(full.status, 200);
    EXPECT_FALSE(full.headers.count("X-Lod")) << "a full-resolution frame has no X-Lod";
    const TriangleMesh frame = parse_ply(full.raw);
    std::map<PositionKey, std::uint32_t> vertex_at;
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v) {
        const Vec3f& p = frame.positions[v];
        vertex_at.emplace(PositionKey{p.x, p.y, p.z}, v);
    }
    for (const std::size_t budget : {frame.face_count() / 3, std::size_t{1500}}) {
        SCOPED_TRACE(budget);
        const Reply r = get(c, frame_path(id, t, attrs + "&lod=" + std::to_string(budget)));
        EXPECT_EQ(r.status, 200) << r.raw.substr(0, 200);
        if (!r.headers.count("X-Lod")) {
            ADD_FAILURE() << "no X-Lod on a proxy";
            continue;
        }
        const LodHeader lod = parse_lod(r.headers.find("X-Lod")->second);
        const TriangleMesh proxy = parse_ply(r.raw);
        EXPECT_LE(proxy.face_count(), budget);
        EXPECT_GE(proxy.face_count(), budget / 2);
        EXPECT_EQ(lod.triangles, proxy.face_count());
        EXPECT_EQ(lod.source_triangles, frame.face_count());
        EXPECT_GT(lod.distance, 0);
        EXPECT_LT(lod.distance, 0.05 * frame.bounding_box().diagonal());
        EXPECT_NE(r.headers.find("ETag")->second, full.headers.find("ETag")->second);
        for (const char* name : {"curvature", "region", "feature"}) {
            const VertexAttribute* mine = proxy.find_attribute(name);
            const VertexAttribute* theirs = frame.find_attribute(name);
            if (!mine || !theirs) {
                ADD_FAILURE() << name << " missing";
                continue;
            }
            std::size_t foreign = 0, differing = 0;
            for (std::size_t i = 0; i < proxy.vertex_count(); ++i) {
                const Vec3f& p = proxy.positions[i];
                const auto at = vertex_at.find({p.x, p.y, p.z});
                if (at == vertex_at.end()) ++foreign;
                else if (mine->values[i] != theirs->values[at->second]) ++differing;
            }
            EXPECT_EQ(foreign, 0u) << "proxy vertices that are no vertex of the frame";
            EXPECT_EQ(differing, 0u) << name << " differs from the frame vertex's";
        }
    }
    return full;
}

} // namespace

TEST(ServerLod, AProxyKeepsTheBudgetAndFullResolutionVerticesWithTheirAttributes)
{
    TestServer s("lod");
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const std::string& id = d.id;
    const int t = 20;
    const Reply full = expect_proxies_of_frame_vertices(*c, id, t);

    // An edited frame's attributes are computed on its own vertices, then carried to the proxy.
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", id}, {"features", {d.feature}}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const Reply paste = post(*c, "/api/v1/animations/" + id + "/pastes",
                             json{{"clip", clip.body["id"]}, {"position", {0.1, 0.0, 0.05}}, {"start_frame", t - 1}});
    ASSERT_EQ(paste.status, 201) << paste.raw;
    const Reply edited = expect_proxies_of_frame_vertices(*c, id, t);
    EXPECT_FALSE(edited.raw == full.raw) << "the paste did not change frame " << t;

    // A budget the frame is within sends it whole: the same bytes, no X-Lod.
    const std::string attrs = "attributes=curvature,region,feature&format=ply";
    const TriangleMesh frame = parse_ply(edited.raw);    const Reply whole = get(*c, frame_path(id, t, attrs + "&lod=" + std::to_string(frame.face_count())));
    ASSERT_EQ(whole.status, 200);
    EXPECT_FALSE(whole.headers.count("X-Lod"));
    EXPECT_TRUE(whole.raw == edited.raw);

    // Draco proxies are cached and revalidated under their own ETag.
    const Reply draco = get(*c, frame_path(id, t, "lod=2000"));
    ASSERT_EQ(draco.status, 200);
    const std::string etag = draco.headers.find("ETag")->second;
    EXPECT_NE(etag.find("lod2000"), std::string::npos) << etag;
    const auto* begin = reinterpret_cast<const std::byte*>(draco.raw.data());
    const TriangleMesh decoded = api::decode_draco_frame(std::vector<std::byte>(begin, begin + draco.raw.size()), "");
    EXPECT_LE(decoded.face_count(), 2000u);
    EXPECT_GE(decoded.face_count(), 1000u);
    EXPECT_EQ(get(*c, frame_path(id, t, "lod=2000"), {{"If-None-Match", etag}}).status, 304);
    const Reply again = get(*c, frame_path(id, t, "lod=2000"));
    EXPECT_TRUE(again.raw == draco.raw);

    for (const char* bad : {"0", "-3", "abc", "", "1e3", "12345678901"})
        expect_problem(get(*c, frame_path(id, t, std::string("lod=") + bad)), 400, bad);
}

TEST(ServerLod, APickThroughAProxyVertexResolvesToTheFullResolutionVertexThere)
{
    TestServer s("lod_pick");
    auto c = s.client();
    const std::string id = load_and_detect(*c).id;
    const int t = 20;
    const TriangleMesh frame = parse_ply(get(*c, frame_path(id, t, "format=ply&edited=0")).raw);
    const TriangleMesh proxy = parse_ply(get(*c, frame_path(id, t, "format=ply&edited=0&lod=1000")).raw);
    ASSERT_LE(proxy.face_count(), 1000u);
    // The proxy's highest vertex, seen from straight above (z is up in these caches): nothing of
    // either mesh lies above it, so the ray through it meets the full-resolution surface there.
    std::size_t top = 0;
    for (std::size_t i = 0; i < proxy.vertex_count(); ++i)
        if (proxy.positions[i].z > proxy.positions[top].z) top = i;
    const Vec3f p = proxy.positions[top];
    const Reply pick = post(*c, "/api/v1/animations/" + id + "/pick",
                            json{{"frame", t}, {"ray", {{"origin", {p.x, p.y, p.z + 1.0f}}, {"direction", {0, 0, -1}}}}});
    ASSERT_EQ(pick.status, 200) << pick.raw;
    ASSERT_TRUE(pick.body["vertex"].is_number()) << pick.raw;
    const std::uint32_t v = pick.body["vertex"];
    ASSERT_LT(v, frame.vertex_count());
    EXPECT_TRUE(frame.positions[v] == p) << "picked vertex " << v << " is not the proxy vertex's full-resolution vertex";
}
