// Copy, cut and paste of features with several parts on one frame (copy.h), checked on the output
// geometry: a connected feature's frame (the drops a jet sheds on splash-flip-64; the bow wave's
// pieces on wake-diag-flip), and two features grouped into one clip (POST /clips with several
// ids). Each frame is cut and its clip frames pasted back in place; what comes back is measured
// against the input frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <set>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/copy.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/sequence/frame_store.h"
#include "hausdorff.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

/// Frame t of `cut` with every clip frame of `clip` at source frame t pasted back where it came from.
TriangleMesh pasted_in_place(const Clip& clip, const TriangleMesh& cut, std::uint32_t t)
{
    InsertionTarget target(cut);
    Placement in_place;
    in_place.pivot = clip.base;
    in_place.up = clip.up;
    for (const ClipFeature& f : clip.features)
        if (t >= f.start && t <= f.end) insert_clip_frame(target, f.frames[t - f.start], in_place);
    return target.mesh();
}

/// The vertices of frame t in `components`.
std::vector<std::uint32_t> members(std::span<const std::int32_t> labels, const std::set<std::uint32_t>& components)
{
    std::vector<std::uint32_t> result;
    for (std::uint32_t v = 0; v < labels.size(); ++v)
        if (labels[v] >= 0 && components.count(std::uint32_t(labels[v]))) result.push_back(v);
    return result;
}

const TriangleMesh& cut_frame(const std::vector<std::pair<std::size_t, TriangleMesh>>& cut, std::size_t t)
{
    const auto it = std::find_if(cut.begin(), cut.end(), [&](const auto& c) { return c.first == t; });
    EXPECT_NE(it, cut.end()) << "frame " << t << " was not cut";
    return it->second;
}

} // namespace

TEST(MultipartCopy, SeveralClosedPartsOfOneFeatureComeBackExactly)
{
    // splash-flip-64, defaults (connected): the first frame of a feature holding two or more
    // closed parts and nothing open (drops the jet sheds). The cut removes every one of them;
    // pasting the clip back appends each of their vertices where it was.
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    FrameStore store(list_sequence(test::shared_data("splash-flip-64").string()));
    FeatureDetector detector(store);
    detector.detect({}, {.threads = 2});
    const SpaceTimeFeature* drops = nullptr;
    std::uint32_t t = 0;
    for (const SpaceTimeFeature& f : detector.features()) {
        for (std::uint32_t k = 0; k < f.parts.size() && !drops; ++k) {
            const auto stats = detector.frame_features(f.start + k);
            const bool all_closed = std::all_of(f.parts[k].begin(), f.parts[k].end(), [&](std::uint32_t c) { return stats[c].closed; });
            if (f.parts[k].size() >= 2 && all_closed) drops = &f, t = f.start + k;
        }
        if (drops) break;
    }
    ASSERT_NE(drops, nullptr) << "no feature with several closed parts on one frame";
    const std::set<std::uint32_t> parts(drops->parts[t - drops->start].begin(), drops->parts[t - drops->start].end());
    std::printf("feature %u (frames %u-%u): %zu closed parts on frame %u\n", drops->id, drops->start, drops->end, parts.size(), t);

    auto cpu = cpu_rasterizer();
    const Clip clip = copy_features(detector, store, std::vector<std::uint32_t>{drops->id}, *cpu);
    const auto cut = cut_features(detector, store, std::vector<std::uint32_t>{drops->id});
    const TriangleMesh& input = *store.frame(t)->mesh;
    const std::vector<std::uint32_t> part_vertices = members(detector.components(t), parts);
    const TriangleMesh& without = cut_frame(cut, t);
    EXPECT_EQ(without.vertex_count() + part_vertices.size(), input.vertex_count()) << "every part is cut out";

    const TriangleMesh back = pasted_in_place(clip, without, t);
    EXPECT_EQ(back.vertex_count(), input.vertex_count());
    InsertionTarget index(back);
    float worst = 0;
    for (std::uint32_t v : part_vertices) worst = std::max(worst, distance(input.positions[v], back.positions[index.nearest_vertex(input.positions[v])]));
    EXPECT_LE(worst, 1e-5f * detector.characteristic_length()) << "each part's vertices come back where they were";
    EXPECT_NO_THROW(validate(back, "restored frame"));
}

class WakeCopy : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("wake-diag-flip")) return;
        store_ = new FrameStore(list_sequence(test::shared_data("wake-diag-flip").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({}, {.threads = 2});
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("wake-diag-flip"); }
    static void TearDownTestSuite()
    {
        delete detector_;
        delete store_;
    }

    /// The feature of the highest vertex of frame t (the bow wave, extraction_real_test).
    static const SpaceTimeFeature& bow(std::size_t t)
    {
        const TriangleMesh& m = *store_->frame(t)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
            if (m.positions[v].z > m.positions[top].z) top = v;
        return detector_->features()[*detector_->pick_vertex(t, top).feature];
    }

    /// Cuts `ids`, pastes their clip back in place on frame t and checks the result against the
    /// input: within 1% of the clip frame's size (L(F)) everywhere, and the cut moved vertices of
    /// every one of `components` (each part was taken).
    static void expect_round_trip(const std::vector<std::uint32_t>& ids, std::uint32_t t, const std::set<std::uint32_t>& components)
    {
        auto cpu = cpu_rasterizer();
        const Clip clip = copy_features(*detector_, *store_, ids, *cpu);
        const auto cut = cut_features(*detector_, *store_, ids);
        const TriangleMesh& input = *store_->frame(t)->mesh;
        const TriangleMesh& without = cut_frame(cut, t);
        const auto labels = detector_->components(t);
        for (std::uint32_t c : components) {
            std::size_t moved = 0, total = 0;
            for (std::uint32_t v : members(labels, {c})) {
                ++total;
                moved += v >= without.vertex_count() || without.positions[v] != input.positions[v];
            }
            EXPECT_GT(moved, 0u) << "frame " << t << ": part " << c << " (" << total << " vertices) was not cut";
        }
        float length = 0;
        for (const ClipFeature& f : clip.features)
            if (t >= f.start && t <= f.end) length = std::max(length, f.frames[t - f.start].bbox.diagonal());
        ASSERT_GT(length, 0.0f);
        const TriangleMesh back = pasted_in_place(clip, without, t);
        const float error = test::symmetric_hausdorff(back, input) / length;
        const float cut_error = test::symmetric_hausdorff(without, input) / length;
        std::printf("frame %u, %zu parts: cut %.2f%% of L(F) away, pasted back %.3f%%\n", t, components.size(), 100 * cut_error, 100 * error);
        EXPECT_GT(cut_error, 0.05f) << "the cut took something";
        EXPECT_LE(error, 0.01f);
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
};

TEST_F(WakeCopy, TheBowWavesPartsOnOneFrameComeBackTogether)
{
    // The frame of the wake feature with the most open parts.
    const SpaceTimeFeature& wake = bow(24);
    std::uint32_t t = wake.start;
    std::size_t most = 0;
    for (std::uint32_t k = 0; k < wake.parts.size(); ++k) {
        std::size_t open = 0;
        for (std::uint32_t c : wake.parts[k]) open += !detector_->frame_features(wake.start + k)[c].closed;
        if (open > most) most = open, t = wake.start + k;
    }
    ASSERT_GE(most, 2u) << "the wake has a frame with several open parts";
    const std::set<std::uint32_t> parts(wake.parts[t - wake.start].begin(), wake.parts[t - wake.start].end());
    expect_round_trip({wake.id}, t, parts);
}

TEST_F(WakeCopy, TwoFeaturesGroupedInOneClipComeBackTogether)
{
    // The wake and the longest other feature offered (not the boundary) that is open on one of
    // the wake's frames: grouped as POST /clips with two ids does.
    const SpaceTimeFeature& wake = bow(24);
    const SpaceTimeFeature* other = nullptr;
    std::uint32_t t = 0;
    for (std::size_t i = 0; i < detector_->features().size(); ++i) {
        const SpaceTimeFeature& f = detector_->features()[i];
        if (f.id == wake.id || detector_->summaries()[i].boundary() || detector_->summaries()[i].noise) continue;
        if (other && f.end - f.start <= other->end - other->start) continue;
        for (std::uint32_t s = std::max(f.start, wake.start); s <= std::min(f.end, wake.end); ++s)
            if (!f.frames[s - f.start].closed) {
                other = &f;
                t = s;
                break;
            }
    }
    ASSERT_NE(other, nullptr);
    std::set<std::uint32_t> parts(wake.parts[t - wake.start].begin(), wake.parts[t - wake.start].end());
    parts.insert(other->parts[t - other->start].begin(), other->parts[t - other->start].end());
    std::printf("wake %u and feature %u (frames %u-%u) on frame %u\n", wake.id, other->id, other->start, other->end, t);
    expect_round_trip({wake.id, other->id}, t, parts);
}
