#include "storage/sql_library.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <span>
#include <utility>

#include "storage/database.h"
#include "storage/server_errors.h"
#include "storage/token_hash.h"

namespace stsculpt::server::storage {
namespace {

constexpr std::size_t max_user_name = 64;
constexpr std::size_t max_item_name = 200;
constexpr std::size_t max_tag = 64;
constexpr std::size_t max_tags = 32;
// Longer than any token we issue or an operator would choose; bounds the work of hashing junk.
constexpr std::size_t max_token = 1024;

std::int64_t unix_now() {
    return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::int64_t to_int(const std::string& text) {
    try {
        return std::stoll(text);
    } catch (const std::exception&) {
        throw Error("library database holds a non-integer where a number belongs: '" + text + "'");
    }
}

bool has_control_characters(const std::string& text) {
    return std::any_of(text.begin(), text.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return u < 0x20 || u == 0x7f;
    });
}

/// Item ids are URL-safe (new_item_id); anything else names no item. Checked before the query
/// because PostgreSQL refuses a parameter that is not UTF-8 (a storage fault) where SQLite
/// finds no row, and both must answer alike.
void check_item_id(const std::string& id) {
    const auto url_safe = [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    };
    if (id.empty() || id.size() > 64 || !std::all_of(id.begin(), id.end(), url_safe)) {
        throw NotFoundError("no library item with the id '" + id.substr(0, 64) + "'");
    }
}

void check_user_name(const std::string& name) {
    if (name.empty() || name.size() > max_user_name) {
        throw UsageError("user name must have 1 to " + std::to_string(max_user_name) + " characters");
    }
    const auto allowed = [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
               c == '-';
    };
    if (!std::all_of(name.begin(), name.end(), allowed) || name.front() == '.' || name.front() == '-') {
        throw UsageError("user name '" + name + "' may hold only letters, digits, '.', '_' and '-' (not first)");
    }
}

/// ASCII case folding, done here rather than with SQL lower() so that both databases fold alike
/// whatever their collation.
std::string fold(std::string text) {
    for (char& c : text) {
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    }
    return text;
}

/// A LIKE pattern matching `text` as a literal substring (with ESCAPE '\').
std::string contains_pattern(const std::string& text) {
    std::string out = "%";
    for (const char c : text) {
        if (c == '\\' || c == '%' || c == '_') out += '\\';
        out += c;
    }
    return out + "%";
}

const char* visibility_text(Visibility visibility) {
    switch (visibility) {
    case Visibility::private_item: return "private";
    case Visibility::shared: return "shared";
    }
    throw UsageError("unknown visibility value " + std::to_string(static_cast<int>(visibility)));
}

Visibility parse_visibility(const std::string& text) {
    if (text == "private") return Visibility::private_item;
    if (text == "shared") return Visibility::shared;
    throw Error("library database holds an unknown visibility '" + text + "'");
}

void check_item_name(const std::string& name) {
    if (name.empty() || name.size() > max_item_name || has_control_characters(name)) {
        throw UsageError("item name must have 1 to " + std::to_string(max_item_name) +
                         " bytes and no control characters");
    }
}

std::vector<std::string> checked_tags(const std::vector<std::string>& tags) {
    std::vector<std::string> out;
    for (const std::string& tag : tags) {
        if (tag.empty() || tag.size() > max_tag || has_control_characters(tag)) {
            throw UsageError("a tag must have 1 to " + std::to_string(max_tag) + " bytes and no control characters");
        }
        // Repeating a tag carries no meaning; keeping the first keeps the caller's order.
        if (std::find(out.begin(), out.end(), tag) == out.end()) out.push_back(tag);
    }
    if (out.size() > max_tags) throw UsageError("at most " + std::to_string(max_tags) + " tags per item");
    return out;
}

/// The tag rows of an item, in the caller's order (inside the caller's write transaction).
void insert_tags(SqlConnection& db, const std::string& id, const std::vector<std::string>& tags) {
    for (std::size_t i = 0; i < tags.size(); ++i) {
        db.run("INSERT INTO item_tags (item_id, position, tag, tag_folded) VALUES ($1, $2, $3, $4)",
               {id, static_cast<std::int64_t>(i), tags[i], fold(tags[i])});
    }
}

// The columns every item query selects, in the order read_item() expects.
const std::string item_columns =
    "i.id, i.owner, i.name, i.visibility, i.clip_sha256, i.clip_bytes, i.thumbnail_sha256, i.thumbnail_bytes, "
    "i.created_unix";

// The items a user may see ($1) that match the query ($2 text or '', $3 its LIKE pattern, $4 tag or '').
const std::string visible_matching =
    " FROM items i WHERE (i.owner = $1 OR i.visibility = 'shared')"
    " AND (CAST($2 AS TEXT) = '' OR i.name_folded LIKE $3 ESCAPE '\\'"
    "      OR EXISTS (SELECT 1 FROM item_tags t WHERE t.item_id = i.id AND t.tag_folded LIKE $3 ESCAPE '\\'))"
    " AND (CAST($4 AS TEXT) = '' OR EXISTS (SELECT 1 FROM item_tags t WHERE t.item_id = i.id AND t.tag = $4))";

const std::string list_items_sql = "SELECT " + item_columns + visible_matching + " ORDER BY i.created_unix DESC, i.seq DESC";
const std::string list_tags_sql = "SELECT t.item_id, t.tag FROM item_tags t WHERE t.item_id IN (SELECT i.id" +
                                  visible_matching + ") ORDER BY t.item_id, t.position";
const std::string get_item_sql = "SELECT " + item_columns + " FROM items i WHERE i.id = $1";
const std::string get_tags_sql = "SELECT tag FROM item_tags WHERE item_id = $1 ORDER BY position";

using Transaction = SqlTransaction;
using BlobLock = SqlBlobLock;

} // namespace

SqlLibrary::Row SqlLibrary::read_row(const SqlRow& r) {
    if (r.size() != 9) throw Error("library query returned an unexpected number of columns");
    SqlLibrary::Row row;
    row.item.id = r[0];
    row.item.owner = r[1];
    row.item.name = r[2];
    row.item.visibility = parse_visibility(r[3]);
    row.item.clip_sha256 = r[4];
    row.item.clip_bytes = static_cast<std::uint64_t>(to_int(r[5]));
    row.thumbnail_sha = r[6];
    row.thumbnail_bytes = static_cast<std::uint64_t>(to_int(r[7]));
    row.item.created_unix = to_int(r[8]);
    return row;
}

SqlLibrary::SqlLibrary(SqlConnector connector, std::size_t max_connections, const std::filesystem::path& state_dir,
                       std::chrono::seconds stale_temporaries)
    : files_(state_dir, stale_temporaries), pool_(std::move(connector), max_connections) {}

SqlLibrary::~SqlLibrary() = default;

std::optional<std::string> SqlLibrary::ensure_admin(const std::string& token) {
    if (token.size() > max_token) throw UsageError("admin token too long");
    SqlPool::Lease db = pool_.acquire();
    Transaction tx(*db, true);
    const auto admins = db->run("SELECT name FROM users WHERE admin = 1 ORDER BY name LIMIT 1", {});
    std::optional<std::string> issued;
    if (token.empty()) {
        if (!admins.empty()) return std::nullopt;
        issued = new_token();
        db->run("INSERT INTO users (name, token_hash, admin, created_unix) VALUES ($1, $2, 1, $3)",
                {std::string(admin_user_name), token_hash(*issued), unix_now()});
    } else if (admins.empty()) {
        db->run("INSERT INTO users (name, token_hash, admin, created_unix) VALUES ($1, $2, 1, $3)",
                {std::string(admin_user_name), token_hash(token), unix_now()});
    } else {
        // The flag is authoritative: a restart with a new --admin-token must not leave the old one valid.
        db->run("UPDATE users SET token_hash = $1 WHERE name = $2", {token_hash(token), admins.front().at(0)});
    }
    tx.commit();
    return issued;
}

std::string SqlLibrary::create_user(const std::string& name) {
    check_user_name(name);
    const std::string token = new_token();
    SqlPool::Lease db = pool_.acquire();
    Transaction tx(*db, true);
    if (!db->run("SELECT 1 FROM users WHERE name = $1", {name}).empty()) {
        throw ConflictError("user name '" + name + "' is taken");
    }
    try {
        db->run("INSERT INTO users (name, token_hash, admin, created_unix) VALUES ($1, $2, 0, $3)",
                {name, token_hash(token), unix_now()});
    } catch (const UsageError&) {
        // Another replica inserted the same name between our check and our insert.
        throw ConflictError("user name '" + name + "' is taken");
    }
    tx.commit();
    return token;
}

std::optional<User> SqlLibrary::authenticate(const std::string& token) {
    if (token.empty() || token.size() > max_token) return std::nullopt;
    const std::string presented = token_hash(token);
    SqlPool::Lease db = pool_.acquire();
    // The lookup by hash is an index search on a digest the caller cannot steer, so its timing
    // reveals nothing useful; the final comparison is constant-time all the same.
    const auto rows = db->run("SELECT name, admin, token_hash FROM users WHERE token_hash = $1", {presented});
    if (rows.size() != 1 || !constant_time_equal(rows[0].at(2), presented)) return std::nullopt;
    return User{.name = rows[0].at(0), .admin = rows[0].at(1) == "1"};
}

LibraryItem SqlLibrary::add_item(const std::string& owner, const std::string& name,
                                 const std::vector<std::string>& tags, Visibility visibility,
                                 const std::vector<std::byte>& clip_file, const std::vector<std::byte>& thumbnail_png) {
    // Every argument is checked before anything is written, so a bad call leaves no file behind.
    if (owner.empty()) throw UsageError("an item needs an owner");
    check_item_name(name);
    const std::vector<std::string> clean_tags = checked_tags(tags);
    const std::string visibility_name = visibility_text(visibility);
    if (clip_file.empty()) throw UsageError("an item needs a clip file");

    SqlPool::Lease db = pool_.acquire();
    BlobLock blobs(*db);
    // Blobs first, row second: a committed row always names complete files.
    const std::string clip_sha = files_.store(BlobKind::clip, clip_file);
    std::string thumbnail_sha;
    LibraryItem item;
    try {
        if (!thumbnail_png.empty()) thumbnail_sha = files_.store(BlobKind::thumbnail, thumbnail_png);
        Transaction tx(*db, true);
        if (db->run("SELECT 1 FROM users WHERE name = $1", {owner}).empty()) {
            throw NotFoundError("unknown user '" + owner + "'");
        }
        item = LibraryItem{.id = new_item_id(),
                           .owner = owner,
                           .name = name,
                           .tags = clean_tags,
                           .visibility = visibility,
                           .clip_sha256 = clip_sha,
                           .clip_bytes = clip_file.size(),
                           .created_unix = unix_now()};
        db->run("INSERT INTO items (id, owner, name, name_folded, visibility, clip_sha256, clip_bytes, "
                "thumbnail_sha256, thumbnail_bytes, created_unix) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10)",
                {item.id, owner, name, fold(name), std::string(visibility_name), clip_sha,
                 static_cast<std::int64_t>(clip_file.size()), thumbnail_sha,
                 static_cast<std::int64_t>(thumbnail_png.size()), item.created_unix});
        insert_tags(*db, item.id, clean_tags);
        tx.commit();
    } catch (...) {
        // The transaction is rolled back by now; files that no row names must not stay behind.
        try {
            remove_if_unreferenced(*db, clip_sha, thumbnail_sha);
        } catch (const std::exception&) {
            // The original failure is the one to report; an orphan file is harmless (it is reused
            // when the same bytes are added again and removed when their last item is deleted).
        }
        throw;
    }
    return item;
}

void SqlLibrary::remove_if_unreferenced(SqlConnection& db, const std::string& clip_sha,
                                        const std::string& thumbnail_sha) {
    // Called with the blob lock held: no add can be between writing a file and committing its row.
    if (db.run("SELECT count(*) FROM items WHERE clip_sha256 = $1", {clip_sha}).at(0).at(0) == "0") {
        files_.remove(BlobKind::clip, clip_sha);
    }
    if (!thumbnail_sha.empty() &&
        db.run("SELECT count(*) FROM items WHERE thumbnail_sha256 = $1", {thumbnail_sha}).at(0).at(0) == "0") {
        files_.remove(BlobKind::thumbnail, thumbnail_sha);
    }
}

std::vector<LibraryItem> SqlLibrary::list_items(const std::string& user, const LibraryQuery& query) {
    const std::string text = fold(query.text);
    const std::string pattern = contains_pattern(text);
    SqlPool::Lease db = pool_.acquire();
    // Items and their tags from one snapshot, so a concurrent write cannot pair an item with
    // another state's tags.
    Transaction tx(*db, false);
    const auto item_rows = db->run(list_items_sql, {user, text, pattern, query.tag});
    const auto tag_rows = db->run(list_tags_sql, {user, text, pattern, query.tag});
    tx.commit();
    std::map<std::string, std::vector<std::string>> tags_by_item;
    for (const SqlRow& r : tag_rows) tags_by_item[r.at(0)].push_back(r.at(1));
    std::vector<LibraryItem> items;
    items.reserve(item_rows.size());
    for (const SqlRow& r : item_rows) {
        LibraryItem item = read_row(r).item;
        if (auto it = tags_by_item.find(item.id); it != tags_by_item.end()) item.tags = std::move(it->second);
        items.push_back(std::move(item));
    }
    return items;
}

SqlLibrary::Row SqlLibrary::load_visible(SqlConnection& db, const std::string& user, const std::string& id) {
    check_item_id(id);
    Transaction tx(db, false);
    const auto rows = db.run(get_item_sql, {id});
    if (rows.empty()) throw NotFoundError("no library item '" + id + "'");
    Row row = read_row(rows.front());
    if (row.item.owner != user && row.item.visibility != Visibility::shared) {
        throw ForbiddenError("library item '" + id + "' belongs to another user and is not shared");
    }
    for (const SqlRow& r : db.run(get_tags_sql, {id})) row.item.tags.push_back(r.at(0));
    tx.commit();
    return row;
}

LibraryItem SqlLibrary::get_item(const std::string& user, const std::string& id) {
    SqlPool::Lease db = pool_.acquire();
    return load_visible(*db, user, id).item;
}

std::vector<std::byte> SqlLibrary::clip_file(const std::string& user, const std::string& id) {
    SqlPool::Lease db = pool_.acquire();
    const Row row = load_visible(*db, user, id);
    try {
        return files_.read(BlobKind::clip, row.item.clip_sha256);
    } catch (const IoError&) {
        // A delete between reading the row and the file is a vanished item, not a storage fault.
        if (db->run("SELECT 1 FROM items WHERE id = $1", {id}).empty()) throw NotFoundError("no library item '" + id + "'");
        throw;
    }
}

std::vector<std::byte> SqlLibrary::thumbnail(const std::string& user, const std::string& id) {
    SqlPool::Lease db = pool_.acquire();
    const Row row = load_visible(*db, user, id);
    if (row.thumbnail_sha.empty()) throw NotFoundError("library item '" + id + "' has no thumbnail");
    try {
        return files_.read(BlobKind::thumbnail, row.thumbnail_sha);
    } catch (const IoError&) {
        if (db->run("SELECT 1 FROM items WHERE id = $1", {id}).empty()) throw NotFoundError("no library item '" + id + "'");
        throw;
    }
}

LibraryItem SqlLibrary::update_item(const std::string& user, const std::string& id, const LibraryItemUpdate& update) {
    check_item_id(id);
    // Every field is checked before the transaction, so a bad one leaves the item as it was.
    if (update.name) check_item_name(*update.name);
    const std::optional<std::vector<std::string>> clean_tags =
        update.tags ? std::optional(checked_tags(*update.tags)) : std::nullopt;
    const char* visibility_name = update.visibility ? visibility_text(*update.visibility) : nullptr;
    SqlPool::Lease db = pool_.acquire();
    {
        Transaction tx(*db, true);
        const auto rows = db->run("SELECT owner FROM items WHERE id = $1", {id});
        if (rows.empty()) throw NotFoundError("no library item '" + id + "'");
        if (rows[0].at(0) != user) throw ForbiddenError("only the owner may change library item '" + id + "'");
        if (update.name) db->run("UPDATE items SET name = $1, name_folded = $2 WHERE id = $3", {*update.name, fold(*update.name), id});
        if (visibility_name) db->run("UPDATE items SET visibility = $1 WHERE id = $2", {std::string(visibility_name), id});
        if (clean_tags) {
            db->run("DELETE FROM item_tags WHERE item_id = $1", {id});
            insert_tags(*db, id, *clean_tags);
        }
        tx.commit();
    }
    return load_visible(*db, user, id).item;
}

void SqlLibrary::delete_item(const std::string& user, const std::string& id) {
    check_item_id(id);
    SqlPool::Lease db = pool_.acquire();
    std::string clip_sha;
    std::string thumbnail_sha;
    {
        Transaction tx(*db, true);
        const auto rows = db->run("SELECT owner, clip_sha256, thumbnail_sha256 FROM items WHERE id = $1", {id});
        if (rows.empty()) throw NotFoundError("no library item '" + id + "'");
        if (rows[0].at(0) != user) throw ForbiddenError("only the owner may delete library item '" + id + "'");
        clip_sha = rows[0].at(1);
        thumbnail_sha = rows[0].at(2);
        // Tags go explicitly rather than through ON DELETE CASCADE, which SQLite only honours when
        // foreign keys are switched on for the connection.
        db->run("DELETE FROM item_tags WHERE item_id = $1", {id});
        db->run("DELETE FROM items WHERE id = $1", {id});
        tx.commit();
    }
    // After the commit: the row is gone whatever happens to the files, and an add that reuses the
    // same bytes holds the blob lock until its own row is committed, so the count below sees it.
    BlobLock blobs(*db);
    remove_if_unreferenced(*db, clip_sha, thumbnail_sha);
}

bool SqlLibrary::check_integrity() {
    SqlPool::Lease db = pool_.acquire();
    if (!db->database_integrity()) return false;
    Transaction tx(*db, false);
    const auto orphans = db->run(
        "SELECT (SELECT count(*) FROM items i WHERE NOT EXISTS (SELECT 1 FROM users u WHERE u.name = i.owner)) + "
        "(SELECT count(*) FROM item_tags t WHERE NOT EXISTS (SELECT 1 FROM items i WHERE i.id = t.item_id))",
        {});
    if (orphans.at(0).at(0) != "0") return false;
    const auto blobs = db->run("SELECT clip_sha256, clip_bytes, thumbnail_sha256, thumbnail_bytes FROM items", {});
    tx.commit();
    for (const SqlRow& r : blobs) {
        if (!is_sha256_hex(r.at(0)) || !files_.present(BlobKind::clip, r[0], static_cast<std::uint64_t>(to_int(r.at(1))))) {
            return false;
        }
        if (!r.at(2).empty() &&
            (!is_sha256_hex(r[2]) || !files_.present(BlobKind::thumbnail, r[2], static_cast<std::uint64_t>(to_int(r.at(3)))))) {
            return false;
        }
    }
    return true;
}

std::unique_ptr<LibraryStore> open_library_store(std::shared_ptr<const Database> database) {
    constexpr std::size_t pool_size = 4;
    SqlConnector connector = [database] { return database->library(); };
    return std::make_unique<SqlLibrary>(std::move(connector), pool_size, database->state_dir, database->stale_temporaries);
}

} // namespace stsculpt::server::storage
