#pragma once
/// \file copy.h
/// \brief Copy and cut (paper section 6): selected space-time features of a detected animation
///        become a clip, every frame represented (section 5.1); a cut also yields the frames with
///        the features taken out.

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/rasterizer.h"
#include "stsculpt/representation/representation.h"

namespace stsculpt {

/// Builds the clip of the features with these ids (in the order given), one ClipFeature each.
/// Frames are represented in parallel over every core; the rasterizer is shared (both
/// implementations are thread-safe).
/// \pre detector.has_result(); the frames have not changed since detection ran.
/// \throw NotFoundError for an unknown id; UsageError for an empty list or a repeated id.
Clip copy_features(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids,
                   Rasterizer& rasterizer, const StampOptions& options = {}, const ProgressControl& control = {});

/// The frames of the animation with the features' parts cut out (cut_part), as (frame index, new
/// mesh) pairs in frame order; a frame several features touch is cut once for all of them.
/// The frame store is not changed: the caller (the edit model) decides what to do with them.
std::vector<std::pair<std::size_t, TriangleMesh>> cut_features(FeatureDetector& detector, FrameStore& frames,
                                                               std::span<const std::uint32_t> ids);

/// The size of a clip's stamps and meshes, for reports: texels over all stamps and mesh vertices.
struct ClipSize {
    std::size_t texels = 0;
    std::size_t mesh_vertices = 0;
    std::size_t folded_frames = 0;  ///< differential frames whose fold_fraction exceeds the report threshold
};
ClipSize clip_size(const Clip& clip, const StampOptions& options = {});

} // namespace stsculpt
