#include "stsculpt/geometry/refinement.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <unordered_map>

#include "stsculpt/error.h"

namespace stsculpt {

namespace {

constexpr std::uint32_t none = ~0u;
/// The second face of an edge used by more than two: such an edge is never split.
constexpr std::uint32_t crowded = ~0u - 1;

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b)
{
    return a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a;
}

class Refiner {
public:
    Refiner(TriangleMesh& mesh, const RefinementOptions& options) : mesh_(mesh), options_(options)
    {
        faces_of_.reserve(mesh.triangles.size() * 2);
        for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f)
            for (int c = 0; c < 3; ++c) attach(mesh.triangles[f][c], mesh.triangles[f][(c + 1) % 3], f);
    }

    RefinementReport run()
    {
        std::deque<std::uint32_t> queue;
        for (std::uint32_t f = 0; f < mesh_.triangles.size(); ++f) queue.push_back(f);
        while (!queue.empty() && !report_.budget_reached) {
            const std::uint32_t t = queue.front();
            queue.pop_front();
            // Along the longest-edge propagation path from t to a pair of triangles sharing their
            // longest edge (or a border edge): split it; again until t itself needs nothing.
            int splits = 0;
            for (; needs_split(t) && !report_.budget_reached && splits < 64; ++splits) {
                std::uint32_t current = t;
                for (std::size_t steps = 0;; ++steps) {
                    const Edge e = longest_edge(current);
                    const std::uint32_t across = neighbour(current, e);
                    if (across == crowded || steps > mesh_.triangles.size()) return report_;  // not manifold here
                    if (across == none || longest_edge(across).key == e.key) {
                        split(e, queue);
                        break;
                    }
                    current = across;
                }
            }
            if (splits == 64) queue.push_back(t);  // a long path: the rest later
        }
        return report_;
    }

private:
    struct Edge {
        std::uint32_t a, b;
        std::uint64_t key;
        float length;
    };

    void attach(std::uint32_t a, std::uint32_t b, std::uint32_t f)
    {
        auto [it, inserted] = faces_of_.try_emplace(edge_key(a, b), std::array<std::uint32_t, 2>{f, none});
        if (inserted) return;
        if (it->second[1] == none) it->second[1] = f;
        else it->second[1] = crowded;
    }
    void reassign(std::uint32_t a, std::uint32_t b, std::uint32_t from, std::uint32_t to)
    {
        auto& faces = faces_of_.at(edge_key(a, b));
        for (std::uint32_t& f : faces)
            if (f == from) f = to;
    }

    /// The longest edge of a triangle (ties broken by the edge's key, so that two triangles agree).
    Edge longest_edge(std::uint32_t f) const
    {
        const Triangle& t = mesh_.triangles[f];
        Edge best{0, 0, 0, -1};
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            const float length = distance(mesh_.positions[a], mesh_.positions[b]);
            const std::uint64_t key = edge_key(a, b);
            if (length > best.length || (length == best.length && key > best.key)) best = {a, b, key, length};
        }
        return best;
    }

    bool needs_split(std::uint32_t f) const
    {
        const Edge e = longest_edge(f);
        const float wanted = options_.max_edge((mesh_.positions[e.a] + mesh_.positions[e.b]) * 0.5f);
        if (!(wanted > 0)) throw UsageError("refine: the wanted edge length must be positive");
        return e.length > wanted;
    }

    std::uint32_t neighbour(std::uint32_t f, const Edge& e) const
    {
        const auto& faces = faces_of_.at(e.key);
        if (faces[1] == crowded) return crowded;
        return faces[0] == f ? faces[1] : faces[0];
    }

    /// Face f = (u, v, w) split at m on its edge u -> v into (u, m, w) (keeping f) and (m, v, w).
    std::uint32_t split_face(std::uint32_t f, std::uint32_t m)
    {
        Triangle t = mesh_.triangles[f];
        const std::uint32_t u = t[0], v = t[1], w = t[2];
        const auto g = static_cast<std::uint32_t>(mesh_.triangles.size());
        mesh_.triangles[f] = {u, m, w};
        mesh_.triangles.push_back({m, v, w});
        attach(u, m, f);
        attach(m, v, g);
        attach(m, w, f);
        attach(m, w, g);
        reassign(v, w, f, g);
        return g;
    }

    /// Rotates face f so that its edge from a to b (either direction) comes first in its order.
    void rotate_to(std::uint32_t f, std::uint32_t a, std::uint32_t b)
    {
        Triangle& t = mesh_.triangles[f];
        for (int r = 0; r < 3; ++r) {
            if ((t[0] == a && t[1] == b) || (t[0] == b && t[1] == a)) return;
            t = {t[1], t[2], t[0]};
        }
    }

    void split(const Edge& e, std::deque<std::uint32_t>& queue)
    {
        if (report_.new_vertices >= options_.max_new_vertices) {
            report_.budget_reached = true;
            return;
        }
        const std::array<std::uint32_t, 2> faces = faces_of_.at(e.key);
        const auto m = static_cast<std::uint32_t>(mesh_.positions.size());
        mesh_.positions.push_back((mesh_.positions[e.a] + mesh_.positions[e.b]) * 0.5f);
        for (VertexAttribute& attribute : mesh_.attributes) {
            const auto n = static_cast<std::size_t>(std::max(attribute.components, 0));
            for (std::size_t k = 0; k < n; ++k)
                attribute.values.push_back(0.5f * (attribute.values[e.a * n + k] + attribute.values[e.b * n + k]));
        }
        ++report_.new_vertices;
        faces_of_.erase(e.key);
        for (std::uint32_t f : faces) {
            if (f == none) continue;
            rotate_to(f, e.a, e.b);
            const std::uint32_t g = split_face(f, m);
            queue.push_back(f);
            queue.push_back(g);
        }
    }

    TriangleMesh& mesh_;
    const RefinementOptions& options_;
    std::unordered_map<std::uint64_t, std::array<std::uint32_t, 2>> faces_of_;
    RefinementReport report_;
};

} // namespace

RefinementReport refine(TriangleMesh& mesh, const RefinementOptions& options)
{
    if (!options.max_edge) throw UsageError("refine: no max_edge function given");
    // Nothing to do, the common case: no edge map is built.
    bool any = false;
    for (const Triangle& t : mesh.triangles) {
        for (int c = 0; c < 3 && !any; ++c) {
            const Vec3f &a = mesh.positions[t[c]], &b = mesh.positions[t[(c + 1) % 3]];
            const float wanted = options.max_edge((a + b) * 0.5f);
            if (!(wanted > 0)) throw UsageError("refine: the wanted edge length must be positive");
            any = distance(a, b) > wanted;
        }
        if (any) break;
    }
    if (!any) return {};
    return Refiner(mesh, options).run();
}

} // namespace stsculpt
