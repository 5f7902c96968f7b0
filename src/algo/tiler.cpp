// The slab tiler: see tiler.h for the construction and its guarantees.
#include "algo/tiler.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Box_intersection_d/Box_with_info_d.h>
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <unordered_map>

#include "core/errors.h"

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P2 = K::Point_2;
using Ring = std::vector<Vec2>;

struct VInfo {
  int a = -1, b = -1;  // present in the lower (a) / upper (b) section's outline
};
struct FInfo {
  bool visited = false;
  bool in_a = false, in_b = false;
  int component = -1;
  int centroid = -1;  // 3-D vertex of the face's interior point
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VInfo, K>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using VH = CDT::Vertex_handle;
using FH = CDT::Face_handle;

P2 p2(Vec2 v) { return {v.x, v.y}; }

bool lex_less(Vec2 p, Vec2 q) { return p.x < q.x || (p.x == q.x && p.y < q.y); }

bool same_ring(const Ring& r, const Ring& s) {
  if (r.size() != s.size()) return false;
  const std::size_t n = r.size();
  for (std::size_t off = 0; off < n; ++off) {
    if (!(s[off] == r[0])) continue;
    bool fwd = true, bwd = true;
    for (std::size_t i = 0; i < n && (fwd || bwd); ++i) {
      fwd = fwd && s[(off + i) % n] == r[i];
      bwd = bwd && s[(off + n - i) % n] == r[i];
    }
    if (fwd || bwd) return true;
  }
  return false;
}

bool segments_cross(const P2& a, const P2& b, const P2& c, const P2& d) {
  return CGAL::do_intersect(K::Segment_2(a, b), K::Segment_2(c, d));
}

// Points where the edges of `lo` and `hi` meet other than at shared endpoints, added to the
// split lists of the edges concerned. Returns the number of split points added.
using Splits = std::vector<std::vector<std::vector<Vec2>>>;  // [ring][edge] -> points

/// Relative snap tolerance of constructed crossing points (1e-11 of the coordinate scale:
/// 1e-11 um for coordinates in microns, far below any traced detail).
constexpr double kSnap = 1e-11;
/// Relative distance by which contours that touch at a vertex are pulled apart.
constexpr double kPinchShift = 1e-9;

// The crossing point of two segments that cross properly, rounded to doubles: computed in long
// double along the first, with the coordinate of an axis-parallel edge kept exact (a box edge
// x = 3 of a clipped phantom must not become x = 3 + 1 ulp, off the collinear edges of the next
// section). Exact constructions (EPECK) cost about a fifth more tiling time on calibration.
Vec2 rounded_crossing(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const long double dx1 = b.x - a.x, dy1 = b.y - a.y, dx2 = d.x - c.x, dy2 = d.y - c.y;
  const long double den = dx1 * dy2 - dy1 * dx2;
  if (den == 0) return {(a.x + b.x) / 2, (a.y + b.y) / 2};  // not a proper crossing: cannot happen
  const long double t = ((c.x - a.x) * dy2 - (c.y - a.y) * dx2) / den;
  Vec2 p{static_cast<double>(a.x + t * dx1), static_cast<double>(a.y + t * dy1)};
  if (a.x == b.x) p.x = a.x;
  if (c.x == d.x) p.x = c.x;
  if (a.y == b.y) p.y = a.y;
  if (c.y == d.y) p.y = c.y;
  return p;
}

std::size_t find_splits(const std::vector<Ring>& lo, const std::vector<Ring>& hi, Splits& slo, Splits& shi,
                        bool snap_near = false) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::pair<int, int>>;
  auto boxes = [](const std::vector<Ring>& rings) {
    std::vector<Box> out;
    for (std::size_t r = 0; r < rings.size(); ++r)
      for (std::size_t i = 0; i < rings[r].size(); ++i) {
        const Vec2 a = rings[r][i], b = rings[r][(i + 1) % rings[r].size()];
        double lo_[2] = {std::min(a.x, b.x), std::min(a.y, b.y)};
        double hi_[2] = {std::max(a.x, b.x), std::max(a.y, b.y)};
        out.emplace_back(lo_, hi_, std::make_pair(static_cast<int>(r), static_cast<int>(i)));
      }
    return out;
  };
  std::vector<Box> bl = boxes(lo), bh = boxes(hi);
  std::size_t added = 0;
  auto edge = [](const std::vector<Ring>& rings, std::pair<int, int> id) {
    const Ring& r = rings[static_cast<std::size_t>(id.first)];
    return std::make_pair(r[static_cast<std::size_t>(id.second)], r[(static_cast<std::size_t>(id.second) + 1) % r.size()]);
  };
  auto on_segment = [](Vec2 p, Vec2 a, Vec2 b) {
    return !(p == a) && !(p == b) && CGAL::collinear(p2(a), p2(b), p2(p)) &&
           CGAL::collinear_are_strictly_ordered_along_line(p2(a), p2(p), p2(b));
  };
  auto add = [&](Splits& s, std::pair<int, int> id, Vec2 p) {
    s[static_cast<std::size_t>(id.first)][static_cast<std::size_t>(id.second)].push_back(p);
    ++added;
  };
  // A vertex within the snap tolerance of the inside of the other section's edge (a rounded
  // crossing point carried to a coincident edge, or nearly collinear traces) goes into that
  // edge too: left out, it would make a sliver thinner than the spacing of doubles, which no
  // interior vertex can be placed in.
  auto near_inside = [](Vec2 q, Vec2 a, Vec2 b) {
    if (q == a || q == b) return false;
    const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
    if (len2 == 0) return false;
    const double t = ((q.x - a.x) * dx + (q.y - a.y) * dy) / len2;
    const double eps = kSnap * (1 + std::max(std::abs(q.x), std::abs(q.y)));
    const double ex = a.x + t * dx - q.x, ey = a.y + t * dy - q.y;
    const double along = t * std::sqrt(len2), rest = (1 - t) * std::sqrt(len2);
    return along > eps && rest > eps && std::abs(ex) <= eps && std::abs(ey) <= eps;
  };
  CGAL::box_intersection_d(bl.begin(), bl.end(), bh.begin(), bh.end(), [&](const Box& x, const Box& y) {
    const auto [a, b] = edge(lo, x.info());
    const auto [c, d] = edge(hi, y.info());
    bool endpoint_case = false;
    if (snap_near) {
      for (Vec2 q : {c, d})
        if (!on_segment(q, a, b) && near_inside(q, a, b)) { add(slo, x.info(), q); endpoint_case = true; }
      for (Vec2 q : {a, b})
        if (!on_segment(q, c, d) && near_inside(q, c, d)) { add(shi, y.info(), q); endpoint_case = true; }
    }
    if (!segments_cross(p2(a), p2(b), p2(c), p2(d))) return;
    for (Vec2 q : {c, d})
      if (on_segment(q, a, b)) { add(slo, x.info(), q); endpoint_case = true; }
    for (Vec2 q : {a, b})
      if (on_segment(q, c, d)) { add(shi, y.info(), q); endpoint_case = true; }
    if (endpoint_case) return;
    if (a == c || a == d || b == c || b == d) return;  // meet at a shared vertex
    // A proper crossing: the rounded crossing point goes into both edges.
    if (CGAL::collinear(p2(a), p2(b), p2(c)) && CGAL::collinear(p2(a), p2(b), p2(d)))
      return;  // collinear overlaps are handled by the endpoint case
    Vec2 p = rounded_crossing(a, b, c, d);
    // A crossing within the snap tolerance of an endpoint is that endpoint: rounded crossing
    // points of nearly parallel edges would otherwise cross again, without end.
    const double eps = kSnap * (1 + std::max({std::abs(p.x), std::abs(p.y)}));
    for (Vec2 q : {a, b, c, d})
      if (std::abs(q.x - p.x) <= eps && std::abs(q.y - p.y) <= eps) p = q;
    if (!(p == a) && !(p == b)) add(slo, x.info(), p);
    if (!(p == c) && !(p == d)) add(shi, y.info(), p);
  });
  return added;
}

void apply_splits(std::vector<Ring>& rings, Splits& splits) {
  for (std::size_t r = 0; r < rings.size(); ++r) {
    Ring out;
    const Ring& ring = rings[r];
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const Vec2 a = ring[i], b = ring[(i + 1) % ring.size()];
      out.push_back(a);
      auto& pts = splits[r][i];
      // A total order (ties by coordinates): CGAL's box intersection reports pairs in an order
      // that depends on global box ids, and the rings must not depend on it (determinism).
      std::sort(pts.begin(), pts.end(), [&](Vec2 p, Vec2 q) {
        const double tp = (p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y);
        const double tq = (q.x - a.x) * (b.x - a.x) + (q.y - a.y) * (b.y - a.y);
        return tp < tq || (tp == tq && lex_less(p, q));
      });
      for (const Vec2& p : pts)
        if (!(p == out.back()) && !(p == b)) out.push_back(p);
    }
    rings[r] = std::move(out);
  }
}

// The ring without consecutive repeated points or a closing point equal to the first.
Ring without_repeats(const std::vector<Vec2>& points) {
  Ring r;
  for (const Vec2& p : points)
    if (r.empty() || !(r.back() == p)) r.push_back(p);
  while (r.size() > 1 && r.front() == r.back()) r.pop_back();
  return r;
}

// True when the ring encloses no area: fewer than 3 points, or all on one line (exact).
bool zero_area(const Ring& r) {
  bool collinear = true;
  for (std::size_t i = 2; i < r.size() && collinear; ++i)
    collinear = CGAL::collinear(p2(r[0]), p2(r[1]), p2(r[i]));
  return collinear;
}

// Splits a self-intersecting ring into simple loops at its crossing points: the points where
// two of its edges meet are inserted into both, and the walk is cut wherever it returns to a
// point it has visited. Loops of zero area are dropped. Returns false if a loop is still not
// simple (the caller then reports the contour).
bool split_self_intersections(const Ring& ring, std::vector<Ring>& loops, std::size_t& crossings) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;
  const std::size_t n = ring.size();
  std::vector<Box> boxes;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = ring[i], b = ring[(i + 1) % n];
    double lo[2] = {std::min(a.x, b.x), std::min(a.y, b.y)};
    double hi[2] = {std::max(a.x, b.x), std::max(a.y, b.y)};
    boxes.emplace_back(lo, hi, i);
  }
  std::vector<std::vector<Vec2>> splits(n);
  crossings = 0;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& x, const Box& y) {
    std::size_t i = x.info(), j = y.info();
    if (i > j) std::swap(i, j);
    if (j == i + 1 || (i == 0 && j == n - 1)) return;  // neighbours share a vertex
    std::vector<Ring> a{{ring[i], ring[(i + 1) % n]}}, b{{ring[j], ring[(j + 1) % n]}};
    Splits sa(1, std::vector<std::vector<Vec2>>(2)), sb(1, std::vector<std::vector<Vec2>>(2));
    find_splits(a, b, sa, sb);
    for (const Vec2& p : sa[0][0]) splits[i].push_back(p);
    for (const Vec2& p : sb[0][0]) splits[j].push_back(p);
    // Non-neighbouring edges sharing a vertex: the walk revisits it, no split point needed.
    ++crossings;
  });
  std::vector<Ring> one{ring};
  Splits sp(1, std::move(splits));
  apply_splits(one, sp);
  const Ring& walk = one[0];
  // Cut loops wherever the walk revisits a point.
  std::vector<Vec2> stack;
  std::map<std::pair<double, double>, std::size_t> at;  // point -> position in stack
  auto close_loop = [&](const std::vector<Vec2>& loop) {
    Ring r = without_repeats(loop);
    if (!zero_area(r)) loops.push_back(std::move(r));
  };
  for (const Vec2& p : walk) {
    auto it = at.find({p.x, p.y});
    if (it != at.end()) {
      const std::size_t k = it->second;
      std::vector<Vec2> loop(stack.begin() + static_cast<std::ptrdiff_t>(k), stack.end());
      for (std::size_t q = k + 1; q < stack.size(); ++q) at.erase({stack[q].x, stack[q].y});
      stack.resize(k + 1);
      close_loop(loop);
      continue;
    }
    at[{p.x, p.y}] = stack.size();
    stack.push_back(p);
  }
  close_loop(stack);
  for (const Ring& r : loops) {
    std::vector<P2> pts;
    for (const Vec2& q : r) pts.push_back(p2(q));
    if (!CGAL::Polygon_2<K>(pts.begin(), pts.end()).is_simple()) return false;
  }
  return true;
}

// The union of crossing rings (each taken as the region it encloses), as outer rings and holes
// rounded to doubles. Exact arithmetic inside (CGAL's Boolean set operations on an exact kernel).
bool union_of_rings(const std::vector<Ring>& parts, std::vector<Ring>& out) {
  using EK = CGAL::Exact_predicates_exact_constructions_kernel;
  using EPolygon = CGAL::Polygon_2<EK>;
  CGAL::Polygon_set_2<EK> set;
  for (const Ring& r : parts) {
    EPolygon poly;
    for (const Vec2& p : r) poly.push_back(EK::Point_2(p.x, p.y));
    if (!poly.is_simple()) return false;
    if (poly.orientation() == CGAL::CLOCKWISE) poly.reverse_orientation();
    set.join(poly);
  }
  std::vector<CGAL::Polygon_with_holes_2<EK>> result;
  set.polygons_with_holes(std::back_inserter(result));
  auto convert = [&](const EPolygon& poly) {
    Ring r;
    for (auto v = poly.vertices_begin(); v != poly.vertices_end(); ++v) {
      const Vec2 q{CGAL::to_double(v->x()), CGAL::to_double(v->y())};
      if (r.empty() || !(r.back() == q)) r.push_back(q);
    }
    while (r.size() > 1 && r.front() == r.back()) r.pop_back();
    if (r.size() >= 3) out.push_back(std::move(r));
  };
  for (const auto& pwh : result) {
    if (pwh.is_unbounded()) return false;
    convert(pwh.outer_boundary());
    for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) convert(*h);
  }
  return !out.empty();
}

// Whether direction `d` lies strictly inside the counter-clockwise sweep from direction `from`
// to direction `to` around `v` (all three given as points; exact orientation predicates).
bool in_ccw_sweep(const P2& v, const P2& from, const P2& to, const P2& d) {
  const CGAL::Orientation turn = CGAL::orientation(v, from, to);
  if (turn == CGAL::LEFT_TURN)
    return CGAL::orientation(v, from, d) == CGAL::LEFT_TURN && CGAL::orientation(v, d, to) == CGAL::LEFT_TURN;
  if (turn == CGAL::RIGHT_TURN)  // a sweep of more than 180 degrees: not in the closed complement
    return !(CGAL::orientation(v, to, d) != CGAL::RIGHT_TURN && CGAL::orientation(v, d, from) != CGAL::RIGHT_TURN);
  // from and to opposite (a straight pass): the half-plane on the left of from -> v -> to
  return CGAL::orientation(from, v, d) == CGAL::LEFT_TURN;
}

// Pulls apart the rings of one section that touch at a point (a vertex visited by two rings,
// or twice by one ring): pixel outlines touch at corners, and a shared point would make the
// surface non-manifold there. Each visit has a material sector between its two edges (left of
// the ring once it is oriented by nesting: outer rings counter-clockwise, holes clockwise).
// A visit whose sector holds none of the other visits' edges moves by `shift` along its
// bisector into its material; a visit whose sector holds the others' edges (a hole touching the
// outline from inside: two reflex corners) moves the other way, into its own empty sector.
// Either way the visits end in disjoint sectors, so the rings no longer touch. Returns how many
// points moved.
std::size_t separate_touching_rings(std::vector<Ring>& rings, double relative_shift) {
  struct Visit {
    std::size_t ring, index;
  };
  std::map<std::pair<double, double>, std::vector<Visit>> visits;
  for (std::size_t i = 0; i < rings.size(); ++i)
    for (std::size_t k = 0; k < rings[i].size(); ++k) visits[{rings[i][k].x, rings[i][k].y}].push_back({i, k});
  bool any = false;
  for (const auto& kv : visits) any = any || kv.second.size() > 1;
  if (!any) return 0;
  // Nesting depth of each ring, from a vertex that no other ring shares.
  std::vector<int> depth(rings.size(), 0);
  std::vector<CGAL::Polygon_2<K>> polys;
  for (const Ring& r : rings) {
    CGAL::Polygon_2<K> poly;
    for (const Vec2& p : r) poly.push_back(p2(p));
    polys.push_back(std::move(poly));
  }
  for (std::size_t i = 0; i < rings.size(); ++i) {
    const Vec2* probe = nullptr;
    for (const Vec2& p : rings[i])
      if (visits[{p.x, p.y}].size() == 1) { probe = &p; break; }
    if (!probe) continue;
    for (std::size_t j = 0; j < rings.size(); ++j)
      if (j != i && polys[j].bounded_side(p2(*probe)) == CGAL::ON_BOUNDED_SIDE) ++depth[i];
  }
  std::vector<bool> material_left(rings.size());
  for (std::size_t i = 0; i < rings.size(); ++i)
    material_left[i] = (depth[i] % 2 == 0) == (polys[i].orientation() == CGAL::COUNTERCLOCKWISE);
  auto prev_of = [&](const Visit& w) { const Ring& r = rings[w.ring]; return r[(w.index + r.size() - 1) % r.size()]; };
  auto next_of = [&](const Visit& w) { const Ring& r = rings[w.ring]; return r[(w.index + 1) % r.size()]; };
  auto unit = [](Vec2 d) {
    const double l = std::hypot(d.x, d.y);
    return l > 0 ? Vec2{d.x / l, d.y / l} : Vec2{0, 0};
  };
  std::vector<Ring> out = rings;
  std::size_t moved = 0;
  for (const auto& [key, here] : visits) {
    if (here.size() < 2) continue;
    const Vec2 v{key.first, key.second};
    for (const Visit& w : here) {
      const Vec2 a = prev_of(w), b = next_of(w);
      // The material sector, counter-clockwise from `from` to `to`.
      const Vec2 from = material_left[w.ring] ? b : a, to = material_left[w.ring] ? a : b;
      bool holds_others = false;
      for (const Visit& o : here)
        if (&o != &w)
          for (const Vec2& q : {prev_of(o), next_of(o)})
            holds_others = holds_others || in_ccw_sweep(p2(v), p2(from), p2(to), p2(q));
      const Vec2 u1 = unit(v - a), u2 = unit(b - v);
      Vec2 dir{-u1.y - u2.y, u1.x + u2.x};  // sum of the left normals
      if (std::hypot(dir.x, dir.y) < 1e-12) dir = Vec2{-u1.y, u1.x};
      dir = unit(dir);
      if (material_left[w.ring] == holds_others) dir = Vec2{-dir.x, -dir.y};
      // Turned off the bisector by an eighth of the sector's half-angle, alternately either way:
      // opposite bisectors (diagonal pixels) would put the moved copies in line with the point
      // itself, which another section may still have, and bound a sliver no interior vertex fits.
      const Vec2 edge_dir = unit(material_left[w.ring] == holds_others ? a - v : b - v);
      const double half = std::acos(std::clamp(dir.x * edge_dir.x + dir.y * edge_dir.y, -1.0, 1.0));
      const double turn = (&w - here.data()) % 2 == 0 ? half / 8 : -half / 8;
      dir = Vec2{dir.x * std::cos(turn) - dir.y * std::sin(turn), dir.x * std::sin(turn) + dir.y * std::cos(turn)};
      const double eps = relative_shift * (1 + std::max(std::abs(v.x), std::abs(v.y)));
      out[w.ring][w.index] = Vec2{v.x + eps * dir.x, v.y + eps * dir.y};
      ++moved;
    }
  }
  rings = std::move(out);
  return moved;
}

// Whether two rings of one section cross, or a vertex of one lies inside an edge of the other
// (sharing a vertex is not crossing).
bool rings_cross(const Ring& r, const Ring& q) {
  if (!bounding_box(r).overlaps(bounding_box(q))) return false;
  std::vector<Ring> a{r}, b{q};
  Splits sa(1, std::vector<std::vector<Vec2>>(r.size())), sb(1, std::vector<std::vector<Vec2>>(q.size()));
  return find_splits(a, b, sa, sb) > 0;
}

bool near_point(Vec2 p, Vec2 q) {
  const double eps = kSnap * (1 + std::max(std::abs(p.x), std::abs(p.y)));
  return std::abs(p.x - q.x) <= eps && std::abs(p.y - q.y) <= eps;
}

// Moves each vertex of `rings` that lies within the snap tolerance of a different vertex of
// `below` (the section underneath) onto it. Contours copied from section to section reach us
// through two transforms and can differ in the last bits; left apart, such near-coincident
// vertices bound slivers thinner than the spacing of doubles. Returns how many moved, and the
// largest move.
std::size_t snap_to_section_below(const std::vector<Ring>& below, std::vector<Ring>& rings, double& largest) {
  if (below.empty() || rings.empty()) return 0;
  double scale = 0;
  for (const std::vector<Ring>* rs : {&below, static_cast<const std::vector<Ring>*>(&rings)})
    for (const Ring& r : *rs)
      for (const Vec2& p : r) scale = std::max({scale, std::abs(p.x), std::abs(p.y)});
  const double cell = 2 * kSnap * (1 + scale);
  auto key = [&](double x, double y) {
    return std::make_pair(static_cast<long long>(std::floor(x / cell)), static_cast<long long>(std::floor(y / cell)));
  };
  std::map<std::pair<long long, long long>, std::vector<Vec2>> grid;
  for (const Ring& r : below)
    for (const Vec2& p : r) grid[key(p.x, p.y)].push_back(p);
  std::size_t moved = 0;
  for (Ring& r : rings)
    for (Vec2& q : r) {
      const auto k = key(q.x, q.y);
      const Vec2* best = nullptr;
      double best_d = 0;
      for (long long dx = -1; dx <= 1; ++dx)
        for (long long dy = -1; dy <= 1; ++dy) {
          auto it = grid.find({k.first + dx, k.second + dy});
          if (it == grid.end()) continue;
          for (const Vec2& p : it->second) {
            if (p == q || !near_point(q, p)) continue;
            const double d = std::hypot(p.x - q.x, p.y - q.y);
            if (!best || d < best_d || (d == best_d && lex_less(p, *best))) { best = &p; best_d = d; }
          }
        }
      if (best) {
        largest = std::max(largest, best_d);
        q = *best;
        ++moved;
      }
    }
  if (moved)
    for (Ring& r : rings) r = without_repeats(r);
  return moved;
}

// Removes from `ring` the constructed points (crossing points, points carried over from a
// neighbouring section: those not in the sorted `originals`) that lie within the snap
// tolerance of the point before them on the ring; where a constructed point is that close to an
// original one, the original stays. Returns whether anything was removed.
bool drop_near_constructed(Ring& ring, const std::vector<Vec2>& originals) {
  auto original = [&](Vec2 p) { return std::binary_search(originals.begin(), originals.end(), p, lex_less); };
  Ring out;
  out.reserve(ring.size());
  bool dropped = false;
  for (const Vec2& p : ring) {
    if (!out.empty() && near_point(out.back(), p)) {
      const bool po = original(p), bo = original(out.back());
      if (!po || !bo) {
        if (po) out.back() = p;
        dropped = true;
        continue;
      }
    }
    out.push_back(p);
  }
  while (out.size() > 3 && near_point(out.back(), out.front())) {
    const bool bo = original(out.back()), fo = original(out.front());
    if (bo && fo) break;
    if (bo) out.front() = out.back();
    out.pop_back();
    dropped = true;
  }
  if (dropped) ring = std::move(out);
  return dropped;
}

// A point strictly inside the counter-clockwise triangle abc after rounding (exact test): the
// centroid, or failing that (a sliver a few units in the last place wide) other barycentric
// points. Returns the centroid if none is strictly inside; the certificate then reports it.
Vec2 interior_point(Vec2 a, Vec2 b, Vec2 c) {
  auto at = [&](double wa, double wb, double wc) {
    return Vec2{a.x * wa + b.x * wb + c.x * wc, a.y * wa + b.y * wb + c.y * wc};
  };
  auto inside = [&](Vec2 p) {
    return CGAL::orientation(p2(a), p2(b), p2(p)) == CGAL::LEFT_TURN &&
           CGAL::orientation(p2(b), p2(c), p2(p)) == CGAL::LEFT_TURN &&
           CGAL::orientation(p2(c), p2(a), p2(p)) == CGAL::LEFT_TURN;
  };
  const Vec2 centroid{a.x + ((b.x - a.x) + (c.x - a.x)) / 3, a.y + ((b.y - a.y) + (c.y - a.y)) / 3};
  if (inside(centroid)) return centroid;
  const double w[][3] = {{0.5, 0.25, 0.25}, {0.25, 0.5, 0.25}, {0.25, 0.25, 0.5},
                         {0.6, 0.2, 0.2},   {0.2, 0.6, 0.2},   {0.2, 0.2, 0.6}};
  for (const auto& q : w) {
    const Vec2 p = at(q[0], q[1], q[2]);
    if (inside(p)) return p;
  }
  return centroid;
}

// The distance from each point to the nearest of `edges` (infinity when there are none). Large
// regions (over a million point-edge pairs) use an AABB tree instead of all pairs; below that
// the tree costs more than it saves (measured on calibration).
void nearest_distances(const std::vector<std::pair<Vec2, Vec2>>& edges, const std::vector<Vec2>& pts,
                       std::vector<double>& out) {
  out.assign(pts.size(), std::numeric_limits<double>::infinity());
  if (edges.empty() || pts.empty()) return;
  if (edges.size() * pts.size() < (1u << 20)) {
    for (std::size_t k = 0; k < pts.size(); ++k) {
      double m = std::numeric_limits<double>::infinity();
      for (const auto& e : edges) m = std::min(m, distance2_point_segment(pts[k], e.first, e.second));
      out[k] = std::sqrt(m);
    }
    return;
  }
  using Segment = K::Segment_3;
  using Primitive = CGAL::AABB_segment_primitive<K, std::vector<Segment>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  std::vector<Segment> segs;
  segs.reserve(edges.size());
  for (const auto& e : edges) segs.emplace_back(K::Point_3(e.first.x, e.first.y, 0), K::Point_3(e.second.x, e.second.y, 0));
  Tree tree(segs.begin(), segs.end());
  tree.accelerate_distance_queries();
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const auto [closest, primitive] = tree.closest_point_and_primitive(K::Point_3(pts[k].x, pts[k].y, 0));
    const Segment& sg = *primitive;
    // The same arithmetic as the all-pairs branch, on the nearest edge the tree found.
    out[k] = std::sqrt(distance2_point_segment(pts[k], Vec2{sg.source().x(), sg.source().y()},
                                               Vec2{sg.target().x(), sg.target().y()}));
  }
}

// Collects one slab's triangles and writes them to the mesh in a canonical order, so that the
// mesh does not depend on how CGAL happens to store the triangulation (its internal sets of
// handles are ordered by address, which changes from run to run and between threads).
// Section vertices are shared between slabs by (section, x, y); interior vertices belong to one
// slab.
class Builder {
 public:
  Builder(SurfaceMesh& mesh) : mesh_(mesh) {}

  int section_vertex(int section, Vec2 p, double z) {
    descs_.push_back({{p.x, p.y, z}, section});
    return static_cast<int>(descs_.size() - 1);
  }
  int free_vertex(Vec3 p) {
    descs_.push_back({p, kFree});
    return static_cast<int>(descs_.size() - 1);
  }
  void triangle(int a, int b, int c, bool reverse) {
    if (reverse) std::swap(b, c);
    tris_.push_back({a, b, c});
  }

  /// Writes the slab's triangles: each rotated to start at its least corner (orientation kept),
  /// sorted, and their vertices created in order of first use.
  void flush() {
    auto less = [&](int u, int v) {
      const Desc &p = descs_[static_cast<std::size_t>(u)], &q = descs_[static_cast<std::size_t>(v)];
      if (p.pos.x != q.pos.x) return p.pos.x < q.pos.x;
      if (p.pos.y != q.pos.y) return p.pos.y < q.pos.y;
      if (p.pos.z != q.pos.z) return p.pos.z < q.pos.z;
      return p.section < q.section;
    };
    for (auto& t : tris_) {
      int m = 0;
      for (int k = 1; k < 3; ++k)
        if (less(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>(m)])) m = k;
      std::rotate(t.begin(), t.begin() + m, t.end());
    }
    std::sort(tris_.begin(), tris_.end(), [&](const std::array<int, 3>& x, const std::array<int, 3>& y) {
      for (std::size_t k = 0; k < 3; ++k) {
        if (less(x[k], y[k])) return true;
        if (less(y[k], x[k])) return false;
      }
      return false;
    });
    std::vector<int> id(descs_.size(), -1);
    auto resolve = [&](int d) {
      int& slot = id[static_cast<std::size_t>(d)];
      if (slot >= 0) return slot;
      const Desc& v = descs_[static_cast<std::size_t>(d)];
      if (v.section == kFree) return slot = static_cast<int>(mesh_.add_vertex(v.pos));
      const Key k{v.section, v.pos.x, v.pos.y};
      auto it = section_vertices_.find(k);
      if (it == section_vertices_.end()) it = section_vertices_.emplace(k, static_cast<int>(mesh_.add_vertex(v.pos))).first;
      return slot = it->second;
    };
    for (const auto& t : tris_) {
      const int a = resolve(t[0]), b = resolve(t[1]), c = resolve(t[2]);
      mesh_.add_triangle(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(c));
    }
    descs_.clear();
    tris_.clear();
  }

 private:
  static constexpr int kFree = std::numeric_limits<int>::min();
  struct Desc {
    Vec3 pos;
    int section;
  };
  struct Key {
    int section;
    double x, y;
    bool operator==(const Key& o) const { return section == o.section && x == o.x && y == o.y; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      const std::size_t h1 = std::hash<double>()(k.x), h2 = std::hash<double>()(k.y);
      return h1 ^ (h2 * 0x9e3779b97f4a7c15ull) ^ (static_cast<std::size_t>(k.section) * 0xc2b2ae3d27d4eb4full);
    }
  };
  SurfaceMesh& mesh_;
  std::unordered_map<Key, int, Hash> section_vertices_;
  std::vector<Desc> descs_;
  std::vector<std::array<int, 3>> tris_;
};

struct SlabLevels {
  int section_lo = -1, section_hi = -1;  // -1: virtual (cap)
  double z_lo = 0, z_hi = 0;
};

// Tiles one slab; returns false (with a reason) when the outlines still cross after augmentation.
bool tile_slab(const std::vector<Ring>& lo, const std::vector<Ring>& hi, const SlabLevels& L,
               Builder& out, std::size_t& walls, std::string& why) {
  CDT cdt;
  std::map<std::pair<const void*, const void*>, unsigned> flags;  // 1 = lower, 2 = upper
  std::size_t distinct = 0;
  auto insert_rings = [&](const std::vector<Ring>& rings, bool upper) {
    for (const Ring& r : rings) {
      std::vector<VH> vh;
      vh.reserve(r.size());
      for (std::size_t i = 0; i < r.size(); ++i) {
        const std::size_t before = cdt.number_of_vertices();
        VH v = cdt.insert(p2(r[i]));
        if (cdt.number_of_vertices() > before) ++distinct;
        (upper ? v->info().b : v->info().a) = 1;
        vh.push_back(v);
      }
      for (std::size_t i = 0; i < vh.size(); ++i) {
        VH a = vh[i], b = vh[(i + 1) % vh.size()];
        cdt.insert_constraint(a, b);
        const void* pa = &*a;
        const void* pb = &*b;
        flags[{std::min(pa, pb), std::max(pa, pb)}] ^= upper ? 2u : 1u;
      }
    }
  };
  insert_rings(lo, false);
  insert_rings(hi, true);
  if (cdt.number_of_vertices() != distinct) {
    why = "outlines cross after inserting crossing points (" +
          std::to_string(cdt.number_of_vertices() - distinct) + " new vertices";
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v)
      if (v->info().a < 0 && v->info().b < 0) {
        char buf[96];
        std::snprintf(buf, sizeof buf, ", first at (%.17g, %.17g)", v->point().x(), v->point().y());
        why += buf;
        break;
      }
    why += ")";
    return false;
  }
  auto edge_flags = [&](FH f, int i) -> unsigned {
    const void* pa = &*f->vertex(CDT::ccw(i));
    const void* pb = &*f->vertex(CDT::cw(i));
    auto it = flags.find({std::min(pa, pb), std::max(pa, pb)});
    return it == flags.end() ? 0u : it->second;
  };
  for (auto e = cdt.finite_edges_begin(); e != cdt.finite_edges_end(); ++e)
    if (cdt.is_constrained(*e) && edge_flags(e->first, e->second) == 0 &&
        flags.count({std::min<const void*>(&*e->first->vertex(CDT::ccw(e->second)), &*e->first->vertex(CDT::cw(e->second))),
                     std::max<const void*>(&*e->first->vertex(CDT::ccw(e->second)), &*e->first->vertex(CDT::cw(e->second)))}) == 0) {
      why = "a constraint was split during triangulation";
      return false;
    }

  // Labels by flood fill from the outside: crossing an outline edge toggles that section.
  std::deque<FH> queue;
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info() = FInfo{};
  FH start = cdt.infinite_face();
  start->info().visited = true;
  queue.push_back(start);
  while (!queue.empty()) {
    FH f = queue.front();
    queue.pop_front();
    for (int i = 0; i < 3; ++i) {
      FH g = f->neighbor(i);
      if (g->info().visited) continue;
      const unsigned fl = cdt.is_constrained({f, i}) ? edge_flags(f, i) : 0u;
      g->info().visited = true;
      g->info().in_a = f->info().in_a ^ ((fl & 1u) != 0);
      g->info().in_b = f->info().in_b ^ ((fl & 2u) != 0);
      queue.push_back(g);
    }
  }
  auto is_domain = [&](FH f) { return !cdt.is_infinite(f) && f->info().in_a != f->info().in_b; };

  // Components of the domain (they never cross a constrained edge).
  struct Component {
    std::vector<FH> faces;
    std::vector<std::pair<Vec2, Vec2>> edges[2];  // boundary edges by level
  };
  std::vector<Component> comps;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    FH fh = f;
    if (!is_domain(fh) || fh->info().component >= 0) continue;
    Component c;
    const int id = static_cast<int>(comps.size());
    std::vector<FH> stack{fh};
    fh->info().component = id;
    while (!stack.empty()) {
      FH g = stack.back();
      stack.pop_back();
      c.faces.push_back(g);
      for (int i = 0; i < 3; ++i) {
        FH n = g->neighbor(i);
        if (!cdt.is_constrained({g, i}) && is_domain(n) && n->info().component < 0) {
          n->info().component = id;
          stack.push_back(n);
        }
      }
    }
    comps.push_back(std::move(c));
  }
  // The level (0 = lower section, 1 = upper) of a boundary edge seen from domain face f.
  auto level = [&](FH f, int i) -> int {
    FH g = f->neighbor(i);
    const bool across_a = !cdt.is_infinite(g) && g->info().in_a;
    const bool across_b = !cdt.is_infinite(g) && g->info().in_b;
    if (f->info().in_a) return across_b ? 1 : 0;  // lower-only region
    return across_a ? 0 : 1;                      // upper-only region
  };
  auto vpos = [](VH v) { return Vec2{v->point().x(), v->point().y()}; };
  for (Component& c : comps)
    for (FH f : c.faces)
      for (int i = 0; i < 3; ++i)
        if (cdt.is_constrained({f, i}))
          c.edges[level(f, i)].push_back({vpos(f->vertex(CDT::ccw(i))), vpos(f->vertex(CDT::cw(i)))});

  const bool cap = lo.empty() || hi.empty();
  auto copy = [&](VH v, int lev) {
    if (lev == 0) return out.section_vertex(L.section_lo, vpos(v), L.z_lo);
    return out.section_vertex(L.section_hi, vpos(v), L.z_hi);
  };

  for (Component& c : comps) {
    const bool has0 = !c.edges[0].empty(), has1 = !c.edges[1].empty();
    const bool lower_material = c.faces.front()->info().in_a;  // material below the graph
    // Default level of each vertex: the one its boundary edges in this component agree on.
    std::map<const void*, int> mask;  // bit 0: level-0 edge, bit 1: level-1 edge
    for (FH f : c.faces)
      for (int i = 0; i < 3; ++i)
        if (cdt.is_constrained({f, i})) {
          const int lev = level(f, i);
          mask[&*f->vertex(CDT::ccw(i))] |= 1 << lev;
          mask[&*f->vertex(CDT::cw(i))] |= 1 << lev;
        }
    auto default_level = [&](VH v) {
      const bool has_a = v->info().a >= 0, has_b = v->info().b >= 0;
      if (!has_b) return 0;
      if (!has_a) return 1;
      const int m = mask[&*v];
      return m == 2 ? 1 : 0;
    };
    // Per face: the level of the edge leaving each corner (-1 when interior), the copy of each
    // corner before and after its centroid, and whether interior points are needed at all.
    // Interior points go only where a face or edge would otherwise lie in a section plane, or
    // where a corner changes level: a face between the two sections is used as it is, which
    // keeps slivers of nearly collinear points free of rounded interior vertices.
    struct FacePlan {
      int lev_edge[3];
      int before[3], after[3];
      bool centroid = false;
    };
    std::vector<FacePlan> plan(c.faces.size());
    auto edge_needs_mid = [&](FH f, int i) {
      return !cdt.is_constrained({f, i}) &&
             default_level(f->vertex(CDT::ccw(i))) == default_level(f->vertex(CDT::cw(i)));
    };
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      FH f = c.faces[k];
      FacePlan& fp = plan[k];
      for (int j = 0; j < 3; ++j) {
        const int opp = CDT::cw(j);  // the edge from vertex j to vertex j+1
        fp.lev_edge[j] = cdt.is_constrained({f, opp}) ? level(f, opp) : -1;
      }
      bool any_switch = false, any_mid = false;
      for (int j = 0; j < 3; ++j) {
        VH v = f->vertex(j);
        const int prev = CDT::cw(j);
        fp.before[j] = fp.lev_edge[prev] >= 0 ? fp.lev_edge[prev] : default_level(v);
        fp.after[j] = fp.lev_edge[j] >= 0 ? fp.lev_edge[j] : default_level(v);
        any_switch = any_switch || fp.before[j] != fp.after[j];
        any_mid = any_mid || edge_needs_mid(f, CDT::cw(j));
      }
      const bool flat = fp.after[0] == fp.after[1] && fp.after[1] == fp.after[2];
      fp.centroid = any_switch || any_mid || flat;
    }
    // Interior points: centroids of the faces that need one, midpoints of the edges that do.
    std::vector<Vec2> pts;
    std::vector<int> face_point(c.faces.size(), -1);
    std::map<std::pair<const void*, int>, int> edge_point;  // (face, edge) -> index in pts
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      if (!plan[k].centroid) continue;
      FH f = c.faces[k];
      face_point[k] = static_cast<int>(pts.size());
      pts.push_back(interior_point(vpos(f->vertex(0)), vpos(f->vertex(1)), vpos(f->vertex(2))));
    }
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      FH f = c.faces[k];
      for (int i = 0; i < 3; ++i) {
        if (!edge_needs_mid(f, i) || edge_point.count({&*f, i})) continue;
        FH g = f->neighbor(i);
        const int j = g->index(f);
        const Vec2 a = vpos(f->vertex(CDT::ccw(i))), b = vpos(f->vertex(CDT::cw(i)));
        const int idx = static_cast<int>(pts.size());
        pts.push_back({a.x + (b.x - a.x) / 2, a.y + (b.y - a.y) / 2});
        edge_point[{&*f, i}] = idx;
        edge_point[{&*g, j}] = idx;
      }
    }
    // Heights strictly between the sections.
    std::vector<double> d0(pts.size(), 0), d1(pts.size(), 0);
    double max0 = 0, max1 = 0;
    nearest_distances(c.edges[0], pts, d0);
    nearest_distances(c.edges[1], pts, d1);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      if (has0) max0 = std::max(max0, d0[k]);
      if (has1) max1 = std::max(max1, d1[k]);
    }
    const double dz = L.z_hi - L.z_lo;
    const double dome = cap ? dz : 0.5 * dz;
    auto profile = [](double u) {
      u = std::clamp(u, 1e-9, 1.0);
      return std::sqrt(1 - (1 - u) * (1 - u));
    };
    std::vector<int> ids(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) {
      double z;
      if (has0 && has1) z = L.z_lo + dz * (d0[k] + d1[k] > 0 ? d0[k] / (d0[k] + d1[k]) : 0.5);
      else if (has0) z = L.z_lo + dome * profile(max0 > 0 ? d0[k] / max0 : 1);
      else z = L.z_hi - dome * profile(max1 > 0 ? d1[k] / max1 : 1);
      if (!std::isfinite(z)) z = 0.5 * (L.z_lo + L.z_hi);
      // Never on a section plane, whatever the rounding.
      const double lo_z = std::nextafter(L.z_lo, L.z_hi), hi_z = std::nextafter(L.z_hi, L.z_lo);
      ids[k] = out.free_vertex({pts[k].x, pts[k].y, std::clamp(z, lo_z, hi_z)});
    }
    const bool reverse = !lower_material;
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      FH f = c.faces[k];
      const FacePlan& fp = plan[k];
      if (!fp.centroid) {  // a face between the two sections, used as it is
        out.triangle(copy(f->vertex(0), fp.after[0]), copy(f->vertex(1), fp.after[1]),
                     copy(f->vertex(2), fp.after[2]), reverse);
        continue;
      }
      const int cen = ids[static_cast<std::size_t>(face_point[k])];
      for (int j = 0; j < 3; ++j) {
        VH v = f->vertex(j), w = f->vertex(CDT::ccw(j));
        const int opp = CDT::cw(j);
        const int wj = CDT::ccw(j);
        if (fp.lev_edge[j] >= 0) {
          const int lev = fp.lev_edge[j];
          out.triangle(copy(v, lev), copy(w, lev), cen, reverse);
        } else if (edge_point.count({&*f, opp})) {
          const int m = ids[static_cast<std::size_t>(edge_point.at({&*f, opp}))];
          out.triangle(copy(v, fp.after[j]), m, cen, reverse);
          out.triangle(m, copy(w, fp.before[wj]), cen, reverse);
        } else {
          out.triangle(copy(v, fp.after[j]), copy(w, fp.before[wj]), cen, reverse);
        }
      }
      // Where the two sub-triangles at a corner use different copies of the vertex, a vertical
      // triangle closes the gap.
      for (int j = 0; j < 3; ++j)
        if (fp.before[j] != fp.after[j])
          out.triangle(cen, copy(f->vertex(j), fp.before[j]), copy(f->vertex(j), fp.after[j]), reverse);
    }
  }
  // Vertical walls where both outlines coincide with material on one side only.
  for (auto e = cdt.finite_edges_begin(); e != cdt.finite_edges_end(); ++e) {
    FH f = e->first;
    const int i = e->second;
    if (!cdt.is_constrained(*e) || edge_flags(f, i) != 3u) continue;
    FH g = f->neighbor(i);
    const bool f_full = !cdt.is_infinite(f) && f->info().in_a && f->info().in_b;
    const bool g_full = !cdt.is_infinite(g) && g->info().in_a && g->info().in_b;
    const bool f_empty = cdt.is_infinite(f) || (!f->info().in_a && !f->info().in_b);
    const bool g_empty = cdt.is_infinite(g) || (!g->info().in_a && !g->info().in_b);
    FH mat;
    int mi;
    if (f_full && g_empty) { mat = f; mi = i; }
    else if (g_full && f_empty) { mat = g; mi = g->index(f); }
    else continue;
    VH s = mat->vertex(CDT::ccw(mi)), t = mat->vertex(CDT::cw(mi));  // material on the left
    const int s0 = copy(s, 0), t0 = copy(t, 0), s1 = copy(s, 1), t1 = copy(t, 1);
    out.triangle(s0, t0, t1, false);
    out.triangle(s0, t1, s1, false);
    ++walls;
  }
  return true;
}

}  // namespace

SectionOutlines clean_outlines(const Series& series, const std::string& name) {
  SectionOutlines result;
  const std::size_t n = series.sections.size();
  result.rings.resize(n);
  auto& rings = result.rings;

  for (std::size_t s = 0; s < n; ++s) {
    const Section& sec = series.sections[s];
    const std::string where = "section " + std::to_string(sec.index);
    for (const Contour& c : sec.contours) {
      if (!c.closed || c.name != name) continue;
      Ring r = without_repeats(c.points);
      if (r.size() < c.points.size())
        result.warnings.push_back(where + ": removed " + std::to_string(c.points.size() - r.size()) +
                                  " repeated point(s) of a contour (line " + std::to_string(c.source_line) + ")");
      if (zero_area(r)) {
        result.warnings.push_back(where + ": skipped a contour of zero area (line " +
                                  std::to_string(c.source_line) + ")");
        continue;
      }
      bool duplicate = false;
      for (const Ring& o : rings[s]) duplicate = duplicate || same_ring(o, r);
      if (duplicate) {
        result.warnings.push_back(where + ": skipped an exact duplicate contour (line " +
                                  std::to_string(c.source_line) + ")");
        continue;
      }
      std::vector<P2> pts;
      for (const Vec2& p : r) pts.push_back(p2(p));
      if (!CGAL::Polygon_2<K>(pts.begin(), pts.end()).is_simple()) {
        std::vector<Ring> loops;
        std::size_t crossings = 0;
        const bool split_ok = split_self_intersections(r, loops, crossings);
        if (split_ok && loops.empty()) {  // e.g. a trace that goes out and back: no area
          result.warnings.push_back(where + ": skipped a contour of zero area that retraces itself (line " +
                                    std::to_string(c.source_line) + ")");
          continue;
        }
        if (!split_ok) {
          result.failed = true;
          result.warnings.push_back(where + ": a contour (line " + std::to_string(c.source_line) +
                                    ") crosses itself and could not be split into simple loops; "
                                    "repair it and run again");
          result.failure = result.warnings.back();
          continue;
        }
        result.warnings.push_back(where + ": a contour (line " + std::to_string(c.source_line) +
                                  ") crosses itself (" + std::to_string(crossings) +
                                  " crossing(s)); repaired into " + std::to_string(loops.size()) +
                                  " simple loop(s)");
        for (Ring& l : loops) rings[s].push_back(std::move(l));
        continue;
      }
      rings[s].push_back(std::move(r));
    }
    // Contours of one object on one section that cross are merged: the traced region is their
    // union (as the 2-D curation of issue 4 does). Sharing a vertex is allowed (pixel outlines
    // touch at corners); the certificate then tells whether the surface stays manifold there.
    auto& rs = rings[s];
    std::vector<int> group(rs.size());
    for (std::size_t i = 0; i < rs.size(); ++i) group[i] = static_cast<int>(i);
    std::function<int(int)> root = [&](int g) { return group[static_cast<std::size_t>(g)] == g ? g : group[static_cast<std::size_t>(g)] = root(group[static_cast<std::size_t>(g)]); };
    bool any_cross = false;
    for (std::size_t i = 0; i < rs.size(); ++i)
      for (std::size_t j = i + 1; j < rs.size(); ++j) {
        if (rings_cross(rs[i], rs[j])) {
          group[static_cast<std::size_t>(root(static_cast<int>(i)))] = root(static_cast<int>(j));
          any_cross = true;
        }
      }
    if (any_cross) {
      std::map<int, std::vector<std::size_t>> groups;
      for (std::size_t i = 0; i < rs.size(); ++i) groups[root(static_cast<int>(i))].push_back(i);
      std::vector<Ring> merged;
      for (const auto& [g, members] : groups) {
        if (members.size() == 1) {
          merged.push_back(rs[members[0]]);
          continue;
        }
        std::vector<Ring> parts;
        for (std::size_t m : members) parts.push_back(rs[m]);
        std::vector<Ring> out_rings;
        if (!union_of_rings(parts, out_rings)) {
          result.failed = true;
          result.warnings.push_back(where + ": " + std::to_string(members.size()) +
                                    " contours of the object cross and could not be merged; "
                                    "merge them (curation) and run again");
          result.failure = result.warnings.back();
          break;
        }
        result.warnings.push_back(where + ": merged " + std::to_string(members.size()) +
                                  " crossing contours of the object into " +
                                  std::to_string(out_rings.size()) + " outline(s)");
        for (Ring& r : out_rings) merged.push_back(std::move(r));
      }
      rs = std::move(merged);
    }
  }
  return result;
}

TiledObject tile_object(const Series& series, const std::string& name, const TilerOptions& options,
                        Progress& progress) {
  return tile_object(series, name, clean_outlines(series, name), options, progress);
}

SectionOutlines settle_outlines(const Series& series, const SectionOutlines& cleaned, Progress& progress) {
  SectionOutlines result;
  const std::size_t n = series.sections.size();

  // 1. The section's contours of the object, cleaned and checked (clean_outlines).
  result.warnings = cleaned.warnings;
  result.failed = cleaned.failed;
  result.failure = cleaned.failure;
  result.rings = cleaned.rings;
  if (result.failed) return result;
  std::vector<std::vector<Ring>>& rings = result.rings;

  // Vertices within the snap tolerance of the section below's become equal to them.
  for (std::size_t s = 1; s < n; ++s) {
    double largest = 0;
    const std::size_t snapped = snap_to_section_below(rings[s - 1], rings[s], largest);
    if (snapped) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    ": %zu vertex/vertices moved by at most %.3g onto the coinciding vertex of the section below",
                    snapped, largest);
      result.warnings.push_back("section " + std::to_string(series.sections[s].index) + buf);
    }
  }

  // Rings that touch at a vertex are pulled apart by kPinchShift (1e-9 of the coordinate scale,
  // 1e-9 um for coordinates in microns), so that the vertex stays manifold.
  auto section_rings_cross = [](const std::vector<Ring>& rs) {
    for (std::size_t i = 0; i < rs.size(); ++i)
      for (std::size_t j = i + 1; j < rs.size(); ++j)
        if (rings_cross(rs[i], rs[j])) return true;
    return false;
  };
  for (std::size_t s = 0; s < n; ++s) {
    std::vector<Ring> before = rings[s];
    std::size_t moved = separate_touching_rings(rings[s], kPinchShift);
    const std::string where = "section " + std::to_string(series.sections[s].index) + ": ";
    if (moved && section_rings_cross(rings[s])) {  // no disjoint position found: keep them touching
      rings[s] = std::move(before);
      result.warnings.push_back(where + std::to_string(moved) +
                                " point(s) where contours touch could not be pulled apart; the surface "
                                "may be non-manifold there");
      moved = 0;
    }
    if (moved) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%zu point(s) where contours touch moved apart by %.3g of the coordinate scale",
                    moved, kPinchShift);
      result.warnings.push_back(where + buf);
    }
  }
  // The section vertices from here on that are not constructed (crossing points added below).
  std::vector<std::vector<Vec2>> originals(n);
  for (std::size_t s = 0; s < n; ++s) {
    for (const Ring& r : rings[s]) originals[s].insert(originals[s].end(), r.begin(), r.end());
    std::sort(originals[s].begin(), originals[s].end(), lex_less);
  }

  // 2. Insert the crossing points of the outlines of adjacent sections into both. A point added
  // to a section can create new crossings with its other neighbour (collinear edges stacked
  // over many sections, as on a cropped volume's boundary, carry one section's vertices through
  // the whole stack), so pairs are re-checked until none changes; sweeps alternate direction so
  // points travel both ways within two sweeps.
  {
    // checked[s]: the versions of sections s and s+1 that pair (s, s+1) was last checked at.
    std::vector<std::size_t> version(n, 1);
    std::vector<std::pair<std::size_t, std::size_t>> checked(n, {0, 0});
    auto check_pair = [&](std::size_t s) -> bool {
      const std::pair<std::size_t, std::size_t> seen{version[s], version[s + 1]};
      if (checked[s] == seen || rings[s].empty() || rings[s + 1].empty()) return false;
      Splits lo(rings[s].size()), hi(rings[s + 1].size());
      for (std::size_t r = 0; r < rings[s].size(); ++r) lo[r].resize(rings[s][r].size());
      for (std::size_t r = 0; r < rings[s + 1].size(); ++r) hi[r].resize(rings[s + 1][r].size());
      bool changed = false;
      if (find_splits(rings[s], rings[s + 1], lo, hi, /*snap_near=*/true)) {
        const std::vector<Ring> old_lo = rings[s], old_hi = rings[s + 1];
        apply_splits(rings[s], lo);
        apply_splits(rings[s + 1], hi);
        for (std::size_t t : {s, s + 1})
          for (Ring& r : rings[t]) drop_near_constructed(r, originals[t]);
        if (rings[s] != old_lo) { ++version[s]; changed = true; }
        if (rings[s + 1] != old_hi) { ++version[s + 1]; changed = true; }
      }
      // The versions seen before this check: if it changed either ring, the pair is checked
      // again (new points can meet the other ring's edges anew).
      checked[s] = seen;
      return changed;
    };
    bool converged = n < 2;
    const std::size_t max_sweeps = 2 * n + 32;
    for (std::size_t sweep = 0; sweep < max_sweeps && !converged; ++sweep) {
      progress.throw_if_cancelled();
      bool changed = false;
      for (std::size_t k = 0; k + 1 < n; ++k) changed = check_pair(sweep % 2 == 0 ? k : n - 2 - k) || changed;
      converged = !changed;
    }
    if (!converged) {
      result.failed = true;
      result.failure = "the crossing points of adjacent sections' outlines did not settle after " +
                       std::to_string(max_sweeps) + " sweeps (nearly parallel edges over many sections); "
                       "report this series";
      result.warnings.push_back(result.failure);
      return result;
    }
  }
  return result;
}

TiledObject tile_object(const Series& series, const std::string& name, const SectionOutlines& cleaned,
                        const TilerOptions& options, Progress& progress) {
  TiledObject result;
  result.name = name;
  const std::size_t n = series.sections.size();
  SectionOutlines settled = settle_outlines(series, cleaned, progress);
  result.warnings = std::move(settled.warnings);
  result.failed = settled.failed;
  result.failure = settled.failure;
  if (result.failed) return result;
  const std::vector<std::vector<Ring>>& rings = settled.rings;

  // 3. Slabs and caps.
  Builder out(result.mesh);
  auto z = [&](std::size_t s) { return series.sections[s].z; };
  progress.begin_stage("Tiling " + name);
  for (std::size_t s = 0; s < n; ++s) {
    progress.throw_if_cancelled();
    if (rings[s].empty()) continue;
    const double gap_up = s + 1 < n ? z(s + 1) - z(s) : series.sections[s].thickness;
    const double gap_down = s > 0 ? z(s) - z(s - 1) : series.sections[s].thickness;
    std::string why;
    if (s + 1 < n && !rings[s + 1].empty()) {
      SlabLevels L{static_cast<int>(s), static_cast<int>(s + 1), z(s), z(s + 1)};
      const bool tiled = tile_slab(rings[s], rings[s + 1], L, out, result.walls, why);
      out.flush();
      if (!tiled) {
        result.failed = true;
        result.warnings.push_back("sections " + std::to_string(series.sections[s].index) + "-" +
                                  std::to_string(series.sections[s + 1].index) + ": " + why);
        result.failure = result.warnings.back();
      }
      ++result.slabs;
    } else {
      SlabLevels L{static_cast<int>(s), -1, z(s), z(s) + options.cap_height * gap_up};
      tile_slab(rings[s], {}, L, out, result.walls, why);
      out.flush();
      ++result.caps;
    }
    if (s == 0 || rings[s - 1].empty()) {
      SlabLevels L{-1, static_cast<int>(s), z(s) - options.cap_height * gap_down, z(s)};
      tile_slab({}, rings[s], L, out, result.walls, why);
      out.flush();
      ++result.caps;
    }
    progress.advance(static_cast<double>(s + 1) / static_cast<double>(n));
  }
  if (result.failed) result.mesh = SurfaceMesh();
  return result;
}

}  // namespace um
