#include "stsculpt/geometry/polygon_triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace stsculpt {

namespace {

double orient(const Point2& a, const Point2& b, const Point2& c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/// p inside or on the triangle (a, b, c), counter-clockwise.
bool in_triangle(const Point2& p, const Point2& a, const Point2& b, const Point2& c)
{
    return orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0;
}

/// > 0 when d lies inside the circle through the counter-clockwise triangle (a, b, c).
double in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d)
{
    const double adx = a[0] - d[0], ady = a[1] - d[1];
    const double bdx = b[0] - d[0], bdy = b[1] - d[1];
    const double cdx = c[0] - d[0], cdy = c[1] - d[1];
    const double ad = adx * adx + ady * ady, bd = bdx * bdx + bdy * bdy, cd = cdx * cdx + cdy * cdy;
    return adx * (bdy * cd - bd * cdy) - ady * (bdx * cd - bd * cdx) + ad * (bdx * cdy - bdy * cdx);
}

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) { return (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b); }

/// Eberly's bridge: joins `hole` into `polygon` (both lists of point indices) through a vertex of
/// the polygon visible from the hole's rightmost vertex. False when no such vertex is found.
bool bridge_hole(std::span<const Point2> points, std::vector<std::uint32_t>& polygon, const std::vector<std::uint32_t>& hole)
{
    std::size_t m = 0;
    for (std::size_t i = 1; i < hole.size(); ++i)
        if (points[hole[i]][0] > points[hole[m]][0]) m = i;
    const Point2 M = points[hole[m]];
    // The nearest polygon edge the ray from M along +x meets.
    double best_x = std::numeric_limits<double>::infinity();
    std::size_t best_edge = polygon.size();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
        const Point2& a = points[polygon[i]];
        const Point2& b = points[polygon[(i + 1) % polygon.size()]];
        if ((a[1] > M[1]) == (b[1] > M[1])) continue;  // does not straddle the ray's line
        const double x = a[0] + (M[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
        if (x >= M[0] && x < best_x) best_x = x, best_edge = i;
    }
    if (best_edge == polygon.size()) return false;
    const std::size_t e0 = best_edge, e1 = (best_edge + 1) % polygon.size();
    std::size_t visible = points[polygon[e0]][0] > points[polygon[e1]][0] ? e0 : e1;
    const Point2 I{best_x, M[1]};
    // A reflex polygon vertex inside the triangle (M, I, P) would hide P: take the one closest in
    // angle to the ray instead.
    const Point2 P = points[polygon[visible]];
    double best_angle = std::numeric_limits<double>::infinity(), best_distance = best_angle;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
        if (i == visible) continue;
        const Point2& r = points[polygon[i]];
        const Point2& before = points[polygon[(i + polygon.size() - 1) % polygon.size()]];
        const Point2& after = points[polygon[(i + 1) % polygon.size()]];
        if (orient(before, r, after) > 0) continue;  // convex
        const bool inside = orient(M, I, P) >= 0 ? in_triangle(r, M, I, P) : in_triangle(r, M, P, I);
        if (!inside || r == M) continue;
        const double angle = std::atan2(std::fabs(r[1] - M[1]), r[0] - M[0]);
        const double distance = std::hypot(r[0] - M[0], r[1] - M[1]);
        if (angle < best_angle || (angle == best_angle && distance < best_distance)) {
            best_angle = angle, best_distance = distance;
            visible = i;
        }
    }
    std::vector<std::uint32_t> merged;
    merged.reserve(polygon.size() + hole.size() + 2);
    merged.insert(merged.end(), polygon.begin(), polygon.begin() + std::ptrdiff_t(visible) + 1);
    for (std::size_t k = 0; k <= hole.size(); ++k) merged.push_back(hole[(m + k) % hole.size()]);
    merged.insert(merged.end(), polygon.begin() + std::ptrdiff_t(visible), polygon.end());
    polygon = std::move(merged);
    return true;
}

/// Ear clipping of a (weakly) simple counter-clockwise polygon whose vertices may repeat (bridges).
bool clip_ears(std::span<const Point2> points, const std::vector<std::uint32_t>& polygon, std::vector<Triangle>& out)
{
    const std::size_t n = polygon.size();
    std::vector<std::size_t> prev(n), next(n);
    for (std::size_t i = 0; i < n; ++i) prev[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
    auto pt = [&](std::size_t node) -> const Point2& { return points[polygon[node]]; };
    auto is_ear = [&](std::size_t node) {
        const Point2 &a = pt(prev[node]), &b = pt(node), &c = pt(next[node]);
        if (orient(a, b, c) <= 0) return false;
        for (std::size_t k = next[next[node]]; k != prev[node]; k = next[k]) {
            const Point2& p = pt(k);
            if (p == a || p == b || p == c) continue;  // a bridge's repeated vertex
            if (orient(pt(prev[k]), p, pt(next[k])) > 0) continue;  // only reflex vertices can lie inside
            if (in_triangle(p, a, b, c)) return false;
        }
        return true;
    };
    std::size_t remaining = n, node = 0, since_last_ear = 0;
    while (remaining > 3) {
        if (is_ear(node)) {
            out.push_back({polygon[prev[node]], polygon[node], polygon[next[node]]});
            next[prev[node]] = next[node];
            prev[next[node]] = prev[node];
            --remaining;
            node = next[node];
            since_last_ear = 0;
            continue;
        }
        node = next[node];
        if (++since_last_ear > remaining) return false;
    }
    // The last three: a proper triangle, or the polygon was not simple (folded) after all.
    const std::size_t a = prev[node], c = next[node];
    if (!(orient(pt(a), pt(node), pt(c)) > 0)) return false;
    out.push_back({polygon[a], polygon[node], polygon[c]});
    return true;
}

/// Lawson's flips of every non-loop edge that is not locally Delaunay.
void flip_to_delaunay(std::span<const Point2> points, std::vector<Triangle>& triangles,
                      const std::vector<std::uint64_t>& constrained)
{
    std::unordered_map<std::uint64_t, std::array<std::int64_t, 2>> faces;
    auto attach = [&](std::size_t f) {
        for (int c = 0; c < 3; ++c) {
            auto& slot = faces.try_emplace(edge_key(triangles[f][c], triangles[f][(c + 1) % 3]), std::array<std::int64_t, 2>{-1, -1})
                             .first->second;
            (slot[0] < 0 ? slot[0] : slot[1]) = std::int64_t(f);
        }
    };
    auto detach = [&](std::size_t f) {
        for (int c = 0; c < 3; ++c) {
            auto& slot = faces[edge_key(triangles[f][c], triangles[f][(c + 1) % 3])];
            if (slot[0] == std::int64_t(f)) slot[0] = slot[1];
            slot[1] = -1;
        }
    };
    for (std::size_t f = 0; f < triangles.size(); ++f) attach(f);
    std::vector<std::uint64_t> stack;
    for (const auto& [key, slot] : faces)
        if (slot[1] >= 0) stack.push_back(key);
    std::vector<std::uint64_t> fixed = constrained;
    std::sort(fixed.begin(), fixed.end());
    // Each flip strictly increases the smallest angle's sum measure; the bound only guards rounding.
    std::size_t budget = 16 * triangles.size() + 64;
    while (!stack.empty() && budget-- > 0) {
        const std::uint64_t key = stack.back();
        stack.pop_back();
        if (std::binary_search(fixed.begin(), fixed.end(), key)) continue;
        const auto it = faces.find(key);
        if (it == faces.end() || it->second[1] < 0) continue;
        const std::size_t f = std::size_t(it->second[0]), g = std::size_t(it->second[1]);
        const auto a = std::uint32_t(key >> 32), b = std::uint32_t(key & 0xffffffffu);
        auto opposite = [&](const Triangle& t) {
            for (std::uint32_t v : t)
                if (v != a && v != b) return v;
            return a;
        };
        const std::uint32_t c = opposite(triangles[f]), d = opposite(triangles[g]);
        if (c == d) continue;
        // Orient (a, b, c) counter-clockwise for the in-circle test.
        std::uint32_t p = a, q = b;
        if (orient(points[p], points[q], points[c]) < 0) std::swap(p, q);
        const double scale = std::max({std::fabs(points[c][0] - points[d][0]), std::fabs(points[c][1] - points[d][1]), 1e-300});
        if (!(in_circle(points[p], points[q], points[c], points[d]) > 1e-12 * scale * scale * scale * scale)) continue;
        // The quad must be convex for the new diagonal (c, d) to lie inside it.
        if (!(orient(points[c], points[d], points[p]) * orient(points[c], points[d], points[q]) < 0)) continue;
        detach(f);
        detach(g);
        triangles[f] = {c, p, d};
        triangles[g] = {d, q, c};
        if (orient(points[c], points[p], points[d]) < 0) triangles[f] = {c, d, p};
        if (orient(points[d], points[q], points[c]) < 0) triangles[g] = {d, c, q};
        attach(f);
        attach(g);
        for (std::uint64_t e : {edge_key(p, c), edge_key(p, d), edge_key(q, c), edge_key(q, d)}) stack.push_back(e);
    }
}

} // namespace

double signed_area2(std::span<const Point2> points, std::span<const std::uint32_t> loop)
{
    double area = 0;
    for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++)
        area += points[loop[j]][0] * points[loop[i]][1] - points[loop[i]][0] * points[loop[j]][1];
    return area;
}

std::optional<std::vector<Triangle>> triangulate_polygon(std::span<const Point2> points, std::span<const std::uint32_t> outer,
                                                         std::span<const std::vector<std::uint32_t>> holes)
{
    if (outer.size() < 3 || !(signed_area2(points, outer) > 0)) return std::nullopt;
    std::vector<std::uint64_t> constrained;
    auto constrain = [&](std::span<const std::uint32_t> loop) {
        for (std::size_t i = 0; i < loop.size(); ++i) constrained.push_back(edge_key(loop[i], loop[(i + 1) % loop.size()]));
    };
    constrain(outer);
    std::vector<std::uint32_t> polygon(outer.begin(), outer.end());
    // Holes by decreasing rightmost x, so that each bridge stays clear of the holes still to come.
    std::vector<std::size_t> order(holes.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        if (holes[i].size() < 3 || !(signed_area2(points, holes[i]) < 0)) return std::nullopt;
        order[i] = i;
        constrain(holes[i]);
    }
    auto rightmost = [&](const std::vector<std::uint32_t>& loop) {
        double x = -std::numeric_limits<double>::infinity();
        for (std::uint32_t v : loop) x = std::max(x, points[v][0]);
        return x;
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return rightmost(holes[a]) > rightmost(holes[b]); });
    for (std::size_t i : order)
        if (!bridge_hole(points, polygon, holes[i])) return std::nullopt;
    std::vector<Triangle> triangles;
    triangles.reserve(polygon.size());
    if (!clip_ears(points, polygon, triangles)) return std::nullopt;
    flip_to_delaunay(points, triangles, constrained);
    return triangles;
}

} // namespace stsculpt
