// The services' edits of a loaded animation: detection and paint, pastes, cuts' undo and redo,
// the history and project, the event stream and exports. Every change is saved (save_edit,
// save_update in session_saving.cpp) before its answer.
#include <algorithm>

#include "api/detection_json.h"
#include "api/paste_json.h"
#include "api/project_json.h"
#include "api/session_json.h"
#include "service/requests.h"
#include "service/services.h"
#include "service/zip_writer.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/io/mesh_io.h"

namespace stsculpt::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The vertex counts the paint and pick bodies are checked against. \pre a is ready.
VertexCountOf vertex_count_of(const Animation& a)
{
    return [&a](std::size_t t) { return a.frames->frame(t)->mesh->vertex_count(); };
}

/// The window's frames, nearest to the playhead first (the earlier of two as near).
std::vector<std::size_t> frames_around(const DetectionPlayhead& playhead, std::size_t frame_count)
{
    std::vector<std::size_t> frames;
    const std::size_t t = playhead.frame;
    frames.push_back(t);
    for (std::size_t d = 1; frames.size() < std::min(playhead.window, frame_count); ++d) {
        if (d <= t) frames.push_back(t - d);
        if (t + d < frame_count && frames.size() < playhead.window) frames.push_back(t + d);
    }
    return frames;
}

json history_entry_json(const HistoryEntry& e) { return {{"description", e.description}, {"revision", e.revision}}; }

json paste_json(const PasteEdit& e, const std::string& clip_id)
{
    json j = {{"id", e.id}, {"clip", clip_id}};
    j.update(api::paste_parameters_json(e.parameters));
    return j;
}

} // namespace

// ---- detection

void Services::announce(Animation& a, std::vector<std::size_t> frames, const std::string& description)
{
    a.push_event({{"revision", a.revision()}, {"frames", std::move(frames)}, {"description", description}});
    a.events_changed.notify_all();
}

json Services::put_detection(const Principal& p, const std::string& id, const json& body,
                             std::optional<DetectionPlayhead> playhead, std::chrono::milliseconds wait)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const DetectionParameters params = api::parse_detection_parameters(body, "detection parameters");
    validate(params);
    DetectionSchedule schedule;
    if (playhead) {
        const std::size_t n = a->frames->frame_count();
        if (playhead->frame >= n)
            throw UsageError("query parameter 'playhead' is " + std::to_string(playhead->frame) +
                             ", out of range: the animation has " + std::to_string(n) + " frames (0-based)");
        if (playhead->window < 1) throw UsageError("query parameter 'window' must be at least 1");
        schedule.first_frames = frames_around(*playhead, n);
    }
    const auto submitted = std::chrono::steady_clock::now();
    const std::shared_ptr<Job> job = submit(p.name, "detect", [this, a, params, schedule](Job& j) mutable {
        std::lock_guard dl(a->detect_mutex);
        ensure_detection(*a);
        ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(double(d) / double(n)); },
                          .cancel = &j.cancel};
        const std::uint64_t aggregations = a->detector->stats().aggregations;
        // The preview lives while the job runs: cleared on every way out, the commit included
        // (it equals the result there).
        struct PreviewEnd {
            Animation& a;
            ~PreviewEnd()
            {
                std::lock_guard l(a.preview_mutex);
                a.detection_preview.reset();
            }
        } preview_end{*a};
        if (!schedule.first_frames.empty()) {
            const CurvatureColorRange range = a->detector->has_result() ? a->detector->color_range() : CurvatureColorRange{};
            // `range` by value: the callback runs after this block, inside detect().
            schedule.on_first_frames = [&j, &a, range](std::vector<DetectedFrame> first) {
                auto preview = std::make_shared<DetectionPreview>(
                    DetectionPreview{.job = j.id, .frames = std::move(first), .color_range = range});
                std::vector<std::size_t> ready;
                for (const DetectedFrame& f : preview->frames) ready.push_back(f.frame);
                std::sort(ready.begin(), ready.end());
                {
                    std::lock_guard l(a->preview_mutex);
                    a->detection_preview = std::move(preview);
                }
                {
                    std::lock_guard jl(j.mutex);
                    j.ready_frames = std::move(ready);
                }
                j.report(j.progress.load());  // wakes the request and the job's event streams
            };
        }
        a->detector->detect(params, c, schedule);
        std::lock_guard el(a->edit_mutex);
        const json result = api::detection_result_json(*a->detector, a->revision() + 1);
        // The parameters, the strokes a full aggregation folded in (restore_paint's base) and the
        // job's end, in one transaction.
        storage::AnimationUpdate u{.id = a->id, .expected_revision = a->revision(), .counters = counters(*a)};
        ++u.counters.detection_revision;
        ++u.counters.revision;
        u.detection = api::detection_parameters_json(params).dump();
        if (a->detector->stats().aggregations != aggregations) u.paint_base = api::paint_record(*a->detector);
        u.feature_names = api::feature_names_record(*a->detector);
        u.job = storage::SavedJobEnd{.id = j.id, .state = "done", .result = result.dump()};
        save_update(*a, u);
        ++a->detection_revision;
        std::vector<std::size_t> all(a->frames->frame_count());
        for (std::size_t t = 0; t < all.size(); ++t) all[t] = t;
        announce(*a, std::move(all), "detection");
        std::lock_guard jl(j.mutex);
        j.result = result;
        j.end_saved = true;
    }, a->id);
    std::unique_lock lock(job->mutex);
    job->changed.wait_for(lock, wait, [&] { return job->finished() || !job->ready_frames.empty() || shutting_down_; });
    // A window is worth answering early only when the rest takes a while: a small animation's
    // whole detection is done within moments, and answers with its result as without a playhead.
    // The rest is expected to take the window's time per frame for each frame left; beyond 50 ms
    // the window is answered at once.
    if (!job->finished() && !job->ready_frames.empty()) {
        constexpr std::chrono::milliseconds grace(50);
        const std::size_t ready = job->ready_frames.size(), left = a->frames->frame_count() - ready;
        const auto window_time = std::chrono::steady_clock::now() - submitted;
        if (window_time * left <= grace * ready)
            job->changed.wait_for(lock, grace, [&] { return job->finished() || shutting_down_; });
    }
    if (job->state == JobState::done) return job->result;
    if (job->state == JobState::failed && job->exception) std::rethrow_exception(job->exception);
    json answer{{"job", job->id}};
    if (!job->ready_frames.empty()) answer["ready_frames"] = job->ready_frames;
    return answer;
}

json Services::get_detection(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->detect_mutex);
    ensure_detection(*a);
    return api::detection_in_force_json(*a->detector);
}

json Services::paint(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const auto [t, stroke] = parse_paint_request(body, a->frames->frame_count(), vertex_count_of(*a));
    const std::string record = api::stroke_record(stroke);
    check_quota(a->owner, record.size());
    std::lock_guard dl(a->detect_mutex);
    ensure_detection(*a);
    if (!a->detector->has_result()) throw ConflictError("paint needs a detection: PUT .../detection first");
    a->detector->paint(t, stroke);
    std::lock_guard el(a->edit_mutex);
    storage::AnimationUpdate u{.id = a->id, .expected_revision = a->revision(), .counters = counters(*a)};
    ++u.counters.detection_revision;
    ++u.counters.revision;
    u.add_strokes.push_back({.seq = a->next_stroke, .frame = t, .stroke = record});
    u.feature_names = api::feature_names_record(*a->detector);
    save_update(*a, u);
    ++a->next_stroke;
    ++a->detection_revision;
    std::vector<std::size_t> frames;
    for (std::size_t f = t == 0 ? 0 : t - 1; f <= std::min(t + 1, a->frames->frame_count() - 1); ++f) frames.push_back(f);
    announce(*a, frames, "paint frame " + std::to_string(t));
    return api::detection_result_json(*a->detector, a->revision());
}

json Services::features(const Principal& p, const std::string& id, const api::FeatureListOptions& options)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->detect_mutex);
    ensure_detection(*a);
    if (!a->detector->has_result()) return json::array();
    return api::features_json(*a->detector, options);
}

json Services::name_feature(const Principal& p, const std::string& id, const std::string& fid, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    // Feature ids are decimal integers below 2^31 (aggregation.h); anything else names no feature.
    if (fid.empty() || fid.size() > 10 || fid.find_first_not_of("0123456789") != std::string::npos || std::stoull(fid) > 0x7fffffffull)
        throw NotFoundError("no feature " + fid);
    const auto feature = static_cast<std::uint32_t>(std::stoull(fid));
    std::string name = parse_feature_name_request(body);
    std::lock_guard dl(a->detect_mutex);
    ensure_detection(*a);
    if (!a->detector->has_result()) throw ConflictError("naming a feature needs a detection: PUT .../detection first");
    a->detector->set_feature_name(feature, std::move(name));  // NotFoundError for an unknown id
    std::lock_guard el(a->edit_mutex);
    storage::AnimationUpdate u{.id = a->id, .expected_revision = a->revision(), .counters = counters(*a)};
    ++u.counters.detection_revision;
    ++u.counters.revision;
    u.feature_names = api::feature_names_record(*a->detector);
    save_update(*a, u);
    ++a->detection_revision;
    announce(*a, {}, "name feature " + std::to_string(feature));
    return api::feature_json(*a->detector, *a->detector->find_feature(feature));
}

json Services::pick(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const PickRequest q = parse_pick_request(body, a->frames->frame_count(), vertex_count_of(*a));
    std::lock_guard lock(a->detect_mutex);
    ensure_detection(*a);
    if (!a->detector->has_result()) throw ConflictError("pick needs a detection: PUT .../detection first");
    const PickResult r = q.vertex ? a->detector->pick_vertex(q.frame, *q.vertex)
                                  : a->detector->pick_ray(q.frame, q.origin, q.direction);
    return api::pick_json(r, *a->detector, q.include_boundary);
}

// ---- pastes and history

json Services::add_paste(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const auto c = clip(p, *parse_paste_clip(body, true));
    PasteParameters defaults;
    defaults.position = c->clip->base;
    defaults.start_frame = static_cast<float>(c->clip->start());
    const PasteParameters params = parse_paste_fields(body, defaults);
    check_quota(a->owner, body.dump().size());
    std::lock_guard lock(a->edit_mutex);
    const EditMark before = edit_mark(*a);
    const std::string pid = "p" + std::to_string(a->next_paste);
    const std::string description = "paste " + c->clip->name + " (" + c->id + ") at frame " + std::to_string(params.start_frame);
    a->edits->add(PasteEdit{ClipReference{c->clip, c->id, c->checksum}, params, pid}, description);
    ++a->next_paste;
    save_edit(*a, before, true);
    a->paste_clips[pid] = c->id;
    announce(*a, a->edits->last_changed_frames(), description);
    return {{"id", pid}, {"revision", a->revision()}};
}

namespace {

std::optional<std::size_t> find_paste(const EditModel& m, const std::string& pid)
{
    const auto& edits = m.edits();
    for (std::size_t i = 0; i < edits.size(); ++i)
        if (const auto* pe = std::get_if<PasteEdit>(&edits[i]); pe && pe->id == pid) return i;
    return std::nullopt;
}

} // namespace

json Services::patch_paste(const Principal& p, const std::string& id, const std::string& pid, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::shared_ptr<const StoredClip> new_clip;
    if (const auto given = parse_paste_clip(body, false)) new_clip = clip(p, *given);
    check_quota(a->owner, body.dump().size());
    std::lock_guard lock(a->edit_mutex);
    const auto index = find_paste(*a->edits, pid);
    if (!index) throw NotFoundError("no paste '" + pid.substr(0, 64) + "' in animation '" + id + "'");
    PasteEdit edit = std::get<PasteEdit>(a->edits->edits()[*index]);
    edit.parameters = parse_paste_fields(body, edit.parameters);
    if (new_clip) edit.clip = ClipReference{new_clip->clip, new_clip->id, new_clip->checksum};
    const std::string description = "edit paste " + pid;
    const EditMark before = edit_mark(*a);
    a->edits->replace(*index, std::move(edit), description);
    save_edit(*a, before, true);
    if (new_clip) a->paste_clips[pid] = new_clip->id;
    announce(*a, a->edits->last_changed_frames(), description);
    return {{"id", pid}, {"revision", a->revision()}};
}

json Services::delete_paste(const Principal& p, const std::string& id, const std::string& pid)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    const auto index = find_paste(*a->edits, pid);
    if (!index) throw NotFoundError("no paste '" + pid.substr(0, 64) + "' in animation '" + id + "'");
    const std::string description = "delete paste " + pid;
    const EditMark before = edit_mark(*a);
    a->edits->remove(*index, description);
    save_edit(*a, before, true);
    announce(*a, a->edits->last_changed_frames(), description);
    return {{"id", pid}, {"revision", a->revision()}};
}

json Services::list_pastes(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    json out = json::array();
    for (const Edit& e : a->edits->edits())
        if (const auto* pe = std::get_if<PasteEdit>(&e)) out.push_back(paste_json(*pe, pe->clip.file));
    return out;
}

json Services::undo(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    if (!a->edits->can_undo()) throw ConflictError("nothing to undo");
    const EditMark before = edit_mark(*a);
    a->edits->undo();
    save_edit(*a, before, false);
    announce(*a, a->edits->last_changed_frames(), "undo");
    return {{"revision", a->revision()}, {"frames", a->edits->last_changed_frames()}};
}

json Services::redo(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    if (!a->edits->can_redo()) throw ConflictError("nothing to redo");
    const EditMark before = edit_mark(*a);
    a->edits->redo();
    save_edit(*a, before, false);
    announce(*a, a->edits->last_changed_frames(), "redo");
    return {{"revision", a->revision()}, {"frames", a->edits->last_changed_frames()}};
}

json Services::history(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    json entries = json::array();
    for (const HistoryEntry& e : a->edits->history()) entries.push_back(history_entry_json(e));
    return {{"revision", a->revision()},
            {"position", a->edits->history_position()},
            {"can_undo", a->edits->can_undo()},
            {"can_redo", a->edits->can_redo()},
            {"entries", std::move(entries)}};
}

json Services::project(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    DetectionParameters detection;
    {
        std::lock_guard lock(a->detect_mutex);
        // A restored detection not made again yet is in force all the same.
        detection = a->pending_detection ? a->pending_detection->parameters : a->detector->parameters();
    }
    std::vector<Edit> edits;
    std::size_t frames = 0;
    {
        std::lock_guard lock(a->edit_mutex);
        edits = a->edits->edits();
        frames = a->edits->frame_count();
    }
    // Clip files beside the project file: "/<id>.stsclip" relative to "/project.json".
    for (Edit& e : edits)
        if (auto* paste = std::get_if<PasteEdit>(&e)) paste->clip.file = "/" + paste->clip.file + ".stsclip";
    json j = api::project_json("/" + a->source, frames, detection, edits, "/project.json");
    j["target"]["sequence"] = a->source;  // as the server knows it; render --target names another
    return j;
}

std::uint64_t Services::get_animation_revision(Animation& a)
{
    std::lock_guard lock(a.edit_mutex);
    return a.ready ? a.revision() : 0;
}

std::size_t Services::event_count(Animation& a)
{
    std::lock_guard lock(a.edit_mutex);
    return a.events_dropped + a.events.size();
}

std::vector<json> Services::wait_events(Animation& a, std::size_t& after, std::chrono::milliseconds timeout)
{
    std::unique_lock lock(a.edit_mutex);
    const auto count = [&] { return a.events_dropped + a.events.size(); };
    a.events_changed.wait_for(lock, timeout, [&] { return count() > after || shutting_down_ || a.deleted; });
    const std::size_t from = std::min(std::max(after, a.events_dropped) - a.events_dropped, a.events.size());
    std::vector<json> out(a.events.begin() + static_cast<std::ptrdiff_t>(from), a.events.end());
    after = count();
    return out;
}

// ---- export

json Services::start_export(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const ExportRequest r = parse_export_request(body, a->frames->frame_count());
    const MeshFormat format = r.format;
    const std::size_t first = r.first, last = r.last;
    const bool edited = r.edited;
    const std::shared_ptr<Job> job = submit(p.name, "export", [this, a, format, first, last, edited](Job& j) {
        // Written into the state dir frame by frame: memory holds one frame, whatever the range.
        const std::filesystem::path path = sessions_->new_result_file();
        try {
            StoredZipWriter zip(path);
            for (std::size_t t = first; t <= last; ++t) {
                if (j.cancel) throw CancelledError();
                std::shared_ptr<const TriangleMesh> mesh;
                {
                    // Evaluate under the lock (the model is not thread-safe), encode outside it.
                    std::lock_guard lock(a->edit_mutex);
                    mesh = edited ? a->edits->frame(t) : a->frames->frame(t)->mesh;
                }
                zip.add(export_file_name(t, format), encode_mesh(*mesh, format));
                check_quota(j.owner, zip.bytes_written());  // before the disk fills, not after
                j.report(double(t - first + 1) / double(last - first + 2));
            }
            const std::uint64_t bytes = zip.finish();
            check_quota(j.owner, bytes);
            std::lock_guard lock(j.mutex);
            j.result = {{"frames", last - first + 1}, {"bytes", bytes}, {"url", "/api/v1/jobs/" + j.id + "/result"}};
            j.result_path = path;
            j.result_content_type = "application/zip";
            j.result_file_name = a->name + "-export.zip";
        } catch (...) {
            std::error_code ec;
            std::filesystem::remove(path, ec);
            throw;
        }
    }, a->id);
    return {{"job", job->id}};
}

} // namespace stsculpt::server
