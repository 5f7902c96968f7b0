#pragma once
// Internal to um_algo (.cpp files only; it brings CGAL in): whether two triangles of one mesh
// meet other than in the vertices and edge they share by index, with CGAL's exact predicates
// (EPICK). Shared by the certificate (algo/verify.cpp) and the constrained improvement
// (algo/mesh_improve.cpp), which must agree on what a self-intersection is.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include <array>
#include <cstdint>

#include "core/geometry.h"

namespace um::detail {

/// A triangle given by its corners' vertex ids and positions.
struct IndexedTriangle {
  std::array<std::uint32_t, 3> id;
  std::array<Vec3, 3> p;
};

/// Precondition: both triangles are non-degenerate, and equal ids mean equal positions.
inline bool triangles_meet(const IndexedTriangle& s, const IndexedTriangle& t) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  auto pt = [](const Vec3& v) { return K::Point_3(v.x, v.y, v.z); };
  int shared = 0;
  int si[3] = {-1, -1, -1};  // for each corner of s, the matching corner of t
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s.id[i] == t.id[j]) {
        si[i] = j;
        ++shared;
      }
  const K::Triangle_3 ts(pt(s.p[0]), pt(s.p[1]), pt(s.p[2]));
  const K::Triangle_3 tt(pt(t.p[0]), pt(t.p[1]), pt(t.p[2]));
  if (shared == 0) return CGAL::do_intersect(ts, tt);
  if (shared == 3) return true;  // the same triangle twice
  if (shared == 2) {
    int a = 0;
    while (si[a] >= 0) ++a;  // s's own corner
    int b = 0;
    while (b == si[(a + 1) % 3] || b == si[(a + 2) % 3]) ++b;  // t's own corner
    const K::Point_3 u = pt(s.p[(a + 1) % 3]), w = pt(s.p[(a + 2) % 3]);
    const K::Point_3 pa = pt(s.p[a]), pb = pt(t.p[b]);
    // Triangles in different planes meet only along their common edge; coplanar ones overlap
    // when the two free corners lie on the same side of the edge.
    return CGAL::coplanar(u, w, pa, pb) && CGAL::coplanar_orientation(u, w, pa, pb) == CGAL::POSITIVE;
  }
  // One shared vertex: they meet beyond it iff the opposite edge of one meets the other.
  int i = 0;
  while (si[i] < 0) ++i;
  const int j = si[i];
  const K::Segment_3 es(pt(s.p[(i + 1) % 3]), pt(s.p[(i + 2) % 3]));
  const K::Segment_3 et(pt(t.p[(j + 1) % 3]), pt(t.p[(j + 2) % 3]));
  return CGAL::do_intersect(es, tt) || CGAL::do_intersect(et, ts);
}

}  // namespace um::detail
