#pragma once
/// \file server_flags.h
/// \brief stsculpt-server's start-up flags (deploy/configuration.md is their reference).

#include <string>
#include <vector>

#include "service/services.h"

namespace stsculpt::server {

/// Parses start-up flags:
/// `--host H --port P --data-root DIR --state-dir DIR [--admin-token T] [--demo]
///  [--library postgresql://...] [--threads N] [--jobs N] [--web-root DIR] [--max-frames N]
///  [--max-source-bytes N[K|M|G|T]] [--frame-memory-budget N[K|M|G|T]] [--auth-fail-limit N] [--auth-fail-window S]
///  [--trusted-proxy A] [--edit-sync normal|full] [--user-quota N[K|M|G|T]] [--export-ttl S] [--print-routes] [--help]`;
/// STSCULPT_ADMIN_TOKEN when --admin-token is absent. \throw UsageError.
ServerConfig parse_server_flags(const std::vector<std::string>& args);

/// The --help text.
std::string server_usage();

} // namespace stsculpt::server
