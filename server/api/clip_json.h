#pragma once
/// \file clip_json.h
/// \brief JSON of a clip (spec rest-api.md "Clips", cli.md `clip info`), shared by the REST
///        handlers and `stsculpt clip info --json`.

#include <string>

#include <nlohmann/json.hpp>

#include "stsculpt/representation/clip.h"

namespace stsculpt::api {

/// {"id","name","source","frames","start","end","anchor":[x,y,z],"bbox":{"min","max"},
///  "representations":{"mesh":a,"differential":b,"stitched_mesh":c},"folded_frames":n,
///  "features":[{"id","start","end","frames":[{"frame","kind","stamp_error","round_trip_error"}]}]}:
/// `start`/`end` are source frames, `anchor` the point a paste's position places, `bbox` the
/// extent over all frames in source coordinates; per frame its representation and the copy-time
/// round-trip errors relative to L(F) (ClipFrame, null when not measured).
nlohmann::json clip_json(const std::string& id, const Clip& clip);

} // namespace stsculpt::api
