#include "api/detection_json.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "api/animation_json.h"
#include "stsculpt/error.h"

namespace stsculpt::api {

namespace {

using nlohmann::json;

[[noreturn]] void refuse(std::string_view source, const std::string& problem)
{
    throw InputError(std::string(source), {}, problem);
}

float number_field(const json& body, const char* name, std::string_view source)
{
    const json& v = body.at(name);
    if (!v.is_number()) refuse(source, std::string("field '") + name + "' must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3.0e38) refuse(source, std::string("field '") + name + "' must be finite");
    return static_cast<float>(d);
}

int integer_field(const json& v, const std::string& name, std::string_view source, int min, int max)
{
    if (!v.is_number_integer()) refuse(source, "field '" + name + "' must be an integer");
    const long long i = v.get<long long>();
    if (i < min || i > max)
        refuse(source, "field '" + name + "' must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
                           std::to_string(i));
    return static_cast<int>(i);
}

void refuse_unknown(const json& object, const std::set<std::string>& known, std::string_view source,
                    const std::string& where)
{
    for (auto it = object.begin(); it != object.end(); ++it)
        if (!known.count(it.key())) refuse(source, "unknown field '" + where + it.key() + "'");
}

} // namespace

DetectionParameters parse_detection_parameters(const json& body, std::string_view source)
{
    if (!body.is_object()) refuse(source, "detection parameters must be a JSON object");
    refuse_unknown(body, {"beta", "gamma", "lambda", "threshold", "morphology", "aggregation"}, source, "");
    DetectionParameters p;
    if (body.contains("beta")) p.beta = integer_field(body["beta"], "beta", source, 0, 10000);
    if (body.contains("gamma")) p.gamma = number_field(body, "gamma", source);
    if (body.contains("lambda")) {
        p.lambda = number_field(body, "lambda", source);
        if (!(p.lambda > 0 && p.lambda <= 1)) refuse(source, "field 'lambda' must be in (0, 1]");
    }
    if (body.contains("threshold")) {
        const json& t = body["threshold"];
        if (t == "signed")
            p.threshold_mode = CurvatureThresholdMode::signed_value;
        else if (t == "magnitude")
            p.threshold_mode = CurvatureThresholdMode::magnitude;
        else
            refuse(source, "field 'threshold' must be \"signed\" or \"magnitude\"");
    }
    if (body.contains("morphology")) {
        const json& steps = body["morphology"];
        if (!steps.is_array()) refuse(source, "field 'morphology' must be an array");
        p.morphology.clear();  // the body's list replaces the default steps
        for (std::size_t i = 0; i < steps.size(); ++i) {
            const json& s = steps[i];
            const std::string where = "morphology[" + std::to_string(i) + "]";
            if (!s.is_object() || !s.contains("op") || !s["op"].is_string())
                refuse(source, "field '" + where + "' must be an object with a string 'op'");
            refuse_unknown(s, {"op", "order"}, source, where + ".");
            MorphologyStep step;
            try {
                step.op = parse_morphology_op(s["op"].get<std::string>());
            } catch (const UsageError& e) {
                refuse(source, "field '" + where + ".op': " + e.what());
            }
            if (s.contains("order")) step.order = integer_field(s["order"], where + ".order", source, 0, 1000);
            p.morphology.push_back(step);
        }
    }
    if (body.contains("aggregation")) {
        const json& a = body["aggregation"];
        if (!a.is_object()) refuse(source, "field 'aggregation' must be an object");
        refuse_unknown(a, {"weights", "epsilon", "method", "predict_position", "split_epsilon"}, source, "aggregation.");
        if (a.contains("weights")) {
            const json& w = a["weights"];
            if (!w.is_array() || w.size() != 3) refuse(source, "field 'aggregation.weights' must be an array of 3 numbers");
            for (int i = 0; i < 3; ++i) {
                if (!w[i].is_number()) refuse(source, "field 'aggregation.weights' must be an array of 3 numbers");
                const double d = w[i].get<double>();
                if (!(d >= 0) || !std::isfinite(d)) refuse(source, "field 'aggregation.weights' must be finite and >= 0");
                p.aggregation.weights[i] = static_cast<float>(d);
            }
        }
        if (a.contains("epsilon")) {
            p.aggregation.epsilon = number_field(a, "epsilon", source);
            if (!(p.aggregation.epsilon > 0)) refuse(source, "field 'aggregation.epsilon' must be > 0");
        }
        if (a.contains("split_epsilon")) {
            p.aggregation.split_epsilon = number_field(a, "split_epsilon", source);
            if (!(p.aggregation.split_epsilon > 0)) refuse(source, "field 'aggregation.split_epsilon' must be > 0");
        }
        if (a.contains("method")) {
            const json& m = a["method"];
            if (m == "greedy")
                p.aggregation.method = AggregationMethod::greedy;
            else if (m == "optimal")
                p.aggregation.method = AggregationMethod::optimal;
            else if (m == "connected")
                p.aggregation.method = AggregationMethod::connected;
            else
                refuse(source, "field 'aggregation.method' must be \"connected\", \"greedy\" or \"optimal\"");
        }
        if (a.contains("predict_position")) {
            if (!a["predict_position"].is_boolean()) refuse(source, "field 'aggregation.predict_position' must be a boolean");
            p.aggregation.predict_position = a["predict_position"].get<bool>();
        }
    }
    return p;
}

json detection_parameters_json(const DetectionParameters& p)
{
    json morphology = json::array();
    for (const MorphologyStep& s : p.morphology)
        morphology.push_back({{"op", std::string(morphology_op_name(s.op))}, {"order", s.order}});
    const auto& a = p.aggregation;
    return {{"beta", p.beta},
            {"gamma", p.gamma},
            {"lambda", p.lambda},
            {"threshold", p.threshold_mode == CurvatureThresholdMode::signed_value ? "signed" : "magnitude"},
            {"morphology", std::move(morphology)},
            {"aggregation",
             {{"weights", {a.weights[0], a.weights[1], a.weights[2]}},
              {"epsilon", a.epsilon},
              {"method", to_string(a.method)},
              {"predict_position", a.predict_position},
              {"split_epsilon", a.split_epsilon}}}};
}

json color_range_json(const CurvatureColorRange& r)
{
    return {{"signed", {r.signed_values.low, r.signed_values.high}},
            {"magnitude", {r.magnitude.low, r.magnitude.high}},
            {"samples", r.sample_count}};
}

json detection_result_json(const FeatureDetector& detector, std::uint64_t revision)
{
    return {{"features", detector.features().size()},
            {"aggregation", to_string(detector.parameters().aggregation.method)},
            {"revision", revision},
            {"color_range", color_range_json(detector.color_range())}};
}

json detection_in_force_json(const FeatureDetector& detector)
{
    json j = detection_parameters_json(detector.parameters());
    j["detected"] = detector.has_result();
    j["color_range"] = detector.has_result() ? color_range_json(detector.color_range()) : json(nullptr);
    return j;
}

json feature_json(const FeatureDetector& detector, std::size_t index)
{
    const SpaceTimeFeature& f = detector.features()[index];
    const FeatureSummary& summary = detector.summaries()[index];
    json frames = json::array();
    for (std::size_t k = 0; k < f.frames.size(); ++k) {
        const FrameFeatureStats& s = f.frames[k];
        frames.push_back({{"t", f.start + k},
                          {"component", f.parts[k].front()},
                          {"parts", f.parts[k]},
                          {"vertices", s.vertex_count},
                          {"closed", s.closed},
                          {"center", vec3_json(s.center)},
                          {"area", s.area},
                          {"volume", s.volume}});
    }
    return {{"id", f.id},
            {"index", index},
            {"start", f.start},
            {"end", f.end},
            {"kind", to_string(summary.kind)},
            {"label", feature_label(summary.kind)},
            {"name", detector.feature_name(index)},
            {"boundary", summary.boundary()},
            {"noise", summary.noise},
            {"salience", summary.salience},
            {"rank", summary.rank},
            {"max_parts", f.max_parts()},
            {"frames", std::move(frames)}};
}

json features_json(const FeatureDetector& detector, const FeatureListOptions& options)
{
    const auto summaries = detector.summaries();
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < summaries.size(); ++i)
        if ((options.include_boundary || !summaries[i].boundary()) && (options.include_noise || !summaries[i].noise)) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return summaries[x].rank < summaries[y].rank; });
    json result = json::array();
    for (std::size_t i : order) result.push_back(feature_json(detector, i));
    return result;
}

json pick_json(const PickResult& pick, const FeatureDetector& detector, bool include_boundary)
{
    json result = {{"feature", nullptr}, {"vertex", nullptr}, {"start", nullptr}, {"end", nullptr}, {"hidden", nullptr}};
    if (pick.vertex) result["vertex"] = *pick.vertex;
    if (pick.feature) {
        const SpaceTimeFeature& f = detector.features()[*pick.feature];
        if (detector.summaries()[*pick.feature].boundary() && !include_boundary) {
            result["hidden"] = {{"feature", f.id}, {"kind", "boundary"}};
            return result;
        }
        result["feature"] = f.id;
        result["start"] = f.start;
        result["end"] = f.end;
    }
    return result;
}

} // namespace stsculpt::api
