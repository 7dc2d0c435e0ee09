// Level-of-detail proxies (geometry/level_of_detail.h): the budget holds, every proxy vertex is a
// frame vertex with its attributes, and the reported distance is the sampled vertices' distance
// to the proxy (checked by brute force over every triangle), on a synthetic sphere and on a real
// frame of the repo's splash-flip-32.
#include <gtest/gtest.h>

#include <set>

#include "hausdorff.h"
#include "stsculpt/error.h"
#include "stsculpt/geometry/level_of_detail.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/sequence/sequence.h"
#include "test_data.h"
#include "test_meshes.h"

using namespace stsculpt;

namespace {

/// The exact largest distance from the sampled vertices (the same stride as the library) to the
/// proxy's triangles, by brute force over every triangle.
float exact_sampled_distance(const TriangleMesh& frame, const TriangleMesh& proxy, std::size_t samples)
{
    const std::size_t stride = std::max<std::size_t>(1, frame.vertex_count() / samples);
    float worst = 0;
    for (std::size_t v = 0; v < frame.vertex_count(); v += stride) {
        const Vec3f& p = frame.positions[v];
        float best = INFINITY;
        for (const Triangle& t : proxy.triangles)
            best = std::min(best, distance(p, test::closest_point_on_triangle(p, proxy.positions[t[0]], proxy.positions[t[1]],
                                                                                proxy.positions[t[2]])));
        worst = std::max(worst, best);
    }
    return worst;
}

void expect_valid_proxy(const TriangleMesh& frame, const MeshProxy& proxy, std::size_t budget)
{
    EXPECT_LE(proxy.mesh.face_count(), budget);
    EXPECT_GE(proxy.mesh.face_count(), 1u);
    EXPECT_EQ(proxy.source_triangles, frame.face_count());
    ASSERT_EQ(proxy.source_vertex.size(), proxy.mesh.vertex_count());
    std::set<std::uint32_t> distinct(proxy.source_vertex.begin(), proxy.source_vertex.end());
    EXPECT_EQ(distinct.size(), proxy.source_vertex.size()) << "two proxy vertices name one frame vertex";
    for (std::size_t i = 0; i < proxy.mesh.vertex_count(); ++i) {
        ASSERT_LT(proxy.source_vertex[i], frame.vertex_count());
        ASSERT_TRUE(proxy.mesh.positions[i] == frame.positions[proxy.source_vertex[i]]) << i;
    }
    std::vector<bool> used(proxy.mesh.vertex_count(), false);
    for (const Triangle& t : proxy.mesh.triangles) {
        for (std::uint32_t v : t) {
            ASSERT_LT(v, proxy.mesh.vertex_count());
            used[v] = true;
        }
        EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    }
    EXPECT_TRUE(std::all_of(used.begin(), used.end(), [](bool u) { return u; })) << "a proxy vertex no triangle uses";
    EXPECT_NO_THROW(validate(proxy.mesh, "proxy"));
}

} // namespace

TEST(LevelOfDetail, ASphereWithinItsBudgetKeepsItsShapeAndAttributes)
{
    TriangleMesh sphere = test::icosphere(5);  // 20480 triangles
    VertexAttribute index{"index", 1, {}};
    for (std::size_t v = 0; v < sphere.vertex_count(); ++v) index.values.push_back(float(v));
    sphere.set_attribute(index);
    for (std::size_t budget : {4000u, 500u, 20u}) {
        const MeshProxy proxy = simplify_to_budget(sphere, {.max_triangles = budget, .distance_samples = 4000});
        SCOPED_TRACE(budget);
        expect_valid_proxy(sphere, proxy, budget);
        EXPECT_GE(proxy.mesh.face_count(), budget / 2) << "the simplifier stopped far short of the budget";
        const VertexAttribute* kept = proxy.mesh.find_attribute("index");
        ASSERT_NE(kept, nullptr);
        for (std::size_t i = 0; i < proxy.mesh.vertex_count(); ++i) EXPECT_EQ(kept->values[i], float(proxy.source_vertex[i]));
        // Every proxy vertex lies on the unit sphere, so the proxy is inscribed: the distance is
        // the largest gap between the sphere and a flat face, which shrinks as the budget grows.
        const float exact = exact_sampled_distance(sphere, proxy.mesh, 4000);
        EXPECT_NEAR(proxy.distance, exact, 1e-6f);
        EXPECT_LT(proxy.distance, budget >= 500 ? 0.05f : 0.5f);
    }
}

TEST(LevelOfDetail, AFrameWithinTheBudgetIsItsOwnProxyAndABudgetOfZeroIsRefused)
{
    const TriangleMesh sphere = test::icosphere(2);
    const MeshProxy same = simplify_to_budget(sphere, {.max_triangles = sphere.face_count()});
    EXPECT_TRUE(same.mesh.positions == sphere.positions);
    EXPECT_TRUE(same.mesh.triangles == sphere.triangles);
    EXPECT_EQ(same.distance, 0.0f);
    for (std::size_t v = 0; v < same.source_vertex.size(); ++v) EXPECT_EQ(same.source_vertex[v], v);
    EXPECT_THROW(simplify_to_budget(sphere, {.max_triangles = 0}), UsageError);
    expect_valid_proxy(sphere, simplify_to_budget(sphere, {.max_triangles = 1}), 1);
}

TEST(LevelOfDetail, ARealSplashFrameWithManyDropsMeetsEveryBudget)
{
    const SequenceListing listing = list_sequence(test::repo_data("splash-flip-32").string());
    const TriangleMesh frame = read_mesh(listing.frames[20].path);  // the crown and its drops
    const float diagonal = frame.bounding_box().diagonal();
    for (std::size_t budget : {frame.face_count() / 4, std::size_t{2000}, std::size_t{200}}) {
        SCOPED_TRACE(budget);
        const MeshProxy proxy = simplify_to_budget(frame, {.max_triangles = budget, .distance_samples = 3000});
        expect_valid_proxy(frame, proxy, budget);
        const float exact = exact_sampled_distance(frame, proxy.mesh, 3000);
        EXPECT_NEAR(proxy.distance, exact, 1e-6f * diagonal);
        std::cout << "[ lod      ] " << frame.face_count() << " -> " << proxy.mesh.face_count() << " triangles: distance "
                  << proxy.distance / diagonal << " of the diagonal (exact " << exact / diagonal << ")\n";
    }
}
