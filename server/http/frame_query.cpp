#include "http/frame_query.h"

#include <algorithm>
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

FrameRequest parse_frame_request(const httplib::Request& req, const std::string& t)
{
    FrameRequest r;
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
        throw UsageError("frame '" + t.substr(0, 16) + "' must be a non-negative integer");
    r.t = std::stoul(t);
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
    if (req.has_param("lod")) {
        const std::string lod = req.get_param_value("lod");
        if (lod.empty() || lod.size() > 9 || lod.find_first_not_of("0123456789") != std::string::npos || std::stoul(lod) < 1)
            throw UsageError("query parameter 'lod' must be a triangle budget from 1 to 999999999, got '" + lod.substr(0, 16) + "'");
        r.lod_triangles = std::stoul(lod);
    }
    return r;
}

} // namespace stsculpt::server
