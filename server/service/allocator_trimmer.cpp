// The allocator trimmer (allocator_trimmer.h).
#include "service/allocator_trimmer.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace stsculpt::server {

long long process_resident_bytes()
{
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
    return -1;
}

AllocatorTrimmer::AllocatorTrimmer(std::size_t budget_bytes, unsigned period_ms)
    : budget_(budget_bytes), period_ms_(period_ms), thread_([this] { loop(); })
{
}

AllocatorTrimmer::~AllocatorTrimmer()
{
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    stop_changed_.notify_all();
    thread_.join();
}

void AllocatorTrimmer::loop()
{
    // A process whose live data stays over the budget would trim at every check; after a trim it
    // waits for the resident set to grow by a quarter of the budget again.
    std::size_t after_last_trim = 0;
    std::unique_lock lock(mutex_);
    while (!stop_changed_.wait_for(lock, std::chrono::milliseconds(period_ms_), [this] { return stop_; })) {
        const long long resident = process_resident_bytes();
        if (resident < 0 || static_cast<std::size_t>(resident) <= std::max(budget_, after_last_trim + budget_ / 4)) continue;
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
        lock.unlock();
        malloc_trim(0);
        ++trims_;
        after_last_trim = static_cast<std::size_t>(std::max(0LL, process_resident_bytes()));
        lock.lock();
#endif
    }
}

} // namespace stsculpt::server
