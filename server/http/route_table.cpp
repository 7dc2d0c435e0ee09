#include "http/route_table.h"

namespace stsculpt::server {

const std::vector<RouteInfo>& route_table()
{
    // Spec rest-api.md, in its order; names of path parameters exactly as there ({id}, {t}, {job},
    // {pid}, {fid}, {k}). server_app.cpp registers one handler per entry and refuses to start when a
    // handler is missing or one has no entry here, so this list is the server's real route set.
    static const std::vector<RouteInfo> routes{
        {"GET", "/api/v1/health"},
        {"GET", "/api/v1/me"},
        {"POST", "/api/v1/users"},
        {"POST", "/api/v1/animations"},
        {"GET", "/api/v1/animations"},
        {"GET", "/api/v1/animations/{id}"},
        {"DELETE", "/api/v1/animations/{id}"},
        {"GET", "/api/v1/animations/{id}/frames/{t}"},
        {"PUT", "/api/v1/animations/{id}/detection"},
        {"GET", "/api/v1/animations/{id}/detection"},
        {"POST", "/api/v1/animations/{id}/paint"},
        {"GET", "/api/v1/animations/{id}/features"},
        {"PATCH", "/api/v1/animations/{id}/features/{fid}"},
        {"POST", "/api/v1/animations/{id}/pick"},
        {"POST", "/api/v1/clips"},
        {"POST", "/api/v1/clips/import"},
        {"GET", "/api/v1/clips/{id}"},
        {"GET", "/api/v1/clips/{id}/file"},
        {"GET", "/api/v1/clips/{id}/stamps/{k}/displacement.exr"},
        {"GET", "/api/v1/clips/{id}/stamps/{k}/normal.exr"},
        {"GET", "/api/v1/clips/{id}/thumbnail.png"},
        {"POST", "/api/v1/animations/{id}/pastes"},
        {"GET", "/api/v1/animations/{id}/pastes"},
        {"PATCH", "/api/v1/animations/{id}/pastes/{pid}"},
        {"DELETE", "/api/v1/animations/{id}/pastes/{pid}"},
        {"POST", "/api/v1/animations/{id}/undo"},
        {"POST", "/api/v1/animations/{id}/redo"},
        {"GET", "/api/v1/animations/{id}/history"},
        {"GET", "/api/v1/animations/{id}/project"},
        {"GET", "/api/v1/animations/{id}/events"},
        {"POST", "/api/v1/animations/{id}/export"},
        {"GET", "/api/v1/jobs/{job}"},
        {"DELETE", "/api/v1/jobs/{job}"},
        {"GET", "/api/v1/jobs/{job}/events"},
        {"GET", "/api/v1/jobs/{job}/result"},
        {"POST", "/api/v1/library"},
        {"GET", "/api/v1/library"},
        {"GET", "/api/v1/library/{id}"},
        {"PATCH", "/api/v1/library/{id}"},
        {"DELETE", "/api/v1/library/{id}"},
        {"GET", "/api/v1/library/{id}/thumbnail.png"},
        {"POST", "/api/v1/library/{id}/clip"},
    };
    return routes;
}

} // namespace stsculpt::server
