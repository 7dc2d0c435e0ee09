#include "stsculpt/features/morphology.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt {
namespace {

void require_same_size(std::size_t mask_size, std::size_t vertex_count, const char* what)
{
    if (mask_size != vertex_count)
        throw UsageError(std::string(what) + ": the mask has " + std::to_string(mask_size) +
                         " entries but the mesh has " + std::to_string(vertex_count) + " vertices");
}

void require_order(int order)
{
    if (order < 0) throw UsageError("morphology order must be >= 0, got " + std::to_string(order));
}

VertexMask as_zero_one(const VertexMask& region)
{
    VertexMask out(region.size());
    for (std::size_t v = 0; v < region.size(); ++v) out[v] = region[v] != 0 ? 1 : 0;
    return out;
}

bool has_neighbor_with_membership(const VertexMask& region, const VertexAdjacency& adjacency,
                                  std::uint32_t v, bool member)
{
    for (std::uint32_t n : adjacency.neighbors_of(v))
        if ((region[n] != 0) == member) return true;
    return false;
}

// Grows (dilation) or shrinks (erosion) the set by one graph hop per level. Level 1 compares each
// vertex with the input mask; from then on only the vertices changed at the previous level can
// cause changes, so later levels walk that frontier instead of the whole mesh. Erosion is the same
// sweep applied to the complement (ero^k(R) = N \ dil^k(N \ R)), which is why one routine serves both.
// `border_candidates`, when given, holds every vertex that can change at level 1 (a superset of the
// set's border), so level 1 checks those instead of the whole mesh. On return `last_frontier`, when
// given, holds the vertices changed at the last level that changed any.
VertexMask grow(const VertexMask& region, const VertexAdjacency& adjacency, int order, bool into_members,
                const std::vector<std::uint32_t>* border_candidates = nullptr,
                std::vector<std::uint32_t>* last_frontier = nullptr)
{
    VertexMask out = as_zero_one(region);
    if (order == 0) return out;
    const std::uint8_t grown = into_members ? 1 : 0;
    const auto n = static_cast<std::uint32_t>(region.size());
    std::vector<std::uint32_t> frontier, next;
    // Level 1 is the set of vertices outside the growing set ("sources": members for a dilation)
    // with a source neighbour. It is found from whichever side is smaller: scattering from each
    // source to its neighbours, or gathering at each non-source; a detected region is typically a
    // fifth of the mesh, so a dilation scatters and an erosion gathers.
    std::size_t sources = 0;
    if (!border_candidates)
        for (std::uint8_t m : out) sources += m == grown ? 1 : 0;
    if (border_candidates) {
        for (std::uint32_t v : *border_candidates)
            if (out[v] != grown && has_neighbor_with_membership(region, adjacency, v, into_members))
                frontier.push_back(v);
        for (std::uint32_t v : frontier) out[v] = grown;
    } else if (sources <= n - sources) {
        for (std::uint32_t v = 0; v < n; ++v) {
            if ((region[v] != 0) != into_members) continue;
            for (std::uint32_t m : adjacency.neighbors_of(v))
                if (out[m] != grown) {
                    out[m] = grown;
                    frontier.push_back(m);
                }
        }
    } else {
        for (std::uint32_t v = 0; v < n; ++v)
            if (out[v] != grown && has_neighbor_with_membership(region, adjacency, v, into_members))
                frontier.push_back(v);
        for (std::uint32_t v : frontier) out[v] = grown;
    }
    for (int level = 2; level <= order && !frontier.empty(); ++level) {
        next.clear();
        for (std::uint32_t f : frontier)
            for (std::uint32_t m : adjacency.neighbors_of(f))
                if (out[m] != grown) {
                    out[m] = grown;
                    next.push_back(m);
                }
        if (next.empty()) break;
        frontier.swap(next);
    }
    if (last_frontier) *last_frontier = std::move(frontier);
    return out;
}

VertexMask combine(const VertexMask& a, const VertexMask& b, const char* what, auto op)
{
    require_same_size(b.size(), a.size(), what);
    VertexMask out(a.size());
    for (std::size_t v = 0; v < a.size(); ++v) out[v] = op(a[v] != 0, b[v] != 0) ? 1 : 0;
    return out;
}

} // namespace

VertexMask border(const VertexMask& region, const VertexAdjacency& adjacency)
{
    require_same_size(region.size(), adjacency.vertex_count(), "border");
    VertexMask out(region.size(), 0);
    for (std::uint32_t v = 0; v < region.size(); ++v)
        if (region[v] != 0 && has_neighbor_with_membership(region, adjacency, v, false)) out[v] = 1;
    return out;
}

VertexMask erosion(const VertexMask& region, const VertexAdjacency& adjacency, int order)
{
    require_same_size(region.size(), adjacency.vertex_count(), "erosion");
    require_order(order);
    return grow(region, adjacency, order, false);
}

VertexMask dilation(const VertexMask& region, const VertexAdjacency& adjacency, int order)
{
    require_same_size(region.size(), adjacency.vertex_count(), "dilation");
    require_order(order);
    return grow(region, adjacency, order, true);
}

namespace {

// Opening and closing: `first` grows by `order`, then the opposite sweep undoes it where it can. A
// vertex of the grown set with a neighbour outside it is at exactly `order` hops from the input, so
// it was changed at the first sweep's last level, and the second sweep's first level need only look
// there. A first sweep that stopped early (it filled its components) leaves no border at all.
VertexMask grow_and_return(const VertexMask& region, const VertexAdjacency& adjacency, int order, bool first_into_members,
                           const char* what)
{
    require_same_size(region.size(), adjacency.vertex_count(), what);
    require_order(order);
    std::vector<std::uint32_t> outermost;
    const VertexMask grown = grow(region, adjacency, order, first_into_members, nullptr, &outermost);
    if (order == 0) return grown;
    return grow(grown, adjacency, order, !first_into_members, &outermost);
}

} // namespace

VertexMask opening(const VertexMask& region, const VertexAdjacency& adjacency, int order)
{
    return grow_and_return(region, adjacency, order, false, "opening");
}

VertexMask closing(const VertexMask& region, const VertexAdjacency& adjacency, int order)
{
    return grow_and_return(region, adjacency, order, true, "closing");
}

VertexMask mask_union(const VertexMask& a, const VertexMask& b)
{
    return combine(a, b, "mask_union", [](bool x, bool y) { return x || y; });
}

VertexMask mask_intersection(const VertexMask& a, const VertexMask& b)
{
    return combine(a, b, "mask_intersection", [](bool x, bool y) { return x && y; });
}

VertexMask mask_difference(const VertexMask& a, const VertexMask& b)
{
    return combine(a, b, "mask_difference", [](bool x, bool y) { return x && !y; });
}

std::size_t member_count(const VertexMask& mask)
{
    std::size_t count = 0;
    for (std::uint8_t m : mask) count += m != 0 ? 1 : 0;
    return count;
}

std::string_view morphology_op_name(MorphologyOp op)
{
    switch (op) {
    case MorphologyOp::erode: return "erode";
    case MorphologyOp::dilate: return "dilate";
    case MorphologyOp::open: return "open";
    case MorphologyOp::close: return "close";
    }
    return "unknown";
}

MorphologyOp parse_morphology_op(std::string_view name)
{
    for (MorphologyOp op : {MorphologyOp::erode, MorphologyOp::dilate, MorphologyOp::open, MorphologyOp::close})
        if (morphology_op_name(op) == name) return op;
    throw UsageError("unknown morphology op \"" + std::string(name) +
                     "\" (expected erode, dilate, open or close)");
}

VertexMask apply_morphology(const VertexMask& region, const VertexAdjacency& adjacency,
                            std::span<const MorphologyStep> steps)
{
    require_same_size(region.size(), adjacency.vertex_count(), "apply_morphology");
    // Validate the whole list first so that a bad last step does not cost the work of the others.
    for (const MorphologyStep& step : steps) require_order(step.order);
    VertexMask out = as_zero_one(region);
    for (const MorphologyStep& step : steps) {
        switch (step.op) {
        case MorphologyOp::erode: out = erosion(out, adjacency, step.order); break;
        case MorphologyOp::dilate: out = dilation(out, adjacency, step.order); break;
        case MorphologyOp::open: out = opening(out, adjacency, step.order); break;
        case MorphologyOp::close: out = closing(out, adjacency, step.order); break;
        }
    }
    return out;
}

namespace {

/// One hop of the grey-level filter: out[v] is the maximum (`Max`) or minimum of in over v and its
/// neighbours. Returns whether any value changed, so that repeated hops stop once the field is
/// stable.
template <bool Max>
bool filter_hop(const float* in, float* out, const VertexAdjacency& adjacency)
{
    const std::uint32_t* offsets = adjacency.offsets.data();
    const std::uint32_t* neighbors = adjacency.neighbors.data();
    const std::size_t n = adjacency.vertex_count();
    bool changed = false;
    for (std::size_t v = 0; v < n; ++v) {
        float m = in[v];
        for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) m = Max ? std::max(m, in[neighbors[k]]) : std::min(m, in[neighbors[k]]);
        changed = changed || m != in[v];
        out[v] = m;
    }
    return changed;
}

} // namespace

std::vector<float> apply_morphology_to_field(std::span<const float> field, const VertexAdjacency& adjacency,
                                             std::span<const MorphologyStep> steps)
{
    require_same_size(field.size(), adjacency.vertex_count(), "apply_morphology_to_field");
    for (const MorphologyStep& step : steps) require_order(step.order);
    std::vector<float> current(field.size()), next(field.size());
    for (std::size_t v = 0; v < field.size(); ++v) current[v] = std::isnan(field[v]) ? -INFINITY : field[v];
    // Hops of one kind, `order` times or until the field no longer changes.
    const auto hops = [&](bool max, int order) {
        for (int i = 0; i < order; ++i) {
            const bool changed = max ? filter_hop<true>(current.data(), next.data(), adjacency)
                                     : filter_hop<false>(current.data(), next.data(), adjacency);
            current.swap(next);
            if (!changed) break;
        }
    };
    for (const MorphologyStep& step : steps) {
        switch (step.op) {
        case MorphologyOp::erode: hops(false, step.order); break;
        case MorphologyOp::dilate: hops(true, step.order); break;
        case MorphologyOp::open: hops(false, step.order), hops(true, step.order); break;
        case MorphologyOp::close: hops(true, step.order), hops(false, step.order); break;
        }
    }
    return current;
}

std::size_t paint_vertices(VertexMask& mask, std::span<const std::uint32_t> vertices, PaintMode mode)
{
    for (std::uint32_t v : vertices)
        if (v >= mask.size())
            throw UsageError("paint: vertex index " + std::to_string(v) + " is out of range (the mesh has " +
                             std::to_string(mask.size()) + " vertices)");
    const std::uint8_t value = mode == PaintMode::add ? 1 : 0;
    std::size_t changed = 0;
    for (std::uint32_t v : vertices) {
        // A repeated index counts once: compare membership, not the raw byte.
        if ((mask[v] != 0) != (value != 0)) ++changed;
        mask[v] = value;
    }
    return changed;
}

std::size_t paint_sphere(VertexMask& mask, const TriangleMesh& mesh, Vec3f center, float radius, PaintMode mode)
{
    require_same_size(mask.size(), mesh.vertex_count(), "paint_sphere");
    if (!std::isfinite(radius) || radius < 0)
        throw UsageError("paint_sphere: radius must be finite and >= 0, got " + std::to_string(radius));
    if (!is_finite(center)) throw UsageError("paint_sphere: the center must be finite");
    const std::uint8_t value = mode == PaintMode::add ? 1 : 0;
    // Double precision so that "inside" is decided the same way a caller checking |p - c| <= r would,
    // without float rounding flipping vertices that lie on the sphere.
    const double r2 = double(radius) * double(radius);
    std::size_t changed = 0;
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        const Vec3f& p = mesh.positions[v];
        const double dx = double(p.x) - double(center.x), dy = double(p.y) - double(center.y),
                     dz = double(p.z) - double(center.z);
        if (dx * dx + dy * dy + dz * dz <= r2) {
            if ((mask[v] != 0) != (value != 0)) ++changed;
            mask[v] = value;
        }
    }
    return changed;
}

} // namespace stsculpt
