// Geodesic patches: on a sphere the patch is a spherical cap (area, boundary, and the volume of
// the cap closed by its base disc match the formulas), a radius past the far pole takes the
// whole surface exactly, a flat disc has area pi r^2 and no volume, the patch stays on the
// clicked component, and bad input is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "algo/geodesic_patch.h"
#include "implicit_mesh.h"

using namespace um;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The triangle of `m` whose centroid is nearest `p`.
std::uint32_t triangle_near(const SurfaceMesh& m, Vec3 p) {
  std::uint32_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::uint32_t t = 0; t < m.num_triangles(); ++t) {
    const auto& c = m.triangles()[t];
    const Vec3 g = (1.0 / 3.0) * (m.positions()[c[0]] + m.positions()[c[1]] + m.positions()[c[2]]);
    const double d = norm(g - p);
    if (d < best_d) best_d = d, best = t;
  }
  return best;
}

/// A flat square [0, s]^2 at z = 0 of n x n cells, two triangles each, facing +z.
SurfaceMesh square(double s, int n) {
  SurfaceMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.add_vertex({s * i / n, s * j / n, 0});
  auto v = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.add_triangle(v(i, j), v(i + 1, j), v(i + 1, j + 1));
      m.add_triangle(v(i, j), v(i + 1, j + 1), v(i, j + 1));
    }
  return m;
}

}  // namespace

TEST(GeodesicPatch, SphericalCapMatchesTheFormulas) {
  const double R = 1.0;
  const SurfaceMesh sphere = test::icosphere(5, R);  // 20,480 triangles
  const Vec3 pole{0, 0, R};
  const std::uint32_t t = triangle_near(sphere, pole);
  for (double r : {0.3, 0.8, 1.5}) {
    const GeodesicPatch p = geodesic_patch(sphere, t, pole, r);
    const double area = 2 * kPi * R * R * (1 - std::cos(r / R));
    const double h = R * (1 - std::cos(r / R));
    const double cap = kPi * h * h * (3 * R - h) / 3;
    const double circle = 2 * kPi * R * std::sin(r / R);
    EXPECT_NEAR(p.area, area, 0.005 * area) << r;
    EXPECT_NEAR(p.volume, cap, 0.01 * cap) << r;
    EXPECT_NEAR(p.boundary_length, circle, 0.005 * circle) << r;
    EXPECT_EQ(p.boundary_loops, 1u) << r;
    EXPECT_FALSE(p.whole_component);
    // Within the radius the distance is the arc length (the mesh's chords are a little shorter);
    // beyond it, more than the radius or not computed.
    for (std::uint32_t v = 0; v < sphere.num_vertices(); v += 97) {
      const Vec3 x = sphere.positions()[v];
      const double arc = R * std::acos(std::clamp(dot(x, pole) / (R * R), -1.0, 1.0));
      if (arc < r - 0.01) EXPECT_NEAR(p.distance[v], arc, 0.005 * R) << v;
      if (arc > r + 0.01) EXPECT_GT(p.distance[v], r) << v;
    }
  }
}

TEST(GeodesicPatch, RadiusPastTheFarPoleTakesTheWholeSurface) {
  const SurfaceMesh sphere = test::icosphere(4, 2.0);
  const GeodesicPatch p = geodesic_patch(sphere, 17, sphere.positions()[sphere.triangles()[17][0]], 100.0);
  EXPECT_TRUE(p.whole_component);
  EXPECT_EQ(p.boundary_loops, 0u);
  EXPECT_EQ(p.triangles.size(), sphere.num_triangles());
  EXPECT_NEAR(p.area, sphere.area(), 1e-9 * sphere.area());
  EXPECT_NEAR(p.volume, sphere.signed_volume(), 1e-9 * sphere.signed_volume());
}

TEST(GeodesicPatch, FlatDiscHasAreaPiRSquaredAndNoVolume) {
  const SurfaceMesh plane = square(4.0, 80);
  const Vec3 centre{2.013, 1.987, 0};
  const double r = 1.2;
  const GeodesicPatch p = geodesic_patch(plane, triangle_near(plane, centre), centre, r);
  EXPECT_NEAR(p.area, kPi * r * r, 0.005 * kPi * r * r);
  EXPECT_NEAR(p.volume, 0.0, 1e-9);
  EXPECT_NEAR(p.boundary_length, 2 * kPi * r, 0.005 * 2 * kPi * r);
  // Flat: the geodesic distance is the straight one, exactly; past the radius, not computed.
  for (std::uint32_t v = 0; v < plane.num_vertices(); v += 7) {
    const double straight = norm(plane.positions()[v] - centre);
    if (straight < r) EXPECT_NEAR(p.distance[v], straight, 1e-9) << v;
    if (straight > r) EXPECT_GT(p.distance[v], r) << v;
  }
}

TEST(GeodesicPatch, StaysOnTheClickedComponent) {
  SurfaceMesh two = test::icosphere(3, 1.0);
  const SurfaceMesh other = test::icosphere(3, 1.0);
  const auto offset = static_cast<std::uint32_t>(two.num_vertices());
  for (const Vec3& q : other.positions()) two.add_vertex(q + Vec3{1.5, 0, 0});  // overlapping in space
  for (const auto& c : other.triangles()) two.add_triangle(c[0] + offset, c[1] + offset, c[2] + offset);
  const Vec3 at = two.positions()[two.triangles()[0][0]];
  const GeodesicPatch p = geodesic_patch(two, 0, at, 100.0);
  EXPECT_TRUE(p.whole_component);
  EXPECT_EQ(p.triangles.size(), other.num_triangles());  // half of the triangles
  for (std::uint32_t v = offset; v < two.num_vertices(); ++v) EXPECT_TRUE(std::isinf(p.distance[v]));
  EXPECT_NEAR(p.area, other.area(), 1e-9 * other.area());
}

TEST(GeodesicPatch, BadInputIsRefused) {
  const SurfaceMesh sphere = test::icosphere(2, 1.0);
  EXPECT_THROW(geodesic_patch(sphere, static_cast<std::uint32_t>(sphere.num_triangles()), {0, 0, 1}, 0.5),
               std::invalid_argument);
  EXPECT_THROW(geodesic_patch(sphere, 0, {0, 0, 1}, 0.0), std::invalid_argument);
  EXPECT_THROW(geodesic_patch(sphere, 0, {0, 0, 1}, -1.0), std::invalid_argument);
}
