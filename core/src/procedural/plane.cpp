#include "procedural/procedural_detail.h"
#include "stsculpt/procedural/procedural.h"

namespace stsculpt {

using namespace procedural_detail;

std::vector<Triangle> grid_triangles(int n)
{
    require_range(n, 2, max_plane_resolution, "grid resolution");
    const auto un = static_cast<std::uint32_t>(n);
    std::vector<Triangle> triangles;
    triangles.reserve(2 * static_cast<std::size_t>(n - 1) * static_cast<std::size_t>(n - 1));
    for (std::uint32_t j = 0; j + 1 < un; ++j)
        for (std::uint32_t i = 0; i + 1 < un; ++i) {
            const std::uint32_t a = j * un + i, b = a + 1, c = a + un + 1, d = a + un;
            // (a, b, c) and (a, c, d) run counter-clockwise seen from +z: x grows with i, y with j.
            triangles.push_back({a, b, c});
            triangles.push_back({a, c, d});
        }
    return triangles;
}

std::vector<TriangleMesh> generate_plane(const PlaneOptions& options, const ProgressControl& control)
{
    require_positive(options.size, "size");
    require_range(options.resolution, 2, max_plane_resolution, "resolution");
    require_range(options.frames, 1, max_frames, "frames");

    const int n = options.resolution;
    const std::vector<float> coordinate = grid_coordinates(options.size, n);

    TriangleMesh mesh;
    mesh.positions.reserve(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            mesh.positions.push_back({coordinate[static_cast<std::size_t>(i)], coordinate[static_cast<std::size_t>(j)], 0.0f});
    mesh.triangles = grid_triangles(n);

    std::vector<TriangleMesh> frames(static_cast<std::size_t>(options.frames));
    parallel_for(frames.size(), [&](std::size_t t) { frames[t] = mesh; }, control);
    return frames;
}

} // namespace stsculpt
