#pragma once
/// \file progress.h
/// \brief Progress lines on stderr ("reading frames 12/48"), throttled, for long CLI commands.

#include <chrono>
#include <cstddef>
#include <functional>
#include <ostream>
#include <string>

namespace stsculpt::cli {

class ProgressPrinter {
public:
    ProgressPrinter(std::ostream& err, std::string label) : err_(err), label_(std::move(label)) {}

    /// A callback for ProgressControl::on_progress.
    std::function<void(std::size_t, std::size_t)> callback()
    {
        return [this](std::size_t done, std::size_t total) {
            const auto now = std::chrono::steady_clock::now();
            if (done != total && now - last_ < std::chrono::milliseconds(200)) return;
            last_ = now;
            err_ << label_ << " " << done << "/" << total << "\n";
        };
    }
    void finish() { err_.flush(); }

private:
    std::ostream& err_;
    std::string label_;
    std::chrono::steady_clock::time_point last_{};
};

} // namespace stsculpt::cli
