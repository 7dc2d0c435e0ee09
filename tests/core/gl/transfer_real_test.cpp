// Transfer onto other animations (paper sections 5.2 and 6): the crown of splash-flip-64 pasted on
// a generated flat plane, measured against the source frame transformed about its base; contact
// sheets of the edited frames go to tests/artifacts/transfer/ to be looked at.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <vector>

#include "hausdorff.h"
#include "mesh_checks.h"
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
    static float pool_level(std::size_t t)
    {
        const TriangleMesh& m = *store_->frame(t)->mesh;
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

    struct Metrics {
        std::vector<float> missing, spurious;  ///< per frame, % of the pasted L(F)
    };

    /// Pastes the clip on the plane at `position` (a point of the plane), turned by `rotation` and
    /// scaled by `scale` about its base, and measures the frames where the feature is the drop and
    /// its crown against the truth: the source frame transformed about the base point (x, y) at
    /// the pool's level (z), measured on that frame (the drop's volume raises the pool by about a
    /// centimetre over the crown's frames; a paste sits on the target's surface, not on the
    /// source's level of an earlier frame). After frame 13 the crown has collapsed and the
    /// space-time feature follows ripples of a few vertices (L(F) below a tenth of the crown's):
    /// those frames are left out.
    static Metrics measure(const std::shared_ptr<const Clip>& c, Vec3f position, Quat rotation, float scale, const std::string& sheet)
    {
        const SpaceTimeFeature& f = crown();
        float largest = 0;
        for (const ClipFrame& fr : c->features[0].frames) largest = std::max(largest, fr.bbox.diagonal());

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
            const ClipFrame& fr = c->features[0].frames[k];
            if (fr.bbox.empty() || fr.bbox.diagonal() < 0.1f * largest) continue;
            const float length = scale * fr.bbox.diagonal();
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
                if (labels[v] == std::int32_t(f.components[k])) missing.push_back(to_output.distance_to(source.positions[v]) / length);
            for (const Vec3f& q : out.positions)
                if (std::fabs(q.z) > 1e-3f * length) spurious.push_back(to_source.distance_to(q) / length);
            m.missing.push_back(100 * float(percentile(missing, 0.95)));
            m.spurious.push_back(100 * float(percentile(spurious, 0.95)));
            if (std::getenv("STSCULPT_TRANSFER_FRAMES")) {
                float border = 0;
                std::size_t nb = 0;
                for (const auto& loop : fr.boundary_loops)
                    for (std::uint32_t v : loop) border += fr.mesh.positions[v].z, ++nb;
                std::printf("  frame %u %s L %.3f: missing %.3f%%, spurious %.3f%% (%zu off the plane); border %.4f pool %.4f pivot %.4f\n", t,
                            to_string(fr.kind), length, m.missing.back(), m.spurious.back(), spurious.size(), nb ? border / float(nb) : 0.0f,
                            pool_level(t), pivot.z);
            }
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
