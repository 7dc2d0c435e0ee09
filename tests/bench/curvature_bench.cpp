// Curvature analysis per frame (paper section 4.1) on one core: normals, curvature, diffusion
// (beta = 10), threshold, the whole per-frame detection (with morphology and components), and the same cotangent curvature written with OpenMesh's halfedge
// circulators for comparison. Input: frame 26 of splash-flip-64 (about 52k vertices), or a
// synthetic wavy 224 x 224 grid (50k vertices) when the shared data is absent.
#include <benchmark/benchmark.h>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "stsculpt/features/detection.h"
#include "stsculpt/features/segmentation.h"
#include "stsculpt/geometry/curvature.h"
#include "stsculpt/geometry/normals.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace {

using namespace stsculpt;

const TriangleMesh& bench_frame()
{
    static const TriangleMesh frame = [] {
        const auto path = test::shared_data("splash-flip-64") / "fluid_mesh_0026.bobj.gz";
        if (std::filesystem::exists(path)) return read_mesh(path);
        return test::grid(224, 1.0f, [](float x, float y) { return 0.05f * std::sin(20 * x) * std::cos(17 * y); });
    }();
    return frame;
}

float bench_length()
{
    // L(M) of the frame itself: the scale only multiplies the values, it does not change the cost.
    return bench_frame().bounding_box().diagonal();
}

void set_counters(benchmark::State& state)
{
    state.counters["vertices"] = double(bench_frame().vertex_count());
    state.counters["faces"] = double(bench_frame().face_count());
}

void BM_VertexNormals(benchmark::State& state)
{
    const TriangleMesh& mesh = bench_frame();
    std::vector<Vec3f> normals;
    for (auto _ : state) {
        vertex_normals(mesh, normals);
        benchmark::DoNotOptimize(normals.data());
    }
    set_counters(state);
}
BENCHMARK(BM_VertexNormals)->Unit(benchmark::kMillisecond);

void BM_Curvature(benchmark::State& state)
{
    const TriangleMesh& mesh = bench_frame();
    CurvatureOptions options;
    options.length_scale = bench_length();
    std::vector<float> curv;
    for (auto _ : state) {
        vertex_curvature(mesh, curv, options);
        benchmark::DoNotOptimize(curv.data());
    }
    set_counters(state);
}
BENCHMARK(BM_Curvature)->Unit(benchmark::kMillisecond);

void BM_VertexAdjacency(benchmark::State& state)
{
    for (auto _ : state) benchmark::DoNotOptimize(vertex_adjacency(bench_frame()));
    set_counters(state);
}
BENCHMARK(BM_VertexAdjacency)->Unit(benchmark::kMillisecond);

void BM_Diffusion(benchmark::State& state)
{
    const TriangleMesh& mesh = bench_frame();
    const VertexAdjacency adjacency = vertex_adjacency(mesh);
    const std::vector<float> curv = vertex_curvature(mesh);
    CurvatureDiffusionOptions options;
    options.iterations = int(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(diffuse_curvature(curv, adjacency, options));
    set_counters(state);
}
BENCHMARK(BM_Diffusion)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_Threshold(benchmark::State& state)
{
    const std::vector<float> curv = vertex_curvature(bench_frame());
    for (auto _ : state) benchmark::DoNotOptimize(curvature_region(curv));
    set_counters(state);
}
BENCHMARK(BM_Threshold)->Unit(benchmark::kMicrosecond);

void BM_DetectionPipeline(benchmark::State& state)
{
    // Everything section 4.1 needs per frame from positions alone: curvature, adjacency, beta = 10
    // diffusion, threshold.
    const TriangleMesh& mesh = bench_frame();
    CurvatureOptions options;
    options.length_scale = bench_length();
    for (auto _ : state) {
        const auto curv = vertex_curvature(mesh, options);
        const auto diffused = diffuse_curvature(curv, vertex_adjacency(mesh));
        benchmark::DoNotOptimize(curvature_region(diffused));
    }
    set_counters(state);
}
BENCHMARK(BM_DetectionPipeline)->Unit(benchmark::kMillisecond);

void BM_DetectionFrame(benchmark::State& state)
{
    // What FeatureDetector::detect() does for one new frame (the per-frame goal): adjacency,
    // curvature in units of 1/L(M), beta = 10 diffusion, then the detection's own region (threshold
    // gamma = 25 and the default closing of order 4) and the components with their statistics.
    const TriangleMesh& mesh = bench_frame();
    const DetectionParameters parameters;
    CurvatureOptions options;
    options.length_scale = bench_length();
    std::size_t members = 0, components = 0;
    for (auto _ : state) {
        const VertexAdjacency adjacency = vertex_adjacency(mesh);
        const auto curv = vertex_curvature(mesh, options);
        const auto diffused =
            diffuse_curvature(curv, adjacency, {.iterations = parameters.beta, .lambda = parameters.lambda});
        const VertexMask region = detection_region(diffused, mesh, adjacency, parameters);
        const FrameFeatures features = frame_features(mesh, adjacency, region);
        benchmark::DoNotOptimize(features.data());
        members = member_count(region);
        components = features.size();
    }
    set_counters(state);
    state.counters["region_vertices"] = double(members);
    state.counters["components"] = double(components);
}
BENCHMARK(BM_DetectionFrame)->Unit(benchmark::kMillisecond);

// --- OpenMesh reference --------------------------------------------------------------------------

using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;

struct Converted {
    OMesh mesh;
    std::size_t faces_refused = 0;  // non-manifold ("complex edge") faces OpenMesh will not add
};

const Converted& openmesh_frame()
{
    static const Converted converted = [] {
        Converted c;
        const TriangleMesh& m = bench_frame();
        std::vector<OMesh::VertexHandle> handles;
        handles.reserve(m.vertex_count());
        for (const Vec3f& p : m.positions) handles.push_back(c.mesh.add_vertex({p.x, p.y, p.z}));
        for (const Triangle& t : m.triangles) {
            const auto f = c.mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
            if (!f.is_valid()) ++c.faces_refused;
        }
        return c;
    }();
    return converted;
}

// The same formula as vertex_curvature(): area-weighted normal, clamped cotangent weights, mixed
// areas, 0 at boundary vertices, written the way OpenMesh code usually is (per-vertex circulation).
void openmesh_curvature(const OMesh& mesh, std::vector<float>& curv)
{
    curv.assign(mesh.n_vertices(), 0.0f);
    const float max_cot = 19.1f;
    auto cot_at = [](const OMesh::Point& apex, const OMesh::Point& p, const OMesh::Point& q) {
        const OMesh::Point u = p - apex, v = q - apex;
        const float s = OpenMesh::cross(u, v).norm();
        return s > 0 ? OpenMesh::dot(u, v) / s : 0.0f;
    };
    for (const auto v : mesh.vertices()) {
        if (mesh.is_boundary(v) || mesh.is_isolated(v)) continue;
        const OMesh::Point pv = mesh.point(v);
        OMesh::Point lap(0, 0, 0), normal(0, 0, 0);
        float area = 0;
        for (const auto h : mesh.voh_range(v)) {
            const OMesh::Point pj = mesh.point(mesh.to_vertex_handle(h));
            float w = 0;
            // The face left of v -> j and the one left of j -> v each contribute the cotangent of
            // the angle opposite the edge.
            const OMesh::Point pk = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
            w += std::clamp(cot_at(pk, pv, pj), -max_cot, max_cot);
            const auto o = mesh.opposite_halfedge_handle(h);
            const OMesh::Point pl = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(o)));
            w += std::clamp(cot_at(pl, pv, pj), -max_cot, max_cot);
            lap += w * (pj - pv);

            // Face (v, j, k): its normal and v's mixed-area share.
            const OMesh::Point e1 = pj - pv, e2 = pk - pv;
            const OMesh::Point n = OpenMesh::cross(e1, e2);
            normal += n;
            const float face_area = 0.5f * n.norm();
            if (face_area <= 0) continue;
            if (OpenMesh::dot(e1, e2) < 0) area += 0.5f * face_area;
            else if (OpenMesh::dot(pv - pj, pk - pj) < 0 || OpenMesh::dot(pv - pk, pj - pk) < 0) area += 0.25f * face_area;
            else area += 0.125f * (e1.sqrnorm() * cot_at(pk, pv, pj) + e2.sqrnorm() * cot_at(pj, pv, pk));
        }
        const float nn = normal.norm();
        if (area > 0 && nn > 0) curv[v.idx()] = -OpenMesh::dot(normal / nn, lap) / (2 * area);
    }
}

void BM_OpenMeshCurvature(benchmark::State& state)
{
    const Converted& c = openmesh_frame();
    std::vector<float> curv;
    for (auto _ : state) {
        openmesh_curvature(c.mesh, curv);
        benchmark::DoNotOptimize(curv.data());
    }
    // How far the two implementations are apart on vertices both treat as interior.
    const std::vector<float> ours = vertex_curvature(bench_frame());
    double max_relative = 0;
    std::size_t compared = 0;
    for (std::size_t v = 0; v < ours.size(); ++v) {
        if (curv[v] == 0.0f || ours[v] == 0.0f) continue;
        ++compared;
        max_relative = std::max(max_relative, double(std::fabs(curv[v] - ours[v])) / std::max(1.0, double(std::fabs(ours[v]))));
    }
    state.counters["compared"] = double(compared);
    state.counters["max_rel_diff"] = max_relative;
    state.counters["faces_refused"] = double(c.faces_refused);
    set_counters(state);
}
BENCHMARK(BM_OpenMeshCurvature)->Unit(benchmark::kMillisecond);

void BM_OpenMeshConversion(benchmark::State& state)
{
    const TriangleMesh& m = bench_frame();
    for (auto _ : state) {
        OMesh mesh;
        mesh.reserve(m.vertex_count(), 3 * m.face_count(), m.face_count());
        std::vector<OMesh::VertexHandle> handles;
        handles.reserve(m.vertex_count());
        for (const Vec3f& p : m.positions) handles.push_back(mesh.add_vertex({p.x, p.y, p.z}));
        for (const Triangle& t : m.triangles) mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
        benchmark::DoNotOptimize(mesh.n_faces());
    }
    set_counters(state);
}
BENCHMARK(BM_OpenMeshConversion)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
