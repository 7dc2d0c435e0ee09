// The edit model on a 50k-vertex target: one edited frame with 1 and with 5 overlapping pastes of
// the crown of splash-flip-64, for a frame of each representation kind (the crown copied as
// stamps for the differential frames, by default for the relative mesh and mesh frames: the
// falling drop), evaluated from scratch and again after a paste moved (a gizmo drag, the paste
// preview), and a whole-sequence export.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/procedural/procedural.h"
#include "stsculpt/representation/copy.h"

using namespace stsculpt;

namespace {

/// The crown, copied with `mode`.
std::shared_ptr<const Clip> crown_clip(RepresentationMode mode)
{
    static std::map<RepresentationMode, std::shared_ptr<const Clip>> clips;
    auto& clip = clips[mode];
    if (!clip) {
        FrameStore store(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64"));
        FeatureDetector detector(store);
        detector.detect({});
        const TriangleMesh& frame = *store.frame(10)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        const std::uint32_t id = detector.features()[*detector.pick_vertex(10, top).feature].id;
        auto cpu = cpu_rasterizer();
        clip = std::make_shared<const Clip>(copy_features(detector, store, std::vector<std::uint32_t>{id}, *cpu, {.mode = mode}));
    }
    return clip;
}

/// The clip a benchmark of `kind` pastes: the stamps for differential frames, the default copy
/// otherwise.
std::shared_ptr<const Clip> clip_for(RepresentationKind kind)
{
    return crown_clip(kind == RepresentationKind::differential ? RepresentationMode::stamps : RepresentationMode::automatic);
}

/// A 225 x 225 plane (50,625 vertices) at z = 0, `frames` frames.
std::vector<TriangleMesh> plane(int frames)
{
    PlaneOptions o;
    o.size = 1.0f;
    o.resolution = 225;
    o.frames = frames;
    return generate_plane(o);
}

/// The clip frame (= target frame, the pastes start at 0) of the benchmark's kind, the heaviest of
/// that kind: the differential frame with the largest displacement, the relative mesh or mesh
/// frame with the most vertices.
std::size_t frame_of_kind(RepresentationKind kind)
{
    const ClipFeature& f = clip_for(kind)->features[0];
    std::size_t best = f.frames.size();
    float largest = -1;
    for (std::size_t k = 0; k < f.frames.size(); ++k) {
        if (f.frames[k].kind != kind) continue;
        float m = float(f.frames[k].mesh.vertex_count());
        if (kind == RepresentationKind::differential)
            for (float v : f.frames[k].differential.displacement.texels) m = std::max(m, std::fabs(v));
        if (m > largest) largest = m, best = k;
    }
    return best;
}

/// Pastes on the plane's surface (z = 0), overlapping.
void add_pastes(EditModel& model, RepresentationKind kind, int count)
{
    const auto clip = clip_for(kind);
    const Vec3f base = clip->base;
    for (int i = 0; i < count; ++i) {
        PasteParameters p;
        p.position = Vec3f{base.x + 0.04f * float(i), base.y - 0.03f * float(i), 0};
        p.start_frame = 0;
        model.add(PasteEdit{{clip, "crown.stsclip", 0}, p});
    }
}

/// Arguments: the representation kind of the evaluated clip frame, and the number of pastes.
/// Fails the benchmark when the frame does not change the plane (the pastes would miss it).
bool prepare(benchmark::State& state, FrameStore& store, std::size_t& frame)
{
    const auto kind = RepresentationKind(state.range(0));
    frame = frame_of_kind(kind);
    if (frame >= clip_for(kind)->features[0].frames.size()) {
        state.SkipWithError((std::string("the crown clip has no ") + to_string(kind) + " frame").c_str());
        return false;
    }
    EditModel model(store);
    add_pastes(model, kind, int(state.range(1)));
    const TriangleMesh& edited = *model.frame(frame);
    const TriangleMesh& input = *store.frame(frame)->mesh;
    std::size_t moved = 0;
    for (std::size_t v = 0; v < std::min(edited.vertex_count(), input.vertex_count()); ++v)
        moved += edited.positions[v] != input.positions[v];
    if (kind != RepresentationKind::mesh && moved < 100) {
        state.SkipWithError("the pastes do not move the plane's vertices");
        return false;
    }
    if (edited.vertex_count() == input.vertex_count() && moved == 0) {
        state.SkipWithError("the pastes leave the plane unchanged");
        return false;
    }
    state.SetLabel(std::string(to_string(kind)) + " frame " + std::to_string(frame) + " (" +
                   std::to_string(clip_for(kind)->features[0].frames[frame].mesh.vertex_count()) + " piece vertices), " +
                   std::to_string(moved) + " of the first plane vertices moved, " +
                   std::to_string(edited.vertex_count()) + " vertices");
    return true;
}

const std::vector<std::vector<std::int64_t>> kinds_and_pastes = {
    {std::int64_t(RepresentationKind::differential), std::int64_t(RepresentationKind::relative_mesh),
     std::int64_t(RepresentationKind::mesh)},
    {1, 5}};

void BM_EditedFrame(benchmark::State& state)
{
    const auto kind = RepresentationKind(state.range(0));
    FrameStore store("plane", plane(int(clip_for(kind)->frame_count())));
    std::size_t frame = 0;
    if (!prepare(state, store, frame)) return;
    for (auto _ : state) {
        state.PauseTiming();
        EditModel model(store);
        add_pastes(model, kind, int(state.range(1)));
        state.ResumeTiming();
        benchmark::DoNotOptimize(model.frame(frame));
    }
    state.counters["vertices"] = 225.0 * 225.0;
}
BENCHMARK(BM_EditedFrame)->ArgsProduct(kinds_and_pastes)->Unit(benchmark::kMillisecond);

/// The interactive case: a gizmo drag moves the first paste and the same frame is evaluated again.
void BM_EditedFrameAfterDrag(benchmark::State& state)
{
    const auto kind = RepresentationKind(state.range(0));
    FrameStore store("plane", plane(int(clip_for(kind)->frame_count())));
    std::size_t frame = 0;
    if (!prepare(state, store, frame)) return;
    EditModel model(store);
    add_pastes(model, kind, int(state.range(1)));
    benchmark::DoNotOptimize(model.frame(frame));
    PasteEdit dragged = std::get<PasteEdit>(model.edits()[0]);
    const Vec3f start = dragged.parameters.position;
    int step = 0;
    for (auto _ : state) {
        dragged.parameters.position = start + Vec3f{0.002f * float(++step % 8), 0, 0};
        model.replace(0, dragged);
        benchmark::DoNotOptimize(model.frame(frame));
    }
    state.counters["vertices"] = 225.0 * 225.0;
}
BENCHMARK(BM_EditedFrameAfterDrag)->ArgsProduct(kinds_and_pastes)->Unit(benchmark::kMillisecond);

void BM_ExportWholeSequence(benchmark::State& state)
{
    const int frames = int(crown_clip(RepresentationMode::automatic)->frame_count());
    FrameStore store("plane", plane(frames));
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "stsculpt_export_bench";
    for (auto _ : state) {
        state.PauseTiming();
        EditModel model(store);
        add_pastes(model, RepresentationKind::relative_mesh, 1);
        state.ResumeTiming();
        export_frames(model, 0, std::size_t(frames - 1), MeshFormat::ply, dir);
    }
    std::filesystem::remove_all(dir);
    state.counters["frames"] = frames;
}
BENCHMARK(BM_ExportWholeSequence)->Unit(benchmark::kMillisecond)->Iterations(2);

} // namespace

BENCHMARK_MAIN();
