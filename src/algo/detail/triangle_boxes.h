#pragma once
// Internal to um_algo (.cpp files only; it brings CGAL in): padded boxes around triangles and
// around whole meshes, for CGAL's box_intersection_d, and the EPICK triangle of a mesh face.
// Shared by the forest certificate and the contact regions, which must agree on what counts
// as "within a distance" of another object.
#include <CGAL/Box_intersection_d/Box_with_info_d.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <limits>
#include <utility>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um::detail {

using EpickKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using IndexBox3 = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t>;

inline EpickKernel::Triangle_3 epick_triangle(const SurfaceMesh& m, std::size_t t) {
  const auto& tri = m.triangles()[t];
  const auto& P = m.positions();
  auto p = [&](std::uint32_t v) { return EpickKernel::Point_3(P[v].x, P[v].y, P[v].z); };
  return {p(tri[0]), p(tri[1]), p(tri[2])};
}

/// The bounding box of a mesh's vertices grown by `pad` on every side: {lo x, y, z, hi x, y, z}.
inline std::array<double, 6> padded_extent(const SurfaceMesh& m, double pad) {
  std::array<double, 6> e = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const Vec3& p : m.positions()) {
    const double c[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      e[k] = std::min(e[k], c[k] - pad);
      e[k + 3] = std::max(e[k + 3], c[k] + pad);
    }
  }
  return e;
}

/// One box per triangle, grown by `pad` on every side; info() is the triangle index. With
/// `near`, only the boxes that meet it: for a pair of meshes, the other's padded extent, which
/// every box that can meet one of the other's boxes meets (this spares sorting the whole of a
/// large object for each of its many neighbours).
inline std::vector<IndexBox3> triangle_boxes(const SurfaceMesh& m, double pad,
                                             const std::array<double, 6>* near = nullptr) {
  std::vector<IndexBox3> out;
  if (!near) out.reserve(m.num_triangles());
  const auto& P = m.positions();
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const auto& tri = m.triangles()[t];
    double lo[3] = {P[tri[0]].x, P[tri[0]].y, P[tri[0]].z};
    double hi[3] = {lo[0], lo[1], lo[2]};
    for (int v = 1; v < 3; ++v) {
      const double c[3] = {P[tri[v]].x, P[tri[v]].y, P[tri[v]].z};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k]);
        hi[k] = std::max(hi[k], c[k]);
      }
    }
    bool meets = true;
    for (int k = 0; k < 3; ++k) {
      lo[k] -= pad;
      hi[k] += pad;
      if (near && (hi[k] < (*near)[k] || lo[k] > (*near)[k + 3])) meets = false;
    }
    if (meets) out.emplace_back(lo, hi, t);
  }
  return out;
}

/// The boxes of the triangles of `a` and of `b` that can meet the other's (both padded by pad).
inline std::pair<std::vector<IndexBox3>, std::vector<IndexBox3>> facing_triangle_boxes(const SurfaceMesh& a,
                                                                                     const SurfaceMesh& b,
                                                                                     double pad) {
  const auto ea = padded_extent(a, pad), eb = padded_extent(b, pad);
  return {triangle_boxes(a, pad, &eb), triangle_boxes(b, pad, &ea)};
}

/// Calls visit(i, j) for every triangle i of `a` and j of `b` whose boxes, padded by `pad`, meet
/// (the candidates for coming within 2·pad of each other), checking for cancellation as it goes.
template <class Visit>
void visit_facing_triangle_pairs(const SurfaceMesh& a, const SurfaceMesh& b, double pad, const Progress& progress,
                                 Visit&& visit) {
  auto [ba, bb] = facing_triangle_boxes(a, b, pad);
  std::size_t calls = 0;
  CGAL::box_intersection_d(ba.begin(), ba.end(), bb.begin(), bb.end(), [&](const IndexBox3& x, const IndexBox3& y) {
    if (++calls % 65536 == 0) progress.throw_if_cancelled();
    visit(x.info(), y.info());
  });
}

/// The pairs (i < j) of non-empty meshes whose bounding boxes come within 2·pad of each other,
/// sorted, so that reports built from them do not depend on CGAL's visiting order.
inline std::vector<std::pair<std::size_t, std::size_t>> neighbouring_meshes(
    const std::vector<const SurfaceMesh*>& meshes, double pad) {
  std::vector<IndexBox3> boxes;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (!meshes[i] || meshes[i]->num_triangles() == 0) continue;
    const auto e = padded_extent(*meshes[i], pad);
    double lo[3] = {e[0], e[1], e[2]}, hi[3] = {e[3], e[4], e[5]};
    boxes.emplace_back(lo, hi, i);
  }
  std::vector<std::pair<std::size_t, std::size_t>> out;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const IndexBox3& x, const IndexBox3& y) {
    out.emplace_back(std::min(x.info(), y.info()), std::max(x.info(), y.info()));
  });
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace um::detail
