#pragma once
/// \file memory_budget.h
/// \brief How the server's one memory budget (--memory-budget) is shared among the structures
///        that hold frame-sized data, and what each part holds (GET /api/v1/memory).

#include <cstddef>
#include <span>
#include <vector>

namespace stsculpt::server {

struct ServerConfig;

/// The byte budgets in force: per animation for the parts an animation owns, server-wide for
/// the encoded frame cache.
struct MemoryShares {
    std::size_t input_frames = 0;  ///< per animation: decoded input frames (FrameStore)
    std::size_t edited_frames = 0;  ///< per animation: evaluated edited frames (EditModel)
    std::size_t prepared_targets = 0;  ///< per animation: prepared insertion targets (EditModel)
    /// per animation: what detection results are computed from (FeatureDetector's cache);
    /// unlimited without --memory-budget
    std::size_t detection_cache = 0;
    std::size_t encoded_frames = 0;  ///< server-wide: encoded frames (the frame cache)
    std::size_t clips = 0;  ///< server-wide: decoded clips (Services' clip registry)
};

/// Fractions of --memory-budget: what is left (5%) is headroom for what has no budget yet
/// (detection results, a bit per vertex and 2 bytes per region member, event logs, request
/// buffers).
inline constexpr double input_frame_share = 0.40;
inline constexpr double detection_cache_share = 0.10;
inline constexpr double edited_frame_share = 0.15;
inline constexpr double prepared_target_share = 0.15;
inline constexpr double encoded_frame_share = 0.10;
inline constexpr double clip_share = 0.05;
/// What an animation is taken to demand beyond its frames' bytes (memory_shares_by_demand): room
/// for the derived attributes (curvature, region) that its frames may gain.
inline constexpr double demand_headroom = 1.25;

/// The shares with `animations` animations loaded: with config.memory_budget set, its fractions
/// above, the per-animation ones divided equally among the animations (at least one); without it, the
/// parts as configured one by one (frame_memory_budget, edited_frame_bytes, prepared_target_bytes,
/// frame_cache_bytes, clip_memory_bytes), no limit on the detection cache. \post every
/// share is at least 1 byte.
MemoryShares memory_shares(const ServerConfig& config, std::size_t animations);

/// The shares of animations whose input frames would take `demands` bytes if all were resident
/// (FrameStoreStats::demand_bytes; 0: not known yet, taken as unbounded). With
/// config.memory_budget set, the input frames' share is filled by demand (times demand_headroom):
/// no animation gets more than it demands while another gets less than it demands, and what all leave is divided
/// equally; each animation's other per-animation parts are the same fraction of theirs. Without
/// it, memory_shares(config, demands.size()) for each. \post one entry per demand.
std::vector<MemoryShares> memory_shares_by_demand(const ServerConfig& config, std::span<const std::size_t> demands);

} // namespace stsculpt::server
