#pragma once
// What FeatureDetector keeps per frame (detection.cpp): the result, and the cached pieces it was
// computed from, which the cache budget may release. Private to the core library.

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "compact_labels.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/features/segmentation.h"

namespace stsculpt::detail {

/// What a frame's cached region was computed from; a region is reused only when all of it matches.
struct RegionKey {
    float gamma = std::numeric_limits<float>::quiet_NaN();
    CurvatureThresholdMode mode = CurvatureThresholdMode::signed_value;
    std::vector<MorphologyStep> morphology;
    std::size_t strokes = 0;

    bool operator==(const RegionKey& o) const
    {
        if (gamma != o.gamma || mode != o.mode || strokes != o.strokes || morphology.size() != o.morphology.size())
            return false;
        for (std::size_t i = 0; i < morphology.size(); ++i)
            if (morphology[i].op != o.morphology[i].op || morphology[i].order != o.morphology[i].order) return false;
        return true;
    }
};

/// The cached results of one frame. Pieces are shared_ptr<const> so that a run can start from a
/// cheap copy of the current result and replace only what it recomputes; the copy is committed
/// when the whole run succeeded.
///
/// Two kinds of pieces: the result (region, components, colour sample), always kept, and what it
/// was computed from (adjacency, wall band, raw and diffused curvature, pick boxes), which the
/// cache budget may release and which is computed again from the frame's geometry when needed.
struct FrameResult {
    bool computed = false;
    std::uint64_t revision = 0;
    std::shared_ptr<const VertexAdjacency> adjacency;
    std::shared_ptr<const VertexMask> wall_band;  ///< domain_wall_band() of the frame
    std::shared_ptr<const std::vector<float>> raw;  ///< scale-free (units of 1 / L(M))
    std::shared_ptr<const std::vector<float>> diffused;
    /// What `diffused` is (or was, before it was released) the diffusion of.
    int diffused_beta = -1;
    float diffused_lambda = std::numeric_limits<float>::quiet_NaN();
    std::shared_ptr<const CompactLabels> components;
    RegionKey region_key;
    /// Every k-th diffused value, the frame's share of the colour range's sample.
    std::shared_ptr<const std::vector<float>> color_sample;
    /// ray_pick_boxes() of the frame, built by the first ray pick.
    std::shared_ptr<const std::vector<BoundingBox>> pick_boxes;
    std::uint64_t last_use = 0;  ///< the detector's use clock when the cached pieces were last read

    std::size_t cached_bytes() const
    {
        std::size_t bytes = 0;
        if (adjacency) bytes += (adjacency->offsets.capacity() + adjacency->neighbors.capacity()) * sizeof(std::uint32_t);
        if (wall_band) bytes += wall_band->capacity();
        if (raw) bytes += raw->capacity() * sizeof(float);
        if (diffused) bytes += diffused->capacity() * sizeof(float);
        if (pick_boxes) bytes += pick_boxes->capacity() * sizeof(BoundingBox);
        return bytes;
    }
    std::size_t result_bytes() const
    {
        std::size_t bytes = 0;
        if (components) bytes += components->bytes();
        if (color_sample) bytes += color_sample->capacity() * sizeof(float);
        return bytes;
    }
    /// What release_geometry() frees.
    std::size_t geometry_bytes() const { return cached_bytes() - (diffused ? diffused->capacity() * sizeof(float) : 0); }
    /// Releases the pieces made from the geometry alone (adjacency, wall band, raw curvature, pick
    /// boxes: about 36 bytes per vertex) and keeps the diffused curvature (4), which the colour
    /// map reads and a gamma change starts from.
    void release_geometry()
    {
        adjacency.reset();
        wall_band.reset();
        raw.reset();
        pick_boxes.reset();
    }
    void release_cached()
    {
        release_geometry();
        diffused.reset();
    }
    bool diffused_with(const DetectionParameters& p) const
    {
        return diffused_beta == p.beta && diffused_lambda == p.lambda;
    }
};

} // namespace stsculpt::detail
