// The per-vertex attributes of a Draco frame (curvature, region, feature) cost little next to the
// geometry: a frame of splash-flip-64 (~50k vertices) and of the repo's splash-flip-32 (~12k) after
// detection, fetched over HTTP with no
// attribute, with each alone and with all three. The decoded values are compared with the PLY
// frame's exact ones, matched by position: region and feature exactly, curvature as the level
// nearest the exact value clamped to what the colour maps show (the detection's colour range), the
// levels evenly spaced in the maps' unit. Issue 17 asks for at most 1.3 times the geometry alone,
// for one frame and the whole sequence.
#include "server_fixture.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "api/draco_frame.h"
#include "point_grid.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

TriangleMesh decode(const Reply& r)
{
    const auto* b = reinterpret_cast<const std::byte*>(r.raw.data());
    const auto header = r.headers.find("X-Attributes");
    return api::decode_draco_frame(std::vector<std::byte>(b, b + r.raw.size()), header == r.headers.end() ? "" : header->second);
}

std::string header_of(const Reply& r)
{
    const auto header = r.headers.find("X-Attributes");
    return header == r.headers.end() ? "" : header->second;
}

/// The knots of "curvature:1:levels<bits>/<level>=<value>/...,...", read here on their own.
struct Knots {
    int bits = 0;
    std::vector<double> levels, values;

    double value_of(double level) const
    {
        for (std::size_t k = 1; k < levels.size(); ++k)
            if (level <= levels[k]) return values[k - 1] + (level - levels[k - 1]) / (levels[k] - levels[k - 1]) * (values[k] - values[k - 1]);
        return values.back();
    }
    double level_of(double value) const
    {
        for (std::size_t k = 1; k < values.size(); ++k)
            if (value <= values[k]) return levels[k - 1] + (value - values[k - 1]) / (values[k] - values[k - 1]) * (levels[k] - levels[k - 1]);
        return levels.back();
    }
};

Knots curvature_knots(const std::string& header)
{
    const std::string prefix = "curvature:1:levels";
    EXPECT_EQ(header.rfind(prefix, 0), 0u) << header;
    std::istringstream in(header.substr(prefix.size(), header.find(',') - prefix.size()));
    Knots k;
    char slash = 0, equals = 0;
    in >> k.bits;
    double level = 0, value = 0;
    while (in >> slash >> level >> equals >> value) {
        k.levels.push_back(level);
        k.values.push_back(value);
    }
    return k;
}

/// Loads `source` (48 frames), detects, and checks frame `t` and the whole sequence.
void check_attribute_payload(TestServer& s, const std::string& source, int t)
{
    const int bits = server::ServerConfig{}.draco_attribute_bits;
    auto c = s.client();
    const Reply load = post(*c, "/api/v1/animations", json{{"name", "splash"}, {"source", source}});
    ASSERT_EQ(load.status, 202) << load.raw;
    ASSERT_EQ(wait_job(*c, load.body.value("job", ""), 120).value("state", ""), "done");
    const std::string id = load.body.value("id", "");
    detect_with_defaults(*c, id);
    const Reply detection = get(*c, "/api/v1/animations/" + id + "/detection");
    ASSERT_EQ(detection.status, 200);
    const json& range = detection.body["color_range"];
    const float low = std::min(range["signed"][0].get<float>(), -range["magnitude"][1].get<float>());
    const float high = std::max(range["signed"][1].get<float>(), range["magnitude"][1].get<float>());
    ASSERT_LT(low, high);

    // The whole sequence as the browser streams it: geometry alone and with the three attributes.
    const httplib::Headers draco{{"Accept", "application/vnd.google.draco"}};
    std::size_t sequence_geometry = 0, sequence_all = 0;
    double worst_frame = 0;
    const int frames = get(*c, "/api/v1/animations/" + id).body.value("frames", 0);
    ASSERT_GT(frames, t);
    for (int f = 0; f < frames; ++f) {
        const Reply plain = get(*c, frame_path(id, f), draco);
        const Reply with = get(*c, frame_path(id, f, "attributes=curvature,region,feature"), draco);
        ASSERT_EQ(plain.status, 200);
        ASSERT_EQ(with.status, 200);
        sequence_geometry += plain.raw.size();
        sequence_all += with.raw.size();
        worst_frame = std::max(worst_frame, double(with.raw.size()) / double(plain.raw.size()));
    }
    std::cerr << source << ", " << frames << " frames: geometry " << sequence_geometry << " bytes, with the attributes " << sequence_all << " (x"
              << double(sequence_all) / double(sequence_geometry) << ", the worst frame x" << worst_frame << ")\n";
    // Issue 17's goal (the attributes were 7.4 times the geometry with feature indices asked for).
    EXPECT_LE(double(sequence_all), 1.3 * double(sequence_geometry));

    const Reply geometry = get(*c, frame_path(id, t), draco);
    ASSERT_EQ(geometry.status, 200);
    const std::size_t geometry_vertices = decode(geometry).vertex_count();
    std::size_t alone_sum = 0;
    for (const char* name : {"curvature", "region", "feature"}) {
        const Reply one = get(*c, frame_path(id, t, std::string("attributes=") + name), draco);
        ASSERT_EQ(one.status, 200);
        const std::size_t added = one.raw.size() - geometry.raw.size();
        alone_sum += added;
        std::cerr << name << ": +" << added << " bytes (" << header_of(one) << ")\n";
        // An integer attribute costs less than a bit per vertex: Draco predicts it from the
        // neighbours, which mostly agree.
        if (std::string(name) != "curvature") {
            EXPECT_LT(8 * added, geometry_vertices) << name;
        }
    }
    const Reply all = get(*c, frame_path(id, t, "attributes=curvature,region,feature"), draco);
    ASSERT_EQ(all.status, 200);
    const double ratio = double(all.raw.size()) / double(geometry.raw.size());
    std::cerr << "frame " << t << ": geometry " << geometry.raw.size() << " bytes, with all three " << all.raw.size()
              << " (x" << ratio << "; each alone adds " << alone_sum << " in all)\n";
    EXPECT_LE(ratio, 1.3);

    // The values, matched by position with the PLY frame's exact ones.
    const Reply ply = get(*c, frame_path(id, t, "attributes=curvature,region,feature"), {{"Accept", "application/ply"}});
    ASSERT_EQ(ply.status, 200);
    const TriangleMesh exact = parse_ply(ply.raw);
    const TriangleMesh sent = decode(all);
    ASSERT_EQ(sent.face_count(), exact.face_count());
    EXPECT_EQ(header_of(all).substr(header_of(all).find(',')), ",region:1:uint8,feature:1:int16");
    // The levels span what the maps show, and every stretch between knots has the same number of
    // levels per unit of the faster map there (the signed map's unit is 1/|end| of curvature on
    // each side of 0 inside the signed range, the magnitude map's 1/magnitude-high inside it).
    const Knots knots = curvature_knots(header_of(all));
    ASSERT_EQ(knots.bits, bits);
    ASSERT_GE(knots.levels.size(), 2u);
    EXPECT_EQ(knots.levels.front(), 0.0);
    EXPECT_EQ(knots.levels.back(), double((1 << bits) - 1));
    EXPECT_FLOAT_EQ(float(knots.values.front()), low);
    EXPECT_FLOAT_EQ(float(knots.values.back()), high);
    const double signed_low = range["signed"][0].get<double>(), signed_high = range["signed"][1].get<double>();
    const double top = range["magnitude"][1].get<double>();
    std::vector<double> per_unit;
    for (std::size_t k = 1; k < knots.levels.size(); ++k) {
        const double mid = 0.5 * (knots.values[k] + knots.values[k - 1]);
        const double signed_rate = mid < 0 ? (mid > signed_low ? -1 / signed_low : 0) : (mid < signed_high ? 1 / signed_high : 0);
        const double rate = std::max(signed_rate, std::fabs(mid) < top ? 1 / top : 0.0);
        per_unit.push_back((knots.levels[k] - knots.levels[k - 1]) / ((knots.values[k] - knots.values[k - 1]) * rate));
    }
    for (const double u : per_unit) EXPECT_NEAR(u, per_unit.front(), 1e-3 * per_unit.front());
    std::cerr << "curvature levels per unit of the colour maps: " << per_unit.front() << "\n";
    const BoundingBox box = exact.bounding_box();
    const float extent = std::max({box.max.x - box.min.x, box.max.y - box.min.y, box.max.z - box.min.z});
    const float position_step = extent / float((1 << 14) - 1);
    const PointGrid grid(exact.positions, 4 * position_step);
    const VertexAttribute* sent_curvature = sent.find_attribute("curvature");
    const VertexAttribute* sent_region = sent.find_attribute("region");
    const VertexAttribute* sent_feature = sent.find_attribute("feature");
    ASSERT_TRUE(sent_curvature && sent_region && sent_feature);
    const auto& exact_curvature = exact.find_attribute("curvature")->values;
    const auto& exact_region = exact.find_attribute("region")->values;
    const auto& exact_feature = exact.find_attribute("feature")->values;
    // A sent vertex must carry the values of an input vertex within quantisation of its position
    // (usually one; where the liquid surfaces nearly touch there can be two).
    std::size_t unmatched = 0, region_wrong = 0, feature_wrong = 0, curvature_wrong = 0, members = 0, clamped = 0;
    for (std::uint32_t v = 0; v < sent.vertex_count(); ++v) {
        const std::vector<std::uint32_t> near = grid.within(sent.positions[v], 1.5f * position_step);
        if (near.empty()) {
            ++unmatched;
            continue;
        }
        auto agrees = [&](std::uint32_t at, int what) {
            if (what == 0) return sent_region->values[v] == exact_region[at];
            if (what == 1) return sent_feature->values[v] == exact_feature[at];
            // The nearest level's value (either neighbour where the exact value lies half-way).
            const double level = knots.level_of(std::clamp(exact_curvature[at], low, high));
            const double sent_value = sent_curvature->values[v];
            auto is_level = [&](double l) { return std::fabs(sent_value - knots.value_of(l)) <= 1e-4 * (high - low); };
            if (std::fabs(level - std::floor(level) - 0.5) < 1e-3) return is_level(std::floor(level)) || is_level(std::ceil(level));
            return is_level(std::round(level));
        };
        auto any_agrees = [&](int what) { return std::any_of(near.begin(), near.end(), [&](std::uint32_t at) { return agrees(at, what); }); };
        region_wrong += any_agrees(0) ? 0 : 1;
        feature_wrong += any_agrees(1) ? 0 : 1;
        curvature_wrong += any_agrees(2) ? 0 : 1;
        members += exact_region[near[0]] != 0 ? 1 : 0;
        clamped += std::clamp(exact_curvature[near[0]], low, high) != exact_curvature[near[0]] ? 1 : 0;
    }
    EXPECT_EQ(unmatched, 0u);
    EXPECT_EQ(region_wrong, 0u);
    EXPECT_EQ(feature_wrong, 0u);
    EXPECT_EQ(curvature_wrong, 0u);
    EXPECT_GT(members, 0u) << "the frame has no region: nothing was compared";
    std::cerr << "curvature clamped to [" << low << ", " << high << "] at " << clamped << " of " << sent.vertex_count()
              << " vertices\n";
}

} // namespace

TEST(AttributePayloadRealData, SplashFlip64AttributesAreExactAndSmall)
{
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    TestServer s("payload", 4, shared_data());
    check_attribute_payload(s, "splash-flip-64", 24);
}

TEST(AttributePayload, DemoAttributesAreExactAndSmall)
{
    TestServer s("payload_demo", 4);
    check_attribute_payload(s, "splash-flip-32", 24);
}
