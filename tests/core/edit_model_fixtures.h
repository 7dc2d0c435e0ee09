#pragma once
// The edit model tests' analytic sequences: a flat 81 x 81 grid over 2 x 2 and a clip of a
// growing, moving Gaussian bump, with helpers to compare the frames they give.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/seating.h"
#include "test_meshes.h"

namespace stsculpt::test::edit_model {

constexpr float h = 0.2f, sigma = 0.12f;
constexpr int n = 81;
constexpr float size = 2.0f;
constexpr float spacing = size / float(n - 1);

/// A bump of height h (1 + 0.25 k) at x = -0.3 + 0.05 k: clip frame k of a growing, moving bump.
inline TriangleMesh bump_frame(int k)
{
    const float cx = -0.3f + 0.05f * float(k), height = h * (1 + 0.25f * float(k));
    return test::grid(n, size, [&](float x, float y) {
        return height * std::exp(-((x - cx) * (x - cx) + y * y) / (2 * sigma * sigma));
    });
}

/// A clip of `frames` frames of the bump, represented from a disc of radius 3.5 sigma around each peak.
inline std::shared_ptr<const Clip> bump_clip(int frames)
{
    auto clip = std::make_shared<Clip>();
    clip->name = "bump";
    clip->source_characteristic_length = 2.83f;
    ClipFeature feature{7, 0, std::uint32_t(frames - 1), {}};
    auto raster = cpu_rasterizer();
    for (int k = 0; k < frames; ++k) {
        const TriangleMesh m = bump_frame(k);
        const float cx = -0.3f + 0.05f * float(k);
        std::vector<std::int32_t> labels(m.vertex_count(), -1);
        for (std::size_t v = 0; v < m.vertex_count(); ++v)
            if (std::hypot(m.positions[v].x - cx, m.positions[v].y) <= 3.5f * sigma) labels[v] = 0;
        FrameFeatureStats stats;
        stats.center = {cx, 0, 0};
        feature.frames.push_back(represent_frame_feature(m, vertex_adjacency(m), labels, 0, stats, std::uint32_t(k), *raster, 2.83f, ClipBase{}));
    }
    clip->features.push_back(std::move(feature));
    return clip;
}

inline std::vector<TriangleMesh> flat_sequence(int frames)
{
    return std::vector<TriangleMesh>(std::size_t(frames), test::flat_grid(n, size));
}

/// A paste where the clip was taken (at its base), from frame `start_frame`.
inline PasteParameters at_base(const Clip& clip, float start_frame = 0)
{
    PasteParameters p;
    p.position = clip.base;
    p.start_frame = start_frame;
    return p;
}

inline PasteEdit paste_of(std::shared_ptr<const Clip> clip, PasteParameters p = {})
{
    return PasteEdit{{std::move(clip), "bump.stsclip", 0}, std::move(p)};
}

/// What inserting one clip frame alone into a flat frame does (the representation's insertion).
inline TriangleMesh inserted_alone(const ClipFrame& frame, const Placement& placement, float weight = 1)
{
    InsertionTarget target(test::flat_grid(n, size));
    insert_clip_frame(target, frame, placement, weight);
    return target.mesh();
}

/// Bit-identical positions, without printing whole meshes on failure.
inline bool same_positions(const TriangleMesh& a, const TriangleMesh& b) { return a.positions == b.positions; }

inline float max_difference(const TriangleMesh& a, const TriangleMesh& b)
{
    EXPECT_EQ(a.vertex_count(), b.vertex_count());
    float worst = 0;
    for (std::size_t v = 0; v < std::min(a.vertex_count(), b.vertex_count()); ++v)
        worst = std::max(worst, distance(a.positions[v], b.positions[v]));
    return worst;
}

} // namespace stsculpt::test::edit_model
