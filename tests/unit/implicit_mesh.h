#pragma once
// Closed, manifold, outward test surfaces: boxes, and surfaces of implicit functions (inside
// where f < 0) sampled on a cubic grid.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <vector>

#include "algo/isosurface.h"
#include "model/surface_mesh.h"
#include "model/volume.h"

namespace um::test {

/// An icosahedron subdivided `levels` times, its vertices on the sphere of radius r.
inline SurfaceMesh icosphere(int levels, double r) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v{{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                      {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f{{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                              {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                              {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                              {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(0.5 * (v[a] + v[b]));
      return mid[key] = static_cast<std::uint32_t>(v.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> g;
    for (const auto& c : f) {
      const std::uint32_t ab = middle(c[0], c[1]), bc = middle(c[1], c[2]), ca = middle(c[2], c[0]);
      g.push_back({c[0], ab, ca});
      g.push_back({c[1], bc, ab});
      g.push_back({c[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f = std::move(g);
  }
  SurfaceMesh m;
  for (const Vec3& p : v) m.add_vertex((r / norm(p)) * p);
  for (const auto& c : f) m.add_triangle(c[0], c[1], c[2]);
  return m;
}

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

/// A volume holding f at every h from lo, up to hi (or past it to the next sample: `cover`).
inline ScalarVolume field_volume(const std::function<double(Vec3)>& f, Vec3 lo, Vec3 hi, double h, bool cover = false) {
  auto count = [&](double extent) {
    return static_cast<int>(cover ? std::ceil(extent / h) : std::floor(extent / h)) + 1;
  };
  ScalarVolume v;
  v.origin = lo;
  v.spacing = {h, h, h};
  v.dims = {count(hi.x - lo.x), count(hi.y - lo.y), count(hi.z - lo.z)};
  v.values.resize(v.num_samples());
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i) v.values[v.index(i, j, k)] = static_cast<float>(f(v.point(i, j, k)));
  return v;
}

/// The surface f = 0 (inside where f < 0) sampled every h over lo..hi, by the engine's marching
/// tetrahedra (algo/isosurface.h): closed where the grid contains it, manifold, outward.
inline SurfaceMesh implicit_mesh(const std::function<double(Vec3)>& f, Vec3 lo, Vec3 hi, double h) {
  IsosurfaceOptions o;
  o.close_at_boundary = false;
  o.threads = 1;
  Progress progress;
  return extract_isosurface(field_volume(f, lo, hi, h, true), o, progress).mesh;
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
