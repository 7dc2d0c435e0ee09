#include "representation/surface_probe.h"

namespace stsculpt::detail {

std::vector<std::uint8_t> surface_layer(const TriangleMesh& mesh, const SurfaceProbe& probe, std::span<const std::uint32_t> seeds)
{
    std::vector<std::uint8_t> layer(mesh.triangles.size(), 0);
    const std::vector<std::uint32_t>& candidates = probe.candidates();
    // Vertex -> candidate triangles (CSR over the candidates' corners).
    std::vector<std::uint32_t> offsets(mesh.vertex_count() + 1, 0);
    for (std::uint32_t f : candidates)
        for (std::uint32_t v : mesh.triangles[f]) ++offsets[v + 1];
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) offsets[v + 1] += offsets[v];
    std::vector<std::uint32_t> faces(offsets.back());
    std::vector<std::uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (std::uint32_t f : candidates)
        for (std::uint32_t v : mesh.triangles[f]) faces[cursor[v]++] = f;
    std::vector<std::uint32_t> queue;
    for (std::uint32_t f : seeds)
        if (!layer[f]) layer[f] = 1, queue.push_back(f);
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t v : mesh.triangles[queue[q]])
            for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k)
                if (!layer[faces[k]]) layer[faces[k]] = 1, queue.push_back(faces[k]);
    return layer;
}

bool on_seated_sheet(const TriangleMesh& mesh, const SurfaceProbe& probe, std::uint32_t f, float tolerance)
{
    const Triangle& t = mesh.triangles[f];
    const Point2 a = probe.uv(t[0]), b = probe.uv(t[1]), c = probe.uv(t[2]);
    const double u = (a[0] + b[0] + c[0]) / 3, v = (a[1] + b[1] + c[1]) / 3;
    const float w = (probe.w(t[0]) + probe.w(t[1]) + probe.w(t[2])) / 3;
    const auto hit = probe.hit(u, v, 0.0f);
    if (!hit) return !probe.facing(f);  // a wall seen edge-on or from below: it goes with the sheet it joins
    if (hit->triangle == f) return true;
    const float size = std::max({std::fabs(probe.w(t[0]) - probe.w(t[1])), std::fabs(probe.w(t[1]) - probe.w(t[2])),
                                 float(std::hypot(a[0] - b[0], a[1] - b[1])), float(std::hypot(b[0] - c[0], b[1] - c[1])), tolerance});
    return std::fabs(hit->w - w) <= size;
}

} // namespace stsculpt::detail
