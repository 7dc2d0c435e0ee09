#include "api/session_json.h"

#include <algorithm>
#include <cstdio>
#include <set>

#include "api/json_reader.h"
#include "api/json_text.h"
#include "stsculpt/error.h"

namespace stsculpt::api {

using nlohmann::json;
using detail::Reader;

namespace {

const char* kind_name(EditChange::Kind kind)
{
    switch (kind) {
    case EditChange::Kind::add: return "add";
    case EditChange::Kind::replace: return "replace";
    case EditChange::Kind::remove: return "remove";
    }
    return "?";
}

json one_edit(const std::optional<Edit>& edit)
{
    if (!edit) return nullptr;
    return edit_list_json(std::span<const Edit>(&*edit, 1));
}

std::optional<Edit> read_one_edit(const Reader& r, const json& j, const std::string& field, std::size_t frames,
                                  const ClipResolver& resolve)
{
    if (j.is_null()) return std::nullopt;
    std::vector<Edit> edits;
    try {
        edits = parse_edit_list(j, frames, resolve, r.source());
    } catch (const InputError& e) {
        r.fail(field, e.problem());
    }
    if (edits.size() != 1) r.fail(field, "expected an edit list of one edit, got " + std::to_string(edits.size()));
    return std::move(edits.front());
}

json parsed(std::string_view text, const std::string& source) { return parse_json_text(text, source); }

// A float widens to a double exactly and reads back to the same float (as in paste_json.cpp).
json number(float v) { return static_cast<double>(v); }

std::string hex32(std::uint32_t v)
{
    char buffer[9];
    std::snprintf(buffer, sizeof buffer, "%08x", v);
    return buffer;
}

} // namespace

std::string change_record(const EditChange& c)
{
    return json{{"kind", kind_name(c.kind)}, {"index", c.index}, {"before", one_edit(c.before)}, {"after", one_edit(c.after)}}
        .dump();
}

EditChange parse_change_record(std::string_view text, std::size_t frames, const ClipResolver& resolve, std::string_view source)
{
    const Reader r{std::string(source)};
    const json j = parsed(text, r.source());
    r.object(j, "", {"kind", "index", "before", "after"}, {"kind", "index", "before", "after"});
    EditChange c;
    const std::string kind = r.string(j["kind"], "kind");
    if (kind == "add") c.kind = EditChange::Kind::add;
    else if (kind == "replace") c.kind = EditChange::Kind::replace;
    else if (kind == "remove") c.kind = EditChange::Kind::remove;
    else r.fail("kind", "expected \"add\", \"replace\" or \"remove\", got \"" + kind + "\"");
    c.index = static_cast<std::size_t>(r.unsigned_integer(j["index"], "index", 0xffffffffull));
    c.before = read_one_edit(r, j["before"], "before", frames, resolve);
    c.after = read_one_edit(r, j["after"], "after", frames, resolve);
    return c;
}

std::vector<std::string> clips_named(std::span<const Edit> edits)
{
    std::vector<std::string> out;
    for (const Edit& e : edits)
        if (const auto* paste = std::get_if<PasteEdit>(&e))
            if (std::find(out.begin(), out.end(), paste->clip.file) == out.end()) out.push_back(paste->clip.file);
    return out;
}

std::vector<std::string> clips_named(const EditChange& c)
{
    std::vector<Edit> both;
    if (c.before) both.push_back(*c.before);
    if (c.after) both.push_back(*c.after);
    return clips_named(both);
}

std::string stroke_record(const PaintStroke& s)
{
    json j = {{"mode", s.mode == PaintMode::remove ? "remove" : "add"}};
    if (s.center) {
        j["center"] = json::array({number(s.center->x), number(s.center->y), number(s.center->z)});
        j["radius"] = number(s.radius);
    } else {
        j["vertices"] = s.vertices;
    }
    return j.dump();
}

namespace {

PaintStroke read_stroke(const Reader& r, const json& j, const std::string& field)
{
    r.object(j, field, {"mode", "vertices", "center", "radius"}, {"mode"});
    PaintStroke s;
    const std::string mode = r.string(j["mode"], Reader::join(field, "mode"));
    if (mode == "remove") s.mode = PaintMode::remove;
    else if (mode != "add") r.fail(Reader::join(field, "mode"), "expected \"add\" or \"remove\", got \"" + mode + "\"");
    if (j.contains("center")) {
        s.center = r.vec3(j["center"], Reader::join(field, "center"));
        if (!j.contains("radius")) r.fail(Reader::join(field, "radius"), "missing");
        s.radius = r.real(j["radius"], Reader::join(field, "radius"));
    } else {
        if (!j.contains("vertices")) r.fail(Reader::join(field, "vertices"), "missing");
        const json& v = r.array(j["vertices"], Reader::join(field, "vertices"));
        s.vertices.reserve(v.size());
        for (std::size_t i = 0; i < v.size(); ++i)
            s.vertices.push_back(static_cast<std::uint32_t>(
                r.unsigned_integer(v[i], Reader::index(Reader::join(field, "vertices"), i), 0xffffffffull)));
    }
    return s;
}

} // namespace

PaintStroke parse_stroke_record(std::string_view text, std::string_view source)
{
    const Reader r{std::string(source)};
    return read_stroke(r, parsed(text, r.source()), "");
}

std::string paint_record(const FeatureDetector& detector)
{
    json frames = json::array();
    for (std::size_t t = 0; t < detector.frame_count(); ++t) {
        json strokes = json::array();
        for (const PaintStroke& s : detector.paint_strokes(t)) strokes.push_back(json::parse(stroke_record(s)));
        frames.push_back(std::move(strokes));
    }
    return frames.dump();
}

std::vector<std::vector<PaintStroke>> parse_paint_record(std::string_view text, std::size_t frames, std::string_view source)
{
    const Reader r{std::string(source)};
    const json j = parsed(text, r.source());
    r.array(j, "paint", frames);
    std::vector<std::vector<PaintStroke>> out(frames);
    for (std::size_t t = 0; t < frames; ++t) {
        const std::string f = Reader::index("paint", t);
        for (std::size_t i = 0; i < r.array(j[t], f).size(); ++i) out[t].push_back(read_stroke(r, j[t][i], Reader::index(f, i)));
    }
    return out;
}

std::string feature_names_record(const FeatureDetector& detector)
{
    json names = json::array();
    for (std::size_t i = 0; i < detector.features().size(); ++i)
        if (!detector.feature_name(i).empty()) names.push_back(json::array({detector.features()[i].id, detector.feature_name(i)}));
    return names.dump();
}

std::vector<std::pair<std::uint32_t, std::string>> parse_feature_names_record(std::string_view text, std::string_view source)
{
    std::vector<std::pair<std::uint32_t, std::string>> out;
    if (text.empty()) return out;
    const Reader r{std::string(source)};
    const json j = parsed(text, r.source());
    for (std::size_t i = 0; i < r.array(j, "feature_names").size(); ++i) {
        const std::string f = Reader::index("feature_names", i);
        const json& entry = r.array(j[i], f, 2);
        const auto id = static_cast<std::uint32_t>(r.unsigned_integer(entry[0], f + "[0]", 0x7fffffffu));
        std::string name = r.string(entry[1], f + "[1]");
        if (name.size() > FeatureDetector::max_feature_name_bytes) r.fail(f + "[1]", "a feature name longer than the limit");
        out.emplace_back(id, std::move(name));
    }
    return out;
}

std::string frames_record(const FrameFacts& facts)
{
    json counts = json::array();
    for (const FrameCounts& c : facts.counts) counts.push_back(json::array({c.vertices, c.faces}));
    json bbox = nullptr;
    if (!facts.bbox.empty())
        bbox = {{"min", json::array({number(facts.bbox.min.x), number(facts.bbox.min.y), number(facts.bbox.min.z)})},
                {"max", json::array({number(facts.bbox.max.x), number(facts.bbox.max.y), number(facts.bbox.max.z)})}};
    return json{{"counts", std::move(counts)}, {"bbox", std::move(bbox)}, {"listing", hex32(facts.listing_checksum)}}.dump();
}

FrameFacts parse_frames_record(std::string_view text, std::string_view source)
{
    const Reader r{std::string(source)};
    const json j = parsed(text, r.source());
    r.object(j, "", {"counts", "bbox", "listing"}, {"counts", "bbox", "listing"});
    FrameFacts facts;
    const json& counts = r.array(j["counts"], "counts");
    for (std::size_t t = 0; t < counts.size(); ++t) {
        const std::string f = Reader::index("counts", t);
        r.array(counts[t], f, 2);
        facts.counts.push_back({static_cast<std::size_t>(r.unsigned_integer(counts[t][0], f + "[0]", 0xffffffffull)),
                                static_cast<std::size_t>(r.unsigned_integer(counts[t][1], f + "[1]", 0xffffffffull))});
    }
    if (!j["bbox"].is_null()) {
        r.object(j["bbox"], "bbox", {"min", "max"}, {"min", "max"});
        facts.bbox.min = r.vec3(j["bbox"]["min"], "bbox.min");
        facts.bbox.max = r.vec3(j["bbox"]["max"], "bbox.max");
    }
    const std::string listing = r.string(j["listing"], "listing");
    if (listing.size() != 8 || listing.find_first_not_of("0123456789abcdef") != std::string::npos)
        r.fail("listing", "expected a CRC-32 as 8 hexadecimal digits");
    facts.listing_checksum = static_cast<std::uint32_t>(std::stoul(listing, nullptr, 16));
    return facts;
}

} // namespace stsculpt::api
