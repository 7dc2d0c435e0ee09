#pragma once
/// \file auth_rate_limiter.h
/// \brief Limits token guessing: failed authentications are counted per client address, and an
///        address that fails too often is refused (HTTP 429) until its window ends.
///
/// Tokens carry 256 random bits and are compared in constant time (storage/token_hash.h), so
/// guessing cannot succeed; the limit keeps a guesser from burning the server's CPU and log and
/// makes a leaked-token scan visible. It is keyed on the client's address (`client_address`): the
/// TCP peer, or behind a trusted reverse proxy the address that proxy saw, so a client at another
/// address is never refused because of a guesser, whatever token it sends.
///
/// Windows are fixed, one per address, starting at that address's first failure: `max_failures`
/// failures inside `window` block the address until the window ends; after it the count starts
/// from zero. While blocked, every authenticated request from the address is refused before its
/// token is looked at (a correct token included), so a blocked guesser learns nothing.

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "storage/server_errors.h"

namespace stsculpt::server {

/// The address a request's failures count against. When `peer` (the TCP peer) is one of
/// `trusted_proxies`, it is the rightmost entry of `forwarded_for` (the X-Forwarded-For value)
/// that is not itself a trusted proxy: each proxy appends the address it received the request
/// from, so entries right of that one were written by our own proxies, while the client can forge
/// any entry left of it. An untrusted peer's header is ignored, so a guesser cannot pick its own
/// address. When every entry is trusted, the leftmost; without entries, `peer`.
std::string client_address(const std::string& peer, const std::string& forwarded_for,
                           const std::vector<std::string>& trusted_proxies);

struct AuthRateLimitOptions {
    /// Failures per address and window that block it; 0 switches the limit off.
    unsigned max_failures = 20;
    std::chrono::seconds window{60};
    /// Addresses remembered at most (expired ones are dropped first, then the oldest windows), so
    /// that a flood from many addresses cannot grow the table without bound.
    std::size_t max_addresses = 65536;
};

/// Thread-safe; every member may be called concurrently.
class AuthRateLimiter {
public:
    using Clock = std::chrono::steady_clock;

    /// `now` is the clock (tests pass a fake one). \throw UsageError for a zero window with a limit.
    explicit AuthRateLimiter(AuthRateLimitOptions options, std::function<Clock::time_point()> now = Clock::now);

    /// \throw TooManyRequestsError when `address` is blocked now.
    void check(const std::string& address);
    /// Counts one failed authentication from `address`.
    void record_failure(const std::string& address);
    /// Addresses currently remembered (for tests).
    std::size_t tracked_addresses() const;

private:
    struct Window {
        Clock::time_point start;
        unsigned failures = 0;
    };
    void make_room(Clock::time_point now);

    AuthRateLimitOptions options_;
    std::function<Clock::time_point()> now_;
    mutable std::mutex mutex_;
    std::unordered_map<std::string, Window> windows_;
};

} // namespace stsculpt::server
