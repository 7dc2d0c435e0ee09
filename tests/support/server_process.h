#pragma once
// The built stsculpt-server binary as a child process, as a deployment runs it: on a port it
// chooses itself (--port 0, read back from its "listening on" line), its output in a log file,
// stopped with SIGTERM when the object goes or killed with SIGKILL on demand. Plus the checks the
// crash suites make of what a killed server left: SQLite's own integrity check on a read-only
// connection, and SHA-256 through OpenSSL (not through the server's hashing code).

#include <httplib.h>
#include <openssl/evp.h>
#include <sqlite3.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "pg_cluster.h"

extern char** environ;

namespace stsculpt::test {

/// An integer from the environment (STSCULPT_CRASH_ROUNDS and the like), `fallback` when unset.
inline int env_int(const char* name, int fallback)
{
    const char* v = std::getenv(name);
    return v && *v ? std::atoi(v) : fallback;
}

inline std::string sha256_hex(const std::string& bytes)
{
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (unsigned int i = 0; i < length; ++i) {
        out += hex[digest[i] >> 4];
        out += hex[digest[i] & 15];
    }
    return out;
}

/// `PRAGMA integrity_check` and `PRAGMA foreign_key_check` of a SQLite file, on a read-only
/// connection (a running server may hold it): "ok" when both pass.
inline std::string sqlite_integrity(const fs::path& file)
{
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
        sqlite3_close(db);
        return "cannot open " + file.string();
    }
    std::string result;
    const auto collect = [](void* out, int columns, char** values, char**) {
        for (int i = 0; i < columns; ++i) *static_cast<std::string*>(out) += values[i] ? values[i] : "NULL";
        return 0;
    };
    char* error = nullptr;
    if (sqlite3_exec(db, "PRAGMA integrity_check", collect, &result, &error) != SQLITE_OK) result = error ? error : "error";
    std::string foreign;
    sqlite3_exec(db, "PRAGMA foreign_key_check", collect, &foreign, nullptr);
    sqlite3_free(error);
    sqlite3_close(db);
    return foreign.empty() ? result : result + "; foreign keys: " + foreign;
}

class ServerProcess {
public:
    /// Starts `stsculpt-server --host 127.0.0.1 --port 0 --data-root D --state-dir S
    /// --admin-token T --threads 8` plus `extra` (`--library postgresql://...`, limits) and waits
    /// until it listens. \throw std::runtime_error when it exits first or does not listen in 60 s.
    ServerProcess(const fs::path& data_root, const fs::path& state_dir, const std::string& token, const fs::path& log,
                  const std::vector<std::string>& extra = {})
        : token_(token)
    {
        std::vector<std::string> args{std::string(STSCULPT_BIN_DIR) + "/stsculpt-server",
                                      "--host", "127.0.0.1", "--port", "0", "--data-root", data_root.string(),
                                      "--state-dir", state_dir.string(), "--admin-token", token, "--threads", "8"};
        args.insert(args.end(), extra.begin(), extra.end());
        std::vector<char*> argv;
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) throw std::runtime_error("cannot start " + args[0]);
        const std::string marker = "listening on http://127.0.0.1:";
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
        while (std::chrono::steady_clock::now() < deadline) {
            const std::string text = read_text(log);
            if (const auto at = text.find(marker); at != std::string::npos && text.find('/', at + marker.size()) != std::string::npos) {
                port_ = std::stoi(text.substr(at + marker.size()));
                return;
            }
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                throw std::runtime_error("stsculpt-server exited at start: " + text);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        throw std::runtime_error("stsculpt-server did not report its port: " + read_text(log));
    }
    /// Stops it (stop()) unless stopped or killed already.
    ~ServerProcess() { stop(); }
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    int port() const { return port_; }
    /// A clean stop (SIGTERM, as systemd sends it), waited for. True when the process exited with
    /// status 0 (or was not running any more).
    bool stop()
    {
        if (pid_ <= 0) return true;
        ::kill(pid_, SIGTERM);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
        return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    }
    void kill9()
    {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        pid_ = -1;
    }
    /// A client sending `token` (the admin's by default), 60 s read timeout.
    std::unique_ptr<httplib::Client> client() const { return client(token_); }
    std::unique_ptr<httplib::Client> client(const std::string& token) const
    {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
        c->set_read_timeout(60, 0);
        c->set_connection_timeout(5, 0);
        c->set_default_headers({{"Authorization", "Bearer " + token}});
        return c;
    }

private:
    std::string token_;
    pid_t pid_ = -1;
    int port_ = 0;
};

} // namespace stsculpt::test
