#include "service/services.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>

#include <zlib.h>

#include "api/clip_json.h"
#include "api/detection_json.h"
#include "api/paste_json.h"
#include "api/project_json.h"
#include "api/session_json.h"
#include "service/allocator_trimmer.h"
#include "service/frame_cache.h"
#include "service/memory_budget.h"
#include "service/requests.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/procedural/procedural.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/feature_file.h"
#include "stsculpt/sequence/sequence.h"
#include "storage/clip_files.h"

namespace stsculpt::server {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------------------------------------

namespace {

[[noreturn]] void bad(const std::string& message) { throw UsageError(message); }

/// a is within root (both canonical or weakly canonical), component by component.
bool within(const fs::path& a, const fs::path& root)
{
    auto ai = a.begin();
    for (auto ri = root.begin(); ri != root.end(); ++ri, ++ai) {
        if (ri->empty()) continue;  // trailing separator
        if (ai == a.end() || *ai != *ri) return false;
    }
    return true;
}

} // namespace

// ------------------------------------------------------------------------------------------------

std::int64_t unix_now()
{
    return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string_view job_state_name(JobState state)
{
    switch (state) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::done: return "done";
    case JobState::failed: return "failed";
    case JobState::cancelled: return "cancelled";
    }
    return "?";
}

json Job::json() const
{
    std::lock_guard lock(mutex);
    nlohmann::json j{{"id", id},
                     {"kind", kind},
                     {"state", std::string(job_state_name(state.load()))},
                     {"progress", progress.load()},
                     {"error", error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error)},
                     {"result", result.is_null() ? nlohmann::json(nullptr) : result}};
    if (!ready_frames.empty()) j["ready_frames"] = ready_frames;
    return j;
}

void Job::report(double fraction)
{
    {
        std::lock_guard lock(mutex);
        progress = std::clamp(fraction, 0.0, 1.0);
        ++version;
    }
    changed.notify_all();
}

// ------------------------------------------------------------------------------------------------

Services::Services(ServerConfig config) : config_(std::move(config))
{
    if (config_.data_root.empty()) bad("--data-root is required");
    if (config_.state_dir.empty()) bad("--state-dir is required");
    std::error_code ec;
    if (!fs::is_directory(config_.data_root, ec)) bad("--data-root " + config_.data_root.string() + " is not a folder");
    data_root_ = fs::canonical(config_.data_root);
    fs::create_directories(config_.state_dir, ec);
    if (!fs::is_directory(config_.state_dir)) bad("--state-dir " + config_.state_dir.string() + " cannot be created");
    fs::create_directories(config_.state_dir / "tmp", ec);
    if (config_.job_threads == 0) config_.job_threads = 1;
    cache_ = std::make_unique<FrameCache>(memory_shares(config_, 1).encoded_frames);
    if (config_.memory_budget != 0) trimmer_ = std::make_unique<AllocatorTrimmer>(config_.memory_budget);
    std::random_device rd;
    id_state_ = (std::uint64_t(rd()) << 32) ^ rd();

    database_ = config_.library_uri.empty()
                    ? storage::open_sqlite_database(config_.state_dir, config_.edit_sync)
                    : storage::open_postgres_database(config_.library_uri, config_.state_dir, config_.edit_sync);
    store_ = storage::open_library_store(database_);
    sessions_ = std::make_unique<storage::SessionStore>(database_);
    // Scratch files (thumbnails, stamps) of a process that was killed; with SQLite this process owns
    // the state directory (the store locks it), with PostgreSQL replicas may share it.
    storage::remove_old_files(config_.state_dir / "tmp", "",
                              config_.library_uri.empty() ? std::chrono::seconds(0) : storage::stale_temporaries_after);
    const std::optional<std::string> created = store_->ensure_admin(config_.admin_token);
    if (!config_.admin_token.empty()) {
        admin_token_ = config_.admin_token;
    } else if (created) {
        admin_token_ = *created;
        admin_token_generated_ = true;
    }

    for (unsigned i = 0; i < config_.job_threads; ++i) workers_.emplace_back([this] { worker_loop(); });
    restore_sessions();

    if (config_.demo) {
        std::string admin = "admin";
        if (!admin_token_.empty())
            if (auto u = store_->authenticate(admin_token_)) admin = u->name;
        bool restored = false;
        {
            std::lock_guard lock(animations_mutex_);
            for (const auto& [id, a] : animations_) restored = restored || (a->owner == admin && a->source == demo_source);
        }
        // The demo an earlier start loaded is back with its edits; a second copy would only confuse.
        if (!restored) {
            const json origin = {{"demo", "splash-flip-32"}};
            std::string name;
            FrameOpener open = frame_opener(origin, &name, nullptr);
            load_animation(register_animation(admin, "splash-flip-32 (demo)", demo_source, origin.dump()), std::move(open));
        }
    }
}

Services::~Services()
{
    shutdown();
    {
        std::lock_guard lock(jobs_mutex_);
        for (auto& [id, job] : jobs_) job->cancel = true;
    }
    jobs_changed_.notify_all();
    for (std::thread& t : workers_) t.join();
}

void Services::shutdown()
{
    shutting_down_ = true;
    jobs_changed_.notify_all();
    std::lock_guard lock(animations_mutex_);
    for (auto& [id, a] : animations_) {
        { std::lock_guard l(a->edit_mutex); }
        a->events_changed.notify_all();
    }
    std::lock_guard jl(jobs_mutex_);
    for (auto& [id, job] : jobs_) {
        { std::lock_guard l(job->mutex); ++job->version; }
        job->changed.notify_all();
    }
}

std::string Services::new_id(char prefix)
{
    std::lock_guard lock(id_mutex_);
    // splitmix64: ids are unguessable enough for a localhost tool and never repeat in a process.
    std::uint64_t z = (id_state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    char buf[20];
    std::snprintf(buf, sizeof buf, "%c%012llx", prefix, static_cast<unsigned long long>(z & 0xffffffffffffULL));
    return buf;
}

Rasterizer& Services::rasterizer()
{
    std::lock_guard lock(rasterizer_mutex_);
    if (!rasterizer_) {
        std::string chosen;
        rasterizer_ = default_rasterizer(&chosen);
        std::cerr << "stamps: " << chosen << "\n";
    }
    return *rasterizer_;
}

// ---- users

Principal Services::authenticate(const std::string& token)
{
    if (token.empty()) throw AuthError("missing token: send 'Authorization: Bearer <token>' (or ?token=)");
    if (token.size() > 256) throw AuthError("invalid token");
    const std::optional<User> u = store_->authenticate(token);
    if (!u) throw AuthError("invalid token");
    return {u->name, u->admin};
}

json Services::create_user(const Principal& p, const json& body)
{
    if (!p.admin) throw ForbiddenError("only the admin creates users");
    const std::string name = parse_user_request(body).name;
    const std::string token = store_->create_user(name);
    return {{"name", name}, {"token", token}};
}

// ---- animations

std::shared_ptr<Animation> Services::register_animation(const std::string& owner, const std::string& name,
                                                        const std::string& source, const std::string& origin)
{
    auto a = std::make_shared<Animation>();
    a->id = new_id('a');
    a->owner = owner;
    a->name = name;
    a->source = source;
    a->origin = origin;
    a->created_unix = unix_now();
    // Saved before the 202 that names it: a restart loads it again.
    note_usage(owner, sessions_->add_animation({.id = a->id,
                                                .owner = owner,
                                                .name = name,
                                                .source = source,
                                                .origin = origin,
                                                .created_unix = a->created_unix}));
    std::lock_guard lock(animations_mutex_);
    animations_[a->id] = a;
    return a;
}

json Services::load_animation(std::shared_ptr<Animation> a, FrameOpener open)
{
    const std::string owner = a->owner;
    const std::string id = a->id;
    const std::shared_ptr<Job> job = submit(owner, "load", [this, a, open = std::move(open)](Job& j) {
        try {
            std::unique_ptr<FrameStore> store = open(j);
            const std::size_t n = store->frame_count();
            api::FrameFacts facts;
            facts.counts.resize(n);
            facts.listing_checksum = api::listing_checksum(store->listing());
            // Read every frame once: frame_info and the bbox need them, and a frame that does not
            // parse fails the load now rather than a frame request later.
            for (std::size_t t = 0; t < n; ++t) {
                if (j.cancel) throw CancelledError();
                const std::shared_ptr<const Frame> f = store->frame(t);
                facts.counts[t] = {f->mesh->vertex_count(), f->mesh->face_count()};
                facts.bbox.add(f->mesh->bounding_box());
                j.report(double(t + 1) / double(n));
            }
            auto detector = std::make_unique<FeatureDetector>(*store);
            auto edits = std::make_unique<EditModel>(*store, edit_options(animation_count()));
            const json result = {{"animation", a->id}, {"frames", n}};
            // Saved with the job's end, so that the two never disagree after a crash.
            sessions_->finish_load(a->id, "ready", "", api::frames_record(facts),
                                   storage::SavedJobEnd{.id = j.id, .state = "done", .result = result.dump()});
            {
                std::scoped_lock lock(a->detect_mutex, a->edit_mutex);
                a->frame_info = std::move(facts.counts);
                a->bbox = facts.bbox;
                a->listing_checksum = facts.listing_checksum;
                a->frames = std::move(store);
                a->detector = std::move(detector);
                a->edits = std::move(edits);
                a->ready = true;
            }
            rebalance_memory();
            std::lock_guard l(j.mutex);
            j.result = result;
            j.end_saved = true;
        } catch (const std::exception& e) {
            {
                std::lock_guard lock(a->edit_mutex);
                a->load_error = e.what();
            }
            // A load cut off by a stopping server stays "loading" in the store: the next start loads it again.
            if (!shutting_down_) {
                try {
                    sessions_->finish_load(a->id, "failed", e.what(), "", std::nullopt);
                } catch (const NotFoundError&) {
                    // Deleted while it loaded: nothing left to say it failed.
                } catch (const std::exception& f) {
                    std::cerr << "animation " << a->id << ": its failed load could not be saved: " << f.what() << "\n";
                }
            }
            throw;
        }
    }, id);
    return {{"id", id}, {"job", job->id}};
}

Services::FrameOpener Services::frame_opener(const json& origin, std::string* name, SequenceListing* listed)
{
    // The share with this animation counted; a later rebalance_memory() corrects it.
    const std::size_t budget = memory_shares(config_, animation_count() + 1).input_frames;
    if (origin.contains("demo")) {
        SequenceListing listing = list_sequence(config_.demo_sequence.string());
        if (listed) *listed = listing;
        return [listing, budget](Job&) {
            return std::make_unique<FrameStore>(listing, FrameStoreOptions{.memory_budget_bytes = budget});
        };
    }
    AnimationRequest r = parse_animation_request(origin);
    if (const std::string* given = std::get_if<std::string>(&r.what)) {
        const std::string& source = *given;
        const fs::path rel(source);
        if (rel.is_absolute()) throw ForbiddenError("source '" + source + "' must be relative to the data root");
        // weakly_canonical resolves every existing component, symlinks included, so a link that
        // points out of the data root is caught here; frame files are checked one by one below.
        const fs::path full = fs::weakly_canonical(data_root_ / rel);
        if (!within(full, data_root_)) throw ForbiddenError("source '" + source + "' is outside the data root");
        const bool pattern = source.find('%') != std::string::npos;
        std::error_code ec;
        if (!pattern && !fs::is_directory(full, ec)) bad("source '" + source + "' is not a folder under the data root");
        if (pattern && !fs::is_directory(full.parent_path(), ec))
            bad("source '" + source + "': folder '" + rel.parent_path().string() + "' does not exist under the data root");
        SequenceListing listing;
        try {
            listing = list_sequence(full.string(), config_.source_limits);
        } catch (const SequenceLimitError& e) {
            const bool frames = e.limit() == SequenceLimitError::Limit::frames;
            bad("source '" + source + "' has " + e.problem() + ", over the server's limit (" +
                (frames ? "--max-frames " : "--max-source-bytes ") + std::to_string(e.bound()) + ")");
        } catch (const IoError& e) {
            bad("source '" + source + "' cannot be read");
        } catch (const InputError& e) {
            bad("source '" + source + "': " + e.problem());
        }
        for (const SequenceFrameFile& f : listing.frames) {
            const fs::path c = fs::weakly_canonical(f.path, ec);
            if (ec || !within(c, data_root_))
                throw ForbiddenError("frame " + f.path.filename().string() + " of '" + source +
                                     "' resolves outside the data root");
        }
        if (name) *name = listing.name;
        if (listed) *listed = listing;
        return [listing, budget](Job&) {
            return std::make_unique<FrameStore>(listing, FrameStoreOptions{.memory_budget_bytes = budget});
        };
    }
    if (const PlaneOptions* plane = std::get_if<PlaneOptions>(&r.what)) {
        if (name) *name = "plane";
        return [o = *plane, budget](Job& j) {
            ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(0.5 * double(d) / double(n)); },
                              .cancel = &j.cancel};
            return std::make_unique<FrameStore>("plane", generate_plane(o, c), FrameStoreOptions{.memory_budget_bytes = budget});
        };
    }
    if (name) *name = "ocean";
    return [o = std::get<OceanOptions>(r.what), budget](Job& j) {
        ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(0.5 * double(d) / double(n)); },
                          .cancel = &j.cancel};
        return std::make_unique<FrameStore>("ocean", generate_ocean(o, c), FrameStoreOptions{.memory_budget_bytes = budget});
    };
}

json Services::create_animation(const Principal& p, const json& body)
{
    const AnimationRequest r = parse_animation_request(body);
    // What makes the frames again at a restart: the request without its name.
    json origin = body;
    origin.erase("name");
    std::string name = r.name;
    std::string default_name;
    FrameOpener open = frame_opener(origin, &default_name, nullptr);
    if (name.empty()) name = default_name;
    const std::string source = std::holds_alternative<std::string>(r.what) ? std::get<std::string>(r.what)
                               : std::holds_alternative<PlaneOptions>(r.what) ? "procedural:plane"
                                                                              : "procedural:ocean";
    check_quota(p.name, origin.dump().size());
    return load_animation(register_animation(p.name, name, source, origin.dump()), std::move(open));
}

std::shared_ptr<Animation> Services::animation(const Principal& p, const std::string& id, bool need_ready)
{
    std::shared_ptr<Animation> a;
    {
        std::lock_guard lock(animations_mutex_);
        const auto it = animations_.find(id);
        if (it == animations_.end()) throw NotFoundError("no animation '" + id.substr(0, 64) + "'");
        a = it->second;
    }
    if (a->owner != p.name && !p.admin) throw ForbiddenError("animation '" + id + "' belongs to another user");
    if (a->needs_reload && unix_now() >= a->reload_after_unix) {
        a = reload_animation(id);
        if (!a) throw NotFoundError("no animation '" + id.substr(0, 64) + "'");
    }
    if (need_ready && !a->ready) {
        std::lock_guard lock(a->edit_mutex);
        if (!a->load_error.empty()) throw ConflictError("animation '" + id + "' failed to load: " + a->load_error);
        throw ConflictError("animation '" + id + "' is still loading (see its job)");
    }
    return a;
}

json Services::list_animations(const Principal& p)
{
    if (database_->shared) sync_animations();
    std::vector<std::shared_ptr<Animation>> all;
    {
        std::lock_guard lock(animations_mutex_);
        for (auto& [id, a] : animations_)
            if (a->owner == p.name || p.admin) all.push_back(a);
    }
    json out = json::array();
    for (const auto& a : all) {
        json j{{"id", a->id}, {"name", a->name}, {"owner", a->owner}, {"source", a->source}};
        std::lock_guard lock(a->edit_mutex);
        if (a->ready) {
            j["frames"] = a->frames->frame_count();
            j["revision"] = a->revision();
            j["state"] = "ready";
        } else {
            j["frames"] = nullptr;
            j["revision"] = 0;
            j["state"] = a->load_error.empty() ? "loading" : "failed";
        }
        out.push_back(std::move(j));
    }
    return out;
}

json Services::get_animation(const Principal& p, const std::string& id)
{
    // Opening an animation is when a replica picks up what another one changed.
    if (database_->shared) sync_animation(id);
    const std::shared_ptr<Animation> a = animation(p, id, false);
    std::lock_guard lock(a->edit_mutex);
    if (!a->ready)
        return {{"id", a->id},
                {"name", a->name},
                {"owner", a->owner},
                {"source", a->source},
                {"state", a->load_error.empty() ? "loading" : "failed"},
                {"error", a->load_error.empty() ? json(nullptr) : json(a->load_error)}};
    json j = api::animation_json(a->id, a->frames->listing(), a->revision(), a->bbox, a->frame_info);
    j["name"] = a->name;
    j["source"] = a->source;  // as given, not the server's absolute path
    j["owner"] = a->owner;
    j["state"] = "ready";
    return j;
}

void Services::delete_animation(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id, false);
    sessions_->delete_animation(id);
    forget_usage();
    {
        std::lock_guard lock(animations_mutex_);
        animations_.erase(id);
    }
    a->deleted = true;
    { std::lock_guard l(a->edit_mutex); }
    a->events_changed.notify_all();
    rebalance_memory();
}

} // namespace stsculpt::server
