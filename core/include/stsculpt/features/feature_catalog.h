#pragma once
/// \file feature_catalog.h
/// \brief What each space-time feature is, for a list a person reads: a kind with a readable
///        label, a salience to order by, noise to fold away, and the domain's boundary to hide.
///
/// Every rule reads the per-frame statistics of the features (FrameFeatureStats of the union of
/// each frame's parts, aggregation.h), nothing else, so it costs a pass over the features:
///
/// - **boundary**: an artefact of the domain, not of the liquid's motion. The feature is present
///   in at least `boundary_min_presence` of the sequence's frames and barely moves (every frame's
///   centre within `boundary_max_drift` L(M) of the median centre), and either lies in the band
///   along the domain's walls (domain_walls.h) in most of its frames (the wall meniscus of a
///   tank, the ring where the pool meets the corners), or, for a static obstacle inside the
///   domain (no wall to tell it by), stays within `obstacle_max_drift` L(M) over at least
///   `obstacle_min_presence` of the frames.
/// - **kind**: boundary as above; else a closed drop when it is closed in more than half of its
///   frames; else a wave when its centre travels along the horizontal (x, y) more than
///   `wave_travel_ratio` times as far as along z (+z is up, as in every liquid cache the project
///   reads) and at least its own size; else a splash or crown (a sheet rising where something
///   fell, a jet).
/// - **noise**: spans fewer than `min_span` frames or never has `min_vertices` vertices in a
///   frame: kept, pickable, listed on request, folded away by default.
/// - **salience**: (frames spanned / sequence frames) x (sqrt of the mean area / L(M)) x (mean
///   curvature over its vertices, in units of 1 / L(M), 0 when negative): long, large and sharp
///   features first. Dimensionless; a ranking, not a measure.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "stsculpt/features/aggregation.h"

namespace stsculpt {

enum class FeatureKind : std::uint8_t { drop, splash, wave, boundary };

/// "closed drop", "splash or crown", "wave", "boundary" (what a feature list shows).
const char* feature_label(FeatureKind kind);
/// "drop", "splash", "wave", "boundary" (the JSON value).
const char* to_string(FeatureKind kind);

struct FeatureCatalogOptions {
    std::uint32_t min_span = 3;
    std::uint32_t min_vertices = 20;
    float boundary_min_presence = 0.5f;
    float boundary_max_drift = 0.05f;
    /// A frame of the feature is on the walls when at least this share of its vertices is in the band.
    float wall_share = 0.5f;
    float obstacle_min_presence = 0.75f;
    float obstacle_max_drift = 0.01f;
    float wave_travel_ratio = 2.0f;
};

/// The catalogue entry of one space-time feature.
struct FeatureSummary {
    FeatureKind kind = FeatureKind::splash;
    bool noise = false;
    float salience = 0;
    /// 0 for the most salient feature, then 1, ...: salience descending, ties by id ascending.
    std::uint32_t rank = 0;
    bool boundary() const { return kind == FeatureKind::boundary; }
};

/// \brief The summaries of `features` (same order).
/// \param frame_count frames of the sequence; characteristic_length L(M).
/// \throw UsageError when frame_count is 0 while there are features, characteristic_length is not
///        a positive finite number, or an option is out of range (shares outside [0, 1], negative
///        or non-finite values).
std::vector<FeatureSummary> summarize_features(std::span<const SpaceTimeFeature> features, std::size_t frame_count,
                                               float characteristic_length, const FeatureCatalogOptions& options = {});

} // namespace stsculpt
