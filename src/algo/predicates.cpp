#include "algo/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace um {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_2 p2(Vec2 v) { return {v.x, v.y}; }
}  // namespace

int orientation(Vec2 a, Vec2 b, Vec2 c) {
  return static_cast<int>(CGAL::orientation(p2(a), p2(b), p2(c)));
}

bool segment_meets_box(Vec2 a, Vec2 b, const Box2& box) {
  const K::Iso_rectangle_2 r(p2(box.lo), p2(box.hi));
  if (a == b) return !r.has_on_unbounded_side(p2(a));
  return CGAL::do_intersect(K::Segment_2(p2(a), p2(b)), r);
}

bool point_in_ring(Vec2 p, const std::vector<Vec2>& ring) {
  bool inside = false;
  const std::size_t n = ring.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = ring[j], b = ring[i];
    if (orientation(a, b, p) == 0 && std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) &&
        std::min(a.y, b.y) <= p.y && p.y <= std::max(a.y, b.y))
      return true;  // on an edge
    // Edge crosses the horizontal ray to the right of p (half-open rule for vertices).
    if ((a.y > p.y) != (b.y > p.y)) {
      const int o = orientation(a, b, p);
      if ((b.y > a.y) == (o > 0)) inside = !inside;
    }
  }
  return inside;
}

bool ring_meets_box(const std::vector<Vec2>& ring, const Box2& box) {
  if (ring.empty()) return false;
  for (std::size_t i = 0; i < ring.size(); ++i)
    if (segment_meets_box(ring[i], ring[(i + 1) % ring.size()], box)) return true;
  return point_in_ring(box.lo, ring);  // no edge meets the box: it is wholly inside or outside
}

}  // namespace um
