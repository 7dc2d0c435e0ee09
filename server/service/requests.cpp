#include "service/requests.h"

#include <cmath>
#include <limits>
#include <set>

#include "api/paste_json.h"
#include "stsculpt/edit/export.h"

namespace stsculpt::server {

using nlohmann::json;

// Every field is checked for type and range before anything is returned.

namespace {

[[noreturn]] void bad(const std::string& message) { throw UsageError(message); }

void require_object(const json& body, const std::string& what)
{
    if (!body.is_object()) bad(what + " must be a JSON object");
}

void refuse_unknown(const json& object, const std::set<std::string>& known, const std::string& where = "")
{
    for (auto it = object.begin(); it != object.end(); ++it)
        if (!known.count(it.key())) bad("unknown field '" + where + it.key() + "'");
}

std::string string_value(const json& v, const std::string& name)
{
    if (!v.is_string()) bad("field '" + name + "' must be a string");
    return v.get<std::string>();
}

double number_value(const json& v, const std::string& name)
{
    if (!v.is_number()) bad("field '" + name + "' must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3.0e38) bad("field '" + name + "' must be finite");
    return d;
}

std::int64_t integer_value(const json& v, const std::string& name, std::int64_t min, std::int64_t max)
{
    if (!v.is_number_integer()) bad("field '" + name + "' must be an integer");
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(max))
        bad("field '" + name + "' must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    const std::int64_t i = v.get<std::int64_t>();
    if (i < min || i > max)
        bad("field '" + name + "' must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
            std::to_string(i));
    return i;
}

bool bool_value(const json& v, const std::string& name)
{
    if (!v.is_boolean()) bad("field '" + name + "' must be true or false");
    return v.get<bool>();
}

Vec3f vec3_value(const json& v, const std::string& name)
{
    if (!v.is_array() || v.size() != 3) bad("field '" + name + "' must be an array of 3 numbers");
    return {static_cast<float>(number_value(v[0], name + "[0]")), static_cast<float>(number_value(v[1], name + "[1]")),
            static_cast<float>(number_value(v[2], name + "[2]"))};
}

std::size_t frame_value(const json& body, const std::string& name, std::size_t frame_count)
{
    if (!body.contains(name)) bad("field '" + name + "' is required");
    const std::int64_t t = integer_value(body.at(name), name, 0, std::numeric_limits<std::int32_t>::max());
    if (static_cast<std::size_t>(t) >= frame_count)
        throw NotFoundError("frame " + std::to_string(t) + " is out of range: the animation has " +
                            std::to_string(frame_count) + " frames (0-based)");
    return static_cast<std::size_t>(t);
}

std::string required_string(const json& body, const std::string& name)
{
    if (!body.contains(name)) bad("field '" + name + "' is required");
    return string_value(body.at(name), name);
}

std::string optional_name(const json& body, std::string fallback)
{
    std::string name = body.contains("name") ? string_value(body["name"], "name") : std::move(fallback);
    if (name.size() > 256) bad("field 'name' is longer than 256 bytes");
    return name;
}

/// A bound on a whole generated sequence (each generator bounds its own parameters, not their
/// product).
constexpr double max_vertex_frames = 64.0 * 1024 * 1024;

PlaneOptions parse_plane(const json& proc)
{
    refuse_unknown(proc, {"kind", "size", "resolution", "frames"}, "procedural.");
    PlaneOptions o;
    if (proc.contains("size")) o.size = static_cast<float>(number_value(proc["size"], "procedural.size"));
    if (proc.contains("resolution"))
        o.resolution = static_cast<int>(integer_value(proc["resolution"], "procedural.resolution", 2, 4097));
    if (proc.contains("frames")) o.frames = static_cast<int>(integer_value(proc["frames"], "procedural.frames", 1, 100000));
    if (!(std::isfinite(o.size) && o.size > 0)) bad("field 'procedural.size' must be > 0");
    if (double(o.resolution) * o.resolution * o.frames > max_vertex_frames)
        bad("procedural plane too large: resolution^2 * frames must be at most 67108864");
    return o;
}

OceanOptions parse_ocean(const json& proc)
{
    refuse_unknown(proc, {"kind", "size", "resolution", "frames", "fps", "wind_speed", "wind_direction_degrees",
                          "choppiness", "amplitude", "small_wave_cutoff", "depth", "seed"},
                   "procedural.");
    OceanOptions o;
    const auto num = [&](const char* f, float& out) {
        if (proc.contains(f)) out = static_cast<float>(number_value(proc[f], std::string("procedural.") + f));
    };
    num("size", o.size);
    if (proc.contains("resolution"))
        o.resolution = static_cast<int>(integer_value(proc["resolution"], "procedural.resolution", 4, 2048));
    if (proc.contains("frames")) o.frames = static_cast<int>(integer_value(proc["frames"], "procedural.frames", 1, 100000));
    num("fps", o.fps);
    num("wind_speed", o.wind_speed);
    num("wind_direction_degrees", o.wind_direction_degrees);
    num("choppiness", o.choppiness);
    num("amplitude", o.amplitude);
    num("small_wave_cutoff", o.small_wave_cutoff);
    num("depth", o.depth);
    if (proc.contains("seed"))
        o.seed = static_cast<std::uint32_t>(integer_value(proc["seed"], "procedural.seed", 0, 0xffffffffLL));
    if ((o.resolution & (o.resolution - 1)) != 0) bad("field 'procedural.resolution' must be a power of two");
    if (double(o.resolution + 1) * (o.resolution + 1) * o.frames > max_vertex_frames)
        bad("procedural ocean too large: (resolution + 1)^2 * frames must be at most 67108864");
    // Validates every other parameter now (a 4 x 4 grid, one frame: microseconds), so that a bad
    // value is a 400 rather than a failed job.
    OceanOptions check = o;
    check.resolution = 4;
    (void)ocean_frame(check, 0);
    return o;
}

} // namespace

UserRequest parse_user_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"name"});
    return {required_string(body, "name")};
}

AnimationRequest parse_animation_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"name", "source", "procedural"});
    const bool has_source = body.contains("source"), has_procedural = body.contains("procedural");
    if (has_source == has_procedural) bad("give exactly one of 'source' (a folder or pattern) and 'procedural'");
    AnimationRequest r{optional_name(body, {}), {}};
    if (has_source) {
        const std::string source = string_value(body["source"], "source");
        if (source.empty() || source.size() > 4096 || source.find('\0') != std::string::npos)
            bad("field 'source' must be a non-empty path relative to the data root");
        r.what = source;
        return r;
    }
    const json& proc = body["procedural"];
    require_object(proc, "field 'procedural'");
    const std::string kind = required_string(proc, "kind");
    if (kind == "plane") r.what = parse_plane(proc);
    else if (kind == "ocean") r.what = parse_ocean(proc);
    else bad("field 'procedural.kind' must be \"plane\" or \"ocean\"");
    return r;
}

PaintRequest parse_paint_request(const json& body, std::size_t frame_count, const VertexCountOf& vertex_count)
{
    require_object(body, "the body");
    refuse_unknown(body, {"frame", "vertices", "center", "radius", "mode"});
    PaintRequest r;
    r.frame = frame_value(body, "frame", frame_count);
    if (body.contains("mode")) {
        const std::string mode = string_value(body["mode"], "mode");
        if (mode == "add") r.stroke.mode = PaintMode::add;
        else if (mode == "remove") r.stroke.mode = PaintMode::remove;
        else bad("field 'mode' must be \"add\" or \"remove\"");
    }
    if (body.contains("vertices") == body.contains("center")) bad("give either 'vertices' or 'center' and 'radius'");
    if (body.contains("vertices")) {
        const json& v = body["vertices"];
        if (!v.is_array()) bad("field 'vertices' must be an array of vertex indices");
        const std::int64_t last = static_cast<std::int64_t>(vertex_count(r.frame)) - 1;
        for (const json& i : v) r.stroke.vertices.push_back(static_cast<std::uint32_t>(integer_value(i, "vertices[]", 0, last)));
    } else {
        r.stroke.center = vec3_value(body["center"], "center");
        if (!body.contains("radius")) bad("field 'radius' is required with 'center'");
        r.stroke.radius = static_cast<float>(number_value(body["radius"], "radius"));
        if (!(r.stroke.radius > 0)) bad("field 'radius' must be > 0");
    }
    return r;
}

PickRequest parse_pick_request(const json& body, std::size_t frame_count, const VertexCountOf& vertex_count)
{
    require_object(body, "the body");
    refuse_unknown(body, {"frame", "vertex", "ray", "include_boundary"});
    PickRequest r;
    r.frame = frame_value(body, "frame", frame_count);
    if (body.contains("include_boundary")) r.include_boundary = bool_value(body["include_boundary"], "include_boundary");
    if (body.contains("vertex") == body.contains("ray")) bad("give either 'vertex' or 'ray'");
    if (body.contains("vertex")) {
        const std::int64_t last = static_cast<std::int64_t>(vertex_count(r.frame)) - 1;
        r.vertex = static_cast<std::uint32_t>(integer_value(body["vertex"], "vertex", 0, last));
        return r;
    }
    const json& ray = body["ray"];
    require_object(ray, "field 'ray'");
    refuse_unknown(ray, {"origin", "direction"}, "ray.");
    if (!ray.contains("origin") || !ray.contains("direction")) bad("field 'ray' needs 'origin' and 'direction'");
    r.origin = vec3_value(ray["origin"], "ray.origin");
    r.direction = vec3_value(ray["direction"], "ray.direction");
    if (sqrnorm(r.direction) == 0) bad("field 'ray.direction' must not be zero");
    return r;
}

std::string parse_feature_name_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"name"});
    if (!body.contains("name")) bad("field 'name' is required");
    std::string name = string_value(body["name"], "name");
    if (name.size() > FeatureDetector::max_feature_name_bytes)
        bad("field 'name' is longer than " + std::to_string(FeatureDetector::max_feature_name_bytes) + " bytes");
    return name;
}

ClipRequest parse_clip_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"animation", "features", "mode", "name", "representation"});
    ClipRequest r;
    r.animation = required_string(body, "animation");
    if (!body.contains("features")) bad("field 'features' is required");
    const json& f = body["features"];
    if (!f.is_array() || f.empty()) bad("field 'features' must be a non-empty array of feature ids");
    for (const json& i : f) r.features.push_back(static_cast<std::uint32_t>(integer_value(i, "features[]", 0, 0x7fffffff)));
    const std::string mode = body.contains("mode") ? string_value(body["mode"], "mode") : "copy";
    if (mode != "copy" && mode != "cut") bad("field 'mode' must be \"copy\" or \"cut\"");
    r.cut = mode == "cut";
    r.name = optional_name(body, "clip");
    if (body.contains("representation")) {
        const std::string representation = string_value(body["representation"], "representation");
        try {
            r.representation = representation_mode_from_string(representation);
        } catch (const UsageError&) {
            bad("field 'representation' must be \"auto\", \"stamps\" or \"relative\"");
        }
    }
    return r;
}

std::optional<std::string> parse_paste_clip(const json& body, bool required)
{
    require_object(body, "the body");
    if (required) return required_string(body, "clip");
    if (body.contains("clip")) return string_value(body["clip"], "clip");
    return std::nullopt;
}

PasteParameters parse_paste_fields(const json& body, const PasteParameters& base)
{
    require_object(body, "the body");
    json fields = body;
    fields.erase("clip");
    PasteParameters p = api::parse_paste_parameters(fields, base, "paste parameters", "");
    if (fields.contains("rotation")) {
        const Quat q = p.rotation;
        if (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z < 1e-12f) bad("field 'rotation' must not be the zero quaternion");
        p.rotation = normalized(q);
    }
    return p;
}

ExportRequest parse_export_request(const json& body, std::size_t frame_count)
{
    require_object(body, "the body");
    refuse_unknown(body, {"format", "frames", "edited"});
    ExportRequest r;
    r.format = parse_format_name(required_string(body, "format"));
    (void)export_file_name(0, r.format);  // UsageError for formats without a writer
    r.last = frame_count - 1;
    if (body.contains("frames")) {
        const json& f = body["frames"];
        if (!f.is_array() || f.size() != 2) bad("field 'frames' must be [first, last]");
        const std::int64_t last = static_cast<std::int64_t>(frame_count) - 1;
        r.first = static_cast<std::size_t>(integer_value(f[0], "frames[0]", 0, last));
        r.last = static_cast<std::size_t>(integer_value(f[1], "frames[1]", 0, last));
        if (r.first > r.last) bad("field 'frames': first must not exceed last");
    }
    if (body.contains("edited")) r.edited = bool_value(body["edited"], "edited");
    return r;
}

namespace {

std::vector<std::string> tags_value(const json& t)
{
    if (!t.is_array()) bad("field 'tags' must be an array of strings");
    std::vector<std::string> tags;
    for (const json& s : t) tags.push_back(string_value(s, "tags[]"));
    return tags;
}

Visibility visibility_value(const json& v)
{
    const std::string text = string_value(v, "visibility");
    if (text == "shared") return Visibility::shared;
    if (text != "private") bad("field 'visibility' must be \"private\" or \"shared\"");
    return Visibility::private_item;
}

} // namespace

LibraryAddRequest parse_library_add_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"clip", "name", "tags", "visibility"});
    LibraryAddRequest r;
    r.clip = required_string(body, "clip");
    if (body.contains("name")) r.name = string_value(body["name"], "name");
    if (body.contains("tags")) r.tags = tags_value(body["tags"]);
    if (body.contains("visibility")) r.visibility = visibility_value(body["visibility"]);
    return r;
}

LibraryItemUpdate parse_library_update_request(const json& body)
{
    require_object(body, "the body");
    refuse_unknown(body, {"name", "tags", "visibility"});
    if (body.empty()) bad("the body names nothing to change: give 'name', 'tags' or 'visibility'");
    LibraryItemUpdate r;
    if (body.contains("name")) r.name = string_value(body["name"], "name");
    if (body.contains("tags")) r.tags = tags_value(body["tags"]);
    if (body.contains("visibility")) r.visibility = visibility_value(body["visibility"]);
    return r;
}

} // namespace stsculpt::server
