#include "features/assignment.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace stsculpt::detail {
namespace {

struct DisjointSets {
    std::vector<std::uint32_t> parent;
    explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    std::uint32_t find(std::uint32_t x)
    {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b)
    {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

// Hungarian algorithm with potentials (Kuhn-Munkres in the shortest-augmenting-path form),
// n <= m, cost row-major n x m. Returns the column of each row. O(n^2 m).
std::vector<std::uint32_t> hungarian(std::size_t n, std::size_t m, const std::vector<double>& cost)
{
    const double inf = std::numeric_limits<double>::infinity();
    // 1-based with a virtual column 0 holding the row being inserted.
    std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
    std::vector<std::size_t> p(m + 1, 0), way(m + 1, 0);
    std::vector<char> used(m + 1);
    for (std::size_t i = 1; i <= n; ++i) {
        p[0] = i;
        std::size_t j0 = 0;
        std::fill(minv.begin(), minv.end(), inf);
        std::fill(used.begin(), used.end(), 0);
        do {
            used[j0] = 1;
            const std::size_t i0 = p[j0];
            const double* row = cost.data() + (i0 - 1) * m;
            double delta = inf;
            std::size_t j1 = 0;
            for (std::size_t j = 1; j <= m; ++j) {
                if (used[j]) continue;
                const double reduced = row[j - 1] - u[i0] - v[j];
                if (reduced < minv[j]) {
                    minv[j] = reduced;
                    way[j] = j0;
                }
                if (minv[j] < delta) {
                    delta = minv[j];
                    j1 = j;
                }
            }
            for (std::size_t j = 0; j <= m; ++j) {
                if (used[j]) {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
        } while (p[j0] != 0);
        do {
            const std::size_t j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
        } while (j0 != 0);
    }
    std::vector<std::uint32_t> column_of(n);
    for (std::size_t j = 1; j <= m; ++j)
        if (p[j] != 0) column_of[p[j] - 1] = static_cast<std::uint32_t>(j - 1);
    return column_of;
}

} // namespace

std::vector<std::int32_t> min_cost_max_matching(std::size_t rows, std::size_t cols,
                                                std::span<const AssignmentEdge> edges)
{
    std::vector<std::int32_t> match(rows, -1);
    if (edges.empty()) return match;

    // Pairs far apart share no edge: solving each connected component alone keeps the cubic
    // assignment small on large frames.
    DisjointSets sets(rows + cols);
    for (const AssignmentEdge& e : edges) sets.unite(e.row, static_cast<std::uint32_t>(rows + e.col));
    std::vector<std::uint32_t> root_edges_begin(rows + cols + 1, 0);
    for (const AssignmentEdge& e : edges) ++root_edges_begin[sets.find(e.row) + 1];
    std::partial_sum(root_edges_begin.begin(), root_edges_begin.end(), root_edges_begin.begin());
    std::vector<std::uint32_t> order(edges.size());
    {
        std::vector<std::uint32_t> cursor(root_edges_begin.begin(), root_edges_begin.end() - 1);
        for (std::uint32_t k = 0; k < edges.size(); ++k) order[cursor[sets.find(edges[k].row)]++] = k;
    }

    std::vector<std::int32_t> local_row(rows, -1), local_col(cols, -1);
    std::vector<std::uint32_t> comp_rows, comp_cols;
    std::vector<double> matrix;
    for (std::size_t root = 0; root < rows + cols; ++root) {
        const std::uint32_t begin = root_edges_begin[root], end = root_edges_begin[root + 1];
        if (begin == end) continue;
        comp_rows.clear();
        comp_cols.clear();
        double max_cost = 0;
        for (std::uint32_t k = begin; k < end; ++k) {
            const AssignmentEdge& e = edges[order[k]];
            if (local_row[e.row] < 0) {
                local_row[e.row] = 0;
                comp_rows.push_back(e.row);
            }
            if (local_col[e.col] < 0) {
                local_col[e.col] = 0;
                comp_cols.push_back(e.col);
            }
            max_cost = std::max(max_cost, e.cost);
        }
        // Sorted local numbering keeps the result independent of the edge list's order of rows.
        std::sort(comp_rows.begin(), comp_rows.end());
        std::sort(comp_cols.begin(), comp_cols.end());
        for (std::size_t r = 0; r < comp_rows.size(); ++r) local_row[comp_rows[r]] = static_cast<std::int32_t>(r);
        for (std::size_t c = 0; c < comp_cols.size(); ++c) local_col[comp_cols[c]] = static_cast<std::int32_t>(c);

        // The Hungarian method assigns every row of a rectangular matrix with no more rows than
        // columns; absent edges get a cost above any total of real costs, so the optimum first
        // minimises the number of absent edges used (maximum cardinality), then the real cost.
        const bool transposed = comp_rows.size() > comp_cols.size();
        const std::size_t n = transposed ? comp_cols.size() : comp_rows.size();
        const std::size_t m = transposed ? comp_rows.size() : comp_cols.size();
        const double absent = static_cast<double>(n) * max_cost + 1.0;
        matrix.assign(n * m, absent);
        for (std::uint32_t k = begin; k < end; ++k) {
            const AssignmentEdge& e = edges[order[k]];
            const auto r = static_cast<std::size_t>(local_row[e.row]);
            const auto c = static_cast<std::size_t>(local_col[e.col]);
            double& cell = transposed ? matrix[c * m + r] : matrix[r * m + c];
            cell = std::min(cell, e.cost);
        }
        const std::vector<std::uint32_t> assigned = hungarian(n, m, matrix);
        for (std::size_t a = 0; a < n; ++a) {
            const std::size_t b = assigned[a];
            if (matrix[a * m + b] == absent) continue;
            const std::uint32_t row = transposed ? comp_rows[b] : comp_rows[a];
            const std::uint32_t col = transposed ? comp_cols[a] : comp_cols[b];
            match[row] = static_cast<std::int32_t>(col);
        }
        for (std::uint32_t r : comp_rows) local_row[r] = -1;
        for (std::uint32_t c : comp_cols) local_col[c] = -1;
    }
    return match;
}

} // namespace stsculpt::detail
