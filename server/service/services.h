#pragma once
/// \file services.h
/// \brief The server's application state, without HTTP: configuration, the loaded animations
///        (frames, detection, edits), clips, jobs and the library. Handlers (server/http) only
///        parse, call these and encode.
///
/// Errors: the core's error model (error.h) plus the server's (storage/server_errors.h); the HTTP
/// layer maps them in one place (http/transport.h).
///
/// Durability: every change a 2xx answers is in the session store (storage/session_store.h)
/// before the answer, and a start restores what is there (session_saving.cpp): animations, edit
/// stacks and clips at once, detection results when first needed. A change is made in memory,
/// then written; when the write fails the animation is reloaded from the database before the
/// error is answered, so memory never holds what the database lacks.
///
/// Locking: the registries (animations, clips, jobs) have their own mutexes. Each Animation has
/// two: `detect_mutex` serialises the FeatureDetector (not thread-safe; held for a whole
/// detection, copy or pick) and `edit_mutex` the EditModel, the revision counters and the event
/// list (held briefly: a frame evaluation, an edit). Lock order: detect_mutex before edit_mutex.
/// Input frames come from the FrameStore, which is thread-safe. A request that fails validation
/// throws before any state is touched, so a malformed request never changes a revision.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/animation_json.h"
#include "api/detection_json.h"
#include "storage/database.h"
#include "storage/library_store.h"
#include "storage/server_errors.h"
#include "storage/session_store.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/rasterizer.h"
#include "stsculpt/sequence/frame_store.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::server {

class AllocatorTrimmer;

struct ServerConfig {
    std::string host = "127.0.0.1";
    int port = 8080;
    std::filesystem::path data_root;  ///< the only folder animations are read from
    std::filesystem::path state_dir;  ///< library database and stored clips
    std::string admin_token;  ///< from --admin-token or STSCULPT_ADMIN_TOKEN; empty: generated
    std::string library_uri;  ///< empty: SQLite in state_dir; else postgresql://...
    bool demo = false;  ///< load the bundled sample animation at start
    std::filesystem::path demo_sequence;  ///< the bundled sample (deploy/demo/splash-flip-32)
    std::filesystem::path web_root;  ///< web_client/ served at / when it exists
    /// HTTP workers (--threads). cpp-httplib holds one per open keep-alive connection, so this
    /// bounds the concurrent clients (a browser opens up to six).
    unsigned worker_threads = 32;
    /// Draco frames: position quantisation bits, the bits of curvature's levels (api/curvature_scale.h;
    /// 0: unquantised), compression level 0-10 (--draco-bits, --draco-attribute-bits, --draco-level).
    /// 7 bits put about 1.5 CIELAB units between the colours of neighbouring levels, under the
    /// 2.3 of a just-noticeable difference.
    int draco_position_bits = 14;
    int draco_attribute_bits = 7;
    int draco_level = 7;
    unsigned job_threads = 2;  ///< job workers (--jobs)
    /// What one POST /animations may make the server read (--max-frames, --max-source-bytes): a
    /// source over either is a 400 before any frame is read. The defaults take the paper's
    /// sequences (hundreds of frames, a few GB) with room to spare.
    SequenceLimits source_limits{.max_frames = 10000, .max_total_bytes = std::uintmax_t{16} << 30};
    std::size_t max_body_bytes = std::size_t{256} << 20;
    /// All frame-sized data together (--memory-budget; 0: the parts below, each set on its own).
    /// When set, it is shared as memory_budget.h says and replaces the parts below.
    std::size_t memory_budget = 0;
    std::size_t frame_memory_budget = std::size_t{2} << 30;  ///< per animation (--frame-memory-budget)
    std::size_t frame_cache_bytes = std::size_t{256} << 20;  ///< encoded frames (LRU)
    /// Per animation: prepared insertion targets its edit model keeps (EditModelOptions), so that
    /// dragging a paste re-evaluates frames without rebuilding their k-d tree and adjacency.
    std::size_t prepared_target_bytes = std::size_t{256} << 20;
    /// Per animation: evaluated edited frames its edit model keeps (EditModelOptions).
    std::size_t edited_frame_bytes = std::size_t{256} << 20;
    /// All users' decoded clips kept in memory; the least recently used one that no paste holds
    /// is released first and decoded again from the session store when next used.
    std::size_t clip_memory_bytes = std::size_t{512} << 20;
    int read_timeout_s = 30;
    int write_timeout_s = 60;
    int keep_alive_max_count = 100;
    int keep_alive_timeout_s = 5;
    /// Requests with more header fields are refused (431): cpp-httplib 0.11.4 bounds each header
    /// line (8 KiB) but not their number.
    std::size_t max_header_count = 100;
    /// Failed authentications per client address and window before that address gets 429 until
    /// the window ends (--auth-fail-limit, 0: no limit; --auth-fail-window seconds).
    unsigned auth_failure_limit = 20;
    int auth_failure_window_s = 60;
    /// Reverse proxies whose X-Forwarded-For is believed when counting those failures
    /// (--trusted-proxy, repeatable; see client_address in http/auth_rate_limiter.h).
    std::vector<std::string> trusted_proxies;
    /// When a saved session's change counts as written (--edit-sync): survives a crash of the
    /// server (normal) or also a power cut (full: a disk flush per change).
    storage::CommitSync edit_sync = storage::CommitSync::normal;
    /// Bytes one user's saved sessions may hold: edit history, strokes, clips, export results
    /// (--user-quota; 0: no limit).
    std::uint64_t user_quota_bytes = std::uint64_t{10} << 30;
    /// How long a finished export's result file is kept (--export-ttl).
    std::chrono::seconds export_ttl{24 * 3600};
    /// Undo steps kept per animation (EditModelOptions::history_limit; 100 fold at once).
    std::size_t history_limit = 1000;
    bool access_log = true;  ///< one line per request on stderr
    bool print_routes = false;  ///< --print-routes: print the route table and exit
    bool help = false;  ///< --help
};

/// The authenticated caller of a request.
struct Principal {
    std::string name;
    bool admin = false;
};

/// A detection a start restored but has not made again yet: the parameters in force, the paint
/// strokes in place at the last full aggregation, and the strokes made since, in order
/// (FeatureDetector::restore_paint). Made again when first needed (Services::ensure_detection).
struct PendingDetection {
    DetectionParameters parameters;
    std::vector<std::vector<PaintStroke>> base_strokes;
    std::vector<std::pair<std::size_t, PaintStroke>> later_strokes;
    std::vector<std::pair<std::uint32_t, std::string>> feature_names;  ///< by feature id
};

/// The first frames of a detection that runs with a playhead (PUT .../detection?playhead=), served
/// with their new region and curvature while the other frames are computed.
struct DetectionPreview {
    std::string job;  ///< the detection's job id (named in the frames' ETags)
    std::vector<DetectedFrame> frames;
    /// The colour range in force when the detection started: it clamps the preview's curvature
    /// (a beta or lambda change moves it; the job's result has the new one).
    CurvatureColorRange color_range;
    /// The frame's entry, or null.
    const DetectedFrame* find(std::size_t t) const
    {
        for (const DetectedFrame& f : frames)
            if (f.frame == t) return &f;
        return nullptr;
    }
};

/// Where the user looks while a detection runs: the window of frames nearest to `frame` is
/// computed first and served before the job ends.
struct DetectionPlayhead {
    std::size_t frame = 0;
    std::size_t window = 25;  ///< >= 1; more than the frame count means every frame
};

/// One loaded animation and everything derived from it.
struct Animation {
    std::string id;
    std::string name;
    std::string owner;
    std::string source;  ///< relative to the data root, or "procedural:<kind>"
    std::string origin;  ///< how its frames are made again: {"source":...}, {"procedural":{...}}, {"demo":...}
    std::int64_t created_unix = 0;
    std::uint32_t listing_checksum = 0;  ///< of its frame files when loaded
    std::unique_ptr<FrameStore> frames;
    std::unique_ptr<FeatureDetector> detector;
    std::unique_ptr<EditModel> edits;
    BoundingBox bbox;  ///< of the input frames, once loaded
    std::vector<api::FrameCounts> frame_info;  ///< per input frame, once loaded
    std::atomic<bool> ready{false};  ///< false while its loading job runs
    std::string load_error;  ///< set when loading failed (guarded by edit_mutex)

    std::mutex detect_mutex;  ///< serialises `detector` and `pending_detection`
    std::optional<PendingDetection> pending_detection;
    std::mutex preview_mutex;  ///< guards detection_preview (readers do not wait for detect_mutex)
    /// Set while a detection with a playhead runs, once its first frames are computed.
    std::shared_ptr<const DetectionPreview> detection_preview;
    std::mutex edit_mutex;  ///< serialises `edits` and everything below
    std::uint64_t detection_revision = 0;  ///< +1 per detection or paint change
    std::uint64_t next_paste = 1;
    std::uint64_t next_stroke = 0;  ///< seq of the next paint stroke saved (SavedStroke::seq)
    /// Clip ids of the pastes, by paste id (PasteEdit::id).
    std::map<std::string, std::string> paste_clips;
    /// The last event_log_limit entries, one per change, in order:
    /// {"revision","frames":[t...],"description"} (SSE). An event stream that falls further behind
    /// skips what was dropped; its next event carries the current revision all the same.
    std::deque<nlohmann::json> events;
    std::size_t events_dropped = 0;  ///< events ever dropped from the front: events[0]'s ordinal
    static constexpr std::size_t event_log_limit = 256;
    std::condition_variable events_changed;
    /// Deleted, or replaced in the registry by a copy reloaded from the database: its event
    /// streams end (a client reconnects to the current copy).
    std::atomic<bool> deleted{false};
    /// The next request reloads it from the database first: a write of it failed, or its source
    /// was missing when it was restored.
    std::atomic<bool> needs_reload{false};
    std::atomic<std::int64_t> reload_after_unix{0};  ///< not before then (a missing source is retried slowly)

    /// EditModel revision plus detection changes: increases with every change of any frame's
    /// bytes or attributes. \pre edit_mutex held, ready.
    std::uint64_t revision() const { return edits->revision() + detection_revision; }
    /// Appends an event, dropping the oldest past event_log_limit. \pre edit_mutex held.
    void push_event(nlohmann::json event)
    {
        events.push_back(std::move(event));
        if (events.size() > event_log_limit) {
            events.pop_front();
            ++events_dropped;
        }
    }
};

/// A clip held by the server (copied, cut, imported or taken from the library). Its feature file
/// lives in the session store; `clip` is its decoded form, null until first used after a start
/// and again once the clip memory cap released it (Services::clip decodes it then).
struct StoredClip {
    std::string id;
    std::string owner;
    std::shared_ptr<const Clip> clip;
    std::uint32_t checksum = 0;  ///< CRC-32 of its feature file
    storage::SavedClip saved;  ///< its row in the session store
    std::size_t memory_bytes = 0;  ///< clip->memory_bytes() while decoded
    std::uint64_t last_use = 0;  ///< the services' clip clock when last used
};

/// The error of a job that a stop of the server cut off, as the next start reports it.
inline constexpr const char* cut_off_reason =
    "cut off: the server stopped (a restart, a crash or a kill) while this job was queued or running; start it again";
/// The source of the bundled demo animation (--demo).
inline constexpr const char* demo_source = "demo:splash-flip-32";
/// Seconds since the Unix epoch.
std::int64_t unix_now();

enum class JobState { queued, running, done, failed, cancelled };
std::string_view job_state_name(JobState state);

struct Job {
    std::string id;
    std::string owner;
    std::string kind;  ///< "load", "detect", "export"
    std::atomic<JobState> state{JobState::queued};
    std::atomic<double> progress{0};
    std::atomic<bool> cancel{false};
    std::atomic<std::uint64_t> version{0};  ///< +1 on every progress or state change (SSE)
    std::string animation;  ///< the animation it works on, or empty
    std::string error;  ///< when failed
    std::exception_ptr exception;  ///< when failed: what the work threw (rethrown by sync waits)
    nlohmann::json result;  ///< when done
    /// The export zip, written, until finish_job() saves it as the job's result file (then
    /// served from there); empty: none.
    std::filesystem::path result_path;
    std::string result_content_type;
    std::string result_file_name;
    bool end_saved = false;  ///< the work saved the job's end with its change (guarded by mutex)
    /// A detection's frames that are served with the new parameters before it ends, ascending
    /// (guarded by mutex; "ready_frames" in json() when not empty).
    std::vector<std::size_t> ready_frames;
    mutable std::mutex mutex;  ///< guards error, result, result_path
    std::condition_variable changed;  ///< notified on every progress or state change (SSE)

    bool finished() const
    {
        const JobState s = state.load();
        return s == JobState::done || s == JobState::failed || s == JobState::cancelled;
    }
    /// {"id","kind","state","progress","error","result"}, and "ready_frames" when set.
    nlohmann::json json() const;
    /// Sets progress and wakes waiters.
    void report(double fraction);
};

/// A frame request, parsed by the handler.
enum class FrameFormat { draco, ply, obj };
struct FrameRequest {
    std::size_t t = 0;
    bool edited = true;
    std::vector<std::string> attributes;  ///< each of "curvature", "region", "feature"
    FrameFormat format = FrameFormat::draco;
    /// A simplified proxy of at most this many triangles (geometry/level_of_detail.h); 0: the
    /// frame at full resolution.
    std::size_t lod_triangles = 0;
};
/// An encoded frame, shared with the cache.
struct EncodedFrame {
    std::string etag;  ///< quoted, e.g. "\"a1b2-3-12-1-curvature-draco\""
    std::string content_type;
    std::string attributes_header;  ///< X-Attributes (Draco: from the encoder; PLY: names)
    /// X-Lod of a proxy: "triangles=N; source-triangles=M; distance=D" (D in the frame's units);
    /// empty at full resolution.
    std::string lod_header;
    std::uint64_t revision = 0;
    std::shared_ptr<const std::string> body;
};

class Services {
public:
    /// Opens the library store, makes sure the admin exists, starts the job workers and, with
    /// `demo`, queues the demo animation. \throw UsageError for a bad configuration, Error when
    /// the store cannot be opened.
    explicit Services(ServerConfig config);
    ~Services();
    Services(const Services&) = delete;
    Services& operator=(const Services&) = delete;

    const ServerConfig& config() const { return config_; }
    /// The admin token: given, or generated at this first start; empty when an admin existed
    /// already and no token was given.
    const std::string& admin_token() const { return admin_token_; }
    bool admin_token_generated() const { return admin_token_generated_; }
    /// Wakes every waiter (SSE) so that the HTTP server can stop; later waits return at once.
    void shutdown();
    bool shutting_down() const { return shutting_down_.load(); }

    // ---- users
    /// \throw AuthError for an empty or unknown token.
    Principal authenticate(const std::string& token);
    /// Admin only. Returns {"name","token"}.
    nlohmann::json create_user(const Principal& p, const nlohmann::json& body);

    // ---- animations
    /// {"name","source"} or {"name","procedural":{...}} -> {"id","job"}.
    nlohmann::json create_animation(const Principal& p, const nlohmann::json& body);
    nlohmann::json list_animations(const Principal& p);
    nlohmann::json get_animation(const Principal& p, const std::string& id);
    void delete_animation(const Principal& p, const std::string& id);
    /// \throw NotFoundError, ForbiddenError; ConflictError when `need_ready` and still loading.
    std::shared_ptr<Animation> animation(const Principal& p, const std::string& id, bool need_ready = true);

    // ---- frames
    /// The current ETag for a request (cheap: no evaluation).
    std::string frame_etag(const Principal& p, const std::string& id, const FrameRequest& r);
    /// The frame, encoded, from the frame cache or evaluated; with lod_triangles, a proxy of it
    /// within that budget when the frame has more, its attributes those of its vertices. Attributes of an edited frame whose
    /// geometry differs from its input frame's are computed on it (edited_frame_attributes) outside
    /// the animation's locks and cached with the encoded frame under its ETag; a frame no edit
    /// changed gets the detection's own arrays. \throw ConflictError for attributes before any
    /// detection; UsageError, NotFoundError, ForbiddenError.
    EncodedFrame read_frame(const Principal& p, const std::string& id, const FrameRequest& r);

    // ---- detection
    /// Runs detection; returns {"features","revision"} when it finishes within `wait`, else
    /// {"job"} (the HTTP layer answers 200 or 202). With a playhead, the window's frames are
    /// computed first and served (read_frame) until the job ends; the answer then comes as soon
    /// as they are, {"job","ready_frames"}, unless the whole detection ends within 50 ms more.
    /// \throw UsageError (bad parameters, playhead or window out of range), NotFoundError,
    ///        ForbiddenError.
    nlohmann::json put_detection(const Principal& p, const std::string& id, const nlohmann::json& body,
                                 std::optional<DetectionPlayhead> playhead = std::nullopt,
                                 std::chrono::milliseconds wait = std::chrono::milliseconds(3000));
    nlohmann::json get_detection(const Principal& p, const std::string& id);
    nlohmann::json paint(const Principal& p, const std::string& id, const nlohmann::json& body);
    /// `GET .../features?include_boundary=&include_noise=`: the features offered (api::features_json).
    nlohmann::json features(const Principal& p, const std::string& id, const api::FeatureListOptions& options = {});
    /// `PATCH .../features/{fid}` {"name"}: names a feature of the detection in force (kept
    /// through re-detections while a feature still matches it); the feature's JSON. \throw
    /// ConflictError before any detection; NotFoundError for an unknown feature; UsageError for a
    /// bad body.
    nlohmann::json name_feature(const Principal& p, const std::string& id, const std::string& fid, const nlohmann::json& body);
    nlohmann::json pick(const Principal& p, const std::string& id, const nlohmann::json& body);

    // ---- clips
    /// {"animation","features","mode"} -> clip_json (+ "revision" for a cut).
    nlohmann::json create_clip(const Principal& p, const nlohmann::json& body);
    /// The clip, decoded: a copy that the clip memory cap leaves whole. \throw NotFoundError,
    ///        ForbiddenError; IoError, InputError when a saved clip's file cannot be read back.
    std::shared_ptr<const StoredClip> clip(const Principal& p, const std::string& id);
    /// The clip's feature file as saved. \throw as clip().
    std::vector<std::byte> clip_file(const Principal& p, const std::string& id);
    /// Deletes a clip no animation's stack pastes (its bytes go once no undo step names it).
    /// \throw ConflictError naming a paste that uses it, NotFoundError, ForbiddenError.
    void delete_clip(const Principal& p, const std::string& id);
    nlohmann::json get_clip(const Principal& p, const std::string& id);
    nlohmann::json import_clip(const Principal& p, const std::string& bytes);
    /// The EXR of stamp k (k-th differential frame in clip order); which: "displacement"|"normal".
    std::vector<std::byte> stamp_exr(const Principal& p, const std::string& id, const std::string& k,
                                     const std::string& which);
    std::vector<std::byte> clip_thumbnail(const Principal& p, const std::string& id);

    // ---- pastes and history
    nlohmann::json add_paste(const Principal& p, const std::string& id, const nlohmann::json& body);
    nlohmann::json patch_paste(const Principal& p, const std::string& id, const std::string& pid,
                               const nlohmann::json& body);
    nlohmann::json delete_paste(const Principal& p, const std::string& id, const std::string& pid);
    nlohmann::json list_pastes(const Principal& p, const std::string& id);
    nlohmann::json undo(const Principal& p, const std::string& id);
    nlohmann::json redo(const Principal& p, const std::string& id);
    nlohmann::json history(const Principal& p, const std::string& id);
    /// The animation's edit stack as a project file (project_json.h) for `stsculpt render`: clips
    /// named "<clip id>.stsclip" with their checksums (GET /clips/{id}/file gives the bytes),
    /// target.sequence the animation's source, the current detection parameters.
    nlohmann::json project(const Principal& p, const std::string& id);
    /// Waits up to `timeout` for events after ordinal `after`; returns them (maybe none, and
    /// none of those the log dropped) and moves `after` past them.
    std::vector<nlohmann::json> wait_events(Animation& a, std::size_t& after, std::chrono::milliseconds timeout);
    /// Events ever announced (dropped ones included): the ordinal of the next one.
    std::size_t event_count(Animation& a);
    /// The animation's revision now (0 while loading).
    std::uint64_t get_animation_revision(Animation& a);

    // ---- export
    nlohmann::json start_export(const Principal& p, const std::string& id, const nlohmann::json& body);

    // ---- jobs
    /// A job of this process, or one the session store knows (a finished job of an earlier
    /// start, a replica's). \throw NotFoundError, ForbiddenError.
    std::shared_ptr<Job> job(const Principal& p, const std::string& id);
    void cancel_job(const Principal& p, const std::string& id);
    /// A done job's file result (an export's zip) with its content type and file name.
    /// \throw ConflictError when not done, NotFoundError when it has none or it expired.
    struct JobResult {
        storage::SessionStore::ResultFile file;
        std::string content_type;
        std::string file_name;
    };
    JobResult job_result(const Principal& p, const std::string& id);

    // ---- memory (memory_services.cpp)
    /// Admin only: each part's resident bytes and budget, in all and per animation, and the
    /// process's resident set (GET /api/v1/memory). \throw ForbiddenError.
    nlohmann::json memory(const Principal& p);

    // ---- saved sessions
    storage::SessionStore& sessions() { return *sessions_; }
    /// Bytes the user's saved sessions hold (what --user-quota bounds).
    std::uint64_t stored_bytes(const std::string& user);

    // ---- library
    nlohmann::json library_add(const Principal& p, const nlohmann::json& body);
    nlohmann::json library_list(const Principal& p, const std::string& q, const std::string& tag);
    nlohmann::json library_get(const Principal& p, const std::string& id);
    std::vector<std::byte> library_thumbnail(const Principal& p, const std::string& id);
    nlohmann::json library_update(const Principal& p, const std::string& id, const nlohmann::json& body);
    void library_delete(const Principal& p, const std::string& id);
    nlohmann::json library_clip(const Principal& p, const std::string& id);

private:
    struct FrameCache;
    using FrameOpener = std::function<std::unique_ptr<FrameStore>(Job&)>;
    std::shared_ptr<Job> submit(const std::string& owner, const std::string& kind, std::function<void(Job&)> work,
                                const std::string& animation = {});
    void worker_loop();
    /// Marks a job finished, saving its end unless its work did (or the server is stopping: a
    /// start reports such a job cut off).
    void finish_job(Job& job, JobState state);
    std::string new_id(char prefix);
    std::shared_ptr<Animation> register_animation(const std::string& owner, const std::string& name,
                                                  const std::string& source, const std::string& origin);
    nlohmann::json load_animation(std::shared_ptr<Animation> a, FrameOpener open);
    /// Makes `request`'s frames (a source under the data root, a generator, the demo): what
    /// create_animation and a restore both do. \throw UsageError, ForbiddenError as create_animation.
    FrameOpener frame_opener(const nlohmann::json& origin, std::string* name, SequenceListing* listing);
    void announce(Animation& a, std::vector<std::size_t> frames, const std::string& description);
    /// Saves a new clip; returns a copy as clip() does.
    std::shared_ptr<const StoredClip> store_clip(const std::string& owner, Clip clip, std::vector<std::byte> file);
    /// A copy of `c` with its clip decoded (read back from the session store when not in memory),
    /// marked used; then releases the least recently used clips that nothing else holds while
    /// the decoded ones pass the clip share. \throw IoError, InputError as clip().
    std::shared_ptr<const StoredClip> resident_clip(StoredClip& c);
    /// \pre clip_load_mutex_ held.
    void trim_clips();
    Rasterizer& rasterizer();
    /// The edit model's options: the history bound and this many animations' memory shares.
    EditModelOptions edit_options(std::size_t animations) const;
    /// Gives every animation its share of --memory-budget again (after one is added or removed;
    /// nothing changes without that flag).
    void rebalance_memory();
    std::size_t animation_count();

    // ---- saved sessions (session_saving.cpp)
    /// Where an animation's edit history stood before a change: what save_edit compares with.
    struct EditMark {
        std::uint64_t revision = 0;
        std::uint64_t first = 0;
        std::size_t changes = 0;
        std::size_t position = 0;
    };
    static EditMark edit_mark(const Animation& a);
    storage::SavedCounters counters(const Animation& a) const;
    /// Writes what the last edit did (a recorded change, or an undo or redo). \pre edit_mutex held.
    void save_edit(Animation& a, const EditMark& before, bool recorded);
    /// Writes an update; on failure reloads the animation and rethrows (ConflictError when
    /// another replica changed it first). \pre edit_mutex held.
    void save_update(Animation& a, const storage::AnimationUpdate& update);
    /// Makes a saved detection again if there is one. \pre detect_mutex held, a ready.
    void ensure_detection(Animation& a);
    /// The running detection's preview of frame r.t (DetectionPreview) when it can answer r:
    /// no feature asked for, the curvature at hand when asked for. Null otherwise.
    static std::shared_ptr<const DetectionPreview> preview_for(Animation& a, const FrameRequest& r);
    /// A frame answered from the preview, or nullopt when the frame's geometry was edited.
    std::optional<EncodedFrame> read_preview_frame(Animation& a, const DetectionPreview& preview, const FrameRequest& r);
    /// The tail of read_frame: the proxy when asked for, then the encoding; cached under out.etag.
    EncodedFrame encode_frame(std::shared_ptr<const TriangleMesh> mesh, std::vector<VertexAttribute> attributes,
                              const CurvatureColorRange& color_range, const FrameRequest& r, EncodedFrame out);
    /// Reads every saved session back (the constructor).
    void restore_sessions();
    /// An animation as saved: frames opened, edits and pending detection installed. `at_start`: a
    /// procedural target is only marked needs_reload, generated again when first asked for.
    std::shared_ptr<Animation> restore_animation(const storage::SavedAnimation& saved, bool at_start = false);
    /// Gives a restored animation its frames, edits and pending detection. \throw on damaged rows.
    void install_restored(Animation& a, std::unique_ptr<FrameStore> frames, const storage::SavedAnimation& saved);
    /// Replaces an animation in the registry by a copy read from the database (or removes it when
    /// the database no longer has it); returns the new copy or null.
    std::shared_ptr<Animation> reload_animation(const std::string& id);
    /// With a shared database: brings this replica's copy of one animation (or of all) up to the
    /// database's revision.
    void sync_animation(const std::string& id);
    void sync_animations();
    ClipReference clip_reference(const std::string& id, std::uint32_t checksum);
    /// The clip in memory or, with a shared database, one another replica saved (read from the
    /// store and kept); deleted ones only when `deleted_too`. Null when unknown.
    std::shared_ptr<StoredClip> known_clip(const std::string& id, bool deleted_too);
    void check_quota(const std::string& user, std::uint64_t more);
    void note_usage(const std::string& user, std::uint64_t bytes);
    /// After a deletion, which may free several users' bytes: read them again when next needed.
    void forget_usage();
    std::shared_ptr<Job> job_from_saved(const storage::SavedJob& saved);
    void expire_results();

    ServerConfig config_;
    std::filesystem::path data_root_;  ///< canonical
    std::shared_ptr<const storage::Database> database_;
    std::unique_ptr<LibraryStore> store_;
    std::unique_ptr<storage::SessionStore> sessions_;
    std::mutex usage_mutex_;
    std::map<std::string, std::uint64_t> usage_;  ///< per user, as the store last said
    /// Serialises decoding clips and releasing them; guards every StoredClip's clip, memory_bytes
    /// and last_use, and clip_clock_.
    std::mutex clip_load_mutex_;
    std::uint64_t clip_clock_ = 0;
    /// Clips deleted (or restored deleted) that undo steps may still name, for restores.
    std::map<std::string, std::shared_ptr<StoredClip>> retired_clips_;
    std::atomic<std::int64_t> last_expiry_{0};
    std::string admin_token_;
    bool admin_token_generated_ = false;
    std::atomic<bool> shutting_down_{false};

    std::mutex animations_mutex_;
    std::map<std::string, std::shared_ptr<Animation>> animations_;
    std::mutex clips_mutex_;
    std::map<std::string, std::shared_ptr<StoredClip>> clips_;

    std::mutex jobs_mutex_;
    std::condition_variable jobs_changed_;
    std::map<std::string, std::shared_ptr<Job>> jobs_;
    std::deque<std::pair<std::shared_ptr<Job>, std::function<void(Job&)>>> queue_;
    std::vector<std::thread> workers_;

    std::mutex rasterizer_mutex_;
    std::unique_ptr<Rasterizer> rasterizer_;
    std::unique_ptr<FrameCache> cache_;
    std::unique_ptr<AllocatorTrimmer> trimmer_;  ///< with --memory-budget only
    std::mutex id_mutex_;
    std::uint64_t id_state_;
};

} // namespace stsculpt::server
