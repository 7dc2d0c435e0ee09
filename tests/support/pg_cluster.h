#pragma once
// A throwaway PostgreSQL 15 cluster for tests: initdb (or a copy of a template data folder kept
// beside the test binary) and pg_ctl in a temporary folder, listening on a unix socket only, owned
// by the `postgres` system user when the tests run as root (initdb refuses root). Shared by the
// library store suite and the server suites that run against `--library postgresql://...`.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace stsculpt::test {

namespace fs = std::filesystem;

inline const std::string pg_bin = "/usr/lib/postgresql/15/bin/";

inline std::string make_temp_dir(const std::string& prefix) {
    std::string pattern = "/tmp/" + prefix + "-XXXXXX";
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
    return pattern;
}

/// Runs a shell command and returns its standard output; `status` receives the exit status.
inline std::string capture(const std::string& command, int* status = nullptr) {
    std::string out;
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) throw std::runtime_error("popen failed: " + command);
    char buffer[4096];
    std::size_t n = 0;
    while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
    const int rc = pclose(pipe);
    if (status) *status = rc;
    return out;
}

inline std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline int free_port() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = 0;
    socklen_t length = sizeof address;
    int port = 0;
    if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
        port = ntohs(address.sin_port);
    }
    if (fd >= 0) close(fd);
    return port > 0 ? port : 54329;
}

/// A PostgreSQL cluster in a temporary folder, owned by the `postgres` system user when the tests
/// run as root (initdb refuses root). Started on first use, stopped and removed at suite end.
class PgCluster {
public:
    static PgCluster& instance() {
        static PgCluster cluster;
        return cluster;
    }

    /// Empty when the cluster is up, otherwise why it is not.
    const std::string& failure() {
        if (!started_) start();
        return failure_;
    }

    /// A fresh, empty database and its URI.
    std::string new_database() {
        // The cluster's own database is still empty for the first case that runs in this process.
        if (databases_++ == 0) return uri_of("postgres");
        const std::string name = "t" + std::to_string(databases_) + "_" + std::to_string(getpid());
        int status = 0;
        const std::string out = capture(pg_bin + "createdb -h " + dir_ + " -p " + std::to_string(port_) +
                                            " -U postgres " + name + " 2>&1",
                                        &status);
        if (status != 0) throw std::runtime_error("createdb failed: " + out);
        return uri_of(name);
    }

    std::string uri_of(const std::string& database) const {
        return "postgresql:///" + database + "?host=" + dir_ + "&port=" + std::to_string(port_) + "&user=postgres";
    }

    /// Everything in a database as pg_dump prints it (schema and rows).
    std::string dump(const std::string& uri) { return capture(pg_bin + "pg_dump '" + uri + "' 2>&1"); }

    void stop() {
        if (running_) {
            const std::string command = as_owner(pg_bin + "pg_ctl -D " + dir_ + "/data -m immediate -w stop");
            std::system((command + " > /dev/null 2>&1").c_str());
            running_ = false;
        }
        // Also after a failed start, so no half-made cluster is left in /tmp.
        if (!dir_.empty()) {
            std::error_code ec;
            fs::remove_all(dir_, ec);
            dir_.clear();
        }
        // A later suite run (--gtest_repeat) starts a new cluster.
        started_ = false;
        failure_.clear();
        databases_ = 0;
    }

    ~PgCluster() { stop(); }

private:
    std::string as_owner(const std::string& command) const {
        return geteuid() == 0 ? "runuser -u postgres -- " + command : command;
    }

    void start() {
        started_ = true;
        if (!fs::exists(pg_bin + "initdb")) {
            failure_ = "PostgreSQL server binaries missing in " + pg_bin + " (install postgresql-15)";
            return;
        }
        dir_ = make_temp_dir("stsculpt-pg");
        if (geteuid() == 0) {
            const passwd* pw = getpwnam("postgres");
            if (!pw) {
                failure_ = "running as root and there is no 'postgres' user to run initdb as";
                return;
            }
            if (chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) {
                failure_ = "cannot chown " + dir_ + " to postgres";
                return;
            }
        }
        port_ = free_port();
        // initdb's output is redirected by this (possibly root) process; the server log is written by
        // the server's own user, so it needs a file of its own.
        const std::string log = dir_ + "/initdb.log";
        const std::string server_log = dir_ + "/server.log";
        // -N and fsync=off: this cluster lives for one test program; its durability is not under test.
        // CTest runs every case as its own process, so a freshly made data folder is kept beside the
        // test binary as a template and copied (much faster than a new initdb) by later runs.
        const fs::path template_dir = fs::read_symlink("/proc/self/exe").parent_path() / ".pg15-template";
        int status = 0;
        if (fs::exists(template_dir / "PG_VERSION")) {
            status = std::system(("cp -a '" + template_dir.string() + "' " + dir_ + "/data > " + log + " 2>&1").c_str());
            if (status != 0) {
                failure_ = "copying the cluster template " + template_dir.string() + " failed: " + read_text(log);
                return;
            }
        } else {
            status = std::system(
                as_owner(pg_bin + "initdb -N -D " + dir_ + "/data --auth=trust -U postgres > " + log + " 2>&1").c_str());
            if (status != 0) {
                failure_ = "initdb failed (" + std::to_string(status) + "): " + read_text(log);
                return;
            }
            // Published by rename, so a concurrent run sees either no template or a complete one.
            const std::string staging = template_dir.string() + "." + std::to_string(getpid());
            if (std::system(("cp -a " + dir_ + "/data '" + staging + "' > /dev/null 2>&1").c_str()) == 0) {
                std::error_code ec;
                fs::rename(staging, template_dir, ec);
                if (ec) fs::remove_all(staging, ec);
            }
        }
        status = std::system(as_owner(pg_bin + "pg_ctl -D " + dir_ + "/data -l " + server_log + " -o \"-p " +
                                      std::to_string(port_) + " -k " + dir_ +
                                      " -c listen_addresses='' -c fsync=off\" -w start > /dev/null 2>&1")
                                 .c_str());
        running_ = status == 0;
        if (!running_) failure_ = "pg_ctl start failed (" + std::to_string(status) + "): " + read_text(server_log);
    }

    bool started_ = false;
    bool running_ = false;
    std::string failure_;
    std::string dir_;
    int port_ = 0;
    int databases_ = 0;
};

} // namespace stsculpt::test
