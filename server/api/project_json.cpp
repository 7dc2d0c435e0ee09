#include "api/project_json.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include "api/detection_json.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/representation/feature_file.h"

namespace stsculpt::api {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- paths

fs::path absolute_normal(const fs::path& p) { return fs::absolute(p).lexically_normal(); }

std::string relative_to(const fs::path& path, const fs::path& project_file)
{
    const fs::path p = absolute_normal(path);
    const fs::path base = absolute_normal(project_file).parent_path();
    if (p.root_name() == base.root_name()) {
        const fs::path rel = p.lexically_relative(base);
        if (!rel.empty()) return rel.generic_string();
    }
    return p.generic_string();
}

fs::path resolve(const std::string& written, const fs::path& project_file)
{
    const fs::path p(written);
    if (p.is_absolute()) return p.lexically_normal();
    return (absolute_normal(project_file).parent_path() / p).lexically_normal();
}

std::string hex32(std::uint32_t v)
{
    char buffer[9];
    std::snprintf(buffer, sizeof buffer, "%08x", v);
    return buffer;
}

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

json paste_json(const PasteParameters& p, std::size_t clip_index)
{
    json trajectory = json::object();
    for (const auto& [k, v] : p.trajectory) trajectory[std::to_string(k)] = vec3(v);
    json j = {{"type", "paste"},
              {"clip", clip_index},
              {"position", vec3(p.position)},
              {"rotation", quat(p.rotation)},
              {"scale", vec3(p.scale)},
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

json cut_json(const CutEdit& c)
{
    json parts = json::array();
    for (const auto& part : c.parts)
        parts.push_back({{"frame", part.frame}, {"closed", part.closed}, {"vertices", part.vertices}});
    return {{"type", "cut"}, {"label", c.label}, {"parts", std::move(parts)}};
}

// ---------------------------------------------------------------- decoding

// Reads one JSON value with every problem reported as an InputError naming the file and the
// field path ("edits[2].position[1]").
class Reader {
public:
    explicit Reader(const fs::path& file) : source_(file.string()) {}

    [[noreturn]] void fail(const std::string& field, const std::string& problem) const
    {
        throw InputError(source_, {}, "field " + field + ": " + problem);
    }

    // Refuses fields not in `allowed` and requires those in `required`.
    const json& object(const json& j, const std::string& field, std::initializer_list<const char*> allowed,
                       std::initializer_list<const char*> required = {}) const
    {
        if (!j.is_object()) fail(field, "expected an object");
        const std::set<std::string> names(allowed.begin(), allowed.end());
        for (const auto& [k, v] : j.items())
            if (!names.count(k)) fail(join(field, k), "unknown field");
        for (const char* r : required)
            if (!j.contains(r)) fail(join(field, r), "missing");
        return j;
    }

    const json& array(const json& j, const std::string& field, std::optional<std::size_t> size = std::nullopt) const
    {
        if (!j.is_array()) fail(field, size ? "expected an array of " + std::to_string(*size) + " numbers" : "expected an array");
        if (size && j.size() != *size) fail(field, "expected an array of " + std::to_string(*size) + " numbers, got " + std::to_string(j.size()) + " elements");
        return j;
    }

    float real(const json& j, const std::string& field) const
    {
        if (!j.is_number()) fail(field, "expected a number");
        const double d = j.get<double>();
        const float f = static_cast<float>(d);
        if (!std::isfinite(d) || !std::isfinite(f)) fail(field, "not a finite single-precision number");
        return f;
    }

    std::uint64_t unsigned_integer(const json& j, const std::string& field, std::uint64_t max) const
    {
        if (!j.is_number_integer() || (j.is_number_integer() && !j.is_number_unsigned() && j.get<std::int64_t>() < 0))
            fail(field, "expected a non-negative integer");
        const std::uint64_t v = j.get<std::uint64_t>();
        if (v > max) fail(field, "out of range (at most " + std::to_string(max) + ")");
        return v;
    }

    std::string string(const json& j, const std::string& field) const
    {
        if (!j.is_string()) fail(field, "expected a string");
        return j.get<std::string>();
    }

    bool boolean(const json& j, const std::string& field) const
    {
        if (!j.is_boolean()) fail(field, "expected true or false");
        return j.get<bool>();
    }

    Vec3f vec3(const json& j, const std::string& field) const
    {
        array(j, field, 3);
        return {real(j[0], field + "[0]"), real(j[1], field + "[1]"), real(j[2], field + "[2]")};
    }

    Quat quat(const json& j, const std::string& field) const
    {
        array(j, field, 4);
        return {real(j[0], field + "[0]"), real(j[1], field + "[1]"), real(j[2], field + "[2]"), real(j[3], field + "[3]")};
    }

    static std::string join(const std::string& field, const std::string& name)
    {
        return field.empty() ? name : field + "." + name;
    }
    static std::string index(const std::string& field, std::size_t i) { return field + "[" + std::to_string(i) + "]"; }

    const std::string& source() const { return source_; }

private:
    std::string source_;
};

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

PasteParameters read_paste_parameters(const Reader& r, const json& j, const std::string& field)
{
    PasteParameters p;
    if (j.contains("position")) p.position = r.vec3(j["position"], field + ".position");
    if (j.contains("rotation")) p.rotation = r.quat(j["rotation"], field + ".rotation");
    if (j.contains("scale")) p.scale = r.vec3(j["scale"], field + ".scale");
    if (j.contains("start_frame")) p.start_frame = r.real(j["start_frame"], field + ".start_frame");
    if (j.contains("time_scale")) p.time_scale = r.real(j["time_scale"], field + ".time_scale");
    if (j.contains("fade_in")) p.fade_in = r.real(j["fade_in"], field + ".fade_in");
    if (j.contains("fade_out")) p.fade_out = r.real(j["fade_out"], field + ".fade_out");
    if (j.contains("trajectory")) {
        const std::string f = field + ".trajectory";
        const json& t = j["trajectory"];
        if (!t.is_object()) r.fail(f, "expected an object {\"<clip frame>\": [dx, dy, dz]}");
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
        const std::string f = field + ".keys";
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
    // problem of this file.
    try {
        validate(p);
        validate(p.position_curve, "keys.position");
        validate(p.rotation_curve, "keys.rotation");
        validate(p.scale_curve, "keys.scale");
        validate(p.weight_curve, "keys.weight");
    } catch (const UsageError& e) {
        r.fail(field, e.what());
    }
    return p;
}

CutEdit read_cut(const Reader& r, const json& j, const std::string& field, std::size_t frames)
{
    CutEdit cut;
    if (j.contains("label")) cut.label = r.string(j["label"], field + ".label");
    const json& parts = r.array(j["parts"], field + ".parts");
    for (std::size_t i = 0; i < parts.size(); ++i) {
        const std::string f = Reader::index(field + ".parts", i);
        r.object(parts[i], f, {"frame", "closed", "vertices"}, {"frame", "vertices"});
        CutEdit::Part part;
        part.frame = static_cast<std::uint32_t>(r.unsigned_integer(parts[i]["frame"], f + ".frame", 0xffffffffull));
        if (part.frame >= frames)
            r.fail(f + ".frame", "frame " + std::to_string(part.frame) + " out of range (the target has " + std::to_string(frames) + " frames)");
        if (parts[i].contains("closed")) part.closed = r.boolean(parts[i]["closed"], f + ".closed");
        const json& vertices = r.array(parts[i]["vertices"], f + ".vertices");
        part.vertices.reserve(vertices.size());
        for (std::size_t k = 0; k < vertices.size(); ++k)
            part.vertices.push_back(static_cast<std::uint32_t>(r.unsigned_integer(vertices[k], Reader::index(f + ".vertices", k), 0xffffffffull)));
        cut.parts.push_back(std::move(part));
    }
    return cut;
}

void write_atomically(const fs::path& path, const std::string& text)
{
    const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    std::string name = path.filename().string();
    name.insert(0, 1, '.');
    name.append(".tmp").append(std::to_string(::getpid()));
    const fs::path temporary = dir / name;
    {
        std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
        if (!file) throw IoError(temporary.string() + ": cannot create file");
        file.write(text.data(), static_cast<std::streamsize>(text.size()));
        file.flush();
        if (!file) {
            std::error_code ignored;
            fs::remove(temporary, ignored);
            throw IoError(temporary.string() + ": cannot write file");
        }
    }
    // On disk before the rename, so that a crash leaves the old file or the new one, never an empty one.
    if (const int fd = ::open(temporary.c_str(), O_RDONLY); fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
    std::error_code ec;
    fs::rename(temporary, path, ec);
    if (ec) {
        std::error_code ignored;
        fs::remove(temporary, ignored);
        throw IoError(path.string() + ": cannot replace file: " + ec.message());
    }
}

std::uint32_t crc_of(const std::vector<std::byte>& bytes)
{
    uLong crc = crc32(0L, Z_NULL, 0);
    std::size_t done = 0;
    // zlib's crc32 takes a uInt length: feed large files in chunks.
    while (done < bytes.size()) {
        const std::size_t n = std::min<std::size_t>(bytes.size() - done, std::size_t{1} << 30);
        crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), static_cast<uInt>(n));
        done += n;
    }
    return static_cast<std::uint32_t>(crc);
}

} // namespace

std::uint32_t file_checksum(const fs::path& file) { return crc_of(read_file_bytes(file)); }

ClipReference load_clip_reference(const fs::path& file)
{
    const std::vector<std::byte> bytes = read_file_bytes(file);
    ClipReference ref;
    ref.checksum = crc_of(bytes);
    ref.clip = std::make_shared<const Clip>(decode_clip(bytes, file.string()));
    ref.file = file.string();
    return ref;
}

json project_json(const fs::path& target, std::size_t frames, const std::optional<DetectionParameters>& detection,
                  std::span<const Edit> edits, const fs::path& project_file)
{
    json clips = json::array();
    std::map<std::pair<std::string, std::uint32_t>, std::size_t> clip_index;
    json edit_list = json::array();
    for (const Edit& e : edits) {
        if (const auto* paste = std::get_if<PasteEdit>(&e)) {
            const std::string file = relative_to(paste->clip.file, project_file);
            const auto key = std::make_pair(file, paste->clip.checksum);
            auto it = clip_index.find(key);
            if (it == clip_index.end()) {
                it = clip_index.emplace(key, clips.size()).first;
                clips.push_back({{"file", file}, {"checksum", hex32(paste->clip.checksum)}});
            }
            edit_list.push_back(paste_json(paste->parameters, it->second));
        } else {
            edit_list.push_back(cut_json(std::get<CutEdit>(e)));
        }
    }
    json j = {{"format", "stsculpt-project"},
              {"version", project_format_version},
              {"target", {{"sequence", relative_to(target, project_file)}, {"frames", frames}}}};
    if (detection) j["detection"] = detection_parameters_json(*detection);
    j["clips"] = std::move(clips);
    j["edits"] = std::move(edit_list);
    return j;
}

Project parse_project(const json& j, const fs::path& project_file)
{
    const Reader r(project_file);
    r.object(j, "", {"format", "version", "target", "detection", "clips", "edits"}, {"format", "version", "target", "clips", "edits"});
    if (r.string(j["format"], "format") != "stsculpt-project")
        r.fail("format", "expected \"stsculpt-project\", got \"" + j["format"].get<std::string>() + "\"");
    const std::uint64_t version = r.unsigned_integer(j["version"], "version", 0xffffffffull);
    if (version != project_format_version)
        r.fail("version", "unsupported version " + std::to_string(version) + " (this program reads version " +
                              std::to_string(project_format_version) + ")");

    Project p;
    const json& target = r.object(j["target"], "target", {"sequence", "frames"}, {"sequence", "frames"});
    const std::string sequence = r.string(target["sequence"], "target.sequence");
    if (sequence.empty()) r.fail("target.sequence", "empty path");
    p.target = resolve(sequence, project_file);
    p.frames = r.unsigned_integer(target["frames"], "target.frames", 0xffffffffull);
    if (p.frames == 0) r.fail("target.frames", "a target has at least one frame");

    if (j.contains("detection")) {
        try {
            p.detection = parse_detection_parameters(j["detection"], r.source());
        } catch (const InputError& e) {
            r.fail("detection", e.problem());
        }
    }

    // Validate every field before reading any clip file, so that a malformed file is reported as
    // such rather than as a missing clip.
    const json& clips = r.array(j["clips"], "clips");
    std::vector<std::pair<fs::path, std::uint32_t>> clip_files;
    for (std::size_t i = 0; i < clips.size(); ++i) {
        const std::string f = Reader::index("clips", i);
        r.object(clips[i], f, {"file", "checksum"}, {"file", "checksum"});
        const std::string file = r.string(clips[i]["file"], f + ".file");
        if (file.empty()) r.fail(f + ".file", "empty path");
        const std::string checksum = r.string(clips[i]["checksum"], f + ".checksum");
        if (checksum.size() != 8 || checksum.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
            r.fail(f + ".checksum", "expected a CRC-32 as 8 hexadecimal digits, got \"" + checksum + "\"");
        clip_files.emplace_back(resolve(file, project_file), static_cast<std::uint32_t>(std::stoul(checksum, nullptr, 16)));
    }

    const json& edits = r.array(j["edits"], "edits");
    std::vector<std::size_t> paste_clip;  // per edit, the clip index (pastes only)
    for (std::size_t i = 0; i < edits.size(); ++i) {
        const std::string f = Reader::index("edits", i);
        if (!edits[i].is_object()) r.fail(f, "expected an object");
        if (!edits[i].contains("type")) r.fail(f + ".type", "missing");
        const std::string type = r.string(edits[i]["type"], f + ".type");
        if (type == "paste") {
            r.object(edits[i], f,
                     {"type", "clip", "position", "rotation", "scale", "start_frame", "time_scale", "fade_in", "fade_out",
                      "trajectory", "keys"},
                     {"clip"});
            const std::uint64_t clip = r.unsigned_integer(edits[i]["clip"], f + ".clip", 0xffffffffull);
            if (clip >= clip_files.size())
                r.fail(f + ".clip", "clip " + std::to_string(clip) + " out of range (the project lists " +
                                        std::to_string(clip_files.size()) + " clips)");
            p.edits.push_back(PasteEdit{{}, read_paste_parameters(r, edits[i], f)});
            paste_clip.push_back(clip);
        } else if (type == "cut") {
            r.object(edits[i], f, {"type", "label", "parts"}, {"parts"});
            p.edits.push_back(read_cut(r, edits[i], f, p.frames));
            paste_clip.push_back(0);
        } else {
            r.fail(f + ".type", "expected \"paste\" or \"cut\", got \"" + type + "\"");
        }
    }

    for (std::size_t i = 0; i < clip_files.size(); ++i) {
        const auto& [file, expected] = clip_files[i];
        ClipReference ref = load_clip_reference(file);
        if (ref.checksum != expected)
            throw InputError(r.source(), {},
                             "field " + Reader::index("clips", i) + ": clip " + file.string() +
                                 " changed since the project was saved (CRC-32 " + hex32(ref.checksum) + ", the project says " +
                                 hex32(expected) + ")");
        p.clips.push_back(std::move(ref));
    }
    for (std::size_t i = 0; i < p.edits.size(); ++i)
        if (auto* paste = std::get_if<PasteEdit>(&p.edits[i])) paste->clip = p.clips[paste_clip[i]];
    return p;
}

Project read_project(const fs::path& project_file)
{
    const std::vector<std::byte> bytes = read_file_bytes(project_file);
    json j;
    try {
        j = json::parse(reinterpret_cast<const char*>(bytes.data()), reinterpret_cast<const char*>(bytes.data()) + bytes.size());
    } catch (const json::parse_error& e) {
        throw InputError(project_file.string(), InputLocation::byte(e.byte), std::string("not valid JSON: ") + e.what());
    }
    return parse_project(j, project_file);
}

void write_project(const fs::path& project_file, const fs::path& target, std::size_t frames,
                   const std::optional<DetectionParameters>& detection, std::span<const Edit> edits)
{
    write_atomically(project_file, project_json(target, frames, detection, edits, project_file).dump(2) + "\n");
}

} // namespace stsculpt::api
