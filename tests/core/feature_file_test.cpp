// The feature file format (feature_file.h, proto/feature-file.md): round trips, the header layout,
// the committed v1.0 vector and v1.2 seed, the decoder on truncated, corrupted and garbage input,
// the encoder's preconditions and the file functions. Newer and older minors and hostile content:
// feature_file_versions_test.cpp. Files are taken apart and assembled by the spec's layout
// (clip_file_fixtures.h), not by the encoder, so the expectations are independent of the code under test.

#include "clip_file_fixtures.h"

#include <unistd.h>

// ------------------------------------------------------------------------------------------------
// The largest single allocation while tracking is on: hostile counts must not cause big ones.
std::atomic<bool> stsculpt::clip_test::g_tracking{false};
std::atomic<std::size_t> stsculpt::clip_test::g_largest{0};

// Out of line, so that GCC does not inline malloc/free into new/delete pairs and warn about them.
[[gnu::noinline]] void* operator new(std::size_t n)
{
    using stsculpt::clip_test::g_largest;
    if (stsculpt::clip_test::g_tracking.load(std::memory_order_relaxed)) {
        std::size_t cur = g_largest.load(std::memory_order_relaxed);
        while (n > cur && !g_largest.compare_exchange_weak(cur, n)) {
        }
    }
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace stsculpt {
namespace {

using namespace clip_test;

// ---- round trips ----------------------------------------------------------------------------------

TEST(FeatureFileRoundTrip, MeshFrames)
{
    Clip c;
    c.name = "drop";
    c.source_animation = "a";
    c.source_characteristic_length = 1;
    c.features = {{1, 0, 1, {mesh_frame(0, 0), mesh_frame(1, 0.5f)}}};
    expect_round_trip(c);
}

TEST(FeatureFileRoundTrip, DifferentialFrames)
{
    Clip c;
    c.features = {{2, 10, 12, {differential_frame(10, 16, 12, false), differential_frame(11, 16, 12, true), differential_frame(12, 1, 1, true)}}};
    expect_round_trip(c);
}

TEST(FeatureFileRoundTrip, MixedSeveralFeaturesAttributesAndEmptyStrings)
{
    Clip c = mixed_clip();
    expect_round_trip(c);
    c.name.clear();
    c.source_animation.clear();
    c.features[1].frames[0].mesh.attributes.push_back({"", 2, std::vector<float>(8, -0.0f)});
    expect_round_trip(c);
}

TEST(FeatureFileRoundTrip, EmptyClipEmptyMeshEmptyBoxAndEmptyStamps)
{
    expect_round_trip(Clip{});
    Clip c;
    ClipFrame empty_mesh;  // no vertices, an empty bounding box (+-infinity sentinels)
    ClipFrame empty_diff;
    empty_diff.kind = RepresentationKind::differential;  // all three stamps 0 x 0
    c.features = {{0, 0, 1, {empty_mesh, empty_diff}}};
    expect_round_trip(c);
    const Clip back = decode_clip(encode_clip(c), "t");
    EXPECT_TRUE(back.features[0].frames[0].bbox.empty());
}

TEST(FeatureFileRoundTrip, OnlyTheNamedRepresentationIsStored)
{
    Clip c = mixed_clip();
    c.features[0].frames[0].differential = c.features[0].frames[1].differential;  // on a mesh frame
    c.features[0].frames[0].boundary_loops = {{0, 1, 2}};                          // only kinds 2 and 3
    c.features[0].frames[0].base_positions.assign(4, Vec3f{1, 2, 3});               // only kind 3
    c.features[0].frames[1].mesh = c.features[0].frames[0].mesh;                    // on a stamp frame
    c.features[0].frames[1].base_positions.assign(4, Vec3f{1, 2, 3});
    const Clip back = decode_clip(encode_clip(c), "t");
    EXPECT_TRUE(back.features[0].frames[0].differential.displacement.texels.empty());
    EXPECT_EQ(diff_frame(back.features[0].frames[0], mixed_clip().features[0].frames[0]), "");
    EXPECT_EQ(diff_frame(back.features[0].frames[1], mixed_clip().features[0].frames[1]), "");
    // A stitched frame stores its loops but no base.
    Clip st = stitched_clip();
    ClipFrame& f = st.features[2].frames[0];
    f.base_positions.assign(4, Vec3f{1, 2, 3});
    EXPECT_EQ(diff_frame(decode_clip(encode_clip(st), "t").features[2].frames[0], stitched_clip().features[2].frames[0]), "");
}

TEST(FeatureFileRoundTrip, RelativeMeshFramesBitForBit)
{
    const Clip c = relative_clip();
    expect_round_trip(c);
    const Clip back = decode_clip(encode_clip(c), "t");
    const ClipFrame& f = back.features[2].frames[0];
    EXPECT_EQ(f.kind, RepresentationKind::relative_mesh);
    ASSERT_EQ(f.base_positions.size(), 5u);
    EXPECT_EQ(std::bit_cast<std::uint32_t>(f.base_positions[4].z), std::bit_cast<std::uint32_t>(0.125f));
    EXPECT_EQ(f.boundary_loops, (std::vector<std::vector<std::uint32_t>>{{0, 1, 2, 3}}));
    EXPECT_EQ(f.stamp_transfer_error, 0.375f);
    // Edge cases: -0.0 and the extremes of the float range in the base, no loop, no vertex.
    Clip e;
    ClipFrame r = relative_frame(0);
    r.base_positions[1] = {-0.0f, std::numeric_limits<float>::max(), std::numeric_limits<float>::denorm_min()};
    r.boundary_loops.clear();
    ClipFrame empty;
    empty.kind = RepresentationKind::relative_mesh;
    e.features = {{0, 0, 1, {r, empty}}};
    e.up = {0, 0, -1};
    expect_round_trip(e);
}

TEST(FeatureFile, HeaderLayoutFollowsTheSpec)
{
    const Bytes b = encode_clip(mixed_clip());
    ASSERT_GT(b.size(), 40u);
    EXPECT_EQ(std::memcmp(b.data(), "STSCLIP\0", 8), 0);
    EXPECT_EQ(get<std::uint16_t>(b, 8), 1);
    EXPECT_EQ(get<std::uint16_t>(b, 10), 2);
    EXPECT_EQ(get<std::uint32_t>(b, 12), 0u);  // no stitched or relative frame
    EXPECT_EQ(get<std::uint64_t>(b, 16), b.size() - 28);
    EXPECT_EQ(get<std::uint32_t>(b, 24), spec_crc(b));
    const std::vector<Section> s = split_sections(b);
    // META, FEAT + 3 FRAM, FEAT + 1 FRAM.
    ASSERT_EQ(s.size(), 7u);
    const char* tags[] = {"META", "FEAT", "FRAM", "FRAM", "FRAM", "FEAT", "FRAM"};
    for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s[i].tag, tags[i]);
    // META: name, source, L, feature count, then (1.2) base, up, mode and 3 reserved bytes.
    const std::string name = "crown splash", src = "runs/crown/frame_%04d.obj";
    const Bytes& meta = s[0].payload;
    const std::size_t l_at = 4 + name.size() + 4 + src.size();
    EXPECT_EQ(meta.size(), l_at + 4 + 4 + 12 + 12 + 1 + 3);
    EXPECT_EQ(get<float>(meta, l_at), 2.5f);
    EXPECT_EQ(get<std::uint32_t>(meta, l_at + 4), 2u);
    EXPECT_EQ(get<float>(meta, l_at + 8), 2.0f);  // base (2, 3, -0.5)
    EXPECT_EQ(get<float>(meta, l_at + 12), 3.0f);
    EXPECT_EQ(get<float>(meta, l_at + 16), -0.5f);
    EXPECT_EQ(get<float>(meta, l_at + 20), 0.6f);  // up (0.6, 0, 0.8)
    EXPECT_EQ(get<float>(meta, l_at + 24), 0.0f);
    EXPECT_EQ(get<float>(meta, l_at + 28), 0.8f);
    EXPECT_EQ(std::to_integer<int>(meta[l_at + 32]), 1);  // mode: stamps
    for (std::size_t i = l_at + 33; i < meta.size(); ++i) EXPECT_EQ(std::to_integer<int>(meta[i]), 0) << i;
    // FEAT: id 7, start 3, end 5, 3 frames.
    ASSERT_EQ(s[1].payload.size(), 16u);
    EXPECT_EQ(get<std::uint32_t>(s[1].payload, 0), 7u);
    EXPECT_EQ(get<std::uint32_t>(s[1].payload, 4), 3u);
    EXPECT_EQ(get<std::uint32_t>(s[1].payload, 8), 5u);
    EXPECT_EQ(get<std::uint32_t>(s[1].payload, 12), 3u);
    // The mesh frame: 60 fixed bytes, then 4 vertices, 4 triangles, 2 attributes.
    const Bytes& m = s[2].payload;
    EXPECT_EQ(get<std::uint32_t>(m, 0), 3u);
    EXPECT_EQ(std::to_integer<int>(m[4]), 0);   // mesh
    EXPECT_EQ(std::to_integer<int>(m[5]), 1);   // closed
    EXPECT_EQ(get<std::uint32_t>(m, 12), 17u);  // first_vertex
    EXPECT_EQ(get<std::uint64_t>(m, 60), 4u);
    EXPECT_EQ(get<float>(m, 68 + 3 * 12 + 8), 1.5f);  // z of vertex 3
    EXPECT_EQ(get<std::uint64_t>(m, 116), 4u);
    const std::size_t attrs = 124 + 4 * 12;
    EXPECT_EQ(get<std::uint32_t>(m, attrs), 2u);
    EXPECT_EQ(m.size(), attrs + 4 + (4 + 9 + 4 + 16) + (4 + 6 + 4 + 48) + 12);
    EXPECT_EQ(get<float>(m, m.size() - 12), -1.0f);  // stamp_error: not measured (a closed part)
    EXPECT_EQ(get<float>(m, m.size() - 8), -1.0f);   // round_trip_error
    EXPECT_EQ(get<float>(m, m.size() - 4), -1.0f);   // stamp_transfer_error (1.2)
    // The sparse differential frame is compressed, the noisy one raw (the writer keeps the smaller).
    const Bytes& d = s[3].payload;
    EXPECT_EQ(std::to_integer<int>(d[4]), 1);
    EXPECT_EQ(get<float>(d, 108), 1.25f);       // half_u after origin, tangent, bitangent, normal
    EXPECT_EQ(get<float>(d, 116), 0.125f);      // fold_fraction
    EXPECT_EQ(get<std::uint32_t>(d, 120), 10u);  // displacement width
    EXPECT_EQ(get<std::uint32_t>(d, 124), 8u);
    EXPECT_EQ(get<std::uint32_t>(d, 128), 3u);
    EXPECT_EQ(std::to_integer<int>(d[132]), 1);  // shuffled zlib
    EXPECT_LT(get<std::uint64_t>(d, 136), 10u * 8 * 3 * 4 / 4);
    const Bytes& n = s[4].payload;
    EXPECT_EQ(std::to_integer<int>(n[132]), 0);  // raw
    EXPECT_EQ(get<std::uint64_t>(n, 136), 6u * 5 * 3 * 4);
    const Clip clip = mixed_clip();
    const std::vector<float>& texels = clip.features[0].frames[2].differential.displacement.texels;
    EXPECT_EQ(get<float>(n, 144), texels[0]);
    EXPECT_EQ(get<float>(n, 144 + 4 * (3 * 1 + 2)), texels[5]);  // texel (1, 0), channel 2
    EXPECT_NE(texels[5], 0.0f);
}

TEST(FeatureFile, TheSpecsWorkedExampleIsByteExact)
{
    // proto/feature-file.md, "Worked example", copied byte for byte.
    const unsigned char spec[] = {
        0x53, 0x54, 0x53, 0x43, 0x4C, 0x49, 0x50, 0x00,  // magic
        0x01, 0x00, 0x02, 0x00,                          // major 1, minor 2
        0x00, 0x00, 0x00, 0x00,                          // flags
        0x39, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // body_length 57
        0x8C, 0x01, 0x00, 0x78,                          // crc 0x7800018C
        0x4D, 0x45, 0x54, 0x41,                          // "META"
        0x2D, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // payload length 45
        0x01, 0x00, 0x00, 0x00, 0x61,                    // name "a"
        0x00, 0x00, 0x00, 0x00,                          // source_animation ""
        0x00, 0x00, 0x80, 0x3F,                          // L = 1.0
        0x00, 0x00, 0x00, 0x00,                          // feature_count 0
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // base (0, 0, 0)
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3F,  // up (0, 0, 1)
        0x00,                                            // mode 0 (automatic)
        0x00, 0x00, 0x00,                                // reserved
    };
    static_assert(sizeof spec == 85);
    Clip c;
    c.name = "a";
    c.source_characteristic_length = 1;
    c.base = {0, 0, 0};
    c.up = {0, 0, 1};
    c.mode = RepresentationMode::automatic;
    const Bytes expected(reinterpret_cast<const std::byte*>(spec), reinterpret_cast<const std::byte*>(spec) + sizeof spec);
    EXPECT_EQ(encode_clip(c), expected);
    EXPECT_EQ(spec_crc(expected), 0x7800018Cu);
    EXPECT_EQ(diff_clip(decode_clip(expected, "spec"), c), "");
}

TEST(FeatureFile, TheSpecsWorkedExampleAsVersions1_0And1_1StillReads)
{
    // The same clip as a 1.1 writer wrote it (the spec's worked example of version 1.1, and of 1.0
    // with minor 0 and crc 0xC20C38A8): no base, up or mode in META. An empty clip's derived base is
    // the origin with up +z.
    const unsigned char v1_1[] = {0x53, 0x54, 0x53, 0x43, 0x4C, 0x49, 0x50, 0x00, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00,
                                  0x00, 0x1D, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x53, 0xCE, 0x1F, 0x85, 0x4D, 0x45,
                                  0x54, 0x41, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x61,
                                  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0x00};
    Bytes b(reinterpret_cast<const std::byte*>(v1_1), reinterpret_cast<const std::byte*>(v1_1) + sizeof v1_1);
    EXPECT_EQ(spec_crc(b), 0x851FCE53u);
    Clip c;
    c.name = "a";
    c.source_characteristic_length = 1;
    EXPECT_EQ(diff_clip(decode_clip(b, "spec 1.1"), c), "");
    set(b, 10, std::uint16_t{0});
    set(b, 24, std::uint32_t{0xC20C38A8u});
    EXPECT_EQ(spec_crc(b), 0xC20C38A8u);
    EXPECT_EQ(diff_clip(decode_clip(b, "spec 1.0"), c), "");
}

TEST(FeatureFile, SparseStampsCompressWell)
{
    Clip c;
    c.features = {{0, 0, 0, {differential_frame(0, 256, 256, false)}}};
    const std::size_t raw = 256 * 256 * 7 * 4;
    EXPECT_LT(encode_clip(c).size(), raw / 20);
}

// ---- the committed v1.0 vector ----------------------------------------------------------------

TEST(FeatureFileV1_0, CommittedVectorDecodes)
{
    // Written once by a 1.0 encoder and committed; the current encoder writes 1.2, so it cannot be
    // regenerated (and must never be).
    const fs::path path = fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip";
    ASSERT_TRUE(fs::exists(path)) << path << " is missing: it is part of the repository";
    std::ifstream in(path, std::ios::binary);
    Bytes b;
    for (char ch; in.get(ch);) b.push_back(std::byte(ch));
    ASSERT_GE(b.size(), 28u);
    EXPECT_EQ(get<std::uint16_t>(b, 8), 1);
    EXPECT_EQ(get<std::uint16_t>(b, 10), 0);
    EXPECT_EQ(b.size(), 996u);
    EXPECT_EQ(diff_clip(decode_clip(b, path.string()), v1_0_vector_as_read()), "");
    EXPECT_EQ(diff_clip(read_clip_file(path), v1_0_vector_as_read()), "");
    // It exercises both texel encodings.
    int encodings[2] = {0, 0};
    for (const Section& s : split_sections(b))
        if (s.tag == "FRAM" && std::to_integer<int>(s.payload[4]) == 1) ++encodings[std::to_integer<int>(s.payload[132])];
    EXPECT_GT(encodings[0], 0);
    EXPECT_GT(encodings[1], 0);
}

TEST(FeatureFileV1_2, CommittedRelativeSeedDecodesAndIsWhatTheEncoderWrites)
{
    const fs::path path = fs::path(STSCULPT_TEST_DATA).parent_path() / "fuzz" / "corpus" / "fuzz_clip_file" / "v1_2_relative.stsclip";
    if (std::getenv("STSCULPT_WRITE_CLIP_SEED")) {
        // One-off generation (STSCULPT_WRITE_CLIP_SEED=1); the file is then committed.
        fs::create_directories(path.parent_path());
        write_clip_file(path, v1_2_seed_clip());
    }
    ASSERT_TRUE(fs::exists(path)) << path << " is missing: it is part of the repository";
    std::ifstream in(path, std::ios::binary);
    Bytes b;
    for (char ch; in.get(ch);) b.push_back(std::byte(ch));
    ASSERT_GE(b.size(), 28u);
    EXPECT_EQ(get<std::uint16_t>(b, 10), 2);
    EXPECT_EQ(get<std::uint32_t>(b, 12), 0x00030000u);  // stitched (bit 16) and relative (bit 17) frames
    EXPECT_EQ(get<std::uint32_t>(b, 24), spec_crc(b));
    EXPECT_EQ(diff_clip(decode_clip(b, path.string()), v1_2_seed_clip()), "");
    EXPECT_EQ(encode_clip(v1_2_seed_clip()), b);
    const std::vector<Section> s = split_sections(b);
    int kinds[4] = {0, 0, 0, 0};
    for (const Section& x : s)
        if (x.tag == "FRAM") ++kinds[std::to_integer<int>(x.payload[4])];
    EXPECT_EQ(kinds[0], 1);
    EXPECT_EQ(kinds[2], 1);
    EXPECT_EQ(kinds[3], 2);
}

// ---- truncation and corruption -----------------------------------------------------------------

TEST(FeatureFileDecoder, EveryTruncatedPrefixIsRefusedWithOrWithoutAConsistentHeader)
{
    const Bytes full = encode_clip(mixed_clip());
    ASSERT_GT(full.size(), 1000u);
    expect_every_prefix_refused(full);
}

TEST(FeatureFileDecoder, HeaderBitFlipsAreRefusedWithTheRightMessage)
{
    expect_header_bit_flips_refused(encode_clip(mixed_clip()));
}

TEST(FeatureFileDecoder, EveryBodyByteFlipIsCaughtByTheChecksum)
{
    const Bytes good = encode_clip(mixed_clip());
    for (std::size_t at = 28; at < good.size(); ++at) {
        Bytes b = good;
        b[at] ^= std::byte{0xff};
        const InputError e = expect_input_error(b);
        EXPECT_EQ(e.problem().rfind("checksum mismatch", 0), 0u) << at << ": " << e.what();
        EXPECT_EQ(e.location().value, 24u);
    }
}

TEST(FeatureFileDecoder, CorruptionBehindAValidChecksumNeverEscapesAsAnythingButInputError)
{
    // A fuzz pass with the checksum repaired, so every mutation reaches the section parser.
    const Bytes good = encode_clip(mixed_clip());
    AllocationProbe probe;
    std::size_t refused = 0, decoded = 0;
    const std::byte patterns[] = {std::byte{0xff}, std::byte{0x01}, std::byte{0x80}};
    for (std::size_t at = 28; at < good.size(); ++at)
        for (std::byte p : patterns) {
            Bytes b = good;
            b[at] ^= p;
            fix_header(b);
            const std::string o = outcome(b);
            ASSERT_TRUE(o == "ok" || o == "input error") << at << ": " << o;
            (o == "ok" ? decoded : refused)++;
        }
    std::mt19937 rng(20240611);
    for (int iter = 0; iter < 3000; ++iter) {
        Bytes b = good;
        const int edits = 1 + int(rng() % 6);
        for (int e = 0; e < edits; ++e) b[28 + rng() % (b.size() - 28)] = std::byte(rng() & 0xff);
        if (rng() % 4 == 0) b.resize(28 + rng() % (b.size() - 28));
        fix_header(b);
        const std::string o = outcome(b);
        ASSERT_TRUE(o == "ok" || o == "input error") << iter << ": " << o;
    }
    EXPECT_GT(refused, 0u);
    EXPECT_GT(decoded, 0u);  // flips inside float data decode: the format is not redundant there
    // The largest legitimate buffer is a copy of the input or one stamp; a mutated count must never
    // buy more than a deflate stream of this size could expand to.
    EXPECT_LT(probe.largest(), good.size() * ClipFileLimits::max_deflate_ratio);
}

TEST(FeatureFileDecoder, GarbageIsRefused)
{
    std::mt19937 rng(7);
    for (int iter = 0; iter < 200; ++iter) {
        Bytes b(rng() % 200);
        for (auto& x : b) x = std::byte(rng() & 0xff);
        if (iter % 2 == 0 && b.size() >= 8) std::memcpy(b.data(), "STSCLIP\0", 8);
        expect_input_error(b);
    }
}

// ---- versions ---------------------------------------------------------------------------------


// ---- the encoder's preconditions and the file functions ---------------------------------------------

TEST(FeatureFileEncoder, RefusesClipsItCouldNotReadBack)
{
    Clip c = mixed_clip();
    c.features[0].end = 9;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[0].mesh.triangles[0][1] = 4;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[0].mesh.positions[1].y = NAN;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[1].differential.support.channels = 3;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[1].differential.normal.texels.pop_back();
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[1].kind = RepresentationKind(5);
    EXPECT_THROW(encode_clip(c), UsageError);
    // Version 1.2 fields.
    c = mixed_clip();
    c.up = {0, 0, 2};
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.base.y = INFINITY;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.mode = RepresentationMode(3);
    EXPECT_THROW(encode_clip(c), UsageError);
    c = mixed_clip();
    c.features[0].frames[0].stamp_transfer_error = NAN;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = relative_clip();
    c.features[2].frames[0].base_positions.pop_back();
    EXPECT_THROW(encode_clip(c), UsageError);
    c = relative_clip();
    c.features[2].frames[0].base_positions[1].x = NAN;
    EXPECT_THROW(encode_clip(c), UsageError);
    c = relative_clip();
    c.features[2].frames[0].boundary_loops[0][2] = 5;
    EXPECT_THROW(encode_clip(c), UsageError);
    EXPECT_NO_THROW(encode_clip(relative_clip()));
}

class TempDir {
public:
    TempDir() : path_(fs::temp_directory_path() / ("stsculpt_clipfile_" + std::to_string(::getpid()))) { fs::create_directories(path_); }
    ~TempDir() { fs::remove_all(path_); }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

TEST(FeatureFileIo, WriteIsAtomicAndReadsBack)
{
    TempDir dir;
    const fs::path p = dir.path() / "a.stsclip";
    Clip first = mixed_clip();
    write_clip_file(p, first);
    EXPECT_EQ(diff_clip(read_clip_file(p), first), "");
    Clip second = v1_0_vector_clip();
    write_clip_file(p, second);  // replaces the file
    EXPECT_EQ(diff_clip(read_clip_file(p), second), "");
    std::size_t entries = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
    EXPECT_EQ(entries, 1u) << "no temporary file is left behind";

    // A failed encode leaves the existing file untouched.
    Clip bad = mixed_clip();
    bad.features[0].end = 99;
    EXPECT_THROW(write_clip_file(p, bad), UsageError);
    EXPECT_EQ(diff_clip(read_clip_file(p), second), "");

    EXPECT_THROW(read_clip_file(dir.path() / "missing.stsclip"), IoError);
    EXPECT_THROW(read_clip_file(dir.path()), IoError);
    EXPECT_THROW(write_clip_file(dir.path() / "no" / "such" / "dir.stsclip", first), IoError);
    std::ofstream(dir.path() / "bad.stsclip") << "hello";
    try {
        read_clip_file(dir.path() / "bad.stsclip");
        ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.source(), (dir.path() / "bad.stsclip").string());
    }
}


} // namespace
} // namespace stsculpt
