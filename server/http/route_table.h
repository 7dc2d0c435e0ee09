#pragma once
/// \file route_table.h
/// \brief The REST API's routes, each with its handler: one table, from which the server registers
///        its handlers and `stsculpt-server --print-routes` prints what proto/openapi.yaml must list
///        (tests/contract checks that they are equal).

#include <string>
#include <vector>

#include "http/transport.h"

namespace stsculpt::server {

struct Route {
    const char* method;  ///< "GET", "POST", "PUT", "PATCH", "DELETE"
    const char* path;  ///< OpenAPI template, e.g. "/api/v1/animations/{id}/frames/{t}"
    /// Whether `?token=` authenticates here: only where a browser cannot set headers (an
    /// EventSource, an <img>, a download link), since tokens in URLs reach histories and logs.
    bool token_in_query;
    Handler handler;
};

/// Every route of the REST API, in the order of proto/openapi.yaml.
const std::vector<Route>& routes();

struct RouteInfo {
    std::string method;
    std::string path;
};

/// The (method, path) of every route, in routes() order.
const std::vector<RouteInfo>& route_table();

} // namespace stsculpt::server
