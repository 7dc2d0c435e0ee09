// `stsculpt generate` end to end through cli::run, read back with `stsculpt info --json`: frame
// counts and per-frame vertex/face counts known by construction of the grids.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <set>
#include <utility>
#include <vector>

#include "cli_harness.h"
#include "stsculpt/io/mesh_io.h"

namespace fs = std::filesystem;
using stsculpt::test::CliResult;
using stsculpt::test::run_cli;
using stsculpt::test::TempDir;

namespace {

nlohmann::json info_json(const fs::path& dir)
{
    const CliResult r = run_cli({"info", dir.string(), "--json"});
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out);
}

} // namespace

TEST(CliGenerate, PlaneFramesReadBackWithTheirGridCounts)
{
    TempDir tmp;
    const fs::path dir = tmp.path() / "plane";
    const CliResult r = run_cli({"generate", "plane", "--frames", "3", "--out", dir.string(), "--size", "4",
                                 "--resolution", "9", "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["frames"], 3);
    EXPECT_EQ(j["format"], "ply");
    EXPECT_EQ(j["out"], dir.string());
    EXPECT_EQ(j["vertices"], 81);
    EXPECT_EQ(j["faces"], 128);
    EXPECT_TRUE(fs::exists(dir / "frame_0000.ply"));
    EXPECT_TRUE(fs::exists(dir / "frame_0002.ply"));

    const auto info = info_json(dir);
    EXPECT_EQ(info["frames"], 3);
    ASSERT_EQ(info["frame_info"].size(), 3u);
    for (const auto& f : info["frame_info"]) {
        EXPECT_EQ(f["vertices"], 9 * 9);
        EXPECT_EQ(f["faces"], 2 * 8 * 8);
    }
    EXPECT_EQ(info["bbox"]["min"], nlohmann::json::parse("[-2.0, -2.0, 0.0]"));
    EXPECT_EQ(info["bbox"]["max"], nlohmann::json::parse("[2.0, 2.0, 0.0]"));
}

TEST(CliGenerate, OceanInEveryFormat)
{
    TempDir tmp;
    for (const std::string format : {"obj", "ply", "bobj"}) {
        const fs::path dir = tmp.path() / format;
        const CliResult r = run_cli({"generate", "ocean", "--frames", "2", "--out", dir.string(), "--resolution", "16",
                                     "--format", format, "--wind-speed", "8", "--wind-direction", "30",
                                     "--choppiness", "0.5", "--seed", "7", "--fps", "30", "--json"});
        ASSERT_EQ(r.code, 0) << format << ": " << r.err;
        EXPECT_FALSE(r.err.empty());  // progress on stderr
        const auto j = nlohmann::json::parse(r.out);
        EXPECT_EQ(j["format"], format);
        EXPECT_EQ(j["vertices"], 17 * 17);
        EXPECT_EQ(j["faces"], 2 * 16 * 16);
        const auto info = info_json(dir);
        EXPECT_EQ(info["frames"], 2);
        for (const auto& f : info["frame_info"]) {
            EXPECT_EQ(f["vertices"], 17 * 17) << format;
            EXPECT_EQ(f["faces"], 2 * 16 * 16) << format;
        }
    }
    EXPECT_TRUE(fs::exists(tmp.path() / "bobj" / "frame_0001.bobj.gz"));
    EXPECT_TRUE(fs::exists(tmp.path() / "obj" / "frame_0001.obj"));
}

TEST(CliGenerate, SameSeedSameFilesOtherSeedOtherFiles)
{
    TempDir tmp;
    auto generate = [&](const std::string& name, const std::string& seed) {
        const CliResult r = run_cli({"generate", "ocean", "--frames", "1", "--out", (tmp.path() / name).string(),
                                     "--resolution", "8", "--seed", seed});
        EXPECT_EQ(r.code, 0) << r.err;
        return stsculpt::read_file_bytes(tmp.path() / name / "frame_0000.ply");
    };
    const auto a = generate("a", "3"), b = generate("b", "3"), c = generate("c", "4");
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

TEST(CliGenerate, UsageErrorsExitTwo)
{
    TempDir tmp;
    const std::string out = (tmp.path() / "x").string();
    EXPECT_EQ(run_cli({"generate"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "cube", "--frames", "2", "--out", out}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--out", out}).code, 2);                    // no --frames
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2"}).code, 2);                 // no --out
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "0", "--out", out}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2", "--out", out, "--size", "-1"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2", "--out", out, "--size", "abc"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2", "--out", out, "--resolution", "1"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2", "--out", out, "--format", "stl"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "2", "--out", out, "--seed", "1"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--resolution", "48"}).code, 2);
    const CliResult calm = run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--wind-speed", "0"});
    EXPECT_EQ(calm.code, 2);
    EXPECT_NE(calm.err.find("wind_speed must be finite and > 0, got 0"), std::string::npos) << calm.err;
    EXPECT_EQ(calm.err.find("0.000000"), std::string::npos) << calm.err;  // the value as given, not padded
    EXPECT_EQ(run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--choppiness", "-1"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--fps", "0"}).code, 2);
    EXPECT_EQ(run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--seed", "-1"}).code, 2);
    const CliResult bogus = run_cli({"generate", "ocean", "--frames", "2", "--out", out, "--bogus", "1"});
    EXPECT_EQ(bogus.code, 2);
    EXPECT_NE(bogus.err.find("--bogus"), std::string::npos);
    // Nothing was written by a refused command.
    EXPECT_FALSE(fs::exists(out));
}

TEST(CliGenerate, SubdividedFramesOfTheDemoRepeatAsLinksWithLoopsCounts)
{
    // Two demo frames, one level, five frames out: frames 2 and 4 repeat frame 0, frame 3 frame 1.
    // Each frame has V + E vertices and 4 F faces of its input (E counted here), as one Loop level
    // gives on a mesh OpenMesh takes whole.
    TempDir tmp;
    const fs::path source = tmp.path() / "source";
    fs::create_directories(source);
    const fs::path demo = fs::path(STSCULPT_SOURCE_DIR) / "deploy" / "demo" / "splash-flip-32";
    const std::vector<fs::path> inputs = {demo / "fluid_mesh_0001.bobj.gz", demo / "fluid_mesh_0002.bobj.gz"};
    for (const fs::path& p : inputs) fs::copy_file(p, source / p.filename());

    const fs::path out = tmp.path() / "out";
    const CliResult r = run_cli({"generate", "subdivided", "--source", source.string(), "--levels", "1", "--frames", "5",
                                 "--out", out.string(), "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["frames"], 5);
    EXPECT_EQ(j["distinct_frames"], 2);
    EXPECT_EQ(j["faces_refused"], 0);
    const auto info = info_json(out);
    ASSERT_EQ(info["frame_info"].size(), 5u);
    for (std::size_t t = 0; t < 5; ++t) {
        const stsculpt::TriangleMesh input = stsculpt::read_mesh(inputs[t % 2]);
        std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
        for (const auto& f : input.triangles)
            for (int c = 0; c < 3; ++c) edges.insert(std::minmax(f[c], f[(c + 1) % 3]));
        EXPECT_EQ(info["frame_info"][t]["vertices"], input.vertex_count() + edges.size()) << "frame " << t;
        EXPECT_EQ(info["frame_info"][t]["faces"], 4 * input.face_count()) << "frame " << t;
    }
    EXPECT_TRUE(fs::equivalent(out / "frame_0000.ply", out / "frame_0004.ply"));
    EXPECT_TRUE(fs::equivalent(out / "frame_0001.ply", out / "frame_0003.ply"));

    // Options of the other kinds, and the other kinds given subdivided's, are usage errors.
    EXPECT_EQ(run_cli({"generate", "subdivided", "--source", source.string(), "--levels", "1", "--size", "2", "--out", out.string()}).code, 2);
    EXPECT_EQ(run_cli({"generate", "subdivided", "--levels", "1", "--out", out.string()}).code, 2);
    EXPECT_EQ(run_cli({"generate", "subdivided", "--source", source.string(), "--levels", "7", "--out", out.string()}).code, 2);
    EXPECT_EQ(run_cli({"generate", "plane", "--frames", "1", "--levels", "1", "--out", out.string()}).code, 2);
}
