// Extraction on the real boat wake (../shared/data/wake-diag-flip, paper Figure 8): with the
// default parameters the bow wave is one space-time feature over the frames the hull moves, the
// tank's wall meniscus is the domain's boundary, and a name given to a feature survives a
// re-detection. The hull and the walls are found in the test from the raw meshes (the hull's
// cavity: the steep walls of the surface away from the tank's sides), not from the library.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "stsculpt/error.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/frame_store.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

std::vector<Vec3f> vertex_normals(const TriangleMesh& m)
{
    std::vector<Vec3f> normals(m.vertex_count());
    for (const Triangle& tr : m.triangles) {
        const Vec3f n = cross(m.positions[tr[1]] - m.positions[tr[0]], m.positions[tr[2]] - m.positions[tr[0]]);
        for (std::uint32_t v : tr) normals[v] += n;
    }
    return normals;
}

std::uint32_t highest_vertex(const TriangleMesh& m)
{
    std::uint32_t top = 0;
    for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
        if (m.positions[v].z > m.positions[top].z) top = v;
    return top;
}

/// Distance of p to the nearest side wall (x and y faces) of the box.
float to_side_wall(const Vec3f& p, const BoundingBox& box)
{
    return std::min({p.x - box.min.x, box.max.x - p.x, p.y - box.min.y, box.max.y - p.y});
}

class WakeExtraction : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("wake-diag-flip")) return;  // every test skips (SetUp)
        store_ = new FrameStore(list_sequence(test::shared_data("wake-diag-flip").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({}, {.threads = 2});
        for (std::size_t t = 0; t < store_->frame_count(); ++t) tank_.add(store_->frame(t)->mesh->bounding_box());
        // The hull's cavity: vertices of the surface whose normal is within about 12 degrees of
        // horizontal, above the tank's lower half and more than 0.05 from its side walls.
        for (std::size_t t = 0; t < store_->frame_count(); ++t) {
            const TriangleMesh& m = *store_->frame(t)->mesh;
            const std::vector<Vec3f> normals = vertex_normals(m);
            Vec3f sum{0, 0, 0};
            std::size_t count = 0;
            for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
                const Vec3f& p = m.positions[v];
                if (std::fabs(normalized(normals[v]).z) < 0.2f && to_side_wall(p, tank_) > 0.05f &&
                    p.z > 0.5f * (tank_.min.z + tank_.max.z)) {
                    sum += p;
                    ++count;
                }
            }
            hull_.push_back(count ? sum * (1.0f / float(count)) : Vec3f{NAN, NAN, NAN});
        }
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("wake-diag-flip"); }
    static void TearDownTestSuite()
    {
        delete detector_;
        delete store_;
        hull_.clear();
    }

    /// Frames in which the hull moves: its cavity's centre is more than 0.005 (a third of its
    /// step at the hull's speed) from where it is in the frame before or after.
    static std::vector<std::size_t> hull_moving_frames()
    {
        std::vector<std::size_t> moving;
        for (std::size_t t = 0; t < hull_.size(); ++t) {
            const bool before = t > 0 && distance(hull_[t], hull_[t - 1]) > 0.005f;
            const bool after = t + 1 < hull_.size() && distance(hull_[t], hull_[t + 1]) > 0.005f;
            if (before || after) moving.push_back(t);
        }
        return moving;
    }

    /// The feature of the bow wave at frame t: the one holding the frame's highest vertex.
    static std::optional<std::size_t> bow_feature(const FeatureDetector& d, std::size_t t)
    {
        return d.pick_vertex(t, highest_vertex(*store_->frame(t)->mesh)).feature;
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
    static inline BoundingBox tank_;
    static inline std::vector<Vec3f> hull_;
};

} // namespace

TEST_F(WakeExtraction, TheBowWaveIsOneFeatureOverTheFramesTheHullMoves)
{
    const std::vector<std::size_t> moving = hull_moving_frames();
    ASSERT_GE(moving.size(), 40u) << "the data README: the hull crosses the tank at constant speed";
    // The bow wave is the highest vertex once the hull has built it up: it stands above the
    // undisturbed surface (z = -0.028) at frames 10, 24 and 40.
    std::set<std::uint32_t> ids;
    const SpaceTimeFeature* wake = nullptr;
    for (std::size_t t : {10, 24, 40}) {
        const TriangleMesh& m = *store_->frame(t)->mesh;
        ASSERT_GT(m.positions[highest_vertex(m)].z, -0.028f + 0.02f) << "frame " << t;
        const auto f = bow_feature(*detector_, t);
        ASSERT_TRUE(f.has_value()) << "frame " << t;
        wake = &detector_->features()[*f];
        ids.insert(wake->id);
        EXPECT_FALSE(detector_->summaries()[*f].boundary());
        EXPECT_EQ(detector_->summaries()[*f].kind, FeatureKind::wave) << feature_label(detector_->summaries()[*f].kind);
    }
    EXPECT_EQ(ids.size(), 1u) << "the bow at frames 10, 24 and 40 is one feature";
    std::size_t covered = 0;
    for (std::size_t t : moving) covered += t >= wake->start && t <= wake->end;
    std::printf("wake feature %u: frames %u-%u, up to %zu parts; covers %zu of the %zu frames the hull moves\n", wake->id,
                wake->start, wake->end, wake->max_parts(), covered, moving.size());
    EXPECT_GE(double(covered), 0.9 * double(moving.size()));
    // It is a connected feature: its region splits into parts on some frames.
    EXPECT_GE(wake->max_parts(), 2u);
    EXPECT_EQ(detector_->parameters().aggregation.method, AggregationMethod::connected);
}

TEST_F(WakeExtraction, EveryMethodMeasuredOnTheBowWave)
{
    // The closing note's numbers: span and parts of the bow's feature per method (connected is
    // asserted above). The path covers must end a track where the bow splits: at least one of
    // frames 10, 24, 40 gives another feature than the others.
    for (AggregationMethod m : {AggregationMethod::greedy, AggregationMethod::optimal, AggregationMethod::connected})
        for (bool predict : {false, true}) {
            DetectionParameters p;
            p.aggregation.method = m;
            p.aggregation.predict_position = predict;
            FeatureDetector d(*store_);
            d.detect(p, {.threads = 2});
            std::set<std::uint32_t> ids;
            std::printf("%-9s%s:", to_string(m), predict ? " + predict" : "          ");
            for (std::size_t t : {10, 24, 40}) {
                const auto f = bow_feature(d, t);
                ASSERT_TRUE(f.has_value());
                const SpaceTimeFeature& s = d.features()[*f];
                ids.insert(s.id);
                std::printf("  bow at %2zu: frames %2u-%2u, %zu parts at most;", t, s.start, s.end, s.max_parts());
            }
            std::printf(" %zu features\n", d.features().size());
            if (m != AggregationMethod::connected) {
                EXPECT_GT(ids.size(), 1u) << to_string(m);
            }
        }
}

TEST_F(WakeExtraction, TheWallMeniscusIsTheBoundaryAndTheBowIsNot)
{
    // Region vertices within 0.02 of the tank's side walls (the meniscus, and the ring where the
    // floor meets the walls) at the start, middle and end: all in features marked boundary, which
    // span the whole sequence and are not the wake.
    const std::size_t last = store_->frame_count() - 1;
    const auto bow = bow_feature(*detector_, 24);
    ASSERT_TRUE(bow.has_value());
    for (std::size_t t : {std::size_t{0}, last / 2, last}) {
        const TriangleMesh& m = *store_->frame(t)->mesh;
        const std::vector<std::int32_t> labels = detector_->feature_labels(t);
        std::size_t at_wall = 0;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
            if (labels[v] < 0 || to_side_wall(m.positions[v], tank_) > 0.02f) continue;
            ++at_wall;
            const std::size_t f = std::size_t(labels[v]);
            ASSERT_TRUE(detector_->summaries()[f].boundary()) << "frame " << t << " vertex " << v;
            ASSERT_NE(f, *bow);
            const SpaceTimeFeature& s = detector_->features()[f];
            EXPECT_EQ(s.start, 0u);
            EXPECT_EQ(s.end, last);
        }
        EXPECT_GT(at_wall, 1000u) << "frame " << t << ": the meniscus is selected";
    }
    // The boundary is the only thing marked so: every other feature offered moves or comes and goes.
    std::size_t boundary = 0;
    for (const FeatureSummary& s : detector_->summaries()) boundary += s.boundary();
    EXPECT_EQ(boundary, 1u);
}

TEST_F(WakeExtraction, TheListOrdersBySalienceAndFoldsNoise)
{
    // Ranks are a permutation ordered by salience; the wake is the most salient feature offered
    // (the boundary aside); noise is what spans under min_span frames or never reaches
    // min_vertices (FeatureCatalogOptions), and nothing else.
    const auto summaries = detector_->summaries();
    const auto features = detector_->features();
    std::vector<std::size_t> by_rank(summaries.size(), ~std::size_t{0});
    for (std::size_t i = 0; i < summaries.size(); ++i) by_rank.at(summaries[i].rank) = i;
    for (std::size_t r = 1; r < by_rank.size(); ++r) ASSERT_GE(summaries[by_rank[r - 1]].salience, summaries[by_rank[r]].salience);
    const FeatureCatalogOptions o;
    for (std::size_t i = 0; i < features.size(); ++i) {
        std::uint32_t largest = 0;
        for (const FrameFeatureStats& s : features[i].frames) largest = std::max(largest, s.vertex_count);
        EXPECT_EQ(summaries[i].noise, features[i].frames.size() < o.min_span || largest < o.min_vertices) << "feature " << i;
    }
    const std::size_t bow = *bow_feature(*detector_, 24);
    for (std::size_t r = 0; r < by_rank.size() && by_rank[r] != bow; ++r)
        EXPECT_TRUE(summaries[by_rank[r]].boundary()) << "rank " << r << " is above the wake";
}

TEST_F(WakeExtraction, ANameStaysWithTheFeatureAcrossARedetection)
{
    FeatureDetector d(*store_);
    d.detect({}, {.threads = 2});
    const std::size_t bow = *bow_feature(d, 24);
    d.set_feature_name(d.features()[bow].id, "bow wave");
    EXPECT_EQ(d.feature_name(bow), "bow wave");
    // A gamma 10% higher: regions shrink a little, the wake still matches.
    DetectionParameters p;
    p.gamma *= 1.1f;
    d.detect(p, {.threads = 2});
    const std::size_t again = *bow_feature(d, 24);
    EXPECT_EQ(d.feature_name(again), "bow wave");
    std::size_t named = 0;
    for (std::size_t i = 0; i < d.features().size(); ++i) named += !d.feature_name(i).empty();
    EXPECT_EQ(named, 1u);
    // A much larger gamma leaves too little of it to match: the name is dropped, not given to
    // some other feature.
    p.gamma *= 4;
    d.detect(p, {.threads = 2});
    for (std::size_t i = 0; i < d.features().size(); ++i)
        if (!d.feature_name(i).empty()) {
            const auto now = bow_feature(d, 24);
            EXPECT_TRUE(now && *now == i) << "the name went to feature " << i;
        }
    EXPECT_THROW(d.set_feature_name(0x7fffffffu, "x"), NotFoundError);
    EXPECT_THROW(d.set_feature_name(d.features()[0].id, std::string(FeatureDetector::max_feature_name_bytes + 1, 'x')), UsageError);
}
