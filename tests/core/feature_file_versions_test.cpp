// The feature file across versions (feature_file.h, proto/feature-file.md): major and newer-minor
// files, the required flag bits, stitched and relative frames, base, up and mode, files of the
// older minors 1.0 and 1.1 made from a 1.2 file by taking off the fields they lack, and hostile
// content that must be refused before anything big is allocated.

#include "clip_file_fixtures.h"

namespace stsculpt {
namespace {

using namespace clip_test;

TEST(FeatureFileVersions, MajorVersionBumpIsRefusedClearly)
{
    for (std::uint16_t major : {std::uint16_t{0}, std::uint16_t{2}, std::uint16_t{65535}}) {
        Bytes b = encode_clip(mixed_clip());
        set(b, 8, major);
        fix_header(b);
        const InputError e = expect_input_error(b);
        EXPECT_EQ(e.location().value, 8u);
        EXPECT_EQ(e.problem().rfind("unsupported major version " + std::to_string(major), 0), 0u) << e.what();
    }
    // A future major version may change everything after the version field: still the same message.
    Bytes b;
    for (char c : std::string("STSCLIP", 8)) b.push_back(std::byte(c));
    put(b, std::uint16_t{2});
    EXPECT_NE(expect_input_error(b).problem().find("unsupported major version 2"), std::string::npos);
}

/// The file of mixed_clip() as version 1.`minor` would write it with additions of a newer minor: an
/// unknown section after META and between frames, extra trailing fields in META, FEAT and FRAM,
/// and the flags given. Its sections are laid out as 1.`minor` (1.2 for a newer minor) lays them out.
Bytes newer_minor_file(std::uint16_t minor, std::uint32_t flags)
{
    const Bytes v1_2 = encode_clip(mixed_clip());
    std::vector<Section> s = minor >= 2 ? split_sections(v1_2) : sections_as(v1_2, minor);
    Section extra{"XTRA", {}};
    for (int i = 0; i < 37; ++i) extra.payload.push_back(std::byte(i * 7));
    s.insert(s.begin() + 1, extra);
    s.insert(s.begin() + 4, Section{"ZZZ0", {}});
    if (minor > 2) put(s[0].payload, std::uint32_t{0xabcdef01});  // META grew a field (read first: see below)
    put(s[2].payload, std::uint64_t{0x1234});      // FEAT grew a field
    put(s[3].payload, 3.5f);                       // FRAM grew a field
    return assemble(1, minor, flags, s);
}

TEST(FeatureFileVersions, NewerMinorVersionSectionsAndFieldsAreSkipped)
{
    // Base, up and mode are read from META (mixed_clip's differ from what a reader derives).
    const Clip back = decode_clip(newer_minor_file(3, 0x0001), "v1.3");
    EXPECT_EQ(diff_clip(back, mixed_clip()), "");
    EXPECT_EQ(diff_clip(decode_clip(newer_minor_file(7, 0), "v1.7"), mixed_clip()), "");
    // A newer minor's reserved META bytes are ignored too.
    std::vector<Section> s = split_sections(encode_clip(mixed_clip()));
    s[0].payload.back() = std::byte{0x5a};
    EXPECT_EQ(diff_clip(decode_clip(assemble(1, 3, 0, s), "v1.3"), mixed_clip()), "");
    EXPECT_NE(expect_input_error(assemble(1, 2, 0, s)).problem().find("reserved META"), std::string::npos);
}

TEST(FeatureFileVersions, TheSameAdditionsInAVersion1_2FileAreRefused)
{
    EXPECT_NE(expect_input_error(newer_minor_file(2, 0)).problem().find("unknown section tag 'XTRA'"), std::string::npos);
    std::vector<Section> grown = split_sections(encode_clip(mixed_clip()));
    put(grown[0].payload, std::uint32_t{0xabcdef01});
    EXPECT_NE(expect_input_error(assemble(1, 2, 0, grown)).problem().find("4 bytes after the last field of the META section"),
              std::string::npos);
    for (std::uint32_t flags : {0x00000001u, 0x00008000u}) {  // optional bits 1.2 does not define
        const InputError e = expect_input_error(assemble(1, 2, flags, split_sections(encode_clip(mixed_clip()))));
        EXPECT_EQ(e.location().value, 12u);
        EXPECT_NE(e.problem().find("flags"), std::string::npos) << e.what();
    }
    // Bits 16 and 17 are 1.2's: set without such frames, the file still reads.
    EXPECT_EQ(diff_clip(decode_clip(assemble(1, 2, 0x00030000, split_sections(encode_clip(mixed_clip()))), "t"), mixed_clip()), "");
}

TEST(FeatureFileVersions, TheSameAdditionsInAVersion1_1FileAreRefused)
{
    EXPECT_NE(expect_input_error(newer_minor_file(1, 0)).problem().find("unknown section tag 'XTRA'"), std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 1, 1, sections_as(encode_clip(mixed_clip()), 1))).problem().find("flags"),
              std::string::npos);
    // 1.2's META and FRAM fields in a file labelled 1.1 are trailing bytes there.
    const InputError e = expect_input_error(assemble(1, 1, 0, split_sections(encode_clip(mixed_clip()))));
    EXPECT_NE(e.problem().find("28 bytes after the last field of the META section"), std::string::npos) << e.what();
    std::vector<Section> s = sections_as(encode_clip(mixed_clip()), 1);
    put(s[2].payload, -1.0f);  // a stamp_transfer_error in 1.1's first FRAM
    EXPECT_NE(expect_input_error(assemble(1, 1, 0, s)).problem().find("4 bytes after the last field of the FRAM section"),
              std::string::npos);
}

TEST(FeatureFileVersions, StitchedFramesRoundTripAndSetTheRequiredFlag)
{
    const Clip c = stitched_clip();
    expect_round_trip(c);
    const Bytes b = encode_clip(c);
    EXPECT_EQ(get<std::uint32_t>(b, 12), 0x00010000u);
    // The stitched FRAM: 60 fixed bytes, the mesh (4 vertices, 2 triangles, no attribute), one loop
    // of 4, then stamp_error, round_trip_error and stamp_transfer_error.
    const std::vector<Section> s = split_sections(b);
    const Bytes& f = s[s.size() - 2].payload;
    EXPECT_EQ(std::to_integer<int>(f[4]), 2);
    const std::size_t loops = 60 + 8 + 4 * 12 + 8 + 2 * 12 + 4;
    EXPECT_EQ(get<std::uint32_t>(f, loops), 1u);
    EXPECT_EQ(get<std::uint32_t>(f, loops + 4), 4u);
    EXPECT_EQ(get<std::uint32_t>(f, loops + 8 + 3 * 4), 3u);
    EXPECT_EQ(get<float>(f, loops + 8 + 4 * 4), 0.0375f);
    EXPECT_EQ(get<float>(f, loops + 8 + 4 * 4 + 8), -1.0f);
    EXPECT_EQ(f.size(), loops + 8 + 4 * 4 + 12);
}

TEST(FeatureFileVersions, StitchedFramesAreRefusedWithoutTheFlagOrInA1_0File)
{
    const Bytes good = encode_clip(stitched_clip());
    std::vector<Section> s = split_sections(good);
    // The same bytes without the flag: the frame's kind is refused, at its offset.
    const std::size_t k = first_frame_of_kind(s, 2);
    const Bytes b = assemble(1, 2, 0, s);
    const InputError e = expect_input_error(b);
    EXPECT_NE(e.problem().find("kind 2"), std::string::npos) << e.what();
    EXPECT_EQ(e.location().value, payload_offset(b, k) + 4);
    // In a 1.1 file likewise; with the flag the 1.1 file reads.
    EXPECT_NE(expect_input_error(assemble(1, 1, 0, sections_as(good, 1))).problem().find("kind 2"), std::string::npos);
    EXPECT_EQ(outcome(assemble(1, 1, 0x00010000, sections_as(good, 1))), "ok");
    // Labelled 1.0: the flag is refused (1.0 defines none), as a 1.0 reader refuses the file.
    EXPECT_NE(expect_input_error(assemble(1, 0, 0x00010000, sections_as(good, 0))).problem().find("flags"), std::string::npos);
    // A loop index out of range, behind a valid checksum.
    Bytes& f = s[k].payload;
    set(f, 60 + 8 + 4 * 12 + 8 + 2 * 12 + 4 + 8, std::uint32_t{4});
    const InputError range = expect_input_error(assemble(1, 2, 0x00010000, s));
    EXPECT_NE(range.problem().find("references vertex 4"), std::string::npos) << range.what();
}

TEST(FeatureFileVersions, EveryTruncatedStitchedBodyIsRefused)
{
    const Bytes full = encode_clip(stitched_clip());
    for (std::size_t len = 28; len < full.size(); ++len) {
        Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        fix_header(cut);
        expect_input_error(cut);
    }
}

TEST(FeatureFileVersions, TheSameAdditionsInAVersion1_0FileAreRefused)
{
    const InputError e = expect_input_error(newer_minor_file(0, 0));
    EXPECT_NE(e.problem().find("unknown section tag 'XTRA'"), std::string::npos) << e.what();
    std::vector<Section> s = sections_as(encode_clip(mixed_clip()), 0);
    EXPECT_EQ(outcome(assemble(1, 0, 0, s)), "ok");
    put(s[1].payload, std::uint32_t{0});
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, s)).problem().find("after the last field of the FEAT"), std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 1, sections_as(encode_clip(mixed_clip()), 0))).problem().find("flags"),
              std::string::npos);
}

TEST(FeatureFileVersions, RequiredFlagBitsAreRefusedEvenInNewerMinors)
{
    // Bits 16 (1.1) and 17 (1.2) are known; 18 and 31 are not.
    for (std::uint32_t bit : {0x00040000u, 0x80000000u}) {
        const InputError e = expect_input_error(newer_minor_file(3, bit));
        EXPECT_EQ(e.location().value, 12u);
        EXPECT_NE(e.problem().find("required flag"), std::string::npos) << e.what();
    }
    EXPECT_EQ(outcome(newer_minor_file(3, 0x00030000)), "ok");
}

// ---- version 1.2: relative mesh frames, base, up, mode ----------------------------------------------

TEST(FeatureFileVersions, RelativeFramesRoundTripAndSetTheRequiredFlag)
{
    const Clip c = relative_clip();
    expect_round_trip(c);
    const Bytes b = encode_clip(c);
    EXPECT_EQ(get<std::uint16_t>(b, 10), 2);
    EXPECT_EQ(get<std::uint32_t>(b, 12), 0x00020000u);  // bit 17 only: no stitched frame
    // The relative FRAM: 60 fixed bytes, the mesh (5 vertices, 4 triangles, no attribute), one
    // loop of 4, 5 base positions, then the three error fields.
    const std::vector<Section> s = split_sections(b);
    const Bytes& f = s[first_frame_of_kind(s, 3)].payload;
    EXPECT_EQ(get<std::uint32_t>(f, 0), 30u);
    EXPECT_EQ(std::to_integer<int>(f[4]), 3);
    EXPECT_EQ(std::to_integer<int>(f[5]), 0);  // open
    EXPECT_EQ(get<std::uint64_t>(f, 60), 5u);
    EXPECT_EQ(get<float>(f, 68 + 4 * 12 + 8), 0.75f);  // z of the apex
    EXPECT_EQ(get<std::uint64_t>(f, 68 + 5 * 12), 4u);
    const std::size_t loops = 60 + 8 + 5 * 12 + 8 + 4 * 12 + 4;
    EXPECT_EQ(get<std::uint32_t>(f, loops - 4), 0u);  // no attribute
    EXPECT_EQ(get<std::uint32_t>(f, loops), 1u);
    EXPECT_EQ(get<std::uint32_t>(f, loops + 4), 4u);
    EXPECT_EQ(get<std::uint32_t>(f, loops + 8 + 3 * 4), 3u);
    const std::size_t base = loops + 8 + 4 * 4;
    EXPECT_EQ(get<float>(f, base + 1 * 12), 1.0f);       // x of base position 1
    EXPECT_EQ(get<float>(f, base + 4 * 12 + 8), 0.125f);  // z of base position 4
    const std::size_t errors = base + 5 * 12;
    EXPECT_EQ(get<float>(f, errors), 0.25f);              // stamp_error
    EXPECT_EQ(get<float>(f, errors + 4), 0.001953125f);   // round_trip_error
    EXPECT_EQ(get<float>(f, errors + 8), 0.375f);         // stamp_transfer_error
    EXPECT_EQ(f.size(), errors + 12);
    // The stamp between them ends with its stamp_transfer_error too.
    const Bytes& d = s[first_frame_of_kind(s, 3) + 1].payload;
    EXPECT_EQ(std::to_integer<int>(d[4]), 1);
    EXPECT_EQ(get<float>(d, d.size() - 4), 0.0078125f);
    // With a stitched frame as well, both required bits.
    Clip both = relative_clip();
    both.features.push_back(stitched_clip().features[2]);
    expect_round_trip(both);
    EXPECT_EQ(get<std::uint32_t>(encode_clip(both), 12), 0x00030000u);
}

TEST(FeatureFileVersions, RelativeFramesAreRefusedWithoutTheFlagNamingTheOffset)
{
    const std::vector<Section> s = split_sections(encode_clip(relative_clip()));
    const std::size_t k = first_frame_of_kind(s, 3);
    for (std::uint32_t flags : {0u, 0x00010000u}) {
        const Bytes b = assemble(1, 2, flags, s);
        const InputError e = expect_input_error(b);
        EXPECT_NE(e.problem().find("kind 3"), std::string::npos) << e.what();
        EXPECT_NE(e.problem().find("bit 17"), std::string::npos) << e.what();
        EXPECT_EQ(e.location().value, payload_offset(b, k) + 4) << e.what();
    }
    EXPECT_EQ(outcome(assemble(1, 2, 0x00020000, s)), "ok");
    // A kind beyond 3 is unknown.
    std::vector<Section> t = s;
    t[k].payload[4] = std::byte{4};
    const Bytes b = assemble(1, 2, 0x00020000, t);
    const InputError e = expect_input_error(b);
    EXPECT_NE(e.problem().find("unknown representation kind 4"), std::string::npos) << e.what();
    EXPECT_EQ(e.location().value, payload_offset(b, k) + 4);
}

TEST(FeatureFileVersions, Bit17InA1_1Or1_0FileIsRefused)
{
    const Bytes good = encode_clip(relative_clip());
    for (std::uint16_t minor : {std::uint16_t{1}, std::uint16_t{0}})
        for (std::uint32_t flags : {0x00020000u, 0x00030000u}) {
            const InputError e = expect_input_error(assemble(1, minor, flags, sections_as(good, minor)));
            EXPECT_EQ(e.location().value, 12u) << e.what();
            EXPECT_NE(e.problem().find("flags " + std::to_string(flags) + " set in a version 1." + std::to_string(minor)),
                      std::string::npos)
                << e.what();
        }
    // Without the flag the kind-3 frame of the 1.1-shaped file is refused at its kind byte.
    const std::vector<Section> s = sections_as(good, 1);
    const Bytes b = assemble(1, 1, 0, s);
    const InputError e = expect_input_error(b);
    EXPECT_EQ(e.location().value, payload_offset(b, first_frame_of_kind(s, 3)) + 4) << e.what();
}

TEST(FeatureFileVersions, BaseUpAndModeRoundTrip)
{
    const RepresentationMode modes[] = {RepresentationMode::automatic, RepresentationMode::stamps, RepresentationMode::relative};
    const int mode_bytes[] = {0, 1, 2};
    for (int i = 0; i < 3; ++i) {
        Clip c = mixed_clip();
        c.base = {-1.5f, 0.001f, 7};
        c.up = {0, -1, 0};
        c.mode = modes[i];
        expect_round_trip(c);
        const Bytes b = encode_clip(c);
        const Bytes meta = split_sections(b)[0].payload;
        const std::size_t base_at = meta.size() - 28;
        EXPECT_EQ(get<float>(meta, base_at), -1.5f);
        EXPECT_EQ(get<float>(meta, base_at + 4), 0.001f);
        EXPECT_EQ(get<float>(meta, base_at + 8), 7.0f);
        EXPECT_EQ(get<float>(meta, base_at + 12), 0.0f);
        EXPECT_EQ(get<float>(meta, base_at + 16), -1.0f);
        EXPECT_EQ(get<float>(meta, base_at + 20), 0.0f);
        EXPECT_EQ(std::to_integer<int>(meta[base_at + 24]), mode_bytes[i]);
        const Clip back = decode_clip(b, "t");
        EXPECT_EQ(back.mode, modes[i]);
        EXPECT_EQ(std::bit_cast<std::uint32_t>(back.base.y), std::bit_cast<std::uint32_t>(0.001f));
    }
    // An up within 1e-3 of unit length is accepted as it is.
    Clip c = mixed_clip();
    c.up = {0, 0, 1.0005f};
    expect_round_trip(c);
}

TEST(FeatureFileHostile, BadBaseUpModeAndRelativeFieldsAreRefusedAtTheirOffsets)
{
    const Bytes good = encode_clip(relative_clip());
    const std::vector<Section> s = split_sections(good);
    // META: name "crown splash" (12 bytes), source (25 bytes), L, feature count, then base at 53.
    const std::size_t base_at = payload_offset(good, 0) + 4 + 12 + 4 + 25 + 4 + 4;
    ASSERT_EQ(base_at, payload_offset(good, 0) + s[0].payload.size() - 28);
    struct Edit {
        std::size_t at;
        Bytes bytes;
        std::size_t expected_at;
        std::string problem;
    };
    auto f32 = [](float v) {
        Bytes b;
        put(b, v);
        return b;
    };
    auto vec = [](float x, float y, float z) {
        Bytes b;
        put(b, x);
        put(b, y);
        put(b, z);
        return b;
    };
    const std::size_t k = first_frame_of_kind(s, 3);
    const std::size_t frame = payload_offset(good, k);
    const std::size_t base_positions = frame + 60 + 8 + 5 * 12 + 8 + 4 * 12 + 4 + 8 + 4 * 4;
    const std::size_t after_bases = base_positions + 5 * 12;  // stamp_error, round_trip_error, stamp_transfer_error
    const std::vector<Edit> edits = {
        {base_at + 24, {std::byte{3}}, base_at + 24, "unknown representation mode 3"},
        {base_at + 24, {std::byte{255}}, base_at + 24, "unknown representation mode 255"},
        {base_at + 12, vec(0, 0, 2), base_at + 12, "the clip up direction is not a unit vector"},
        {base_at + 12, vec(0, 0, 0.99f), base_at + 12, "the clip up direction is not a unit vector"},
        {base_at + 12, vec(0, 0, 0), base_at + 12, "the clip up direction is not a unit vector"},
        {base_at + 12, vec(NAN, 0, 1), base_at + 12, "the clip up direction is not finite"},
        {base_at, f32(NAN), base_at, "the clip base is not finite"},
        {base_at + 8, f32(INFINITY), base_at, "the clip base is not finite"},
        {base_at + 26, {std::byte{1}}, base_at + 26, "the reserved META field is not zero"},
        {base_positions + 2 * 12 + 4, f32(NAN), base_positions + 2 * 12, "base position 2 is not finite"},
        {base_positions + 4 * 12, f32(-INFINITY), base_positions + 4 * 12, "base position 4 is not finite"},
        {after_bases + 8, f32(NAN), after_bases + 8, "stamp_transfer_error is not finite"},
    };
    for (const Edit& e : edits) {
        Bytes b = good;
        std::memcpy(b.data() + e.at, e.bytes.data(), e.bytes.size());
        fix_header(b);
        const InputError err = expect_input_error(b);
        EXPECT_EQ(err.location().value, e.expected_at) << err.what();
        EXPECT_NE(err.problem().find(e.problem), std::string::npos) << err.what();
    }
    // The baseline is valid, and an up just within the tolerance reads.
    EXPECT_EQ(outcome(good), "ok");
    Bytes b = good;
    const Bytes near_unit = vec(0, 0, 1.0005f);
    std::memcpy(b.data() + base_at + 12, near_unit.data(), 12);
    fix_header(b);
    EXPECT_EQ(outcome(b), "ok");
    // A relative frame whose base positions run past the section.
    std::vector<Section> t = s;
    t[k].payload.resize(60 + 8 + 5 * 12 + 8 + 4 * 12 + 4 + 8 + 4 * 4 + 5 * 12 - 1);
    const InputError cut = expect_input_error(assemble(1, 2, 0x00020000, t));
    EXPECT_NE(cut.problem().find("truncated: the base positions"), std::string::npos) << cut.what();
}

TEST(FeatureFileVersions, EveryTruncatedPrefixOfARelativeFileIsRefused)
{
    expect_every_prefix_refused(encode_clip(relative_clip()));
}

TEST(FeatureFileVersions, HeaderBitFlipsOfARelativeFileAreRefusedWithTheRightMessage)
{
    expect_header_bit_flips_refused(encode_clip(relative_clip()));
}

TEST(FeatureFileVersions, CorruptionOfARelativeFileBehindAValidChecksumDecodesOrIsRefused)
{
    const Bytes good = encode_clip(relative_clip());
    AllocationProbe probe;
    std::size_t refused = 0, decoded = 0;
    // Every byte of the body, each with one of three patterns in turn (all bits, the lowest, the
    // highest), so that each pattern meets every field's bytes.
    const std::byte patterns[] = {std::byte{0xff}, std::byte{0x01}, std::byte{0x80}};
    for (std::size_t at = 28; at < good.size(); ++at) {
        Bytes b = good;
        b[at] ^= patterns[at % 3];
        fix_header(b);
        const std::string o = outcome_reencoded(b);
        ASSERT_TRUE(o == "ok" || o == "input error") << at << ": " << o;
        (o == "ok" ? decoded : refused)++;
    }
    EXPECT_GT(refused, 0u);
    EXPECT_GT(decoded, 0u);
    EXPECT_GT(probe.largest(), 0u) << "the probe sees the decoder's allocations (operator new is replaced)";
    EXPECT_LT(probe.largest(), good.size() * ClipFileLimits::max_deflate_ratio);
}

/// Decodes a file laid out as 1.`minor` from `c` (flags as a writer of that version sets them).
Clip decode_as(const Clip& c, std::uint16_t minor)
{
    std::uint32_t flags = 0;
    for (const ClipFeature& f : c.features)
        for (const ClipFrame& fr : f.frames)
            if (fr.kind == RepresentationKind::stitched_mesh) flags |= 0x00010000u;
    return decode_clip(assemble(1, minor, flags, sections_as(encode_clip(c), minor)), "1." + std::to_string(minor));
}

TEST(FeatureFileVersions, A1_1FileDecodesWithTheBaseDerivedFromItsFrames)
{
    // The earliest open frame is the stamp of source frame 4 (feature 7's second frame): the base
    // is its frame origin (2, 3, 0.1), up its frame normal; mixed_clip's own base, up and mode
    // are not in a 1.1 file, the mode reads as automatic, stamp_transfer_error as -1.
    Clip c = stitched_clip();
    c.features[0].frames[1].differential.frame.normal = {0, -0.6f, 0.8f};
    c.features[2].frames[1].stamp_transfer_error = 0.5f;
    Clip expected = c;
    expected.base = {2, 3, 0.1f};
    expected.up = {0, -0.6f, 0.8f};
    expected.mode = RepresentationMode::automatic;
    expected.features[2].frames[1].stamp_transfer_error = -1;
    EXPECT_EQ(diff_clip(decode_as(c, 1), expected), "");
    // As 1.0 (no stitched frame there), with the 1.1 error fields -1 too.
    Clip c0 = mixed_clip();
    Clip expected0 = c0;
    expected0.base = {2, 3, 0.1f};
    expected0.up = {0, 0, 1};
    expected0.mode = RepresentationMode::automatic;
    EXPECT_EQ(diff_clip(decode_as(c0, 0), expected0), "");

    // Earliest open frame a stitched one (listed after a closed frame that comes later): the
    // centroid of its loop (0,0,0) (1,0,0) (1,1,0.25) (0,1,0), up +z.
    Clip st;
    st.features = {{1, 25, 25, {mesh_frame(25, 0)}}, {12, 20, 20, {stitched_frame(20)}}};
    st.base = {9, 9, 9};
    Clip st_expected = st;
    st_expected.base = {0.5f, 0.5f, 0.0625f};
    st_expected.up = {0, 0, 1};
    EXPECT_EQ(diff_clip(decode_as(st, 1), st_expected), "");

    // Closed frames only: the centre of the earliest frame (source frame 3, listed second).
    Clip closed;
    closed.features = {{9, 4, 4, {mesh_frame(4, 2.0f)}}, {7, 3, 3, {mesh_frame(3, 0)}}};
    closed.up = {1, 0, 0};
    Clip closed_expected = closed;
    closed_expected.base = {0.25f, 0.25f, 0.375f};
    closed_expected.up = {0, 0, 1};
    EXPECT_EQ(diff_clip(decode_as(closed, 1), closed_expected), "");
    EXPECT_EQ(diff_clip(decode_as(closed, 0), closed_expected), "");
}

TEST(FeatureFileVersions, TheDerivedBaseMeetsTheEncodersPreconditions)
{
    // Files before 1.2 do not require a unit stamp normal, nor bound a loop centroid's sum: the
    // derived up is the normal normalized (+z where it cannot be), the base finite.
    struct Case {
        Vec3f normal, up;
    };
    for (const Case& k : {Case{{0, 0, 2}, {0, 0, 1}}, Case{{0, 0, 0}, {0, 0, 1}}, Case{{0, 3, 4}, {0, 0.6f, 0.8f}},
                          Case{{1e-30f, 0, 0}, {0, 0, 1}}, Case{{3e38f, 3e38f, 0}, {0, 0, 1}}}) {
        Clip c;
        c.features = {{0, 0, 0, {differential_frame(0, 2, 2, false)}}};
        c.features[0].frames[0].differential.frame.normal = k.normal;
        for (std::uint16_t minor : {std::uint16_t{0}, std::uint16_t{1}}) {
            const Bytes b = assemble(1, minor, 0, sections_as(encode_clip(c), minor));
            EXPECT_EQ(outcome_reencoded(b), "ok") << k.normal.x;
            const Clip back = decode_clip(b, "t");
            EXPECT_NEAR(back.up.x, k.up.x, 1e-6f) << k.normal.x << " " << k.normal.y << " " << k.normal.z;
            EXPECT_NEAR(back.up.y, k.up.y, 1e-6f) << k.normal.x << " " << k.normal.y << " " << k.normal.z;
            EXPECT_NEAR(back.up.z, k.up.z, 1e-6f) << k.normal.x << " " << k.normal.y << " " << k.normal.z;
        }
    }
    // A stitched loop near the top of the float range: its centroid is finite.
    Clip st;
    ClipFrame f = stitched_frame(0);
    const float big = 3e38f;
    f.mesh.positions = {{big, big, 0}, {big, big, 1}, {big, -big, 0}, {big, big, 0}};
    f.bbox = f.mesh.bounding_box();
    st.features = {{0, 0, 0, {f}}};
    const Bytes b = assemble(1, 1, 0x00010000, sections_as(encode_clip(st), 1));
    EXPECT_EQ(outcome_reencoded(b), "ok");
    const Clip back = decode_clip(b, "t");
    EXPECT_EQ(back.base.x, big);
    EXPECT_FLOAT_EQ(back.base.y, big / 2);
    EXPECT_EQ(back.base.z, 0.25f);
}

// ---- hostile content behind a valid checksum --------------------------------------------------

Section meta_section(std::uint32_t features)
{
    Section s{"META", {}};
    put_str(s.payload, "");
    put_str(s.payload, "");
    put(s.payload, 1.0f);
    put(s.payload, features);
    return s;
}
Section feat_section(std::uint32_t start, std::uint32_t end, std::uint32_t frames)
{
    Section s{"FEAT", {}};
    put(s.payload, std::uint32_t{0});
    put(s.payload, start);
    put(s.payload, end);
    put(s.payload, frames);
    return s;
}
/// The 60 fixed bytes of a FRAM payload.
Bytes frame_prefix(std::uint8_t kind)
{
    Bytes b;
    put(b, std::uint32_t{0});
    b.push_back(std::byte(kind));
    b.push_back(std::byte{0});
    put(b, std::uint16_t{0});
    put(b, std::uint32_t{0});
    put(b, std::uint32_t{0});
    for (int i = 0; i < 11; ++i) put(b, 0.0f);
    return b;
}
Bytes one_frame_file(const Bytes& frame_payload)
{
    return assemble(1, 0, 0, {meta_section(1), feat_section(0, 0, 1), Section{"FRAM", frame_payload}});
}

TEST(FeatureFileHostile, HugeVertexCountInASmallSectionAllocatesNothingBig)
{
    for (std::uint64_t claim : {std::uint64_t(1) << 40, std::uint64_t(1) << 27, std::uint64_t(9)}) {
        Bytes f = frame_prefix(0);
        put(f, claim);
        f.resize(100);
        AllocationProbe probe;
        const InputError e = expect_input_error(one_frame_file(f));
        EXPECT_LT(probe.largest(), 4096u) << claim;
        EXPECT_NE(e.problem().find("vertices"), std::string::npos) << e.what();
        // The count field sits after the file header, the three section headers and the 60 fixed bytes.
        EXPECT_EQ(e.location().value, 28 + (12 + 16) + (12 + 16) + 12 + 60u) << e.what();
    }
}

TEST(FeatureFileHostile, CompressedImageClaimingMoreThanDeflateCanExpandIsRefusedBeforeAllocating)
{
    Bytes f = frame_prefix(1);
    const float frame_fields[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0};
    for (float v : frame_fields) put(f, v);
    put(f, std::uint32_t{8192});
    put(f, std::uint32_t{8192});
    put(f, std::uint32_t{3});
    f.push_back(std::byte{1});
    f.insert(f.end(), 3, std::byte{0});
    put(f, std::uint64_t{16});
    f.insert(f.end(), 16, std::byte{0x78});
    AllocationProbe probe;
    const InputError e = expect_input_error(one_frame_file(f));
    EXPECT_LT(probe.largest(), 4096u);
    EXPECT_NE(e.problem().find("more than deflate can expand"), std::string::npos) << e.what();
}

TEST(FeatureFileHostile, InconsistentContentIsRefused)
{
    auto mesh_payload = [](std::uint32_t index, float x, std::uint32_t components) {
        Bytes f = frame_prefix(0);
        put(f, std::uint64_t{3});
        const float pos[] = {x, 0, 0, 1, 0, 0, 0, 1, 0};
        for (float v : pos) put(f, v);
        put(f, std::uint64_t{1});
        put(f, std::uint32_t{0});
        put(f, std::uint32_t{1});
        put(f, index);
        put(f, std::uint32_t{1});
        put_str(f, "a");
        put(f, components);
        for (std::uint32_t i = 0; i < 3 * components; ++i) put(f, 0.5f);
        return f;
    };
    EXPECT_EQ(outcome(one_frame_file(mesh_payload(2, 0, 1))), "ok");  // the baseline is valid
    EXPECT_NE(expect_input_error(one_frame_file(mesh_payload(3, 0, 1))).problem().find("references vertex 3"), std::string::npos);
    EXPECT_NE(expect_input_error(one_frame_file(mesh_payload(2, NAN, 1))).problem().find("non-finite"), std::string::npos);
    EXPECT_NE(expect_input_error(one_frame_file(mesh_payload(2, INFINITY, 1))).problem().find("non-finite"), std::string::npos);
    EXPECT_NE(expect_input_error(one_frame_file(mesh_payload(2, 0, 0))).problem().find("components"), std::string::npos);

    // Feature spans and frame counts.
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {meta_section(1), feat_section(5, 3, 1)})).problem().find("before start"),
              std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {meta_section(1), feat_section(0, 1, 1)})).problem().find("disagrees"),
              std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {meta_section(1), feat_section(0, 1, 2), Section{"FRAM", mesh_payload(2, 0, 1)}}))
                  .problem()
                  .find("declares 2 frames"),
              std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {meta_section(2), feat_section(0, 0, 1), Section{"FRAM", mesh_payload(2, 0, 1)}}))
                  .problem()
                  .find("META declares 2 features"),
              std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {feat_section(0, 0, 1)})).problem().find("before the META"), std::string::npos);
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {})).problem().find("no META"), std::string::npos);
    // A section whose length runs past the body.
    Bytes b = assemble(1, 0, 0, {meta_section(0)});
    set(b, 28 + 4, std::uint64_t(1) << 62);
    fix_header(b);
    const InputError e = expect_input_error(b);
    EXPECT_EQ(e.location().value, b.size());
    // A string longer than the section.
    Section m{"META", {}};
    put(m.payload, std::uint32_t{1000});
    EXPECT_NE(expect_input_error(assemble(1, 0, 0, {m})).problem().find("truncated"), std::string::npos);
}


} // namespace
} // namespace stsculpt
