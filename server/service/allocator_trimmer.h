#pragma once
/// \file allocator_trimmer.h
/// \brief Gives freed heap memory back to the system when the process passes its memory budget.
///
/// glibc's allocator keeps what a thread frees in that thread's arena for reuse; frame-sized
/// buffers (10-30 MB at a million vertices) are served from the arenas once the first ones are
/// freed (the dynamic mmap threshold rises to 32 MB), so after a pass over a long sequence each
/// arena holds its own peak. Measured on 300 frames of 820k vertices under a 3 GB budget, this
/// retention reached 3.4 GB over the budgeted parts. malloc_trim(0) returns the free pages of
/// every arena (madvise), without the cost of serving every large buffer from mmap (which made the
/// same run 2-5 times slower).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>

namespace stsculpt::server {

class AllocatorTrimmer {
public:
    /// Checks the resident set every `period_ms` and trims when it passes `budget_bytes`.
    AllocatorTrimmer(std::size_t budget_bytes, unsigned period_ms = 500);
    ~AllocatorTrimmer();
    AllocatorTrimmer(const AllocatorTrimmer&) = delete;
    AllocatorTrimmer& operator=(const AllocatorTrimmer&) = delete;

    /// Trims done so far.
    std::size_t trims() const { return trims_; }

private:
    void loop();

    std::size_t budget_;
    unsigned period_ms_;
    std::atomic<std::size_t> trims_{0};
    std::mutex mutex_;
    std::condition_variable stop_changed_;
    bool stop_ = false;
    std::thread thread_;
};

/// This process's resident set (VmRSS) in bytes, or -1 where /proc does not tell.
long long process_resident_bytes();

} // namespace stsculpt::server
