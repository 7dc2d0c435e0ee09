#include "stsculpt/representation/insertion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "geometry/point_kd_tree.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/normals.h"
#include "stsculpt/geometry/refinement.h"
#include "stsculpt/representation/representation.h"
#include "stsculpt/representation/seating.h"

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

/// The scaled source's edge length a stamp was made for: two texels (its resolution rule) times
/// the placement's smallest scale.
float stamp_edge(const DifferentialRepresentation& stamp, const Placement& placement)
{
    const LocalFrame& f = stamp.frame;
    const auto& image = stamp.displacement;
    if (image.width == 0 || image.height == 0) return 0;
    const float texel = std::min(2 * f.half_u / float(image.width), 2 * f.half_v / float(image.height));
    const float scale = std::min({std::fabs(placement.scale.x), std::fabs(placement.scale.y), std::fabs(placement.scale.z)});
    return 2 * texel * scale;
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

bool refine_under_stamp(InsertionTarget& target, const DifferentialRepresentation& stamp, const Placement& placement, float feature_length)
{
    const LocalFrame& frame = stamp.frame;
    const float fine = stamp_edge(stamp, placement);
    if (!(fine > 0) || target.mesh().vertex_count() == 0) return false;
    const TriangleMesh& mesh = target.mesh();
    // The window's box, centred on the target's surface as insert_differential's.
    const float half_n = 0.5f * feature_length;
    const float seat = frame.to_local(unplace(placement, mesh.positions[target.nearest_vertex(placement.apply(frame.origin))])).z;
    auto local = [&](const Vec3f& q) { return frame.to_local(unplace(placement, q)); };
    // Local units to placed ones: the smallest scale, as for `fine`.
    const float scale = std::min({std::fabs(placement.scale.x), std::fabs(placement.scale.y), std::fabs(placement.scale.z)});
    auto in_window = [&](const Vec3f& l) {
        return std::fabs(l.x) <= frame.half_u && std::fabs(l.y) <= frame.half_v && std::fabs(l.z - seat) <= half_n;
    };
    // The target's edges measured as the stamp's resolution rule measured the source's: lengths
    // projected on the stamp's plane, at their 10th percentile (StampOptions::edge_quantile), so
    // that a target at the source's own resolution (a paste in place) is never refined.
    std::vector<float> lengths;
    for (const Triangle& t : mesh.triangles) {
        const Vec3f a = local(mesh.positions[t[0]]), b = local(mesh.positions[t[1]]), c = local(mesh.positions[t[2]]);
        if (!in_window(a) || !in_window(b) || !in_window(c)) continue;
        for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
            if (const float l = scale * std::hypot(p.x - q.x, p.y - q.y); l > 0) lengths.push_back(l);
    }
    if (lengths.empty()) return false;
    const std::size_t k = lengths.size() / 10;
    std::nth_element(lengths.begin(), lengths.begin() + std::ptrdiff_t(k), lengths.end());
    if (!(lengths[k] > 3 * fine)) return false;
    RefinementOptions options;
    options.max_edge = [&](const Vec3f& p) {
        const Vec3f l = local(p);
        if (std::fabs(l.z - seat) > half_n) return INFINITY;
        const float du = std::max(0.0f, std::fabs(l.x) - frame.half_u), dv = std::max(0.0f, std::fabs(l.y) - frame.half_v);
        return fine + 0.5f * scale * std::hypot(du, dv);
    };
    const float area = 4 * frame.half_u * frame.half_v * scale * scale;
    options.max_new_vertices = std::size_t(std::min(8.0f * area / (fine * fine), 4e6f)) + 1000;
    TriangleMesh refined = mesh;
    if (refine(refined, options).new_vertices == 0) return false;
    target.replace_mesh(std::move(refined));
    return true;
}

InsertionReport insert_differential(InsertionTarget& target, const DifferentialRepresentation& stamp,
                                    const Placement& placement, float feature_length, float weight)
{
    if (!std::isfinite(weight)) throw UsageError("insertion weight must be finite");
    InsertionReport report;
    if (weight == 0) return report;
    TriangleMesh& mesh = target.mesh();
    const LocalFrame& frame = stamp.frame;
    // Pi: breadth-first from n0 over the vertices inside the placed box. The box is centred on the
    // target's surface at n0's height along the stamp's normal, not at the stamp's own centre: a
    // stamp placed above or below the surface (a paste whose base is not at the height this
    // frame's S' had) still sits on it.
    std::uint32_t n0 = target.nearest_vertex(placement.apply(frame.origin));
    const float half_n = 0.5f * feature_length;
    float seat = frame.to_local(unplace(placement, mesh.positions[n0])).z;
    auto inside_box = [&](const Vec3f& q) {
        const Vec3f l = frame.to_local(unplace(placement, q));
        return std::fabs(l.x) <= frame.half_u && std::fabs(l.y) <= frame.half_v && std::fabs(l.z - seat) <= half_n;
    };
    // A target much coarser than the stamp (an ocean's 17 cm under a wake's 4 cm, scaled) is
    // refined first where the stamp lands, so that its detail has vertices to move.
    if (refine_under_stamp(target, stamp, placement, feature_length)) {
        n0 = target.nearest_vertex(placement.apply(frame.origin));
        seat = frame.to_local(unplace(placement, mesh.positions[n0])).z;
    }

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
    TriangleMesh pi_smooth;
    pi_smooth.positions = smooth_interior(pi.mesh, fixed);
    pi_smooth.triangles = pi.mesh.triangles;
    const std::vector<Vec3f> pi_normals = vertex_normals(pi_smooth);

    float sample[3], stored_normal[3];
    for (std::size_t i = 0; i < pi.source_vertex.size(); ++i) {
        Vec3f& position = mesh.positions[pi.source_vertex[i]];
        const Vec3f& l = local[i];
        sample_bilinear(stamp.displacement, frame, l.x, l.y, sample);
        const Vec3f d_local{sample[0], sample[1], sample[2]};
        if (d_local == Vec3f{}) continue;
        sample_bilinear(stamp.normal, frame, l.x, l.y, stored_normal);
        const Vec3f d = placement.apply_direction(frame.direction_to_world(d_local));
        const Vec3f n0_placed = placement.apply_normal(frame.direction_to_world({stored_normal[0], stored_normal[1], stored_normal[2]}));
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

InsertionReport insert_clip_frame(InsertionTarget& target, const ClipFrame& frame, const Placement& placement, float weight)
{
    if (frame.kind == RepresentationKind::differential)
        return insert_differential(target, frame.differential, placement, frame.bbox.diagonal(), weight);
    if (frame.kind == RepresentationKind::relative_mesh) return insert_relative_mesh(target, frame, placement, weight);
    // A mesh or stitched mesh cannot be faded geometrically: absent at weight 0.
    if (!std::isfinite(weight)) throw UsageError("insertion weight must be finite");
    if (weight <= 0) return {};
    if (frame.kind == RepresentationKind::stitched_mesh)
        return insert_stitched_mesh(target, frame.mesh, frame.boundary_loops, placement);
    InsertionReport report;
    insert_mesh(target, frame.mesh, placement, &report);
    return report;
}

} // namespace stsculpt
