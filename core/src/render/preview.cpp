#include "stsculpt/render/preview.h"

#include <algorithm>
#include <cmath>

#include "stsculpt/error.h"
#include "stsculpt/geometry/normals.h"

namespace stsculpt {

namespace {

constexpr float degrees = 3.14159265358979f / 180.0f;
constexpr Vec3f background{0.16f, 0.17f, 0.19f};

} // namespace

PreviewCamera framing_camera(const BoundingBox& box, float elevation_degrees, float azimuth_degrees, float fov_degrees)
{
    PreviewCamera c;
    c.fov_degrees = fov_degrees;
    c.target = box.empty() ? Vec3f{} : box.center();
    const float radius = std::max(0.5f * box.diagonal(), 1e-6f);
    const float distance = radius / std::sin(0.5f * fov_degrees * degrees) * 1.05f;
    const float el = elevation_degrees * degrees, az = azimuth_degrees * degrees;
    const Vec3f direction{std::sin(az) * std::cos(el), -std::cos(az) * std::cos(el), std::sin(el)};
    c.eye = c.target + direction * distance;
    c.up = {0, 0, 1};
    if (!box.empty()) c.low = box.min.z, c.high = box.max.z;
    return c;
}

StampImage render_preview(const TriangleMesh& mesh, const PreviewCamera& camera, std::uint32_t width, std::uint32_t height,
                          Rasterizer& rasterizer)
{
    if (width < 1 || height < 1 || width > 16384 || height > 16384) throw UsageError("render_preview: a size out of range");
    const Vec3f forward = normalized(camera.target - camera.eye);
    const Vec3f right = normalized(cross(forward, camera.up));
    const Vec3f up = cross(right, forward);
    const float focal = 0.5f * float(height) / std::tan(0.5f * camera.fov_degrees * degrees);

    const std::vector<Vec3f> normals = vertex_normals(mesh);
    const float depth_range = std::max(camera.high - camera.low, 1e-6f);
    const Vec3f key = normalized(Vec3f{-0.4f, -0.6f, 0.8f}), fill = normalized(Vec3f{0.7f, 0.3f, 0.4f});

    RasterInput input;
    input.channels = 3;
    input.positions.resize(mesh.vertex_count());
    input.attributes.resize(mesh.vertex_count() * 3);
    std::vector<std::uint8_t> in_front(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        const Vec3f d = mesh.positions[v] - camera.eye;
        const float z = dot(d, forward);
        in_front[v] = z > 1e-6f;
        const float s = in_front[v] ? focal / z : 0.0f;
        input.positions[v] = {0.5f * float(width) + dot(d, right) * s, 0.5f * float(height) + dot(d, up) * s, -z};
        // Both sides lit: a surface seen from inside (a hole's far wall) still reads as a surface.
        const Vec3f& n = normals[v];
        const float light = 0.22f + 0.6f * std::fabs(dot(n, key)) + 0.25f * std::fabs(dot(n, fill));
        const float shade = 0.55f + 0.45f * std::clamp((mesh.positions[v].z - camera.low) / depth_range, 0.0f, 1.0f);
        const Vec3f colour = Vec3f{0.55f, 0.75f, 0.95f} * (light * shade);
        for (int c = 0; c < 3; ++c) input.attributes[v * 3 + std::size_t(c)] = std::min(colour[c], 1.0f);
    }
    for (const Triangle& t : mesh.triangles)
        if (in_front[t[0]] && in_front[t[1]] && in_front[t[2]]) input.triangles.push_back(t);
    RasterOutput out = rasterizer.rasterize(input, width, height);
    for (std::size_t i = 0; i < std::size_t(width) * height; ++i)
        if (out.coverage.texels[i] == 0)
            for (int c = 0; c < 3; ++c) out.image.texels[i * 3 + std::size_t(c)] = background[c];
    return std::move(out.image);
}

StampImage contact_sheet(std::span<const StampImage> pictures, std::uint32_t columns, std::uint32_t gap)
{
    if (pictures.empty() || columns < 1) throw UsageError("contact_sheet: no pictures or no columns");
    const std::uint32_t w = pictures[0].width, h = pictures[0].height;
    for (const StampImage& p : pictures)
        if (p.width != w || p.height != h || p.channels != 3) throw UsageError("contact_sheet: pictures of one size with 3 channels expected");
    const auto cols = std::min<std::uint32_t>(columns, std::uint32_t(pictures.size()));
    const auto rows = std::uint32_t((pictures.size() + cols - 1) / cols);
    StampImage sheet{cols * (w + gap) + gap, rows * (h + gap) + gap, 3, {}};
    sheet.texels.assign(std::size_t(sheet.width) * sheet.height * 3, 0.05f);
    for (std::size_t k = 0; k < pictures.size(); ++k) {
        const std::uint32_t col = std::uint32_t(k % cols), row = std::uint32_t(k / cols);
        // Row 0 is the bottom: the first row of pictures goes at the top.
        const std::uint32_t x0 = gap + col * (w + gap), y0 = sheet.height - (row + 1) * (h + gap);
        for (std::uint32_t j = 0; j < h; ++j)
            std::copy_n(pictures[k].texels.begin() + std::ptrdiff_t(std::size_t(j) * w * 3), std::size_t(w) * 3,
                        sheet.texels.begin() + std::ptrdiff_t((std::size_t(y0 + j) * sheet.width + x0) * 3));
    }
    return sheet;
}

} // namespace stsculpt
