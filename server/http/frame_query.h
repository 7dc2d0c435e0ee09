#pragma once
/// \file frame_query.h
/// \brief The query of `GET /animations/{id}/frames/{t}` (proto/openapi.yaml, getFrame): the frame
///        number, `edited`, `attributes`, and the format from `format` or `Accept`; and the
///        frames a detection computes first (`PUT .../detection?playhead=`).

#include <optional>
#include <string>
#include <vector>

#include <httplib.h>

#include "service/services.h"

namespace stsculpt::server {

/// Parses "curvature,region,feature" (empty string: none), in the order given.
/// \throw UsageError for an unknown, repeated or empty name.
std::vector<std::string> parse_attribute_list(const std::string& list);

/// The frame request of path parameter `t` and `req`'s query and Accept header: `format` wins over
/// Accept; Draco when neither names PLY or OBJ.
/// \throw UsageError naming the parameter that is wrong (`t` not a non-negative integer, `edited`
///        not 0 or 1, an unknown attribute or format).
FrameRequest parse_frame_request(const httplib::Request& req, const std::string& t);

/// The `playhead` and `window` query of `PUT /animations/{id}/detection`: nullopt without
/// `playhead`; the window defaults to DetectionPlayhead's. \throw UsageError for a value that is
/// not a non-negative integer (the range is checked against the animation by put_detection).
std::optional<DetectionPlayhead> parse_detection_playhead(const httplib::Request& req);

} // namespace stsculpt::server
