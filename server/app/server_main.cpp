// stsculpt-server: parse flags, build the ServerApp (server/http), stop on SIGINT/SIGTERM, listen.
// Everything else lives in the stsculpt_http library, which the tests drive in-process.
#include <csignal>
#include <iostream>
#include <thread>

#include <pthread.h>

#include "http/route_table.h"
#include "http/server_app.h"

int main(int argc, char** argv)
{
    using namespace stsculpt::server;
    ServerConfig config;
    try {
        config = parse_server_flags(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const stsculpt::UsageError& e) {
        std::cerr << "stsculpt-server: " << e.what() << "\n" << server_usage();
        return 2;
    }
    if (config.help) {
        std::cout << server_usage();
        return 0;
    }
    if (config.print_routes) {
        for (const RouteInfo& r : route_table()) std::cout << r.method << " " << r.path << "\n";
        return 0;
    }
    // Block the stop signals in every thread (threads created later inherit the mask); one thread
    // waits for them with sigwait and stops the server outside any signal handler.
    sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
    try {
        ServerApp app(config);
        const int port = app.bind();
        std::cerr << "stsculpt-server: listening on http://" << config.host << ":" << port << "/\n";
        if (app.admin_token_generated())
            std::cout << "stsculpt-server: admin token created; open http://" << config.host << ":" << port
                      << "/?token=" << app.admin_token() << "\n"
                      << std::flush;
        std::thread([&app, stop_signals] {
            int sig = 0;
            sigwait(&stop_signals, &sig);
            std::cerr << "stsculpt-server: signal " << sig << ", stopping\n";
            app.stop();
        }).detach();
        app.listen();
        app.stop();
    } catch (const stsculpt::UsageError& e) {
        std::cerr << "stsculpt-server: " << e.what() << "\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "stsculpt-server: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
