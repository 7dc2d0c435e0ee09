#pragma once
/// \file feature_file.h
/// \brief The binary feature file ("clip file", `.stsclip`): paper section 6, "Export and import"
///        ("a dedicated binary file format which stores its representation at each frame").
///
/// The byte layout, the version rules and everything the decoder refuses are specified in
/// `proto/feature-file.md`; this header states the contracts of the four functions. In short: a
/// 28-byte little-endian header (magic "STSCLIP\0", major and minor version, flags, body length,
/// CRC-32) followed by tagged, length-prefixed sections (META, then FEAT + its FRAM sections per
/// feature). Readers skip sections and trailing section fields that a newer minor version adds;
/// a different major version is refused.
///
/// The decoder is meant for untrusted bytes (uploads, files from elsewhere): every read is
/// bounds-checked, every count is checked against the bytes actually present and against fixed
/// limits before anything is allocated, and every problem is reported as an InputError naming the
/// source and the byte offset. It is its own fuzz entry point: any byte string either decodes or
/// throws InputError.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "stsculpt/representation/clip.h"

namespace stsculpt {

/// The version this library writes. It reads every 1.x file: 1.0 to 1.2 exactly, newer minors by
/// skipping what it does not know. 1.1 adds stitched mesh frames (kind 2, announced by the required
/// flag bit 16 so that 1.0 readers refuse such files clearly) and two trailing FRAM fields (the
/// round-trip errors measured at copy time). 1.2 adds relative mesh frames (kind 3, required flag
/// bit 17), the clip's base, up direction and representation mode (trailing META fields) and the
/// stamp's transfer error (a trailing FRAM field); files before 1.2 get their base from their
/// frames when read (proto/feature-file.md, "Versions").
inline constexpr std::uint16_t clip_file_major_version = 1;
inline constexpr std::uint16_t clip_file_minor_version = 2;

/// Limits shared by the encoder and the decoder (see proto/feature-file.md, "Limits"): the encoder
/// refuses a clip that exceeds them so that everything written can be read back.
struct ClipFileLimits {
    static constexpr std::uint64_t max_elements = std::uint64_t(1) << 28;  ///< per array (vertices, triangles, attribute values, texels)
    static constexpr std::uint32_t max_string_bytes = 1u << 20;
    static constexpr std::uint32_t max_attributes = 256;
    static constexpr std::uint32_t max_attribute_components = 64;
    static constexpr std::uint32_t max_image_dimension = 16384;
    static constexpr std::uint32_t max_image_channels = 8;
    /// Deflate cannot expand a stream by more than 1032:1, so a compressed texel block that claims
    /// more is refused before the output is allocated.
    static constexpr std::uint64_t max_deflate_ratio = 1032;
};

/// \brief Encodes a clip into the current version (1.2) of the feature file format.
///
/// Only the representation that `kind` names is stored for each frame: a mesh frame's
/// `differential` and a differential frame's `mesh` are not written (they read back as defaults);
/// `boundary_loops` only for a stitched or relative mesh frame, `base_positions` only for a
/// relative mesh frame.
/// Texel blocks are stored byte-shuffled and zlib-compressed where that is smaller, raw otherwise.
/// \pre every feature has frames.size() == end - start + 1; every mesh satisfies the TriangleMesh
///      invariant; every image has texels.size() == width * height * channels and is either empty
///      (0 x 0 x 0) or has 3 (displacement, normal) or 1 (support) channels, the non-empty images of
///      one frame sharing width and height; positions, stats, frame vectors, attribute values and
///      texels, stamp_error, round_trip_error and stamp_transfer_error are finite, bounding boxes
///      free of NaN; a stitched or relative frame's loops have at least 3 indices each, all below
///      its vertex count; a relative frame has one finite base position per vertex; the clip's
///      base is finite and its up a unit vector; sizes within ClipFileLimits.
/// \post decode_clip(encode_clip(c)) equals c (as restricted above) bit for bit, and encoding that
///       result again gives the same bytes.
/// \throw UsageError naming the first feature, frame and field that breaks a precondition.
std::vector<std::byte> encode_clip(const Clip& clip);

/// \brief Decodes a feature file of any 1.x version.
/// \param source the name used in error messages (a path, "upload", ...).
/// \post the result satisfies every precondition of encode_clip.
/// \throw InputError (source, byte offset, problem) for anything else: a wrong magic, an
///        unsupported major version ("unsupported major version N"), a body length that disagrees
///        with the input size, "checksum mismatch" (at the offset of the CRC field), truncated data
///        (at the offset where it ran out), counts beyond the data or ClipFileLimits, out-of-range
///        indices, non-finite values, corrupt compressed texels, missing or extra features and
///        frames. Nothing else escapes for any input, and no allocation exceeds what the input's
///        bytes can back (at most ClipFileLimits::max_deflate_ratio times a compressed block).
Clip decode_clip(std::span<const std::byte> bytes, std::string_view source);

/// \brief Writes encode_clip(clip) to `path` atomically: into a temporary file in the same folder,
///        flushed to disk, then renamed over `path`, so readers never see a partial file.
/// \throw UsageError as encode_clip; IoError when the file cannot be written or renamed (the
///        temporary file is removed then).
void write_clip_file(const std::filesystem::path& path, const Clip& clip);

/// \brief Reads and decodes the feature file at `path` (the path is the error source name).
/// \throw IoError when it cannot be opened or read; InputError as decode_clip.
Clip read_clip_file(const std::filesystem::path& path);

} // namespace stsculpt
