#pragma once
// Closed, manifold, outward test surfaces: boxes, and surfaces from implicit functions (inside where f < 0) by
// marching tetrahedra on a cubic grid: each cube is cut into the six tetrahedra around its main
// diagonal, so neighbouring cubes share their faces' triangulations and the surface is
// watertight. Grid values that fall exactly on the level are nudged outward, so no surface
// vertex sits on a grid node.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <vector>

#include "model/surface_mesh.h"

namespace um::test {

/// An axis-aligned box as a closed, outward mesh of 12 triangles.
inline SurfaceMesh box_mesh(Vec3 lo, Vec3 hi) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i) m.add_vertex({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.add_triangle(q[0], q[1], q[2]);
    m.add_triangle(q[0], q[2], q[3]);
  }
  return m;
}

/// The same closed manifold mesh with every component's triangles turned to agree with their
/// neighbours and face outward (positive volume per component).
inline SurfaceMesh consistently_oriented(const SurfaceMesh& in) {
  auto tris = in.triangles();
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> by_edge;
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) by_edge[std::minmax(tris[t][k], tris[t][(k + 1) % 3])].push_back(t);
  auto has_directed = [&](std::size_t t, std::uint32_t a, std::uint32_t b) {
    for (int k = 0; k < 3; ++k)
      if (tris[t][k] == a && tris[t][(k + 1) % 3] == b) return true;
    return false;
  };
  std::vector<int> component(tris.size(), -1);
  int components = 0;
  for (std::size_t seed = 0; seed < tris.size(); ++seed) {
    if (component[seed] >= 0) continue;
    std::vector<std::size_t> stack{seed}, members;
    component[seed] = components;
    while (!stack.empty()) {
      const std::size_t t = stack.back();
      stack.pop_back();
      members.push_back(t);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = tris[t][k], b = tris[t][(k + 1) % 3];
        for (std::size_t o : by_edge[std::minmax(a, b)]) {
          if (o == t || component[o] >= 0) continue;
          if (has_directed(o, a, b)) std::swap(tris[o][1], tris[o][2]);
          component[o] = components;
          stack.push_back(o);
        }
      }
    }
    double volume = 0;
    const auto& P = in.positions();
    for (std::size_t t : members) volume += dot(P[tris[t][0]], cross(P[tris[t][1]], P[tris[t][2]]));
    if (volume < 0)
      for (std::size_t t : members) std::swap(tris[t][1], tris[t][2]);
    ++components;
  }
  SurfaceMesh out;
  for (const Vec3& p : in.positions()) out.add_vertex(p);
  for (const auto& t : tris) out.add_triangle(t[0], t[1], t[2]);
  return out;
}

inline SurfaceMesh implicit_mesh(const std::function<double(Vec3)>& f, Vec3 lo, Vec3 hi, double h) {
  const int nx = static_cast<int>(std::ceil((hi.x - lo.x) / h)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y - lo.y) / h)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z - lo.z) / h)) + 1;
  auto node = [&](int i, int j, int k) { return (static_cast<long>(k) * ny + j) * nx + i; };
  auto at = [&](long n) {
    const int i = static_cast<int>(n % nx), j = static_cast<int>((n / nx) % ny), k = static_cast<int>(n / (static_cast<long>(nx) * ny));
    return Vec3{lo.x + i * h, lo.y + j * h, lo.z + k * h};
  };
  std::vector<double> value(static_cast<std::size_t>(nx) * ny * nz);
  for (long n = 0; n < static_cast<long>(value.size()); ++n) {
    double v = f(at(n));
    if (v == 0) v = 1e-12;
    value[n] = v;
  }
  SurfaceMesh mesh;
  std::map<std::pair<long, long>, std::uint32_t> on_edge;
  auto crossing = [&](long a, long b) {
    const auto key = std::minmax(a, b);
    auto it = on_edge.find(key);
    if (it != on_edge.end()) return it->second;
    const double t = value[a] / (value[a] - value[b]);
    const Vec3 p = at(a) + t * (at(b) - at(a));
    const std::uint32_t id = mesh.add_vertex(p);
    on_edge.emplace(key, id);
    return id;
  };
  auto add_oriented = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, Vec3 inside, Vec3 outside) {
    const auto& P = mesh.positions();
    const Vec3 n = cross(P[b] - P[a], P[c] - P[a]);
    if (dot(n, outside - inside) >= 0) mesh.add_triangle(a, b, c);
    else mesh.add_triangle(a, c, b);
  };
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i)
        for (const auto& perm : perms) {
          std::array<int, 3> c{i, j, k};
          std::array<long, 4> t;
          t[0] = node(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[perm[s]];
            t[s + 1] = node(c[0], c[1], c[2]);
          }
          std::vector<long> in, out;
          for (long n : t) (value[n] < 0 ? in : out).push_back(n);
          if (in.empty() || out.empty()) continue;
          const Vec3 pin = at(in[0]), pout = at(out[0]);
          if (in.size() == 1 || out.size() == 1) {
            const long apex = in.size() == 1 ? in[0] : out[0];
            const std::vector<long>& rest = in.size() == 1 ? out : in;
            add_oriented(crossing(apex, rest[0]), crossing(apex, rest[1]), crossing(apex, rest[2]), pin, pout);
          } else {
            const std::uint32_t a = crossing(in[0], out[0]), b = crossing(in[0], out[1]);
            const std::uint32_t c2 = crossing(in[1], out[1]), d = crossing(in[1], out[0]);
            add_oriented(a, b, c2, pin, pout);
            add_oriented(a, c2, d, pin, pout);
          }
        }
  return consistently_oriented(mesh);
}

/// Distance from p to the segment ab.
inline double distance_to_segment(Vec3 p, Vec3 a, Vec3 b) {
  const Vec3 ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return norm(p - (a + t * ab));
}

/// A capsule (a cylinder with hemispherical ends) of radius r around the segment ab.
inline std::function<double(Vec3)> capsule(Vec3 a, Vec3 b, double r) {
  return [=](Vec3 p) { return distance_to_segment(p, a, b) - r; };
}

}  // namespace um::test
