#pragma once
/// \file frame_query.h
/// \brief The query of `GET /animations/{id}/frames/{t}` (proto/openapi.yaml, getFrame): the frame
///        number, `edited`, `attributes`, and the format from `format` or `Accept`.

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

} // namespace stsculpt::server
