// The paste parameters codec (server/api/paste_json.h) shared by the project file and the REST
// paste routes: round trip of every field bit for bit, PATCH-style subsets over a base, the
// uniform scale, and malformed input refused naming the source and the field.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "api/paste_json.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"

using nlohmann::json;
using namespace stsculpt;

namespace {

// Floats that fail any round trip through fewer than 9 significant digits.
const float awkward = 0.1f;
const float tiny = std::nextafter(1e-7f, 1.0f);

PasteParameters every_field()
{
    PasteParameters p;
    p.position = {awkward, -tiny, 3.25f};
    p.rotation = {0.5f, 0.5f, -0.5f, awkward};
    p.scale = {awkward, 2, -1.5f};
    p.start_frame = 4.3f;
    p.time_scale = 0.7f;
    p.fade_in = 1.1f;
    p.fade_out = tiny;
    p.trajectory = {{0, {0, 0, 0}}, {7, {awkward, tiny, -awkward}}, {4294967295u, {1, 2, 3}}};
    p.position_curve.interpolation = Interpolation::smooth;
    p.position_curve.keys = {{0, {1, 2, 3}}, {awkward, {tiny, 0, -1}}};
    p.rotation_curve.keys = {{0, {1, 0, 0, 0}}, {2.5f, {0, awkward, 0, 1}}};
    p.scale_curve.keys = {{1, {awkward, 1, 1}}};
    p.weight_curve.interpolation = Interpolation::smooth;
    p.weight_curve.keys = {{0, 0}, {tiny, awkward}, {3, 1}};
    return p;
}

/// The problem of the InputError that parsing `j` over the defaults throws ("" when none).
std::string problem_of(const json& j, const std::string& prefix = "")
{
    try {
        (void)api::parse_paste_parameters(j, PasteParameters{}, "test source", prefix);
    } catch (const InputError& e) {
        EXPECT_EQ(e.source(), "test source");
        return e.problem();
    }
    return "";
}

} // namespace

TEST(PasteJson, EveryFieldRoundTripsBitForBitThroughText)
{
    const PasteParameters p = every_field();
    const json j = api::paste_parameters_json(p);
    for (const char* field : {"position", "rotation", "scale", "start_frame", "time_scale", "fade_in", "fade_out", "trajectory", "keys"})
        EXPECT_TRUE(j.contains(field)) << field;
    EXPECT_EQ(j["keys"]["position"]["interpolation"], "smooth");
    EXPECT_EQ(j["keys"]["rotation"]["interpolation"], "linear");
    EXPECT_EQ(j["trajectory"].size(), 3u);
    const PasteParameters back = api::parse_paste_parameters(json::parse(j.dump()), PasteParameters{}, "text", "");
    EXPECT_TRUE(back == p);
    EXPECT_EQ(api::paste_parameters_json(back), j);
}

TEST(PasteJson, DefaultsHaveNoKeysAndRoundTrip)
{
    const json j = api::paste_parameters_json(PasteParameters{});
    EXPECT_FALSE(j.contains("keys"));
    EXPECT_EQ(j["trajectory"], json::object());
    EXPECT_EQ(j["scale"], json::array({1.0, 1.0, 1.0}));
    EXPECT_TRUE(api::parse_paste_parameters(j, every_field(), "text", "") ==
                [] {
                    // Every field given: nothing of the base survives but what "keys" leaves out.
                    PasteParameters expected;
                    const PasteParameters base = every_field();
                    expected.position_curve = base.position_curve;
                    expected.rotation_curve = base.rotation_curve;
                    expected.scale_curve = base.scale_curve;
                    expected.weight_curve = base.weight_curve;
                    return expected;
                }());
}

TEST(PasteJson, SubsetKeepsTheBaseOtherFields)
{
    const PasteParameters base = every_field();
    const PasteParameters p = api::parse_paste_parameters(
        json{{"fade_in", 2}, {"keys", {{"weight", {{"keys", {{0, 0.5}}}}}}}}, base, "PATCH", "");
    PasteParameters expected = base;
    expected.fade_in = 2;
    expected.weight_curve = {};
    expected.weight_curve.keys = {{0, 0.5f}};
    EXPECT_TRUE(p == expected);

    // An empty body changes nothing; a given trajectory replaces the whole trajectory.
    EXPECT_TRUE(api::parse_paste_parameters(json::object(), base, "PATCH", "") == base);
    const PasteParameters t = api::parse_paste_parameters(json{{"trajectory", {{"3", {1, 1, 1}}}}}, base, "PATCH", "");
    ASSERT_EQ(t.trajectory.size(), 1u);
    EXPECT_EQ(t.trajectory.at(3), (Vec3f{1, 1, 1}));
    EXPECT_EQ(t.position, base.position);
}

TEST(PasteJson, SingleNumberScaleIsUniform)
{
    const PasteParameters p = api::parse_paste_parameters(json{{"scale", 0.8}}, PasteParameters{}, "x", "");
    EXPECT_EQ(p.scale, (Vec3f{0.8f, 0.8f, 0.8f}));
}

TEST(PasteJson, MalformedFieldsAreRefusedNamingTheField)
{
    EXPECT_EQ(problem_of(json{{"colour", 1}}), "field colour: unknown field");
    EXPECT_EQ(problem_of(json{{"colour", 1}}, "edits[2]"), "field edits[2].colour: unknown field");
    EXPECT_EQ(problem_of(json{{"clip", "c1"}}), "field clip: unknown field") << "callers remove their own fields";
    EXPECT_NE(problem_of(json{{"position", {1, 2}}}, "edits[0]").find("field edits[0].position:"), std::string::npos);
    EXPECT_NE(problem_of(json{{"position", {1, "2", 3}}}).find("field position[1]:"), std::string::npos);
    EXPECT_NE(problem_of(json{{"fade_in", 1e300}}).find("field fade_in: not a finite"), std::string::npos);
    EXPECT_NE(problem_of(json{{"scale", "big"}}).find("field scale:"), std::string::npos);
    EXPECT_NE(problem_of(json{{"trajectory", {{"007", {1, 2, 3}}}}}).find("field trajectory.007:"), std::string::npos);
    EXPECT_NE(problem_of(json{{"trajectory", {{"x", {1, 2, 3}}}}}).find("field trajectory.x:"), std::string::npos);
    EXPECT_NE(problem_of(json{{"keys", {{"speed", {{"keys", json::array()}}}}}}).find("field keys.speed: unknown"), std::string::npos);
    EXPECT_NE(problem_of(json{{"keys", {{"position", {{"keys", {{0, {1, 2}}}}}}}}}).find("field keys.position.keys[0][1]:"),
              std::string::npos);
    EXPECT_NE(problem_of(json{{"keys", {{"weight", {{"interpolation", "cubic"}, {"keys", json::array()}}}}}})
                  .find("field keys.weight.interpolation:"),
              std::string::npos);
    EXPECT_NE(problem_of(json{{"keys", {{"weight", json::object()}}}}).find("field keys.weight.keys: missing"), std::string::npos);
    // The core's range checks, at the body (top level: no field path) or at the prefix.
    EXPECT_FALSE(problem_of(json{{"time_scale", 0}}).empty());
    EXPECT_EQ(problem_of(json{{"time_scale", 0}}).rfind("field", 0), std::string::npos);
    EXPECT_EQ(problem_of(json{{"scale", {0, 1, 1}}}, "edits[1]").rfind("field edits[1]: ", 0), 0u);
    EXPECT_EQ(problem_of(json::array(), "edits[1]"), "field edits[1]: expected an object");
    EXPECT_EQ(problem_of(json::array()), "expected an object");
}
