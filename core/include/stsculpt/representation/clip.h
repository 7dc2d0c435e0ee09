#pragma once
/// \file clip.h
/// \brief A clip: one or more copied space-time features with every frame's representation
///        (paper section 5), independent of the animation they came from. "The current feature"
///        of paper section 6; written to and read from the feature file format (feature_file.h).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stsculpt/features/frame_feature.h"
#include "stsculpt/triangle_mesh.h"
#include "stsculpt/vec3.h"

namespace stsculpt {

/// A float image, row-major. Row 0 is the bottom of the stamp (v = -half_v), column 0 its left
/// (u = -half_u), as OpenGL reads back; texel (i, j) has its centre at
/// u = -half_u + (i + 0.5) * 2 half_u / width, v = -half_v + (j + 0.5) * 2 half_v / height.
struct StampImage {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t channels = 0;
    std::vector<float> texels;  ///< width * height * channels

    float at(std::uint32_t i, std::uint32_t j, std::uint32_t c) const { return texels[(std::size_t(j) * width + i) * channels + c]; }
    friend bool operator==(const StampImage&, const StampImage&) = default;
};

/// The orthographic frame of a stamp: an orthonormal basis (tangent, bitangent, normal) at the
/// centre of mass of the smoothed part S', and the half extents of the stamp window along the
/// tangent (u) and bitangent (v).
struct LocalFrame {
    Vec3f origin{};
    Vec3f tangent{1, 0, 0};
    Vec3f bitangent{0, 1, 0};
    Vec3f normal{0, 0, 1};
    float half_u = 0;
    float half_v = 0;

    /// World point -> (u, v, n) coordinates in this frame.
    Vec3f to_local(const Vec3f& p) const
    {
        const Vec3f d = p - origin;
        return {dot(d, tangent), dot(d, bitangent), dot(d, normal)};
    }
    /// World direction -> local components (no translation), and back.
    Vec3f direction_to_local(const Vec3f& d) const { return {dot(d, tangent), dot(d, bitangent), dot(d, normal)}; }
    Vec3f direction_to_world(const Vec3f& l) const { return tangent * l.x + bitangent * l.y + normal * l.z; }
    friend bool operator==(const LocalFrame&, const LocalFrame&) = default;
};

/// The differential representation (tau_d, tau_n) of a frame feature with a boundary.
struct DifferentialRepresentation {
    LocalFrame frame;
    /// 3 channels: disp = pos(S) - pos(S') (equation 6) in local (u, v, n) components.
    StampImage displacement;
    /// 3 channels: the unit normal of S' in local components.
    StampImage normal;
    /// 1 channel: 1 where S' covers the texel, 0 elsewhere (the stamp's support).
    StampImage support;
    /// Share of S' projected area that overlaps itself (a fold: overhang, crown wall); 0 when
    /// S' projects one-to-one. Where it folds the stamp keeps the layer nearest along +normal.
    float fold_fraction = 0;
    friend bool operator==(const DifferentialRepresentation&, const DifferentialRepresentation&) = default;
};

/// mesh: a closed part copied as it is (paper 5.1). differential: the stamp (paper 5.1).
/// stitched_mesh: an open part kept as a mesh with its boundary loops and placed rigidly; insertion
/// removes the target region the loops enclose and zips S's loops to the hole's
/// (insert_stitched_mesh, insertion.h). Written by version 1.1; read and pasted as before.
/// relative_mesh: an open part kept as a mesh relative to its smoothed base S' (seating.h): pasted,
/// it is re-seated on the target surface, keeping overhangs, folds and crowns.
enum class RepresentationKind : std::uint8_t { mesh = 0, differential = 1, stitched_mesh = 2, relative_mesh = 3 };

/// "mesh", "differential", "stitched_mesh", "relative_mesh".
const char* to_string(RepresentationKind kind);

/// How copy represents open frame features (RepresentationOptions::mode):
/// automatic: the stamp where it reproduces the frame in place and on a flat target within the
/// fidelity threshold, else the relative mesh; stamps: every open frame a stamp (the paper);
/// relative: every open frame a relative mesh. Closed frames are meshes in every mode.
enum class RepresentationMode : std::uint8_t { automatic = 0, stamps = 1, relative = 2 };

/// "auto", "stamps", "relative".
const char* to_string(RepresentationMode mode);
/// The inverse of to_string. 	hrow UsageError naming the accepted values.
RepresentationMode representation_mode_from_string(std::string_view name);

/// One frame of one copied feature.
struct ClipFrame {
    std::uint32_t source_frame = 0;  ///< frame index in the source animation
    RepresentationKind kind = RepresentationKind::mesh;
    FrameFeatureStats stats;
    BoundingBox bbox;  ///< of S in source coordinates
    /// kind == mesh: the independent mesh M(F^t); kind == stitched_mesh or relative_mesh: the
    /// part S. Source coordinates.
    TriangleMesh mesh;
    /// kind == stitched_mesh or relative_mesh: S's boundary loops, each a closed cycle of indices
    /// into `mesh` following the direction of S's boundary edges (as S's triangles orient them).
    std::vector<std::vector<std::uint32_t>> boundary_loops;
    /// kind == relative_mesh: per vertex of `mesh`, its point on the smoothed base S' (equal to the
    /// vertex on S's boundary), source coordinates.
    std::vector<Vec3f> base_positions;
    DifferentialRepresentation differential;  ///< kind == differential
    /// Open parts, measured at copy time on the input frame cut then inserted back in place: the
    /// largest per-vertex distance to the input relative to L(F) (bbox.diagonal()), an upper bound
    /// of that round trip's symmetric Hausdorff distance. `stamp_error` with the differential
    /// representation, `round_trip_error` with the one chosen (`kind`): the stitched mesh is chosen
    /// where the stamp's error exceeds StampOptions::fidelity_threshold and the stitched mesh does
    /// better. Negative when not measured (closed parts, files written before version 1.1).
    float stamp_error = -1;
    float round_trip_error = -1;
    /// Open parts in automatic mode (version 1.2): the stamp pasted on a flat target at the
    /// height of its base, the largest distance from a vertex of S to the result, relative to L(F)
    /// (a stamp flattens overhangs and crowns that a transfer should keep). Negative when not
    /// measured.
    float stamp_transfer_error = -1;
};

/// One copied space-time feature.
struct ClipFeature {
    std::uint32_t source_feature_id = 0;
    std::uint32_t start = 0;  ///< source frames, inclusive; frames.size() == end - start + 1
    std::uint32_t end = 0;
    std::vector<ClipFrame> frames;
};

struct Clip {
    std::string name;
    std::string source_animation;  ///< a display name or path of the source sequence
    float source_characteristic_length = 0;  ///< L(M) of the source animation
    std::vector<ClipFeature> features;
    /// The base: the point of the undisturbed surface the clip stands on, which a paste's position
    /// places, and the surface's unit normal there (source coordinates). Set by copy (clip_base in
    /// copy.h); files before version 1.2 get it from their frames when read.
    Vec3f base{};
    Vec3f up{0, 0, 1};
    /// The mode the open frames were represented in.
    RepresentationMode mode = RepresentationMode::automatic;

    /// Earliest start and latest end over the features (source frames).
    std::uint32_t start() const;
    std::uint32_t end() const;
    /// end() - start() + 1, or 0 for an empty clip.
    std::uint32_t frame_count() const;
    /// Extent over all frames in source coordinates: of each frame's S and of what it carries
    /// (a mesh's or part's vertices, a stamp's window).
    BoundingBox bbox() const;
    /// Frames of each representation kind over all features.
    std::size_t count(RepresentationKind kind) const;
    /// Heap bytes held (capacities: meshes, loops, base positions, stamp images), for the
    /// server's clip memory cap.
    std::size_t memory_bytes() const;
};

} // namespace stsculpt
