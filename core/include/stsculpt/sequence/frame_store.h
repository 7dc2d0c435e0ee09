#pragma once
/// \file frame_store.h
/// \brief An animation's frames, loaded lazily and kept under a memory budget.
///
/// Opening a store reads no frame; frame(i) loads on first use and keeps the frame resident until
/// the least recently used frames must go to honour the budget. Readers get a shared_ptr to an
/// immutable Frame: a snapshot that stays valid and unchanged however the store changes afterwards.
/// Derived per-vertex attributes (curvature, regions, feature ids) are attached to a frame's
/// revision: replacing a frame's geometry bumps its revision and drops them.
///
/// Normals come from the file only: a frame has a "normal" attribute when its file stores normals
/// (`.bobj.gz` with nN > 0, PLY nx/ny/nz, NOFF, OBJ with consistent per-vertex `vn`; see
/// mesh_io.h) and none otherwise; loading computes nothing. Code that needs normals computes them
/// with vertex_normals() (stsculpt/geometry/normals.h, area-weighted), as the `.bobj.gz` writer
/// does for a mesh without them; the browser client computes its own for shading.
///
/// Thread safety: every member function may be called concurrently. Two readers asking for the same
/// frame share one load.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "stsculpt/sequence/sequence.h"
#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

/// One frame as a reader sees it. Immutable once published.
struct Frame {
    std::size_t index = 0;
    /// Increases each time the frame's geometry is replaced (0 for the input as read).
    std::uint64_t revision = 0;
    /// The geometry, with the attributes the file carried (e.g. "normal" from `.bobj.gz`).
    std::shared_ptr<const TriangleMesh> mesh;
    /// Derived attributes attached to this revision.
    std::vector<std::shared_ptr<const VertexAttribute>> derived;

    /// A derived attribute, or else one of the mesh's own, or nullptr.
    const VertexAttribute* attribute(std::string_view name) const;
};

struct FrameStoreOptions {
    /// Resident bytes (TriangleMesh::memory_bytes plus derived attributes) the store tries to stay
    /// under. Frames replaced in memory are never evicted (they cannot be re-read) but count.
    std::size_t memory_budget_bytes = std::size_t{2} << 30;
    ReadOptions read;
};

struct FrameStoreStats {
    std::size_t resident_frames = 0;
    std::size_t resident_bytes = 0;
    std::size_t memory_budget_bytes = 0;  ///< the budget in force
    std::uint64_t loads = 0;  ///< frames read from disk
    std::uint64_t hits = 0;  ///< frame() calls answered from memory
    std::uint64_t evictions = 0;
    /// What every frame would take resident: each frame's bytes when it was last resident, and
    /// for frames never read the mean of those; 0 when no frame was read yet.
    std::size_t demand_bytes = 0;
};

class FrameStore {
public:
    /// \pre listing.frames is not empty (list_sequence guarantees it).
    FrameStore(SequenceListing listing, FrameStoreOptions options = {});
    /// A store over frames that exist only in memory (procedural targets, tests); never evicted.
    FrameStore(std::string name, std::vector<TriangleMesh> frames, FrameStoreOptions options = {});
    ~FrameStore();
    FrameStore(const FrameStore&) = delete;
    FrameStore& operator=(const FrameStore&) = delete;

    std::size_t frame_count() const;
    const SequenceListing& listing() const;

    /// The frame, read from disk when not resident.
    /// \throw NotFoundError when index >= frame_count(); IoError / InputError from the reader
    ///        (nothing is cached then, and the next call tries again).
    std::shared_ptr<const Frame> frame(std::size_t index);
    /// The frame if it is resident, else nullptr; never reads.
    std::shared_ptr<const Frame> resident_frame(std::size_t index) const;

    /// Replaces a frame's geometry in memory: revision + 1, derived attributes dropped, the frame
    /// pinned. Returns the new revision. \throw NotFoundError.
    std::uint64_t replace_frame(std::size_t index, TriangleMesh mesh);

    /// Attaches (or replaces by name) a derived attribute to the frame at `revision`.
    /// Returns false and attaches nothing when the frame's revision has moved on or the frame is not
    /// resident any more (the caller computed from a stale snapshot).
    /// \throw NotFoundError; UsageError when the attribute's size does not match the frame.
    bool attach_attribute(std::size_t index, std::uint64_t revision, VertexAttribute attribute);

    /// Drops every frame that can be re-read (a way to release memory; pinned frames stay).
    void evict_all();
    void set_memory_budget(std::size_t bytes);
    FrameStoreStats stats() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

} // namespace stsculpt
