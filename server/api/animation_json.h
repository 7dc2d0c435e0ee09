#pragma once
/// \file animation_json.h
/// \brief JSON shapes of the animation resources, shared by the REST handlers and `stsculpt --json`
///        so both print the same fields (../../proto, spec rest-api.md "Animations").

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stsculpt/sequence/sequence.h"
#include "stsculpt/vec3.h"

namespace stsculpt::api {

struct FrameCounts {
    std::size_t vertices = 0;
    std::size_t faces = 0;
};

nlohmann::json vec3_json(const Vec3f& v);
nlohmann::json bbox_json(const BoundingBox& box);

/// `GET /api/v1/animations/{id}`: {"id","name","frames","revision","bbox","frame_info"}, plus
/// "source", "format" and "gaps" ([[first,last],...] of missing frame numbers) and "frame_numbers".
nlohmann::json animation_json(const std::string& id, const SequenceListing& listing, std::uint64_t revision,
                              const BoundingBox& bbox, const std::vector<FrameCounts>& frame_info);

} // namespace stsculpt::api
