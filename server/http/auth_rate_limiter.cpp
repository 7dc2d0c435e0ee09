#include "http/auth_rate_limiter.h"

#include <algorithm>

namespace stsculpt::server {

std::string client_address(const std::string& peer, const std::string& forwarded_for,
                           const std::vector<std::string>& trusted_proxies)
{
    const auto trusted = [&](const std::string& address) {
        return std::find(trusted_proxies.begin(), trusted_proxies.end(), address) != trusted_proxies.end();
    };
    if (!trusted(peer)) return peer;
    std::vector<std::string> hops;
    std::size_t begin = 0;
    while (begin <= forwarded_for.size()) {
        std::size_t end = forwarded_for.find(',', begin);
        if (end == std::string::npos) end = forwarded_for.size();
        std::size_t first = begin, last = end;
        while (first < last && (forwarded_for[first] == ' ' || forwarded_for[first] == '\t')) ++first;
        while (last > first && (forwarded_for[last - 1] == ' ' || forwarded_for[last - 1] == '\t')) --last;
        if (last > first) hops.push_back(forwarded_for.substr(first, last - first));
        begin = end + 1;
    }
    for (auto hop = hops.rbegin(); hop != hops.rend(); ++hop)
        if (!trusted(*hop)) return *hop;
    return hops.empty() ? peer : hops.front();
}

AuthRateLimiter::AuthRateLimiter(AuthRateLimitOptions options, std::function<Clock::time_point()> now)
    : options_(options), now_(std::move(now))
{
    if (options_.max_failures > 0 && options_.window <= std::chrono::seconds::zero())
        throw UsageError("the authentication failure window must be at least one second");
    options_.max_addresses = std::max<std::size_t>(1, options_.max_addresses);
}

void AuthRateLimiter::check(const std::string& address)
{
    if (options_.max_failures == 0) return;
    const Clock::time_point now = now_();
    std::lock_guard lock(mutex_);
    const auto it = windows_.find(address);
    if (it == windows_.end()) return;
    const Clock::time_point end = it->second.start + options_.window;
    if (now >= end) {
        windows_.erase(it);
        return;
    }
    if (it->second.failures < options_.max_failures) return;
    // Rounded up, so that a client retrying after Retry-After is never still inside the window.
    const auto left = std::chrono::ceil<std::chrono::seconds>(end - now);
    throw TooManyRequestsError("too many failed authentications from this address; retry in " +
                                   std::to_string(left.count()) + " s",
                               std::max(left, std::chrono::seconds(1)));
}

void AuthRateLimiter::record_failure(const std::string& address)
{
    if (options_.max_failures == 0) return;
    const Clock::time_point now = now_();
    std::lock_guard lock(mutex_);
    auto it = windows_.find(address);
    if (it != windows_.end() && now >= it->second.start + options_.window) {
        windows_.erase(it);
        it = windows_.end();
    }
    if (it == windows_.end()) {
        make_room(now);
        it = windows_.emplace(address, Window{now, 0}).first;
    }
    if (it->second.failures < options_.max_failures) ++it->second.failures;
}

std::size_t AuthRateLimiter::tracked_addresses() const
{
    std::lock_guard lock(mutex_);
    return windows_.size();
}

void AuthRateLimiter::make_room(Clock::time_point now)
{
    if (windows_.size() < options_.max_addresses) return;
    std::erase_if(windows_, [&](const auto& entry) { return now >= entry.second.start + options_.window; });
    // Still full: everyone in the table is inside a window. Dropping the oldest window forgives the
    // address closest to being forgiven anyway.
    while (windows_.size() >= options_.max_addresses) {
        const auto oldest = std::min_element(windows_.begin(), windows_.end(), [](const auto& a, const auto& b) {
            return a.second.start < b.second.start;
        });
        windows_.erase(oldest);
    }
}

} // namespace stsculpt::server
