// Transfer onto other animations (paper sections 5.2 and 6): the crown of splash-flip-64 pasted on
// a generated flat plane, measured against the source frame transformed about its base; contact
// sheets of the edited frames go to tests/artifacts/transfer/ to be looked at.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <vector>

#include "hausdorff.h"
#include "height_field.h"
#include "mesh_checks.h"
#include "point_grid.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/images/stamp_images.h"
#include "stsculpt/procedural/procedural.h"
#include "stsculpt/render/preview.h"
#include "stsculpt/representation/copy.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

std::filesystem::path artifact(const std::string& name)
{
    const std::filesystem::path dir = std::filesystem::path(STSCULPT_SOURCE_DIR) / "tests" / "artifacts" / "transfer";
    std::filesystem::create_directories(dir);
    return dir / name;
}

double percentile(std::vector<float> values, double q)
{
    if (values.empty()) return 0;
    const std::size_t k = std::min(values.size() - 1, std::size_t(q * double(values.size())));
    std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
    return values[k];
}

double median(std::vector<float> values) { return percentile(std::move(values), 0.5); }

/// The undisturbed level of a frame: the median height of its vertices facing straight up.
float flat_level(const TriangleMesh& m)
{
    std::vector<Vec3f> normals(m.vertex_count());
    for (const Triangle& tr : m.triangles) {
        const Vec3f n = cross(m.positions[tr[1]] - m.positions[tr[0]], m.positions[tr[2]] - m.positions[tr[0]]);
        for (std::uint32_t v : tr) normals[v] += n;
    }
    std::vector<float> z;
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
        if (normalized(normals[v]).z > 0.999f) z.push_back(m.positions[v].z);
    return float(median(std::move(z)));
}

/// Whether a vertex's component label is one of a feature's parts on that frame.
bool in_parts(std::int32_t label, const std::vector<std::uint32_t>& parts)
{
    return label >= 0 && std::find(parts.begin(), parts.end(), std::uint32_t(label)) != parts.end();
}

class CrownTransfer : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        if (!test::shared_data_present("splash-flip-64")) return;
        setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
        store_ = new FrameStore(list_sequence(test::shared_data("splash-flip-64").string()));
        detector_ = new FeatureDetector(*store_);
        detector_->detect({});
        // The crown: the feature of the highest vertex of frame 10 (detection_real_test).
        const TriangleMesh& frame = *store_->frame(10)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        crown_ = detector_->features()[*detector_->pick_vertex(10, top).feature].id;
        PlaneOptions o;
        o.size = 2.0f;
        o.resolution = 201;  // 1 cm spacing, about the source's
        o.frames = int(store_->frame_count());
        plane_ = new FrameStore("plane", generate_plane(o));
    }
    static void TearDownTestSuite()
    {
        delete plane_;
        delete detector_;
        delete store_;
        clips_.clear();
    }
    void SetUp() override { STSCULPT_NEEDS_SHARED_DATA("splash-flip-64"); }

    static const SpaceTimeFeature& crown() { return detector_->features()[*detector_->find_feature(crown_)]; }

    static std::shared_ptr<const Clip> clip(RepresentationMode mode)
    {
        auto& c = clips_[mode];
        if (!c) {
            auto cpu = cpu_rasterizer();
            c = std::make_shared<const Clip>(copy_features(*detector_, *store_, std::vector<std::uint32_t>{crown_}, *cpu, {.mode = mode}));
        }
        return c;
    }

    /// The pool's height in a frame, measured on the frame itself: the median height of the
    /// vertices facing straight up (the flat pool covers most of the tank).
    static float pool_level(std::size_t t) { return flat_level(*store_->frame(t)->mesh); }

    struct Metrics {
        std::vector<float> missing, spurious;  ///< per frame, % of the pasted L(F)
    };

    /// Pastes the clip on the plane at `position` (a point of the plane), turned by `rotation` and
    /// scaled by `scale` about its base, and measures the frames where the feature is the drop and
    /// its crown against the truth: the source frame transformed about the base point (x, y) at
    /// the pool's level (z), measured on that frame (the drop's volume raises the pool by about a
    /// centimetre over the crown's frames; a paste sits on the target's surface, not on the
    /// source's level of an earlier frame). After frame 13 the crown has collapsed and the
    /// space-time feature follows ripples of a few vertices (L(F) below a quarter of the crown's) on a
    /// pool the jet has made wavy, where "the source at pool level" is no truth any more:
    /// those frames are left out.
    static Metrics measure(const std::shared_ptr<const Clip>& c, Vec3f position, Quat rotation, float scale, const std::string& sheet)
    {
        const SpaceTimeFeature& f = crown();
        // L(F) per frame: the diagonal of the box of the feature's own vertices in the source
        // (not of what the copy took around them).
        std::vector<float> own_length(f.end - f.start + 1, 0.0f);
        for (std::uint32_t t = f.start; t <= f.end; ++t) {
            const auto labels = detector_->components(t);
            const TriangleMesh& m = *store_->frame(t)->mesh;
            BoundingBox box;
            for (std::size_t v = 0; v < m.vertex_count(); ++v)
                if (in_parts(labels[v], f.parts[t - f.start])) box.add(m.positions[v]);
            own_length[t - f.start] = box.empty() ? 0.0f : box.diagonal();
        }
        const float largest = *std::max_element(own_length.begin(), own_length.end());

        EditModel model(*plane_);
        PasteParameters p;
        p.position = position;
        p.rotation = rotation;
        p.scale = {scale, scale, scale};
        p.start_frame = float(c->start());
        model.add(PasteEdit{{c, "crown.stsclip", 0}, p});

        Metrics m;
        std::vector<StampImage> pictures;
        auto raster = cpu_rasterizer();
        for (std::uint32_t t = f.start; t <= f.end; ++t) {
            const std::size_t k = t - f.start;
            if (own_length[k] < 0.25f * largest) continue;
            const float length = scale * own_length[k];
            const Vec3f pivot{c->base.x, c->base.y, pool_level(t)};
            Placement truth;
            truth.pivot = pivot;
            truth.rotation = rotation;
            truth.scale = {scale, scale, scale};
            truth.translation = position - pivot;
            const TriangleMesh& out = *model.frame(t);
            // The source frame, transformed as the paste places it.
            TriangleMesh source = *store_->frame(t)->mesh;
            for (Vec3f& q : source.positions) q = truth.apply(q);
            const auto labels = detector_->components(t);
            const test::TriangleDistance to_output(out), to_source(source);
            std::vector<float> missing, spurious;
            for (std::size_t v = 0; v < source.vertex_count(); ++v)
                if (in_parts(labels[v], f.parts[k])) missing.push_back(to_output.distance_to(source.positions[v]) / length);
            for (const Vec3f& q : out.positions)
                if (std::fabs(q.z) > 1e-3f * length) spurious.push_back(to_source.distance_to(q) / length);
            m.missing.push_back(100 * float(percentile(missing, 0.95)));
            m.spurious.push_back(100 * float(percentile(spurious, 0.95)));
            // One camera for the whole sheet: the crown's neighbourhood on the plane.
            BoundingBox view;
            view.add(position - Vec3f{0.3f, 0.3f, 0.05f} * scale);
            view.add(position + Vec3f{0.3f, 0.3f, 0.15f} * scale);
            pictures.push_back(render_preview(out, framing_camera(view, 30, -30), 240, 180, *raster));
        }
        if (!pictures.empty()) write_png(artifact(sheet), contact_sheet(pictures, 4));
        return m;
    }

    static inline FrameStore* store_ = nullptr;
    static inline FeatureDetector* detector_ = nullptr;
    static inline FrameStore* plane_ = nullptr;
    static inline std::uint32_t crown_ = 0;
    static inline std::map<RepresentationMode, std::shared_ptr<const Clip>> clips_;
};

} // namespace

TEST_F(CrownTransfer, OnAPlaneNothingMissingNothingSpuriousWithinOnePercent)
{
    // The default representation, at scale 1 and at scale 1.5 turned 40 degrees about z; the
    // positions are points of the plane (z = 0), away from its edges.
    const float a = 20 * 3.14159265f / 180;
    struct Case {
        const char* name;
        Vec3f position;
        Quat rotation;
        float scale;
    };
    for (const Case& k : {Case{"scale 1", {0.2f, -0.1f, 0}, {}, 1.0f}, Case{"scale 1.5, 40 degrees", {-0.3f, 0.25f, 0}, {std::cos(a), 0, 0, std::sin(a)}, 1.5f}}) {
        SCOPED_TRACE(k.name);
        const Metrics m = measure(clip(RepresentationMode::automatic), k.position, k.rotation, k.scale,
                                  std::string("crown_on_plane_") + (k.scale == 1.0f ? "scale1" : "scale1.5") + ".png");
        std::printf("%s: %zu frames, missing median %.3f%% (worst %.3f%%), spurious median %.3f%% (worst %.3f%%) of L(F)\n", k.name,
                    m.missing.size(), median(m.missing), *std::max_element(m.missing.begin(), m.missing.end()), median(m.spurious),
                    *std::max_element(m.spurious.begin(), m.spurious.end()));
        ASSERT_GE(m.missing.size(), 12u);
        EXPECT_LE(median(m.missing), 1.0);
        EXPECT_LE(median(m.spurious), 1.0);
    }
}

TEST_F(CrownTransfer, EachRepresentationModeMeasured)
{
    // The same paste (scale 1) per representation mode: the paper's stamps flatten the crown
    // (its walls fold over the pool), the relative mesh keeps it; auto keeps stamps only where
    // they do as well.
    std::map<RepresentationMode, Metrics> by_mode;
    for (RepresentationMode mode : {RepresentationMode::stamps, RepresentationMode::relative, RepresentationMode::automatic}) {
        by_mode[mode] = measure(clip(mode), {0.2f, -0.1f, 0}, {}, 1.0f, std::string("crown_on_plane_") + to_string(mode) + ".png");
        const Metrics& m = by_mode[mode];
        std::printf("%s: missing median %.3f%% p90 %.3f%%, spurious median %.3f%% p90 %.3f%% of L(F)\n", to_string(mode), median(m.missing),
                    percentile(m.missing, 0.9), median(m.spurious), percentile(m.spurious, 0.9));
    }
    const Metrics& stamps = by_mode[RepresentationMode::stamps];
    const Metrics& relative = by_mode[RepresentationMode::relative];
    EXPECT_LE(median(relative.missing), 1.0);
    EXPECT_LE(median(relative.spurious), 1.0);
    EXPECT_LT(percentile(relative.missing, 0.9), percentile(stamps.missing, 0.9)) << "the stamps lose the crown's walls";
}

TEST_F(CrownTransfer, SlowedDownItChangesEveryFrameAsTheSourceDoesAtHalfTheRate)
{
    // Time scale 0.5 on the plane: each clip frame lasts two target frames. The change between
    // consecutive target frames (the mean distance from the raised vertices of one to the surface
    // of the other, both ways) must be about half the source's change between the two clip frames
    // they lie between, on both target frames: no frame held and then a jump.
    const std::shared_ptr<const Clip> c = clip(RepresentationMode::automatic);
    const SpaceTimeFeature& f = crown();
    auto pasted = [&](float time_scale) {
        auto model = std::make_unique<EditModel>(*plane_);
        PasteParameters p;
        p.position = {0.2f, -0.1f, 0};
        p.start_frame = 0;
        p.time_scale = time_scale;
        model->add(PasteEdit{{c, "crown.stsclip", 0}, p});
        return model;
    };
    auto change = [](const TriangleMesh& a, const TriangleMesh& b) {
        const test::TriangleDistance to_a(a), to_b(b);
        double sum = 0;
        std::size_t n = 0;
        for (const auto& [from, to] : {std::pair{&a, &to_b}, std::pair{&b, &to_a}})
            for (const Vec3f& q : from->positions)
                if (q.z > 1e-3f) sum += to->distance_to(q), ++n;
        return n ? sum / double(n) : 0.0;
    };
    const auto normal = pasted(1.0f), slow = pasted(0.5f);
    // The crown's open frames, where the clip's relative meshes are in-betweened.
    std::size_t checked = 0;
    for (std::uint32_t k = 6; k + 1 <= 13 && k + 1 <= f.end - f.start; ++k) {
        const double source = change(*normal->frame(k), *normal->frame(k + 1));
        const double first = change(*slow->frame(2 * k), *slow->frame(2 * k + 1));
        const double second = change(*slow->frame(2 * k + 1), *slow->frame(2 * k + 2));
        std::printf("clip frames %u-%u: source change %.5f, slowed %.5f then %.5f (%.2f and %.2f of it)\n", k, k + 1, source, first, second,
                    first / source, second / source);
        // Neither target frame holds (at least a fifth of the source's step), and neither jumps
        // past the step by half again (an in-between moves each vertex toward the closest point
        // of the next frame; where the crown's wall folds that is not quite the path it takes).
        EXPECT_GT(first, 0.2 * source) << "clip frame " << k;
        EXPECT_GT(second, 0.2 * source) << "clip frame " << k;
        EXPECT_LT(first, 1.6 * source) << "clip frame " << k;
        EXPECT_LT(second, 1.6 * source) << "clip frame " << k;
        ++checked;
    }
    EXPECT_GE(checked, 6u);
}

namespace {

float median_edge(const TriangleMesh& m)
{
    std::vector<float> lengths;
    for (const Triangle& t : m.triangles)
        for (int c = 0; c < 3; ++c) lengths.push_back(distance(m.positions[t[c]], m.positions[t[(c + 1) % 3]]));
    return float(median(std::move(lengths)));
}

} // namespace

TEST(WakeTransfer, ThreeWakesOnTheOceanKeepTheSurfaceWholeAndAddTheirHeight)
{
    // Paper Figure 8: the wake of wake-diag-flip (the features of its bow wave at frames 10, 24
    // and 40, grouped into one clip: one feature with the default connected aggregation, three
    // with a path cover) pasted three times on ocean-tessendorf at scales 6, 8 and 10 and three
    // headings.
    STSCULPT_NEEDS_SHARED_DATA("wake-diag-flip");
    STSCULPT_NEEDS_SHARED_DATA("ocean-tessendorf");
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    FrameStore wake(list_sequence(test::shared_data("wake-diag-flip").string()));
    FeatureDetector detector(wake);
    detector.detect({});
    std::vector<std::uint32_t> ids;
    for (std::size_t t : {10, 24, 40}) {
        // The bow wave: the highest vertex of the frame.
        const TriangleMesh& m = *wake.frame(t)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
            if (m.positions[v].z > m.positions[top].z) top = v;
        const PickResult pick = detector.pick_vertex(t, top);
        ASSERT_TRUE(pick.feature.has_value()) << "frame " << t;
        const std::uint32_t id = detector.features()[*pick.feature].id;
        if (std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    }
    auto cpu = cpu_rasterizer();
    const auto clip = std::make_shared<const Clip>(copy_features(detector, wake, ids, *cpu));
    FrameStore ocean(list_sequence(test::shared_data("ocean-tessendorf").string()));
    ASSERT_EQ(ocean.frame_count(), wake.frame_count());

    // Each wake's base on the sea surface at the first frame it shows (where a click would put it).
    struct Paste {
        float x, y, heading_degrees, scale;
    };
    const Paste pastes[] = {{-6, -6, 0, 6}, {6.5f, -7, 90, 8}, {1, 4, 200, 10}};
    EditModel model(ocean);
    std::vector<Placement> truth;
    const test::HeightField first_sea(*ocean.frame(clip->start())->mesh, 0.5f);
    for (const Paste& p : pastes) {
        const std::vector<float> sea = first_sea.heights(p.x, p.y);
        ASSERT_EQ(sea.size(), 1u);
        const float a = 0.5f * p.heading_degrees * 3.14159265f / 180;
        PasteParameters params;
        params.position = {p.x, p.y, sea[0]};
        params.rotation = {std::cos(a), 0, 0, std::sin(a)};
        params.scale = {p.scale, p.scale, p.scale};
        params.start_frame = float(clip->start());
        model.add(PasteEdit{{clip, "wake.stsclip", 0}, params});
        Placement placement;
        placement.pivot = clip->base;
        placement.rotation = params.rotation;
        placement.scale = params.scale;
        placement.translation = params.position - clip->base;
        truth.push_back(placement);
    }

    const float ocean_edge = median_edge(*ocean.frame(0)->mesh), source_edge = median_edge(*wake.frame(20)->mesh);
    // The band between the region and "well outside" it, in source edges: the bow wave's flanks
    // fall to the calm surface over about 8 edges beyond the crest the detector marks, and the
    // paste carries them (the error is printed for narrower bands too).
    const std::array<int, 4> bands = {1, 2, 4, 8};
    struct Sample {
        float added, expected, to_region, to_rest;
    };
    std::vector<Sample> samples;
    std::size_t new_loops = 0, frames = 0;
    float longest_ratio = 0;
    std::vector<StampImage> pictures;
    for (std::uint32_t t = clip->start(); t <= clip->end(); ++t) {
        const TriangleMesh& sea = *ocean.frame(t)->mesh;
        const TriangleMesh& out = *model.frame(t);
        ++frames;
        const std::size_t added_loops = test::check_mesh(out).boundary_loops - test::check_mesh(sea).boundary_loops;
        new_loops += added_loops;
        if (added_loops) std::printf("  frame %u: %zu new boundary loops\n", t, added_loops);
        const test::HeightField sea_height(sea, 0.5f), out_height(out, 0.25f);
        const TriangleMesh& source = *wake.frame(t)->mesh;
        const test::HeightField source_height(source, 0.02f);
        const float level = flat_level(source);
        // The features' region in this frame, and the rest of the surface, as points in (x, y).
        std::vector<Vec3f> region, rest;
        const auto labels = detector.components(t);
        std::vector<std::int32_t> components;
        for (std::uint32_t id : ids) {
            const SpaceTimeFeature& f = detector.features()[*detector.find_feature(id)];
            if (t >= f.start && t <= f.end)
                for (std::uint32_t part : f.parts[t - f.start]) components.push_back(std::int32_t(part));
        }
        // Seen from above: the tank's floor under the surface is neither.
        std::vector<Vec3f> normals(source.vertex_count());
        for (const Triangle& tr : source.triangles) {
            const Vec3f n = cross(source.positions[tr[1]] - source.positions[tr[0]], source.positions[tr[2]] - source.positions[tr[0]]);
            for (std::uint32_t v : tr) normals[v] += n;
        }
        for (std::size_t v = 0; v < source.vertex_count(); ++v) {
            if (!(normals[v].z > 0)) continue;
            const Vec3f flat{source.positions[v].x, source.positions[v].y, 0};
            (std::find(components.begin(), components.end(), labels[v]) != components.end() ? region : rest).push_back(flat);
        }
        const float widest = float(bands.back()) * source_edge;
        const test::PointGrid in_region(region, widest), in_rest(rest, widest);
        BoundingBox clip_box;
        for (const ClipFeature& f : clip->features)
            if (t >= f.start && t <= f.end) clip_box.add(f.frames[t - f.start].bbox);
        for (const Placement& placement : truth) {
            const float s = placement.scale.x;
            // Source (x, y) of a point of the sea, inverting the placement about z.
            const Quat inverse{placement.rotation.w, -placement.rotation.x, -placement.rotation.y, -placement.rotation.z};
            auto to_source = [&](const Vec3f& p) {
                const Vec3f d = inverse.rotate(Vec3f{p.x, p.y, 0} - Vec3f{placement.pivot.x + placement.translation.x,
                                                                            placement.pivot.y + placement.translation.y, 0});
                return Vec3f{d.x / s + placement.pivot.x, d.y / s + placement.pivot.y, 0};
            };
            auto in_box = [&](const Vec3f& q) {
                return q.x >= clip_box.min.x && q.x <= clip_box.max.x && q.y >= clip_box.min.y && q.y <= clip_box.max.y;
            };
            // Edges inside the paste's box: no longer than 4 times the local edge length.
            const float limit = 4 * std::max(ocean_edge, s * source_edge);
            for (const Triangle& tr : out.triangles)
                for (int c = 0; c < 3; ++c) {
                    const Vec3f &a = out.positions[tr[c]], &b = out.positions[tr[(c + 1) % 3]];
                    if (in_box(to_source(a)) && in_box(to_source(b))) longest_ratio = std::max(longest_ratio, distance(a, b) / limit);
                }
            // Heights added to the sea, against the scaled source's height above its level, on a
            // grid of the source's (x, y) one source edge apart (so that a refined target does not
            // weigh its refined parts more), where the result is one sheet facing up (not a fold,
            // nor down a wall, as the hull's cavity has: slope under 45 degrees).
            auto from_source = [&](float x, float y) {
                const Vec3f d = placement.rotation.rotate(Vec3f{(x - placement.pivot.x) * s, (y - placement.pivot.y) * s, 0});
                return Vec3f{d.x + placement.pivot.x + placement.translation.x, d.y + placement.pivot.y + placement.translation.y, 0};
            };
            const float h = 0.25f * s * source_edge;
            auto single = [&](float x, float y) {
                const std::vector<float> z = out_height.heights(x, y);
                return z.size() == 1 ? z[0] : NAN;
            };
            for (float qy = clip_box.min.y; qy <= clip_box.max.y; qy += source_edge)
                for (float qx = clip_box.min.x; qx <= clip_box.max.x; qx += source_edge) {
                    const Vec3f p = from_source(qx, qy), q{qx, qy, 0};
                    const float z = single(p.x, p.y), zx = single(p.x + h, p.y), zy = single(p.x, p.y + h);
                    if (!std::isfinite(z) || !std::isfinite(zx) || !std::isfinite(zy) || std::hypot(zx - z, zy - z) > h) continue;
                    const std::vector<float> under = sea_height.heights(p.x, p.y);
                    const std::vector<float> src = source_height.heights(q.x, q.y);
                    if (under.size() != 1 || src.size() != 1) continue;  // off the sea, or a fold / the hull's walls
                    samples.push_back({z - under[0], s * (src[0] - level), in_region.nearest(q, 1) / source_edge,
                                       in_rest.nearest(q, 1) / source_edge});
                }
        }
        if ((t - clip->start()) % 8 == 4) {
            // The ocean and the edited ocean side by side, close on the largest paste.
            BoundingBox view;
            view.add(Vec3f{pastes[2].x - 4, pastes[2].y - 4, -1});
            view.add(Vec3f{pastes[2].x + 4, pastes[2].y + 4, 1});
            const PreviewCamera camera = framing_camera(view, 40, 160);
            pictures.push_back(render_preview(sea, camera, 320, 240, *cpu));
            pictures.push_back(render_preview(out, camera, 320, 240, *cpu));
        }
    }
    write_png(artifact("wake_on_ocean.png"), contact_sheet(pictures, 2));
    // Inside (the region, farther than a source edge from the rest) the added height is the truth;
    // outside (farther than the band from the region) it is zero.
    struct Measure {
        std::size_t inside = 0, outside = 0;
        double error2_inside = 0, error2_outside = 0, truth2_inside = 0;
        double rms_inside() const { return std::sqrt(truth2_inside / double(std::max<std::size_t>(inside, 1))); }
        double ratio() const { return std::sqrt((error2_inside + error2_outside) / double(std::max<std::size_t>(inside + outside, 1))) / rms_inside(); }
        double inside_ratio() const { return std::sqrt(error2_inside / double(std::max<std::size_t>(inside, 1))) / rms_inside(); }
        double outside_rms() const { return std::sqrt(error2_outside / double(std::max<std::size_t>(outside, 1))); }
    };
    std::vector<Measure> measures(bands.size());
    for (std::size_t b = 0; b < bands.size(); ++b)
        for (const Sample& x : samples) {
            Measure& m = measures[b];
            if (x.to_rest > 1) {
                m.error2_inside += double(x.added - x.expected) * (x.added - x.expected);
                m.truth2_inside += double(x.expected) * x.expected;
                ++m.inside;
            } else if (x.to_region > float(bands[b])) {
                m.error2_outside += double(x.added) * x.added;
                ++m.outside;
            }
        }
    std::printf("wake on the ocean: %zu frames, %zu new boundary loops, longest edge in a paste's box %.2f of the 4x limit\n", frames,
                new_loops, longest_ratio);
    for (std::size_t b = 0; b < bands.size(); ++b) {
        const Measure& m = measures[b];
        std::printf("  band %d source edges: %zu inside, %zu outside samples; RMS added height inside %.4f m; RMS error inside %.1f%% of it, "
                    "outside %.4f m, over both %.1f%%\n",
                    bands[b], m.inside, m.outside, m.rms_inside(), 100 * m.inside_ratio(), m.outside_rms(), 100 * m.ratio());
    }
    EXPECT_EQ(new_loops, 0u);
    EXPECT_LE(longest_ratio, 1.0f);
    const Measure& chosen = measures.back();
    ASSERT_GT(chosen.inside, 1000u);
    ASSERT_GT(chosen.outside, 1000u);
    EXPECT_LE(chosen.ratio(), 0.25);
    // Not only over both parts (the many samples of untouched sea dilute it): inside alone too.
    EXPECT_LE(chosen.inside_ratio(), 0.25);
}
