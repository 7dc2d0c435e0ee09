#include "stsculpt/representation/seating.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "representation/seam.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/topology.h"

namespace stsculpt {

namespace detail {

namespace {

/// A relative mesh frame placed over the target: the probe (over the placed frame, base and
/// vertices), the surface points under its base and the layer they lie on.
struct Seating {
    std::vector<Vec3f> base;  ///< placed base points
    std::optional<SurfaceProbe> probe;
    std::vector<std::optional<SurfaceProbe::Hit>> hits;
    std::vector<std::uint8_t> layer;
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
    auto extend = [&](const Vec3f& p) {
        const Vec3f l = plane.to_local(p);
        rect = {std::min(rect[0], double(l.x)), std::max(rect[1], double(l.x)), std::min(rect[2], double(l.y)), std::max(rect[3], double(l.y))};
        min_w = std::min(min_w, l.z), max_w = std::max(max_w, l.z);
    };
    for (std::size_t i = 0; i < frame.base_positions.size(); ++i) {
        s.base.push_back(placement.apply(frame.base_positions[i]));
        placed_box.add(placement.apply(frame.mesh.positions[i]));
        extend(s.base.back());
        extend(placement.apply(frame.mesh.positions[i]));
    }
    if (s.base.empty() || mesh.vertex_count() == 0) return s;
    // The surface may lie up to a feature's size above or below the placed frame.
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
    const LocalFrame& plane = s.probe->plane();

    // Each vertex keeps its height above the base under it, now above the target under it: the
    // placed vertex q moves along the up axis by (target - base) at its own (u, v). The base S',
    // placed, is probed like the target (mirrored, its triangles turn the other way round).
    const std::size_t n = frame.mesh.vertex_count();
    std::vector<Vec3f> placed(n), local(n);
    std::array<double, 4> rect{INFINITY, -INFINITY, INFINITY, -INFINITY};
    float min_w = INFINITY, max_w = -INFINITY;
    for (std::size_t i = 0; i < n; ++i) {
        placed[i] = placement.apply(frame.mesh.positions[i]);
        local[i] = plane.to_local(placed[i]);
        rect = {std::min(rect[0], double(local[i].x)), std::max(rect[1], double(local[i].x)), std::min(rect[2], double(local[i].y)),
                std::max(rect[3], double(local[i].y))};
        const float wb = plane.to_local(s.base[i]).z;
        min_w = std::min({min_w, local[i].z, wb}), max_w = std::max({max_w, local[i].z, wb});
    }
    TriangleMesh base;
    base.positions = s.base;
    base.triangles = frame.mesh.triangles;
    if (placement.mirrors())
        for (Triangle& t : base.triangles) std::swap(t[1], t[2]);
    const SurfaceProbe base_probe(base, plane, rect, min_w, max_w);

    Piece piece;
    piece.positions.resize(n);
    float largest_offset = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const float base_w = plane.to_local(s.base[i]).z;
        const auto under = base_probe.hit(local[i].x, local[i].y, base_w);
        const auto ground = under ? s.probe->hit(local[i].x, local[i].y, under->w) : std::nullopt;
        Vec3f surface;
        if (under && ground) {
            const float height = local[i].z - under->w;
            piece.positions[i] = placed[i] + plane.normal * (ground->w - under->w + (weight - 1) * height);
            surface = placed[i] + plane.normal * (ground->w - local[i].z);
        } else {
            // Beyond the base's footprint (an overhang's lip): from the target under its base point.
            surface = s.hits[i] ? s.hits[i]->point : s.base[i];
            piece.positions[i] = surface + (placed[i] - s.base[i]) * weight;
        }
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
    InsertionTarget merged(target.mesh());
    const InsertionReport seated = detail::seat_piece(merged, probe, layer, cap, nullptr);
    if (seated.open_loops > 0) return target.append(placed);  // not joined: whole, not cracked
    r = seated;
    r.moved_vertices = appended;
    target.replace_mesh(std::move(merged.mesh()));
}

} // namespace stsculpt
