#include "http/server_app.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <mutex>

#include <httplib.h>
#include <sys/socket.h>

#include "http/auth_rate_limiter.h"
#include "http/route_table.h"
#include "http/transport.h"
#include "stsculpt/error.h"

namespace stsculpt::server {

namespace fs = std::filesystem;

namespace {

/// httplib::Server whose listening socket queues more than five connections: 0.11.4 listens with
/// the compiled-in backlog CPPHTTPLIB_LISTEN_BACKLOG = 5, so a burst of clients connecting at once
/// (a page load, many scripts) overflows the kernel's accept queue and some connects fail or
/// stall for a SYN retransmission. Linux updates the backlog of a socket that listens already.
class WideBacklogServer : public httplib::Server {
public:
    void widen_backlog(int backlog) { ::listen(svr_sock_, backlog); }
};

} // namespace

struct ServerApp::State {
    explicit State(ServerConfig c)
        : services(std::move(c)),
          auth_limiter({.max_failures = services.config().auth_failure_limit,
                        .window = std::chrono::seconds(services.config().auth_failure_window_s)})
    {
    }
    Services services;
    AuthRateLimiter auth_limiter;
    WideBacklogServer server;
    std::vector<std::string> registered;
    int port = 0;
    // httplib's stop() does nothing before listen_after_bind() has marked the server running, so a
    // stop() that comes first would be lost and listen() would never return: these close the gap.
    std::atomic<bool> listening{false};
    std::atomic<bool> stop_requested{false};
};

ServerApp::ServerApp(ServerConfig config) : state_(std::make_unique<State>(std::move(config)))
{
    State& st = *state_;
    Services& sv = st.services;
    httplib::Server& svr = st.server;
    const ServerConfig& cfg = sv.config();

    // ---- limits, threads, logging, error handling
    svr.set_payload_max_length(cfg.max_body_bytes);
    svr.set_read_timeout(cfg.read_timeout_s, 0);
    // Small answers (picks, cached frames) would otherwise wait out the peer's delayed ACK: about
    // 40 ms each, measured by tests/bench/server_bench.
    svr.set_tcp_nodelay(true);
    svr.set_write_timeout(cfg.write_timeout_s, 0);
    svr.set_keep_alive_max_count(static_cast<std::size_t>(cfg.keep_alive_max_count));
    svr.set_keep_alive_timeout(cfg.keep_alive_timeout_s);
    const unsigned threads = cfg.worker_threads == 0 ? 1 : cfg.worker_threads;
    svr.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    if (cfg.access_log) {
        svr.set_logger([](const httplib::Request& req, const httplib::Response& res) {
            // The path without its query: a ?token= must not reach the log.
            static std::mutex log_mutex;
            std::lock_guard lock(log_mutex);
            std::cerr << req.remote_addr << " " << req.method << " " << req.path << " " << res.status << " "
                      << res.body.size() << "\n";
        });
    }
    svr.set_exception_handler(
        [](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) { map_exception(req, res, ep); });
    svr.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        // Errors httplib raises itself (no route, payload too large, bad request line) get the
        // same problem body as ours; ours already have one.
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        problem(res, res.status, res.status == 404 ? "no such route" : status_title(res.status));
        return httplib::Server::HandlerResponse::Handled;
    }));
    std::error_code ec;
    if (!cfg.web_root.empty() && fs::is_directory(cfg.web_root, ec)) {
        svr.set_mount_point("/", cfg.web_root.string());
        // Static files are sent as they are (see send_uncompressed).
        svr.set_file_request_handler([](const httplib::Request&, httplib::Response& res) {
            std::string type = res.get_header_value("Content-Type");
            res.headers.erase("Content-Type");
            send_uncompressed(res, std::move(res.body), std::move(type));
        });
    }

    // ---- registration: every route of the table, wrapped in auth and the error mapping
    for (const Route& route : routes()) {
        const std::string path = route.path, method = route.method;
        st.registered.push_back(method + " " + path);
        const bool needs_auth = path != "/api/v1/health", token_in_query = route.token_in_query;
        const Handler& handler = route.handler;
        AuthRateLimiter& limiter = st.auth_limiter;
        const std::size_t max_headers = cfg.max_header_count;
        const std::vector<std::string>& proxies = cfg.trusted_proxies;
        const httplib::Server::Handler wrapped = [&sv, &limiter, &proxies, &handler, needs_auth, token_in_query,
                                                  max_headers](const httplib::Request& req, httplib::Response& res) {
            try {
                // Checked here, after any body was read, so that the connection stays in step.
                if (req.headers.size() > max_headers)
                    return problem(res, 431, "more than " + std::to_string(max_headers) + " header fields");
                Context c{req, res, {}, {}};
                if (needs_auth) {
                    const std::string client =
                        client_address(req.remote_addr, req.get_header_value("X-Forwarded-For"), proxies);
                    limiter.check(client);
                    const std::string token = bearer_token(req, token_in_query);
                    try {
                        c.who = sv.authenticate(token);
                    } catch (const AuthError&) {
                        // A missing token is no guess (a browser's first request); a wrong one is.
                        if (!token.empty()) limiter.record_failure(client);
                        throw;
                    }
                }
                for (std::size_t i = 1; i < req.matches.size(); ++i) c.params.push_back(req.matches[i].str());  // req.path is decoded already
                handler(sv, c);
            } catch (...) {
                map_exception(req, res, std::current_exception());
            }
        };
        const std::string pattern = template_regex(path);
        if (method == "GET") svr.Get(pattern, wrapped);
        else if (method == "POST") svr.Post(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (method == "PUT") svr.Put(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (method == "PATCH") svr.Patch(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (method == "DELETE") {
            // httplib takes the plain handler for a DELETE without a body, the reader one otherwise.
            svr.Delete(pattern, wrapped);
            svr.Delete(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        } else throw Error("internal: unknown method " + method);
    }
    // Last, so that they match only what no route does: httplib would read such a body unbounded
    // before answering 404.
    const auto no_route = with_bounded_body([](const httplib::Request&, httplib::Response& res) { problem(res, 404, "no such route"); },
                                            cfg.max_body_bytes);
    svr.Post(".*", no_route);
    svr.Put(".*", no_route);
    svr.Patch(".*", no_route);
    svr.Delete(".*", no_route);
}

ServerApp::~ServerApp()
{
    stop();
}

int ServerApp::bind()
{
    State& st = *state_;
    const ServerConfig& cfg = st.services.config();
    if (cfg.port == 0) {
        st.port = st.server.bind_to_any_port(cfg.host);
        if (st.port <= 0) throw Error("cannot bind " + cfg.host + " to any port");
    } else {
        if (!st.server.bind_to_port(cfg.host, cfg.port)) throw Error("cannot bind " + cfg.host + ":" + std::to_string(cfg.port));
        st.port = cfg.port;
    }
    st.server.widen_backlog(SOMAXCONN);
    return st.port;
}

void ServerApp::listen()
{
    State& st = *state_;
    st.listening = true;
    if (!st.stop_requested) st.server.listen_after_bind();
    st.listening = false;
}

void ServerApp::stop()
{
    State& st = *state_;
    st.stop_requested = true;
    st.services.shutdown();
    while (st.listening && !st.server.is_running()) std::this_thread::yield();
    st.server.stop();
}

const ServerConfig& ServerApp::config() const { return state_->services.config(); }
const std::string& ServerApp::admin_token() const { return state_->services.admin_token(); }
bool ServerApp::admin_token_generated() const { return state_->services.admin_token_generated(); }
Services& ServerApp::services() { return state_->services; }
std::vector<std::string> ServerApp::registered_routes() const { return state_->registered; }

} // namespace stsculpt::server
