// The feature file format (feature_file.h, proto/feature-file.md): round trips, the committed v1.0
// vector and v1.2 seed, the decoder's behaviour on truncated, corrupted, hostile and newer-minor
// input, and files of the older minors 1.0 and 1.1 (made here from a 1.2 file by taking the fields
// those versions lack off, as the spec lays them out). Files are taken apart and assembled here by
// the spec's layout (section walker, CRC via zlib), not by the encoder, so the expectations are
// independent of the code under test.

#include <gtest/gtest.h>
#include <unistd.h>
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

// ------------------------------------------------------------------------------------------------
// The largest single allocation while tracking is on: hostile counts must not cause big ones.
namespace {
std::atomic<bool> g_tracking{false};
std::atomic<std::size_t> g_largest{0};
} // namespace

// Out of line, so that GCC does not inline malloc/free into new/delete pairs and warn about them.
[[gnu::noinline]] void* operator new(std::size_t n)
{
    if (g_tracking.load(std::memory_order_relaxed)) {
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
void put_str(Bytes& b, const std::string& s)
{
    put(b, std::uint32_t(s.size()));
    for (char c : s) b.push_back(std::byte(c));
}

std::uint32_t spec_crc(const Bytes& file)
{
    uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(file.data()), 24);
    return std::uint32_t(crc32(crc, reinterpret_cast<const Bytef*>(file.data() + 28), uInt(file.size() - 28)));
}

/// Recomputes the body length and CRC fields after a test edits a file.
void fix_header(Bytes& file)
{
    set(file, 16, std::uint64_t(file.size() - 28));
    set(file, 24, spec_crc(file));
}

struct Section {
    std::string tag;
    Bytes payload;
};

std::vector<Section> split_sections(const Bytes& file)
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

Bytes assemble(std::uint16_t major, std::uint16_t minor, std::uint32_t flags, const std::vector<Section>& sections)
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
std::size_t payload_offset(const Bytes& file, std::size_t index)
{
    std::size_t at = 28;
    for (std::size_t i = 0; i < index; ++i) at += 12 + get<std::uint64_t>(file, at + 4);
    return at + 12;
}

/// The index of the first FRAM section whose kind byte (payload offset 4) is `kind`.
std::size_t first_frame_of_kind(const std::vector<Section>& s, int kind)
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
std::vector<Section> sections_as(const Bytes& v1_2_file, std::uint16_t minor)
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

StampImage image(std::uint32_t w, std::uint32_t h, std::uint32_t c, float (*value)(std::uint32_t, std::uint32_t, std::uint32_t))
{
    StampImage im{w, h, c, {}};
    for (std::uint32_t j = 0; j < h; ++j)
        for (std::uint32_t i = 0; i < w; ++i)
            for (std::uint32_t k = 0; k < c; ++k) im.texels.push_back(value(i, j, k));
    return im;
}

ClipFrame mesh_frame(std::uint32_t source_frame, float shift)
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

ClipFrame differential_frame(std::uint32_t source_frame, std::uint32_t w, std::uint32_t h, bool noisy)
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
ClipFrame stitched_frame(std::uint32_t source_frame)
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
ClipFrame relative_frame(std::uint32_t source_frame)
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
Clip stitched_clip();

/// Its base, up and mode differ from what a reader derives for a file before 1.2 (the stamp of
/// source frame 4: origin (2, 3, 0.1), normal +z, automatic), so a test can tell them apart.
Clip mixed_clip()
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
Clip relative_clip()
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

Clip stitched_clip()
{
    Clip c = mixed_clip();
    c.features.push_back({12, 20, 21, {stitched_frame(20), differential_frame(21, 4, 3, false)}});
    c.features.back().frames[1].stamp_error = c.features.back().frames[1].round_trip_error = 0.005f;
    return c;
}

/// The clip committed as tests/data/clips/v1_0_small.stsclip. Never change it: the file on disk was
/// written from it by a 1.0 encoder, and every later reader must decode it to exactly this (with
/// the base a reader derives for it, v1_0_vector_as_read()).
Clip v1_0_vector_clip()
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
Clip v1_0_vector_as_read()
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
Clip v1_2_seed_clip()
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

std::string diff_floats(const float* a, const float* b, std::size_t n, const std::string& what)
{
    for (std::size_t i = 0; i < n; ++i)
        if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i]))
            return what + "[" + std::to_string(i) + "]: " + std::to_string(a[i]) + " vs " + std::to_string(b[i]);
    return {};
}
std::string diff_vec(const Vec3f& a, const Vec3f& b, const std::string& what) { return diff_floats(&a.x, &b.x, 3, what); }

std::string diff_image(const StampImage& a, const StampImage& b, const std::string& what)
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

std::string diff_frame(const ClipFrame& a, const ClipFrame& b)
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

std::string diff_clip(const Clip& a, const Clip& b)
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

void expect_round_trip(const Clip& c)
{
    const Bytes bytes = encode_clip(c);
    const Clip back = decode_clip(bytes, "round trip");
    EXPECT_EQ(diff_clip(back, c), "");
    EXPECT_EQ(encode_clip(back), bytes);
}

/// Decodes and reports how it went: "ok", "input error", or anything else (a failure).
std::string outcome(const Bytes& b, InputError* caught = nullptr)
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

InputError expect_input_error(const Bytes& b)
{
    InputError e("", {}, "");
    EXPECT_EQ(outcome(b, &e), "input error");
    return e;
}

/// As outcome(), and what decodes must meet encode_clip's preconditions and re-encode to bytes
/// that decode and encode again to the same bytes (decode_clip's \post, the fuzz target's check).
std::string outcome_reencoded(const Bytes& b)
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

TEST(FeatureFileDecoder, EveryTruncatedLengthIsRefused)
{
    const Bytes full = encode_clip(mixed_clip());
    ASSERT_GT(full.size(), 1000u);
    for (std::size_t len = 0; len < full.size(); ++len) {
        const Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        const InputError e = expect_input_error(cut);
        ASSERT_EQ(e.location().kind, InputLocation::Kind::byte_offset) << len;
        if (len >= 28) {
            EXPECT_EQ(e.location().value, len) << "data runs out at the end of the input";
            EXPECT_NE(e.problem().find("truncated"), std::string::npos) << e.what();
        }
    }
}

TEST(FeatureFileDecoder, EveryTruncatedBodyWithAConsistentHeaderIsRefused)
{
    // The header is rewritten to match each prefix (length and CRC), so the section parser itself
    // must notice the missing data.
    const Bytes full = encode_clip(mixed_clip());
    for (std::size_t len = 28; len < full.size(); ++len) {
        Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        fix_header(cut);
        const InputError e = expect_input_error(cut);
        EXPECT_LE(e.location().value, len) << e.what();
    }
}

TEST(FeatureFileDecoder, HeaderBitFlipsAreRefusedWithTheRightMessage)
{
    const Bytes good = encode_clip(mixed_clip());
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
        }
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
    const Bytes full = encode_clip(relative_clip());
    for (std::size_t len = 0; len < full.size(); ++len) {
        const Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        const InputError e = expect_input_error(cut);
        ASSERT_EQ(e.location().kind, InputLocation::Kind::byte_offset) << len;
        if (len >= 28) {
            EXPECT_EQ(e.location().value, len) << "data runs out at the end of the input";
            EXPECT_NE(e.problem().find("truncated"), std::string::npos) << e.what();
        }
    }
    // With the header rewritten to match each prefix, the section parser must notice.
    for (std::size_t len = 28; len < full.size(); ++len) {
        Bytes cut(full.begin(), full.begin() + std::ptrdiff_t(len));
        fix_header(cut);
        const InputError e = expect_input_error(cut);
        EXPECT_LE(e.location().value, len) << e.what();
    }
}

TEST(FeatureFileVersions, HeaderBitFlipsOfARelativeFileAreRefusedWithTheRightMessage)
{
    const Bytes good = encode_clip(relative_clip());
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
                EXPECT_NE(p.find("checksum mismatch"), std::string::npos) << at << ": " << p;
                EXPECT_EQ(e.location().value, 24u);
            }
            // Behind a repaired checksum, a flipped minor version or flags field either decodes
            // or is refused, never anything else.
            if (at >= 10 && at < 16) {
                fix_header(b);
                const std::string o = outcome_reencoded(b);
                EXPECT_TRUE(o == "ok" || o == "input error") << at << " bit " << bit << ": " << o;
            }
        }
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
