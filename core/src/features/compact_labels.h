#pragma once
// A frame's component labels as FeatureDetector keeps them (frame_result.h). Private to the core
// library.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include "stsculpt/features/segmentation.h"

namespace stsculpt::detail {

/// A frame's component labels (connected_components) in the form every frame keeps: one bit per
/// vertex for the region's membership, a running count per 64 vertices, and a label per member:
/// 2 bytes while the labels fit in 16 bits (up to 65536 components), 4 past that. Regions are a
/// small part of a frame, so this is a fraction of a byte per vertex; all members cost 2.2 bytes.
class CompactLabels {
public:
    explicit CompactLabels(std::span<const std::int32_t> labels) : size_(labels.size())
    {
        words_.assign((labels.size() + 63) / 64, 0);
        ranks_.resize(words_.size());
        std::size_t members = 0;
        std::int32_t most = no_component;
        for (std::size_t v = 0; v < labels.size(); ++v)
            if (labels[v] >= 0) {
                words_[v / 64] |= std::uint64_t{1} << (v % 64);
                ++members;
                most = std::max(most, labels[v]);
            }
        const bool wide = most > std::int32_t{0xFFFF};
        if (wide) wide_.reserve(members);
        else narrow_.reserve(members);
        std::uint32_t rank = 0;
        for (std::size_t w = 0; w < words_.size(); ++w) {
            ranks_[w] = rank;
            rank += static_cast<std::uint32_t>(std::popcount(words_[w]));
        }
        for (std::int32_t l : labels) {
            if (l < 0) continue;
            if (wide) wide_.push_back(l);
            else narrow_.push_back(static_cast<std::uint16_t>(l));
        }
    }
    std::size_t size() const { return size_; }
    /// v's component, or no_component. \pre v < size().
    std::int32_t operator[](std::size_t v) const
    {
        const std::uint64_t word = words_[v / 64], bit = std::uint64_t{1} << (v % 64);
        if (!(word & bit)) return no_component;
        const std::size_t member = ranks_[v / 64] + static_cast<std::size_t>(std::popcount(word & (bit - 1)));
        return wide_.empty() ? std::int32_t{narrow_[member]} : wide_[member];
    }
    /// f(vertex, label) for every member of the region, in vertex order: a pass over the set bits,
    /// not over every vertex.
    template <class F>
    void for_each_member(F&& f) const
    {
        std::size_t member = 0;
        for (std::size_t w = 0; w < words_.size(); ++w)
            for (std::uint64_t word = words_[w]; word != 0; word &= word - 1, ++member)
                f(w * 64 + static_cast<std::size_t>(std::countr_zero(word)),
                  wide_.empty() ? std::int32_t{narrow_[member]} : wide_[member]);
    }
    std::vector<std::int32_t> expanded() const
    {
        std::vector<std::int32_t> labels(size_, no_component);
        for_each_member([&](std::size_t v, std::int32_t label) { labels[v] = label; });
        return labels;
    }
    std::size_t bytes() const
    {
        return words_.capacity() * sizeof(std::uint64_t) + ranks_.capacity() * sizeof(std::uint32_t) +
               narrow_.capacity() * sizeof(std::uint16_t) + wide_.capacity() * sizeof(std::int32_t);
    }

private:
    std::size_t size_ = 0;
    std::vector<std::uint64_t> words_;  ///< bit v % 64 of word v / 64: v is in the region
    std::vector<std::uint32_t> ranks_;  ///< members before each word
    std::vector<std::uint16_t> narrow_;  ///< the members' labels in vertex order, or
    std::vector<std::int32_t> wide_;  ///< those of a frame with more than 65536 components
};

} // namespace stsculpt::detail
