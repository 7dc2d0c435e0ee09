#pragma once
/// \file sequence.h
/// \brief Finding the frames of a mesh sequence on disk.
///
/// A sequence is a folder of numbered frames or a printf pattern such as `run/frame_%04d.obj`
/// (`%d`, `%Nd` or `%0Nd`, one conversion). A frame's number is the last run of digits in its file
/// name; frames are ordered by that number and indexed from 0 in that order. Missing numbers are
/// reported as gaps, never renumbered silently.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stsculpt/io/mesh_io.h"

namespace stsculpt {

struct SequenceFrameFile {
    std::int64_t number = 0;  ///< the last run of digits in the file name
    std::filesystem::path path;
    std::uintmax_t file_size = 0;
};

/// A run of missing frame numbers, [first, last] inclusive.
struct SequenceGap {
    std::int64_t first = 0;
    std::int64_t last = 0;
};

struct SequenceListing {
    std::string source;  ///< the folder or pattern as given
    std::string name;  ///< a display name: the folder's name
    MeshFormat format = MeshFormat::obj;
    std::vector<SequenceFrameFile> frames;  ///< ordered by number
    std::vector<SequenceGap> gaps;
};

/// Lists the frames of a folder or printf pattern. Files with no mesh extension are ignored in a
/// folder; hidden files too.
/// \throw IoError when the folder does not exist;
///        InputError when it holds no frames, frames of more than one format (naming two files of
///        different formats), or two files with the same frame number;
///        UsageError for a malformed pattern (two conversions, `%s`, no mesh extension).
SequenceListing list_sequence(const std::string& folder_or_pattern);

/// The frame number of a file name: its last run of digits. nullopt when it has none.
std::optional<std::int64_t> frame_number_of(const std::string& file_name);

} // namespace stsculpt
