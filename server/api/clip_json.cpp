#include "api/clip_json.h"

#include "api/animation_json.h"
#include "stsculpt/representation/copy.h"

namespace stsculpt::api {

nlohmann::json clip_json(const std::string& id, const Clip& clip)
{
    nlohmann::json features = nlohmann::json::array();
    for (const ClipFeature& f : clip.features)
        features.push_back({{"id", f.source_feature_id}, {"start", f.start}, {"end", f.end}});
    return {{"id", id},
            {"name", clip.name},
            {"source", clip.source_animation},
            {"frames", clip.frame_count()},
            {"start", clip.start()},
            {"end", clip.end()},
            {"anchor", vec3_json(clip.anchor())},
            {"bbox", bbox_json(clip.bbox())},
            {"representations",
             {{"mesh", clip.count(RepresentationKind::mesh)}, {"differential", clip.count(RepresentationKind::differential)}}},
            {"folded_frames", clip_size(clip).folded_frames},
            {"features", std::move(features)}};
}

} // namespace stsculpt::api
