#pragma once
// What the feature file tests share (feature_file_test.cpp, feature_file_versions_test.cpp): byte
// helpers written from the spec (proto/feature-file.md), a section walker and assembler, sample
// clips of every representation, clip comparison, decode outcomes, and the largest allocation
// while a probe is alive (operator new is replaced in feature_file_test.cpp).

#include <gtest/gtest.h>
#include <zlib.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "stsculpt/error.h"
#include "stsculpt/representation/feature_file.h"

namespace stsculpt::clip_test {

/// Set while an AllocationProbe is alive; the largest single allocation meanwhile.
extern std::atomic<bool> g_tracking;
extern std::atomic<std::size_t> g_largest;

static_assert(std::endian::native == std::endian::little, "the byte helpers below assume a little-endian host");

using Bytes = std::vector<std::byte>;
namespace fs = std::filesystem;

struct AllocationProbe {
    AllocationProbe()
    {
        g_largest = 0;
        g_tracking = true;
    }
    ~AllocationProbe() { g_tracking = false; }
    std::size_t largest() const { return g_largest.load(); }
};

// ---- byte helpers, written from the spec --------------------------------------------------------

template <class T>
void put(Bytes& b, T v)
{
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
}
template <class T>
T get(const Bytes& b, std::size_t at)
{
    T v;
    std::memcpy(&v, b.data() + at, sizeof(T));
    return v;
}
template <class T>
void set(Bytes& b, std::size_t at, T v)
{
    std::memcpy(b.data() + at, &v, sizeof(T));
}
inline void put_str(Bytes& b, const std::string& s)
{
    put(b, std::uint32_t(s.size()));
    for (char c : s) b.push_back(std::byte(c));
}

inline std::uint32_t spec_crc(const Bytes& file)
{
    uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(file.data()), 24);
    return std::uint32_t(crc32(crc, reinterpret_cast<const Bytef*>(file.data() + 28), uInt(file.size() - 28)));
}

/// Recomputes the body length and CRC fields after a test edits a file.
inline void fix_header(Bytes& file)
{
    set(file, 16, std::uint64_t(file.size() - 28));
    set(file, 24, spec_crc(file));
}

struct Section {
    std::string tag;
    Bytes payload;
};

inline std::vector<Section> split_sections(const Bytes& file)
{
    std::vector<Section> out;
    std::size_t at = 28;
    while (at < file.size()) {
        Section s;
        s.tag.assign(reinterpret_cast<const char*>(file.data() + at), 4);
        const auto len = get<std::uint64_t>(file, at + 4);
        s.payload.assign(file.begin() + std::ptrdiff_t(at + 12), file.begin() + std::ptrdiff_t(at + 12 + len));
        out.push_back(std::move(s));
        at += 12 + len;
    }
    EXPECT_EQ(at, file.size());
    return out;
}

inline Bytes assemble(std::uint16_t major, std::uint16_t minor, std::uint32_t flags, const std::vector<Section>& sections)
{
    Bytes f;
    for (char c : std::string("STSCLIP", 8)) f.push_back(std::byte(c));
    put(f, major);
    put(f, minor);
    put(f, flags);
    put(f, std::uint64_t{0});
    put(f, std::uint32_t{0});
    for (const Section& s : sections) {
        for (char c : s.tag) f.push_back(std::byte(c));
        put(f, std::uint64_t(s.payload.size()));
        f.insert(f.end(), s.payload.begin(), s.payload.end());
    }
    fix_header(f);
    return f;
}

/// The file offset of the payload of section `index` (0 = the first section after the header).
inline std::size_t payload_offset(const Bytes& file, std::size_t index)
{
    std::size_t at = 28;
    for (std::size_t i = 0; i < index; ++i) at += 12 + get<std::uint64_t>(file, at + 4);
    return at + 12;
}

/// The index of the first FRAM section whose kind byte (payload offset 4) is `kind`.
inline std::size_t first_frame_of_kind(const std::vector<Section>& s, int kind)
{
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s[i].tag == "FRAM" && std::to_integer<int>(s[i].payload[4]) == kind) return i;
    ADD_FAILURE() << "no FRAM of kind " << kind;
    return 0;
}

/// The sections of a version 1.2 file as a writer of version 1.`minor` (0 or 1) lays them out
/// (proto/feature-file.md, "Versions"): META without the 28 bytes of base, up, mode and reserved
/// bytes; FRAM without stamp_transfer_error (4 bytes) and, for 1.0, without stamp_error and
/// round_trip_error (8 more).
inline std::vector<Section> sections_as(const Bytes& v1_2_file, std::uint16_t minor)
{
    EXPECT_EQ(get<std::uint16_t>(v1_2_file, 10), 2);
    std::vector<Section> s = split_sections(v1_2_file);
    for (Section& x : s) {
        if (x.tag == "META") x.payload.resize(x.payload.size() - 28);
        if (x.tag == "FRAM") x.payload.resize(x.payload.size() - (minor == 0 ? 12 : 4));
    }
    return s;
}

// ---- clips with known content --------------------------------------------------------------------

inline StampImage image(std::uint32_t w, std::uint32_t h, std::uint32_t c, float (*value)(std::uint32_t, std::uint32_t, std::uint32_t))
{
    StampImage im{w, h, c, {}};
    for (std::uint32_t j = 0; j < h; ++j)
        for (std::uint32_t i = 0; i < w; ++i)
            for (std::uint32_t k = 0; k < c; ++k) im.texels.push_back(value(i, j, k));
    return im;
}

inline ClipFrame mesh_frame(std::uint32_t source_frame, float shift)
{
    ClipFrame fr;
    fr.source_frame = source_frame;
    fr.kind = RepresentationKind::mesh;
    fr.mesh.positions = {{0 + shift, 0, 0}, {1 + shift, 0, 0}, {0 + shift, 1, 0}, {0 + shift, 0, 1.5f}};
    fr.mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    fr.mesh.attributes.push_back({"curvature", 1, {0.5f, -0.25f, 1e-7f, 3.0f}});
    fr.mesh.attributes.push_back({"normal", 3, {0, 0, 1, 1, 0, 0, 0, 1, 0, 0.6f, 0.8f, 0}});
    fr.stats = {4, 17, true, {0.25f + shift, 0.25f, 0.375f}, 2.9f, 0.25f};
    fr.bbox = fr.mesh.bounding_box();
    return fr;
}

inline ClipFrame differential_frame(std::uint32_t source_frame, std::uint32_t w, std::uint32_t h, bool noisy)
{
    ClipFrame fr;
    fr.source_frame = source_frame;
    fr.kind = RepresentationKind::differential;
    fr.stats = {120, 3, false, {2, 3, 0.1f}, 4.5f, 0};
    fr.bbox.add(Vec3f{1, 2, -0.5f});
    fr.bbox.add(Vec3f{3, 4, 0.75f});
    DifferentialRepresentation& d = fr.differential;
    d.frame.origin = {2, 3, 0.1f};
    d.frame.tangent = {0.6f, 0.8f, 0};
    d.frame.bitangent = {-0.8f, 0.6f, 0};
    d.frame.normal = {0, 0, 1};
    d.frame.half_u = 1.25f;
    d.frame.half_v = 0.75f;
    d.fold_fraction = 0.125f;
    if (noisy) {
        // Random bit patterns (kept finite): incompressible, so the writer stores them raw.
        d.displacement = image(w, h, 3, [](std::uint32_t i, std::uint32_t j, std::uint32_t k) {
            std::uint32_t x = i * 0x9E3779B9u ^ (j + 0x7F4A7C15u) * 0x85EBCA6Bu ^ (k + 1) * 0xC2B2AE35u;
            x ^= x >> 16;
            x *= 0x7FEB352Du;
            x ^= x >> 15;
            x *= 0x846CA68Bu;
            x ^= x >> 16;
            if ((x & 0x7F800000u) == 0x7F800000u) x &= ~0x40000000u;  // no infinities or NaNs
            return std::bit_cast<float>(x);
        });
    } else {
        // Mostly zeros, as a real stamp: a bump in the middle.
        d.displacement = image(w, h, 3, [](std::uint32_t i, std::uint32_t j, std::uint32_t k) {
            return (k == 2 && i % 5 == 2 && j % 4 == 1) ? 0.5f + 0.25f * float(i) : 0.0f;  // exact in binary
        });
    }
    d.normal = image(w, h, 3, [](std::uint32_t i, std::uint32_t, std::uint32_t k) { return k == 2 ? 1.0f : (k == 0 && i == 1 ? -0.0f : 0.0f); });
    d.support = image(w, h, 1, [](std::uint32_t i, std::uint32_t j, std::uint32_t) { return (i + j) % 3 == 0 ? 0.0f : 1.0f; });
    return fr;
}

/// A stitched mesh frame (version 1.1): an open square of two triangles, its one boundary loop,
/// and the errors measured at copy time.
inline ClipFrame stitched_frame(std::uint32_t source_frame)
{
    ClipFrame fr;
    fr.source_frame = source_frame;
    fr.kind = RepresentationKind::stitched_mesh;
    fr.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.25f}, {0, 1, 0}};
    fr.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    fr.boundary_loops = {{0, 1, 2, 3}};
    fr.stats = {4, 40, false, {0.5f, 0.5f, 0.0625f}, 1.0f, 0};
    fr.bbox = fr.mesh.bounding_box();
    fr.stamp_error = 0.0375f;
    fr.round_trip_error = 0;
    return fr;
}

/// A relative mesh frame (version 1.2): a pyramid over the unit square (an open part S of 5
/// vertices, its one boundary loop), each vertex's point on the smoothed base S' (the loop's
/// vertices on themselves, the apex over a base point at z = 0.125), and the
/// three errors measured at copy time (all exact in binary).
inline ClipFrame relative_frame(std::uint32_t source_frame)
{
    ClipFrame fr;
    fr.source_frame = source_frame;
    fr.kind = RepresentationKind::relative_mesh;
    fr.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 0.75f}};
    fr.mesh.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
    fr.boundary_loops = {{0, 1, 2, 3}};
    fr.base_positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 0.125f}};
    fr.stats = {5, 60, false, {0.5f, 0.5f, 0.15f}, 1.25f, 0};
    fr.bbox = fr.mesh.bounding_box();
    fr.stamp_error = 0.25f;
    fr.round_trip_error = 0.001953125f;
    fr.stamp_transfer_error = 0.375f;
    return fr;
}

/// mixed_clip() with a stitched frame: what a 1.1 writer sets the required flag bit 16 for.
inline Clip stitched_clip();

/// Its base, up and mode differ from what a reader derives for a file before 1.2 (the stamp of
/// source frame 4: origin (2, 3, 0.1), normal +z, automatic), so a test can tell them apart.
inline Clip mixed_clip()
{
    Clip c;
    c.name = "crown splash";
    c.source_animation = "runs/crown/frame_%04d.obj";
    c.source_characteristic_length = 2.5f;
    ClipFeature a{7, 3, 5, {}};
    a.frames = {mesh_frame(3, 0), differential_frame(4, 10, 8, false), differential_frame(5, 6, 5, true)};
    ClipFeature b{9, 4, 4, {mesh_frame(4, 2.0f)}};
    c.features = {a, b};
    c.base = {2, 3, -0.5f};
    c.up = {0.6f, 0, 0.8f};
    c.mode = RepresentationMode::stamps;
    return c;
}

/// mixed_clip() with relative mesh frames (version 1.2, required flag bit 17) around a stamp, in
/// automatic mode.
inline Clip relative_clip()
{
    Clip c = mixed_clip();
    ClipFeature r{13, 30, 32, {relative_frame(30), differential_frame(31, 4, 3, false), relative_frame(32)}};
    r.frames[1].stamp_error = r.frames[1].round_trip_error = 0.005f;
    r.frames[1].stamp_transfer_error = 0.0078125f;
    r.frames[2].mesh.positions[4].z = 0.5f;
    r.frames[2].bbox = r.frames[2].mesh.bounding_box();
    c.features.push_back(r);
    c.base = {0.5f, 0.5f, 0.125f};
    c.up = {0, 0.6f, 0.8f};
    c.mode = RepresentationMode::automatic;
    return c;
}

inline Clip stitched_clip()
{
    Clip c = mixed_clip();
    c.features.push_back({12, 20, 21, {stitched_frame(20), differential_frame(21, 4, 3, false)}});
    c.features.back().frames[1].stamp_error = c.features.back().frames[1].round_trip_error = 0.005f;
    return c;
}

/// The clip committed as tests/data/clips/v1_0_small.stsclip. Never change it: the file on disk was
/// written from it by a 1.0 encoder, and every later reader must decode it to exactly this (with
/// the base a reader derives for it, v1_0_vector_as_read()).
inline Clip v1_0_vector_clip()
{
    Clip c;
    c.name = "v1.0 vector";
    c.source_animation = "";
    c.source_characteristic_length = 1.75f;
    ClipFeature a{7, 3, 4, {mesh_frame(3, 0), differential_frame(4, 5, 4, false)}};
    ClipFeature b{11, 10, 10, {differential_frame(10, 3, 2, true)}};
    c.features = {a, b};
    return c;
}

/// v1_0_vector_clip() as a 1.2 reader returns it: the base of a file before 1.2 is derived from its
/// earliest open frame, here the stamp of source frame 4 (differential_frame: origin (2, 3, 0.1),
/// normal +z); the mode reads as automatic; the 1.1 and 1.2 error fields as -1 (not measured).
inline Clip v1_0_vector_as_read()
{
    Clip c = v1_0_vector_clip();
    c.base = {2, 3, 0.1f};
    c.up = {0, 0, 1};
    c.mode = RepresentationMode::automatic;
    return c;
}

/// The clip committed as the fuzz seed tests/fuzz/corpus/fuzz_clip_file/v1_2_relative.stsclip:
/// relative mesh frames (bit 17), a stitched frame (bit 16) and a closed mesh, no stamp (whose
/// compressed bytes would depend on the zlib version). Written once by this version's encoder
/// (STSCULPT_WRITE_CLIP_SEED=1); every later 1.x encoder must write the same bytes for it.
inline Clip v1_2_seed_clip()
{
    Clip c;
    c.name = "v1.2 seed";
    c.source_animation = "seed";
    c.source_characteristic_length = 0.5f;
    ClipFeature a{21, 5, 6, {relative_frame(5), relative_frame(6)}};
    a.frames[1].base_positions[4] = {0.25f, 0.5f, 0.0625f};
    ClipFeature b{22, 6, 6, {stitched_frame(6)}};
    ClipFeature m{23, 7, 7, {mesh_frame(7, 0)}};
    c.features = {a, b, m};
    c.base = {0.5f, 0.5f, 0.125f};
    c.up = {0, 0.6f, 0.8f};
    c.mode = RepresentationMode::automatic;
    return c;
}

// ---- bit-exact comparison -------------------------------------------------------------------------

inline std::string diff_floats(const float* a, const float* b, std::size_t n, const std::string& what)
{
    for (std::size_t i = 0; i < n; ++i)
        if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i]))
            return what + "[" + std::to_string(i) + "]: " + std::to_string(a[i]) + " vs " + std::to_string(b[i]);
    return {};
}
inline std::string diff_vec(const Vec3f& a, const Vec3f& b, const std::string& what) { return diff_floats(&a.x, &b.x, 3, what); }

inline std::string diff_image(const StampImage& a, const StampImage& b, const std::string& what)
{
    if (a.width != b.width || a.height != b.height || a.channels != b.channels || a.texels.size() != b.texels.size())
        return what + ": sizes differ";
    return diff_floats(a.texels.data(), b.texels.data(), a.texels.size(), what);
}

#define STS_DIFF(expr) \
    do { \
        std::string d_ = (expr); \
        if (!d_.empty()) return d_; \
    } while (0)

inline std::string diff_frame(const ClipFrame& a, const ClipFrame& b)
{
    if (a.source_frame != b.source_frame) return "source_frame";
    if (a.kind != b.kind) return "kind";
    if (a.stats.vertex_count != b.stats.vertex_count || a.stats.first_vertex != b.stats.first_vertex || a.stats.closed != b.stats.closed)
        return "stats ints";
    STS_DIFF(diff_vec(a.stats.center, b.stats.center, "stats.center"));
    STS_DIFF(diff_floats(&a.stats.area, &b.stats.area, 1, "stats.area"));
    STS_DIFF(diff_floats(&a.stats.volume, &b.stats.volume, 1, "stats.volume"));
    STS_DIFF(diff_vec(a.bbox.min, b.bbox.min, "bbox.min"));
    STS_DIFF(diff_vec(a.bbox.max, b.bbox.max, "bbox.max"));
    if (a.mesh.positions.size() != b.mesh.positions.size()) return "vertex count";
    STS_DIFF(diff_floats(reinterpret_cast<const float*>(a.mesh.positions.data()), reinterpret_cast<const float*>(b.mesh.positions.data()),
                         a.mesh.positions.size() * 3, "positions"));
    if (a.mesh.triangles != b.mesh.triangles) return "triangles";
    if (a.mesh.attributes.size() != b.mesh.attributes.size()) return "attribute count";
    for (std::size_t i = 0; i < a.mesh.attributes.size(); ++i) {
        const VertexAttribute &x = a.mesh.attributes[i], &y = b.mesh.attributes[i];
        if (x.name != y.name || x.components != y.components || x.values.size() != y.values.size()) return "attribute " + x.name;
        STS_DIFF(diff_floats(x.values.data(), y.values.data(), x.values.size(), "attribute " + x.name));
    }
    const DifferentialRepresentation &p = a.differential, &q = b.differential;
    STS_DIFF(diff_vec(p.frame.origin, q.frame.origin, "origin"));
    STS_DIFF(diff_vec(p.frame.tangent, q.frame.tangent, "tangent"));
    STS_DIFF(diff_vec(p.frame.bitangent, q.frame.bitangent, "bitangent"));
    STS_DIFF(diff_vec(p.frame.normal, q.frame.normal, "normal"));
    STS_DIFF(diff_floats(&p.frame.half_u, &q.frame.half_u, 1, "half_u"));
    STS_DIFF(diff_floats(&p.frame.half_v, &q.frame.half_v, 1, "half_v"));
    STS_DIFF(diff_floats(&p.fold_fraction, &q.fold_fraction, 1, "fold_fraction"));
    STS_DIFF(diff_image(p.displacement, q.displacement, "displacement"));
    STS_DIFF(diff_image(p.normal, q.normal, "normal image"));
    STS_DIFF(diff_image(p.support, q.support, "support"));
    if (a.boundary_loops != b.boundary_loops) return "boundary_loops";
    if (a.base_positions.size() != b.base_positions.size()) return "base position count";
    STS_DIFF(diff_floats(reinterpret_cast<const float*>(a.base_positions.data()), reinterpret_cast<const float*>(b.base_positions.data()),
                         a.base_positions.size() * 3, "base_positions"));
    STS_DIFF(diff_floats(&a.stamp_error, &b.stamp_error, 1, "stamp_error"));
    STS_DIFF(diff_floats(&a.round_trip_error, &b.round_trip_error, 1, "round_trip_error"));
    STS_DIFF(diff_floats(&a.stamp_transfer_error, &b.stamp_transfer_error, 1, "stamp_transfer_error"));
    return {};
}

inline std::string diff_clip(const Clip& a, const Clip& b)
{
    if (a.name != b.name) return "name";
    if (a.source_animation != b.source_animation) return "source_animation";
    STS_DIFF(diff_floats(&a.source_characteristic_length, &b.source_characteristic_length, 1, "L"));
    STS_DIFF(diff_vec(a.base, b.base, "base"));
    STS_DIFF(diff_vec(a.up, b.up, "up"));
    if (a.mode != b.mode) return "mode";
    if (a.features.size() != b.features.size()) return "feature count";
    for (std::size_t k = 0; k < a.features.size(); ++k) {
        const ClipFeature &x = a.features[k], &y = b.features[k];
        if (x.source_feature_id != y.source_feature_id || x.start != y.start || x.end != y.end) return "feature " + std::to_string(k);
        if (x.frames.size() != y.frames.size()) return "frame count of feature " + std::to_string(k);
        for (std::size_t t = 0; t < x.frames.size(); ++t) {
            const std::string d = diff_frame(x.frames[t], y.frames[t]);
            if (!d.empty()) return "feature " + std::to_string(k) + " frame " + std::to_string(t) + ": " + d;
        }
    }
    return {};
}

inline void expect_round_trip(const Clip& c)
{
    const Bytes bytes = encode_clip(c);
    const Clip back = decode_clip(bytes, "round trip");
    EXPECT_EQ(diff_clip(back, c), "");
    EXPECT_EQ(encode_clip(back), bytes);
}

/// Decodes and reports how it went: "ok", "input error", or anything else (a failure).
inline std::string outcome(const Bytes& b, InputError* caught = nullptr)
{
    try {
        decode_clip(b, "test");
        return "ok";
    } catch (const InputError& e) {
        if (caught) *caught = e;
        return "input error";
    } catch (const std::exception& e) {
        return std::string("other exception: ") + e.what();
    } catch (...) {
        return "unknown exception";
    }
}

inline InputError expect_input_error(const Bytes& b)
{
    InputError e("", {}, "");
    EXPECT_EQ(outcome(b, &e), "input error");
    return e;
}

/// As outcome(), and what decodes must meet encode_clip's preconditions and re-encode to bytes
/// that decode and encode again to the same bytes (decode_clip's \post, the fuzz target's check).
inline std::string outcome_reencoded(const Bytes& b)
{
    Clip clip;
    try {
        clip = decode_clip(b, "test");
    } catch (const InputError&) {
        return "input error";
    } catch (const std::exception& e) {
        return std::string("other exception: ") + e.what();
    }
    try {
        const Bytes once = encode_clip(clip);
        if (encode_clip(decode_clip(once, "re-encoded")) != once) return "re-encoding differs";
    } catch (const std::exception& e) {
        return std::string("re-encoding failed: ") + e.what();
    }
    return "ok";
}

/// Every prefix of `full` is refused with a byte offset; past the 28-byte header, as truncated at
/// the end of the input. Then with the header rewritten to match each prefix (length and CRC), so
/// the section parser itself must notice the missing data.
inline void expect_every_prefix_refused(const Bytes& full)
{
    for (std::size_t len = 0; len < full.size(); ++len) {
        const Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        const InputError e = expect_input_error(cut);
        ASSERT_EQ(e.location().kind, InputLocation::Kind::byte_offset) << len;
        if (len >= 28) {
            EXPECT_EQ(e.location().value, len) << "data runs out at the end of the input";
            EXPECT_NE(e.problem().find("truncated"), std::string::npos) << e.what();
        }
    }
    for (std::size_t len = 28; len < full.size(); ++len) {
        Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        fix_header(cut);
        const InputError e = expect_input_error(cut);
        EXPECT_LE(e.location().value, len) << e.what();
    }
}

/// Every single-bit flip of the header of `good` is refused with the message of the field it hit;
/// behind a repaired checksum, a flipped minor version or flags field either decodes (and
/// re-encodes to the same bytes) or is refused, never anything else.
inline void expect_header_bit_flips_refused(const Bytes& good)
{
    for (std::size_t at = 0; at < 28; ++at)
        for (int bit = 0; bit < 8; ++bit) {
            Bytes b = good;
            b[at] ^= std::byte(1 << bit);
            const InputError e = expect_input_error(b);
            const std::string& p = e.problem();
            if (at < 8) {
                EXPECT_NE(p.find("not a stsculpt clip file"), std::string::npos) << at << ": " << p;
                EXPECT_EQ(e.location().value, at);
            } else if (at < 10) {
                EXPECT_NE(p.find("unsupported major version"), std::string::npos) << at << ": " << p;
            } else if (at >= 16 && at < 24) {
                EXPECT_TRUE(p.find("truncated") != std::string::npos || p.find("after the end of the body") != std::string::npos)
                    << at << ": " << p;
            } else {
                // minor version, flags and the CRC itself: the checksum covers them.
                EXPECT_NE(p.find("checksum mismatch"), std::string::npos) << at << ": " << p;
                EXPECT_EQ(e.location().value, 24u);
            }
            if (at >= 10 && at < 16) {
                fix_header(b);
                const std::string o = outcome_reencoded(b);
                EXPECT_TRUE(o == "ok" || o == "input error") << at << " bit " << bit << ": " << o;
            }
        }
}

} // namespace stsculpt::clip_test
