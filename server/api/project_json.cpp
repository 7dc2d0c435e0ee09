#include "api/project_json.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include "api/detection_json.h"
#include "api/json_reader.h"
#include "api/json_text.h"
#include "api/paste_json.h"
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

std::uint32_t read_checksum(const detail::Reader& r, const json& j, const std::string& field)
{
    const std::string checksum = r.string(j, field);
    if (checksum.size() != 8 || checksum.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
        r.fail(field, "expected a CRC-32 as 8 hexadecimal digits, got \"" + checksum + "\"");
    return static_cast<std::uint32_t>(std::stoul(checksum, nullptr, 16));
}

// ---------------------------------------------------------------- encoding

json paste_json(const PasteEdit& p, std::size_t clip_index)
{
    json j = {{"type", "paste"}, {"clip", clip_index}};
    if (!p.id.empty()) j["id"] = p.id;
    j.update(paste_parameters_json(p.parameters));
    return j;
}

json cut_json(const CutEdit& c)
{
    json parts = json::array();
    for (const auto& part : c.parts)
        parts.push_back({{"frame", part.frame}, {"closed", part.closed}, {"vertices", part.vertices}});
    json j = {{"type", "cut"}, {"label", c.label}, {"parts", std::move(parts)}};
    if (!c.id.empty()) j["id"] = c.id;
    return j;
}

/// The "clips" and "edits" arrays of an edit list, each clip's file as `written` makes it.
json encode_edit_list(std::span<const Edit> edits, const std::function<std::string(const std::string&)>& written)
{
    json clips = json::array();
    std::map<std::pair<std::string, std::uint32_t>, std::size_t> clip_index;
    json edit_list = json::array();
    for (const Edit& e : edits) {
        if (const auto* paste = std::get_if<PasteEdit>(&e)) {
            const std::string file = written(paste->clip.file);
            const auto key = std::make_pair(file, paste->clip.checksum);
            auto it = clip_index.find(key);
            if (it == clip_index.end()) {
                it = clip_index.emplace(key, clips.size()).first;
                clips.push_back({{"file", file}, {"checksum", hex32(paste->clip.checksum)}});
            }
            edit_list.push_back(paste_json(*paste, it->second));
        } else {
            edit_list.push_back(cut_json(std::get<CutEdit>(e)));
        }
    }
    return {{"clips", std::move(clips)}, {"edits", std::move(edit_list)}};
}

// ---------------------------------------------------------------- decoding

using detail::Reader;

/// An edit's "id" (version 2 on), checked as the server's ids are: short, printable ASCII.
std::string read_edit_id(const Reader& r, const json& j, const std::string& field)
{
    const std::string id = r.string(j, field);
    if (id.empty() || id.size() > 64 || std::any_of(id.begin(), id.end(), [](char c) { return c <= 0x20 || c >= 0x7f; }))
        r.fail(field, "expected 1 to 64 printable ASCII characters without spaces");
    return id;
}

CutEdit read_cut(const Reader& r, const json& j, const std::string& field, std::size_t frames)
{
    CutEdit cut;
    if (j.contains("id")) cut.id = read_edit_id(r, j["id"], field + ".id");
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

/// The "clips" entries (file as written, CRC-32) and the "edits" of an edit list, every field
/// checked; a paste's ClipReference is left empty and its index into the clips returned beside it.
struct DecodedEditList {
    std::vector<std::pair<std::string, std::uint32_t>> clips;
    std::vector<Edit> edits;
    std::vector<std::size_t> paste_clip;  ///< per edit, the clip index (pastes only)
};

DecodedEditList decode_edit_list(const Reader& r, const json& clips, const json& edits, std::size_t frames, bool with_ids)
{
    DecodedEditList out;
    r.array(clips, "clips");
    for (std::size_t i = 0; i < clips.size(); ++i) {
        const std::string f = Reader::index("clips", i);
        r.object(clips[i], f, {"file", "checksum"}, {"file", "checksum"});
        const std::string file = r.string(clips[i]["file"], f + ".file");
        if (file.empty()) r.fail(f + ".file", "empty path");
        out.clips.emplace_back(file, read_checksum(r, clips[i]["checksum"], f + ".checksum"));
    }
    r.array(edits, "edits");
    for (std::size_t i = 0; i < edits.size(); ++i) {
        const std::string f = Reader::index("edits", i);
        if (!edits[i].is_object()) r.fail(f, "expected an object");
        if (!edits[i].contains("type")) r.fail(f + ".type", "missing");
        if (!with_ids && edits[i].contains("id")) r.fail(f + ".id", "unknown field (edit ids came with version 2)");
        const std::string type = r.string(edits[i]["type"], f + ".type");
        if (type == "paste") {
            if (!edits[i].contains("clip")) r.fail(f + ".clip", "missing");
            const std::uint64_t clip = r.unsigned_integer(edits[i]["clip"], f + ".clip", 0xffffffffull);
            if (clip >= out.clips.size())
                r.fail(f + ".clip", "clip " + std::to_string(clip) + " out of range (the project lists " +
                                        std::to_string(out.clips.size()) + " clips)");
            json fields = edits[i];
            fields.erase("type");
            fields.erase("clip");
            PasteEdit paste;
            if (fields.contains("id")) {
                paste.id = read_edit_id(r, fields["id"], f + ".id");
                fields.erase("id");
            }
            paste.parameters = parse_paste_parameters(fields, PasteParameters{}, r.source(), f);
            out.edits.push_back(std::move(paste));
            out.paste_clip.push_back(clip);
        } else if (type == "cut") {
            r.object(edits[i], f, {"type", "id", "label", "parts"}, {"parts"});
            out.edits.push_back(read_cut(r, edits[i], f, frames));
            out.paste_clip.push_back(0);
        } else {
            r.fail(f + ".type", "expected \"paste\" or \"cut\", got \"" + type + "\"");
        }
    }
    return out;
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

/// crc32_z takes a size_t length, so large files need no pieces.
std::uint32_t crc_of(const std::vector<std::byte>& bytes)
{
    return static_cast<std::uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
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

std::uint32_t listing_checksum(const SequenceListing& listing)
{
    std::string text;
    for (const SequenceFrameFile& f : listing.frames)
        text += f.path.filename().string() + "\t" + std::to_string(f.file_size) + "\n";
    return static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(text.data()),
                                            static_cast<uInt>(text.size())));
}

json project_json(const fs::path& target, std::size_t frames, const std::optional<DetectionParameters>& detection,
                  std::span<const Edit> edits, const fs::path& project_file, std::optional<std::uint32_t> target_checksum)
{
    json list = encode_edit_list(edits, [&](const std::string& file) { return relative_to(file, project_file); });
    json j = {{"format", "stsculpt-project"},
              {"version", project_format_version},
              {"target", {{"sequence", relative_to(target, project_file)}, {"frames", frames}}}};
    if (target_checksum) j["target"]["checksum"] = hex32(*target_checksum);
    if (detection) j["detection"] = detection_parameters_json(*detection);
    j["clips"] = std::move(list["clips"]);
    j["edits"] = std::move(list["edits"]);
    return j;
}

json edit_list_json(std::span<const Edit> edits)
{
    return encode_edit_list(edits, [](const std::string& file) { return file; });
}

std::vector<Edit> parse_edit_list(const json& j, std::size_t frames, const ClipResolver& resolve, std::string_view source)
{
    const Reader r{std::string(source)};
    r.object(j, "", {"clips", "edits"}, {"clips", "edits"});
    DecodedEditList list = decode_edit_list(r, j["clips"], j["edits"], frames, true);
    std::vector<ClipReference> clips;
    clips.reserve(list.clips.size());
    for (const auto& [file, checksum] : list.clips) clips.push_back(resolve(file, checksum));
    for (std::size_t i = 0; i < list.edits.size(); ++i)
        if (auto* paste = std::get_if<PasteEdit>(&list.edits[i])) paste->clip = clips[list.paste_clip[i]];
    return std::move(list.edits);
}

Project parse_project(const json& j, const fs::path& project_file)
{
    const Reader r(project_file.string());
    r.object(j, "", {"format", "version", "target", "detection", "clips", "edits"}, {"format", "version", "target", "clips", "edits"});
    if (r.string(j["format"], "format") != "stsculpt-project")
        r.fail("format", "expected \"stsculpt-project\", got \"" + j["format"].get<std::string>() + "\"");
    const std::uint64_t version = r.unsigned_integer(j["version"], "version", 0xffffffffull);
    if (version < 1 || version > project_format_version)
        r.fail("version", "unsupported version " + std::to_string(version) + " (this program reads versions 1 to " +
                              std::to_string(project_format_version) + ")");

    Project p;
    const json& target = r.object(j["target"], "target", {"sequence", "frames", "checksum"}, {"sequence", "frames"});
    const std::string sequence = r.string(target["sequence"], "target.sequence");
    if (sequence.empty()) r.fail("target.sequence", "empty path");
    p.target = resolve(sequence, project_file);
    p.frames = r.unsigned_integer(target["frames"], "target.frames", 0xffffffffull);
    if (p.frames == 0) r.fail("target.frames", "a target has at least one frame");
    if (target.contains("checksum")) p.target_checksum = read_checksum(r, target["checksum"], "target.checksum");

    if (j.contains("detection")) {
        try {
            p.detection = parse_detection_parameters(j["detection"], r.source());
        } catch (const InputError& e) {
            r.fail("detection", e.problem());
        }
    }

    // Validate every field before reading any clip file, so that a malformed file is reported as
    // such rather than as a missing clip.
    DecodedEditList list = decode_edit_list(r, j["clips"], j["edits"], p.frames, version >= 2);
    std::vector<std::pair<fs::path, std::uint32_t>> clip_files;
    for (const auto& [file, checksum] : list.clips) clip_files.emplace_back(resolve(file, project_file), checksum);
    p.edits = std::move(list.edits);
    const std::vector<std::size_t>& paste_clip = list.paste_clip;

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
    const json j = parse_json_text(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                                   project_file.string());
    return parse_project(j, project_file);
}

void write_project(const fs::path& project_file, const fs::path& target, std::size_t frames,
                   const std::optional<DetectionParameters>& detection, std::span<const Edit> edits,
                   std::optional<std::uint32_t> target_checksum)
{
    write_atomically(project_file, project_json(target, frames, detection, edits, project_file, target_checksum).dump(2) + "\n");
}

} // namespace stsculpt::api
