#include "service/services.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <set>
#include <sstream>

#include <zlib.h>

#include "api/clip_json.h"
#include "api/detection_json.h"
#include "api/draco_frame.h"
#include "api/paste_json.h"
#include "api/project_json.h"
#include "service/requests.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/features/edited_attributes.h"
#include "stsculpt/gl/egl_rasterizer.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/io/mesh_io.h"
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

std::vector<std::byte> read_and_remove(const fs::path& file)
{
    std::vector<std::byte> bytes = read_file_bytes(file);
    std::error_code ec;
    fs::remove(file, ec);
    return bytes;
}

/// The vertex counts the paint and pick bodies are checked against. \pre a is ready.
VertexCountOf vertex_count_of(const Animation& a)
{
    return [&a](std::size_t t) { return a.frames->frame(t)->mesh->vertex_count(); };
}

json history_entry_json(const HistoryEntry& e) { return {{"description", e.description}, {"revision", e.revision}}; }

json paste_json(const PasteEdit& e, const std::string& clip_id)
{
    json j = {{"id", e.id}, {"clip", clip_id}};
    j.update(api::paste_parameters_json(e.parameters));
    return j;
}

std::string format_label(FrameFormat f)
{
    switch (f) {
    case FrameFormat::draco: return "draco";
    case FrameFormat::ply: return "ply";
    case FrameFormat::obj: return "obj";
    }
    return "?";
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

// ------------------------------------------------------------------------------------------------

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
    return {{"id", id},
            {"kind", kind},
            {"state", std::string(job_state_name(state.load()))},
            {"progress", progress.load()},
            {"error", error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error)},
            {"result", result.is_null() ? nlohmann::json(nullptr) : result}};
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

std::vector<std::string> parse_attribute_list(const std::string& list)
{
    static const std::set<std::string> known{"curvature", "region", "feature"};
    std::vector<std::string> out;
    if (list.empty()) return out;
    std::stringstream in(list);
    std::string name;
    while (std::getline(in, name, ',')) {
        if (!known.count(name))
            bad("unknown attribute '" + name.substr(0, 64) + "' (expected curvature, region, feature)");
        if (std::find(out.begin(), out.end(), name) != out.end()) bad("attribute '" + name + "' is listed twice");
        out.push_back(name);
    }
    if (!list.empty() && list.back() == ',') bad("empty attribute name in '" + list.substr(0, 64) + "'");
    return out;
}

// ------------------------------------------------------------------------------------------------
// The LRU cache of encoded frames, keyed by ETag (which names animation, revision, frame, edited,
// attributes and format, so an entry never goes stale: a new revision is a new key).

struct Services::FrameCache {
    std::mutex mutex;
    std::size_t budget;
    std::size_t bytes = 0;
    std::list<EncodedFrame> order;  ///< most recent first
    std::unordered_map<std::string, std::list<EncodedFrame>::iterator> index;

    explicit FrameCache(std::size_t b) : budget(b) {}

    std::optional<EncodedFrame> get(const std::string& key)
    {
        std::lock_guard lock(mutex);
        const auto it = index.find(key);
        if (it == index.end()) return std::nullopt;
        order.splice(order.begin(), order, it->second);
        return *it->second;
    }
    void put(const EncodedFrame& frame)
    {
        std::lock_guard lock(mutex);
        if (index.count(frame.etag) || frame.body->size() > budget) return;
        order.push_front(frame);
        index[frame.etag] = order.begin();
        bytes += frame.body->size();
        while (bytes > budget && !order.empty()) {
            bytes -= order.back().body->size();
            index.erase(order.back().etag);
            order.pop_back();
        }
    }
};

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
    cache_ = std::make_unique<FrameCache>(config_.frame_cache_bytes);
    std::random_device rd;
    id_state_ = (std::uint64_t(rd()) << 32) ^ rd();

    store_ = config_.library_uri.empty() ? open_sqlite_library(config_.state_dir.string())
                                         : open_postgres_library(config_.library_uri, config_.state_dir.string());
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

    if (config_.demo) {
        std::string admin = "admin";
        if (!admin_token_.empty())
            if (auto u = store_->authenticate(admin_token_)) admin = u->name;
        SequenceListing listing = list_sequence(config_.demo_sequence.string());
        const std::size_t budget = config_.frame_memory_budget;
        load_animation(admin, "splash-flip-32 (demo)", "demo:splash-flip-32", [listing, budget](Job&) {
            return std::make_unique<FrameStore>(listing, FrameStoreOptions{.memory_budget_bytes = budget});
        });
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

// ---- jobs

std::shared_ptr<Job> Services::submit(const std::string& owner, const std::string& kind, std::function<void(Job&)> work)
{
    auto job = std::make_shared<Job>();
    job->id = new_id('j');
    job->owner = owner;
    job->kind = kind;
    {
        std::lock_guard lock(jobs_mutex_);
        // Forget the oldest finished jobs beyond a bound, so that a long-running server does not
        // accumulate results (export zips) forever.
        if (jobs_.size() > 1000) {
            for (auto it = jobs_.begin(); it != jobs_.end() && jobs_.size() > 500;)
                it = it->second->finished() ? jobs_.erase(it) : std::next(it);
        }
        jobs_[job->id] = job;
        queue_.emplace_back(job, std::move(work));
    }
    jobs_changed_.notify_one();
    return job;
}

void Services::worker_loop()
{
    for (;;) {
        std::shared_ptr<Job> job;
        std::function<void(Job&)> work;
        {
            std::unique_lock lock(jobs_mutex_);
            jobs_changed_.wait(lock, [&] { return shutting_down_ || !queue_.empty(); });
            if (queue_.empty()) return;  // shutting down and nothing left
            job = std::move(queue_.front().first);
            work = std::move(queue_.front().second);
            queue_.pop_front();
        }
        const auto finish = [&](JobState s) {
            {
                std::lock_guard l(job->mutex);
                job->state = s;
                if (s == JobState::done) job->progress = 1.0;
                ++job->version;
            }
            job->changed.notify_all();
        };
        if (job->cancel || shutting_down_) {
            finish(JobState::cancelled);
            continue;
        }
        {
            std::lock_guard l(job->mutex);
            job->state = JobState::running;
            ++job->version;
        }
        job->changed.notify_all();
        try {
            work(*job);
            finish(JobState::done);
        } catch (const CancelledError&) {
            finish(JobState::cancelled);
        } catch (const Error& e) {
            {
                std::lock_guard l(job->mutex);
                job->error = e.what();
                job->exception = std::current_exception();
            }
            finish(JobState::failed);
        } catch (const std::exception& e) {
            std::cerr << "job " << job->id << " (" << job->kind << ") failed: " << e.what() << "\n";
            {
                std::lock_guard l(job->mutex);
                job->error = "internal error";
                job->exception = std::current_exception();
            }
            finish(JobState::failed);
        }
    }
}

std::shared_ptr<Job> Services::job(const Principal& p, const std::string& id)
{
    std::lock_guard lock(jobs_mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) throw NotFoundError("no job '" + id.substr(0, 64) + "'");
    if (it->second->owner != p.name && !p.admin) throw ForbiddenError("job '" + id + "' belongs to another user");
    return it->second;
}

void Services::cancel_job(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Job> j = job(p, id);
    j->cancel = true;
    {
        std::lock_guard lock(j->mutex);
        ++j->version;
    }
    j->changed.notify_all();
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
                                                        const std::string& source)
{
    auto a = std::make_shared<Animation>();
    a->id = new_id('a');
    a->owner = owner;
    a->name = name;
    a->source = source;
    std::lock_guard lock(animations_mutex_);
    animations_[a->id] = a;
    return a;
}

json Services::load_animation(const std::string& owner, const std::string& name, const std::string& source,
                              std::function<std::unique_ptr<FrameStore>(Job&)> open)
{
    std::shared_ptr<Animation> a = register_animation(owner, name, source);
    const std::shared_ptr<Job> job = submit(owner, "load", [a, open = std::move(open), targets = config_.prepared_target_bytes](Job& j) {
        try {
            std::unique_ptr<FrameStore> store = open(j);
            const std::size_t n = store->frame_count();
            std::vector<api::FrameCounts> info(n);
            BoundingBox box;
            // Read every frame once: frame_info and the bbox need them, and a frame that does not
            // parse fails the load now rather than a frame request later.
            for (std::size_t t = 0; t < n; ++t) {
                if (j.cancel) throw CancelledError();
                const std::shared_ptr<const Frame> f = store->frame(t);
                info[t] = {f->mesh->vertex_count(), f->mesh->face_count()};
                box.add(f->mesh->bounding_box());
                j.report(double(t + 1) / double(n));
            }
            auto detector = std::make_unique<FeatureDetector>(*store);
            auto edits = std::make_unique<EditModel>(
                *store, EditModelOptions{.prepared_target_budget_bytes = targets});
            {
                std::scoped_lock lock(a->detect_mutex, a->edit_mutex);
                a->frame_info = std::move(info);
                a->bbox = box;
                a->frames = std::move(store);
                a->detector = std::move(detector);
                a->edits = std::move(edits);
                a->ready = true;
            }
            std::lock_guard l(j.mutex);
            j.result = {{"animation", a->id}, {"frames", n}};
        } catch (const std::exception& e) {
            std::lock_guard lock(a->edit_mutex);
            a->load_error = e.what();
            throw;
        }
    });
    return {{"id", a->id}, {"job", job->id}};
}

json Services::create_animation(const Principal& p, const json& body)
{
    AnimationRequest r = parse_animation_request(body);
    std::string& name = r.name;
    const std::size_t budget = config_.frame_memory_budget;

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
        if (name.empty()) name = listing.name;
        return load_animation(p.name, name, source, [listing, budget](Job&) {
            return std::make_unique<FrameStore>(listing, FrameStoreOptions{.memory_budget_bytes = budget});
        });
    }
    if (const PlaneOptions* plane = std::get_if<PlaneOptions>(&r.what)) {
        if (name.empty()) name = "plane";
        return load_animation(p.name, name, "procedural:plane", [o = *plane, budget](Job& j) {
            ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(0.5 * double(d) / double(n)); },
                              .cancel = &j.cancel};
            return std::make_unique<FrameStore>("plane", generate_plane(o, c), FrameStoreOptions{.memory_budget_bytes = budget});
        });
    }
    if (name.empty()) name = "ocean";
    return load_animation(p.name, name, "procedural:ocean", [o = std::get<OceanOptions>(r.what), budget](Job& j) {
        ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(0.5 * double(d) / double(n)); },
                          .cancel = &j.cancel};
        return std::make_unique<FrameStore>("ocean", generate_ocean(o, c), FrameStoreOptions{.memory_budget_bytes = budget});
    });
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
    if (need_ready && !a->ready) {
        std::lock_guard lock(a->edit_mutex);
        if (!a->load_error.empty()) throw ConflictError("animation '" + id + "' failed to load: " + a->load_error);
        throw ConflictError("animation '" + id + "' is still loading (see its job)");
    }
    return a;
}

json Services::list_animations(const Principal& p)
{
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
    {
        std::lock_guard lock(animations_mutex_);
        animations_.erase(id);
    }
    a->deleted = true;
    { std::lock_guard l(a->edit_mutex); }
    a->events_changed.notify_all();
}

// ---- frames

namespace {

std::string make_etag(const Animation& a, std::uint64_t revision, const FrameRequest& r)
{
    std::string attrs;
    for (const std::string& n : r.attributes) attrs += (attrs.empty() ? "" : "+") + n;
    if (attrs.empty()) attrs = "none";
    return "\"" + a.id + "-" + std::to_string(revision) + "-" + std::to_string(r.t) + "-" + (r.edited ? "1" : "0") +
           "-" + attrs + "-" + format_label(r.format) + "\"";
}

void check_frame_request(const Animation& a, const FrameRequest& r)
{
    const std::size_t n = a.frames->frame_count();
    if (r.t >= n)
        bad("frame " + std::to_string(r.t) + " is out of range: the animation has " + std::to_string(n) +
            " frames (0-based)");
    if (r.format == FrameFormat::obj && !r.attributes.empty())
        bad("OBJ cannot carry per-vertex attributes: ask for application/ply or Draco");
}

} // namespace

std::string Services::frame_etag(const Principal& p, const std::string& id, const FrameRequest& r)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    check_frame_request(*a, r);
    std::lock_guard lock(a->edit_mutex);
    return make_etag(*a, a->revision(), r);
}

namespace {

/// The requested attributes, in request order, as float arrays of one frame's vertices.
std::vector<VertexAttribute> attribute_arrays(const std::vector<std::string>& names, std::span<const float> curvature,
                                              std::span<const std::uint8_t> region, std::span<const std::int32_t> feature)
{
    std::vector<VertexAttribute> attributes;
    for (const std::string& name : names) {
        VertexAttribute v{name, 1, {}};
        if (name == "curvature") {
            v.values.assign(curvature.begin(), curvature.end());
        } else if (name == "region") {
            v.values.resize(region.size());
            for (std::size_t i = 0; i < region.size(); ++i) v.values[i] = region[i] ? 1.0f : 0.0f;
        } else {
            // The index into GET .../features, or -1: ids are 31-bit hashes that a float cannot
            // hold exactly, indices are small integers it holds exactly.
            v.values.resize(feature.size());
            for (std::size_t i = 0; i < feature.size(); ++i) v.values[i] = static_cast<float>(feature[i]);
        }
        attributes.push_back(std::move(v));
    }
    return attributes;
}

bool asks_for(const FrameRequest& r, const char* name)
{
    return std::find(r.attributes.begin(), r.attributes.end(), name) != r.attributes.end();
}

} // namespace

EncodedFrame Services::read_frame(const Principal& p, const std::string& id, const FrameRequest& r)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    check_frame_request(*a, r);
    std::shared_ptr<const TriangleMesh> mesh;
    std::vector<VertexAttribute> attributes;
    // An edited frame whose geometry differs from its input frame's: what its own attributes are
    // computed from, copied under the locks and used after them.
    std::shared_ptr<const TriangleMesh> changed_input;
    std::vector<std::int32_t> input_features;
    std::vector<PaintStroke> input_strokes;
    EditedAttributeOptions edited_options;
    EncodedFrame out;
    {
        // Revision, geometry and attributes are taken under the same locks, so the ETag always
        // names the bytes it comes with.
        std::unique_lock<std::mutex> detect_lock;
        if (!r.attributes.empty()) detect_lock = std::unique_lock(a->detect_mutex);
        std::lock_guard lock(a->edit_mutex);
        out.revision = a->revision();
        out.etag = make_etag(*a, out.revision, r);
        if (auto hit = cache_->get(out.etag)) return *hit;
        mesh = r.edited ? a->edits->frame(r.t) : a->frames->frame(r.t)->mesh;
        if (!r.attributes.empty()) {
            const FeatureDetector& detector = *a->detector;
            if (!detector.has_result())
                throw ConflictError("attributes need a detection: PUT /api/v1/animations/" + a->id + "/detection first");
            const std::shared_ptr<const TriangleMesh> input = a->frames->frame(r.t)->mesh;
            const bool want_feature = asks_for(r, "feature");
            if (mesh == input || same_geometry(*mesh, *input)) {
                // No edit changed this frame: the detection's own arrays, as they are.
                attributes = attribute_arrays(r.attributes, detector.diffused_curvature(r.t), detector.region(r.t),
                                              want_feature ? detector.feature_labels(r.t) : std::vector<std::int32_t>{});
            } else {
                changed_input = input;
                if (want_feature) input_features = detector.feature_labels(r.t);
                const std::span<const PaintStroke> strokes = detector.paint_strokes(r.t);
                input_strokes.assign(strokes.begin(), strokes.end());
                edited_options = {.detection = detector.parameters(),
                                  .characteristic_length = detector.characteristic_length(),
                                  .with_curvature = asks_for(r, "curvature"),
                                  .with_region = asks_for(r, "region"),
                                  .with_feature = want_feature};
            }
        }
    }
    if (changed_input) {
        // Computed outside the locks (tens of milliseconds per 50k-vertex frame), then cached with
        // the encoded frame under the ETag of the revision the inputs were copied at.
        const EditedAttributes e = edited_frame_attributes(*mesh, *changed_input, input_features, input_strokes, edited_options);
        attributes = attribute_arrays(r.attributes, e.curvature, e.region, e.feature);
    }
    // Encoding runs outside the locks: the mesh is an immutable snapshot.
    std::string body;
    switch (r.format) {
    case FrameFormat::draco: {
        std::vector<const VertexAttribute*> ptrs;
        for (const VertexAttribute& v : attributes) ptrs.push_back(&v);
        api::DracoOptions options{config_.draco_position_bits, config_.draco_attribute_bits, config_.draco_level};
        // Feature indices must arrive exact: quantising generic attributes would round them.
        for (const VertexAttribute& v : attributes)
            if (v.name == "feature") options.attribute_bits = 0;
        api::DracoFrame d = api::encode_draco_frame(*mesh, ptrs, options);
        body.assign(reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
        out.content_type = "application/vnd.google.draco";
        out.attributes_header = d.attributes_header;
        break;
    }
    case FrameFormat::ply: {
        TriangleMesh m = *mesh;
        for (VertexAttribute& v : attributes) {
            out.attributes_header += (out.attributes_header.empty() ? "" : ",") + v.name + ":1:float32";
            m.set_attribute(std::move(v));
        }
        const std::vector<std::byte> b = encode_mesh(m, MeshFormat::ply);
        body.assign(reinterpret_cast<const char*>(b.data()), b.size());
        out.content_type = "application/ply";
        break;
    }
    case FrameFormat::obj: {
        const std::vector<std::byte> b = encode_mesh(*mesh, MeshFormat::obj);
        body.assign(reinterpret_cast<const char*>(b.data()), b.size());
        out.content_type = "model/obj";
        break;
    }
    }
    out.body = std::make_shared<const std::string>(std::move(body));
    cache_->put(out);
    return out;
}

// ---- detection

void Services::announce(Animation& a, std::vector<std::size_t> frames, const std::string& description)
{
    a.events.push_back({{"revision", a.revision()}, {"frames", std::move(frames)}, {"description", description}});
    a.events_changed.notify_all();
}

json Services::put_detection(const Principal& p, const std::string& id, const json& body, std::chrono::milliseconds wait)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const DetectionParameters params = api::parse_detection_parameters(body, "detection parameters");
    validate(params);
    const std::shared_ptr<Job> job = submit(p.name, "detect", [this, a, params](Job& j) {
        std::lock_guard dl(a->detect_mutex);
        ProgressControl c{.on_progress = [&j](std::size_t d, std::size_t n) { j.report(double(d) / double(n)); },
                          .cancel = &j.cancel};
        a->detector->detect(params, c);
        const std::size_t n = a->detector->features().size();
        std::lock_guard el(a->edit_mutex);
        ++a->detection_revision;
        std::vector<std::size_t> all(a->frames->frame_count());
        for (std::size_t t = 0; t < all.size(); ++t) all[t] = t;
        announce(*a, std::move(all), "detection");
        std::lock_guard jl(j.mutex);
        j.result = {{"features", n},
                    {"aggregation", to_string(a->detector->parameters().aggregation.method)},
                    {"revision", a->revision()},
                    {"color_range", api::color_range_json(a->detector->color_range())}};
    });
    std::unique_lock lock(job->mutex);
    job->changed.wait_for(lock, wait, [&] { return job->finished() || shutting_down_; });
    if (job->state == JobState::done) return job->result;
    if (job->state == JobState::failed && job->exception) std::rethrow_exception(job->exception);
    return {{"job", job->id}};
}

json Services::get_detection(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->detect_mutex);
    return api::detection_in_force_json(*a->detector);
}

json Services::paint(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const auto [t, stroke] = parse_paint_request(body, a->frames->frame_count(), vertex_count_of(*a));
    std::lock_guard dl(a->detect_mutex);
    if (!a->detector->has_result()) throw ConflictError("paint needs a detection: PUT .../detection first");
    a->detector->paint(t, stroke);
    std::lock_guard el(a->edit_mutex);
    ++a->detection_revision;
    std::vector<std::size_t> frames;
    for (std::size_t f = t == 0 ? 0 : t - 1; f <= std::min(t + 1, a->frames->frame_count() - 1); ++f) frames.push_back(f);
    announce(*a, frames, "paint frame " + std::to_string(t));
    return {{"features", a->detector->features().size()}, {"revision", a->revision()}};
}

json Services::features(const Principal& p, const std::string& id, const api::FeatureListOptions& options)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->detect_mutex);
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
    if (!a->detector->has_result()) throw ConflictError("naming a feature needs a detection: PUT .../detection first");
    a->detector->set_feature_name(feature, std::move(name));  // NotFoundError for an unknown id
    std::lock_guard el(a->edit_mutex);
    ++a->detection_revision;
    announce(*a, {}, "name feature " + std::to_string(feature));
    return api::feature_json(*a->detector, *a->detector->find_feature(feature));
}

json Services::pick(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const PickRequest q = parse_pick_request(body, a->frames->frame_count(), vertex_count_of(*a));
    std::lock_guard lock(a->detect_mutex);
    if (!a->detector->has_result()) throw ConflictError("pick needs a detection: PUT .../detection first");
    const PickResult r = q.vertex ? a->detector->pick_vertex(q.frame, *q.vertex)
                                  : a->detector->pick_ray(q.frame, q.origin, q.direction);
    return api::pick_json(r, *a->detector, q.include_boundary);
}

// ---- clips

std::shared_ptr<StoredClip> Services::store_clip(const std::string& owner, Clip clip, std::vector<std::byte> file)
{
    auto c = std::make_shared<StoredClip>();
    c->id = new_id('c');
    c->owner = owner;
    c->checksum = static_cast<std::uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(file.data()), static_cast<uInt>(file.size())));
    c->file = std::move(file);
    c->clip = std::make_shared<const Clip>(std::move(clip));
    std::lock_guard lock(clips_mutex_);
    clips_[c->id] = c;
    return c;
}

std::shared_ptr<const StoredClip> Services::clip(const Principal& p, const std::string& id)
{
    std::lock_guard lock(clips_mutex_);
    const auto it = clips_.find(id);
    if (it == clips_.end()) throw NotFoundError("no clip '" + id.substr(0, 64) + "'");
    if (it->second->owner != p.name && !p.admin) throw ForbiddenError("clip '" + id + "' belongs to another user");
    return it->second;
}

json Services::create_clip(const Principal& p, const json& body)
{
    const ClipRequest r = parse_clip_request(body);
    const std::string& anim = r.animation;
    const std::vector<std::uint32_t>& ids = r.features;
    const std::shared_ptr<Animation> a = animation(p, anim);

    std::lock_guard dl(a->detect_mutex);
    if (!a->detector->has_result()) throw ConflictError("copy needs a detection: PUT .../detection first");
    for (std::uint32_t id : ids)
        if (!a->detector->find_feature(id)) throw NotFoundError("no feature " + std::to_string(id) + " in animation '" + anim + "'");
    Clip clip = copy_features(*a->detector, *a->frames, ids, rasterizer(), {.mode = r.representation});
    clip.name = r.name;
    clip.source_animation = a->name;
    std::vector<std::byte> file = encode_clip(clip);
    std::optional<std::uint64_t> revision;
    if (r.cut) {
        CutEdit cut;
        std::string label = "cut feature";
        for (std::uint32_t id : ids) label += " " + std::to_string(id);
        for (CutPart& part : cut_parts(*a->detector, *a->frames, ids)) cut.parts.push_back({part.frame, part.closed, std::move(part.vertices)});
        cut.label = label;
        std::lock_guard el(a->edit_mutex);
        cut.id = "cut" + std::to_string(a->next_paste++);
        a->edits->add(std::move(cut), label);
        announce(*a, a->edits->last_changed_frames(), label);
        revision = a->revision();
    }
    const std::shared_ptr<StoredClip> stored = store_clip(p.name, std::move(clip), std::move(file));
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

// ---- pastes and history

json Services::add_paste(const Principal& p, const std::string& id, const json& body)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    const auto c = clip(p, *parse_paste_clip(body, true));
    PasteParameters defaults;
    defaults.position = c->clip->base;
    defaults.start_frame = static_cast<float>(c->clip->start());
    const PasteParameters params = parse_paste_fields(body, defaults);
    std::lock_guard lock(a->edit_mutex);
    const std::string pid = "p" + std::to_string(a->next_paste);
    const std::string description = "paste " + c->clip->name + " (" + c->id + ") at frame " + std::to_string(params.start_frame);
    a->edits->add(PasteEdit{ClipReference{c->clip, c->id, c->checksum}, params, pid}, description);
    ++a->next_paste;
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
    std::lock_guard lock(a->edit_mutex);
    const auto index = find_paste(*a->edits, pid);
    if (!index) throw NotFoundError("no paste '" + pid.substr(0, 64) + "' in animation '" + id + "'");
    PasteEdit edit = std::get<PasteEdit>(a->edits->edits()[*index]);
    edit.parameters = parse_paste_fields(body, edit.parameters);
    if (new_clip) edit.clip = ClipReference{new_clip->clip, new_clip->id, new_clip->checksum};
    const std::string description = "edit paste " + pid;
    a->edits->replace(*index, std::move(edit), description);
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
    a->edits->remove(*index, description);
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
    a->edits->undo();
    announce(*a, a->edits->last_changed_frames(), "undo");
    return {{"revision", a->revision()}, {"frames", a->edits->last_changed_frames()}};
}

json Services::redo(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    std::lock_guard lock(a->edit_mutex);
    if (!a->edits->can_redo()) throw ConflictError("nothing to redo");
    a->edits->redo();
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
        detection = a->detector->parameters();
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
    return a.events.size();
}

std::vector<json> Services::wait_events(Animation& a, std::size_t& after, std::chrono::milliseconds timeout)
{
    std::unique_lock lock(a.edit_mutex);
    a.events_changed.wait_for(lock, timeout, [&] { return a.events.size() > after || shutting_down_ || a.deleted; });
    std::vector<json> out(a.events.begin() + static_cast<std::ptrdiff_t>(std::min(after, a.events.size())), a.events.end());
    after = a.events.size();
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
    const std::shared_ptr<Job> job = submit(p.name, "export", [a, format, first, last, edited](Job& j) {
        std::vector<std::pair<std::string, std::vector<std::byte>>> files;
        for (std::size_t t = first; t <= last; ++t) {
            if (j.cancel) throw CancelledError();
            std::shared_ptr<const TriangleMesh> mesh;
            {
                // Evaluate under the lock (the model is not thread-safe), encode outside it.
                std::lock_guard lock(a->edit_mutex);
                mesh = edited ? a->edits->frame(t) : a->frames->frame(t)->mesh;
            }
            files.emplace_back(export_file_name(t, format), encode_mesh(*mesh, format));
            j.report(double(t - first + 1) / double(last - first + 2));
        }
        std::vector<std::byte> zip = make_stored_zip(files);
        std::lock_guard lock(j.mutex);
        j.result = {{"frames", last - first + 1}, {"bytes", zip.size()}, {"url", "/api/v1/jobs/" + j.id + "/result"}};
        j.result_bytes = std::move(zip);
        j.result_content_type = "application/zip";
        j.result_file_name = a->name + "-export.zip";
    });
    return {{"job", job->id}};
}

// ---- library

json Services::library_add(const Principal& p, const json& body)
{
    const LibraryAddRequest r = parse_library_add_request(body);
    const auto c = clip(p, r.clip);
    const fs::path tmp = config_.state_dir / "tmp" / (new_id('t') + ".png");
    write_clip_thumbnail_png(tmp, *c->clip, 256);
    const std::vector<std::byte> png = read_and_remove(tmp);
    return library_item_json(store_->add_item(p.name, r.name.value_or(c->clip->name), r.tags, r.visibility, c->file, png));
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
