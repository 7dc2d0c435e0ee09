#pragma once
/// \file route_table.h
/// \brief The routes the server serves, as OpenAPI path templates, so that a test can check that
///        proto/openapi.yaml lists exactly these.

#include <string>
#include <vector>

namespace stsculpt::server {

struct RouteInfo {
    std::string method;  ///< "GET", "POST", "PUT", "PATCH", "DELETE"
    std::string path;  ///< OpenAPI template, e.g. "/api/v1/animations/{id}/frames/{t}"
};

/// Every route of the REST API, in registration order.
const std::vector<RouteInfo>& route_table();

} // namespace stsculpt::server
