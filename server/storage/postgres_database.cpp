// PostgreSQL backend of the state's database through libpq: every statement goes through
// PQexecParams with bound text parameters, connections come from the stores' pools, blob
// reference decisions are serialised across replicas with a session advisory lock, and each
// server process holds an advisory lock of its own for as long as it runs (so that a replica can
// tell the jobs of a killed one from those of a live one).
#include <libpq-fe.h>

#include <filesystem>
#include <mutex>
#include <random>

#include "storage/database.h"
#include "storage/library_store.h"
#include "storage/session_store.h"
#include "storage/sql_library.h"

namespace stsculpt::server {
namespace {
using namespace storage;

constexpr int schema_version = 3;
// Advisory lock keys, arbitrary but fixed ("stsc" and "blob" in ASCII) so every replica agrees.
constexpr const char* schema_lock_sql = "SELECT pg_advisory_xact_lock(1937011555)";
constexpr const char* blob_lock_sql = "SELECT pg_advisory_lock(1651273570)";
constexpr const char* blob_unlock_sql = "SELECT pg_advisory_unlock(1651273570)";
// The first key of the two-key advisory locks that mark a running server process ("inst"); the
// second is its instance number.
constexpr std::int64_t instance_lock_space = 1768846196;

// The users and items tables in this database's types; shared_schema_sql (sql_library.h) adds
// the rest.
const char* const schema_sql = R"sql(
CREATE TABLE IF NOT EXISTS stsculpt_schema (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS users (
  name TEXT PRIMARY KEY,
  token_hash TEXT NOT NULL UNIQUE,
  admin INTEGER NOT NULL DEFAULT 0 CHECK (admin IN (0, 1)),
  created_unix BIGINT NOT NULL
);
CREATE TABLE IF NOT EXISTS items (
  seq BIGINT GENERATED ALWAYS AS IDENTITY,
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL REFERENCES users(name),
  name TEXT NOT NULL CHECK (length(name) > 0),
  name_folded TEXT NOT NULL,
  visibility TEXT NOT NULL CHECK (visibility IN ('private', 'shared')),
  clip_sha256 TEXT NOT NULL,
  clip_bytes BIGINT NOT NULL,
  thumbnail_sha256 TEXT NOT NULL DEFAULT '',
  thumbnail_bytes BIGINT NOT NULL DEFAULT 0,
  created_unix BIGINT NOT NULL
);
)sql";

// "relation already exists, skipping" and similar notices are expected; libpq would print them.
void ignore_notice(void*, const char*) {}

class Result {
public:
    explicit Result(PGresult* result) : result_(result) {}
    ~Result() { PQclear(result_); }
    Result(const Result&) = delete;
    Result& operator=(const Result&) = delete;
    PGresult* get() const { return result_; }

private:
    PGresult* result_;
};

class PostgresConnection final : public SqlConnection {
public:
    /// `flush_commits` false: this session's commits return before PostgreSQL has flushed its
    /// WAL (synchronous_commit=off), which a crash of this process cannot undo.
    explicit PostgresConnection(const std::string& uri, bool flush_commits = true) : conn_(PQconnectdb(uri.c_str())) {
        if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
            const std::string why = conn_ ? PQerrorMessage(conn_) : "out of memory";
            PQfinish(conn_);
            throw Error("cannot connect to the library database: " + why);
        }
        PQsetNoticeProcessor(conn_, ignore_notice, nullptr);
        if (!flush_commits) {
            try {
                run("SET synchronous_commit = off", {});
            } catch (...) {
                PQfinish(conn_);
                throw;
            }
        }
    }
    ~PostgresConnection() override { PQfinish(conn_); }
    PostgresConnection(const PostgresConnection&) = delete;
    PostgresConnection& operator=(const PostgresConnection&) = delete;

    /// Runs constant SQL, possibly several statements, without parameters (schema only).
    void exec_script(const char* sql) {
        Result result(PQexec(conn_, sql));
        check(result.get(), "script");
    }

    std::vector<SqlRow> run(const std::string& sql, std::initializer_list<SqlParam> params) override {
        std::vector<std::string> texts;
        texts.reserve(params.size());
        for (const SqlParam& param : params) {
            if (const auto* text = std::get_if<std::string>(&param)) {
                texts.push_back(*text);
            } else {
                texts.push_back(std::to_string(std::get<std::int64_t>(param)));
            }
        }
        std::vector<const char*> values;
        values.reserve(texts.size());
        for (const std::string& text : texts) values.push_back(text.c_str());
        // Types are left to the server to infer from the columns; text format in and out.
        Result result(PQexecParams(conn_, sql.c_str(), static_cast<int>(values.size()), nullptr, values.data(), nullptr,
                                   nullptr, 0));
        check(result.get(), "query");
        std::vector<SqlRow> rows;
        const int count = PQntuples(result.get());
        const int columns = PQnfields(result.get());
        rows.reserve(static_cast<std::size_t>(count));
        for (int r = 0; r < count; ++r) {
            SqlRow row(static_cast<std::size_t>(columns));
            for (int c = 0; c < columns; ++c) {
                if (!PQgetisnull(result.get(), r, c)) {
                    row[static_cast<std::size_t>(c)].assign(PQgetvalue(result.get(), r, c),
                                                            static_cast<std::size_t>(PQgetlength(result.get(), r, c)));
                }
            }
            rows.push_back(std::move(row));
        }
        return rows;
    }

    void begin(bool write) override {
        // Writers rely on unique constraints and row checks inside the transaction; readers get
        // one snapshot for an item and its tags.
        run(write ? "BEGIN" : "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY", {});
    }
    void commit() override { run("COMMIT", {}); }
    void rollback() noexcept override {
        if (PQtransactionStatus(conn_) != PQTRANS_IDLE) {
            Result ignored(PQexec(conn_, "ROLLBACK"));
        }
    }
    void lock_blobs() override { run(blob_lock_sql, {}); }
    void unlock_blobs() noexcept override {
        // If this fails the connection is broken, and closing it releases the lock.
        Result ignored(PQexec(conn_, blob_unlock_sql));
    }
    // PostgreSQL has no cheap whole-database check; the shared referential and file checks run
    // in SqlLibrary::check_integrity. This confirms the server answers and the schema is ours.
    bool database_integrity() override {
        const auto rows = run("SELECT version FROM stsculpt_schema", {});
        return rows.size() == 1 && rows[0].at(0) == std::to_string(schema_version);
    }
    bool healthy() const override {
        return PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) == PQTRANS_IDLE;
    }

private:
    void check(PGresult* result, const char* what) {
        const ExecStatusType status = result ? PQresultStatus(result) : PGRES_FATAL_ERROR;
        if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return;
        const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
        const std::string message = std::string("library database (") + what +
                                    "): " + (result ? PQresultErrorMessage(result) : PQerrorMessage(conn_));
        // 23505 unique_violation: a name or key that is taken, the caller's problem.
        if (state && std::string(state) == "23505") throw UsageError(message);
        throw Error(message);
    }

    PGconn* conn_;
};

void create_schema(const std::string& uri) {
    PostgresConnection db(uri);
    db.begin(true);
    try {
        // Replicas starting together would otherwise race on CREATE TABLE IF NOT EXISTS.
        db.run(schema_lock_sql, {});
        db.exec_script(schema_sql);
        db.exec_script(shared_schema_sql);
        // Version 1 had the library alone; the session tables are new in 2, their feature names
        // in 3.
        const auto versions = db.run("SELECT version FROM stsculpt_schema", {});
        db.exec_script(session_schema_sql);
        if (!versions.empty() && versions[0].at(0) == "2") db.exec_script(session_schema_2_to_3_sql);
        if (versions.empty()) {
            db.run("INSERT INTO stsculpt_schema (version) VALUES ($1)", {std::int64_t{schema_version}});
        } else if (std::stoi(versions[0].at(0)) > schema_version) {
            throw Error("library database has schema version " + versions[0][0] + ", newer than this server's " +
                        std::to_string(schema_version));
        } else if (std::stoi(versions[0].at(0)) < schema_version) {
            db.run("UPDATE stsculpt_schema SET version = $1", {std::int64_t{schema_version}});
        }
        db.commit();
    } catch (...) {
        db.rollback();
        throw;
    }
}

/// The connection on which this process holds its instance lock, also used to ask whether
/// another instance still holds its own.
class Presence {
public:
    Presence(const std::string& uri, std::int64_t instance) : connection_(uri) {
        connection_.run("SELECT pg_advisory_lock(CAST($1 AS INTEGER), CAST($2 AS INTEGER))", {instance_lock_space, instance});
    }
    bool alive(std::int64_t instance) noexcept {
        std::lock_guard lock(mutex_);
        try {
            const auto rows = connection_.run("SELECT pg_try_advisory_lock(CAST($1 AS INTEGER), CAST($2 AS INTEGER))",
                                              {instance_lock_space, instance});
            if (rows.at(0).at(0) != "t") return true;  // its process holds it
            connection_.run("SELECT pg_advisory_unlock(CAST($1 AS INTEGER), CAST($2 AS INTEGER))", {instance_lock_space, instance});
            return false;
        } catch (const std::exception&) {
            return true;  // cannot tell: fail nothing
        }
    }

private:
    std::mutex mutex_;
    PostgresConnection connection_;
};

} // namespace
} // namespace stsculpt::server

namespace stsculpt::server::storage {

std::shared_ptr<const Database> open_postgres_database(const std::string& uri, const std::filesystem::path& state_dir,
                                                       CommitSync sessions) {
    if (uri.rfind("postgresql://", 0) != 0 && uri.rfind("postgres://", 0) != 0) {
        throw UsageError("a PostgreSQL library needs a postgresql:// URI");
    }
    std::error_code ec;
    std::filesystem::create_directories(state_dir, ec);
    if (ec) throw IoError("cannot create state directory " + state_dir.string() + ": " + ec.message());
    create_schema(uri);
    auto db = std::make_shared<Database>();
    std::random_device random;
    db->instance = std::uniform_int_distribution<std::int64_t>(1, 0x7fffffff)(random);
    auto presence = std::make_shared<Presence>(uri, db->instance);
    db->library = [uri] { return std::make_unique<PostgresConnection>(uri, true); };
    const bool flush = sessions == CommitSync::full;
    db->sessions = [uri, flush] { return std::make_unique<PostgresConnection>(uri, flush); };
    db->state_dir = state_dir;
    db->stale_temporaries = stale_temporaries_after;
    db->shared = true;
    db->instance_alive = [presence](std::int64_t instance) { return presence->alive(instance); };
    return db;
}

} // namespace stsculpt::server::storage

namespace stsculpt::server {

std::unique_ptr<LibraryStore> open_postgres_library(const std::string& uri, const std::string& state_dir) {
    return storage::open_library_store(storage::open_postgres_database(uri, state_dir, storage::CommitSync::full));
}

} // namespace stsculpt::server
