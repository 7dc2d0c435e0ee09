#include "api/paste_json.h"

#include <string>

#include "api/json_reader.h"
#include "stsculpt/error.h"

namespace stsculpt::api {

using nlohmann::json;
using detail::Reader;

namespace {

// ---------------------------------------------------------------- encoding

// A float widens to a double exactly, and nlohmann writes doubles with enough digits to read the
// same double back, which narrows to the same float.
json number(float v) { return static_cast<double>(v); }
json vec3(const Vec3f& v) { return json::array({number(v.x), number(v.y), number(v.z)}); }
json quat(const Quat& q) { return json::array({number(q.w), number(q.x), number(q.y), number(q.z)}); }
const char* interpolation_name(Interpolation i) { return i == Interpolation::smooth ? "smooth" : "linear"; }

template <class Curve, class Encode>
void add_curve(json& keys, const char* name, const Curve& curve, Encode encode)
{
    if (curve.empty() && curve.interpolation == Interpolation::linear) return;
    json list = json::array();
    for (const auto& k : curve.keys) list.push_back(json::array({number(k.time), encode(k.value)}));
    keys[name] = {{"interpolation", interpolation_name(curve.interpolation)}, {"keys", std::move(list)}};
}

// ---------------------------------------------------------------- decoding

template <class Curve, class Value>
Curve read_curve(const Reader& r, const json& j, const std::string& field, Value value)
{
    r.object(j, field, {"interpolation", "keys"}, {"keys"});
    Curve curve;
    if (j.contains("interpolation")) {
        const std::string name = r.string(j["interpolation"], field + ".interpolation");
        if (name == "linear") curve.interpolation = Interpolation::linear;
        else if (name == "smooth") curve.interpolation = Interpolation::smooth;
        else r.fail(field + ".interpolation", "expected \"linear\" or \"smooth\", got \"" + name + "\"");
    }
    const json& keys = r.array(j["keys"], field + ".keys");
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const std::string f = Reader::index(field + ".keys", i);
        if (!keys[i].is_array() || keys[i].size() != 2) r.fail(f, "expected [time, value]");
        curve.keys.push_back({r.real(keys[i][0], f + "[0]"), value(keys[i][1], f + "[1]")});
    }
    return curve;
}

} // namespace

json paste_parameters_json(const PasteParameters& p)
{
    json trajectory = json::object();
    for (const auto& [k, v] : p.trajectory) trajectory[std::to_string(k)] = vec3(v);
    json j = {{"position", vec3(p.position)},
              {"rotation", quat(p.rotation)},
              {"scale", vec3(p.scale)},
              {"height", number(p.height)},
              {"start_frame", number(p.start_frame)},
              {"time_scale", number(p.time_scale)},
              {"fade_in", number(p.fade_in)},
              {"fade_out", number(p.fade_out)},
              {"trajectory", std::move(trajectory)}};
    json keys = json::object();
    add_curve(keys, "position", p.position_curve, vec3);
    add_curve(keys, "rotation", p.rotation_curve, quat);
    add_curve(keys, "scale", p.scale_curve, vec3);
    add_curve(keys, "weight", p.weight_curve, number);
    if (!keys.empty()) j["keys"] = std::move(keys);
    return j;
}

PasteParameters parse_paste_parameters(const json& j, const PasteParameters& base, std::string_view source,
                                       const std::string& field_prefix)
{
    const Reader r{std::string(source)};
    const auto name = [&field_prefix](const char* field) { return Reader::join(field_prefix, field); };
    if (!j.is_object()) {
        if (field_prefix.empty()) throw InputError(std::string(source), {}, "expected an object");
        r.fail(field_prefix, "expected an object");
    }
    r.object(j, field_prefix,
             {"position", "rotation", "scale", "height", "start_frame", "time_scale", "fade_in", "fade_out", "trajectory", "keys"});
    PasteParameters p = base;
    if (j.contains("position")) p.position = r.vec3(j["position"], name("position"));
    if (j.contains("rotation")) p.rotation = r.quat(j["rotation"], name("rotation"));
    if (j.contains("scale")) {
        // A single number is a uniform scale (proto/openapi.yaml PasteFields.scale).
        if (j["scale"].is_number()) {
            const float s = r.real(j["scale"], name("scale"));
            p.scale = {s, s, s};
        } else {
            p.scale = r.vec3(j["scale"], name("scale"));
        }
    }
    if (j.contains("height")) p.height = r.real(j["height"], name("height"));
    if (j.contains("start_frame")) p.start_frame = r.real(j["start_frame"], name("start_frame"));
    if (j.contains("time_scale")) p.time_scale = r.real(j["time_scale"], name("time_scale"));
    if (j.contains("fade_in")) p.fade_in = r.real(j["fade_in"], name("fade_in"));
    if (j.contains("fade_out")) p.fade_out = r.real(j["fade_out"], name("fade_out"));
    if (j.contains("trajectory")) {
        const std::string f = name("trajectory");
        const json& t = j["trajectory"];
        if (!t.is_object()) r.fail(f, "expected an object {\"<clip frame>\": [dx, dy, dz]}");
        p.trajectory.clear();
        for (const auto& [k, v] : t.items()) {
            // Canonical decimal only, so that a key reads back as the same string.
            unsigned long long frame = 0;
            const bool digits = !k.empty() && k.size() <= 10 && k.find_first_not_of("0123456789") == std::string::npos;
            if (digits) frame = std::stoull(k);
            if (!digits || frame > 0xffffffffull || std::to_string(frame) != k)
                r.fail(f + "." + k, "the key must be a clip frame number (a non-negative integer)");
            p.trajectory[static_cast<std::uint32_t>(frame)] = r.vec3(v, f + "." + k);
        }
    }
    if (j.contains("keys")) {
        const std::string f = name("keys");
        const json& keys = r.object(j["keys"], f, {"position", "rotation", "scale", "weight"});
        auto v3 = [&r](const json& x, const std::string& n) { return r.vec3(x, n); };
        auto q = [&r](const json& x, const std::string& n) { return r.quat(x, n); };
        auto fl = [&r](const json& x, const std::string& n) { return r.real(x, n); };
        if (keys.contains("position")) p.position_curve = read_curve<Vec3Curve>(r, keys["position"], f + ".position", v3);
        if (keys.contains("rotation")) p.rotation_curve = read_curve<QuatCurve>(r, keys["rotation"], f + ".rotation", q);
        if (keys.contains("scale")) p.scale_curve = read_curve<Vec3Curve>(r, keys["scale"], f + ".scale", v3);
        if (keys.contains("weight")) p.weight_curve = read_curve<FloatCurve>(r, keys["weight"], f + ".weight", fl);
    }
    // The core's own range checks (zero scale, time_scale <= 0, unsorted keys...), reported as a
    // problem of this source.
    try {
        validate(p);
        validate(p.position_curve, "keys.position");
        validate(p.rotation_curve, "keys.rotation");
        validate(p.scale_curve, "keys.scale");
        validate(p.weight_curve, "keys.weight");
    } catch (const UsageError& e) {
        if (field_prefix.empty()) throw InputError(std::string(source), {}, e.what());
        r.fail(field_prefix, e.what());
    }
    return p;
}

} // namespace stsculpt::api
