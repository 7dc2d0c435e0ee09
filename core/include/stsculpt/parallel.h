#pragma once
/// \file parallel.h
/// \brief Work over the frames of a sequence on every core, with progress and cancellation.

#include <atomic>
#include <cstddef>
#include <functional>

namespace stsculpt {

/// Progress and cancellation for long work. Both members may be empty.
struct ProgressControl {
    /// Called as items finish, from worker threads but never concurrently, with (done, total).
    std::function<void(std::size_t done, std::size_t total)> on_progress;
    /// When it becomes true, workers stop taking new items and the call throws CancelledError.
    const std::atomic<bool>* cancel = nullptr;
    /// Worker threads; 0 means std::thread::hardware_concurrency().
    unsigned threads = 0;
};

/// Calls work(i) for every i in [0, count), items handed out in increasing order to the workers.
/// \post every item ran, or the call threw.
/// \throw CancelledError when cancelled; otherwise the exception of the lowest-indexed item that
///        threw (items after a failure are not started).
void parallel_for(std::size_t count, const std::function<void(std::size_t)>& work,
                  const ProgressControl& control = {});

} // namespace stsculpt
