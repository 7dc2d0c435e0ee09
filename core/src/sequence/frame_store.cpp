#include "stsculpt/sequence/frame_store.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <future>
#include <list>
#include <mutex>

#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"

namespace stsculpt {

const VertexAttribute* Frame::attribute(std::string_view name) const
{
    for (const auto& a : derived)
        if (a && a->name == name) return a.get();
    return mesh ? mesh->find_attribute(name) : nullptr;
}

namespace {

using FramePtr = std::shared_ptr<const Frame>;

std::size_t attribute_bytes(const VertexAttribute& a)
{
    return sizeof(VertexAttribute) + a.values.capacity() * sizeof(float) + a.name.capacity();
}

std::size_t frame_bytes(const Frame& f)
{
    std::size_t bytes = f.mesh ? f.mesh->memory_bytes() : 0;
    for (const auto& a : f.derived)
        if (a) bytes += attribute_bytes(*a);
    return bytes;
}

struct Slot {
    FramePtr frame;  ///< the resident snapshot, or null
    /// Valid while a read is in flight: later readers wait on it instead of reading again.
    std::shared_future<FramePtr> loading;
    /// The latest revision, kept when the frame is not resident so a re-read cannot reuse one.
    std::uint64_t revision = 0;
    bool pinned = false;  ///< exists only in memory: never evicted
    std::size_t bytes = 0;  ///< accounted while resident
    std::size_t known_bytes = 0;  ///< when last resident; 0: never read
    bool in_lru = false;
    std::list<std::size_t>::iterator lru_position;
};

} // namespace

struct FrameStore::State {
    SequenceListing listing;
    FrameStoreOptions options;

    mutable std::mutex mutex;  // guards everything below except the atomic counters
    std::vector<Slot> slots;
    std::list<std::size_t> lru;  ///< evictable resident frames, most recently used first
    std::size_t resident_frames = 0;
    std::size_t resident_bytes = 0;
    std::uint64_t evictions = 0;
    std::size_t known_frames = 0, known_bytes = 0;  ///< over the slots' known_bytes
    // Counted without the lock: waiters on a shared load count their hit after it completes.
    std::atomic<std::uint64_t> loads{0};
    std::atomic<std::uint64_t> hits{0};

    void check_index(std::size_t index) const
    {
        if (index >= slots.size())
            throw NotFoundError("frame " + std::to_string(index) + " of '" + listing.name + "' does not exist (" +
                                std::to_string(slots.size()) + " frames)");
    }

    void touch(Slot& slot)
    {
        if (slot.in_lru) lru.splice(lru.begin(), lru, slot.lru_position);
    }

    void unlink(Slot& slot)
    {
        if (!slot.in_lru) return;
        lru.erase(slot.lru_position);
        slot.in_lru = false;
    }

    /// Publishes `frame` in `slot`, replacing whatever was resident. Caller holds the lock.
    void install(std::size_t index, FramePtr frame, bool pinned)
    {
        Slot& slot = slots[index];
        if (slot.frame) {
            resident_bytes -= slot.bytes;
            --resident_frames;
        }
        slot.frame = std::move(frame);
        slot.revision = slot.frame->revision;
        slot.bytes = frame_bytes(*slot.frame);
        known_frames += slot.known_bytes == 0;
        known_bytes = known_bytes - slot.known_bytes + slot.bytes;
        slot.known_bytes = slot.bytes;
        slot.pinned = slot.pinned || pinned;
        resident_bytes += slot.bytes;
        ++resident_frames;
        if (slot.pinned) {
            unlink(slot);
        } else if (slot.in_lru) {
            touch(slot);
        } else {
            lru.push_front(index);
            slot.lru_position = lru.begin();
            slot.in_lru = true;
        }
    }

    void evict(std::size_t index)
    {
        Slot& slot = slots[index];
        unlink(slot);
        resident_bytes -= slot.bytes;
        --resident_frames;
        slot.bytes = 0;
        slot.frame.reset();
        ++evictions;
    }

    /// Drops least recently used frames until the budget holds or only pinned frames remain. The
    /// frame just used is the last to go, so a frame larger than the whole budget is still handed to
    /// its reader, but not kept.
    void enforce_budget()
    {
        while (resident_bytes > options.memory_budget_bytes && !lru.empty()) evict(lru.back());
    }
};

FrameStore::FrameStore(SequenceListing listing, FrameStoreOptions options) : state_(std::make_unique<State>())
{
    if (listing.frames.empty()) throw UsageError("a frame store needs at least one frame");
    state_->slots.resize(listing.frames.size());
    state_->listing = std::move(listing);
    state_->options = std::move(options);
}

FrameStore::FrameStore(std::string name, std::vector<TriangleMesh> frames, FrameStoreOptions options)
    : state_(std::make_unique<State>())
{
    State& s = *state_;
    s.listing.source = name;
    s.listing.name = std::move(name);
    s.options = std::move(options);
    s.slots.resize(frames.size());
    s.listing.frames.resize(frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
        s.listing.frames[i].number = static_cast<std::int64_t>(i);
        auto frame = std::make_shared<Frame>();
        frame->index = i;
        frame->mesh = std::make_shared<const TriangleMesh>(std::move(frames[i]));
        s.install(i, std::move(frame), true);
    }
}

FrameStore::~FrameStore() = default;

std::size_t FrameStore::frame_count() const
{
    return state_->slots.size();
}

const SequenceListing& FrameStore::listing() const
{
    return state_->listing;
}

std::shared_ptr<const Frame> FrameStore::frame(std::size_t index)
{
    State& s = *state_;
    std::promise<FramePtr> promise;
    std::filesystem::path path;
    {
        std::unique_lock lock(s.mutex);
        s.check_index(index);
        Slot& slot = s.slots[index];
        if (slot.frame) {
            s.touch(slot);
            ++s.hits;
            return slot.frame;
        }
        if (slot.loading.valid()) {
            std::shared_future<FramePtr> pending = slot.loading;
            lock.unlock();
            FramePtr shared = pending.get();  // rethrows the loader's error
            ++s.hits;
            return shared;
        }
        slot.loading = promise.get_future().share();
        path = s.listing.frames[index].path;
    }

    // The read runs outside the lock so that other frames stay available meanwhile.
    FramePtr result;
    try {
        auto frame = std::make_shared<Frame>();
        frame->index = index;
        frame->mesh = std::make_shared<const TriangleMesh>(read_mesh(path, s.options.read));
        result = std::move(frame);
    } catch (...) {
        {
            std::lock_guard lock(s.mutex);
            s.slots[index].loading = {};
        }
        promise.set_exception(std::current_exception());
        throw;
    }

    {
        std::lock_guard lock(s.mutex);
        Slot& slot = s.slots[index];
        ++s.loads;
        // A replace_frame() that landed during the read wins: its geometry is newer than the file's.
        if (slot.frame) {
            result = slot.frame;
        } else {
            s.install(index, result, false);
            s.enforce_budget();
        }
        slot.loading = {};
    }
    promise.set_value(result);
    return result;
}

std::shared_ptr<const Frame> FrameStore::resident_frame(std::size_t index) const
{
    std::lock_guard lock(state_->mutex);
    state_->check_index(index);
    return state_->slots[index].frame;
}

std::uint64_t FrameStore::replace_frame(std::size_t index, TriangleMesh mesh)
{
    // Built before taking the lock: moving a large mesh into shared storage should not stall readers.
    auto frame = std::make_shared<Frame>();
    frame->index = index;
    frame->mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
    State& s = *state_;
    std::lock_guard lock(s.mutex);
    s.check_index(index);
    frame->revision = s.slots[index].revision + 1;
    const std::uint64_t revision = frame->revision;
    s.install(index, std::move(frame), true);
    s.enforce_budget();
    return revision;
}

bool FrameStore::attach_attribute(std::size_t index, std::uint64_t revision, VertexAttribute attribute)
{
    auto shared = std::make_shared<const VertexAttribute>(std::move(attribute));
    State& s = *state_;
    std::lock_guard lock(s.mutex);
    s.check_index(index);
    const FramePtr& current = s.slots[index].frame;
    if (!current || current->revision != revision) return false;
    const std::size_t vertices = current->mesh ? current->mesh->vertex_count() : 0;
    if (shared->components <= 0 || shared->values.size() != vertices * static_cast<std::size_t>(shared->components))
        throw UsageError("attribute '" + shared->name + "' has " + std::to_string(shared->values.size()) +
                         " values, frame " + std::to_string(index) + " needs " + std::to_string(vertices) + " x " +
                         std::to_string(shared->components));

    // Readers may hold the current snapshot: publish a new one that shares the mesh.
    auto next = std::make_shared<Frame>(*current);
    auto same_name = std::find_if(next->derived.begin(), next->derived.end(),
                                  [&](const auto& a) { return a && a->name == shared->name; });
    if (same_name != next->derived.end())
        *same_name = std::move(shared);
    else
        next->derived.push_back(std::move(shared));
    s.install(index, std::move(next), false);
    s.enforce_budget();
    return true;
}

void FrameStore::evict_all()
{
    State& s = *state_;
    std::lock_guard lock(s.mutex);
    while (!s.lru.empty()) s.evict(s.lru.back());
}

void FrameStore::set_memory_budget(std::size_t bytes)
{
    State& s = *state_;
    std::lock_guard lock(s.mutex);
    s.options.memory_budget_bytes = bytes;
    s.enforce_budget();
}

FrameStoreStats FrameStore::stats() const
{
    const State& s = *state_;
    std::lock_guard lock(s.mutex);
    FrameStoreStats out;
    out.resident_frames = s.resident_frames;
    out.resident_bytes = s.resident_bytes;
    out.memory_budget_bytes = s.options.memory_budget_bytes;
    out.loads = s.loads.load();
    out.hits = s.hits.load();
    out.evictions = s.evictions;
    if (s.known_frames > 0)
        out.demand_bytes = s.known_bytes + (s.slots.size() - s.known_frames) * (s.known_bytes / s.known_frames);
    return out;
}

} // namespace stsculpt
