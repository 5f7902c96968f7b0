// 2-D curation: see curation.h for the construction and its guarantee.
//
// Polygon Booleans run in Clipper's integer coordinates (δ is 10^6 units), which are exact and
// fast; dilations are unions of convex polygonal stadiums made conservative by a margin of a few
// units, and vertices of the input are mapped back to their original doubles, so untouched
// stretches of a contour keep their points exactly. Distances are decided by CGAL (filtered
// doubles, exact arithmetic within 1e-9 of δ).
#include "algo/curation.h"

#include <CGAL/Box_intersection_d/Box_with_info_d.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/squared_distance_2.h>
#include <polyclipping/clipper.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>
#include <set>
#include <unordered_map>

#include "algo/predicates.h"
#include "algo/tiler.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {
namespace {

namespace cl = ClipperLib;
using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using Ring = std::vector<Vec2>;
using SegBox = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Distances between outlines

bool segments_meet(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const int o1 = orientation(a, b, c), o2 = orientation(a, b, d);
  const int o3 = orientation(c, d, a), o4 = orientation(c, d, b);
  auto on = [](Vec2 p, Vec2 q, Vec2 r) {  // r on segment pq, given collinear
    return std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) && std::min(p.y, q.y) <= r.y &&
           r.y <= std::max(p.y, q.y);
  };
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0) return true;
  return (o1 == 0 && on(a, b, c)) || (o2 == 0 && on(a, b, d)) || (o3 == 0 && on(c, d, a)) ||
         (o4 == 0 && on(c, d, b));
}

double segment_segment_d2(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (segments_meet(a, b, c, d)) return 0;
  return std::min({distance2_point_segment(a, c, d), distance2_point_segment(b, c, d), distance2_point_segment(c, a, b),
                   distance2_point_segment(d, a, b)});
}

// Whether the segments are closer than δ: doubles where the answer is clear, exact near δ.
bool closer_than(Vec2 a, Vec2 b, Vec2 c, Vec2 d, double delta, double& d2) {
  d2 = segment_segment_d2(a, b, c, d);
  const double lim = delta * delta;
  if (d2 < lim * (1 - 1e-9)) return true;
  if (d2 > lim * (1 + 1e-9)) return false;
  const EK::Segment_2 s(EK::Point_2(a.x, a.y), EK::Point_2(b.x, b.y));
  const EK::Segment_2 t(EK::Point_2(c.x, c.y), EK::Point_2(d.x, d.y));
  const EK::FT dd(delta);
  return CGAL::squared_distance(s, t) < dd * dd;
}

struct ObjectOnSection {
  int object = 0;           // index into the sorted object names
  std::vector<Ring> rings;  // closed, even-odd
  Box2 box;
};

struct PairInfo {
  double d2 = kInf;
  std::vector<Box2> rects;  // boxes of the segment pairs closer than δ (and of nested objects)
};
using PairMap = std::map<std::pair<std::size_t, std::size_t>, PairInfo>;  // indices into objs

bool inside_region(Vec2 p, const std::vector<Ring>& rings) {
  bool inside = false;
  for (const Ring& r : rings)
    if (point_in_ring(p, r)) inside = !inside;
  return inside;
}

// The pairs of objects of one section whose outlines come closer than δ, or one of which lies
// inside the other without its outline coming close.
PairMap close_pairs(const std::vector<ObjectOnSection>& objs, double delta) {
  struct Seg {
    std::size_t obj;
    Vec2 a, b;
  };
  std::vector<Seg> segs;
  std::vector<SegBox> boxes;
  const double h = delta / 2;
  for (std::size_t k = 0; k < objs.size(); ++k)
    for (const Ring& r : objs[k].rings)
      for (std::size_t i = 0; i < r.size(); ++i) {
        const Vec2 a = r[i], b = r[(i + 1) % r.size()];
        double lo[2] = {std::min(a.x, b.x) - h, std::min(a.y, b.y) - h};
        double hi[2] = {std::max(a.x, b.x) + h, std::max(a.y, b.y) + h};
        boxes.emplace_back(lo, hi, segs.size());
        segs.push_back({k, a, b});
      }
  PairMap pairs;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const SegBox& x, const SegBox& y) {
    const Seg& s = segs[x.info()];
    const Seg& t = segs[y.info()];
    if (s.obj == t.obj) return;
    double d2 = 0;
    if (!closer_than(s.a, s.b, t.a, t.b, delta, d2)) return;
    PairInfo& p = pairs[{std::min(s.obj, t.obj), std::max(s.obj, t.obj)}];
    p.d2 = std::min(p.d2, d2);
    Box2 r;
    r.extend(s.a); r.extend(s.b); r.extend(t.a); r.extend(t.b);
    p.rects.push_back(r);
  });
  // Nesting with no outline close: one vertex of each ring decides (the outlines do not meet).
  // Every ring counts: an object of many small pieces (microtubule dots) may have some inside
  // another object and some outside.
  auto ring_box = [](const Ring& r) {
    Box2 b;
    for (const Vec2& v : r) b.extend(v);
    return b;
  };
  for (std::size_t i = 0; i < objs.size(); ++i)
    for (std::size_t j = i + 1; j < objs.size(); ++j) {
      if (!objs[i].box.overlaps(objs[j].box) || pairs.count({i, j})) continue;
      std::vector<Box2> inner;
      for (const auto& [x, y] : {std::pair<std::size_t, std::size_t>{i, j}, {j, i}})
        for (const Ring& r : objs[x].rings)
          if (ring_box(r).overlaps(objs[y].box) && inside_region(r.front(), objs[y].rings)) inner.push_back(ring_box(r));
      if (inner.empty()) continue;
      PairInfo& p = pairs[{i, j}];
      p.d2 = 0;
      p.rects = std::move(inner);
    }
  return pairs;
}

// ---------------------------------------------------------------------------------------------
// Clipper helpers (integer coordinates)

struct PointHash {
  std::size_t operator()(const std::pair<cl::cInt, cl::cInt>& p) const {
    return std::hash<long long>()(p.first * 1000003LL) ^ std::hash<long long>()(p.second);
  }
};

struct Frame {
  double scale = 1;
  Vec2 origin;  // coordinates are taken relative to it, so that they stay within Clipper's
                // 62-bit fast range (beyond 2^30 it multiplies in 128 bits)
  std::unordered_map<std::pair<cl::cInt, cl::cInt>, Vec2, PointHash> originals;

  // The origin rounded to the grid of units: every frame of a series shares one grid, so a point
  // made on two sections (a trim of the same pixel corner) gets the same doubles on both, not
  // two a unit in the last place apart, which the tiler cannot place a vertex between.
  cl::IntPoint grid_origin() const {
    return cl::IntPoint(static_cast<cl::cInt>(std::llround(origin.x * scale)),
                        static_cast<cl::cInt>(std::llround(origin.y * scale)));
  }
  cl::IntPoint to_int(Vec2 p) const {
    const cl::IntPoint o = grid_origin();
    return cl::IntPoint(static_cast<cl::cInt>(std::llround(p.x * scale)) - o.X,
                        static_cast<cl::cInt>(std::llround(p.y * scale)) - o.Y);
  }
  cl::IntPoint remember(Vec2 p) {
    const cl::IntPoint q = to_int(p);
    originals.emplace(std::make_pair(q.X, q.Y), p);
    return q;
  }
  Vec2 to_world(const cl::IntPoint& q) const {
    const auto it = originals.find({q.X, q.Y});
    if (it != originals.end()) return it->second;
    const cl::IntPoint o = grid_origin();
    return {static_cast<double>(q.X + o.X) / scale, static_cast<double>(q.Y + o.Y) / scale};
  }
};

cl::Paths boolean(cl::ClipType type, const cl::Paths& a, const cl::Paths& b) {
  if (a.empty() && (type == cl::ctIntersection || type == cl::ctDifference)) return {};
  if (b.empty() && type == cl::ctIntersection) return {};
  if (b.empty() && type == cl::ctDifference) return a;
  cl::Clipper c;
  c.PreserveCollinear(true);
  c.AddPaths(a, cl::ptSubject, true);
  c.AddPaths(b, cl::ptClip, true);
  cl::Paths out;
  c.Execute(type, out, cl::pftNonZero, cl::pftNonZero);
  return out;
}

cl::Paths unite(const std::vector<const cl::Paths*>& parts) {
  cl::Clipper c;
  c.PreserveCollinear(true);
  bool any = false;
  for (const cl::Paths* p : parts)
    if (!p->empty()) { c.AddPaths(*p, cl::ptSubject, true); any = true; }
  cl::Paths out;
  if (any) c.Execute(cl::ctUnion, out, cl::pftNonZero, cl::pftNonZero);
  return out;
}

// The region of even-odd rings as non-overlapping paths (outer positive, holes negative).
cl::Paths region_of(const std::vector<Ring>& rings, Frame& frame) {
  cl::Paths in;
  for (const Ring& r : rings) {
    cl::Path p;
    for (const Vec2& v : r) p.push_back(frame.remember(v));
    in.push_back(std::move(p));
  }
  cl::Clipper c;
  c.PreserveCollinear(true);
  c.AddPaths(in, cl::ptSubject, true);
  cl::Paths out;
  c.Execute(cl::ctUnion, out, cl::pftEvenOdd, cl::pftEvenOdd);
  return out;
}

struct IBox {
  cl::cInt x0 = std::numeric_limits<cl::cInt>::max(), y0 = x0;
  cl::cInt x1 = std::numeric_limits<cl::cInt>::min(), y1 = x1;
  bool empty() const { return x0 > x1; }
  bool overlaps(const IBox& b) const {
    return !empty() && !b.empty() && x0 <= b.x1 && b.x0 <= x1 && y0 <= b.y1 && b.y0 <= y1;
  }
};
IBox bounds(const cl::Paths& p) {
  IBox b;
  for (const cl::Path& q : p)
    for (const cl::IntPoint& v : q) {
      b.x0 = std::min(b.x0, v.X); b.y0 = std::min(b.y0, v.Y);
      b.x1 = std::max(b.x1, v.X); b.y1 = std::max(b.y1, v.Y);
    }
  return b;
}

// Douglas-Peucker on a closed path: the kept vertices, every dropped one within `tolerance`
// (units) of the kept polyline.
void simplify_chain(const cl::Path& p, std::size_t i, std::size_t j, double tolerance, std::vector<bool>& keep) {
  // vertices strictly between i and j (indices modulo p.size(), j may be i + size)
  const std::size_t n = p.size();
  const cl::IntPoint& a = p[i % n];
  const cl::IntPoint& b = p[j % n];
  double worst = -1;
  std::size_t at = i;
  for (std::size_t k = i + 1; k < j; ++k) {
    const cl::IntPoint& c = p[k % n];
    const double d2 = distance2_point_segment(Vec2{double(c.X), double(c.Y)}, Vec2{double(a.X), double(a.Y)},
                                       Vec2{double(b.X), double(b.Y)});
    if (d2 > worst) { worst = d2; at = k; }
  }
  if (worst < 0 || worst <= tolerance * tolerance) return;
  keep[at % n] = true;
  simplify_chain(p, i, at, tolerance, keep);
  simplify_chain(p, at, j, tolerance, keep);
}

cl::Path simplified(const cl::Path& p, double tolerance) {
  const std::size_t n = p.size();
  if (n < 4 || tolerance <= 0) return p;
  std::vector<bool> keep(n, false);
  // Split at vertex 0 and the vertex farthest from it.
  std::size_t far = 0;
  double best = -1;
  for (std::size_t k = 1; k < n; ++k) {
    const double dx = double(p[k].X - p[0].X), dy = double(p[k].Y - p[0].Y);
    if (dx * dx + dy * dy > best) { best = dx * dx + dy * dy; far = k; }
  }
  keep[0] = keep[far] = true;
  simplify_chain(p, 0, far, tolerance, keep);
  simplify_chain(p, far, n, tolerance, keep);
  cl::Path out;
  for (std::size_t k = 0; k < n; ++k)
    if (keep[k]) out.push_back(p[k]);
  return out;
}

// The region X dilated by r (units): X together with the stadium of every boundary edge, each
// stadium the Minkowski sum of the edge with a regular polygon of `sides` sides that
// circumscribes the disc of radius r (superset = true: the result contains X ⊕ r) or is
// inscribed in it (superset = false: the result lies inside X ⊕ r). Boundaries are first
// simplified within `simplify` units, which the radius absorbs. only_near: the result needs to
// be right only within these boxes (edges whose stadium cannot reach them are left out). Built from convex pieces and one union, so holes of X can never cancel
// coverage. (Clipper's own offsetting is not used: on real traces it left false holes in the
// dilation of regions with many small holes, even one component at a time, which let two
// objects end 0.6 % closer than δ on excel section 69.)
cl::Paths dilate(const cl::Paths& X, double r, bool superset, double simplify,
                 const std::vector<IBox>* only_near = nullptr, int kSides = 12) {
  if (X.empty() || r <= 0) return X;
  constexpr double pi = 3.14159265358979323846;
  double radius = superset ? (r + simplify) / std::cos(pi / kSides) + 2 : r - simplify - 2;
  if (radius <= 0) { radius = superset ? r / std::cos(pi / kSides) + 2 : 0; simplify = 0; }
  if (radius <= 0) return X;
  const std::vector<Vec2> unit_polygon = [&] {
    std::vector<Vec2> v;
    for (int k = 0; k < kSides; ++k) v.push_back({std::cos(2 * pi * k / kSides), std::sin(2 * pi * k / kSides)});
    return v;
  }();
  cl::Clipper c;
  c.AddPaths(X, cl::ptSubject, true);
  std::vector<std::pair<double, double>> pts;
  pts.reserve(2 * kSides);
  cl::Path hull;
  for (const cl::Path& path : X) {
    const cl::Path q = simplified(path, simplify);
    const std::size_t n = q.size();
    for (std::size_t i = 0; i < n; ++i) {
      const cl::IntPoint& a = q[i];
      const cl::IntPoint& b = q[(i + 1) % n];
      if (only_near) {
        IBox e;
        const auto pad = static_cast<cl::cInt>(radius) + 2;
        e.x0 = std::min(a.X, b.X) - pad; e.x1 = std::max(a.X, b.X) + pad;
        e.y0 = std::min(a.Y, b.Y) - pad; e.y1 = std::max(a.Y, b.Y) + pad;
        bool near = false;
        for (const IBox& w : *only_near) near = near || w.overlaps(e);
        if (!near) continue;
      }
      pts.clear();
      for (const Vec2& u : unit_polygon) {
        pts.emplace_back(double(a.X) + radius * u.x, double(a.Y) + radius * u.y);
        pts.emplace_back(double(b.X) + radius * u.x, double(b.Y) + radius * u.y);
      }
      // Convex hull (monotone chain), counter-clockwise.
      std::sort(pts.begin(), pts.end());
      std::vector<std::pair<double, double>> h(2 * pts.size());
      std::size_t k = 0;
      auto cross = [](const std::pair<double, double>& o, const std::pair<double, double>& p1,
                      const std::pair<double, double>& p2) {
        return (p1.first - o.first) * (p2.second - o.second) - (p1.second - o.second) * (p2.first - o.first);
      };
      for (std::size_t t = 0; t < pts.size(); ++t) {
        while (k >= 2 && cross(h[k - 2], h[k - 1], pts[t]) <= 0) --k;
        h[k++] = pts[t];
      }
      for (std::size_t t = pts.size() - 1, lo = k + 1; t-- > 0;) {
        while (k >= lo && cross(h[k - 2], h[k - 1], pts[t]) <= 0) --k;
        h[k++] = pts[t];
      }
      hull.clear();
      for (std::size_t t = 0; t + 1 < k; ++t)
        hull.emplace_back(static_cast<cl::cInt>(std::llround(h[t].first)), static_cast<cl::cInt>(std::llround(h[t].second)));
      c.AddPath(hull, cl::ptSubject, true);
    }
  }
  cl::Paths out;
  c.Execute(cl::ctUnion, out, cl::pftNonZero, cl::pftNonZero);
  return out;
}

double area(const cl::Paths& p) {
  double a = 0;
  for (const cl::Path& q : p) a += cl::Area(q);
  return a;
}


cl::Path rectangle(cl::cInt x0, cl::cInt y0, cl::cInt x1, cl::cInt y1) {
  return {cl::IntPoint(x0, y0), cl::IntPoint(x1, y0), cl::IntPoint(x1, y1), cl::IntPoint(x0, y1)};
}

// ---------------------------------------------------------------------------------------------
// One section

struct SectionOutcome {
  // Replacement rings (outer counter-clockwise, holes clockwise) for changed objects.
  std::map<int, std::vector<Ring>> replaced;
  std::vector<CurationChange> changes;
  std::vector<std::string> warnings;
  std::size_t close_pairs = 0, overlapping_pairs = 0, nested_pairs = 0, clusters = 0;
  double area_removed = 0;
};

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& n : v) s += (s.empty() ? "" : ", ") + n;
  return s;
}

double ring_area(const std::vector<Ring>& rings) {
  // even-odd area of non-crossing rings: by nesting parity
  double a = 0;
  for (std::size_t i = 0; i < rings.size(); ++i) {
    int depth = 0;
    for (std::size_t j = 0; j < rings.size(); ++j)
      if (j != i && point_in_ring(rings[i].front(), rings[j])) ++depth;
    a += (depth % 2 == 0 ? 1 : -1) * std::abs(signed_area(rings[i]));
  }
  return a;
}

// Rings of a Clipper result, pieces smaller than min_area dropped (counted in `dropped`).
std::vector<Ring> rings_of(const cl::PolyTree& tree, const Frame& frame, double min_area_units,
                           std::size_t& dropped) {
  std::vector<Ring> out;
  for (cl::PolyNode* n = tree.GetFirst(); n; n = n->GetNext()) {
    if (n->IsHole()) continue;
    double a = cl::Area(n->Contour);
    for (const cl::PolyNode* h : n->Childs) a += cl::Area(h->Contour);
    if (std::abs(a) < min_area_units) { ++dropped; continue; }
    auto add = [&](const cl::Path& p, bool hole) {
      Ring r;
      for (const cl::IntPoint& q : p) r.push_back(frame.to_world(q));
      const bool ccw = signed_area(r) > 0;
      if (ccw == hole) std::reverse(r.begin(), r.end());
      out.push_back(std::move(r));
    };
    add(n->Contour, false);
    for (const cl::PolyNode* h : n->Childs) add(h->Contour, true);
  }
  return out;
}

// Exact orientation of integer points (128-bit products: Clipper's coordinates reach 2^62).
int orient(const cl::IntPoint& a, const cl::IntPoint& b, const cl::IntPoint& c) {
  const __int128 d = static_cast<__int128>(b.X - a.X) * (c.Y - a.Y) - static_cast<__int128>(b.Y - a.Y) * (c.X - a.X);
  return d > 0 ? 1 : (d < 0 ? -1 : 0);
}
bool on_segment(const cl::IntPoint& a, const cl::IntPoint& b, const cl::IntPoint& p) {  // p collinear with ab
  return std::min(a.X, b.X) <= p.X && p.X <= std::max(a.X, b.X) && std::min(a.Y, b.Y) <= p.Y && p.Y <= std::max(a.Y, b.Y);
}
bool segments_touch(const cl::IntPoint& a, const cl::IntPoint& b, const cl::IntPoint& c, const cl::IntPoint& d) {
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}
bool inside_path(const cl::IntPoint& p, const cl::Path& ring) {  // p not on the ring (rings do not meet)
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const cl::IntPoint& a = ring[j];
    const cl::IntPoint& b = ring[i];
    if ((a.Y > p.Y) != (b.Y > p.Y) && (orient(a, b, p) > 0) == (b.Y > a.Y)) in = !in;
  }
  return in;
}

// Whether the rings are simple, pairwise disjoint, and none of them crosses into or out of
// another compared with `before` (the same rings unsimplified): each ring's first vertex lies
// inside the same rings before and after. Exact, in integer coordinates.
bool valid_simplification(const std::vector<cl::Path>& before, const std::vector<cl::Path>& after) {
  using IBoxD = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;
  std::vector<std::pair<std::size_t, std::size_t>> edge;  // (ring, first vertex)
  std::vector<IBoxD> boxes;
  for (std::size_t r = 0; r < after.size(); ++r) {
    if (after[r].size() < 3) return false;
    for (std::size_t i = 0; i < after[r].size(); ++i) {
      const cl::IntPoint& a = after[r][i];
      const cl::IntPoint& b = after[r][(i + 1) % after[r].size()];
      double lo[2] = {double(std::min(a.X, b.X)), double(std::min(a.Y, b.Y))};
      double hi[2] = {double(std::max(a.X, b.X)), double(std::max(a.Y, b.Y))};
      boxes.emplace_back(lo, hi, edge.size());
      edge.push_back({r, i});
    }
  }
  bool ok = true;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const IBoxD& x, const IBoxD& y) {
    if (!ok) return;
    const auto [r, i] = edge[x.info()];
    const auto [q, j] = edge[y.info()];
    const cl::Path& P = after[r];
    const cl::Path& Q = after[q];
    const std::size_t n = P.size();
    const cl::IntPoint &a = P[i], &b = P[(i + 1) % n], &c = Q[j], &d = Q[(j + 1) % Q.size()];
    if (r == q && (j == (i + 1) % n || i == (j + 1) % n)) {
      // Neighbours share one vertex; they may not fold back over each other.
      const bool ij = j == (i + 1) % n;
      const cl::IntPoint &s = ij ? a : c, &m = ij ? b : a, &e = ij ? d : b;  // s -> m -> e
      if (orient(s, m, e) == 0 && static_cast<__int128>(e.X - m.X) * (s.X - m.X) + static_cast<__int128>(e.Y - m.Y) * (s.Y - m.Y) > 0) ok = false;
      return;
    }
    if (segments_touch(a, b, c, d)) ok = false;
  });
  if (!ok) return false;
  for (std::size_t r = 0; r < after.size(); ++r)
    for (std::size_t q = 0; q < after.size(); ++q)
      if (r != q && inside_path(after[q][0], before[r]) != inside_path(after[q][0], after[r])) return false;
  return true;
}

// Douglas-Peucker within `tolerance` units on the runs of vertices that are not the input's
// (curation made them; input vertices stay); the object's rings are left as they were unless
// the simplified ones pass valid_simplification.
void simplify_new_vertices(cl::PolyTree& tree, const Frame& frame, double tolerance) {
  if (tolerance <= 0) return;
  std::vector<cl::PolyNode*> nodes;
  for (cl::PolyNode* n = tree.GetFirst(); n; n = n->GetNext()) nodes.push_back(n);
  std::vector<cl::Path> before, after;
  bool changed = false;
  for (cl::PolyNode* node : nodes) {
    const cl::Path& p = node->Contour;
    before.push_back(p);
    const std::size_t n = p.size();
    std::vector<bool> keep(n, false);
    std::vector<std::size_t> fixed;
    for (std::size_t k = 0; k < n; ++k)
      if (frame.originals.count({p[k].X, p[k].Y})) { keep[k] = true; fixed.push_back(k); }
    if (fixed.empty()) {
      const cl::Path q = simplified(p, tolerance);
      changed = changed || q.size() != n;
      after.push_back(q);
      continue;
    }
    for (std::size_t f = 0; f < fixed.size(); ++f) {
      const std::size_t i = fixed[f], j = f + 1 < fixed.size() ? fixed[f + 1] : fixed[0] + n;
      if (j > i + 1) simplify_chain(p, i, j, tolerance, keep);
    }
    cl::Path q;
    for (std::size_t k = 0; k < n; ++k)
      if (keep[k]) q.push_back(p[k]);
    changed = changed || q.size() != n;
    after.push_back(std::move(q));
  }
  if (!changed || !valid_simplification(before, after)) return;
  for (std::size_t k = 0; k < nodes.size(); ++k) nodes[k]->Contour = std::move(after[k]);
}

// The strictly simple rings of `subject` minus `cut` (of `subject` alone when `cut` is empty),
// pieces smaller than min_area dropped (counted in `dropped`); the vertices curation made are
// simplified within `simplify` units (see simplify_new_vertices).
std::vector<Ring> simple_rings(const cl::Paths& subject, const cl::Paths& cut, const Frame& frame,
                               double min_area_units, std::size_t& dropped, double simplify = 0) {
  cl::Clipper c;
  c.PreserveCollinear(true);
  c.StrictlySimple(true);
  c.AddPaths(subject, cl::ptSubject, true);
  if (!cut.empty()) c.AddPaths(cut, cl::ptClip, true);
  cl::PolyTree tree;
  c.Execute(cut.empty() ? cl::ctUnion : cl::ctDifference, tree, cl::pftNonZero, cl::pftNonZero);
  if (!cut.empty()) simplify_new_vertices(tree, frame, simplify);
  return rings_of(tree, frame, min_area_units, dropped);
}

bool same_rings(const std::vector<Ring>& cleaned, const std::vector<const Contour*>& originals) {
  if (cleaned.size() != originals.size()) return false;
  std::vector<bool> used(originals.size(), false);
  for (const Ring& r : cleaned) {
    bool found = false;
    for (std::size_t i = 0; i < originals.size() && !found; ++i)
      if (!used[i] && originals[i]->points == r) used[i] = found = true;
    if (!found) return false;
  }
  return true;
}

SectionOutcome curate_section(const Section& section, const std::vector<std::string>& names,
                              const std::vector<ObjectOnSection>& cleaned_objs,
                              const std::vector<std::vector<const Contour*>>& originals,
                              const CurationOptions& options) {
  SectionOutcome out;
  const double delta = options.delta;
  const std::string where = "section " + std::to_string(section.index);
  // About 10^6 units to δ, a power of two of them to a series unit: coordinates that are
  // binary fractions (pixel corners, whole microns) sit on the grid exactly, and so do trims
  // that go halfway between them; a grid that divides the unit unevenly placed a trim point a
  // fraction of a unit beside a pixel corner of the next section (gala label_70).
  Frame section_frame;
  section_frame.scale = std::exp2(std::round(std::log2(1e6 / delta)));
  const double dunits = delta * section_frame.scale;  // δ in integer units
  const double arc = dunits / 256;        // boundary simplification before dilating, units (δ/256)
  const double margin = 4;                // units beyond rounding and arcs
  // The trims reach τ further so that the new vertices may then be simplified within τ.
  const double simplify = std::clamp(options.simplify, 0.0, 0.25) * dunits;
  const double min_piece = (options.min_piece_area >= 0 ? options.min_piece_area : delta * delta) *
                           section_frame.scale * section_frame.scale;
  auto name_of = [&](std::size_t i) { return names[static_cast<std::size_t>(cleaned_objs[i].object)]; };

  std::vector<ObjectOnSection> objs = cleaned_objs;
  PairMap pairs = close_pairs(objs, delta);
  out.close_pairs = pairs.size();
  std::vector<double> orig_area(objs.size()), orig_gap2(objs.size(), kInf);
  std::vector<std::set<std::string>> orig_neighbours(objs.size());
  for (std::size_t i = 0; i < objs.size(); ++i) orig_area[i] = ring_area(objs[i].rings);
  for (const auto& [pq, info] : pairs) {
    orig_gap2[pq.first] = std::min(orig_gap2[pq.first], info.d2);
    orig_gap2[pq.second] = std::min(orig_gap2[pq.second], info.d2);
    orig_neighbours[pq.first].insert(name_of(pq.second));
    orig_neighbours[pq.second].insert(name_of(pq.first));
  }

  // Nesting first: where two objects overlap by more than nested_fraction of the smaller one's
  // area, the smaller keeps its trace and the larger loses all within δ of it (a hole). Those
  // pairs are then δ apart and leave the symmetric split below.
  std::vector<std::vector<std::string>> holes_for(objs.size()), inside_of(objs.size());
  {
    // container -> (nested object, its nested piece); decided piece by piece (an object traced as
    // many separate pieces may have some inside another object and some outside)
    // One frame for the whole pass, so that pieces can go from pair to container as they are.
    Frame frame = section_frame;
    {
      Box2 b;
      for (const ObjectOnSection& o : objs) b.extend(o.box);
      if (!b.empty()) frame.origin = Vec2{0.5 * (b.lo.x + b.hi.x), 0.5 * (b.lo.y + b.hi.y)};
    }
    struct NestedPiece {
      std::size_t object;
      cl::Paths piece;
    };
    std::map<std::size_t, std::vector<NestedPiece>> nested_in_container;
    auto pieces_of = [](const cl::Paths& region) {
      cl::Clipper c;
      c.AddPaths(region, cl::ptSubject, true);
      cl::PolyTree tree;
      c.Execute(cl::ctUnion, tree, cl::pftNonZero, cl::pftNonZero);
      std::vector<cl::Paths> out;
      for (cl::PolyNode* n = tree.GetFirst(); n; n = n->GetNext()) {
        if (n->IsHole()) continue;
        cl::Paths piece{n->Contour};
        for (const cl::PolyNode* h : n->Childs) piece.push_back(h->Contour);
        out.push_back(std::move(piece));
      }
      return out;
    };
    for (const auto& [pq, info] : pairs) {
      const std::size_t a = pq.first, b = pq.second;
      if (!objs[a].box.overlaps(objs[b].box)) continue;
      const cl::Paths Ra = region_of(objs[a].rings, frame), Rb = region_of(objs[b].rings, frame);
      const double A = area(boolean(cl::ctIntersection, Ra, Rb));
      if (A <= 0) continue;
      ++out.overlapping_pairs;
      const double aa = area(Ra), ab = area(Rb);
      // Each piece of one object mostly inside the other, and smaller than it, is nested (on equal
      // areas, a duplicate trace, the name that sorts first keeps it).
      for (const auto& [x, y, ax, ay] : {std::tuple<std::size_t, std::size_t, const cl::Paths*, const cl::Paths*>{a, b, &Ra, &Rb},
                                         {b, a, &Rb, &Ra}}) {
        const double total_x = x == a ? aa : ab, total_y = x == a ? ab : aa;
        for (cl::Paths& piece : pieces_of(*ax)) {
          const double ap = area(piece);
          if (ap <= 0) continue;
          const bool smaller = ap < total_y || (ap == total_y && total_x == total_y && objs[x].object < objs[y].object);
          if (!smaller) continue;
          if (area(boolean(cl::ctIntersection, piece, *ay)) > options.nested_fraction * ap)
            nested_in_container[y].push_back({x, std::move(piece)});
        }
      }
    }
    for (auto& [big, smalls] : nested_in_container) {
      const cl::Paths Rb = region_of(objs[big].rings, frame);
      std::vector<cl::Paths> holes;
      std::vector<const cl::Paths*> hp;
      for (const NestedPiece& np : smalls) holes.push_back(dilate(np.piece, dunits + simplify + margin + 2, true, arc, nullptr, 32));
      for (const cl::Paths& h : holes) hp.push_back(&h);
      std::size_t dropped = 0;
      objs[big].rings = simple_rings(Rb, unite(hp), frame, min_piece, dropped, simplify);
      if (dropped)
        out.warnings.push_back(where + ": '" + name_of(big) + "' lost " + std::to_string(dropped) +
                               " piece(s) smaller than the minimum piece area around the objects nested in it");
      objs[big].box = Box2();
      for (const Ring& r : objs[big].rings)
        for (const Vec2& v : r) objs[big].box.extend(v);
      std::set<std::size_t> nested_objects;
      for (const NestedPiece& np : smalls) nested_objects.insert(np.object);
      for (std::size_t sm : nested_objects) {
        ++out.nested_pairs;
        holes_for[big].push_back(name_of(sm));
        inside_of[sm].push_back(name_of(big));
        out.warnings.push_back(where + ": '" + name_of(sm) + "' lies inside '" + name_of(big) +
                               "' (criterion 5, or a duplicate trace): it keeps its trace, '" + name_of(big) +
                               "' gets a hole at least δ around it");
      }
      if (objs[big].rings.empty())
        out.warnings.push_back(where + ": '" + name_of(big) + "' lies entirely within δ of the objects nested in it and was removed from this section");
    }
    if (!nested_in_container.empty()) {
      // Objects emptied by their holes leave the rest of the work.
      pairs.clear();
      std::vector<std::size_t> keep;
      std::vector<ObjectOnSection> nonempty;
      for (std::size_t i = 0; i < objs.size(); ++i)
        if (!objs[i].rings.empty()) { keep.push_back(i); nonempty.push_back(objs[i]); }
      for (auto& [pq, info] : close_pairs(nonempty, delta)) pairs[{keep[pq.first], keep[pq.second]}] = std::move(info);
    }
  }
  std::vector<bool> holed(objs.size(), false);
  for (std::size_t i = 0; i < objs.size(); ++i) holed[i] = !holes_for[i].empty();

  // Clusters: connected components of the close pairs.
  std::vector<std::size_t> parent(objs.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<std::size_t(std::size_t)> root = [&](std::size_t i) {
    return parent[i] == i ? i : parent[i] = root(parent[i]);
  };
  for (const auto& [pq, info] : pairs) parent[root(pq.first)] = root(pq.second);
  std::map<std::size_t, std::vector<std::size_t>> clusters;
  for (const auto& [pq, info] : pairs) {
    clusters[root(pq.first)];
  }
  for (std::size_t i = 0; i < objs.size(); ++i)
    if (clusters.count(root(i))) clusters[root(i)].push_back(i);
  out.clusters = clusters.size();

  // Objects whose cleaning changed them (merged or repaired contours) are rewritten even when no
  // other object comes close.
  std::vector<bool> in_cluster(objs.size(), false);
  for (const auto& [r, members] : clusters)
    for (std::size_t m : members) in_cluster[m] = true;


  // The change record and replacement rings of object i.
  auto record = [&](std::size_t i, std::vector<Ring> rings, bool trimmed, std::size_t dropped) {
    CurationChange ch;
    ch.section = section.index;
    ch.object = name_of(i);
    for (const Contour* c0 : originals[i]) ch.lines.push_back(c0->source_line);
    ch.contours_before = originals[i].size();
    ch.contours_after = rings.size();
    ch.area_before = orig_area[i];
    ch.area_after = ring_area(rings);
    ch.min_gap_before = std::sqrt(orig_gap2[i]);
    ch.neighbours.assign(orig_neighbours[i].begin(), orig_neighbours[i].end());
    std::vector<std::string> what;
    if (trimmed) what.push_back("trimmed");
    if (!same_rings(cleaned_objs[i].rings, originals[i])) what.push_back("contours merged or repaired");
    if (!inside_of[i].empty()) what.push_back("inside " + join_names(inside_of[i]) + ": kept");
    if (!holes_for[i].empty()) what.push_back("hole made for " + join_names(holes_for[i]));
    if (rings.empty()) what.push_back("removed from the section");
    else if (rings.size() > ch.contours_before && trimmed) what.push_back("now " + std::to_string(rings.size()) + " contours");
    if (dropped) {
      what.push_back(std::to_string(dropped) + " small piece(s) dropped");
      out.warnings.push_back(where + ": '" + ch.object + "' lost " + std::to_string(dropped) +
                             " piece(s) smaller than the minimum piece area to curation");
    }
    if (rings.empty() && trimmed)
      out.warnings.push_back(where + ": '" + ch.object + "' lies entirely within δ/2 of " +
                             join_names(ch.neighbours) + " and was removed from this section");
    for (const std::string& w : what) ch.what += (ch.what.empty() ? "" : "; ") + w;
    out.area_removed += std::max(0.0, ch.area_before - ch.area_after);
    out.changes.push_back(std::move(ch));
    out.replaced[objs[i].object] = std::move(rings);
  };

  for (std::size_t i = 0; i < objs.size(); ++i) {
    if (in_cluster[i] || holed[i]) continue;
    if (same_rings(objs[i].rings, originals[i])) continue;
    // Rewritten as cleaned: normalised through Clipper so holes are clockwise.
    Frame f = section_frame;
    f.origin = objs[i].box.lo;
    std::size_t dropped = 0;
    record(i, simple_rings(region_of(objs[i].rings, f), {}, f, 0, dropped), false, 0);
  }

  for (const auto& [r0, members] : clusters) {
    const std::size_t M = members.size();
    Frame frame = section_frame;
    {
      Box2 b;
      for (std::size_t m : members) b.extend(objs[m].box);
      frame.origin = Vec2{0.5 * (b.lo.x + b.hi.x), 0.5 * (b.lo.y + b.hi.y)};
    }
    std::vector<cl::Paths> R(M);
    for (std::size_t m = 0; m < M; ++m) R[m] = region_of(objs[members[m]].rings, frame);
    std::map<std::size_t, std::size_t> local;  // objs index -> member index
    for (std::size_t m = 0; m < M; ++m) local[members[m]] = m;
    std::vector<std::vector<std::size_t>> neighbours(M);
    std::vector<std::vector<bool>> overlap(M, std::vector<bool>(M, false));
    cl::Paths window_rects;
    const cl::cInt pad = static_cast<cl::cInt>(dunits);
    double overlap_reach = 0;  // half the smallest side of the largest overlap box, units
    for (const auto& [pq, info] : pairs) {
      if (!local.count(pq.first)) continue;
      const std::size_t a = local.at(pq.first), b = local.at(pq.second);
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
      for (const Box2& r : info.rects) {
        const cl::IntPoint lo = frame.to_int(r.lo), hi = frame.to_int(r.hi);
        window_rects.push_back(rectangle(lo.X - pad, lo.Y - pad, hi.X + pad, hi.Y + pad));
      }
      // Regions may overlap with outlines apart (one nested in the other), so always ask.
      if (!bounds(R[a]).overlaps(bounds(R[b]))) continue;
      const cl::Paths I = boolean(cl::ctIntersection, R[a], R[b]);
      const double A = area(I);
      if (A <= 0) continue;
      overlap[a][b] = overlap[b][a] = true;
      const IBox ib = bounds(I);
      window_rects.push_back(rectangle(ib.x0 - pad, ib.y0 - pad, ib.x1 + pad, ib.y1 + pad));
      overlap_reach = std::max(overlap_reach, 0.5 * static_cast<double>(std::min(ib.x1 - ib.x0, ib.y1 - ib.y0)));
    }
    // Exclusive parts: each region minus the others' (nesting was settled before).
    std::vector<cl::Paths> E(M);
    for (std::size_t m = 0; m < M; ++m) {
      std::vector<const cl::Paths*> others;
      for (std::size_t p : neighbours[m])
        if (overlap[m][p]) others.push_back(&R[p]);
      E[m] = others.empty() ? R[m] : boolean(cl::ctDifference, R[m], unite(others));
    }

    // The window where cells matter, and a wider one from which fronts may come.
    const cl::Paths window = unite({&window_rects});
    const double reach = 3 * dunits + overlap_reach;
    cl::Paths wide_rects;
    for (const cl::Path& r : window_rects) {
      const auto w = static_cast<cl::cInt>(reach);
      wide_rects.push_back(rectangle(r[0].X - w, r[0].Y - w, r[2].X + w, r[2].Y + w));
    }
    const cl::Paths wide = unite({&wide_rects});
    std::vector<cl::Paths> Ew(M);
    for (std::size_t m = 0; m < M; ++m) Ew[m] = boolean(cl::ctIntersection, E[m], wide);
    std::vector<const cl::Paths*> all_R;
    for (const cl::Paths& r : R) all_R.push_back(&r);
    const cl::Paths target =
        boolean(cl::ctIntersection, window,
                dilate(boolean(cl::ctIntersection, unite(all_R), wide), dunits / 2 + margin, true, arc));

    // Equal-speed growth of the exclusive parts; S[m] collects what m reaches first. Fronts only
    // matter within the target.
    std::vector<IBox> target_boxes;
    for (const cl::Path& p : target) target_boxes.push_back(bounds(cl::Paths{p}));
    std::vector<std::vector<cl::Paths>> pieces(M);
    std::vector<cl::Paths> inner = Ew;  // G^-(t)
    double t = 0;
    bool covered = false;
    while (t <= reach) {
      // Steps of δ/8 place the cells within δ/16 where gaps are decided; deeper into wide
      // overlaps (which only need splitting somewhere sensible) the steps grow geometrically.
      const double next = t + std::max(dunits / 8, t / 4);
      const double level_arc = std::max(arc, next / 16);
      std::vector<cl::Paths> outer(M), inner_next(M);
      std::vector<IBox> inner_box(M);
      for (std::size_t m = 0; m < M; ++m) inner_box[m] = bounds(inner[m]);
      for (std::size_t m = 0; m < M; ++m) {
        outer[m] = dilate(Ew[m], next + margin, true, level_arc, &target_boxes);
        const IBox ob = bounds(outer[m]);
        std::vector<const cl::Paths*> others;
        for (std::size_t p = 0; p < M; ++p)
          if (p != m && inner_box[p].overlaps(ob)) others.push_back(&inner[p]);
        cl::Paths piece = boolean(cl::ctIntersection, boolean(cl::ctDifference, outer[m], unite(others)), target);
        if (!piece.empty()) pieces[m].push_back(std::move(piece));
      }
      for (std::size_t m = 0; m < M; ++m) inner_next[m] = dilate(Ew[m], next - margin, false, level_arc, &target_boxes);
      std::vector<const cl::Paths*> all_inner;
      for (const cl::Paths& g : inner_next) all_inner.push_back(&g);
      const cl::Paths rest = boolean(cl::ctDifference, target, unite(all_inner));
      inner = std::move(inner_next);
      t = next;
      if (rest.empty() || area(rest) <= 0) { covered = true; break; }
    }

    std::vector<cl::Paths> Z(M);
    if (covered) {
      for (std::size_t m = 0; m < M; ++m) {
        std::vector<const cl::Paths*> ps;
        for (const cl::Paths& p : pieces[m]) ps.push_back(&p);
        Z[m] = dilate(unite(ps), dunits / 2 + simplify + margin, true, arc, nullptr, 32);
      }
    } else {
      // Fronts did not cover the window (should not happen): fall back to removing from every
      // object all within δ of the others, which keeps the guarantee at a larger loss.
      for (std::size_t m = 0; m < M; ++m) Z[m] = dilate(R[m], dunits + 2 * simplify + margin, true, arc);
      std::vector<std::string> who;
      for (std::size_t m = 0; m < M; ++m) who.push_back(names[static_cast<std::size_t>(objs[members[m]].object)]);
      out.warnings.push_back(where + ": the equal-speed split did not settle for " + join_names(who) +
                             "; each lost everything within δ of the others instead");
    }

    for (std::size_t m = 0; m < M; ++m) {
      const IBox rb = bounds(R[m]);
      std::vector<const cl::Paths*> cuts;
      for (std::size_t p = 0; p < M; ++p)
        if (p != m && bounds(Z[p]).overlaps(rb)) cuts.push_back(&Z[p]);
      const cl::Paths cut = unite(cuts);
      const bool trimmed = !boolean(cl::ctIntersection, R[m], cut).empty();
      const std::size_t i = members[m];
      if (!trimmed && !holed[i] && same_rings(cleaned_objs[i].rings, originals[i])) continue;
      std::size_t dropped = 0;
      std::vector<Ring> rings = simple_rings(R[m], trimmed ? cut : cl::Paths{}, frame, min_piece, dropped, simplify);
      record(i, std::move(rings), trimmed, dropped);
    }
  }
  // Containers given holes and not trimmed further.
  for (std::size_t i = 0; i < objs.size(); ++i)
    if (holed[i] && !out.replaced.count(objs[i].object)) record(i, objs[i].rings, false, 0);
  std::sort(out.changes.begin(), out.changes.end(),
            [](const CurationChange& a, const CurationChange& b) { return a.object < b.object; });
  return out;
}

// The objects of every section with their closed contours as rings.
struct SectionObjects {
  std::vector<ObjectOnSection> objs;
  std::vector<std::vector<const Contour*>> originals;
};

}  // namespace

namespace {
CurationResult curate_impl(const Series& series, const CurationOptions& options, Progress& progress,
                           bool series_wide) {
  if (!(options.delta > 0) || !std::isfinite(options.delta))
    throw InvalidInput("", 0, "curation: delta must be a positive distance in series units (got " +
                       std::to_string(options.delta) + ")", "e.g. --delta 0.01 for 10 nm in microns");
  const auto start = std::chrono::steady_clock::now();
  CurationResult result;
  result.delta = options.delta;
  result.series = series;

  std::set<std::string> name_set;
  double max_coord = 0;
  for (const Section& s : series.sections)
    for (const Contour& c : s.contours)
      if (c.closed && c.points.size() >= 3) {
        name_set.insert(c.name);
        for (const Vec2& p : c.points) max_coord = std::max({max_coord, std::abs(p.x), std::abs(p.y)});
      }
  if (max_coord / options.delta > 1e10)
    throw InvalidInput(series.source_path, 0, "curation: coordinates up to " + std::to_string(max_coord) +
                       " series units are too large for delta " + std::to_string(options.delta) +
                       " (their ratio must stay below 1e10)", "use a larger delta or check the series units");
  const std::vector<std::string> names(name_set.begin(), name_set.end());

  progress.set_total_weight(2.0);
  progress.begin_stage("Cleaning outlines", 1.0);
  std::vector<SectionOutlines> outlines(names.size());
  parallel_for(names.size(), options.threads, [&](std::size_t k) {
    progress.throw_if_cancelled();
    outlines[k] = clean_outlines(series, names[k]);
  }, progress);
  for (std::size_t k = 0; k < names.size(); ++k)
    for (const std::string& w : outlines[k].warnings) {
      result.warnings.push_back("'" + names[k] + "' " + w);
      result.outline_warning_objects.push_back(names[k]);
    }

  const std::size_t n = series.sections.size();
  std::vector<SectionObjects> per_section(n);
  for (std::size_t s = 0; s < n; ++s) {
    std::map<std::string, std::size_t> slot;
    for (const Contour& c : series.sections[s].contours) {
      if (!c.closed || c.points.size() < 3) continue;
      const auto k = static_cast<std::size_t>(std::lower_bound(names.begin(), names.end(), c.name) - names.begin());
      if (outlines[k].rings[s].empty()) continue;
      auto it = slot.find(c.name);
      if (it == slot.end()) {
        it = slot.emplace(c.name, per_section[s].objs.size()).first;
        ObjectOnSection o;
        o.object = static_cast<int>(k);
        o.rings = outlines[k].rings[s];
        for (const Ring& r : o.rings)
          for (const Vec2& p : r) o.box.extend(p);
        per_section[s].objs.push_back(std::move(o));
        per_section[s].originals.emplace_back();
      }
      per_section[s].originals[it->second].push_back(&c);
    }
  }

  progress.begin_stage("Curating sections", 1.0);
  std::vector<SectionOutcome> outcomes(n);
  parallel_for(n, options.threads, [&](std::size_t s) {
    progress.throw_if_cancelled();
    outcomes[s] = curate_section(series.sections[s], names, per_section[s].objs, per_section[s].originals, options);
  }, progress);

  for (std::size_t s = 0; s < n; ++s) {
    SectionOutcome& o = outcomes[s];
    result.close_pairs += o.close_pairs;
    result.overlapping_pairs += o.overlapping_pairs;
    result.nested_pairs += o.nested_pairs;
    result.clusters += o.clusters;
    result.area_removed += o.area_removed;
    for (std::string& w : o.warnings) result.warnings.push_back(std::move(w));
    for (CurationChange& c : o.changes) result.changes.push_back(std::move(c));
    if (o.replaced.empty()) continue;
    ++result.sections_changed;
    Section& sec = result.series.sections[s];
    std::vector<Contour> kept;
    std::map<std::string, Contour> style;  // the first original contour of each replaced object
    for (Contour& c : sec.contours) {
      const auto k = static_cast<int>(std::lower_bound(names.begin(), names.end(), c.name) - names.begin());
      const bool replaced = c.closed && c.points.size() >= 3 && static_cast<std::size_t>(k) < names.size() &&
                            names[static_cast<std::size_t>(k)] == c.name && o.replaced.count(k);
      if (!replaced) { kept.push_back(std::move(c)); continue; }
      style.emplace(c.name, c);
    }
    for (auto& [k, rings] : o.replaced) {
      const std::string& name = names[static_cast<std::size_t>(k)];
      for (Ring& r : rings) {
        Contour c = style.at(name);
        c.points = std::move(r);
        c.stored_points.clear();
        c.transform = SectionTransform::identity();
        c.source_line = 0;
        c.simplified = false;
        kept.push_back(std::move(c));
      }
    }
    sec.contours = std::move(kept);
  }

  if (series_wide) {
    std::set<std::string> after;
    for (const Section& sec : result.series.sections)
      for (const Contour& c : sec.contours)
        if (c.closed && c.points.size() >= 3) after.insert(c.name);
    for (const std::string& n : names)
      if (!after.count(n)) {
        result.objects_removed.push_back(n);
        result.warnings.push_back(removed_object_warning(n));
      }
  }
  NullProgress quiet;
  quiet.follow_cancellation_of(&progress);
  double min_gap = kInf;
  result.remaining = check_section_gaps(result.series, options.delta, &min_gap, options.threads, quiet);
  result.min_gap_after = min_gap;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}
}  // namespace

CurationResult curate(const Series& series, const CurationOptions& options, Progress& progress) {
  return curate_impl(series, options, progress, /*series_wide=*/true);
}

CurationResult curate_sections(const Series& series, const CurationOptions& options, Progress& progress) {
  return curate_impl(series, options, progress, /*series_wide=*/false);
}

std::string removed_object_warning(const std::string& name) {
  return "'" + name + "' has no contour left after curation: every trace of it lay inside "
         "or within delta of other objects (a duplicate or a part traced twice?)";
}

std::vector<CloseContourPair> check_section_gaps(const Series& series, double delta, double* min_gap,
                                                 std::size_t threads, Progress& progress) {
  const std::size_t n = series.sections.size();
  std::vector<std::vector<CloseContourPair>> found(n);
  std::vector<double> gaps(n, kInf);
  parallel_for(n, threads, [&](std::size_t s) {
    progress.throw_if_cancelled();
    const Section& sec = series.sections[s];
    std::map<std::string, std::size_t> slot;
    std::vector<ObjectOnSection> objs;
    std::vector<std::string> names;
    for (const Contour& c : sec.contours) {
      if (!c.closed || c.points.size() < 3) continue;
      auto it = slot.find(c.name);
      if (it == slot.end()) {
        it = slot.emplace(c.name, objs.size()).first;
        objs.emplace_back();
        names.push_back(c.name);
      }
      objs[it->second].rings.push_back(c.points);
      for (const Vec2& p : c.points) objs[it->second].box.extend(p);
    }
    // Smallest gap: pairs whose boxes come within 2δ (the boxes are padded further for this).
    const PairMap close = close_pairs(objs, delta);
    for (const auto& [pq, info] : close) {
      CloseContourPair p;
      p.section = sec.index;
      p.a = std::min(names[pq.first], names[pq.second]);
      p.b = std::max(names[pq.first], names[pq.second]);
      p.distance = std::sqrt(info.d2);
      p.overlap = info.d2 == 0;
      found[s].push_back(std::move(p));
      gaps[s] = std::min(gaps[s], std::sqrt(info.d2));
    }
    if (min_gap && close.empty()) {
      const PairMap near = close_pairs(objs, 2 * delta);
      for (const auto& [pq, info] : near) gaps[s] = std::min(gaps[s], std::sqrt(info.d2));
    }
  }, progress);
  std::vector<CloseContourPair> all;
  double g = kInf;
  for (std::size_t s = 0; s < n; ++s) {
    for (CloseContourPair& p : found[s]) all.push_back(std::move(p));
    g = std::min(g, gaps[s]);
  }
  if (min_gap) *min_gap = g;
  return all;
}

}  // namespace um
