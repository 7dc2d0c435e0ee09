// The levels of a Draco frame's curvature (server/api/curvature_scale.h), against the closed form
// of each arrangement of the colour range: between breakpoints the faster map's unit per curvature
// is constant, so the level at a breakpoint is 2^bits - 1 times the map units before it over all of
// them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "api/curvature_scale.h"
#include "stsculpt/error.h"

namespace {

using namespace stsculpt;

CurvatureColorRange range_of(float low, float high, float top)
{
    CurvatureColorRange r;
    r.signed_values = {low, high};
    r.magnitude = {0, top};
    return r;
}

void expect_knots(const api::LevelScale& scale, const std::vector<double>& values, const std::vector<double>& units)
{
    ASSERT_TRUE(scale.valid());
    ASSERT_EQ(scale.values.size(), values.size());
    const double top = scale.top_level();
    for (std::size_t k = 0; k < values.size(); ++k) {
        EXPECT_FLOAT_EQ(scale.values[k], float(values[k])) << k;
        EXPECT_NEAR(scale.levels[k], top * units[k] / units.back(), 1e-4) << k;
    }
}

TEST(CurvatureScale, TheMagnitudeMapReachesFurtherThanTheSignedOneOnBothSides)
{
    // signed [-10, 40], |v| up to 42: [-42, -10] only the magnitude map (1/42 per unit),
    // [-10, 0] the signed map's concave half (1/10), [0, 40] its convex half (1/40), [40, 42] the
    // magnitude map again.
    const auto scale = api::curvature_scale(range_of(-10, 40, 42), 7);
    ASSERT_TRUE(scale);
    EXPECT_EQ(scale->bits, 7);
    const double a = 32.0 / 42, b = a + 1, c = b + 1, d = c + 2.0 / 42;
    expect_knots(*scale, {-42, -10, 0, 40, 42}, {0, a, b, c, d});
    // The level of a value inside a stretch is linear in it.
    EXPECT_NEAR(scale->level_of(-5), 127 * (a + 0.5) / d, 1e-4);
    EXPECT_NEAR(scale->value_of(127 * (b + 0.25) / d), 10, 1e-4);
    // Outside the interval: its ends.
    EXPECT_EQ(scale->level_of(-1000), 0.0f);
    EXPECT_EQ(scale->level_of(1000), 127.0f);
}

TEST(CurvatureScale, TheSignedMapSaturatesBeyondTheMagnitudeOne)
{
    // signed [-50, 50], |v| up to 30: [-50, -30] the signed map alone (1/50), [-30, 30] the
    // magnitude map is faster (1/30), [30, 50] the signed map again.
    const auto scale = api::curvature_scale(range_of(-50, 50, 30), 10);
    ASSERT_TRUE(scale);
    EXPECT_EQ(scale->top_level(), 1023);
    const double a = 20.0 / 50, b = a + 1, c = b + 1, d = c + 20.0 / 50;
    expect_knots(*scale, {-50, -30, 0, 30, 50}, {0, a, b, c, d});
}

TEST(CurvatureScale, CoincidingEndsAddNoKnot)
{
    // The magnitude map's end on the signed map's convex end: two maps, four knots.
    const auto scale = api::curvature_scale(range_of(-5, 20, 20), 7);
    ASSERT_TRUE(scale);
    expect_knots(*scale, {-20, -5, 0, 20}, {0, 15.0 / 20, 1 + 15.0 / 20, 2 + 15.0 / 20});
}

TEST(CurvatureScale, RangesTheBrowserDoesNotScaleByGetNoScale)
{
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(api::curvature_scale(range_of(0, 0, 0), 7));      // no detection range
    EXPECT_FALSE(api::curvature_scale(range_of(1, 40, 42), 7));    // no concave half
    EXPECT_FALSE(api::curvature_scale(range_of(-10, -1, 42), 7));  // no convex half
    EXPECT_FALSE(api::curvature_scale(range_of(-10, 40, 0), 7));
    EXPECT_FALSE(api::curvature_scale(range_of(nan, 40, 42), 7));
    EXPECT_THROW(api::curvature_scale(range_of(-10, 40, 42), 0), UsageError);
    EXPECT_THROW(api::curvature_scale(range_of(-10, 40, 42), 16), UsageError);
}

} // namespace
