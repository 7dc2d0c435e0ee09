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
#include <type_traits>
#include <vector>

namespace stsculpt::detail {

/// The largest frame whose scratch is kept between calls. Its scratch takes up to about 85 bytes
/// per vertex: 25 MB per thread at the cap. A cap in bytes per vector would let the small ones
/// (4 bytes per vertex, most of them) stay for frames of millions of vertices.
inline constexpr std::size_t kept_scratch_vertices = 300'000;

/// Releases each vector's storage at the end of the scope (exceptions included) when the call's
/// frame has more than kept_scratch_vertices vertices.
template <class... T>
class ScratchRelease {
public:
    explicit ScratchRelease(std::size_t vertices, std::vector<T>&... vectors)
        : release_(vertices > kept_scratch_vertices), vectors_(vectors...)
    {
    }
    ~ScratchRelease()
    {
        if (release_) std::apply([](auto&... v) { (std::remove_reference_t<decltype(v)>().swap(v), ...); }, vectors_);
    }
    ScratchRelease(const ScratchRelease&) = delete;
    ScratchRelease& operator=(const ScratchRelease&) = delete;

private:
    bool release_;
    std::tuple<std::vector<T>&...> vectors_;
};

} // namespace stsculpt::detail
