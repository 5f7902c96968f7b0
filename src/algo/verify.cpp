#include "algo/verify.h"

#include "algo/detail/triangle_pairs.h"
#include "algo/detail/union_find.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/errors.h"

// Why not Polygon_mesh_processing::self_intersections: in CGAL 5.5 it needs a valid halfedge
// mesh (CGAL::Surface_mesh), which cannot hold the non-manifold edges and vertices a verifier
// must still judge, and there is no triangle-soup variant yet. So the same scheme is done here
// on the soup: CGAL's box_intersection_d finds the candidate pairs, and the exact Epick
// predicates decide each pair, with shared vertices/edges taken from our own indices.

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using T3 = K::Triangle_3;
using S3 = K::Segment_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

constexpr double kPi = 3.14159265358979323846;

using detail::UnionFind;

struct HalfEdge {
  std::uint64_t key;  // (min << 32) | max
  std::uint32_t face;
  std::uint8_t slot;     // the edge runs from corner slot to corner slot+1
  bool forward;          // runs min -> max
  bool operator<(const HalfEdge& o) const { return key < o.key || (key == o.key && face < o.face); }
};

std::string edge_str(std::uint64_t key) {
  return std::to_string(key >> 32) + "-" + std::to_string(key & 0xffffffffu);
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

P3 pt(const Vec3& v) { return P3(v.x, v.y, v.z); }

/// Solid angle of triangle abc seen from p (van Oosterom & Strackee), signed.
double solid_angle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  a = a - p;
  b = b - p;
  c = c - p;
  const double la = norm(a), lb = norm(b), lc = norm(c);
  const double numer = dot(a, cross(b, c));
  const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  return 2.0 * std::atan2(numer, den);
}

/// Whether two non-degenerate triangles meet other than in what they share by index.
bool triangles_intersect(const SurfaceMesh::Triangle& s, const SurfaceMesh::Triangle& t,
                         const std::vector<Vec3>& P) {
  return detail::triangles_meet({s, {P[s[0]], P[s[1]], P[s[2]]}}, {t, {P[t[0]], P[t[1]], P[t[2]]}});
}

}  // namespace

MeshCertificate certify_mesh(const SurfaceMesh& mesh, Progress& progress) {
  MeshCertificate c;
  const auto& P = mesh.positions();
  const auto& T = mesh.triangles();
  const std::size_t nf = T.size();
  c.triangles = nf;
  c.vertices = mesh.num_vertices();
  progress.set_total_weight(4.0);

  // ---- edges
  progress.begin_stage("verify: edges", 1.0);
  std::vector<HalfEdge> he;
  he.reserve(3 * nf);
  for (std::uint32_t f = 0; f < nf; ++f)
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = T[f][k], b = T[f][(k + 1) % 3];
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      he.push_back({(lo << 32) | hi, f, k, a < b});
    }
  std::sort(he.begin(), he.end());
  progress.throw_if_cancelled();

  UnionFind faces(nf), corners(3 * nf);
  std::size_t edges = 0;
  std::uint64_t first_boundary = 0, first_nm = 0, first_incons = 0;
  std::size_t first_nm_count = 0;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const std::size_t n = j - i;
    ++edges;
    if (n == 1) {
      if (c.boundary_edges++ == 0) first_boundary = he[i].key;
    } else if (n > 2) {
      if (c.non_manifold_edges++ == 0) {
        first_nm = he[i].key;
        first_nm_count = n;
      }
    } else if (he[i].forward == he[i + 1].forward) {
      if (c.inconsistent_edges++ == 0) first_incons = he[i].key;
    }
    for (std::size_t k = i + 1; k < j; ++k) {
      faces.unite(he[i].face, he[k].face);
      // Join the corners at each end of the edge: the umbrella of a vertex is connected
      // through the edges around it.
      const std::uint32_t lo = static_cast<std::uint32_t>(he[i].key >> 32);
      auto corner_of = [&](const HalfEdge& h, bool want_lo) {
        const std::uint32_t a = T[h.face][h.slot];
        const bool a_is_lo = a == lo;
        const std::uint8_t slot = (a_is_lo == want_lo) ? h.slot : static_cast<std::uint8_t>((h.slot + 1) % 3);
        return 3 * static_cast<std::size_t>(h.face) + slot;
      };
      corners.unite(corner_of(he[i], true), corner_of(he[k], true));
      corners.unite(corner_of(he[i], false), corner_of(he[k], false));
    }
    i = j;
  }
  he.clear();
  he.shrink_to_fit();
  progress.advance(1.0);

  // ---- vertices and components
  progress.begin_stage("verify: vertices", 1.0);
  std::vector<std::size_t> fan_root(P.size(), SIZE_MAX);
  std::vector<bool> vertex_nm(P.size(), false);
  std::size_t first_nm_vertex = 0;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = T[f][k];
      const std::size_t r = corners.find(3 * f + k);
      if (fan_root[v] == SIZE_MAX) fan_root[v] = r;
      else if (fan_root[v] != r && !vertex_nm[v]) {
        vertex_nm[v] = true;
        if (c.non_manifold_vertices++ == 0) first_nm_vertex = v;
      }
    }
  std::size_t used_vertices = 0;
  for (std::size_t v = 0; v < P.size(); ++v) (fan_root[v] == SIZE_MAX ? c.isolated_vertices : used_vertices)++;

  std::vector<std::size_t> comp_of(nf);
  std::vector<std::size_t> comp_first;  // first triangle of each component
  {
    std::vector<std::size_t> id(nf, SIZE_MAX);
    for (std::size_t f = 0; f < nf; ++f) {
      const std::size_t r = faces.find(f);
      if (id[r] == SIZE_MAX) {
        id[r] = comp_first.size();
        comp_first.push_back(f);
      }
      comp_of[f] = id[r];
    }
  }
  c.components = comp_first.size();
  progress.throw_if_cancelled();

  // ---- geometry per triangle
  std::vector<double> comp_volume(c.components, 0.0);
  std::vector<Box3> comp_box(c.components);
  std::vector<bool> degenerate(nf, false);
  std::size_t first_degenerate = 0;
  double min_a = 180, max_a = 0;
  const Vec3 o = P.empty() ? Vec3{} : P[0];
  for (std::size_t f = 0; f < nf; ++f) {
    const Vec3 a = P[T[f][0]], b = P[T[f][1]], d = P[T[f][2]];
    comp_volume[comp_of[f]] += dot(a - o, cross(b - o, d - o)) / 6.0;
    comp_box[comp_of[f]].extend(a);
    comp_box[comp_of[f]].extend(b);
    comp_box[comp_of[f]].extend(d);
    if (CGAL::collinear(pt(a), pt(b), pt(d))) {
      degenerate[f] = true;
      if (c.degenerate_triangles++ == 0) first_degenerate = f;
      continue;
    }
    const Vec3 q[3] = {a, b, d};
    for (int k = 0; k < 3; ++k) {
      const Vec3 u = q[(k + 1) % 3] - q[k], w = q[(k + 2) % 3] - q[k];
      const double ang = std::atan2(norm(cross(u, w)), dot(u, w)) * 180.0 / kPi;
      min_a = std::min(min_a, ang);
      max_a = std::max(max_a, ang);
    }
  }
  if (nf > c.degenerate_triangles) {
    c.min_angle_deg = min_a;
    c.max_angle_deg = max_a;
  }
  c.area = mesh.area();
  c.volume = mesh.signed_volume();
  progress.advance(1.0);

  // ---- verdicts on topology
  c.closed = nf > 0 && c.boundary_edges == 0;
  c.manifold = c.non_manifold_edges == 0 && c.non_manifold_vertices == 0;
  const long long chi = static_cast<long long>(used_vertices) - static_cast<long long>(edges) +
                        static_cast<long long>(nf);
  c.genus = static_cast<int>((2 * static_cast<long long>(c.components) - chi) / 2);

  std::vector<std::string> orientation_problems;
  if (c.closed && c.manifold && c.inconsistent_edges == 0) {
    // Nesting depth of each component among the others (see verify.h).
    c.oriented_outward = true;
    std::vector<std::vector<std::uint32_t>> comp_faces(c.components > 1 ? c.components : 0);
    if (c.components > 1)
      for (std::uint32_t f = 0; f < nf; ++f) comp_faces[comp_of[f]].push_back(f);
    for (std::size_t i = 0; i < c.components; ++i) {
      progress.throw_if_cancelled();
      // Component i is inside j when its box is inside j's box and every sampled vertex of
      // it (up to 8, spread over its triangles) has |winding number| > 1/2 with respect to j.
      // Components that cross each other (some samples in, some out) are not nested; their
      // crossing is reported as self-intersections.
      int depth = 0;
      if (c.components > 1) {
        const auto& fi = comp_faces[i];
        std::vector<Vec3> samples;
        for (std::size_t k = 0; k < 8 && k < fi.size(); ++k)
          samples.push_back(P[T[fi[k * fi.size() / std::min<std::size_t>(8, fi.size())]][k % 3]]);
        const Box3& bi = comp_box[i];
        for (std::size_t j = 0; j < c.components; ++j) {
          const Box3& b = comp_box[j];
          if (j == i || bi.lo.x < b.lo.x || bi.hi.x > b.hi.x || bi.lo.y < b.lo.y ||
              bi.hi.y > b.hi.y || bi.lo.z < b.lo.z || bi.hi.z > b.hi.z)
            continue;
          bool inside = true;
          for (const Vec3& p : samples) {
            double w = 0;
            for (std::uint32_t f : comp_faces[j]) w += solid_angle(p, P[T[f][0]], P[T[f][1]], P[T[f][2]]);
            if (!(std::abs(w) > 2 * kPi)) {  // |winding number| <= 1/2: outside
              inside = false;
              break;
            }
          }
          if (inside) ++depth;
        }
      }
      const bool want_positive = depth % 2 == 0;
      const double v = comp_volume[i];
      if (want_positive ? !(v > 0) : !(v < 0)) {
        c.oriented_outward = false;
        if (orientation_problems.size() < 5)
          orientation_problems.push_back(
              "component " + std::to_string(i) + " (first triangle " + std::to_string(comp_first[i]) +
              ") has signed volume " + num(v) +
              (depth == 0 ? ": it faces inward (triangles should be counter-clockwise seen from outside)"
                          : " but lies inside " + std::to_string(depth) +
                                " other component(s), so it should be " +
                                (want_positive ? "positive" : "negative (a cavity facing inward)")));
      }
    }
  }
  progress.throw_if_cancelled();

  // ---- self-intersections
  progress.begin_stage("verify: self-intersections", 2.0);
  {
    std::vector<Box> boxes;
    boxes.reserve(nf);
    for (std::uint32_t f = 0; f < nf; ++f) {
      if (degenerate[f]) continue;
      const P3 a = pt(P[T[f][0]]), b = pt(P[T[f][1]]), d = pt(P[T[f][2]]);
      boxes.emplace_back(a.bbox() + b.bbox() + d.bbox(), f);
    }
    std::size_t calls = 0;
    auto callback = [&](const Box& x, const Box& y) {
      if ((++calls & 0xfff) == 0) progress.throw_if_cancelled();
      std::uint32_t f = x.info(), g = y.info();
      if (triangles_intersect(T[f], T[g], P)) {
        if (f > g) std::swap(f, g);
        if (c.intersecting_pairs.size() < MeshCertificate::kMaxListedPairs)
          c.intersecting_pairs.push_back({f, g});
        ++c.self_intersecting_pairs;
      }
    };
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), callback);
    std::sort(c.intersecting_pairs.begin(), c.intersecting_pairs.end());
  }
  c.self_intersection_free = c.self_intersecting_pairs == 0;
  progress.advance(1.0);

  // ---- problems, most basic first
  auto& pr = c.problems;
  if (nf == 0) pr.push_back("empty mesh (no triangles)");
  if (c.boundary_edges)
    pr.push_back(std::to_string(c.boundary_edges) + " boundary edges (holes), first at vertices " +
                 edge_str(first_boundary));
  if (c.non_manifold_edges)
    pr.push_back(std::to_string(c.non_manifold_edges) +
                 " non-manifold edges (more than two triangles), first at vertices " +
                 edge_str(first_nm) + " with " + std::to_string(first_nm_count) + " triangles");
  if (c.non_manifold_vertices)
    pr.push_back(std::to_string(c.non_manifold_vertices) +
                 " non-manifold vertices (triangles around them form separate fans), first vertex " +
                 std::to_string(first_nm_vertex));
  if (c.inconsistent_edges)
    pr.push_back(std::to_string(c.inconsistent_edges) +
                 " edges whose two triangles run the same way (inconsistent orientation), first at "
                 "vertices " + edge_str(first_incons));
  for (auto& s : orientation_problems) pr.push_back(s);
  if (nf > 0 && !c.oriented_outward && orientation_problems.empty())
    pr.push_back("outward orientation not certified: it needs a closed, manifold, consistently "
                 "oriented mesh");
  if (c.degenerate_triangles) {
    const auto& t = T[first_degenerate];
    pr.push_back(std::to_string(c.degenerate_triangles) +
                 " degenerate (zero-area) triangles, first triangle " + std::to_string(first_degenerate) +
                 " (vertices " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
                 std::to_string(t[2]) + ")");
  }
  if (c.self_intersecting_pairs) {
    std::string s = std::to_string(c.self_intersecting_pairs) +
                    " self-intersecting triangle pairs, first triangles";
    for (std::size_t k = 0; k < std::min<std::size_t>(3, c.intersecting_pairs.size()); ++k)
      s += (k ? ", " : " ") + std::to_string(c.intersecting_pairs[k].first) + "&" +
           std::to_string(c.intersecting_pairs[k].second);
    pr.push_back(s);
  }
  return c;
}

}  // namespace um
