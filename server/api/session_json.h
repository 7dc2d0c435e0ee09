#pragma once
/// \file session_json.h
/// \brief The text a saved session stores (storage/session_store.h) for what the services hold in
///        memory, and back: undo steps, paint strokes, the facts of loaded frames. Edits are the
///        project file's edit lists (api/project_json.h), a paste's clip named by its clip id.
///
/// Every reader: \throw InputError naming `source` and the field for anything that does not
/// decode (a damaged or foreign row), plus what the clip resolver throws.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/animation_json.h"
#include "api/project_json.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/features/detection.h"

namespace stsculpt::api {

/// {"kind":"add"|"replace"|"remove","index":i,"before":EDIT_LIST|null,"after":EDIT_LIST|null},
/// each EDIT_LIST holding the one edit (api::edit_list_json).
std::string change_record(const EditChange& change);
EditChange parse_change_record(std::string_view text, std::size_t frames, const ClipResolver& resolve,
                               std::string_view source);

/// The clip ids an edit list or a change names (its pastes' ClipReference::file), each once.
std::vector<std::string> clips_named(std::span<const Edit> edits);
std::vector<std::string> clips_named(const EditChange& change);

/// {"mode":"add"|"remove","vertices":[...]} or {"mode",...,"center":[x,y,z],"radius":r}: the body
/// of POST .../paint without its frame, floats written exactly.
std::string stroke_record(const PaintStroke& stroke);
PaintStroke parse_stroke_record(std::string_view text, std::string_view source);

/// Every frame's strokes, [[stroke, ...], ...] (FeatureDetector::paint_strokes of each frame).
std::string paint_record(const FeatureDetector& detector);
std::vector<std::vector<PaintStroke>> parse_paint_record(std::string_view text, std::size_t frames, std::string_view source);

/// The names given to features, [[id, "name"], ...] in feature order (FeatureDetector's
/// feature_name of each named feature); parsing "" gives none.
std::string feature_names_record(const FeatureDetector& detector);
/// \throw InputError naming `source` for a record that does not parse or a name that is too long.
std::vector<std::pair<std::uint32_t, std::string>> parse_feature_names_record(std::string_view text, std::string_view source);

/// What a load learnt of the frames, so that a restart need not read them again:
/// {"counts":[[vertices,faces],...],"bbox":{"min":[...],"max":[...]}|null,"listing":"8 hex digits"}.
struct FrameFacts {
    std::vector<FrameCounts> counts;
    BoundingBox bbox;
    std::uint32_t listing_checksum = 0;  ///< listing_checksum of the source then
};
std::string frames_record(const FrameFacts& facts);
FrameFacts parse_frames_record(std::string_view text, std::string_view source);

} // namespace stsculpt::api
