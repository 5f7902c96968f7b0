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
