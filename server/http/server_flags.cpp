#include "http/server_flags.h"

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <arpa/inet.h>
#include <sys/socket.h>

#include "stsculpt/error.h"

#ifndef STSCULPT_SOURCE_DIR
#define STSCULPT_SOURCE_DIR "."
#endif

namespace stsculpt::server {

namespace fs = std::filesystem;

std::string server_usage()
{
    return "usage: stsculpt-server --data-root DIR --state-dir DIR [--host 127.0.0.1] [--port 8080]\n"
           "                       [--admin-token T] [--demo] [--library postgresql://...]\n"
           "                       [--threads N] [--jobs N] [--web-root DIR] [--max-frames N]\n"
           "                       [--max-source-bytes N[K|M|G|T]] [--memory-budget N[K|M|G|T]]\n"
           "                       [--frame-memory-budget N[K|M|G|T]]\n"
           "                       [--auth-fail-limit N] [--auth-fail-window S] [--trusted-proxy A]\n"
           "                       [--edit-sync normal|full] [--user-quota N[K|M|G|T]] [--export-ttl S]\n"
           "                       [--print-routes] [--help]\n"
           "  --data-root DIR    the only folder animations are read from\n"
           "  --state-dir DIR    the database (feature library, saved editing sessions) and its files\n"
           "  --admin-token T    the admin's token (or env STSCULPT_ADMIN_TOKEN); without it the first\n"
           "                     start creates one and prints a ready-to-open URL\n"
           "  --demo             load the bundled sample deploy/demo/splash-flip-32 for the admin\n"
           "  --library URI      a PostgreSQL library instead of SQLite in the state dir\n"
           "  --threads N        HTTP worker threads (default 32); --jobs N job workers (default 2).\n"
           "                     Each open keep-alive connection holds one worker, so give more\n"
           "                     threads than concurrent clients (a browser opens up to six)\n"
           "  --draco-bits N     Draco position quantisation (default 14); --draco-attribute-bits N\n"
           "                     for curvature levels, 1-15 (default 7, 0 unquantised; region and feature\n"
           "                     indices are integers, always exact); --draco-level N compression 0-10 (default 7)\n"
           "  --max-frames N     the most frame files one animation source may hold (default 10000)\n"
           "  --max-source-bytes N[K|M|G|T]  the most bytes its frame files may hold in all (default 16G);\n"
           "                     a source over either is refused (400) before a frame is read\n"
           "  --memory-budget N[K|M|G|T]  all frame-sized data together: decoded input frames 40%,\n"
           "                     detection cache 10%, edited frames 15%, prepared paste targets 15%\n"
           "                     (these four shared among the loaded animations), encoded frames\n"
           "                     10%; the rest is headroom (GET /api/v1/memory reports each part).\n"
           "                     Without it, each animation may keep 2G of decoded frames, 256M of\n"
           "                     edited frames, 256M of targets and all its detection cache, and the\n"
           "                     encoded frame cache 256M\n"
           "  --frame-memory-budget N[K|M|G|T]  decoded frames one animation keeps in memory, least\n"
           "                     recently used evicted first (default 2G; ignored with --memory-budget)\n"
           "  --auth-fail-limit N  failed authentications per client address and window before\n"
           "                     that address is answered 429 until the window ends (default 20,\n"
           "                     0 no limit); --auth-fail-window S the window in seconds (default 60)\n"
           "  --trusted-proxy A  a reverse proxy's address (repeatable): behind it failures count\n"
           "                     against the client address its X-Forwarded-For names; without it\n"
           "                     every client behind one proxy shares that proxy's address and limit\n"
           "  --edit-sync normal|full  when a saved edit counts as written: normal (default) survives\n"
           "                     a crash or kill -9 of the server; full also a power cut (a disk\n"
           "                     flush per edit)\n"
           "  --user-quota N[K|M|G|T]  bytes one user's saved sessions may hold: edit history, clips,\n"
           "                     export results (default 10G, 0 no limit; past it 403)\n"
           "  --export-ttl S     seconds a finished export's result is kept (default 86400)\n"
           "  --print-routes     print every route as \"METHOD PATH\" and exit\n";
}

ServerConfig parse_server_flags(const std::vector<std::string>& args)
{
    ServerConfig c;
    c.demo_sequence = fs::path(STSCULPT_SOURCE_DIR) / "deploy" / "demo" / "splash-flip-32";
    c.web_root = fs::path(STSCULPT_SOURCE_DIR) / "web_client";
    const auto integer = [](const std::string& flag, const std::string& v, long lo, long hi) {
        char* end = nullptr;
        errno = 0;
        const long n = std::strtol(v.c_str(), &end, 10);
        if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi)
            throw UsageError(flag + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
        return n;
    };
    // An integer of bytes with an optional binary suffix K, M, G or T; at least 1, at most 2^60.
    const auto byte_size = [&integer](const std::string& flag, const std::string& v) {
        static const std::string suffixes = "KMGT";
        const std::size_t unit = v.empty() ? std::string::npos : suffixes.find(v.back());
        const std::string digits = unit == std::string::npos ? v : v.substr(0, v.size() - 1);
        const int shift = unit == std::string::npos ? 0 : 10 * static_cast<int>(unit + 1);
        long n = 0;
        try {
            n = integer(flag, digits, 1, (1L << (60 - shift)));
        } catch (const UsageError&) {
            throw UsageError(flag + " must be a number of bytes from 1 to 2^60, with an optional K, M, G or T, got '" + v + "'");
        }
        return static_cast<std::uintmax_t>(n) << shift;
    };
    // The form cpp-httplib reports a peer in (inet_ntop's), so that a match is a string compare.
    const auto ip_address = [](const std::string& flag, const std::string& v) {
        unsigned char bytes[sizeof(in6_addr)];
        char text[INET6_ADDRSTRLEN];
        const int family = inet_pton(AF_INET, v.c_str(), bytes) == 1 ? AF_INET
                           : inet_pton(AF_INET6, v.c_str(), bytes) == 1 ? AF_INET6 : 0;
        if (family == 0 || !inet_ntop(family, bytes, text, sizeof text))
            throw UsageError(flag + " must be an IPv4 or IPv6 address, got '" + v + "'");
        return std::string(text);
    };
    bool token_given = false;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        const auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
            return args[++i];
        };
        if (a == "--host") c.host = value();
        else if (a == "--port") c.port = static_cast<int>(integer(a, value(), 0, 65535));
        else if (a == "--data-root") c.data_root = value();
        else if (a == "--state-dir") c.state_dir = value();
        else if (a == "--admin-token") { c.admin_token = value(); token_given = true; }
        else if (a == "--demo") c.demo = true;
        else if (a == "--library") c.library_uri = value();
        else if (a == "--threads") c.worker_threads = static_cast<unsigned>(integer(a, value(), 1, 1024));
        else if (a == "--jobs") c.job_threads = static_cast<unsigned>(integer(a, value(), 1, 256));
        else if (a == "--web-root") c.web_root = value();
        else if (a == "--draco-bits") c.draco_position_bits = static_cast<int>(integer(a, value(), 1, 30));
        else if (a == "--draco-attribute-bits") c.draco_attribute_bits = static_cast<int>(integer(a, value(), 0, 15));
        else if (a == "--draco-level") c.draco_level = static_cast<int>(integer(a, value(), 0, 10));
        else if (a == "--max-frames") c.source_limits.max_frames = static_cast<std::size_t>(integer(a, value(), 1, 100000000));
        else if (a == "--max-source-bytes") c.source_limits.max_total_bytes = byte_size(a, value());
        else if (a == "--memory-budget") c.memory_budget = static_cast<std::size_t>(byte_size(a, value()));
        else if (a == "--frame-memory-budget") c.frame_memory_budget = static_cast<std::size_t>(byte_size(a, value()));
        else if (a == "--auth-fail-limit") c.auth_failure_limit = static_cast<unsigned>(integer(a, value(), 0, 1000000));
        else if (a == "--auth-fail-window") c.auth_failure_window_s = static_cast<int>(integer(a, value(), 1, 86400));
        else if (a == "--trusted-proxy") c.trusted_proxies.push_back(ip_address(a, value()));
        else if (a == "--edit-sync") {
            const std::string& v = value();
            if (v == "normal") c.edit_sync = storage::CommitSync::normal;
            else if (v == "full") c.edit_sync = storage::CommitSync::full;
            else throw UsageError("--edit-sync must be normal or full, got '" + v + "'");
        }
        else if (a == "--user-quota") {
            const std::string& v = value();
            c.user_quota_bytes = v == "0" ? 0 : static_cast<std::uint64_t>(byte_size(a, v));
        }
        else if (a == "--export-ttl") c.export_ttl = std::chrono::seconds(integer(a, value(), 1, 100L * 365 * 86400));
        else if (a == "--print-routes") c.print_routes = true;
        else if (a == "--help" || a == "-h") c.help = true;
        else throw UsageError("unknown flag '" + a + "'");
    }
    if (!token_given)
        if (const char* env = std::getenv("STSCULPT_ADMIN_TOKEN")) c.admin_token = env;
    if (token_given && c.admin_token.empty()) throw UsageError("--admin-token must not be empty");
    if (!c.library_uri.empty() && c.library_uri.rfind("postgresql://", 0) != 0 && c.library_uri.rfind("postgres://", 0) != 0)
        throw UsageError("--library must be a postgresql:// URI");
    if (!c.help && !c.print_routes) {
        if (c.data_root.empty()) throw UsageError("--data-root DIR is required");
        if (c.state_dir.empty()) throw UsageError("--state-dir DIR is required");
    }
    return c;
}

} // namespace stsculpt::server
