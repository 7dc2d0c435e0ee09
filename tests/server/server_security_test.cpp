// Hostile clients against a real server: sources escaping the data root (dot-dot, absolute,
// symlinked folders and frame files, encoded variants), oversized bodies, header floods, stalled
// clients and token guessing. Each attack must be refused with a problem+json 4xx (or a closed
// connection), change nothing, and leave the server answering everyone else.
#include "server_fixture.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <fstream>

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

/// One HTTP/1.1 connection written byte for byte, from a chosen loopback source address (Linux
/// routes all of 127.0.0.0/8 to the loopback device, so 127.0.0.2 is a second client address).
class RawConnection {
public:
    explicit RawConnection(int port, const std::string& source = "127.0.0.1", int receive_buffer = 0)
    {
        fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd_ < 0) throw std::runtime_error("socket failed");
        if (receive_buffer > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
        sockaddr_in local{};
        local.sin_family = AF_INET;
        ::inet_pton(AF_INET, source.c_str(), &local.sin_addr);
        if (::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) throw std::runtime_error("bind to " + source + " failed");
        sockaddr_in remote{};
        remote.sin_family = AF_INET;
        remote.sin_port = htons(static_cast<std::uint16_t>(port));
        ::inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
        if (::connect(fd_, reinterpret_cast<sockaddr*>(&remote), sizeof remote) != 0) throw std::runtime_error("connect failed");
    }
    ~RawConnection() { ::close(fd_); }
    RawConnection(const RawConnection&) = delete;
    RawConnection& operator=(const RawConnection&) = delete;

    /// False when the peer closed or reset the connection while we were writing.
    bool send(const std::string& bytes)
    {
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
            if (n <= 0) return false;
            done += static_cast<std::size_t>(n);
        }
        return true;
    }

    /// One response: status line, headers and a Content-Length body. Status 0 when the connection
    /// ended (or `timeout_s` passed) before a whole response arrived.
    struct Response {
        int status = 0;
        std::string head;
        json body;
    };
    Response read_response(int timeout_s = 30)
    {
        Response r;
        std::size_t header_end = std::string::npos;
        while ((header_end = buffer_.find("\r\n\r\n")) == std::string::npos)
            if (!fill(timeout_s)) return r;
        r.head = buffer_.substr(0, header_end);
        std::size_t length = 0;
        std::string lower = r.head;
        for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (const auto at = lower.find("content-length:"); at != std::string::npos) length = std::stoul(lower.substr(at + 15));
        while (buffer_.size() < header_end + 4 + length)
            if (!fill(timeout_s)) return r;
        const std::string body = buffer_.substr(header_end + 4, length);
        buffer_.erase(0, header_end + 4 + length);
        r.status = std::stoi(r.head.substr(9, 3));
        r.body = json::parse(body, nullptr, false);
        return r;
    }

    /// True when the server closes the connection (EOF or reset) within `timeout_s`, discarding
    /// whatever it still sends.
    bool closed_by_server(int timeout_s = 60)
    {
        buffer_.clear();
        while (fill(timeout_s)) buffer_.clear();
        return closed_;
    }

private:
    /// Reads what is there; false at end of stream or after the timeout.
    bool fill(int timeout_s)
    {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, timeout_s * 1000) <= 0) return false;
        char chunk[65536];
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n <= 0) {
            closed_ = true;
            return false;
        }
        buffer_.append(chunk, static_cast<std::size_t>(n));
        return true;
    }

    int fd_ = -1;
    std::string buffer_;
    bool closed_ = false;
};

std::string request(const std::string& method, const std::string& target, const std::string& extra_headers = "",
                    const std::string& body = "")
{
    std::string r = method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra_headers;
    if (!body.empty() || method == "POST") r += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    return r + "\r\n" + body;
}

void expect_raw_problem(const RawConnection::Response& r, int status, const std::string& context)
{
    EXPECT_EQ(r.status, status) << context << ": " << r.head;
    EXPECT_NE(r.head.find("application/problem+json"), std::string::npos) << context << ": " << r.head;
    EXPECT_EQ(r.body.value("status", 0), status) << context;
}

void expect_serving(TestServer& s, const std::string& context)
{
    auto c = s.client();
    EXPECT_EQ(get(*c, "/api/v1/me").status, 200) << "server no longer serving after " << context;
}

void write_text(const fs::path& file, const std::string& text)
{
    std::ofstream(file, std::ios::binary) << text;
}

} // namespace

TEST(ServerSecurity, AnimationSourcesNeverLeaveTheDataRoot)
{
    TestServer s("sec_paths");
    const fs::path data = s.root() / "data";
    const fs::path outside = s.root() / "outside";
    // Outside the data root: a readable sequence (so a failure to confine would load it).
    fs::create_directories(outside / "seq");
    for (int t = 1; t <= 3; ++t) {
        const std::string name = "fluid_mesh_000" + std::to_string(t) + ".bobj.gz";
        fs::copy_file(data / "splash-flip-32" / name, outside / "seq" / name);
    }
    fs::create_directory_symlink(outside / "seq", data / "linked-folder");
    // A folder inside whose middle frame is a symlink to a file outside.
    fs::create_directories(data / "mixed");
    fs::copy_file(data / "splash-flip-32" / "fluid_mesh_0001.bobj.gz", data / "mixed" / "fluid_mesh_0001.bobj.gz");
    fs::create_symlink(outside / "seq" / "fluid_mesh_0002.bobj.gz", data / "mixed" / "fluid_mesh_0002.bobj.gz");
    fs::copy_file(data / "splash-flip-32" / "fluid_mesh_0003.bobj.gz", data / "mixed" / "fluid_mesh_0003.bobj.gz");
    // Control: a symlink that stays inside is followed.
    fs::create_directory_symlink(data / "splash-flip-32", data / "inside-link");

    auto admin = s.client();
    const auto animation_count = [&] { return get(*admin, "/api/v1/animations").body.size(); };

    const std::vector<std::pair<std::string, int>> refused{
        {"../outside/seq", 403},
        {"splash-flip-32/../../outside/seq", 403},
        {"splash-flip-32/../../../../../../../../etc", 403},
        {(outside / "seq").string(), 403},
        {(data / "splash-flip-32").string(), 403},  // absolute even when inside: sources are relative
        {"/etc", 403},
        {"linked-folder", 403},
        {"linked-folder/fluid_mesh_%04d.bobj.gz", 403},
        {"mixed", 403},
        {"mixed/fluid_mesh_%04d.bobj.gz", 403},
        {"escape/splash-flip-32", 403},  // the fixture's link to ../shared/data
        // JSON strings are not URL-decoded: these name folders that do not exist (a '%' makes the
        // source a printf pattern whose folder is then missing).
        {"%2e%2e/outside/seq", 400},
        {"..%2foutside%2fseq", 400},
        {"%2e%2e%2f%2e%2e%2fetc", 400},
        {std::string("splash-flip-32\0/../../outside", 30), 400},
    };
    for (const auto& [source, status] : refused) {
        const std::size_t before = animation_count();
        expect_problem(post(*admin, "/api/v1/animations", json{{"source", source}}), status, "source '" + source + "'");
        EXPECT_EQ(animation_count(), before) << "a refused source registered an animation: " << source;
    }
    // Encoded traversal in request paths reaches no file: ids are looked up, never opened.
    for (const std::string target : {"/api/v1/animations/..%2F..%2Fetc/frames/0", "/api/v1/animations/%2e%2e/frames/0",
                                     "/api/v1/clips/..%2f..%2fpasswd/file", "/api/v1/library/..%2F..%2Flibrary.sqlite3"}) {
        const Reply r = get(*admin, target);
        EXPECT_TRUE(r.status == 404 || r.status == 400) << target << ": " << r.status << " " << r.raw;
        EXPECT_EQ(r.content_type, "application/problem+json") << target;
    }

    // The control loads, and so does the plain folder: confinement refuses only what escapes.
    const Reply inside = post(*admin, "/api/v1/animations", json{{"source", "inside-link"}});
    ASSERT_EQ(inside.status, 202) << inside.raw;
    EXPECT_EQ(wait_job(*admin, inside.body["job"])["state"], "done");
}

TEST(ServerSecurity, StaticFilesCannotBeReachedOutsideTheWebRoot)
{
    const fs::path web = fs::temp_directory_path() / ("stsculpt_sec_web_" + std::to_string(::getpid()));
    fs::create_directories(web / "site");
    write_text(web / "site" / "index.html", "<p>hello</p>");
    write_text(web / "secret.txt", "TOP-SECRET");
    {
        TestServer s("sec_web", 4, {}, [&](server::ServerConfig& c) { c.web_root = web / "site"; });
        RawConnection ok(s.port());
        ok.send(request("GET", "/index.html", "Connection: close\r\n"));
        const auto page = ok.read_response();
        EXPECT_EQ(page.status, 200) << "control: the web root is served";
        for (const std::string target : {"/../secret.txt", "/%2e%2e/secret.txt", "/..%2fsecret.txt", "/%2e%2e%2fsecret.txt",
                                         "/site/../../secret.txt", "/./../secret.txt"}) {
            RawConnection c(s.port());
            c.send(request("GET", target, "Connection: close\r\n"));
            std::string all;
            // Whatever the answer (400 or 404), the secret's bytes must not be in it.
            while (true) {
                const auto r = c.read_response(10);
                if (r.status == 0) break;
                all += r.head + r.body.dump();
                EXPECT_GE(r.status, 400) << target;
            }
            EXPECT_EQ(all.find("TOP-SECRET"), std::string::npos) << target;
        }
        expect_serving(s, "static traversal attempts");
    }
    fs::remove_all(web);
}

TEST(ServerSecurity, OversizedBodiesAreRefusedWith413AndTheServerKeepsServing)
{
    constexpr std::size_t limit = 1 << 20;
    TestServer s("sec_body", 4, {}, [](server::ServerConfig& c) { c.max_body_bytes = limit; });
    auto admin = s.client();

    // At the limit the body is read and judged (not a feature file: 400); one byte over, refused.
    expect_problem(post(*admin, "/api/v1/clips/import", std::string(limit, 'x'), "application/octet-stream"), 400,
                   "a body of exactly the limit");
    expect_problem(post(*admin, "/api/v1/clips/import", std::string(limit + 1, 'x'), "application/octet-stream"), 413,
                   "a body one byte over the limit");
    const std::string auth = "Authorization: Bearer " + std::string(admin_token) + "\r\n";
    {
        // Sent in full on a keep-alive connection: 413, and the connection stays in step (the
        // refused body is not taken for a next request).
        RawConnection c(s.port());
        ASSERT_TRUE(c.send(request("POST", "/api/v1/library", auth, std::string(4 * limit, '{'))));
        expect_raw_problem(c.read_response(), 413, "an oversized JSON body");
        ASSERT_TRUE(c.send(request("GET", "/api/v1/me", auth)));
        EXPECT_EQ(c.read_response().status, 200) << "the next request on the connection";
    }
    for (const std::string target : {"/api/v1/clips/import", "/api/v1/no-such-route"}) {
        // Chunked, so no length is announced: httplib 0.11.4 would keep all of it in memory.
        RawConnection c(s.port());
        const std::string piece(64 * 1024, 'z');
        char size_line[32];
        std::snprintf(size_line, sizeof size_line, "%zx\r\n", piece.size());
        std::string chunked = "POST " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + auth + "Transfer-Encoding: chunked\r\n\r\n";
        for (std::size_t total = 0; total <= 2 * limit; total += piece.size()) chunked += size_line + piece + "\r\n";
        ASSERT_TRUE(c.send(chunked + "0\r\n\r\n"));
        expect_raw_problem(c.read_response(), 413, "a chunked body over the limit to " + target);
        ASSERT_TRUE(c.send(request("GET", "/api/v1/me", auth)));
        EXPECT_EQ(c.read_response().status, 200) << "the next request after the chunked body";
    }
    expect_serving(s, "oversized bodies");
}

TEST(ServerSecurity, HeaderFloodsAreRefusedAndTheServerStaysUp)
{
    TestServer s("sec_headers", 4);
    std::string many;
    for (int i = 0; i < 1000; ++i) many += "X-Flood-" + std::to_string(i) + ": " + std::string(32, 'v') + "\r\n";
    {
        RawConnection c(s.port());
        c.send(request("GET", "/api/v1/me", many));
        expect_raw_problem(c.read_response(), 431, "1000 header fields");
        c.send(request("GET", "/api/v1/health"));
        EXPECT_EQ(c.read_response().status, 200) << "the connection serves the next request";
    }
    {
        // 100 fields is the limit: a request with 90 extra ones is still served.
        std::string ninety;
        for (int i = 0; i < 90; ++i) ninety += "X-Ok-" + std::to_string(i) + ": v\r\n";
        RawConnection c(s.port());
        c.send(request("GET", "/api/v1/health", ninety));
        EXPECT_EQ(c.read_response().status, 200) << "control under the header limit";
    }
    {
        RawConnection c(s.port());
        c.send(request("GET", "/api/v1/health", "X-Huge: " + std::string(100000, 'h') + "\r\n"));
        const auto r = c.read_response();
        EXPECT_TRUE(r.status == 0 || (r.status >= 400 && r.status < 500)) << "a 100 kB header field: " << r.head;
    }
    {
        RawConnection c(s.port());
        c.send(request("GET", "/api/v1/health?" + std::string(100000, 'q')));
        const auto r = c.read_response();
        EXPECT_TRUE(r.status == 0 || r.status == 414 || r.status == 400) << "a 100 kB request target: " << r.head;
    }
    expect_serving(s, "header floods");
}

TEST(ServerSecurity, StalledClientsNeverBlockOtherClients)
{
    TestServer s("sec_slow", 4, {}, [](server::ServerConfig& c) {
        c.read_timeout_s = 2;
        c.write_timeout_s = 2;
    });
    auto admin = s.client();
    const std::string id = load_splash(*admin);

    // Half a request: the request line and one header, never the blank line.
    RawConnection stalled_reader(s.port());
    ASSERT_TRUE(stalled_reader.send("GET /api/v1/me HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
    // A client that asks for large frames and reads nothing (a small receive buffer fills at once).
    RawConnection stalled_writer(s.port(), "127.0.0.1", 4096);
    std::string frames;
    for (int t = 0; t < 8; ++t) frames += request("GET", frame_path(id, t), "Authorization: Bearer " + std::string(admin_token) + "\r\nAccept: application/ply\r\n");
    ASSERT_TRUE(stalled_writer.send(frames));

    // While both stall, another client is answered, repeatedly.
    for (int i = 0; i < 20; ++i) {
        EXPECT_EQ(get(*admin, "/api/v1/me").status, 200) << "request " << i << " during the stall";
        EXPECT_EQ(get(*admin, frame_path(id, i % 30), {{"Accept", "application/ply"}}).status, 200);
    }
    // The read timeout ends the half request (closed, maybe after a 4xx).
    EXPECT_TRUE(stalled_reader.closed_by_server(60)) << "a half request holds its worker forever";
    expect_serving(s, "stalled clients");
}

TEST(ServerSecurity, FailedAuthenticationIsRateLimitedPerAddressAndResetsAfterTheWindow)
{
    TestServer s("sec_rate", 4, {}, [](server::ServerConfig& c) {
        c.auth_failure_limit = 5;
        c.auth_failure_window_s = 2;
    });
    const auto ask = [&](const std::string& source, const std::string& token, const std::string& target = "/api/v1/me") {
        RawConnection c(s.port(), source);
        c.send(request("GET", target, (token.empty() ? "" : "Authorization: Bearer " + token + "\r\n") + "Connection: close\r\n"));
        return c.read_response();
    };
    const std::string guess = std::string(64, 'a');
    for (int i = 0; i < 5; ++i) expect_raw_problem(ask("127.0.0.2", guess), 401, "guess " + std::to_string(i));
    const auto limited = ask("127.0.0.2", guess);
    expect_raw_problem(limited, 429, "the sixth guess");
    const auto at = limited.head.find("Retry-After: ");
    ASSERT_NE(at, std::string::npos) << limited.head;
    const int retry_after = std::stoi(limited.head.substr(at + 13));
    EXPECT_GE(retry_after, 1);
    EXPECT_LE(retry_after, 2) << "longer than the window";

    // Blocked, the guessing address is refused even with the right token: it learns nothing.
    expect_raw_problem(ask("127.0.0.2", admin_token), 429, "the right token from the blocked address");
    EXPECT_EQ(ask("127.0.0.2", "", "/api/v1/health").status, 200) << "health needs no token and is never limited";
    // Other addresses are untouched: the right token works and a wrong one is a plain 401.
    EXPECT_EQ(ask("127.0.0.1", admin_token).status, 200) << "the right token from another address";
    expect_raw_problem(ask("127.0.0.3", guess), 401, "one wrong token from a third address");
    // A missing token is not a guess: never limited.
    for (int i = 0; i < 10; ++i) expect_raw_problem(ask("127.0.0.4", ""), 401, "no token " + std::to_string(i));

    // After Retry-After the window is over and the address is served again.
    std::this_thread::sleep_for(std::chrono::seconds(retry_after) + std::chrono::milliseconds(100));
    EXPECT_EQ(ask("127.0.0.2", admin_token).status, 200) << "still blocked after Retry-After";
}

TEST(ServerSecurity, BehindATrustedProxyFailuresCountAgainstTheForwardedClient)
{
    // The proxy is 127.0.0.5; a client connecting from elsewhere may send any X-Forwarded-For.
    TestServer s("sec_proxy", 4, {}, [](server::ServerConfig& c) {
        c.auth_failure_limit = 3;
        c.auth_failure_window_s = 600;
        c.trusted_proxies = {"127.0.0.5"};
    });
    const auto ask = [&](const std::string& source, const std::string& forwarded_for, const std::string& token) {
        RawConnection c(s.port(), source);
        c.send(request("GET", "/api/v1/me", "Authorization: Bearer " + token + "\r\nX-Forwarded-For: " + forwarded_for +
                                                "\r\nConnection: close\r\n"));
        return c.read_response();
    };
    const std::string guess = std::string(64, 'b');
    for (int i = 0; i < 3; ++i) expect_raw_problem(ask("127.0.0.5", "198.51.100.1", guess), 401, "guess " + std::to_string(i));
    expect_raw_problem(ask("127.0.0.5", "198.51.100.1", guess), 429, "the forwarded guesser, over the limit");
    // Another client behind the same proxy is served: the proxy's own address was not blocked.
    EXPECT_EQ(ask("127.0.0.5", "198.51.100.2", admin_token).status, 200) << "one guesser locked out everyone behind the proxy";
    // The guesser cannot escape by prepending an address of its choice: the proxy appends the real one.
    expect_raw_problem(ask("127.0.0.5", "192.0.2.99, 198.51.100.1", admin_token), 429, "a forged hop left of the real one");

    // An untrusted peer's header is ignored: its failures count against its own address.
    for (int i = 0; i < 3; ++i) expect_raw_problem(ask("127.0.0.6", "192.0.2." + std::to_string(i), guess), 401, "direct guess");
    expect_raw_problem(ask("127.0.0.6", "192.0.2.50", guess), 429, "a direct guesser naming a new address each time");
}

TEST(ServerSecurity, RateLimitFlagsParseAndRefuseBadValues)
{
    const std::vector<std::string> base{"--data-root", "/d", "--state-dir", "/s"};
    const auto parse = [&](std::vector<std::string> extra) {
        extra.insert(extra.end(), base.begin(), base.end());
        return server::parse_server_flags(extra);
    };
    const server::ServerConfig defaults = parse({});
    EXPECT_EQ(defaults.auth_failure_limit, 20u);
    EXPECT_EQ(defaults.auth_failure_window_s, 60);
    const server::ServerConfig c = parse({"--auth-fail-limit", "5", "--auth-fail-window", "300"});
    EXPECT_EQ(c.auth_failure_limit, 5u);
    EXPECT_EQ(c.auth_failure_window_s, 300);
    EXPECT_EQ(parse({"--auth-fail-limit", "0"}).auth_failure_limit, 0u) << "0 turns the limit off";
    EXPECT_THROW(parse({"--auth-fail-limit", "-1"}), UsageError);
    EXPECT_THROW(parse({"--auth-fail-window", "0"}), UsageError);
    EXPECT_THROW(parse({"--auth-fail-window"}), UsageError);
    EXPECT_NE(server::server_usage().find("--auth-fail-limit"), std::string::npos);
    // Trusted proxies are kept in inet_ntop's form, the one the server compares peers in.
    EXPECT_TRUE(defaults.trusted_proxies.empty());
    EXPECT_EQ(parse({"--trusted-proxy", "127.0.0.1", "--trusted-proxy", "0:0::1"}).trusted_proxies,
              (std::vector<std::string>{"127.0.0.1", "::1"}));
    EXPECT_THROW(parse({"--trusted-proxy", "localhost"}), UsageError);
    EXPECT_THROW(parse({"--trusted-proxy", "10.0.0.256"}), UsageError);
    EXPECT_THROW(parse({"--trusted-proxy"}), UsageError);
}
