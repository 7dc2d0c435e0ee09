// SQLite backend of the state's database: one file in WAL mode (readers never block the writer),
// a busy timeout instead of immediate SQLITE_BUSY, prepared statements cached per connection, and
// BEGIN IMMEDIATE for every write so that check-then-write sequences are atomic. The library's
// connections commit with synchronous=FULL, the saved sessions' as --edit-sync says.
#include <sqlite3.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>
#include <unordered_map>

#include "storage/database.h"
#include "storage/session_store.h"
#include "storage/sql_library.h"

namespace stsculpt::server {
namespace {
using namespace storage;

constexpr int schema_version = 3;
constexpr int busy_timeout_ms = 10000;
// The users and items tables in this database's types; shared_schema_sql (sql_library.h) adds
// the rest.
const char* const schema_sql = R"sql(
CREATE TABLE IF NOT EXISTS users (
  name TEXT PRIMARY KEY NOT NULL,
  token_hash TEXT NOT NULL UNIQUE,
  admin INTEGER NOT NULL DEFAULT 0 CHECK (admin IN (0, 1)),
  created_unix INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS items (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  owner TEXT NOT NULL REFERENCES users(name),
  name TEXT NOT NULL CHECK (length(name) > 0),
  name_folded TEXT NOT NULL,
  visibility TEXT NOT NULL CHECK (visibility IN ('private', 'shared')),
  clip_sha256 TEXT NOT NULL,
  clip_bytes INTEGER NOT NULL,
  thumbnail_sha256 TEXT NOT NULL DEFAULT '',
  thumbnail_bytes INTEGER NOT NULL DEFAULT 0,
  created_unix INTEGER NOT NULL
);
)sql";

class SqliteConnection final : public SqlConnection {
public:
    /// `flush_commits`: synchronous=FULL (every commit fsynced), else NORMAL (a commit is in the
    /// WAL, handed to the operating system: it survives the process, and the database stays
    /// consistent through a power cut, which may roll back the last commits).
    explicit SqliteConnection(const std::filesystem::path& file, bool flush_commits = true) {
        // NOMUTEX: the pool hands a connection to one thread at a time, so SQLite's own locking
        // of the handle would be pure overhead.
        const int rc = sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                       nullptr);
        if (rc != SQLITE_OK) {
            const std::string why = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
            sqlite3_close(db_);
            throw Error("cannot open library database " + file.string() + ": " + why);
        }
        sqlite3_extended_result_codes(db_, 1);
        sqlite3_busy_timeout(db_, busy_timeout_ms);
        try {
            exec("PRAGMA foreign_keys = ON");
            // FULL: a commit reported to a client survives a power cut, like the fsynced clip files.
            exec(flush_commits ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
        } catch (...) {
            sqlite3_close(db_);
            throw;
        }
    }
    ~SqliteConnection() override {
        for (auto& [sql, statement] : statements_) sqlite3_finalize(statement);
        sqlite3_close(db_);
    }
    SqliteConnection(const SqliteConnection&) = delete;
    SqliteConnection& operator=(const SqliteConnection&) = delete;

    /// Runs constant SQL without parameters (pragmas, schema).
    void exec(const char* sql) {
        char* message = nullptr;
        if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
            const std::string why = message ? message : sqlite3_errmsg(db_);
            sqlite3_free(message);
            throw Error(std::string("library database: ") + why);
        }
    }

    std::vector<SqlRow> run(const std::string& sql, std::initializer_list<SqlParam> params) override {
        sqlite3_stmt* statement = prepared(sql);
        // Reset even when binding or stepping throws, so the cached statement is reusable.
        struct Reset {
            sqlite3_stmt* s;
            ~Reset() {
                sqlite3_reset(s);
                sqlite3_clear_bindings(s);
            }
        } reset{statement};
        int index = 1;
        for (const SqlParam& param : params) {
            // `$n` is a named parameter to SQLite; a statement may leave some unused.
            std::string name = "$";
            name += std::to_string(index++);
            const int slot = sqlite3_bind_parameter_index(statement, name.c_str());
            if (slot == 0) continue;
            int rc = SQLITE_OK;
            if (const auto* text = std::get_if<std::string>(&param)) {
                rc = sqlite3_bind_text(statement, slot, text->data(), static_cast<int>(text->size()), SQLITE_TRANSIENT);
            } else {
                rc = sqlite3_bind_int64(statement, slot, std::get<std::int64_t>(param));
            }
            if (rc != SQLITE_OK) fail("bind", rc);
        }
        std::vector<SqlRow> rows;
        for (;;) {
            const int rc = sqlite3_step(statement);
            if (rc == SQLITE_DONE) break;
            if (rc != SQLITE_ROW) fail("step", rc);
            const int columns = sqlite3_column_count(statement);
            SqlRow row(static_cast<std::size_t>(columns));
            for (int c = 0; c < columns; ++c) {
                const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(statement, c));
                if (text) row[static_cast<std::size_t>(c)].assign(text, static_cast<std::size_t>(sqlite3_column_bytes(statement, c)));
            }
            rows.push_back(std::move(row));
        }
        return rows;
    }

    void begin(bool write) override { exec(write ? "BEGIN IMMEDIATE" : "BEGIN"); }
    void commit() override { exec("COMMIT"); }
    void rollback() noexcept override {
        if (!sqlite3_get_autocommit(db_)) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    }
    // One process owns a SQLite state directory (the server), so a process-wide mutex suffices.
    void lock_blobs() override { blob_reference_mutex().lock(); }
    void unlock_blobs() noexcept override { blob_reference_mutex().unlock(); }

    bool database_integrity() override {
        const auto integrity = run("PRAGMA integrity_check", {});
        if (integrity.size() != 1 || integrity[0].at(0) != "ok") return false;
        return run("PRAGMA foreign_key_check", {}).empty();
    }

    bool healthy() const override { return sqlite3_get_autocommit(db_) != 0; }

private:
    sqlite3_stmt* prepared(const std::string& sql) {
        if (auto it = statements_.find(sql); it != statements_.end()) return it->second;
        sqlite3_stmt* statement = nullptr;
        const int rc = sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size() + 1), SQLITE_PREPARE_PERSISTENT,
                                          &statement, nullptr);
        if (rc != SQLITE_OK) fail("prepare", rc);
        statements_.emplace(sql, statement);
        return statement;
    }

    [[noreturn]] void fail(const char* what, int rc) {
        const std::string message = std::string("library database (") + what + "): " + sqlite3_errmsg(db_);
        if (rc == SQLITE_CONSTRAINT_UNIQUE || rc == SQLITE_CONSTRAINT_PRIMARYKEY) throw UsageError(message);
        throw Error(message);
    }

    sqlite3* db_ = nullptr;
    std::unordered_map<std::string, sqlite3_stmt*> statements_;
};

/// An exclusive flock on `state_dir/library.lock`, held while the database is open. The blob lock
/// (blob_reference_mutex) and the start-up removal of every leftover temporary both rely on one
/// process owning a SQLite state directory; a second server on the same folder is refused instead
/// of silently breaking them. The kernel drops the lock when the process dies, kill -9 included.
class StateDirLock {
public:
    explicit StateDirLock(const std::filesystem::path& file) {
        fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd_ < 0) throw IoError("cannot open " + file.string() + ": " + std::strerror(errno));
        if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
            const int why = errno;
            ::close(fd_);
            if (why == EWOULDBLOCK) {
                throw Error("state directory " + file.parent_path().string() +
                            " is in use by another stsculpt-server (it holds " + file.filename().string() + ")");
            }
            throw IoError("cannot lock " + file.string() + ": " + std::strerror(why));
        }
    }
    ~StateDirLock() { ::close(fd_); }
    StateDirLock(const StateDirLock&) = delete;
    StateDirLock& operator=(const StateDirLock&) = delete;

private:
    int fd_ = -1;
};

void create_schema(const std::filesystem::path& file) {
    SqliteConnection db(file);
    // WAL is a property of the file, set once; it must be switched outside a transaction.
    const auto mode = db.run("PRAGMA journal_mode = WAL", {});
    if (mode.empty() || mode[0].at(0) != "wal") throw Error("library database " + file.string() + " refuses WAL mode");
    db.begin(true);
    try {
        const int version = std::stoi(db.run("PRAGMA user_version", {}).at(0).at(0));
        if (version > schema_version) {
            throw Error("library database " + file.string() + " has schema version " + std::to_string(version) +
                        ", newer than this server's " + std::to_string(schema_version));
        }
        // Version 1 had the library alone; the session tables are new in 2, their feature names
        // in 3.
        db.exec(schema_sql);
        db.exec(shared_schema_sql);
        db.exec(session_schema_sql);
        if (version == 2) db.exec(session_schema_2_to_3_sql);
        static_assert(schema_version == 3, "update the user_version pragma with the schema");
        db.exec("PRAGMA user_version = 3");
        db.commit();
    } catch (...) {
        db.rollback();
        throw;
    }
}

} // namespace
} // namespace stsculpt::server

namespace stsculpt::server::storage {

std::shared_ptr<const Database> open_sqlite_database(const std::filesystem::path& dir, CommitSync sessions) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError("cannot create state directory " + dir.string() + ": " + ec.message());
    // Held by the connectors, which live as long as the stores.
    auto lock = std::make_shared<StateDirLock>(dir / "library.lock");
    const std::filesystem::path file = dir / "library.sqlite3";
    create_schema(file);
    auto db = std::make_shared<Database>();
    db->library = [file, lock] { return std::make_unique<SqliteConnection>(file, true); };
    const bool flush = sessions == CommitSync::full;
    db->sessions = [file, lock, flush] { return std::make_unique<SqliteConnection>(file, flush); };
    db->state_dir = dir;
    db->stale_temporaries = std::chrono::seconds(0);
    db->shared = false;
    std::random_device random;
    db->instance = std::uniform_int_distribution<std::int64_t>(1, 0x7fffffff)(random);
    // This process owns the directory (the lock above): any other instance has ended.
    db->instance_alive = [](std::int64_t) { return false; };
    return db;
}

} // namespace stsculpt::server::storage

namespace stsculpt::server {

std::unique_ptr<LibraryStore> open_sqlite_library(const std::string& state_dir) {
    return storage::open_library_store(storage::open_sqlite_database(state_dir, storage::CommitSync::full));
}

} // namespace stsculpt::server
