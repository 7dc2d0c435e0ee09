#include "stsculpt/representation/clip.h"

#include <algorithm>
#include <limits>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt {

const char* to_string(RepresentationKind kind)
{
    switch (kind) {
    case RepresentationKind::mesh: return "mesh";
    case RepresentationKind::differential: return "differential";
    case RepresentationKind::stitched_mesh: return "stitched_mesh";
    case RepresentationKind::relative_mesh: return "relative_mesh";
    }
    return "unknown";
}

const char* to_string(RepresentationMode mode)
{
    switch (mode) {
    case RepresentationMode::automatic: return "auto";
    case RepresentationMode::stamps: return "stamps";
    case RepresentationMode::relative: return "relative";
    }
    return "unknown";
}

RepresentationMode representation_mode_from_string(std::string_view name)
{
    for (RepresentationMode m : {RepresentationMode::automatic, RepresentationMode::stamps, RepresentationMode::relative})
        if (name == to_string(m)) return m;
    throw UsageError("unknown representation \"" + std::string(name) + "\": expected auto, stamps or relative");
}

std::uint32_t Clip::start() const
{
    std::uint32_t s = std::numeric_limits<std::uint32_t>::max();
    for (const ClipFeature& f : features) s = std::min(s, f.start);
    return features.empty() ? 0 : s;
}

std::uint32_t Clip::end() const
{
    std::uint32_t e = 0;
    for (const ClipFeature& f : features) e = std::max(e, f.end);
    return e;
}

std::uint32_t Clip::frame_count() const { return features.empty() ? 0 : end() - start() + 1; }

BoundingBox Clip::bbox() const
{
    BoundingBox box;
    for (const ClipFeature& f : features)
        for (const ClipFrame& fr : f.frames) box.add(fr.bbox);
    return box;
}

std::size_t Clip::count(RepresentationKind kind) const
{
    std::size_t n = 0;
    for (const ClipFeature& f : features)
        for (const ClipFrame& fr : f.frames) n += fr.kind == kind;
    return n;
}

} // namespace stsculpt
