// stsculpt-server itself (the built binary, as a deployment runs it) with `--library
// postgresql://...` on a throwaway cluster (pg_cluster.h): the library part of the editing flow
// over HTTP (save as alice, list, shared and private visibility for bob, thumbnail, take as clip,
// delete), then a second replica on the same database and state folder (the scale-out case: the
// clip files live on a shared volume) that sees and changes the first one's items, and users made
// on either replica authenticate on both.
#include "server_fixture.h"

#include <set>

#include "server_process.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

std::set<std::string> names_listed(const Reply& r)
{
    std::set<std::string> out;
    for (const json& item : r.body) out.insert(item.value("name", ""));
    return out;
}

} // namespace

TEST(ServerPostgres, LibraryFlowOverHttpAndASecondReplicaOnTheSameDatabase)
{
    PgCluster& cluster = PgCluster::instance();
    ASSERT_TRUE(cluster.failure().empty()) << "cannot start the PostgreSQL test cluster: " << cluster.failure();
    const std::string uri = cluster.new_database();
    const std::string scratch = make_temp_dir("stsculpt-pgsrv");
    const std::string data_root = repo_data("splash-flip-32").parent_path().string();
    const auto replica = [&](const std::string& name) {
        return std::make_unique<ServerProcess>(data_root, scratch + "/state", admin_token, scratch + "/" + name + ".log",
                                               std::vector<std::string>{"--library", uri, "--jobs", "2", "--web-root",
                                                                        scratch + "/no-web-" + name});
    };
    {
        const auto one_process = replica("one");
        ServerProcess& one = *one_process;
        auto admin = one.client(admin_token);
        const Reply alice_user = post(*admin, "/api/v1/users", json{{"name", "alice"}});
        const Reply bob_user = post(*admin, "/api/v1/users", json{{"name", "bob"}});
        ASSERT_EQ(alice_user.status, 201) << alice_user.raw;
        ASSERT_EQ(bob_user.status, 201) << bob_user.raw;
        const std::string alice_token = alice_user.body["token"], bob_token = bob_user.body["token"];
        auto alice = one.client(alice_token);
        auto bob = one.client(bob_token);

        // A clip of alice's, copied from the real splash.
        const Detected d = load_and_detect(*alice);
        const Reply clip = post(*alice, "/api/v1/clips", json{{"animation", d.id}, {"features", {d.feature}}});
        ASSERT_EQ(clip.status, 201) << clip.raw;
        const std::string clip_file = get(*alice, "/api/v1/clips/" + clip.body["id"].get<std::string>() + "/file").raw;
        ASSERT_EQ(clip_file.substr(0, 7), "STSCLIP");

        // Save: a private and a shared item.
        const Reply mine = post(*alice, "/api/v1/library",
                                json{{"clip", clip.body["id"]}, {"name", "Crown splash"}, {"tags", {"splash"}}});
        ASSERT_EQ(mine.status, 201) << mine.raw;
        EXPECT_EQ(mine.body["visibility"], "private");
        EXPECT_EQ(mine.body["clip_bytes"], clip_file.size());
        const Reply ours = post(*alice, "/api/v1/library",
                                json{{"clip", clip.body["id"]}, {"name", "Shared wave"}, {"tags", {"wave"}}, {"visibility", "shared"}});
        ASSERT_EQ(ours.status, 201) << ours.raw;
        const std::string private_id = mine.body["id"], shared_id = ours.body["id"];
        // The rows are in PostgreSQL (read around the server), and no SQLite library was made.
        EXPECT_NE(cluster.dump(uri).find("Shared wave"), std::string::npos);
        EXPECT_FALSE(fs::exists(scratch + "/state/library.sqlite3"));

        // List and visibility: alice sees both, bob only the shared one; the private one is 403 to him.
        EXPECT_EQ(names_listed(get(*alice, "/api/v1/library")), (std::set<std::string>{"Crown splash", "Shared wave"}));
        EXPECT_EQ(names_listed(get(*bob, "/api/v1/library")), (std::set<std::string>{"Shared wave"}));
        EXPECT_EQ(names_listed(get(*alice, "/api/v1/library?q=CROWN")), (std::set<std::string>{"Crown splash"}));
        EXPECT_EQ(names_listed(get(*alice, "/api/v1/library?tag=wave")), (std::set<std::string>{"Shared wave"}));
        EXPECT_TRUE(get(*bob, "/api/v1/library?q=crown").body.empty());
        expect_problem(get(*bob, "/api/v1/library/" + private_id), 403, "bob reads alice's private item");
        expect_problem(get(*bob, "/api/v1/library/" + private_id + "/thumbnail.png"), 403, "bob's thumbnail of a private item");
        expect_problem(post(*bob, "/api/v1/library/" + private_id + "/clip", std::string()), 403, "bob takes a private item");
        const Reply seen = get(*bob, "/api/v1/library/" + shared_id);
        ASSERT_EQ(seen.status, 200) << seen.raw;
        EXPECT_EQ(seen.body["owner"], "alice");
        EXPECT_EQ(seen.body["tags"], json({"wave"}));

        // Thumbnail and take as clip: the clip bytes are the ones alice saved.
        const Reply thumb = get(*bob, "/api/v1/library/" + shared_id + "/thumbnail.png");
        ASSERT_EQ(thumb.status, 200);
        EXPECT_EQ(thumb.content_type, "image/png");
        EXPECT_EQ(thumb.raw.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
        const Reply taken = post(*bob, "/api/v1/library/" + shared_id + "/clip", std::string());
        ASSERT_EQ(taken.status, 201) << taken.raw;
        EXPECT_EQ(taken.body["frames"], clip.body["frames"]);
        EXPECT_TRUE(get(*bob, "/api/v1/clips/" + taken.body["id"].get<std::string>() + "/file").raw == clip_file);

        // Delete: owner only; a refused delete leaves the item listed.
        expect_problem(del(*bob, "/api/v1/library/" + shared_id), 403, "bob deletes alice's item");
        EXPECT_EQ(names_listed(get(*bob, "/api/v1/library")), (std::set<std::string>{"Shared wave"}));

        // ---- a second replica on the same database and state folder
        const auto two_process = replica("two");
        ServerProcess& two = *two_process;
        auto alice2 = two.client(alice_token);
        auto bob2 = two.client(bob_token);
        EXPECT_EQ(get(*bob2, "/api/v1/me").body.value("user", ""), "bob") << "a user made on replica one authenticates on two";
        EXPECT_EQ(names_listed(get(*bob2, "/api/v1/library")), (std::set<std::string>{"Shared wave"}));
        expect_problem(get(*bob2, "/api/v1/library/" + private_id), 403, "bob on replica two reads the private item");
        const Reply taken2 = post(*bob2, "/api/v1/library/" + shared_id + "/clip", std::string());
        ASSERT_EQ(taken2.status, 201) << taken2.raw;
        EXPECT_TRUE(get(*bob2, "/api/v1/clips/" + taken2.body["id"].get<std::string>() + "/file").raw == clip_file)
            << "replica two reads the clip file replica one stored";
        EXPECT_EQ(get(*bob2, "/api/v1/library/" + shared_id + "/thumbnail.png").raw, thumb.raw);

        // Bob shares an item from replica two; alice sees it on replica one.
        const Reply bobs = post(*bob2, "/api/v1/library", json{{"clip", taken2.body["id"]}, {"name", "Bob's copy"}, {"visibility", "shared"}});
        ASSERT_EQ(bobs.status, 201) << bobs.raw;
        EXPECT_EQ(names_listed(get(*alice, "/api/v1/library")), (std::set<std::string>{"Crown splash", "Shared wave", "Bob's copy"}));

        // A delete on one replica is seen by the other.
        EXPECT_EQ(del(*alice2, "/api/v1/library/" + private_id).status, 204);
        expect_problem(get(*alice, "/api/v1/library/" + private_id), 404, "deleted on two, read on one");
        EXPECT_EQ(del(*bob, "/api/v1/library/" + bobs.body["id"].get<std::string>()).status, 204);
        expect_problem(get(*bob2, "/api/v1/library/" + bobs.body["id"].get<std::string>()), 404, "deleted on one, read on two");
        EXPECT_EQ(names_listed(get(*alice2, "/api/v1/library")), (std::set<std::string>{"Shared wave"}));

        // Users made on replica two authenticate on replica one.
        const Reply carol = post(*two.client(admin_token), "/api/v1/users", json{{"name", "carol"}});
        ASSERT_EQ(carol.status, 201) << carol.raw;
        EXPECT_EQ(get(*one.client(carol.body["token"]), "/api/v1/me").body.value("user", ""), "carol");
        expect_problem(post(*one.client(admin_token), "/api/v1/users", json{{"name", "carol"}}), 409, "a name taken on the other replica");
        EXPECT_TRUE(two.stop()) << "replica two did not stop cleanly:\n" << read_text(scratch + "/two.log");
        EXPECT_TRUE(one.stop()) << "replica one did not stop cleanly:\n" << read_text(scratch + "/one.log");
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    cluster.stop();
}
