// The edit model on a 50k-vertex target: one edited frame with 1 and with 5 overlapping pastes of
// the crown of splash-flip-64, evaluated from scratch and again after a paste moved (a gizmo drag),
// and a whole-sequence export.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/edit/export.h"
#include "stsculpt/procedural/procedural.h"
#include "stsculpt/representation/copy.h"

using namespace stsculpt;

namespace {

std::shared_ptr<const Clip> crown_clip()
{
    static std::shared_ptr<const Clip> clip = [] {
        FrameStore store(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64"));
        FeatureDetector detector(store);
        detector.detect({});
        const TriangleMesh& frame = *store.frame(10)->mesh;
        std::uint32_t top = 0;
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (frame.positions[v].z > frame.positions[top].z) top = v;
        const std::uint32_t id = detector.features()[*detector.pick_vertex(10, top).feature].id;
        auto cpu = cpu_rasterizer();
        return std::make_shared<const Clip>(copy_features(detector, store, std::vector<std::uint32_t>{id}, *cpu));
    }();
    return clip;
}

/// A 225 x 225 plane (50,625 vertices) at the crown's pool level, `frames` frames.
std::vector<TriangleMesh> plane(int frames)
{
    PlaneOptions o;
    o.size = 1.0f;
    o.resolution = 225;
    o.frames = frames;
    std::vector<TriangleMesh> result = generate_plane(o);
    const float z = crown_clip()->anchor().z;
    for (TriangleMesh& m : result)
        for (Vec3f& p : m.positions) p.z = z;
    return result;
}

void add_pastes(EditModel& model, int count)
{
    const auto clip = crown_clip();
    for (int i = 0; i < count; ++i) {
        PasteParameters p;
        p.position = clip->anchor() + Vec3f{0.04f * float(i), -0.03f * float(i), 0};  // overlapping
        p.start_frame = 0;
        model.add(PasteEdit{{clip, "crown.stsclip", 0}, p});
    }
}

void BM_EditedFrame(benchmark::State& state)
{
    const int pastes = int(state.range(0));
    FrameStore store("plane", plane(1));
    // The crown's frame 4 (source frame 10) lands on target frame 4: evaluate it from scratch.
    FrameStore long_store("plane", plane(8));
    for (auto _ : state) {
        state.PauseTiming();
        EditModel model(long_store);
        add_pastes(model, pastes);
        state.ResumeTiming();
        benchmark::DoNotOptimize(model.frame(4));
    }
    state.counters["vertices"] = 225.0 * 225.0;
}
BENCHMARK(BM_EditedFrame)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond);

/// The interactive case: a gizmo drag moves the first paste and the same frame is evaluated again.
void BM_EditedFrameAfterDrag(benchmark::State& state)
{
    const int pastes = int(state.range(0));
    FrameStore long_store("plane", plane(8));
    EditModel model(long_store);
    add_pastes(model, pastes);
    benchmark::DoNotOptimize(model.frame(4));
    PasteEdit dragged = std::get<PasteEdit>(model.edits()[0]);
    const Vec3f start = dragged.parameters.position;
    int step = 0;
    for (auto _ : state) {
        dragged.parameters.position = start + Vec3f{0.002f * float(++step % 8), 0, 0};
        model.replace(0, dragged);
        benchmark::DoNotOptimize(model.frame(4));
    }
    state.counters["vertices"] = 225.0 * 225.0;
}
BENCHMARK(BM_EditedFrameAfterDrag)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond);

void BM_ExportWholeSequence(benchmark::State& state)
{
    const int frames = int(crown_clip()->frame_count());
    FrameStore store("plane", plane(frames));
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "stsculpt_export_bench";
    for (auto _ : state) {
        state.PauseTiming();
        EditModel model(store);
        add_pastes(model, 1);
        state.ResumeTiming();
        export_frames(model, 0, std::size_t(frames - 1), MeshFormat::ply, dir);
    }
    std::filesystem::remove_all(dir);
    state.counters["frames"] = frames;
}
BENCHMARK(BM_ExportWholeSequence)->Unit(benchmark::kMillisecond)->Iterations(2);

} // namespace

BENCHMARK_MAIN();
