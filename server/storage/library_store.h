#pragma once
/// \file library_store.h
/// \brief Users and the shared feature library behind one interface, with two implementations:
///        SQLite in the state directory (the embedded default) and PostgreSQL through libpq (for
///        several server replicas sharing one library). Same behaviour, same test suite.
///
/// Errors: NotFoundError for unknown ids or names, UsageError for invalid arguments (empty names,
/// unknown visibility), ForbiddenError for another user's private item, stsculpt::Error for storage
/// faults. A failed call changes nothing (every write is one transaction; clip files are written
/// to a temporary name, fsynced and renamed before the row that names them is committed).
///
/// Thread safety: every member function may be called concurrently.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "storage/server_errors.h"
#include "stsculpt/error.h"

namespace stsculpt::server {

struct User {
    std::string name;
    bool admin = false;
};

enum class Visibility { private_item, shared };

struct LibraryItem {
    std::string id;  ///< opaque, URL-safe
    std::string owner;
    std::string name;
    std::vector<std::string> tags;
    Visibility visibility = Visibility::private_item;
    std::string clip_sha256;  ///< content address of the clip file (hex)
    std::uint64_t clip_bytes = 0;
    std::int64_t created_unix = 0;
};

/// The fields of an item its owner may change after saving it; those left empty stay as they are.
struct LibraryItemUpdate {
    std::optional<std::string> name;
    std::optional<std::vector<std::string>> tags;  ///< replaces every tag
    std::optional<Visibility> visibility;
};

struct LibraryQuery {
    std::string text;  ///< case-insensitive (ASCII) substring of the name or a tag; empty matches all
    std::string tag;  ///< exact tag; empty matches all
};

class LibraryStore {
public:
    virtual ~LibraryStore() = default;

    // Users and tokens. Tokens are 32 random bytes (hex), stored as SHA-256 hashes only; lookups
    // hash the presented token and compare in constant time.
    /// Creates the admin user with this token if absent (the token from the flag or environment),
    /// or with a new random token returned when `token` is empty and no admin exists yet
    /// (nullopt when one exists). A non-empty `token` also replaces an existing admin's token, so the
    /// flag stays authoritative across restarts; nullopt is returned then (the caller knows it).
    virtual std::optional<std::string> ensure_admin(const std::string& token) = 0;
    /// Creates a user and returns its token. \throw UsageError (bad or taken name).
    virtual std::string create_user(const std::string& name) = 0;
    /// The user holding this token, or nullopt.
    virtual std::optional<User> authenticate(const std::string& token) = 0;

    // The library. `clip_file` is the bytes of a feature file (already validated by the caller).
    /// Stores the clip (and the thumbnail unless empty) and the item row; the new item is returned.
    /// \throw UsageError (empty owner, name or clip; a name over 200 bytes; an empty tag, one over 64
    ///        bytes or more than 32 tags; control characters; unknown visibility), NotFoundError
    ///        (unknown owner). Repeated tags are kept once, in their first position.
    virtual LibraryItem add_item(const std::string& owner, const std::string& name, const std::vector<std::string>& tags,
                                 Visibility visibility, const std::vector<std::byte>& clip_file,
                                 const std::vector<std::byte>& thumbnail_png) = 0;
    /// The user's own items and every shared item matching the query, newest first.
    virtual std::vector<LibraryItem> list_items(const std::string& user, const LibraryQuery& query) = 0;
    /// \throw NotFoundError; ForbiddenError when private and not the user's.
    virtual LibraryItem get_item(const std::string& user, const std::string& id) = 0;
    virtual std::vector<std::byte> clip_file(const std::string& user, const std::string& id) = 0;
    /// \throw NotFoundError also when the item was added without a thumbnail (empty bytes).
    virtual std::vector<std::byte> thumbnail(const std::string& user, const std::string& id) = 0;
    /// Owner only: changes the fields `update` holds (the clip and thumbnail stay) and returns the item.
    /// \throw UsageError (the rules of add_item for names and tags), NotFoundError, ForbiddenError;
    ///        the item is unchanged after any of them.
    virtual LibraryItem update_item(const std::string& user, const std::string& id, const LibraryItemUpdate& update) = 0;
    /// Owner only. \throw NotFoundError, ForbiddenError.
    virtual void delete_item(const std::string& user, const std::string& id) = 0;
    /// Runs the database's own integrity check; true when it passes.
    virtual bool check_integrity() = 0;
};

/// SQLite database `library.sqlite3` (WAL) and clip files `clips/<sha256>.stsclip` in `state_dir`.
std::unique_ptr<LibraryStore> open_sqlite_library(const std::string& state_dir);
/// PostgreSQL at a libpq connection URI (`postgresql://...`); clip files still live in `state_dir`
/// (a shared volume when several replicas run). Creates its tables when missing.
std::unique_ptr<LibraryStore> open_postgres_library(const std::string& uri, const std::string& state_dir);

} // namespace stsculpt::server
