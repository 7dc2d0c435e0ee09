// The feature extraction with its default parameters on the real Mantaflow splash
// (../shared/data/splash-flip-64): structural facts about the drop, the crown and the jet, found in
// the test from the raw meshes by its own connected-component pass (not the library's).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/frame_store.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

/// Connected pieces of liquid of one frame, by union-find over the triangles.
struct Pieces {
    std::vector<std::uint32_t> piece_of;  // per vertex
    std::vector<std::uint32_t> size;  // per piece
    std::vector<float> max_z;
    std::vector<std::uint32_t> top_vertex;
};

Pieces pieces_of(const TriangleMesh& m)
{
    std::vector<std::uint32_t> parent(m.vertex_count());
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    for (const Triangle& t : m.triangles) {
        parent[find(t[1])] = find(t[0]);
        parent[find(t[2])] = find(t[0]);
    }
    Pieces p;
    std::vector<std::int64_t> index(m.vertex_count(), -1);
    p.piece_of.resize(m.vertex_count());
    for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
        const std::uint32_t r = find(v);
        if (index[r] < 0) {
            index[r] = std::int64_t(p.size.size());
            p.size.push_back(0);
            p.max_z.push_back(-INFINITY);
            p.top_vertex.push_back(v);
        }
        const auto k = std::size_t(index[r]);
        p.piece_of[v] = std::uint32_t(k);
        ++p.size[k];
        if (m.positions[v].z > p.max_z[k]) {
            p.max_z[k] = m.positions[v].z;
            p.top_vertex[k] = v;
        }
    }
    return p;
}

std::size_t largest(const Pieces& p)
{
    return std::size_t(std::max_element(p.size.begin(), p.size.end()) - p.size.begin());
}

class SplashDetection : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("splash-flip-64")) return;  // every test skips (SetUp)
        store_ = new FrameStore(list_sequence(test::shared_data("splash-flip-64").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({}, {.threads = 2});
        for (std::size_t t = 0; t < store_->frame_count(); ++t) pieces_.push_back(pieces_of(*store_->frame(t)->mesh));
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("splash-flip-64"); }
    static void TearDownTestSuite()
    {
        delete detector_;
        delete store_;
        pieces_.clear();
    }

    /// The first frame where the drop has joined the pool (one piece of liquid).
    static std::size_t impact_frame()
    {
        std::size_t impact = 0;
        while (impact < pieces_.size() && pieces_[impact].size.size() >= 2) ++impact;
        return impact;
    }

    /// The highest vertex of the drop of frame t < impact: the top of the highest piece that is
    /// not the pool (the largest piece).
    static std::uint32_t drop_top(std::size_t t)
    {
        const Pieces& p = pieces_[t];
        const std::size_t pool = largest(p);
        std::size_t drop = pool == 0 ? 1 : 0;
        for (std::size_t k = 0; k < p.size.size(); ++k)
            if (k != pool && p.max_z[k] > p.max_z[drop]) drop = k;
        return p.top_vertex[drop];
    }

    /// The crown: 4 frames after impact its rim is the highest point of the liquid.
    static std::pair<std::size_t, std::uint32_t> crown_rim()
    {
        const std::size_t t = impact_frame() + 4;
        return {t, pieces_[t].top_vertex[largest(pieces_[t])]};
    }

    /// The Worthington jet: the highest point of the main body of liquid over the sequence.
    static std::pair<std::size_t, std::uint32_t> jet_peak()
    {
        std::size_t peak_frame = 0;
        float peak_z = -INFINITY;
        for (std::size_t t = 0; t < pieces_.size(); ++t) {
            const std::size_t main = largest(pieces_[t]);
            if (pieces_[t].max_z[main] > peak_z) {
                peak_z = pieces_[t].max_z[main];
                peak_frame = t;
            }
        }
        return {peak_frame, pieces_[peak_frame].top_vertex[largest(pieces_[peak_frame])]};
    }

    static const SpaceTimeFeature* feature_at(std::size_t t, std::uint32_t v)
    {
        const PickResult pick = detector_->pick_vertex(t, v);
        return pick.feature ? &detector_->features()[*pick.feature] : nullptr;
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
    static inline std::vector<Pieces> pieces_;
};

} // namespace

TEST_F(SplashDetection, FallingDropIsOneClosedFeatureOverTheFramesItFalls)
{
    // The drop falls while it is a piece of its own above the pool: frames 0 .. impact - 1.
    const std::size_t impact = impact_frame();
    ASSERT_GE(impact, 3u) << "the sequence should start with the drop in the air";
    std::optional<std::uint32_t> drop_id;
    for (std::size_t t = 0; t < impact; ++t) {
        const std::uint32_t top = drop_top(t);
        const SpaceTimeFeature* f = feature_at(t, top);
        ASSERT_NE(f, nullptr) << "frame " << t;
        if (!drop_id) drop_id = f->id;
        EXPECT_EQ(f->id, *drop_id) << "frame " << t;
        const FrameFeatureStats& s = f->frames[t - f->start];
        EXPECT_TRUE(s.closed) << "frame " << t;
        EXPECT_EQ(s.vertex_count, pieces_[t].size[pieces_[t].piece_of[top]]) << "frame " << t << ": the whole drop";
        EXPECT_GT(s.volume, 0.0f);
    }
}

TEST_F(SplashDetection, JetPeakIsPickedAsALongFeature)
{
    const auto [peak_frame, top] = jet_peak();
    EXPECT_GE(peak_frame, 20u);  // the data README: highest around frames 24-32 (1-based names)
    EXPECT_LE(peak_frame, 32u);
    const SpaceTimeFeature* jet = feature_at(peak_frame, top);
    ASSERT_NE(jet, nullptr);
    EXPECT_LE(jet->start, peak_frame);
    EXPECT_GE(jet->end, peak_frame);
    EXPECT_GE(jet->end - jet->start + 1, 8u);
    // The jet rises from the collapse of the crater the drop made: it cannot exist before impact.
    EXPECT_GT(jet->start, impact_frame()) << "frames " << jet->start << "-" << jet->end;
}

TEST_F(SplashDetection, CrownIsALongOpenFeature)
{
    const auto [t, rim] = crown_rim();
    ASSERT_LT(t, pieces_.size());
    const SpaceTimeFeature* crown = feature_at(t, rim);
    ASSERT_NE(crown, nullptr);
    EXPECT_GE(crown->end - crown->start + 1, 8u) << "frames " << crown->start << "-" << crown->end;
    // After impact the crown is a sheet rising from the pool's surface, part of one piece with it,
    // so its region is a patch with a border (open), not a closed drop.
    for (std::size_t f = std::max<std::size_t>(crown->start, impact_frame()); f <= crown->end; ++f)
        EXPECT_FALSE(crown->frames[f - crown->start].closed) << "frame " << f;
}

TEST_F(SplashDetection, CrownContinuesTheFallingDropAsInFigure9)
{
    // The drop's region, joining the pool at impact, grows into the crown's rim: consecutive
    // frame features close in centre and size, so aggregation links them, and the feature holds
    // "both the fall of a drop and the resulting splash" (paper, Figure 9). This is the intended
    // reading (detection.h, DetectionParameters).
    const SpaceTimeFeature* drop = feature_at(0, drop_top(0));
    const auto [t, rim] = crown_rim();
    const SpaceTimeFeature* crown = feature_at(t, rim);
    ASSERT_NE(drop, nullptr);
    ASSERT_NE(crown, nullptr);
    EXPECT_EQ(drop->id, crown->id);
    EXPECT_EQ(crown->start, 0u);
    EXPECT_GT(crown->end, t);
}

TEST_F(SplashDetection, JetAndCrownAreDifferentFeaturesAndNeitherIsThePool)
{
    const auto [crown_frame, rim] = crown_rim();
    const auto [peak_frame, top] = jet_peak();
    const SpaceTimeFeature* crown = feature_at(crown_frame, rim);
    const SpaceTimeFeature* jet = feature_at(peak_frame, top);
    ASSERT_NE(crown, nullptr);
    ASSERT_NE(jet, nullptr);
    EXPECT_NE(crown->id, jet->id) << "crown " << crown->start << "-" << crown->end << ", jet " << jet->start << "-"
                                  << jet->end;
    // The pool and the tank's walls are curved (the meniscus along the walls) in every frame; the
    // splash's features are events and start or end within the sequence.
    const std::size_t last = pieces_.size() - 1;
    for (const SpaceTimeFeature* f : {crown, jet})
        EXPECT_FALSE(f->start == 0 && f->end == last) << "feature " << f->id << " spans the whole sequence";
}

TEST_F(SplashDetection, TheWholeSequenceFeatureIsTheMeniscusAlongTheWalls)
{
    // A feature present in every frame is no event: on this data it is the meniscus where the
    // pool meets the tank's walls, i.e. its vertices lie at the sides of the pool's extent.
    const std::size_t last = pieces_.size() - 1;
    const auto whole = std::ranges::find_if(detector_->features(), [&](const SpaceTimeFeature& f) {
        return f.start == 0 && f.end == last;
    });
    ASSERT_NE(whole, detector_->features().end());
    const TriangleMesh& mesh = *store_->frame(0)->mesh;
    const Pieces& p = pieces_[0];
    BoundingBox pool;
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
        if (p.piece_of[v] == largest(p)) pool.add(mesh.positions[v]);
    const float margin = 0.05f * std::min(pool.max.x - pool.min.x, pool.max.y - pool.min.y);
    const std::vector<std::int32_t> labels = detector_->feature_labels(0);
    const auto index = std::int32_t(whole - detector_->features().begin());
    std::size_t members = 0, at_wall = 0;
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        if (labels[v] != index) continue;
        ++members;
        const Vec3f& q = mesh.positions[v];
        at_wall += q.x - pool.min.x < margin || pool.max.x - q.x < margin || q.y - pool.min.y < margin ||
                   pool.max.y - q.y < margin;
    }
    ASSERT_GT(members, 0u);
    EXPECT_GE(double(at_wall), 0.95 * double(members)) << at_wall << " of " << members << " at the walls";
    EXPECT_TRUE(detector_->summaries()[std::size_t(index)].boundary());
}

TEST_F(SplashDetection, TheMeniscusAndTheCornerRingAreTheBoundaryAndNothingOfTheSplashIs)
{
    // The tank's box (all frames): region vertices within 0.02 of its side walls, near the pool's
    // surface (the meniscus) or near its floor (the ring where the floor meets the walls), at the
    // start, middle and end. All of them are in features marked boundary; the drop, the crown and
    // the jet are not.
    BoundingBox tank;
    for (std::size_t t = 0; t < store_->frame_count(); ++t) tank.add(store_->frame(t)->mesh->bounding_box());
    const std::size_t last = pieces_.size() - 1;
    for (std::size_t t : {std::size_t{0}, last / 2, last}) {
        const TriangleMesh& m = *store_->frame(t)->mesh;
        const std::vector<std::int32_t> labels = detector_->feature_labels(t);
        std::size_t meniscus = 0, corner = 0;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
            const Vec3f& p = m.positions[v];
            const float wall = std::min({p.x - tank.min.x, tank.max.x - p.x, p.y - tank.min.y, tank.max.y - p.y});
            if (labels[v] < 0 || wall > 0.02f) continue;
            const bool floor = p.z - tank.min.z < 0.02f;
            ++(floor ? corner : meniscus);
            ASSERT_TRUE(detector_->summaries()[std::size_t(labels[v])].boundary())
                << "frame " << t << " vertex " << v << (floor ? " (corner ring)" : " (meniscus)");
        }
        EXPECT_GT(meniscus, 1000u) << "frame " << t;
        EXPECT_GT(corner, 1000u) << "frame " << t;
    }
    const auto [crown_frame, rim] = crown_rim();
    const auto [peak_frame, top] = jet_peak();
    for (auto [t, v] : {std::pair<std::size_t, std::uint32_t>{0, drop_top(0)}, {crown_frame, rim}, {peak_frame, top}}) {
        const PickResult pick = detector_->pick_vertex(t, v);
        ASSERT_TRUE(pick.feature.has_value()) << "frame " << t;
        EXPECT_FALSE(detector_->summaries()[*pick.feature].boundary()) << "frame " << t;
    }
    // The crown (which continues the falling drop, Figure 9) is labelled a splash.
    EXPECT_EQ(detector_->summaries()[*detector_->pick_vertex(crown_frame, rim).feature].kind, FeatureKind::splash);
}

TEST_F(SplashDetection, EveryFeatureIsConsistent)
{
    for (const SpaceTimeFeature& f : detector_->features()) {
        ASSERT_EQ(f.frames.size(), f.end - f.start + 1);
        for (std::size_t k = 0; k < f.frames.size(); ++k) {
            EXPECT_GT(f.frames[k].vertex_count, 0u);
            EXPECT_TRUE(std::isfinite(f.frames[k].area));
            EXPECT_TRUE(std::isfinite(f.frames[k].center.x));
        }
        EXPECT_EQ(detector_->find_feature(f.id), std::size_t(&f - detector_->features().data()));
    }
    // The share of all vertices selected (detection.h quotes it).
    std::size_t selected = 0, total = 0;
    for (std::size_t t = 0; t < store_->frame_count(); ++t) {
        selected += member_count(detector_->region(t));
        total += detector_->region(t).size();
    }
    const CurvatureColorRange range = detector_->color_range();
    std::printf("splash-flip-64 defaults: %.1f%% of all vertices selected, %zu features; colour range "
                "[%.2f, %.2f], |curv| [%.2f, %.2f]\n",
                100.0 * double(selected) / double(total), detector_->features().size(), range.signed_values.low,
                range.signed_values.high, range.magnitude.low, range.magnitude.high);
}

TEST_F(SplashDetection, RerunWithOneThreadGivesTheSameResult)
{
    // The suite's detection ran on 2 threads; frames are independent, so one thread must give the
    // same regions, components, links and ids (nothing may depend on which worker ran a frame).
    FeatureDetector again(*store_);
    again.detect({}, {.threads = 1});
    for (std::size_t t = 0; t < store_->frame_count(); ++t) {
        ASSERT_EQ(again.region(t), detector_->region(t)) << "frame " << t;
        ASSERT_TRUE(std::ranges::equal(again.components(t), detector_->components(t))) << "frame " << t;
    }
    const Aggregation &a = again.aggregation(), &b = detector_->aggregation();
    ASSERT_EQ(a.links.size(), b.links.size());
    for (std::size_t i = 0; i < a.links.size(); ++i) {
        EXPECT_EQ(a.links[i].t, b.links[i].t) << "link " << i;
        EXPECT_EQ(a.links[i].from, b.links[i].from) << "link " << i;
        EXPECT_EQ(a.links[i].to, b.links[i].to) << "link " << i;
    }
    ASSERT_EQ(again.features().size(), detector_->features().size());
    for (std::size_t i = 0; i < again.features().size(); ++i) {
        const SpaceTimeFeature &x = again.features()[i], &y = detector_->features()[i];
        EXPECT_EQ(x.id, y.id);
        EXPECT_EQ(x.start, y.start);
        EXPECT_EQ(x.end, y.end);
        EXPECT_EQ(x.parts, y.parts);
    }
    EXPECT_EQ(a.feature_of, b.feature_of);
}

TEST(OceanDetection, DefaultsSelectTheCrests)
{
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    // ocean-tessendorf (20 m patch, wind 12 m/s): with the defaults the selected region is the
    // swell's crests, so its vertices lie mostly above the frame's median height; gamma = 50
    // keeps fewer, higher vertices (the sharpest crests). The fractions printed are the README's.
    FrameStore store(list_sequence(test::shared_data("ocean-tessendorf").string()));
    FeatureDetector detector(store);
    struct Share {
        std::size_t selected = 0, above_median = 0, total = 0;
        double height_sum = 0;
    };
    auto measure = [&] {
        Share s;
        for (std::size_t t = 0; t < store.frame_count(); ++t) {
            const TriangleMesh& mesh = *store.frame(t)->mesh;
            std::vector<float> z(mesh.vertex_count());
            for (std::size_t v = 0; v < z.size(); ++v) z[v] = mesh.positions[v].z;
            std::vector<float> sorted = z;
            std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
            const float median = sorted[sorted.size() / 2];
            const VertexMask& region = detector.region(t);
            for (std::size_t v = 0; v < z.size(); ++v) {
                if (!region[v]) continue;
                ++s.selected;
                s.above_median += z[v] > median;
                s.height_sum += z[v] - median;
            }
            s.total += z.size();
        }
        return s;
    };
    detector.detect({});
    const Share defaults = measure();
    DetectionParameters sharp;
    sharp.gamma = 50;
    detector.detect(sharp);
    const Share crests = measure();
    const auto fraction = [](std::size_t a, std::size_t b) { return double(a) / double(std::max<std::size_t>(b, 1)); };
    std::printf("ocean-tessendorf, %zu frames: gamma 25 selects %.1f%% of the vertices, %.1f%% of them above the "
                "median height; gamma 50: %.1f%%, %.1f%% above\n",
                store.frame_count(), 100 * fraction(defaults.selected, defaults.total),
                100 * fraction(defaults.above_median, defaults.selected), 100 * fraction(crests.selected, crests.total),
                100 * fraction(crests.above_median, crests.selected));
    // A choice blind to the shape would put half of its vertices above the median; selecting
    // 55% of the surface caps the share at 50 / 55 = 0.9.
    ASSERT_GT(defaults.selected, 0u);
    EXPECT_GE(fraction(defaults.above_median, defaults.selected), 0.58) << "crests, not troughs";
    EXPECT_GT(defaults.height_sum, 0.0) << "the selection's mean height is above the median";
    EXPECT_GE(fraction(crests.above_median, crests.selected), 0.7);
    EXPECT_LT(fraction(defaults.selected, defaults.total), 0.9) << "not the whole surface";
    ASSERT_GT(crests.selected, 0u);
    EXPECT_LT(crests.selected, defaults.selected);
    EXPECT_GT(crests.height_sum / double(crests.selected), defaults.height_sum / double(defaults.selected))
        << "the sharper crests are the higher ones";
}
