// Loop subdivision (subdivision.h): vertex and face counts from Euler's relations counted here on
// the input (V + E vertices, 4 F faces per level), positions that stay inside what they are convex
// combinations of (the unit ball for a sphere, the plane for a flat patch), and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "stsculpt/error.h"
#include "stsculpt/geometry/subdivision.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

std::size_t edge_count(const TriangleMesh& mesh)
{
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (const Triangle& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) edges.insert(std::minmax(t[c], t[(c + 1) % 3]));
    return edges.size();
}

} // namespace

TEST(Subdivision, OneLevelOfASphereHasVPlusEVerticesAndFourTimesTheFacesInsideTheBall)
{
    const TriangleMesh sphere = test::icosphere(2);
    const SubdivisionResult r = loop_subdivide(sphere, 1);
    EXPECT_EQ(r.faces_refused, 0u);
    EXPECT_EQ(r.mesh.vertex_count(), sphere.vertex_count() + edge_count(sphere));
    EXPECT_EQ(r.mesh.face_count(), 4 * sphere.face_count());
    for (const Vec3f& p : r.mesh.positions) {
        EXPECT_LE(norm(p), 1.0f + 1e-5f);
        EXPECT_GT(norm(p), 0.9f);  // Loop's limit surface of a fine icosphere stays close to it
    }
    EXPECT_NO_THROW(validate(r.mesh, "subdivided"));
}

TEST(Subdivision, AFlatPatchWithABoundaryStaysFlatAndInsideItsBox)
{
    const TriangleMesh grid = test::flat_grid(9, 2.0f);
    const SubdivisionResult r = loop_subdivide(grid, 2);
    const std::size_t v1 = grid.vertex_count() + edge_count(grid);
    const std::size_t e1 = 2 * edge_count(grid) + 3 * grid.face_count();  // each edge halves, each face adds three
    EXPECT_EQ(r.mesh.vertex_count(), v1 + e1);
    EXPECT_EQ(r.mesh.face_count(), 16 * grid.face_count());
    const BoundingBox box = grid.bounding_box();
    for (const Vec3f& p : r.mesh.positions) {
        EXPECT_EQ(p.z, box.min.z);
        EXPECT_GE(p.x, box.min.x - 1e-6f);
        EXPECT_LE(p.x, box.max.x + 1e-6f);
        EXPECT_GE(p.y, box.min.y - 1e-6f);
        EXPECT_LE(p.y, box.max.y + 1e-6f);
    }
}

TEST(Subdivision, LevelZeroDropsOnlyUnusedVerticesAndBadLevelsAreRefused)
{
    TriangleMesh m = test::icosphere(1);
    m.positions.push_back({5, 5, 5});  // used by no face
    const SubdivisionResult r = loop_subdivide(m, 0);
    EXPECT_EQ(r.mesh.vertex_count(), m.vertex_count() - 1);
    EXPECT_EQ(r.mesh.face_count(), m.face_count());
    EXPECT_THROW(loop_subdivide(m, -1), UsageError);
    EXPECT_THROW(loop_subdivide(m, 7), UsageError);
}

TEST(Subdivision, FacesOnAComplexEdgeAreCountedAsRefused)
{
    // Three triangles on the edge 0-1: OpenMesh's halfedge kernel takes two.
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
    m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    const SubdivisionResult r = loop_subdivide(m, 1);
    EXPECT_EQ(r.faces_refused, 1u);
    EXPECT_EQ(r.mesh.face_count(), 8u);
}
