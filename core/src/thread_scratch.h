#pragma once
/// \file thread_scratch.h
/// \brief Scratch arrays kept per thread between calls, up to a cap.
///
/// A sequence's frames are processed one after another, and fresh pages for each frame's scratch
/// cost a fault each, more than the work itself on a 50k-vertex frame, so the hot loops (adjacency,
/// curvature, diffusion, segmentation) keep their scratch in thread_local vectors. Kept without a
/// cap, a thread that once worked on a production-scale frame would hold its scratch (about 85
/// bytes per vertex of that frame) for the rest of its life, outside every memory budget: each of
/// the server's request threads would. Past the cap, the scratch is released when the call ends.

#include <cstddef>
#include <tuple>
#include <vector>

namespace stsculpt::detail {

/// The most one scratch vector keeps between calls: a frame of about 300k vertices.
inline constexpr std::size_t kept_scratch_bytes = std::size_t{16} << 20;

/// Releases each vector's storage, when it holds more than kept_scratch_bytes, at the end of the
/// scope (exceptions included).
template <class... T>
class ScratchRelease {
public:
    explicit ScratchRelease(std::vector<T>&... vectors) : vectors_(vectors...) {}
    ~ScratchRelease()
    {
        std::apply([](auto&... v) { (release(v), ...); }, vectors_);
    }
    ScratchRelease(const ScratchRelease&) = delete;
    ScratchRelease& operator=(const ScratchRelease&) = delete;

private:
    template <class U>
    static void release(std::vector<U>& v)
    {
        if (v.capacity() * sizeof(U) > kept_scratch_bytes) std::vector<U>().swap(v);
    }
    std::tuple<std::vector<T>&...> vectors_;
};

} // namespace stsculpt::detail
