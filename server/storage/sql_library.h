#pragma once
/// \file sql_library.h
/// \brief The LibraryStore logic written once over a minimal SQL connection interface, so that the
///        SQLite and PostgreSQL stores run the same statements and behave the same.
///
/// Each backend supplies connections (sql_connection.h), its transaction statements, its integrity
/// check and a blob lock.

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <string>
#include <variant>
#include <vector>

#include "storage/clip_files.h"
#include "storage/sql_connection.h"
#include "storage/library_store.h"

namespace stsculpt::server::storage {

/// The shared implementation of LibraryStore. Connections come from a small pool (at most
/// `max_connections` open at once; a caller waits for a free one), created on demand. Temporary
/// blob files older than `stale_temporaries` are removed at construction (see ClipFiles).
/// Stores, tables and the state directory: storage/database.h.
class SqlLibrary final : public LibraryStore {
public:
    SqlLibrary(SqlConnector connector, std::size_t max_connections, const std::filesystem::path& state_dir,
               std::chrono::seconds stale_temporaries);
    ~SqlLibrary() override;

    std::optional<std::string> ensure_admin(const std::string& token) override;
    std::string create_user(const std::string& name) override;
    std::optional<User> authenticate(const std::string& token) override;
    LibraryItem add_item(const std::string& owner, const std::string& name, const std::vector<std::string>& tags,
                         Visibility visibility, const std::vector<std::byte>& clip_file,
                         const std::vector<std::byte>& thumbnail_png) override;
    std::vector<LibraryItem> list_items(const std::string& user, const LibraryQuery& query) override;
    LibraryItem get_item(const std::string& user, const std::string& id) override;
    std::vector<std::byte> clip_file(const std::string& user, const std::string& id) override;
    std::vector<std::byte> thumbnail(const std::string& user, const std::string& id) override;
    LibraryItem update_item(const std::string& user, const std::string& id, const LibraryItemUpdate& update) override;
    void delete_item(const std::string& user, const std::string& id) override;
    bool check_integrity() override;

private:
    /// An item row with the columns LibraryItem does not expose.
    struct Row {
        LibraryItem item;
        std::string thumbnail_sha;
        std::uint64_t thumbnail_bytes = 0;
    };

    static Row read_row(const SqlRow& r);

    Row load_visible(SqlConnection& db, const std::string& user, const std::string& id);
    void remove_if_unreferenced(SqlConnection& db, const std::string& clip_sha, const std::string& thumbnail_sha);

    ClipFiles files_;  // before the pool: a bad state directory fails before a connection opens
    SqlPool pool_;
};

/// The part of the library schema that both databases write the same way, run after each
/// backend's own `users` and `items` tables (whose integer column types differ): the item
/// indexes and the tags table.
inline constexpr const char* shared_schema_sql = R"sql(
CREATE INDEX IF NOT EXISTS items_owner ON items(owner);
CREATE INDEX IF NOT EXISTS items_clip ON items(clip_sha256);
CREATE INDEX IF NOT EXISTS items_thumbnail ON items(thumbnail_sha256);
CREATE TABLE IF NOT EXISTS item_tags (
  item_id TEXT NOT NULL REFERENCES items(id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  tag TEXT NOT NULL,
  tag_folded TEXT NOT NULL,
  PRIMARY KEY (item_id, tag)
);
CREATE INDEX IF NOT EXISTS item_tags_tag ON item_tags(tag);
)sql";

/// The name given to the admin user that ensure_admin() creates.
inline constexpr const char* admin_user_name = "admin";

} // namespace stsculpt::server::storage
