// The band along the domain's walls (domain_walls.h) and the feature catalogue
// (feature_catalog.h: boundary, kind, noise, salience rank) on synthetic meshes and features whose
// answer is known by construction.
#include <gtest/gtest.h>

#include <cmath>

#include "stsculpt/error.h"
#include "stsculpt/features/domain_walls.h"
#include "stsculpt/features/feature_catalog.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

FrameFeatureStats stats(Vec3f center, float area, std::uint32_t vertices, std::uint32_t on_walls = 0, bool closed = false)
{
    FrameFeatureStats s;
    s.center = center;
    s.area = area;
    s.vertex_count = vertices;
    s.wall_vertex_count = on_walls;
    s.closed = closed;
    s.volume = closed ? 0.1f : 0.0f;
    s.mean_curvature = 30;
    return s;
}

SpaceTimeFeature feature(std::uint32_t id, std::uint32_t start, std::vector<FrameFeatureStats> frames)
{
    SpaceTimeFeature f;
    f.id = id;
    f.start = start;
    f.end = start + std::uint32_t(frames.size()) - 1;
    f.parts.assign(frames.size(), {0});
    f.frames = std::move(frames);
    return f;
}

} // namespace

TEST(DomainWalls, TheBandFollowsTheFacesTheSurfaceLiesOn)
{
    // A 41 x 41 grid of 2 x 2 at z = 0, edges 0.05, inside a domain box whose x- face it touches
    // (x = -1) and whose other faces are far. The band: vertices within 5 edges (0.25) of x = -1.
    const TriangleMesh grid = test::flat_grid(41, 2.0f);
    BoundingBox domain;
    domain.add(Vec3f{-1, -3, -1});
    domain.add(Vec3f{3, 3, 1});
    const float edge = typical_edge_length(grid);
    EXPECT_NEAR(edge, 0.05f * std::sqrt((1 + 1 + 2) / 3.0f), 1e-3f) << "two axis edges and a diagonal per triangle";
    const VertexMask band = domain_wall_band(grid, domain);
    ASSERT_EQ(band.size(), grid.vertex_count());
    for (std::size_t v = 0; v < grid.vertex_count(); ++v)
        EXPECT_EQ(band[v] != 0, grid.positions[v].x + 1 <= 5 * edge + 1e-6f) << "vertex " << v;
    // No face touched by 1% of the vertices (an ocean patch, a splash in the open): no band.
    BoundingBox open;
    open.add(Vec3f{-2, -2, -1});
    open.add(Vec3f{2, 2, 1});
    EXPECT_EQ(member_count(domain_wall_band(grid, open)), 0u);
    // A sphere touching the top of its box at one point only: no wall.
    const TriangleMesh ball = test::icosphere(3);
    EXPECT_EQ(member_count(domain_wall_band(ball, ball.bounding_box(), {.min_contact_share = 0.05f})), 0u);
    EXPECT_THROW(domain_wall_band(grid, domain, {.band_edges = -1}), UsageError);
}

TEST(FeatureCatalog, KindsNoiseAndRank)
{
    // 20 frames, l = 1.
    std::vector<SpaceTimeFeature> f;
    // 0: on the walls in every frame, still: boundary.
    f.push_back(feature(10, 0, std::vector<FrameFeatureStats>(20, stats({0.5f, 0, 0}, 0.2f, 500, 400))));
    // 1: a closed drop falling (z 0.5 -> 0.14) for 10 frames.
    std::vector<FrameFeatureStats> drop;
    for (int k = 0; k < 10; ++k) drop.push_back(stats({0, 0, 0.5f - 0.04f * float(k)}, 0.01f, 100, 0, true));
    f.push_back(feature(11, 2, drop));
    // 2: a wave travelling along x (0.05 per frame) for 12 frames.
    std::vector<FrameFeatureStats> wave;
    for (int k = 0; k < 12; ++k) wave.push_back(stats({0.05f * float(k), 0, 0}, 0.01f, 200));
    f.push_back(feature(12, 5, wave));
    // 3: a sheet rising (a crown) for 6 frames.
    std::vector<FrameFeatureStats> crown;
    for (int k = 0; k < 6; ++k) crown.push_back(stats({0, 0, 0.02f * float(k)}, 0.02f, 300));
    f.push_back(feature(13, 3, crown));
    // 4: two frames: noise; 5: tiny over many frames: noise.
    f.push_back(feature(14, 0, std::vector<FrameFeatureStats>(2, stats({0.2f, 0.2f, 0}, 0.01f, 100))));
    f.push_back(feature(15, 0, std::vector<FrameFeatureStats>(8, stats({0.3f, 0.2f, 0}, 0.0001f, 12))));
    // 6: a static obstacle's ring inside the domain (no wall), in 18 of 20 frames: boundary.
    f.push_back(feature(16, 1, std::vector<FrameFeatureStats>(18, stats({0.1f, 0.1f, 0}, 0.05f, 300))));
    // 7: present on the walls in most frames but drifting across the tank: not boundary.
    std::vector<FrameFeatureStats> drifting;
    for (int k = 0; k < 15; ++k) drifting.push_back(stats({0.03f * float(k), 0.4f, 0}, 0.01f, 100, 90));
    f.push_back(feature(17, 0, drifting));

    const std::vector<FeatureSummary> s = summarize_features(f, 20, 1.0f);
    ASSERT_EQ(s.size(), f.size());
    EXPECT_EQ(s[0].kind, FeatureKind::boundary);
    EXPECT_EQ(s[1].kind, FeatureKind::drop);
    EXPECT_EQ(s[2].kind, FeatureKind::wave);
    EXPECT_EQ(s[3].kind, FeatureKind::splash);
    EXPECT_EQ(s[6].kind, FeatureKind::boundary);
    EXPECT_NE(s[7].kind, FeatureKind::boundary);
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_EQ(s[i].noise, i == 4 || i == 5) << i;
    EXPECT_STREQ(feature_label(s[1].kind), "closed drop");
    EXPECT_STREQ(feature_label(s[3].kind), "splash or crown");
    // Salience: span share x sqrt(area) x curvature (30 everywhere). Feature 0: 1 x sqrt(0.2) x 30.
    EXPECT_NEAR(s[0].salience, std::sqrt(0.2f) * 30, 1e-4f);
    EXPECT_NEAR(s[2].salience, 12.0f / 20 * 0.1f * 30, 1e-4f);
    // Ranks: a permutation by salience descending.
    std::vector<std::uint32_t> ranks;
    for (const FeatureSummary& x : s) ranks.push_back(x.rank);
    std::vector<std::uint32_t> sorted = ranks;
    std::sort(sorted.begin(), sorted.end());
    for (std::uint32_t r = 0; r < sorted.size(); ++r) EXPECT_EQ(sorted[r], r);
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = 0; j < s.size(); ++j)
            if (s[i].salience > s[j].salience) {
                EXPECT_LT(s[i].rank, s[j].rank) << i << " " << j;
            }
    EXPECT_THROW(summarize_features(f, 20, 0.0f), UsageError);
    EXPECT_THROW(summarize_features(f, 20, 1.0f, {.wall_share = 2}), UsageError);
}
