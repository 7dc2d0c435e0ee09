// Aggregation (paper section 4.3): equation 5's cost, the greedy and optimal path covers, predicted
// positions, ids and incremental relinking, on synthetic sequences whose true tracks are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <tuple>
#include <unordered_map>

#include "stsculpt/error.h"
#include "stsculpt/features/aggregation.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

FrameFeatureStats feature(Vec3f center, float area = 1.0f, bool closed = false, float volume = 0.0f)
{
    FrameFeatureStats f;
    f.center = center;
    f.area = area;
    f.closed = closed;
    f.volume = closed ? volume : 0.0f;
    f.vertex_count = 10;
    return f;
}

AggregationOptions with(AggregationMethod method, bool predict = false, float epsilon = 0.3f)
{
    AggregationOptions o;
    o.method = method;
    o.predict_position = predict;
    o.epsilon = epsilon;
    return o;
}

// The paper's path covers; connected is tested with them where its answer is the same (features
// that never come within split_epsilon of one another) and on its own below.
constexpr AggregationMethod both_methods[] = {AggregationMethod::greedy, AggregationMethod::optimal};
constexpr AggregationMethod every_method[] = {AggregationMethod::greedy, AggregationMethod::optimal, AggregationMethod::connected};

// The frame features of a feature with one part per frame (a path), in frame order.
std::vector<std::uint32_t> path_of(const SpaceTimeFeature& f)
{
    std::vector<std::uint32_t> path;
    for (const auto& parts : f.parts) {
        EXPECT_EQ(parts.size(), 1u) << "feature " << f.id << " is not a path";
        path.push_back(parts.empty() ? ~0u : parts.front());
    }
    return path;
}

// A ground-truth track: the same piece of liquid from frame `start` on.
struct Track {
    std::uint32_t start = 0;
    std::vector<FrameFeatureStats> stats;
};

// Frames built from tracks, components shuffled within each frame so that the component order
// carries no hint; component[track][k] is where the track sits at frame start + k.
struct Scene {
    std::vector<FrameFeatures> frames;
    std::vector<std::vector<std::uint32_t>> component;
    std::set<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> true_links;  // (t, from, to)
};

Scene build_scene(const std::vector<Track>& tracks, std::size_t frame_count, std::mt19937& rng)
{
    Scene scene;
    scene.frames.resize(frame_count);
    scene.component.resize(tracks.size());
    for (std::size_t t = 0; t < frame_count; ++t) {
        std::vector<std::pair<std::size_t, std::size_t>> members;  // (track, k)
        for (std::size_t i = 0; i < tracks.size(); ++i)
            if (t >= tracks[i].start && t < tracks[i].start + tracks[i].stats.size())
                members.push_back({i, t - tracks[i].start});
        std::shuffle(members.begin(), members.end(), rng);
        // Distinct first vertices in an order unrelated to the component order.
        std::vector<std::uint32_t> first(members.size());
        std::iota(first.begin(), first.end(), 0u);
        std::shuffle(first.begin(), first.end(), rng);
        for (std::size_t c = 0; c < members.size(); ++c) {
            auto [i, k] = members[c];
            FrameFeatureStats f = tracks[i].stats[k];
            f.first_vertex = first[c] * 37u + 5u;
            scene.frames[t].push_back(f);
        }
    }
    for (std::size_t i = 0; i < tracks.size(); ++i) scene.component[i].assign(tracks[i].stats.size(), 0);
    // Recover where each track went by matching stats exactly (each (t, stats) is unique in tests).
    for (std::size_t i = 0; i < tracks.size(); ++i)
        for (std::size_t k = 0; k < tracks[i].stats.size(); ++k) {
            const std::size_t t = tracks[i].start + k;
            const FrameFeatures& fr = scene.frames[t];
            const auto it = std::find_if(fr.begin(), fr.end(), [&](const FrameFeatureStats& f) {
                return f.center == tracks[i].stats[k].center && f.area == tracks[i].stats[k].area;
            });
            scene.component[i][k] = static_cast<std::uint32_t>(it - fr.begin());
        }
    for (std::size_t i = 0; i < tracks.size(); ++i)
        for (std::size_t k = 0; k + 1 < tracks[i].stats.size(); ++k)
            scene.true_links.insert({tracks[i].start + static_cast<std::uint32_t>(k), scene.component[i][k],
                                     scene.component[i][k + 1]});
    return scene;
}

// The feature whose first frame is (t, component), or nullptr.
const SpaceTimeFeature* feature_starting_at(const Aggregation& a, std::uint32_t t, std::uint32_t component)
{
    for (const SpaceTimeFeature& f : a.features)
        if (f.start == t && f.parts.front().front() == component) return &f;
    return nullptr;
}

double total_cost(const std::vector<FrameLink>& links)
{
    double sum = 0;
    for (const FrameLink& l : links) sum += l.cost;
    return sum;
}

// Invariants any valid path cover has, checked from scratch.
void expect_valid_cover(const Aggregation& a, const std::vector<FrameFeatures>& frames, float epsilon)
{
    std::set<std::pair<std::uint32_t, std::uint32_t>> out, in;
    for (const FrameLink& l : a.links) {
        ASSERT_LT(l.t + 1, frames.size());
        ASSERT_LT(l.from, frames[l.t].size());
        ASSERT_LT(l.to, frames[l.t + 1].size());
        EXPECT_LE(l.cost, epsilon);
        EXPECT_TRUE(out.insert({l.t, l.from}).second) << "two links leave (" << l.t << ", " << l.from << ")";
        EXPECT_TRUE(in.insert({l.t + 1, l.to}).second) << "two links reach (" << l.t + 1 << ", " << l.to << ")";
    }
    // Every frame feature is in exactly one path; feature_of agrees with the paths.
    std::size_t frame_features = 0;
    for (const auto& f : frames) frame_features += f.size();
    std::size_t covered = 0;
    ASSERT_EQ(a.feature_of.size(), frames.size());
    for (std::size_t fi = 0; fi < a.features.size(); ++fi) {
        const SpaceTimeFeature& f = a.features[fi];
        const std::vector<std::uint32_t> path = path_of(f);
        ASSERT_EQ(path.size(), f.end - f.start + 1);
        ASSERT_EQ(f.frames.size(), path.size());
        for (std::size_t k = 0; k < path.size(); ++k) {
            const std::size_t t = f.start + k;
            EXPECT_EQ(a.feature_of[t][path[k]], static_cast<std::int32_t>(fi));
            EXPECT_EQ(f.frames[k].center, frames[t][path[k]].center);
            if (k + 1 < path.size()) {
                EXPECT_TRUE(out.count({static_cast<std::uint32_t>(t), path[k]}));
            }
        }
        EXPECT_FALSE(out.count({f.end, path.back()}));
        EXPECT_FALSE(in.count({f.start, path.front()}));
        covered += path.size();
    }
    EXPECT_EQ(covered, frame_features);
    EXPECT_EQ(a.features.size(), frame_features - a.links.size());
    for (std::size_t i = 1; i < a.features.size(); ++i) {
        const auto& p = a.features[i - 1];
        const auto& q = a.features[i];
        EXPECT_LE(std::make_tuple(p.start, p.frames.front().first_vertex),
                  std::make_tuple(q.start, q.frames.front().first_vertex));
    }
}

// Random tracks moving on a 10 x 10 plane with measurement noise, born and dying at random.
std::vector<Track> random_tracks(std::mt19937& rng, std::size_t count, std::uint32_t frame_count, float noise)
{
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    std::vector<Track> tracks(count);
    for (Track& tr : tracks) {
        const auto length = static_cast<std::uint32_t>(8 + uni(rng) * (frame_count - 8));
        tr.start = static_cast<std::uint32_t>(uni(rng) * (frame_count - length + 1));
        tr.start = std::min(tr.start, frame_count - length);
        Vec3f p{uni(rng) * 10, uni(rng) * 10, uni(rng)};
        const Vec3f v{(uni(rng) - 0.5f) * 0.2f, (uni(rng) - 0.5f) * 0.2f, 0};
        float area = 0.5f + 1.5f * uni(rng);
        const bool closed = uni(rng) < 0.3f;
        for (std::uint32_t k = 0; k < length; ++k) {
            const Vec3f measured = p + Vec3f{gauss(rng), gauss(rng), gauss(rng)} * noise;
            tr.stats.push_back(feature(measured, area * (1 + 0.01f * gauss(rng)), closed, 0.1f * area));
            p += v;
            area *= 1 + 0.02f * gauss(rng);
        }
    }
    return tracks;
}

struct Score {
    double precision, recall;
};

Score score(const Aggregation& a, const Scene& s)
{
    std::size_t correct = 0;
    for (const FrameLink& l : a.links) correct += s.true_links.count({l.t, l.from, l.to});
    return {a.links.empty() ? 1.0 : double(correct) / a.links.size(),
            s.true_links.empty() ? 1.0 : double(correct) / s.true_links.size()};
}

std::uint32_t fnv1a_31(std::uint32_t start, std::uint32_t end, std::uint32_t first_vertex)
{
    std::uint32_t h = 0x811c9dc5u;
    const std::uint32_t words[3] = {start, end, first_vertex};
    for (std::uint32_t w : words)
        for (int b = 0; b < 4; ++b) {
            h ^= (w >> (8 * b)) & 0xffu;
            h *= 0x01000193u;
        }
    return h & 0x7fffffffu;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Equation 5

TEST(LinkCost, MatchesEquation5ByHand)
{
    // l = 2: d = 0.5, s = 0.5, v = 0.4 -> 0.6 (0.5/2)^2 + 0.2 (0.5/4)^2 + 0.2 (0.4/8)^2 = 0.041125.
    const auto a = feature({1, 1, 1}, 1.0f, true, 0.2f);
    const auto b = feature({1.3f, 1.4f, 1}, 1.5f, true, 0.6f);
    EXPECT_NEAR(link_cost(a, b, 2.0f), 0.041125, 1e-7);
    EXPECT_NEAR(link_cost(b, a, 2.0f), 0.041125, 1e-7);
    AggregationOptions only_area;
    only_area.weights = {0, 1, 0};
    EXPECT_NEAR(link_cost(a, b, 2.0f, only_area), 0.015625, 1e-8);
}

TEST(LinkCost, VolumeTermOnlyWhenBothClosed)
{
    const auto closed1 = feature({0, 0, 0}, 1, true, 1.0f);
    const auto closed2 = feature({0, 0, 0}, 1, true, 2.0f);
    auto open2 = closed2;
    open2.closed = false;  // a stale volume on an open part must still be ignored
    auto open1 = closed1;
    open1.closed = false;
    EXPECT_NEAR(link_cost(closed1, closed2, 1.0f), 0.2, 1e-7);
    EXPECT_EQ(link_cost(closed1, open2, 1.0f), 0.0f);
    EXPECT_EQ(link_cost(open1, closed2, 1.0f), 0.0f);
    EXPECT_EQ(link_cost(open1, open2, 1.0f), 0.0f);

    // With epsilon between the two costs only the link whose volume term is ignored survives.
    for (AggregationMethod m : both_methods) {
        const std::vector<FrameFeatures> closed_pair{{closed1}, {closed2}}, mixed_pair{{closed1}, {open2}};
        EXPECT_TRUE(aggregate(closed_pair, 1.0f, with(m, false, 0.1f)).links.empty());
        EXPECT_EQ(aggregate(mixed_pair, 1.0f, with(m, false, 0.1f)).links.size(), 1u);
    }
}

TEST(LinkCost, PredictedPositionExtrapolatesAtConstantVelocity)
{
    const auto h = feature({0, 0, 0}), i = feature({1, 0, 0}), j = feature({2, 0, 0}), k = feature({2.5f, 0, 0});
    EXPECT_EQ(predicted_link_cost(h, i, j, 10.0f), 0.0f);
    EXPECT_NEAR(predicted_link_cost(h, i, k, 10.0f), 0.6 * 0.05 * 0.05, 1e-8);
    EXPECT_NEAR(link_cost(i, j, 10.0f), 0.6 * 0.1 * 0.1, 1e-8);
}

TEST(LinkCost, RejectsBadOptions)
{
    const auto a = feature({0, 0, 0});
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (float l : {0.0f, -1.0f, nan, inf}) EXPECT_THROW(link_cost(a, a, l), UsageError);
    for (float w : {-0.1f, nan, inf}) {
        AggregationOptions o;
        o.weights[1] = w;
        EXPECT_THROW(link_cost(a, a, 1.0f, o), UsageError);
        EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{a}}, 1.0f, o), UsageError);
    }
    for (float e : {0.0f, -0.3f, nan, inf}) {
        AggregationOptions o;
        o.epsilon = e;
        EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{a}}, 1.0f, o), UsageError);
    }
    AggregationOptions bad_method;
    bad_method.method = static_cast<AggregationMethod>(7);
    EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{a}}, 1.0f, bad_method), UsageError);
    EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{a}}, 0.0f), UsageError);
}

TEST(Aggregate, RejectsNonFiniteFeatures)
{
    auto bad = feature({0, std::numeric_limits<float>::quiet_NaN(), 0});
    EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{feature({0, 0, 0})}, {bad}}, 1.0f), InputError);
    auto bad_area = feature({0, 0, 0}, std::numeric_limits<float>::infinity());
    EXPECT_THROW(aggregate(std::vector<FrameFeatures>{{bad_area}}, 1.0f), InputError);
}

TEST(Aggregate, EmptyInputsGiveEmptyResults)
{
    const Aggregation none = aggregate(std::vector<FrameFeatures>{}, 1.0f);
    EXPECT_TRUE(none.links.empty());
    EXPECT_TRUE(none.features.empty());
    const Aggregation gaps = aggregate(std::vector<FrameFeatures>{{}, {feature({0, 0, 0})}, {}}, 1.0f);
    ASSERT_EQ(gaps.features.size(), 1u);
    EXPECT_EQ(gaps.features[0].start, 1u);
    EXPECT_EQ(gaps.features[0].end, 1u);
}

// ---------------------------------------------------------------------------------------------
// The threshold

TEST(Aggregate, EpsilonDropsLinksAboveIt)
{
    // l = 1, equal open parts: cost = 0.6 d^2. d = 0.7 -> 0.294 (kept), d = 0.71 -> 0.30246 (dropped).
    for (AggregationMethod m : both_methods) {
        const std::vector<FrameFeatures> near{{feature({0, 0, 0})}, {feature({0.7f, 0, 0})}};
        const std::vector<FrameFeatures> far{{feature({0, 0, 0})}, {feature({0.71f, 0, 0})}};
        const Aggregation kept = aggregate(near, 1.0f, with(m));
        ASSERT_EQ(kept.links.size(), 1u);
        EXPECT_NEAR(kept.links[0].cost, 0.294, 1e-6);
        EXPECT_EQ(kept.features.size(), 1u);
        const Aggregation dropped = aggregate(far, 1.0f, with(m));
        EXPECT_TRUE(dropped.links.empty());
        EXPECT_EQ(dropped.features.size(), 2u);
        // A larger epsilon admits it again.
        EXPECT_EQ(aggregate(far, 1.0f, with(m, false, 0.31f)).links.size(), 1u);
    }
}

// ---------------------------------------------------------------------------------------------
// Synthetic scenes with a known answer

TEST(Aggregate, BumpsThatAppearMoveSplitAndVanish)
{
    // On a 10 x 10 plane: a static bump B for frames 0..9; a bump A appearing at frame 1, moving
    // along x, splitting at frame 5 into a large near part (continuing A, gone after frame 7) and a
    // small far part (a new feature, gone after frame 8).
    Track b{0, {}}, a{1, {}}, a_small{5, {}};
    for (int t = 0; t < 10; ++t) b.stats.push_back(feature({7, 7, 0}, 2.0f));
    for (int t = 1; t <= 7; ++t)
        a.stats.push_back(t <= 4 ? feature({1 + 0.3f * (t - 1), 2, 0}, 1.0f)
                                 : feature({1 + 0.3f * (t - 1), 2.1f, 0}, 0.7f));
    for (int t = 5; t <= 8; ++t) a_small.stats.push_back(feature({1 + 0.3f * (t - 1), 1.2f, 0}, 0.3f));
    std::mt19937 rng(3);
    const Scene s = build_scene({b, a, a_small}, 10, rng);
    for (AggregationMethod m : both_methods) {
        const Aggregation r = aggregate(s.frames, 10.0f, with(m));
        expect_valid_cover(r, s.frames, 0.3f);
        ASSERT_EQ(r.features.size(), 3u);
        // Sorted by start frame: B (0), A (1), the split-off part (5).
        EXPECT_EQ(r.features[0].start, 0u);
        EXPECT_EQ(r.features[0].end, 9u);
        EXPECT_EQ(path_of(r.features[0]), s.component[0]);
        EXPECT_EQ(r.features[1].start, 1u);
        EXPECT_EQ(r.features[1].end, 7u);
        EXPECT_EQ(path_of(r.features[1]), s.component[1]);
        EXPECT_EQ(r.features[2].start, 5u);
        EXPECT_EQ(r.features[2].end, 8u);
        EXPECT_EQ(path_of(r.features[2]), s.component[2]);
        for (const FrameLink& l : r.links)
            EXPECT_TRUE(s.true_links.count({l.t, l.from, l.to})) << "false link at frame " << l.t;
        EXPECT_EQ(r.links.size(), s.true_links.size());
    }
}

TEST(Aggregate, PredictedPositionKeepsIdentityOfCrossingDroplets)
{
    // Two equal droplets fly towards each other along x, 0.04 apart in y, and cross between frames
    // 2 and 3. Nearest centres swap them there; constant-velocity extrapolation does not.
    Track left{0, {}}, right{0, {}};
    for (int t = 0; t < 6; ++t) {
        left.stats.push_back(feature({-0.5f + 0.2f * t, 0.02f, 0}, 0.05f, true, 0.001f));
        right.stats.push_back(feature({0.5f - 0.2f * t, -0.02f, 0}, 0.05f, true, 0.001f));
    }
    std::mt19937 rng(5);
    const Scene s = build_scene({left, right}, 6, rng);
    for (AggregationMethod m : both_methods) {
        const Aggregation plain = aggregate(s.frames, 1.5f, with(m, false));
        expect_valid_cover(plain, s.frames, 0.3f);
        const SpaceTimeFeature* p = feature_starting_at(plain, 0, s.component[0][0]);
        ASSERT_NE(p, nullptr);
        ASSERT_EQ(p->end, 5u);
        EXPECT_EQ(path_of(*p).back(), s.component[1][5]) << "plain distance was expected to swap them";

        const Aggregation predicted = aggregate(s.frames, 1.5f, with(m, true));
        expect_valid_cover(predicted, s.frames, 0.3f);
        ASSERT_EQ(predicted.features.size(), 2u);
        const SpaceTimeFeature* q = feature_starting_at(predicted, 0, s.component[0][0]);
        ASSERT_NE(q, nullptr);
        EXPECT_EQ(path_of(*q), s.component[0]);
        const SpaceTimeFeature* r = feature_starting_at(predicted, 0, s.component[1][0]);
        ASSERT_NE(r, nullptr);
        EXPECT_EQ(path_of(*r), s.component[1]);
        // The exact extrapolation makes the crossing links nearly free.
        for (const FrameLink& l : predicted.links) {
            if (l.t >= 1) {
                EXPECT_LT(l.cost, 1e-9f);
            }
        }
    }
}

TEST(Aggregate, RandomNoisyTracksAreRecovered)
{
    // 5 random scenes of 30 tracks over 40 frames. Optimal must recover >= 95% of the true links
    // (recall) with >= 95% of its links true (precision) at the paper's epsilon 0.3 and at the
    // default 0.003; greedy's scores are printed (the issue asks them reported, not bounded).
    std::mt19937 rng(11);
    struct Worst {
        double precision = 1, recall = 1;
        void add(const Score& s)
        {
            precision = std::min(precision, s.precision);
            recall = std::min(recall, s.recall);
        }
    };
    // l is the plane's diagonal; epsilon 0.003 admits links up to about 1 unit of distance, ten
    // times the fastest motion, while not joining a dying track to one born far away; at 0.3 every
    // true link is admitted and maximising the number of links also joins some tracks that end to
    // tracks that begin, trading a few true links for more links in all: precision and recall
    // both drop below 1 for optimal, while greedy (cheapest first) keeps every true link.
    const float epsilons[] = {0.3f, AggregationOptions{}.epsilon};
    Worst optimal[2], greedy[2];
    for (int trial = 0; trial < 5; ++trial) {
        const Scene s = build_scene(random_tracks(rng, 30, 40, 0.02f), 40, rng);
        for (int e = 0; e < 2; ++e) {
            const float epsilon = epsilons[e];
            const Aggregation opt = aggregate(s.frames, 14.1f, with(AggregationMethod::optimal, false, epsilon));
            const Aggregation gr = aggregate(s.frames, 14.1f, with(AggregationMethod::greedy, false, epsilon));
            expect_valid_cover(opt, s.frames, epsilon);
            expect_valid_cover(gr, s.frames, epsilon);
            const Score so = score(opt, s), sg = score(gr, s);
            std::printf("trial %d epsilon %.3f: optimal precision %.4f recall %.4f | greedy precision %.4f "
                        "recall %.4f (%zu true links)\n",
                        trial, epsilon, so.precision, so.recall, sg.precision, sg.recall, s.true_links.size());
            optimal[e].add(so);
            greedy[e].add(sg);
        }
    }
    for (int e = 0; e < 2; ++e) {
        std::printf("epsilon %.3f, worst of 5: optimal precision %.4f recall %.4f | greedy precision %.4f recall %.4f\n",
                    epsilons[e], optimal[e].precision, optimal[e].recall, greedy[e].precision, greedy[e].recall);
        EXPECT_GE(optimal[e].precision, 0.95) << "epsilon " << epsilons[e];
        EXPECT_GE(optimal[e].recall, 0.95) << "epsilon " << epsilons[e];
    }
}

// ---------------------------------------------------------------------------------------------
// Greedy against optimal

TEST(Aggregate, GreedyCanLoseALinkThatOptimalKeeps)
{
    // l = 1, open equal parts, cost = 0.6 d^2. A0 = 0, A1 = 0.6, B0 = 0.1, B1 = -0.5 (along x):
    // A0-B0 0.006, A0-B1 0.15, A1-B0 0.15, A1-B1 0.726 (> epsilon). Greedy takes A0-B0 and strands
    // both others; the optimum takes the two 0.15 links.
    const std::vector<FrameFeatures> frames{{feature({0, 0, 0}), feature({0.6f, 0, 0})},
                                            {feature({0.1f, 0, 0}), feature({-0.5f, 0, 0})}};
    const Aggregation g = aggregate(frames, 1.0f, with(AggregationMethod::greedy));
    const Aggregation o = aggregate(frames, 1.0f, with(AggregationMethod::optimal));
    ASSERT_EQ(g.links.size(), 1u);
    EXPECT_EQ(g.links[0].from, 0u);
    EXPECT_EQ(g.links[0].to, 0u);
    ASSERT_EQ(o.links.size(), 2u);
    EXPECT_EQ(o.links[0].to, 1u);
    EXPECT_EQ(o.links[1].to, 0u);
    EXPECT_NEAR(total_cost(o.links), 0.3, 1e-6);
    EXPECT_EQ(g.features.size(), 3u);
    EXPECT_EQ(o.features.size(), 2u);
}

TEST(Aggregate, GreedyCanPayMoreForTheSameNumberOfLinks)
{
    // epsilon 1: A0 = 0, A1 = 0.5, B0 = 0.2, B1 = -0.3. Costs 0.6 d^2: A0-B0 0.024, A0-B1 0.054,
    // A1-B0 0.054, A1-B1 0.384. Greedy: 0.024 + 0.384 = 0.408; optimal: 0.108.
    const std::vector<FrameFeatures> frames{{feature({0, 0, 0}), feature({0.5f, 0, 0})},
                                            {feature({0.2f, 0, 0}), feature({-0.3f, 0, 0})}};
    const Aggregation g = aggregate(frames, 1.0f, with(AggregationMethod::greedy, false, 1.0f));
    const Aggregation o = aggregate(frames, 1.0f, with(AggregationMethod::optimal, false, 1.0f));
    ASSERT_EQ(g.links.size(), 2u);
    ASSERT_EQ(o.links.size(), 2u);
    EXPECT_NEAR(total_cost(g.links), 0.408, 1e-6);
    EXPECT_NEAR(total_cost(o.links), 0.108, 1e-6);
    EXPECT_LT(total_cost(o.links), total_cost(g.links));
}

TEST(Aggregate, OptimalMatchesExhaustiveSearchAndGreedyMatchesAlgorithm1)
{
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    std::uniform_int_distribution<int> size(0, 6);
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<FrameFeatures> frames(3);
        for (auto& f : frames) {
            const int n = size(rng);
            for (int k = 0; k < n; ++k)
                f.push_back(feature({uni(rng), uni(rng), 0}, 0.1f + uni(rng) * 0.3f, uni(rng) < 0.5f, uni(rng) * 0.1f));
        }
        const float epsilon = 0.02f + 0.2f * uni(rng);
        const AggregationOptions go = with(AggregationMethod::greedy, false, epsilon);
        const Aggregation g = aggregate(frames, 1.0f, go);
        const Aggregation o = aggregate(frames, 1.0f, with(AggregationMethod::optimal, false, epsilon));
        expect_valid_cover(g, frames, epsilon);
        expect_valid_cover(o, frames, epsilon);

        // Algorithm 1 as a single global pass over every edge of the sequence in (cost, t, i, j)
        // order with the proof's condition.
        std::vector<std::tuple<float, std::uint32_t, std::uint32_t, std::uint32_t>> edges;
        for (std::uint32_t t = 0; t + 1 < frames.size(); ++t)
            for (std::uint32_t i = 0; i < frames[t].size(); ++i)
                for (std::uint32_t j = 0; j < frames[t + 1].size(); ++j) {
                    const float c = link_cost(frames[t][i], frames[t + 1][j], 1.0f, go);
                    if (c <= epsilon) edges.push_back({c, t, i, j});
                }
        std::sort(edges.begin(), edges.end());
        std::set<std::pair<std::uint32_t, std::uint32_t>> out, in;
        std::set<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> expected;
        for (auto [c, t, i, j] : edges)
            if (!out.count({t, i}) && !in.count({t + 1, j})) {
                out.insert({t, i});
                in.insert({t + 1, j});
                expected.insert({t, i, j});
            }
        std::set<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> got;
        for (const FrameLink& l : g.links) got.insert({l.t, l.from, l.to});
        EXPECT_EQ(got, expected) << "trial " << trial;

        // Exhaustive search of each pair's matchings: most links first, then least cost.
        for (std::uint32_t t = 0; t + 1 < frames.size(); ++t) {
            const std::size_t n = frames[t].size(), m = frames[t + 1].size();
            std::size_t best_count = 0;
            double best_cost = 0;
            std::vector<int> used(m, 0);
            auto search = [&](auto&& self, std::size_t i, std::size_t count, double cost) -> void {
                if (i == n) {
                    if (count > best_count || (count == best_count && cost < best_cost)) {
                        best_count = count;
                        best_cost = cost;
                    }
                    return;
                }
                self(self, i + 1, count, cost);
                for (std::size_t j = 0; j < m; ++j) {
                    if (used[j]) continue;
                    const float c = link_cost(frames[t][i], frames[t + 1][j], 1.0f, go);
                    if (c > epsilon) continue;
                    used[j] = 1;
                    self(self, i + 1, count + 1, cost + c);
                    used[j] = 0;
                }
            };
            search(search, 0, 0, 0.0);
            std::vector<FrameLink> pair_opt, pair_greedy;
            for (const FrameLink& l : o.links)
                if (l.t == t) pair_opt.push_back(l);
            for (const FrameLink& l : g.links)
                if (l.t == t) pair_greedy.push_back(l);
            EXPECT_EQ(pair_opt.size(), best_count) << "trial " << trial;
            EXPECT_NEAR(total_cost(pair_opt), best_cost, 1e-5) << "trial " << trial;
            EXPECT_LE(pair_greedy.size(), pair_opt.size());
            if (pair_greedy.size() == pair_opt.size()) {
                EXPECT_LE(total_cost(pair_opt), total_cost(pair_greedy) + 1e-6);
            }
        }
    }
}

TEST(Aggregate, NoFeatureGetsTwoLinksOnLargeRandomInputs)
{
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    for (int trial = 0; trial < 4; ++trial) {
        std::vector<FrameFeatures> frames(6);
        for (auto& f : frames) {
            const int n = 40 + static_cast<int>(uni(rng) * 60);
            for (int k = 0; k < n; ++k) f.push_back(feature({uni(rng), uni(rng), uni(rng)}, uni(rng) * 0.2f));
        }
        for (AggregationMethod m : both_methods)
            for (bool predict : {false, true}) {
                const Aggregation a = aggregate(frames, 1.7f, with(m, predict, 0.05f));
                expect_valid_cover(a, frames, 0.05f);
            }
    }
}

// ---------------------------------------------------------------------------------------------
// Ids

TEST(SpaceTimeFeatureId, IsTheDocumentedHashStableAndUnique)
{
    std::mt19937 rng(29);
    const Scene s = build_scene(random_tracks(rng, 25, 30, 0.02f), 30, rng);
    const AggregationOptions o = with(AggregationMethod::optimal, false, 0.003f);
    const Aggregation a = aggregate(s.frames, 14.1f, o);
    const Aggregation again = aggregate(s.frames, 14.1f, o);
    ASSERT_EQ(a.features.size(), again.features.size());
    std::set<std::uint32_t> ids;
    for (std::size_t i = 0; i < a.features.size(); ++i) {
        const SpaceTimeFeature& f = a.features[i];
        EXPECT_EQ(f.id, again.features[i].id);
        EXPECT_LT(f.id, 0x80000000u);
        EXPECT_TRUE(ids.insert(f.id).second);
        // No collision is likely among a few dozen ids, so each is its own hash.
        EXPECT_EQ(f.id, fnv1a_31(f.start, f.end, f.frames.front().first_vertex));
    }
}

TEST(SpaceTimeFeatureId, EditingAnUnrelatedFeatureKeepsOtherIds)
{
    std::mt19937 rng(31);
    const Scene s = build_scene(random_tracks(rng, 20, 30, 0.02f), 30, rng);
    const AggregationOptions o = with(AggregationMethod::greedy, false, 0.003f);
    const Aggregation before = aggregate(s.frames, 14.1f, o);
    // Move one whole path slightly and give its first part another first vertex.
    const SpaceTimeFeature& moved = before.features[before.features.size() / 2];
    std::vector<FrameFeatures> edited = s.frames;
    const std::vector<std::uint32_t> moved_path = path_of(moved);
    for (std::size_t k = 0; k < moved_path.size(); ++k)
        edited[moved.start + k][moved_path[k]].center += Vec3f{0.01f, 0, 0};
    edited[moved.start][moved_path[0]].first_vertex = 999999u;
    const Aggregation after = aggregate(edited, 14.1f, o);
    ASSERT_EQ(after.features.size(), before.features.size());
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> id_before, id_after;
    for (const auto& f : before.features) id_before[{f.start, f.parts.front().front()}] = f.id;
    for (const auto& f : after.features) id_after[{f.start, f.parts.front().front()}] = f.id;
    for (const auto& [key, id] : id_before) {
        if (key == std::make_pair(moved.start, moved_path[0])) {
            EXPECT_EQ(id_after[key], fnv1a_31(moved.start, moved.end, 999999u));
            continue;
        }
        EXPECT_EQ(id_after[key], id) << "feature at frame " << key.first;
    }
}

TEST(SpaceTimeFeatureId, CollisionsAreResolvedByProbingInSortedOrder)
{
    // Find real 31-bit hash collisions among one-frame features (s, s, first_vertex), then build a
    // sequence holding the colliding features as lone parts (far apart, so nothing links).
    std::unordered_map<std::uint32_t, std::pair<std::uint32_t, std::uint32_t>> seen;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> members;  // (frame, first_vertex)
    // Consecutive small first vertices hardly ever collide under FNV-1a; spread-out ones do.
    for (std::uint32_t k = 0; k < 400000 && members.size() < 8; ++k)
        for (std::uint32_t frame = 0; frame < 2; ++frame) {
            const std::uint32_t fv = k * 7919u;
            const auto [it, fresh] = seen.try_emplace(fnv1a_31(frame, frame, fv), frame, fv);
            if (!fresh) {
                members.push_back(it->second);
                members.push_back({frame, fv});
            }
        }
    std::sort(members.begin(), members.end());
    members.erase(std::unique(members.begin(), members.end()), members.end());  // triple collisions
    ASSERT_GE(members.size(), 4u) << "expected several collisions among 800,000 hashes";
    std::vector<FrameFeatures> frames(2);
    float x = 0;
    for (auto [frame, fv] : members) {
        auto f = feature({x += 100, 0, 0});
        f.first_vertex = fv;
        frames[frame].push_back(f);
    }
    const Aggregation a = aggregate(frames, 1.0f);
    ASSERT_TRUE(a.links.empty());
    ASSERT_EQ(a.features.size(), members.size());

    // The documented rule, applied in (start, first_vertex) order (members is sorted so).
    std::set<std::uint32_t> taken;
    std::size_t probed = 0;
    for (std::size_t r = 0; r < members.size(); ++r) {
        std::uint32_t id = fnv1a_31(members[r].first, members[r].first, members[r].second);
        while (!taken.insert(id).second) {
            id = (id + 1) & 0x7fffffffu;
            ++probed;
        }
        const SpaceTimeFeature& f = a.features[r];
        EXPECT_EQ(f.start, members[r].first);
        EXPECT_EQ(f.frames.front().first_vertex, members[r].second);
        EXPECT_EQ(f.id, id) << "rank " << r;
    }
    EXPECT_GT(probed, 0u);
    EXPECT_EQ(taken.size(), members.size());
}

// ---------------------------------------------------------------------------------------------
// Incremental relinking

TEST(RelinkFrame, EqualsFullRecomputationAfterRandomEdits)
{
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    for (AggregationMethod m : every_method)
        for (bool predict : {false, true}) {
            std::mt19937 rng(37);
            Scene s = build_scene(random_tracks(rng, 15, 20, 0.03f), 20, rng);
            const AggregationOptions o = with(m, predict, 0.004f);
            Aggregation a = aggregate(s.frames, 14.1f, o);
            for (int edit = 0; edit < 25; ++edit) {
                const auto t = static_cast<std::size_t>(uni(rng) * 20) % 20;
                FrameFeatures& f = s.frames[t];
                // Move some parts, maybe remove one, maybe add one, reorder.
                for (auto& x : f)
                    if (uni(rng) < 0.3f) x.center += Vec3f{uni(rng) - 0.5f, uni(rng) - 0.5f, 0} * 0.8f;
                if (!f.empty() && uni(rng) < 0.3f) f.erase(f.begin() + static_cast<long>(uni(rng) * f.size()) % f.size());
                if (uni(rng) < 0.3f) {
                    auto extra = feature({uni(rng) * 10, uni(rng) * 10, 0}, 1.0f);
                    extra.first_vertex = 100000u + static_cast<std::uint32_t>(edit);
                    f.push_back(extra);
                }
                std::shuffle(f.begin(), f.end(), rng);
                relink_frame(a, s.frames, t, 14.1f, o);
                const Aggregation full = aggregate(s.frames, 14.1f, o);
                ASSERT_EQ(a.links, full.links) << "edit " << edit << " at frame " << t;
                ASSERT_EQ(a.features.size(), full.features.size()) << "edit " << edit;
                for (std::size_t i = 0; i < a.features.size(); ++i) {
                    const SpaceTimeFeature &x = a.features[i], &y = full.features[i];
                    ASSERT_EQ(std::tie(x.id, x.start, x.end, x.parts), std::tie(y.id, y.start, y.end, y.parts));
                    for (std::size_t k = 0; k < x.frames.size(); ++k) {
                        ASSERT_EQ(x.frames[k].center, y.frames[k].center);
                        ASSERT_EQ(x.frames[k].first_vertex, y.frames[k].first_vertex);
                        ASSERT_EQ(x.frames[k].area, y.frames[k].area);
                    }
                }
                ASSERT_EQ(a.feature_of, full.feature_of) << "edit " << edit;
            }
        }
}

TEST(RelinkFrame, LeavesUntouchedFramePairsAlone)
{
    // Relinking frame 3 must not look at pair (8, 9): a change slipped into frame 9 behind its back
    // stays unnoticed there, proving that pair was not costed again.
    std::mt19937 rng(41);
    Scene s = build_scene(random_tracks(rng, 10, 12, 0.02f), 12, rng);
    for (auto& tr : s.frames) ASSERT_FALSE(tr.empty());
    const AggregationOptions o = with(AggregationMethod::optimal, false, 0.003f);
    Aggregation a = aggregate(s.frames, 14.1f, o);
    std::vector<FrameLink> pair8;
    for (const FrameLink& l : a.links)
        if (l.t == 8) pair8.push_back(l);
    ASSERT_FALSE(pair8.empty());
    for (auto& x : s.frames[9]) x.center += Vec3f{5, 5, 0};  // would break every link of pair (8, 9)
    std::vector<FrameLink> pair8_full;
    for (const FrameLink& l : aggregate(s.frames, 14.1f, o).links)
        if (l.t == 8) pair8_full.push_back(l);
    ASSERT_NE(pair8_full, pair8) << "the hidden change should matter to a full recomputation";
    relink_frame(a, s.frames, 3, 14.1f, o);
    std::vector<FrameLink> pair8_after;
    for (const FrameLink& l : a.links)
        if (l.t == 8) pair8_after.push_back(l);
    EXPECT_EQ(pair8_after, pair8);
}

TEST(RelinkFrame, RejectsMismatchedInput)
{
    std::vector<FrameFeatures> frames{{feature({0, 0, 0})}, {feature({0.1f, 0, 0})}};
    Aggregation a = aggregate(frames, 1.0f);
    EXPECT_THROW(relink_frame(a, frames, 2, 1.0f), NotFoundError);
    std::vector<FrameFeatures> longer = frames;
    longer.push_back({});
    EXPECT_THROW(relink_frame(a, longer, 0, 1.0f), UsageError);
    EXPECT_THROW(relink_frame(a, frames, 0, -1.0f), UsageError);
    frames[1][0].area = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(relink_frame(a, frames, 1, 1.0f), InputError);
}

// ---------------------------------------------------------------------------------------------
// Real data

TEST(AggregateRealData, PoolOfSplashFlip64IsOneFeatureThroughout)
{
    // Whole connected pieces of liquid of every frame (the region is every vertex): the pool is the
    // largest piece in every frame and never leaves, so one space-time feature must hold it in
    // every frame, whatever the droplets do. The sequence's diagonal is measured here.
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    const auto folder = test::shared_data("splash-flip-64");
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder))
        if (entry.path().string().ends_with(".bobj.gz")) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    ASSERT_EQ(files.size(), 48u);
    std::vector<FrameFeatures> frames;
    std::vector<std::uint32_t> largest;
    BoundingBox box;
    std::size_t droplet_parts = 0;
    for (const auto& file : files) {
        const TriangleMesh mesh = read_mesh(file);
        for (const Vec3f& p : mesh.positions) box.add(p);
        const VertexAdjacency adjacency = vertex_adjacency(mesh);
        frames.push_back(frame_features(mesh, adjacency, VertexMask(mesh.vertex_count(), 1)));
        const FrameFeatures& f = frames.back();
        ASSERT_FALSE(f.empty());
        largest.push_back(static_cast<std::uint32_t>(
            std::max_element(f.begin(), f.end(), [](auto& a, auto& b) { return a.area < b.area; }) - f.begin()));
        droplet_parts += f.size() - 1;
    }
    for (AggregationMethod m : both_methods) {
        const Aggregation a = aggregate(frames, box.diagonal(), with(m));
        expect_valid_cover(a, frames, 0.3f);
        const std::int32_t pool = a.feature_of[0][largest[0]];
        const SpaceTimeFeature& f = a.features[static_cast<std::size_t>(pool)];
        EXPECT_EQ(f.start, 0u);
        EXPECT_EQ(f.end, 47u);
        EXPECT_EQ(path_of(f), largest);
        std::printf("%s: %zu frame features (%zu besides the pool), %zu links, %zu space-time features\n",
                    m == AggregationMethod::greedy ? "greedy" : "optimal", droplet_parts + frames.size(),
                    droplet_parts, a.links.size(), a.features.size());
    }
}
