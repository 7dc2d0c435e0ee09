#include "stsculpt/representation/clip.h"

#include <algorithm>
#include <cmath>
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
        for (const ClipFrame& fr : f.frames) {
            box.add(fr.bbox);
            // What the frame carries beyond S: a part's grown rings and what it encloses, a
            // stamp's window with as far as its largest displacement moves a vertex from it.
            for (const Vec3f& p : fr.mesh.positions) box.add(p);
            if (fr.kind == RepresentationKind::differential) {
                const LocalFrame& w = fr.differential.frame;
                const StampImage& image = fr.differential.displacement;
                const std::vector<float>& d = image.texels;
                float reach = 0;
                if (image.channels >= 3)
                    for (std::size_t i = 0; i + 2 < d.size(); i += image.channels)
                        reach = std::max(reach, std::sqrt(d[i] * d[i] + d[i + 1] * d[i + 1] + d[i + 2] * d[i + 2]));
                for (float su : {-1.0f, 1.0f})
                    for (float sv : {-1.0f, 1.0f})
                        for (float sn : {-1.0f, 1.0f})
                            box.add(w.origin + w.tangent * (su * (w.half_u + reach)) + w.bitangent * (sv * (w.half_v + reach)) + w.normal * (sn * reach));
            }
        }
    return box;
}

std::size_t Clip::count(RepresentationKind kind) const
{
    std::size_t n = 0;
    for (const ClipFeature& f : features)
        for (const ClipFrame& fr : f.frames) n += fr.kind == kind;
    return n;
}

std::size_t Clip::memory_bytes() const
{
    const auto image_bytes = [](const StampImage& image) { return image.texels.capacity() * sizeof(float); };
    std::size_t bytes = sizeof(*this) + name.capacity() + source_animation.capacity() + features.capacity() * sizeof(ClipFeature);
    for (const ClipFeature& f : features) {
        bytes += f.frames.capacity() * sizeof(ClipFrame);
        for (const ClipFrame& fr : f.frames) {
            bytes += fr.mesh.memory_bytes() - sizeof(fr.mesh) + fr.base_positions.capacity() * sizeof(Vec3f) +
                     fr.boundary_loops.capacity() * sizeof(fr.boundary_loops[0]);
            for (const auto& loop : fr.boundary_loops) bytes += loop.capacity() * sizeof(std::uint32_t);
            bytes += image_bytes(fr.differential.displacement) + image_bytes(fr.differential.normal) +
                     image_bytes(fr.differential.support);
        }
    }
    return bytes;
}

} // namespace stsculpt
