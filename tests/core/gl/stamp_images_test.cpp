// Stamp images as EXR and the clip thumbnail (stamp_images.h). The files are also opened here with
// OpenImageIO directly (stsculpt_images links it, so its headers and library are at hand): that is
// the independent check of orientation and channel names, which a write/read round trip through
// the same flip could not catch.

#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/images/stamp_images.h"

namespace stsculpt {
namespace {

namespace fs = std::filesystem;

class TempDir {
public:
    TempDir() : path_(fs::temp_directory_path() / ("stsculpt_stamps_" + std::to_string(::getpid()))) { fs::create_directories(path_); }
    ~TempDir() { fs::remove_all(path_); }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

/// texel (i, j, c) = i + 10 j + 100 c + 0.5: every value exact in float and unique.
StampImage gradient(std::uint32_t w, std::uint32_t h, std::uint32_t c)
{
    StampImage im{w, h, c, {}};
    for (std::uint32_t j = 0; j < h; ++j)
        for (std::uint32_t i = 0; i < w; ++i)
            for (std::uint32_t k = 0; k < c; ++k) im.texels.push_back(float(i) + 10.0f * float(j) + 100.0f * float(k) + 0.5f);
    return im;
}

/// The file's pixels as OpenImageIO gives them: top row first.
std::vector<float> raw_pixels(const fs::path& p, OIIO::ImageSpec* spec_out = nullptr)
{
    auto in = OIIO::ImageInput::open(p.string());
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return {};
    const OIIO::ImageSpec spec = in->spec();
    std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    if (spec_out) *spec_out = spec;
    return px;
}

TEST(StampExr, ThreeChannelRoundTripIsExactAndRowZeroIsTheBottom)
{
    TempDir dir;
    const StampImage im = gradient(7, 5, 3);
    const fs::path p = dir.path() / "disp.exr";
    write_stamp_exr(p, im);
    EXPECT_EQ(read_stamp_exr(p), im);

    OIIO::ImageSpec spec;
    const std::vector<float> px = raw_pixels(p, &spec);
    EXPECT_EQ(spec.width, 7);
    EXPECT_EQ(spec.height, 5);
    ASSERT_EQ(spec.nchannels, 3);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(spec.channelnames, (std::vector<std::string>{"R", "G", "B"}));
    // The file's first row (its top) is the stamp's last row j = 4: texel (2, 4), channel G = 2 + 40 + 100 + 0.5.
    EXPECT_EQ(px[(0 * 7 + 2) * 3 + 1], 142.5f);
    // Its last row is stamp row 0: texel (6, 0), channel B = 6 + 200 + 0.5.
    EXPECT_EQ(px[(4 * 7 + 6) * 3 + 2], 206.5f);
    EXPECT_EQ(im.at(6, 0, 2), 206.5f);
}

TEST(StampExr, OneChannelIsNamedYAndRoundTrips)
{
    TempDir dir;
    StampImage im = gradient(4, 3, 1);
    im.texels[5] = -1e-30f;  // denormal-range and negative values survive a float EXR
    im.texels[6] = 3.0e38f;
    const fs::path p = dir.path() / "support.exr";
    write_stamp_exr(p, im);
    EXPECT_EQ(read_stamp_exr(p), im);
    OIIO::ImageSpec spec;
    const std::vector<float> px = raw_pixels(p, &spec);
    EXPECT_EQ(spec.channelnames, (std::vector<std::string>{"Y"}));
    EXPECT_EQ(px[0 * 4 + 3], 3 + 20 + 0.5f);  // file top-left row is stamp row 2
}

TEST(StampExr, MalformedImagesAreUsageErrors)
{
    TempDir dir;
    EXPECT_THROW(write_stamp_exr(dir.path() / "a.exr", StampImage{}), UsageError);
    StampImage im = gradient(2, 2, 3);
    im.texels.pop_back();
    EXPECT_THROW(write_stamp_exr(dir.path() / "b.exr", im), UsageError);
    EXPECT_THROW(write_stamp_exr(dir.path() / "c.exr", gradient(2, 2, 9)), UsageError);
    EXPECT_THROW(write_stamp_exr(dir.path() / "no" / "dir" / "d.exr", gradient(2, 2, 1)), IoError);
    EXPECT_THROW(read_stamp_exr(dir.path() / "missing.exr"), IoError);
}

/// A clip with a mesh pyramid in the +y half and a differential stamp (a raised ring) in the -y half.
Clip two_feature_clip()
{
    Clip c;
    c.name = "thumb";
    ClipFrame mesh;
    mesh.kind = RepresentationKind::mesh;
    mesh.mesh.positions = {{-1, 1, 0}, {1, 1, 0}, {1, 3, 0}, {-1, 3, 0}, {0, 2, 1}};
    mesh.mesh.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
    mesh.bbox = mesh.mesh.bounding_box();
    ClipFrame later = mesh;
    later.source_frame = 1;

    ClipFrame diff;
    diff.kind = RepresentationKind::differential;
    DifferentialRepresentation& d = diff.differential;
    d.frame.origin = {0, -2, 0};
    d.frame.half_u = 1;
    d.frame.half_v = 1;
    const std::uint32_t n = 16;
    d.displacement = {n, n, 3, std::vector<float>(n * n * 3, 0.0f)};
    d.normal = {n, n, 3, std::vector<float>(n * n * 3, 0.0f)};
    d.support = {n, n, 1, std::vector<float>(n * n, 1.0f)};
    for (std::uint32_t j = 0; j < n; ++j)
        for (std::uint32_t i = 0; i < n; ++i) {
            const float u = (float(i) + 0.5f) / n * 2 - 1, v = (float(j) + 0.5f) / n * 2 - 1;
            d.displacement.texels[(j * n + i) * 3 + 2] = std::max(0.0f, 0.3f - std::abs(std::sqrt(u * u + v * v) - 0.6f));
            d.normal.texels[(j * n + i) * 3 + 2] = 1;
        }
    c.features = {{0, 0, 1, {mesh, later}}, {1, 0, 0, {diff}}};
    return c;
}

TEST(ClipThumbnail, IsAValidPngOfTheAskedSizeAndShowsBothFeaturesTheRightWayUp)
{
    TempDir dir;
    const fs::path p = dir.path() / "t.png";
    write_clip_thumbnail_png(p, two_feature_clip(), 96);
    // The PNG signature, read as plain bytes.
    std::ifstream in(p, std::ios::binary);
    char sig[8] = {};
    in.read(sig, 8);
    EXPECT_EQ(std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8), 0);

    const StampImage im = read_stamp_exr(p);  // row 0 = bottom of the picture
    EXPECT_EQ(im.width, 96u);
    EXPECT_EQ(im.height, 96u);
    ASSERT_EQ(im.channels, 3u);
    const auto [lo, hi] = std::minmax_element(im.texels.begin(), im.texels.end());
    EXPECT_LT(*lo + 0.2f, *hi) << "not uniform";
    // Background: the corners.
    const float bg = std::round(0.12f * 255) / 255;
    EXPECT_NEAR(im.at(0, 0, 0), bg, 1e-6);
    EXPECT_NEAR(im.at(95, 95, 2), bg, 1e-6);
    // The view spans y in [-3, 3] * 1.1 (the pyramid at y in [1, 3], the stamp at [-3, -1]); the
    // pyramid's apex (0, 2) is at row 48 + 2 / 6.6 * 96 ~ 77 from the bottom: blue, and so no grey.
    const float r = im.at(48, 77, 0), g = im.at(48, 77, 1), b = im.at(48, 77, 2);
    EXPECT_GT(b, r + 0.1f);
    EXPECT_GT(b, g);
    // The stamp's centre (0, -2), row 18: grey (no displacement there: mid grey), lighter on the ring.
    const float centre = im.at(48, 18, 0);
    EXPECT_NEAR(im.at(48, 18, 1), centre, 1e-6);
    EXPECT_NEAR(im.at(48, 18, 2), centre, 1e-6);
    EXPECT_GT(centre, bg + 0.2f);
    const float ring = im.at(48, 27, 0);  // v = 0.6: y = -1.4, row 27
    EXPECT_GT(ring, centre + 0.1f);
}

TEST(ClipThumbnail, EmptyClipGivesAPlainBackgroundAndBadSizesAreRefused)
{
    TempDir dir;
    write_clip_thumbnail_png(dir.path() / "e.png", Clip{}, 8);
    const StampImage im = read_stamp_exr(dir.path() / "e.png");
    EXPECT_EQ(im.width, 8u);
    EXPECT_TRUE(std::all_of(im.texels.begin(), im.texels.end(), [&](float v) { return v == im.texels[0]; }));
    EXPECT_THROW(write_clip_thumbnail_png(dir.path() / "z.png", Clip{}, 0), UsageError);
    EXPECT_THROW(write_clip_thumbnail_png(dir.path() / "z.png", Clip{}, 20000), UsageError);
}

TEST(ClipStamps, WritesTheExpectedFiles)
{
    TempDir dir;
    Clip c = two_feature_clip();
    // feature 0 becomes mesh, differential; feature 1 keeps its differential frame.
    c.features[0].frames[1] = c.features[1].frames[0];
    const fs::path out = dir.path() / "stamps" / "nested";
    const std::vector<fs::path> written = write_clip_stamps(out, c);
    const std::vector<std::string> expected = {
        "feature0_frame1_displacement.exr", "feature0_frame1_normal.exr", "feature0_frame1_support.exr",
        "feature1_frame0_displacement.exr", "feature1_frame0_normal.exr", "feature1_frame0_support.exr", "thumbnail.png"};
    ASSERT_EQ(written.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(written[i], out / expected[i]);
    std::set<std::string> on_disk;
    for (const auto& e : fs::directory_iterator(out)) on_disk.insert(e.path().filename().string());
    EXPECT_EQ(on_disk, std::set<std::string>(expected.begin(), expected.end()));
    EXPECT_EQ(read_stamp_exr(out / "feature1_frame0_displacement.exr"), c.features[1].frames[0].differential.displacement);
    EXPECT_EQ(read_stamp_exr(out / "feature0_frame1_support.exr"), c.features[0].frames[1].differential.support);
    EXPECT_EQ(read_stamp_exr(out / "thumbnail.png").width, 256u);
}

} // namespace
} // namespace stsculpt
