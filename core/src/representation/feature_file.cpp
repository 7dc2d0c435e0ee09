// The feature file format (paper section 6, "Export and import"); the layout is specified in
// proto/feature-file.md, whose section names the comments below refer to.

#include "stsculpt/representation/feature_file.h"

#include <unistd.h>
#include <zlib.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <system_error>

#include "io/byte_reader.h"
#include "stsculpt/error.h"

namespace stsculpt {
namespace {

using io_detail::append_le;
using io_detail::ByteReader;
using Limits = ClipFileLimits;

constexpr std::array<char, 8> file_magic = {'S', 'T', 'S', 'C', 'L', 'I', 'P', '\0'};
constexpr std::size_t header_bytes = 28;
constexpr std::size_t crc_offset = 24;
constexpr std::size_t section_header_bytes = 12;
using Tag = std::array<char, 4>;
constexpr Tag tag_meta = {'M', 'E', 'T', 'A'};
constexpr Tag tag_feat = {'F', 'E', 'A', 'T'};
constexpr Tag tag_fram = {'F', 'R', 'A', 'M'};
// Flag bits 16-31 mark features a reader must understand; bits 0-15 may be ignored.
constexpr std::uint32_t required_flag_mask = 0xffff0000u;
// Version 1.1, required: the file holds stitched mesh frames (kind 2), which 1.0 readers cannot read.
constexpr std::uint32_t flag_stitched_frames = 0x00010000u;
// Version 1.2, required: the file holds relative mesh frames (kind 3).
constexpr std::uint32_t flag_relative_frames = 0x00020000u;
constexpr std::uint32_t known_flags = flag_stitched_frames | flag_relative_frames;

/// The flags a file of this minor version may set.
std::uint32_t flags_defined_by(std::uint16_t minor) { return minor == 0 ? 0u : minor == 1 ? flag_stitched_frames : known_flags; }

/// The base of a clip written before version 1.2 stored it: the smoothed base of its earliest
/// open frame (a stamp's frame, or the centroid of a stitched frame's loops), else the centre of
/// its first frame (the anchor those versions placed), with up = +z unless a stamp says otherwise.
/// Those versions did not require a unit stamp normal: up is that normal normalized, or +z where
/// it cannot be, so the result always meets encode_clip's preconditions (a unit up, a finite base).
void derive_base(Clip& clip)
{
    const ClipFrame* first = nullptr;
    const ClipFrame* open = nullptr;
    for (const ClipFeature& f : clip.features)
        for (const ClipFrame& fr : f.frames) {
            if (!first || fr.source_frame < first->source_frame) first = &fr;
            if (fr.kind != RepresentationKind::mesh && (!open || fr.source_frame < open->source_frame)) open = &fr;
        }
    clip.up = {0, 0, 1};
    if (open && open->kind == RepresentationKind::differential && open->differential.displacement.width > 0) {
        clip.base = open->differential.frame.origin;
        Vec3f up = open->differential.frame.normal;
        const auto unit = [](const Vec3f& v) { return std::fabs(norm(v) - 1) < 1e-3f; };
        if (!unit(up) && norm(up) > 0 && std::isfinite(norm(up))) up = up / norm(up);
        if (unit(up)) clip.up = up;
    } else if (open && open->kind == RepresentationKind::stitched_mesh && !open->boundary_loops.empty()) {
        // In double: a float sum of finite coordinates near the float range can overflow, while
        // their mean cannot leave it.
        double sum[3] = {0, 0, 0};
        std::size_t n = 0;
        for (const auto& loop : open->boundary_loops)
            for (std::uint32_t v : loop) {
                const Vec3f& p = open->mesh.positions[v];
                sum[0] += p.x, sum[1] += p.y, sum[2] += p.z, ++n;
            }
        clip.base = {float(sum[0] / double(n)), float(sum[1] / double(n)), float(sum[2] / double(n))};
    } else if (first) {
        clip.base = first->stats.center;
    }
}

enum class TexelEncoding : std::uint8_t { raw = 0, shuffled_zlib = 1 };

// The CRC covers the header before the CRC field as well as the body, so that a flipped version
// or flags byte is caught as surely as a flipped body byte. crc32_z takes 64-bit lengths.
std::uint32_t file_crc(const std::byte* header, const std::byte* body, std::size_t body_length)
{
    uLong crc = crc32_z(0L, reinterpret_cast<const Bytef*>(header), crc_offset);
    crc = crc32_z(crc, reinterpret_cast<const Bytef*>(body), body_length);
    return static_cast<std::uint32_t>(crc);
}

std::string tag_name(const std::byte* p)
{
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const auto c = static_cast<unsigned char>(p[i]);
        if (c >= 0x20 && c < 0x7f) {
            s += static_cast<char>(c);
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", c);
            s += hex;
        }
    }
    return "'" + s + "'";
}

bool is_tag(const std::byte* p, const Tag& t) { return std::memcmp(p, t.data(), 4) == 0; }

// ------------------------------------------------------------------------------------------------
// Encoder

/// The encoder's precondition check: the decoder would refuse whatever this lets through, so a file
/// that was written can always be read back.
class ClipChecker {
public:
    void check(const Clip& clip)
    {
        check_string(clip.name, "the clip name");
        finite(clip.base, "the clip base");
        finite(clip.up, "the clip up direction");
        if (!(std::fabs(norm(clip.up) - 1) < 1e-3f)) fail("the clip up direction is not a unit vector");
        if (static_cast<std::uint8_t>(clip.mode) > 2) fail("unknown representation mode");
        check_string(clip.source_animation, "the source animation name");
        if (!std::isfinite(clip.source_characteristic_length) || clip.source_characteristic_length < 0)
            fail("source_characteristic_length must be finite and >= 0");
        if (clip.features.size() > std::numeric_limits<std::uint32_t>::max()) fail("too many features");
        for (std::size_t k = 0; k < clip.features.size(); ++k) {
            const ClipFeature& f = clip.features[k];
            where_ = "feature " + std::to_string(k) + ": ";
            if (f.end < f.start) fail("end " + std::to_string(f.end) + " is before start " + std::to_string(f.start));
            if (std::uint64_t(f.end) - f.start + 1 != f.frames.size())
                fail("holds " + std::to_string(f.frames.size()) + " frames but spans " + std::to_string(f.start) + ".." +
                     std::to_string(f.end));
            for (std::size_t t = 0; t < f.frames.size(); ++t) {
                where_ = "feature " + std::to_string(k) + " frame " + std::to_string(t) + ": ";
                check(f.frames[t]);
            }
        }
    }

private:
    std::string where_;

    [[noreturn]] void fail(const std::string& problem) const { throw UsageError("encode_clip: " + where_ + problem); }

    void check_string(const std::string& s, const char* what) const
    {
        if (s.size() > Limits::max_string_bytes) fail(std::string(what) + " exceeds " + std::to_string(Limits::max_string_bytes) + " bytes");
    }
    void finite(float v, const char* what) const
    {
        if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    }
    void finite(const Vec3f& v, const char* what) const
    {
        if (!is_finite(v)) fail(std::string(what) + " is not finite");
    }
    void count(std::size_t n, const char* what) const
    {
        if (n > Limits::max_elements) fail(std::string(what) + " count " + std::to_string(n) + " exceeds the limit");
    }

    void check(const ClipFrame& fr) const
    {
        finite(fr.stats.center, "stats.center");
        finite(fr.stats.area, "stats.area");
        finite(fr.stats.volume, "stats.volume");
        for (int i = 0; i < 3; ++i)
            if (std::isnan(fr.bbox.min[i]) || std::isnan(fr.bbox.max[i])) fail("the bounding box holds a NaN");
        finite(fr.stamp_error, "stamp_error");
        finite(fr.round_trip_error, "round_trip_error");
        finite(fr.stamp_transfer_error, "stamp_transfer_error");
        if (fr.kind == RepresentationKind::mesh) {
            check(fr.mesh);
        } else if (fr.kind == RepresentationKind::differential) {
            check(fr.differential);
        } else if (fr.kind == RepresentationKind::stitched_mesh || fr.kind == RepresentationKind::relative_mesh) {
            check(fr.mesh);
            check_loops(fr.boundary_loops, fr.mesh.vertex_count());
            if (fr.kind == RepresentationKind::relative_mesh) {
                if (fr.base_positions.size() != fr.mesh.vertex_count()) fail("not one base position per vertex");
                for (const Vec3f& b : fr.base_positions) finite(b, "a base position");
            }
        } else {
            fail("unknown representation kind " + std::to_string(static_cast<int>(fr.kind)));
        }
    }

    void check(const TriangleMesh& m) const
    {
        count(m.positions.size(), "vertex");
        count(m.triangles.size(), "triangle");
        for (std::size_t v = 0; v < m.positions.size(); ++v)
            if (!is_finite(m.positions[v])) fail("vertex " + std::to_string(v) + " is not finite");
        for (std::size_t t = 0; t < m.triangles.size(); ++t)
            for (std::uint32_t i : m.triangles[t])
                if (i >= m.positions.size()) fail("triangle " + std::to_string(t) + " references vertex " + std::to_string(i));
        if (m.attributes.size() > Limits::max_attributes) fail("more than " + std::to_string(Limits::max_attributes) + " attributes");
        for (std::size_t a = 0; a < m.attributes.size(); ++a) {
            const VertexAttribute& attr = m.attributes[a];
            check_string(attr.name, "an attribute name");
            for (std::size_t b = 0; b < a; ++b)
                if (m.attributes[b].name == attr.name) fail("two attributes are named '" + attr.name + "'");
            if (attr.components < 1 || std::uint32_t(attr.components) > Limits::max_attribute_components)
                fail("attribute '" + attr.name + "' has " + std::to_string(attr.components) + " components");
            if (attr.values.size() != m.positions.size() * std::size_t(attr.components))
                fail("attribute '" + attr.name + "' holds " + std::to_string(attr.values.size()) + " values, not vertices x components");
            count(attr.values.size(), "attribute value");
            for (float v : attr.values) finite(v, "an attribute value");
        }
    }

    void check_loops(const std::vector<std::vector<std::uint32_t>>& loops, std::size_t vertices) const
    {
        count(loops.size(), "boundary loop");
        std::size_t total = 0;
        for (std::size_t l = 0; l < loops.size(); ++l) {
            if (loops[l].size() < 3) fail("boundary loop " + std::to_string(l) + " has fewer than 3 vertices");
            total += loops[l].size();
            for (std::uint32_t v : loops[l])
                if (v >= vertices) fail("boundary loop " + std::to_string(l) + " references vertex " + std::to_string(v));
        }
        count(total, "boundary loop index");
    }

    void check(const DifferentialRepresentation& d) const
    {
        const LocalFrame& lf = d.frame;
        finite(lf.origin, "frame.origin");
        finite(lf.tangent, "frame.tangent");
        finite(lf.bitangent, "frame.bitangent");
        finite(lf.normal, "frame.normal");
        finite(lf.half_u, "frame.half_u");
        finite(lf.half_v, "frame.half_v");
        if (lf.half_u < 0 || lf.half_v < 0) fail("negative stamp half extent");
        finite(d.fold_fraction, "fold_fraction");
        if (d.fold_fraction < 0 || d.fold_fraction > 1) fail("fold_fraction outside [0, 1]");
        const StampImage* images[3] = {&d.displacement, &d.normal, &d.support};
        const char* names[3] = {"displacement", "normal", "support"};
        const std::uint32_t channels[3] = {3, 3, 1};
        const StampImage* first = nullptr;
        for (int i = 0; i < 3; ++i) {
            const StampImage& im = *images[i];
            const bool empty = im.width == 0 && im.height == 0 && im.channels == 0;
            if (empty) {
                if (!im.texels.empty()) fail(std::string(names[i]) + " image is 0 x 0 but holds texels");
                continue;
            }
            if (im.width == 0 || im.height == 0 || im.width > Limits::max_image_dimension ||
                im.height > Limits::max_image_dimension)
                fail(std::string(names[i]) + " image is " + std::to_string(im.width) + " x " + std::to_string(im.height));
            if (im.channels != channels[i])
                fail(std::string(names[i]) + " image has " + std::to_string(im.channels) + " channels, not " +
                     std::to_string(channels[i]));
            const std::uint64_t n = std::uint64_t(im.width) * im.height * im.channels;
            count(n, "texel");
            if (im.texels.size() != n) fail(std::string(names[i]) + " image holds the wrong number of texels");
            if (first && (first->width != im.width || first->height != im.height))
                fail(std::string(names[i]) + " image size differs from the other stamp images");
            first = &im;
            for (float v : im.texels) finite(v, "a texel");
        }
    }
};

class Writer {
public:
    std::vector<std::byte> out;

    template <class T>
    void put(T v) { append_le(out, v); }
    void put(const Vec3f& v) { put(v.x); put(v.y); put(v.z); }
    void put_bytes(const void* p, std::size_t n)
    {
        const auto* b = static_cast<const std::byte*>(p);
        out.insert(out.end(), b, b + n);
    }
    void put_string(const std::string& s)
    {
        put(static_cast<std::uint32_t>(s.size()));
        put_bytes(s.data(), s.size());
    }
    /// Appends `count` 32-bit words (floats or uint32s) little-endian.
    void put_words(const void* p, std::size_t count)
    {
        const std::size_t at = out.size();
        put_bytes(p, count * 4);
        if constexpr (std::endian::native == std::endian::big)
            for (std::size_t i = 0; i < count; ++i) {
                std::uint32_t w;
                std::memcpy(&w, out.data() + at + 4 * i, 4);
                w = io_detail::byteswapped(w);
                std::memcpy(out.data() + at + 4 * i, &w, 4);
            }
    }
    /// Writes a section header with a placeholder length; end_section() patches it.
    std::size_t begin_section(const Tag& tag)
    {
        put_bytes(tag.data(), 4);
        put(std::uint64_t{0});
        return out.size();
    }
    void end_section(std::size_t payload_at)
    {
        std::vector<std::byte> len;
        append_le(len, static_cast<std::uint64_t>(out.size() - payload_at));
        std::memcpy(out.data() + payload_at - 8, len.data(), 8);
    }

    void put_image(const StampImage& im)
    {
        put(im.width);
        put(im.height);
        put(im.channels);
        const std::size_t n = im.texels.size();
        // Little-endian bytes, then byte planes (all first bytes, all second bytes, ...): stamps are
        // mostly zeros and smooth, so the exponent planes become long runs that deflate well.
        std::vector<std::byte> shuffled(n * 4);
        for (std::size_t i = 0; i < n; ++i) {
            std::uint32_t w = std::bit_cast<std::uint32_t>(im.texels[i]);
            for (std::size_t b = 0; b < 4; ++b) shuffled[b * n + i] = static_cast<std::byte>((w >> (8 * b)) & 0xff);
        }
        std::vector<std::byte> packed;
        if (n > 0) {
            uLongf packed_len = compressBound(static_cast<uLong>(shuffled.size()));
            packed.resize(packed_len);
            if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_len, reinterpret_cast<const Bytef*>(shuffled.data()),
                          static_cast<uLong>(shuffled.size()), 6) != Z_OK)
                throw std::bad_alloc();  // compress2 fails only for lack of memory with a sized buffer
            packed.resize(packed_len);
        }
        if (n > 0 && packed.size() < n * 4) {
            put(static_cast<std::uint8_t>(TexelEncoding::shuffled_zlib));
            put_bytes("\0\0\0", 3);
            put(static_cast<std::uint64_t>(packed.size()));
            put_bytes(packed.data(), packed.size());
        } else {
            put(static_cast<std::uint8_t>(TexelEncoding::raw));
            put_bytes("\0\0\0", 3);
            put(static_cast<std::uint64_t>(n * 4));
            put_words(im.texels.data(), n);
        }
    }

    void put_frame(const ClipFrame& fr)
    {
        const std::size_t at = begin_section(tag_fram);
        put(fr.source_frame);
        put(static_cast<std::uint8_t>(fr.kind));
        put(static_cast<std::uint8_t>(fr.stats.closed ? 1 : 0));
        put(std::uint16_t{0});
        put(fr.stats.vertex_count);
        put(fr.stats.first_vertex);
        put(fr.stats.center);
        put(fr.stats.area);
        put(fr.stats.volume);
        put(fr.bbox.min);
        put(fr.bbox.max);
        if (fr.kind != RepresentationKind::differential) {
            const TriangleMesh& m = fr.mesh;
            put(static_cast<std::uint64_t>(m.positions.size()));
            put_words(m.positions.data(), m.positions.size() * 3);
            put(static_cast<std::uint64_t>(m.triangles.size()));
            put_words(m.triangles.data(), m.triangles.size() * 3);
            put(static_cast<std::uint32_t>(m.attributes.size()));
            for (const VertexAttribute& a : m.attributes) {
                put_string(a.name);
                put(static_cast<std::uint32_t>(a.components));
                put_words(a.values.data(), a.values.size());
            }
            if (fr.kind == RepresentationKind::stitched_mesh || fr.kind == RepresentationKind::relative_mesh) {
                put(static_cast<std::uint32_t>(fr.boundary_loops.size()));
                for (const std::vector<std::uint32_t>& loop : fr.boundary_loops) {
                    put(static_cast<std::uint32_t>(loop.size()));
                    put_words(loop.data(), loop.size());
                }
            }
            if (fr.kind == RepresentationKind::relative_mesh) {
                put_words(fr.base_positions.data(), fr.base_positions.size() * 3);
            }
        } else {
            const DifferentialRepresentation& d = fr.differential;
            put(d.frame.origin);
            put(d.frame.tangent);
            put(d.frame.bitangent);
            put(d.frame.normal);
            put(d.frame.half_u);
            put(d.frame.half_v);
            put(d.fold_fraction);
            put_image(d.displacement);
            put_image(d.normal);
            put_image(d.support);
        }
        // Version 1.1 fields, then 1.2.
        put(fr.stamp_error);
        put(fr.round_trip_error);
        put(fr.stamp_transfer_error);
        end_section(at);
    }
};

// ------------------------------------------------------------------------------------------------
// Decoder

class Decoder {
public:
    Decoder(std::span<const std::byte> bytes, std::string_view source) : bytes_(bytes), source_(source) {}

    Clip decode()
    {
        const std::size_t body_length = check_header();
        ByteReader body(bytes_.subspan(header_bytes, body_length), source_, header_bytes);
        Clip clip;
        bool have_meta = false;
        std::uint32_t feature_count = 0;
        std::uint32_t frames_expected = 0;  // of the feature being read
        std::size_t feature_at = 0;
        auto check_feature_complete = [&](std::size_t at) {
            if (!clip.features.empty() && clip.features.back().frames.size() != frames_expected)
                body.fail_at(at, "feature " + std::to_string(clip.features.size() - 1) + " (section at byte " +
                                     std::to_string(header_bytes + feature_at) + ") declares " + std::to_string(frames_expected) +
                                     " frames but " + std::to_string(clip.features.back().frames.size()) + " FRAM sections follow");
        };

        while (body.remaining() > 0) {
            const std::size_t at = body.offset();
            body.require(section_header_bytes, "a section header");
            const std::byte* tag = body.here();
            body.skip(4, "a section tag");
            const auto length = body.read<std::uint64_t>("a section length");
            if (length > body.remaining())
                body.fail_at(at + section_header_bytes + body.remaining(),
                             "truncated: section " + tag_name(tag) + " at byte " + std::to_string(header_bytes + at) + " claims " +
                                 std::to_string(length) + " bytes, only " + std::to_string(body.remaining()) + " remain");
            ByteReader p(std::span(body.here(), length), source_, header_bytes + body.offset());
            body.skip(length, "a section payload");

            if (is_tag(tag, tag_meta)) {
                if (have_meta) body.fail_at(at, "a second META section");
                read_meta(p, clip, feature_count);
                have_meta = true;
            } else if (is_tag(tag, tag_feat)) {
                if (!have_meta) body.fail_at(at, "a FEAT section before the META section");
                check_feature_complete(at);
                if (clip.features.size() == feature_count)
                    body.fail_at(at, "more FEAT sections than the " + std::to_string(feature_count) + " features META declares");
                clip.features.push_back(read_feature(p, frames_expected));
                feature_at = at;
            } else if (is_tag(tag, tag_fram)) {
                if (clip.features.empty() || clip.features.back().frames.size() == frames_expected)
                    body.fail_at(at, "a FRAM section that no FEAT section expects");
                clip.features.back().frames.push_back(read_frame(p));
            } else if (!newer_minor_) {
                // A writer of this version never emits other tags: in such a file one is corruption.
                body.fail_at(at, "unknown section tag " + tag_name(tag) + " in a version 1." + std::to_string(minor_) + " file");
            }
            // Unknown tags of a newer minor version are skipped: their payload was stepped over above.
        }
        if (!have_meta) body.fail_at(body.offset(), "truncated: no META section");
        check_feature_complete(body.offset());
        if (clip.features.size() != feature_count)
            body.fail_at(body.offset(), "truncated: META declares " + std::to_string(feature_count) + " features, only " +
                                            std::to_string(clip.features.size()) + " FEAT sections follow");
        if (minor_ < 2) derive_base(clip);
        return clip;
    }

private:
    std::span<const std::byte> bytes_;
    std::string_view source_;
    std::uint16_t minor_ = 0;
    bool newer_minor_ = false;
    bool stitched_allowed_ = false;
    bool relative_allowed_ = false;

    [[noreturn]] void fail(std::size_t offset, std::string problem) const
    {
        throw InputError(std::string(source_), InputLocation::byte(offset), std::move(problem));
    }

    /// Validates the header and the checksum; returns the body length.
    std::size_t check_header()
    {
        const std::size_t size = bytes_.size();
        for (std::size_t i = 0; i < file_magic.size(); ++i) {
            if (i == size) fail(size, "truncated: the input ends inside the 8-byte magic");
            if (bytes_[i] != std::byte(file_magic[i]))
                fail(i, "not a stsculpt clip file (the magic \"STSCLIP\\0\" differs at this byte)");
        }
        ByteReader h(bytes_.first(std::min(size, header_bytes)), source_);
        h.skip(8, "magic");
        const auto major = h.read<std::uint16_t>("the major version");
        // Checked before anything else so that a future major version, whose header may differ
        // beyond this point, gets this message and not a misleading one.
        if (major != clip_file_major_version)
            fail(8, "unsupported major version " + std::to_string(major) + " (this reader reads version " +
                        std::to_string(clip_file_major_version) + ".x)");
        minor_ = h.read<std::uint16_t>("the minor version");
        newer_minor_ = minor_ > clip_file_minor_version;
        const auto flags = h.read<std::uint32_t>("the flags");
        const auto body_length = h.read<std::uint64_t>("the body length");
        const auto stored_crc = h.read<std::uint32_t>("the checksum");
        if (body_length > size - header_bytes)
            fail(size, "truncated: the header says the body has " + std::to_string(body_length) + " bytes, only " +
                           std::to_string(size - header_bytes) + " follow");
        if (body_length < size - header_bytes)
            fail(header_bytes + body_length, std::to_string(size - header_bytes - body_length) +
                                                 " bytes after the end of the body the header declares");
        const std::uint32_t crc = file_crc(bytes_.data(), bytes_.data() + header_bytes, body_length);
        if (crc != stored_crc) {
            char text[64];
            std::snprintf(text, sizeof text, " (stored %08x, computed %08x)", stored_crc, crc);
            fail(crc_offset, std::string("checksum mismatch") + text);
        }
        // Version 1.0 defines no flag, 1.1 the required bit 16 (stitched mesh frames), 1.2 bit 17
        // (relative mesh frames).
        const std::uint32_t defined = flags_defined_by(minor_);
        if (!newer_minor_ && (flags & ~defined) != 0)
            fail(12, "flags " + std::to_string(flags) + " set in a version 1." + std::to_string(minor_) + " file (" +
                         (minor_ == 0 ? std::string("none are defined") : "only " + std::to_string(defined) + " are defined") + ")");
        if (flags & required_flag_mask & ~known_flags)
            fail(12, "the file needs features this reader does not know (required flag bits " +
                         std::to_string(flags & required_flag_mask & ~known_flags) + ")");
        stitched_allowed_ = (flags & flag_stitched_frames) != 0;
        relative_allowed_ = (flags & flag_relative_frames) != 0;
        return static_cast<std::size_t>(body_length);
    }

    /// Strict mode (a file of this reader's minor version or older) refuses what a newer minor may add.
    void end_payload(ByteReader& p, const char* what) const
    {
        if (!newer_minor_ && p.remaining() != 0)
            p.fail(std::to_string(p.remaining()) + " bytes after the last field of the " + what + " section");
    }
    void reserved_zero(ByteReader& p, std::size_t n, const char* what) const
    {
        const std::size_t at = p.offset();
        p.require(n, what);
        for (std::size_t i = 0; i < n; ++i)
            if (!newer_minor_ && p.here()[i] != std::byte{0}) p.fail_at(at + i, std::string(what) + " is not zero");
        p.skip(n, what);
    }

    std::string read_string(ByteReader& p, const char* what) const
    {
        const std::size_t at = p.offset();
        const auto n = p.read<std::uint32_t>(what);
        if (n > Limits::max_string_bytes)
            p.fail_at(at, std::string(what) + " length " + std::to_string(n) + " exceeds the limit of " +
                              std::to_string(Limits::max_string_bytes) + " bytes");
        p.require(n, what);
        std::string s(reinterpret_cast<const char*>(p.here()), n);
        p.skip(n, what);
        return s;
    }

    float read_finite(ByteReader& p, const char* what) const
    {
        const std::size_t at = p.offset();
        const auto v = p.read<float>(what);
        if (!std::isfinite(v)) p.fail_at(at, std::string(what) + " is not finite");
        return v;
    }
    Vec3f read_vec(ByteReader& p, const char* what, bool allow_infinite = false) const
    {
        const std::size_t at = p.offset();
        Vec3f v;
        v.x = p.read<float>(what);
        v.y = p.read<float>(what);
        v.z = p.read<float>(what);
        const bool bad = allow_infinite ? (std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z)) : !is_finite(v);
        if (bad) p.fail_at(at, std::string(what) + (allow_infinite ? " holds a NaN" : " is not finite"));
        return v;
    }

    /// A u64 element count, checked against the limit and against the bytes present (item_bytes
    /// each) before the caller allocates anything.
    std::size_t read_count(ByteReader& p, const char* what, std::size_t item_bytes) const
    {
        const std::size_t at = p.offset();
        const auto n = p.read<std::uint64_t>(std::string(what) + " count");
        if (n > Limits::max_elements)
            p.fail_at(at, std::string(what) + " count " + std::to_string(n) + " exceeds the limit of " +
                              std::to_string(Limits::max_elements));
        if (n > p.remaining() / item_bytes)
            p.fail_at(at, "truncated: " + std::to_string(n) + " " + what + " need " + std::to_string(n * item_bytes) +
                              " bytes, only " + std::to_string(p.remaining()) + " remain in the section");
        return static_cast<std::size_t>(n);
    }

    /// Copies `count` little-endian 32-bit words (count * 4 bytes, already bounds-checked).
    static void copy_words(void* dst, const std::byte* src, std::size_t count)
    {
        if (count == 0) return;  // dst may be null then, which memcpy does not allow
        std::memcpy(dst, src, count * 4);
        if constexpr (std::endian::native == std::endian::big) {
            auto* w = static_cast<std::uint32_t*>(dst);
            for (std::size_t i = 0; i < count; ++i) w[i] = io_detail::byteswapped(w[i]);
        }
    }

    void read_meta(ByteReader& p, Clip& clip, std::uint32_t& feature_count) const
    {
        clip.name = read_string(p, "the clip name");
        clip.source_animation = read_string(p, "the source animation name");
        const std::size_t at = p.offset();
        clip.source_characteristic_length = read_finite(p, "source_characteristic_length");
        if (clip.source_characteristic_length < 0) p.fail_at(at, "negative source_characteristic_length");
        feature_count = p.read<std::uint32_t>("the feature count");
        if (minor_ >= 2) {
            clip.base = read_vec(p, "the clip base");
            const std::size_t up_at = p.offset();
            clip.up = read_vec(p, "the clip up direction");
            if (!(std::fabs(norm(clip.up) - 1) < 1e-3f)) p.fail_at(up_at, "the clip up direction is not a unit vector");
            const std::size_t mode_at = p.offset();
            const auto mode = p.read<std::uint8_t>("the representation mode");
            if (mode > 2) p.fail_at(mode_at, "unknown representation mode " + std::to_string(mode));
            clip.mode = static_cast<RepresentationMode>(mode);
            reserved_zero(p, 3, "the reserved META field");
        }
        end_payload(p, "META");
    }

    ClipFeature read_feature(ByteReader& p, std::uint32_t& frames_expected) const
    {
        ClipFeature f;
        f.source_feature_id = p.read<std::uint32_t>("source_feature_id");
        const std::size_t start_at = p.offset();
        f.start = p.read<std::uint32_t>("start");
        f.end = p.read<std::uint32_t>("end");
        const std::size_t count_at = p.offset();
        frames_expected = p.read<std::uint32_t>("the frame count");
        if (f.end < f.start) p.fail_at(start_at, "end " + std::to_string(f.end) + " is before start " + std::to_string(f.start));
        if (std::uint64_t(f.end) - f.start + 1 != frames_expected)
            p.fail_at(count_at, "frame count " + std::to_string(frames_expected) + " disagrees with the span " +
                                    std::to_string(f.start) + ".." + std::to_string(f.end));
        end_payload(p, "FEAT");
        // No reserve from the declared count: frames are appended as their sections arrive, so the
        // count alone cannot make the decoder allocate.
        return f;
    }

    ClipFrame read_frame(ByteReader& p) const
    {
        ClipFrame fr;
        fr.source_frame = p.read<std::uint32_t>("source_frame");
        const std::size_t kind_at = p.offset();
        const auto kind = p.read<std::uint8_t>("the representation kind");
        if (kind > 3) p.fail_at(kind_at, "unknown representation kind " + std::to_string(kind));
        if (kind == 2 && !stitched_allowed_)
            p.fail_at(kind_at, "a stitched mesh frame (kind 2) in a file whose flags do not declare them (bit 16)");
        if (kind == 3 && !relative_allowed_)
            p.fail_at(kind_at, "a relative mesh frame (kind 3) in a file whose flags do not declare them (bit 17)");
        fr.kind = static_cast<RepresentationKind>(kind);
        const auto closed = p.read<std::uint8_t>("stats.closed");
        if (closed > 1) p.fail_at(kind_at + 1, "stats.closed is " + std::to_string(closed) + ", not 0 or 1");
        fr.stats.closed = closed == 1;
        reserved_zero(p, 2, "the reserved frame field");
        fr.stats.vertex_count = p.read<std::uint32_t>("stats.vertex_count");
        fr.stats.first_vertex = p.read<std::uint32_t>("stats.first_vertex");
        fr.stats.center = read_vec(p, "stats.center");
        fr.stats.area = read_finite(p, "stats.area");
        fr.stats.volume = read_finite(p, "stats.volume");
        // An empty box is stored as its +-infinity sentinel, so only NaN is refused here.
        fr.bbox.min = read_vec(p, "bbox.min", true);
        fr.bbox.max = read_vec(p, "bbox.max", true);
        if (fr.kind == RepresentationKind::differential) {
            read_differential(p, fr.differential);
        } else {
            read_mesh(p, fr.mesh);
            if (fr.kind != RepresentationKind::mesh) read_loops(p, fr.boundary_loops, fr.mesh.vertex_count());
            if (fr.kind == RepresentationKind::relative_mesh) {
                const std::size_t nv = fr.mesh.vertex_count();
                p.require(nv * 12, "the base positions");
                const std::size_t at = p.offset();
                fr.base_positions.resize(nv);
                copy_words(fr.base_positions.data(), p.here(), nv * 3);
                p.skip(nv * 12, "the base positions");
                for (std::size_t v = 0; v < nv; ++v)
                    if (!is_finite(fr.base_positions[v]))
                        p.fail_at(at + 12 * v, "base position " + std::to_string(v) + " is not finite");
            }
        }
        if (minor_ >= 1) {
            fr.stamp_error = read_finite(p, "stamp_error");
            fr.round_trip_error = read_finite(p, "round_trip_error");
        }
        if (minor_ >= 2) fr.stamp_transfer_error = read_finite(p, "stamp_transfer_error");
        end_payload(p, "FRAM");
        return fr;
    }

    void read_mesh(ByteReader& p, TriangleMesh& m) const
    {
        const std::size_t nv = read_count(p, "vertices", 12);
        const std::size_t positions_at = p.offset();
        m.positions.resize(nv);
        copy_words(m.positions.data(), p.here(), nv * 3);
        p.skip(nv * 12, "positions");
        for (std::size_t v = 0; v < nv; ++v)
            if (!is_finite(m.positions[v]))
                p.fail_at(positions_at + 12 * v, "vertex " + std::to_string(v) + " has a non-finite coordinate");

        const std::size_t nt = read_count(p, "triangles", 12);
        const std::size_t triangles_at = p.offset();
        m.triangles.resize(nt);
        copy_words(m.triangles.data(), p.here(), nt * 3);
        p.skip(nt * 12, "triangles");
        for (std::size_t t = 0; t < nt; ++t)
            for (int c = 0; c < 3; ++c)
                if (m.triangles[t][c] >= nv)
                    p.fail_at(triangles_at + 12 * t + 4 * c, "triangle " + std::to_string(t) + " references vertex " +
                                                                 std::to_string(m.triangles[t][c]) + " but the mesh has " +
                                                                 std::to_string(nv) + " vertices");

        const std::size_t count_at = p.offset();
        const auto na = p.read<std::uint32_t>("the attribute count");
        if (na > Limits::max_attributes)
            p.fail_at(count_at, "attribute count " + std::to_string(na) + " exceeds the limit of " + std::to_string(Limits::max_attributes));
        for (std::uint32_t a = 0; a < na; ++a) {
            const std::size_t attr_at = p.offset();
            VertexAttribute attr;
            attr.name = read_string(p, "an attribute name");
            for (const VertexAttribute& other : m.attributes)
                if (other.name == attr.name) p.fail_at(attr_at, "a second attribute named '" + attr.name + "'");
            const std::size_t comp_at = p.offset();
            const auto components = p.read<std::uint32_t>("the attribute components");
            if (components < 1 || components > Limits::max_attribute_components)
                p.fail_at(comp_at, "attribute '" + attr.name + "' has " + std::to_string(components) + " components (1 to " +
                                       std::to_string(Limits::max_attribute_components) + " allowed)");
            attr.components = static_cast<int>(components);
            const std::uint64_t n = std::uint64_t(nv) * components;
            if (n > Limits::max_elements)
                p.fail_at(comp_at, "attribute '" + attr.name + "' has " + std::to_string(n) + " values, beyond the limit");
            if (n > p.remaining() / 4)
                p.fail_at(comp_at, "truncated: attribute '" + attr.name + "' needs " + std::to_string(n * 4) + " bytes, only " +
                                       std::to_string(p.remaining()) + " remain in the section");
            const std::size_t values_at = p.offset();
            attr.values.resize(static_cast<std::size_t>(n));
            copy_words(attr.values.data(), p.here(), attr.values.size());
            p.skip(attr.values.size() * 4, "attribute values");
            for (std::size_t i = 0; i < attr.values.size(); ++i)
                if (!std::isfinite(attr.values[i]))
                    p.fail_at(values_at + 4 * i, "attribute '" + attr.name + "' value " + std::to_string(i) + " is not finite");
            m.attributes.push_back(std::move(attr));
        }
    }

    void read_loops(ByteReader& p, std::vector<std::vector<std::uint32_t>>& loops, std::size_t vertices) const
    {
        const std::size_t count_at = p.offset();
        const auto count = p.read<std::uint32_t>("the boundary loop count");
        // Each loop takes at least 4 + 3 * 4 bytes: the count cannot make the decoder allocate more
        // than the section backs.
        if (count > p.remaining() / 16)
            p.fail_at(count_at, "truncated: " + std::to_string(count) + " boundary loops need at least " +
                                    std::to_string(std::uint64_t(count) * 16) + " bytes, only " + std::to_string(p.remaining()) +
                                    " remain in the section");
        loops.resize(count);
        for (std::uint32_t l = 0; l < count; ++l) {
            const std::size_t at = p.offset();
            const auto n = p.read<std::uint32_t>("a boundary loop length");
            if (n < 3) p.fail_at(at, "boundary loop " + std::to_string(l) + " has " + std::to_string(n) + " vertices (at least 3)");
            if (n > p.remaining() / 4)
                p.fail_at(at, "truncated: boundary loop " + std::to_string(l) + " needs " + std::to_string(std::uint64_t(n) * 4) +
                                  " bytes, only " + std::to_string(p.remaining()) + " remain in the section");
            const std::size_t indices_at = p.offset();
            loops[l].resize(n);
            copy_words(loops[l].data(), p.here(), n);
            p.skip(std::size_t(n) * 4, "boundary loop indices");
            for (std::uint32_t k = 0; k < n; ++k)
                if (loops[l][k] >= vertices)
                    p.fail_at(indices_at + 4 * k, "boundary loop " + std::to_string(l) + " references vertex " +
                                                      std::to_string(loops[l][k]) + " but the mesh has " + std::to_string(vertices) +
                                                      " vertices");
        }
    }

    void read_differential(ByteReader& p, DifferentialRepresentation& d) const
    {
        d.frame.origin = read_vec(p, "frame.origin");
        d.frame.tangent = read_vec(p, "frame.tangent");
        d.frame.bitangent = read_vec(p, "frame.bitangent");
        d.frame.normal = read_vec(p, "frame.normal");
        const std::size_t half_at = p.offset();
        d.frame.half_u = read_finite(p, "frame.half_u");
        d.frame.half_v = read_finite(p, "frame.half_v");
        if (d.frame.half_u < 0 || d.frame.half_v < 0) p.fail_at(half_at, "negative stamp half extent");
        const std::size_t fold_at = p.offset();
        d.fold_fraction = read_finite(p, "fold_fraction");
        if (d.fold_fraction < 0 || d.fold_fraction > 1) p.fail_at(fold_at, "fold_fraction outside [0, 1]");
        const StampImage* sized = nullptr;
        read_image(p, d.displacement, "displacement", 3, sized);
        read_image(p, d.normal, "normal", 3, sized);
        read_image(p, d.support, "support", 1, sized);
    }

    void read_image(ByteReader& p, StampImage& im, const std::string& name, std::uint32_t required_channels,
                    const StampImage*& sized) const
    {
        const std::size_t at = p.offset();
        im.width = p.read<std::uint32_t>("an image width");
        im.height = p.read<std::uint32_t>("an image height");
        im.channels = p.read<std::uint32_t>("an image channel count");
        const std::size_t encoding_at = p.offset();
        const auto encoding = p.read<std::uint8_t>("an image encoding");
        reserved_zero(p, 3, "the reserved image field");
        const std::size_t length_at = p.offset();
        const auto stored = p.read<std::uint64_t>("an image data length");
        const std::string what = "the " + name + " image";

        const bool empty = im.width == 0 && im.height == 0 && im.channels == 0;
        if (!empty) {
            if (im.width == 0 || im.height == 0 || im.width > Limits::max_image_dimension || im.height > Limits::max_image_dimension)
                p.fail_at(at, what + " is " + std::to_string(im.width) + " x " + std::to_string(im.height) + " (1 to " +
                                  std::to_string(Limits::max_image_dimension) + " per side, or 0 x 0 x 0 for none)");
            if (im.channels > Limits::max_image_channels || im.channels != required_channels)
                p.fail_at(at + 8, what + " has " + std::to_string(im.channels) + " channels, not " + std::to_string(required_channels));
            if (sized && (sized->width != im.width || sized->height != im.height))
                p.fail_at(at, what + " is " + std::to_string(im.width) + " x " + std::to_string(im.height) +
                                  ", unlike the other stamp images of its frame (" + std::to_string(sized->width) + " x " +
                                  std::to_string(sized->height) + ")");
        }
        const std::uint64_t n = std::uint64_t(im.width) * im.height * im.channels;
        if (n > Limits::max_elements)
            p.fail_at(at, what + " has " + std::to_string(n) + " texels, beyond the limit of " + std::to_string(Limits::max_elements));
        const std::uint64_t raw_bytes = n * 4;
        if (stored > p.remaining())
            p.fail_at(length_at, "truncated: " + what + " data needs " + std::to_string(stored) + " bytes, only " +
                                     std::to_string(p.remaining()) + " remain in the section");
        const std::size_t data_at = p.offset();
        const std::span<const std::byte> data(p.here(), static_cast<std::size_t>(stored));

        if (encoding == static_cast<std::uint8_t>(TexelEncoding::raw)) {
            if (stored != raw_bytes)
                p.fail_at(length_at, what + " is stored raw in " + std::to_string(stored) + " bytes, but " + std::to_string(im.width) +
                                         " x " + std::to_string(im.height) + " x " + std::to_string(im.channels) + " texels take " +
                                         std::to_string(raw_bytes));
            im.texels.resize(static_cast<std::size_t>(n));
            copy_words(im.texels.data(), data.data(), im.texels.size());
        } else if (encoding == static_cast<std::uint8_t>(TexelEncoding::shuffled_zlib)) {
            if (n == 0) p.fail_at(encoding_at, what + " is empty but stored compressed");
            if (raw_bytes > stored * Limits::max_deflate_ratio)
                p.fail_at(length_at, what + " claims " + std::to_string(raw_bytes) + " bytes from " + std::to_string(stored) +
                                         " compressed bytes, more than deflate can expand (" +
                                         std::to_string(Limits::max_deflate_ratio) + ":1)");
            std::vector<std::byte> shuffled(static_cast<std::size_t>(raw_bytes));
            uLongf out_len = static_cast<uLongf>(raw_bytes);
            uLong in_len = static_cast<uLong>(stored);
            const int ret = uncompress2(reinterpret_cast<Bytef*>(shuffled.data()), &out_len,
                                        reinterpret_cast<const Bytef*>(data.data()), &in_len);
            if (ret == Z_MEM_ERROR) throw std::bad_alloc();
            if (ret != Z_OK)
                p.fail_at(data_at, "corrupt compressed " + what + " (zlib: " +
                                       (ret == Z_BUF_ERROR ? std::string("more or less data than the image size") : std::string(zError(ret))) + ")");
            if (out_len != raw_bytes || in_len != stored)
                p.fail_at(data_at, "compressed " + what + " holds " + std::to_string(out_len) + " bytes in " + std::to_string(in_len) +
                                       " of its " + std::to_string(stored) + " stored bytes; expected " + std::to_string(raw_bytes));
            im.texels.resize(static_cast<std::size_t>(n));
            const std::size_t count = im.texels.size();
            for (std::size_t i = 0; i < count; ++i) {
                std::uint32_t w = 0;
                for (std::size_t b = 0; b < 4; ++b) w |= std::uint32_t(std::to_integer<std::uint8_t>(shuffled[b * count + i])) << (8 * b);
                im.texels[i] = std::bit_cast<float>(w);
            }
        } else {
            p.fail_at(encoding_at, what + " has unknown texel encoding " + std::to_string(encoding));
        }
        p.skip(static_cast<std::size_t>(stored), "image data");
        for (std::size_t i = 0; i < im.texels.size(); ++i)
            if (!std::isfinite(im.texels[i]))
                p.fail_at(encoding == 0 ? data_at + 4 * i : data_at, what + " texel value " + std::to_string(i) + " is not finite");
        if (!empty) sized = &im;
    }
};

} // namespace

std::vector<std::byte> encode_clip(const Clip& clip)
{
    ClipChecker().check(clip);
    Writer w;
    w.put_bytes(file_magic.data(), file_magic.size());
    w.put(clip_file_major_version);
    w.put(clip_file_minor_version);
    std::uint32_t flags = 0;
    for (const ClipFeature& f : clip.features)
        for (const ClipFrame& fr : f.frames) {
            if (fr.kind == RepresentationKind::stitched_mesh) flags |= flag_stitched_frames;
            if (fr.kind == RepresentationKind::relative_mesh) flags |= flag_relative_frames;
        }
    w.put(flags);
    w.put(std::uint64_t{0});  // body length, patched below
    w.put(std::uint32_t{0});  // CRC, patched below

    const std::size_t meta = w.begin_section(tag_meta);
    w.put_string(clip.name);
    w.put_string(clip.source_animation);
    w.put(clip.source_characteristic_length);
    w.put(static_cast<std::uint32_t>(clip.features.size()));
    w.put(clip.base);
    w.put(clip.up);
    w.put(static_cast<std::uint8_t>(clip.mode));
    w.put_bytes("\0\0\0", 3);
    w.end_section(meta);
    for (const ClipFeature& f : clip.features) {
        const std::size_t feat = w.begin_section(tag_feat);
        w.put(f.source_feature_id);
        w.put(f.start);
        w.put(f.end);
        w.put(static_cast<std::uint32_t>(f.frames.size()));
        w.end_section(feat);
        for (const ClipFrame& fr : f.frames) w.put_frame(fr);
    }

    std::vector<std::byte>& out = w.out;
    const std::uint64_t body_length = out.size() - header_bytes;
    std::vector<std::byte> patch;
    append_le(patch, body_length);
    std::memcpy(out.data() + 16, patch.data(), 8);
    patch.clear();
    append_le(patch, file_crc(out.data(), out.data() + header_bytes, static_cast<std::size_t>(body_length)));
    std::memcpy(out.data() + crc_offset, patch.data(), 4);
    return std::move(out);
}

Clip decode_clip(std::span<const std::byte> bytes, std::string_view source) { return Decoder(bytes, source).decode(); }

void write_clip_file(const std::filesystem::path& path, const Clip& clip)
{
    const std::vector<std::byte> bytes = encode_clip(clip);
    std::filesystem::path dir = path.parent_path();
    if (dir.empty()) dir = ".";
    // Same folder as the target, so that the rename stays on one file system and is atomic.
    std::random_device rd;
    const std::filesystem::path tmp =
        dir / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    auto fail = [&](const std::string& what) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw IoError(path.string() + ": " + what);
    };
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw IoError(path.string() + ": cannot create " + tmp.string() + ": " + std::strerror(errno));
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 &&
                         ::fsync(::fileno(f)) == 0;
    const int saved_errno = errno;
    if (std::fclose(f) != 0 || !written) fail(std::string("cannot write: ") + std::strerror(written ? errno : saved_errno));
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) fail("cannot rename " + tmp.string() + " over it: " + ec.message());
}

Clip read_clip_file(const std::filesystem::path& path)
{
    std::error_code ec;
    // An ifstream opens a folder without complaint on Linux and then reports a bogus size.
    if (std::filesystem::is_directory(path, ec)) throw IoError(path.string() + ": is a folder, not a clip file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path.string() + ": cannot open for reading");
    std::vector<std::byte> bytes;
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) throw IoError(path.string() + ": cannot determine the file size");
    in.seekg(0, std::ios::beg);
    bytes.resize(static_cast<std::size_t>(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) throw IoError(path.string() + ": read error");
    return decode_clip(bytes, path.string());
}

} // namespace stsculpt
