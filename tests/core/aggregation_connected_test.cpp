// AggregationMethod::connected (aggregation.h): space-time features that are connected sets of
// frame features, so that a region splitting into parts and merging again stays one feature. On
// synthetic sequences whose true families of parts are known: an exact split and merge answer,
// union statistics, and link precision and recall of every method on random scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "stsculpt/error.h"
#include "stsculpt/features/aggregation.h"

using namespace stsculpt;

namespace {

FrameFeatureStats part(Vec3f center, float area, std::uint32_t first_vertex)
{
    FrameFeatureStats f;
    f.center = center;
    f.area = area;
    f.vertex_count = 10;
    f.first_vertex = first_vertex;
    return f;
}

AggregationOptions using_method(AggregationMethod method, float epsilon = AggregationOptions{}.epsilon)
{
    AggregationOptions o;
    o.method = method;
    o.epsilon = epsilon;
    return o;
}

constexpr AggregationMethod every_method[] = {AggregationMethod::greedy, AggregationMethod::optimal, AggregationMethod::connected};

/// A family: one piece of liquid that may be split into two parts over some frames (each half the
/// area, `offset` either side of its path across the motion), and the frame features it is made of.
struct Family {
    std::uint32_t start = 0, end = 0;
    Vec3f origin, velocity;
    float area = 1;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> split_frames;  ///< inclusive intervals
    float offset = 0.15f;
    bool split_at(std::uint32_t t) const
    {
        return std::any_of(split_frames.begin(), split_frames.end(), [&](auto s) { return t >= s.first && t <= s.second; });
    }
};

/// Frames from families (parts shuffled within each frame), the true family of each frame feature
/// and the true links: between consecutive frames of a family, every part to every part it comes
/// from (whole -> both halves, halves -> their own halves, both halves -> whole).
struct FamilyScene {
    std::vector<FrameFeatures> frames;
    std::vector<std::vector<std::int32_t>> family;  // [t][component]
    std::vector<std::vector<std::int32_t>> side;  // [t][component]: 0 whole, -1 / +1 a half
    std::set<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> true_links;
};

FamilyScene build(const std::vector<Family>& families, std::uint32_t frame_count, std::mt19937& rng)
{
    FamilyScene s;
    s.frames.resize(frame_count);
    s.family.resize(frame_count);
    s.side.resize(frame_count);
    for (std::uint32_t t = 0; t < frame_count; ++t) {
        std::vector<std::pair<int, int>> members;  // (family, side)
        for (std::size_t i = 0; i < families.size(); ++i) {
            if (t < families[i].start || t > families[i].end) continue;
            if (families[i].split_at(t)) {
                members.push_back({int(i), -1});
                members.push_back({int(i), +1});
            } else {
                members.push_back({int(i), 0});
            }
        }
        std::shuffle(members.begin(), members.end(), rng);
        for (std::size_t c = 0; c < members.size(); ++c) {
            const Family& f = families[std::size_t(members[c].first)];
            const Vec3f on_path = f.origin + f.velocity * float(t - f.start);
            const Vec3f across = normalized(Vec3f{-f.velocity.y, f.velocity.x, 0});
            const int sd = members[c].second;
            s.frames[t].push_back(part(on_path + across * (f.offset * float(sd)), sd == 0 ? f.area : f.area / 2,
                                       std::uint32_t(c * 101 + 7)));
            s.family[t].push_back(members[c].first);
            s.side[t].push_back(sd);
        }
    }
    for (std::uint32_t t = 0; t + 1 < frame_count; ++t)
        for (std::uint32_t i = 0; i < s.frames[t].size(); ++i)
            for (std::uint32_t j = 0; j < s.frames[t + 1].size(); ++j) {
                if (s.family[t][i] != s.family[t + 1][j]) continue;
                const int a = s.side[t][i], b = s.side[t + 1][j];
                if (a == 0 || b == 0 || a == b) s.true_links.insert({t, i, j});
            }
    return s;
}

struct Score {
    double precision = 1, recall = 1;
};

Score link_score(const Aggregation& a, const FamilyScene& s)
{
    std::size_t correct = 0;
    for (const FrameLink& l : a.links) correct += s.true_links.count({l.t, l.from, l.to});
    return {a.links.empty() ? 1.0 : double(correct) / double(a.links.size()),
            s.true_links.empty() ? 1.0 : double(correct) / double(s.true_links.size())};
}

/// Families whose frame features all lie in one feature, over families.
double whole_families(const Aggregation& a, const FamilyScene& s, std::size_t family_count)
{
    std::map<int, std::set<std::int32_t>> features_of;
    for (std::size_t t = 0; t < s.frames.size(); ++t)
        for (std::size_t c = 0; c < s.frames[t].size(); ++c) features_of[s.family[t][c]].insert(a.feature_of[t][c]);
    std::size_t whole = 0;
    for (const auto& [family, features] : features_of) whole += features.size() == 1;
    return double(whole) / double(family_count);
}

std::vector<Family> random_families(std::mt19937& rng, std::size_t count, std::uint32_t frame_count, bool splits)
{
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    std::vector<Family> result(count);
    for (Family& f : result) {
        const auto length = std::uint32_t(10 + uni(rng) * float(frame_count - 10));
        f.start = std::min(std::uint32_t(uni(rng) * float(frame_count - length + 1)), frame_count - length);
        f.end = f.start + length - 1;
        f.origin = {uni(rng) * 10, uni(rng) * 10, uni(rng)};
        f.velocity = {(uni(rng) - 0.5f) * 0.2f, (uni(rng) - 0.5f) * 0.2f, 0};
        if (norm(f.velocity) < 0.02f) f.velocity = {0.02f, 0, 0};
        f.area = 0.5f + 1.5f * uni(rng);
        if (!splits) continue;
        // Split and merge again, one to three times, each time for 2 to 4 frames.
        std::uint32_t t = f.start + 2;
        const int times = 1 + int(uni(rng) * 3);
        for (int k = 0; k < times && t + 3 < f.end; ++k) {
            const std::uint32_t len = 2 + std::uint32_t(uni(rng) * 3);
            f.split_frames.push_back({t, std::min(t + len - 1, f.end - 1)});
            t += len + 2;
        }
    }
    return result;
}

} // namespace

TEST(ConnectedAggregation, ASplitAndMergeTwiceIsOneFeatureThePathCoversAreNot)
{
    // l = 10. A travels along x over frames 0..11 (0.1 per frame, area 1) and is two halves
    // 0.3 apart across its path over frames 3-5 and again 8-9; B is a whole track far away.
    // Path links (cost about 6e-5 between a frame's part and its own continuation, about 4.4e-4
    // from the whole to a half) are within epsilon; the second half of each split can only be a
    // split link (it arrives where the path cover leaves nothing) and its end a merge link.
    Family a{0, 11, {0, 0, 0}, {0.1f, 0, 0}, 1.0f, {{3, 5}, {8, 9}}};
    Family b{0, 11, {5, 5, 0}, {0.1f, 0, 0}, 1.0f, {}};
    std::mt19937 rng(5);
    const FamilyScene s = build({a, b}, 12, rng);

    const Aggregation c = aggregate(s.frames, 10.0f, using_method(AggregationMethod::connected));
    ASSERT_EQ(c.features.size(), 2u);
    const std::int32_t fa = c.feature_of[0][std::size_t(std::find(s.family[0].begin(), s.family[0].end(), 0) - s.family[0].begin())];
    const SpaceTimeFeature& wake = c.features[std::size_t(fa)];
    EXPECT_EQ(wake.start, 0u);
    EXPECT_EQ(wake.end, 11u);
    const std::size_t expected_parts[12] = {1, 1, 1, 2, 2, 2, 1, 1, 2, 2, 1, 1};
    for (std::uint32_t t = 0; t < 12; ++t) {
        ASSERT_EQ(wake.parts[t].size(), expected_parts[t]) << "frame " << t;
        EXPECT_TRUE(std::is_sorted(wake.parts[t].begin(), wake.parts[t].end()));
        for (std::uint32_t k : wake.parts[t]) EXPECT_EQ(s.family[t][k], 0) << "frame " << t;
        // The union of the two halves: area 1, centred on A's path.
        EXPECT_NEAR(wake.frames[t].area, 1.0f, 1e-6f);
        EXPECT_NEAR(wake.frames[t].center.x, 0.1f * float(t), 1e-5f);
        EXPECT_NEAR(wake.frames[t].center.y, 0.0f, 1e-5f);
        EXPECT_EQ(wake.frames[t].vertex_count, 10u * expected_parts[t]);
    }
    EXPECT_EQ(wake.max_parts(), 2u);
    std::map<LinkKind, int> kinds;
    for (const FrameLink& l : c.links) {
        ++kinds[l.kind];
        EXPECT_TRUE(s.true_links.count({l.t, l.from, l.to})) << "false link at frame " << l.t;
        if (l.kind == LinkKind::split) {
            EXPECT_TRUE(l.t == 2 || l.t == 7) << "split at " << l.t;
        }
        if (l.kind == LinkKind::merge) {
            EXPECT_TRUE(l.t == 5 || l.t == 9) << "merge at " << l.t;
        }
        EXPECT_LE(l.cost, l.kind == LinkKind::path ? AggregationOptions{}.epsilon : AggregationOptions{}.split_epsilon);
    }
    EXPECT_EQ(kinds[LinkKind::split], 2);
    EXPECT_EQ(kinds[LinkKind::merge], 2);

    // The path covers: a path holds one half of each split at most, so the other halves (3
    // frames, then 2) end up in features that hold nothing else at their split frames: A's 17
    // frame features make three paths (which half a path follows is a tie), B one.
    for (AggregationMethod m : {AggregationMethod::greedy, AggregationMethod::optimal}) {
        const Aggregation p = aggregate(s.frames, 10.0f, using_method(m));
        EXPECT_EQ(p.features.size(), 4u) << to_string(m);
        std::set<std::int32_t> of_a;
        std::size_t a_frames = 0;
        for (std::uint32_t t = 0; t < 12; ++t)
            for (std::size_t k = 0; k < s.frames[t].size(); ++k)
                if (s.family[t][k] == 0) {
                    of_a.insert(p.feature_of[t][k]);
                    ++a_frames;
                }
        EXPECT_EQ(a_frames, 17u);
        EXPECT_EQ(of_a.size(), 3u) << to_string(m);
        for (const SpaceTimeFeature& f : p.features) EXPECT_EQ(f.max_parts(), 1u);
        for (const FrameLink& l : p.links) EXPECT_EQ(l.kind, LinkKind::path);
    }
}

TEST(ConnectedAggregation, ANeighbourBeyondTheSplitCutStaysApart)
{
    // l = 10. P moves along x over frames 0-9; Q beside it, 0.6 away across the motion, ends at
    // frame 4. Q's end is 0.61 from P at frame 5: w_d (d / l)^2 = 0.0022, within epsilon (0.003)
    // but not split_epsilon (0.001), and P's own continuation is cheaper, so no method joins them.
    // Widening split_epsilon past that cost merges Q into P: the cut is what keeps them apart.
    std::vector<FrameFeatures> frames(10);
    for (std::uint32_t t = 0; t < 10; ++t) {
        frames[t].push_back(part({0.1f * float(t), 0, 0}, 1, 1));
        if (t <= 4) frames[t].push_back(part({0.1f * float(t), 0.6f, 0}, 1, 2));
    }
    for (AggregationMethod m : every_method) {
        const Aggregation a = aggregate(frames, 10.0f, using_method(m));
        ASSERT_EQ(a.features.size(), 2u) << to_string(m);
        EXPECT_EQ(std::make_pair(a.features[0].start, a.features[0].end), std::make_pair(0u, 9u)) << to_string(m);
        EXPECT_EQ(std::make_pair(a.features[1].start, a.features[1].end), std::make_pair(0u, 4u)) << to_string(m);
        for (const FrameLink& l : a.links) EXPECT_EQ(l.kind, LinkKind::path) << to_string(m);
    }
    AggregationOptions wide = using_method(AggregationMethod::connected);
    wide.split_epsilon = 0.003f;
    const Aggregation merged = aggregate(frames, 10.0f, wide);
    ASSERT_EQ(merged.features.size(), 1u);
    EXPECT_EQ(merged.features[0].max_parts(), 2u);
    ASSERT_EQ(std::count_if(merged.links.begin(), merged.links.end(), [](const FrameLink& l) { return l.kind == LinkKind::merge; }), 1);
}

TEST(ConnectedAggregation, RandomSplittingFamiliesPrecisionAndRecallOfEveryMethod)
{
    // 5 random scenes of 30 families over 40 frames on a 10 x 10 plane (l = 14.1), each splitting
    // into two halves 0.3 apart one to three times. True links join each part to the parts it comes
    // from (both halves at a split and a merge). connected must find >= 95% of them with >= 95% of
    // its links true, and keep >= 90% of the families whole (one feature); a path cover can hold at
    // most one of the two links of a split, so its recall is bounded below 1 and it keeps no
    // splitting family whole. On scenes without splits, every method keeps >= 95% precision and
    // recall (connected adds links only where a track starts or ends within split_epsilon of
    // another: a false merge of two nearby tracks).
    std::mt19937 rng(23);
    std::map<AggregationMethod, Score> worst_split, worst_plain;
    std::map<AggregationMethod, double> worst_whole;
    for (AggregationMethod m : every_method) {
        worst_split[m] = worst_plain[m] = {};
        worst_whole[m] = 1;
    }
    for (int trial = 0; trial < 5; ++trial) {
        const FamilyScene split = build(random_families(rng, 30, 40, true), 40, rng);
        const FamilyScene plain = build(random_families(rng, 30, 40, false), 40, rng);
        for (AggregationMethod m : every_method) {
            const Aggregation a = aggregate(split.frames, 14.1f, using_method(m));
            const Aggregation b = aggregate(plain.frames, 14.1f, using_method(m));
            const Score ss = link_score(a, split), sp = link_score(b, plain);
            const double whole = whole_families(a, split, 30);
            std::printf("trial %d %-9s: splitting families precision %.4f recall %.4f, %.0f%% whole | plain tracks "
                        "precision %.4f recall %.4f\n",
                        trial, to_string(m), ss.precision, ss.recall, 100 * whole, sp.precision, sp.recall);
            worst_split[m] = {std::min(worst_split[m].precision, ss.precision), std::min(worst_split[m].recall, ss.recall)};
            worst_plain[m] = {std::min(worst_plain[m].precision, sp.precision), std::min(worst_plain[m].recall, sp.recall)};
            worst_whole[m] = std::min(worst_whole[m], whole);
        }
    }
    for (AggregationMethod m : every_method) {
        std::printf("worst of 5, %s: splitting precision %.4f recall %.4f whole %.2f | plain precision %.4f recall %.4f\n",
                    to_string(m), worst_split[m].precision, worst_split[m].recall, worst_whole[m], worst_plain[m].precision,
                    worst_plain[m].recall);
        EXPECT_GE(worst_plain[m].precision, 0.95) << to_string(m);
        EXPECT_GE(worst_plain[m].recall, 0.95) << to_string(m);
        EXPECT_GE(worst_split[m].precision, 0.95) << to_string(m);
    }
    EXPECT_GE(worst_split[AggregationMethod::connected].recall, 0.95);
    EXPECT_GE(worst_whole[AggregationMethod::connected], 0.9);
    for (AggregationMethod m : {AggregationMethod::greedy, AggregationMethod::optimal}) {
        EXPECT_LT(worst_split[m].recall, 0.95) << to_string(m);
        EXPECT_LT(worst_whole[m], 0.5) << to_string(m);
    }
}

TEST(UnionStats, SumsAndWeightsByArea)
{
    FrameFeatureStats a = part({0, 0, 0}, 1, 40), b = part({3, 0, 0}, 2, 12);
    a.vertex_count = 10;
    b.vertex_count = 30;
    a.mean_curvature = 1;
    b.mean_curvature = 3;
    a.wall_vertex_count = 2;
    a.closed = b.closed = true;
    a.volume = 0.5f;
    b.volume = 0.25f;
    const FrameFeatureStats both[] = {a, b};
    const FrameFeatureStats u = union_stats(both);
    EXPECT_EQ(u.vertex_count, 40u);
    EXPECT_EQ(u.wall_vertex_count, 2u);
    EXPECT_EQ(u.first_vertex, 12u);
    EXPECT_FLOAT_EQ(u.area, 3);
    EXPECT_FLOAT_EQ(u.center.x, 2);  // (0 x 1 + 3 x 2) / 3
    EXPECT_TRUE(u.closed);
    EXPECT_FLOAT_EQ(u.volume, 0.75f);
    EXPECT_FLOAT_EQ(u.mean_curvature, 2.5f);  // (1 x 10 + 3 x 30) / 40
    // One open part: open, no volume.
    const FrameFeatureStats mixed[] = {a, part({3, 0, 0}, 2, 12)};
    EXPECT_FALSE(union_stats(mixed).closed);
    EXPECT_EQ(union_stats(mixed).volume, 0.0f);
    // One part gives itself; none is refused.
    EXPECT_EQ(union_stats(std::span(both, 1)), a);
    EXPECT_THROW(union_stats(std::span<const FrameFeatureStats>{}), UsageError);
}

TEST(ConnectedAggregation, BadSplitEpsilonIsRefused)
{
    const std::vector<FrameFeatures> frames{{part({0, 0, 0}, 1, 0)}, {part({0, 0, 0}, 1, 0)}};
    for (float bad : {0.0f, -1.0f, NAN, INFINITY}) {
        AggregationOptions o = using_method(AggregationMethod::connected);
        o.split_epsilon = bad;
        EXPECT_THROW(aggregate(frames, 1.0f, o), UsageError) << bad;
    }
    EXPECT_STREQ(to_string(AggregationMethod::connected), "connected");
    EXPECT_EQ(AggregationOptions{}.method, AggregationMethod::connected) << "the documented default";
}
