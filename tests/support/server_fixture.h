#pragma once
// A real stsculpt server in-process on a free localhost port (bind port 0, listen on a thread,
// stop and join in the destructor), with a temporary data root holding a copy of
// ../shared/data/splash-flip-32 and a symlink pointing out of it, and a temporary state dir.

#include <httplib.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <unistd.h>

#include "http/server_app.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace stsculpt::test {

namespace fs = std::filesystem;
using nlohmann::json;

inline constexpr const char* admin_token = "test-admin-token-0123456789";

class TestServer {
public:
    /// With no `data_root`, the data root is a temporary folder holding a copy of splash-flip-32
    /// and a symlink escaping it; with one, the server reads that folder as it is. `configure`
    /// changes the configuration last (a PostgreSQL library, limits).
    explicit TestServer(const std::string& tag, unsigned threads = 8, const std::optional<fs::path>& data_root = {},
                        const std::function<void(server::ServerConfig&)>& configure = {})
    {
        setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
        root_ = fs::temp_directory_path() / ("stsculpt_srv_" + tag + "_" + std::to_string(::getpid()));
        fs::remove_all(root_);
        if (!data_root) {
            fs::create_directories(root_ / "data");
            fs::copy(repo_data("splash-flip-32"), root_ / "data" / "splash-flip-32", fs::copy_options::recursive);
            fs::create_directory_symlink(repo_data("splash-flip-32").parent_path(), root_ / "data" / "escape");
            fs::create_directories(root_ / "outside");
        }
        server::ServerConfig c;
        c.host = "127.0.0.1";
        c.port = 0;
        c.data_root = data_root ? *data_root : root_ / "data";
        c.state_dir = root_ / "state";
        c.admin_token = admin_token;
        c.worker_threads = threads;
        c.job_threads = 2;
        c.access_log = false;
        c.web_root.clear();
        if (configure) configure(c);
        app_ = std::make_unique<server::ServerApp>(c);
        port_ = app_->bind();
        thread_ = std::thread([this] { app_->listen(); });
    }
    ~TestServer()
    {
        app_->stop();
        thread_.join();
        app_.reset();
        std::error_code ec;
        fs::remove_all(root_, ec);
    }
    TestServer(const TestServer&) = delete;
    TestServer& operator=(const TestServer&) = delete;

    int port() const { return port_; }
    server::ServerApp& app() { return *app_; }
    const fs::path& root() const { return root_; }

    /// A client sending `token` (none when empty).
    std::unique_ptr<httplib::Client> client(const std::string& token = admin_token) const
    {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
        c->set_read_timeout(60, 0);
        c->set_connection_timeout(5, 0);
        if (!token.empty()) c->set_default_headers({{"Authorization", "Bearer " + token}});
        return c;
    }

private:
    fs::path root_;
    std::unique_ptr<server::ServerApp> app_;
    int port_ = 0;
    std::thread thread_;
};

/// Status and parsed body of a JSON request; fails the test on a transport error.
struct Reply {
    int status = 0;
    json body;
    std::string raw;
    std::string content_type;
    httplib::Headers headers;
};

inline Reply reply_of(const httplib::Result& r)
{
    Reply out;
    if (!r) {
        ADD_FAILURE() << "transport error " << static_cast<int>(r.error());
        return out;
    }
    out.status = r->status;
    out.raw = r->body;
    out.content_type = r->get_header_value("Content-Type");
    out.headers = r->headers;
    if (out.content_type.find("json") != std::string::npos && !r->body.empty()) out.body = json::parse(r->body, nullptr, false);
    return out;
}

inline Reply get(httplib::Client& c, const std::string& path, const httplib::Headers& h = {})
{
    return reply_of(c.Get(path.c_str(), h));
}
inline Reply post(httplib::Client& c, const std::string& path, const std::string& body,
                  const std::string& type = "application/json")
{
    return reply_of(c.Post(path.c_str(), body, type.c_str()));
}
inline Reply post(httplib::Client& c, const std::string& path, const json& body) { return post(c, path, body.dump()); }
inline Reply put(httplib::Client& c, const std::string& path, const json& body)
{
    return reply_of(c.Put(path.c_str(), body.dump(), "application/json"));
}
inline Reply patch(httplib::Client& c, const std::string& path, const json& body)
{
    return reply_of(c.Patch(path.c_str(), body.dump(), "application/json"));
}
inline Reply del(httplib::Client& c, const std::string& path) { return reply_of(c.Delete(path.c_str())); }

/// Checks the RFC 9457 problem shape and status.
inline void expect_problem(const Reply& r, int status, const std::string& context = "")
{
    EXPECT_EQ(r.status, status) << context << ": " << r.raw;
    EXPECT_EQ(r.content_type, "application/problem+json") << context;
    EXPECT_TRUE(r.body.is_object() && r.body.value("status", 0) == status) << context << ": " << r.raw;
    EXPECT_TRUE(r.body.contains("type") && r.body.contains("title") && r.body.contains("detail")) << context << ": " << r.raw;
}

/// Polls a job until it is finished; returns its last JSON.
inline json wait_job(httplib::Client& c, const std::string& job, double timeout_s = 60)
{
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
        const Reply r = get(c, "/api/v1/jobs/" + job);
        EXPECT_EQ(r.status, 200) << r.raw;
        const std::string s = r.body.value("state", "");
        if (s == "done" || s == "failed" || s == "cancelled" || r.status != 200) return r.body;
        if (std::chrono::steady_clock::now() > deadline) {
            ADD_FAILURE() << "job " << job << " did not finish: " << r.raw;
            return r.body;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

/// Loads the copied splash-flip-32 as `c`'s animation; returns its id.
inline std::string load_splash(httplib::Client& c, const std::string& name = "splash")
{
    const Reply r = post(c, "/api/v1/animations", json{{"name", name}, {"source", "splash-flip-32"}});
    EXPECT_EQ(r.status, 202) << r.raw;
    const json job = wait_job(c, r.body.value("job", ""));
    EXPECT_EQ(job.value("state", ""), "done") << job.dump();
    return r.body.value("id", "");
}

/// Runs detection with the default parameters on animation `id` and waits until it is done.
inline void detect_with_defaults(httplib::Client& c, const std::string& id)
{
    const Reply det = put(c, "/api/v1/animations/" + id + "/detection", json::object());
    EXPECT_TRUE(det.status == 200 || det.status == 202) << det.raw;
    if (det.status == 202) {
        EXPECT_EQ(wait_job(c, det.body["job"])["state"], "done");
    }
}

/// The revision in a frame ETag "\"<anim>-<revision>-<t>-<edited>-<attrs>-<format>\"".
inline std::uint64_t etag_revision(const std::string& etag)
{
    const auto a = etag.find('-');
    const auto b = etag.find('-', a + 1);
    return std::stoull(etag.substr(a + 1, b - a - 1));
}

/// A PLY answer's body as a mesh, read with the project's own reader.
inline TriangleMesh parse_ply(const std::string& bytes)
{
    return read_mesh(std::as_bytes(std::span(bytes.data(), bytes.size())), MeshFormat::ply, "response");
}

inline std::string frame_path(const std::string& id, int t, const std::string& query = "")
{
    return "/api/v1/animations/" + id + "/frames/" + std::to_string(t) + (query.empty() ? "" : "?" + query);
}

/// Loads and detects; returns (animation id, the id of the longest feature, a frame and a vertex in it).
struct Detected {
    std::string id;
    std::uint32_t feature = 0;
    int frame = 0;
    std::uint32_t vertex = 0;
};

inline Detected load_and_detect(httplib::Client& c)
{
    Detected d;
    d.id = load_splash(c);
    const Reply det = put(c, "/api/v1/animations/" + d.id + "/detection", json::object());
    EXPECT_TRUE(det.status == 200 || det.status == 202) << det.raw;
    if (det.status == 202) {
        EXPECT_EQ(wait_job(c, det.body["job"])["state"], "done");
    }
    const Reply features = get(c, "/api/v1/animations/" + d.id + "/features");
    EXPECT_EQ(features.status, 200);
    EXPECT_FALSE(features.body.empty());
    // The longest feature offered (the list leaves the domain's boundary out).
    std::size_t longest_at = 0;
    for (std::size_t i = 0; i < features.body.size(); ++i) {
        const json& f = features.body[i];
        const json& best = features.body[longest_at];
        if (f["end"].get<int>() - f["start"].get<int>() > best["end"].get<int>() - best["start"].get<int>()) longest_at = i;
    }
    const json longest = features.body[longest_at];
    const int longest_index = longest["index"].get<int>();
    d.feature = longest["id"];
    d.frame = (longest["start"].get<int>() + longest["end"].get<int>()) / 2;
    // A vertex of the feature at that frame, found through the frame route's feature attribute
    // (the feature's index in the features list).
    const Reply ply = get(c, frame_path(d.id, d.frame, "edited=0&attributes=feature"), {{"Accept", "application/ply"}});
    EXPECT_EQ(ply.status, 200);
    const TriangleMesh m = parse_ply(ply.raw);
    const VertexAttribute* f = m.find_attribute("feature");
    EXPECT_NE(f, nullptr);
    if (f)
        for (std::size_t v = 0; v < f->values.size(); ++v)
            if (f->values[v] == static_cast<float>(longest_index)) {
                d.vertex = static_cast<std::uint32_t>(v);
                break;
            }
    return d;
}

} // namespace stsculpt::test
