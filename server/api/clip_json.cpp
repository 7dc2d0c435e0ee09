#include "api/clip_json.h"

#include "api/animation_json.h"
#include <cstdio>
#include <string>

#include "stsculpt/representation/copy.h"

namespace stsculpt::api {

std::string representation_reason(const ClipFrame& frame, RepresentationMode mode)
{
    auto percent = [](float e) {
        char text[32];
        std::snprintf(text, sizeof text, "%.2g%%", 100.0 * double(e));
        return std::string(text);
    };
    const float threshold = RepresentationOptions{}.fidelity_threshold;
    switch (frame.kind) {
    case RepresentationKind::mesh: return "closed part";
    case RepresentationKind::stitched_mesh: return "stitched mesh of a version 1.1 clip";
    case RepresentationKind::differential:
        if (mode == RepresentationMode::stamps) return "stamps asked for";
        if (frame.stamp_transfer_error < 0) return "stamp";
        return "stamp within " + percent(threshold) + " of L(F) in place (" + percent(frame.stamp_error) + ") and on a flat target (" +
               percent(frame.stamp_transfer_error) + ")";
    case RepresentationKind::relative_mesh:
        if (mode == RepresentationMode::relative) return "relative mesh asked for";
        if (frame.stamp_error > threshold) return "the stamp misses " + percent(frame.stamp_error) + " of L(F) in place";
        if (frame.stamp_transfer_error > threshold)
            return "the stamp misses " + percent(frame.stamp_transfer_error) + " of L(F) on a flat target";
        return "relative mesh";
    }
    return "";
}

nlohmann::json clip_json(const std::string& id, const Clip& clip)
{
    // Copy-time errors relative to L(F); negative (not measured) as null.
    auto error = [](float e) { return e < 0 ? nlohmann::json(nullptr) : nlohmann::json(e); };
    nlohmann::json features = nlohmann::json::array();
    for (const ClipFeature& f : clip.features) {
        nlohmann::json frames = nlohmann::json::array();
        for (const ClipFrame& fr : f.frames)
            frames.push_back({{"frame", fr.source_frame},
                              {"kind", to_string(fr.kind)},
                              {"reason", representation_reason(fr, clip.mode)},
                              {"stamp_error", error(fr.stamp_error)},
                              {"stamp_transfer_error", error(fr.stamp_transfer_error)},
                              {"round_trip_error", error(fr.round_trip_error)}});
        features.push_back({{"id", f.source_feature_id}, {"start", f.start}, {"end", f.end}, {"frames", std::move(frames)}});
    }
    return {{"id", id},
            {"name", clip.name},
            {"source", clip.source_animation},
            {"frames", clip.frame_count()},
            {"start", clip.start()},
            {"end", clip.end()},
            {"anchor", vec3_json(clip.base)},
            {"up", vec3_json(clip.up)},
            {"representation", to_string(clip.mode)},
            {"bbox", bbox_json(clip.bbox())},
            {"representations",
             {{"mesh", clip.count(RepresentationKind::mesh)},
              {"differential", clip.count(RepresentationKind::differential)},
              {"stitched_mesh", clip.count(RepresentationKind::stitched_mesh)},
              {"relative_mesh", clip.count(RepresentationKind::relative_mesh)}}},
            {"folded_frames", clip_size(clip).folded_frames},
            {"features", std::move(features)}};
}

} // namespace stsculpt::api
