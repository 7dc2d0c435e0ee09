#pragma once
/// \file server_errors.h
/// \brief The server's own error types, beside the core's (stsculpt/error.h: UsageError,
///        InputError, NotFoundError). http/transport.h maps each to its HTTP status, in one place.

#include <chrono>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt::server {

/// No valid token (HTTP 401).
class AuthError : public Error {
public:
    using Error::Error;
};

/// A resource of another user that is not shared (HTTP 403).
class ForbiddenError : public Error {
public:
    using Error::Error;
};

/// Storing what a request asks for would take its user over --user-quota (HTTP 403, the detail
/// naming the quota).
class QuotaError : public Error {
public:
    using Error::Error;
};

/// The request is valid but the resource's state does not allow it (HTTP 409): an animation still
/// loading, attributes asked for an edited frame whose vertices are not the input's.
class ConflictError : public Error {
public:
    using Error::Error;
};

/// An address that failed authentication too often (HTTP 429 with Retry-After).
class TooManyRequestsError : public Error {
public:
    TooManyRequestsError(const std::string& message, std::chrono::seconds retry_after)
        : Error(message), retry_after_(retry_after) {}
    /// Whole seconds until the address is served again (at least 1).
    std::chrono::seconds retry_after() const { return retry_after_; }

private:
    std::chrono::seconds retry_after_;
};

} // namespace stsculpt::server
