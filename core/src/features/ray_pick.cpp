// Ray picking for FeatureDetector::pick_ray() (ray_pick.h).
#include "ray_pick.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stsculpt::detail {
namespace {

constexpr std::size_t pick_chunk = 64;  ///< triangles per box

bool ray_hits_box(const Vec3f& o, const Vec3f& inv_d, const BoundingBox& b, float t_max)
{
    float t0 = 0, t1 = t_max;
    for (int a = 0; a < 3; ++a) {
        float near = (b.min[a] - o[a]) * inv_d[a], far = (b.max[a] - o[a]) * inv_d[a];
        if (near > far) std::swap(near, far);
        // NaN (0 * inf on a slab the ray lies in) must not reject the box.
        if (near > t0) t0 = near;
        if (far < t1) t1 = far;
        if (t0 > t1) return false;
    }
    return true;
}

bool ray_triangle(const Vec3f& o, const Vec3f& d, const Vec3f& a, const Vec3f& b, const Vec3f& c, float& t_hit)
{
    // Moller-Trumbore, both faces: liquid surfaces are picked from either side.
    const Vec3f e1 = b - a, e2 = c - a;
    const Vec3f p = cross(d, e2);
    const float det = dot(e1, p);
    if (std::fabs(det) < 1e-20f) return false;
    const float inv = 1.0f / det;
    const Vec3f s = o - a;
    const float u = dot(s, p) * inv;
    if (u < 0 || u > 1) return false;
    const Vec3f q = cross(s, e1);
    const float v = dot(d, q) * inv;
    if (v < 0 || u + v > 1) return false;
    const float t = dot(e2, q) * inv;
    if (t <= 0) return false;
    t_hit = t;
    return true;
}

} // namespace

std::vector<BoundingBox> ray_pick_boxes(const TriangleMesh& mesh)
{
    const std::size_t faces = mesh.triangles.size();
    std::vector<BoundingBox> boxes((faces + pick_chunk - 1) / pick_chunk);
    for (std::size_t b = 0; b < boxes.size(); ++b) {
        // A local box per chunk: accumulating into boxes[b] through memory would store it after
        // every corner.
        BoundingBox box;
        const std::size_t last = std::min(faces, (b + 1) * pick_chunk);
        for (std::size_t f = b * pick_chunk; f < last; ++f)
            for (std::uint32_t v : mesh.triangles[f]) box.add(mesh.positions[v]);
        boxes[b] = box;
    }
    return boxes;
}

std::optional<std::uint32_t> nearest_hit_corner(const TriangleMesh& mesh, std::span<const BoundingBox> boxes, Vec3f origin,
                                                Vec3f direction)
{
    const Vec3f inv_d{1.0f / direction.x, 1.0f / direction.y, 1.0f / direction.z};
    float best = std::numeric_limits<float>::infinity();
    std::size_t best_face = mesh.triangles.size();
    for (std::size_t b = 0; b < boxes.size(); ++b) {
        if (!ray_hits_box(origin, inv_d, boxes[b], best)) continue;
        const std::size_t last = std::min(mesh.triangles.size(), (b + 1) * pick_chunk);
        for (std::size_t f = b * pick_chunk; f < last; ++f) {
            const Triangle& tri = mesh.triangles[f];
            float hit = 0;
            if (ray_triangle(origin, direction, mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]],
                             hit) &&
                hit < best) {
                best = hit;
                best_face = f;
            }
        }
    }
    if (best_face == mesh.triangles.size()) return std::nullopt;
    const Vec3f point = origin + direction * best;
    const Triangle& tri = mesh.triangles[best_face];
    std::uint32_t nearest = tri[0];
    for (std::uint32_t v : tri)
        if (sqrnorm(mesh.positions[v] - point) < sqrnorm(mesh.positions[nearest] - point)) nearest = v;
    return nearest;
}

} // namespace stsculpt::detail
