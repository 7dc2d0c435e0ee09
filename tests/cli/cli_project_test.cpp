// `stsculpt paste` and `stsculpt render` end to end through cli::run: the paper's crown-splash
// result (the crown of splash-flip-64, slowed down, pasted twice on a generated plane at different
// places and scales, one fading out), frame ranges for render farms, cut + paste in place, project
// reload, usage errors and changed clips.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <unordered_map>


#include "api/detection_json.h"
#include "api/project_json.h"
#include "cli/arguments.h"
#include "cli_harness.h"
#include "hausdorff.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/representation/feature_file.h"
#include "stsculpt/sequence/sequence.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using namespace stsculpt;
using test::CliResult;
using test::run_cli;

namespace {

/// The box of the features' own vertices over the clip's frames (the frames' L(F) boxes), not
/// Clip::bbox, which also holds what the frames carry around them.
BoundingBox feature_extent(const Clip& clip)
{
    BoundingBox box;
    for (const ClipFeature& f : clip.features)
        for (const ClipFrame& fr : f.frames) box.add(fr.bbox);
    return box;
}

std::string vec(float x, float y, float z)
{
    std::ostringstream s;
    s.precision(9);
    s << x << "," << y << "," << z;
    return s.str();
}

std::string frame_name(std::size_t t, const char* ext)
{
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.%s", t, ext);
    return name;
}

std::string file_text(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// An independent minimal reader of the binary little-endian PLY the writer produces: float
// vertex properties (x, y, z first), then triangles as `list uchar int`.
TriangleMesh parse_binary_ply(const fs::path& path)
{
    const std::string bytes = file_text(path);
    const std::size_t end = bytes.find("end_header\n");
    if (bytes.rfind("ply\n", 0) != 0 || end == std::string::npos) throw std::runtime_error(path.string() + ": not a PLY");
    std::istringstream header(bytes.substr(0, end));
    std::string line, element;
    std::size_t vertices = 0, faces = 0, vertex_properties = 0;
    while (std::getline(header, line)) {
        std::istringstream l(line);
        std::string word;
        l >> word;
        if (word == "format" && line != "format binary_little_endian 1.0") throw std::runtime_error("unexpected format: " + line);
        if (word == "element") {
            l >> element;
            (element == "vertex" ? vertices : faces) = std::stoul(line.substr(line.rfind(' ') + 1));
        } else if (word == "property" && element == "vertex") {
            std::string type;
            l >> type;
            if (type != "float") throw std::runtime_error("unexpected vertex property type " + type);
            ++vertex_properties;
        } else if (word == "property" && element == "face" && line != "property list uchar int vertex_indices") {
            throw std::runtime_error("unexpected face property: " + line);
        }
    }
    std::size_t at = end + std::strlen("end_header\n");
    if (bytes.size() != at + vertices * vertex_properties * 4 + faces * 13) throw std::runtime_error(path.string() + ": size disagrees with the header");
    TriangleMesh m;
    for (std::size_t i = 0; i < vertices; ++i, at += vertex_properties * 4) {
        float xyz[3];
        std::memcpy(xyz, bytes.data() + at, 12);
        m.positions.push_back({xyz[0], xyz[1], xyz[2]});
    }
    for (std::size_t i = 0; i < faces; ++i, at += 13) {
        if (bytes[at] != 3) throw std::runtime_error("not a triangle");
        std::int32_t t[3];
        std::memcpy(t, bytes.data() + at + 1, 12);
        m.triangles.push_back({std::uint32_t(t[0]), std::uint32_t(t[1]), std::uint32_t(t[2])});
    }
    return m;
}

// An axis-aligned footprint in the plane (x, y).
struct Footprint {
    float x0, x1, y0, y1;
    bool contains(const Vec3f& p) const { return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1; }
};

// Everything the tests share: the crown clip (and the sequence with it cut out), the plane, the
// two-paste project and its whole render. Made once: the copy is the slow part.
struct Scene {
    test::TempDir tmp{"stsculpt_cli_project_"};
    const fs::path dir = tmp.path();
    fs::path clip_file, cut_dir, plane_dir, project, whole;
    Clip clip;
    Vec3f anchor{};  ///< the clip's base
    BoundingBox bbox;
    std::uint32_t crown_first = 0, crown_last = 0;  // clip frames with a displacement above 0.01
    std::uint32_t last_mesh_frame = 0;
    std::size_t crown_top_vertex = 0;  // the highest vertex of frame 10, which picks the crown
    static constexpr int resolution = 121;
    static constexpr float size = 2.4f;
    static constexpr std::size_t frames = 96;
    // Paste A: scale 1, start frame 4; paste B: scale 0.6, fading out over 80 frames.
    static constexpr float a_x = 0.5f, a_y = -0.1f, a_scale = 1.0f, a_start = 4;
    static constexpr float b_x = -0.55f, b_y = 0.35f, b_scale = 0.6f, b_fade = 80;
    std::string paste_a_out;
    /// A point of the plane (z = 0): the clip's base lands there, so its stamps (at the pool's
    /// surface in the source) land on the plane and its drop falls onto it from its own height.
    Vec3f position(float x, float y, float) const { return {x, y, 0}; }
    Footprint footprint(float x, float y, float s, float margin) const
    {
        return {x + s * (bbox.min.x - anchor.x) - margin, x + s * (bbox.max.x - anchor.x) + margin,
                y + s * (bbox.min.y - anchor.y) - margin, y + s * (bbox.max.y - anchor.y) + margin};
    }
};

Scene* scene = nullptr;

// Builds the shared scene into `scene`; leaves it null when something fails (the failure is reported).
void build_scene()
{
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    auto s = std::make_unique<Scene>();
    const std::string seq = test::shared_data("splash-flip-64").string();

    // The crown: the feature of the highest vertex of frame 10.
    const TriangleMesh frame10 = read_mesh(list_sequence(seq).frames.at(10).path);
    std::size_t top = 0;
    for (std::size_t i = 1; i < frame10.vertex_count(); ++i)
        if (frame10.positions[i].z > frame10.positions[top].z) top = i;
    s->crown_top_vertex = top;
    s->clip_file = s->dir / "crown.stsclip";
    s->cut_dir = s->dir / "cut";
    // Stamps only: the scene below measures the crown as the plane's displacement. The paper's
    // aggregation (greedy, epsilon 0.3): its crown feature goes on through the parts it leaves
    // (44 frames), long enough for paste B's 80-frame fade to leave the crown most of its weight;
    // the default's crown ends with the sheet (14 frames), all of them inside the fade.
    const fs::path paper = s->dir / "paper.json";
    std::ofstream(paper) << R"({"aggregation": {"method": "greedy", "epsilon": 0.3}})";
    const CliResult copy = run_cli({"copy", seq, "--frame", "10", "--vertex", std::to_string(top), "--out", s->clip_file.string(),
                                    "--cut", "--cut-out", s->cut_dir.string(), "--stamps-only", "--params", paper.string()});
    ASSERT_EQ(copy.code, 0) << copy.err;
    s->clip = read_clip_file(s->clip_file);
    s->anchor = s->clip.base;
    s->bbox = feature_extent(s->clip);
    ASSERT_EQ(s->clip.features.size(), 1u);
    int crown = 0;
    bool first = true;
    for (const ClipFrame& f : s->clip.features[0].frames) {
        const std::uint32_t k = f.source_frame - s->clip.start();
        if (f.kind == RepresentationKind::mesh) {
            s->last_mesh_frame = k;
            continue;
        }
        // The crown's frames: a displacement along the stamp's normal above 0.01 somewhere, over a
        // stamp at least 0.1 wide (five of the plane's vertex spacings: smaller bits the paper's
        // stamp cannot show on it at all); the first run of them.
        float largest = 0;
        const std::vector<float>& d = f.differential.displacement.texels;
        for (std::size_t i = 2; i < d.size(); i += 3) largest = std::max(largest, std::fabs(d[i]));
        const bool wide = 2 * std::min(f.differential.frame.half_u, f.differential.frame.half_v) >= 0.1f;
        if (!first && !(largest > 0.01f && wide)) break;
        if (largest > 0.01f && wide) {
            if (first) s->crown_first = k;
            first = false;
            s->crown_last = k;
            ++crown;
        }
    }
    ASSERT_GT(crown, 3) << "the crown has several frames of real displacement";

    s->plane_dir = s->dir / "plane";
    const CliResult plane = run_cli({"generate", "plane", "--size", "2.4", "--resolution", std::to_string(Scene::resolution),
                                     "--frames", std::to_string(Scene::frames), "--format", "ply", "--out", s->plane_dir.string()});
    ASSERT_EQ(plane.code, 0) << plane.err;

    s->project = s->dir / "p.json";
    const Vec3f pa = s->position(Scene::a_x, Scene::a_y, Scene::a_scale), pb = s->position(Scene::b_x, Scene::b_y, Scene::b_scale);
    const CliResult a = run_cli({"paste", "--project", s->project.string(), "--target", s->plane_dir.string(), "--clip",
                                 s->clip_file.string(), "--time-scale", "0.5", "--start-frame", "4", "--position", vec(pa.x, pa.y, pa.z)});
    ASSERT_EQ(a.code, 0) << a.err;
    s->paste_a_out = a.out;
    const CliResult b = run_cli({"paste", "--project", s->project.string(), "--clip", s->clip_file.string(), "--time-scale", "0.5",
                                 "--position", vec(pb.x, pb.y, pb.z), "--scale", "0.6,0.6,0.6", "--fade-out", "80"});
    ASSERT_EQ(b.code, 0) << b.err;

    s->whole = s->dir / "whole";
    const CliResult render = run_cli({"render", "--project", s->project.string(), "--format", "ply", "--out", s->whole.string()});
    ASSERT_EQ(render.code, 0) << render.err;
    EXPECT_NE(render.err.find("writing frames"), std::string::npos) << "progress goes to stderr";
    scene = s.release();
}

} // namespace

static void check_CrownSplashPastedTwiceOnAPlane()
{
    const Scene& s = *scene;
    const std::uint32_t n = s.clip.frame_count();
    // Slowed down by half: the paste lasts 2 (n - 1) + 1 target frames, from its start frame.
    EXPECT_NE(s.paste_a_out.find("target frames 4-" + std::to_string(4 + 2 * (n - 1))), std::string::npos) << s.paste_a_out;

    const Footprint near_a = s.footprint(Scene::a_x, Scene::a_y, Scene::a_scale, 0.02f);
    const Footprint near_b = s.footprint(Scene::b_x, Scene::b_y, Scene::b_scale, 0.02f);
    const Footprint around_a = s.footprint(Scene::a_x, Scene::a_y, Scene::a_scale, 0.1f);
    const Footprint around_b = s.footprint(Scene::b_x, Scene::b_y, Scene::b_scale, 0.06f);
    ASSERT_TRUE(around_a.x0 > around_b.x1) << "the two pastes do not overlap";

    const std::size_t plane_vertices = std::size_t(Scene::resolution) * Scene::resolution;
    std::vector<float> a_displacement(Scene::frames), b_displacement(Scene::frames);
    std::vector<std::size_t> a_appended(Scene::frames), b_appended(Scene::frames);
    for (std::size_t t = 0; t < Scene::frames; ++t) {
        SCOPED_TRACE("frame " + std::to_string(t));
        const fs::path file = s.whole / frame_name(t, "ply");
        const TriangleMesh m = read_mesh(file);
        const TriangleMesh own = parse_binary_ply(file);
        ASSERT_EQ(m.positions, own.positions) << "read_mesh and the test's own PLY parser agree";
        ASSERT_EQ(m.triangles, own.triangles);
        const TriangleMesh plane = read_mesh(s.plane_dir / frame_name(t, "ply"));
        ASSERT_EQ(plane.vertex_count(), plane_vertices);
        ASSERT_GE(m.vertex_count(), plane_vertices);
        std::size_t far = 0;
        for (std::size_t i = 0; i < plane_vertices; ++i) {
            const Vec3f& p0 = plane.positions[i];
            ASSERT_EQ(p0.z, 0.0f);
            const float d = distance(m.positions[i], p0);
            if (near_a.contains(p0)) a_displacement[t] = std::max(a_displacement[t], d);
            if (near_b.contains(p0)) b_displacement[t] = std::max(b_displacement[t], d);
            if (!around_a.contains(p0) && !around_b.contains(p0)) {
                ++far;
                ASSERT_EQ(m.positions[i], p0) << "vertex " << i << " far from both pastes moved";
            }
        }
        EXPECT_GT(far, plane_vertices / 2);
        // Pasted meshes (the falling drop) are appended after the plane's vertices, above the pastes.
        for (std::size_t i = plane_vertices; i < m.vertex_count(); ++i) {
            const bool in_a = around_a.contains(m.positions[i]), in_b = around_b.contains(m.positions[i]);
            ASSERT_TRUE(in_a || in_b) << "appended vertex " << i << " lies above neither paste";
            ++(in_a ? a_appended : b_appended)[t];
        }
    }

    // Paste A starts at frame 4: nothing of it before.
    for (std::size_t t = 0; t < 4; ++t) {
        EXPECT_EQ(a_displacement[t], 0.0f) << t;
        EXPECT_EQ(a_appended[t], 0u) << t;
    }
    // The drop (mesh frames 0..last_mesh_frame) shows from frame 4, each clip frame for two target frames.
    for (std::size_t t = 4; t <= 4 + 2 * s.last_mesh_frame; ++t) EXPECT_GT(a_appended[t], 100u) << t;
    // The crown displaces the plane around A in frames 4 + 2 crown_first .. 4 + 2 crown_last: twice
    // as long as in the clip, and not at the times it had there.
    for (std::size_t t = 4 + 2 * s.crown_first; t <= 4 + 2 * s.crown_last; ++t)
        EXPECT_GT(a_displacement[t], 0.005f) << "crown of paste A at frame " << t;
    for (std::size_t t = 0; t <= 4 + 2 * s.last_mesh_frame; t += 2)
        EXPECT_EQ(a_displacement[t], 0.0f) << "the drop falls before the crown rises (frame " << t << ")";
    // Paste B (start 0): its crown at frames 2 crown_first .. 2 crown_last, at 0.6 of the size.
    for (std::size_t t = 2 * s.crown_first; t <= 2 * s.crown_last; ++t) EXPECT_GT(b_displacement[t], 0.003f) << t;
    // Both pastes end: paste B after frame 2 (n - 1), paste A after 4 + 2 (n - 1).
    for (std::size_t t = 2 * (n - 1) + 1; t < Scene::frames; ++t) {
        EXPECT_EQ(b_displacement[t], 0.0f) << t;
        EXPECT_EQ(b_appended[t], 0u) << t;
    }
    for (std::size_t t = 4 + 2 * (n - 1) + 1; t < Scene::frames; ++t) EXPECT_EQ(a_displacement[t], 0.0f) << t;
}

static void check_FadeOutScalesTheDisplacementDownToZeroAtTheLastFrame()
{
    const Scene& s = *scene;
    // The same paste B without its fade, alone on the plane.
    const fs::path twin = s.dir / "twin.json";
    const Vec3f pb = s.position(Scene::b_x, Scene::b_y, Scene::b_scale);
    ASSERT_EQ(run_cli({"paste", "--project", twin.string(), "--target", s.plane_dir.string(), "--clip", s.clip_file.string(), "--time-scale",
                       "0.5", "--position", vec(pb.x, pb.y, pb.z), "--scale", "0.6,0.6,0.6"})
                  .code,
              0);
    const std::size_t first = 2 * s.crown_first, last = 2 * s.crown_last;
    const CliResult r = run_cli({"render", "--project", twin.string(), "--frames", std::to_string(first) + "-" + std::to_string(last),
                                 "--format", "ply", "--out", (s.dir / "twin").string()});
    ASSERT_EQ(r.code, 0) << r.err;

    const std::size_t end = 2 * (s.clip.frame_count() - 1);  // paste B's last frame
    const Footprint near_b = s.footprint(Scene::b_x, Scene::b_y, Scene::b_scale, 0.02f);
    std::size_t checked = 0;
    for (std::size_t t = first; t <= last; ++t) {
        const TriangleMesh faded = read_mesh(s.whole / frame_name(t, "ply"));
        const TriangleMesh full = read_mesh(s.dir / "twin" / frame_name(t, "ply"));
        const TriangleMesh plane = read_mesh(s.plane_dir / frame_name(t, "ply"));
        // The weight falls linearly over the last 80 frames to 0 at the paste's last frame.
        const float w = std::clamp(float(end - t) / Scene::b_fade, 0.0f, 1.0f);
        double num = 0, den = 0;
        float largest = 0;
        for (std::size_t i = 0; i < plane.vertex_count(); ++i) {
            if (!near_b.contains(plane.positions[i])) continue;
            const Vec3f df = faded.positions[i] - plane.positions[i], du = full.positions[i] - plane.positions[i];
            num += dot(df, du);
            den += dot(du, du);
            largest = std::max(largest, norm(du));
            EXPECT_LE(distance(df, du * w), 1e-4f + 1e-3f * norm(du)) << "frame " << t << " vertex " << i;
        }
        if (largest < 0.003f) continue;
        ++checked;
        EXPECT_NEAR(num / den, w, 0.01) << "frame " << t;
    }
    EXPECT_GE(checked, 8u);
}

static void check_FrameRangesRenderedSeparatelyEqualOneRender()
{
    const Scene& s = *scene;
    const fs::path split = s.dir / "split";
    ASSERT_EQ(run_cli({"render", "--project", s.project.string(), "--frames", "0-40", "--format", "ply", "--out", split.string()}).code, 0);
    ASSERT_EQ(run_cli({"render", "--project", s.project.string(), "--frames", "41-95", "--format", "ply", "--out", split.string()}).code, 0);
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(split)) {
        ++files;
        ASSERT_EQ(file_text(e.path()), file_text(s.whole / e.path().filename())) << e.path();
    }
    EXPECT_EQ(files, Scene::frames);
}

static void check_SavedAndReloadedProjectGivesIdenticalExports()
{
    const Scene& s = *scene;
    // Reload and save elsewhere (every path becomes ../..), render from there.
    const fs::path elsewhere = s.dir / "projects" / "copy" / "q.json";
    fs::create_directories(elsewhere.parent_path());
    const api::Project p = api::read_project(s.project);
    api::write_project(elsewhere, p.target, p.frames, p.detection, p.edits);
    const auto j = nlohmann::json::parse(file_text(elsewhere));
    EXPECT_EQ(j["target"]["sequence"], "../../plane");
    EXPECT_EQ(j["clips"][0]["file"], "../../crown.stsclip");
    const auto original = nlohmann::json::parse(file_text(s.project));
    EXPECT_EQ(j["edits"], original["edits"]);
    ASSERT_EQ(run_cli({"render", "--project", elsewhere.string(), "--frames", "10-34", "--format", "ply", "--out", (s.dir / "reloaded").string()}).code, 0);
    for (std::size_t t = 10; t <= 34; ++t)
        ASSERT_EQ(file_text(s.dir / "reloaded" / frame_name(t, "ply")), file_text(s.whole / frame_name(t, "ply"))) << t;
}

// Quantiles of the distance from each point of `a` to the nearest point of `b` (a hash grid of cell
// `cell`: a point with none within one cell counts as +inf).
static std::vector<float> nearest_distances(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b, float cell)
{
    auto key = [cell](const Vec3f& p, int dx, int dy, int dz) {
        const auto ix = std::int64_t(std::floor(p.x / cell)) + dx, iy = std::int64_t(std::floor(p.y / cell)) + dy,
                   iz = std::int64_t(std::floor(p.z / cell)) + dz;
        return (ix * 73856093) ^ (iy * 19349663) ^ (iz * 83492791);
    };
    std::unordered_multimap<std::int64_t, std::size_t> grid;
    for (std::size_t i = 0; i < b.size(); ++i) grid.emplace(key(b[i], 0, 0, 0), i);
    std::vector<float> result;
    result.reserve(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        const Vec3f& p = a[i];
        if (i < b.size() && b[i] == p) {  // the common case, and its nearest distance is 0
            result.push_back(0);
            continue;
        }
        float best = INFINITY;
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    auto [lo, hi] = grid.equal_range(key(p, dx, dy, dz));
                    for (auto it = lo; it != hi; ++it) best = std::min(best, distance(p, b[it->second]));
                }
        result.push_back(best > cell ? INFINITY : best);
    }
    std::sort(result.begin(), result.end());
    return result;
}

static void check_CutThenPasteInPlaceReproducesTheInput()
{
    const Scene& s = *scene;
    const fs::path project = s.dir / "inplace.json";
    const CliResult paste = run_cli({"paste", "--project", project.string(), "--target", s.cut_dir.string(), "--clip", s.clip_file.string(), "--in-place"});
    ASSERT_EQ(paste.code, 0) << paste.err;
    const std::size_t last = s.clip.start() + s.crown_last + 1;  // the drop, the crown and one frame after
    ASSERT_EQ(run_cli({"render", "--project", project.string(), "--frames", "0-" + std::to_string(last), "--format", "ply", "--out",
                       (s.dir / "inplace").string()})
                  .code,
              0);
    // The scene's clip is stamps only (the paper's representation): within 1.5% of the feature's
    // size L(F) (its bounding box diagonal) for 99% of the vertices of every frame, and everywhere
    // within 3% (core/README.md, "Representations and transfer": the stamp's round trip reaches
    // 1.4% on the crown's widest frames and 2.6-3.2% per vertex where the pool lies under its
    // leaning wall). The closed drop frames (mesh representation) come back to float rounding.
    const float size = s.bbox.diagonal();
    const SequenceListing input = list_sequence(test::shared_data("splash-flip-64").string());
    for (std::size_t t = 0; t <= last; ++t) {
        SCOPED_TRACE("frame " + std::to_string(t));
        const TriangleMesh original = read_mesh(input.frames[t].path);
        const TriangleMesh restored = read_mesh(s.dir / "inplace" / frame_name(t, "ply"));
        EXPECT_EQ(restored.vertex_count(), original.vertex_count());
        EXPECT_EQ(restored.face_count(), original.face_count());
        for (const auto& d : {nearest_distances(restored.positions, original.positions, 0.03f * size),
                              nearest_distances(original.positions, restored.positions, 0.03f * size)}) {
            const float p99 = d[d.size() * 99 / 100], worst = d.back();
            EXPECT_LE(p99, 0.015f * size);
            EXPECT_LE(worst, 0.03f * size);
            if (t - s.clip.start() <= s.last_mesh_frame) {
                // (x - anchor) + anchor rounds: exact to float precision, not bit for bit.
                EXPECT_LE(worst, 1e-6f * size) << "a closed drop comes back exactly";
            }
        }
    }
    // The cut did take the feature out: its crown frame differs from the input by far more than that.
    const std::size_t crown = s.clip.start() + (s.crown_first + s.crown_last) / 2;
    const TriangleMesh without = read_mesh(list_sequence(s.cut_dir.string()).frames[crown].path);
    const TriangleMesh original = read_mesh(input.frames[crown].path);
    ASSERT_EQ(without.vertex_count(), original.vertex_count());
    float cut_moved = 0;
    for (std::size_t i = 0; i < original.vertex_count(); ++i) cut_moved = std::max(cut_moved, distance(without.positions[i], original.positions[i]));
    EXPECT_GT(cut_moved, 0.02f * size);
}

static void check_UsageErrorsExitWithTwo()
{
    const Scene& s = *scene;
    const std::string p = (s.dir / "usage.json").string(), clip = s.clip_file.string(), plane = s.plane_dir.string();
    const std::vector<std::vector<std::string>> usage = {
        {"paste", "--target", plane, "--clip", clip},
        {"paste", "--project", p, "--clip", clip},  // a new project needs --target
        {"paste", "--project", p, "--target", plane},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--in-place", "--position", "0,0,0"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--in-place", "--time-scale", "2"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--position", "1,2"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--position", "1,2,x"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--rotation", "1,0,0"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--rotation", "0,0,0,0"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--scale", "1,0,1"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--time-scale", "0"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--fade-out", "-1"},
        {"paste", "--project", p, "--target", plane, "--clip", clip, "--start-frame", "nan"},
        {"paste", "--project", s.project.string(), "--target", s.cut_dir.string(), "--clip", clip},  // not the project's target
        {"render", "--format", "ply", "--out", (s.dir / "x").string()},
        {"render", "--project", s.project.string(), "--out", (s.dir / "x").string()},
        {"render", "--project", s.project.string(), "--format", "stl", "--out", (s.dir / "x").string()},
        {"render", "--project", s.project.string(), "--format", "ply", "--frames", "5-2", "--out", (s.dir / "x").string()},
        {"render", "--project", s.project.string(), "--format", "ply", "--frames", "5", "--out", (s.dir / "x").string()},
        {"render", "--project", s.project.string(), "--format", "ply", "--frames", "0-96", "--out", (s.dir / "x").string()},
    };
    for (const auto& args : usage) {
        const CliResult r = run_cli(args);
        std::string line;
        for (const auto& a : args) line += a + " ";
        EXPECT_EQ(r.code, 2) << line << "\n" << r.err;
        EXPECT_FALSE(r.err.empty()) << line;
    }
    const CliResult frozen = run_cli({"paste", "--project", p, "--target", plane, "--clip", clip, "--time-scale", "0"});
    EXPECT_NE(frozen.err.find("time scale must be finite and > 0, got 0"), std::string::npos) << frozen.err;
    const CliResult negative = run_cli({"paste", "--project", p, "--target", plane, "--clip", clip, "--fade-out", "-1.5"});
    EXPECT_NE(negative.err.find("fade out must be finite and >= 0, got -1.5"), std::string::npos) << negative.err;
    EXPECT_FALSE(fs::exists(s.dir / "usage.json")) << "a refused paste writes nothing";
    EXPECT_FALSE(fs::exists(s.dir / "x"));
    // The project's edits are untouched by the refused paste onto it.
    EXPECT_EQ(nlohmann::json::parse(file_text(s.project))["edits"].size(), 2u);
}

static void check_CutThenPasteInPlaceOfTheDefaultClipIsWithinOnePercentOnEveryFrame()
{
    // The default copy (stamps, and relative meshes where a stamp would miss the fidelity goal):
    // cut out and pasted back in place, every frame of the clip comes back within 1% of L(F), the
    // goal (README, "Representation fidelity"), by an independent symmetric Hausdorff distance.
    const Scene& s = *scene;
    const std::string seq = test::shared_data("splash-flip-64").string();
    const fs::path clip_file = s.dir / "crown_default.stsclip", cut_dir = s.dir / "cut_default";
    const CliResult copy = run_cli({"copy", seq, "--frame", "10", "--vertex", std::to_string(s.crown_top_vertex), "--out",
                                    clip_file.string(), "--cut", "--cut-out", cut_dir.string()});
    ASSERT_EQ(copy.code, 0) << copy.err;
    const Clip clip = read_clip_file(clip_file);
    EXPECT_GT(clip.count(RepresentationKind::relative_mesh), 0u) << "the default copy keeps the crown as relative meshes";
    const fs::path project = s.dir / "inplace_default.json", out = s.dir / "inplace_default";
    ASSERT_EQ(run_cli({"paste", "--project", project.string(), "--target", cut_dir.string(), "--clip", clip_file.string(), "--in-place"}).code, 0);
    const std::size_t first = clip.start(), last = std::min<std::size_t>(clip.end() + 1, list_sequence(seq).frames.size() - 1);
    ASSERT_EQ(run_cli({"render", "--project", project.string(), "--frames", std::to_string(first) + "-" + std::to_string(last),
                       "--format", "ply", "--out", out.string()})
                  .code,
              0);
    const float size = feature_extent(clip).diagonal();
    const SequenceListing input = list_sequence(seq);
    float worst = 0;
    for (std::size_t t = first; t <= last; ++t) {
        const TriangleMesh original = read_mesh(input.frames[t].path);
        const TriangleMesh restored = read_mesh(out / frame_name(t, "ply"));
        const float d = test::symmetric_hausdorff(restored, original);
        EXPECT_LE(d, 0.01f * size) << "frame " << t << ": " << 100 * d / size << "% of L(F)";
        worst = std::max(worst, d);
    }
    std::cout << "cut then paste in place, default clip: worst " << 100 * worst / size << "% of L(F) over frames " << first
              << "-" << last << "\n";
}

static void check_RenderTargetRendersTheEditsOntoAFullResolutionSequence()
{
    // The project was edited on the 121 x 121 plane (the proxy); --target renders it on a
    // 241 x 241 plane of as many frames.
    const Scene& s = *scene;
    const fs::path fine = s.dir / "plane_fine";
    ASSERT_EQ(run_cli({"generate", "plane", "--size", "2.4", "--resolution", "241", "--frames", std::to_string(Scene::frames),
                       "--format", "ply", "--out", fine.string()})
                  .code,
              0);
    const std::size_t t = 4 + 2 * (s.crown_first + s.crown_last) / 2;  // paste A's crown
    const fs::path out = s.dir / "fine";
    const CliResult r = run_cli({"render", "--project", s.project.string(), "--target", fine.string(), "--frames",
                                 std::to_string(t) + "-" + std::to_string(t), "--format", "ply", "--out", out.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    const TriangleMesh edited = read_mesh(out / frame_name(t, "ply"));
    const TriangleMesh input = read_mesh(fine / frame_name(t, "ply"));
    ASSERT_GE(edited.vertex_count(), input.vertex_count());
    EXPECT_EQ(input.vertex_count(), 241u * 241u);
    const Footprint near_a = s.footprint(Scene::a_x, Scene::a_y, Scene::a_scale, 0.02f);
    const Footprint around_a = s.footprint(Scene::a_x, Scene::a_y, Scene::a_scale, 0.1f);
    const Footprint around_b = s.footprint(Scene::b_x, Scene::b_y, Scene::b_scale, 0.06f);
    float displaced = 0, proxy_displaced = 0;
    std::size_t moved_far = 0;
    for (std::size_t i = 0; i < input.vertex_count(); ++i) {
        const float d = distance(edited.positions[i], input.positions[i]);
        if (near_a.contains(input.positions[i])) displaced = std::max(displaced, d);
        if (!around_a.contains(input.positions[i]) && !around_b.contains(input.positions[i])) moved_far += d > 0;
    }
    const TriangleMesh proxy = read_mesh(s.whole / frame_name(t, "ply")), proxy_input = read_mesh(s.plane_dir / frame_name(t, "ply"));
    for (std::size_t i = 0; i < proxy_input.vertex_count(); ++i)
        if (near_a.contains(proxy_input.positions[i]))
            proxy_displaced = std::max(proxy_displaced, distance(proxy.positions[i], proxy_input.positions[i]));
    EXPECT_GT(displaced, 0.005f);
    EXPECT_NEAR(displaced, proxy_displaced, 0.25f * proxy_displaced) << "the crown at full resolution is the proxy's crown";
    EXPECT_EQ(moved_far, 0u);

    // Another frame count: a usage error naming both.
    const fs::path shorter = s.dir / "plane_short";
    ASSERT_EQ(run_cli({"generate", "plane", "--resolution", "11", "--frames", "5", "--out", shorter.string()}).code, 0);
    const CliResult wrong = run_cli({"render", "--project", s.project.string(), "--target", shorter.string(), "--format", "ply",
                                     "--out", (s.dir / "short_out").string()});
    EXPECT_EQ(wrong.code, 2);
    EXPECT_NE(wrong.err.find("has 5 frames; the project's edits were made for 96"), std::string::npos) << wrong.err;
    EXPECT_FALSE(fs::exists(s.dir / "short_out"));

    // Cuts name vertices of the project's own frames: refused with --target.
    auto j = nlohmann::json::parse(file_text(s.project));
    j["edits"].push_back({{"type", "cut"}, {"parts", {{{"frame", 0}, {"closed", true}, {"vertices", {0}}}}}});
    const fs::path with_cut = s.dir / "with_cut.json";
    std::ofstream(with_cut) << j.dump(2);
    const CliResult cut = run_cli({"render", "--project", with_cut.string(), "--target", fine.string(), "--frames", "0-0",
                                   "--format", "ply", "--out", (s.dir / "cut_out").string()});
    EXPECT_EQ(cut.code, 2);
    EXPECT_NE(cut.err.find("cuts name vertices"), std::string::npos) << cut.err;
    EXPECT_FALSE(fs::exists(s.dir / "cut_out"));
}

static void check_AChangedTargetIsRefusedUnlessGivenAsTarget()
{
    const Scene& s = *scene;
    const fs::path seq = s.dir / "small_plane", project = s.dir / "small.json";
    ASSERT_EQ(run_cli({"generate", "plane", "--resolution", "11", "--frames", "4", "--format", "ply", "--out", seq.string()}).code, 0);
    ASSERT_EQ(run_cli({"paste", "--project", project.string(), "--target", seq.string(), "--clip", s.clip_file.string()}).code, 0);
    const auto j = nlohmann::json::parse(file_text(project));
    ASSERT_TRUE(j["target"].contains("checksum"));
    ASSERT_EQ(run_cli({"render", "--project", project.string(), "--format", "ply", "--out", (s.dir / "small_a").string()}).code, 0);

    // The same names and frame count, other frames: refused, naming the target.
    fs::remove_all(seq);
    ASSERT_EQ(run_cli({"generate", "plane", "--resolution", "13", "--frames", "4", "--format", "ply", "--out", seq.string()}).code, 0);
    const CliResult r = run_cli({"render", "--project", project.string(), "--format", "ply", "--out", (s.dir / "small_b").string()});
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("changed since the project was saved"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("target.checksum"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s.dir / "small_b"));
    // --target renders onto it deliberately.
    EXPECT_EQ(run_cli({"render", "--project", project.string(), "--target", seq.string(), "--format", "ply", "--out",
                       (s.dir / "small_c").string()})
                  .code,
              0);
    // A project written without a checksum (before it existed) is not checked.
    auto old = j;
    old["target"].erase("checksum");
    const fs::path unchecked = s.dir / "small_old.json";
    std::ofstream(unchecked) << old.dump(2);
    EXPECT_EQ(run_cli({"render", "--project", unchecked.string(), "--format", "ply", "--out", (s.dir / "small_d").string()}).code, 0);
}

static void check_PasteParamsRecordsTheDetectionParameters()
{
    const Scene& s = *scene;
    DetectionParameters params;
    params.beta = 3;
    params.gamma = 12.5f;
    const fs::path body = s.dir / "detection.json", project = s.dir / "with_detection.json";
    std::ofstream(body) << api::detection_parameters_json(params).dump();
    ASSERT_EQ(run_cli({"paste", "--project", project.string(), "--target", s.plane_dir.string(), "--clip", s.clip_file.string(),
                       "--params", body.string()})
                  .code,
              0);
    const auto as_json = [](const std::optional<DetectionParameters>& d) {
        return d ? api::detection_parameters_json(*d) : nlohmann::json();
    };
    EXPECT_EQ(as_json(api::read_project(project).detection), api::detection_parameters_json(params));
    EXPECT_EQ(nlohmann::json::parse(file_text(project))["detection"]["beta"], 3);
    // A later paste without --params keeps them.
    ASSERT_EQ(run_cli({"paste", "--project", project.string(), "--clip", s.clip_file.string()}).code, 0);
    const api::Project reread = api::read_project(project);
    EXPECT_EQ(as_json(reread.detection), api::detection_parameters_json(params));
    EXPECT_EQ(reread.edits.size(), 2u);
    // A malformed body is refused before the project changes.
    std::ofstream(body) << R"({"beta": -1})";
    const CliResult bad = run_cli({"paste", "--project", project.string(), "--clip", s.clip_file.string(), "--params", body.string()});
    EXPECT_NE(bad.code, 0);
    EXPECT_NE(bad.err.find(body.string()), std::string::npos) << bad.err;
    EXPECT_EQ(api::read_project(project).edits.size(), 2u);
}

static void check_WrongChecksumExitsWithOneNamingTheClip()
{
    const Scene& s = *scene;
    auto j = nlohmann::json::parse(file_text(s.project));
    const std::string good = j["clips"][0]["checksum"];
    j["clips"][0]["checksum"] = good == "00000000" ? "00000001" : "00000000";
    const fs::path bad = s.dir / "bad.json";
    std::ofstream(bad) << j.dump(2);
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"render", "--project", bad.string(), "--format", "obj", "--out", (s.dir / "bad").string()},
          std::vector<std::string>{"paste", "--project", bad.string(), "--clip", s.clip_file.string()}}) {
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 1) << r.err;
        EXPECT_NE(r.err.find(fs::absolute(s.clip_file).lexically_normal().string()), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("changed since the project was saved"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(s.dir / "bad" / "frame_0000.obj"));
}

// One test for the whole scene: CTest runs each test in its own process, and the copy of the crown
// (detection and representation of 48 frames of splash-flip-64) is the slow part, made once here.
TEST(CliProject, CrownSplashProjectEndToEnd)
{
    STSCULPT_NEEDS_SHARED_DATA("splash-flip-64");
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    build_scene();
    ASSERT_NE(scene, nullptr) << "the shared scene could not be built";
    struct Cleanup {
        ~Cleanup()
        {
            delete scene;
            scene = nullptr;
        }
    } cleanup;
    {
        SCOPED_TRACE("CrownSplashPastedTwiceOnAPlane");
        check_CrownSplashPastedTwiceOnAPlane();
    }
    {
        SCOPED_TRACE("FadeOutScalesTheDisplacementDownToZeroAtTheLastFrame");
        check_FadeOutScalesTheDisplacementDownToZeroAtTheLastFrame();
    }
    {
        SCOPED_TRACE("FrameRangesRenderedSeparatelyEqualOneRender");
        check_FrameRangesRenderedSeparatelyEqualOneRender();
    }
    {
        SCOPED_TRACE("SavedAndReloadedProjectGivesIdenticalExports");
        check_SavedAndReloadedProjectGivesIdenticalExports();
    }
    {
        SCOPED_TRACE("CutThenPasteInPlaceReproducesTheInput");
        check_CutThenPasteInPlaceReproducesTheInput();
    }
    {
        SCOPED_TRACE("CutThenPasteInPlaceOfTheDefaultClipIsWithinOnePercentOnEveryFrame");
        check_CutThenPasteInPlaceOfTheDefaultClipIsWithinOnePercentOnEveryFrame();
    }
    {
        SCOPED_TRACE("RenderTargetRendersTheEditsOntoAFullResolutionSequence");
        check_RenderTargetRendersTheEditsOntoAFullResolutionSequence();
    }
    {
        SCOPED_TRACE("AChangedTargetIsRefusedUnlessGivenAsTarget");
        check_AChangedTargetIsRefusedUnlessGivenAsTarget();
    }
    {
        SCOPED_TRACE("PasteParamsRecordsTheDetectionParameters");
        check_PasteParamsRecordsTheDetectionParameters();
    }
    {
        SCOPED_TRACE("UsageErrorsExitWithTwo");
        check_UsageErrorsExitWithTwo();
    }
    {
        SCOPED_TRACE("WrongChecksumExitsWithOneNamingTheClip");
        check_WrongChecksumExitsWithOneNamingTheClip();
    }
}

TEST(CliArguments, ParsesFloatsVectorsQuaternionsAndRanges)
{
    using namespace stsculpt::cli;
    EXPECT_EQ(parse_float_value("x", "0.5"), 0.5f);
    EXPECT_EQ(parse_float_value("x", "+2"), 2.0f);
    EXPECT_EQ(parse_float_value("x", "-2e-3"), -2e-3f);
    EXPECT_EQ(parse_float_value("x", "0.1"), 0.1f) << "the nearest float, as a literal gives";
    for (const char* bad : {"", " 1", "1 ", "1,", "nan", "inf", "1e40", "+-1", "0x", "abc", "--1"})
        EXPECT_THROW(parse_float_value("x", bad), UsageError) << bad;
    EXPECT_EQ(parse_vec3_value("position", "1,-2.5,3e-1"), (Vec3f{1, -2.5f, 0.3f}));
    for (const char* bad : {"1,2", "1,2,3,4", "1,,3", "1,2,x", ",1,2", "1,2,3,", "1;2;3"})
        EXPECT_THROW(parse_vec3_value("position", bad), UsageError) << bad;
    EXPECT_EQ(parse_quat_value("rotation", "1,0,0,0"), (Quat{1, 0, 0, 0}));
    EXPECT_EQ(parse_quat_value("rotation", "0,0,0,2"), (Quat{0, 0, 0, 2})) << "returned as given";
    EXPECT_THROW(parse_quat_value("rotation", "0,0,0,0"), UsageError);
    EXPECT_THROW(parse_quat_value("rotation", "1,0,0"), UsageError);
    EXPECT_EQ(parse_range_value("frames", "3-17"), (std::pair<std::size_t, std::size_t>{3, 17}));
    EXPECT_EQ(parse_range_value("frames", "5-5"), (std::pair<std::size_t, std::size_t>{5, 5}));
    for (const char* bad : {"5", "5-", "-5", "5-2", "a-b", "1-2-3", "-1-2", "1--2", " 1-2"})
        EXPECT_THROW(parse_range_value("frames", bad), UsageError) << bad;
    try {
        parse_vec3_value("scale", "1,2");
        FAIL();
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("--scale"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("'1,2'"), std::string::npos) << e.what();
    }
}
