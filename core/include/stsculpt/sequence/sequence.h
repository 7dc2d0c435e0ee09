#pragma once
/// \file sequence.h
/// \brief Finding the frames of a mesh sequence on disk.
///
/// A sequence is a folder of numbered frames or a printf pattern such as `run/frame_%04d.obj`
/// (`%d`, `%Nd` or `%0Nd`, one conversion). A frame's number is the last run of digits in its file
/// name; frames are ordered by that number and indexed from 0 in that order. Missing numbers are
/// reported as gaps, never renumbered silently.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stsculpt/error.h"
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

/// Bounds on a sequence, checked while listing it (before any frame is read): a server reading
/// folders its clients name caps what one request can make it load.
struct SequenceLimits {
    std::size_t max_frames = SIZE_MAX;  ///< frame files
    std::uintmax_t max_total_bytes = UINTMAX_MAX;  ///< their sizes on disk, summed
};

/// A sequence over one of its SequenceLimits (an InputError, so a 400 wherever input is mapped).
class SequenceLimitError : public InputError {
public:
    enum class Limit { frames, total_bytes };
    SequenceLimitError(std::string source, Limit limit, std::uintmax_t bound, std::string problem)
        : InputError(std::move(source), {}, std::move(problem)), limit_(limit), bound_(bound)
    {
    }
    Limit limit() const noexcept { return limit_; }
    std::uintmax_t bound() const noexcept { return bound_; }  ///< the limit's value

private:
    Limit limit_;
    std::uintmax_t bound_;
};

/// Lists the frames of a folder or printf pattern. Files with no mesh extension are ignored in a
/// folder; hidden files too. The listing stops as soon as it exceeds `limits`.
/// \throw IoError when the folder does not exist;
///        InputError when it holds no frames, frames of more than one format (naming two files of
///        different formats), or two files with the same frame number;
///        SequenceLimitError when it holds more frame files or bytes than `limits` allow;
///        UsageError for a malformed pattern (two conversions, `%s`, no mesh extension).
SequenceListing list_sequence(const std::string& folder_or_pattern, const SequenceLimits& limits = {});

/// The frame number of a file name: its last run of digits. nullopt when it has none.
std::optional<std::int64_t> frame_number_of(const std::string& file_name);

} // namespace stsculpt
