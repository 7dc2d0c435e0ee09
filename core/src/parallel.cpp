#include "stsculpt/parallel.h"

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt {

void parallel_for(std::size_t count, const std::function<void(std::size_t)>& work, const ProgressControl& control)
{
    if (count == 0) return;
    unsigned threads = control.threads ? control.threads : std::max(1u, std::thread::hardware_concurrency());
    threads = static_cast<unsigned>(std::min<std::size_t>(threads, count));

    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::mutex mutex;  // guards the fields below and serialises on_progress
    std::size_t done = 0;
    std::size_t failed_index = count;
    std::exception_ptr failure;

    auto worker = [&] {
        for (;;) {
            if (failed.load(std::memory_order_relaxed)) return;
            if (control.cancel && control.cancel->load(std::memory_order_relaxed)) return;
            const std::size_t i = next.fetch_add(1);
            if (i >= count) return;
            try {
                work(i);
            } catch (...) {
                std::lock_guard lock(mutex);
                if (i < failed_index) {
                    failed_index = i;
                    failure = std::current_exception();
                }
                failed = true;
                return;
            }
            std::lock_guard lock(mutex);
            ++done;
            if (control.on_progress) control.on_progress(done, count);
        }
    };

    if (threads <= 1) {
        worker();
    } else {
        std::vector<std::jthread> pool;
        pool.reserve(threads - 1);
        for (unsigned k = 1; k < threads; ++k) pool.emplace_back(worker);
        worker();
    }
    if (failure) std::rethrow_exception(failure);
    if (done < count) throw CancelledError();
}

} // namespace stsculpt
