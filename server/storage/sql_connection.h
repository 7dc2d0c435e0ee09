#pragma once
/// \file sql_connection.h
/// \brief The minimal SQL interface both stores (the library, the saved sessions) are written
///        against, so that SQLite and PostgreSQL run the same statements: connections, a small
///        pool of them, and a transaction that rolls back unless committed.
///
/// Statements use `$1, $2, ...` placeholders (PostgreSQL's form; SQLite accepts them as named
/// parameters) and only SQL that both databases understand; values are always bound, never
/// pasted into the text.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <string>
#include <variant>
#include <vector>

namespace stsculpt::server::storage {

/// A bound parameter: text or a 64-bit integer.
using SqlParam = std::variant<std::string, std::int64_t>;
/// A result row, every column as text (integers in decimal; NULL as an empty string).
using SqlRow = std::vector<std::string>;

/// One database connection, used by one thread at a time (the pool guarantees it).
class SqlConnection {
public:
    virtual ~SqlConnection() = default;
    /// Runs one statement with `params` bound to `$1..$n` and returns its rows.
    /// \throw UsageError for a unique-constraint violation (a name or key that is taken),
    ///        stsculpt::Error for every other database failure.
    virtual std::vector<SqlRow> run(const std::string& sql, std::initializer_list<SqlParam> params) = 0;
    /// Starts a transaction: `write` takes the write lock at once (so a check and the write that
    /// follows it cannot interleave with another writer); otherwise a consistent read snapshot.
    virtual void begin(bool write) = 0;
    virtual void commit() = 0;
    /// Never throws; a broken connection is reported by healthy() afterwards.
    virtual void rollback() noexcept = 0;
    /// Serialises blob writes and unreferenced-blob removal among all users of this database
    /// (see blob_reference_mutex()). unlock_blobs() never throws.
    virtual void lock_blobs() = 0;
    virtual void unlock_blobs() noexcept = 0;
    /// The database's own integrity check (SQLite `PRAGMA integrity_check`); true when it passes.
    virtual bool database_integrity() = 0;
    /// False when the connection must not be reused (broken, or stuck inside a transaction).
    virtual bool healthy() const = 0;
};

/// Opens a new connection. \throw stsculpt::Error.
using SqlConnector = std::function<std::unique_ptr<SqlConnection>()>;

/// Connections created on demand, at most `max_connections` open at once (a caller waits for a
/// free one); a connection returned unhealthy is closed. Thread-safe.
class SqlPool {
public:
    /// Opens one connection at once, so that a bad URI or an unreadable database fails here.
    SqlPool(SqlConnector connector, std::size_t max_connections);

    /// A pooled connection, returned to the pool (or closed when unhealthy) on destruction.
    class Lease {
    public:
        Lease(SqlPool& owner, std::unique_ptr<SqlConnection> connection)
            : owner_(&owner), connection_(std::move(connection)) {}
        Lease(Lease&& other) noexcept = default;
        Lease(const Lease&) = delete;
        Lease& operator=(const Lease&) = delete;
        Lease& operator=(Lease&&) = delete;
        ~Lease() {
            if (connection_) owner_->release(std::move(connection_));
        }
        SqlConnection& operator*() const { return *connection_; }
        SqlConnection* operator->() const { return connection_.get(); }

    private:
        SqlPool* owner_;
        std::unique_ptr<SqlConnection> connection_;
    };

    /// \throw stsculpt::Error when a new connection cannot be opened.
    Lease acquire();

private:
    void release(std::unique_ptr<SqlConnection> connection);

    SqlConnector connector_;
    std::size_t max_connections_;
    std::mutex mutex_;
    std::condition_variable ready_;
    std::vector<std::unique_ptr<SqlConnection>> idle_;
    std::size_t open_ = 0;
};

/// Rolls back unless committed, so that every early exit and exception leaves the database as it was.
class SqlTransaction {
public:
    SqlTransaction(SqlConnection& db, bool write) : db_(db) { db_.begin(write); }
    ~SqlTransaction() {
        if (!done_) db_.rollback();
    }
    SqlTransaction(const SqlTransaction&) = delete;
    SqlTransaction& operator=(const SqlTransaction&) = delete;
    void commit() {
        db_.commit();
        done_ = true;
    }

private:
    SqlConnection& db_;
    bool done_ = false;
};

/// Holds the blob lock of a connection (SqlConnection::lock_blobs) for a scope.
class SqlBlobLock {
public:
    explicit SqlBlobLock(SqlConnection& db) : db_(db) { db_.lock_blobs(); }
    ~SqlBlobLock() { db_.unlock_blobs(); }
    SqlBlobLock(const SqlBlobLock&) = delete;
    SqlBlobLock& operator=(const SqlBlobLock&) = delete;

private:
    SqlConnection& db_;
};

/// A column read back as an integer. \throw stsculpt::Error naming `what` for anything else.
std::int64_t sql_integer(const std::string& text, const char* what);

} // namespace stsculpt::server::storage
