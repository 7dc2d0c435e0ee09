// stsculpt-server itself (the built binary, as a deployment runs it) with `--library
// postgresql://...` on a throwaway cluster (pg_cluster.h): the library part of the editing flow
// over HTTP (save as alice, list, shared and private visibility for bob, thumbnail, take as clip,
// delete), then a second replica on the same database and state folder (the scale-out case: the
// clip files live on a shared volume) that sees and changes the first one's items, and users made
// on either replica authenticate on both.
#include "server_fixture.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>

#include <set>

#include "pg_cluster.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

/// One stsculpt-server process on a port it chose itself (--port 0), which it prints on stderr.
class ServerProcess {
public:
    ServerProcess(const std::string& log_file, std::vector<std::string> args) : log_(log_file)
    {
        const std::string bin = std::string(STSCULPT_BIN_DIR) + "/stsculpt-server";
        args.insert(args.begin(), bin);
        pid_ = fork();
        if (pid_ == 0) {
            const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            dup2(fd, 1);
            dup2(fd, 2);
            std::vector<char*> argv;
            for (std::string& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            execv(bin.c_str(), argv.data());
            _exit(127);
        }
        // Waits for the "listening on http://127.0.0.1:PORT/" line (synchronisation: the server
        // prints it after binding), or for the process to end.
        const std::string marker = "listening on http://127.0.0.1:";
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
        while (std::chrono::steady_clock::now() < deadline) {
            const std::string log = read_text(log_);
            if (const auto at = log.find(marker); at != std::string::npos && log.find('/', at + marker.size()) != std::string::npos) {
                port_ = std::stoi(log.substr(at + marker.size()));
                return;
            }
            int status = 0;
            if (waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                ADD_FAILURE() << "stsculpt-server exited before listening:\n" << log;
                return;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        ADD_FAILURE() << "stsculpt-server did not start listening:\n" << read_text(log_);
    }
    ~ServerProcess()
    {
        if (pid_ <= 0) return;
        kill(pid_, SIGTERM);
        int status = 0;
        waitpid(pid_, &status, 0);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "stsculpt-server did not stop cleanly:\n" << read_text(log_);
    }
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    int port() const { return port_; }
    std::unique_ptr<httplib::Client> client(const std::string& token) const
    {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
        c->set_read_timeout(60, 0);
        c->set_default_headers({{"Authorization", "Bearer " + token}});
        return c;
    }

private:
    std::string log_;
    pid_t pid_ = -1;
    int port_ = 0;
};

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
    const auto replica_args = [&](const std::string& name) {
        return std::vector<std::string>{"--host", "127.0.0.1", "--port", "0", "--data-root", data_root, "--state-dir",
                                        scratch + "/state", "--admin-token", admin_token, "--library", uri,
                                        "--threads", "8", "--jobs", "2", "--web-root", scratch + "/no-web-" + name};
    };
    {
        ServerProcess one(scratch + "/one.log", replica_args("one"));
        ASSERT_GT(one.port(), 0);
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
        ServerProcess two(scratch + "/two.log", replica_args("two"));
        ASSERT_GT(two.port(), 0);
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
        expect_problem(post(*one.client(admin_token), "/api/v1/users", json{{"name", "carol"}}), 400, "a name taken on the other replica");
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    cluster.stop();
}
