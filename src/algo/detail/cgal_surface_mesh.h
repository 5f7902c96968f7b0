#pragma once
// Internal to um_algo (.cpp files only; it brings CGAL in): our SurfaceMesh to and from CGAL's
// halfedge Surface_mesh over EPICK (exact predicates), for the algorithms that need
// connectivity and CGAL's Polygon Mesh Processing. Vertex and face order are kept where CGAL
// keeps them; property arrays are not carried (callers map what they need).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <stdexcept>
#include <vector>

#include "model/surface_mesh.h"

namespace um::detail {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = CgalKernel::Point_3;
using CgalSurfaceMesh = CGAL::Surface_mesh<CgalPoint>;

/// Throws std::invalid_argument when a triangle cannot be added (the mesh is not manifold:
/// callers that accept any input go through a polygon soup instead).
inline CgalSurfaceMesh to_cgal(const SurfaceMesh& m) {
  CgalSurfaceMesh out;
  out.reserve(static_cast<CgalSurfaceMesh::size_type>(m.num_vertices()),
              static_cast<CgalSurfaceMesh::size_type>(3 * m.num_triangles() / 2),
              static_cast<CgalSurfaceMesh::size_type>(m.num_triangles()));
  for (const Vec3& p : m.positions()) out.add_vertex(CgalPoint(p.x, p.y, p.z));
  for (const auto& t : m.triangles()) {
    const auto f = out.add_face(CgalSurfaceMesh::Vertex_index(t[0]), CgalSurfaceMesh::Vertex_index(t[1]),
                                CgalSurfaceMesh::Vertex_index(t[2]));
    if (f == CgalSurfaceMesh::null_face()) throw std::invalid_argument("to_cgal: the mesh is not manifold");
  }
  return out;
}

/// Vertices in index order (removed ones skipped, isolated ones dropped when `drop_isolated`),
/// faces in index order. Precondition: every face is a triangle.
inline SurfaceMesh from_cgal(const CgalSurfaceMesh& m, bool drop_isolated = true) {
  SurfaceMesh out;
  std::vector<std::uint32_t> index(m.num_vertices() + m.number_of_removed_vertices(), UINT32_MAX);
  for (auto v : m.vertices()) {
    if (drop_isolated && m.is_isolated(v)) continue;
    const CgalPoint& p = m.point(v);
    index[v.idx()] = out.add_vertex({p.x(), p.y(), p.z()});
  }
  for (auto f : m.faces()) {
    std::uint32_t c[3];
    int k = 0;
    for (auto v : m.vertices_around_face(m.halfedge(f))) {
      if (k == 3) throw std::invalid_argument("from_cgal: a face is not a triangle");
      c[k++] = index[v.idx()];
    }
    if (k != 3) throw std::invalid_argument("from_cgal: a face is not a triangle");
    out.add_triangle(c[0], c[1], c[2]);
  }
  return out;
}

}  // namespace um::detail
