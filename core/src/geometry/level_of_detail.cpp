#include "stsculpt/geometry/level_of_detail.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>
#include <utility>

#include <meshoptimizer.h>

#include "stsculpt/error.h"
#include "stsculpt/geometry/closest_point.h"

namespace stsculpt {

namespace {

/// Compacts `indices` (into `mesh`'s vertices) into a proxy, without degenerate triangles.
MeshProxy compact(const TriangleMesh& mesh, const std::vector<unsigned>& indices)
{
    MeshProxy proxy;
    proxy.source_triangles = mesh.face_count();
    std::vector<std::uint32_t> remap(mesh.vertex_count(), ~0u);
    const auto vertex = [&](unsigned v) {
        if (remap[v] == ~0u) {
            remap[v] = static_cast<std::uint32_t>(proxy.source_vertex.size());
            proxy.source_vertex.push_back(v);
        }
        return remap[v];
    };
    for (std::size_t i = 0; i + 2 < indices.size(); i += 3) {
        const unsigned a = indices[i], b = indices[i + 1], c = indices[i + 2];
        if (a == b || b == c || a == c) continue;
        proxy.mesh.triangles.push_back({vertex(a), vertex(b), vertex(c)});
    }
    proxy.mesh.positions.reserve(proxy.source_vertex.size());
    for (std::uint32_t v : proxy.source_vertex) proxy.mesh.positions.push_back(mesh.positions[v]);
    for (const VertexAttribute& a : mesh.attributes) proxy.mesh.attributes.push_back(carry_to_proxy(proxy, a));
    return proxy;
}

/// A bounding-volume hierarchy over a mesh's triangles, for exact point-to-surface distances: a
/// proxy's triangles are of every size, from the drops' few to the pool surface's huge ones, so the
/// nearest vertices or centroids do not find the nearest triangle. The triangles are ordered along
/// the Morton curve of their centroids (a radix sort) and each node splits its range where its
/// codes' highest differing bit turns on: a linear build instead of a partition per node, which
/// dominated, since a proxy's distance makes only a few thousand queries.
class TriangleTree {
public:
    explicit TriangleTree(const TriangleMesh& mesh) : mesh_(mesh), order_(mesh.face_count())
    {
        const std::vector<std::uint32_t> codes = order_by_morton_code();
        nodes_.reserve(2 * order_.size() / leaf_size + 2);
        nodes_.emplace_back();
        build(0, 0, static_cast<std::uint32_t>(order_.size()), codes);
    }

    /// The distance from p to the nearest triangle.
    float distance_to(const Vec3f& p) const
    {
        float best = INFINITY;
        std::uint32_t stack[64];
        int top = 0;
        if (order_.empty()) return best;
        stack[top++] = 0;
        while (top > 0) {
            const Node& n = nodes_[stack[--top]];
            if (box_distance2(n.box, p) >= best * best) continue;
            if (n.count > 0) {
                for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
                    const Triangle& t = mesh_.triangles[order_[i]];
                    const Vec3f &a = mesh_.positions[t[0]], &b = mesh_.positions[t[1]], &c = mesh_.positions[t[2]];
                    const std::array<float, 3> w = closest_triangle_weights(p, a, b, c);
                    best = std::min(best, distance(p, a * w[0] + b * w[1] + c * w[2]));
                }
                continue;
            }
            // The nearer child last, so that it is searched first.
            const float dl = box_distance2(nodes_[n.left].box, p), dr = box_distance2(nodes_[n.left + 1].box, p);
            stack[top++] = dl < dr ? n.left + 1 : n.left;
            stack[top++] = dl < dr ? n.left : n.left + 1;
        }
        return best;
    }

private:
    static constexpr std::uint32_t leaf_size = 4;
    struct Node {
        BoundingBox box;
        std::uint32_t first = 0, count = 0;  ///< a leaf's triangles in order_ (count 0: inner node)
        std::uint32_t left = 0;  ///< an inner node's children: left and left + 1
    };

    static float box_distance2(const BoundingBox& b, const Vec3f& p)
    {
        float d2 = 0;
        for (int k = 0; k < 3; ++k) {
            const float d = std::max({b.min[k] - p[k], 0.0f, p[k] - b.max[k]});
            d2 += d * d;
        }
        return d2;
    }

    /// 10 bits of each coordinate interleaved, x lowest.
    static std::uint32_t morton_code(std::uint32_t x, std::uint32_t y, std::uint32_t z)
    {
        auto spread = [](std::uint32_t v) {
            v = (v | (v << 16)) & 0x030000FFu;
            v = (v | (v << 8)) & 0x0300F00Fu;
            v = (v | (v << 4)) & 0x030C30C3u;
            return (v | (v << 2)) & 0x09249249u;
        };
        return spread(x) | (spread(y) << 1) | (spread(z) << 2);
    }

    /// order_ = the triangles by the Morton code of their centroids on a 1024^3 grid over the
    /// centroids' box: three 10-bit passes of a stable radix sort.
    std::vector<std::uint32_t> order_by_morton_code()
    {
        const std::size_t n = order_.size();
        BoundingBox box;
        std::vector<Vec3f> centroids(n);
        for (std::size_t f = 0; f < n; ++f) {
            const Triangle& t = mesh_.triangles[f];
            centroids[f] = (mesh_.positions[t[0]] + mesh_.positions[t[1]] + mesh_.positions[t[2]]) / 3.0f;
            box.add(centroids[f]);
        }
        std::vector<std::uint32_t> codes(n), sorted_codes(n), sorted(n);
        const Vec3f extent = box.max - box.min;
        auto cell = [](float offset, float size) {
            return size > 0 ? static_cast<std::uint32_t>(std::clamp(offset / size * 1023.0f, 0.0f, 1023.0f)) : 0u;
        };
        for (std::size_t f = 0; f < n; ++f) {
            const Vec3f d = centroids[f] - box.min;
            codes[f] = morton_code(cell(d.x, extent.x), cell(d.y, extent.y), cell(d.z, extent.z));
            order_[f] = static_cast<std::uint32_t>(f);
        }
        for (int shift = 0; shift < 30; shift += 10) {
            std::array<std::uint32_t, 1025> start{};
            for (const std::uint32_t c : codes) ++start[((c >> shift) & 1023u) + 1];
            for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
            for (std::size_t i = 0; i < n; ++i) {
                const std::uint32_t slot = start[(codes[i] >> shift) & 1023u]++;
                sorted_codes[slot] = codes[i];
                sorted[slot] = order_[i];
            }
            codes.swap(sorted_codes);
            order_.swap(sorted);
        }
        return codes;
    }

    /// Makes nodes_[index] the node of order_[first, last), its subtree appended to nodes_: split
    /// where the highest bit that differs in the range's codes turns on (Karras 2012), so that each
    /// child is a cell of the grid's octree, or in the middle of a run of equal codes. Depth stays
    /// below the traversal stack's 64: at most 30 bit splits, then halving. A node's box is its
    /// children's.
    void build(std::uint32_t index, std::uint32_t first, std::uint32_t last, const std::vector<std::uint32_t>& codes)
    {
        if (last - first <= leaf_size) {
            BoundingBox box;
            for (std::uint32_t i = first; i < last; ++i)
                for (std::uint32_t v : mesh_.triangles[order_[i]]) box.add(mesh_.positions[v]);
            nodes_[index].box = box;
            nodes_[index].first = first;
            nodes_[index].count = last - first;
            return;
        }
        std::uint32_t middle = first + (last - first) / 2;
        if (const std::uint32_t differ = codes[first] ^ codes[last - 1]; differ != 0) {
            const std::uint32_t bit = std::uint32_t{1} << (31 - std::countl_zero(differ));
            middle = static_cast<std::uint32_t>(
                std::partition_point(codes.begin() + first, codes.begin() + last, [&](std::uint32_t c) { return (c & bit) == 0; }) -
                codes.begin());
        }
        const std::uint32_t left = static_cast<std::uint32_t>(nodes_.size());
        nodes_.emplace_back();
        nodes_.emplace_back();
        nodes_[index].left = left;
        build(left, first, middle, codes);
        build(left + 1, middle, last, codes);
        BoundingBox box = nodes_[left].box;
        box.add(nodes_[left + 1].box);
        nodes_[index].box = box;
    }

    const TriangleMesh& mesh_;
    std::vector<std::uint32_t> order_;
    std::vector<Node> nodes_;
};

/// The largest distance from every `stride`-th frame vertex to the proxy's surface.
float sampled_distance(const TriangleMesh& frame, const TriangleMesh& proxy, std::size_t stride)
{
    const TriangleTree tree(proxy);
    float worst = 0;
    for (std::size_t v = 0; v < frame.vertex_count(); v += stride) worst = std::max(worst, tree.distance_to(frame.positions[v]));
    return worst;
}

} // namespace

VertexAttribute carry_to_proxy(const MeshProxy& proxy, const VertexAttribute& attribute)
{
    const std::size_t components = static_cast<std::size_t>(attribute.components);
    VertexAttribute kept{attribute.name, attribute.components, {}};
    kept.values.reserve(proxy.source_vertex.size() * components);
    for (std::uint32_t v : proxy.source_vertex)
        for (std::size_t k = 0; k < components; ++k) kept.values.push_back(attribute.values[std::size_t(v) * components + k]);
    return kept;
}

MeshProxy simplify_to_budget(const TriangleMesh& mesh, const ProxyOptions& options)
{
    if (options.max_triangles == 0) throw UsageError("a proxy's triangle budget must be at least 1");
    const std::size_t faces = mesh.face_count();
    if (faces <= options.max_triangles) {
        MeshProxy same;
        same.mesh = mesh;
        same.source_triangles = faces;
        same.source_vertex.resize(mesh.vertex_count());
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) same.source_vertex[v] = static_cast<std::uint32_t>(v);
        return same;
    }
    static_assert(sizeof(Vec3f) == 3 * sizeof(float) && sizeof(Triangle) == 3 * sizeof(std::uint32_t));
    const std::size_t target = 3 * options.max_triangles;
    std::vector<unsigned> indices;
    const float* positions = reinterpret_cast<const float*>(mesh.positions.data());
    // No error bound: the budget is what the client asked for. Edge collapse on frames it is quick
    // for; on larger ones the grid alone (below), an order of magnitude faster.
    const unsigned* input = reinterpret_cast<const unsigned*>(mesh.triangles.data());
    std::size_t count = 3 * faces;
    if (faces <= options.collapse_limit) {
        indices.resize(3 * faces);
        count = meshopt_simplify(indices.data(), input, 3 * faces, positions, mesh.vertex_count(), sizeof(Vec3f), target,
                                 1.0f, 0, nullptr);
        indices.resize(count);
        input = indices.data();
    }
    if (count > target) {
        // Each try starts from the same input, with a smaller target when the grid overshot. The
        // output buffer is not zeroed first: on a 1M-vertex frame that alone costs milliseconds.
        const std::unique_ptr<unsigned[]> sloppy(new unsigned[count]);
        std::size_t n = 0;
        for (std::size_t sloppy_target = target; sloppy_target >= 3; sloppy_target /= 2) {
            n = meshopt_simplifySloppy(sloppy.get(), input, count, positions, mesh.vertex_count(), sizeof(Vec3f),
                                       sloppy_target, 1.0f, nullptr);
            if (n == 0 || n <= target) break;  // n == 0: nothing left; the input's first triangles below
        }
        if (n > 0 && n <= target) indices.assign(sloppy.get(), sloppy.get() + n);
        else if (input == indices.data()) indices.resize(target);  // the grid could not merge further:
        else indices.assign(input, input + target);                // the budget holds all the same
    }
    MeshProxy proxy = compact(mesh, indices);
    if (proxy.mesh.triangles.empty())  // simplified away entirely: keep one triangle
        for (const Triangle& t : mesh.triangles)
            if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) {
                proxy = compact(mesh, {t[0], t[1], t[2]});
                break;
            }
    if (!proxy.mesh.triangles.empty()) {
        const std::size_t samples = std::max<std::size_t>(1, options.distance_samples);
        proxy.distance = sampled_distance(mesh, proxy.mesh, std::max<std::size_t>(1, mesh.vertex_count() / samples));
    }
    return proxy;
}

} // namespace stsculpt
