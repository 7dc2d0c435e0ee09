#include "http/route_table.h"

#include <algorithm>
#include <memory>

#include "http/frame_query.h"
#include "stsculpt/error.h"

#ifndef STSCULPT_VERSION
#define STSCULPT_VERSION "0.0.0"
#endif

namespace stsculpt::server {

using nlohmann::json;

const std::vector<Route>& routes()
{
    // Names of path parameters as in proto/openapi.yaml ({id}, {t}, {job}, {pid}, {fid}, {k}).
    static const std::vector<Route> table{
        {"GET", "/api/v1/health", false,
         [](Services&, Context& c) { c.send({{"status", "ok"}, {"version", STSCULPT_VERSION}}); }},
        {"GET", "/api/v1/me", false,
         [](Services&, Context& c) { c.send({{"user", c.who.name}, {"admin", c.who.admin}}); }},
        {"GET", "/api/v1/memory", false, [](Services& sv, Context& c) { c.send(sv.memory(c.who)); }},
        {"POST", "/api/v1/users", false,
         [](Services& sv, Context& c) { c.send(sv.create_user(c.who, c.body()), 201); }},
        {"POST", "/api/v1/animations", false,
         [](Services& sv, Context& c) { c.send(sv.create_animation(c.who, c.body()), 202); }},
        {"GET", "/api/v1/animations", false,
         [](Services& sv, Context& c) { c.send(sv.list_animations(c.who)); }},
        {"GET", "/api/v1/animations/{id}", false,
         [](Services& sv, Context& c) { c.send(sv.get_animation(c.who, c.param(0))); }},
        {"DELETE", "/api/v1/animations/{id}", false,
         [](Services& sv, Context& c) {
            sv.delete_animation(c.who, c.param(0));
            c.res.status = 204;
        }},
        {"GET", "/api/v1/animations/{id}/frames/{t}", false,
         [](Services& sv, Context& c) {
            const FrameRequest r = parse_frame_request(c.req, c.param(1));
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
            // Draco and PLY always name their attributes, the empty list included.
            if (r.format != FrameFormat::obj) c.res.set_header("X-Attributes", f.attributes_header);
            if (!f.lod_header.empty()) c.res.set_header("X-Lod", f.lod_header);
            send_uncompressed(c.res, f.body, f.content_type);
        }},
        {"PUT", "/api/v1/animations/{id}/detection", false,
         [](Services& sv, Context& c) {
            const json j = sv.put_detection(c.who, c.param(0), c.body(), parse_detection_playhead(c.req));
            c.send(j, j.contains("features") ? 200 : 202);
        }},
        {"GET", "/api/v1/animations/{id}/detection", false,
         [](Services& sv, Context& c) { c.send(sv.get_detection(c.who, c.param(0))); }},
        {"POST", "/api/v1/animations/{id}/paint", false,
         [](Services& sv, Context& c) { c.send(sv.paint(c.who, c.param(0), c.body())); }},
        {"GET", "/api/v1/animations/{id}/features", false,
         [](Services& sv, Context& c) {
            c.send(sv.features(c.who, c.param(0),
                               {.include_boundary = parse_flag01(c.req, "include_boundary", false),
                                .include_noise = parse_flag01(c.req, "include_noise", false)}));
        }},
        {"PATCH", "/api/v1/animations/{id}/features/{fid}", false,
         [](Services& sv, Context& c) {
            c.send(sv.name_feature(c.who, c.param(0), c.param(1), c.body()));
        }},
        {"POST", "/api/v1/animations/{id}/pick", false,
         [](Services& sv, Context& c) { c.send(sv.pick(c.who, c.param(0), c.body())); }},
        {"POST", "/api/v1/clips", false,
         [](Services& sv, Context& c) { c.send_created(sv.create_clip(c.who, c.body()), "/api/v1/clips/"); }},
        {"POST", "/api/v1/clips/import", false,
         [](Services& sv, Context& c) { c.send_created(sv.import_clip(c.who, c.req.body), "/api/v1/clips/"); }},
        {"GET", "/api/v1/clips/{id}", false,
         [](Services& sv, Context& c) { c.send(sv.get_clip(c.who, c.param(0))); }},
        {"DELETE", "/api/v1/clips/{id}", false,
         [](Services& sv, Context& c) {
            sv.delete_clip(c.who, c.param(0));
            c.res.status = 204;
        }},
        {"GET", "/api/v1/clips/{id}/file", true,
         [](Services& sv, Context& c) {
            c.send_bytes(sv.clip_file(c.who, c.param(0)), "application/octet-stream");
            c.res.set_header("Content-Disposition", "attachment; filename=\"" + c.param(0) + ".stsclip\"");
        }},
        {"GET", "/api/v1/clips/{id}/stamps/{k}/displacement.exr", true,
         [](Services& sv, Context& c) {
            c.send_bytes(sv.stamp_exr(c.who, c.param(0), c.param(1), "displacement"), "image/x-exr");
        }},
        {"GET", "/api/v1/clips/{id}/stamps/{k}/normal.exr", true,
         [](Services& sv, Context& c) {
            c.send_bytes(sv.stamp_exr(c.who, c.param(0), c.param(1), "normal"), "image/x-exr");
        }},
        {"GET", "/api/v1/clips/{id}/thumbnail.png", true,
         [](Services& sv, Context& c) {
            c.send_bytes(sv.clip_thumbnail(c.who, c.param(0)), "image/png");
        }},
        {"POST", "/api/v1/animations/{id}/pastes", false,
         [](Services& sv, Context& c) { c.send(sv.add_paste(c.who, c.param(0), c.body()), 201); }},
        {"GET", "/api/v1/animations/{id}/pastes", false,
         [](Services& sv, Context& c) { c.send(sv.list_pastes(c.who, c.param(0))); }},
        {"PATCH", "/api/v1/animations/{id}/pastes/{pid}", false,
         [](Services& sv, Context& c) {
            c.send(sv.patch_paste(c.who, c.param(0), c.param(1), c.body()));
        }},
        {"DELETE", "/api/v1/animations/{id}/pastes/{pid}", false,
         [](Services& sv, Context& c) {
            c.send(sv.delete_paste(c.who, c.param(0), c.param(1)));
        }},
        {"POST", "/api/v1/animations/{id}/undo", false,
         [](Services& sv, Context& c) { c.send(sv.undo(c.who, c.param(0))); }},
        {"POST", "/api/v1/animations/{id}/redo", false,
         [](Services& sv, Context& c) { c.send(sv.redo(c.who, c.param(0))); }},
        {"GET", "/api/v1/animations/{id}/history", false,
         [](Services& sv, Context& c) { c.send(sv.history(c.who, c.param(0))); }},
        {"GET", "/api/v1/animations/{id}/project", false,
         [](Services& sv, Context& c) { c.send(sv.project(c.who, c.param(0))); }},
        {"GET", "/api/v1/animations/{id}/events", true,
         [](Services& sv, Context& c) {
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
                for (std::size_t i = 0; i < events.size(); ++i) {
                    // A change is a "revision" event; other kinds (a restore's progress) name theirs.
                    json data = events[i];
                    const std::string type = data.value("event", "revision");
                    data.erase("event");
                    if (!sse_write(sink, "id: " + std::to_string(first + i) + "\nevent: " + type + "\ndata: " + json_answer_text(data) + "\n\n"))
                        return false;
                }
                // A comment every ~2 s notices a vanished client (the write fails) so that it never
                // pins a worker.
                if (events.empty() && ++*idle % 8 == 0 && !sse_write(sink, ": keep-alive\n\n")) return false;
                return true;
            });
        }},
        {"POST", "/api/v1/animations/{id}/export", false,
         [](Services& sv, Context& c) { c.send(sv.start_export(c.who, c.param(0), c.body()), 202); }},
        {"GET", "/api/v1/jobs/{job}", false,
         [](Services& sv, Context& c) { c.send(sv.job(c.who, c.param(0))->json()); }},
        {"DELETE", "/api/v1/jobs/{job}", false,
         [](Services& sv, Context& c) {
            sv.cancel_job(c.who, c.param(0));
            c.send(sv.job(c.who, c.param(0))->json(), 202);
        }},
        {"GET", "/api/v1/jobs/{job}/events", true,
         [](Services& sv, Context& c) {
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
        }},
        {"GET", "/api/v1/jobs/{job}/result", true,
         [](Services& sv, Context& c) {
            const Services::JobResult result = sv.job_result(c.who, c.param(0));
            c.send_file(result.file.stream, result.file.bytes, result.content_type);
            if (!result.file_name.empty())
                c.res.set_header("Content-Disposition", "attachment; filename=\"" + result.file_name + "\"");
        }},
        {"POST", "/api/v1/library", false,
         [](Services& sv, Context& c) { c.send_created(sv.library_add(c.who, c.body()), "/api/v1/library/"); }},
        {"GET", "/api/v1/library", false,
         [](Services& sv, Context& c) {
            c.send(sv.library_list(c.who, c.req.has_param("q") ? c.req.get_param_value("q") : "",
                                   c.req.has_param("tag") ? c.req.get_param_value("tag") : ""));
        }},
        {"GET", "/api/v1/library/{id}", false,
         [](Services& sv, Context& c) { c.send(sv.library_get(c.who, c.param(0))); }},
        {"PATCH", "/api/v1/library/{id}", false,
         [](Services& sv, Context& c) { c.send(sv.library_update(c.who, c.param(0), c.body())); }},
        {"DELETE", "/api/v1/library/{id}", false,
         [](Services& sv, Context& c) {
            sv.library_delete(c.who, c.param(0));
            c.res.status = 204;
        }},
        {"GET", "/api/v1/library/{id}/thumbnail.png", true,
         [](Services& sv, Context& c) {
            c.send_bytes(sv.library_thumbnail(c.who, c.param(0)), "image/png");
        }},
        {"POST", "/api/v1/library/{id}/clip", false,
         [](Services& sv, Context& c) { c.send_created(sv.library_clip(c.who, c.param(0)), "/api/v1/clips/"); }},
    };
    return table;
}

const std::vector<RouteInfo>& route_table()
{
    static const std::vector<RouteInfo> table = [] {
        std::vector<RouteInfo> out;
        for (const Route& r : routes()) out.push_back({r.method, r.path});
        return out;
    }();
    return table;
}

} // namespace stsculpt::server
