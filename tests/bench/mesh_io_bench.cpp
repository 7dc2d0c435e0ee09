// Mesh reading speed and resident size on the real splash-flip-64 sequence:
// (1) read_mesh on every .bobj.gz frame against bare gunzip (gzread) of the same files;
// (2) the same frames as OBJ, our reader against OpenMesh::IO::read_mesh;
// (3) memory per resident frame against its raw float32/uint32 size, and what OpenMesh's halfedge
//     TriMesh takes for the same frame.
// Bare gunzip is measured twice: in-process gzread, and `zcat FILES > /dev/null` as the issue names it.
// The *Ratio benchmarks time both sides in the same iteration and report ours / reference.

#include <zlib.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "stsculpt/io/mesh_io.h"
#include "stsculpt/io/openmesh_bridge.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path data_root()
{
    const char* env = std::getenv("STSCULPT_SHARED_DATA");
    return env && *env ? fs::path(env) : fs::path(STSCULPT_SHARED_DATA);
}

const std::vector<fs::path>& bobj_frames()
{
    static const std::vector<fs::path> frames = [] {
        std::vector<fs::path> f;
        for (const auto& e : fs::directory_iterator(data_root() / "splash-flip-64"))
            if (stsculpt::format_from_path(e.path()) == stsculpt::MeshFormat::bobj) f.push_back(e.path());
        std::sort(f.begin(), f.end());
        return f;
    }();
    return frames;
}

/// The frames written once as OBJ into a temporary folder (removed at exit).
const std::vector<fs::path>& obj_frames()
{
    static const fs::path dir = fs::temp_directory_path() / ("stsculpt_mesh_io_bench_" + std::to_string(::getpid()));
    static const std::vector<fs::path> frames = [] {
        fs::create_directories(dir);
        std::atexit([] { fs::remove_all(dir); });
        std::vector<fs::path> f;
        for (const fs::path& src : bobj_frames()) {
            stsculpt::TriangleMesh m = stsculpt::read_mesh(src);
            m.attributes.clear();  // positions and faces only: the same work for both readers
            f.push_back(dir / (src.stem().stem().string() + ".obj"));
            stsculpt::write_mesh(f.back(), m, stsculpt::MeshFormat::obj);
        }
        return f;
    }();
    return frames;
}

std::size_t gunzip_all(const std::vector<fs::path>& files, std::vector<char>& buffer)
{
    std::size_t total = 0;
    for (const fs::path& p : files) {
        gzFile gz = gzopen(p.c_str(), "rb");
        std::size_t filled = 0;
        for (;;) {
            if (buffer.size() - filled < (1 << 18)) buffer.resize(buffer.size() * 2 + (1 << 18));
            const int got = gzread(gz, buffer.data() + filled, static_cast<unsigned>(buffer.size() - filled));
            if (got <= 0) break;
            filled += static_cast<std::size_t>(got);
        }
        gzclose(gz);
        total += filled;
    }
    return total;
}

std::size_t read_all(const std::vector<fs::path>& files)
{
    std::size_t vertices = 0;
    for (const fs::path& p : files) vertices += stsculpt::read_mesh(p).vertex_count();
    return vertices;
}

std::size_t openmesh_read_all(const std::vector<fs::path>& files)
{
    omerr().disable();  // OpenMesh prints a line per non-manifold face it refuses
    std::size_t vertices = 0;
    for (const fs::path& p : files) {
        stsculpt::OpenMeshTriMesh om;
        OpenMesh::IO::read_mesh(om, p.string());
        vertices += om.n_vertices();
    }
    return vertices;
}

/// The baseline as a shell runs it: one `zcat FILES... > /dev/null` process for all the
/// frames (so process start-up is paid once, as in a pipeline, not once per frame).
void zcat_all(const std::vector<fs::path>& files)
{
    std::string command = "zcat";
    for (const fs::path& p : files) command += " '" + p.string() + "'";
    command += " > /dev/null";
    if (std::system(command.c_str()) != 0) throw std::runtime_error("zcat failed: " + command);
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void BM_BobjSequenceReadMesh(benchmark::State& state)
{
    for (auto _ : state) benchmark::DoNotOptimize(read_all(bobj_frames()));
    state.counters["frames"] = static_cast<double>(bobj_frames().size());
}
BENCHMARK(BM_BobjSequenceReadMesh)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_BobjSequenceBareGunzip(benchmark::State& state)
{
    std::vector<char> buffer;
    for (auto _ : state) benchmark::DoNotOptimize(gunzip_all(bobj_frames(), buffer));
}
BENCHMARK(BM_BobjSequenceBareGunzip)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_BobjSequenceZcat(benchmark::State& state)
{
    for (auto _ : state) zcat_all(bobj_frames());
}
BENCHMARK(BM_BobjSequenceZcat)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_BobjSequenceRatio(benchmark::State& state)
{
    std::vector<char> buffer;
    double ours = 0, gunzip = 0, zcat = 0;
    for (auto _ : state) {
        auto t = Clock::now();
        benchmark::DoNotOptimize(read_all(bobj_frames()));
        ours += seconds_since(t);
        t = Clock::now();
        benchmark::DoNotOptimize(gunzip_all(bobj_frames(), buffer));
        gunzip += seconds_since(t);
        t = Clock::now();
        zcat_all(bobj_frames());
        zcat += seconds_since(t);
    }
    state.counters["read_mesh_ms"] = 1e3 * ours / static_cast<double>(state.iterations());
    state.counters["gunzip_ms"] = 1e3 * gunzip / static_cast<double>(state.iterations());
    state.counters["zcat_ms"] = 1e3 * zcat / static_cast<double>(state.iterations());
    state.counters["ratio_vs_gunzip"] = ours / gunzip;
    state.counters["ratio_vs_zcat"] = ours / zcat;
}
BENCHMARK(BM_BobjSequenceRatio)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_ObjSequenceOurs(benchmark::State& state)
{
    const auto& files = obj_frames();
    for (auto _ : state) benchmark::DoNotOptimize(read_all(files));
}
BENCHMARK(BM_ObjSequenceOurs)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_ObjSequenceOpenMesh(benchmark::State& state)
{
    const auto& files = obj_frames();
    for (auto _ : state) benchmark::DoNotOptimize(openmesh_read_all(files));
}
BENCHMARK(BM_ObjSequenceOpenMesh)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_ObjSequenceRatio(benchmark::State& state)
{
    const auto& files = obj_frames();
    double ours = 0, openmesh = 0;
    for (auto _ : state) {
        auto t = Clock::now();
        benchmark::DoNotOptimize(read_all(files));
        ours += seconds_since(t);
        t = Clock::now();
        benchmark::DoNotOptimize(openmesh_read_all(files));
        openmesh += seconds_since(t);
    }
    std::uintmax_t bytes = 0;
    for (const auto& f : files) bytes += fs::file_size(f);
    state.counters["obj_MB"] = static_cast<double>(bytes) / 1e6;
    state.counters["ours_ms"] = 1e3 * ours / static_cast<double>(state.iterations());
    state.counters["openmesh_ms"] = 1e3 * openmesh / static_cast<double>(state.iterations());
    state.counters["speedup_vs_openmesh"] = openmesh / ours;
}
BENCHMARK(BM_ObjSequenceRatio)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_ResidentFrameMemory(benchmark::State& state)
{
    double worst = 0, memory = 0, raw = 0;
    for (auto _ : state) {
        worst = memory = raw = 0;
        for (const fs::path& p : bobj_frames()) {
            const stsculpt::TriangleMesh m = stsculpt::read_mesh(p);
            memory += static_cast<double>(m.memory_bytes());
            raw += static_cast<double>(m.raw_bytes());
            worst = std::max(worst, static_cast<double>(m.memory_bytes()) / static_cast<double>(m.raw_bytes()));
        }
    }
    const double frames = static_cast<double>(bobj_frames().size());
    state.counters["memory_MB_per_frame"] = memory / frames / 1e6;
    state.counters["raw_MB_per_frame"] = raw / frames / 1e6;
    state.counters["memory_over_raw_mean"] = memory / raw;
    state.counters["memory_over_raw_worst"] = worst;
}
BENCHMARK(BM_ResidentFrameMemory)->Unit(benchmark::kMillisecond)->Iterations(1);

/// Bytes of a mesh's property arrays of one kind (points, status, normals...), as OpenMesh counts
/// them (elements x element size: vector capacity beyond that is not visible, so this is a lower
/// bound).
template <class Iterator>
double property_bytes(Iterator begin, Iterator end)
{
    double bytes = 0;
    for (Iterator it = begin; it != end; ++it) {
        if (!*it) continue;
        // The per-element traits data (empty structs in a default TriMesh) have no known I/O
        // size; a std::vector of them still takes at least one byte per element.
        const bool unknown = (*it)->element_size() == OpenMesh::BaseProperty::UnknownSize;
        bytes += static_cast<double>(unknown ? (*it)->n_elements() : (*it)->size_of());
    }
    return bytes;
}

/// One splash-flip-64 frame (the middle one) as OpenMesh's TriMesh, positions and faces only:
/// its connectivity arrays (a halfedge per vertex and face, two 16-byte halfedges per edge) and
/// property arrays, against the raw float32/uint32 size of the same positions and triangles.
void BM_OpenMeshFrameMemory(benchmark::State& state)
{
    stsculpt::TriangleMesh m = stsculpt::read_mesh(bobj_frames()[bobj_frames().size() / 2]);
    m.attributes.clear();
    double openmesh = 0;
    std::size_t refused = 0;
    for (auto _ : state) {
        const stsculpt::OpenMeshTriMesh om = stsculpt::to_openmesh(m, &refused);
        const double connectivity =
            static_cast<double>(om.n_vertices() * sizeof(OpenMesh::ArrayItems::Vertex) +
                                om.n_edges() * sizeof(OpenMesh::ArrayItems::Edge) + om.n_faces() * sizeof(OpenMesh::ArrayItems::Face));
        openmesh = connectivity + property_bytes(om.vprops_begin(), om.vprops_end()) +
                   property_bytes(om.hprops_begin(), om.hprops_end()) + property_bytes(om.eprops_begin(), om.eprops_end()) +
                   property_bytes(om.fprops_begin(), om.fprops_end()) + property_bytes(om.mprops_begin(), om.mprops_end());
    }
    const double raw = static_cast<double>(m.raw_bytes());
    state.counters["openmesh_MB"] = openmesh / 1e6;
    state.counters["raw_MB"] = raw / 1e6;
    state.counters["openmesh_over_raw"] = openmesh / raw;
    state.counters["faces_refused"] = static_cast<double>(refused);
    state.counters["vertices"] = static_cast<double>(m.vertex_count());
    state.counters["faces"] = static_cast<double>(m.face_count());
}
BENCHMARK(BM_OpenMeshFrameMemory)->Unit(benchmark::kMillisecond)->Iterations(1);

} // namespace

BENCHMARK_MAIN();
