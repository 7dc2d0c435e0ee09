#pragma once
/// \file project_json.h
/// \brief The project file (`stsculpt paste` / `render`, spec cli.md): a target sequence, the
///        detection parameters, the clips and the edit stack of one edited animation, as JSON.
///
/// Layout (version 2):
///
///     {"format":"stsculpt-project","version":2,
///      "target":{"sequence":PATH,"frames":N,"checksum":"8 hex digits"},   (checksum optional)
///      "detection":{...},                                   (optional, PUT /detection body)
///      "clips":[{"file":PATH,"checksum":"8 hex digits"}],    (CRC-32 of the clip file's bytes)
///      "edits":[{"type":"paste","clip":i,"id":"p3","position":[x,y,z],"rotation":[w,x,y,z],"scale":[sx,sy,sz],
///                "start_frame":t,"time_scale":s,"fade_in":n,"fade_out":n,
///                "trajectory":{"<clip frame>":[dx,dy,dz]},
///                "keys":{"position"|"rotation"|"scale"|"weight":
///                        {"interpolation":"linear"|"smooth","keys":[[t,value],...]}}}
///              | {"type":"cut","id":"cut4","label":"...","parts":[{"frame":t,"closed":b,"vertices":[...]}]}]}
///
/// "id" (optional, PasteEdit::id and CutEdit::id: the server's paste and cut ids) is what version 2
/// added; version 1 files, without it, are still read.
///
/// target.checksum is listing_checksum() of the target when the project was saved: render refuses a
/// target whose frame files changed (another sequence with the same frame count would otherwise
/// render silently); projects written without it are not checked.
///
/// Field names follow rest-api.md ("Pastes"). Paths are written relative to the project file's
/// folder when the two share a root (so a project folder moves between machines) and absolute
/// otherwise; in memory (Project, ClipReference::file) they are paths the process can open
/// (absolute after reading). Every float is written as the double it converts to exactly and read
/// back to the same float, so a saved and reloaded project evaluates to bit-identical frames.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::api {

inline constexpr int project_format_version = 2;

/// A decoded project. `clips` holds every clip entry of the file, loaded; each PasteEdit's
/// ClipReference shares the entry its "clip" index names.
struct Project {
    std::filesystem::path target;  ///< the target sequence (folder or printf pattern)
    std::size_t frames = 0;  ///< its frame count when the project was saved
    std::optional<std::uint32_t> target_checksum;  ///< its listing_checksum() then, when the file has one
    std::optional<DetectionParameters> detection;
    std::vector<ClipReference> clips;
    std::vector<Edit> edits;
};

/// \brief The JSON of a project saved as `project_file` (which only serves to make paths
///        relative; nothing is read or written).
/// \param edits the EditModel's edits(); their clips become the "clips" list, one entry per
///        distinct (file, checksum) in order of first use.
/// \pre every PasteEdit has a non-empty ClipReference::file.
nlohmann::json project_json(const std::filesystem::path& target, std::size_t frames,
                            const std::optional<DetectionParameters>& detection, std::span<const Edit> edits,
                            const std::filesystem::path& project_file,
                            std::optional<std::uint32_t> target_checksum = std::nullopt);

/// \brief Decodes a project read from `project_file`: relative paths are resolved against its
///        folder, and every clip is read, checked against its checksum and decoded.
/// \throw InputError naming `project_file` and the field for anything malformed: a missing or
///        unknown field, a wrong type, another format or version, an index out of range (a
///        paste's clip, a cut's frame), a non-finite or out-of-range number, invalid paste
///        parameters or curves; "clip PATH changed since the project was saved" when a clip's
///        CRC-32 differs; IoError when a clip file cannot be read; InputError from decode_clip.
Project parse_project(const nlohmann::json& json, const std::filesystem::path& project_file);

/// \brief The edit stack alone, in the project file's form: {"clips":[...],"edits":[...]} as in a
///        project, each clip's "file" written as its ClipReference::file is (the server writes its
///        clip ids there). The server's saved sessions store their stacks and undo steps so.
/// \pre every PasteEdit has a non-empty ClipReference::file.
nlohmann::json edit_list_json(std::span<const Edit> edits);

/// The clip a "clips" entry of an edit list names: its file as written and the CRC-32 it had.
/// May throw; parse_edit_list lets the exception through.
using ClipResolver = std::function<ClipReference(const std::string& file, std::uint32_t checksum)>;

/// \brief Decodes what edit_list_json() wrote: the project's rules for every field, a cut's frames
///        checked against `frames`, each clip entry given to `resolve` once (every paste of it
///        shares the reference returned).
/// \throw InputError naming `source` and the field for anything malformed; what `resolve` throws.
std::vector<Edit> parse_edit_list(const nlohmann::json& json, std::size_t frames, const ClipResolver& resolve,
                                  std::string_view source);

/// Reads and decodes a project file. \throw IoError when it cannot be read; InputError naming the
/// file (with the byte offset for JSON that does not parse) as parse_project.
Project read_project(const std::filesystem::path& project_file);

/// Writes project_json(...) to `project_file` atomically (temporary file in the same folder,
/// flushed, renamed over it). \throw IoError when it cannot be written.
void write_project(const std::filesystem::path& project_file, const std::filesystem::path& target, std::size_t frames,
                   const std::optional<DetectionParameters>& detection, std::span<const Edit> edits,
                   std::optional<std::uint32_t> target_checksum = std::nullopt);

/// A cheap fingerprint of a sequence: the CRC-32 of its frame files' names and sizes, in frame
/// order ("name\tsize\n" each). Reads no frame; a frame re-exported with other geometry almost
/// always changes size, and a different sequence has other names or sizes.
std::uint32_t listing_checksum(const SequenceListing& listing);

/// The CRC-32 (zlib) of a file's bytes. \throw IoError.
std::uint32_t file_checksum(const std::filesystem::path& file);

/// Reads a clip file once: decodes it and takes the checksum of the same bytes.
/// \throw IoError, InputError as read_clip_file.
ClipReference load_clip_reference(const std::filesystem::path& file);

} // namespace stsculpt::api
