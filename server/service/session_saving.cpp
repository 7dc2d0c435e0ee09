// The services' saved sessions: what each change writes to the session store before it is
// answered, and how a start (or a replica that finds the database ahead of it) makes the
// animations, clips and jobs again from what is there. Frames come back as they are asked for
// (their facts were saved at load), detection results when first needed (ensure_detection).
#include <algorithm>
#include <iostream>
#include <map>

#include "api/detection_json.h"
#include "api/session_json.h"
#include "service/services.h"
#include "stsculpt/representation/feature_file.h"

namespace stsculpt::server {

using nlohmann::json;

namespace {

/// How often a request retries the restore of an animation whose source was missing.
constexpr std::int64_t source_retry_seconds = 2;

} // namespace

// ---- what a change writes

Services::EditMark Services::edit_mark(const Animation& a)
{
    const EditModel& m = *a.edits;
    return {.revision = a.revision(), .first = m.history_first(), .changes = m.changes().size(), .position = m.history_position()};
}

storage::SavedCounters Services::counters(const Animation& a) const
{
    const EditModel& m = *a.edits;
    return {.revision = a.revision(),
            .edit_revision = m.revision(),
            .detection_revision = a.detection_revision,
            .next_paste = a.next_paste,
            .history_first = m.history_first(),
            .history_position = m.history_first() + m.history_position()};
}

void Services::save_edit(Animation& a, const EditMark& before, bool recorded)
{
    const EditModel& m = *a.edits;
    storage::AnimationUpdate u{.id = a.id, .expected_revision = before.revision, .counters = counters(a)};
    if (recorded) {
        // The new change took the place of the redo steps after the old position.
        const std::uint64_t seq = before.first + before.position;
        if (before.position < before.changes) u.drop_changes_from = seq;
        const std::size_t index = static_cast<std::size_t>(seq - m.history_first());
        const EditChange& change = m.changes().at(index);
        const HistoryEntry& entry = m.history().at(index);
        u.add_changes.push_back({.seq = seq,
                                 .change = api::change_record(change),
                                 .description = entry.description,
                                 .revision = entry.revision,
                                 .clips = api::clips_named(change)});
        if (m.history_first() != before.first) {
            // The bound folded the oldest changes into the base.
            u.base = api::edit_list_json(m.history_base()).dump();
            u.base_clips = api::clips_named(m.history_base());
        }
    }
    save_update(a, u);
}

void Services::save_update(Animation& a, const storage::AnimationUpdate& update)
{
    try {
        note_usage(a.owner, sessions_->update_animation(update));
    } catch (const storage::StaleSessionError& e) {
        // Another replica changed it first: take its state and let the client repeat the change.
        a.needs_reload = true;
        throw ConflictError("animation '" + a.id + "' was changed through another server; it is reloaded now, repeat the change (" +
                            e.what() + ")");
    } catch (...) {
        // The change is in memory but not in the database: the next request reloads the
        // animation from the database, which holds everything answered before.
        a.needs_reload = true;
        throw;
    }
}

// ---- detection made again when first needed

void Services::ensure_detection(Animation& a)
{
    if (!a.pending_detection) return;
    const PendingDetection pending = *a.pending_detection;
    // A job of its own, so that a client sees the progress (on the animation's events and the job).
    auto job = std::make_shared<Job>();
    job->id = new_id('j');
    job->owner = a.owner;
    job->kind = "restore";
    job->animation = a.id;
    job->state = JobState::running;
    sessions_->add_job({.id = job->id, .owner = a.owner, .kind = "restore", .animation = a.id, .instance = database_->instance,
                        .created_unix = unix_now()});
    {
        std::lock_guard lock(jobs_mutex_);
        jobs_[job->id] = job;
    }
    int last_tenth = -1;
    const auto progress_event = [&](double fraction, const char* state) {
        std::lock_guard lock(a.edit_mutex);
        a.push_event({{"event", "restore"}, {"job", job->id}, {"state", state}, {"progress", fraction}});
        a.events_changed.notify_all();
    };
    progress_event(0, "running");
    try {
        a.detector->restore_paint(pending.base_strokes);
        ProgressControl c{.on_progress =
                              [&](std::size_t d, std::size_t n) {
                                  const double f = double(d) / double(n);
                                  job->report(f);
                                  if (int(f * 10) > last_tenth) {
                                      last_tenth = int(f * 10);
                                      if (f < 1) progress_event(f, "running");
                                  }
                              },
                          .cancel = &job->cancel};
        a.detector->detect(pending.parameters, c);
        for (const auto& [t, stroke] : pending.later_strokes) a.detector->paint(t, stroke);
        // The same detection gives the same feature ids: each name goes back to its feature.
        for (const auto& [id, name] : pending.feature_names)
            if (a.detector->find_feature(id)) a.detector->set_feature_name(id, name);
        a.pending_detection.reset();
        {
            std::lock_guard l(job->mutex);
            job->result = {{"animation", a.id}, {"features", a.detector->features().size()}};
        }
        finish_job(*job, JobState::done);
        progress_event(1, "done");
    } catch (const std::exception& e) {
        // The detector may hold part of it: a fresh one tries again at the next request. Replaced
        // under edit_mutex too, under which rebalance_memory() reaches the detector.
        auto fresh = std::make_unique<FeatureDetector>(*a.frames);
        fresh->set_cache_budget(a.detector->cache_budget());
        {
            std::lock_guard l(a.edit_mutex);
            a.detector = std::move(fresh);
        }
        {
            std::lock_guard l(job->mutex);
            job->error = std::string("the saved detection could not be made again: ") + e.what();
        }
        finish_job(*job, JobState::failed);
        progress_event(1, "failed");
        throw ConflictError("animation '" + a.id + "': the saved detection could not be made again: " + e.what());
    }
}

// ---- restoring at start

std::shared_ptr<StoredClip> Services::known_clip(const std::string& id, bool deleted_too)
{
    {
        std::lock_guard lock(clips_mutex_);
        if (const auto it = clips_.find(id); it != clips_.end()) return it->second;
        if (const auto r = retired_clips_.find(id); r != retired_clips_.end()) return deleted_too ? r->second : nullptr;
    }
    if (!database_->shared) return nullptr;  // this process saved every clip it has
    const std::optional<storage::SavedClip> row = sessions_->load_clip(id);
    if (!row) return nullptr;
    auto c = std::make_shared<StoredClip>();
    c->id = row->id;
    c->owner = row->owner;
    c->checksum = row->checksum;
    c->saved = *row;
    std::lock_guard lock(clips_mutex_);
    auto& registry = row->deleted ? retired_clips_ : clips_;
    // Another request may have read it first: theirs stays.
    const std::shared_ptr<StoredClip> kept = registry.emplace(id, c).first->second;
    return row->deleted && !deleted_too ? nullptr : kept;
}

ClipReference Services::clip_reference(const std::string& id, std::uint32_t checksum)
{
    const std::shared_ptr<StoredClip> c = known_clip(id, true);
    if (!c) throw InputError("saved session", {}, "it names clip '" + id + "', which the database does not hold");
    if (c->checksum != checksum)
        throw InputError("saved session", {}, "clip '" + id + "' has another checksum than the paste that names it");
    return ClipReference{resident_clip(*c)->clip, c->id, c->checksum};
}

void Services::restore_sessions()
{
    storage::SavedSessions saved = sessions_->load_all(cut_off_reason);
    {
        std::lock_guard lock(clips_mutex_);
        for (const storage::SavedClip& row : saved.clips) {
            auto c = std::make_shared<StoredClip>();
            c->id = row.id;
            c->owner = row.owner;
            c->checksum = row.checksum;
            c->saved = row;
            (row.deleted ? retired_clips_ : clips_)[row.id] = c;
        }
    }
    {
        std::lock_guard lock(jobs_mutex_);
        for (const storage::SavedJob& row : saved.jobs) jobs_[row.id] = job_from_saved(row);
    }
    for (const storage::SavedAnimation& row : saved.animations) {
        std::shared_ptr<Animation> a = restore_animation(row, true);
        std::lock_guard lock(animations_mutex_);
        animations_[a->id] = a;
    }
    rebalance_memory();
}

std::shared_ptr<Animation> Services::restore_animation(const storage::SavedAnimation& saved, bool at_start)
{
    auto a = std::make_shared<Animation>();
    a->id = saved.id;
    a->owner = saved.owner;
    a->name = saved.name;
    a->source = saved.source;
    a->origin = saved.origin;
    a->created_unix = saved.created_unix;
    if (saved.state == "failed") {
        a->load_error = saved.error;
        return a;
    }
    FrameOpener open;
    SequenceListing listing;
    try {
        open = frame_opener(json::parse(saved.origin), nullptr, &listing);
    } catch (const std::exception& e) {
        // Kept, with its edits, and tried again at the next request: the source may come back.
        a->load_error = "its source '" + saved.source + "' cannot be opened any more (" + e.what() +
                        "); its saved edits are kept and come back once the source is there again";
        a->needs_reload = true;
        a->reload_after_unix = unix_now() + source_retry_seconds;
        return a;
    }
    if (saved.state == "loading") {
        // Its load was cut off: load it again (the old job is reported cut off).
        load_animation(a, std::move(open));
        return a;
    }
    const bool procedural = saved.source.rfind("procedural:", 0) == 0;
    if (procedural && at_start) {
        // Generated again when first asked for (animation() reloads it), so that a start spends
        // no time on targets nobody opens.
        a->needs_reload = true;
        return a;
    }
    if (!procedural) {
        const api::FrameFacts facts = api::parse_frames_record(saved.frames, "saved animation " + saved.id);
        if (api::listing_checksum(listing) != facts.listing_checksum) {
            a->load_error = "its source '" + saved.source +
                            "' changed since it was loaded (other frame files or sizes), so its frames would not be "
                            "the ones edited; its saved edits are kept and come back once the source is as it was";
            a->needs_reload = true;
            a->reload_after_unix = unix_now() + source_retry_seconds;
            return a;
        }
    }
    try {
        if (procedural) {
            // Generated again in a job, as loading made it (deterministic), then given its edits.
            const std::shared_ptr<Job> job = submit(a->owner, "load", [this, a, open, saved](Job& j) {
                try {
                    install_restored(*a, open(j), saved);
                    rebalance_memory();
                } catch (const std::exception& e) {
                    std::lock_guard lock(a->edit_mutex);
                    a->load_error = e.what();
                    throw;
                }
            }, a->id);
        } else {
            Job none;
            install_restored(*a, open(none), saved);
        }
    } catch (const std::exception& e) {
        a->load_error = std::string("its saved session cannot be read back: ") + e.what();
    }
    return a;
}

void Services::install_restored(Animation& a, std::unique_ptr<FrameStore> frames, const storage::SavedAnimation& saved)
{
    const std::string source = "saved animation " + saved.id;
    const std::size_t n = frames->frame_count();
    const api::ClipResolver resolve = [this](const std::string& file, std::uint32_t checksum) {
        return clip_reference(file, checksum);
    };
    EditHistory history;
    history.base = api::parse_edit_list(json::parse(saved.base), n, resolve, source);
    for (const storage::SavedChange& c : saved.changes) {
        history.changes.push_back(api::parse_change_record(c.change, n, resolve, source));
        history.entries.push_back({c.description, c.revision});
    }
    const storage::SavedCounters& k = saved.counters;
    history.first = k.history_first;
    if (k.history_position < k.history_first || k.history_position - k.history_first > history.changes.size())
        throw InputError(source, {}, "its history position is outside its kept changes");
    history.position = static_cast<std::size_t>(k.history_position - k.history_first);
    history.revision = k.edit_revision;
    auto edits = std::make_unique<EditModel>(*frames, std::move(history), edit_options(animation_count()));
    std::optional<PendingDetection> pending;
    if (!saved.detection.empty()) {
        PendingDetection p;
        p.parameters = api::parse_detection_parameters(json::parse(saved.detection), source);
        p.base_strokes = saved.paint_base.empty() ? std::vector<std::vector<PaintStroke>>(n)
                                                  : api::parse_paint_record(saved.paint_base, n, source);
        for (const storage::SavedStroke& s : saved.strokes)
            p.later_strokes.emplace_back(static_cast<std::size_t>(s.frame), api::parse_stroke_record(s.stroke, source));
        p.feature_names = api::parse_feature_names_record(saved.feature_names, source);
        pending = std::move(p);
    }
    api::FrameFacts facts;
    if (!saved.frames.empty()) facts = api::parse_frames_record(saved.frames, source);
    auto detector = std::make_unique<FeatureDetector>(*frames);
    std::scoped_lock lock(a.detect_mutex, a.edit_mutex);
    a.frame_info = std::move(facts.counts);
    a.bbox = facts.bbox;
    a.listing_checksum = facts.listing_checksum;
    a.detection_revision = k.detection_revision;
    a.next_paste = k.next_paste;
    a.next_stroke = saved.strokes.empty() ? 0 : saved.strokes.back().seq + 1;
    for (const Edit& e : edits->edits())
        if (const auto* paste = std::get_if<PasteEdit>(&e)) a.paste_clips[paste->id] = paste->clip.file;
    a.frames = std::move(frames);
    a.detector = std::move(detector);
    a.edits = std::move(edits);
    a.pending_detection = std::move(pending);
    a.ready = true;
}

std::shared_ptr<Animation> Services::reload_animation(const std::string& id)
{
    const std::optional<storage::SavedAnimation> saved = sessions_->load_animation(id);
    std::shared_ptr<Animation> fresh = saved ? restore_animation(*saved) : nullptr;
    std::shared_ptr<Animation> old;
    {
        std::lock_guard lock(animations_mutex_);
        if (const auto it = animations_.find(id); it != animations_.end()) old = it->second;
        if (fresh) animations_[id] = fresh;
        else animations_.erase(id);
    }
    if (old && old != fresh) {
        // Its event streams end; clients reconnect to the copy now in the registry.
        old->deleted = true;
        { std::lock_guard l(old->edit_mutex); }
        old->events_changed.notify_all();
    }
    rebalance_memory();
    return fresh;
}

void Services::sync_animation(const std::string& id)
{
    std::shared_ptr<Animation> a;
    {
        std::lock_guard lock(animations_mutex_);
        if (const auto it = animations_.find(id); it != animations_.end()) a = it->second;
    }
    std::uint64_t mine = 0;
    if (a) {
        std::lock_guard lock(a->edit_mutex);
        if (!a->ready) return;  // still loading here: nothing to compare yet
        mine = a->revision();
    }
    for (const auto& [stored_id, revision] : sessions_->revisions())
        if (stored_id == id) {
            if (!a || revision != mine) reload_animation(id);
            return;
        }
    if (a) reload_animation(id);  // deleted through another server
}

void Services::sync_animations()
{
    std::map<std::string, std::uint64_t> stored;
    for (const auto& [id, revision] : sessions_->revisions()) stored[id] = revision;
    std::map<std::string, std::shared_ptr<Animation>> mine;
    {
        std::lock_guard lock(animations_mutex_);
        mine = animations_;
    }
    for (const auto& [id, revision] : stored) {
        const auto it = mine.find(id);
        if (it == mine.end()) {
            reload_animation(id);
            continue;
        }
        bool behind = false;
        {
            std::lock_guard lock(it->second->edit_mutex);
            behind = it->second->ready && it->second->revision() != revision;
        }
        if (behind) reload_animation(id);
    }
    for (const auto& [id, a] : mine)
        if (!stored.count(id)) reload_animation(id);
}

// ---- jobs of earlier starts

std::shared_ptr<Job> Services::job_from_saved(const storage::SavedJob& saved)
{
    auto j = std::make_shared<Job>();
    j->id = saved.id;
    j->owner = saved.owner;
    j->kind = saved.kind;
    j->animation = saved.animation;
    j->error = saved.error;
    j->end_saved = true;
    if (!saved.result.empty()) j->result = json::parse(saved.result, nullptr, false);
    j->result_content_type = saved.result_type;
    j->result_file_name = saved.result_name;
    const JobState state = saved.state == "done"        ? JobState::done
                           : saved.state == "failed"    ? JobState::failed
                           : saved.state == "cancelled" ? JobState::cancelled
                                                        : JobState::running;  // another replica's
    j->state = state;
    j->progress = state == JobState::done ? 1.0 : 0.0;
    return j;
}

void Services::expire_results()
{
    // At most once a minute: a query per export or download would be waste.
    const std::int64_t now = unix_now();
    std::int64_t last = last_expiry_.load();
    if (now - last < 60 || !last_expiry_.compare_exchange_strong(last, now)) return;
    try {
        const std::int64_t week = 7 * 24 * 3600;
        sessions_->expire_results(now, now - std::max<std::int64_t>(week, config_.export_ttl.count()));
    } catch (const std::exception& e) {
        std::cerr << "expiring job results failed: " << e.what() << "\n";
    }
}

// ---- quotas

void Services::note_usage(const std::string& user, std::uint64_t bytes)
{
    std::lock_guard lock(usage_mutex_);
    usage_[user] = bytes;
}

void Services::forget_usage()
{
    std::lock_guard lock(usage_mutex_);
    usage_.clear();
}

std::uint64_t Services::stored_bytes(const std::string& user)
{
    {
        std::lock_guard lock(usage_mutex_);
        if (const auto it = usage_.find(user); it != usage_.end()) return it->second;
    }
    const std::uint64_t bytes = sessions_->usage(user);
    note_usage(user, bytes);
    return bytes;
}

void Services::check_quota(const std::string& user, std::uint64_t more)
{
    const std::uint64_t quota = config_.user_quota_bytes;
    if (quota == 0) return;
    const std::uint64_t held = stored_bytes(user);
    if (held + more > quota)
        throw QuotaError("user '" + user + "' stores " + std::to_string(held) + " bytes; " + std::to_string(more) +
                         " more would pass its quota of " + std::to_string(quota) +
                         " bytes (--user-quota): delete clips, animations or wait for export results to expire");
}

} // namespace stsculpt::server
