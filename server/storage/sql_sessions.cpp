// The saved sessions (session_store.h) over the shared SQL interface: one transaction per call,
// byte counts kept per row so that a user's usage is the sum of what its rows and files hold, and
// clip blobs in their own content-addressed folder so that the library's blob removal never sees
// them.
#include "storage/session_store.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <set>

namespace stsculpt::server::storage {

namespace fs = std::filesystem;

const char* const session_schema_2_to_3_sql =
    "ALTER TABLE session_animations ADD COLUMN feature_names TEXT NOT NULL DEFAULT ''";

const char* const session_schema_sql = R"sql(
CREATE TABLE IF NOT EXISTS session_animations (
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL,
  name TEXT NOT NULL,
  source TEXT NOT NULL,
  origin TEXT NOT NULL,
  created_unix BIGINT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('loading', 'ready', 'failed')),
  error TEXT NOT NULL DEFAULT '',
  frames TEXT NOT NULL DEFAULT '',
  revision BIGINT NOT NULL DEFAULT 0,
  edit_revision BIGINT NOT NULL DEFAULT 0,
  detection_revision BIGINT NOT NULL DEFAULT 0,
  next_paste BIGINT NOT NULL DEFAULT 1,
  history_first BIGINT NOT NULL DEFAULT 0,
  history_position BIGINT NOT NULL DEFAULT 0,
  base TEXT NOT NULL,
  base_clips TEXT NOT NULL DEFAULT '',
  base_bytes BIGINT NOT NULL DEFAULT 0,
  detection TEXT NOT NULL DEFAULT '',
  paint_base TEXT NOT NULL DEFAULT '',
  paint_bytes BIGINT NOT NULL DEFAULT 0,
  feature_names TEXT NOT NULL DEFAULT ''
);
CREATE INDEX IF NOT EXISTS session_animations_owner ON session_animations(owner);
CREATE TABLE IF NOT EXISTS session_changes (
  animation_id TEXT NOT NULL REFERENCES session_animations(id),
  seq BIGINT NOT NULL,
  change TEXT NOT NULL,
  description TEXT NOT NULL,
  revision BIGINT NOT NULL,
  clips TEXT NOT NULL DEFAULT '',
  bytes BIGINT NOT NULL,
  PRIMARY KEY (animation_id, seq)
);
CREATE TABLE IF NOT EXISTS session_strokes (
  animation_id TEXT NOT NULL REFERENCES session_animations(id),
  seq BIGINT NOT NULL,
  frame BIGINT NOT NULL,
  stroke TEXT NOT NULL,
  bytes BIGINT NOT NULL,
  PRIMARY KEY (animation_id, seq)
);
CREATE TABLE IF NOT EXISTS session_clips (
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL,
  sha256 TEXT NOT NULL,
  bytes BIGINT NOT NULL,
  checksum BIGINT NOT NULL,
  created_unix BIGINT NOT NULL,
  deleted BIGINT NOT NULL DEFAULT 0 CHECK (deleted IN (0, 1))
);
CREATE INDEX IF NOT EXISTS session_clips_sha ON session_clips(sha256);
CREATE TABLE IF NOT EXISTS session_jobs (
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL,
  kind TEXT NOT NULL,
  animation_id TEXT NOT NULL DEFAULT '',
  state TEXT NOT NULL CHECK (state IN ('running', 'done', 'failed', 'cancelled')),
  error TEXT NOT NULL DEFAULT '',
  result TEXT NOT NULL DEFAULT '',
  result_bytes BIGINT NOT NULL DEFAULT 0,
  result_type TEXT NOT NULL DEFAULT '',
  result_name TEXT NOT NULL DEFAULT '',
  instance BIGINT NOT NULL,
  created_unix BIGINT NOT NULL,
  finished_unix BIGINT NOT NULL DEFAULT 0,
  expires_unix BIGINT NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS session_jobs_state ON session_jobs(state);
CREATE TABLE IF NOT EXISTS session_usage (
  owner TEXT PRIMARY KEY,
  bytes BIGINT NOT NULL
);
)sql";

namespace {

constexpr std::size_t pool_size = 4;
constexpr const char* empty_edit_list = R"({"clips":[],"edits":[]})";

std::int64_t unix_now() {
    return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

static_assert(sizeof(std::size_t) <= sizeof(std::uint64_t));
std::int64_t signed_of(std::uint64_t v) { return static_cast<std::int64_t>(v); }
std::uint64_t unsigned_of(const std::string& text, const char* what) {
    const std::int64_t v = sql_integer(text, what);
    if (v < 0) throw Error(std::string("database holds a negative ") + what);
    return static_cast<std::uint64_t>(v);
}

/// Ids used as LIKE patterns and file names: the server's own ([0-9a-z], short).
bool is_plain_id(const std::string& id) {
    return !id.empty() && id.size() <= 64 &&
           std::all_of(id.begin(), id.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z'); });
}

void check_plain_id(const std::string& id, const char* what) {
    if (!is_plain_id(id)) throw UsageError(std::string("not a ") + what + " id: '" + id.substr(0, 64) + "'");
}

/// " a b c " so that LIKE '% b %' finds a whole id.
std::string id_list_text(const std::vector<std::string>& ids) {
    std::string out = " ";
    for (const std::string& id : ids) {
        check_plain_id(id, "clip");
        out += id + " ";
    }
    return out;
}

std::vector<std::string> id_list(const std::string& text) {
    std::vector<std::string> out;
    std::size_t at = 0;
    while (at < text.size()) {
        const std::size_t end = text.find(' ', at);
        const std::size_t stop = end == std::string::npos ? text.size() : end;
        if (stop > at) out.push_back(text.substr(at, stop - at));
        at = stop + 1;
    }
    return out;
}

std::uint64_t add_usage(SqlConnection& db, const std::string& owner, std::int64_t delta) {
    const auto rows = db.run(
        "INSERT INTO session_usage (owner, bytes) VALUES ($1, $2) "
        "ON CONFLICT (owner) DO UPDATE SET bytes = session_usage.bytes + excluded.bytes RETURNING bytes",
        {owner, delta});
    return unsigned_of(rows.at(0).at(0), "usage");
}

std::int64_t sum_of(SqlConnection& db, const std::string& sql, std::initializer_list<SqlParam> params) {
    const auto rows = db.run(sql, params);
    return rows.empty() || rows[0].at(0).empty() ? 0 : sql_integer(rows[0][0], "a byte count");
}

const std::string animation_columns =
    "id, owner, name, source, origin, created_unix, state, error, frames, revision, edit_revision, detection_revision, "
    "next_paste, history_first, history_position, base, base_clips, detection, paint_base, feature_names";

SavedAnimation read_animation(const SqlRow& r) {
    if (r.size() != 20) throw Error("session query returned an unexpected number of columns");
    SavedAnimation a;
    a.id = r[0];
    a.owner = r[1];
    a.name = r[2];
    a.source = r[3];
    a.origin = r[4];
    a.created_unix = sql_integer(r[5], "created_unix");
    a.state = r[6];
    a.error = r[7];
    a.frames = r[8];
    a.counters = {.revision = unsigned_of(r[9], "revision"),
                  .edit_revision = unsigned_of(r[10], "edit_revision"),
                  .detection_revision = unsigned_of(r[11], "detection_revision"),
                  .next_paste = unsigned_of(r[12], "next_paste"),
                  .history_first = unsigned_of(r[13], "history_first"),
                  .history_position = unsigned_of(r[14], "history_position")};
    a.base = r[15];
    a.base_clips = id_list(r[16]);
    a.detection = r[17];
    a.paint_base = r[18];
    a.feature_names = r[19];
    return a;
}

SavedChange read_change(const SqlRow& r) {
    return {.seq = unsigned_of(r.at(1), "seq"),
            .change = r.at(2),
            .description = r.at(3),
            .revision = unsigned_of(r.at(4), "revision"),
            .clips = id_list(r.at(5))};
}

SavedStroke read_stroke(const SqlRow& r) {
    return {.seq = unsigned_of(r.at(1), "seq"), .frame = unsigned_of(r.at(2), "frame"), .stroke = r.at(3)};
}

const std::string clip_columns = "id, owner, sha256, bytes, checksum, created_unix, deleted";

SavedClip read_clip(const SqlRow& r) {
    return {.id = r.at(0),
            .owner = r.at(1),
            .sha256 = r.at(2),
            .bytes = unsigned_of(r.at(3), "clip bytes"),
            .checksum = static_cast<std::uint32_t>(unsigned_of(r.at(4), "clip checksum")),
            .created_unix = sql_integer(r.at(5), "created_unix"),
            .deleted = r.at(6) == "1"};
}

const std::string job_columns =
    "id, owner, kind, animation_id, state, error, result, result_bytes, result_type, result_name, instance, "
    "created_unix, finished_unix, expires_unix";

SavedJob read_job(const SqlRow& r) {
    if (r.size() != 14) throw Error("session query returned an unexpected number of columns");
    return {.id = r[0],
            .owner = r[1],
            .kind = r[2],
            .animation = r[3],
            .state = r[4],
            .error = r[5],
            .result = r[6],
            .result_bytes = unsigned_of(r[7], "result_bytes"),
            .result_type = r[8],
            .result_name = r[9],
            .instance = sql_integer(r[10], "instance"),
            .created_unix = sql_integer(r[11], "created_unix"),
            .finished_unix = sql_integer(r[12], "finished_unix"),
            .expires_unix = sql_integer(r[13], "expires_unix")};
}

void insert_change(SqlConnection& db, const std::string& animation, const SavedChange& c) {
    db.run("INSERT INTO session_changes (animation_id, seq, change, description, revision, clips, bytes) "
           "VALUES ($1, $2, $3, $4, $5, $6, $7)",
           {animation, signed_of(c.seq), c.change, c.description, signed_of(c.revision), id_list_text(c.clips),
            signed_of(c.change.size() + c.description.size())});
}

} // namespace

struct SessionStore::Impl {
    explicit Impl(const Database& db)
        : files(db.state_dir / "sessions", db.stale_temporaries), results(db.state_dir / "results"),
          pool(db.sessions, pool_size) {}

    ClipFiles files;
    fs::path results;
    SqlPool pool;

    fs::path result_path(const std::string& job) const {
        check_plain_id(job, "job");
        return results / job;
    }

    /// With the blob lock held: removes a deleted clip that no change or base names, and its file
    /// when no other row shares it.
    void purge_if_unreferenced(SqlConnection& db, const std::string& id) {
        const std::string pattern = "% " + id + " %";
        std::string sha;
        {
            SqlTransaction tx(db, true);
            const auto rows = db.run("SELECT owner, sha256, bytes FROM session_clips WHERE id = $1 AND deleted = 1", {id});
            if (rows.empty()) return;
            if (!db.run("SELECT 1 FROM session_changes WHERE clips LIKE $1 LIMIT 1", {pattern}).empty()) return;
            if (!db.run("SELECT 1 FROM session_animations WHERE base_clips LIKE $1 LIMIT 1", {pattern}).empty()) return;
            db.run("DELETE FROM session_clips WHERE id = $1", {id});
            add_usage(db, rows[0].at(0), -sql_integer(rows[0].at(2), "clip bytes"));
            sha = rows[0].at(1);
            tx.commit();
        }
        if (db.run("SELECT 1 FROM session_clips WHERE sha256 = $1 LIMIT 1", {sha}).empty()) files.remove(BlobKind::clip, sha);
    }

    /// The end of a job whose outcome is another row's change (a load, a detection).
    void end_job_without_file(SqlConnection& db, const SavedJobEnd& end) {
        if (!end.result_file.empty()) throw UsageError("a job ended with a change carries no result file");
        db.run("UPDATE session_jobs SET state = $2, error = $3, result = $4, finished_unix = $5 WHERE id = $1",
               {end.id, end.state, end.error, end.result, unix_now()});
    }

    void purge_deleted_clips() {
        SqlPool::Lease db = pool.acquire();
        SqlBlobLock blobs(*db);
        for (const SqlRow& r : db->run("SELECT id FROM session_clips WHERE deleted = 1 ORDER BY id", {}))
            purge_if_unreferenced(*db, r.at(0));
    }

    /// Marks failed the unfinished jobs of server processes that no longer run.
    void fail_cut_off(SqlConnection& db, const Database& database, const std::string& reason,
                      const std::optional<std::string>& only_job) {
        const auto rows = only_job
                              ? db.run("SELECT DISTINCT instance FROM session_jobs WHERE id = $1 AND state = 'running'", {*only_job})
                              : db.run("SELECT DISTINCT instance FROM session_jobs WHERE state = 'running'", {});
        for (const SqlRow& r : rows) {
            const std::int64_t instance = sql_integer(r.at(0), "instance");
            if (instance == database.instance || database.instance_alive(instance)) continue;
            db.run("UPDATE session_jobs SET state = 'failed', error = $1, finished_unix = $2 "
                   "WHERE instance = $3 AND state = 'running'",
                   {reason, unix_now(), instance});
        }
    }
};

SessionStore::SessionStore(std::shared_ptr<const Database> database)
    : database_(std::move(database)), impl_(std::make_unique<Impl>(*database_)) {
    std::error_code ec;
    fs::create_directories(impl_->results, ec);
    if (ec) throw IoError("cannot create " + impl_->results.string() + ": " + ec.message());
    remove_old_files(impl_->results, ".tmp-", database_->stale_temporaries);
    impl_->purge_deleted_clips();
    // Result files that no row names: an expiry cut off between its commit and the removal.
    SqlPool::Lease db = impl_->pool.acquire();
    std::set<std::string> named;
    for (const SqlRow& r : db->run("SELECT id FROM session_jobs WHERE result_bytes > 0", {})) named.insert(r.at(0));
    const auto cutoff = fs::file_time_type::clock::now() - database_->stale_temporaries;
    for (fs::directory_iterator it(impl_->results, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::error_code file_ec;
        if (!is_plain_id(name) || named.count(name) || !it->is_regular_file(file_ec)) continue;
        if (database_->stale_temporaries.count() == 0 || fs::last_write_time(it->path(), file_ec) < cutoff)
            fs::remove(it->path(), file_ec);
    }
}

SessionStore::~SessionStore() = default;

SavedSessions SessionStore::load_all(const std::string& cut_off_reason) {
    SqlPool::Lease db = impl_->pool.acquire();
    {
        SqlTransaction tx(*db, true);
        impl_->fail_cut_off(*db, *database_, cut_off_reason, std::nullopt);
        tx.commit();
    }
    SavedSessions out;
    SqlTransaction tx(*db, false);
    std::map<std::string, std::size_t> index;
    for (const SqlRow& r : db->run("SELECT " + animation_columns + " FROM session_animations ORDER BY id", {})) {
        index[r.at(0)] = out.animations.size();
        out.animations.push_back(read_animation(r));
    }
    for (const SqlRow& r : db->run("SELECT animation_id, seq, change, description, revision, clips FROM session_changes "
                                   "ORDER BY animation_id, seq",
                                   {}))
        if (const auto it = index.find(r.at(0)); it != index.end()) out.animations[it->second].changes.push_back(read_change(r));
    for (const SqlRow& r :
         db->run("SELECT animation_id, seq, frame, stroke FROM session_strokes ORDER BY animation_id, seq", {}))
        if (const auto it = index.find(r.at(0)); it != index.end()) out.animations[it->second].strokes.push_back(read_stroke(r));
    for (const SqlRow& r : db->run("SELECT " + clip_columns + " FROM session_clips ORDER BY id", {})) out.clips.push_back(read_clip(r));
    for (const SqlRow& r : db->run("SELECT " + job_columns + " FROM session_jobs ORDER BY id", {})) out.jobs.push_back(read_job(r));
    tx.commit();
    return out;
}

std::optional<SavedAnimation> SessionStore::load_animation(const std::string& id) {
    SqlPool::Lease db = impl_->pool.acquire();
    SqlTransaction tx(*db, false);
    const auto rows = db->run("SELECT " + animation_columns + " FROM session_animations WHERE id = $1", {id});
    if (rows.empty()) return std::nullopt;
    SavedAnimation a = read_animation(rows.front());
    for (const SqlRow& r : db->run("SELECT animation_id, seq, change, description, revision, clips FROM session_changes "
                                   "WHERE animation_id = $1 ORDER BY seq",
                                   {id}))
        a.changes.push_back(read_change(r));
    for (const SqlRow& r :
         db->run("SELECT animation_id, seq, frame, stroke FROM session_strokes WHERE animation_id = $1 ORDER BY seq", {id}))
        a.strokes.push_back(read_stroke(r));
    tx.commit();
    return a;
}

std::vector<std::pair<std::string, std::uint64_t>> SessionStore::revisions() {
    SqlPool::Lease db = impl_->pool.acquire();
    std::vector<std::pair<std::string, std::uint64_t>> out;
    for (const SqlRow& r : db->run("SELECT id, revision FROM session_animations ORDER BY id", {}))
        out.emplace_back(r.at(0), unsigned_of(r.at(1), "revision"));
    return out;
}

std::uint64_t SessionStore::add_animation(const SavedAnimation& a) {
    SqlPool::Lease db = impl_->pool.acquire();
    SqlTransaction tx(*db, true);
    const SavedCounters& c = a.counters;
    const std::string base = a.base.empty() ? std::string(empty_edit_list) : a.base;
    db->run("INSERT INTO session_animations (id, owner, name, source, origin, created_unix, state, error, frames, revision, "
            "edit_revision, detection_revision, next_paste, history_first, history_position, base, base_clips, base_bytes) "
            "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18)",
            {a.id, a.owner, a.name, a.source, a.origin, a.created_unix, a.state, a.error, a.frames, signed_of(c.revision),
             signed_of(c.edit_revision), signed_of(c.detection_revision), signed_of(c.next_paste), signed_of(c.history_first),
             signed_of(c.history_position), base, id_list_text(a.base_clips), signed_of(base.size())});
    const std::uint64_t usage = add_usage(*db, a.owner, signed_of(base.size()));
    tx.commit();
    return usage;
}

void SessionStore::finish_load(const std::string& id, const std::string& state, const std::string& error,
                               const std::string& frames, const std::optional<SavedJobEnd>& job) {
    SqlPool::Lease db = impl_->pool.acquire();
    SqlTransaction tx(*db, true);
    if (db->run("UPDATE session_animations SET state = $2, error = $3, frames = $4 WHERE id = $1 RETURNING id",
                {id, state, error, frames})
            .empty())
        throw NotFoundError("no saved animation '" + id + "'");
    if (job) impl_->end_job_without_file(*db, *job);
    tx.commit();
}

std::uint64_t SessionStore::update_animation(const AnimationUpdate& u) {
    SqlPool::Lease db = impl_->pool.acquire();
    SqlTransaction tx(*db, true);
    const SavedCounters& c = u.counters;
    // The compare-and-set that keeps replicas from writing over each other's changes.
    const auto rows = db->run(
        "UPDATE session_animations SET revision = $3, edit_revision = $4, detection_revision = $5, next_paste = $6, "
        "history_first = $7, history_position = $8 WHERE id = $1 AND revision = $2 RETURNING owner, base_bytes, paint_bytes",
        {u.id, signed_of(u.expected_revision), signed_of(c.revision), signed_of(c.edit_revision),
         signed_of(c.detection_revision), signed_of(c.next_paste), signed_of(c.history_first),
         signed_of(c.history_position)});
    if (rows.empty()) {
        const auto stored = db->run("SELECT revision FROM session_animations WHERE id = $1", {u.id});
        if (stored.empty()) throw NotFoundError("no saved animation '" + u.id + "'");
        throw StaleSessionError("animation '" + u.id + "' is at revision " + stored[0].at(0) + " in the database, not " +
                                std::to_string(u.expected_revision));
    }
    const std::string owner = rows[0].at(0);
    std::int64_t delta = 0;
    if (u.drop_changes_from) {
        delta -= sum_of(*db, "SELECT SUM(bytes) FROM session_changes WHERE animation_id = $1 AND seq >= $2",
                        {u.id, signed_of(*u.drop_changes_from)});
        db->run("DELETE FROM session_changes WHERE animation_id = $1 AND seq >= $2", {u.id, signed_of(*u.drop_changes_from)});
    }
    if (u.base) {
        delta += signed_of(u.base->size()) - sql_integer(rows[0].at(1), "base_bytes");
        db->run("UPDATE session_animations SET base = $2, base_clips = $3, base_bytes = $4 WHERE id = $1",
                {u.id, *u.base, id_list_text(u.base_clips), signed_of(u.base->size())});
        delta -= sum_of(*db, "SELECT SUM(bytes) FROM session_changes WHERE animation_id = $1 AND seq < $2",
                        {u.id, signed_of(c.history_first)});
        db->run("DELETE FROM session_changes WHERE animation_id = $1 AND seq < $2", {u.id, signed_of(c.history_first)});
    }
    for (const SavedChange& change : u.add_changes) {
        insert_change(*db, u.id, change);
        delta += signed_of(change.change.size() + change.description.size());
    }
    if (u.detection) db->run("UPDATE session_animations SET detection = $2 WHERE id = $1", {u.id, *u.detection});
    if (u.feature_names)
        db->run("UPDATE session_animations SET feature_names = $2 WHERE id = $1", {u.id, *u.feature_names});
    if (u.paint_base) {
        delta += signed_of(u.paint_base->size()) - sql_integer(rows[0].at(2), "paint_bytes");
        delta -= sum_of(*db, "SELECT SUM(bytes) FROM session_strokes WHERE animation_id = $1", {u.id});
        db->run("DELETE FROM session_strokes WHERE animation_id = $1", {u.id});
        db->run("UPDATE session_animations SET paint_base = $2, paint_bytes = $3 WHERE id = $1",
                {u.id, *u.paint_base, signed_of(u.paint_base->size())});
    }
    for (const SavedStroke& s : u.add_strokes) {
        db->run("INSERT INTO session_strokes (animation_id, seq, frame, stroke, bytes) VALUES ($1, $2, $3, $4, $5)",
                {u.id, signed_of(s.seq), signed_of(s.frame), s.stroke, signed_of(s.stroke.size())});
        delta += signed_of(s.stroke.size());
    }
    if (u.job) impl_->end_job_without_file(*db, *u.job);
    const std::uint64_t usage = add_usage(*db, owner, delta);
    tx.commit();
    return usage;
}

void SessionStore::delete_animation(const std::string& id) {
    {
        SqlPool::Lease db = impl_->pool.acquire();
        SqlTransaction tx(*db, true);
        const auto rows = db->run("SELECT owner, base_bytes + paint_bytes FROM session_animations WHERE id = $1", {id});
        if (rows.empty()) return;
        std::int64_t bytes = sql_integer(rows[0].at(1), "row bytes");
        bytes += sum_of(*db, "SELECT SUM(bytes) FROM session_changes WHERE animation_id = $1", {id});
        bytes += sum_of(*db, "SELECT SUM(bytes) FROM session_strokes WHERE animation_id = $1", {id});
        db->run("DELETE FROM session_changes WHERE animation_id = $1", {id});
        db->run("DELETE FROM session_strokes WHERE animation_id = $1", {id});
        db->run("DELETE FROM session_animations WHERE id = $1", {id});
        add_usage(*db, rows[0].at(0), -bytes);
        tx.commit();
    }
    impl_->purge_deleted_clips();
}

std::uint64_t SessionStore::add_clip(SavedClip& clip, std::span<const std::byte> file) {
    check_plain_id(clip.id, "clip");
    SqlPool::Lease db = impl_->pool.acquire();
    SqlBlobLock blobs(*db);
    const std::string sha = impl_->files.store(BlobKind::clip, file);
    try {
        SqlTransaction tx(*db, true);
        db->run("INSERT INTO session_clips (id, owner, sha256, bytes, checksum, created_unix, deleted) "
                "VALUES ($1, $2, $3, $4, $5, $6, 0)",
                {clip.id, clip.owner, sha, signed_of(file.size()), std::int64_t{clip.checksum}, clip.created_unix});
        const std::uint64_t usage = add_usage(*db, clip.owner, signed_of(file.size()));
        tx.commit();
        clip.sha256 = sha;
        clip.bytes = file.size();
        return usage;
    } catch (...) {
        try {
            if (db->run("SELECT 1 FROM session_clips WHERE sha256 = $1 LIMIT 1", {sha}).empty())
                impl_->files.remove(BlobKind::clip, sha);
        } catch (const std::exception&) {
            // The original failure is the one to report; an orphan blob is only disk space.
        }
        throw;
    }
}

std::optional<SavedClip> SessionStore::load_clip(const std::string& id) {
    if (!is_plain_id(id)) return std::nullopt;
    SqlPool::Lease db = impl_->pool.acquire();
    const auto rows = db->run("SELECT " + clip_columns + " FROM session_clips WHERE id = $1", {id});
    if (rows.empty()) return std::nullopt;
    return read_clip(rows.front());
}

std::vector<std::byte> SessionStore::clip_file(const SavedClip& clip) const {
    return impl_->files.read(BlobKind::clip, clip.sha256);
}

void SessionStore::delete_clip(const std::string& id) {
    SqlPool::Lease db = impl_->pool.acquire();
    SqlBlobLock blobs(*db);
    {
        SqlTransaction tx(*db, true);
        if (db->run("UPDATE session_clips SET deleted = 1 WHERE id = $1 RETURNING id", {id}).empty())
            throw NotFoundError("no saved clip '" + id.substr(0, 64) + "'");
        tx.commit();
    }
    impl_->purge_if_unreferenced(*db, id);
}

void SessionStore::add_job(const SavedJob& j) {
    SqlPool::Lease db = impl_->pool.acquire();
    db->run("INSERT INTO session_jobs (id, owner, kind, animation_id, state, instance, created_unix) "
            "VALUES ($1, $2, $3, $4, 'running', $5, $6)",
            {j.id, j.owner, j.kind, j.animation, j.instance, j.created_unix});
}

fs::path SessionStore::new_result_file() const { return temporary_path_in(impl_->results); }

std::uint64_t SessionStore::finish_job(const SavedJobEnd& end) {
    std::uint64_t file_bytes = 0;
    if (!end.result_file.empty()) {
        std::error_code ec;
        file_bytes = fs::file_size(end.result_file, ec);
        if (ec) throw IoError("job result " + end.result_file.string() + ": " + ec.message());
        move_file_atomically(end.result_file, impl_->result_path(end.id));
    }
    SqlPool::Lease db = impl_->pool.acquire();
    SqlTransaction tx(*db, true);
    const auto rows = db->run(
        "UPDATE session_jobs SET state = $2, error = $3, result = $4, result_bytes = $5, result_type = $6, result_name = $7, "
        "finished_unix = $8, expires_unix = $9 WHERE id = $1 RETURNING owner",
        {end.id, end.state, end.error, end.result, signed_of(file_bytes), end.result_type, end.result_name,
         unix_now(), end.result_file.empty() ? std::int64_t{0} : end.expires_unix});
    if (rows.empty()) throw NotFoundError("no saved job '" + end.id + "'");
    const std::uint64_t usage = add_usage(*db, rows[0].at(0), signed_of(file_bytes));
    tx.commit();
    return usage;
}

std::optional<SavedJob> SessionStore::load_job(const std::string& id, const std::string& cut_off_reason) {
    SqlPool::Lease db = impl_->pool.acquire();
    {
        SqlTransaction tx(*db, true);
        impl_->fail_cut_off(*db, *database_, cut_off_reason, id);
        tx.commit();
    }
    const auto rows = db->run("SELECT " + job_columns + " FROM session_jobs WHERE id = $1", {id});
    if (rows.empty()) return std::nullopt;
    return read_job(rows.front());
}

SessionStore::ResultFile SessionStore::job_result(const std::string& id) const {
    SqlPool::Lease db = impl_->pool.acquire();
    const auto rows = db->run("SELECT result_bytes, expires_unix FROM session_jobs WHERE id = $1", {id});
    if (rows.empty() || rows[0].at(0) == "0") throw NotFoundError("job '" + id.substr(0, 64) + "' has no result file (any more)");
    const fs::path file = impl_->result_path(id);
    // Opened now: an expiry that removes the name while the file is sent leaves the open file whole.
    auto in = std::make_shared<std::ifstream>(file, std::ios::binary);
    if (!*in) throw IoError("job result missing: " + file.string());
    const std::uint64_t bytes = unsigned_of(rows[0][0], "result_bytes");
    std::error_code ec;
    if (fs::file_size(file, ec) != bytes || ec) throw IoError("job result of another size than its row says: " + file.string());
    return {std::move(in), bytes};
}

std::size_t SessionStore::expire_results(std::int64_t now_unix, std::int64_t forget_before_unix) {
    SqlPool::Lease db = impl_->pool.acquire();
    std::size_t removed = 0;
    for (const SqlRow& r : db->run("SELECT id, owner, result_bytes FROM session_jobs WHERE result_bytes > 0 AND "
                                   "expires_unix > 0 AND expires_unix <= $1",
                                   {now_unix})) {
        {
            SqlTransaction tx(*db, true);
            if (db->run("UPDATE session_jobs SET result_bytes = 0 WHERE id = $1 AND result_bytes > 0 RETURNING id", {r.at(0)}).empty())
                continue;  // another replica expired it first
            add_usage(*db, r.at(1), -sql_integer(r.at(2), "result_bytes"));
            tx.commit();
        }
        std::error_code ec;
        fs::remove(impl_->result_path(r.at(0)), ec);
        ++removed;
    }
    db->run("DELETE FROM session_jobs WHERE state <> 'running' AND result_bytes = 0 AND finished_unix < $1",
            {forget_before_unix});
    return removed;
}

std::uint64_t SessionStore::usage(const std::string& owner) {
    SqlPool::Lease db = impl_->pool.acquire();
    const auto rows = db->run("SELECT bytes FROM session_usage WHERE owner = $1", {owner});
    return rows.empty() ? 0 : unsigned_of(rows[0].at(0), "usage");
}

bool SessionStore::check_integrity() {
    SqlPool::Lease db = impl_->pool.acquire();
    if (!db->database_integrity()) return false;
    SqlTransaction tx(*db, false);
    const auto orphans = db->run(
        "SELECT (SELECT count(*) FROM session_changes c WHERE NOT EXISTS "
        "        (SELECT 1 FROM session_animations a WHERE a.id = c.animation_id)) + "
        "       (SELECT count(*) FROM session_strokes s WHERE NOT EXISTS "
        "        (SELECT 1 FROM session_animations a WHERE a.id = s.animation_id))",
        {});
    if (orphans.at(0).at(0) != "0") return false;
    std::map<std::string, std::int64_t> held;
    for (const SqlRow& r : db->run(
             "SELECT owner, SUM(b) FROM ("
             " SELECT a.owner AS owner, c.bytes AS b FROM session_changes c JOIN session_animations a ON a.id = c.animation_id"
             " UNION ALL SELECT a.owner, s.bytes FROM session_strokes s JOIN session_animations a ON a.id = s.animation_id"
             " UNION ALL SELECT owner, base_bytes + paint_bytes FROM session_animations"
             " UNION ALL SELECT owner, bytes FROM session_clips"
             " UNION ALL SELECT owner, result_bytes FROM session_jobs) u GROUP BY owner",
             {}))
        held[r.at(0)] = sql_integer(r.at(1), "bytes held");
    for (const SqlRow& r : db->run("SELECT owner, bytes FROM session_usage", {})) {
        const std::int64_t recorded = sql_integer(r.at(1), "usage");
        const auto it = held.find(r.at(0));
        if ((it == held.end() ? 0 : it->second) != recorded) return false;
        if (it != held.end()) held.erase(it);
    }
    for (const auto& [owner, bytes] : held)
        if (bytes != 0) return false;
    const auto clips = db->run("SELECT sha256, bytes FROM session_clips", {});
    const auto results = db->run("SELECT id, result_bytes FROM session_jobs WHERE result_bytes > 0", {});
    tx.commit();
    for (const SqlRow& r : clips)
        if (!is_sha256_hex(r.at(0)) || !impl_->files.present(BlobKind::clip, r[0], unsigned_of(r.at(1), "clip bytes"))) return false;
    for (const SqlRow& r : results) {
        std::error_code ec;
        if (!is_plain_id(r.at(0)) || fs::file_size(impl_->results / r[0], ec) != unsigned_of(r.at(1), "result_bytes") || ec)
            return false;
    }
    return true;
}

} // namespace stsculpt::server::storage
