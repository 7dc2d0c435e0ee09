#pragma once
// The target surface seen along a paste's up axis, and the footprint a piece's loops enclose:
// the lookups seating (seating.cpp) and the seam (seam.cpp) share. Private to the core library.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stsculpt/geometry/polygon_triangulation.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt::detail {

/// An orthonormal frame at `origin` whose normal is `up`.
inline LocalFrame up_frame(const Vec3f& origin, const Vec3f& up)
{
    LocalFrame f;
    f.origin = origin;
    f.normal = sqrnorm(up) > 0 ? normalized(up) : Vec3f{0, 0, 1};
    const Vec3f axis = std::fabs(f.normal.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    f.tangent = normalized(axis - f.normal * dot(axis, f.normal));
    f.bitangent = cross(f.normal, f.tangent);
    return f;
}

inline Point2 uv_of(const Vec3f& local) { return {double(local.x), double(local.y)}; }

inline double orient2(const Point2& a, const Point2& b, const Point2& c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/// Squared distance from p to the segment ab.
inline double segment_distance2(const Point2& p, const Point2& a, const Point2& b)
{
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double l2 = dx * dx + dy * dy;
    double s = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0;
    s = std::clamp(s, 0.0, 1.0);
    const double ex = a[0] + s * dx - p[0], ey = a[1] + s * dy - p[1];
    return ex * ex + ey * ey;
}

inline bool segments_cross(const Point2& a, const Point2& b, const Point2& c, const Point2& d)
{
    const double d1 = orient2(c, d, a), d2 = orient2(c, d, b), d3 = orient2(a, b, c), d4 = orient2(a, b, d);
    return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

/// A uniform grid of cells over a rectangle, each listing items (CSR), for 2D lookups.
class Grid {
public:
    Grid() = default;
    Grid(double min_u, double max_u, double min_v, double max_v, std::size_t items)
        : min_u_(min_u), min_v_(min_v)
    {
        const double w = std::max(max_u - min_u, 1e-30), h = std::max(max_v - min_v, 1e-30);
        const double cells = std::clamp(double(items), 1.0, 65536.0);
        cell_ = std::max(std::sqrt(w * h / cells), std::max(w, h) / 512.0);
        nu_ = std::size_t(std::floor(w / cell_)) + 1;
        nv_ = std::size_t(std::floor(h / cell_)) + 1;
        offsets_.assign(nu_ * nv_ + 1, 0);
    }
    std::size_t clamp_u(double u) const { return std::size_t(std::clamp(std::floor((u - min_u_) / cell_), 0.0, double(nu_ - 1))); }
    std::size_t clamp_v(double v) const { return std::size_t(std::clamp(std::floor((v - min_v_) / cell_), 0.0, double(nv_ - 1))); }
    /// Two passes: count(box) for every item, then place(item, box) in the same order.
    void count(const std::array<double, 4>& box)
    {
        for_cells(box, [&](std::size_t c) { ++offsets_[c + 1]; });
    }
    void finish_counting()
    {
        for (std::size_t c = 0; c + 1 < offsets_.size(); ++c) offsets_[c + 1] += offsets_[c];
        items_.resize(offsets_.back());
        cursor_.assign(offsets_.begin(), offsets_.end() - 1);
    }
    void place(std::uint32_t item, const std::array<double, 4>& box)
    {
        for_cells(box, [&](std::size_t c) { items_[cursor_[c]++] = item; });
    }
    template <class F>
    void for_cells(const std::array<double, 4>& box, F&& f) const
    {
        const std::size_t u0 = clamp_u(box[0]), u1 = clamp_u(box[1]), v0 = clamp_v(box[2]), v1 = clamp_v(box[3]);
        for (std::size_t j = v0; j <= v1; ++j)
            for (std::size_t i = u0; i <= u1; ++i) f(j * nu_ + i);
    }
    std::span<const std::uint32_t> cell_items(std::size_t cell) const
    {
        return {items_.data() + offsets_[cell], items_.data() + offsets_[cell + 1]};
    }
    std::size_t cell_of(double u, double v) const { return clamp_v(v) * nu_ + clamp_u(u); }

private:
    double min_u_ = 0, min_v_ = 0, cell_ = 1;
    std::size_t nu_ = 1, nv_ = 1;
    std::vector<std::uint32_t> offsets_{0, 0}, items_, cursor_;
};

/// The target surface seen along a plane's normal: the triangles of the target in a box of the
/// plane's frame, and the point of the surface above or below a point of the plane.
class SurfaceProbe {
public:
    struct Hit {
        std::uint32_t triangle = 0;
        Vec3f point{};
        float w = 0;  ///< the point's height along the plane's normal
    };

    SurfaceProbe(const TriangleMesh& mesh, const LocalFrame& plane, const std::array<double, 4>& rect, float min_w, float max_w)
        : mesh_(mesh), plane_(plane)
    {
        local_.resize(mesh.vertex_count());
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) local_[v] = plane.to_local(mesh.positions[v]);
        for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f) {
            const std::array<double, 4> b = box_of(f);
            const Triangle& t = mesh.triangles[f];
            const float w0 = std::min({local_[t[0]].z, local_[t[1]].z, local_[t[2]].z});
            const float w1 = std::max({local_[t[0]].z, local_[t[1]].z, local_[t[2]].z});
            if (b[1] < rect[0] || b[0] > rect[1] || b[3] < rect[2] || b[2] > rect[3] || w1 < min_w || w0 > max_w) continue;
            candidates_.push_back(f);
        }
        grid_ = Grid(rect[0], rect[1], rect[2], rect[3], candidates_.size());
        for (std::uint32_t f : candidates_) grid_.count(box_of(f));
        grid_.finish_counting();
        for (std::uint32_t f : candidates_) grid_.place(f, box_of(f));
    }

    const LocalFrame& plane() const { return plane_; }
    const std::vector<std::uint32_t>& candidates() const { return candidates_; }
    Point2 uv(std::uint32_t vertex) const { return uv_of(local_[vertex]); }
    float w(std::uint32_t vertex) const { return local_[vertex].z; }
    /// The triangle seen from above (counter-clockwise in the plane).
    bool facing(std::uint32_t f) const
    {
        const Triangle& t = mesh_.triangles[f];
        return orient2(uv(t[0]), uv(t[1]), uv(t[2])) > 0;
    }

    /// The surface point over (u, v) on the upward-facing triangle nearest in height to w_near.
    std::optional<Hit> hit(double u, double v, float w_near) const
    {
        std::optional<Hit> best;
        float best_gap = INFINITY;
        const Point2 p{u, v};
        for (std::uint32_t f : grid_.cell_items(grid_.cell_of(u, v))) {
            const Triangle& t = mesh_.triangles[f];
            const Point2 a = uv(t[0]), b = uv(t[1]), c = uv(t[2]);
            const double area = orient2(a, b, c);
            if (!(area > 0)) continue;
            const double l0 = orient2(b, c, p) / area, l1 = orient2(c, a, p) / area, l2 = orient2(a, b, p) / area;
            constexpr double slack = -1e-7;
            if (l0 < slack || l1 < slack || l2 < slack) continue;
            // A point on a vertex or an edge takes that vertex's or edge's position exactly.
            const double s0 = std::max(l0, 0.0), s1 = std::max(l1, 0.0), s2 = std::max(l2, 0.0), sum = s0 + s1 + s2;
            Vec3f q;
            if (s0 == sum) {
                q = mesh_.positions[t[0]];
            } else if (s1 == sum) {
                q = mesh_.positions[t[1]];
            } else if (s2 == sum) {
                q = mesh_.positions[t[2]];
            } else {
                q = mesh_.positions[t[0]] * float(s0 / sum) + mesh_.positions[t[1]] * float(s1 / sum) +
                    mesh_.positions[t[2]] * float(s2 / sum);
            }
            const float w = dot(q - plane_.origin, plane_.normal);
            const float gap = std::fabs(w - w_near);
            if (gap < best_gap) best_gap = gap, best = Hit{f, q, w};
        }
        return best;
    }

private:
    std::array<double, 4> box_of(std::uint32_t f) const
    {
        const Triangle& t = mesh_.triangles[f];
        const Vec3f &a = local_[t[0]], &b = local_[t[1]], &c = local_[t[2]];
        return {double(std::min({a.x, b.x, c.x})), double(std::max({a.x, b.x, c.x})), double(std::min({a.y, b.y, c.y})),
                double(std::max({a.y, b.y, c.y}))};
    }

    const TriangleMesh& mesh_;
    LocalFrame plane_;
    std::vector<Vec3f> local_;
    std::vector<std::uint32_t> candidates_;
    Grid grid_;
};

/// The region a piece's boundary loops enclose, in the plane (even-odd rule over all loops).
class Footprint {
public:
    explicit Footprint(std::vector<std::vector<Point2>> loops) : loops_(std::move(loops))
    {
        for (std::uint32_t l = 0; l < loops_.size(); ++l)
            for (std::uint32_t i = 0; i < loops_[l].size(); ++i) {
                segments_.push_back({l, i});
                const Point2& p = loops_[l][i];
                bounds_[0] = std::min(bounds_[0], p[0]), bounds_[1] = std::max(bounds_[1], p[0]);
                bounds_[2] = std::min(bounds_[2], p[1]), bounds_[3] = std::max(bounds_[3], p[1]);
            }
        if (segments_.empty()) return;
        grid_ = Grid(bounds_[0], bounds_[1], bounds_[2], bounds_[3], segments_.size());
        for (std::uint32_t s = 0; s < segments_.size(); ++s) grid_.count(box_of(s));
        grid_.finish_counting();
        for (std::uint32_t s = 0; s < segments_.size(); ++s) grid_.place(s, box_of(s));
        // Rows for the point-in-polygon ray: the segments each horizontal band of cells meets.
        rows_ = Grid(bounds_[0], bounds_[1], bounds_[2], bounds_[3], segments_.size());
        for (std::uint32_t s = 0; s < segments_.size(); ++s) rows_.count(row_box(s));
        rows_.finish_counting();
        for (std::uint32_t s = 0; s < segments_.size(); ++s) rows_.place(s, row_box(s));
    }

    bool empty() const { return segments_.empty(); }
    const std::array<double, 4>& bounds() const { return bounds_; }
    double extent() const { return std::max(bounds_[1] - bounds_[0], bounds_[3] - bounds_[2]); }

    bool inside(const Point2& p) const
    {
        if (empty() || p[0] < bounds_[0] || p[0] > bounds_[1] || p[1] < bounds_[2] || p[1] > bounds_[3]) return false;
        bool in = false;
        // The band of p's row lists every segment whose v-range meets it (placed over the whole
        // width, so the first cell of the row holds them all).
        for (std::uint32_t s : rows_.cell_items(rows_.cell_of(bounds_[0], p[1]))) {
            const Point2 &a = start(s), &b = end(s);
            if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) in = !in;
        }
        return in;
    }

    /// The triangle (a, b, c) meets the footprint, or comes within `eps` of its border.
    bool overlaps(const Point2& a, const Point2& b, const Point2& c, double eps) const
    {
        if (empty()) return false;
        const std::array<double, 4> box{std::min({a[0], b[0], c[0]}) - eps, std::max({a[0], b[0], c[0]}) + eps,
                                        std::min({a[1], b[1], c[1]}) - eps, std::max({a[1], b[1], c[1]}) + eps};
        if (box[1] < bounds_[0] || box[0] > bounds_[1] || box[3] < bounds_[2] || box[2] > bounds_[3]) return false;
        if (inside(a) || inside(b) || inside(c)) return true;
        const double eps2 = eps * eps;
        const bool ccw = orient2(a, b, c) >= 0;
        bool found = false;
        grid_.for_cells(box, [&](std::size_t cell) {
            if (found) return;
            for (std::uint32_t s : grid_.cell_items(cell)) {
                const Point2 &p = start(s), &q = end(s);
                if (segments_cross(p, q, a, b) || segments_cross(p, q, b, c) || segments_cross(p, q, c, a)) return void(found = true);
                const bool in = ccw ? orient2(a, b, p) >= 0 && orient2(b, c, p) >= 0 && orient2(c, a, p) >= 0
                                    : orient2(a, b, p) <= 0 && orient2(b, c, p) <= 0 && orient2(c, a, p) <= 0;
                if (in) return void(found = true);
                if (segment_distance2(a, p, q) <= eps2 || segment_distance2(b, p, q) <= eps2 || segment_distance2(c, p, q) <= eps2)
                    return void(found = true);
            }
        });
        return found;
    }

private:
    struct Segment {
        std::uint32_t loop, index;
    };
    const Point2& start(std::uint32_t s) const { return loops_[segments_[s].loop][segments_[s].index]; }
    const Point2& end(std::uint32_t s) const
    {
        const auto& loop = loops_[segments_[s].loop];
        return loop[(segments_[s].index + 1) % loop.size()];
    }
    std::array<double, 4> box_of(std::uint32_t s) const
    {
        const Point2 &a = start(s), &b = end(s);
        return {std::min(a[0], b[0]), std::max(a[0], b[0]), std::min(a[1], b[1]), std::max(a[1], b[1])};
    }
    std::array<double, 4> row_box(std::uint32_t s) const
    {
        const std::array<double, 4> b = box_of(s);
        return {bounds_[0], bounds_[0], b[2], b[3]};
    }

    std::vector<std::vector<Point2>> loops_;
    std::vector<Segment> segments_;
    std::array<double, 4> bounds_{INFINITY, -INFINITY, INFINITY, -INFINITY};
    Grid grid_, rows_;
};

/// The candidate triangles connected (through shared vertices) to the seeds: the one surface
/// layer a piece is seated on, not a droplet above it in the same box.
std::vector<std::uint8_t> surface_layer(const TriangleMesh& mesh, const SurfaceProbe& probe, std::span<const std::uint32_t> seeds);

/// The layer triangle f is the surface the probe sees at its centroid from the base plane (w = 0):
/// where the layer folds over itself in projection (a drop joined to the pool by its neck), only the
/// sheet nearest to the base is the one a piece stands on; the others stay.
bool on_seated_sheet(const TriangleMesh& mesh, const SurfaceProbe& probe, std::uint32_t f, float tolerance);

} // namespace stsculpt::detail
