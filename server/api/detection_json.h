#pragma once
/// \file detection_json.h
/// \brief JSON of the detection routes (spec rest-api.md "Detection"), shared by the REST handlers
///        and `stsculpt detect|pick --json`.

#include <string_view>

#include <nlohmann/json.hpp>

#include "stsculpt/features/detection.h"

namespace stsculpt::api {

/// Parses the body of `PUT /animations/{id}/detection` (also `--params FILE`): every field optional,
/// missing ones keep their defaults; unknown fields are refused so that typos do not pass silently.
/// \throw InputError naming `source` and the offending field (wrong type, out of range, unknown).
DetectionParameters parse_detection_parameters(const nlohmann::json& body, std::string_view source);

nlohmann::json detection_parameters_json(const DetectionParameters& parameters);

/// The colour-map range of the diffused curvature over the whole sequence, for the client's map:
/// {"signed":[low,high],"magnitude":[low,high],"samples":n} (percentiles, units of 1/L(M)).
nlohmann::json color_range_json(const CurvatureColorRange& range);

/// `GET /animations/{id}/detection`: the parameters in force, "detected", and "color_range"
/// (color_range_json, or null before any detection).
nlohmann::json detection_in_force_json(const FeatureDetector& detector);

/// `GET /animations/{id}/features`:
/// [{"id","start","end","frames":[{"t","vertices","closed","center","area","volume"}]}].
nlohmann::json features_json(std::span<const SpaceTimeFeature> features);

/// `POST /animations/{id}/pick`: {"feature":id|null,"vertex":i|null,"start":s|null,"end":e|null}.
nlohmann::json pick_json(const PickResult& pick, std::span<const SpaceTimeFeature> features);

} // namespace stsculpt::api
