#pragma once
/// \file frame_feature.h
/// \brief A frame feature (paper section 4.2: one connected component C_k^t of R^t) and its
///        geometric summary, the input of aggregation (section 4.3).

#include <cstdint>
#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt {

/// The statistics of one connected component of a frame's region of interest.
struct FrameFeatureStats {
    std::uint32_t vertex_count = 0;
    /// Lowest vertex index of the component: a key that is stable across re-runs on the same frame.
    std::uint32_t first_vertex = 0;
    /// True when the part has no border inside the mesh and no mesh-boundary edge: a whole closed
    /// connected piece of liquid such as a droplet (paper section 5: mesh representation).
    bool closed = false;
    /// Area-weighted centre of the part's surface C(S).
    Vec3f center{};
    /// Surface area A(S) of the triangles whose three corners are in the part.
    float area = 0;
    /// Enclosed volume V(S) by the divergence theorem; meaningful only when closed (0 otherwise).
    float volume = 0;
    /// Vertices of the part in the band along the domain's walls (FrameWalls, segmentation.h); 0
    /// when the statistics were computed without one. Detection only: clip files do not keep it.
    std::uint32_t wall_vertex_count = 0;
    /// Mean of the per-vertex curvature given to the statistics (detection: the diffused
    /// curvature, units of 1 / L(M)) over the part's vertices; 0 without one. Detection only.
    float mean_curvature = 0;

    friend bool operator==(const FrameFeatureStats&, const FrameFeatureStats&) = default;
};

/// The frame features of one frame, in component order (component k is features[k]).
using FrameFeatures = std::vector<FrameFeatureStats>;

} // namespace stsculpt
