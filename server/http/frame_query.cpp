#include "http/frame_query.h"

#include <algorithm>
#include <optional>
#include <set>
#include <sstream>

#include "http/transport.h"
#include "stsculpt/error.h"

namespace stsculpt::server {

std::vector<std::string> parse_attribute_list(const std::string& list)
{
    static const std::set<std::string> known{"curvature", "region", "feature"};
    std::vector<std::string> out;
    if (list.empty()) return out;
    std::stringstream in(list);
    std::string name;
    while (std::getline(in, name, ',')) {
        if (!known.count(name))
            throw UsageError("unknown attribute '" + name.substr(0, 64) + "' (expected curvature, region, feature)");
        if (std::find(out.begin(), out.end(), name) != out.end())
            throw UsageError("attribute '" + name + "' is listed twice");
        out.push_back(name);
    }
    if (list.back() == ',') throw UsageError("empty attribute name in '" + list.substr(0, 64) + "'");
    return out;
}

namespace {

/// A decimal of at most 9 digits (so it fits any size_t), or nullopt.
std::optional<std::size_t> small_decimal(const std::string& text)
{
    if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    return std::stoul(text);
}

/// Query parameter `name` as a whole number from `low` to 999999999 (`what` it counts names it
/// in the error). \pre req has the parameter. \throw UsageError.
std::size_t query_number(const httplib::Request& req, const char* name, std::size_t low, const char* what)
{
    const std::string text = req.get_param_value(name);
    const std::optional<std::size_t> value = small_decimal(text);
    if (!value || *value < low)
        throw UsageError(std::string("query parameter '") + name + "' must be " + what + " from " + std::to_string(low) +
                         " to 999999999, got '" + text.substr(0, 16) + "'");
    return *value;
}

} // namespace

FrameRequest parse_frame_request(const httplib::Request& req, const std::string& t)
{
    FrameRequest r;
    const std::optional<std::size_t> frame = small_decimal(t);
    if (!frame) throw UsageError("frame '" + t.substr(0, 16) + "' must be a non-negative integer");
    r.t = *frame;
    r.edited = parse_flag01(req, "edited", true);
    r.attributes = parse_attribute_list(req.has_param("attributes") ? req.get_param_value("attributes") : "");
    const std::string format = req.has_param("format") ? req.get_param_value("format") : "";
    const std::string accept = req.get_header_value("Accept");
    if (format == "ply" || (format.empty() && accept.find("application/ply") != std::string::npos))
        r.format = FrameFormat::ply;
    else if (format == "obj" || (format.empty() && accept.find("model/obj") != std::string::npos))
        r.format = FrameFormat::obj;
    else if (format.empty() || format == "draco")
        r.format = FrameFormat::draco;
    else
        throw UsageError("query parameter 'format' must be draco, ply or obj");
    if (req.has_param("lod")) r.lod_triangles = query_number(req, "lod", 1, "a triangle budget");
    return r;
}

std::optional<DetectionPlayhead> parse_detection_playhead(const httplib::Request& req)
{
    if (!req.has_param("playhead")) {
        if (req.has_param("window")) throw UsageError("query parameter 'window' needs 'playhead'");
        return std::nullopt;
    }
    DetectionPlayhead playhead;
    playhead.frame = query_number(req, "playhead", 0, "a frame number");
    if (req.has_param("window")) playhead.window = query_number(req, "window", 1, "a frame count");
    return playhead;
}

} // namespace stsculpt::server
