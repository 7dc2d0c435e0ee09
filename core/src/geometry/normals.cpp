#include "stsculpt/geometry/normals.h"

namespace stsculpt {

void vertex_normals(const TriangleMesh& mesh, std::vector<Vec3f>& normals)
{
    normals.assign(mesh.vertex_count(), Vec3f{});
    const Vec3f* p = mesh.positions.data();
    for (const Triangle& t : mesh.triangles) {
        const Vec3f n = cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
        normals[t[0]] += n;
        normals[t[1]] += n;
        normals[t[2]] += n;
    }
    // normalized() maps an exactly zero sum to zero; a non-finite one can only come from overflow
    // of huge coordinates and is reported as "no normal" rather than spreading NaN downstream.
    for (Vec3f& n : normals) {
        n = normalized(n);
        if (!is_finite(n)) n = Vec3f{};
    }
}

std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh)
{
    std::vector<Vec3f> normals;
    vertex_normals(mesh, normals);
    return normals;
}

} // namespace stsculpt
