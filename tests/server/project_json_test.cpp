// The project file (server/api/project_json.h): round trip of every field with bit-exact floats,
// relative paths, clip checksums, and every malformed case refused naming the file and the field.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include <unistd.h>
#include <zlib.h>

#include "api/detection_json.h"
#include "api/project_json.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/representation/feature_file.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace stsculpt;

namespace {

// A clip of `frames` mesh frames: a small sphere rising one unit per frame.
Clip sphere_clip(std::uint32_t frames, std::uint32_t start = 2)
{
    Clip clip;
    clip.name = "drop";
    clip.source_animation = "synthetic";
    clip.source_characteristic_length = 10;
    ClipFeature f;
    f.source_feature_id = 7;
    f.start = start;
    f.end = start + frames - 1;
    for (std::uint32_t k = 0; k < frames; ++k) {
        ClipFrame cf;
        cf.source_frame = start + k;
        cf.kind = RepresentationKind::mesh;
        cf.mesh = test::icosphere(1, 0.5f, {0, 0, 1.0f + float(k)});
        cf.bbox = cf.mesh.bounding_box();
        cf.stats.vertex_count = std::uint32_t(cf.mesh.vertex_count());
        cf.stats.closed = true;
        cf.stats.center = {0, 0, 1.0f + float(k)};
        cf.stats.area = 3.0f;
        f.frames.push_back(std::move(cf));
    }
    clip.features.push_back(std::move(f));
    return clip;
}

// Floats chosen to fail any round trip that goes through fewer than 9 significant digits.
constexpr float awkward = 0.1f;
const float tiny = std::nextafter(1e-7f, 1.0f);
const float denormal = std::numeric_limits<float>::denorm_min() * 3;
const float big = std::nextafter(3.0e37f, 0.0f);

PasteParameters every_field()
{
    PasteParameters p;
    p.position = {awkward, -tiny, big};
    p.rotation = normalized(Quat{0.9f, 0.1f, -0.3f, 0.2f});
    p.scale = {1.5f, std::nextafter(2.0f, 3.0f), 0.3f};
    p.start_frame = 3.25f;
    p.time_scale = 0.7f;
    p.fade_in = 1.5f;
    p.fade_out = 2.0f;
    p.trajectory = {{0, {0, 0, 0}}, {3, {awkward, denormal, -1.0f / 3.0f}}, {4000000000u, {1, 2, 3}}};
    p.position_curve = {{{0.0f, {1, 2, 3}}, {1.0f / 3.0f, {awkward, 0, -awkward}}}, Interpolation::smooth};
    p.rotation_curve = {{{0.5f, Quat{}}, {2.0f, normalized(Quat{0.5f, 0.5f, 0.5f, 0.5f})}}, Interpolation::linear};
    p.scale_curve = {{{1.0f, {2, 2, 2}}}, Interpolation::smooth};
    p.weight_curve = {{{0.0f, 0.0f}, {tiny, 1.0f}, {5.0f, 0.25f}}, Interpolation::linear};
    return p;
}

class ProjectJson : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() / ("stsculpt_project_json_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "clips");
        fs::create_directories(dir_ / "seq");
        write_clip_file(dir_ / "clips" / "drop.stsclip", sphere_clip(4));
        clip_ = api::load_clip_reference(dir_ / "clips" / "drop.stsclip");
        project_file_ = dir_ / "p.json";
    }
    void TearDown() override { fs::remove_all(dir_); }

    std::vector<Edit> edits() const
    {
        CutEdit cut;
        cut.label = "cut feature 42";
        cut.parts = {{1, true, {0, 5, 7}}, {4, false, {1, 2, 4000000000u}}};
        cut.id = "cut2";
        PasteEdit plain{clip_, {}};
        plain.parameters.position = {0.5f, 0.25f, 0};
        return {PasteEdit{clip_, every_field(), "p1"}, cut, plain};
    }

    json saved() const { return api::project_json(dir_ / "seq", 6, std::nullopt, edits(), project_file_); }

    // Expects parse_project to refuse `j` with an InputError naming the project file and `field`.
    void expect_refused(const json& j, const std::string& field, const std::string& problem = {}) const
    {
        try {
            api::parse_project(j, project_file_);
            ADD_FAILURE() << "accepted a project with a bad " << field << ": " << j.dump();
        } catch (const InputError& e) {
            const std::string what = e.what();
            EXPECT_EQ(e.source(), project_file_.string()) << what;
            EXPECT_NE(what.find(field), std::string::npos) << "expected the field " << field << " in: " << what;
            if (!problem.empty()) {
                EXPECT_NE(what.find(problem), std::string::npos) << "expected '" << problem << "' in: " << what;
            }
        }
    }

    fs::path dir_;
    fs::path project_file_;
    ClipReference clip_;
};

} // namespace

TEST_F(ProjectJson, EveryFieldRoundTripsBitForBit)
{
    const std::vector<Edit> original = edits();
    api::write_project(project_file_, dir_ / "seq", 6, std::nullopt, original);
    const api::Project p = api::read_project(project_file_);

    EXPECT_EQ(p.target, (dir_ / "seq").lexically_normal());
    EXPECT_EQ(p.frames, 6u);
    EXPECT_FALSE(p.detection);
    ASSERT_EQ(p.clips.size(), 1u) << "both pastes share one clip entry";
    EXPECT_EQ(p.clips[0].checksum, clip_.checksum);
    ASSERT_EQ(p.edits.size(), original.size());

    const auto& paste = std::get<PasteEdit>(p.edits[0]);
    const PasteParameters expected = every_field();
    EXPECT_TRUE(paste.parameters == expected) << "PasteParameters (every field, curves included) differ after the round trip";
    // Bit for bit, not just ==: +0 and -0 compare equal.
    EXPECT_EQ(std::bit_cast<std::uint32_t>(paste.parameters.position.y), std::bit_cast<std::uint32_t>(-tiny));
    EXPECT_EQ(std::bit_cast<std::uint32_t>(paste.parameters.trajectory.at(3).y), std::bit_cast<std::uint32_t>(denormal));
    EXPECT_EQ(paste.parameters.weight_curve.keys[1].time, tiny);
    EXPECT_EQ(paste.parameters.position_curve.interpolation, Interpolation::smooth);
    EXPECT_EQ(paste.clip.checksum, clip_.checksum);
    EXPECT_EQ(fs::path(paste.clip.file), (dir_ / "clips" / "drop.stsclip").lexically_normal());
    ASSERT_TRUE(paste.clip.clip);
    EXPECT_EQ(paste.clip.clip->frame_count(), 4u);

    EXPECT_EQ(paste.id, "p1");
    EXPECT_EQ(std::get<PasteEdit>(p.edits[2]).id, "");  // an edit without an id keeps none
    const auto& cut = std::get<CutEdit>(p.edits[1]);
    const auto& cut0 = std::get<CutEdit>(original[1]);
    EXPECT_EQ(cut.id, "cut2");
    EXPECT_EQ(cut.label, cut0.label);
    EXPECT_EQ(cut.parts, cut0.parts);
    EXPECT_TRUE(std::get<PasteEdit>(p.edits[2]).parameters == std::get<PasteEdit>(original[2]).parameters);

    // Saving what was read gives the same file, byte for byte.
    const auto first = read_file_bytes(project_file_);
    api::write_project(project_file_, p.target, p.frames, p.detection, p.edits);
    const auto second = read_file_bytes(project_file_);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(second.data()), second.size()),
              std::string(reinterpret_cast<const char*>(first.data()), first.size()));
}

TEST_F(ProjectJson, DetectionParametersRoundTrip)
{
    DetectionParameters detection;
    detection.gamma *= 1.5f;
    detection.beta += 2;
    detection.lambda = 0.3f;
    api::write_project(project_file_, dir_ / "seq", 6, detection, edits());
    const api::Project p = api::read_project(project_file_);
    ASSERT_TRUE(p.detection);
    EXPECT_EQ(api::detection_parameters_json(*p.detection), api::detection_parameters_json(detection));
}

TEST_F(ProjectJson, PathsAreRelativeToTheProjectFolderAndTheFolderMoves)
{
    const json j = saved();
    EXPECT_EQ(j["format"], "stsculpt-project");
    EXPECT_EQ(j["version"], 2);
    EXPECT_EQ(j["target"]["sequence"], "seq");
    EXPECT_EQ(j["clips"][0]["file"], "clips/drop.stsclip");
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08x", clip_.checksum);
    EXPECT_EQ(j["clips"][0]["checksum"], hex);

    // A project in a subfolder points up.
    fs::create_directories(dir_ / "projects" / "a");
    const json nested = api::project_json(dir_ / "seq", 6, std::nullopt, edits(), dir_ / "projects" / "a" / "p.json");
    EXPECT_EQ(nested["target"]["sequence"], "../../seq");
    EXPECT_EQ(nested["clips"][0]["file"], "../../clips/drop.stsclip");

    // Moving the whole folder keeps the project valid: paths resolve against its new place.
    std::ofstream(project_file_) << j.dump(2);
    const fs::path moved = fs::temp_directory_path() / ("stsculpt_project_json_moved_" + std::to_string(::getpid()));
    fs::remove_all(moved);
    fs::rename(dir_, moved);
    api::Project p;
    try {
        p = api::read_project(moved / "p.json");
    } catch (...) {
        fs::rename(moved, dir_);
        throw;
    }
    fs::rename(moved, dir_);
    EXPECT_EQ(p.target, (moved / "seq").lexically_normal());
    EXPECT_EQ(p.clips[0].file, (moved / "clips" / "drop.stsclip").lexically_normal().string());
}

TEST_F(ProjectJson, ChangedClipIsRefusedNamingIt)
{
    api::write_project(project_file_, dir_ / "seq", 6, std::nullopt, edits());
    Clip changed = sphere_clip(4);
    changed.name = "drop, edited";
    write_clip_file(dir_ / "clips" / "drop.stsclip", changed);
    try {
        api::read_project(project_file_);
        FAIL() << "a changed clip was accepted";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find((dir_ / "clips" / "drop.stsclip").lexically_normal().string()), std::string::npos) << what;
        EXPECT_NE(what.find("changed since the project was saved"), std::string::npos) << what;
        EXPECT_NE(what.find(project_file_.string()), std::string::npos) << what;
    }
    // A missing clip is an IoError, not a crash.
    fs::remove(dir_ / "clips" / "drop.stsclip");
    EXPECT_THROW(api::read_project(project_file_), IoError);
}

TEST_F(ProjectJson, ChecksumIsTheZlibCrc32OfTheFileBytes)
{
    const auto bytes = read_file_bytes(dir_ / "clips" / "drop.stsclip");
    const auto crc = static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
    EXPECT_EQ(api::file_checksum(dir_ / "clips" / "drop.stsclip"), crc);
    EXPECT_EQ(clip_.checksum, crc);
    // The standard check value of CRC-32.
    std::ofstream(dir_ / "check.txt", std::ios::binary) << "123456789";
    EXPECT_EQ(api::file_checksum(dir_ / "check.txt"), 0xCBF43926u);
}

TEST_F(ProjectJson, MalformedFieldsAreRefusedNamingTheField)
{
    const json good = saved();
    ASSERT_NO_THROW(api::parse_project(good, project_file_));
    struct Case {
        std::function<void(json&)> change;
        std::string field;
        std::string problem;
    };
    const std::vector<Case> cases = {
        {[](json& j) { j["colour"] = 1; }, "colour", "unknown field"},
        {[](json& j) { j["format"] = "stsculpt-clip"; }, "format", ""},
        {[](json& j) { j["version"] = 3; }, "version", "unsupported version 3"},
        {[](json& j) { j["version"] = 0; }, "version", "unsupported version 0"},
        {[](json& j) { j["version"] = 1; }, "edits[0].id", "version 2"},
        {[](json& j) { j["edits"][0]["id"] = ""; }, "edits[0].id", "printable"},
        {[](json& j) { j["edits"][1]["id"] = "cut 1"; }, "edits[1].id", "printable"},
        {[](json& j) { j["edits"][1]["id"] = 7; }, "edits[1].id", "string"},
        {[](json& j) { j["version"] = "1"; }, "version", "integer"},
        {[](json& j) { j.erase("target"); }, "target", "missing"},
        {[](json& j) { j.erase("edits"); }, "edits", "missing"},
        {[](json& j) { j["target"]["frames"] = "6"; }, "target.frames", "integer"},
        {[](json& j) { j["target"]["frames"] = -6; }, "target.frames", "non-negative"},
        {[](json& j) { j["target"]["frames"] = 0; }, "target.frames", ""},
        {[](json& j) { j["target"]["fps"] = 24; }, "target.fps", "unknown field"},
        {[](json& j) { j["target"]["sequence"] = 3; }, "target.sequence", "string"},
        {[](json& j) { j["clips"] = json::object(); }, "clips", "array"},
        {[](json& j) { j["clips"][0]["checksum"] = "xyz"; }, "clips[0].checksum", "8 hexadecimal"},
        {[](json& j) { j["clips"][0]["checksum"] = 1234; }, "clips[0].checksum", "string"},
        {[](json& j) { j["clips"][0].erase("file"); }, "clips[0].file", "missing"},
        {[](json& j) { j["edits"][0]["type"] = "move"; }, "edits[0].type", "\"paste\" or \"cut\""},
        {[](json& j) { j["edits"][0].erase("type"); }, "edits[0].type", "missing"},
        {[](json& j) { j["edits"][0]["clip"] = 5; }, "edits[0].clip", "out of range"},
        {[](json& j) { j["edits"][0]["clip"] = 0.5; }, "edits[0].clip", "integer"},
        {[](json& j) { j["edits"][0]["colour"] = "red"; }, "edits[0].colour", "unknown field"},
        {[](json& j) { j["edits"][0]["position"] = {1, 2}; }, "edits[0].position", "3 numbers"},
        {[](json& j) { j["edits"][0]["position"][1] = "a"; }, "edits[0].position[1]", "number"},
        {[](json& j) { j["edits"][0]["position"][2] = nullptr; }, "edits[0].position[2]", "number"},  // how NaN is written
        {[](json& j) { j["edits"][0]["position"][0] = 1e39; }, "edits[0].position[0]", "finite"},
        {[](json& j) { j["edits"][0]["rotation"] = {0, 0, 0, 0}; }, "edits[0]", "rotation"},
        {[](json& j) { j["edits"][0]["rotation"] = {1, 0, 0}; }, "edits[0].rotation", "4 numbers"},
        {[](json& j) { j["edits"][0]["scale"] = {1, 0, 1}; }, "edits[0]", "scale"},
        {[](json& j) { j["edits"][0]["time_scale"] = -1; }, "edits[0]", "time scale"},
        {[](json& j) { j["edits"][0]["fade_in"] = -1; }, "edits[0]", "fade"},
        {[](json& j) { j["edits"][0]["start_frame"] = true; }, "edits[0].start_frame", "number"},
        {[](json& j) { j["edits"][0]["trajectory"] = json::array(); }, "edits[0].trajectory", "object"},
        {[](json& j) { j["edits"][0]["trajectory"]["x"] = {1, 2, 3}; }, "edits[0].trajectory.x", "clip frame"},
        {[](json& j) { j["edits"][0]["trajectory"]["03"] = {1, 2, 3}; }, "edits[0].trajectory.03", "clip frame"},
        {[](json& j) { j["edits"][0]["trajectory"]["5000000000"] = {1, 2, 3}; }, "edits[0].trajectory.5000000000", "clip frame"},
        {[](json& j) { j["edits"][0]["trajectory"]["3"] = {1, 2}; }, "edits[0].trajectory.3", "3 numbers"},
        {[](json& j) { j["edits"][0]["keys"]["colour"] = json::object(); }, "edits[0].keys.colour", "unknown field"},
        {[](json& j) { j["edits"][0]["keys"]["position"]["interpolation"] = "cubic"; }, "edits[0].keys.position.interpolation", "cubic"},
        {[](json& j) { j["edits"][0]["keys"]["position"].erase("keys"); }, "edits[0].keys.position.keys", "missing"},
        {[](json& j) { j["edits"][0]["keys"]["weight"]["keys"][0] = {1}; }, "edits[0].keys.weight.keys[0]", "[time, value]"},
        {[](json& j) { j["edits"][0]["keys"]["weight"]["keys"][1][1] = "x"; }, "edits[0].keys.weight.keys[1][1]", "number"},
        {[](json& j) { j["edits"][0]["keys"]["rotation"]["keys"][0][1] = {1, 0}; }, "edits[0].keys.rotation.keys[0][1]", "4 numbers"},
        {[](json& j) { j["edits"][0]["keys"]["weight"]["keys"][0][0] = 9; }, "edits[0]", "weight"},  // unsorted
        {[](json& j) { j["edits"][1]["parts"][0]["frame"] = 6; }, "edits[1].parts[0].frame", "out of range"},
        {[](json& j) { j["edits"][1]["parts"][0]["vertices"][1] = -5; }, "edits[1].parts[0].vertices[1]", "non-negative"},
        {[](json& j) { j["edits"][1]["parts"][0]["closed"] = 1; }, "edits[1].parts[0].closed", "true or false"},
        {[](json& j) { j["edits"][1]["parts"][0]["colour"] = 1; }, "edits[1].parts[0].colour", "unknown field"},
        {[](json& j) { j["edits"][1].erase("parts"); }, "edits[1].parts", "missing"},
        {[](json& j) { j["edits"][1]["position"] = {0, 0, 0}; }, "edits[1].position", "unknown field"},
        {[](json& j) { j["edits"][1]["label"] = 42; }, "edits[1].label", "string"},
        {[](json& j) { j["detection"] = {{"gama", 0.5}}; }, "detection", "gama"},
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        SCOPED_TRACE("case " + std::to_string(i) + ": " + cases[i].field);
        json j = good;
        cases[i].change(j);
        expect_refused(j, cases[i].field, cases[i].problem);
    }
}

TEST_F(ProjectJson, TextThatIsNotJsonIsAnInputErrorWithTheOffset)
{
    std::string text = saved().dump();
    const std::size_t at = text.find("0.5");  // the plain paste's position
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 3, "NaN");
    std::ofstream(project_file_, std::ios::binary) << text;
    try {
        api::read_project(project_file_);
        FAIL() << "NaN accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.source(), project_file_.string());
        EXPECT_EQ(e.location().kind, InputLocation::Kind::byte_offset);
        EXPECT_GE(e.location().value, at);
    }
    EXPECT_THROW(api::read_project(dir_ / "absent.json"), IoError);
}

TEST_F(ProjectJson, ReloadedProjectEvaluatesToIdenticalFrames)
{
    // A target of 6 flat frames in memory; a paste with every parameter, fades and keys included.
    std::vector<TriangleMesh> frames(6, test::flat_grid(9, 4.0f));
    FrameStore store_a("flat", frames), store_b("flat", frames);
    PasteEdit paste{clip_, {}};
    paste.parameters.position = {awkward, 0.3f, 0.7f};
    paste.parameters.rotation = normalized(Quat{0.9f, 0.1f, 0.2f, 0.3f});
    paste.parameters.scale = {0.7f, 1.3f, 0.9f};
    paste.parameters.start_frame = 0.5f;
    paste.parameters.time_scale = 0.7f;
    paste.parameters.trajectory = {{1, {0.1f, -0.2f, 0.05f}}};
    paste.parameters.position_curve = {{{0.0f, {0, 0, 1}}, {2.0f, {awkward, 1, 1}}}, Interpolation::smooth};
    EditModel a(store_a);
    a.add(paste);
    api::write_project(project_file_, dir_ / "seq", 6, std::nullopt, a.edits());

    const api::Project p = api::read_project(project_file_);
    EditModel b(store_b);
    for (const Edit& e : p.edits) b.add(e);
    std::size_t shown = 0;
    for (std::size_t t = 0; t < 6; ++t) {
        const auto fa = a.frame(t), fb = b.frame(t);
        shown += fa->vertex_count() > frames[t].vertex_count();
        EXPECT_EQ(encode_mesh(*fa, MeshFormat::ply), encode_mesh(*fb, MeshFormat::ply)) << "frame " << t;
    }
    EXPECT_GT(shown, 2u) << "the paste shows in several frames";
}

TEST_F(ProjectJson, ExportWritesNamedFramesWithProgressAndRefusesBadRanges)
{
    std::vector<TriangleMesh> frames(5, test::flat_grid(5, 2.0f));
    FrameStore store("flat", frames);
    EditModel model(store);
    PasteEdit paste{clip_, {}};
    paste.parameters.position = {0, 0, 1};
    paste.parameters.start_frame = 1;
    model.add(paste);
    std::vector<std::pair<std::size_t, std::size_t>> progress;
    export_frames(model, 1, 3, MeshFormat::obj, dir_ / "out", {.on_progress = [&](std::size_t d, std::size_t n) { progress.push_back({d, n}); }, .threads = 2});
    EXPECT_FALSE(fs::exists(dir_ / "out" / "frame_0000.obj"));
    for (std::size_t t = 1; t <= 3; ++t) {
        const TriangleMesh m = read_mesh(dir_ / "out" / export_file_name(t, MeshFormat::obj));
        EXPECT_EQ(m.vertex_count(), model.frame(t)->vertex_count()) << t;
    }
    EXPECT_FALSE(fs::exists(dir_ / "out" / "frame_0004.obj"));
    ASSERT_FALSE(progress.empty());
    EXPECT_EQ(progress.back(), std::make_pair(std::size_t{3}, std::size_t{3}));
    EXPECT_EQ(export_file_name(12, MeshFormat::bobj), "frame_0012.bobj.gz");
    EXPECT_EQ(export_file_name(12345, MeshFormat::ply), "frame_12345.ply");
    EXPECT_THROW(export_frames(model, 3, 2, MeshFormat::obj, dir_ / "out"), UsageError);
    EXPECT_THROW(export_frames(model, 0, 5, MeshFormat::obj, dir_ / "out"), UsageError);
    EXPECT_THROW(export_frames(model, 0, 1, MeshFormat::stl, dir_ / "out"), UsageError);
    std::atomic<bool> cancel{true};
    EXPECT_THROW(export_frames(model, 0, 4, MeshFormat::ply, dir_ / "cancelled", {.cancel = &cancel}), CancelledError);
    EXPECT_FALSE(fs::exists(dir_ / "cancelled" / "frame_0000.ply"));
}

TEST_F(ProjectJson, TargetChecksumIsTheCrc32OfTheFrameNamesAndSizesAndRoundTrips)
{
    SequenceListing listing;
    listing.frames = {{0, dir_ / "seq" / "f_0000.ply", 120}, {1, dir_ / "seq" / "f_0001.ply", 7}};
    const std::string text = "f_0000.ply\t120\nf_0001.ply\t7\n";
    const auto crc = static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(text.data()), static_cast<uInt>(text.size())));
    EXPECT_EQ(api::listing_checksum(listing), crc);
    listing.frames[1].file_size = 8;
    EXPECT_NE(api::listing_checksum(listing), crc);

    const json j = api::project_json(dir_ / "seq", 6, std::nullopt, edits(), project_file_, 0x0badf00du);
    EXPECT_EQ(j["target"]["checksum"], "0badf00d");
    EXPECT_EQ(api::parse_project(j, project_file_).target_checksum, 0x0badf00du);
    EXPECT_FALSE(api::parse_project(saved(), project_file_).target_checksum.has_value()) << "optional: older projects have none";
    json bad = j;
    bad["target"]["checksum"] = "xyz";
    expect_refused(bad, "target.checksum", "8 hexadecimal digits");
}

TEST_F(ProjectJson, AVersionOneFileWithoutIdsIsStillRead)
{
    json j = saved();
    j["version"] = 1;
    for (json& e : j["edits"]) e.erase("id");
    const api::Project p = api::parse_project(j, project_file_);
    ASSERT_EQ(p.edits.size(), 3u);
    EXPECT_EQ(std::get<PasteEdit>(p.edits[0]).id, "");
    EXPECT_TRUE(std::get<PasteEdit>(p.edits[0]).parameters == every_field());
    EXPECT_EQ(std::get<CutEdit>(p.edits[1]).parts, std::get<CutEdit>(edits()[1]).parts);
}

TEST_F(ProjectJson, AnEditListRoundTripsThroughItsResolverWithFilesAsWritten)
{
    std::vector<Edit> list = edits();
    std::get<PasteEdit>(list[0]).clip.file = "c0000000000aa";  // a server clip id, not a path
    std::get<PasteEdit>(list[2]).clip.file = "c0000000000bb";
    const json j = api::edit_list_json(list);
    ASSERT_EQ(j.size(), 2u);
    ASSERT_EQ(j["clips"].size(), 2u);
    EXPECT_EQ(j["clips"][0]["file"], "c0000000000aa");
    std::vector<std::pair<std::string, std::uint32_t>> asked;
    const std::vector<Edit> back = api::parse_edit_list(
        j, 6,
        [&](const std::string& file, std::uint32_t checksum) {
            asked.emplace_back(file, checksum);
            ClipReference ref = clip_;
            ref.file = file;
            return ref;
        },
        "saved session");
    EXPECT_EQ(asked, (std::vector<std::pair<std::string, std::uint32_t>>{{"c0000000000aa", clip_.checksum}, {"c0000000000bb", clip_.checksum}}));
    ASSERT_EQ(back.size(), 3u);
    EXPECT_EQ(std::get<PasteEdit>(back[0]).id, "p1");
    EXPECT_EQ(std::get<PasteEdit>(back[0]).clip.file, "c0000000000aa");
    EXPECT_TRUE(std::get<PasteEdit>(back[0]).parameters == every_field());
    EXPECT_EQ(std::get<CutEdit>(back[1]).id, "cut2");
    EXPECT_EQ(api::edit_list_json(back), j);

    json bad = j;
    bad["edits"][1]["parts"][0]["frame"] = 6;  // the target has 6 frames
    try {
        api::parse_edit_list(bad, 6, [&](const std::string&, std::uint32_t) { return clip_; }, "saved session");
        ADD_FAILURE() << "a cut frame out of range was accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.source(), "saved session");
        EXPECT_NE(std::string(e.what()).find("edits[1].parts[0].frame"), std::string::npos) << e.what();
    }
    EXPECT_THROW(api::parse_edit_list(j, 6, [](const std::string& file, std::uint32_t) -> ClipReference {
                     throw NotFoundError("no clip " + file);
                 }, "saved session"),
                 NotFoundError);
}
