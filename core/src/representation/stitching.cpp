// The stitched mesh insertion (insert_stitched_mesh, insertion.h): the part S, placed rigidly,
// replaces the target region that its boundary loops enclose; each loop is zipped to a loop of the
// hole. The steps, in order (stitch() at the end):
//  1. place_part: S placed; a mirroring scale flips its triangles and loops.
//  2. loop_plane: the loops' mean plane (centre: their centroid; normal: the sum of S's triangle
//     normals, which equals the loops' vector area), the loops projected on it, and the box: the
//     loops' extent in the plane and L(S)/2 along the normal.
//  3. build_barrier: per loop vertex the nearest target vertex (its anchor), chained along each
//     loop by shortest target edge paths into a barrier of directed edges.
//  4. region_to_take: S lies to the left of its loops, so a target triangle holding a barrier edge
//     forwards votes for the piece of its third vertex, one holding it backwards against. The
//     pieces of the box the barrier cuts off (they never reach out of it) that win their vote are
//     taken whole (a part cut and put back where it was is found exactly, however it folds);
//     where there is none (the barrier leaks: a target much finer or coarser than S, anchors far
//     apart), the target vertices inside the loops' projection (even-odd rule), grown from the
//     barrier through such vertices.
//  5. triangles_to_remove: every triangle touching the region, and a triangle of barrier vertices
//     alone on S's side.
//  6. hole_loops: the hole's border (edges of removed triangles whose other side stays) chained
//     into loops, each loop of S matched to the nearest hole loop (centroids, greedily).
//  7. find_welds: a loop vertex of S within 1e-5 L(S) of its anchor on the matched hole loop is
//     welded to it (for a loop no hole loop matches, to an anchor that stays: a loop along the
//     target's own open boundary, as where the input was open).
//  8. assemble: the target's vertices that stay in their order, S's unwelded vertices appended,
//     the strips (zip_loops) and a fan capping each hole loop no loop of S matched.

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "insertion_detail.h"
#include "stsculpt/error.h"

namespace stsculpt {

namespace detail {

namespace {

/// Point in the union of polygons by the even-odd rule (crossings of a ray along +u).
bool inside_loops(const std::vector<std::vector<std::array<float, 2>>>& loops, float u, float v)
{
    bool inside = false;
    for (const auto& loop : loops)
        for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
            const auto& p = loop[i];
            const auto& q = loop[j];
            if ((p[1] > v) != (q[1] > v) && u < p[0] + (v - p[1]) * (q[0] - p[0]) / (q[1] - p[1])) inside = !inside;
        }
    return inside;
}

/// The inner vertices of a shortest edge path from a to b, in order (none when they are neighbours
/// or the same); empty too when b is not found within a few thousand vertices (the loops' anchors
/// are close to each other, so a path that long is not the one meant).
std::vector<std::uint32_t> path_between(const VertexAdjacency& adjacency, std::uint32_t a, std::uint32_t b)
{
    if (a == b) return {};
    const auto near = adjacency.neighbors_of(a);
    if (std::find(near.begin(), near.end(), b) != near.end()) return {};
    constexpr std::size_t search_limit = 4096;
    std::unordered_map<std::uint32_t, std::uint32_t> parent{{a, a}};
    std::vector<std::uint32_t> queue{a};
    for (std::size_t q = 0; q < queue.size() && queue.size() < search_limit; ++q)
        for (std::uint32_t w : adjacency.neighbors_of(queue[q])) {
            if (!parent.emplace(w, queue[q]).second) continue;
            if (w != b) {
                queue.push_back(w);
                continue;
            }
            std::vector<std::uint32_t> path;
            for (std::uint32_t at = queue[q]; at != a; at = parent[at]) path.push_back(at);
            std::reverse(path.begin(), path.end());
            return path;
        }
    return {};
}

template <class Loop, class Position>
Vec3f loop_centroid(const Loop& loop, Position&& position)
{
    Vec3f c{};
    for (std::uint32_t v : loop) c += position(v);
    return c / float(std::max<std::size_t>(loop.size(), 1));
}

// 1.
struct PlacedPart {
    std::vector<Vec3f> positions;
    std::vector<Triangle> triangles;
    std::vector<std::vector<std::uint32_t>> loops;
    float length = 0;  ///< L(S) placed
};

PlacedPart place_part(const TriangleMesh& part, std::span<const std::vector<std::uint32_t>> part_loops, const Placement& placement)
{
    PlacedPart placed;
    placed.positions.reserve(part.vertex_count());
    BoundingBox box;
    for (const Vec3f& p : part.positions) {
        placed.positions.push_back(placement.apply(p));
        box.add(placed.positions.back());
    }
    placed.triangles = part.triangles;
    placed.loops.assign(part_loops.begin(), part_loops.end());
    if (placement.mirrors()) {
        for (Triangle& t : placed.triangles) std::swap(t[1], t[2]);
        for (auto& loop : placed.loops) std::reverse(loop.begin(), loop.end());
    }
    placed.length = std::max(box.diagonal(), 1e-30f);
    return placed;
}

// 2.
struct LoopPlane {
    LocalFrame plane;
    std::vector<std::vector<std::array<float, 2>>> polygons;
    float min_u = INFINITY, max_u = -INFINITY, min_v = INFINITY, max_v = -INFINITY;
    float half_height = 0, margin = 0;

    bool in_box(const Vec3f& q) const
    {
        const Vec3f l = plane.to_local(q);
        return std::fabs(l.z) <= half_height && l.x >= min_u - margin && l.x <= max_u + margin && l.y >= min_v - margin &&
               l.y <= max_v + margin;
    }
    bool inside(const Vec3f& q) const
    {
        const Vec3f l = plane.to_local(q);
        return in_box(q) && inside_loops(polygons, l.x, l.y);
    }
};

LoopPlane loop_plane(const PlacedPart& placed)
{
    LoopPlane lp;
    Vec3f area{};
    for (const Triangle& t : placed.triangles)
        area += cross(placed.positions[t[1]] - placed.positions[t[0]], placed.positions[t[2]] - placed.positions[t[0]]);
    std::size_t loop_vertices = 0;
    for (const auto& loop : placed.loops)
        for (std::uint32_t v : loop) {
            lp.plane.origin += placed.positions[v];
            ++loop_vertices;
        }
    if (loop_vertices) lp.plane.origin = lp.plane.origin / float(loop_vertices);
    lp.plane.normal = sqrnorm(area) > 0 ? normalized(area) : Vec3f{0, 0, 1};
    const Vec3f axis = std::fabs(lp.plane.normal.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    lp.plane.tangent = normalized(axis - lp.plane.normal * dot(axis, lp.plane.normal));
    lp.plane.bitangent = cross(lp.plane.normal, lp.plane.tangent);
    for (const auto& loop : placed.loops) {
        auto& polygon = lp.polygons.emplace_back();
        for (std::uint32_t v : loop) {
            const Vec3f l = lp.plane.to_local(placed.positions[v]);
            polygon.push_back({l.x, l.y});
            lp.min_u = std::min(lp.min_u, l.x), lp.max_u = std::max(lp.max_u, l.x);
            lp.min_v = std::min(lp.min_v, l.y), lp.max_v = std::max(lp.max_v, l.y);
        }
    }
    lp.half_height = 0.5f * placed.length;
    lp.margin = 1e-4f * placed.length;
    return lp;
}

// 3.
struct Barrier {
    std::vector<std::uint8_t> on;  ///< per target vertex
    std::vector<std::uint32_t> anchor;  ///< per part vertex on a loop
    std::vector<DirectedEdge> chain;  ///< sorted, directed the way the loops go

    bool chained(std::uint32_t a, std::uint32_t b) const { return std::binary_search(chain.begin(), chain.end(), DirectedEdge{a, b}); }
};

Barrier build_barrier(const InsertionTarget& target, const PlacedPart& placed)
{
    const VertexAdjacency& adjacency = target.adjacency();
    Barrier b;
    b.on.assign(target.mesh().vertex_count(), 0);
    b.anchor.assign(placed.positions.size(), absent);
    for (const auto& loop : placed.loops)
        for (std::uint32_t v : loop) {
            b.anchor[v] = target.nearest_vertex(placed.positions[v]);
            b.on[b.anchor[v]] = 1;
        }
    for (const auto& loop : placed.loops)
        for (std::size_t i = 0; i < loop.size(); ++i) {
            const std::uint32_t from = b.anchor[loop[i]], to = b.anchor[loop[(i + 1) % loop.size()]];
            std::uint32_t at = from;
            for (std::uint32_t v : path_between(adjacency, from, to)) {
                b.on[v] = 1;
                b.chain.push_back({at, v});
                at = v;
            }
            if (at != to) b.chain.push_back({at, to});
        }
    std::sort(b.chain.begin(), b.chain.end());
    return b;
}

// 4.
enum : std::uint8_t { unseen = 0, taken = 1, kept = 2 };

std::vector<std::uint8_t> region_to_take(const InsertionTarget& target, const LoopPlane& lp, const Barrier& barrier,
                                         InsertionReport& report)
{
    const TriangleMesh& mesh = target.mesh();
    const VertexAdjacency& adjacency = target.adjacency();
    const std::size_t n = mesh.vertex_count();
    std::vector<std::uint8_t> state(n, unseen);
    std::vector<std::int32_t> vote(n, 0);  // per vertex off the barrier, before pieces are known
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3], w = t[(c + 2) % 3];
            if (!barrier.on[a] || !barrier.on[b] || barrier.on[w]) continue;
            vote[w] += barrier.chained(a, b) ? 1 : barrier.chained(b, a) ? -1 : 0;
        }
    std::vector<std::uint8_t> in_piece(n, 0);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t a = 0; a < n; ++a) {
        if (!barrier.on[a]) continue;
        for (std::uint32_t seed : adjacency.neighbors_of(a)) {
            if (barrier.on[seed] || in_piece[seed] || !lp.in_box(mesh.positions[seed])) continue;
            in_piece[seed] = 1;
            queue.assign(1, seed);
            bool leaks = false;
            std::int64_t votes = 0;
            for (std::size_t q = 0; q < queue.size(); ++q) {
                votes += vote[queue[q]];
                for (std::uint32_t w : adjacency.neighbors_of(queue[q])) {
                    if (barrier.on[w] || in_piece[w]) continue;
                    if (!lp.in_box(mesh.positions[w])) {
                        leaks = true;
                        continue;
                    }
                    in_piece[w] = 1;
                    queue.push_back(w);
                }
            }
            if (leaks || votes <= 0) continue;
            for (std::uint32_t w : queue) state[w] = taken;
            report.region_vertices += queue.size();
        }
    }
    if (report.region_vertices > 0) return state;
    queue.clear();
    auto visit = [&](std::uint32_t w) {
        if (state[w] != unseen || barrier.on[w]) return;
        state[w] = lp.inside(mesh.positions[w]) ? taken : kept;
        if (state[w] == taken) queue.push_back(w);
    };
    for (std::uint32_t a = 0; a < n; ++a)
        if (barrier.on[a])
            for (std::uint32_t w : adjacency.neighbors_of(a)) visit(w);
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t w : adjacency.neighbors_of(queue[q])) visit(w);
    report.region_vertices = queue.size();
    return state;
}

// 5.
struct Removal {
    std::vector<std::uint8_t> removed;  ///< per target triangle
    std::vector<std::uint8_t> on_removed;  ///< per target vertex: a corner of a removed triangle
    std::vector<DirectedEdge> removed_edges;  ///< sorted
};

Removal triangles_to_remove(const TriangleMesh& mesh, const LoopPlane& lp, const Barrier& barrier,
                            const std::vector<std::uint8_t>& state)
{
    Removal r;
    r.removed.assign(mesh.triangles.size(), 0);
    r.on_removed.assign(mesh.vertex_count(), 0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const Triangle& t = mesh.triangles[f];
        bool remove = state[t[0]] == taken || state[t[1]] == taken || state[t[2]] == taken;
        if (!remove && barrier.on[t[0]] && barrier.on[t[1]] && barrier.on[t[2]]) {
            int forwards = 0, backwards = 0;
            for (int c = 0; c < 3; ++c) {
                forwards += barrier.chained(t[c], t[(c + 1) % 3]);
                backwards += barrier.chained(t[(c + 1) % 3], t[c]);
            }
            remove = forwards || backwards ? forwards > 0 && backwards == 0
                                           : lp.inside((mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f);
        }
        if (!remove) continue;
        r.removed[f] = 1;
        for (int c = 0; c < 3; ++c) {
            r.removed_edges.push_back({t[c], t[(c + 1) % 3]});
            r.on_removed[t[c]] = 1;
        }
    }
    std::sort(r.removed_edges.begin(), r.removed_edges.end());
    return r;
}

// 6.
struct Holes {
    std::vector<std::vector<std::uint32_t>> loops;  ///< walked the way S's loops go
    std::vector<std::uint8_t> still_used, used_before;  ///< per target vertex
    std::vector<std::size_t> hole_of;  ///< per loop of S, its hole loop or absent
    std::vector<std::uint8_t> matched;  ///< per hole loop
};

Holes hole_loops(const TriangleMesh& mesh, const Removal& r, const PlacedPart& placed)
{
    Holes h;
    const std::size_t n = mesh.vertex_count();
    std::vector<DirectedEdge> hole_edges;
    h.still_used.assign(n, 0);
    h.used_before.assign(n, 0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const Triangle& t = mesh.triangles[f];
        for (std::uint32_t v : t) h.used_before[v] = 1;
        if (r.removed[f]) continue;
        for (int c = 0; c < 3; ++c) {
            h.still_used[t[c]] = 1;
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (r.on_removed[a] && r.on_removed[b] && std::binary_search(r.removed_edges.begin(), r.removed_edges.end(), DirectedEdge{b, a}))
                hole_edges.push_back({a, b});
        }
    }
    h.loops = chain_loops(std::move(hole_edges));
    for (auto& hole : h.loops) std::reverse(hole.begin(), hole.end());

    struct Pair {
        float cost;
        std::size_t loop, hole;
    };
    std::vector<Pair> pairs;
    for (std::size_t i = 0; i < placed.loops.size(); ++i)
        for (std::size_t j = 0; j < h.loops.size(); ++j)
            pairs.push_back({distance(loop_centroid(placed.loops[i], [&](std::uint32_t v) { return placed.positions[v]; }),
                                      loop_centroid(h.loops[j], [&](std::uint32_t v) { return mesh.positions[v]; })),
                             i, j});
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
    h.hole_of.assign(placed.loops.size(), absent);
    h.matched.assign(h.loops.size(), 0);
    for (const Pair& p : pairs)
        if (h.hole_of[p.loop] == absent && !h.matched[p.hole]) {
            h.hole_of[p.loop] = p.hole;
            h.matched[p.hole] = 1;
        }
    return h;
}

// 7.
struct Welds {
    std::vector<std::uint32_t> to;  ///< per part vertex: the target vertex it is welded to, or absent
    std::vector<std::uint8_t> target_welded;  ///< per target vertex
    std::vector<std::uint8_t> sealed;  ///< per loop of S: every vertex welded
};

Welds find_welds(const TriangleMesh& mesh, const PlacedPart& placed, const Barrier& barrier, const Holes& holes,
                 const std::vector<std::uint8_t>& state)
{
    const float weld_distance = 1e-5f * placed.length;
    Welds w;
    w.to.assign(placed.positions.size(), absent);
    w.target_welded.assign(mesh.vertex_count(), 0);
    w.sealed.assign(placed.loops.size(), 1);
    for (std::size_t i = 0; i < placed.loops.size(); ++i)
        for (std::uint32_t v : placed.loops[i]) {
            const std::uint32_t anchor = barrier.anchor[v];
            const bool on_hole = holes.hole_of[i] == absent
                                     ? state[anchor] != taken
                                     : std::find(holes.loops[holes.hole_of[i]].begin(), holes.loops[holes.hole_of[i]].end(), anchor) !=
                                           holes.loops[holes.hole_of[i]].end();
            if (on_hole && distance(mesh.positions[anchor], placed.positions[v]) <= weld_distance) {
                w.to[v] = anchor;
                w.target_welded[anchor] = 1;
            } else {
                w.sealed[i] = 0;
            }
        }
    return w;
}

} // namespace

void zip_loops(std::span<const std::uint32_t> inner, std::span<const std::uint32_t> outer,
               const std::function<Vec3f(std::uint32_t)>& position, std::vector<Triangle>& triangles)
{
    const std::size_t nb = inner.size(), nh = outer.size();
    if (nb == 0 || nh == 0) return;
    std::size_t b0 = 0, h0 = 0;
    float closest = INFINITY;
    for (std::size_t a = 0; a < nb; ++a)
        for (std::size_t b = 0; b < nh; ++b) {
            const float d = sqrnorm(position(inner[a]) - position(outer[b]));
            if (d < closest) closest = d, b0 = a, h0 = b;
        }
    auto bv = [&](std::size_t k) { return inner[(b0 + k) % nb]; };
    auto hv = [&](std::size_t k) { return outer[(h0 + k) % nh]; };
    auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if (a != b && b != c && a != c) triangles.push_back({a, b, c});
    };
    // The strip of least total edge length (Fuchs, Kedem and Uselton's optimal contour tiling, by
    // dynamic programming over the steps along both loops): loops sampled very differently (a
    // dense piece in a coarse target) are joined by short edges, with no drift along either.
    const std::size_t columns = nh + 1;
    if ((nb + 1) * columns > (std::size_t(1) << 24)) {
        // Loops too long for the table (thousands of vertices each): the shorter diagonal each step.
        for (std::size_t j = 0, k = 0; j < nb || k < nh;) {
            if (j == nb || (k < nh && sqrnorm(position(hv(k + 1)) - position(bv(j))) <= sqrnorm(position(bv(j + 1)) - position(hv(k))))) {
                add(hv(k), hv(k + 1), bv(j));
                ++k;
            } else {
                add(bv(j + 1), bv(j), hv(k));
                ++j;
            }
        }
        return;
    }
    std::vector<float> cost((nb + 1) * columns, INFINITY);
    std::vector<std::uint8_t> came_along_outer(cost.size(), 0);
    cost[0] = 0;
    for (std::size_t j = 0; j <= nb; ++j)
        for (std::size_t k = 0; k <= nh; ++k) {
            const float here = cost[j * columns + k];
            if (k < nh) {
                const float c = here + distance(position(hv(k + 1)), position(bv(j)));
                if (c < cost[j * columns + k + 1]) cost[j * columns + k + 1] = c, came_along_outer[j * columns + k + 1] = 1;
            }
            if (j < nb) {
                const float c = here + distance(position(bv(j + 1)), position(hv(k)));
                if (c < cost[(j + 1) * columns + k]) cost[(j + 1) * columns + k] = c, came_along_outer[(j + 1) * columns + k] = 0;
            }
        }
    std::vector<std::uint8_t> steps;  // 1: along the outer loop
    for (std::size_t j = nb, k = nh; j > 0 || k > 0;) {
        const std::uint8_t outer_step = came_along_outer[j * columns + k];
        steps.push_back(outer_step);
        (outer_step ? k : j) -= 1;
    }
    std::size_t j = 0, k = 0;
    for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
        if (*it) {
            add(hv(k), hv(k + 1), bv(j));
            ++k;
        } else {
            add(bv(j + 1), bv(j), hv(k));
            ++j;
        }
    }
}

InsertionReport stitch(InsertionTarget& target, const TriangleMesh& part, std::span<const std::vector<std::uint32_t>> part_loops,
                       const Placement& placement, PieceMap* map)
{
    const TriangleMesh& mesh = target.mesh();
    if (mesh.vertex_count() == 0) throw UsageError("the target frame has no vertices");
    for (const auto& loop : part_loops)
        for (std::uint32_t v : loop)
            if (v >= part.vertex_count()) throw UsageError("insert_stitched_mesh: a boundary loop index is out of range");
    InsertionReport report;
    const PlacedPart placed = place_part(part, part_loops, placement);
    const LoopPlane lp = loop_plane(placed);
    const Barrier barrier = build_barrier(target, placed);
    const std::vector<std::uint8_t> state = region_to_take(target, lp, barrier, report);
    const Removal removal = triangles_to_remove(mesh, lp, barrier, state);
    const Holes holes = hole_loops(mesh, removal, placed);
    const Welds welds = find_welds(mesh, placed, barrier, holes, state);

    // 8. The result: the target's vertices that stay, in their order, then S's unwelded vertices.
    const std::size_t n = mesh.vertex_count();
    PieceMap local_map;
    PieceMap& m = map ? *map : local_map;
    m.target_to_result.assign(n, absent);
    TriangleMesh result;
    for (std::uint32_t v = 0; v < n; ++v) {
        const bool orphaned = holes.used_before[v] && !holes.still_used[v] && !welds.target_welded[v];
        if (state[v] == taken || orphaned) {
            ++report.removed_vertices;
            continue;
        }
        m.target_to_result[v] = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(mesh.positions[v]);
    }
    m.part_to_result.assign(part.vertex_count(), absent);
    for (std::uint32_t v = 0; v < part.vertex_count(); ++v) {
        if (welds.to[v] != absent) {
            m.part_to_result[v] = m.target_to_result[welds.to[v]];
        } else {
            m.part_to_result[v] = static_cast<std::uint32_t>(result.positions.size());
            result.positions.push_back(placed.positions[v]);
            ++report.moved_vertices;
        }
    }
    auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if (a != b && b != c && a != c) result.triangles.push_back({a, b, c});
    };
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        if (removal.removed[f]) continue;
        const Triangle& t = mesh.triangles[f];
        add(m.target_to_result[t[0]], m.target_to_result[t[1]], m.target_to_result[t[2]]);
    }
    for (const Triangle& t : placed.triangles) add(m.part_to_result[t[0]], m.part_to_result[t[1]], m.part_to_result[t[2]]);

    const std::size_t before_strips = result.triangles.size();
    for (std::size_t i = 0; i < placed.loops.size(); ++i) {
        if (holes.hole_of[i] == absent) {
            report.open_loops += !welds.sealed[i];
            report.stitched_loops += welds.sealed[i];
            continue;
        }
        ++report.stitched_loops;
        std::vector<std::uint32_t> inner, outer;
        for (std::uint32_t v : placed.loops[i]) inner.push_back(m.part_to_result[v]);
        for (std::uint32_t v : holes.loops[holes.hole_of[i]]) outer.push_back(m.target_to_result[v]);
        zip_loops(inner, outer, [&](std::uint32_t v) { return result.positions[v]; }, result.triangles);
    }
    // A hole loop that no loop of S matched (the region taken out has more boundary loops than S,
    // e.g. S's small inner loops enclose no target vertex) is capped by a fan about its centroid,
    // so that no crack is left where the target was closed.
    for (std::size_t j = 0; j < holes.loops.size(); ++j) {
        if (holes.matched[j]) continue;
        const auto& hole = holes.loops[j];
        const auto centre = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(loop_centroid(hole, [&](std::uint32_t v) { return mesh.positions[v]; }));
        for (std::size_t k = 0; k < hole.size(); ++k)
            add(m.target_to_result[hole[k]], m.target_to_result[hole[(k + 1) % hole.size()]], centre);
        ++report.capped_holes;
    }
    report.seam_triangles = result.triangles.size() - before_strips;
    target.replace_mesh(std::move(result));
    return report;
}

} // namespace detail

InsertionReport insert_stitched_mesh(InsertionTarget& target, const TriangleMesh& part,
                                     std::span<const std::vector<std::uint32_t>> boundary_loops, const Placement& placement)
{
    return detail::stitch(target, part, boundary_loops, placement, nullptr);
}

} // namespace stsculpt
