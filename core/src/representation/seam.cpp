#include "representation/seam.h"

#include <algorithm>
#include <cmath>

#include "stsculpt/geometry/topology.h"

namespace stsculpt::detail {

namespace {

/// Triangulates a polygon with holes (loops of vertex indices): in the plane's projection
/// (`points`), else in the plane of the outer loop's own vector area (a pocket on the steep face
/// of a wave), the result checked to face the way the outer loop turns.
template <class Position>
std::optional<std::vector<Triangle>> close_polygon(const std::vector<Point2>& points, const std::vector<std::uint32_t>& outer,
                                                   const std::vector<std::vector<std::uint32_t>>& holes, Position&& position)
{
    if (auto triangles = triangulate_polygon(points, outer, holes)) return triangles;
    Vec3f area{};
    for (std::size_t i = 0; i < outer.size(); ++i) area += cross(position(outer[i]), position(outer[(i + 1) % outer.size()]));
    if (!(sqrnorm(area) > 0)) return std::nullopt;
    const LocalFrame own = up_frame({}, area);
    std::vector<Point2> projected(points.size());
    auto project = [&](const std::vector<std::uint32_t>& loop) {
        for (std::uint32_t v : loop) projected[v] = uv_of(own.to_local(position(v)));
    };
    project(outer);
    for (const auto& hole : holes) project(hole);
    return triangulate_polygon(projected, outer, holes);
}

/// Closes a loop by a fan about its centroid, a vertex added to `extra` (index `centre`).
template <class Position>
void fan(const std::vector<std::uint32_t>& loop, Position&& position, std::uint32_t centre, std::vector<Vec3f>& extra,
         std::vector<Triangle>& triangles)
{
    Vec3f c{};
    for (std::uint32_t v : loop) c += position(v);
    extra.push_back(c / float(loop.size()));
    for (std::size_t k = 0; k < loop.size(); ++k) triangles.push_back({loop[k], loop[(k + 1) % loop.size()], centre});
}


/// The ring between the hole and the piece: its border loops (the removed region's boundary,
/// the region on their left, then the piece's loops reversed), their projections, and each
/// clockwise loop (a hole: the piece, an island of the target kept) inside the smallest
/// counter-clockwise one (an outer border) that contains it.
struct Ring {
    std::vector<std::vector<std::uint32_t>> loops;
    std::vector<Point2> points;  ///< per vertex index (target vertices, then the piece's)
    std::vector<std::size_t> outers;
    std::vector<std::vector<std::size_t>> holes_of;  ///< per loop, when an outer
    std::vector<std::size_t> unplaced;  ///< holes inside no outer
    std::size_t first_piece_loop = 0;
    bool is_piece(std::size_t loop) const { return loop >= first_piece_loop; }
};

Ring build_ring(const TriangleMesh& mesh, const SurfaceProbe& probe, const std::vector<std::uint8_t>& removed, const Piece& piece)
{
    Ring ring;
    const std::size_t n = mesh.vertex_count();
    std::vector<DirectedEdge> edges;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        if (removed[f])
            for (int c = 0; c < 3; ++c) edges.push_back({mesh.triangles[f][c], mesh.triangles[f][(c + 1) % 3]});
    std::sort(edges.begin(), edges.end());
    std::vector<DirectedEdge> border;
    for (const DirectedEdge& e : edges)
        if (!std::binary_search(edges.begin(), edges.end(), DirectedEdge{e.second, e.first})) border.push_back(e);
    ring.loops = chain_loops(std::move(border));
    ring.first_piece_loop = ring.loops.size();
    for (const auto& loop : piece.loops) {
        auto& reversed = ring.loops.emplace_back();
        for (auto it = loop.rbegin(); it != loop.rend(); ++it) reversed.push_back(*it + std::uint32_t(n));
    }
    ring.points.resize(n + piece.positions.size());
    const LocalFrame& plane = probe.plane();
    for (const auto& loop : ring.loops)
        for (std::uint32_t v : loop) ring.points[v] = v < n ? probe.uv(v) : uv_of(plane.to_local(piece.positions[v - n]));

    std::vector<std::size_t> holes;
    std::vector<double> areas(ring.loops.size());
    for (std::size_t i = 0; i < ring.loops.size(); ++i) {
        areas[i] = ring.loops[i].size() >= 3 ? signed_area2(ring.points, ring.loops[i]) : 0;
        (areas[i] > 0 ? ring.outers : holes).push_back(i);
    }
    auto contains = [&](std::size_t outer, const Point2& p) {
        bool in = false;
        const auto& loop = ring.loops[outer];
        for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
            const Point2 &a = ring.points[loop[i]], &b = ring.points[loop[j]];
            if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) in = !in;
        }
        return in;
    };
    ring.holes_of.resize(ring.loops.size());
    for (std::size_t h : holes) {
        if (ring.loops[h].size() < 3) continue;
        std::size_t best = ring.loops.size();
        for (std::size_t o : ring.outers)
            if (contains(o, ring.points[ring.loops[h][0]]) && (best == ring.loops.size() || areas[o] < areas[best])) best = o;
        if (best == ring.loops.size()) {
            ring.unplaced.push_back(h);
        } else {
            ring.holes_of[best].push_back(h);
        }
    }
    return ring;
}

/// The kept layer triangles enclosed by an island's border loop (edges of removed triangles whose
/// other side stays), by flooding across edges from that other side, through kept triangles only.
std::vector<std::uint32_t> island_triangles(const TriangleMesh& mesh, const SurfaceProbe& probe, const std::vector<std::uint8_t>& layer,
                                            const std::vector<std::uint8_t>& removed, const std::vector<std::uint32_t>& loop)
{
    // Directed edge -> the kept layer triangle holding it.
    std::vector<std::pair<DirectedEdge, std::uint32_t>> held;
    for (std::uint32_t f : probe.candidates())
        if (layer[f] && !removed[f])
            for (int c = 0; c < 3; ++c) held.push_back({{mesh.triangles[f][c], mesh.triangles[f][(c + 1) % 3]}, f});
    std::sort(held.begin(), held.end());
    auto holder = [&](std::uint32_t a, std::uint32_t b) -> std::int64_t {
        const auto it = std::lower_bound(held.begin(), held.end(), std::pair<DirectedEdge, std::uint32_t>{{a, b}, 0});
        return it != held.end() && it->first == DirectedEdge{a, b} ? std::int64_t(it->second) : -1;
    };
    std::vector<std::uint32_t> island, queue;
    std::vector<std::uint8_t> seen(mesh.triangles.size(), 0);
    for (std::size_t i = 0; i < loop.size(); ++i) {
        const std::int64_t f = holder(loop[(i + 1) % loop.size()], loop[i]);
        if (f >= 0 && !seen[std::size_t(f)]) seen[std::size_t(f)] = 1, queue.push_back(std::uint32_t(f));
    }
    for (std::size_t q = 0; q < queue.size(); ++q) {
        const std::uint32_t f = queue[q];
        island.push_back(f);
        if (island.size() > probe.candidates().size() / 2) return {};  // not an island: the flood got out
        for (int c = 0; c < 3; ++c) {
            const std::int64_t g = holder(mesh.triangles[f][(c + 1) % 3], mesh.triangles[f][c]);
            if (g >= 0 && !seen[std::size_t(g)]) seen[std::size_t(g)] = 1, queue.push_back(std::uint32_t(g));
        }
    }
    return island;
}

} // namespace

/// Takes out the layer's triangles under the piece's footprint, adds the piece and triangulates
/// the ring between them (see seating.h, step 3).
InsertionReport seat_piece(InsertionTarget& target, const SurfaceProbe& probe, const std::vector<std::uint8_t>& layer,
                           const Piece& piece, PieceMap* map)
{
    const TriangleMesh& mesh = target.mesh();
    const LocalFrame& plane = probe.plane();
    InsertionReport report;
    const std::size_t n = mesh.vertex_count();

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

    // 1. Taken out: the layer's triangles over the footprint, on the sheet the piece stands on.
    std::vector<std::uint8_t> removed(mesh.triangles.size(), 0), on_removed(n, 0);
    for (std::uint32_t f : probe.candidates()) {
        if (!layer[f]) continue;
        const Triangle& t = mesh.triangles[f];
        if (!footprint.overlaps(probe.uv(t[0]), probe.uv(t[1]), probe.uv(t[2]), eps) || !on_seated_sheet(mesh, probe, f, sheet_tolerance))
            continue;
        removed[f] = 1;
        for (std::uint32_t v : t) on_removed[v] = 1;
    }
    // A triangle left among removed ones inside the footprint (a sliver the sheet test could not
    // place) goes too, so that the hole has no island the ring would have to go round.
    for (std::uint32_t f : probe.candidates()) {
        const Triangle& t = mesh.triangles[f];
        if (removed[f] || !layer[f] || !on_removed[t[0]] || !on_removed[t[1]] || !on_removed[t[2]]) continue;
        const Point2 a = probe.uv(t[0]), b = probe.uv(t[1]), c = probe.uv(t[2]);
        if (footprint.inside({(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3})) removed[f] = 1;
    }
    for (std::uint8_t r : on_removed) report.region_vertices += r;

    // 2. The ring, closed outer border by outer border; where one cannot be closed for an island
    // of the target in it, the island goes too and the ring is built again.
    std::vector<Triangle> seam;
    std::vector<Vec3f> extra;  // centres of fans, after the piece's vertices
    auto position = [&](std::uint32_t v) { return v < n ? mesh.positions[v] : piece.positions[v - n]; };
    for (int attempt = 0;; ++attempt) {
        const Ring ring = build_ring(mesh, probe, removed, piece);
        seam.clear();
        extra.clear();
        InsertionReport closing;
        std::vector<std::uint32_t> islands;
        for (std::size_t o : ring.outers) {
            std::vector<std::vector<std::uint32_t>> inner;
            for (std::size_t h : ring.holes_of[o]) inner.push_back(ring.loops[h]);
            if (auto triangles = close_polygon(ring.points, ring.loops[o], inner, position)) {
                seam.insert(seam.end(), triangles->begin(), triangles->end());
                for (std::size_t h : ring.holes_of[o]) closing.stitched_loops += ring.is_piece(h);
                continue;
            }
            std::size_t pieces = 0;
            for (std::size_t h : ring.holes_of[o]) {
                if (ring.is_piece(h)) {
                    ++pieces;
                    continue;
                }
                const std::vector<std::uint32_t> island = island_triangles(mesh, probe, layer, removed, ring.loops[h]);
                islands.insert(islands.end(), island.begin(), island.end());
            }
            if (pieces == 0 && ring.holes_of[o].empty()) {
                // A pocket whose border folds in projection: a fan about its centre closes it.
                fan(ring.loops[o], position, std::uint32_t(n + piece.positions.size() + extra.size()), extra, seam);
                ++closing.capped_holes;
            } else if (pieces == 1 && ring.holes_of[o].size() == 1) {
                // The ring folds in projection: a strip from the piece's loop.
                const std::size_t k = ring.holes_of[o][0] - ring.first_piece_loop;
                std::vector<std::uint32_t> loop;
                for (std::uint32_t v : piece.loops[k]) loop.push_back(v + std::uint32_t(n));
                zip_loops(loop, ring.loops[o], position, seam);
                ++closing.stitched_loops;
            } else {
                closing.open_loops += pieces;
            }
        }
        // A clockwise loop inside no outer one is the border of removed triangles that faced
        // away in projection (a fold at the footprint's edge): put a surface back over it,
        // oriented as the triangles it replaces.
        for (std::size_t h : ring.unplaced) {
            if (ring.is_piece(h)) {
                ++closing.open_loops;
                continue;
            }
            std::vector<std::uint32_t> reversed(ring.loops[h].rbegin(), ring.loops[h].rend());
            std::vector<Triangle> cap;
            if (auto triangles = close_polygon(ring.points, reversed, {}, position)) {
                cap = std::move(*triangles);
            } else {
                fan(reversed, position, std::uint32_t(n + piece.positions.size() + extra.size()), extra, cap);
            }
            for (Triangle& t : cap) std::swap(t[1], t[2]);
            seam.insert(seam.end(), cap.begin(), cap.end());
            ++closing.capped_holes;
        }
        if (islands.empty() || attempt == 2) {
            report.stitched_loops = closing.stitched_loops;
            report.open_loops = closing.open_loops;
            report.capped_holes = closing.capped_holes;
            break;
        }
        for (std::uint32_t f : islands) removed[f] = 1;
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
    const auto extra_at = static_cast<std::uint32_t>(result.positions.size());
    result.positions.insert(result.positions.end(), extra.begin(), extra.end());
    report.moved_vertices = piece.positions.size() + extra.size();
    const std::size_t piece_end = n + piece.positions.size();
    auto remap = [&](std::uint32_t v) {
        return v < n ? m.target_to_result[v] : v < piece_end ? m.part_to_result[v - n] : extra_at + std::uint32_t(v - piece_end);
    };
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

} // namespace stsculpt::detail
