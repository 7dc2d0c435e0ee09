#pragma once
/// \file frame_cache.h
/// \brief The LRU cache of encoded frames behind `GET .../frames/{t}`, within --frame-cache bytes.

#include <cstddef>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "service/services.h"

namespace stsculpt::server {

/// Keyed by ETag, which names animation, revision, frame, edited, attributes and format, so an
/// entry never goes stale: a new revision is a new key. A frame larger than the budget is not kept.
struct Services::FrameCache {
    std::mutex mutex;
    std::size_t budget;
    std::size_t bytes = 0;
    std::list<EncodedFrame> order;  ///< most recent first
    std::unordered_map<std::string, std::list<EncodedFrame>::iterator> index;

    explicit FrameCache(std::size_t b) : budget(b) {}

    std::optional<EncodedFrame> get(const std::string& key)
    {
        std::lock_guard lock(mutex);
        const auto it = index.find(key);
        if (it == index.end()) return std::nullopt;
        order.splice(order.begin(), order, it->second);
        return *it->second;
    }
    void put(const EncodedFrame& frame)
    {
        std::lock_guard lock(mutex);
        if (index.count(frame.etag) || frame.body->size() > budget) return;
        order.push_front(frame);
        index[frame.etag] = order.begin();
        bytes += frame.body->size();
        while (bytes > budget && !order.empty()) {
            bytes -= order.back().body->size();
            index.erase(order.back().etag);
            order.pop_back();
        }
    }
};

} // namespace stsculpt::server
