// Aligned cells: the Voronoi diagram of the GVD's vertices (voro++) cut by the GVD (see the
// header for the construction and its guarantees).
#include "algo/aligned_cells.h"

#include <voro++/voro++.hh>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "algo/detail/triangle_tree.h"
#include "algo/detail/union_find.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {
namespace {

// Distances below this (in box-scaled units: the box's largest side is 1) count as "on the
// plane". Far below the GVD's finest cells (2^-30 of the root box at the deepest octree).
constexpr double kOnPlane = 1e-12;
// A clipped polygon counts as an overlap when its area exceeds this fraction of its triangle's:
// contacts along an edge or at a vertex leave slivers about kOnPlane wide, far below it.
constexpr double kAreaFraction = 1e-7;
// A plane cuts a piece only where the piece reaches further than this past it on both sides:
// thinner wedges between nearly coincident GVD planes would be needle-like cells of no volume,
// and features this small are far below the GVD's resolution (a finest octree leaf at depth 14
// is 6e-5 of the box).
constexpr double kThinnest = 1e-7;
// A piece of less than this fraction of its sibling's volume is given back to the sibling.
constexpr double kSmallestPiece = 1e-6;
// Sites closer than this (box units) are one site.
constexpr double kSiteSpacing = 1e-6;
// Cell vertices closer than this are one vertex (voro++ leaves such pairs at nearly degenerate
// Voronoi vertices of the GVD's regular points; faces between them have no usable plane).
constexpr double kWeld = 1e-9;
// Cells of at most this volume (box units: the box's largest side is 1) have none.
constexpr double kNoVolume = 1e-15;
constexpr double kPi = 3.14159265358979323846;

// Face tags: >= 0 a Voronoi neighbour (voro++'s particle id); -1..-6 the box's walls (voro++'s
// wall ids); kSplitTag a property-2 split; kGvdTagBase - (2 t + side) the plane of GVD triangle t,
// side 0 when the piece is on the triangle's normal side (its `inner` cell), 1 on the other.
constexpr std::int64_t kSplitTag = -7;
constexpr std::int64_t kGvdTagBase = -16;
std::int64_t gvd_tag(std::size_t t, int side) { return kGvdTagBase - (2 * static_cast<std::int64_t>(t) + side); }
bool is_gvd_tag(std::int64_t tag) { return tag <= kGvdTagBase; }
std::size_t gvd_tag_triangle(std::int64_t tag) { return static_cast<std::size_t>((kGvdTagBase - tag) / 2); }
int gvd_tag_side(std::int64_t tag) { return static_cast<int>((kGvdTagBase - tag) % 2); }

// A plane n.x = d with unit normal n.
struct Plane {
  Vec3 n;
  double d = 0;
  double side(const Vec3& p) const { return dot(n, p) - d; }
};

struct Face {
  std::vector<std::uint32_t> loop;  // counter-clockwise seen from outside
  Plane plane;                      // outward normal
  std::int64_t tag = 0;
};

// A convex polytope: vertices and convex faces with their supporting planes.
struct Polytope {
  std::vector<Vec3> v;
  std::vector<Face> f;
};

// Newell's normal of a loop (twice the vector area).
Vec3 newell(const std::vector<Vec3>& pts, const std::vector<std::uint32_t>& loop) {
  Vec3 n{};
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = pts[loop[i]];
    const Vec3& b = pts[loop[(i + 1) % loop.size()]];
    n.x += (a.y - b.y) * (a.z + b.z);
    n.y += (a.z - b.z) * (a.x + b.x);
    n.z += (a.x - b.x) * (a.y + b.y);
  }
  return n;
}

double polygon_area(const std::vector<Vec3>& poly) {
  if (poly.size() < 3) return 0;
  Vec3 s{};
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) s = s + cross(poly[i] - poly[0], poly[i + 1] - poly[0]);
  return 0.5 * norm(s);
}

// Keeps the part of a convex polygon with plane.side(p) <= offset (Sutherland-Hodgman).
void clip_polygon(std::vector<Vec3>& poly, const Plane& plane, double offset, std::vector<Vec3>& scratch) {
  scratch.clear();
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = poly[i];
    const Vec3& b = poly[(i + 1) % n];
    const double sa = plane.side(a) - offset, sb = plane.side(b) - offset;
    if (sa <= 0) scratch.push_back(a);
    if ((sa < 0 && sb > 0) || (sa > 0 && sb < 0)) scratch.push_back(a + (sa / (sa - sb)) * (b - a));
  }
  poly.swap(scratch);
}

// The part of triangle abc inside the polytope shrunk (offset < 0) or grown (offset > 0) by
// |offset|, skipping face `skip` (-1: none).
std::vector<Vec3> clip_triangle(const Polytope& p, const Vec3& a, const Vec3& b, const Vec3& c, double offset,
                                long skip = -1) {
  std::vector<Vec3> poly = {a, b, c}, scratch;
  for (std::size_t i = 0; i < p.f.size() && poly.size() >= 3; ++i)
    if (static_cast<long>(i) != skip) clip_polygon(poly, p.f[i].plane, offset, scratch);
  return poly;
}

double triangle_area(const Vec3& a, const Vec3& b, const Vec3& c) { return 0.5 * norm(cross(b - a, c - a)); }

struct Measures {
  double volume = 0, area = 0;
  Vec3 centroid{};
};

Measures measure(const Polytope& p) {
  Measures m;
  if (p.v.empty()) return m;
  const Vec3 r = p.v[0];
  Vec3 moment{};
  for (const Face& f : p.f) {
    const Vec3& a = p.v[f.loop[0]];
    for (std::size_t i = 1; i + 1 < f.loop.size(); ++i) {
      const Vec3& b = p.v[f.loop[i]];
      const Vec3& c = p.v[f.loop[i + 1]];
      const double vol = dot(a - r, cross(b - r, c - r)) / 6.0;
      m.volume += vol;
      moment = moment + (vol / 4.0) * (r + a + b + c);
      m.area += triangle_area(a, b, c);
    }
  }
  m.centroid = m.volume > 0 ? (1.0 / m.volume) * moment : r;
  return m;
}

enum class ClipResult { whole, empty, cut };

// Removes consecutive (cyclically) loop vertices that coincide within kOnPlane.
void drop_repeats(const std::vector<Vec3>& v, std::vector<std::uint32_t>& loop) {
  std::vector<std::uint32_t> kept;
  for (std::uint32_t i : loop)
    if (kept.empty() || norm(v[i] - v[kept.back()]) > kOnPlane) kept.push_back(i);
  while (kept.size() >= 2 && norm(v[kept.front()] - v[kept.back()]) <= kOnPlane) kept.pop_back();
  loop.swap(kept);
}

// Merges vertices closer than kWeld and drops the faces that collapse; the rest keep their planes.
void weld(Polytope& p) {
  std::vector<std::uint32_t> to(p.v.size());
  for (std::uint32_t i = 0; i < p.v.size(); ++i) {
    to[i] = i;
    for (std::uint32_t j = 0; j < i; ++j)
      if (to[j] == j && norm(p.v[i] - p.v[j]) <= kWeld) {
        to[i] = j;
        break;
      }
  }
  bool merged = false;
  for (std::uint32_t i = 0; i < p.v.size(); ++i) merged |= to[i] != i;
  if (!merged) return;
  std::vector<Face> kept;
  for (Face& f : p.f) {
    for (std::uint32_t& i : f.loop) i = to[i];
    drop_repeats(p.v, f.loop);
    if (f.loop.size() >= 3) kept.push_back(std::move(f));
  }
  p.f.swap(kept);
}

// out = p ∩ {plane.side(x) <= 0}; the new face gets the plane (outward normal plane.n) and `tag`.
ClipResult clip(const Polytope& p, const Plane& plane, std::int64_t tag, Polytope& out) {
  std::vector<double> s(p.v.size());
  bool any_out = false, any_in = false;
  for (std::size_t i = 0; i < p.v.size(); ++i) {
    s[i] = plane.side(p.v[i]);
    any_out |= s[i] > kOnPlane;
    any_in |= s[i] < -kOnPlane;
  }
  if (!any_out) return ClipResult::whole;
  if (!any_in) return ClipResult::empty;
  out.v.clear();
  out.f.clear();
  std::vector<std::uint32_t> map(p.v.size(), UINT32_MAX);
  std::vector<char> on_plane;
  for (std::size_t i = 0; i < p.v.size(); ++i)
    if (s[i] <= kOnPlane) {
      map[i] = static_cast<std::uint32_t>(out.v.size());
      out.v.push_back(p.v[i]);
      on_plane.push_back(s[i] >= -kOnPlane);
    }
  std::unordered_map<std::uint64_t, std::uint32_t> crossing;
  auto cross_point = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
    auto [it, fresh] = crossing.emplace(key, static_cast<std::uint32_t>(out.v.size()));
    if (fresh) {
      out.v.push_back(p.v[a] + (s[a] / (s[a] - s[b])) * (p.v[b] - p.v[a]));
      on_plane.push_back(1);
    }
    return it->second;
  };
  for (const Face& f : p.f) {
    Face g;
    g.plane = f.plane;
    g.tag = f.tag;
    bool all_on = true;
    for (std::size_t k = 0; k < f.loop.size(); ++k) {
      const std::uint32_t a = f.loop[k], b = f.loop[(k + 1) % f.loop.size()];
      if (s[a] <= kOnPlane) g.loop.push_back(map[a]);
      all_on &= std::abs(s[a]) <= kOnPlane;
      if ((s[a] < -kOnPlane && s[b] > kOnPlane) || (s[a] > kOnPlane && s[b] < -kOnPlane))
        g.loop.push_back(cross_point(a, b));
    }
    drop_repeats(out.v, g.loop);
    if (g.loop.size() >= 3 && !all_on) out.f.push_back(std::move(g));
  }
  // The cap: each clipped face has an edge along the plane; the cap runs through each such edge
  // the other way (so its loop follows from the faces and stays consistent even when its points
  // are nearly collinear). Where that chain is broken by rounding, the on-plane points are
  // ordered by angle around the outward normal instead.
  Face cap;
  cap.plane = plane;
  cap.tag = tag;
  {
    std::unordered_map<std::uint32_t, std::uint32_t> next;
    bool chain = true;
    for (const Face& g : out.f)
      for (std::size_t k = 0; k < g.loop.size(); ++k) {
        const std::uint32_t a = g.loop[k], b = g.loop[(k + 1) % g.loop.size()];
        if (on_plane[a] && on_plane[b]) chain &= next.emplace(b, a).second;
      }
    if (chain && next.size() >= 3) {
      std::uint32_t start = UINT32_MAX;
      for (const auto& [from, to] : next) start = std::min(start, from);
      std::uint32_t at = start;
      do {
        cap.loop.push_back(at);
        auto it = next.find(at);
        if (it == next.end()) {
          chain = false;
          break;
        }
        at = it->second;
      } while (at != start && cap.loop.size() <= next.size());
      chain &= at == start && cap.loop.size() == next.size();
    } else {
      chain = false;
    }
    if (!chain) {
      cap.loop.clear();
      Vec3 c{};
      std::vector<std::uint32_t> points;
      for (std::uint32_t i = 0; i < out.v.size(); ++i)
        if (on_plane[i]) {
          points.push_back(i);
          c = c + out.v[i];
        }
      if (!points.empty()) c = (1.0 / static_cast<double>(points.size())) * c;
      const Vec3 n = plane.n;
      const Vec3 helper = std::abs(n.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      const Vec3 u = normalized(cross(helper, n));
      const Vec3 w = cross(n, u);
      std::vector<std::pair<double, std::uint32_t>> by_angle;
      for (std::uint32_t i : points) by_angle.push_back({std::atan2(dot(out.v[i] - c, w), dot(out.v[i] - c, u)), i});
      std::sort(by_angle.begin(), by_angle.end());
      for (const auto& [angle, i] : by_angle) cap.loop.push_back(i);
    }
  }
  drop_repeats(out.v, cap.loop);
  if (cap.loop.size() >= 3) out.f.push_back(std::move(cap));
  weld(out);
  if (out.f.size() < 4) return ClipResult::empty;
  return ClipResult::cut;
}

// A voro++ cell as a polytope (its faces oriented outward, whatever voro++'s convention).
// Face planes come from what voro++ cut with (the bisector of the site and its neighbour, or a
// wall of the box), not from the face's vertices: a face with nearly collinear vertices still
// has its exact plane.
Polytope from_voro(voro::voronoicell_neighbor& cell, double px, double py, double pz,
                   const std::vector<Vec3>& site_positions, const Vec3& side) {
  std::vector<double> xyz;
  std::vector<int> fv, nb;
  cell.vertices(px, py, pz, xyz);
  cell.face_vertices(fv);
  cell.neighbors(nb);
  Polytope p;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) p.v.push_back({xyz[i], xyz[i + 1], xyz[i + 2]});
  Vec3 inside{};
  for (const Vec3& q : p.v) inside = inside + q;
  inside = (1.0 / static_cast<double>(std::max<std::size_t>(1, p.v.size()))) * inside;
  std::size_t k = 0, face = 0;
  while (k < fv.size()) {
    const int n = fv[k++];
    Face f;
    for (int j = 0; j < n; ++j) f.loop.push_back(static_cast<std::uint32_t>(fv[k++]));
    Vec3 normal = normalized(newell(p.v, f.loop));
    double d = 0;
    for (std::uint32_t i : f.loop) d += dot(normal, p.v[i]);
    d /= static_cast<double>(f.loop.size());
    if (dot(normal, inside) > d) {
      std::reverse(f.loop.begin(), f.loop.end());
      normal = -1.0 * normal;
      d = -d;
    }
    f.plane = {normal, d};
    f.tag = face < nb.size() ? nb[face] : 0;
    const Vec3 site{px, py, pz};
    if (f.tag >= 0 && static_cast<std::size_t>(f.tag) < site_positions.size()) {
      const Vec3 other = site_positions[static_cast<std::size_t>(f.tag)];
      const Vec3 n = normalized(other - site);
      if (norm(n) > 0) f.plane = {n, dot(n, 0.5 * (site + other))};
    } else if (f.tag <= -1 && f.tag >= -6) {
      const int axis = static_cast<int>((-f.tag - 1) / 2);
      const bool upper = (-f.tag - 1) % 2 == 1;
      Vec3 n{};
      (axis == 0 ? n.x : axis == 1 ? n.y : n.z) = upper ? 1.0 : -1.0;
      const double far = axis == 0 ? side.x : axis == 1 ? side.y : side.z;
      f.plane = {n, upper ? far : 0.0};
    }
    ++face;
    p.f.push_back(std::move(f));
  }
  weld(p);
  return p;
}

AlignedFaceKind face_kind(std::int64_t tag) {
  if (tag >= 0) return AlignedFaceKind::voronoi;
  if (tag == kSplitTag) return AlignedFaceKind::split;
  if (is_gvd_tag(tag)) return AlignedFaceKind::gvd;
  return AlignedFaceKind::box;
}

struct Scaled {
  Vec3 lo;
  double scale = 1;  // object units per box unit
  Vec3 to_box(const Vec3& p) const { return (1.0 / scale) * (p - lo); }
  Vec3 to_object(const Vec3& p) const { return lo + scale * p; }
};

// What one site's Voronoi cell needs, shared read-only by the threads.
struct Context {
  const GvdDiagram& gvd;
  Scaled frame;
  std::vector<Vec3> gvd_points;  // box units
  const std::vector<GvdFacet>& facets;
  SurfaceMesh gvd_mesh;          // the facets in box units, for the tree
  std::unique_ptr<detail::TriangleTree> gvd_tree;
  SurfaceMesh object_mesh;       // every object's triangles in box units
  std::vector<std::int32_t> triangle_object;
  std::unique_ptr<detail::TriangleTree> object_tree;
  int max_boundary_splits = 6;
  double thinnest = kThinnest;   // a GVD plane cuts only what reaches this far past it, both sides
  std::vector<double> facet_thinnest;  // per GVD facet, when the tolerance follows the leaf size
  std::vector<Plane> facet_planes;     // per GVD facet, box units (zero normal when degenerate)
  double thinnest_of(std::size_t t) const { return facet_thinnest.empty() ? thinnest : facet_thinnest[t]; }
};

struct Counts {
  std::size_t gvd_cuts = 0, rejoined = 0, boundary_splits = 0, unlabelled = 0, conflicts = 0, slivers_given_back = 0;
  std::size_t merged = 0, empty_cells = 0;
  double empty_volume = 0;
  void add(const Counts& o) {
    empty_cells += o.empty_cells;
    empty_volume += o.empty_volume;
    merged += o.merged;
    slivers_given_back += o.slivers_given_back;
    gvd_cuts += o.gvd_cuts;
    rejoined += o.rejoined;
    boundary_splits += o.boundary_splits;
    unlabelled += o.unlabelled;
    conflicts += o.conflicts;
  }
};

Plane triangle_plane(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = normalized(cross(b - a, c - a));
  return {n, dot(n, (1.0 / 3.0) * (a + b + c))};
}

// Whether the triangle's plane splits p (p reaching more than `thinnest` past it on both sides)
// and the triangle meets p's interior.
bool crosses_interior(const Polytope& p, const Vec3& a, const Vec3& b, const Vec3& c, const Plane& plane,
                      double thinnest) {
  bool above = false, below = false;
  for (const Vec3& q : p.v) {
    const double s = plane.side(q);
    above |= s > thinnest;
    below |= s < -thinnest;
  }
  if (!above || !below) return false;
  const double area = triangle_area(a, b, c);
  return polygon_area(clip_triangle(p, a, b, c, -kOnPlane)) > kAreaFraction * area;
}

struct PieceCheck {
  int pieces = 0;
  int other_objects = 0;
  bool has_separator = false;       // a plane between two of the pieces
  Plane separator;
};

// The pieces of `object`'s surface inside p, and how many other objects' surfaces enter it.
PieceCheck check_boundary(const Context& ctx, const Polytope& p, std::int32_t object) {
  PieceCheck out;
  if (!ctx.object_tree) return out;
  Box3 bb;
  for (const Vec3& q : p.v) bb.extend(q);
  const auto hits = ctx.object_tree->triangles_in_box(bb.lo, bb.hi);
  const auto& P = ctx.object_mesh.positions();
  const auto& T = ctx.object_mesh.triangles();
  std::vector<std::uint32_t> own;
  std::vector<std::vector<Vec3>> own_poly;
  std::vector<Vec3> own_centroid;
  std::vector<double> own_area;
  std::vector<std::int32_t> others;
  for (std::uint32_t t : hits) {
    const Vec3 &a = P[T[t][0]], &b = P[T[t][1]], &c = P[T[t][2]];
    const auto poly = clip_triangle(p, a, b, c, -kOnPlane);
    const double area = polygon_area(poly);
    if (area <= kAreaFraction * triangle_area(a, b, c) || area == 0) continue;
    const std::int32_t o = ctx.triangle_object[t];
    if (o != object) {
      if (std::find(others.begin(), others.end(), o) == others.end()) others.push_back(o);
      continue;
    }
    Vec3 c0{};
    for (const Vec3& q : poly) c0 = c0 + q;
    own.push_back(t);
    own_poly.push_back(poly);
    own_centroid.push_back((1.0 / static_cast<double>(poly.size())) * c0);
    own_area.push_back(area);
  }
  out.other_objects = static_cast<int>(others.size());
  if (own.empty()) return out;
  // Connected in the closed cell: sharing a vertex in it, or an edge whose part in it has length
  // (pieces that meet on the cell's boundary are one piece of the closed cell).
  auto inside = [&](const Vec3& q) {
    for (const Face& f : p.f)
      if (f.plane.side(q) > kOnPlane) return false;
    return true;
  };
  auto edge_inside = [&](const Vec3& a, const Vec3& b) {
    double t0 = 0, t1 = 1;
    for (const Face& f : p.f) {
      const double sa = f.plane.side(a) - kOnPlane, sb = f.plane.side(b) - kOnPlane;
      if (sa >= 0 && sb >= 0) return false;
      if (sa < 0 && sb < 0) continue;
      const double t = sa / (sa - sb);
      if (sa >= 0) t0 = std::max(t0, t);
      else t1 = std::min(t1, t);
    }
    return t1 >= t0;
  };
  detail::UnionFind uf(own.size());
  std::unordered_map<std::uint64_t, std::size_t> edge_owner;
  std::unordered_map<std::uint32_t, std::size_t> vertex_owner;
  for (std::size_t i = 0; i < own.size(); ++i) {
    const auto& tri = T[own[i]];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = tri[k], b = tri[(k + 1) % 3];
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, fresh] = edge_owner.emplace(key, i);
      if (!fresh && edge_inside(P[a], P[b])) uf.unite(i, it->second);
      auto [vit, vfresh] = vertex_owner.emplace(a, i);
      if (!vfresh && inside(P[a])) uf.unite(i, vit->second);
    }
  }
  std::vector<std::size_t> roots;
  std::vector<Vec3> sums;
  std::vector<double> weights;
  for (std::size_t i = 0; i < own.size(); ++i) {
    const std::size_t r = uf.find(i);
    auto it = std::find(roots.begin(), roots.end(), r);
    std::size_t k = static_cast<std::size_t>(it - roots.begin());
    if (it == roots.end()) {
      roots.push_back(r);
      sums.push_back({});
      weights.push_back(0);
    }
    sums[k] = sums[k] + own_area[i] * own_centroid[i];
    weights[k] += own_area[i];
  }
  out.pieces = static_cast<int>(roots.size());
  if (out.pieces >= 2) {
    const Vec3 centroid_a = (1.0 / weights[0]) * sums[0], centroid_b = (1.0 / weights[1]) * sums[1];
    // The split goes between the two pieces: among a fixed set of directions (the pieces'
    // centroids, their closest corners, and 64 spread over the sphere) the one along which the
    // pieces' corners are furthest apart, the plane in the middle of that gap. Pieces that no
    // plane separates (they interleave) get the bisector of their closest corners.
    std::vector<Vec3> a_corners, b_corners;
    for (std::size_t i = 0; i < own.size(); ++i) {
      const std::size_t r = uf.find(i);
      if (r == roots[0]) a_corners.insert(a_corners.end(), own_poly[i].begin(), own_poly[i].end());
      if (r == roots[1]) b_corners.insert(b_corners.end(), own_poly[i].begin(), own_poly[i].end());
    }
    double closest = std::numeric_limits<double>::infinity();
    Vec3 ca{}, cb{};
    for (const Vec3& a : a_corners)
      for (const Vec3& b : b_corners) {
        const double d = norm(b - a);
        if (d < closest) {
          closest = d;
          ca = a;
          cb = b;
        }
      }
    std::vector<Vec3> directions{normalized(centroid_b - centroid_a), normalized(cb - ca)};
    const int spread = 64;
    for (int k = 0; k < spread; ++k) {  // a Fibonacci sphere (half of it: a plane has two sides)
      const double z = 1.0 - (k + 0.5) / spread;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = k * 2.399963229728653;
      directions.push_back({r * std::cos(phi), r * std::sin(phi), z});
    }
    double best_gap = -std::numeric_limits<double>::infinity();
    for (const Vec3& n : directions) {
      if (norm(n) == 0) continue;
      double a_lo = std::numeric_limits<double>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
      for (const Vec3& a : a_corners) {
        a_lo = std::min(a_lo, dot(n, a));
        a_hi = std::max(a_hi, dot(n, a));
      }
      for (const Vec3& b : b_corners) {
        b_lo = std::min(b_lo, dot(n, b));
        b_hi = std::max(b_hi, dot(n, b));
      }
      const double forward = b_lo - a_hi, backward = a_lo - b_hi;
      const double gap = std::max(forward, backward);
      if (gap > best_gap) {
        best_gap = gap;
        out.separator = forward >= backward ? Plane{n, 0.5 * (a_hi + b_lo)} : Plane{n, 0.5 * (b_hi + a_lo)};
      }
    }
    if (!(best_gap > 1e3 * kOnPlane) && closest > 1e3 * kOnPlane) {
      const Vec3 n = normalized(cb - ca);
      out.separator = {n, dot(n, 0.5 * (ca + cb))};
      best_gap = closest;
    }
    out.has_separator = best_gap > 1e3 * kOnPlane;
  }
  return out;
}

struct Leaf {
  Polytope poly;
  std::int32_t object = -1;
  PieceCheck check;
};

// Splits a leaf whose cell meets several pieces of its object's surface, by check_boundary's
// separator (else across its longest side through its centroid), recursively.
void split_for_boundary(const Context& ctx, Leaf leaf, int depth, std::vector<Leaf>& out, Counts& counts) {
  if (leaf.check.pieces < 2 || depth >= ctx.max_boundary_splits) {
    out.push_back(std::move(leaf));
    return;
  }
  Plane plane;
  if (leaf.check.has_separator) {
    plane = leaf.check.separator;
  } else {
    Box3 bb;
    for (const Vec3& q : leaf.poly.v) bb.extend(q);
    const Vec3 e = bb.hi - bb.lo;
    plane.n = e.x >= e.y && e.x >= e.z ? Vec3{1, 0, 0} : (e.y >= e.z ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
    plane.d = dot(plane.n, measure(leaf.poly).centroid);
  }
  double reach_below = 0, reach_above = 0;
  for (const Vec3& q : leaf.poly.v) {
    reach_below = std::min(reach_below, plane.side(q));
    reach_above = std::max(reach_above, plane.side(q));
  }
  if (reach_above <= kThinnest || reach_below >= -kThinnest) {
    out.push_back(std::move(leaf));
    return;
  }
  Leaf lower, upper;
  const ClipResult r0 = clip(leaf.poly, plane, kSplitTag, lower.poly);
  const ClipResult r1 = clip(leaf.poly, {-1.0 * plane.n, -plane.d}, kSplitTag, upper.poly);
  if (r0 != ClipResult::cut || r1 != ClipResult::cut) {
    out.push_back(std::move(leaf));
    return;
  }
  ++counts.boundary_splits;
  for (Leaf* half : {&lower, &upper}) {
    half->object = leaf.object;
    half->check = check_boundary(ctx, half->poly, half->object);
    split_for_boundary(ctx, std::move(*half), depth + 1, out, counts);
  }
}

AlignedCell to_cell(const Context& ctx, const Leaf& leaf, const Measures& m, std::uint32_t site) {
  AlignedCell cell;
  cell.site = site;
  cell.object = leaf.object;
  cell.boundary_pieces = leaf.check.pieces;
  cell.other_objects = leaf.check.other_objects;
  // Keep only the vertices the faces use, in order of first use.
  std::vector<std::uint32_t> remap(leaf.poly.v.size(), UINT32_MAX);
  for (const Face& f : leaf.poly.f) {
    std::vector<std::uint32_t> loop;
    for (std::uint32_t i : f.loop) {
      if (remap[i] == UINT32_MAX) {
        remap[i] = static_cast<std::uint32_t>(cell.vertices.size());
        cell.vertices.push_back(ctx.frame.to_object(leaf.poly.v[i]));
      }
      loop.push_back(remap[i]);
    }
    cell.faces.push_back(std::move(loop));
    cell.face_kinds.push_back(face_kind(f.tag));
  }
  const double s = ctx.frame.scale;
  cell.volume = m.volume * s * s * s;
  cell.area = m.area * s * s;
  cell.sphericity = m.area > 0 ? std::cbrt(kPi) * std::pow(6.0 * m.volume, 2.0 / 3.0) / m.area : 0;
  return cell;
}

// The convex polytope of a set of planes within a box (the box's faces tagged kHullBoxTag).
constexpr std::int64_t kHullBoxTag = -8;
Polytope intersect_planes(const Box3& box, const std::vector<Face>& planes) {
  Polytope p;
  const Vec3 lo = box.lo, hi = box.hi;
  p.v = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
         {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  const std::array<std::array<std::uint32_t, 4>, 6> loops{{{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                           {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}}};
  const std::array<Plane, 6> box_planes{{{{0, 0, -1}, -lo.z}, {{0, 0, 1}, hi.z}, {{0, -1, 0}, -lo.y},
                                         {{0, 1, 0}, hi.y}, {{-1, 0, 0}, -lo.x}, {{1, 0, 0}, hi.x}}};
  for (int i = 0; i < 6; ++i) p.f.push_back({{loops[i].begin(), loops[i].end()}, box_planes[i], kHullBoxTag});
  Polytope next;
  for (const Face& f : planes) {
    const ClipResult r = clip(p, f.plane, f.tag, next);
    if (r == ClipResult::empty) return {};
    if (r == ClipResult::cut) std::swap(p, next);
  }
  return p;
}

// Joins pieces of one object within a Voronoi cell wherever their union is convex: the BSP's
// cuts along a GVD plane's extension beyond its triangle separate pieces that need not be.
// Two pieces cut apart along one GVD plane (faces with that triangle's tags, opposite sides)
// are joined when the intersection of their other faces' half-spaces holds both and has just
// their summed volume: then it is their union, and convex.
void merge_convex_unions(std::vector<Leaf>& pieces, Counts& counts) {
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    for (std::size_t j = i + 1; j < pieces.size(); ++j) {
      Leaf& a = pieces[i];
      const Leaf& b = pieces[j];
      if (a.object != b.object) continue;
      std::vector<std::size_t> shared;  // GVD triangles whose plane separates them
      for (const Face& fa : a.poly.f)
        if (is_gvd_tag(fa.tag))
          for (const Face& fb : b.poly.f)
            if (is_gvd_tag(fb.tag) && gvd_tag_triangle(fa.tag) == gvd_tag_triangle(fb.tag) &&
                gvd_tag_side(fa.tag) != gvd_tag_side(fb.tag))
              shared.push_back(gvd_tag_triangle(fa.tag));
      if (shared.empty()) continue;
      auto interface = [&](const Face& f) {
        return is_gvd_tag(f.tag) && std::find(shared.begin(), shared.end(), gvd_tag_triangle(f.tag)) != shared.end();
      };
      std::vector<Face> planes;
      for (const Leaf* piece : {static_cast<const Leaf*>(&a), &b})
        for (const Face& f : piece->poly.f)
          if (!interface(f)) planes.push_back({{}, f.plane, f.tag});
      Box3 bb;
      for (const Vec3& q : a.poly.v) bb.extend(q);
      for (const Vec3& q : b.poly.v) bb.extend(q);
      const double pad = 1e-6 * std::max({bb.hi.x - bb.lo.x, bb.hi.y - bb.lo.y, bb.hi.z - bb.lo.z});
      bb.lo = bb.lo - Vec3{pad, pad, pad};
      bb.hi = bb.hi + Vec3{pad, pad, pad};
      bool holds = true;
      for (const Face& f : planes) {
        for (const Vec3& q : a.poly.v) holds &= f.plane.side(q) <= 1e3 * kOnPlane;
        for (const Vec3& q : b.poly.v) holds &= f.plane.side(q) <= 1e3 * kOnPlane;
        if (!holds) break;
      }
      if (!holds) continue;
      Polytope merged = intersect_planes(bb, planes);
      if (merged.f.empty()) continue;
      bool bounded = true;
      for (const Face& f : merged.f) bounded &= f.tag != kHullBoxTag;
      if (!bounded) continue;
      const double va = measure(a.poly).volume, vb = measure(b.poly).volume, vm = measure(merged).volume;
      if (std::abs(vm - va - vb) > 1e-9 * (va + vb)) continue;
      a.poly = std::move(merged);
      pieces.erase(pieces.begin() + static_cast<std::ptrdiff_t>(j));
      ++counts.merged;
      j = i;  // the grown piece may now join pieces it could not before
    }
  }
}

// The aligned cells within one site's Voronoi cell.
std::vector<AlignedCell> cells_of_site(const Context& ctx, Polytope voronoi, std::uint32_t site, Counts& counts) {
  // GVD triangles crossing the cell, the largest crossing first (the main sheet cuts first, so
  // the cuts by its neighbours' planes extend through less of the cell).
  Box3 bb;
  for (const Vec3& q : voronoi.v) bb.extend(q);
  const auto near = ctx.gvd_tree->triangles_in_box(bb.lo, bb.hi);
  const auto& GP = ctx.gvd_points;
  std::vector<std::pair<double, std::uint32_t>> crossing;
  for (std::uint32_t t : near) {
    const auto& f = ctx.facets[t];
    const Vec3 &a = GP[f.v[0]], &b = GP[f.v[1]], &c = GP[f.v[2]];
    const Plane& plane = ctx.facet_planes[t];
    if (norm(plane.n) == 0 || !crosses_interior(voronoi, a, b, c, plane, ctx.thinnest_of(t))) continue;
    crossing.push_back({-polygon_area(clip_triangle(voronoi, a, b, c, 0)), t});
  }
  std::sort(crossing.begin(), crossing.end());

  struct Node {
    Polytope poly;
    int child[2] = {-1, -1};
    std::size_t next = 0;  // first candidate still to try
    bool leaf = false;
    std::int32_t object = -1;
  };
  std::vector<Node> nodes;
  nodes.push_back({std::move(voronoi)});
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    for (std::size_t k = nodes[i].next; k < crossing.size() && nodes[i].child[0] < 0; ++k) {
      const std::uint32_t t = crossing[k].second;
      const auto& f = ctx.facets[t];
      const Vec3 &a = GP[f.v[0]], &b = GP[f.v[1]], &c = GP[f.v[2]];
      const Plane& plane = ctx.facet_planes[t];
      if (!crosses_interior(nodes[i].poly, a, b, c, plane, ctx.thinnest_of(t))) continue;
      Node outer, inner;
      if (clip(nodes[i].poly, plane, gvd_tag(t, 1), outer.poly) != ClipResult::cut ||
          clip(nodes[i].poly, {-1.0 * plane.n, -plane.d}, gvd_tag(t, 0), inner.poly) != ClipResult::cut)
        continue;
      outer.next = inner.next = k + 1;
      nodes[i].child[0] = static_cast<int>(nodes.size());
      nodes[i].child[1] = static_cast<int>(nodes.size() + 1);
      nodes.push_back(std::move(outer));
      nodes.push_back(std::move(inner));
      ++counts.gvd_cuts;
    }
    if (nodes[i].child[0] < 0) nodes[i].leaf = true;
  }

  // Each leaf's object: the side of the GVD triangles its faces lie on.
  for (Node& node : nodes) {
    if (!node.leaf) continue;
    std::int32_t best = -1;
    double best_area = 0;
    bool conflict = false;
    for (std::size_t fi = 0; fi < node.poly.f.size(); ++fi) {
      const std::int64_t tag = node.poly.f[fi].tag;
      if (!is_gvd_tag(tag)) continue;
      const std::size_t t = gvd_tag_triangle(tag);
      const auto& f = ctx.facets[t];
      const Vec3 &a = GP[f.v[0]], &b = GP[f.v[1]], &c = GP[f.v[2]];
      const double area = polygon_area(clip_triangle(node.poly, a, b, c, 0, static_cast<long>(fi)));
      if (area <= kAreaFraction * triangle_area(a, b, c)) continue;
      const std::int32_t object = gvd_tag_side(tag) == 0 ? f.inner : f.outer;
      if (best >= 0 && object != best) conflict = true;
      if (area > best_area) {
        best_area = area;
        best = object;
      }
    }
    if (conflict) ++counts.conflicts;
    if (best < 0) {
      ++counts.unlabelled;
      const GvdQuery q = ctx.gvd.query(ctx.frame.to_object(measure(node.poly).centroid));
      best = q.inside ? q.object : -1;
    }
    node.object = best;
  }
  // Join siblings on the same side again (children come after their parents).
  for (std::size_t i = nodes.size(); i-- > 0;) {
    Node& n = nodes[i];
    if (n.child[0] < 0) continue;
    Node& c0 = nodes[static_cast<std::size_t>(n.child[0])];
    Node& c1 = nodes[static_cast<std::size_t>(n.child[1])];
    if (!c0.leaf || !c1.leaf) continue;
    if (c0.object == c1.object) {
      n.leaf = true;
      n.object = c0.object;
      c0.leaf = c1.leaf = false;
      ++counts.rejoined;
      continue;
    }
    // A sliver shaved off by a GVD plane (where GVD planes nearly coincide near a Voronoi edge)
    // is a needle of no volume: its sibling takes it back, keeping the sibling's object.
    const double v0 = measure(c0.poly).volume, v1 = measure(c1.poly).volume;
    if (std::min(v0, v1) < kSmallestPiece * std::max(v0, v1)) {
      n.leaf = true;
      n.object = v0 >= v1 ? c0.object : c1.object;
      c0.leaf = c1.leaf = false;
      ++counts.slivers_given_back;
    }
  }

  std::vector<Leaf> pieces;
  for (Node& node : nodes)
    if (node.leaf) pieces.push_back({std::move(node.poly), node.object, {}});
  merge_convex_unions(pieces, counts);
  std::vector<Leaf> leaves;
  for (Leaf& leaf : pieces) {
    leaf.check = check_boundary(ctx, leaf.poly, leaf.object);
    split_for_boundary(ctx, std::move(leaf), 0, leaves, counts);
  }
  std::vector<AlignedCell> out;
  out.reserve(leaves.size());
  for (const Leaf& leaf : leaves) {
    // Cells of no volume (rounding leaves a few where several planes meet within kWeld) are
    // left out and counted; what they held is below the tolerance of every decision here.
    const Measures m = measure(leaf.poly);
    if (m.volume <= kNoVolume) {
      ++counts.empty_cells;
      counts.empty_volume += std::max(0.0, m.volume);
      continue;
    }
    out.push_back(to_cell(ctx, leaf, m, site));
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

AlignedCells aligned_cells(const GvdDiagram& gvd, const std::vector<GvdMeshObject>& objects,
                           const AlignedCellOptions& options, Progress& progress) {
  using Clock = std::chrono::steady_clock;
  if (gvd.dimension() != 3)
    throw InvalidInput("", 0, "aligned cells need a 3-D GVD (of meshes), this one is 2-D",
                       "compute the GVD of the surfaces, not of a section");
  if (objects.size() != gvd.object_names().size())
    throw InvalidInput("", 0,
                       "aligned cells got " + std::to_string(objects.size()) + " objects for a GVD of " +
                           std::to_string(gvd.object_names().size()),
                       "pass the objects the GVD was computed from, in the same order");
  Box3 box = options.box;
  if (box.empty()) {
    for (const auto& o : objects) {
      const Box3 b = o.mesh.bounding_box();
      if (!b.empty()) {
        box.extend(b.lo);
        box.extend(b.hi);
      }
    }
    if (box.empty()) throw InvalidInput("", 0, "the objects have no vertices", "give objects with triangles");
    const Vec3 e = box.hi - box.lo;
    const double grow = options.margin * std::max({e.x, e.y, e.z});
    box.lo = box.lo - Vec3{grow, grow, grow};
    box.hi = box.hi + Vec3{grow, grow, grow};
  }
  const Vec3 extent = box.hi - box.lo;
  if (!(extent.x > 0 && extent.y > 0 && extent.z > 0))
    throw InvalidInput("", 0, "the box for the aligned cells is empty or flat", "give a box with lo < hi on every axis");

  Context ctx{gvd, {box.lo, std::max({extent.x, extent.y, extent.z})}, {}, gvd.facets(), {}, {}, {}, {}, {},
              options.max_boundary_splits, kThinnest, {}, {}};
  const Vec3 side = ctx.frame.to_box(box.hi);
  ctx.thinnest = std::max(kThinnest, options.gvd_tolerance / ctx.frame.scale);

  progress.set_total_weight(1.0);
  progress.begin_stage("aligned cells: Voronoi diagram of the GVD's vertices", 0.1);
  const auto t0 = Clock::now();
  ctx.gvd_points.reserve(gvd.points().size());
  for (const Vec3& p : gvd.points()) {
    const Vec3 q = ctx.frame.to_box(p);
    ctx.gvd_points.push_back(q);
    ctx.gvd_mesh.add_vertex(q);
  }
  for (const GvdFacet& f : ctx.facets) {
    ctx.gvd_mesh.add_triangle(f.v[0], f.v[1], f.v[2]);
    ctx.facet_planes.push_back(triangle_plane(ctx.gvd_points[f.v[0]], ctx.gvd_points[f.v[1]], ctx.gvd_points[f.v[2]]));
  }
  if (ctx.gvd_mesh.num_triangles() == 0)
    throw InvalidInput("", 0, "the GVD has no facets", "compute the GVD of at least two separated objects");
  ctx.gvd_tree = std::make_unique<detail::TriangleTree>(ctx.gvd_mesh);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const SurfaceMesh& m = objects[o].mesh;
    const auto base = static_cast<std::uint32_t>(ctx.object_mesh.num_vertices());
    for (const Vec3& p : m.positions()) ctx.object_mesh.add_vertex(ctx.frame.to_box(p));
    for (const auto& t : m.triangles()) {
      ctx.object_mesh.add_triangle(base + t[0], base + t[1], base + t[2]);
      ctx.triangle_object.push_back(static_cast<std::int32_t>(o));
    }
  }
  if (ctx.object_mesh.num_triangles() > 0) ctx.object_tree = std::make_unique<detail::TriangleTree>(ctx.object_mesh);
  if (options.gvd_tolerance_leaves > 0) {
    // The octree leaf holding each facet's centroid sets what the GVD resolves there.
    ctx.facet_thinnest.resize(ctx.facets.size(), ctx.thinnest);
    for (std::size_t t = 0; t < ctx.facets.size(); ++t) {
      const GvdFacet& f = ctx.facets[t];
      const Vec3 c = (1.0 / 3.0) * (gvd.points()[f.v[0]] + gvd.points()[f.v[1]] + gvd.points()[f.v[2]]);
      const GvdQuery q = gvd.query(c);
      if (q.inside)
        ctx.facet_thinnest[t] = std::max(ctx.thinnest, options.gvd_tolerance_leaves * q.leaf_width / ctx.frame.scale);
      if ((t & 4095u) == 0) progress.throw_if_cancelled();
    }
  }
  progress.throw_if_cancelled();

  // Sites: the GVD's points strictly inside the box; of points closer than the spacing (at least
  // kSiteSpacing: nearly coincident sites would have Voronoi cells of no volume) the first by
  // index only.
  std::vector<std::uint32_t> sites;
  {
    const double spacing = std::max(kSiteSpacing, options.site_spacing / ctx.frame.scale);
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    auto cell_of = [spacing](double x) { return static_cast<std::int64_t>(std::floor(x / spacing)); };
    auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
      return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
             static_cast<std::uint64_t>(z & 0x1fffff);
    };
    for (std::uint32_t i = 0; i < ctx.gvd_points.size(); ++i) {
      const Vec3& p = ctx.gvd_points[i];
      if (!(p.x > 0 && p.y > 0 && p.z > 0 && p.x < side.x && p.y < side.y && p.z < side.z)) continue;
      const std::int64_t cx = cell_of(p.x), cy = cell_of(p.y), cz = cell_of(p.z);
      bool near = false;
      for (std::int64_t dx = -1; dx <= 1 && !near; ++dx)
        for (std::int64_t dy = -1; dy <= 1 && !near; ++dy)
          for (std::int64_t dz = -1; dz <= 1 && !near; ++dz) {
            auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (std::uint32_t j : it->second) near |= norm(ctx.gvd_points[j] - p) < spacing;
          }
      if (near) continue;
      grid[key(cx, cy, cz)].push_back(i);
      sites.push_back(i);
    }
  }
  if (sites.empty())
    throw InvalidInput("", 0, "no vertex of the GVD lies inside the box", "give a box that holds part of the GVD");

  AlignedCells result;
  result.object_names = gvd.object_names();
  auto& st = result.statistics;
  st.box = box;
  st.sites = sites.size();
  st.box_volume = extent.x * extent.y * extent.z;

  std::vector<Vec3> site_positions;
  site_positions.reserve(sites.size());
  for (std::uint32_t i : sites) site_positions.push_back(ctx.gvd_points[i]);
  // voro++ blocks of about five sites each.
  const double per_unit = std::cbrt(static_cast<double>(sites.size()) / (5.0 * side.x * side.y * side.z));
  auto blocks = [&](double len) { return std::max(1, static_cast<int>(std::lround(len * per_unit))); };
  const int bx = blocks(side.x), by = blocks(side.y), bz = blocks(side.z);
  const std::size_t threads = parallel_threads(sites.size(), options.threads);
  st.seconds_voronoi = std::chrono::duration<double>(Clock::now() - t0).count();

  progress.begin_stage("aligned cells: cutting the Voronoi cells by the GVD", 0.9);
  const auto t1 = Clock::now();
  std::vector<std::vector<AlignedCell>> per_site(sites.size());
  std::vector<Counts> per_thread(threads);
  std::vector<std::size_t> voronoi_per_thread(threads, 0);
  std::atomic<std::size_t> done{0};
  Progress per_thread_items;  // parallel_for's own count (one item per thread) is not shown
  per_thread_items.follow_cancellation_of(&progress);
  parallel_for(threads, threads, [&](std::size_t k) {
    // One container per thread: voro++'s cell computation keeps scratch space in it.
    voro::container con(0, side.x, 0, side.y, 0, side.z, bx, by, bz, false, false, false, 8);
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const Vec3& p = site_positions[i];
      con.put(static_cast<int>(i), p.x, p.y, p.z);
    }
    voro::c_loop_all loop(con);
    voro::voronoicell_neighbor cell;
    if (loop.start()) do {
        const int id = loop.pid();
        if (static_cast<std::size_t>(id) % threads != k) continue;
        if ((done.load(std::memory_order_relaxed) & 63) == 0) progress.throw_if_cancelled();
        if (con.compute_cell(cell, loop)) {
          double x, y, z;
          loop.pos(x, y, z);
          ++voronoi_per_thread[k];
          per_site[static_cast<std::size_t>(id)] =
              cells_of_site(ctx, from_voro(cell, x, y, z, site_positions, side), sites[static_cast<std::size_t>(id)],
                            per_thread[k]);
        }
        const std::size_t n = ++done;
        if (k == 0) progress.advance(static_cast<double>(n) / static_cast<double>(sites.size()));
      } while (loop.inc());
  }, per_thread_items);
  progress.throw_if_cancelled();
  Counts counts;
  for (const Counts& c : per_thread) counts.add(c);
  for (std::size_t v : voronoi_per_thread) st.voronoi_cells += v;
  st.gvd_cuts = counts.gvd_cuts;
  st.slivers_given_back = counts.slivers_given_back;
  st.merged = counts.merged;
  st.cells_of_no_volume = counts.empty_cells;
  st.volume_of_no_volume_cells = counts.empty_volume * ctx.frame.scale * ctx.frame.scale * ctx.frame.scale;
  st.rejoined = counts.rejoined;
  st.boundary_splits = counts.boundary_splits;
  st.unlabelled_by_gvd = counts.unlabelled;
  st.label_conflicts = counts.conflicts;
  for (auto& cells : per_site)
    for (AlignedCell& c : cells) result.cells.push_back(std::move(c));
  st.seconds_cells = std::chrono::duration<double>(Clock::now() - t1).count();

  std::vector<double> sphericity, volume;
  double faces = 0;
  for (const AlignedCell& c : result.cells) {
    st.cells_volume += c.volume;
    sphericity.push_back(c.sphericity);
    volume.push_back(c.volume);
    faces += static_cast<double>(c.faces.size());
    st.faces_max = std::max(st.faces_max, c.faces.size());
    st.cells_meeting_boundary += c.boundary_pieces > 0;
    st.cells_with_several_pieces += c.boundary_pieces > 1;
    st.cells_meeting_other_objects += c.other_objects > 0;
  }
  st.cells = result.cells.size();
  if (st.cells > 0) {
    st.sphericity_min = *std::min_element(sphericity.begin(), sphericity.end());
    st.sphericity_p05 = quantile(sphericity, 0.05);
    st.sphericity_median = quantile(sphericity, 0.5);
    st.sphericity_mean = std::accumulate(sphericity.begin(), sphericity.end(), 0.0) / static_cast<double>(st.cells);
    st.volume_min = *std::min_element(volume.begin(), volume.end());
    st.volume_median = quantile(volume, 0.5);
    st.volume_max = *std::max_element(volume.begin(), volume.end());
    st.faces_mean = faces / static_cast<double>(st.cells);
  }
  return result;
}

}  // namespace um
