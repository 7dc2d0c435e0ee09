#include "stsculpt/features/segmentation.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "stsculpt/error.h"
#include "../thread_scratch.h"

namespace stsculpt {
namespace {

struct Vec3d {
    double x = 0, y = 0, z = 0;
};

Vec3d to_double(const Vec3f& p) { return {p.x, p.y, p.z}; }
Vec3d operator-(const Vec3d& a, const Vec3d& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot(const Vec3d& a, const Vec3d& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3d cross(const Vec3d& a, const Vec3d& b)
{
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

struct ComponentSums {
    Vec3d origin;  // the first vertex's position: sums are taken relative to it
    Vec3d vertex_sum;  // for the centre of a part without area
    Vec3d weighted_corner_sum;  // Σ 2A_f (a + b + c): the centroid sum times 6, scaled at the end
    double curvature_sum = 0;
    double double_area = 0;
    double signed_volume_6 = 0;  // six times the signed volume
    std::int64_t odd_edges = 0;  // edges of the part seen an odd number of times so far
    std::uint64_t edge_hashes = 0;  // without the adjacency: the XOR of its edges' hashes
    std::uint32_t faces = 0;
    bool has_border = false;
};

// Out of line so that the edge toggle, run three times per face, stays small enough to inline.
[[noreturn]] [[gnu::cold]] void throw_missing_edge(std::uint32_t a, std::uint32_t b)
{
    throw UsageError("frame_feature_stats: the adjacency does not match the mesh (edge " + std::to_string(a) + "-" +
                     std::to_string(b) + " missing)");
}

} // namespace

VertexComponents connected_components(const VertexMask& region, const VertexAdjacency& adjacency,
                                      std::span<const std::uint8_t> sides)
{
    if (region.size() != adjacency.vertex_count())
        throw UsageError("connected_components: the mask has " + std::to_string(region.size()) +
                         " entries but the adjacency " + std::to_string(adjacency.vertex_count()) + " vertices");
    if (!sides.empty() && sides.size() != region.size())
        throw UsageError("connected_components: " + std::to_string(sides.size()) + " sides for " +
                         std::to_string(region.size()) + " vertices");
    const auto n = static_cast<std::uint32_t>(region.size());
    VertexComponents result;
    result.labels.assign(n, no_component);
    // One queue for all searches: each vertex enters it at most once, so head/tail indices into a
    // preallocated array replace a deque and its allocations. Kept per thread, up to a cap
    // (thread_scratch.h): a sequence's frames reuse its pages.
    thread_local std::vector<std::uint32_t> queue;
    const detail::ScratchRelease release(n, queue);
    if (queue.size() < n) queue.resize(n);
    std::int32_t next_label = 0;
    // Seeding in ascending vertex order is what numbers components by their lowest vertex.
    for (std::uint32_t seed = 0; seed < n; ++seed) {
        if (region[seed] == 0 || result.labels[seed] != no_component) continue;
        const std::int32_t label = next_label++;
        std::size_t head = 0, tail = 0;
        queue[tail++] = seed;
        result.labels[seed] = label;
        if (sides.empty()) {
            while (head < tail) {
                const std::uint32_t v = queue[head++];
                for (std::uint32_t m : adjacency.neighbors_of(v))
                    if (region[m] != 0 && result.labels[m] == no_component) {
                        result.labels[m] = label;
                        queue[tail++] = m;
                    }
            }
        } else {
            const bool side = sides[seed] != 0;
            while (head < tail) {
                const std::uint32_t v = queue[head++];
                for (std::uint32_t m : adjacency.neighbors_of(v))
                    if (region[m] != 0 && result.labels[m] == no_component && (sides[m] != 0) == side) {
                        result.labels[m] = label;
                        queue[tail++] = m;
                    }
            }
        }
    }
    result.count = static_cast<std::size_t>(next_label);
    return result;
}

VertexComponents connected_components(const VertexMask& region, const TriangleMesh& mesh,
                                      std::span<const std::uint8_t> sides)
{
    const std::size_t n = mesh.vertex_count();
    if (region.size() != n)
        throw UsageError("connected_components: the mask has " + std::to_string(region.size()) +
                         " entries but the mesh " + std::to_string(n) + " vertices");
    if (!sides.empty() && sides.size() != n)
        throw UsageError("connected_components: " + std::to_string(sides.size()) + " sides for " +
                         std::to_string(n) + " vertices");
    // Union-find over the faces' edges, each tree's root its lowest vertex (the higher root is
    // linked under the lower), with path halving. Kept per thread, as the queue above.
    thread_local std::vector<std::uint32_t> parent;
    const detail::ScratchRelease release(n, parent);
    parent.resize(n);
    for (std::uint32_t v = 0; v < n; ++v) parent[v] = v;
    std::uint32_t* up = parent.data();
    const auto find = [up](std::uint32_t v) {
        while (up[v] != v) v = up[v] = up[up[v]];
        return v;
    };
    const auto joined = [&](std::uint32_t a, std::uint32_t b) {
        return region[a] != 0 && region[b] != 0 && (sides.empty() || (sides[a] != 0) == (sides[b] != 0));
    };
    for (const Triangle& t : mesh.triangles) {
        if (t[0] >= n || t[1] >= n || t[2] >= n)
            throw UsageError("connected_components: a face names vertex " + std::to_string(std::max({t[0], t[1], t[2]})) +
                             " of a mesh of " + std::to_string(n));
        if ((region[t[0]] | region[t[1]] | region[t[2]]) == 0) continue;
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (!joined(a, b)) continue;
            const std::uint32_t ra = find(a), rb = find(b);
            if (ra < rb) up[rb] = ra;
            else if (rb < ra) up[ra] = rb;
        }
    }
    // A root is its tree's lowest vertex, so an ascending pass meets each root before the rest of
    // its tree: the numbering is the breadth-first search's.
    VertexComponents result;
    result.labels.assign(n, no_component);
    std::int32_t next_label = 0;
    for (std::uint32_t v = 0; v < n; ++v) {
        if (region[v] == 0) continue;
        const std::uint32_t root = find(v);
        result.labels[v] = root == v ? next_label++ : result.labels[root];
    }
    result.count = static_cast<std::size_t>(next_label);
    return result;
}

namespace {

/// frame_feature_stats(), with the edge parity of border-free parts kept in the adjacency's slots
/// when it is given, else from the XOR of hashes of those parts' edges.
FrameFeatures feature_stats(const TriangleMesh& mesh, const VertexAdjacency* adjacency,
                            std::span<const std::int32_t> labels, std::size_t component_count,
                            const FrameFeatureInputs& inputs)
{
    const std::size_t n = mesh.vertex_count();
    if ((!inputs.curvature.empty() && inputs.curvature.size() != n) || (!inputs.wall_band.empty() && inputs.wall_band.size() != n))
        throw UsageError("frame_feature_stats: " + std::to_string(inputs.curvature.size()) + " curvature values and " +
                         std::to_string(inputs.wall_band.size()) + " wall flags for a mesh of " + std::to_string(n) +
                         " vertices");
    if (labels.size() != n)
        throw UsageError("frame_feature_stats: " + std::to_string(labels.size()) + " labels for a mesh of " +
                         std::to_string(n) + " vertices");
    if (adjacency && adjacency->vertex_count() != n)
        throw UsageError("frame_feature_stats: the adjacency has " + std::to_string(adjacency->vertex_count()) +
                         " vertices but the mesh " + std::to_string(n));

    FrameFeatures features(component_count);
    std::vector<ComponentSums> sums(component_count);
    for (std::uint32_t v = 0; v < n; ++v) {
        const std::int32_t label = labels[v];
        if (label == no_component) continue;
        if (label < 0 || static_cast<std::size_t>(label) >= component_count)
            throw UsageError("frame_feature_stats: vertex " + std::to_string(v) + " has label " +
                             std::to_string(label) + ", outside [-1, " + std::to_string(component_count) + ")");
        FrameFeatureStats& f = features[static_cast<std::size_t>(label)];
        ComponentSums& s = sums[static_cast<std::size_t>(label)];
        if (f.vertex_count++ == 0) {
            f.first_vertex = v;
            s.origin = to_double(mesh.positions[v]);
        }
        s.vertex_sum.x += mesh.positions[v].x;
        s.vertex_sum.y += mesh.positions[v].y;
        s.vertex_sum.z += mesh.positions[v].z;
        if (!inputs.curvature.empty()) s.curvature_sum += inputs.curvature[v];
        if (!inputs.wall_band.empty()) f.wall_vertex_count += inputs.wall_band[v] != 0 ? 1 : 0;
    }

    // Faces inside one part: sums here; their edges are checked below for the parts that have no
    // border face (only those can be closed), so the big open parts (a crown, a wall meniscus) skip
    // the edge search.
    std::vector<std::uint32_t> inner_faces;
    for (std::uint32_t face = 0; face < mesh.triangles.size(); ++face) {
        const Triangle& t = mesh.triangles[face];
        const std::int32_t la = labels[t[0]], lb = labels[t[1]], lc = labels[t[2]];
        if (la != lb || lb != lc) {
            // A face joining a member to a non-member: that member lies on the border of its part.
            for (std::int32_t l : {la, lb, lc})
                if (l != no_component) sums[static_cast<std::size_t>(l)].has_border = true;
            continue;
        }
        if (la == no_component) continue;
        const auto k = static_cast<std::size_t>(la);
        ComponentSums& s = sums[k];
        // Relative to the component's first vertex: the volume sum is translation-invariant for a
        // closed part, and small droplets far from the origin keep their significant digits.
        const Vec3d a = to_double(mesh.positions[t[0]]) - s.origin;
        const Vec3d b = to_double(mesh.positions[t[1]]) - s.origin;
        const Vec3d c = to_double(mesh.positions[t[2]]) - s.origin;
        const Vec3d normal2 = cross(b - a, c - a);
        const double double_area = std::sqrt(dot(normal2, normal2));
        s.double_area += double_area;
        s.weighted_corner_sum.x += double_area * (a.x + b.x + c.x);
        s.weighted_corner_sum.y += double_area * (a.y + b.y + c.y);
        s.weighted_corner_sum.z += double_area * (a.z + b.z + c.z);
        s.signed_volume_6 += dot(a, cross(b, c));
        ++s.faces;
        inner_faces.push_back(face);
    }

    // A border-free part is closed when every edge is shared by an even number of its faces. Edge
    // parity lives in the adjacency's slots (one per directed neighbour entry; the edge (a, b) uses
    // a's row with a < b), so no edge hash map is needed; an odd-edge counter per part, updated at
    // each toggle, gives the answer in the same pass.
    bool any_border_free = false;
    for (const ComponentSums& s : sums) any_border_free = any_border_free || (!s.has_border && s.faces > 0);
    if (!any_border_free) inner_faces.clear();
    if (!adjacency) {
        // Without the adjacency's slots, each part XORs a 64-bit hash of every edge of its faces:
        // an edge used an even number of times cancels, so the sum is zero when every edge is even,
        // and an odd edge leaves it zero only by a chance of about 2^-64 (as the fan test of
        // curvature.cpp, at 2^-32). One pass and no allocation, where sorting the edges would
        // sort a whole frame's on a frame of closed parts.
        const auto edge_hash = [](std::uint32_t a, std::uint32_t b) {
            // splitmix64's finaliser of the undirected edge's key, a bijection.
            std::uint64_t x = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
            x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
            return x ^ (x >> 31);
        };
        for (std::uint32_t face : inner_faces) {
            const Triangle& t = mesh.triangles[face];
            ComponentSums& s = sums[static_cast<std::size_t>(labels[t[0]])];
            if (s.has_border) continue;
            // A repeated corner (a == b) is no edge; the face's other two edges coincide and cancel.
            for (int c = 0; c < 3; ++c)
                if (t[c] != t[(c + 1) % 3]) s.edge_hashes ^= edge_hash(t[c], t[(c + 1) % 3]);
        }
        for (ComponentSums& s : sums) s.odd_edges = s.edge_hashes != 0 ? 1 : 0;
    } else {
        std::vector<std::uint8_t> edge_parity(inner_faces.empty() ? 0 : adjacency->neighbors.size(), 0);
        auto toggle_edge = [&](std::uint32_t a, std::uint32_t b, ComponentSums& s) {
            // A face with a repeated corner (readers drop them; hand-built meshes may not) has no edge
            // from a vertex to itself; its other two edges coincide and cancel.
            if (a == b) return;
            if (a > b) std::swap(a, b);
            const auto row = adjacency->neighbors_of(a);
            // b's slot in a's row, found without an early exit (a data-dependent branch per entry).
            std::size_t i = row.size();
            for (std::size_t k = 0; k < row.size(); ++k) i = row[k] == b ? k : i;
            if (i == row.size()) throw_missing_edge(a, b);
            std::uint8_t& parity = edge_parity[adjacency->offsets[a] + i];
            parity ^= 1;
            s.odd_edges += parity != 0 ? 1 : -1;
        };
        for (std::uint32_t face : inner_faces) {
            const Triangle& t = mesh.triangles[face];
            ComponentSums& s = sums[static_cast<std::size_t>(labels[t[0]])];
            if (s.has_border) continue;
            toggle_edge(t[0], t[1], s);
            toggle_edge(t[1], t[2], s);
            toggle_edge(t[2], t[0], s);
        }
    }

    for (std::size_t k = 0; k < component_count; ++k) {
        FrameFeatureStats& f = features[k];
        const ComponentSums& s = sums[k];
        if (f.vertex_count == 0) continue;  // a label no vertex carries: left at its defaults
        f.area = static_cast<float>(s.double_area / 2);
        if (s.double_area > 0) {
            const double scale = 1.0 / (3.0 * s.double_area);
            f.center = {static_cast<float>(s.origin.x + s.weighted_corner_sum.x * scale),
                        static_cast<float>(s.origin.y + s.weighted_corner_sum.y * scale),
                        static_cast<float>(s.origin.z + s.weighted_corner_sum.z * scale)};
        } else {
            const double count = f.vertex_count;
            f.center = {static_cast<float>(s.vertex_sum.x / count), static_cast<float>(s.vertex_sum.y / count),
                        static_cast<float>(s.vertex_sum.z / count)};
        }
        f.closed = s.faces > 0 && !s.has_border && s.odd_edges == 0;
        f.mean_curvature = static_cast<float>(s.curvature_sum / f.vertex_count);
        f.volume = f.closed ? static_cast<float>(std::abs(s.signed_volume_6) / 6.0) : 0.0f;
    }
    return features;
}

} // namespace

FrameFeatures frame_feature_stats(const TriangleMesh& mesh, const VertexAdjacency& adjacency,
                                  std::span<const std::int32_t> labels, std::size_t component_count,
                                  const FrameFeatureInputs& inputs)
{
    return feature_stats(mesh, &adjacency, labels, component_count, inputs);
}

FrameFeatures frame_features(const TriangleMesh& mesh, const VertexMask& region, VertexComponents* components,
                             const FrameFeatureInputs& inputs)
{
    VertexComponents found = connected_components(region, mesh, inputs.wall_band);
    FrameFeatures features = feature_stats(mesh, nullptr, found.labels, found.count, inputs);
    if (components != nullptr) *components = std::move(found);
    return features;
}

FrameFeatures frame_features(const TriangleMesh& mesh, const VertexAdjacency& adjacency, const VertexMask& region,
                             VertexComponents* components, const FrameFeatureInputs& inputs)
{
    if (region.size() != mesh.vertex_count())
        throw UsageError("frame_features: the mask has " + std::to_string(region.size()) +
                         " entries but the mesh has " + std::to_string(mesh.vertex_count()) + " vertices");
    VertexComponents found = connected_components(region, adjacency, inputs.wall_band);
    FrameFeatures features = frame_feature_stats(mesh, adjacency, found.labels, found.count, inputs);
    if (components != nullptr) *components = std::move(found);
    return features;
}

} // namespace stsculpt
