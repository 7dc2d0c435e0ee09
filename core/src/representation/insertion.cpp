#include "stsculpt/representation/insertion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "stsculpt/error.h"
#include "geometry/point_kd_tree.h"

namespace stsculpt {

namespace {

using detail::KdTree;
using detail::PointCloud;

/// The inverse of Placement::apply.
Vec3f unplace(const Placement& p, const Vec3f& q)
{
    const Quat inverse{p.rotation.w, -p.rotation.x, -p.rotation.y, -p.rotation.z};
    const Vec3f d = inverse.rotate(q - p.pivot - p.translation);
    return Vec3f{d.x / p.scale.x, d.y / p.scale.y, d.z / p.scale.z} + p.pivot;
}

/// A normal of the source placed: normals transform by the inverse transpose (R S^-1).
Vec3f place_normal(const Placement& p, const Vec3f& n)
{
    return normalized(p.rotation.rotate({n.x / p.scale.x, n.y / p.scale.y, n.z / p.scale.z}));
}

std::vector<Vec3f> area_weighted_normals(const std::vector<Vec3f>& positions, const std::vector<Triangle>& triangles)
{
    std::vector<Vec3f> normals(positions.size());
    for (const Triangle& t : triangles) {
        const Vec3f n = cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
        for (std::uint32_t v : t) normals[v] += n;
    }
    for (Vec3f& n : normals) n = normalized(n);
    return normals;
}

} // namespace

struct InsertionTarget::Index {
    explicit Index(const TriangleMesh& mesh)
        : adjacency(vertex_adjacency(mesh)), points(mesh.positions), cloud{&points},
          tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(detail::kd_tree_leaf_size))  // builds the tree
    {
        memory_bytes = (adjacency.offsets.size() + adjacency.neighbors.size()) * sizeof(std::uint32_t) +
                       points.size() * sizeof(Vec3f) + tree.usedMemory(tree);
    }
    Index(const Index&) = delete;  // the tree refers to `cloud`, which refers to `points`
    Index& operator=(const Index&) = delete;

    VertexAdjacency adjacency;
    std::vector<Vec3f> points;
    PointCloud cloud;
    KdTree tree;
    std::size_t memory_bytes = 0;
};

InsertionTarget::InsertionTarget(TriangleMesh mesh) : mesh_(std::move(mesh)) {}
InsertionTarget::InsertionTarget(TriangleMesh mesh, std::shared_ptr<const Index> index)
    : mesh_(std::move(mesh)), index_(std::move(index))
{
}
InsertionTarget::~InsertionTarget() = default;
InsertionTarget::InsertionTarget(InsertionTarget&&) noexcept = default;
InsertionTarget& InsertionTarget::operator=(InsertionTarget&&) noexcept = default;

const InsertionTarget::Index& InsertionTarget::built_index() const
{
    if (!index_) index_ = std::make_shared<const Index>(mesh_);
    return *index_;
}

const VertexAdjacency& InsertionTarget::adjacency() const { return built_index().adjacency; }
std::shared_ptr<const InsertionTarget::Index> InsertionTarget::index() const
{
    built_index();
    return index_;
}
std::size_t InsertionTarget::index_memory_bytes() const { return built_index().memory_bytes; }

std::uint32_t InsertionTarget::nearest_vertex(const Vec3f& p) const
{
    const Index& index = built_index();
    if (index.points.empty()) throw UsageError("the target frame has no vertices");
    return detail::nearest_point(index.tree, p).index;
}

void InsertionTarget::append(const TriangleMesh& piece)
{
    const auto offset = static_cast<std::uint32_t>(mesh_.positions.size());
    mesh_.positions.insert(mesh_.positions.end(), piece.positions.begin(), piece.positions.end());
    for (const Triangle& t : piece.triangles) mesh_.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    // Per-vertex attributes of the target would no longer have one value per vertex.
    mesh_.attributes.clear();
    index_.reset();
}

void InsertionTarget::replace_mesh(TriangleMesh mesh)
{
    mesh_ = std::move(mesh);
    index_.reset();
}

InsertionReport insert_differential(InsertionTarget& target, const DifferentialRepresentation& stamp,
                                    const Placement& placement, float feature_length, float weight)
{
    if (!std::isfinite(weight)) throw UsageError("insertion weight must be finite");
    InsertionReport report;
    if (weight == 0) return report;
    TriangleMesh& mesh = target.mesh();
    const LocalFrame& frame = stamp.frame;
    const float half_n = 0.5f * feature_length;
    auto inside_box = [&](const Vec3f& q) {
        const Vec3f l = frame.to_local(unplace(placement, q));
        return std::fabs(l.x) <= frame.half_u && std::fabs(l.y) <= frame.half_v && std::fabs(l.z) <= half_n;
    };

    // Pi: breadth-first from n0 over the vertices inside the placed box.
    const std::uint32_t n0 = target.nearest_vertex(placement.apply(frame.origin));
    std::vector<std::int32_t> labels(mesh.vertex_count(), -1);
    std::vector<std::uint32_t> queue{n0};
    labels[n0] = 0;
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t w : target.adjacency().neighbors_of(queue[q]))
            if (labels[w] < 0 && inside_box(mesh.positions[w])) {
                labels[w] = 0;
                queue.push_back(w);
            }
    report.region_vertices = queue.size();

    // Pi' and its normals. Pi is smoothed where the stamp's support lies over it, with the rest
    // of Pi fixed: the membrane spanned by the support's border, as S' was spanned by the border
    // of S, so that Pi' matches S' when a feature goes back where it came from and the rotation
    // below is then the identity.
    const MeshPart pi = extract_part(mesh, target.adjacency(), labels, 0);
    if (pi.mesh.triangles.empty()) return report;
    std::vector<Vec3f> local(pi.source_vertex.size());
    VertexMask fixed = pi.fixed;
    for (std::size_t i = 0; i < pi.source_vertex.size(); ++i) {
        local[i] = frame.to_local(unplace(placement, mesh.positions[pi.source_vertex[i]]));
        float support = 0;
        sample_bilinear(stamp.support, frame, local[i].x, local[i].y, &support);
        if (support < 0.5f) fixed[i] = 1;
    }
    const std::vector<Vec3f> pi_smooth = smooth_interior(pi.mesh, fixed);
    const std::vector<Vec3f> pi_normals = area_weighted_normals(pi_smooth, pi.mesh.triangles);

    float sample[3], stored_normal[3];
    for (std::size_t i = 0; i < pi.source_vertex.size(); ++i) {
        Vec3f& position = mesh.positions[pi.source_vertex[i]];
        const Vec3f& l = local[i];
        sample_bilinear(stamp.displacement, frame, l.x, l.y, sample);
        const Vec3f d_local{sample[0], sample[1], sample[2]};
        if (d_local == Vec3f{}) continue;
        sample_bilinear(stamp.normal, frame, l.x, l.y, stored_normal);
        const Vec3f d = placement.apply_direction(frame.direction_to_world(d_local));
        const Vec3f n0_placed = place_normal(placement, frame.direction_to_world({stored_normal[0], stored_normal[1], stored_normal[2]}));
        const Vec3f target_normal = pi_normals[i];
        const Quat rotation = (sqrnorm(n0_placed) > 0 && sqrnorm(target_normal) > 0) ? rotation_between(n0_placed, target_normal) : Quat{};
        const Vec3f delta = rotation.rotate(d) * weight;
        if (!is_finite(delta)) continue;
        position += delta;
        ++report.moved_vertices;
        report.max_displacement = std::max(report.max_displacement, norm(delta));
    }
    return report;
}

void insert_mesh(InsertionTarget& target, const TriangleMesh& piece, const Placement& placement)
{
    TriangleMesh placed;
    placed.positions.reserve(piece.positions.size());
    for (const Vec3f& p : piece.positions) placed.positions.push_back(placement.apply(p));
    placed.triangles = piece.triangles;
    // A mirroring scale (odd number of negative factors) flips orientation: keep normals outward.
    if (placement.scale.x * placement.scale.y * placement.scale.z < 0)
        for (Triangle& t : placed.triangles) std::swap(t[1], t[2]);
    target.append(placed);
}

namespace {

constexpr std::uint32_t absent = ~0u;
using DirectedEdge = std::pair<std::uint32_t, std::uint32_t>;

/// Chains directed edges into simple cycles: from each unused edge, the walk follows an unused
/// edge leaving the vertex it arrived at until it is back where it started (or finds none).
std::vector<std::vector<std::uint32_t>> chain_loops(std::vector<DirectedEdge> edges)
{
    std::sort(edges.begin(), edges.end());
    std::vector<std::uint8_t> used(edges.size(), 0);
    auto unused_from = [&](std::uint32_t v) {
        for (auto it = std::lower_bound(edges.begin(), edges.end(), DirectedEdge{v, 0u}); it != edges.end() && it->first == v; ++it)
            if (!used[std::size_t(it - edges.begin())]) return std::size_t(it - edges.begin());
        return edges.size();
    };
    std::vector<std::vector<std::uint32_t>> loops;
    for (std::size_t e = 0; e < edges.size(); ++e) {
        if (used[e]) continue;
        std::vector<std::uint32_t> loop;
        for (std::size_t at = e; at < edges.size();) {
            used[at] = 1;
            loop.push_back(edges[at].first);
            if (edges[at].second == edges[e].first) break;
            at = unused_from(edges[at].second);
        }
        // A walk through a vertex where two loops touch (a pinch) may go round both: split it at
        // every vertex it visits twice, so that the loops of the part and of the hole, walked
        // from different triangles, come out the same.
        std::vector<std::pair<std::uint32_t, std::size_t>> seen;  // (vertex, position in `simple`)
        std::vector<std::uint32_t> simple;
        for (std::uint32_t v : loop) {
            const auto again = std::find_if(seen.begin(), seen.end(), [&](const auto& entry) { return entry.first == v; });
            if (again == seen.end()) {
                seen.push_back({v, simple.size()});
                simple.push_back(v);
                continue;
            }
            const std::size_t from = again->second;
            if (simple.size() - from >= 3) loops.emplace_back(simple.begin() + std::ptrdiff_t(from), simple.end());
            for (std::size_t k = from + 1; k < simple.size(); ++k)
                seen.erase(std::find_if(seen.begin(), seen.end(), [&](const auto& entry) { return entry.first == simple[k]; }));
            simple.resize(from + 1);
        }
        if (simple.size() >= 3) loops.push_back(std::move(simple));
    }
    return loops;
}

/// Where the vertices went: per target vertex its index in the result (absent when taken out),
/// per part vertex its index in the result (appended, or the target vertex it was welded to).
struct StitchMap {
    std::vector<std::uint32_t> target_to_result;
    std::vector<std::uint32_t> part_to_result;
};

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

/// The inner vertices of a shortest edge path from a to b, in order (none when they are neighbours or the
/// same); empty too when b is not found within a few thousand vertices (the loops' anchors are
/// close to each other, so a path that long is not the one meant).
std::vector<std::uint32_t> path_between(const VertexAdjacency& adjacency, std::uint32_t a, std::uint32_t b)
{
    if (a == b) return {};
    const auto near = adjacency.neighbors_of(a);
    if (std::binary_search(near.begin(), near.end(), b)) return {};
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

/// Cumulative arc length along a closed loop from `start`, as fractions of its perimeter
/// (uniform steps when it has no length): entry k is vertex start + k, entry n the way round.
template <class Position>
std::vector<float> arc_fractions(std::size_t n, std::size_t start, Position&& position)
{
    std::vector<float> s(n + 1, 0.0f);
    for (std::size_t k = 0; k < n; ++k) s[k + 1] = s[k] + distance(position((start + k) % n), position((start + k + 1) % n));
    const float total = s[n];
    for (std::size_t k = 0; k <= n; ++k) s[k] = total > 0 ? s[k] / total : float(k) / float(n);
    return s;
}

InsertionReport stitch(InsertionTarget& target, const TriangleMesh& part, std::span<const std::vector<std::uint32_t>> part_loops,
                       const Placement& placement, StitchMap* map)
{
    const TriangleMesh& mesh = target.mesh();
    if (mesh.vertex_count() == 0) throw UsageError("the target frame has no vertices");
    for (const auto& loop : part_loops)
        for (std::uint32_t v : loop)
            if (v >= part.vertex_count()) throw UsageError("insert_stitched_mesh: a boundary loop index is out of range");
    InsertionReport report;

    // The part placed; a mirroring scale flips its orientation, hence its loops' direction.
    const bool mirrored = placement.scale.x * placement.scale.y * placement.scale.z < 0;
    std::vector<Vec3f> placed;
    placed.reserve(part.vertex_count());
    BoundingBox box;
    for (const Vec3f& p : part.positions) {
        placed.push_back(placement.apply(p));
        box.add(placed.back());
    }
    std::vector<Triangle> part_triangles = part.triangles;
    std::vector<std::vector<std::uint32_t>> loops(part_loops.begin(), part_loops.end());
    if (mirrored) {
        for (Triangle& t : part_triangles) std::swap(t[1], t[2]);
        for (auto& loop : loops) std::reverse(loop.begin(), loop.end());
    }
    const float length = std::max(box.diagonal(), 1e-30f);

    // 1. The loops' plane and their projection.
    LocalFrame plane;
    Vec3f area{};
    for (const Triangle& t : part_triangles) area += cross(placed[t[1]] - placed[t[0]], placed[t[2]] - placed[t[0]]);
    std::size_t loop_vertices = 0;
    for (const auto& loop : loops)
        for (std::uint32_t v : loop) {
            plane.origin += placed[v];
            ++loop_vertices;
        }
    if (loop_vertices) plane.origin = plane.origin / float(loop_vertices);
    plane.normal = sqrnorm(area) > 0 ? normalized(area) : Vec3f{0, 0, 1};
    const Vec3f axis = std::fabs(plane.normal.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    plane.tangent = normalized(axis - plane.normal * dot(axis, plane.normal));
    plane.bitangent = cross(plane.normal, plane.tangent);
    std::vector<std::vector<std::array<float, 2>>> polygons;
    float min_u = INFINITY, max_u = -INFINITY, min_v = INFINITY, max_v = -INFINITY;
    for (const auto& loop : loops) {
        auto& polygon = polygons.emplace_back();
        for (std::uint32_t v : loop) {
            const Vec3f l = plane.to_local(placed[v]);
            polygon.push_back({l.x, l.y});
            min_u = std::min(min_u, l.x), max_u = std::max(max_u, l.x);
            min_v = std::min(min_v, l.y), max_v = std::max(max_v, l.y);
        }
    }

    // 2. Anchors, chained along each loop into a barrier of target edges, and the region taken out.
    const std::size_t n = mesh.vertex_count();
    const VertexAdjacency& adjacency = target.adjacency();
    std::vector<std::uint8_t> barrier(n, 0);
    std::vector<std::uint32_t> anchor(part.vertex_count(), absent);
    for (const auto& loop : loops)
        for (std::uint32_t v : loop) {
            anchor[v] = target.nearest_vertex(placed[v]);
            barrier[anchor[v]] = 1;
        }
    std::vector<DirectedEdge> chain;  // barrier edges, directed the way the loops go
    for (const auto& loop : loops)
        for (std::size_t i = 0; i < loop.size(); ++i) {
            const std::uint32_t from = anchor[loop[i]], to = anchor[loop[(i + 1) % loop.size()]];
            std::uint32_t at = from;
            for (std::uint32_t v : path_between(adjacency, from, to)) {
                barrier[v] = 1;
                chain.push_back({at, v});
                at = v;
            }
            if (at != to) chain.push_back({at, to});
        }
    std::sort(chain.begin(), chain.end());
    auto chained = [&](std::uint32_t a, std::uint32_t b) { return std::binary_search(chain.begin(), chain.end(), DirectedEdge{a, b}); };

    const float margin = 1e-4f * length;
    auto in_box = [&](const Vec3f& q) {
        const Vec3f l = plane.to_local(q);
        return std::fabs(l.z) <= 0.5f * length && l.x >= min_u - margin && l.x <= max_u + margin && l.y >= min_v - margin &&
               l.y <= max_v + margin;
    };
    auto inside = [&](const Vec3f& q) {
        const Vec3f l = plane.to_local(q);
        return in_box(q) && inside_loops(polygons, l.x, l.y);
    };

    // S lies to the left of its loops (its triangles hold the loop edges in the loop's direction),
    // and so does its place in the target: a triangle holding a chain edge forwards votes for its
    // third vertex's piece, one holding it backwards against. The pieces of the box that the
    // barrier cuts off (they never reach out of the box) and that win their vote are taken whole,
    // which puts a part back exactly where it was however S' folds in projection.
    enum : std::uint8_t { unseen = 0, taken = 1, kept = 2 };
    std::vector<std::uint8_t> state(n, unseen);
    std::vector<std::int32_t> vote(n, 0);  // per vertex off the barrier, before pieces are known
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3], w = t[(c + 2) % 3];
            if (!barrier[a] || !barrier[b] || barrier[w]) continue;
            vote[w] += chained(a, b) ? 1 : chained(b, a) ? -1 : 0;
        }
    std::vector<std::uint8_t> in_piece(n, 0);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t a = 0; a < n; ++a) {
        if (!barrier[a]) continue;
        for (std::uint32_t seed : adjacency.neighbors_of(a)) {
            if (barrier[seed] || in_piece[seed] || !in_box(mesh.positions[seed])) continue;
            in_piece[seed] = 1;
            queue.assign(1, seed);
            bool leaks = false;
            std::int64_t votes = 0;
            for (std::size_t q = 0; q < queue.size(); ++q) {
                votes += vote[queue[q]];
                for (std::uint32_t w : adjacency.neighbors_of(queue[q])) {
                    if (barrier[w] || in_piece[w]) continue;
                    if (!in_box(mesh.positions[w])) {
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
    // Where the barrier cuts off no such piece (it leaks: a target much finer or coarser than S,
    // anchors far apart), the vertices inside the loops' projection are taken, grown from the
    // barrier through such vertices.
    if (report.region_vertices == 0) {
        queue.clear();
        auto visit = [&](std::uint32_t w) {
            if (state[w] != unseen || barrier[w]) return;
            state[w] = inside(mesh.positions[w]) ? taken : kept;
            if (state[w] == taken) queue.push_back(w);
        };
        for (std::uint32_t a = 0; a < n; ++a)
            if (barrier[a])
                for (std::uint32_t w : adjacency.neighbors_of(a)) visit(w);
        for (std::size_t q = 0; q < queue.size(); ++q)
            for (std::uint32_t w : adjacency.neighbors_of(queue[q])) visit(w);
        report.region_vertices = queue.size();
    }

    // Removed: every triangle touching the region, and a triangle of barrier vertices alone on
    // S's side (it holds a chain edge forwards and none backwards; with no chain edge, by its
    // centroid's projection).
    std::vector<std::uint8_t> removed(mesh.triangles.size(), 0);
    std::vector<std::uint8_t> on_removed(n, 0);  // a corner of a removed triangle: only such edges can border the hole
    std::vector<DirectedEdge> removed_edges;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const Triangle& t = mesh.triangles[f];
        bool remove = state[t[0]] == taken || state[t[1]] == taken || state[t[2]] == taken;
        if (!remove && barrier[t[0]] && barrier[t[1]] && barrier[t[2]]) {
            int forwards = 0, backwards = 0;
            for (int c = 0; c < 3; ++c) {
                forwards += chained(t[c], t[(c + 1) % 3]);
                backwards += chained(t[(c + 1) % 3], t[c]);
            }
            remove = forwards || backwards ? forwards > 0 && backwards == 0
                                           : inside((mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f);
        }
        if (remove) {
            removed[f] = 1;
            for (int c = 0; c < 3; ++c) {
                removed_edges.push_back({t[c], t[(c + 1) % 3]});
                on_removed[t[c]] = 1;
            }
        }
    }
    std::sort(removed_edges.begin(), removed_edges.end());

    // 3. The hole's loops, walked the way S's loops go (opposite to the remaining triangles).
    std::vector<DirectedEdge> hole_edges;
    std::vector<std::uint8_t> still_used(n, 0), used_before(n, 0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const Triangle& t = mesh.triangles[f];
        for (std::uint32_t v : t) used_before[v] = 1;
        if (removed[f]) continue;
        for (int c = 0; c < 3; ++c) {
            still_used[t[c]] = 1;
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (on_removed[a] && on_removed[b] && std::binary_search(removed_edges.begin(), removed_edges.end(), DirectedEdge{b, a}))
                hole_edges.push_back({a, b});
        }
    }
    std::vector<std::vector<std::uint32_t>> holes = chain_loops(std::move(hole_edges));
    for (auto& hole : holes) std::reverse(hole.begin(), hole.end());

    auto centroid = [](const auto& loop, auto&& position) {
        Vec3f c{};
        for (std::uint32_t v : loop) c += position(v);
        return c / float(std::max<std::size_t>(loop.size(), 1));
    };
    struct Pair {
        float cost;
        std::size_t loop, hole;
    };
    std::vector<Pair> pairs;
    for (std::size_t i = 0; i < loops.size(); ++i)
        for (std::size_t j = 0; j < holes.size(); ++j)
            pairs.push_back({distance(centroid(loops[i], [&](std::uint32_t v) { return placed[v]; }),
                                      centroid(holes[j], [&](std::uint32_t v) { return mesh.positions[v]; })),
                             i, j});
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
    std::vector<std::size_t> hole_of(loops.size(), absent);
    std::vector<std::uint8_t> hole_taken(holes.size(), 0);
    for (const Pair& p : pairs)
        if (hole_of[p.loop] == absent && !hole_taken[p.hole]) {
            hole_of[p.loop] = p.hole;
            hole_taken[p.hole] = 1;
        }

    // 4. Welds: a loop vertex onto its anchor at the same place, when that lies on the matched
    // hole loop or, for a loop no hole loop matches (one along the target's own boundary, where
    // the input was open too), when the anchor stays.
    const float weld_distance = 1e-5f * length;
    std::vector<std::uint32_t> weld(part.vertex_count(), absent);
    std::vector<std::uint8_t> welded_target(n, 0);
    std::vector<std::uint8_t> sealed(loops.size(), 1);  // every vertex welded
    for (std::size_t i = 0; i < loops.size(); ++i)
        for (std::uint32_t v : loops[i]) {
            const bool on_hole = hole_of[i] == absent ? state[anchor[v]] != taken
                                                      : std::find(holes[hole_of[i]].begin(), holes[hole_of[i]].end(), anchor[v]) !=
                                                            holes[hole_of[i]].end();
            if (on_hole && distance(mesh.positions[anchor[v]], placed[v]) <= weld_distance) {
                weld[v] = anchor[v];
                welded_target[anchor[v]] = 1;
            } else {
                sealed[i] = 0;
            }
        }

    // The result: the target's vertices that stay, in their order, then S's unwelded vertices.
    StitchMap local_map;
    StitchMap& m = map ? *map : local_map;
    m.target_to_result.assign(n, absent);
    TriangleMesh result;
    for (std::uint32_t v = 0; v < n; ++v) {
        const bool orphaned = used_before[v] && !still_used[v] && !welded_target[v];
        if (state[v] == taken || orphaned) {
            ++report.removed_vertices;
            continue;
        }
        m.target_to_result[v] = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(mesh.positions[v]);
    }
    m.part_to_result.assign(part.vertex_count(), absent);
    for (std::uint32_t v = 0; v < part.vertex_count(); ++v) {
        if (weld[v] != absent) {
            m.part_to_result[v] = m.target_to_result[weld[v]];
        } else {
            m.part_to_result[v] = static_cast<std::uint32_t>(result.positions.size());
            result.positions.push_back(placed[v]);
            ++report.moved_vertices;
        }
    }
    auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if (a != b && b != c && a != c) result.triangles.push_back({a, b, c});
    };
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        if (removed[f]) continue;
        const Triangle& t = mesh.triangles[f];
        add(m.target_to_result[t[0]], m.target_to_result[t[1]], m.target_to_result[t[2]]);
    }
    for (const Triangle& t : part_triangles) add(m.part_to_result[t[0]], m.part_to_result[t[1]], m.part_to_result[t[2]]);

    // The strips.
    for (std::size_t i = 0; i < loops.size(); ++i) {
        if (hole_of[i] == absent) {
            report.open_loops += !sealed[i];
            report.stitched_loops += sealed[i];
            continue;
        }
        ++report.stitched_loops;
        const auto& loop = loops[i];
        const auto& hole = holes[hole_of[i]];
        const std::size_t nb = loop.size(), nh = hole.size();
        std::size_t b0 = 0, h0 = 0;
        float closest = INFINITY;
        for (std::size_t a = 0; a < nb; ++a)
            for (std::size_t b = 0; b < nh; ++b) {
                const float d = sqrnorm(placed[loop[a]] - mesh.positions[hole[b]]);
                if (d < closest) closest = d, b0 = a, h0 = b;
            }
        const std::vector<float> sb = arc_fractions(nb, b0, [&](std::size_t k) { return placed[loop[k]]; });
        const std::vector<float> sh = arc_fractions(nh, h0, [&](std::size_t k) { return mesh.positions[hole[k]]; });
        auto bv = [&](std::size_t k) { return m.part_to_result[loop[(b0 + k) % nb]]; };
        auto hv = [&](std::size_t k) { return m.target_to_result[hole[(h0 + k) % nh]]; };
        for (std::size_t j = 0, k = 0; j < nb || k < nh;) {
            if (j == nb || (k < nh && sh[k + 1] <= sb[j + 1])) {
                add(hv(k), hv(k + 1), bv(j));
                ++k;
            } else {
                add(bv(j + 1), bv(j), hv(k));
                ++j;
            }
        }
    }
    // A hole loop that no loop of S matched (the region taken out has more boundary loops than S,
    // e.g. S's small inner loops enclose no target vertex) is capped by a fan about its centroid,
    // so that no crack is left where the target was closed.
    for (std::size_t j = 0; j < holes.size(); ++j) {
        if (hole_taken[j]) continue;
        const auto& hole = holes[j];
        const auto centre = static_cast<std::uint32_t>(result.positions.size());
        result.positions.push_back(centroid(hole, [&](std::uint32_t v) { return mesh.positions[v]; }));
        for (std::size_t k = 0; k < hole.size(); ++k)
            add(m.target_to_result[hole[k]], m.target_to_result[hole[(k + 1) % hole.size()]], centre);
        ++report.capped_holes;
    }
    target.replace_mesh(std::move(result));
    return report;
}

} // namespace

InsertionReport insert_stitched_mesh(InsertionTarget& target, const TriangleMesh& part,
                                     std::span<const std::vector<std::uint32_t>> boundary_loops, const Placement& placement)
{
    return stitch(target, part, boundary_loops, placement, nullptr);
}

std::vector<std::vector<std::uint32_t>> boundary_loops(const TriangleMesh& mesh)
{
    // An undirected edge used by one triangle, kept with that triangle's direction.
    std::vector<std::pair<std::uint64_t, DirectedEdge>> edges;
    edges.reserve(mesh.triangles.size() * 3);
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            edges.push_back({(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), {a, b}});
        }
    std::sort(edges.begin(), edges.end());
    std::vector<DirectedEdge> boundary;
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j].first == edges[i].first) ++j;
        if (j - i == 1) boundary.push_back(edges[i].second);
        i = j;
    }
    return chain_loops(std::move(boundary));
}

float round_trip_error(const TriangleMesh& frame, const MeshPart& part, const ClipFrame& representation)
{
    if (representation.kind == RepresentationKind::mesh) throw UsageError("round_trip_error: a mesh representation has no round trip to measure");
    const float length = std::max(representation.bbox.diagonal(), 1e-30f);
    InsertionTarget target(cut_part(frame, part, representation.kind));
    float worst = 0;
    if (representation.kind == RepresentationKind::differential) {
        insert_differential(target, representation.differential, {}, representation.bbox.diagonal());
        for (std::size_t v = 0; v < frame.vertex_count(); ++v)
            worst = std::max(worst, distance(frame.positions[v], target.mesh().positions[v]));
        return worst / length;
    }
    StitchMap map;
    const InsertionReport report = stitch(target, representation.mesh, representation.boundary_loops, {}, &map);
    if (report.open_loops > 0) return INFINITY;  // a crack: not a round trip at all
    const std::vector<Vec3f>& result = target.mesh().positions;
    std::vector<std::uint32_t> part_of(frame.vertex_count(), absent);
    for (std::uint32_t i = 0; i < part.source_vertex.size(); ++i) part_of[part.source_vertex[i]] = i;
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v) {
        const Vec3f& p = frame.positions[v];
        if (map.target_to_result[v] != absent) worst = std::max(worst, distance(p, result[map.target_to_result[v]]));
        if (part_of[v] != absent) {
            worst = std::max(worst, distance(p, result[map.part_to_result[part_of[v]]]));
        } else if (map.target_to_result[v] == absent) {
            worst = std::max(worst, distance(p, result[target.nearest_vertex(p)]));  // taken out, not put back
        }
    }
    return worst / length;
}

InsertionReport insert_clip_frame(InsertionTarget& target, const ClipFrame& frame, const Placement& placement, float weight)
{
    if (frame.kind == RepresentationKind::differential)
        return insert_differential(target, frame.differential, placement, frame.bbox.diagonal(), weight);
    // A mesh cannot be faded geometrically: absent at weight 0.
    if (!std::isfinite(weight)) throw UsageError("insertion weight must be finite");
    if (weight <= 0) return {};
    if (frame.kind == RepresentationKind::stitched_mesh)
        return insert_stitched_mesh(target, frame.mesh, frame.boundary_loops, placement);
    insert_mesh(target, frame.mesh, placement);
    InsertionReport report;
    report.moved_vertices = frame.mesh.vertex_count();
    return report;
}

TriangleMesh cut_part(const TriangleMesh& frame, const MeshPart& part, RepresentationKind kind)
{
    TriangleMesh result;
    if (kind != RepresentationKind::mesh) {
        result = frame;
        const std::vector<Vec3f> smoothed = smooth_interior(part.mesh, part.fixed);
        for (std::size_t i = 0; i < part.source_vertex.size(); ++i) result.positions[part.source_vertex[i]] = smoothed[i];
        return result;
    }
    std::vector<std::uint8_t> removed(frame.vertex_count(), 0);
    for (std::uint32_t v : part.source_vertex) removed[v] = 1;
    constexpr std::uint32_t gone = ~0u;
    std::vector<std::uint32_t> remap(frame.vertex_count(), gone);
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
        if (!removed[v]) {
            remap[v] = static_cast<std::uint32_t>(result.positions.size());
            result.positions.push_back(frame.positions[v]);
        }
    for (const Triangle& t : frame.triangles)
        if (remap[t[0]] != gone && remap[t[1]] != gone && remap[t[2]] != gone)
            result.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    for (const VertexAttribute& a : frame.attributes) {
        VertexAttribute kept{a.name, a.components, {}};
        for (std::uint32_t v = 0; v < frame.vertex_count(); ++v)
            if (!removed[v])
                kept.values.insert(kept.values.end(), a.values.begin() + std::ptrdiff_t(v) * a.components,
                                   a.values.begin() + std::ptrdiff_t(v + 1) * a.components);
        result.attributes.push_back(std::move(kept));
    }
    return result;
}

} // namespace stsculpt
