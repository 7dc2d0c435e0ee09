#include "api/animation_json.h"

namespace stsculpt::api {

nlohmann::json vec3_json(const Vec3f& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

nlohmann::json bbox_json(const BoundingBox& box)
{
    if (box.empty()) return {{"min", nullptr}, {"max", nullptr}};
    return {{"min", vec3_json(box.min)}, {"max", vec3_json(box.max)}};
}

nlohmann::json animation_json(const std::string& id, const SequenceListing& listing, std::uint64_t revision,
                              const BoundingBox& bbox, const std::vector<FrameCounts>& frame_info)
{
    nlohmann::json frames = nlohmann::json::array();
    for (const FrameCounts& c : frame_info) frames.push_back({{"vertices", c.vertices}, {"faces", c.faces}});
    nlohmann::json gaps = nlohmann::json::array();
    for (const SequenceGap& g : listing.gaps) gaps.push_back({g.first, g.last});
    nlohmann::json numbers = nlohmann::json::array();
    for (const SequenceFrameFile& f : listing.frames) numbers.push_back(f.number);
    return {{"id", id},
            {"name", listing.name},
            {"source", listing.source},
            {"format", std::string(format_name(listing.format))},
            {"frames", listing.frames.size()},
            {"revision", revision},
            {"bbox", bbox_json(bbox)},
            {"frame_info", std::move(frames)},
            {"frame_numbers", std::move(numbers)},
            {"gaps", std::move(gaps)}};
}

} // namespace stsculpt::api
