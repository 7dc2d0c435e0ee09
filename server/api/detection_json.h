#pragma once
/// \file detection_json.h
/// \brief JSON of the detection routes (proto/openapi.yaml, tag "detection"), shared by the REST handlers
///        and `stsculpt detect|pick --json`.

#include <cstdint>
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

/// The answer of `PUT .../detection` and `POST .../paint` (DetectionResult): {"features": the count
/// of every feature (boundary and noise included), "aggregation": the method that made them,
/// "revision", "color_range"}.
/// \pre detector.has_result().
nlohmann::json detection_result_json(const FeatureDetector& detector, std::uint64_t revision);

/// `GET /animations/{id}/detection`: the parameters in force, "detected", and "color_range"
/// (color_range_json, or null before any detection).
nlohmann::json detection_in_force_json(const FeatureDetector& detector);

/// One feature of `GET /animations/{id}/features`: {"id","index","start","end","kind","label",
/// "name","boundary","noise","salience","rank","max_parts","frames":[{"t","component","parts",
/// "vertices","closed","center","area","volume"}]} (each frame's statistics of the union of its
/// parts; "component" the lowest part; "index" the value of the per-vertex `feature` attribute).
/// \pre index < detector.features().size().
nlohmann::json feature_json(const FeatureDetector& detector, std::size_t index);

/// Which features a list offers (feature_catalog.h): the domain's boundary and noise are folded
/// away unless asked for.
struct FeatureListOptions {
    bool include_boundary = false;
    bool include_noise = false;
};

/// `GET /animations/{id}/features` (and `stsculpt detect --json`): the features offered
/// (FeatureListOptions), most salient first (by "rank"); "index" ties each to the per-vertex
/// `feature` attribute.
nlohmann::json features_json(const FeatureDetector& detector, const FeatureListOptions& options = {});

/// `POST /animations/{id}/pick`: {"feature":id|null,"vertex":i|null,"start":s|null,"end":e|null,
/// "hidden":{"feature":id,"kind":"boundary"}|null}. A boundary feature is not offered unless
/// include_boundary: its id goes to "hidden" and "feature" stays null.
nlohmann::json pick_json(const PickResult& pick, const FeatureDetector& detector, bool include_boundary = false);

} // namespace stsculpt::api
