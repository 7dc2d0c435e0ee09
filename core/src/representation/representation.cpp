#include "stsculpt/representation/representation.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "stsculpt/error.h"

namespace stsculpt {

MeshPart extract_part(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::span<const std::int32_t> labels,
                      std::int32_t component)
{
    if (labels.size() != frame.vertex_count()) throw UsageError("extract_part: one label per frame vertex expected");
    MeshPart part;
    constexpr std::uint32_t absent = ~0u;
    std::vector<std::uint32_t> local(frame.vertex_count(), absent);
    std::vector<Triangle> faces;
    for (const Triangle& t : frame.triangles)
        if (labels[t[0]] == component && labels[t[1]] == component && labels[t[2]] == component) faces.push_back(t);
    for (const Triangle& t : faces)
        for (std::uint32_t v : t) local[v] = 0;
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
        if (local[v] == 0) {
            local[v] = static_cast<std::uint32_t>(part.source_vertex.size());
            part.source_vertex.push_back(v);
            part.mesh.positions.push_back(frame.positions[v]);
        }
    part.mesh.triangles.reserve(faces.size());
    for (const Triangle& t : faces) part.mesh.triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});

    part.fixed.assign(part.source_vertex.size(), 0);
    for (std::size_t i = 0; i < part.source_vertex.size(); ++i)
        for (std::uint32_t w : adjacency.neighbors_of(part.source_vertex[i]))
            if (labels[w] != component || local[w] == absent) {
                part.fixed[i] = 1;
                break;
            }
    // Boundary edges of the part's own triangles (an open mesh, or faces the part lacks): an edge
    // used by one part face. Counted through each vertex's sorted incident edges.
    std::vector<std::pair<std::uint64_t, int>> edges;
    edges.reserve(part.mesh.triangles.size() * 3);
    for (const Triangle& t : part.mesh.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = std::min(t[c], t[(c + 1) % 3]), b = std::max(t[c], t[(c + 1) % 3]);
            edges.push_back({(std::uint64_t(a) << 32) | b, 1});
        }
    std::sort(edges.begin(), edges.end());
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j].first == edges[i].first) ++j;
        if (j - i == 1) {
            part.fixed[edges[i].first >> 32] = 1;
            part.fixed[edges[i].first & 0xffffffffu] = 1;
        }
        i = j;
    }
    return part;
}

namespace {

/// Fills the holes of the vertex set labelled `component` (see feature_part).
void fill_holes(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::vector<std::int32_t>& labels, std::int32_t component)
{
    // The component's extent across the normal of its area: a crater may lie deeper than its rim.
    Vec3f area{};
    for (const Triangle& t : frame.triangles)
        if (labels[t[0]] == component && labels[t[1]] == component && labels[t[2]] == component)
            area += cross(frame.positions[t[1]] - frame.positions[t[0]], frame.positions[t[2]] - frame.positions[t[0]]);
    const Vec3f axis = sqrnorm(area) > 0 ? normalized(area) : Vec3f{0, 0, 1};
    const Vec3f helper = std::fabs(axis.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    const Vec3f tu = normalized(helper - axis * dot(helper, axis)), tv = cross(axis, tu);
    float min_u = INFINITY, max_u = -INFINITY, min_v = INFINITY, max_v = -INFINITY;
    std::size_t members = 0;
    for (std::size_t v = 0; v < labels.size(); ++v)
        if (labels[v] == component) {
            const float u = dot(frame.positions[v], tu), w = dot(frame.positions[v], tv);
            min_u = std::min(min_u, u), max_u = std::max(max_u, u), min_v = std::min(min_v, w), max_v = std::max(max_v, w);
            ++members;
        }
    const float slack = 0.01f * std::hypot(max_u - min_u, max_v - min_v);
    auto within = [&](const Vec3f& p) {
        const float u = dot(p, tu), w = dot(p, tv);
        return u >= min_u - slack && u <= max_u + slack && w >= min_v - slack && w <= max_v + slack;
    };
    // Pieces of other vertices next to the component, each grown until it leaves the box or gets
    // too large; the ones that do neither are holes.
    enum : std::uint8_t { unseen = 0, hole = 1, open = 2 };
    std::vector<std::uint8_t> state(frame.vertex_count(), unseen);
    std::vector<std::uint32_t> piece, filled;
    const std::size_t largest_hole = 8 * members;
    for (std::size_t v = 0; v < labels.size(); ++v) {
        if (labels[v] != component) continue;
        for (std::uint32_t seed : adjacency.neighbors_of(std::uint32_t(v))) {
            if (labels[seed] == component || state[seed] != unseen) continue;
            state[seed] = hole;
            piece.assign(1, seed);
            bool enclosed = within(frame.positions[seed]);
            for (std::size_t q = 0; q < piece.size() && enclosed; ++q)
                for (std::uint32_t w : adjacency.neighbors_of(piece[q])) {
                    if (labels[w] == component || state[w] == hole) continue;
                    if (state[w] == open || !within(frame.positions[w]) || piece.size() >= largest_hole) {
                        enclosed = false;
                        break;
                    }
                    state[w] = hole;
                    piece.push_back(w);
                }
            for (std::uint32_t w : piece) {
                if (!enclosed) state[w] = open;
                else filled.push_back(w);
            }
        }
    }
    for (std::uint32_t w : filled) labels[w] = component;
}

/// Whether a part's border lies on the surface it stands on: seen along the normal of the area
/// its loops enclose, no loop crosses itself, no triangle of the part with two corners on the
/// border is steeper than 60 degrees or faces down, and the frame's normals at the border vertices
/// lean from that axis by less than 30 degrees on average (a border up the side of a drop or a
/// wall fails all three).
bool border_seats(const TriangleMesh& frame, const MeshPart& part)
{
    const auto loops = boundary_loops(part.mesh);
    Vec3f area{};
    for (const auto& loop : loops)
        for (std::size_t i = 0; i < loop.size(); ++i)
            area += cross(part.mesh.positions[loop[i]], part.mesh.positions[loop[(i + 1) % loop.size()]]);
    if (loops.empty() || !(sqrnorm(area) > 0)) return true;
    const Vec3f axis = normalized(area);
    const Vec3f helper = std::fabs(axis.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    const Vec3f tu = normalized(helper - axis * dot(helper, axis)), tv = cross(axis, tu);
    auto orient = [](const std::array<float, 2>& a, const std::array<float, 2>& b, const std::array<float, 2>& c) {
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    };
    std::vector<std::uint8_t> on_border(frame.vertex_count(), 0);
    for (const auto& loop : loops) {
        std::vector<std::array<float, 2>> q;
        for (std::uint32_t v : loop) {
            q.push_back({dot(part.mesh.positions[v], tu), dot(part.mesh.positions[v], tv)});
            on_border[part.source_vertex[v]] = 1;
        }
        const std::size_t n = q.size();
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = i + 2; j < n; ++j) {
                if (i == 0 && j == n - 1) continue;
                const auto &a = q[i], &b = q[(i + 1) % n], &c = q[j], &d = q[(j + 1) % n];
                if ((orient(a, b, c) > 0) != (orient(a, b, d) > 0) && (orient(c, d, a) > 0) != (orient(c, d, b) > 0)) return false;
            }
    }
    // A triangle of the part with two corners on the border would stand on its edge once seated
    // (the border is laid on the target surface): none may be steeper than 60 degrees.
    for (const Triangle& t : part.mesh.triangles) {
        const int corners = int(on_border[part.source_vertex[t[0]]]) + int(on_border[part.source_vertex[t[1]]]) +
                            int(on_border[part.source_vertex[t[2]]]);
        if (corners < 2) continue;
        const Vec3f n = cross(part.mesh.positions[t[1]] - part.mesh.positions[t[0]], part.mesh.positions[t[2]] - part.mesh.positions[t[0]]);
        if (dot(n, axis) < 0.5f * norm(n)) return false;
    }
    std::vector<Vec3f> normals(frame.vertex_count());
    for (const Triangle& t : frame.triangles)
        if (on_border[t[0]] || on_border[t[1]] || on_border[t[2]]) {
            const Vec3f n = cross(frame.positions[t[1]] - frame.positions[t[0]], frame.positions[t[2]] - frame.positions[t[0]]);
            for (std::uint32_t v : t) normals[v] += n;
        }
    double lean = 0;
    std::size_t count = 0;
    for (std::size_t v = 0; v < frame.vertex_count(); ++v)
        if (on_border[v]) {
            lean += std::fabs(dot(normalized(normals[v]), axis));
            ++count;
        }
    return lean >= 0.866 * double(count);
}

} // namespace

namespace {

/// The convex hull of 2D points (Andrew's monotone chain), counter-clockwise.
std::vector<std::array<float, 2>> convex_hull(std::vector<std::array<float, 2>> points)
{
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    if (points.size() < 3) return points;
    auto cross2 = [](const std::array<float, 2>& o, const std::array<float, 2>& a, const std::array<float, 2>& b) {
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    };
    std::vector<std::array<float, 2>> hull(2 * points.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        while (k >= 2 && cross2(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
        hull[k++] = points[i];
    }
    for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
        while (k >= lower && cross2(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
        hull[k++] = points[i];
    }
    hull.resize(k - 1);
    return hull;
}

/// The frame vertices that, seen along the normal of the area of one connected piece of the
/// component (`members`), lie inside the piece's convex hull, on its sheet (no face around them
/// looking down, no deeper than a quarter of the hull's width below the piece) and joined to it
/// through such vertices; none when that would take more than 8 times the piece's vertices (a
/// ring along the walls encloses the whole pool).
std::vector<std::uint32_t> piece_hull(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::span<const std::int32_t> labels,
                                      std::int32_t component, std::span<const std::uint32_t> members)
{
    std::vector<std::uint8_t> member(frame.vertex_count(), 0);
    for (std::uint32_t v : members) member[v] = 1;
    Vec3f area{};
    double magnitude = 0;
    for (const Triangle& t : frame.triangles)
        if (member[t[0]] && member[t[1]] && member[t[2]]) {
            const Vec3f n = cross(frame.positions[t[1]] - frame.positions[t[0]], frame.positions[t[2]] - frame.positions[t[0]]);
            area += n;
            magnitude += norm(n);
        }
    // A closed-looking piece has no clear normal: the world's +z is the up of liquid caches.
    const Vec3f axis = norm(area) > 0.2 * magnitude ? normalized(area) : Vec3f{0, 0, 1};
    const Vec3f helper = std::fabs(axis.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    const Vec3f tu = normalized(helper - axis * dot(helper, axis)), tv = cross(axis, tu);
    auto project = [&](std::uint32_t v) { return std::array<float, 2>{dot(frame.positions[v], tu), dot(frame.positions[v], tv)}; };
    std::vector<std::array<float, 2>> points;
    for (std::uint32_t v : members) points.push_back(project(v));
    const std::vector<std::array<float, 2>> hull = convex_hull(std::move(points));
    if (hull.size() < 3) return {};
    float extent = 0;
    for (const auto& p : hull) extent = std::max({extent, std::fabs(p[0] - hull[0][0]), std::fabs(p[1] - hull[0][1])});
    const float slack = 1e-4f * extent;
    auto inside = [&](const std::array<float, 2>& p) {
        for (std::size_t i = 0; i < hull.size(); ++i) {
            const auto& a = hull[i];
            const auto& b = hull[(i + 1) % hull.size()];
            const float ex = b[0] - a[0], ey = b[1] - a[1];
            if (ex * (p[1] - a[1]) - ey * (p[0] - a[0]) < -slack * std::hypot(ex, ey)) return false;
        }
        return true;
    };
    // Only the sheet the component lies on: not down a tank's wall to its floor. A vertex joins
    // when no face around it looks down along the axis and it lies no deeper below the component
    // than a quarter of the hull's width (a crater's floor does, the tank's floor does not).
    float low = INFINITY;
    for (std::uint32_t v : members) low = std::min(low, dot(frame.positions[v], axis));
    const float deepest = low - 0.25f * extent;
    std::vector<std::uint8_t> faces_down(frame.vertex_count(), 0);
    for (const Triangle& t : frame.triangles) {
        const Vec3f n = cross(frame.positions[t[1]] - frame.positions[t[0]], frame.positions[t[2]] - frame.positions[t[0]]);
        if (dot(n, axis) < -0.5f * norm(n))
            for (std::uint32_t v : t) faces_down[v] = 1;
    }
    std::vector<std::uint8_t> seen(frame.vertex_count(), 0);
    std::vector<std::uint32_t> added, queue(members.begin(), members.end());
    for (std::uint32_t v : members) seen[v] = 1;
    const std::size_t limit = 8 * members.size();
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t w : adjacency.neighbors_of(queue[q])) {
            if (seen[w]) continue;
            seen[w] = 1;
            if (labels[w] == component || !inside(project(w)) || faces_down[w] || dot(frame.positions[w], axis) < deepest) continue;
            added.push_back(w);
            queue.push_back(w);
            if (added.size() > limit) return {};
        }
    return added;
}

/// Adds to the component what each of its connected pieces encloses (piece_hull): a piece of
/// one feature does not take the pool between it and another selected feature's piece.
void fill_hull(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::vector<std::int32_t>& labels, std::int32_t component)
{
    std::vector<std::uint8_t> seen(frame.vertex_count(), 0);
    std::vector<std::uint32_t> added;
    for (std::uint32_t seed = 0; seed < labels.size(); ++seed) {
        if (labels[seed] != component || seen[seed]) continue;
        std::vector<std::uint32_t> piece{seed};
        seen[seed] = 1;
        for (std::size_t q = 0; q < piece.size(); ++q)
            for (std::uint32_t w : adjacency.neighbors_of(piece[q]))
                if (labels[w] == component && !seen[w]) {
                    seen[w] = 1;
                    piece.push_back(w);
                }
        const std::vector<std::uint32_t> enclosed = piece_hull(frame, adjacency, labels, component, piece);
        added.insert(added.end(), enclosed.begin(), enclosed.end());
    }
    for (std::uint32_t w : added) labels[w] = component;
}

} // namespace

namespace {

/// The part with one more ring of the frame's vertices around it (and the holes that closes).
MeshPart grow_ring(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::vector<std::int32_t>& grown, std::int32_t component,
                   const MeshPart& part)
{
    std::vector<std::uint32_t> next;
    for (std::uint32_t v : part.source_vertex)
        for (std::uint32_t w : adjacency.neighbors_of(v))
            if (grown[w] != component) next.push_back(w);
    for (std::uint32_t w : next) grown[w] = component;
    fill_holes(frame, adjacency, grown, component);
    return extract_part(frame, adjacency, grown, component);
}

/// The axis a part stands along: the normal of the area its loops enclose (+z without loops).
Vec3f part_axis(const MeshPart& part, const std::vector<std::vector<std::uint32_t>>& loops)
{
    Vec3f area{};
    for (const auto& loop : loops)
        for (std::size_t i = 0; i < loop.size(); ++i)
            area += cross(part.mesh.positions[loop[i]], part.mesh.positions[loop[(i + 1) % loop.size()]]);
    return sqrnorm(area) > 0 ? normalized(area) : Vec3f{0, 0, 1};
}

/// The part with the one-rings of its pinch vertices added (at most 4 times): a vertex where two
/// boundary loops meet, or one loop passes twice (a triangle hanging from the rest by a corner),
/// has no single way round it for a seam to follow.
MeshPart heal_pinches(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::vector<std::int32_t>& grown, std::int32_t component,
                      MeshPart part)
{
    for (int round = 0; round < 4; ++round) {
        std::vector<std::uint8_t> seen(part.mesh.vertex_count(), 0);
        std::vector<std::uint32_t> pinches;
        for (const auto& loop : boundary_loops(part.mesh))
            for (std::uint32_t v : loop) {
                if (seen[v] == 1) pinches.push_back(part.source_vertex[v]);
                seen[v] = std::uint8_t(std::min(2, seen[v] + 1));
            }
        if (pinches.empty()) return part;
        for (std::uint32_t v : pinches)
            for (std::uint32_t w : adjacency.neighbors_of(v)) grown[w] = component;
        fill_holes(frame, adjacency, grown, component);
        part = extract_part(frame, adjacency, grown, component);
    }
    return part;
}

/// The calm surface of a frame: a plane through the median height of its vertices whose surface
/// faces within 2.5 degrees of its normal, the mean of theirs, starting from the vertices facing
/// within 10 degrees of `axis` (a part's axis leans a little from the pool it stands on); nullopt
/// unless a tenth of the frame faces so (an ocean has no flat level).
struct CalmPlane {
    Vec3f normal;
    float level = 0;
};
std::optional<CalmPlane> calm_plane(const TriangleMesh& frame, const Vec3f& axis)
{
    std::vector<Vec3f> normals(frame.vertex_count());
    for (const Triangle& t : frame.triangles) {
        const Vec3f n = cross(frame.positions[t[1]] - frame.positions[t[0]], frame.positions[t[2]] - frame.positions[t[0]]);
        for (std::uint32_t v : t) normals[v] += n;
    }
    for (Vec3f& n : normals)
        if (sqrnorm(n) > 0) n = normalized(n);
    Vec3f calm = axis;
    std::vector<float> heights;
    for (const float within : {0.985f, 0.999f}) {
        Vec3f sum{};
        heights.clear();
        for (std::size_t v = 0; v < frame.vertex_count(); ++v)
            if (dot(normals[v], calm) > within) {
                sum += normals[v];
                heights.push_back(dot(frame.positions[v], calm));
            }
        if (heights.size() * 10 < frame.vertex_count() || !(sqrnorm(sum) > 0)) return std::nullopt;
        if (within < 0.999f) calm = normalized(sum);
    }
    std::nth_element(heights.begin(), heights.begin() + std::ptrdiff_t(heights.size() / 2), heights.end());
    return CalmPlane{calm, heights[heights.size() / 2]};
}

} // namespace

MeshPart feature_part(const TriangleMesh& frame, const VertexAdjacency& adjacency, std::span<const std::int32_t> labels,
                      std::int32_t component)
{
    if (labels.size() != frame.vertex_count()) throw UsageError("feature_part: one label per frame vertex expected");
    std::vector<std::int32_t> grown(labels.begin(), labels.end());
    fill_hull(frame, adjacency, grown, component);
    fill_holes(frame, adjacency, grown, component);
    MeshPart part = extract_part(frame, adjacency, grown, component);
    // Toward the surface the part stands on: until the border lies on it...
    constexpr int max_rings = 8;
    for (int ring = 0; ring < max_rings && !border_seats(frame, part); ++ring) part = grow_ring(frame, adjacency, grown, component, part);
    // ...and down the swell the feature raises around it (or up the trough it digs) until the
    // border is at the frame's calm level: what the feature moved comes with it.
    if (part.mesh.triangles.empty()) return part;
    const std::optional<CalmPlane> calm = calm_plane(frame, part_axis(part, boundary_loops(part.mesh)));
    if (!calm) return heal_pinches(frame, adjacency, grown, component, std::move(part));
    const float tolerance = 0.0025f * part.mesh.bounding_box().diagonal();
    auto border_off_level = [&](const MeshPart& p) {
        double sum = 0;
        std::size_t count = 0;
        for (const auto& loop : boundary_loops(p.mesh))
            for (std::uint32_t v : loop) sum += dot(p.mesh.positions[v], calm->normal), ++count;
        return count ? std::fabs(float(sum / double(count)) - calm->level) : 0.0f;
    };
    constexpr int max_settle_rings = 8;
    for (int ring = 0; ring < max_settle_rings && border_off_level(part) > tolerance; ++ring) {
        std::vector<std::int32_t> trial = grown;
        MeshPart next = grow_ring(frame, adjacency, trial, component, part);
        if (next.source_vertex.size() == part.source_vertex.size() || !border_seats(frame, next)) break;
        part = std::move(next);
        grown = std::move(trial);
    }
    return heal_pinches(frame, adjacency, grown, component, std::move(part));
}

std::vector<Vec3f> feature_base(const TriangleMesh& frame, const MeshPart& part)
{
    if (part.fixed.size() != part.mesh.vertex_count()) throw UsageError("feature_base: one fixed flag per part vertex expected");
    const std::optional<CalmPlane> calm =
        part.mesh.triangles.empty() ? std::nullopt : calm_plane(frame, part_axis(part, boundary_loops(part.mesh)));
    std::vector<Vec3f> base = smooth_interior(part.mesh, part.fixed);
    if (!calm) return base;
    // Rings from the border, through the part's own edges.
    const VertexAdjacency adjacency = vertex_adjacency(part.mesh);
    constexpr int far = std::numeric_limits<int>::max();
    std::vector<int> ring(part.mesh.vertex_count(), far);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t v = 0; v < part.mesh.vertex_count(); ++v)
        if (part.fixed[v]) {
            ring[v] = 0;
            queue.push_back(v);
        }
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t w : adjacency.neighbors_of(queue[q]))
            if (ring[w] == far) {
                ring[w] = ring[queue[q]] + 1;
                queue.push_back(w);
            }
    for (std::size_t v = 0; v < base.size(); ++v) {
        const float weight = ring[v] == far ? 1.0f : std::min(1.0f, float(ring[v]) / float(base_blend_rings));
        base[v] -= calm->normal * (weight * (dot(base[v], calm->normal) - calm->level));
    }
    return base;
}

std::vector<Vec3f> smooth_interior(const TriangleMesh& mesh, const VertexMask& fixed)
{
    const std::size_t n = mesh.vertex_count();
    if (fixed.size() != n) throw UsageError("smooth_interior: one fixed flag per vertex expected");
    std::vector<Vec3f> result = mesh.positions;
    const VertexAdjacency adjacency = vertex_adjacency(mesh);

    // Free vertices whose connected piece reaches a fixed vertex: the others keep their positions.
    std::vector<std::uint8_t> anchored(n, 0);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t v = 0; v < n; ++v)
        if (fixed[v]) {
            anchored[v] = 1;
            queue.push_back(v);
        }
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t w : adjacency.neighbors_of(queue[q]))
            if (!anchored[w]) {
                anchored[w] = 1;
                queue.push_back(w);
            }
    std::vector<std::int32_t> unknown(n, -1);
    int count = 0;
    for (std::uint32_t v = 0; v < n; ++v)
        if (!fixed[v] && anchored[v]) unknown[v] = count++;
    if (count == 0) return result;

    // deg(v) x_v - sum_{free w} x_w = sum_{fixed w} p_w: symmetric positive definite on each
    // anchored piece.
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(count, 3);
    for (std::uint32_t v = 0; v < n; ++v) {
        const int row = unknown[v];
        if (row < 0) continue;
        const auto neighbours = adjacency.neighbors_of(v);
        entries.emplace_back(row, row, double(neighbours.size()));
        for (std::uint32_t w : neighbours) {
            if (unknown[w] >= 0) {
                entries.emplace_back(row, unknown[w], -1.0);
            } else {
                rhs(row, 0) += mesh.positions[w].x;
                rhs(row, 1) += mesh.positions[w].y;
                rhs(row, 2) += mesh.positions[w].z;
            }
        }
    }
    Eigen::SparseMatrix<double> laplacian(count, count);
    laplacian.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
    if (solver.info() != Eigen::Success) throw Error("smooth_interior: the Laplace system could not be factorised");
    const Eigen::MatrixXd x = solver.solve(rhs);
    for (std::uint32_t v = 0; v < n; ++v)
        if (unknown[v] >= 0) {
            const int r = unknown[v];
            result[v] = {float(x(r, 0)), float(x(r, 1)), float(x(r, 2))};
        }
    return result;
}

LocalFrame fit_local_frame(const TriangleMesh& smoothed)
{
    LocalFrame frame;
    double area = 0;
    Vec3f centre{}, normal_sum{};
    for (const Triangle& t : smoothed.triangles) {
        const Vec3f& a = smoothed.positions[t[0]];
        const Vec3f& b = smoothed.positions[t[1]];
        const Vec3f& c = smoothed.positions[t[2]];
        const Vec3f n = cross(b - a, c - a);
        const float w = 0.5f * norm(n);
        area += w;
        centre += (a + b + c) * (w / 3.0f);
        normal_sum += n;
    }
    if (area > 0) {
        frame.origin = centre / float(area);
    } else {
        for (const Vec3f& p : smoothed.positions) frame.origin += p;
        if (!smoothed.positions.empty()) frame.origin = frame.origin / float(smoothed.positions.size());
    }
    frame.normal = sqrnorm(normal_sum) > 0 ? normalized(normal_sum) : Vec3f{0, 0, 1};
    const Vec3f axis = std::fabs(frame.normal.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    frame.tangent = normalized(axis - frame.normal * dot(axis, frame.normal));
    frame.bitangent = cross(frame.normal, frame.tangent);
    for (const Vec3f& p : smoothed.positions) {
        const Vec3f l = frame.to_local(p);
        frame.half_u = std::max(frame.half_u, std::fabs(l.x));
        frame.half_v = std::max(frame.half_v, std::fabs(l.y));
    }
    return frame;
}

std::array<std::uint32_t, 2> stamp_resolution(const TriangleMesh& smoothed, const LocalFrame& frame,
                                              float characteristic_length, const StampOptions& options)
{
    std::vector<float> lengths;
    lengths.reserve(smoothed.triangles.size() * 3);
    for (const Triangle& t : smoothed.triangles)
        for (int c = 0; c < 3; ++c) {
            const Vec3f a = frame.to_local(smoothed.positions[t[c]]), b = frame.to_local(smoothed.positions[t[(c + 1) % 3]]);
            const float l = std::hypot(a.x - b.x, a.y - b.y);
            if (l > 0) lengths.push_back(l);
        }
    const float width_u = 2 * frame.half_u, width_v = 2 * frame.half_v;
    const float extent = std::max(width_u, width_v);
    // The paper's cap: factor 1000 over the extent normalised by L(M), and our own maximum.
    const float cap = std::min<float>(float(options.max_resolution),
                                      std::max(1.0f, options.resolution_factor * extent / std::max(characteristic_length, 1e-30f)));
    float texel = extent / cap;
    if (!lengths.empty()) {
        const std::size_t k = std::min(lengths.size() - 1, std::size_t(options.edge_quantile * float(lengths.size())));
        std::nth_element(lengths.begin(), lengths.begin() + std::ptrdiff_t(k), lengths.end());
        texel = std::max(texel, lengths[k] / options.texels_per_edge);
    }
    auto side = [&](float w) { return std::clamp<std::uint32_t>(std::uint32_t(std::ceil(w / texel)), 1u, options.max_resolution); };
    return {side(width_u), side(width_v)};
}

DifferentialRepresentation build_differential(const MeshPart& part, std::span<const Vec3f> smoothed, Rasterizer& rasterizer,
                                              float characteristic_length, const StampOptions& options)
{
    if (part.mesh.triangles.empty()) throw UsageError("build_differential: the part has no triangles");
    if (smoothed.size() != part.mesh.vertex_count()) throw UsageError("build_differential: one smoothed position per vertex expected");
    TriangleMesh s_prime;
    s_prime.positions.assign(smoothed.begin(), smoothed.end());
    s_prime.triangles = part.mesh.triangles;

    DifferentialRepresentation rep;
    rep.frame = fit_local_frame(s_prime);
    const auto [w, h] = stamp_resolution(s_prime, rep.frame, characteristic_length, options);
    // Half a texel of margin so that border vertices sample inside the window.
    rep.frame.half_u = std::max(rep.frame.half_u, 1e-12f) * (1.0f + 1.0f / float(w));
    rep.frame.half_v = std::max(rep.frame.half_v, 1e-12f) * (1.0f + 1.0f / float(h));

    // Unit normals of S' (area-weighted), to be stored in local components.
    std::vector<Vec3f> normals(s_prime.vertex_count());
    for (const Triangle& t : s_prime.triangles) {
        const Vec3f n = cross(s_prime.positions[t[1]] - s_prime.positions[t[0]], s_prime.positions[t[2]] - s_prime.positions[t[0]]);
        for (std::uint32_t v : t) normals[v] += n;
    }

    RasterInput input;
    input.channels = 6;
    input.triangles = s_prime.triangles;
    input.positions.reserve(s_prime.vertex_count());
    input.attributes.reserve(s_prime.vertex_count() * 6);
    for (std::size_t v = 0; v < s_prime.vertex_count(); ++v) {
        const Vec3f l = rep.frame.to_local(s_prime.positions[v]);
        input.positions.push_back({(l.x + rep.frame.half_u) / (2 * rep.frame.half_u) * float(w),
                                   (l.y + rep.frame.half_v) / (2 * rep.frame.half_v) * float(h), l.z});
        const Vec3f d = rep.frame.direction_to_local(part.mesh.positions[v] - s_prime.positions[v]);
        const Vec3f n = rep.frame.direction_to_local(normalized(normals[v]));
        input.attributes.insert(input.attributes.end(), {d.x, d.y, d.z, n.x, n.y, n.z});
    }
    RasterOutput out = rasterizer.rasterize(input, w, h);

    rep.displacement = {w, h, 3, std::vector<float>(std::size_t(w) * h * 3)};
    rep.normal = {w, h, 3, std::vector<float>(std::size_t(w) * h * 3)};
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i)
        for (int c = 0; c < 3; ++c) {
            rep.displacement.texels[i * 3 + c] = out.image.texels[i * 6 + c];
            rep.normal.texels[i * 3 + c] = out.image.texels[i * 6 + 3 + c];
        }
    rep.support = std::move(out.coverage);
    rep.fold_fraction = out.covered_texels ? float(double(out.overlapping_texels) / double(out.covered_texels)) : 0.0f;
    return rep;
}

void sample_bilinear(const StampImage& image, const LocalFrame& frame, float u, float v, float* out)
{
    const std::uint32_t c = image.channels;
    std::fill(out, out + c, 0.0f);
    if (image.width == 0 || image.height == 0 || !(std::fabs(u) <= frame.half_u) || !(std::fabs(v) <= frame.half_v)) return;
    // Continuous texel coordinates with texel centres at integers.
    const float x = (u + frame.half_u) / (2 * frame.half_u) * float(image.width) - 0.5f;
    const float y = (v + frame.half_v) / (2 * frame.half_v) * float(image.height) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y);
    const float ax = x - fx, ay = y - fy;
    auto clampi = [](float f, std::uint32_t n) { return std::uint32_t(std::clamp<float>(f, 0.0f, float(n - 1))); };
    const std::uint32_t x0 = clampi(fx, image.width), x1 = clampi(fx + 1, image.width);
    const std::uint32_t y0 = clampi(fy, image.height), y1 = clampi(fy + 1, image.height);
    for (std::uint32_t k = 0; k < c; ++k)
        out[k] = (1 - ay) * ((1 - ax) * image.at(x0, y0, k) + ax * image.at(x1, y0, k)) +
                 ay * ((1 - ax) * image.at(x0, y1, k) + ax * image.at(x1, y1, k));
}

ClipFrame build_relative(const MeshPart& part, std::span<const Vec3f> smoothed)
{
    if (smoothed.size() != part.mesh.vertex_count()) throw UsageError("build_relative: one smoothed position per vertex expected");
    ClipFrame frame;
    frame.kind = RepresentationKind::relative_mesh;
    frame.mesh.positions = part.mesh.positions;
    frame.mesh.triangles = part.mesh.triangles;
    frame.boundary_loops = boundary_loops(part.mesh);
    frame.base_positions.assign(smoothed.begin(), smoothed.end());
    return frame;
}

} // namespace stsculpt
