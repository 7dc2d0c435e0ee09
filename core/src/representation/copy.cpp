#include "stsculpt/representation/copy.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include "representation/insertion_detail.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/closest_point.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/parallel.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/representation/seating.h"

namespace stsculpt {

using detail::absent;

namespace {

Placement in_place(const ClipBase& base)
{
    Placement p;
    p.pivot = base.point;
    p.up = base.up;
    return p;
}

/// The stamp pasted on a flat target at the height of its base (ClipFrame::stamp_transfer_error):
/// a grid over the stamp window and a fifth around it, spaced like S's median edge but fine enough
/// that refine_under_stamp leaves it (under three times the stamp's edge, two texels), in the plane
/// of the stamp's frame; the truth is S with S' moved onto that plane.
float stamp_transfer_error(const MeshPart& part, std::span<const Vec3f> smoothed, const DifferentialRepresentation& stamp,
                           float feature_length)
{
    const LocalFrame& f = stamp.frame;
    std::vector<float> edges;
    for (const Triangle& t : part.mesh.triangles)
        for (int c = 0; c < 3; ++c) edges.push_back(distance(part.mesh.positions[t[c]], part.mesh.positions[t[(c + 1) % 3]]));
    if (edges.empty() || !(f.half_u > 0) || !(f.half_v > 0) || stamp.displacement.width == 0 || stamp.displacement.height == 0) return 0;
    std::nth_element(edges.begin(), edges.begin() + std::ptrdiff_t(edges.size() / 2), edges.end());
    const float half_u = 1.2f * f.half_u, half_v = 1.2f * f.half_v;
    const float texel = std::min(2 * f.half_u / float(stamp.displacement.width), 2 * f.half_v / float(stamp.displacement.height));
    const float spacing = std::max(std::min(edges[edges.size() / 2], 2.5f * 2 * texel), std::max(half_u, half_v) / 256.0f);
    const auto nu = std::uint32_t(std::ceil(2 * half_u / spacing)) + 1, nv = std::uint32_t(std::ceil(2 * half_v / spacing)) + 1;
    TriangleMesh plane;
    plane.positions.reserve(std::size_t(nu) * nv);
    for (std::uint32_t j = 0; j < nv; ++j)
        for (std::uint32_t i = 0; i < nu; ++i) {
            const float u = -half_u + 2 * half_u * float(i) / float(nu - 1), v = -half_v + 2 * half_v * float(j) / float(nv - 1);
            plane.positions.push_back(f.origin + f.tangent * u + f.bitangent * v);
        }
    for (std::uint32_t j = 0; j + 1 < nv; ++j)
        for (std::uint32_t i = 0; i + 1 < nu; ++i) {
            const std::uint32_t a = j * nu + i, b = a + 1, c = a + nu, d = c + 1;
            plane.triangles.push_back({a, b, d});
            plane.triangles.push_back({a, d, c});
        }
    InsertionTarget target(std::move(plane));
    insert_differential(target, stamp, {}, feature_length);
    const ClosestPoint to_result(target.mesh());
    float worst = 0;
    for (std::size_t i = 0; i < smoothed.size(); ++i) {
        const Vec3f on_plane = smoothed[i] - f.normal * dot(smoothed[i] - f.origin, f.normal);
        worst = std::max(worst, to_result(part.mesh.positions[i] - smoothed[i] + on_plane).distance);
    }
    return worst / std::max(feature_length, 1e-30f);
}

/// Where the drop of a clip with no open frame stands: straight below its centre on the rest of
/// its source frame (the highest surface point under it), else the centre.
ClipBase base_below(const TriangleMesh& frame, std::span<const std::int32_t> labels, std::int32_t component, const Vec3f& centre)
{
    ClipBase base;
    base.point = centre;
    float best = -INFINITY;
    for (const Triangle& t : frame.triangles) {
        if (labels[t[0]] == component || labels[t[1]] == component || labels[t[2]] == component) continue;
        const Vec3f &a = frame.positions[t[0]], &b = frame.positions[t[1]], &c = frame.positions[t[2]];
        const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if (area == 0) continue;
        const float l0 = ((b.x - centre.x) * (c.y - centre.y) - (b.y - centre.y) * (c.x - centre.x)) / area;
        const float l1 = ((c.x - centre.x) * (a.y - centre.y) - (c.y - centre.y) * (a.x - centre.x)) / area;
        const float l2 = 1 - l0 - l1;
        if (l0 < 0 || l1 < 0 || l2 < 0) continue;
        const float z = l0 * a.z + l1 * b.z + l2 * c.z;
        if (z <= centre.z && z > best) best = z;
    }
    if (best > -INFINITY) base.point.z = best;
    return base;
}

std::vector<const SpaceTimeFeature*> resolve(const FeatureDetector& detector, std::span<const std::uint32_t> ids)
{
    if (!detector.has_result()) throw UsageError("no detection result yet: run detection first");
    if (ids.empty()) throw UsageError("no feature selected");
    std::set<std::uint32_t> seen;
    std::vector<const SpaceTimeFeature*> result;
    for (std::uint32_t id : ids) {
        if (!seen.insert(id).second) throw UsageError("feature " + std::to_string(id) + " selected twice");
        const auto index = detector.find_feature(id);
        if (!index) throw NotFoundError("no feature " + std::to_string(id));
        result.push_back(&detector.features()[*index]);
    }
    return result;
}

} // namespace

ClipFrame represent_frame_feature(const TriangleMesh& frame, const VertexAdjacency& adjacency,
                                  std::span<const std::int32_t> labels, std::int32_t component, const FrameFeatureStats& stats,
                                  std::uint32_t source_frame, Rasterizer& rasterizer, float characteristic_length,
                                  const ClipBase& base, const RepresentationOptions& options)
{
    ClipFrame result;
    result.source_frame = source_frame;
    result.stats = stats;
    MeshPart part = stats.closed ? extract_part(frame, adjacency, labels, component) : feature_part(frame, adjacency, labels, component);
    result.bbox = part.mesh.bounding_box();
    if (stats.closed) {
        result.kind = RepresentationKind::mesh;
        result.mesh = std::move(part.mesh);
        return result;
    }
    result.kind = RepresentationKind::differential;
    // A component no triangle lies in (a strip one vertex wide) has no surface to represent: its
    // representation is empty and inserts nothing.
    if (part.mesh.triangles.empty()) return result;
    const std::vector<Vec3f> smoothed = smooth_interior(part.mesh, part.fixed);
    auto relative = [&](const ClipFrame& measured) {
        ClipFrame r = build_relative(part, feature_base(frame, part));
        r.source_frame = source_frame;
        r.stats = stats;
        r.bbox = result.bbox;
        r.stamp_error = measured.stamp_error;
        r.stamp_transfer_error = measured.stamp_transfer_error;
        r.round_trip_error = round_trip_error(frame, part, r, base);
        return r;
    };
    if (options.mode == RepresentationMode::relative) return relative(result);
    result.differential = build_differential(part, smoothed, rasterizer, characteristic_length, options.stamp);
    result.stamp_error = result.round_trip_error = round_trip_error(frame, part, result, base);
    if (options.mode == RepresentationMode::stamps) return result;
    if (!(result.stamp_error > options.fidelity_threshold)) {
        result.stamp_transfer_error = stamp_transfer_error(part, smoothed, result.differential, result.bbox.diagonal());
        if (!(result.stamp_transfer_error > options.fidelity_threshold)) return result;
    }
    // The relative mesh, unless it does worse in place (a part it cannot seat: a ring up the
    // tank's walls seen from above).
    ClipFrame seated = relative(result);
    return seated.round_trip_error <= result.stamp_error ? seated : result;
}

namespace {

/// Frame t's labels with `components` relabelled to the lowest of them, and that label (-1 when
/// none is given): several parts of a frame represented, cut and pasted as one.
struct Relabelled {
    std::vector<std::int32_t> labels;
    std::int32_t label = -1;
};

Relabelled merge_components(std::vector<std::int32_t> labels, std::vector<std::uint32_t> components)
{
    Relabelled r;
    r.labels = std::move(labels);
    if (components.empty()) return r;
    std::sort(components.begin(), components.end());
    r.label = std::int32_t(components.front());
    if (components.size() > 1)
        for (std::int32_t& l : r.labels)
            if (l >= 0 && std::binary_search(components.begin(), components.end(), std::uint32_t(l))) l = r.label;
    return r;
}

/// The open (closed) parts of feature f at frame t: its frame features there that are (not) closed.
std::vector<std::uint32_t> parts_at(const FeatureDetector& detector, const SpaceTimeFeature& f, std::size_t t, bool closed)
{
    std::vector<std::uint32_t> result;
    if (t < f.start || t > f.end) return result;
    const auto stats = detector.frame_features(t);
    for (std::uint32_t c : f.parts[t - f.start])
        if (stats[c].closed == closed) result.push_back(c);
    return result;
}

FrameFeatureStats stats_of(const FeatureDetector& detector, std::size_t t, std::span<const std::uint32_t> parts)
{
    const auto stats = detector.frame_features(t);
    std::vector<FrameFeatureStats> members;
    for (std::uint32_t c : parts) members.push_back(stats[c]);
    return union_stats(members);
}

/// A frame's open parts of every selected feature present there, merged into one: parts that
/// overlap (features of one clip, parts of one feature, grown to where they stand) are
/// represented, cut and pasted once, by the first selected feature with an open part there.
struct MergedFrame {
    Relabelled merged;
    std::size_t carrier = ~std::size_t{0};  ///< the feature (index into the selection) that holds the merged open part
    std::vector<std::uint32_t> parts;  ///< the components merged
};

MergedFrame merge_open_parts(const FeatureDetector& detector, std::span<const SpaceTimeFeature* const> features, std::size_t t)
{
    MergedFrame m;
    for (std::size_t i = 0; i < features.size(); ++i) {
        const std::vector<std::uint32_t> open = parts_at(detector, *features[i], t, false);
        if (open.empty()) continue;
        if (m.carrier == ~std::size_t{0}) m.carrier = i;
        m.parts.insert(m.parts.end(), open.begin(), open.end());
    }
    m.merged = merge_components(detector.components(t), m.parts);
    return m;
}

} // namespace

ClipBase clip_base(FeatureDetector& detector, FrameStore& frames, std::span<const SpaceTimeFeature* const> features)
{
    // The earliest frame with an open part, else the first frame of the earliest feature.
    const SpaceTimeFeature* first = nullptr;
    std::size_t open_t = ~std::size_t{0};
    for (const SpaceTimeFeature* f : features) {
        if (!first || f->start < first->start) first = f;
        for (std::size_t t = f->start; t <= f->end && t < open_t; ++t)
            if (!parts_at(detector, *f, t, false).empty()) {
                open_t = t;
                break;
            }
    }
    if (!first) return {};
    const bool open = open_t != ~std::size_t{0};
    const std::size_t t = open ? open_t : first->start;
    const std::shared_ptr<const Frame> frame = frames.frame(t);
    if (!open) {
        const Relabelled drop = merge_components(detector.components(t), first->parts.front());
        return base_below(*frame->mesh, drop.labels, drop.label, first->frames.front().center);
    }
    // The open parts of every selected feature at that frame, as copy represents them.
    const MergedFrame merged = merge_open_parts(detector, features, t);
    const MeshPart part = feature_part(*frame->mesh, *detector.adjacency(t), merged.merged.labels, merged.merged.label);
    if (part.mesh.triangles.empty())
        return base_below(*frame->mesh, merged.merged.labels, merged.merged.label, stats_of(detector, t, merged.parts).center);
    TriangleMesh s_prime;
    s_prime.positions = feature_base(*frame->mesh, part);
    s_prime.triangles = part.mesh.triangles;
    // Up: the normal of the surface the feature stands on, not of its own base (a small base
    // beside a hull leans): the mean normal of the frame's triangles facing within 30 degrees of
    // the base's normal, where that leans less than 60 degrees from +z, the up axis of liquid
    // caches (a ring along the tank's walls has no base to stand on).
    const LocalFrame local = fit_local_frame(s_prime);
    if (local.normal.z < 0.5f) return {local.origin, {0, 0, 1}};
    Vec3f surface{};
    for (const Triangle& tr : frame->mesh->triangles) {
        const Vec3f& a = frame->mesh->positions[tr[0]];
        const Vec3f n = cross(frame->mesh->positions[tr[1]] - a, frame->mesh->positions[tr[2]] - a);
        if (dot(n, local.normal) > 0.866f * norm(n)) surface += n;
    }
    return {local.origin, sqrnorm(surface) > 0 ? normalized(surface) : local.normal};
}

Clip copy_features(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids,
                   Rasterizer& rasterizer, const RepresentationOptions& options, const ProgressControl& control)
{
    const std::vector<const SpaceTimeFeature*> features = resolve(detector, ids);
    Clip clip;
    clip.source_animation = frames.listing().name;
    clip.source_characteristic_length = detector.characteristic_length();
    clip.mode = options.mode;
    const ClipBase base = clip_base(detector, frames, features);
    clip.base = base.point;
    clip.up = base.up;

    // Each selected feature is one clip feature. On a frame where it has open parts, its frame
    // there holds every selected feature's open parts merged (merge_open_parts), or nothing when
    // an earlier selected feature holds them; where it has only closed parts, it holds them as one
    // mesh. A feature with open and closed parts on some frames (a wave shedding spray) gets a
    // second clip feature with the same source id over those frames, holding the closed parts
    // there (nothing on the frames between).
    struct Job {
        std::size_t layer, k, feature;
        bool closed;  ///< represent the feature's closed parts (else the merged open parts, or nothing)
    };
    std::vector<Job> jobs;
    for (std::size_t i = 0; i < features.size(); ++i) {
        const SpaceTimeFeature& f = *features[i];
        const std::size_t main = clip.features.size();
        clip.features.push_back({f.id, f.start, f.end, std::vector<ClipFrame>(f.frames.size())});
        std::size_t first_mixed = ~std::size_t{0}, last_mixed = 0;
        for (std::size_t k = 0; k < f.frames.size(); ++k) {
            const bool has_open = !parts_at(detector, f, f.start + k, false).empty();
            const bool has_closed = !parts_at(detector, f, f.start + k, true).empty();
            jobs.push_back({main, k, i, !has_open});
            if (has_open && has_closed) first_mixed = std::min(first_mixed, k), last_mixed = k;
        }
        if (first_mixed == ~std::size_t{0}) continue;
        const std::size_t extra = clip.features.size();
        clip.features.push_back({f.id, f.start + std::uint32_t(first_mixed), f.start + std::uint32_t(last_mixed),
                                 std::vector<ClipFrame>(last_mixed - first_mixed + 1)});
        for (std::size_t k = first_mixed; k <= last_mixed; ++k) jobs.push_back({extra, k - first_mixed, i, true});
    }
    parallel_for(
        jobs.size(),
        [&](std::size_t j) {
            const Job& job = jobs[j];
            const ClipFeature& layer = clip.features[job.layer];
            const std::size_t t = layer.start + job.k;
            ClipFrame& out = clip.features[job.layer].frames[job.k];
            const std::shared_ptr<const Frame> frame = frames.frame(t);
            const std::shared_ptr<const VertexAdjacency> adjacency = detector.adjacency(t);
            const std::vector<std::uint32_t> parts = parts_at(detector, *features[job.feature], t, job.closed);
            if (job.closed && !parts.empty()) {
                const Relabelled drops = merge_components(detector.components(t), parts);
                out = represent_frame_feature(*frame->mesh, *adjacency, drops.labels, drops.label, stats_of(detector, t, parts),
                                              std::uint32_t(t), rasterizer, detector.characteristic_length(), base, options);
                return;
            }
            const MergedFrame merged = merge_open_parts(detector, features, t);
            if (parts.empty() || merged.carrier != job.feature) {
                // Nothing of this feature's here, or its open parts are held by another feature's
                // frame, merged with it: this one adds nothing.
                out.source_frame = std::uint32_t(t);
                out.stats = parts.empty() ? features[job.feature]->frames[t - features[job.feature]->start] : stats_of(detector, t, parts);
                out.kind = RepresentationKind::differential;
                return;
            }
            out = represent_frame_feature(*frame->mesh, *adjacency, merged.merged.labels, merged.merged.label,
                                          stats_of(detector, t, merged.parts), std::uint32_t(t), rasterizer,
                                          detector.characteristic_length(), base, options);
        },
        control);
    return clip;
}

std::vector<CutPart> cut_parts(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids)
{
    const std::vector<const SpaceTimeFeature*> features = resolve(detector, ids);
    std::size_t first = frames.frame_count(), last = 0;
    for (const SpaceTimeFeature* f : features) {
        first = std::min<std::size_t>(first, f->start);
        last = std::max<std::size_t>(last, f->end);
    }
    std::vector<CutPart> parts;
    for (std::size_t t = first; t <= last && first <= last; ++t) {
        const std::shared_ptr<const Frame> frame = frames.frame(t);
        const std::shared_ptr<const VertexAdjacency> adjacency = detector.adjacency(t);
        const MergedFrame merged = merge_open_parts(detector, features, t);
        if (merged.carrier != ~std::size_t{0})
            parts.push_back({std::uint32_t(t), false,
                             feature_part(*frame->mesh, *adjacency, merged.merged.labels, merged.merged.label).source_vertex});
        std::vector<std::int32_t> labels;  // read once per frame, when a closed part needs them
        for (const SpaceTimeFeature* f : features) {
            std::vector<std::uint32_t> closed_parts = parts_at(detector, *f, t, true);
            if (closed_parts.empty()) continue;
            std::sort(closed_parts.begin(), closed_parts.end());
            CutPart closed{std::uint32_t(t), true, {}};
            if (labels.empty()) labels = detector.components(t);
            for (std::uint32_t v = 0; v < labels.size(); ++v)
                if (labels[v] >= 0 && std::binary_search(closed_parts.begin(), closed_parts.end(), std::uint32_t(labels[v])))
                    closed.vertices.push_back(v);
            parts.push_back(std::move(closed));
        }
    }
    return parts;
}

std::vector<std::pair<std::size_t, TriangleMesh>> cut_features(FeatureDetector& detector, FrameStore& frames,
                                                               std::span<const std::uint32_t> ids)
{
    std::vector<std::pair<std::size_t, TriangleMesh>> result;
    const std::vector<CutPart> parts = cut_parts(detector, frames, ids);
    for (std::size_t i = 0; i < parts.size();) {
        // A frame's open part first (its positions refer to the frame's vertex order), then its
        // closed parts' vertices removed all at once.
        const std::uint32_t t = parts[i].frame;
        const std::shared_ptr<const Frame> frame = frames.frame(t);
        const std::shared_ptr<const VertexAdjacency> adjacency = detector.adjacency(t);
        TriangleMesh mesh = *frame->mesh;
        MeshPart removed;
        for (; i < parts.size() && parts[i].frame == t; ++i) {
            if (parts[i].closed) {
                removed.source_vertex.insert(removed.source_vertex.end(), parts[i].vertices.begin(), parts[i].vertices.end());
                continue;
            }
            std::vector<std::int32_t> labels(mesh.vertex_count(), -1);
            for (std::uint32_t v : parts[i].vertices) labels[v] = 0;
            const MeshPart part = extract_part(*frame->mesh, *adjacency, labels, 0);
            if (!part.mesh.triangles.empty()) mesh.positions = cut_part(mesh, part, RepresentationKind::differential).positions;
        }
        if (!removed.source_vertex.empty()) mesh = cut_part(mesh, removed, RepresentationKind::mesh);
        result.emplace_back(t, std::move(mesh));
    }
    return result;
}

TriangleMesh cut_part(const TriangleMesh& frame, const MeshPart& part, RepresentationKind kind)
{
    TriangleMesh result;
    if (kind != RepresentationKind::mesh) {
        result = frame;
        const std::vector<Vec3f> base = feature_base(frame, part);
        for (std::size_t i = 0; i < part.source_vertex.size(); ++i) result.positions[part.source_vertex[i]] = base[i];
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

float round_trip_error(const TriangleMesh& frame, const MeshPart& part, const ClipFrame& representation, const ClipBase& base)
{
    if (representation.kind == RepresentationKind::mesh) throw UsageError("round_trip_error: a mesh representation has no round trip to measure");
    const float length = std::max(representation.bbox.diagonal(), 1e-30f);
    InsertionTarget target(cut_part(frame, part, representation.kind));
    float worst = 0;
    if (representation.kind == RepresentationKind::differential) {
        insert_differential(target, representation.differential, in_place(base), representation.bbox.diagonal());
        for (std::size_t v = 0; v < frame.vertex_count(); ++v)
            worst = std::max(worst, distance(frame.positions[v], target.mesh().positions[v]));
        return worst / length;
    }
    detail::PieceMap map;
    const InsertionReport report =
        representation.kind == RepresentationKind::stitched_mesh
            ? detail::stitch(target, representation.mesh, representation.boundary_loops, in_place(base), &map)
            : detail::seat_relative(target, representation, in_place(base), 1.0f, &map);
    if (report.open_loops > 0) return INFINITY;  // a crack: not a round trip at all
    const std::vector<Vec3f>& result = target.mesh().positions;
    std::vector<std::uint32_t> part_of(frame.vertex_count(), absent);
    for (std::uint32_t i = 0; i < part.source_vertex.size(); ++i) part_of[part.source_vertex[i]] = i;
    std::unique_ptr<ClosestPoint> surface;  // for target vertices taken out and not put back
    for (std::uint32_t v = 0; v < frame.vertex_count(); ++v) {
        const Vec3f& p = frame.positions[v];
        if (map.target_to_result[v] != absent) worst = std::max(worst, distance(p, result[map.target_to_result[v]]));
        if (part_of[v] != absent) {
            worst = std::max(worst, distance(p, result[map.part_to_result[part_of[v]]]));
        } else if (map.target_to_result[v] == absent) {
            if (!surface) surface = std::make_unique<ClosestPoint>(target.mesh());
            worst = std::max(worst, (*surface)(p).distance);
        }
    }
    return worst / length;
}

ClipSize clip_size(const Clip& clip, const StampOptions& options)
{
    ClipSize size;
    for (const ClipFeature& f : clip.features)
        for (const ClipFrame& fr : f.frames) {
            if (fr.kind != RepresentationKind::differential) {
                size.mesh_vertices += fr.mesh.vertex_count();
            } else {
                size.texels += std::size_t(fr.differential.displacement.width) * fr.differential.displacement.height;
                size.folded_frames += fr.differential.fold_fraction > options.fold_report_threshold;
            }
        }
    return size;
}

} // namespace stsculpt
