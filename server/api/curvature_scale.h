#pragma once
/// \file curvature_scale.h
/// \brief The levels a Draco frame's curvature travels on: spaced evenly in the browser colour
///        maps' own unit, so that each level step is the same change of colour wherever it falls.

#include <optional>

#include "api/draco_frame.h"
#include "stsculpt/geometry/curvature.h"

namespace stsculpt::api {

/// \brief The scale of `bits` bits for curvature shown with the colour maps of `range`.
///
/// The browser draws curvature two ways (web_client/js/core/colormap.js, colorScale): the signed
/// map sends [signed.low, 0] and [0, signed.high] each onto half of its unit [-1, 1] and saturates
/// outside; the magnitude map sends |v| in [0, magnitude.high] onto [0, 1]. Its palette is evenly
/// spaced in CIELAB along that unit, so equal steps of the unit are equal steps of colour. The
/// scale therefore spans the interval either map tells apart, [min(signed.low, -magnitude.high),
/// max(signed.high, magnitude.high)], and gives every stretch of it levels in proportion to the
/// faster of the two maps' units there: the map unit per level is the same everywhere, with 2 to
/// 4 units over the 2^bits - 1 steps (2 when the magnitude map adds nothing beyond the signed one).
/// Values outside the interval show as its ends and are clamped to them.
/// \pre 1 <= bits <= 15
/// \returns nothing when the range is not one the browser scales by (signed.low < 0 <
///          signed.high and magnitude.high > 0, all finite); the browser then falls back to a span
///          of its own and the frame's curvature goes unscaled.
std::optional<LevelScale> curvature_scale(const CurvatureColorRange& range, int bits);

} // namespace stsculpt::api
