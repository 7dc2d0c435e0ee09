#pragma once
// Minimum-cost maximum-cardinality matching on a sparse bipartite graph: the exact per-pair path
// cover behind AggregationMethod::optimal. Private to the core library.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace stsculpt::detail {

struct AssignmentEdge {
    std::uint32_t row = 0;
    std::uint32_t col = 0;
    double cost = 0;  ///< finite and >= 0
};

/// Returns, for each row, its matched column or -1. Among all matchings using only `edges`, the
/// result has the most matched rows and, among those, the least total cost. Duplicate (row, col)
/// edges keep their cheapest cost. Deterministic for a given edge list.
/// \pre every edge's row < rows, col < cols, cost finite and >= 0.
std::vector<std::int32_t> min_cost_max_matching(std::size_t rows, std::size_t cols,
                                                std::span<const AssignmentEdge> edges);

} // namespace stsculpt::detail
