#include "stsculpt/io/openmesh_bridge.h"

#include <limits>
#include <vector>

namespace stsculpt {

OpenMeshTriMesh to_openmesh(const TriangleMesh& mesh, std::size_t* faces_refused)
{
    OpenMeshTriMesh om;
    om.reserve(mesh.positions.size(), mesh.triangles.size() * 3 / 2, mesh.triangles.size());
    for (const Vec3f& p : mesh.positions) om.add_vertex(OpenMeshTriMesh::Point(p.x, p.y, p.z));
    const VertexAttribute* normal = mesh.find_attribute("normal");
    if (normal && normal->components == 3 && normal->values.size() == mesh.positions.size() * 3) {
        om.request_vertex_normals();
        for (std::size_t v = 0; v < mesh.positions.size(); ++v)
            om.set_normal(OpenMesh::VertexHandle(static_cast<int>(v)),
                          OpenMeshTriMesh::Normal(normal->values[3 * v], normal->values[3 * v + 1], normal->values[3 * v + 2]));
    }
    std::size_t refused = 0;
    for (const Triangle& t : mesh.triangles) {
        const auto f = om.add_face(OpenMesh::VertexHandle(static_cast<int>(t[0])), OpenMesh::VertexHandle(static_cast<int>(t[1])),
                                   OpenMesh::VertexHandle(static_cast<int>(t[2])));
        if (!f.is_valid()) ++refused;
    }
    if (faces_refused) *faces_refused = refused;
    return om;
}

TriangleMesh from_openmesh(const OpenMeshTriMesh& om)
{
    TriangleMesh mesh;
    constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> dense(om.n_vertices(), none);  // deleted vertices leave holes
    mesh.positions.reserve(om.n_vertices());
    const bool has_normals = om.has_vertex_normals();
    std::vector<float> normals;
    for (const auto v : om.vertices()) {
        dense[static_cast<std::size_t>(v.idx())] = static_cast<std::uint32_t>(mesh.positions.size());
        const auto& p = om.point(v);
        mesh.positions.push_back({p[0], p[1], p[2]});
        if (has_normals) {
            const auto& n = om.normal(v);
            normals.insert(normals.end(), {n[0], n[1], n[2]});
        }
    }
    mesh.triangles.reserve(om.n_faces());
    for (const auto f : om.faces()) {
        Triangle t{};
        int c = 0;
        for (const auto v : om.fv_range(f)) {
            if (c == 3) break;  // a TriMesh face has exactly three corners
            t[static_cast<std::size_t>(c++)] = dense[static_cast<std::size_t>(v.idx())];
        }
        if (c == 3) mesh.triangles.push_back(t);
    }
    if (has_normals) mesh.attributes.push_back({"normal", 3, std::move(normals)});
    return mesh;
}

} // namespace stsculpt
