// `stsculpt preview` end to end through cli::run: the falling drop of the repository's
// splash-flip-32 pasted on a generated plane, drawn as a contact sheet; the sheet's size, that the
// paste shows where it was placed, and the usage errors.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "cli_harness.h"
#include "stsculpt/sequence/frame_store.h"
#include "test_data.h"

namespace fs = std::filesystem;
using stsculpt::test::CliResult;
using stsculpt::test::run_cli;

namespace {

/// A PNG as 8-bit RGB rows, top row first (as OpenImageIO reads it).
struct Picture {
    int width = 0, height = 0, channels = 0;
    std::vector<unsigned char> pixels;
    const unsigned char* at(int x, int y) const { return &pixels[(std::size_t(y) * width + x) * channels]; }
};

Picture read_png(const fs::path& path)
{
    Picture p;
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) return p;
    const OIIO::ImageSpec& spec = in->spec();
    p.width = spec.width, p.height = spec.height, p.channels = spec.nchannels;
    p.pixels.resize(std::size_t(p.width) * p.height * p.channels);
    if (!in->read_image(0, 0, 0, p.channels, OIIO::TypeDesc::UINT8, p.pixels.data())) p.pixels.clear();
    return p;
}

/// Pixels of one tile (column c, row r of a sheet with `gap`-pixel borders) that differ between
/// two sheets of the same size.
std::size_t differing(const Picture& a, const Picture& b, int c, int r, int w, int h, int gap)
{
    std::size_t n = 0;
    const int x0 = gap + c * (w + gap), y0 = gap + r * (h + gap);
    for (int y = y0; y < y0 + h; ++y)
        for (int x = x0; x < x0 + w; ++x)
            for (int k = 0; k < 3; ++k)
                if (std::abs(int(a.at(x, y)[k]) - int(b.at(x, y)[k])) > 8) {
                    ++n;
                    break;
                }
    return n;
}

class CliPreview : public ::testing::Test {
protected:
    void SetUp() override
    {
        setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
        const std::string seq = stsculpt::test::repo_data("splash-flip-32").string();
        ASSERT_EQ(run_cli({"generate", "plane", "--size", "2", "--resolution", "81", "--frames", "31", "--out", plane_.string()}).code, 0);
        // The falling drop: the highest vertex of frame 5 is on it.
        stsculpt::FrameStore store(stsculpt::list_sequence(seq));
        const stsculpt::TriangleMesh& m = *store.frame(5)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
            if (m.positions[v].z > m.positions[top].z) top = v;
        const CliResult copy = run_cli({"copy", seq, "--frame", "5", "--vertex", std::to_string(top), "--out", clip_.string()});
        ASSERT_EQ(copy.code, 0) << copy.err;
        // The same target with and without the paste showing: the second project's paste starts
        // after the target's last frame.
        ASSERT_EQ(run_cli({"paste", "--project", project_.string(), "--target", plane_.string(), "--clip", clip_.string(), "--position",
                           "0.3,0.2,0", "--start-frame", "0"})
                      .code,
                  0);
        ASSERT_EQ(run_cli({"paste", "--project", away_.string(), "--target", plane_.string(), "--clip", clip_.string(), "--position",
                           "0.3,0.2,0", "--start-frame", "1000"})
                      .code,
                  0);
    }

    stsculpt::test::TempDir tmp_{"stsculpt_cli_preview_"};
    const fs::path plane_ = tmp_.path() / "plane", clip_ = tmp_.path() / "drop.stsclip";
    const fs::path project_ = tmp_.path() / "p.json", away_ = tmp_.path() / "away.json";
};

} // namespace

TEST_F(CliPreview, DrawsTheEditedFramesAsASheetWithThePasteInView)
{
    const fs::path sheet = tmp_.path() / "sheet.png", empty = tmp_.path() / "empty.png";
    const std::vector<std::string> view = {"--frames", "0-10", "--every", "5", "--columns", "2", "--size", "160x120", "--whole"};
    std::vector<std::string> args = {"preview", "--project", project_.string(), "--out", sheet.string()};
    args.insert(args.end(), view.begin(), view.end());
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("3 frames (0-10 every 5)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(sheet.string()), std::string::npos) << r.out;
    args[2] = away_.string(), args[4] = empty.string();
    ASSERT_EQ(run_cli(args).code, 0);

    // Two columns, two rows (3 pictures), 4-pixel borders around each 160x120 tile.
    const Picture a = read_png(sheet), b = read_png(empty);
    ASSERT_FALSE(a.pixels.empty());
    ASSERT_FALSE(b.pixels.empty());
    EXPECT_EQ(a.width, 2 * 160 + 3 * 4);
    EXPECT_EQ(a.height, 2 * 120 + 3 * 4);
    EXPECT_GE(a.channels, 3);
    // The same camera (--whole: the target's first frame): the drop shows in frame 0, and nothing
    // differs in the unused fourth tile.
    EXPECT_GT(differing(a, b, 0, 0, 160, 120, 4), 20u) << "the pasted drop is drawn";
    EXPECT_EQ(differing(a, b, 1, 1, 160, 120, 4), 0u);
}

TEST_F(CliPreview, RefusesWhatItCannotDraw)
{
    const std::string out = (tmp_.path() / "x.png").string();
    auto code = [&](std::vector<std::string> extra) {
        std::vector<std::string> args = {"preview", "--project", project_.string(), "--out", out};
        args.insert(args.end(), extra.begin(), extra.end());
        return run_cli(args);
    };
    for (const auto& bad : std::vector<std::vector<std::string>>{{"--frames", "0-31"},
                                                                 {"--size", "8x8"},
                                                                 {"--size", "wide"},
                                                                 {"--columns", "0"},
                                                                 {"--zoom", "0"},
                                                                 {"--every", "0"},
                                                                 {"--json"},
                                                                 {"extra"}}) {
        const CliResult r = code(bad);
        EXPECT_EQ(r.code, 2) << bad[0] << ": " << r.err;
        EXPECT_FALSE(r.err.empty());
    }
    EXPECT_FALSE(fs::exists(out)) << "a refused command writes nothing";
    const CliResult missing = run_cli({"preview", "--project", (tmp_.path() / "none.json").string(), "--out", out});
    EXPECT_NE(missing.code, 0);
}
