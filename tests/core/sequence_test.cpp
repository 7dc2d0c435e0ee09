#include "stsculpt/sequence/sequence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "stsculpt/error.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using namespace stsculpt;
using ::testing::HasSubstr;

namespace {

/// A fresh folder per test, removed afterwards.
class SequenceFolder : public ::testing::Test {
protected:
    void SetUp() override
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        root_ = fs::temp_directory_path() /
                ("stsculpt-seq-" + std::to_string(::getpid()) + "-" + info->name()) / "my-run";
        fs::remove_all(root_.parent_path());
        fs::create_directories(root_);
    }
    void TearDown() override { fs::remove_all(root_.parent_path()); }

    /// Writes `bytes` characters; listing must never look inside, so the content is arbitrary.
    fs::path touch(const std::string& name, std::size_t bytes = 5)
    {
        const fs::path p = root_ / name;
        std::ofstream(p, std::ios::binary) << std::string(bytes, 'x');
        return p;
    }

    std::vector<std::int64_t> numbers(const SequenceListing& l)
    {
        std::vector<std::int64_t> out;
        for (const auto& f : l.frames) out.push_back(f.number);
        return out;
    }

    /// The InputError message for a listing that must fail.
    std::string input_error(const std::string& source)
    {
        try {
            list_sequence(source);
        } catch (const InputError& e) {
            return e.what();
        }
        ADD_FAILURE() << "no InputError for " << source;
        return {};
    }

    fs::path root_;
};

} // namespace

TEST(FrameNumber, IsTheLastRunOfDigits)
{
    EXPECT_EQ(frame_number_of("fluid_mesh_0012.bobj.gz"), 12);
    EXPECT_EQ(frame_number_of("frame2_0007.ply"), 7);
    EXPECT_EQ(frame_number_of("take3_shot12_v0040.obj"), 40);
    EXPECT_EQ(frame_number_of("0.stl"), 0);
    EXPECT_EQ(frame_number_of("0000.off"), 0);
    EXPECT_EQ(frame_number_of("frame12"), 12);
    EXPECT_EQ(frame_number_of("9223372036854775807.obj"), 9223372036854775807LL);
    EXPECT_EQ(frame_number_of("mesh.obj"), std::nullopt);
    EXPECT_EQ(frame_number_of(""), std::nullopt);
    // One more than INT64_MAX cannot be a frame number; wrapping would collide with others.
    EXPECT_EQ(frame_number_of("9223372036854775808.obj"), std::nullopt);
}

TEST_F(SequenceFolder, OrdersByNumberNotByName)
{
    touch("frame_10.obj", 10);
    touch("frame_2.obj", 2);
    touch("frame_1.obj", 1);
    const SequenceListing l = list_sequence(root_.string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{1, 2, 10}));
    EXPECT_EQ(l.frames[0].path, root_ / "frame_1.obj");
    EXPECT_EQ(l.frames[1].path, root_ / "frame_2.obj");
    EXPECT_EQ(l.frames[2].path, root_ / "frame_10.obj");
    EXPECT_EQ(l.frames[0].file_size, 1u);
    EXPECT_EQ(l.frames[1].file_size, 2u);
    EXPECT_EQ(l.frames[2].file_size, 10u);
    EXPECT_EQ(l.format, MeshFormat::obj);
    EXPECT_EQ(l.name, "my-run");
    EXPECT_EQ(l.source, root_.string());
    ASSERT_EQ(l.gaps.size(), 1u);
    EXPECT_EQ(l.gaps[0].first, 3);
    EXPECT_EQ(l.gaps[0].last, 9);
}

TEST_F(SequenceFolder, NameIgnoresATrailingSeparator)
{
    touch("a_1.ply");
    EXPECT_EQ(list_sequence(root_.string() + "/").name, "my-run");
}

TEST_F(SequenceFolder, ReportsEveryGapAsARun)
{
    for (int n : {0, 1, 2, 5, 6, 9}) touch("f_" + std::to_string(n) + ".ply");
    const SequenceListing l = list_sequence(root_.string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{0, 1, 2, 5, 6, 9}));
    EXPECT_EQ(l.format, MeshFormat::ply);
    ASSERT_EQ(l.gaps.size(), 2u);
    EXPECT_EQ(l.gaps[0].first, 3);
    EXPECT_EQ(l.gaps[0].last, 4);
    EXPECT_EQ(l.gaps[1].first, 7);
    EXPECT_EQ(l.gaps[1].last, 8);
}

TEST_F(SequenceFolder, DigitsBeforeTheFrameNumberDoNotCount)
{
    touch("frame2_0007.ply");
    touch("frame2_0008.ply");
    const SequenceListing l = list_sequence(root_.string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{7, 8}));
    EXPECT_TRUE(l.gaps.empty());
}

TEST_F(SequenceFolder, CompoundExtension)
{
    touch("fluid_mesh_0012.bobj.gz");
    touch("fluid_mesh_0013.bobj.gz");
    const SequenceListing l = list_sequence(root_.string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{12, 13}));
    EXPECT_EQ(l.format, MeshFormat::bobj);
}

TEST_F(SequenceFolder, IgnoresHiddenNonMeshAndFolders)
{
    touch("frame_0001.obj");
    touch("frame_0002.obj");
    touch(".frame_0003.obj");  // hidden (editor swap files, macOS resource forks)
    touch("notes_0004.txt");
    touch("frame_0005.obj.bak");
    touch("frame_0006.png");
    fs::create_directory(root_ / "frame_0007.obj");
    touch("preview.obj");  // a mesh with no number is not a frame
    const SequenceListing l = list_sequence(root_.string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{1, 2}));
    EXPECT_TRUE(l.gaps.empty());
}

TEST_F(SequenceFolder, DuplicateNumbersNameBothFiles)
{
    touch("a_1.obj");
    touch("a_001.obj");
    touch("a_2.obj");
    const std::string message = input_error(root_.string());
    EXPECT_THAT(message, HasSubstr("a_1.obj"));
    EXPECT_THAT(message, HasSubstr("a_001.obj"));
}

TEST_F(SequenceFolder, MixedFormatsNameOneFileOfEach)
{
    touch("a_1.obj");
    touch("a_2.ply");
    touch("a_3.obj");
    const std::string message = input_error(root_.string());
    EXPECT_THAT(message, HasSubstr("mixed formats: a_1.obj is obj, a_2.ply is ply"));
}

TEST_F(SequenceFolder, EmptyFolderIsAnInputError)
{
    EXPECT_THROW(list_sequence(root_.string()), InputError);
    touch("readme.txt");
    touch(".hidden_0001.obj");
    EXPECT_THROW(list_sequence(root_.string()), InputError);
}

TEST_F(SequenceFolder, UnnumberedMeshesAreNamedWhenNothingElseIsThere)
{
    touch("rest.obj");
    EXPECT_THAT(input_error(root_.string()), HasSubstr("rest.obj"));
}

TEST_F(SequenceFolder, MissingFolderIsAnIoError)
{
    EXPECT_THROW(list_sequence((root_ / "nope").string()), IoError);
    EXPECT_THROW(list_sequence((root_ / "nope" / "frame_%04d.obj").string()), IoError);
    // A plain file is not a folder.
    EXPECT_THROW(list_sequence(touch("x_1.obj").string()), IoError);
}

TEST_F(SequenceFolder, ZeroPaddedPatternMatchesWhatPrintfWrites)
{
    touch("frame_0001.obj");
    touch("frame_0002.obj");
    touch("frame_12345.obj");  // %04d of 12345 overflows the width, as printf does
    touch("frame_001.obj");  // too short for %04d
    touch("frame_00012.obj");  // printf never writes a leading zero beyond the width
    touch("other_0003.obj");
    touch("frame_0004.ply");
    touch("frame_0005.obj.bak");
    const SequenceListing l = list_sequence((root_ / "frame_%04d.obj").string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{1, 2, 12345}));
    EXPECT_EQ(l.frames[2].path, root_ / "frame_12345.obj");
    EXPECT_EQ(l.name, "my-run");
    EXPECT_EQ(l.format, MeshFormat::obj);
    ASSERT_EQ(l.gaps.size(), 1u);
    EXPECT_EQ(l.gaps[0].first, 3);
    EXPECT_EQ(l.gaps[0].last, 12344);
}

TEST_F(SequenceFolder, PlainPatternTakesUnpaddedNumbersOnly)
{
    touch("f1.stl");
    touch("f2.stl");
    touch("f03.stl");
    touch("f10.stl");
    const SequenceListing l = list_sequence((root_ / "f%d.stl").string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{1, 2, 10}));
    EXPECT_EQ(l.format, MeshFormat::stl);
}

TEST_F(SequenceFolder, WidthPatternPadsWithSpaces)
{
    touch("f   7.off");
    touch("f0007.off");
    touch("f12345.off");
    const SequenceListing l = list_sequence((root_ / "f%4d.off").string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{7, 12345}));
}

TEST_F(SequenceFolder, PercentPercentIsALiteral)
{
    touch("100%_007.obj");
    touch("100_008.obj");
    const SequenceListing l = list_sequence((root_ / "100%%_%03d.obj").string());
    EXPECT_EQ(numbers(l), (std::vector<std::int64_t>{7}));
    EXPECT_EQ(l.frames[0].path, root_ / "100%_007.obj");
}

TEST_F(SequenceFolder, PatternWithNoMatchIsAnInputError)
{
    touch("frame_0001.obj");
    EXPECT_THROW(list_sequence((root_ / "shot_%04d.obj").string()), InputError);
}

TEST_F(SequenceFolder, MalformedPatternsAreUsageErrors)
{
    touch("frame_0001_0001.obj");
    EXPECT_THROW(list_sequence((root_ / "frame_%04d_%04d.obj").string()), UsageError);
    EXPECT_THROW(list_sequence((root_ / "frame_%s.obj").string()), UsageError);
    EXPECT_THROW(list_sequence((root_ / "frame_%04d.txt").string()), UsageError);
}

TEST_F(SequenceFolder, LimitsOnFramesAndBytesAreInclusiveAndNameTheirBound)
{
    for (int i = 1; i <= 3; ++i) touch("f" + std::to_string(i) + ".obj", 5);  // 3 frames, 15 bytes
    touch("notes.txt", 1000);  // not a frame: counts towards neither limit
    EXPECT_EQ(list_sequence(root_.string(), {.max_frames = 3, .max_total_bytes = 15}).frames.size(), 3u);
    try {
        list_sequence(root_.string(), {.max_frames = 2});
        ADD_FAILURE() << "no SequenceLimitError for 3 frames over a limit of 2";
    } catch (const SequenceLimitError& e) {
        EXPECT_EQ(e.limit(), SequenceLimitError::Limit::frames);
        EXPECT_EQ(e.bound(), 2u);
        EXPECT_THAT(e.problem(), HasSubstr("more than 2 frame files"));
    }
    try {
        list_sequence((root_ / "f%d.obj").string(), {.max_total_bytes = 14});
        ADD_FAILURE() << "no SequenceLimitError for 15 bytes over a limit of 14";
    } catch (const SequenceLimitError& e) {
        EXPECT_EQ(e.limit(), SequenceLimitError::Limit::total_bytes);
        EXPECT_EQ(e.bound(), 14u);
        EXPECT_THAT(e.problem(), HasSubstr("more than 14 bytes"));
    }
    // An InputError, so every caller that maps bad input maps this one too.
    EXPECT_THROW(list_sequence(root_.string(), {.max_frames = 1}), InputError);
}

TEST(SequenceRealData, SplashFlip64HasFrames1To48)
{
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    const fs::path folder = stsculpt::test::shared_data("splash-flip-64");
    const SequenceListing l = list_sequence(folder.string());
    ASSERT_EQ(l.frames.size(), 48u);
    for (std::size_t i = 0; i < 48; ++i) {
        EXPECT_EQ(l.frames[i].number, static_cast<std::int64_t>(i + 1));
        EXPECT_EQ(l.frames[i].file_size, fs::file_size(l.frames[i].path));
    }
    EXPECT_EQ(l.frames[0].path.filename(), "fluid_mesh_0001.bobj.gz");
    EXPECT_TRUE(l.gaps.empty());
    EXPECT_EQ(l.format, MeshFormat::bobj);
    EXPECT_EQ(l.name, "splash-flip-64");
}

TEST(SequenceRealData, OceanHas48PlyFrames)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    const SequenceListing l = list_sequence(stsculpt::test::shared_data("ocean-tessendorf").string());
    ASSERT_EQ(l.frames.size(), 48u);
    EXPECT_EQ(l.frames.front().number, 1);
    EXPECT_EQ(l.frames.back().number, 48);
    EXPECT_TRUE(l.gaps.empty());
    EXPECT_EQ(l.format, MeshFormat::ply);
}

TEST(SequenceRealData, PatternOverRealData)
{
    const fs::path pattern = stsculpt::test::repo_data("splash-flip-32") / "fluid_mesh_%04d.bobj.gz";
    const SequenceListing l = list_sequence(pattern.string());
    EXPECT_EQ(l.frames.size(), 30u);
    EXPECT_EQ(l.name, "splash-flip-32");
}
