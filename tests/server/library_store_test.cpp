// One suite, two backends: every case runs against the SQLite store in a temporary state folder
// and against the PostgreSQL store in a throwaway cluster that this file starts itself (initdb +
// pg_ctl on a unix socket in a temporary folder, no TCP: pg_cluster.h). Expected hashes come from the
// `sha256sum` tool, not from the code under test.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pg_cluster.h"
#include "storage/clip_files.h"
#include "storage/library_store.h"

namespace fs = std::filesystem;
using namespace stsculpt;
using namespace stsculpt::server;
using namespace stsculpt::test;

namespace {

std::vector<std::byte> bytes_of(const std::string& text) {
    std::vector<std::byte> out(text.size());
    std::transform(text.begin(), text.end(), out.begin(), [](char c) { return static_cast<std::byte>(c); });
    return out;
}

std::vector<std::byte> random_bytes(std::size_t size, unsigned seed) {
    std::mt19937 rng(seed);
    std::vector<std::byte> out(size);
    for (auto& b : out) b = static_cast<std::byte>(rng() & 0xff);
    return out;
}

/// SHA-256 by the coreutils tool, independent of the store's OpenSSL code.
std::string sha256sum(const std::vector<std::byte>& bytes, const fs::path& scratch) {
    {
        std::ofstream out(scratch, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    }
    const std::string line = capture("sha256sum '" + scratch.string() + "'");
    fs::remove(scratch);
    return line.substr(0, 64);
}


/// `prefix` followed by `n` (appending sidesteps a GCC 12 -Wrestrict false positive on operator+).
std::string numbered(std::string prefix, int n) {
    prefix += std::to_string(n);
    return prefix;
}

std::vector<std::string> names(const std::vector<LibraryItem>& items) {
    std::vector<std::string> out;
    for (const auto& item : items) out.push_back(item.name);
    return out;
}

class LibraryStoreTest : public ::testing::TestWithParam<std::string> {
protected:
    static void TearDownTestSuite() { PgCluster::instance().stop(); }

    void SetUp() override {
        state_dir_ = make_temp_dir("stsculpt-lib");
        if (GetParam() == "postgres") {
            const std::string& why = PgCluster::instance().failure();
            ASSERT_TRUE(why.empty()) << "cannot start the PostgreSQL test cluster: " << why;
            uri_ = PgCluster::instance().new_database();
        }
        store_ = open();
    }

    void TearDown() override {
        store_.reset();
        std::error_code ec;
        fs::remove_all(state_dir_, ec);
    }

    std::unique_ptr<LibraryStore> open() const {
        return GetParam() == "sqlite" ? open_sqlite_library(state_dir_) : open_postgres_library(uri_, state_dir_);
    }

    std::size_t files_in(const std::string& sub) const {
        std::size_t n = 0;
        for (const auto& entry : fs::directory_iterator(fs::path(state_dir_) / sub)) {
            (void)entry;
            ++n;
        }
        return n;
    }

    /// Every byte the database holds about users, read around the store.
    std::string raw_database() const {
        if (GetParam() == "sqlite") {
            return read_text(fs::path(state_dir_) / "library.sqlite3") +
                   read_text(fs::path(state_dir_) / "library.sqlite3-wal");
        }
        return PgCluster::instance().dump(uri_);
    }

    LibraryItem add(const std::string& owner, const std::string& name, std::vector<std::string> tags,
                    Visibility visibility, const std::string& clip = "clip bytes", const std::string& png = "png") {
        return store_->add_item(owner, name, tags, visibility, bytes_of(clip), bytes_of(png));
    }

    std::string state_dir_;
    std::string uri_;
    std::unique_ptr<LibraryStore> store_;
};

TEST_P(LibraryStoreTest, AdminBootstrapWithTokenFromFlag) {
    const std::string flag_token = "automation-token-0123456789";
    EXPECT_FALSE(store_->ensure_admin(flag_token).has_value());
    const auto admin = store_->authenticate(flag_token);
    ASSERT_TRUE(admin.has_value());
    EXPECT_EQ(admin->name, "admin");
    EXPECT_TRUE(admin->admin);
    // An admin exists now, so a start without the flag issues nothing new.
    EXPECT_FALSE(store_->ensure_admin("").has_value());
    EXPECT_TRUE(store_->authenticate(flag_token).has_value());
    // A restart with a different flag value replaces the token.
    EXPECT_FALSE(store_->ensure_admin("another-token-9876543210").has_value());
    EXPECT_FALSE(store_->authenticate(flag_token).has_value());
    EXPECT_TRUE(store_->authenticate("another-token-9876543210").has_value());
}

TEST_P(LibraryStoreTest, AdminBootstrapWithoutTokenIssuesOneOnce) {
    const auto token = store_->ensure_admin("");
    ASSERT_TRUE(token.has_value());
    EXPECT_EQ(token->size(), 64u);
    EXPECT_TRUE(std::all_of(token->begin(), token->end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); }));
    const auto admin = store_->authenticate(*token);
    ASSERT_TRUE(admin.has_value());
    EXPECT_TRUE(admin->admin);
    EXPECT_FALSE(store_->ensure_admin("").has_value());
    EXPECT_TRUE(store_->authenticate(*token).has_value());
}

TEST_P(LibraryStoreTest, CreatedUserTokenAuthenticatesAndAWrongOneDoesNot) {
    const std::string bob = store_->create_user("bob");
    const std::string eve = store_->create_user("eve");
    EXPECT_EQ(bob.size(), 64u);
    EXPECT_NE(bob, eve);
    const auto user = store_->authenticate(bob);
    ASSERT_TRUE(user.has_value());
    EXPECT_EQ(user->name, "bob");
    EXPECT_FALSE(user->admin);
    std::string wrong = bob;
    wrong.back() = wrong.back() == '0' ? '1' : '0';
    EXPECT_FALSE(store_->authenticate(wrong).has_value());
    EXPECT_FALSE(store_->authenticate(std::string(64, '0')).has_value());
    EXPECT_FALSE(store_->authenticate("").has_value());
    EXPECT_EQ(store_->authenticate(eve)->name, "eve");
}

TEST_P(LibraryStoreTest, TokensAreNotStoredInClear) {
    const std::string admin_token = *store_->ensure_admin("");
    const std::string token = store_->create_user("carol-the-user");
    const std::string raw = raw_database();
    // The user name is there, so this really is the database's content...
    EXPECT_NE(raw.find("carol-the-user"), std::string::npos);
    // ...and no token is.
    EXPECT_EQ(raw.find(token), std::string::npos);
    EXPECT_EQ(raw.find(admin_token), std::string::npos);
}

TEST_P(LibraryStoreTest, BadOrDuplicateUserNamesAreRefused) {
    store_->create_user("bob");
    EXPECT_THROW(store_->create_user("bob"), ConflictError);
    EXPECT_THROW(store_->create_user(""), UsageError);
    EXPECT_THROW(store_->create_user("two words"), UsageError);
    EXPECT_THROW(store_->create_user(std::string(65, 'a')), UsageError);
    store_->ensure_admin("");
    EXPECT_THROW(store_->create_user("admin"), ConflictError);
}

TEST_P(LibraryStoreTest, ListShowsOwnAndSharedItemsNewestFirst) {
    store_->create_user("alice");
    store_->create_user("bob");
    const auto before = std::chrono::system_clock::now();
    const LibraryItem a_private = add("alice", "a-private", {"x"}, Visibility::private_item);
    add("alice", "a-shared", {"y", "z"}, Visibility::shared, "shared clip");
    add("bob", "b-private", {}, Visibility::private_item);
    EXPECT_EQ(names(store_->list_items("bob", {})), (std::vector<std::string>{"b-private", "a-shared"}));
    EXPECT_EQ(names(store_->list_items("alice", {})), (std::vector<std::string>{"a-shared", "a-private"}));
    EXPECT_EQ(names(store_->list_items("nobody", {})), (std::vector<std::string>{"a-shared"}));

    const auto listed = store_->list_items("alice", {});
    EXPECT_EQ(listed[0].owner, "alice");
    EXPECT_EQ(listed[0].tags, (std::vector<std::string>{"y", "z"}));
    EXPECT_EQ(listed[0].visibility, Visibility::shared);
    EXPECT_EQ(listed[0].clip_bytes, std::string("shared clip").size());
    EXPECT_EQ(listed[1].id, a_private.id);
    EXPECT_EQ(listed[1].tags, (std::vector<std::string>{"x"}));
    EXPECT_EQ(listed[1].visibility, Visibility::private_item);
    const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(before.time_since_epoch()).count();
    EXPECT_GE(a_private.created_unix, seconds - 1);
    EXPECT_LE(a_private.created_unix, seconds + 60);
    // Ids are URL-safe.
    EXPECT_TRUE(std::all_of(a_private.id.begin(), a_private.id.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)); }));
    EXPECT_GE(a_private.id.size(), 16u);
}

TEST_P(LibraryStoreTest, QueryByTextMatchesNameOrTagCaseInsensitivelyAndByExactTag) {
    store_->create_user("alice");
    store_->create_user("bob");
    add("alice", "Crown Splash", {"splash", "crown"}, Visibility::shared);
    add("alice", "wave crest", {"Ocean"}, Visibility::shared);
    add("alice", "drip", {"splash-small"}, Visibility::shared);
    add("alice", "secret splash", {"splash"}, Visibility::private_item);
    EXPECT_EQ(names(store_->list_items("bob", {.text = "SPLASH"})), (std::vector<std::string>{"drip", "Crown Splash"}));
    EXPECT_EQ(names(store_->list_items("alice", {.text = "SPLASH"})),
              (std::vector<std::string>{"secret splash", "drip", "Crown Splash"}));
    EXPECT_EQ(names(store_->list_items("bob", {.text = "oCeAn"})), (std::vector<std::string>{"wave crest"}));
    EXPECT_EQ(names(store_->list_items("bob", {.tag = "splash"})), (std::vector<std::string>{"Crown Splash"}));
    EXPECT_EQ(names(store_->list_items("bob", {.text = "crest", .tag = "Ocean"})), (std::vector<std::string>{"wave crest"}));
    EXPECT_TRUE(store_->list_items("bob", {.text = "crown", .tag = "Ocean"}).empty());
    // LIKE wildcards in the query are plain characters.
    EXPECT_TRUE(store_->list_items("bob", {.text = "%"}).empty());
    EXPECT_TRUE(store_->list_items("bob", {.text = "w_ve"}).empty());
    EXPECT_EQ(store_->list_items("bob", {}).size(), 3u);
}

TEST_P(LibraryStoreTest, PrivateItemOfAnotherUserIsForbiddenAndUnknownIdIsNotFound) {
    store_->create_user("alice");
    store_->create_user("bob");
    const LibraryItem hidden = add("alice", "hidden", {}, Visibility::private_item);
    const LibraryItem open_item = add("alice", "open", {"t"}, Visibility::shared);
    EXPECT_THROW(store_->get_item("bob", hidden.id), ForbiddenError);
    EXPECT_THROW(store_->clip_file("bob", hidden.id), ForbiddenError);
    EXPECT_THROW(store_->thumbnail("bob", hidden.id), ForbiddenError);
    EXPECT_EQ(store_->get_item("alice", hidden.id).name, "hidden");
    const LibraryItem seen = store_->get_item("bob", open_item.id);
    EXPECT_EQ(seen.name, "open");
    EXPECT_EQ(seen.owner, "alice");
    EXPECT_EQ(seen.tags, (std::vector<std::string>{"t"}));
    EXPECT_THROW(store_->get_item("alice", "does-not-exist"), NotFoundError);
    EXPECT_THROW(store_->clip_file("alice", "does-not-exist"), NotFoundError);
    EXPECT_THROW(store_->delete_item("alice", "does-not-exist"), NotFoundError);
}

TEST_P(LibraryStoreTest, ClipBytesRoundTripExactlyAndAreContentAddressed) {
    store_->create_user("alice");
    store_->create_user("bob");
    std::vector<std::byte> clip = random_bytes(200000, 7);
    clip[0] = std::byte{0};
    clip[1] = std::byte{0xff};
    const std::vector<std::byte> png = random_bytes(5000, 8);
    const std::string expected = sha256sum(clip, fs::path(state_dir_) / "scratch");
    const LibraryItem first = store_->add_item("alice", "one", {}, Visibility::shared, clip, png);
    const LibraryItem second = store_->add_item("bob", "two", {}, Visibility::private_item, clip, png);
    EXPECT_EQ(first.clip_sha256, expected);
    EXPECT_EQ(second.clip_sha256, expected);
    EXPECT_EQ(first.clip_bytes, clip.size());
    EXPECT_EQ(files_in("clips"), 1u);
    EXPECT_EQ(files_in("thumbnails"), 1u);
    EXPECT_TRUE(fs::exists(fs::path(state_dir_) / "clips" / (expected + ".stsclip")));
    EXPECT_EQ(store_->clip_file("bob", first.id), clip);
    EXPECT_EQ(store_->clip_file("bob", second.id), clip);
    EXPECT_EQ(store_->thumbnail("bob", first.id), png);
    store_->add_item("alice", "three", {}, Visibility::shared, random_bytes(100, 9), {});
    EXPECT_EQ(files_in("clips"), 2u);
}

TEST_P(LibraryStoreTest, DamagedClipFileIsNeverServedAndFailsTheIntegrityCheck) {
    store_->create_user("alice");
    const LibraryItem item = add("alice", "one", {}, Visibility::private_item, "original bytes");
    EXPECT_TRUE(store_->check_integrity());
    const fs::path file = fs::path(state_dir_) / "clips" / (item.clip_sha256 + ".stsclip");
    std::ofstream(file, std::ios::binary | std::ios::trunc) << "tampered bytes";  // same length
    EXPECT_THROW(store_->clip_file("alice", item.id), Error);
    fs::remove(file);
    EXPECT_FALSE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, DeleteIsOwnerOnlyAndRemovesUnreferencedFiles) {
    store_->create_user("alice");
    store_->create_user("bob");
    const LibraryItem first = add("alice", "one", {"a"}, Visibility::shared, "same bytes", "thumb");
    const LibraryItem second = add("alice", "two", {}, Visibility::shared, "same bytes", "thumb");
    EXPECT_THROW(store_->delete_item("bob", first.id), ForbiddenError);
    EXPECT_EQ(store_->get_item("bob", first.id).name, "one");
    store_->delete_item("alice", first.id);
    EXPECT_THROW(store_->get_item("alice", first.id), NotFoundError);
    EXPECT_THROW(store_->delete_item("alice", first.id), NotFoundError);
    // The second item still names the shared files.
    EXPECT_EQ(files_in("clips"), 1u);
    EXPECT_EQ(files_in("thumbnails"), 1u);
    EXPECT_EQ(store_->clip_file("alice", second.id), bytes_of("same bytes"));
    store_->delete_item("alice", second.id);
    EXPECT_EQ(files_in("clips"), 0u);
    EXPECT_EQ(files_in("thumbnails"), 0u);
    EXPECT_TRUE(store_->list_items("alice", {}).empty());
    EXPECT_TRUE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, UpdateIsOwnerOnlyChangesOnlyTheGivenFieldsAndRefusesBadOnesWhole) {
    store_->create_user("alice");
    store_->create_user("bob");
    const LibraryItem item = add("alice", "crown", {"splash", "old"}, Visibility::private_item, "clip", "thumb");
    EXPECT_THROW(store_->update_item("bob", item.id, {.visibility = Visibility::shared}), ForbiddenError);
    EXPECT_THROW(store_->update_item("alice", "does-not-exist", {.name = "x"}), NotFoundError);

    const LibraryItem tagged = store_->update_item("alice", item.id, {.tags = std::vector<std::string>{"Wave", "splash", "Wave"}});
    EXPECT_EQ(tagged.tags, (std::vector<std::string>{"Wave", "splash"}));
    EXPECT_EQ(tagged.name, "crown");
    EXPECT_EQ(tagged.visibility, Visibility::private_item);
    EXPECT_EQ(names(store_->list_items("alice", {.text = "wave"})), (std::vector<std::string>{"crown"})) << "new tags are searchable";
    EXPECT_TRUE(store_->list_items("alice", {.tag = "old"}).empty()) << "old tags are gone";
    EXPECT_THROW(store_->get_item("bob", item.id), ForbiddenError);

    const LibraryItem shared = store_->update_item("alice", item.id, {.name = "Big Crown", .visibility = Visibility::shared});
    EXPECT_EQ(shared.name, "Big Crown");
    EXPECT_EQ(store_->get_item("bob", item.id).tags, (std::vector<std::string>{"Wave", "splash"}));
    EXPECT_EQ(names(store_->list_items("bob", {.text = "big"})), (std::vector<std::string>{"Big Crown"}));
    EXPECT_EQ(store_->clip_file("bob", item.id), bytes_of("clip")) << "the clip stays";
    EXPECT_EQ(store_->thumbnail("bob", item.id), bytes_of("thumb"));
    EXPECT_EQ(shared.created_unix, item.created_unix);

    // A bad field refuses the whole update: the good fields beside it are not applied either.
    EXPECT_THROW(store_->update_item("alice", item.id, {.name = "renamed", .tags = std::vector<std::string>{""}}), UsageError);
    EXPECT_THROW(store_->update_item("alice", item.id, {.name = std::string(201, 'n'), .visibility = Visibility::private_item}),
                 UsageError);
    std::vector<std::string> many;
    for (int i = 0; i < 33; ++i) many.push_back(numbered("t", i));
    EXPECT_THROW(store_->update_item("alice", item.id, {.name = "renamed", .tags = many}), UsageError);
    const LibraryItem after = store_->get_item("alice", item.id);
    EXPECT_EQ(after.name, "Big Crown");
    EXPECT_EQ(after.tags, (std::vector<std::string>{"Wave", "splash"}));
    EXPECT_EQ(after.visibility, Visibility::shared);
    EXPECT_EQ(store_->update_item("alice", item.id, {.tags = std::vector<std::string>{}}).tags, std::vector<std::string>{});
    EXPECT_TRUE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, IntegrityCheckPasses) {
    store_->ensure_admin("");
    store_->create_user("alice");
    add("alice", "one", {"a", "b"}, Visibility::shared);
    add("alice", "two", {}, Visibility::private_item, "other", "");
    EXPECT_TRUE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, EightThreadsAddAndListConcurrently) {
    constexpr int threads = 8;
    constexpr int per_thread = 4;
    for (int t = 0; t < threads; ++t) store_->create_user(numbered("user", t));
    std::atomic<int> failures{0};
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
        workers.emplace_back([&, t] {
            const std::string user = numbered("user", t);
            try {
                for (int i = 0; i < per_thread; ++i) {
                    // Half the clips are the same bytes in every thread, to race on shared files.
                    std::string clip = "common clip";
                    if (i % 2 != 0) clip = numbered(user + " clip ", i);
                    store_->add_item(user, numbered(user + "-", i), {numbered("t", i % 3)},
                                     i % 2 == 0 ? Visibility::shared : Visibility::private_item, bytes_of(clip),
                                     bytes_of("png"));
                    const auto own = store_->list_items(user, {.text = user + "-"});
                    if (own.size() != static_cast<std::size_t>(i + 1)) ++failures;
                }
            } catch (const std::exception& e) {
                ADD_FAILURE() << user << ": " << e.what();
                ++failures;
            }
        });
    }
    for (auto& worker : workers) worker.join();
    EXPECT_EQ(failures.load(), 0);
    // Every shared item (3 per thread) is visible to an outsider, every private one is not.
    EXPECT_EQ(store_->list_items("outsider", {}).size(), static_cast<std::size_t>(threads * per_thread / 2));
    EXPECT_EQ(store_->list_items("user0", {}).size(), static_cast<std::size_t>(threads * per_thread / 2 + per_thread / 2));
    // One common clip plus a distinct clip for every odd-numbered item of every thread.
    EXPECT_EQ(files_in("clips"), static_cast<std::size_t>(1 + threads * per_thread / 2));
    EXPECT_TRUE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, EverythingPersistsAcrossReopen) {
    const std::string admin_token = *store_->ensure_admin("");
    const std::string token = store_->create_user("alice");
    const std::vector<std::byte> clip = random_bytes(3000, 3);
    const LibraryItem item = store_->add_item("alice", "kept", {"p", "q"}, Visibility::private_item, clip, bytes_of("img"));
    store_.reset();
    store_ = open();
    EXPECT_FALSE(store_->ensure_admin("").has_value());
    EXPECT_TRUE(store_->authenticate(admin_token)->admin);
    EXPECT_EQ(store_->authenticate(token)->name, "alice");
    const LibraryItem again = store_->get_item("alice", item.id);
    EXPECT_EQ(again.name, "kept");
    EXPECT_EQ(again.tags, (std::vector<std::string>{"p", "q"}));
    EXPECT_EQ(again.visibility, Visibility::private_item);
    EXPECT_EQ(again.clip_sha256, item.clip_sha256);
    EXPECT_EQ(again.created_unix, item.created_unix);
    EXPECT_EQ(store_->clip_file("alice", item.id), clip);
    EXPECT_EQ(store_->thumbnail("alice", item.id), bytes_of("img"));
    EXPECT_THROW(store_->create_user("alice"), ConflictError);
    EXPECT_TRUE(store_->check_integrity());
}

TEST_P(LibraryStoreTest, FailedWriteLeavesNoRowAndNoFile) {
    store_->create_user("alice");
    EXPECT_THROW(store_->add_item("alice", "", {}, Visibility::shared, bytes_of("c1"), bytes_of("p1")), UsageError);
    EXPECT_THROW(store_->add_item("alice", "bad", {}, static_cast<Visibility>(7), bytes_of("c2"), bytes_of("p2")),
                 UsageError);
    EXPECT_THROW(store_->add_item("alice", "bad", {""}, Visibility::shared, bytes_of("c3"), bytes_of("p3")), UsageError);
    EXPECT_THROW(store_->add_item("alice", "bad", {}, Visibility::shared, {}, bytes_of("p4")), UsageError);
    // An unknown owner is found only inside the transaction, after the files were written: they
    // must be removed again.
    EXPECT_THROW(store_->add_item("ghost", "bad", {}, Visibility::shared, bytes_of("c5"), bytes_of("p5")), NotFoundError);
    EXPECT_TRUE(store_->list_items("alice", {}).empty());
    EXPECT_TRUE(store_->list_items("ghost", {}).empty());
    EXPECT_EQ(files_in("clips"), 0u);
    EXPECT_EQ(files_in("thumbnails"), 0u);
    EXPECT_TRUE(store_->check_integrity());
}

INSTANTIATE_TEST_SUITE_P(Backends, LibraryStoreTest, ::testing::Values("sqlite", "postgres"),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param; });

} // namespace

namespace {

void touch(const fs::path& file) { std::ofstream(file) << "partial"; }

} // namespace

// A writer killed between creating its temporary and renaming it leaves the temporary behind. A
// SQLite state directory belongs to one process, so a restart removes every one; a PostgreSQL
// state directory may be shared by replicas, so a fresh temporary (maybe a live writer's) stays.
TEST(LibraryStoreStart, SqliteRemovesEveryLeftoverTemporaryAndRefusesASecondOwner) {
    const std::string dir = make_temp_dir("stsculpt-lib-start");
    {
        auto store = open_sqlite_library(dir);
        EXPECT_THROW(open_sqlite_library(dir), Error) << "a second store on the same state directory";
    }
    touch(fs::path(dir) / "clips" / ".tmp-0123abcd");
    touch(fs::path(dir) / "thumbnails" / ".tmp-4567ef01");
    touch(fs::path(dir) / "clips" / "unrelated.txt");
    {
        auto store = open_sqlite_library(dir);
        EXPECT_FALSE(fs::exists(fs::path(dir) / "clips" / ".tmp-0123abcd"));
        EXPECT_FALSE(fs::exists(fs::path(dir) / "thumbnails" / ".tmp-4567ef01"));
        EXPECT_TRUE(fs::exists(fs::path(dir) / "clips" / "unrelated.txt")) << "only temporaries are removed";
        EXPECT_TRUE(store->check_integrity());
    }
    fs::remove_all(dir);
}

TEST(LibraryStoreStart, OldFilesAreRemovedByAgeAndPrefix) {
    const fs::path dir = make_temp_dir("stsculpt-old-files");
    touch(dir / ".tmp-old");
    touch(dir / ".tmp-new");
    touch(dir / "kept");
    fs::last_write_time(dir / ".tmp-old", fs::file_time_type::clock::now() - std::chrono::hours(2));
    server::storage::remove_old_files(dir, ".tmp-", server::storage::stale_temporaries_after);
    EXPECT_FALSE(fs::exists(dir / ".tmp-old"));
    EXPECT_TRUE(fs::exists(dir / ".tmp-new")) << "younger than the hour: maybe a live writer's in another replica";
    EXPECT_TRUE(fs::exists(dir / "kept"));
    server::storage::remove_old_files(dir, "", std::chrono::seconds(0));
    EXPECT_TRUE(fs::is_empty(dir));
    fs::remove_all(dir);
}
