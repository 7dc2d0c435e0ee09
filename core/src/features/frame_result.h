#pragma once
// What FeatureDetector keeps per frame (detection.cpp): the result, and the cached pieces it was
// computed from, which the cache budget may release. Private to the core library.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "compact_labels.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/features/segmentation.h"

namespace stsculpt::detail {

/// Whether two lists of morphology steps are the same, step for step.
inline bool same_steps(const std::vector<MorphologyStep>& a, const std::vector<MorphologyStep>& b)
{
    return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                      [](const MorphologyStep& x, const MorphologyStep& y) { return x.op == y.op && x.order == y.order; });
}

/// What a frame's cached region was computed from; a region is reused only when all of it matches.
struct RegionKey {
    float gamma = std::numeric_limits<float>::quiet_NaN();
    CurvatureThresholdMode mode = CurvatureThresholdMode::signed_value;
    std::vector<MorphologyStep> morphology;
    std::size_t strokes = 0;

    bool operator==(const RegionKey& o) const
    {
        return gamma == o.gamma && mode == o.mode && strokes == o.strokes && same_steps(morphology, o.morphology);
    }
};

/// What a frame's region field was made with (with its diffused curvature's beta and lambda).
struct FieldKey {
    CurvatureThresholdMode mode = CurvatureThresholdMode::signed_value;
    std::vector<MorphologyStep> morphology;

    bool operator==(const FieldKey& o) const
    {
        return mode == o.mode && same_steps(morphology, o.morphology);
    }
};

/// What a frame keeps for a gamma change with its region field, per vertex: the diffused
/// curvature and the field (a float each) and the wall band (a byte).
inline constexpr std::size_t gamma_bytes_per_vertex = 2 * sizeof(float) + 1;

/// The cached results of one frame. Pieces are shared_ptr<const> so that a run can start from a
/// cheap copy of the current result and replace only what it recomputes; the copy is committed
/// when the whole run succeeded.
///
/// Two kinds of pieces: the result (region, components, colour sample), always kept, and what it
/// was computed from (adjacency, wall band, raw and diffused curvature, region field, pick boxes),
/// which the cache budget may release and which is computed again from the frame's geometry when
/// needed.
struct FrameResult {
    bool computed = false;
    std::uint64_t revision = 0;
    std::shared_ptr<const VertexAdjacency> adjacency;
    std::shared_ptr<const VertexMask> wall_band;  ///< domain_wall_band() of the frame
    std::shared_ptr<const std::vector<float>> raw;  ///< scale-free (units of 1 / L(M))
    std::shared_ptr<const std::vector<float>> diffused;
    /// The threshold's value (the diffused curvature, or its magnitude) after the morphology steps
    /// as grey-level filters (apply_morphology_to_field): the region of any gamma is the vertices
    /// above it, so a gamma change needs neither the adjacency nor the morphology. Made, from
    /// `diffused`, where the cache budget will not keep the adjacency.
    std::shared_ptr<const std::vector<float>> region_field;
    FieldKey field_key;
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
        if (region_field) bytes += region_field->capacity() * sizeof(float);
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
    /// What release_geometry() keeps: what a gamma change and the colour map read.
    std::size_t gamma_bytes() const
    {
        std::size_t bytes = 0;
        if (diffused) bytes += diffused->capacity() * sizeof(float);
        if (region_field) bytes += region_field->capacity() * sizeof(float);
        if (wall_band) bytes += wall_band->capacity();
        return bytes;
    }
    /// What release_geometry() frees.
    std::size_t geometry_bytes() const { return cached_bytes() - gamma_bytes(); }
    /// Releases the pieces made from the geometry alone (adjacency, raw curvature, pick boxes:
    /// about 35 bytes per vertex) and keeps what a gamma change and the colour map read: the
    /// diffused curvature (4), the region field (4, when made) and the wall band (1).
    void release_geometry()
    {
        adjacency.reset();
        raw.reset();
        pick_boxes.reset();
    }
    void release_cached()
    {
        release_geometry();
        release_diffused();
        wall_band.reset();
    }
    /// Releases the diffused curvature and the region field made from it.
    void release_diffused()
    {
        diffused.reset();
        region_field.reset();
    }
    /// Whether the region field is there and holds for p's threshold and morphology.
    bool has_region_field(const DetectionParameters& p) const
    {
        return region_field && diffused && wall_band && diffused_with(p) &&
               field_key == FieldKey{p.threshold_mode, p.morphology};
    }
    bool diffused_with(const DetectionParameters& p) const
    {
        return diffused_beta == p.beta && diffused_lambda == p.lambda;
    }
};

} // namespace stsculpt::detail
