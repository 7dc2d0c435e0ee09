// The services' clips (copy, cut, import, stamps, thumbnails, deletion) and the feature library
// on top of them.
#include <algorithm>
#include <fstream>
#include <iterator>

#include <zlib.h>

#include "api/clip_json.h"
#include "service/memory_budget.h"
#include "service/requests.h"
#include "service/services.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/feature_file.h"
#include "storage/clip_files.h"

namespace stsculpt::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& message) { throw UsageError(message); }

std::vector<std::byte> read_and_remove(const fs::path& file)
{
    std::vector<std::byte> bytes = read_file_bytes(file);
    std::error_code ec;
    fs::remove(file, ec);
    return bytes;
}

json library_item_json(const LibraryItem& item)
{
    return {{"id", item.id},
            {"owner", item.owner},
            {"name", item.name},
            {"tags", item.tags},
            {"visibility", item.visibility == Visibility::shared ? "shared" : "private"},
            {"clip_sha256", item.clip_sha256},
            {"clip_bytes", item.clip_bytes},
            {"created", item.created_unix}};
}

} // namespace

// ---- clips

std::shared_ptr<const StoredClip> Services::store_clip(const std::string& owner, Clip clip, std::vector<std::byte> file)
{
    check_quota(owner, file.size());
    auto c = std::make_shared<StoredClip>();
    c->id = new_id('c');
    c->owner = owner;
    c->checksum = static_cast<std::uint32_t>(
        crc32_z(0L, reinterpret_cast<const Bytef*>(file.data()), file.size()));
    c->saved = {.id = c->id, .owner = owner, .bytes = file.size(), .checksum = c->checksum, .created_unix = unix_now()};
    // Saved before the 201 that names it.
    note_usage(owner, sessions_->add_clip(c->saved, file));
    c->memory_bytes = clip.memory_bytes();
    c->clip = std::make_shared<const Clip>(std::move(clip));
    {
        std::lock_guard lock(clips_mutex_);
        clips_[c->id] = c;
    }
    return resident_clip(*c);
}

std::shared_ptr<const StoredClip> Services::resident_clip(StoredClip& c)
{
    std::lock_guard lock(clip_load_mutex_);
    if (!c.clip) {
        const std::vector<std::byte> file = sessions_->clip_file(c.saved);
        c.clip = std::make_shared<const Clip>(decode_clip(file, "saved clip " + c.id));
        c.memory_bytes = c.clip->memory_bytes();
    }
    c.last_use = ++clip_clock_;
    auto copy = std::make_shared<const StoredClip>(c);
    trim_clips();
    return copy;
}

void Services::trim_clips()
{
    const std::size_t cap = memory_shares(config_, 1).clips;
    std::vector<StoredClip*> releasable;
    std::size_t bytes = 0;
    {
        std::lock_guard lock(clips_mutex_);
        for (const auto* registry : {&clips_, &retired_clips_})
            for (const auto& [id, c] : *registry) {
                if (!c->clip) continue;
                bytes += c->memory_bytes;
                // Held elsewhere (a paste, a request's copy): releasing it here would free nothing.
                if (c->clip.use_count() == 1) releasable.push_back(c.get());
            }
    }
    if (bytes <= cap) return;
    std::sort(releasable.begin(), releasable.end(), [](const StoredClip* a, const StoredClip* b) { return a->last_use < b->last_use; });
    for (StoredClip* c : releasable) {
        if (bytes <= cap) break;
        bytes -= c->memory_bytes;
        c->clip.reset();
        c->memory_bytes = 0;
    }
}

std::shared_ptr<const StoredClip> Services::clip(const Principal& p, const std::string& id)
{
    std::shared_ptr<StoredClip> c = known_clip(id, false);
    if (c && database_->shared) {
        // Another replica may have deleted it: the store says (undo steps still find it retired).
        const std::optional<storage::SavedClip> row = sessions_->load_clip(id);
        if (!row || row->deleted) {
            std::lock_guard lock(clips_mutex_);
            if (const auto it = clips_.find(id); it != clips_.end()) {
                retired_clips_[id] = it->second;
                clips_.erase(it);
            }
            c = nullptr;
        }
    }
    if (!c) throw NotFoundError("no clip '" + id.substr(0, 64) + "'");
    if (c->owner != p.name && !p.admin) throw ForbiddenError("clip '" + id + "' belongs to another user");
    return resident_clip(*c);
}

std::vector<std::byte> Services::clip_file(const Principal& p, const std::string& id)
{
    return sessions_->clip_file(clip(p, id)->saved);
}

void Services::delete_clip(const Principal& p, const std::string& id)
{
    const std::shared_ptr<const StoredClip> c = clip(p, id);
    if (c->owner != p.name && !p.admin) throw ForbiddenError("clip '" + id + "' belongs to another user");
    std::vector<std::shared_ptr<Animation>> all;
    {
        std::lock_guard lock(animations_mutex_);
        for (const auto& [aid, a] : animations_) all.push_back(a);
    }
    for (const auto& a : all) {
        std::lock_guard lock(a->edit_mutex);
        if (!a->ready) continue;
        for (const Edit& e : a->edits->edits())
            if (const auto* paste = std::get_if<PasteEdit>(&e); paste && paste->clip.file == id)
                throw ConflictError("clip '" + id + "' is pasted in animation '" + a->id + "' (paste " + paste->id +
                                    "): delete that paste first");
    }
    sessions_->delete_clip(id);
    forget_usage();
    std::lock_guard lock(clips_mutex_);
    // Undo steps may still bring back a paste of it: a restore then finds it here.
    if (const auto it = clips_.find(id); it != clips_.end()) {
        retired_clips_[id] = it->second;
        clips_.erase(it);
    }
}

json Services::create_clip(const Principal& p, const json& body)
{
    const ClipRequest r = parse_clip_request(body);
    const std::string& anim = r.animation;
    const std::vector<std::uint32_t>& ids = r.features;
    const std::shared_ptr<Animation> a = animation(p, anim);

    std::lock_guard dl(a->detect_mutex);
    ensure_detection(*a);
    if (!a->detector->has_result()) throw ConflictError("copy needs a detection: PUT .../detection first");
    for (std::uint32_t id : ids)
        if (!a->detector->find_feature(id)) throw NotFoundError("no feature " + std::to_string(id) + " in animation '" + anim + "'");
    Clip clip = copy_features(*a->detector, *a->frames, ids, rasterizer(), {.mode = r.representation});
    clip.name = r.name;
    clip.source_animation = a->name;
    std::vector<std::byte> file = encode_clip(clip);
    // The clip is saved first: a crash between the two leaves an unnamed clip, never a cut whose
    // clip is lost.
    const std::shared_ptr<const StoredClip> stored = store_clip(p.name, std::move(clip), std::move(file));
    std::optional<std::uint64_t> revision;
    if (r.cut) {
        CutEdit cut;
        std::string label = "cut feature";
        for (std::uint32_t id : ids) label += " " + std::to_string(id);
        for (CutPart& part : cut_parts(*a->detector, *a->frames, ids)) cut.parts.push_back({part.frame, part.closed, std::move(part.vertices)});
        cut.label = label;
        std::lock_guard el(a->edit_mutex);
        const EditMark before = edit_mark(*a);
        cut.id = "cut" + std::to_string(a->next_paste++);
        a->edits->add(std::move(cut), label);
        save_edit(*a, before, true);
        announce(*a, a->edits->last_changed_frames(), label);
        revision = a->revision();
    }
    json j = api::clip_json(stored->id, *stored->clip);
    if (revision) j["revision"] = *revision;
    return j;
}

json Services::get_clip(const Principal& p, const std::string& id)
{
    const auto c = clip(p, id);
    return api::clip_json(c->id, *c->clip);
}

json Services::import_clip(const Principal& p, const std::string& bytes)
{
    if (bytes.empty()) bad("the body must be a feature file (it is empty)");
    const std::span<const std::byte> span(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size());
    Clip clip = decode_clip(span, "upload");
    const auto stored = store_clip(p.name, std::move(clip), std::vector<std::byte>(span.begin(), span.end()));
    return api::clip_json(stored->id, *stored->clip);
}

std::vector<std::byte> Services::stamp_exr(const Principal& p, const std::string& id, const std::string& k,
                                           const std::string& which)
{
    const auto c = clip(p, id);
    if (k.empty() || k.size() > 9 || !std::all_of(k.begin(), k.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
        bad("stamp index '" + k.substr(0, 16) + "' must be a non-negative integer");
    const std::size_t index = std::stoul(k);
    std::size_t seen = 0;
    for (const ClipFeature& f : c->clip->features)
        for (const ClipFrame& fr : f.frames) {
            if (fr.kind != RepresentationKind::differential) continue;
            if (seen++ != index) continue;
            const StampImage& im = which == "normal" ? fr.differential.normal : fr.differential.displacement;
            if (im.width == 0) throw NotFoundError("stamp " + k + " of clip '" + id + "' has no " + which + " image");
            const fs::path tmp = config_.state_dir / "tmp" / (new_id('s') + ".exr");
            write_stamp_exr(tmp, im);
            return read_and_remove(tmp);
        }
    throw NotFoundError("clip '" + id + "' has " + std::to_string(seen) + " stamps (differential frames); no stamp " + k);
}

std::vector<std::byte> Services::clip_thumbnail(const Principal& p, const std::string& id)
{
    const auto c = clip(p, id);
    const fs::path tmp = config_.state_dir / "tmp" / (new_id('t') + ".png");
    write_clip_thumbnail_png(tmp, *c->clip, 256);
    return read_and_remove(tmp);
}

// ---- library

json Services::library_add(const Principal& p, const json& body)
{
    const LibraryAddRequest r = parse_library_add_request(body);
    const auto c = clip(p, r.clip);
    const fs::path tmp = config_.state_dir / "tmp" / (new_id('t') + ".png");
    write_clip_thumbnail_png(tmp, *c->clip, 256);
    const std::vector<std::byte> png = read_and_remove(tmp);
    return library_item_json(store_->add_item(p.name, r.name.value_or(c->clip->name), r.tags, r.visibility,
                                             sessions_->clip_file(c->saved), png));
}

namespace {

/// Well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF).
bool is_utf8(std::string_view s)
{
    for (std::size_t i = 0; i < s.size();) {
        const auto b = static_cast<unsigned char>(s[i]);
        const std::size_t n = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xe ? 3 : (b >> 3) == 0x1e ? 4 : 0;
        if (n == 0 || i + n > s.size()) return false;
        std::uint32_t cp = n == 1 ? b : b & (0x7f >> n);
        for (std::size_t k = 1; k < n; ++k) {
            const auto c = static_cast<unsigned char>(s[i + k]);
            if ((c >> 6) != 0x2) return false;
            cp = (cp << 6) | (c & 0x3f);
        }
        static constexpr std::uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
        if (cp < smallest[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
        i += n;
    }
    return true;
}

/// A library query parameter: text the names and tags it is compared with could hold.
void check_query_parameter(const std::string& value, const char* name, std::size_t max_bytes)
{
    if (value.size() > max_bytes)
        bad(std::string("query parameter '") + name + "' is longer than " + std::to_string(max_bytes) + " bytes");
    if (std::any_of(value.begin(), value.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
        bad(std::string("query parameter '") + name + "' must not hold control characters");
    if (!is_utf8(value)) bad(std::string("query parameter '") + name + "' is not UTF-8");
}

} // namespace

json Services::library_list(const Principal& p, const std::string& q, const std::string& tag)
{
    // The bounds of what add_item accepts (item names up to 200 bytes, tags up to 64).
    check_query_parameter(q, "q", 200);
    check_query_parameter(tag, "tag", 64);
    json out = json::array();
    for (const LibraryItem& item : store_->list_items(p.name, {q, tag})) out.push_back(library_item_json(item));
    return out;
}

json Services::library_get(const Principal& p, const std::string& id) { return library_item_json(store_->get_item(p.name, id)); }

std::vector<std::byte> Services::library_thumbnail(const Principal& p, const std::string& id)
{
    return store_->thumbnail(p.name, id);
}

json Services::library_update(const Principal& p, const std::string& id, const json& body)
{
    return library_item_json(store_->update_item(p.name, id, parse_library_update_request(body)));
}

void Services::library_delete(const Principal& p, const std::string& id) { store_->delete_item(p.name, id); }

json Services::library_clip(const Principal& p, const std::string& id)
{
    std::vector<std::byte> bytes = store_->clip_file(p.name, id);
    Clip clip = decode_clip(bytes, "library item " + id);
    const auto stored = store_clip(p.name, std::move(clip), std::move(bytes));
    return api::clip_json(stored->id, *stored->clip);
}

} // namespace stsculpt::server
