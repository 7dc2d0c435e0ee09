#pragma once
/// \file database.h
/// \brief The state's database, opened once per server and shared by its two stores: the feature
///        library (library_store.h) and the saved editing sessions (session_store.h). SQLite in the
///        state directory (`library.sqlite3`, WAL, the directory locked to one process) or
///        PostgreSQL (replicas share it, and a shared state directory).
///
/// Schema version 2: the library's tables (users, items, item_tags) and the sessions' (session_*);
/// a database of version 1 is brought to 2 when opened, one of a newer version is refused.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "storage/library_store.h"
#include "storage/sql_connection.h"

namespace stsculpt::server::storage {

/// When a saved session's commit counts as done (--edit-sync).
enum class CommitSync {
    /// Written to the operating system: it survives the server's crash or kill -9; a power cut or a
    /// kernel crash may lose the last commits but leaves the database consistent (SQLite WAL with
    /// synchronous=NORMAL, PostgreSQL synchronous_commit=off).
    normal,
    /// Also flushed to the disk before the answer (synchronous=FULL; PostgreSQL's own setting).
    full,
};

struct Database {
    /// Connections for the library: every commit flushed to disk (it has always been so).
    SqlConnector library;
    /// Connections for the saved sessions, committing as CommitSync says.
    SqlConnector sessions;
    std::filesystem::path state_dir;
    /// How old a temporary file must be before a start removes it (clip_files.h): 0 when this
    /// process owns the state directory (SQLite), an hour when replicas may share it.
    std::chrono::seconds stale_temporaries{0};
    /// True for PostgreSQL: other replicas may write the same rows.
    bool shared = false;
    /// This process, as it signs the jobs it runs (session_jobs.instance).
    std::int64_t instance = 0;
    /// Whether the process that signed `instance` still runs, so that a job it left unfinished
    /// is still its own: SQLite, never for another instance (this process owns the directory);
    /// PostgreSQL, while that process holds its advisory lock. Thread-safe; never throws (a
    /// database it cannot ask counts as alive, so nothing is failed by mistake).
    std::function<bool(std::int64_t instance)> instance_alive;
};

/// \throw IoError when the state directory cannot be created, Error when the database cannot be
///        opened or another server holds the directory.
std::shared_ptr<const Database> open_sqlite_database(const std::filesystem::path& state_dir,
                                                     CommitSync sessions = CommitSync::normal);
/// \throw UsageError for a URI that is not postgresql://, Error when the database is unreachable.
std::shared_ptr<const Database> open_postgres_database(const std::string& uri, const std::filesystem::path& state_dir,
                                                       CommitSync sessions = CommitSync::normal);

/// The library on an open database (it keeps `database` alive).
std::unique_ptr<LibraryStore> open_library_store(std::shared_ptr<const Database> database);

} // namespace stsculpt::server::storage
