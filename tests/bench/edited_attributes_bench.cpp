// Attributes of an edited frame (features/edited_attributes.h) on the real splash-flip-64 (~50k
// vertices a frame): the work GET .../frames/{t}?attributes=curvature,region,feature adds, once per
// frame and revision, for a frame that a paste changed. The edit is a displacement-like one (every
// vertex within 0.1 L(M) of the frame's centre lifted by 0.02 L(M)) followed by a translated copy
// of the frame's first thousand triangles (a mesh paste), so both label-transfer outcomes occur.
#include <benchmark/benchmark.h>

#include "stsculpt/features/detection.h"
#include "stsculpt/features/edited_attributes.h"
#include "stsculpt/sequence/frame_store.h"

using namespace stsculpt;

namespace {

struct Case {
    std::shared_ptr<const TriangleMesh> input;
    TriangleMesh edited;
    std::vector<std::int32_t> labels;
    EditedAttributeOptions options;
};

const Case& splash_case()
{
    static const Case c = [] {
        static FrameStore store(list_sequence(std::string(STSCULPT_SHARED_DATA) + "/splash-flip-64"));
        FeatureDetector detector(store);
        detector.detect({});
        const std::size_t t = 20;
        Case k;
        k.input = store.frame(t)->mesh;
        k.labels = detector.feature_labels(t);
        k.options.detection = detector.parameters();
        k.options.characteristic_length = detector.characteristic_length();
        const float l = k.options.characteristic_length;
        k.edited = *k.input;
        k.edited.attributes.clear();
        const BoundingBox box = k.input->bounding_box();
        const Vec3f centre = (box.min + box.max) * 0.5f;
        for (Vec3f& p : k.edited.positions)
            if (distance(p, centre) < 0.1f * l) p.z += 0.02f * l;
        for (std::size_t f = 0; f < std::min<std::size_t>(1000, k.input->triangles.size()); ++f) {
            Triangle tri = k.input->triangles[f];
            for (std::uint32_t& v : tri) {
                k.edited.positions.push_back(k.input->positions[v] + Vec3f{0.05f * l, 0, 0});
                v = static_cast<std::uint32_t>(k.edited.positions.size() - 1);
            }
            k.edited.triangles.push_back(tri);
        }
        return k;
    }();
    return c;
}

// range(0): 0 = curvature, region and feature; 1 = curvature and region; 2 = feature alone.
void BM_EditedFrameAttributes(benchmark::State& state)
{
    const Case& c = splash_case();
    EditedAttributeOptions o = c.options;
    o.with_curvature = o.with_region = state.range(0) != 2;
    o.with_feature = state.range(0) != 1;
    for (auto _ : state) {
        const EditedAttributes e = edited_frame_attributes(c.edited, *c.input, c.labels, {}, o);
        benchmark::DoNotOptimize(e.curvature.data());
        benchmark::DoNotOptimize(e.feature.data());
    }
    state.counters["vertices"] = double(c.edited.vertex_count());
}
BENCHMARK(BM_EditedFrameAttributes)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The unchanged-frame test the server runs first on every attribute request.
void BM_SameGeometryCheck(benchmark::State& state)
{
    const Case& c = splash_case();
    const TriangleMesh copy = *c.input;
    for (auto _ : state) benchmark::DoNotOptimize(same_geometry(copy, *c.input));
}
BENCHMARK(BM_SameGeometryCheck)->Unit(benchmark::kMicrosecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
