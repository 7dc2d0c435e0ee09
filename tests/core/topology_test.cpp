// Vertex adjacency (topology.h): each row holds the vertices that share a face with its vertex, once
// each, itself excluded; the expected rows are gathered here face by face with a std::set.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "stsculpt/geometry/topology.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

std::vector<std::set<std::uint32_t>> face_neighbours(const TriangleMesh& mesh)
{
    std::vector<std::set<std::uint32_t>> rows(mesh.vertex_count());
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c)
            for (int d = 0; d < 3; ++d)
                if (t[c] != t[d]) rows[t[c]].insert(t[d]);
    return rows;
}

void expect_rows_match_faces(const TriangleMesh& mesh)
{
    const VertexAdjacency adjacency = vertex_adjacency(mesh);
    const auto expected = face_neighbours(mesh);
    ASSERT_EQ(adjacency.vertex_count(), mesh.vertex_count());
    ASSERT_EQ(adjacency.offsets.back(), adjacency.neighbors.size());
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const auto row = adjacency.neighbors_of(v);
        const std::set<std::uint32_t> as_set(row.begin(), row.end());
        EXPECT_EQ(as_set.size(), row.size()) << "vertex " << v << " lists a neighbour twice";
        EXPECT_EQ(as_set, expected[v]) << "vertex " << v;
    }
}

} // namespace

TEST(Topology, AdjacencyOfAClosedSurfaceIsItsFaceNeighbours)
{
    expect_rows_match_faces(test::icosphere(2));
}

TEST(Topology, AdjacencyOfOpenNonManifoldAndDegenerateFaces)
{
    // Two fans meeting at vertex 0 (a bowtie), an edge with three faces (0-1), a face with a repeated
    // corner, and an isolated vertex (7).
    TriangleMesh m;
    m.positions.resize(8);
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 4, 5}, {0, 5, 6}, {0, 1, 4}, {1, 0, 6}, {2, 2, 3}};
    expect_rows_match_faces(m);
    EXPECT_TRUE(vertex_adjacency(m).neighbors_of(7).empty());
}
