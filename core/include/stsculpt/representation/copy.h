#pragma once
/// \file copy.h
/// \brief Copy and cut (paper section 6): selected space-time features of a detected animation
///        become a clip, every frame represented (section 5.1); a cut also yields the frames with
///        the features taken out.

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "stsculpt/features/detection.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/rasterizer.h"
#include "stsculpt/representation/representation.h"

namespace stsculpt {

struct RepresentationOptions {
    RepresentationMode mode = RepresentationMode::automatic;
    StampOptions stamp;
    /// automatic mode: a stamp is kept where its round trip in place (ClipFrame::stamp_error) and
    /// its paste on a flat target (ClipFrame::stamp_transfer_error) both stay within this share
    /// of L(F); the relative mesh is used elsewhere.
    float fidelity_threshold = 0.01f;
};

/// Where a clip stands (Clip::base, Clip::up): the area-weighted centre of the smoothed base S'
/// of the earliest open frame feature (fit_local_frame): for a crown that starts as a falling
/// drop, the point of the pool where the drop lands, not the drop; and the mean normal of that
/// frame's surface facing within 30 degrees of S''s normal (the pool's, not a small base's). +z
/// is the up axis of liquid caches (Mantaflow's, the generators'): an S' normal leaning more than
/// 60 degrees from it (a ring along the tank's walls) gives up = +z. A clip with no open frame stands where its
/// first frame's centre, seen straight down (-z), meets the rest of that source frame (a drop
/// above a pool: the pool under it), with up = +z; with nothing below, at that centre.
struct ClipBase {
    Vec3f point{};
    Vec3f up{0, 0, 1};
};

/// One frame feature as a clip frame. A closed part is a mesh. An open part (feature_part: inner
/// holes filled) is, by options.mode, a stamp, a relative mesh (seating.h), or in automatic mode
/// the stamp where it passes both fidelity measures (RepresentationOptions) and the relative mesh
/// otherwise, unless the relative mesh's own round trip is worse than the stamp's (a part it
/// cannot seat). Every error measured is kept in the clip frame (stamp_error, stamp_transfer_error,
/// round_trip_error of the kind chosen). `base` is the clip's: the round trips paste in place
/// about it, projecting along its up axis as a paste does.
ClipFrame represent_frame_feature(const TriangleMesh& frame, const VertexAdjacency& adjacency,
                                  std::span<const std::int32_t> labels, std::int32_t component,
                                  const FrameFeatureStats& stats, std::uint32_t source_frame,
                                  Rasterizer& rasterizer, float characteristic_length, const ClipBase& base,
                                  const RepresentationOptions& options = {});

/// The base of a clip of these features (see ClipBase). \pre detector.has_result().
ClipBase clip_base(FeatureDetector& detector, FrameStore& frames, std::span<const SpaceTimeFeature* const> features);

/// Builds the clip of the features with these ids (in the order given), with its base (ClipBase)
/// and options.mode. Each selected feature is a ClipFeature. On a frame where it has open parts,
/// every selected feature's open parts there are represented as one part (their grown parts
/// overlap), held by the first of them in the order given; the others' frames there are empty
/// stamps that insert nothing. Where a feature has only closed parts, they are one mesh. A feature
/// with both open and closed parts on some frames (a connected feature: a wave shedding spray, a
/// crown breaking into drops) gets a second ClipFeature with the same source id, spanning those
/// frames, that holds the closed parts (empty stamps on the frames between). Frames are
/// represented in parallel over every core; the rasterizer is shared (both implementations are
/// thread-safe).
/// \pre detector.has_result(); the frames have not changed since detection ran.
/// \throw NotFoundError for an unknown id; UsageError for an empty list or a repeated id.
Clip copy_features(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids,
                   Rasterizer& rasterizer, const RepresentationOptions& options = {}, const ProgressControl& control = {});

/// The parts a cut of these features takes out, frame by frame in frame order: per frame, the
/// open part (feature_part of the open components of every selected feature present there, merged
/// into one, as copy_features represents them) first, then, per selected feature, its closed
/// components there (one part).
struct CutPart {
    std::uint32_t frame = 0;
    bool closed = false;
    std::vector<std::uint32_t> vertices;  ///< frame vertex indices, increasing
};
/// \pre detector.has_result(). \throw as copy_features.
std::vector<CutPart> cut_parts(FeatureDetector& detector, FrameStore& frames, std::span<const std::uint32_t> ids);

/// The frames of the animation with cut_parts cut out (cut_part), as (frame index, new mesh) pairs
/// in frame order; a frame several features touch is cut once for all of them. The frame store
/// is not changed: the caller (the edit model) decides what to do with them.
std::vector<std::pair<std::size_t, TriangleMesh>> cut_features(FeatureDetector& detector, FrameStore& frames,
                                                               std::span<const std::uint32_t> ids);

/// Cuts a frame feature out of its frame (paper section 6, "cut"): a closed part's vertices and
/// triangles are deleted (the remaining vertices keep their order), a part with a boundary has its
/// vertices moved to its base (feature_base: the calm level where the frame has one), whatever its
/// representation. Returns the new frame;
/// the input is untouched, so it stays recoverable.
TriangleMesh cut_part(const TriangleMesh& frame, const MeshPart& part, RepresentationKind kind);

/// The round trip of an open part's representation (ClipFrame::stamp_error, round_trip_error):
/// `part` cut out of `frame` (cut_part), `representation` inserted back in place about `base`, and
/// the largest distance from an input vertex to where it ended up
/// (or, for one no longer in the result, to the result's surface), relative to L(F).
/// \pre representation.kind is differential, stitched_mesh or relative_mesh and was built from this
///      part of this frame.
float round_trip_error(const TriangleMesh& frame, const MeshPart& part, const ClipFrame& representation,
                       const ClipBase& base = {});

/// The size of a clip's stamps and meshes, for reports: texels over all stamps and mesh vertices.
struct ClipSize {
    std::size_t texels = 0;
    std::size_t mesh_vertices = 0;
    std::size_t folded_frames = 0;  ///< differential frames whose fold_fraction exceeds the report threshold
};
ClipSize clip_size(const Clip& clip, const StampOptions& options = {});

} // namespace stsculpt
