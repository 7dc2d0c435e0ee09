// GET .../frames/{t}?edited=1&attributes=... on frames that pastes changed, through HTTP on a real
// server (splash-flip-32, the fixture's copy of ../shared/data): the attributes describe the edited
// frame's own vertices (curvature and region computed on it, feature labels kept only where the
// geometry is unchanged), frames no paste touches answer exactly what the detection gives, and
// bad requests answer as before.
#include "server_fixture.h"

#include <algorithm>
#include <cmath>

#include "point_grid.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/topology.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

const httplib::Headers ply_accept{{"Accept", "application/ply"}};

const VertexAttribute& attribute(const TriangleMesh& m, const std::string& name)
{
    const VertexAttribute* a = m.find_attribute(name);
    if (!a) throw std::runtime_error("the response has no attribute '" + name + "'");
    return *a;
}

/// L(M): the diagonal of the animation's bounding box (over every input frame), as GET .../{id} gives it.
float characteristic_length(httplib::Client& c, const std::string& id)
{
    const json box = get(c, "/api/v1/animations/" + id).body["bbox"];
    const Vec3f lo{box["min"][0], box["min"][1], box["min"][2]}, hi{box["max"][0], box["max"][1], box["max"][2]};
    return distance(lo, hi);
}

/// Checks the attributes of an edited frame against what they mean, computed here from the
/// returned geometry with the defaults the detection ran with (no paint on these frames).
void expect_attributes_of_edited_frame(const TriangleMesh& edited, const TriangleMesh& input, float l, int t)
{
    const std::size_t n = edited.vertex_count();
    const VertexAttribute& curvature = attribute(edited, "curvature");
    const VertexAttribute& region = attribute(edited, "region");
    const VertexAttribute& feature = attribute(edited, "feature");
    ASSERT_EQ(curvature.values.size(), n) << "frame " << t;
    ASSERT_EQ(region.values.size(), n) << "frame " << t;
    ASSERT_EQ(feature.values.size(), n) << "frame " << t;

    const DetectionParameters defaults;
    const VertexAdjacency adjacency = vertex_adjacency(edited);
    const std::vector<float> direct =
        diffuse_curvature(vertex_curvature(edited, {.length_scale = l}), adjacency, {.iterations = defaults.beta, .lambda = defaults.lambda});
    float largest = 0;
    for (float v : direct) largest = std::max(largest, std::fabs(v));
    for (std::size_t v = 0; v < n; ++v) ASSERT_NEAR(curvature.values[v], direct[v], 1e-5f * largest) << "frame " << t << " vertex " << v;
    const VertexMask direct_region = detection_region(direct, edited, adjacency, defaults);
    std::size_t region_differs = 0;
    for (std::size_t v = 0; v < n; ++v) region_differs += (region.values[v] == 1.0f) != (direct_region[v] == 1);
    // Values within float rounding of gamma may fall either way: none did on this data.
    EXPECT_EQ(region_differs, 0u) << "frame " << t;

    // Feature labels: an edited vertex within 1e-5 L(M) of an input vertex has that vertex's label
    // (the nearest one's; equally near ones may differ only in label), every other vertex -1.
    const VertexAttribute& input_feature = attribute(input, "feature");
    const float tolerance = 1e-5f * l;
    const PointGrid grid(input.positions, tolerance);
    std::size_t kept = 0, fresh = 0;
    for (std::size_t v = 0; v < n; ++v) {
        const std::vector<std::uint32_t> near = grid.within(edited.positions[v], tolerance);
        if (near.empty()) {
            ASSERT_EQ(feature.values[v], -1.0f) << "frame " << t << " vertex " << v << " is new";
            ++fresh;
            continue;
        }
        float nearest = INFINITY;
        for (std::uint32_t i : near) nearest = std::min(nearest, distance(input.positions[i], edited.positions[v]));
        bool matches = false;
        for (std::uint32_t i : near)
            matches |= distance(input.positions[i], edited.positions[v]) == nearest && input_feature.values[i] == feature.values[v];
        ASSERT_TRUE(matches) << "frame " << t << " vertex " << v << " has label " << feature.values[v];
        kept += feature.values[v] >= 0;
    }
    EXPECT_GT(fresh, 0u) << "frame " << t << ": the pasted vertices are new";
    EXPECT_GT(kept, 0u) << "frame " << t << ": the input's own feature is still there, untouched";
}

} // namespace

TEST(ServerEditedAttributes, PastedFramesGetAttributesOfTheirOwnVerticesAndUntouchedFramesStayAsDetected)
{
    TestServer s("edattr");
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const std::string base = "/api/v1/animations/" + d.id;
    const std::size_t frames = get(*c, base).body["frame_info"].size();
    const float l = characteristic_length(*c, d.id);

    // Relative meshes: their paste changes the vertex count.
    const Reply clip =
        post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "copy"}, {"representation", "relative"}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    EXPECT_EQ(clip.body["representation"], "relative");
    const json& kinds = clip.body["representations"];
    ASSERT_GT(kinds["relative_mesh"].get<int>(), 0) << kinds.dump();
    const int start = clip.body["start"];
    const int clip_frames = clip.body["frames"];
    const Vec3f anchor{clip.body["anchor"][0], clip.body["anchor"][1], clip.body["anchor"][2]};
    // Beside the feature, two frames later than it came from, so that the first frames stay as they are.
    const int paste_start = start + 2;
    const Reply paste = post(*c, base + "/pastes",
                             json{{"clip", clip.body["id"]}, {"position", {anchor.x + 0.3f, anchor.y, anchor.z}}, {"start_frame", paste_start}});
    ASSERT_EQ(paste.status, 201) << paste.raw;
    const std::string all = "attributes=curvature,region,feature";

    // Every frame the paste shows in: 200 with attributes of the edited frame's length.
    int changed_count = 0, moved_only = 0;
    for (int t = paste_start; t < paste_start + clip_frames && t < int(frames); ++t) {
        const TriangleMesh input = parse_ply(get(*c, frame_path(d.id, t, "edited=0&" + all), ply_accept).raw);
        const Reply r = get(*c, frame_path(d.id, t, "edited=1&" + all), ply_accept);
        ASSERT_EQ(r.status, 200) << "frame " << t << ": " << r.raw.substr(0, 300);
        const TriangleMesh edited = parse_ply(r.raw);
        if (edited.positions == input.positions && edited.triangles == input.triangles) continue;
        ++(edited.vertex_count() != input.vertex_count() ? changed_count : moved_only);
        expect_attributes_of_edited_frame(edited, input, l, t);
        if (HasFatalFailure()) return;
    }
    std::cerr << "pasted frames checked: " << changed_count << " with another vertex count, " << moved_only
              << " with the same count (differential)\n";
    EXPECT_GT(changed_count, 0) << "no pasted frame changed the vertex count";

    // Draco too: the header names the three, and a repeated request is the cached answer.
    const int t = paste_start;
    const Reply draco = get(*c, frame_path(d.id, t, all));
    ASSERT_EQ(draco.status, 200) << draco.raw.substr(0, 300);
    // Region and feature indices are integers: exact, as uint8 and int16 (-1 outside every feature).
    // Curvature as levels of the detection's colour range (attribute_payload_test checks them).
    const std::string header = draco.headers.find("X-Attributes")->second;
    EXPECT_EQ(header.rfind("curvature:1:levels" + std::to_string(server::ServerConfig{}.draco_attribute_bits) + "/0=", 0), 0u) << header;
    EXPECT_EQ(header.substr(header.find(',')), ",region:1:uint8,feature:1:int16");
    const std::string etag = draco.headers.find("ETag")->second;
    const Reply again = get(*c, frame_path(d.id, t, all));
    EXPECT_EQ(again.raw, draco.raw);
    EXPECT_EQ(get(*c, frame_path(d.id, t, all), {{"If-None-Match", etag}}).status, 304);

    // A frame no paste touches: exactly the detection's own arrays, as edited=0 gives them.
    std::optional<int> untouched;
    for (int f = 0; f < int(frames) && !untouched; ++f)
        if (f < paste_start || f >= paste_start + clip_frames) untouched = f;
    ASSERT_TRUE(untouched.has_value()) << "the paste covers every frame";
    for (const std::string format : {"ply", "draco"}) {
        const Reply edited = get(*c, frame_path(d.id, *untouched, "edited=1&format=" + format + "&" + all));
        const Reply input = get(*c, frame_path(d.id, *untouched, "edited=0&format=" + format + "&" + all));
        ASSERT_EQ(edited.status, 200);
        EXPECT_TRUE(edited.raw == input.raw) << format << ": frame " << *untouched << " differs from the detection's";
    }

    // Bad requests on an edited frame answer as before and change nothing.
    const std::uint64_t revision = get(*c, base).body["revision"];
    expect_problem(get(*c, frame_path(d.id, t, "attributes=curvature,colour")), 400, "unknown attribute");
    expect_problem(get(*c, frame_path(d.id, t, "format=obj&attributes=curvature")), 400, "attributes in OBJ");
    expect_problem(get(*c, frame_path(d.id, int(frames), all)), 404, "frame out of range");
    EXPECT_EQ(get(*c, base).body["revision"], revision);
}

TEST(ServerEditedAttributes, AnEditedFrameOfAnAnimationWithoutDetectionIsStillAConflict)
{
    TestServer s("edattr_nodet");
    auto c = s.client();
    const Detected d = load_and_detect(*c);
    const Reply clip = post(*c, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}, {"mode", "copy"}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    const std::string target = load_splash(*c, "undetected");
    const int start = clip.body["start"];
    const Reply paste = post(*c, "/api/v1/animations/" + target + "/pastes", json{{"clip", clip.body["id"]}, {"start_frame", start}});
    ASSERT_EQ(paste.status, 201) << paste.raw;
    const Reply r = get(*c, frame_path(target, start, "attributes=curvature"));
    expect_problem(r, 409, "attributes before a detection");
    EXPECT_NE(r.body["detail"].get<std::string>().find("detection"), std::string::npos) << r.raw;
    EXPECT_EQ(get(*c, frame_path(target, start)).status, 200) << "the frame itself is there";
}
