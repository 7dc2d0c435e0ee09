// The memory budget's shares (memory_budget.h), handing them to the animations, and the memory
// report (GET /api/v1/memory).
#include <algorithm>
#include <limits>

#include "service/allocator_trimmer.h"
#include "service/frame_cache.h"
#include "service/memory_budget.h"
#include "service/services.h"

namespace stsculpt::server {

using nlohmann::json;

MemoryShares memory_shares(const ServerConfig& config, std::size_t animations)
{
    const auto at_least_one = [](double bytes) { return std::max<std::size_t>(1, static_cast<std::size_t>(bytes)); };
    if (config.memory_budget == 0)
        return {.input_frames = std::max<std::size_t>(1, config.frame_memory_budget),
                .edited_frames = std::max<std::size_t>(1, config.edited_frame_bytes),
                .prepared_targets = std::max<std::size_t>(1, config.prepared_target_bytes),
                .detection_cache = std::numeric_limits<std::size_t>::max(),
                .encoded_frames = std::max<std::size_t>(1, config.frame_cache_bytes),
                .clips = std::max<std::size_t>(1, config.clip_memory_bytes)};
    const double total = static_cast<double>(config.memory_budget);
    const double n = static_cast<double>(std::max<std::size_t>(1, animations));
    return {.input_frames = at_least_one(total * input_frame_share / n),
            .edited_frames = at_least_one(total * edited_frame_share / n),
            .prepared_targets = at_least_one(total * prepared_target_share / n),
            .detection_cache = at_least_one(total * detection_cache_share / n),
            .encoded_frames = at_least_one(total * encoded_frame_share),
            .clips = at_least_one(total * clip_share)};
}

std::vector<MemoryShares> memory_shares_by_demand(const ServerConfig& config, std::span<const std::size_t> demands)
{
    const std::size_t n = demands.size();
    const MemoryShares equal = memory_shares(config, n);
    if (config.memory_budget == 0 || n == 0) return std::vector<MemoryShares>(n, equal);
    // Water-filling: the smallest demands are met first; the rest share what is left equally.
    const double total = static_cast<double>(config.memory_budget) * input_frame_share;
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    const auto demand = [&](std::size_t i) {
        return demands[i] == 0 ? std::numeric_limits<double>::infinity() : demand_headroom * static_cast<double>(demands[i]);
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return demand(a) < demand(b); });
    std::vector<double> portion(n, 0);
    double left = total;
    std::size_t k = 0;
    for (; k < n && demand(order[k]) <= left / static_cast<double>(n - k); ++k) {
        portion[order[k]] = demand(order[k]);
        left -= demand(order[k]);
    }
    // Everyone met: the surplus is divided equally; else the unmet ones share what is left.
    const double level = k == n ? left / static_cast<double>(n) : left / static_cast<double>(n - k);
    for (std::size_t j = 0; j < n; ++j)
        if (j >= k || k == n) portion[order[j]] += level;
    const auto at_least_one = [](double bytes) { return std::max<std::size_t>(1, static_cast<std::size_t>(bytes)); };
    const MemoryShares one = memory_shares(config, 1);
    std::vector<MemoryShares> out(n, equal);
    for (std::size_t i = 0; i < n; ++i) {
        const double fraction = portion[i] / total;
        out[i].input_frames = at_least_one(static_cast<double>(one.input_frames) * fraction);
        out[i].detection_cache = at_least_one(static_cast<double>(one.detection_cache) * fraction);
        out[i].edited_frames = at_least_one(static_cast<double>(one.edited_frames) * fraction);
        out[i].prepared_targets = at_least_one(static_cast<double>(one.prepared_targets) * fraction);
    }
    return out;
}

EditModelOptions Services::edit_options(std::size_t animations) const
{
    const MemoryShares shares = memory_shares(config_, animations);
    const std::size_t limit = config_.history_limit;
    return {.prepared_target_budget_bytes = shares.prepared_targets,
            .edited_frame_budget_bytes = shares.edited_frames,
            .history_limit = limit,
            .history_fold = std::max<std::size_t>(1, std::min<std::size_t>(100, limit / 10))};
}

std::size_t Services::animation_count()
{
    std::lock_guard lock(animations_mutex_);
    return animations_.size();
}

void Services::rebalance_memory()
{
    if (config_.memory_budget == 0) return;
    std::vector<std::shared_ptr<Animation>> all;
    {
        std::lock_guard lock(animations_mutex_);
        for (const auto& [id, a] : animations_) all.push_back(a);
    }
    // Loading ones count at an equal share; a load gets the shares in force when it ends.
    std::vector<std::size_t> demands(all.size(), 0);
    for (std::size_t i = 0; i < all.size(); ++i) {
        std::lock_guard lock(all[i]->edit_mutex);
        if (all[i]->ready) demands[i] = all[i]->frames->stats().demand_bytes;
    }
    const std::vector<MemoryShares> by_demand = memory_shares_by_demand(config_, demands);
    for (std::size_t i = 0; i < all.size(); ++i) {
        const std::shared_ptr<Animation>& a = all[i];
        const MemoryShares& shares = by_demand[i];
        std::lock_guard lock(a->edit_mutex);
        if (!a->ready) continue;
        a->frames->set_memory_budget(shares.input_frames);
        a->edits->set_memory_budgets(shares.edited_frames, shares.prepared_targets);
        // Without detect_mutex, which a detection holds for seconds: the detector applies it at
        // its next call.
        a->detector->set_cache_budget(shares.detection_cache);
    }
}

namespace {

json part(std::size_t bytes, std::size_t budget) { return {{"bytes", bytes}, {"budget", budget}}; }

/// The detection cache has no limit without --memory-budget (budget SIZE_MAX, which the sums below
/// keep): its budget is then null.
json detection_part(std::size_t bytes, std::size_t budget)
{
    const bool unlimited = budget == std::numeric_limits<std::size_t>::max();
    return {{"bytes", bytes}, {"budget", unlimited ? json(nullptr) : json(budget)}};
}

} // namespace

json Services::memory(const Principal& p)
{
    if (!p.admin) throw ForbiddenError("only the admin reads the server's memory report");
    std::vector<std::shared_ptr<Animation>> all;
    {
        std::lock_guard lock(animations_mutex_);
        for (const auto& [id, a] : animations_) all.push_back(a);
    }
    struct Sum {
        std::size_t bytes = 0, budget = 0;
        void add(std::size_t b, std::size_t cap)
        {
            bytes += b;
            budget = cap > std::numeric_limits<std::size_t>::max() - budget ? std::numeric_limits<std::size_t>::max() : budget + cap;
        }
    } input, edited, targets, detection;
    std::size_t detection_results = 0;
    std::size_t events = 0;
    json animations = json::array();
    for (const std::shared_ptr<Animation>& a : all) {
        std::lock_guard lock(a->edit_mutex);
        if (!a->ready) continue;
        const FrameStoreStats frames = a->frames->stats();
        const EditModel::Stats edits = a->edits->stats();
        const EditModelOptions options = a->edits->options();
        const std::size_t detection_bytes = a->detector->cached_bytes(), detection_budget = a->detector->cache_budget(),
                          results = a->detector->result_bytes();
        input.add(frames.resident_bytes, frames.memory_budget_bytes);
        detection.add(detection_bytes, detection_budget);
        detection_results += results;
        edited.add(edits.edited_frame_bytes, options.edited_frame_budget_bytes);
        targets.add(edits.prepared_target_bytes, options.prepared_target_budget_bytes);
        events += a->events.size();
        animations.push_back({{"id", a->id},
                              {"input_frames", part(frames.resident_bytes, frames.memory_budget_bytes)},
                              {"edited_frames", part(edits.edited_frame_bytes, options.edited_frame_budget_bytes)},
                              {"prepared_targets", part(edits.prepared_target_bytes, options.prepared_target_budget_bytes)},
                              {"detection_cache", detection_part(detection_bytes, detection_budget)},
                              {"detection_results", {{"bytes", results}}},
                              {"events", a->events.size()}});
    }
    std::size_t encoded_bytes = 0, encoded_budget = 0;
    {
        std::lock_guard lock(cache_->mutex);
        encoded_bytes = cache_->bytes;
        encoded_budget = cache_->budget;
    }
    std::size_t clip_bytes = 0, clip_count = 0, clips_decoded = 0;
    {
        std::scoped_lock lock(clip_load_mutex_, clips_mutex_);
        for (const auto* registry : {&clips_, &retired_clips_})
            for (const auto& [id, c] : *registry)
                if (c->clip) clip_bytes += c->memory_bytes, ++clips_decoded;
        clip_count = clips_.size();
    }
    const long long resident = process_resident_bytes();
    return {{"budget", config_.memory_budget == 0 ? json(nullptr) : json(config_.memory_budget)},
            {"process_resident_bytes", resident < 0 ? json(nullptr) : json(resident)},
            {"parts",
             {{"input_frames", part(input.bytes, input.budget)},
              {"edited_frames", part(edited.bytes, edited.budget)},
              {"prepared_targets", part(targets.bytes, targets.budget)},
              {"detection_cache", detection_part(detection.bytes, detection.budget)},
              {"detection_results", {{"bytes", detection_results}}},
              {"encoded_frames", part(encoded_bytes, encoded_budget)},
              {"clips",
               {{"bytes", clip_bytes},
                {"budget", memory_shares(config_, 1).clips},
                {"count", clip_count},
                {"decoded", clips_decoded}}},
              {"events", {{"count", events}, {"limit_per_animation", Animation::event_log_limit}}}}},
            {"animations", std::move(animations)}};
}

} // namespace stsculpt::server
