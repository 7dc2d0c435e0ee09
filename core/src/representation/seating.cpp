#include "stsculpt/representation/seating.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "insertion_detail.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/polygon_triangulation.h"
#include "stsculpt/geometry/topology.h"

namespace stsculpt {

namespace detail {

namespace {

/// An orthonormal frame at `origin` whose normal is `up`.
LocalFrame up_frame(const Vec3f& origin, const Vec3f& up)
{
    LocalFrame f;
    f.origin = origin;
    f.normal = sqrnorm(up) > 0 ? normalized(up) : Vec3f{0, 0, 1};
    const Vec3f axis = std::fabs(f.normal.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    f.tangent = normalized(axis - f.normal * dot(axis, f.normal));
    f.bitangent = cross(f.normal, f.tangent);
    return f;
}

Point2 uv_of(const Vec3f& local) { return {double(local.x), double(local.y)}; }

double orient2(const Point2& a, const Point2& b, const Point2& c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/// Squared distance from p to the segment ab.
double segment_distance2(const Point2& p, const Point2& a, const Point2& b)
{
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double l2 = dx * dx + dy * dy;
    double s = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0;
    s = std::clamp(s, 0.0, 1.0);
    const double ex = a[0] + s * dx - p[0], ey = a[1] + s * dy - p[1];
    return ex * ex + ey * ey;
}

bool segments_cross(const Point2& a, const Point2& b, const Point2& c, const Point2& d)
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

/// The layer triangle f is the surface the probe sees at its centroid from the base plane (w = 0):
/// where the layer folds over itself in projection (a drop joined to the pool by its neck), only the
/// sheet nearest to the base is the one a piece stands on; the others stay.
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

/// A piece ready to be seated: final positions, triangles and boundary loops (the piece on their
/// left, their vertices on the target surface).
struct Piece {
    std::vector<Vec3f> positions;
    std::vector<Triangle> triangles;
    std::vector<std::vector<std::uint32_t>> loops;
};

/// Takes out the layer's triangles under the piece's footprint, adds the piece and triangulates
/// the ring between them (see seating.h, step 3).
InsertionReport seat_piece(InsertionTarget& target, const SurfaceProbe& probe, const std::vector<std::uint8_t>& layer,
                           const Piece& piece, PieceMap* map)
{
    const TriangleMesh& mesh = target.mesh();
    const LocalFrame& plane = probe.plane();
    InsertionReport report;
    const std::size_t n = mesh.vertex_count();
    const auto offset = static_cast<std::uint32_t>(n);  // piece vertex i is n + i before compaction

    std::vector<std::vector<Point2>> polygons;
    for (const auto& loop : piece.loops) {
        auto& polygon = polygons.emplace_back();
        for (std::uint32_t v : loop) polygon.push_back(uv_of(plane.to_local(piece.positions[v])));
    }
    const Footprint footprint(polygons);
    const double eps = 1e-6 * std::max(footprint.extent(), 1e-30);
    // Slivers of the target (a membrane squeezed where a column stood) have no extent to compare
    // heights with: a thousandth of the footprint decides for them.
    const auto sheet_tolerance = float(1e-3 * footprint.extent());

    std::vector<std::uint8_t> removed(mesh.triangles.size(), 0), on_removed(n, 0);
    std::vector<DirectedEdge> removed_edges;
    for (std::uint32_t f : probe.candidates()) {
        if (!layer[f]) continue;
        const Triangle& t = mesh.triangles[f];
        if (!footprint.overlaps(probe.uv(t[0]), probe.uv(t[1]), probe.uv(t[2]), eps) || !on_seated_sheet(mesh, probe, f, sheet_tolerance))
            continue;
        removed[f] = 1;
        for (int c = 0; c < 3; ++c) {
            removed_edges.push_back({t[c], t[(c + 1) % 3]});
            on_removed[t[c]] = 1;
        }
    }
    // A triangle left among removed ones inside the footprint (a sliver the sheet test could not
    // place) goes too, so that the hole has no island the ring would have to go round.
    for (std::uint32_t f : probe.candidates()) {
        const Triangle& t = mesh.triangles[f];
        if (removed[f] || !layer[f] || !on_removed[t[0]] || !on_removed[t[1]] || !on_removed[t[2]]) continue;
        const Point2 a = probe.uv(t[0]), b = probe.uv(t[1]), c = probe.uv(t[2]);
        if (!footprint.inside({(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3})) continue;
        removed[f] = 1;
        for (int k = 0; k < 3; ++k) removed_edges.push_back({t[k], t[(k + 1) % 3]});
    }
    for (std::uint8_t r : on_removed) report.region_vertices += r;

    // The ring's border: the removed region's boundary edges (its side on their left), and the
    // piece's loops reversed (the ring lies outside the piece).
    std::sort(removed_edges.begin(), removed_edges.end());
    std::vector<DirectedEdge> ring_edges;
    for (const DirectedEdge& e : removed_edges)
        if (!std::binary_search(removed_edges.begin(), removed_edges.end(), DirectedEdge{e.second, e.first})) ring_edges.push_back(e);
    std::vector<std::vector<std::uint32_t>> ring_loops = chain_loops(std::move(ring_edges));
    for (const auto& loop : piece.loops) {
        auto& reversed = ring_loops.emplace_back();
        for (auto it = loop.rbegin(); it != loop.rend(); ++it) reversed.push_back(*it + offset);
    }
    std::vector<Point2> points(n + piece.positions.size());
    for (const auto& loop : ring_loops)
        for (std::uint32_t v : loop) points[v] = v < n ? probe.uv(v) : uv_of(plane.to_local(piece.positions[v - n]));

    // Outer borders (counter-clockwise) with the holes (clockwise: the piece, kept islands) that
    // lie inside them, each triangulated.
    std::vector<std::size_t> outers, holes;
    std::vector<double> areas(ring_loops.size());
    for (std::size_t i = 0; i < ring_loops.size(); ++i) {
        areas[i] = ring_loops[i].size() >= 3 ? signed_area2(points, ring_loops[i]) : 0;
        (areas[i] > 0 ? outers : holes).push_back(i);
    }
    auto contains = [&](std::size_t outer, const Point2& p) {
        bool in = false;
        const auto& loop = ring_loops[outer];
        for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
            const Point2 &a = points[loop[i]], &b = points[loop[j]];
            if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) in = !in;
        }
        return in;
    };
    std::vector<std::vector<std::size_t>> holes_of(ring_loops.size());
    std::vector<std::size_t> unplaced;
    for (std::size_t h : holes) {
        if (ring_loops[h].size() < 3) continue;
        std::size_t best = ring_loops.size();
        for (std::size_t o : outers)
            if (contains(o, points[ring_loops[h][0]]) && (best == ring_loops.size() || areas[o] < areas[best])) best = o;
        if (best == ring_loops.size()) {
            unplaced.push_back(h);
        } else {
            holes_of[best].push_back(h);
        }
    }
    std::vector<Triangle> seam;
    auto piece_loop_of = [&](std::size_t h) { return h >= ring_loops.size() - piece.loops.size(); };
    for (std::size_t o : outers) {
        std::vector<std::vector<std::uint32_t>> inner;
        for (std::size_t h : holes_of[o]) inner.push_back(ring_loops[h]);
        if (auto triangles = triangulate_polygon(points, ring_loops[o], inner)) {
            seam.insert(seam.end(), triangles->begin(), triangles->end());
            for (std::size_t h : holes_of[o]) report.stitched_loops += piece_loop_of(h);
            continue;
        }
        // The ring could not be triangulated in the plane: a strip from the piece's loop.
        if (holes_of[o].size() == 1 && piece_loop_of(holes_of[o][0])) {
            const std::size_t k = holes_of[o][0] - (ring_loops.size() - piece.loops.size());
            std::vector<std::uint32_t> loop;
            for (std::uint32_t v : piece.loops[k]) loop.push_back(v + offset);
            zip_loops(loop, ring_loops[o], [&](std::uint32_t v) { return v < n ? mesh.positions[v] : piece.positions[v - n]; }, seam);
            ++report.stitched_loops;
        } else {
            for (std::size_t h : holes_of[o]) report.open_loops += piece_loop_of(h);
        }
    }
    // A clockwise loop inside no outer one is the border of removed triangles that faced away in
    // projection (a fold at the footprint's edge): put a surface back over it, oriented as the
    // triangles it replaces.
    for (std::size_t h : unplaced) {
        if (piece_loop_of(h)) {
            ++report.open_loops;
            continue;
        }
        std::vector<std::uint32_t> reversed(ring_loops[h].rbegin(), ring_loops[h].rend());
        std::vector<Triangle> cap;
        if (auto triangles = triangulate_polygon(points, reversed)) {
            cap = std::move(*triangles);
        } else {
            for (std::size_t k = 1; k + 1 < reversed.size(); ++k) cap.push_back({reversed[0], reversed[k], reversed[k + 1]});
        }
        for (Triangle& t : cap) std::swap(t[1], t[2]);
        seam.insert(seam.end(), cap.begin(), cap.end());
        ++report.capped_holes;
    }

    // The result: the target's vertices still used (or never used), in their order, then the
    // piece's vertices.
    std::vector<std::uint8_t> used(n, 0), used_before(n, 0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        for (std::uint32_t v : mesh.triangles[f]) {
            used_before[v] = 1;
            if (!removed[f]) used[v] = 1;
        }
    for (const Triangle& t : seam)
        for (std::uint32_t v : t)
            if (v < n) used[v] = 1;
    PieceMap local_map;
    PieceMap& m = map ? *map : local_map;
    m.target_to_result.assign(n, absent);
    TriangleMesh result;
    result.positions.reserve(n + piece.positions.size());
    for (std::uint32_t v = 0; v < n; ++v) {
        if (used_before[v] && !used[v]) {
            ++report.removed_vertices;
            continue;
        }
        m.target_to_result[v] = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(mesh.positions[v]);
    }
    m.part_to_result.resize(piece.positions.size());
    for (std::uint32_t i = 0; i < piece.positions.size(); ++i) {
        m.part_to_result[i] = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(piece.positions[i]);
    }
    report.moved_vertices = piece.positions.size();
    auto remap = [&](std::uint32_t v) { return v < n ? m.target_to_result[v] : m.part_to_result[v - n]; };
    result.triangles.reserve(mesh.triangles.size() + piece.triangles.size() + seam.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        if (!removed[f]) result.triangles.push_back({remap(mesh.triangles[f][0]), remap(mesh.triangles[f][1]), remap(mesh.triangles[f][2])});
    for (const Triangle& t : piece.triangles) result.triangles.push_back({m.part_to_result[t[0]], m.part_to_result[t[1]], m.part_to_result[t[2]]});
    for (const Triangle& t : seam)
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) result.triangles.push_back({remap(t[0]), remap(t[1]), remap(t[2])});
    report.seam_triangles = seam.size();
    target.replace_mesh(std::move(result));
    return report;
}

/// A relative mesh frame placed over the target: the probe, the surface points under its base,
/// the layer they lie on and the target's footprint normal.
struct Seating {
    std::vector<Vec3f> base;  ///< placed base points
    std::optional<SurfaceProbe> probe;
    std::vector<std::optional<SurfaceProbe::Hit>> hits;
    std::vector<std::uint8_t> layer;
    Vec3f normal{};  ///< the target's footprint normal
};

Seating prepare_seating(const TriangleMesh& mesh, const ClipFrame& frame, const Placement& placement)
{
    if (frame.kind != RepresentationKind::relative_mesh) throw UsageError("seating: not a relative mesh frame");
    if (frame.base_positions.size() != frame.mesh.vertex_count())
        throw UsageError("seating: one base position per vertex expected");
    Seating s;
    const LocalFrame plane = up_frame(placement.apply(placement.pivot), placement.placed_up());
    s.base.reserve(frame.base_positions.size());
    std::array<double, 4> rect{INFINITY, -INFINITY, INFINITY, -INFINITY};
    float min_w = INFINITY, max_w = -INFINITY;
    BoundingBox placed_box;
    for (std::size_t i = 0; i < frame.base_positions.size(); ++i) {
        s.base.push_back(placement.apply(frame.base_positions[i]));
        placed_box.add(placement.apply(frame.mesh.positions[i]));
        const Vec3f l = plane.to_local(s.base.back());
        rect = {std::min(rect[0], double(l.x)), std::max(rect[1], double(l.x)), std::min(rect[2], double(l.y)), std::max(rect[3], double(l.y))};
        min_w = std::min(min_w, l.z), max_w = std::max(max_w, l.z);
    }
    s.normal = plane.normal;
    if (s.base.empty() || mesh.vertex_count() == 0) return s;
    // The surface may lie up to a feature's size above or below the placed base.
    const float reach = placed_box.diagonal();
    s.probe.emplace(mesh, plane, rect, min_w - reach, max_w + reach);
    s.hits.resize(s.base.size());
    std::vector<std::uint32_t> seeds;
    for (std::size_t i = 0; i < s.base.size(); ++i) {
        const Vec3f l = plane.to_local(s.base[i]);
        s.hits[i] = s.probe->hit(l.x, l.y, l.z);
        if (s.hits[i]) seeds.push_back(s.hits[i]->triangle);
    }
    std::sort(seeds.begin(), seeds.end());
    seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
    s.layer = surface_layer(mesh, *s.probe, seeds);

    std::vector<std::vector<Point2>> polygons;
    for (const auto& loop : frame.boundary_loops) {
        auto& polygon = polygons.emplace_back();
        for (std::uint32_t v : loop) polygon.push_back(uv_of(plane.to_local(s.base[v])));
    }
    const Footprint footprint(std::move(polygons));
    Vec3f sum{};
    for (std::uint32_t f : s.probe->candidates()) {
        if (!s.layer[f]) continue;
        const Triangle& t = mesh.triangles[f];
        const Vec3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
        const Vec3f centroid = plane.to_local((a + b + c) / 3.0f);
        if (footprint.inside({centroid.x, centroid.y}) && on_seated_sheet(mesh, *s.probe, f, float(1e-3 * footprint.extent())))
            sum += cross(b - a, c - a);
    }
    if (sqrnorm(sum) > 0) s.normal = normalized(sum);
    return s;
}

} // namespace

InsertionReport seat_relative(InsertionTarget& target, const ClipFrame& frame, const Placement& placement, float weight,
                              PieceMap* map)
{
    if (!std::isfinite(weight)) throw UsageError("insertion weight must be finite");
    if (target.mesh().vertex_count() == 0) throw UsageError("the target frame has no vertices");
    for (const auto& loop : frame.boundary_loops)
        for (std::uint32_t v : loop)
            if (v >= frame.mesh.vertex_count()) throw UsageError("insert_relative_mesh: a boundary loop index is out of range");
    const Seating s = prepare_seating(target.mesh(), frame, placement);
    const Vec3f source_normal = placement.apply_normal(frame.base_normal);
    const Quat turn = source_normal == s.normal ? Quat{} : rotation_between(source_normal, s.normal);

    Piece piece;
    piece.positions.resize(frame.mesh.vertex_count());
    float largest_offset = 0;
    for (std::size_t i = 0; i < piece.positions.size(); ++i) {
        const Vec3f surface = s.hits[i] ? s.hits[i]->point : s.base[i];
        const Vec3f offset = frame.mesh.positions[i] - frame.base_positions[i];
        piece.positions[i] = offset == Vec3f{} ? surface : surface + turn.rotate(placement.apply_direction(offset)) * weight;
        largest_offset = std::max(largest_offset, distance(piece.positions[i], surface));
    }
    piece.triangles = frame.mesh.triangles;
    piece.loops = frame.boundary_loops;
    if (placement.mirrors()) {
        for (Triangle& t : piece.triangles) std::swap(t[1], t[2]);
        for (auto& loop : piece.loops) std::reverse(loop.begin(), loop.end());
    }
    InsertionReport report = seat_piece(target, *s.probe, s.layer, piece, map);
    report.max_displacement = largest_offset;
    return report;
}

} // namespace detail

InsertionReport insert_relative_mesh(InsertionTarget& target, const ClipFrame& frame, const Placement& placement, float weight)
{
    return detail::seat_relative(target, frame, placement, weight, nullptr);
}

Vec3f footprint_normal(const InsertionTarget& target, const ClipFrame& frame, const Placement& placement)
{
    return detail::prepare_seating(target.mesh(), frame, placement).normal;
}

void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement, InsertionReport* report)
{
    InsertionReport unreported;
    InsertionReport& r = report ? *report : unreported;
    TriangleMesh placed;
    placed.positions.reserve(piece.positions.size());
    for (const Vec3f& p : piece.positions) placed.positions.push_back(placement.apply(p));
    placed.triangles = piece.triangles;
    // A mirroring scale (odd number of negative factors) flips orientation: keep normals outward.
    if (placement.mirrors())
        for (Triangle& t : placed.triangles) std::swap(t[1], t[2]);
    r.moved_vertices = placed.vertex_count();
    if (placed.vertex_count() == 0 || target.mesh().vertex_count() == 0) return target.append(placed);

    // Which vertices are under the target surface, seen along the placed up axis.
    const LocalFrame plane = detail::up_frame(placement.apply(placement.pivot), placement.placed_up());
    std::array<double, 4> rect{INFINITY, -INFINITY, INFINITY, -INFINITY};
    float min_w = INFINITY, max_w = -INFINITY;
    std::vector<Vec3f> local(placed.vertex_count());
    for (std::size_t i = 0; i < local.size(); ++i) {
        local[i] = plane.to_local(placed.positions[i]);
        rect = {std::min(rect[0], double(local[i].x)), std::max(rect[1], double(local[i].x)), std::min(rect[2], double(local[i].y)),
                std::max(rect[3], double(local[i].y))};
        min_w = std::min(min_w, local[i].z), max_w = std::max(max_w, local[i].z);
    }
    const detail::SurfaceProbe probe(target.mesh(), plane, rect, min_w, max_w);
    if (probe.candidates().empty()) return target.append(placed);
    std::vector<std::uint8_t> submerged(local.size(), 0);
    std::size_t below = 0;
    for (std::size_t i = 0; i < local.size(); ++i) {
        const auto hit = probe.hit(local[i].x, local[i].y, local[i].z);
        submerged[i] = hit && local[i].z < hit->w;
        below += submerged[i];
    }
    if (below == 0) return target.append(placed);

    // The part above the surface, its new border snapped onto the surface, seated.
    detail::Piece cap;
    std::vector<std::uint32_t> index(placed.vertex_count(), detail::absent);
    TriangleMesh above;
    for (const Triangle& t : placed.triangles) {
        if (submerged[t[0]] || submerged[t[1]] || submerged[t[2]]) continue;
        Triangle kept;
        for (int c = 0; c < 3; ++c) {
            if (index[t[c]] == detail::absent) {
                index[t[c]] = static_cast<std::uint32_t>(above.positions.size());
                above.positions.push_back(placed.positions[t[c]]);
            }
            kept[c] = index[t[c]];
        }
        above.triangles.push_back(kept);
    }
    if (above.triangles.empty()) return;  // wholly under the surface: the union adds nothing
    cap.loops = boundary_loops(above);
    std::vector<std::uint32_t> seeds;
    for (const auto& loop : cap.loops)
        for (std::uint32_t v : loop) {
            const Vec3f l = plane.to_local(above.positions[v]);
            if (const auto hit = probe.hit(l.x, l.y, l.z)) {
                above.positions[v] = hit->point;
                seeds.push_back(hit->triangle);
            }
        }
    std::sort(seeds.begin(), seeds.end());
    seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
    cap.positions = std::move(above.positions);
    cap.triangles = std::move(above.triangles);
    const std::vector<std::uint8_t> layer = detail::surface_layer(target.mesh(), probe, seeds);
    const std::size_t appended = cap.positions.size();
    r = detail::seat_piece(target, probe, layer, cap, nullptr);
    r.moved_vertices = appended;
}

} // namespace stsculpt
