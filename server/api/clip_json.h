#pragma once
/// \file clip_json.h
/// \brief JSON of a clip (proto/openapi.yaml `Clip`, proto/cli.md `clip info`), shared by the REST
///        handlers and `stsculpt clip info --json`.

#include <string>

#include <nlohmann/json.hpp>

#include "stsculpt/representation/clip.h"

namespace stsculpt::api {

/// {"id","name","source","frames","start","end","anchor":[x,y,z],"up":[x,y,z],"representation",
///  "bbox":{"min","max"},"representations":{"mesh","differential","stitched_mesh","relative_mesh"},
///  "folded_frames":n,"features":[{"id","start","end","frames":[{"frame","kind","reason",
///  "stamp_error","stamp_transfer_error","round_trip_error"}]}]}: `start`/`end` are source frames,
/// `anchor` the clip's base (Clip::base, the point a paste's position places) and `up` the normal
/// of the surface there, `representation` the mode asked for at copy time, `bbox` the extent over
/// all frames in source coordinates; per frame its representation, why it was chosen
/// (representation_reason) and the copy-time errors relative to L(F) (ClipFrame, null when not
/// measured).
nlohmann::json clip_json(const std::string& id, const Clip& clip);

/// Why a frame has its representation, in words: "closed part", "stamps asked for", "the stamp
/// misses 4.2% of L(F) in place", ...
std::string representation_reason(const ClipFrame& frame, RepresentationMode mode);

} // namespace stsculpt::api
