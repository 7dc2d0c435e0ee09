#pragma once
/// \file edit_model.h
/// \brief The non-destructive edit stack over an animation's input frames (paper section 6):
///        cuts and pastes with their parameters, evaluated per frame, cached, undoable.
///
/// An edited frame is its input frame with, in stack order, every cut that touches it applied,
/// then every paste inserted (pastes add: overlapping displacements sum; then stitched meshes,
/// then meshes). Each evaluated frame is
/// cached under the model's revision, and a change invalidates exactly the frames the changed
/// edits touch (before and after the change). Every change bumps the revision; undo and redo are
/// changes too, and give back bit-identical frames.
///
/// Frames where a stamp or stitched mesh is pasted also keep their prepared insertion target (the
/// input frame after its cuts, with its adjacency and k-d tree; meshes alone are appended and need
/// none) under a memory budget, so that evaluating such a frame
/// again after a paste's parameters changed (a gizmo drag) does not rebuild it. It is reused while
/// the input frame's revision and the frame's cuts are unchanged.
///
/// Not thread-safe: the caller serialises (the server holds one lock per animation).

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "stsculpt/edit/curves.h"
#include "stsculpt/representation/clip.h"
#include "stsculpt/representation/insertion.h"
#include "stsculpt/sequence/frame_store.h"

namespace stsculpt {

/// Where and when a clip is pasted (spec cli.md `paste`). Clip time runs over the clip's frames
/// 0 .. frame_count - 1; target frame t shows clip time (t - start_frame) * time_scale.
struct PasteParameters {
    /// Where the clip's base (Clip::base) lands: a point of the target's surface seats the clip on
    /// it. Open frames are seated on the target surface wherever they land (seating.h); closed
    /// parts (a falling drop) keep their height above the base.
    Vec3f position{};
    Quat rotation{};  ///< about the base
    Vec3f scale{1, 1, 1};  ///< about the base, along the clip's source axes
    /// Raises (or, negative, lowers) the base above `position` along the clip's placed up axis:
    /// closed parts move with it; open frames stay seated on the target surface.
    float height = 0;
    float start_frame = 0;  ///< target frame of the clip's first frame
    float time_scale = 1;  ///< > 0; 0.5 lasts twice as long
    float fade_in = 0;  ///< target frames over which the weight rises linearly from 0 to 1
    float fade_out = 0;  ///< target frames over which it falls back to 0 at the end
    /// Per clip frame, an offset added to the position (trajectory editing), interpolated
    /// linearly between edited frames and held constant beyond the first and last.
    std::map<std::uint32_t, Vec3f> trajectory;
    /// Keyframed parameters over clip time; where a curve has keys it replaces the constant above
    /// (weight multiplies the fades).
    Vec3Curve position_curve;
    QuatCurve rotation_curve;
    Vec3Curve scale_curve;
    FloatCurve weight_curve;

    friend bool operator==(const PasteParameters&, const PasteParameters&) = default;
};

/// \throw UsageError naming the first parameter out of range (non-finite values, a scale factor of
///        0, time_scale <= 0, negative fades, a zero rotation).
void validate(const PasteParameters& parameters);

/// A clip referred to by the edits: the clip itself and where it is stored (for project files).
struct ClipReference {
    std::shared_ptr<const Clip> clip;
    std::string file;  ///< path of its feature file, as written in project files
    std::uint32_t checksum = 0;  ///< CRC-32 of that file's bytes
};

struct PasteEdit {
    ClipReference clip;
    PasteParameters parameters;
    std::string id;  ///< stable name given by the caller (the server's paste id); may be empty
};

/// A cut of the input's frames: per source frame, the vertices (input vertex indices) of each cut
/// frame feature and whether it was closed (deleted) or open (replaced by S').
struct CutEdit {
    struct Part {
        std::uint32_t frame = 0;
        bool closed = false;
        std::vector<std::uint32_t> vertices;
        friend bool operator==(const Part&, const Part&) = default;
    };
    std::vector<Part> parts;
    std::string label;  ///< e.g. the cut feature ids, for the history
    std::string id;  ///< stable name given by the caller; may be empty
};

using Edit = std::variant<PasteEdit, CutEdit>;

/// The frames an edit touches in a target of `frame_count` frames, sorted.
std::vector<std::size_t> frames_touched(const Edit& edit, std::size_t frame_count);

/// The placement and weight of a paste at target frame t, and the one or two clip frames it
/// shows there. Retiming: two neighbouring differential frames are blended linearly; a mesh,
/// stitched or relative mesh frame shows where it is the nearest frame (the later one at exactly
/// halfway), moved `share` of the way toward the other frame (an in-between, inbetween.h) when
/// both have its kind. Meshes and stitched meshes show whole wherever the weight is > 0 (geometry
/// that changes the topology cannot fade); a relative mesh's offsets are multiplied by it. A target
/// frame shows the clip when its clip time lies within 1e-4 of the clip's range (rounding of
/// start_frame and time_scale); frames_touched uses the same test.
struct PasteSample {
    struct Layer {
        std::size_t feature = 0;  ///< index into clip.features
        std::size_t frame = 0;  ///< index into that feature's frames
        float weight = 0;  ///< blend weight times fade and weight curve
        std::size_t toward = 0;  ///< mesh kinds: the neighbouring frame moved toward (when share > 0)
        float share = 0;  ///< mesh kinds: how far toward it, below 0.5
    };
    std::vector<Layer> layers;
    Placement placement;
};
/// nullopt when the paste shows nothing at t.
std::optional<PasteSample> sample_paste(const PasteEdit& paste, std::size_t t);

struct HistoryEntry {
    std::string description;  ///< "paste wave.stsclip at frame 3", "cut feature 42", "move paste 1"
    std::uint64_t revision = 0;  ///< the revision after this change
    friend bool operator==(const HistoryEntry&, const HistoryEntry&) = default;
};

/// One recorded change of the stack, as undo and redo apply it: edit `index` before and after it.
/// An add has no `before`, a remove no `after`, a replace both.
struct EditChange {
    enum class Kind { add, replace, remove };
    Kind kind = Kind::add;
    std::size_t index = 0;
    std::optional<Edit> before, after;
};

/// The stack and its undo history without any cache: what a saved editing session keeps so that
/// the model can be made again with the same edits, undo and redo steps and revision (the
/// server's durable sessions).
struct EditHistory {
    std::vector<Edit> base;  ///< the stack before changes[0] (changes folded by the history bound)
    std::vector<EditChange> changes;  ///< oldest first
    std::vector<HistoryEntry> entries;  ///< one per change, same order
    std::size_t position = 0;  ///< changes[0 .. position) are applied
    std::uint64_t revision = 0;
    std::uint64_t first = 0;  ///< changes ever folded into `base`: the ordinal of changes[0]
};

struct EditModelOptions {
    /// Bytes of prepared insertion targets kept (least recently used ones go first; the one just
    /// used always stays). About 5 MB per 50k-vertex frame.
    std::size_t prepared_target_budget_bytes = std::size_t{256} << 20;
    /// Bytes of evaluated frames kept (TriangleMesh::memory_bytes; least recently read ones go
    /// first; the one just evaluated always stays). An evicted frame is evaluated again when next
    /// read, to the same bytes. A frame no edit changes is the input's own mesh, not a copy, and
    /// counts here while the model holds it (the input store may have let it go).
    std::size_t edited_frame_budget_bytes = std::size_t{256} << 20;
    /// Undo history kept: when a new change makes it longer than `history_limit`, its oldest
    /// `history_fold` changes are folded into the base (they can no longer be undone), so between
    /// history_limit - history_fold + 1 and history_limit steps stay undoable. Folding several at
    /// once keeps a saved session from rewriting its base on every change. \pre 1 <= history_fold
    /// <= history_limit.
    std::size_t history_limit = 1000;
    std::size_t history_fold = 100;
};

class EditModel {
public:
    /// \pre `input` outlives the model.
    explicit EditModel(FrameStore& input, EditModelOptions options = {});
    /// A model with a saved stack and history (history_state() of another model over the same
    /// input): the same edits, undo and redo steps and revision; no frame is evaluated.
    /// \throw UsageError when the history does not hold together (a change's index out of range
    ///        for the stack it applies to, a missing before or after, entries and changes of
    ///        different lengths, a position past the end, a paste without a clip).
    EditModel(FrameStore& input, EditHistory history, EditModelOptions options = {});
    ~EditModel();
    EditModel(const EditModel&) = delete;
    EditModel& operator=(const EditModel&) = delete;

    std::size_t frame_count() const;
    std::uint64_t revision() const;

    /// The edits in stack order.
    const std::vector<Edit>& edits() const;

    /// Appends an edit. Returns its index. \throw UsageError (invalid parameters, a cut vertex out
    /// of range is found at evaluation).
    std::size_t add(Edit edit, std::string description = {});
    /// Replaces edit i (a gizmo drag, a retime). \throw NotFoundError, UsageError.
    void replace(std::size_t index, Edit edit, std::string description = {});
    /// Removes edit i. \throw NotFoundError.
    void remove(std::size_t index, std::string description = {});

    bool can_undo() const;
    bool can_redo() const;
    /// Reverts the last change (or redoes the last undone one). \throw UsageError when none.
    void undo();
    void redo();
    /// The changes in order, up to the current one (redoable ones after `position()`).
    const std::vector<HistoryEntry>& history() const;
    std::size_t history_position() const;
    /// The recorded changes, history()[i] describing changes()[i], and the stack they start from.
    const std::vector<EditChange>& changes() const;
    const std::vector<Edit>& history_base() const;
    /// How many changes the bound has folded into history_base() so far (EditHistory::first).
    std::uint64_t history_first() const;
    /// A copy of the stack and history, for EditModel(input, history).
    EditHistory history_state() const;

    /// The edited frame t: from cache, or evaluated. \throw NotFoundError.
    std::shared_ptr<const TriangleMesh> frame(std::size_t t);
    /// Frames whose evaluation changed in the last change (for SSE announcements).
    const std::vector<std::size_t>& last_changed_frames() const;

    struct Stats {
        std::uint64_t evaluations = 0;  ///< frames evaluated (cache misses)
        std::uint64_t cache_hits = 0;
        std::uint64_t targets_prepared = 0;  ///< insertion targets built (cuts applied, index built)
        std::uint64_t targets_reused = 0;  ///< evaluations that reused a prepared target
        std::uint64_t correspondences = 0;  ///< in-between correspondences computed (the rest were cached)
        std::size_t edited_frame_bytes = 0;  ///< evaluated frames held now (<= their budget, or one frame)
        std::size_t prepared_target_bytes = 0;  ///< prepared insertion targets held now (likewise)
    };
    Stats stats() const;
    const EditModelOptions& options() const;
    /// Changes both budgets, evicting at once what is over them.
    void set_memory_budgets(std::size_t edited_frame_bytes, std::size_t prepared_target_bytes);

private:
    struct State;
    std::unique_ptr<State> state_;
};

} // namespace stsculpt
