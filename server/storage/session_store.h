#pragma once
/// \file session_store.h
/// \brief The saved editing sessions, in the library's database (database.h): every animation a
///        user loaded (its source, how its load ended), its edit stack and undo history, its
///        detection parameters and paint strokes, the clips, the jobs and their results, and each
///        user's stored bytes. The server writes a change here before it answers the request that
///        made it, and reads everything back when it starts.
///
/// The store keeps text it does not interpret: edits and history are the project file's edit
/// lists (api/project_json.h edit_list_json), detection parameters the body of PUT .../detection,
/// strokes and frame facts JSON the service writes. It knows the relations between rows (an
/// animation's changes, which clips a change names, whose bytes a row counts toward).
///
/// Tables (schema version 2, the same statements on SQLite and PostgreSQL):
/// - session_animations: one row per animation, with the counters every change rewrites
///   (SavedCounters) and the stack before the oldest kept change (`base`);
/// - session_changes: the undo history, one row per change, keyed by (animation, seq), seq being
///   the change's ordinal since the animation was loaded (EditHistory::first + index);
/// - session_strokes: the paint strokes made since the last full detection, in order;
/// - session_clips: clip rows; their files are content-addressed blobs in `sessions/clips/`;
/// - session_jobs: jobs and their outcome; an export's result is the file `results/<job id>`;
/// - session_usage: per user, the bytes its rows and files hold (kept in the same transaction as
///   the rows, so the two always agree).
///
/// Errors: StaleSessionError when another replica changed an animation first; NotFoundError for
/// unknown ids; IoError for files; stsculpt::Error for database faults. A failed call changes
/// nothing: every call is one transaction, a file is written (atomically) before the row naming
/// it is committed and removed only after the row is gone.
///
/// Thread safety: every member function may be called concurrently.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "storage/clip_files.h"
#include "storage/database.h"
#include "storage/sql_connection.h"
#include "stsculpt/error.h"

namespace stsculpt::server::storage {

/// Another server changed the animation since this one read it (its revision moved on).
class StaleSessionError : public Error {
public:
    using Error::Error;
};

/// The scalars of an animation that a change rewrites together.
struct SavedCounters {
    std::uint64_t revision = 0;  ///< the animation's revision (edit + detection), also its version
    std::uint64_t edit_revision = 0;
    std::uint64_t detection_revision = 0;
    std::uint64_t next_paste = 1;  ///< the number of the next paste or cut id
    std::uint64_t history_first = 0;  ///< seq of the oldest kept change
    std::uint64_t history_position = 0;  ///< changes with seq < this are applied
    friend bool operator==(const SavedCounters&, const SavedCounters&) = default;
};

/// One undo step: the change (EditChange as JSON), the history entry, the clips it names.
struct SavedChange {
    std::uint64_t seq = 0;
    std::string change;
    std::string description;
    std::uint64_t revision = 0;  ///< the edit revision after it
    std::vector<std::string> clips;
};

struct SavedStroke {
    std::uint64_t seq = 0;  ///< its order among the animation's strokes
    std::uint64_t frame = 0;
    std::string stroke;
};

struct SavedAnimation {
    std::string id;
    std::string owner;
    std::string name;
    std::string source;  ///< as the client gave it (or "procedural:plane", "demo:...")
    std::string origin;  ///< JSON: how its frames are made again
    std::int64_t created_unix = 0;
    std::string state = "loading";  ///< "loading", "ready" or "failed"
    std::string error;  ///< when failed
    std::string frames;  ///< JSON facts about its frames once loaded, else empty
    SavedCounters counters;
    std::string base;  ///< the edit list before the oldest kept change
    std::vector<std::string> base_clips;  ///< the clips `base` names
    std::string detection;  ///< the parameters in force, empty before any detection
    std::string paint_base;  ///< JSON: the strokes in place at the last full detection, or empty
    std::string feature_names;  ///< JSON: the names given to features, by id, or empty
    std::vector<SavedChange> changes;  ///< by seq
    std::vector<SavedStroke> strokes;  ///< by seq
};

/// How a job ended, written by finish_job (or with the change it made, AnimationUpdate::job).
struct SavedJobEnd {
    std::string id;
    std::string state;  ///< "done", "failed" or "cancelled"
    std::string error;
    std::string result;  ///< its JSON result, or empty
    /// An export's file, written at a new_result_file() path and moved to `results/<id>` before
    /// the row says so; empty: none.
    std::filesystem::path result_file;
    std::string result_type;
    std::string result_name;
    std::int64_t expires_unix = 0;  ///< when the result file is removed (0: never, no file)
};

struct SavedJob {
    std::string id;
    std::string owner;
    std::string kind;
    std::string animation;  ///< the animation it works on, or empty
    std::string state = "running";  ///< "running" (queued or running: not finished), "done", "failed", "cancelled"
    std::string error;
    std::string result;
    std::uint64_t result_bytes = 0;  ///< size of its result file, 0 when none (or expired)
    std::string result_type;
    std::string result_name;
    std::int64_t instance = 0;  ///< the server process that ran it
    std::int64_t created_unix = 0;
    std::int64_t finished_unix = 0;
    std::int64_t expires_unix = 0;
};

struct SavedClip {
    std::string id;  ///< [0-9a-z], 1 to 64 characters (the server's clip ids)
    std::string owner;
    std::string sha256;  ///< of its file
    std::uint64_t bytes = 0;
    std::uint32_t checksum = 0;  ///< CRC-32 of its file (ClipReference::checksum)
    std::int64_t created_unix = 0;
    bool deleted = false;  ///< DELETE /clips/{id} answered; kept while an undo step names it
};

/// One change of an animation, written in one transaction.
struct AnimationUpdate {
    std::string id;
    /// The revision it was made from: when the stored one differs, StaleSessionError and nothing
    /// is written.
    std::uint64_t expected_revision = 0;
    SavedCounters counters;
    /// Redo steps replaced by a new change: changes with seq >= this go.
    std::optional<std::uint64_t> drop_changes_from;
    std::vector<SavedChange> add_changes;
    /// A new base (changes were folded): changes with seq < counters.history_first go.
    std::optional<std::string> base;
    std::vector<std::string> base_clips;
    std::optional<std::string> detection;
    /// Set: replaces the paint base and drops every stroke (a full detection ran).
    std::optional<std::string> paint_base;
    std::vector<SavedStroke> add_strokes;
    /// Set: the feature names now (a name given, or carried through a detection or paint).
    std::optional<std::string> feature_names;
    /// A job whose end this change is (a detection): written in the same transaction.
    std::optional<SavedJobEnd> job;
};

/// What a start reads back: everything, in id order.
struct SavedSessions {
    std::vector<SavedAnimation> animations;
    std::vector<SavedClip> clips;  ///< deleted ones included (undo steps may name them)
    std::vector<SavedJob> jobs;
};

class SessionStore {
public:
    /// Creates `state_dir/sessions/clips` and `state_dir/results` when missing, removes temporaries
    /// older than database->stale_temporaries, and purges deleted clips no undo step names any more.
    /// \throw IoError, Error.
    explicit SessionStore(std::shared_ptr<const Database> database);
    ~SessionStore();
    SessionStore(const SessionStore&) = delete;
    SessionStore& operator=(const SessionStore&) = delete;

    /// Everything saved. Jobs left unfinished by a server process that no longer runs (this one's
    /// predecessor, a killed replica) are marked failed first, with `cut_off_reason`.
    SavedSessions load_all(const std::string& cut_off_reason);
    /// One animation, as load_all() reads it, or nullopt when it is gone.
    std::optional<SavedAnimation> load_animation(const std::string& id);
    /// The stored revision of every animation (a replica compares them with its own).
    std::vector<std::pair<std::string, std::uint64_t>> revisions();

    // ---- animations
    /// Inserts a new animation (its changes and strokes are empty). Returns the owner's usage.
    std::uint64_t add_animation(const SavedAnimation& animation);
    /// How its load ended: state "ready" (with `frames`) or "failed" (with `error`), with the end
    /// of the job that loaded it in the same transaction when given.
    void finish_load(const std::string& id, const std::string& state, const std::string& error, const std::string& frames,
                     const std::optional<SavedJobEnd>& job);
    /// Applies `update` (see AnimationUpdate) and returns the owner's usage after it.
    /// \throw StaleSessionError, NotFoundError (no such animation).
    std::uint64_t update_animation(const AnimationUpdate& update);
    /// Removes the animation with its changes and strokes (its jobs stay), then purges deleted
    /// clips nothing names any more. A missing animation is not an error.
    void delete_animation(const std::string& id);

    // ---- clips
    /// Stores `file` (content-addressed, atomically) and then the row; sets clip.sha256 and
    /// clip.bytes. Returns the owner's usage.
    std::uint64_t add_clip(SavedClip& clip, std::span<const std::byte> file);
    /// One clip's row (deleted ones included), nullopt when unknown: a replica asks for the clips
    /// another one saved.
    std::optional<SavedClip> load_clip(const std::string& id);
    /// The file of a clip. \throw IoError when it is missing or damaged.
    std::vector<std::byte> clip_file(const SavedClip& clip) const;
    /// Marks the clip deleted and removes it (row, and the file unless another row shares it)
    /// when no change or base names it. \throw NotFoundError.
    void delete_clip(const std::string& id);

    // ---- jobs
    /// Inserts a job row (state "running").
    void add_job(const SavedJob& job);
    /// Writes a job's end (its result file first). Returns the owner's usage.
    std::uint64_t finish_job(const SavedJobEnd& end);
    /// One job's row (a replica asks for the jobs of others), nullopt when unknown. An unfinished
    /// job of a process that no longer runs is marked failed with `cut_off_reason` first.
    std::optional<SavedJob> load_job(const std::string& id, const std::string& cut_off_reason);
    /// Where a job writes its result file before finish_job() gives it its name (a temporary in
    /// `results/`, so that the move is a rename and a crash leaves only a file the next start removes).
    std::filesystem::path new_result_file() const;
    /// A job's result file, open, and its size. \throw NotFoundError when it has none or it
    /// expired, IoError.
    struct ResultFile {
        std::shared_ptr<std::ifstream> stream;
        std::uint64_t bytes = 0;
    };
    ResultFile job_result(const std::string& id) const;
    /// Removes the result files whose time has come (their rows keep saying what they held) and
    /// forgets finished jobs that ended before `forget_before_unix`. Returns the files removed.
    std::size_t expire_results(std::int64_t now_unix, std::int64_t forget_before_unix);

    // ---- users
    /// Bytes the user's rows and files hold.
    std::uint64_t usage(const std::string& owner);

    /// The database's own check, and the relations: every change and stroke has its animation,
    /// every clip row its file with its size, every result its file, and every user's usage equals
    /// what its rows and files hold.
    bool check_integrity();

    const Database& database() const { return *database_; }

private:
    struct Impl;
    std::shared_ptr<const Database> database_;
    std::unique_ptr<Impl> impl_;
};

/// The tables above, for both databases (run by each backend's schema creation).
extern const char* const session_schema_sql;
/// Brings the session tables of schema version 2 to 3 (feature names); run only on a version 2
/// database, after session_schema_sql.
extern const char* const session_schema_2_to_3_sql;

} // namespace stsculpt::server::storage
