#include "stsculpt/representation/copy.h"

#include <algorithm>
#include <set>

#include "stsculpt/error.h"
#include "stsculpt/parallel.h"
#include "stsculpt/representation/insertion.h"

namespace stsculpt {

namespace {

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

Clip copy_features(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids,
                   Rasterizer& rasterizer, const StampOptions& options, const ProgressControl& control)
{
    const std::vector<const SpaceTimeFeature*> features = resolve(detector, ids);
    Clip clip;
    clip.source_animation = frames.listing().name;
    clip.source_characteristic_length = detector.characteristic_length();
    struct Job {
        std::size_t feature, k;
    };
    std::vector<Job> jobs;
    for (std::size_t i = 0; i < features.size(); ++i) {
        const SpaceTimeFeature& f = *features[i];
        clip.features.push_back({f.id, f.start, f.end, std::vector<ClipFrame>(f.frames.size())});
        for (std::size_t k = 0; k < f.frames.size(); ++k) jobs.push_back({i, k});
    }
    parallel_for(
        jobs.size(),
        [&](std::size_t j) {
            const SpaceTimeFeature& f = *features[jobs[j].feature];
            const std::size_t t = f.start + jobs[j].k;
            const std::shared_ptr<const Frame> frame = frames.frame(t);
            const VertexAdjacency& adjacency = detector.adjacency(t);
            clip.features[jobs[j].feature].frames[jobs[j].k] =
                represent_frame_feature(*frame->mesh, adjacency, detector.components(t), std::int32_t(f.components[jobs[j].k]),
                                        f.frames[jobs[j].k], std::uint32_t(t), rasterizer, detector.characteristic_length(),
                                        options);
        },
        control);
    return clip;
}

std::vector<std::pair<std::size_t, TriangleMesh>> cut_features(FeatureDetector& detector, FrameStore& frames,
                                                               std::span<const std::uint32_t> ids)
{
    const std::vector<const SpaceTimeFeature*> features = resolve(detector, ids);
    std::vector<std::pair<std::size_t, TriangleMesh>> result;
    std::size_t first = frames.frame_count(), last = 0;
    for (const SpaceTimeFeature* f : features) {
        first = std::min<std::size_t>(first, f->start);
        last = std::max<std::size_t>(last, f->end);
    }
    for (std::size_t t = first; t <= last; ++t) {
        // Differential parts first (their positions refer to the frame's vertex order), then the
        // closed parts' vertices removed all at once.
        const std::shared_ptr<const Frame> frame = frames.frame(t);
        const VertexAdjacency& adjacency = detector.adjacency(t);
        TriangleMesh mesh = *frame->mesh;
        MeshPart removed;
        bool touched = false;
        for (const SpaceTimeFeature* f : features) {
            if (t < f->start || t > f->end) continue;
            touched = true;
            const std::size_t k = t - f->start;
            const MeshPart part = extract_part(*frame->mesh, adjacency, detector.components(t), std::int32_t(f->components[k]));
            if (f->frames[k].closed) {
                removed.source_vertex.insert(removed.source_vertex.end(), part.source_vertex.begin(), part.source_vertex.end());
            } else if (!part.mesh.triangles.empty()) {
                TriangleMesh cut = cut_part(mesh, part, RepresentationKind::differential);
                mesh.positions = std::move(cut.positions);
            }
        }
        if (!touched) continue;
        if (!removed.source_vertex.empty()) mesh = cut_part(mesh, removed, RepresentationKind::mesh);
        result.emplace_back(t, std::move(mesh));
    }
    return result;
}

ClipSize clip_size(const Clip& clip, const StampOptions& options)
{
    ClipSize size;
    for (const ClipFeature& f : clip.features)
        for (const ClipFrame& fr : f.frames) {
            if (fr.kind == RepresentationKind::mesh) {
                size.mesh_vertices += fr.mesh.vertex_count();
            } else {
                size.texels += std::size_t(fr.differential.displacement.width) * fr.differential.displacement.height;
                size.folded_frames += fr.differential.fold_fraction > options.fold_report_threshold;
            }
        }
    return size;
}

} // namespace stsculpt
