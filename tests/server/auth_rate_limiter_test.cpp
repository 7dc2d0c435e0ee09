// The failed-authentication limiter without sockets: a fake clock drives the windows.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "http/auth_rate_limiter.h"

using namespace stsculpt;
using namespace stsculpt::server;
using namespace std::chrono_literals;

namespace {

struct FakeClock {
    AuthRateLimiter::Clock::time_point now{std::chrono::hours(1000)};
    std::function<AuthRateLimiter::Clock::time_point()> function()
    {
        return [this] { return now; };
    }
};

/// The Retry-After of a refusal, or -1 when `check` lets the address through.
long long retry_after(AuthRateLimiter& limiter, const std::string& address)
{
    try {
        limiter.check(address);
        return -1;
    } catch (const TooManyRequestsError& e) {
        return e.retry_after().count();
    }
}

} // namespace

TEST(AuthRateLimiter, BlocksAnAddressAtTheLimitForTheRestOfItsWindowOnly)
{
    FakeClock clock;
    AuthRateLimiter limiter({.max_failures = 3, .window = 60s}, clock.function());
    for (int i = 0; i < 2; ++i) limiter.record_failure("10.0.0.1");
    EXPECT_EQ(retry_after(limiter, "10.0.0.1"), -1) << "two failures of three allowed";
    clock.now += 10s;
    limiter.record_failure("10.0.0.1");
    // The window began at the first failure, 10 s ago: 50 s remain.
    EXPECT_EQ(retry_after(limiter, "10.0.0.1"), 50);
    EXPECT_EQ(retry_after(limiter, "10.0.0.2"), -1) << "another address is not affected";
    clock.now += 49s + 500ms;
    EXPECT_EQ(retry_after(limiter, "10.0.0.1"), 1) << "half a second left rounds up to one";
    clock.now += 500ms;
    EXPECT_EQ(retry_after(limiter, "10.0.0.1"), -1) << "the window is over";
}

TEST(AuthRateLimiter, CountStartsAgainAfterTheWindow)
{
    FakeClock clock;
    AuthRateLimiter limiter({.max_failures = 2, .window = 5s}, clock.function());
    limiter.record_failure("a");
    clock.now += 6s;
    limiter.record_failure("a");
    EXPECT_EQ(retry_after(limiter, "a"), -1) << "the first failure belongs to an expired window";
    limiter.record_failure("a");
    EXPECT_EQ(retry_after(limiter, "a"), 5);
}

TEST(AuthRateLimiter, ZeroLimitNeverBlocksAndAZeroWindowIsRefused)
{
    FakeClock clock;
    AuthRateLimiter off({.max_failures = 0, .window = 60s}, clock.function());
    for (int i = 0; i < 1000; ++i) off.record_failure("a");
    EXPECT_EQ(retry_after(off, "a"), -1);
    EXPECT_EQ(off.tracked_addresses(), 0u);
    EXPECT_THROW(AuthRateLimiter({.max_failures = 1, .window = 0s}), UsageError);
}

TEST(AuthRateLimiter, AddressTableStaysBoundedDroppingExpiredThenOldest)
{
    FakeClock clock;
    AuthRateLimiter limiter({.max_failures = 1, .window = 60s, .max_addresses = 3}, clock.function());
    limiter.record_failure("old");
    clock.now += 61s;
    limiter.record_failure("b");
    clock.now += 1s;
    limiter.record_failure("c");
    clock.now += 1s;
    limiter.record_failure("d");  // table full: "old" has expired and goes first
    EXPECT_EQ(limiter.tracked_addresses(), 3u);
    EXPECT_GT(retry_after(limiter, "b"), 0);
    clock.now += 1s;
    limiter.record_failure("e");  // nothing expired: the oldest window ("b") goes
    EXPECT_EQ(limiter.tracked_addresses(), 3u);
    EXPECT_EQ(retry_after(limiter, "b"), -1);
    EXPECT_GT(retry_after(limiter, "c"), 0);
    EXPECT_GT(retry_after(limiter, "e"), 0);
}

TEST(AuthRateLimiter, ConcurrentFailuresAreAllCounted)
{
    FakeClock clock;
    AuthRateLimiter limiter({.max_failures = 800, .window = 60s}, clock.function());
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t)
        threads.emplace_back([&] {
            for (int i = 0; i < 99; ++i) limiter.record_failure("a");
        });
    for (auto& t : threads) t.join();
    EXPECT_EQ(retry_after(limiter, "a"), -1) << "792 failures of 800";
    for (int i = 0; i < 8; ++i) limiter.record_failure("a");
    EXPECT_EQ(retry_after(limiter, "a"), 60);
}

TEST(ClientAddress, AnUntrustedPeerIsTheClientWhateverItsHeaderSays)
{
    EXPECT_EQ(client_address("10.0.0.9", "", {}), "10.0.0.9");
    EXPECT_EQ(client_address("10.0.0.9", "1.2.3.4", {}), "10.0.0.9") << "a guesser cannot choose its own address";
    EXPECT_EQ(client_address("10.0.0.9", "1.2.3.4", {"127.0.0.1"}), "10.0.0.9");
}

TEST(ClientAddress, BehindTrustedProxiesTheRightmostUntrustedHopIsTheClient)
{
    const std::vector<std::string> proxies{"127.0.0.1", "10.0.0.2"};
    // nginx's $proxy_add_x_forwarded_for appends the address it was reached from.
    EXPECT_EQ(client_address("127.0.0.1", "203.0.113.7", proxies), "203.0.113.7");
    // Whatever the client wrote left of that is not believed.
    EXPECT_EQ(client_address("127.0.0.1", "6.6.6.6, 203.0.113.7", proxies), "203.0.113.7");
    // A chain of our own proxies is skipped from the right; spaces and empty entries are ignored.
    EXPECT_EQ(client_address("127.0.0.1", " 6.6.6.6 ,203.0.113.7 , ,10.0.0.2", proxies), "203.0.113.7");
    EXPECT_EQ(client_address("127.0.0.1", "::ffff:198.51.100.1,10.0.0.2", proxies), "::ffff:198.51.100.1");
    // Only trusted hops, or no header: the leftmost hop, else the peer itself.
    EXPECT_EQ(client_address("127.0.0.1", "10.0.0.2, 127.0.0.1", proxies), "10.0.0.2");
    EXPECT_EQ(client_address("127.0.0.1", "", proxies), "127.0.0.1");
    EXPECT_EQ(client_address("127.0.0.1", " , ", proxies), "127.0.0.1");
}
