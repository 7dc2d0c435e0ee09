#include "http/server_app.h"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <thread>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <regex>
#include <set>

#include <httplib.h>
#include <arpa/inet.h>
#include <sys/socket.h>

#include "api/json_text.h"
#include "http/auth_rate_limiter.h"
#include "http/route_table.h"
#include "stsculpt/error.h"

#ifndef STSCULPT_VERSION
#define STSCULPT_VERSION "0.0.0"
#endif
#ifndef STSCULPT_SOURCE_DIR
#define STSCULPT_SOURCE_DIR "."
#endif

namespace stsculpt::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Sends bytes as they are. httplib compresses a body anew for every response, with brotli at its
/// slowest quality when the client accepts it: three.js's 1.5 MB module took 3.6 s per request
/// instead of 0.09 s, and large JSON (a long sequence's feature list) hundreds of milliseconds. A
/// fixed-length content provider is sent uncompressed, ranges included: on loopback that is
/// fastest, and a remote site compresses at its reverse proxy (deploy/nginx/stsculpt.conf).
void send_uncompressed(httplib::Response& res, std::shared_ptr<const std::string> bytes, std::string type)
{
    if (type.empty()) type = "application/octet-stream";
    if (bytes->empty()) {  // a provider needs a length; an empty body is never compressed
        res.set_content(std::string(), type);
        return;
    }
    res.body.clear();  // httplib sends the provider only while the body is empty
    const std::size_t size = bytes->size();
    // The provider shares the bytes: a cached frame is sent without copying it per request.
    res.set_content_provider(size, type,
                             [bytes = std::move(bytes)](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                 return sink.write(bytes->data() + offset, length);
                             });
}

void send_uncompressed(httplib::Response& res, std::string bytes, std::string type)
{
    send_uncompressed(res, std::make_shared<const std::string>(std::move(bytes)), std::move(type));
}

/// The text of every JSON answer (bodies, problem details, event-stream data). Strings in it may
/// quote what a client or a file supplied, which need not be UTF-8: replaced, never thrown, so an
/// error about a binary file can still be reported.
std::string json_answer_text(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

struct Context {
    const httplib::Request& req;
    httplib::Response& res;
    Principal who;
    std::vector<std::string> params;

    const std::string& param(std::size_t i) const { return params.at(i); }
    /// The body as JSON. \throw UsageError when empty, InputError when it does not parse.
    json body() const
    {
        if (req.body.empty()) throw UsageError("the request needs a JSON body");
        return api::parse_json_text(req.body, "the body");
    }
    void send(const json& j, int status = 200)
    {
        res.status = status;
        send_uncompressed(res, json_answer_text(j), "application/json");
    }
    void send_bytes(const std::vector<std::byte>& b, const std::string& type)
    {
        res.status = 200;
        res.set_content(std::string(reinterpret_cast<const char*>(b.data()), b.size()), type);
    }
};

using Handler = std::function<void(Context&)>;

const char* status_title(int status)
{
    switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 413: return "Payload Too Large";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    default: return status >= 500 ? "Server Error" : "Client Error";
    }
}

void problem(httplib::Response& res, int status, const std::string& detail)
{
    res.status = status;
    const json j{{"type", "about:blank"}, {"title", status_title(status)}, {"status", status}, {"detail", detail}};
    res.set_content(json_answer_text(j), "application/problem+json");
    if (status == 401) res.set_header("WWW-Authenticate", "Bearer");
}

/// The one error mapping of the server.
void map_exception(const httplib::Request& req, httplib::Response& res, std::exception_ptr ep)
{
    try {
        std::rethrow_exception(ep);
    } catch (const AuthError& e) {
        problem(res, 401, e.what());
    } catch (const TooManyRequestsError& e) {
        problem(res, 429, e.what());
        res.set_header("Retry-After", std::to_string(e.retry_after().count()));
    } catch (const ForbiddenError& e) {
        problem(res, 403, e.what());
    } catch (const NotFoundError& e) {
        problem(res, 404, e.what());
    } catch (const ConflictError& e) {
        problem(res, 409, e.what());
    } catch (const UsageError& e) {
        problem(res, 400, e.what());
    } catch (const InputError& e) {
        problem(res, 400, e.what());
    } catch (const json::exception& e) {
        problem(res, 400, std::string("malformed JSON value: ") + e.what());
    } catch (const std::exception& e) {
        std::cerr << "error: " << req.method << " " << req.path << ": " << e.what() << "\n";
        problem(res, 500, "internal server error (logged)");
    } catch (...) {
        std::cerr << "error: " << req.method << " " << req.path << ": unknown exception\n";
        problem(res, 500, "internal server error (logged)");
    }
}

/// OpenAPI template -> regex: `{name}` matches one path segment; everything else literally.
std::string template_regex(const std::string& path)
{
    std::string out;
    for (std::size_t i = 0; i < path.size(); ++i) {
        const char c = path[i];
        if (c == '{') {
            i = path.find('}', i);
            out += "([^/]+)";
        } else if (std::string(".+*?^$()[]|\\").find(c) != std::string::npos) {
            out += '\\';
            out += c;
        } else {
            out += c;
        }
    }
    return out;
}

std::string bearer_token(const httplib::Request& req)
{
    const std::string h = req.get_header_value("Authorization");
    if (h.rfind("Bearer ", 0) == 0) return h.substr(7);
    if (req.has_param("token")) return req.get_param_value("token");
    return {};
}

bool parse_flag01(const httplib::Request& req, const char* name, bool fallback)
{
    if (!req.has_param(name)) return fallback;
    const std::string v = req.get_param_value(name);
    if (v == "1" || v == "true") return true;
    if (v == "0" || v == "false") return false;
    throw UsageError(std::string("query parameter '") + name + "' must be 0 or 1");
}

/// Writes one SSE event; false when the client is gone.
bool sse_write(httplib::DataSink& sink, const std::string& text)
{
    return sink.is_writable() && sink.write(text.data(), text.size());
}

/// A handler whose body is read through httplib's content reader, keeping at most `limit` bytes.
/// httplib 0.11.4 applies its payload limit to a Content-Length only: a chunked body would grow in
/// memory without bound before any handler ran. Past the limit the rest is still read and dropped,
/// so that the connection stays in step (the next request starts where this body ends; answering
/// early would make httplib parse the unread body as requests), and the answer is 413.
httplib::Server::HandlerWithContentReader with_bounded_body(httplib::Server::Handler handler, std::size_t limit)
{
    return [handler = std::move(handler), limit](const httplib::Request& req, httplib::Response& res,
                                                 const httplib::ContentReader& reader) {
        std::string body;
        bool too_large = false;
        const httplib::ContentReceiver keep = [&](const char* data, std::size_t n) {
            if (too_large || n > limit - body.size()) {
                too_large = true;
                std::string().swap(body);
            } else {
                body.append(data, n);
            }
            return true;
        };
        // Multipart bodies are read whole as bytes too (no route takes a form) and then judged as such.
        const bool complete = req.is_multipart_form_data()
                                  ? reader([](const httplib::MultipartFormData&) { return true; }, keep)
                                  : reader(keep);
        if (too_large || res.status == 413)
            return problem(res, 413, "the body is larger than this server's limit of " + std::to_string(limit) + " bytes");
        if (!complete) return problem(res, 400, "the request body could not be read");
        httplib::Request with_body = req;  // its matches still point into req.path, which outlives it
        with_body.body = std::move(body);
        handler(with_body, res);
    };
}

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
    std::map<std::string, Handler> handlers;  ///< "METHOD PATH" -> handler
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

    // ---- handlers, by route
    auto& h = st.handlers;
    h["GET /api/v1/health"] = [](Context& c) { c.send({{"status", "ok"}, {"version", STSCULPT_VERSION}}); };
    h["GET /api/v1/me"] = [](Context& c) { c.send({{"user", c.who.name}, {"admin", c.who.admin}}); };
    h["POST /api/v1/users"] = [&sv](Context& c) { c.send(sv.create_user(c.who, c.body()), 201); };

    h["POST /api/v1/animations"] = [&sv](Context& c) { c.send(sv.create_animation(c.who, c.body()), 202); };
    h["GET /api/v1/animations"] = [&sv](Context& c) { c.send(sv.list_animations(c.who)); };
    h["GET /api/v1/animations/{id}"] = [&sv](Context& c) { c.send(sv.get_animation(c.who, c.param(0))); };
    h["DELETE /api/v1/animations/{id}"] = [&sv](Context& c) {
        sv.delete_animation(c.who, c.param(0));
        c.res.status = 204;
    };
    h["GET /api/v1/animations/{id}/frames/{t}"] = [&sv](Context& c) {
        FrameRequest r;
        const std::string& t = c.param(1);
        if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
            throw UsageError("frame '" + t.substr(0, 16) + "' must be a non-negative integer");
        r.t = std::stoul(t);
        r.edited = parse_flag01(c.req, "edited", true);
        r.attributes = parse_attribute_list(c.req.has_param("attributes") ? c.req.get_param_value("attributes") : "");
        const std::string format = c.req.has_param("format") ? c.req.get_param_value("format") : "";
        const std::string accept = c.req.get_header_value("Accept");
        if (format == "ply" || (format.empty() && accept.find("application/ply") != std::string::npos))
            r.format = FrameFormat::ply;
        else if (format == "obj" || (format.empty() && accept.find("model/obj") != std::string::npos))
            r.format = FrameFormat::obj;
        else if (format.empty() || format == "draco")
            r.format = FrameFormat::draco;
        else
            throw UsageError("query parameter 'format' must be draco, ply or obj");
        const std::string inm = c.req.get_header_value("If-None-Match");
        if (!inm.empty()) {
            const std::string etag = sv.frame_etag(c.who, c.param(0), r);
            if (inm.find(etag) != std::string::npos || inm == "*") {
                c.res.status = 304;
                c.res.set_header("ETag", etag);
                return;
            }
        }
        const EncodedFrame f = sv.read_frame(c.who, c.param(0), r);
        c.res.set_header("ETag", f.etag);
        c.res.set_header("Cache-Control", "private, no-cache");
        c.res.set_header("X-Revision", std::to_string(f.revision));
        if (!f.attributes_header.empty()) c.res.set_header("X-Attributes", f.attributes_header);
        send_uncompressed(c.res, f.body, f.content_type);
    };

    h["PUT /api/v1/animations/{id}/detection"] = [&sv](Context& c) {
        const json j = sv.put_detection(c.who, c.param(0), c.body());
        c.send(j, j.contains("features") ? 200 : 202);
    };
    h["GET /api/v1/animations/{id}/detection"] = [&sv](Context& c) { c.send(sv.get_detection(c.who, c.param(0))); };
    h["POST /api/v1/animations/{id}/paint"] = [&sv](Context& c) { c.send(sv.paint(c.who, c.param(0), c.body())); };
    h["GET /api/v1/animations/{id}/features"] = [&sv](Context& c) {
        c.send(sv.features(c.who, c.param(0),
                           {.include_boundary = parse_flag01(c.req, "include_boundary", false),
                            .include_noise = parse_flag01(c.req, "include_noise", false)}));
    };
    h["PATCH /api/v1/animations/{id}/features/{fid}"] = [&sv](Context& c) {
        c.send(sv.name_feature(c.who, c.param(0), c.param(1), c.body()));
    };
    h["POST /api/v1/animations/{id}/pick"] = [&sv](Context& c) { c.send(sv.pick(c.who, c.param(0), c.body())); };

    h["POST /api/v1/clips"] = [&sv](Context& c) { c.send(sv.create_clip(c.who, c.body()), 201); };
    h["POST /api/v1/clips/import"] = [&sv](Context& c) { c.send(sv.import_clip(c.who, c.req.body), 201); };
    h["GET /api/v1/clips/{id}"] = [&sv](Context& c) { c.send(sv.get_clip(c.who, c.param(0))); };
    h["GET /api/v1/clips/{id}/file"] = [&sv](Context& c) {
        const auto clip = sv.clip(c.who, c.param(0));
        c.send_bytes(clip->file, "application/octet-stream");
        c.res.set_header("Content-Disposition", "attachment; filename=\"" + clip->id + ".stsclip\"");
    };
    h["GET /api/v1/clips/{id}/stamps/{k}/displacement.exr"] = [&sv](Context& c) {
        c.send_bytes(sv.stamp_exr(c.who, c.param(0), c.param(1), "displacement"), "image/x-exr");
    };
    h["GET /api/v1/clips/{id}/stamps/{k}/normal.exr"] = [&sv](Context& c) {
        c.send_bytes(sv.stamp_exr(c.who, c.param(0), c.param(1), "normal"), "image/x-exr");
    };
    h["GET /api/v1/clips/{id}/thumbnail.png"] = [&sv](Context& c) {
        c.send_bytes(sv.clip_thumbnail(c.who, c.param(0)), "image/png");
    };

    h["POST /api/v1/animations/{id}/pastes"] = [&sv](Context& c) { c.send(sv.add_paste(c.who, c.param(0), c.body()), 201); };
    h["GET /api/v1/animations/{id}/pastes"] = [&sv](Context& c) { c.send(sv.list_pastes(c.who, c.param(0))); };
    h["PATCH /api/v1/animations/{id}/pastes/{pid}"] = [&sv](Context& c) {
        c.send(sv.patch_paste(c.who, c.param(0), c.param(1), c.body()));
    };
    h["DELETE /api/v1/animations/{id}/pastes/{pid}"] = [&sv](Context& c) {
        c.send(sv.delete_paste(c.who, c.param(0), c.param(1)));
    };
    h["POST /api/v1/animations/{id}/undo"] = [&sv](Context& c) { c.send(sv.undo(c.who, c.param(0))); };
    h["POST /api/v1/animations/{id}/redo"] = [&sv](Context& c) { c.send(sv.redo(c.who, c.param(0))); };
    h["GET /api/v1/animations/{id}/history"] = [&sv](Context& c) { c.send(sv.history(c.who, c.param(0))); };
    h["GET /api/v1/animations/{id}/project"] = [&sv](Context& c) { c.send(sv.project(c.who, c.param(0))); };
    h["GET /api/v1/animations/{id}/events"] = [&sv](Context& c) {
        const std::shared_ptr<Animation> a = sv.animation(c.who, c.param(0), false);
        // Events after the one the client last saw (Last-Event-ID, as EventSource reconnects
        // send it), else only those from now on.
        auto after = std::make_shared<std::size_t>(sv.event_count(*a));
        const std::string last = c.req.get_header_value("Last-Event-ID");
        if (!last.empty() && last.size() < 10 && last.find_first_not_of("0123456789") == std::string::npos)
            *after = std::min(*after, std::size_t(std::stoul(last)) + 1);
        auto idle = std::make_shared<int>(0);
        c.res.set_header("Cache-Control", "no-cache");
        c.res.set_chunked_content_provider("text/event-stream", [&sv, a, after, idle](std::size_t offset, httplib::DataSink& sink) {
            if (sv.shutting_down() || a->deleted) {
                sink.done();
                return true;
            }
            if (offset == 0) {
                // A first event at once: the client knows the stream is open (and from which
                // revision on it will hear of changes).
                const json hello{{"revision", sv.get_animation_revision(*a)}, {"next_event", *after}};
                return sse_write(sink, "event: hello\ndata: " + json_answer_text(hello) + "\n\n");
            }
            std::size_t first = *after;
            const std::vector<json> events = sv.wait_events(*a, *after, std::chrono::milliseconds(250));
            for (std::size_t i = 0; i < events.size(); ++i)
                if (!sse_write(sink, "id: " + std::to_string(first + i) + "\nevent: revision\ndata: " + json_answer_text(events[i]) + "\n\n"))
                    return false;
            // A comment every ~2 s notices a vanished client (the write fails) so that it never
            // pins a worker.
            if (events.empty() && ++*idle % 8 == 0 && !sse_write(sink, ": keep-alive\n\n")) return false;
            return true;
        });
    };

    h["POST /api/v1/animations/{id}/export"] = [&sv](Context& c) { c.send(sv.start_export(c.who, c.param(0), c.body()), 202); };
    h["GET /api/v1/jobs/{job}"] = [&sv](Context& c) { c.send(sv.job(c.who, c.param(0))->json()); };
    h["DELETE /api/v1/jobs/{job}"] = [&sv](Context& c) {
        sv.cancel_job(c.who, c.param(0));
        c.send(sv.job(c.who, c.param(0))->json(), 202);
    };
    h["GET /api/v1/jobs/{job}/events"] = [&sv](Context& c) {
        const std::shared_ptr<Job> job = sv.job(c.who, c.param(0));
        auto seen = std::make_shared<std::uint64_t>(~std::uint64_t{0});
        auto idle = std::make_shared<int>(0);
        c.res.set_header("Cache-Control", "no-cache");
        c.res.set_chunked_content_provider("text/event-stream", [&sv, job, seen, idle](std::size_t, httplib::DataSink& sink) {
            {
                std::unique_lock lock(job->mutex);
                job->changed.wait_for(lock, std::chrono::milliseconds(250),
                                      [&] { return job->version != *seen || sv.shutting_down(); });
            }
            if (sv.shutting_down()) {
                sink.done();
                return true;
            }
            const std::uint64_t v = job->version;
            if (v != *seen) {
                *seen = v;
                const bool finished = job->finished();
                if (!sse_write(sink, std::string("event: ") + (finished ? "end" : "progress") + "\ndata: " + json_answer_text(job->json()) + "\n\n"))
                    return false;
                if (finished) sink.done();
                return true;
            }
            if (++*idle % 8 == 0 && !sse_write(sink, ": keep-alive\n\n")) return false;
            return true;
        });
    };
    h["GET /api/v1/jobs/{job}/result"] = [&sv](Context& c) {
        const std::shared_ptr<Job> job = sv.job(c.who, c.param(0));
        if (job->state != JobState::done)
            throw ConflictError("job '" + job->id + "' is " + std::string(job_state_name(job->state)) + ", not done");
        std::lock_guard lock(job->mutex);
        if (job->result_bytes.empty()) throw NotFoundError("job '" + job->id + "' has no file result (see its JSON result)");
        c.send_bytes(job->result_bytes, job->result_content_type);
        if (!job->result_file_name.empty())
            c.res.set_header("Content-Disposition", "attachment; filename=\"" + job->result_file_name + "\"");
    };

    h["POST /api/v1/library"] = [&sv](Context& c) { c.send(sv.library_add(c.who, c.body()), 201); };
    h["GET /api/v1/library"] = [&sv](Context& c) {
        c.send(sv.library_list(c.who, c.req.has_param("q") ? c.req.get_param_value("q") : "",
                               c.req.has_param("tag") ? c.req.get_param_value("tag") : ""));
    };
    h["GET /api/v1/library/{id}"] = [&sv](Context& c) { c.send(sv.library_get(c.who, c.param(0))); };
    h["PATCH /api/v1/library/{id}"] = [&sv](Context& c) { c.send(sv.library_update(c.who, c.param(0), c.body())); };
    h["DELETE /api/v1/library/{id}"] = [&sv](Context& c) {
        sv.library_delete(c.who, c.param(0));
        c.res.status = 204;
    };
    h["GET /api/v1/library/{id}/thumbnail.png"] = [&sv](Context& c) {
        c.send_bytes(sv.library_thumbnail(c.who, c.param(0)), "image/png");
    };
    h["POST /api/v1/library/{id}/clip"] = [&sv](Context& c) { c.send(sv.library_clip(c.who, c.param(0)), 201); };

    // ---- registration: exactly the route table, each wrapped in auth and the error mapping
    std::set<std::string> unused;
    for (const auto& [key, handler] : h) unused.insert(key);
    for (const RouteInfo& route : route_table()) {
        const std::string key = route.method + " " + route.path;
        const auto it = h.find(key);
        if (it == h.end()) throw Error("internal: no handler for route " + key);
        unused.erase(key);
        st.registered.push_back(key);
        const bool needs_auth = route.path != "/api/v1/health";
        Handler handler = it->second;
        AuthRateLimiter& limiter = st.auth_limiter;
        const std::size_t max_headers = cfg.max_header_count;
        const std::vector<std::string>& proxies = cfg.trusted_proxies;
        const httplib::Server::Handler wrapped = [&sv, &limiter, &proxies, handler, needs_auth,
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
                    const std::string token = bearer_token(req);
                    try {
                        c.who = sv.authenticate(token);
                    } catch (const AuthError&) {
                        // A missing token is no guess (a browser's first request); a wrong one is.
                        if (!token.empty()) limiter.record_failure(client);
                        throw;
                    }
                }
                for (std::size_t i = 1; i < req.matches.size(); ++i) c.params.push_back(req.matches[i].str());  // req.path is decoded already
                handler(c);
            } catch (...) {
                map_exception(req, res, std::current_exception());
            }
        };
        const std::string pattern = template_regex(route.path);
        if (route.method == "GET") svr.Get(pattern, wrapped);
        else if (route.method == "POST") svr.Post(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (route.method == "PUT") svr.Put(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (route.method == "PATCH") svr.Patch(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        else if (route.method == "DELETE") {
            // httplib takes the plain handler for a DELETE without a body, the reader one otherwise.
            svr.Delete(pattern, wrapped);
            svr.Delete(pattern, with_bounded_body(wrapped, cfg.max_body_bytes));
        } else throw Error("internal: unknown method " + route.method);
    }
    // Last, so that they match only what no route does: httplib would read such a body unbounded
    // before answering 404.
    const auto no_route = with_bounded_body([](const httplib::Request&, httplib::Response& res) { problem(res, 404, "no such route"); },
                                            cfg.max_body_bytes);
    svr.Post(".*", no_route);
    svr.Put(".*", no_route);
    svr.Patch(".*", no_route);
    svr.Delete(".*", no_route);
    if (!unused.empty()) throw Error("internal: handler without a route-table entry: " + *unused.begin());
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

// ------------------------------------------------------------------------------------------------

std::string server_usage()
{
    return "usage: stsculpt-server --data-root DIR --state-dir DIR [--host 127.0.0.1] [--port 8080]\n"
           "                       [--admin-token T] [--demo] [--library postgresql://...]\n"
           "                       [--threads N] [--jobs N] [--web-root DIR] [--max-frames N]\n"
           "                       [--max-source-bytes N[K|M|G|T]] [--frame-memory-budget N[K|M|G|T]]\n"
           "                       [--auth-fail-limit N] [--auth-fail-window S] [--trusted-proxy A]\n"
           "                       [--print-routes] [--help]\n"
           "  --data-root DIR    the only folder animations are read from\n"
           "  --state-dir DIR    the feature library database and stored clips\n"
           "  --admin-token T    the admin's token (or env STSCULPT_ADMIN_TOKEN); without it the first\n"
           "                     start creates one and prints a ready-to-open URL\n"
           "  --demo             load the bundled sample deploy/demo/splash-flip-32 for the admin\n"
           "  --library URI      a PostgreSQL library instead of SQLite in the state dir\n"
           "  --threads N        HTTP worker threads (default 32); --jobs N job workers (default 2).\n"
           "                     Each open keep-alive connection holds one worker, so give more\n"
           "                     threads than concurrent clients (a browser opens up to six)\n"
           "  --draco-bits N     Draco position quantisation (default 14); --draco-attribute-bits N\n"
           "                     for curvature and region (default 10, 0 unquantised; feature indices\n"
           "                     are always exact); --draco-level N compression 0-10 (default 7)\n"
           "  --max-frames N     the most frame files one animation source may hold (default 10000)\n"
           "  --max-source-bytes N[K|M|G]  the most bytes its frame files may hold in all (default 16G);\n"
           "                     a source over either is refused (400) before a frame is read\n"
           "  --frame-memory-budget N[K|M|G]  decoded frames one animation keeps in memory, least\n"
           "                     recently used evicted first (default 2G)\n"
           "  --auth-fail-limit N  failed authentications per client address and window before\n"
           "                     that address is answered 429 until the window ends (default 20,\n"
           "                     0 no limit); --auth-fail-window S the window in seconds (default 60)\n"
           "  --trusted-proxy A  a reverse proxy's address (repeatable): behind it failures count\n"
           "                     against the client address its X-Forwarded-For names\n"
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
        else if (a == "--draco-attribute-bits") c.draco_attribute_bits = static_cast<int>(integer(a, value(), 0, 30));
        else if (a == "--draco-level") c.draco_level = static_cast<int>(integer(a, value(), 0, 10));
        else if (a == "--max-frames") c.source_limits.max_frames = static_cast<std::size_t>(integer(a, value(), 1, 100000000));
        else if (a == "--max-source-bytes") c.source_limits.max_total_bytes = byte_size(a, value());
        else if (a == "--frame-memory-budget") c.frame_memory_budget = static_cast<std::size_t>(byte_size(a, value()));
        else if (a == "--auth-fail-limit") c.auth_failure_limit = static_cast<unsigned>(integer(a, value(), 0, 1000000));
        else if (a == "--auth-fail-window") c.auth_failure_window_s = static_cast<int>(integer(a, value(), 1, 86400));
        else if (a == "--trusted-proxy") c.trusted_proxies.push_back(ip_address(a, value()));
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
