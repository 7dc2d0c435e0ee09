// `stsculpt detect`, `pick`, `copy`, `clip info` and `clip stamps` end to end through cli::run on
// the real quarter-resolution splash (../shared/data/splash-flip-32).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "cli_harness.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/frame_store.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using stsculpt::test::CliResult;
using stsculpt::test::run_cli;

namespace {

class CliClip : public ::testing::Test {
protected:
    void SetUp() override { setenv("MESA_SHADER_CACHE_DISABLE", "true", 1); }
    stsculpt::test::TempDir tmp_{"stsculpt_cli_clip_"};
    const fs::path dir_ = tmp_.path();
    const std::string seq_ = stsculpt::test::repo_data("splash-flip-32").string();

    /// `stsculpt detect SEQ --json`, parsed; a failed run or a non-array is a test failure.
    nlohmann::json detect_features() const
    {
        const CliResult detect = run_cli({"detect", seq_, "--json"});
        EXPECT_EQ(detect.code, 0) << detect.err;
        const auto features = nlohmann::json::parse(detect.out);
        EXPECT_TRUE(features.is_array());
        return features;
    }
};

} // namespace

TEST_F(CliClip, DetectCopyInfoStampsAndCut)
{
    const auto features = detect_features();
    ASSERT_FALSE(features.empty());
    // The longest feature.
    nlohmann::json longest = features[0];
    for (const auto& f : features)
        if (f["end"].get<int>() - f["start"].get<int>() > longest["end"].get<int>() - longest["start"].get<int>()) longest = f;
    const int frames = longest["end"].get<int>() - longest["start"].get<int>() + 1;
    ASSERT_EQ(int(longest["frames"].size()), frames);

    const std::string clip = (dir_ / "wave.stsclip").string();
    const CliResult copy = run_cli({"copy", seq_, "--feature", std::to_string(longest["id"].get<long long>()), "--out", clip,
                                    "--cut", "--cut-out", (dir_ / "cut").string()});
    ASSERT_EQ(copy.code, 0) << copy.err;
    EXPECT_NE(copy.err.find("stamps: "), std::string::npos) << "the program says which rasterizer it used";

    const CliResult info = run_cli({"clip", "info", clip, "--json"});
    ASSERT_EQ(info.code, 0) << info.err;
    const auto j = nlohmann::json::parse(info.out);
    EXPECT_EQ(j["frames"], frames);
    EXPECT_EQ(j["start"], longest["start"]);
    EXPECT_EQ(j["end"], longest["end"]);
    EXPECT_EQ(j["representations"]["mesh"].get<int>() + j["representations"]["differential"].get<int>() +
                  j["representations"]["stitched_mesh"].get<int>() + j["representations"]["relative_mesh"].get<int>(),
              frames);
    EXPECT_EQ(j["representations"]["stitched_mesh"], 0) << "copy writes no stitched mesh since version 1.2";
    EXPECT_EQ(j["representation"], "auto");
    // Per frame: its representation, why, and for open parts the round trip measured at copy time
    // (the stored representation's never worse than the stamp's).
    ASSERT_EQ(j["features"].size(), 1u);
    ASSERT_EQ(int(j["features"][0]["frames"].size()), frames);
    int relative = 0;
    for (const auto& fr : j["features"][0]["frames"]) {
        relative += fr["kind"] == "relative_mesh";
        EXPECT_FALSE(fr["reason"].get<std::string>().empty());
        if (fr["kind"] == "mesh") {
            EXPECT_TRUE(fr["stamp_error"].is_null());
        } else if (!fr["stamp_error"].is_null()) {
            EXPECT_LE(fr["round_trip_error"].get<double>(), fr["stamp_error"].get<double>());
        }
    }
    EXPECT_EQ(j["representations"]["relative_mesh"], relative);
    int closed = 0;
    for (const auto& f : longest["frames"]) closed += f["closed"].get<bool>();
    EXPECT_EQ(j["representations"]["mesh"], closed);
    // The base (anchor): within the clip's extent, and the clip stands up.
    ASSERT_EQ(j["bbox"]["min"].size(), 3u);
    for (int c = 0; c < 2; ++c) {
        EXPECT_GE(j["anchor"][c].get<double>(), j["bbox"]["min"][c].get<double>());
        EXPECT_LE(j["anchor"][c].get<double>(), j["bbox"]["max"][c].get<double>());
    }
    EXPECT_GT(j["up"][2].get<double>(), 0.9);

    // --representation stamps (as --stamps-only): every open frame a stamp, and the text says why.
    const std::string stamp_clip = (dir_ / "stamped.stsclip").string();
    ASSERT_EQ(run_cli({"copy", seq_, "--feature", std::to_string(longest["id"].get<long long>()), "--out", stamp_clip,
                       "--representation", "stamps"})
                  .code,
              0);
    const auto s = nlohmann::json::parse(run_cli({"clip", "info", stamp_clip, "--json"}).out);
    EXPECT_EQ(s["representation"], "stamps");
    EXPECT_EQ(s["representations"]["differential"].get<int>() + s["representations"]["mesh"].get<int>(), frames);
    const CliResult text = run_cli({"clip", "info", stamp_clip});
    EXPECT_NE(text.out.find("stamps asked for"), std::string::npos) << text.out;
    EXPECT_EQ(run_cli({"copy", seq_, "--feature", "1", "--out", stamp_clip, "--representation", "wavy"}).code, 2);

    const CliResult stamps = run_cli({"clip", "stamps", clip, "--out", (dir_ / "stamps").string()});
    ASSERT_EQ(stamps.code, 0) << stamps.err;
    EXPECT_TRUE(fs::exists(dir_ / "stamps" / "thumbnail.png"));
    std::size_t exr = 0;
    for (const auto& e : fs::directory_iterator(dir_ / "stamps")) exr += e.path().extension() == ".exr";
    // Three images per stamp; a differential frame of a part without a triangle of its own is an
    // empty stamp (no stamp_error) and has none.
    std::size_t stamped = 0;
    for (const auto& fr : j["features"][0]["frames"]) stamped += fr["kind"] == "differential" && !fr["stamp_error"].is_null();
    EXPECT_EQ(exr, 3u * stamped);

    // --cut wrote the whole sequence, readable by `info`, with the same frame count.
    const CliResult cut_info = run_cli({"info", (dir_ / "cut").string(), "--json"});
    ASSERT_EQ(cut_info.code, 0) << cut_info.err;
    const CliResult input_info = run_cli({"info", seq_, "--json"});
    EXPECT_EQ(nlohmann::json::parse(cut_info.out)["frames"], nlohmann::json::parse(input_info.out)["frames"]);
}

TEST_F(CliClip, DetectJsonHasEveryFieldOfTheFeatureList)
{
    // cli.md: JSON like GET /animations/{id}/features,
    // [{"id","start","end","frames":[{"t","vertices","closed","center":[x,y,z],"area","volume"}]}].
    const auto features = detect_features();
    ASSERT_FALSE(features.empty());
    for (const auto& f : features) {
        ASSERT_TRUE(f["id"].is_number_unsigned()) << f.dump();
        ASSERT_TRUE(f["start"].is_number_unsigned());
        ASSERT_TRUE(f["end"].is_number_unsigned());
        const auto start = f["start"].get<std::size_t>(), end = f["end"].get<std::size_t>();
        ASSERT_LE(start, end);
        ASSERT_EQ(f["frames"].size(), end - start + 1);
        for (std::size_t k = 0; k < f["frames"].size(); ++k) {
            const auto& fr = f["frames"][k];
            EXPECT_EQ(fr["t"], start + k);
            EXPECT_GT(fr["vertices"].get<std::size_t>(), 0u);
            EXPECT_TRUE(fr["closed"].is_boolean());
            ASSERT_EQ(fr["center"].size(), 3u);
            EXPECT_TRUE(fr["area"].is_number());
            EXPECT_TRUE(fr["volume"].is_number());
        }
    }
}

TEST_F(CliClip, PickReportsTheFeatureOfAVertex)
{
    // The highest vertex of frame 0 is the top of the falling drop (the data README: a drop falls
    // into a pool), found here from the geometry; detection makes the drop a closed feature.
    stsculpt::FrameStore store(stsculpt::list_sequence(seq_));
    const stsculpt::TriangleMesh& mesh = *store.frame(0)->mesh;
    std::uint32_t top = 0;
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
        if (mesh.positions[v].z > mesh.positions[top].z) top = v;

    const CliResult pick = run_cli({"pick", seq_, "--frame", "0", "--vertex", std::to_string(top), "--json"});
    ASSERT_EQ(pick.code, 0) << pick.err;
    const auto j = nlohmann::json::parse(pick.out);
    // cli.md: JSON like POST /pick, {"feature":id|null,"vertex":i,"start":s,"end":e,"hidden":null}.
    EXPECT_EQ(j.size(), 5u) << j.dump();
    EXPECT_TRUE(j["hidden"].is_null()) << "the drop is no boundary";
    EXPECT_EQ(j["vertex"], top);
    ASSERT_TRUE(j["feature"].is_number_unsigned()) << j.dump();
    const auto features = detect_features();
    const auto drop = std::ranges::find_if(features, [&](const nlohmann::json& f) { return f["id"] == j["feature"]; });
    ASSERT_NE(drop, features.end()) << "the picked id is one of detect's";
    EXPECT_EQ(j["start"], (*drop)["start"]);
    EXPECT_EQ(j["end"], (*drop)["end"]);
    EXPECT_EQ(j["start"], 0);
    EXPECT_TRUE((*drop)["frames"][0]["closed"].get<bool>()) << "the drop in the air is closed";

    // The plain text names the same feature.
    const CliResult text = run_cli({"pick", seq_, "--frame", "0", "--vertex", std::to_string(top)});
    EXPECT_NE(text.out.find("feature " + std::to_string(j["feature"].get<long long>())), std::string::npos) << text.out;

    // Out of range: the frame is a usage error naming the frame count, checked before any
    // detection (no progress printed); a vertex out of range is an input error (exit 1).
    const CliResult frame = run_cli({"pick", seq_, "--frame", std::to_string(store.frame_count()), "--vertex", "0"});
    EXPECT_EQ(frame.code, 2);
    EXPECT_NE(frame.err.find("has " + std::to_string(store.frame_count()) + " frames"), std::string::npos) << frame.err;
    EXPECT_EQ(frame.err.find("detecting"), std::string::npos) << "detection ran before the frame check: " << frame.err;
    const CliResult vertex = run_cli({"pick", seq_, "--frame", "0", "--vertex", "99999999"});
    EXPECT_EQ(vertex.code, 1);
    EXPECT_NE(vertex.err.find(std::to_string(mesh.vertex_count()) + " vertices"), std::string::npos) << vertex.err;
    EXPECT_EQ(run_cli({"pick", seq_, "--frame", "0"}).code, 2);
}

TEST_F(CliClip, UsageAndInputErrors)
{
    EXPECT_EQ(run_cli({"copy", seq_, "--feature", "1", "--frame", "0", "--vertex", "0", "--out", "x"}).code, 2);
    EXPECT_EQ(run_cli({"copy", seq_, "--feature", "1", "--out", "x", "--cut"}).code, 2);
    // copy checks --frame and --vertex before detecting every frame too, and writes nothing.
    const fs::path never = dir_ / "never.stsclip";
    const CliResult late_frame = run_cli({"copy", seq_, "--frame", "100000", "--vertex", "0", "--out", never.string()});
    EXPECT_EQ(late_frame.code, 2);
    EXPECT_NE(late_frame.err.find("--frame 100000 out of range"), std::string::npos) << late_frame.err;
    EXPECT_EQ(late_frame.err.find("detecting"), std::string::npos) << "detection ran before the frame check";
    const CliResult late_vertex = run_cli({"copy", seq_, "--frame", "0", "--vertex", "99999999", "--out", never.string()});
    EXPECT_EQ(late_vertex.code, 1);
    EXPECT_NE(late_vertex.err.find("--vertex 99999999 out of range"), std::string::npos) << late_vertex.err;
    EXPECT_EQ(late_vertex.err.find("detecting"), std::string::npos) << "detection ran before the vertex check";
    EXPECT_FALSE(fs::exists(never));
    EXPECT_EQ(run_cli({"clip", "frobnicate", "x"}).code, 2);
    const fs::path bad = dir_ / "bad.stsclip";
    std::ofstream(bad) << "not a clip";
    const CliResult info = run_cli({"clip", "info", bad.string()});
    EXPECT_EQ(info.code, 1);
    EXPECT_NE(info.err.find("bad.stsclip"), std::string::npos) << info.err;
    const fs::path params = dir_ / "params.json";
    std::ofstream(params) << "{\"beta\": \"ten\"}";
    const CliResult wrong = run_cli({"detect", seq_, "--params", params.string()});
    EXPECT_EQ(wrong.code, 1);
    EXPECT_NE(wrong.err.find("beta"), std::string::npos) << wrong.err;
    std::ofstream(params) << "{\"beta\": ";
    EXPECT_EQ(run_cli({"detect", seq_, "--params", params.string()}).code, 1);
}

TEST_F(CliClip, TheDomainsBoundaryIsFoldedUnlessAskedFor)
{
    // The demo's tank: its wall meniscus is the boundary feature. detect lists it only with
    // --include-boundary (or --all), most salient first; pick and copy at one of its vertices
    // name it only with --include-boundary.
    const CliResult all_run = run_cli({"detect", seq_, "--json", "--all"});
    ASSERT_EQ(all_run.code, 0) << all_run.err;
    const auto all = nlohmann::json::parse(all_run.out);
    const auto offered = detect_features();
    EXPECT_LT(offered.size(), all.size());
    for (const auto& f : offered) {
        EXPECT_FALSE(f["boundary"].get<bool>());
        EXPECT_FALSE(f["noise"].get<bool>());
    }
    for (std::size_t i = 1; i < all.size(); ++i) EXPECT_LT(all[i - 1]["rank"], all[i]["rank"]);
    const auto wall = std::ranges::find_if(all, [](const nlohmann::json& f) { return f["boundary"].get<bool>(); });
    ASSERT_NE(wall, all.end());
    EXPECT_EQ((*wall)["label"], "boundary");
    const auto with_boundary = nlohmann::json::parse(run_cli({"detect", seq_, "--json", "--include-boundary"}).out);
    EXPECT_TRUE(std::ranges::any_of(with_boundary, [&](const nlohmann::json& f) { return f["id"] == (*wall)["id"]; }));

    // A vertex of it on frame 0, found with the library the CLI runs.
    stsculpt::FrameStore store(stsculpt::list_sequence(seq_));
    stsculpt::FeatureDetector detector(store);
    detector.detect({});
    const std::vector<std::int32_t> labels = detector.feature_labels(0);
    const auto v = std::ranges::find(labels, (*wall)["index"].get<std::int32_t>());
    ASSERT_NE(v, labels.end());
    ASSERT_EQ(detector.features()[std::size_t(*v)].id, (*wall)["id"]);
    const std::string vertex = std::to_string(v - labels.begin());
    const auto hidden = nlohmann::json::parse(run_cli({"pick", seq_, "--frame", "0", "--vertex", vertex, "--json"}).out);
    EXPECT_TRUE(hidden["feature"].is_null());
    EXPECT_EQ(hidden["hidden"]["feature"], (*wall)["id"]);
    const auto shown = nlohmann::json::parse(run_cli({"pick", seq_, "--frame", "0", "--vertex", vertex, "--json", "--include-boundary"}).out);
    EXPECT_EQ(shown["feature"], (*wall)["id"]);
    const CliResult text = run_cli({"pick", seq_, "--frame", "0", "--vertex", vertex});
    EXPECT_NE(text.out.find("only the domain's boundary"), std::string::npos) << text.out;
    const CliResult copy = run_cli({"copy", seq_, "--frame", "0", "--vertex", vertex, "--out", (dir_ / "wall.stsclip").string()});
    EXPECT_EQ(copy.code, 1);
    EXPECT_NE(copy.err.find("--include-boundary"), std::string::npos) << copy.err;
    const CliResult listing = run_cli({"detect", seq_});
    EXPECT_NE(listing.out.find(" boundary (the domain's walls)"), std::string::npos) << listing.out;
    EXPECT_NE(listing.out.find("aggregation connected"), std::string::npos) << listing.out;
}
