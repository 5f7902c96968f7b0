#include "algo/geodesic_patch.h"

#include <CGAL/Surface_mesh_shortest_path.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "algo/detail/cgal_surface_mesh.h"

namespace um {
namespace {

using detail::CgalPoint;
using detail::CgalSurfaceMesh;
using ShortestPaths =
    CGAL::Surface_mesh_shortest_path<CGAL::Surface_mesh_shortest_path_traits<detail::CgalKernel, CgalSurfaceMesh>>;

double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return dot(a, cross(b, c)); }

/// The triangles sharing an edge with another, from `seed`: its connected component.
std::vector<std::uint32_t> component_of(const SurfaceMesh& mesh, std::uint32_t seed) {
  const auto& tris = mesh.triangles();
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> by_edge;
  by_edge.reserve(3 * tris.size());
  auto key = [](std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  };
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int e = 0; e < 3; ++e) by_edge[key(tris[t][e], tris[t][(e + 1) % 3])].push_back(t);
  std::vector<char> seen(tris.size(), 0);
  std::vector<std::uint32_t> out{seed}, stack{seed};
  seen[seed] = 1;
  while (!stack.empty()) {
    const std::uint32_t t = stack.back();
    stack.pop_back();
    for (int e = 0; e < 3; ++e)
      for (std::uint32_t n : by_edge[key(tris[t][e], tris[t][(e + 1) % 3])])
        if (!seen[n]) seen[n] = 1, out.push_back(n), stack.push_back(n);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Where a clipped polygon's corner comes from: a mesh vertex, or a crossing on an edge.
struct CornerKey {
  std::uint32_t a, b;  // a == b: the vertex a; else the edge (a < b)
  bool operator<(const CornerKey& o) const { return a != o.a ? a < o.a : b < o.b; }
  bool operator==(const CornerKey& o) const { return a == o.a && b == o.b; }
};

}  // namespace

std::pair<std::uint32_t, Vec3> nearest_triangle(const SurfaceMesh& mesh, Vec3 point) {
  if (mesh.num_triangles() == 0) throw std::invalid_argument("nearest_triangle: the mesh has no triangles");
  const auto& P = mesh.positions();
  std::pair<std::uint32_t, Vec3> best{0, {}};
  double best_d = std::numeric_limits<double>::infinity();
  for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t) {
    const auto& c = mesh.triangles()[t];
    const Vec3 q = closest_point_on_triangle(point, P[c[0]], P[c[1]], P[c[2]]);
    const double d = norm(q - point);
    if (d < best_d) best_d = d, best = {t, q};
  }
  return best;
}

GeodesicPatch geodesic_patch(const SurfaceMesh& mesh, std::uint32_t triangle, Vec3 point, double radius) {
  if (triangle >= mesh.num_triangles()) throw std::invalid_argument("geodesic_patch: no such triangle");
  if (!(radius > 0)) throw std::invalid_argument("geodesic_patch: the radius must be positive");
  const auto& P = mesh.positions();
  const auto& T = mesh.triangles();
  GeodesicPatch patch;
  patch.distance.assign(P.size(), std::numeric_limits<double>::infinity());

  // The component, with local vertex numbers, and the point inserted into its triangle: its
  // barycentric coordinates kept a little inside, so that no split triangle is degenerate.
  // A path no longer than the radius stays inside the ball of that radius around the source:
  // only the component's triangles meeting the ball matter (their distances are exact; the
  // rest is farther than the radius).
  std::vector<std::uint32_t> faces;
  for (std::uint32_t f : component_of(mesh, triangle)) {
    const Vec3 p = closest_point_on_triangle(point, P[T[f][0]], P[T[f][1]], P[T[f][2]]);
    if (f == triangle || norm(p - point) <= radius * (1 + 1e-9)) faces.push_back(f);
  }
  std::vector<std::uint32_t> local(P.size(), UINT32_MAX), global;
  for (std::uint32_t f : faces)
    for (std::uint32_t v : T[f])
      if (local[v] == UINT32_MAX) local[v] = static_cast<std::uint32_t>(global.size()), global.push_back(v);
  const Vec3 a = P[T[triangle][0]], b = P[T[triangle][1]], c = P[T[triangle][2]];
  const Vec3 q = closest_point_on_triangle(point, a, b, c);
  const Vec3 n = cross(b - a, c - a);
  const double n2 = dot(n, n);
  if (!(n2 > 0)) throw std::invalid_argument("geodesic_patch: the clicked triangle has no area");
  double w[3] = {dot(cross(c - b, q - b), n) / n2, dot(cross(a - c, q - c), n) / n2, 0};
  w[2] = 1 - w[0] - w[1];
  constexpr double kInside = 1e-3;
  double sum = 0;
  for (double& x : w) x = std::max(x, kInside), sum += x;
  for (double& x : w) x /= sum;
  const Vec3 source = w[0] * a + w[1] * b + w[2] * c;

  CgalSurfaceMesh cm;
  for (std::uint32_t g : global) cm.add_vertex(CgalPoint(P[g].x, P[g].y, P[g].z));
  const auto s = cm.add_vertex(CgalPoint(source.x, source.y, source.z));
  const std::uint32_t source_local = static_cast<std::uint32_t>(global.size());
  // The local triangles (the clicked one as three around the source), each with its mesh triangle.
  std::vector<std::array<std::uint32_t, 3>> tris;
  std::vector<std::uint32_t> origin;
  for (std::uint32_t f : faces) {
    const std::array<std::uint32_t, 3> t{local[T[f][0]], local[T[f][1]], local[T[f][2]]};
    if (f == triangle) {
      for (int e = 0; e < 3; ++e) tris.push_back({t[e], t[(e + 1) % 3], source_local}), origin.push_back(f);
    } else {
      tris.push_back(t), origin.push_back(f);
    }
  }
  for (const auto& t : tris)
    if (cm.add_face(CgalSurfaceMesh::Vertex_index(t[0]), CgalSurfaceMesh::Vertex_index(t[1]),
                    CgalSurfaceMesh::Vertex_index(t[2])) == CgalSurfaceMesh::null_face())
      throw std::invalid_argument("geodesic_patch: the surface is not an edge-manifold triangle mesh here");
  ShortestPaths paths(cm);
  paths.add_source_point(s);
  paths.build_sequence_tree();
  std::vector<double> d(global.size() + 1);
  for (std::uint32_t v = 0; v < d.size(); ++v) {
    const double x = paths.shortest_distance_to_source_points(CgalSurfaceMesh::Vertex_index(v)).first;
    d[v] = x >= 0 ? x : std::numeric_limits<double>::infinity();  // -1: not reached
  }
  for (std::uint32_t v = 0; v < global.size(); ++v) patch.distance[global[v]] = d[v];

  // No distance exactly on the radius: then every isoline point lies inside an edge, shared by
  // exactly the two triangles of that edge, and the loops close.
  for (bool again = true; again;) {
    again = false;
    for (double x : d)
      if (x == radius) {
        radius = std::nextafter(radius, std::numeric_limits<double>::infinity());
        again = true;
        break;
      }
  }
  std::vector<Vec3> pos(d.size());
  for (std::uint32_t v = 0; v < global.size(); ++v) pos[v] = P[global[v]];
  pos[source_local] = source;

  // Each triangle cut to {d < radius}; the isoline segment it leaves, from where the polygon
  // exits to where it enters again (the patch on its left, seen from outside).
  struct Segment {
    CornerKey from, to;
    Vec3 p, q;
  };
  std::map<CornerKey, Segment> segment_from;
  std::vector<char> touched(T.size(), 0);
  bool reaches_all = true;
  for (std::size_t k = 0; k < tris.size(); ++k) {
    const auto& t = tris[k];
    std::vector<Vec3> poly;
    std::vector<CornerKey> keys;
    std::vector<char> crossing;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t u = t[e], v = t[(e + 1) % 3];
      const bool in_u = d[u] < radius, in_v = d[v] < radius;
      if (in_u) poly.push_back(pos[u]), keys.push_back({u, u}), crossing.push_back(0);
      if (in_u != in_v) {
        const double f = (radius - d[u]) / (d[v] - d[u]);
        poly.push_back(pos[u] + f * (pos[v] - pos[u]));
        keys.push_back({std::min(u, v), std::max(u, v)});
        crossing.push_back(in_u ? 1 : 2);  // 1: the polygon leaves the patch here, 2: comes back
      }
      if (!in_u) reaches_all = false;
    }
    if (poly.size() < 3) continue;
    touched[origin[k]] = 1;
    for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
      patch.area += 0.5 * norm(cross(poly[i] - poly[0], poly[i + 1] - poly[0]));
      patch.volume += det3(poly[0], poly[i], poly[i + 1]) / 6.0;
    }
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const std::size_t j = (i + 1) % poly.size();
      if (crossing[i] == 1 && crossing[j] == 2) segment_from[keys[i]] = {keys[i], keys[j], poly[i], poly[j]};
    }
  }
  for (std::uint32_t f = 0; f < T.size(); ++f)
    if (touched[f]) patch.triangles.push_back(f);
  patch.whole_component = reaches_all;

  // Close each boundary loop by a fan to its centroid, oriented against the loop.
  while (!segment_from.empty()) {
    std::vector<Segment> loop;
    CornerKey at = segment_from.begin()->first;
    for (auto it = segment_from.find(at); it != segment_from.end(); it = segment_from.find(at)) {
      loop.push_back(it->second);
      at = it->second.to;
      segment_from.erase(it);
    }
    Vec3 centre{0, 0, 0};
    double length = 0;
    for (const Segment& g : loop) {
      const double l = norm(g.q - g.p);
      centre = centre + (0.5 * l) * (g.p + g.q);
      length += l;
    }
    centre = length > 0 ? (1.0 / length) * centre : loop.front().p;
    for (const Segment& g : loop) patch.volume += det3(centre, g.q, g.p) / 6.0;
    patch.boundary_length += length;
    ++patch.boundary_loops;
  }
  return patch;
}

}  // namespace um
