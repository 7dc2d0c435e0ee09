// `stsculpt info` end to end through cli::run: text and JSON output, exit codes, error messages.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "cli_harness.h"

namespace fs = std::filesystem;
using stsculpt::test::CliResult;
using stsculpt::test::run_cli;
using stsculpt::test::TempDir;

namespace {

// An OBJ "strip" of n quads: 2n + 2 vertices and 2n triangles, known by construction.
void write_strip(const fs::path& file, int quads, float z)
{
    std::ofstream f(file);
    for (int i = 0; i <= quads; ++i) f << "v " << i << " 0 " << z << "\nv " << i << " 1 " << z << "\n";
    for (int i = 0; i < quads; ++i) f << "f " << 2 * i + 1 << " " << 2 * i + 3 << " " << 2 * i + 4 << " " << 2 * i + 2 << "\n";
}

} // namespace

TEST(CliInfo, JsonMatchesFramesWrittenByTheTest)
{
    TempDir dir;
    // Frame numbers 1, 2, 3, 5 (gap at 4), written in an order unlike their numbers.
    write_strip(dir.path() / "wave_0005.obj", 4, 3.0f);
    write_strip(dir.path() / "wave_0001.obj", 1, 0.0f);
    write_strip(dir.path() / "wave_0003.obj", 3, 2.0f);
    write_strip(dir.path() / "wave_0002.obj", 2, 1.0f);
    const CliResult r = run_cli({"info", dir.path().string(), "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["frames"], 4);
    ASSERT_EQ(j["frame_info"].size(), 4u);
    const int quads[] = {1, 2, 3, 4};
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(j["frame_info"][i]["vertices"], 2 * quads[i] + 2) << i;
        EXPECT_EQ(j["frame_info"][i]["faces"], 2 * quads[i]) << i;
    }
    EXPECT_EQ(j["bbox"]["min"], nlohmann::json::parse("[0.0, 0.0, 0.0]"));
    EXPECT_EQ(j["bbox"]["max"], nlohmann::json::parse("[4.0, 1.0, 3.0]"));
    ASSERT_EQ(j["gaps"].size(), 1u);
    EXPECT_EQ(j["gaps"][0], nlohmann::json::parse("[4, 4]"));
    EXPECT_EQ(j["revision"], 0);
}

TEST(CliInfo, TextOutputNamesFramesAndGaps)
{
    TempDir dir;
    write_strip(dir.path() / "f_1.obj", 1, 0);
    write_strip(dir.path() / "f_4.obj", 1, 0);
    const CliResult r = run_cli({"info", dir.path().string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("2 frames"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("gaps: 2-3"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("f_4.obj"), std::string::npos) << r.out;
}

TEST(CliInfo, PrintfPattern)
{
    TempDir dir;
    write_strip(dir.path() / "run_0001.obj", 1, 0);
    write_strip(dir.path() / "run_0002.obj", 2, 0);
    write_strip(dir.path() / "other_0001.obj", 3, 0);
    const CliResult r = run_cli({"info", (dir.path() / "run_%04d.obj").string(), "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["frames"], 2);
}

TEST(CliInfo, UsageErrorsExitTwo)
{
    EXPECT_EQ(run_cli({}).code, 2);
    EXPECT_EQ(run_cli({"frobnicate"}).code, 2);
    const CliResult no_seq = run_cli({"info"});
    EXPECT_EQ(no_seq.code, 2);
    EXPECT_NE(no_seq.err.find("SEQ"), std::string::npos);
    const CliResult bad_option = run_cli({"info", "x", "--bogus"});
    EXPECT_EQ(bad_option.code, 2);
    EXPECT_NE(bad_option.err.find("--bogus"), std::string::npos);
    EXPECT_EQ(run_cli({"--help"}).code, 0);
}

TEST(CliInfo, FailuresExitOneAndNameTheFile)
{
    TempDir dir;
    const CliResult missing = run_cli({"info", (dir.path() / "nope").string()});
    EXPECT_EQ(missing.code, 1);
    EXPECT_NE(missing.err.find("nope"), std::string::npos) << missing.err;

    write_strip(dir.path() / "s_1.obj", 1, 0);
    {
        std::ofstream f(dir.path() / "s_2.obj");
        f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";  // index out of range
    }
    const CliResult bad = run_cli({"info", dir.path().string()});
    EXPECT_EQ(bad.code, 1);
    EXPECT_NE(bad.err.find("s_2.obj"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("line 4"), std::string::npos) << bad.err;
}

TEST(CliInfo, MixedFormatsRefused)
{
    TempDir dir;
    write_strip(dir.path() / "m_1.obj", 1, 0);
    { std::ofstream f(dir.path() / "m_2.off"); f << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"; }
    const CliResult r = run_cli({"info", dir.path().string()});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("m_1.obj"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("m_2.off"), std::string::npos) << r.err;
}
