#include "stsculpt/edit/edit_model.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>
#include <unordered_map>

#include "stsculpt/error.h"
#include "stsculpt/geometry/topology.h"
#include "stsculpt/representation/inbetween.h"
#include "stsculpt/representation/representation.h"
#include "stsculpt/representation/copy.h"

namespace stsculpt {

namespace {

bool finite3(const Vec3f& v) { return is_finite(v); }

/// The trajectory offset at clip time tau: linear between edited frames, held beyond them.
Vec3f trajectory_offset(const std::map<std::uint32_t, Vec3f>& trajectory, float tau)
{
    if (trajectory.empty()) return {};
    const auto after = trajectory.lower_bound(std::uint32_t(std::max(0.0f, std::ceil(tau))));
    if (after == trajectory.begin()) return after->second;
    if (after == trajectory.end()) return std::prev(after)->second;
    const auto before = std::prev(after);
    if (float(after->first) <= tau) return after->second;
    const float s = (tau - float(before->first)) / float(after->first - before->first);
    return before->second * (1 - s) + after->second * s;
}

/// Applies the cuts of frame t (input vertex indices) to a copy of the input frame.
TriangleMesh apply_cuts(const TriangleMesh& input, const std::vector<const CutEdit::Part*>& parts, std::size_t t)
{
    TriangleMesh mesh = input;
    if (parts.empty()) return mesh;
    const VertexAdjacency adjacency = vertex_adjacency(input);
    MeshPart removed;
    for (const CutEdit::Part* part : parts) {
        std::vector<std::int32_t> labels(input.vertex_count(), -1);
        for (std::uint32_t v : part->vertices) {
            if (v >= input.vertex_count())
                throw UsageError("cut of frame " + std::to_string(t) + " names vertex " + std::to_string(v) +
                                 " but the frame has " + std::to_string(input.vertex_count()));
            labels[v] = 0;
        }
        if (part->closed) {
            removed.source_vertex.insert(removed.source_vertex.end(), part->vertices.begin(), part->vertices.end());
            continue;
        }
        const MeshPart p = extract_part(input, adjacency, labels, 0);
        if (p.mesh.triangles.empty()) continue;
        const std::vector<Vec3f> base = feature_base(input, p);
        for (std::size_t i = 0; i < p.source_vertex.size(); ++i) mesh.positions[p.source_vertex[i]] = base[i];
    }
    if (!removed.source_vertex.empty()) {
        std::sort(removed.source_vertex.begin(), removed.source_vertex.end());
        removed.source_vertex.erase(std::unique(removed.source_vertex.begin(), removed.source_vertex.end()),
                                    removed.source_vertex.end());
        mesh = cut_part(mesh, removed, RepresentationKind::mesh);
    }
    return mesh;
}

} // namespace

void validate(const PasteParameters& p)
{
    if (!finite3(p.position)) throw UsageError("paste position must be finite");
    const float qn = p.rotation.w * p.rotation.w + p.rotation.x * p.rotation.x + p.rotation.y * p.rotation.y +
                     p.rotation.z * p.rotation.z;
    if (!std::isfinite(qn) || !(qn > 0)) throw UsageError("paste rotation must be a finite non-zero quaternion");
    if (!finite3(p.scale) || p.scale.x == 0 || p.scale.y == 0 || p.scale.z == 0)
        throw UsageError("paste scale factors must be finite and non-zero");
    if (!std::isfinite(p.height)) throw UsageError("paste height must be finite, got " + format_number(p.height));
    if (!std::isfinite(p.start_frame))
        throw UsageError("paste start frame must be finite, got " + format_number(p.start_frame));
    if (!(p.time_scale > 0) || !std::isfinite(p.time_scale))
        throw UsageError("paste time scale must be finite and > 0, got " + format_number(p.time_scale));
    for (const auto& [fade, name] : {std::pair{p.fade_in, "fade in"}, std::pair{p.fade_out, "fade out"}})
        if (!(fade >= 0) || !std::isfinite(fade))
            throw UsageError(std::string("paste ") + name + " must be finite and >= 0, got " + format_number(fade));
    for (const auto& [frame, offset] : p.trajectory)
        if (!finite3(offset)) throw UsageError("trajectory offset of clip frame " + std::to_string(frame) + " is not finite");
    validate(p.position_curve, "position");
    validate(p.rotation_curve, "rotation");
    validate(p.scale_curve, "scale");
    validate(p.weight_curve, "weight");
    for (const auto& k : p.scale_curve.keys)
        if (k.value.x == 0 || k.value.y == 0 || k.value.z == 0) throw UsageError("scale keys must be non-zero");
}

namespace {

/// How far outside the clip's time range a target frame still shows the clip's first or last
/// frame: float rounding of (t - start_frame) * time_scale must not drop an end frame.
constexpr float clip_time_slack = 1e-4f;

/// The clip time target frame t shows, or nullopt when the paste shows nothing there. The one
/// test both frames_touched and sample_paste use, so that invalidation matches evaluation.
std::optional<float> paste_clip_time(const PasteParameters& p, std::uint32_t clip_frames, std::size_t t)
{
    if (clip_frames == 0) return std::nullopt;
    const float tau = (float(t) - p.start_frame) * p.time_scale;
    if (tau < -clip_time_slack || tau > float(clip_frames - 1) + clip_time_slack) return std::nullopt;
    return std::clamp(tau, 0.0f, float(clip_frames - 1));
}

} // namespace

std::vector<std::size_t> frames_touched(const Edit& edit, std::size_t frame_count)
{
    std::vector<std::size_t> frames;
    if (const auto* paste = std::get_if<PasteEdit>(&edit)) {
        const std::uint32_t clip_frames = paste->clip.clip->frame_count();
        if (clip_frames == 0 || frame_count == 0) return frames;
        const PasteParameters& p = paste->parameters;
        // Candidates one frame wider than the exact range on both sides; paste_clip_time decides.
        const double last = double(p.start_frame) + double(clip_frames - 1) / double(p.time_scale);
        const double first = std::max(0.0, std::floor(double(p.start_frame)) - 1);
        const double end = std::min(double(frame_count) - 1, std::ceil(last) + 1);
        for (double t = first; t <= end; t += 1)
            if (paste_clip_time(p, clip_frames, std::size_t(t))) frames.push_back(std::size_t(t));
    } else {
        std::set<std::size_t> set;
        for (const CutEdit::Part& part : std::get<CutEdit>(edit).parts)
            if (part.frame < frame_count) set.insert(part.frame);
        frames.assign(set.begin(), set.end());
    }
    return frames;
}

std::optional<PasteSample> sample_paste(const PasteEdit& paste, std::size_t t)
{
    const Clip& clip = *paste.clip.clip;
    const PasteParameters& p = paste.parameters;
    const std::uint32_t n = clip.frame_count();
    const std::optional<float> shown = paste_clip_time(p, n, t);
    if (!shown) return std::nullopt;
    const float clip_time = *shown;

    // Fades in target frames: 0 at the first frame of a fade in, 1 after it; 0 at the last frame.
    const float elapsed = float(t) - p.start_frame;
    const float remaining = float(n - 1) / p.time_scale - elapsed;
    float weight = 1;
    if (p.fade_in > 0) weight *= std::clamp(elapsed / p.fade_in, 0.0f, 1.0f);
    if (p.fade_out > 0) weight *= std::clamp(remaining / p.fade_out, 0.0f, 1.0f);
    if (!p.weight_curve.empty()) weight *= p.weight_curve.at(clip_time);

    PasteSample sample;
    const Vec3f position = (p.position_curve.empty() ? p.position : p.position_curve.at(clip_time)) +
                           trajectory_offset(p.trajectory, clip_time);
    sample.placement.pivot = clip.base;
    sample.placement.up = clip.up;
    sample.placement.rotation = normalized(p.rotation_curve.empty() ? p.rotation : p.rotation_curve.at(clip_time));
    sample.placement.scale = p.scale_curve.empty() ? p.scale : p.scale_curve.at(clip_time);
    sample.placement.translation = position - clip.base;
    if (p.height != 0) sample.placement.translation += sample.placement.placed_up() * p.height;

    // Source frame shown: the two neighbouring stamps of each feature blended linearly; of the
    // mesh kinds, the nearest frame moved toward the other.
    const float source = float(clip.start()) + clip_time;
    for (std::size_t fi = 0; fi < clip.features.size(); ++fi) {
        const ClipFeature& f = clip.features[fi];
        if (source < float(f.start) - clip_time_slack || source > float(f.end) + clip_time_slack) continue;
        const float local = std::clamp(source - float(f.start), 0.0f, float(f.frames.size() - 1));
        const auto k0 = std::size_t(std::floor(local));
        const float a = local - float(k0);
        const std::size_t k1 = std::min(k0 + 1, f.frames.size() - 1);
        const std::size_t nearest = a < 0.5f ? k0 : k1;
        auto add = [&](std::size_t k, float blend) {
            if (f.frames[k].kind != RepresentationKind::differential) {
                if (k != nearest) return;
                const std::size_t other = k == k0 ? k1 : k0;
                const float share = k == k0 ? a : 1 - a;
                const bool morph = other != k && share > 0 && f.frames[other].kind == f.frames[k].kind;
                sample.layers.push_back({fi, k, weight, morph ? other : k, morph ? share : 0.0f});
            } else if (blend > 0) {
                sample.layers.push_back({fi, k, blend * weight});
            }
        };
        add(k0, k1 == k0 ? 1.0f : 1 - a);
        if (k1 != k0) add(k1, a);
    }
    return sample;
}

namespace {

using Change = EditChange;

/// Applies a change to a stack forwards (as made, or redone) or backwards (undone).
void apply_change(std::vector<Edit>& edits, const Change& c, bool forward)
{
    const std::optional<Edit>& to = forward ? c.after : c.before;
    const bool inserts = forward ? c.kind == Change::Kind::add : c.kind == Change::Kind::remove;
    const bool erases = forward ? c.kind == Change::Kind::remove : c.kind == Change::Kind::add;
    if (inserts)
        edits.insert(edits.begin() + std::ptrdiff_t(c.index), *to);
    else if (erases)
        edits.erase(edits.begin() + std::ptrdiff_t(c.index));
    else
        edits[c.index] = *to;
}

/// Checks that `c` applies forwards to a stack of `size` edits and returns the size after it.
std::size_t checked_size_after(const Change& c, std::size_t size, std::size_t ordinal)
{
    const auto refuse = [&](const std::string& why) -> std::size_t {
        throw UsageError("edit history change " + std::to_string(ordinal) + ": " + why);
    };
    const auto needs_clip = [&](const std::optional<Edit>& e) {
        if (const auto* paste = e ? std::get_if<PasteEdit>(&*e) : nullptr; paste && !paste->clip.clip)
            refuse("a paste without its clip");
    };
    needs_clip(c.before);
    needs_clip(c.after);
    switch (c.kind) {
    case Change::Kind::add:
        if (!c.after || c.before) return refuse("an add has an edit after it and none before");
        if (c.index > size) return refuse("adds at " + std::to_string(c.index) + " to a stack of " + std::to_string(size));
        return size + 1;
    case Change::Kind::replace:
        if (!c.after || !c.before) return refuse("a replace has an edit before and after it");
        if (c.index >= size) return refuse("replaces " + std::to_string(c.index) + " in a stack of " + std::to_string(size));
        return size;
    case Change::Kind::remove:
        if (c.after || !c.before) return refuse("a remove has an edit before it and none after");
        if (c.index >= size) return refuse("removes " + std::to_string(c.index) + " from a stack of " + std::to_string(size));
        return size - 1;
    }
    return refuse("unknown kind");
}

/// A frame's input prepared for pastes: the frame after its cuts and the insertion index over it.
struct PreparedTarget {
    std::uint64_t input_revision = 0;  ///< the input frame's revision it was prepared from
    std::shared_ptr<const TriangleMesh> base;  ///< the input frame after its cuts
    std::shared_ptr<const InsertionTarget::Index> index;
    std::size_t bytes = 0;
    std::uint64_t last_use = 0;
};

} // namespace

struct EditModel::State {
    State(FrameStore& s, EditModelOptions o) : input(s), options(o) {}
    FrameStore& input;
    EditModelOptions options;
    std::vector<Edit> edits;
    std::uint64_t revision = 0;
    std::vector<Edit> base;  ///< the stack before changes[0]
    std::vector<Change> changes;
    std::vector<HistoryEntry> history;
    std::size_t position = 0;  ///< changes[0 .. position) are applied
    std::uint64_t first = 0;  ///< changes folded into `base` so far
    struct CachedFrame {
        std::shared_ptr<const TriangleMesh> mesh;
        std::size_t bytes = 0;
        std::uint64_t last_use = 0;
    };
    std::unordered_map<std::size_t, CachedFrame> cache;  ///< evaluated frames, by frame
    std::size_t cache_bytes = 0;
    std::vector<std::size_t> last_changed;
    Stats stats;
    std::unordered_map<std::size_t, PreparedTarget> prepared;  ///< by frame
    std::size_t prepared_bytes = 0;
    std::uint64_t use_clock = 0;

    void validate_edit(const Edit& edit) const
    {
        if (const auto* paste = std::get_if<PasteEdit>(&edit)) {
            if (!paste->clip.clip) throw UsageError("a paste needs a clip");
            validate(paste->parameters);
        }
    }

    /// Applies a change forwards or backwards and invalidates what it touches.
    void apply(const Change& c, bool forward)
    {
        const std::optional<Edit>& from = forward ? c.before : c.after;
        const std::optional<Edit>& to = forward ? c.after : c.before;
        std::set<std::size_t> touched;
        for (const std::optional<Edit>* e : {&from, &to})
            if (*e)
                for (std::size_t t : frames_touched(**e, input.frame_count())) touched.insert(t);
        apply_change(edits, c, forward);
        for (std::size_t t : touched) forget_frame(t);
        // A cut changes the frames' base; a paste leaves it (the point of keeping it).
        if ((from && std::holds_alternative<CutEdit>(*from)) || (to && std::holds_alternative<CutEdit>(*to)))
            for (std::size_t t : touched) forget_prepared(t);
        last_changed.assign(touched.begin(), touched.end());
        ++revision;
    }

    void record(Change c, std::string description)
    {
        apply(c, true);
        changes.resize(position);
        history.resize(position);
        changes.push_back(std::move(c));
        history.push_back({std::move(description), revision});
        position = changes.size();
        if (changes.size() > options.history_limit) {
            // position == changes.size() here, so every folded change is an applied one.
            const std::size_t fold = std::min(std::max<std::size_t>(options.history_fold, 1), changes.size());
            for (std::size_t i = 0; i < fold; ++i) apply_change(base, changes[i], true);
            changes.erase(changes.begin(), changes.begin() + std::ptrdiff_t(fold));
            history.erase(history.begin(), history.begin() + std::ptrdiff_t(fold));
            position -= fold;
            first += fold;
        }
    }

    void forget_frame(std::size_t t)
    {
        const auto it = cache.find(t);
        if (it == cache.end()) return;
        cache_bytes -= it->second.bytes;
        cache.erase(it);
    }

    /// Evicts the least recently used evaluated frames until `more` bytes fit in the budget.
    void make_room_for_frame(std::size_t more)
    {
        while (!cache.empty() && cache_bytes + more > options.edited_frame_budget_bytes) {
            const auto oldest = std::min_element(cache.begin(), cache.end(), [](const auto& a, const auto& b) {
                return a.second.last_use < b.second.last_use;
            });
            forget_frame(oldest->first);
        }
    }

    /// Evicts the least recently used prepared targets until `more` bytes fit in the budget.
    void make_room_for_target(std::size_t more)
    {
        while (!prepared.empty() && prepared_bytes + more > options.prepared_target_budget_bytes) {
            const auto oldest = std::min_element(prepared.begin(), prepared.end(), [](const auto& a, const auto& b) {
                return a.second.last_use < b.second.last_use;
            });
            forget_prepared(oldest->first);
        }
    }

    void forget_prepared(std::size_t t)
    {
        const auto it = prepared.find(t);
        if (it == prepared.end()) return;
        prepared_bytes -= it->second.bytes;
        prepared.erase(it);
    }

    /// Frame t after its cuts, with an insertion target over it: the prepared one when it is still
    /// valid, else prepared now and kept (evicting the least recently used others over budget).
    InsertionTarget prepare_target(std::size_t t, const Frame& frame, const std::vector<const CutEdit::Part*>& parts)
    {
        const auto it = prepared.find(t);
        if (it != prepared.end() && it->second.input_revision == frame.revision) {
            it->second.last_use = ++use_clock;
            ++stats.targets_reused;
            return InsertionTarget(*it->second.base, it->second.index);
        }
        forget_prepared(t);
        PreparedTarget entry;
        entry.input_revision = frame.revision;
        entry.base = parts.empty() ? frame.mesh : std::make_shared<const TriangleMesh>(apply_cuts(*frame.mesh, parts, t));
        InsertionTarget target(*entry.base);
        entry.index = target.index();
        entry.bytes = entry.base->memory_bytes() + target.index_memory_bytes();
        entry.last_use = ++use_clock;
        ++stats.targets_prepared;
        make_room_for_target(entry.bytes);
        prepared_bytes += entry.bytes;
        prepared.emplace(t, std::move(entry));
        return target;
    }

    /// The clip frame a layer shows: the frame itself, or an in-between (inbetween.h) through a
    /// correspondence kept for later frames (a slowed paste shows each pair of clip frames
    /// several times).
    std::shared_ptr<const ClipFrame> layer_frame(const ClipReference& clip, const PasteSample::Layer& layer)
    {
        const ClipFeature& feature = clip.clip->features[layer.feature];
        const ClipFrame& frame = feature.frames[layer.frame];
        if (layer.share <= 0) return std::shared_ptr<const ClipFrame>(clip.clip, &frame);
        const ClipFrame& other = feature.frames[layer.toward];
        const CorrespondenceKey key{clip.clip.get(), layer.feature, layer.frame, layer.toward};
        auto it = correspondences.find(key);
        if (it == correspondences.end()) {
            while (correspondences.size() >= correspondence_capacity)
                correspondences.erase(std::min_element(correspondences.begin(), correspondences.end(), [](const auto& a, const auto& b) {
                    return a.second.last_use < b.second.last_use;
                }));
            it = correspondences.emplace(key, CachedCorrespondence{clip.clip, correspond(frame, other), 0}).first;
            ++stats.correspondences;
        }
        it->second.last_use = ++use_clock;
        return std::make_shared<const ClipFrame>(inbetween(frame, other, it->second.correspondence, layer.share));
    }

    std::shared_ptr<const TriangleMesh> evaluate(std::size_t t)
    {
        const std::shared_ptr<const Frame> frame = input.frame(t);
        std::vector<const CutEdit::Part*> parts;
        for (const Edit& e : edits)
            if (const auto* cut = std::get_if<CutEdit>(&e))
                for (const CutEdit::Part& part : cut->parts)
                    if (part.frame == t) parts.push_back(&part);

        struct Piece {
            std::shared_ptr<const ClipFrame> frame;
            Placement placement;
            float weight = 1;
        };
        std::vector<Piece> stamps, stitched, relative, meshes;
        for (const Edit& e : edits) {
            const auto* paste = std::get_if<PasteEdit>(&e);
            if (!paste) continue;
            const std::optional<PasteSample> sample = sample_paste(*paste, t);
            if (!sample) continue;
            for (const PasteSample::Layer& layer : sample->layers) {
                const RepresentationKind kind = paste->clip.clip->features[layer.feature].frames[layer.frame].kind;
                if (kind != RepresentationKind::differential && !(layer.weight > 0)) continue;
                Piece piece{layer_frame(paste->clip, layer), sample->placement, layer.weight};
                (kind == RepresentationKind::differential    ? stamps
                 : kind == RepresentationKind::stitched_mesh ? stitched
                 : kind == RepresentationKind::relative_mesh ? relative
                                                             : meshes)
                    .push_back(std::move(piece));
            }
        }
        if (stamps.empty() && stitched.empty() && relative.empty() && meshes.empty())
            return parts.empty() ? frame->mesh : std::make_shared<const TriangleMesh>(apply_cuts(*frame->mesh, parts, t));
        // Stamps and stitched meshes look the frame up through its k-d tree and adjacency (the
        // prepared target, kept across evaluations); relative and closed meshes only scan it.
        InsertionTarget target = stamps.empty() && stitched.empty() ? InsertionTarget(apply_cuts(*frame->mesh, parts, t))
                                                                    : prepare_target(t, *frame, parts);
        // Overlapping stamps add: every displacement is measured against the same base frame. The
        // first one is applied as it is, so that a single paste is bit for bit the insertion.
        // A coarse target is refined under every stamp first, so that they all move one mesh.
        if (!stamps.empty()) {
            for (const Piece& stamp : stamps)
                refine_under_stamp(target, stamp.frame->differential, stamp.placement, stamp.frame->bbox.diagonal());
            const std::vector<Vec3f> start = target.mesh().positions;
            insert_clip_frame(target, *stamps[0].frame, stamps[0].placement, stamps[0].weight);
            std::vector<Vec3f> result = target.mesh().positions;
            for (std::size_t i = 1; i < stamps.size(); ++i) {
                target.mesh().positions = start;
                insert_clip_frame(target, *stamps[i].frame, stamps[i].placement, stamps[i].weight);
                if (target.mesh().vertex_count() != start.size()) throw Error("edit model: a stamp changed the refined target's vertices");
                const std::vector<Vec3f>& moved = target.mesh().positions;
                for (std::size_t v = 0; v < moved.size(); ++v) result[v] += moved[v] - start[v];
            }
            target.mesh().positions = std::move(result);
        }
        // Then the pieces that change the topology: the open ones cut their holes in the target,
        // then the closed ones, merged where they touch or enter the surface as it is then.
        for (const std::vector<Piece>* list : {&stitched, &relative, &meshes})
            for (const Piece& piece : *list) insert_clip_frame(target, *piece.frame, piece.placement, piece.weight);
        return std::make_shared<const TriangleMesh>(std::move(target.mesh()));
    }

    struct CorrespondenceKey {
        const Clip* clip;
        std::size_t feature, from, to;
        friend bool operator<(const CorrespondenceKey& a, const CorrespondenceKey& b)
        {
            return std::tie(a.clip, a.feature, a.from, a.to) < std::tie(b.clip, b.feature, b.from, b.to);
        }
    };
    struct CachedCorrespondence {
        std::shared_ptr<const Clip> clip;  ///< keeps the key's address from being reused
        FrameCorrespondence correspondence;
        std::uint64_t last_use = 0;
    };
    static constexpr std::size_t correspondence_capacity = 64;
    std::map<CorrespondenceKey, CachedCorrespondence> correspondences;
};

EditModel::EditModel(FrameStore& input, EditModelOptions options) : state_(std::make_unique<State>(input, options)) {}

EditModel::EditModel(FrameStore& input, EditHistory h, EditModelOptions options)
    : state_(std::make_unique<State>(input, options))
{
    if (h.entries.size() != h.changes.size())
        throw UsageError("edit history has " + std::to_string(h.changes.size()) + " changes but " +
                         std::to_string(h.entries.size()) + " history entries");
    if (h.position > h.changes.size())
        throw UsageError("edit history position " + std::to_string(h.position) + " is past its " +
                         std::to_string(h.changes.size()) + " changes");
    for (const Edit& e : h.base) state_->validate_edit(e);
    // Every change must apply where it stands, redoable ones included; only the applied ones are
    // applied (a stack of cuts is not copied more than once).
    std::size_t size = h.base.size();
    for (std::size_t i = 0; i < h.changes.size(); ++i) size = checked_size_after(h.changes[i], size, h.first + i);
    std::vector<Edit> edits = h.base;
    for (std::size_t i = 0; i < h.position; ++i) apply_change(edits, h.changes[i], true);
    State& s = *state_;
    s.edits = std::move(edits);
    s.base = std::move(h.base);
    s.changes = std::move(h.changes);
    s.history = std::move(h.entries);
    s.position = h.position;
    s.revision = h.revision;
    s.first = h.first;
}
EditModel::~EditModel() = default;

std::size_t EditModel::frame_count() const { return state_->input.frame_count(); }
std::uint64_t EditModel::revision() const { return state_->revision; }
const std::vector<Edit>& EditModel::edits() const { return state_->edits; }

std::size_t EditModel::add(Edit edit, std::string description)
{
    state_->validate_edit(edit);
    const std::size_t index = state_->edits.size();
    if (description.empty()) description = std::holds_alternative<PasteEdit>(edit) ? "paste" : "cut";
    state_->record({Change::Kind::add, index, std::nullopt, std::move(edit)}, std::move(description));
    return index;
}

void EditModel::replace(std::size_t index, Edit edit, std::string description)
{
    if (index >= state_->edits.size()) throw NotFoundError("no edit " + std::to_string(index));
    state_->validate_edit(edit);
    if (description.empty()) description = "change edit " + std::to_string(index);
    state_->record({Change::Kind::replace, index, state_->edits[index], std::move(edit)}, std::move(description));
}

void EditModel::remove(std::size_t index, std::string description)
{
    if (index >= state_->edits.size()) throw NotFoundError("no edit " + std::to_string(index));
    if (description.empty()) description = "remove edit " + std::to_string(index);
    state_->record({Change::Kind::remove, index, state_->edits[index], std::nullopt}, std::move(description));
}

bool EditModel::can_undo() const { return state_->position > 0; }
bool EditModel::can_redo() const { return state_->position < state_->changes.size(); }

void EditModel::undo()
{
    if (!can_undo()) throw UsageError("nothing to undo");
    state_->apply(state_->changes[--state_->position], false);
}

void EditModel::redo()
{
    if (!can_redo()) throw UsageError("nothing to redo");
    state_->apply(state_->changes[state_->position++], true);
}

const std::vector<HistoryEntry>& EditModel::history() const { return state_->history; }
std::size_t EditModel::history_position() const { return state_->position; }
const std::vector<EditChange>& EditModel::changes() const { return state_->changes; }
const std::vector<Edit>& EditModel::history_base() const { return state_->base; }
std::uint64_t EditModel::history_first() const { return state_->first; }

EditHistory EditModel::history_state() const
{
    const State& s = *state_;
    return {.base = s.base, .changes = s.changes, .entries = s.history, .position = s.position, .revision = s.revision, .first = s.first};
}

std::shared_ptr<const TriangleMesh> EditModel::frame(std::size_t t)
{
    if (t >= frame_count())
        throw NotFoundError("frame " + std::to_string(t) + " out of range (the animation has " +
                            std::to_string(frame_count()) + " frames)");
    State& s = *state_;
    const auto it = s.cache.find(t);
    if (it != s.cache.end()) {
        ++s.stats.cache_hits;
        it->second.last_use = ++s.use_clock;
        return it->second.mesh;
    }
    std::shared_ptr<const TriangleMesh> result = s.evaluate(t);
    ++s.stats.evaluations;
    const std::size_t bytes = result->memory_bytes();
    s.make_room_for_frame(bytes);
    s.cache_bytes += bytes;
    s.cache.emplace(t, State::CachedFrame{result, bytes, ++s.use_clock});
    return result;
}

const EditModelOptions& EditModel::options() const { return state_->options; }

void EditModel::set_memory_budgets(std::size_t edited_frame_bytes, std::size_t prepared_target_bytes)
{
    State& s = *state_;
    s.options.edited_frame_budget_bytes = edited_frame_bytes;
    s.options.prepared_target_budget_bytes = prepared_target_bytes;
    s.make_room_for_frame(0);
    s.make_room_for_target(0);
}

const std::vector<std::size_t>& EditModel::last_changed_frames() const { return state_->last_changed; }
EditModel::Stats EditModel::stats() const
{
    Stats stats = state_->stats;
    stats.edited_frame_bytes = state_->cache_bytes;
    stats.prepared_target_bytes = state_->prepared_bytes;
    return stats;
}

} // namespace stsculpt
