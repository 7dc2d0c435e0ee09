#include "api/clip_json.h"

#include "api/animation_json.h"
#include "stsculpt/representation/copy.h"

namespace stsculpt::api {

nlohmann::json clip_json(const std::string& id, const Clip& clip)
{
    // Copy-time round-trip errors relative to L(F); negative (not measured) as null.
    auto error = [](float e) { return e < 0 ? nlohmann::json(nullptr) : nlohmann::json(e); };
    nlohmann::json features = nlohmann::json::array();
    for (const ClipFeature& f : clip.features) {
        nlohmann::json frames = nlohmann::json::array();
        for (const ClipFrame& fr : f.frames)
            frames.push_back({{"frame", fr.source_frame},
                              {"kind", to_string(fr.kind)},
                              {"stamp_error", error(fr.stamp_error)},
                              {"round_trip_error", error(fr.round_trip_error)}});
        features.push_back({{"id", f.source_feature_id}, {"start", f.start}, {"end", f.end}, {"frames", std::move(frames)}});
    }
    return {{"id", id},
            {"name", clip.name},
            {"source", clip.source_animation},
            {"frames", clip.frame_count()},
            {"start", clip.start()},
            {"end", clip.end()},
            {"anchor", vec3_json(clip.anchor())},
            {"bbox", bbox_json(clip.bbox())},
            {"representations",
             {{"mesh", clip.count(RepresentationKind::mesh)},
              {"differential", clip.count(RepresentationKind::differential)},
              {"stitched_mesh", clip.count(RepresentationKind::stitched_mesh)}}},
            {"folded_frames", clip_size(clip).folded_frames},
            {"features", std::move(features)}};
}

} // namespace stsculpt::api
