// Mesh certification: good meshes pass, each constructed defect is found and named.
#include <chrono>
#include <cmath>

#include "algo/forest_certificate.h"
#include "algo/mesh_quality.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "implicit_mesh.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace um;

namespace {

bool mentions(const MeshCertificate& c, const std::string& word) {
  for (const auto& p : c.problems)
    if (p.find(word) != std::string::npos) return true;
  return false;
}

std::string all_problems(const MeshCertificate& c) {
  std::string s;
  for (const auto& p : c.problems) s += p + "; ";
  return s;
}

/// The unit right tetrahedron of the format examples, scaled and shifted, outward (CCW).
void add_tetra(SurfaceMesh& m, Vec3 o = {}, double s = 1.0, bool inward = false) {
  const std::uint32_t a = m.add_vertex(o), b = m.add_vertex(o + s * Vec3{1, 0, 0}),
                      c = m.add_vertex(o + s * Vec3{0, 1, 0}), d = m.add_vertex(o + s * Vec3{0, 0, 1});
  const std::uint32_t F[4][3] = {{a, c, b}, {a, b, d}, {a, d, c}, {b, c, d}};
  for (auto& f : F) inward ? m.add_triangle(f[0], f[2], f[1]) : m.add_triangle(f[0], f[1], f[2]);
}

SurfaceMesh tetra() {
  SurfaceMesh m;
  add_tetra(m);
  return m;
}

/// Octahedron with vertices on the axes, outward.
SurfaceMesh octahedron() {
  SurfaceMesh m;
  const Vec3 V[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (auto v : V) m.add_vertex(v);
  const std::uint32_t F[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                 {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (auto& f : F) m.add_triangle(f[0], f[1], f[2]);
  return m;
}

SurfaceMesh from(const SurfaceMesh& base, std::vector<SurfaceMesh::Triangle> tris) {
  SurfaceMesh m;
  for (auto p : base.positions()) m.add_vertex(p);
  for (auto t : tris) m.add_triangle(t[0], t[1], t[2]);
  return m;
}

MeshCertificate certify(const SurfaceMesh& m) {
  Progress p;
  return certify_mesh(m, p);
}

}  // namespace

TEST(Verify, TetraAndOctahedronPass) {
  const auto c = certify(tetra());
  EXPECT_TRUE(c.ok()) << all_problems(c);
  EXPECT_TRUE(c.problems.empty());
  EXPECT_EQ(c.genus, 0);
  EXPECT_EQ(c.components, 1u);
  EXPECT_NEAR(c.volume, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(c.min_angle_deg, 45.0, 1e-9);
  EXPECT_NEAR(c.max_angle_deg, 90.0, 1e-9);
  const auto o = certify(octahedron());
  EXPECT_TRUE(o.ok()) << all_problems(o);
  EXPECT_NEAR(o.volume, 4.0 / 3.0, 1e-14);
}

TEST(Verify, TetraExampleInAllFourFormatsPasses) {
  // The shared examples are the unit right tetrahedron: volume exactly 1/6 (not 1/6 * 0.001).
  const auto dir = test::shared_docs() / "format-examples" / "mesh";
  UM_REQUIRE_PATH(dir);
  for (const char* f : {"tetra.off", "tetra.obj", "tetra.ply", "tetra.stl"}) {
    const auto ms = read_meshes(dir / f);
    ASSERT_EQ(ms.size(), 1u);
    const auto c = certify(ms[0].mesh);
    EXPECT_TRUE(c.ok()) << f << ": " << all_problems(c);
    EXPECT_NEAR(c.volume, 1.0 / 6.0, 1e-15) << f;
    EXPECT_NEAR(c.area, 1.5 + std::sqrt(3.0) / 2.0, 1e-14) << f;
  }
}

TEST(Verify, HoleGivesBoundaryEdges) {
  auto t = octahedron().triangles();
  t.erase(t.begin() + 3);
  const auto c = certify(from(octahedron(), t));
  EXPECT_FALSE(c.closed);
  EXPECT_FALSE(c.ok());
  EXPECT_EQ(c.boundary_edges, 3u);
  EXPECT_FALSE(c.oriented_outward);
  EXPECT_TRUE(mentions(c, "3 boundary edges")) << all_problems(c);
}

TEST(Verify, FlippedTriangleIsInconsistent) {
  auto t = octahedron().triangles();
  std::swap(t[2][1], t[2][2]);
  const auto c = certify(from(octahedron(), t));
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.inconsistent_edges, 3u);
  EXPECT_FALSE(c.oriented_outward);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "inconsistent orientation")) << all_problems(c);
}

TEST(Verify, FinGivesNonManifoldEdge) {
  SurfaceMesh m = octahedron();
  const auto v = m.add_vertex({0.5, 0.5, -0.5});  // outside, on a third sheet at edge 0-2
  m.add_triangle(0, 2, v);
  const auto c = certify(m);
  EXPECT_EQ(c.non_manifold_edges, 1u);
  EXPECT_EQ(c.boundary_edges, 2u);
  EXPECT_FALSE(c.manifold);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "non-manifold edges")) << all_problems(c);
  EXPECT_TRUE(mentions(c, "0-2")) << all_problems(c);
}

TEST(Verify, BowTieGivesNonManifoldVertex) {
  // Two closed cones (tetrahedra) sharing only the apex, on opposite sides of it.
  SurfaceMesh m = tetra();
  const auto b = m.add_vertex({-1, 0, 0}), c = m.add_vertex({0, -1, 0}), d = m.add_vertex({0, 0, -1});
  // Point reflection reverses orientation, so the faces are reversed too.
  m.add_triangle(0, b, c);
  m.add_triangle(0, d, b);
  m.add_triangle(0, c, d);
  m.add_triangle(b, d, c);
  const auto r = certify(m);
  EXPECT_TRUE(r.closed);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.self_intersecting_pairs, 0u);
  EXPECT_FALSE(r.manifold);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(mentions(r, "non-manifold vertices")) << all_problems(r);
  EXPECT_TRUE(mentions(r, "first vertex 0")) << all_problems(r);
}

TEST(Verify, InterpenetratingTetrahedraSelfIntersect) {
  SurfaceMesh m;
  add_tetra(m);
  add_tetra(m, {0.2, 0.2, 0.2});
  const auto c = certify(m);
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.components, 2u);
  EXPECT_GT(c.self_intersecting_pairs, 0u);
  EXPECT_FALSE(c.self_intersection_free);
  EXPECT_FALSE(c.intersecting_pairs.empty());
  for (auto [f, g] : c.intersecting_pairs) EXPECT_TRUE(f < 4 && g >= 4);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "self-intersecting")) << all_problems(c);
  // Apart, they pass; touching only along a shared face plane would not.
  SurfaceMesh apart;
  add_tetra(apart);
  add_tetra(apart, {3, 0, 0});
  EXPECT_TRUE(certify(apart).ok());
}

TEST(Verify, CoplanarOverlapAcrossASharedEdgeIsAnIntersection) {
  // A "folded-back" pair: two triangles on one edge, both on the same side, in one plane.
  SurfaceMesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0.3, 1, 0});
  m.add_vertex({0.6, 1, 0});
  m.add_triangle(0, 1, 2);
  m.add_triangle(1, 0, 3);
  const auto c = certify(m);
  EXPECT_EQ(c.self_intersecting_pairs, 1u);
}

TEST(Verify, InwardOrientationIsFlagged) {
  SurfaceMesh m;
  add_tetra(m, {}, 1.0, true);
  const auto c = certify(m);
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.inconsistent_edges, 0u);
  EXPECT_LT(c.volume, 0);
  EXPECT_FALSE(c.oriented_outward);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "faces inward")) << all_problems(c);
}

TEST(Verify, NestedCavityMustFaceInward) {
  // A hollow shell: the inner wall faces the cavity (negative volume) and is accepted.
  SurfaceMesh hollow;
  add_tetra(hollow, {}, 10.0);
  add_tetra(hollow, {1, 1, 1}, 1.0, true);
  const auto c = certify(hollow);
  EXPECT_TRUE(c.oriented_outward) << all_problems(c);
  EXPECT_TRUE(c.ok()) << all_problems(c);
  // An inner wall facing outward is not.
  SurfaceMesh wrong;
  add_tetra(wrong, {}, 10.0);
  add_tetra(wrong, {1, 1, 1}, 1.0, false);
  const auto w = certify(wrong);
  EXPECT_FALSE(w.oriented_outward);
  EXPECT_TRUE(mentions(w, "inside 1 other")) << all_problems(w);
}

TEST(Verify, DegenerateTriangleIsCounted) {
  // Split the edge 1-2 of the tetra at its midpoint m on one side only and close the slit
  // with the zero-area triangle (m, 1, 2): closed, manifold, consistently oriented.
  SurfaceMesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0, 1, 0});
  m.add_vertex({0, 0, 1});
  const auto mid = m.add_vertex({0.5, 0.5, 0});
  m.add_triangle(0, 2, 1);
  m.add_triangle(0, 1, 3);
  m.add_triangle(0, 3, 2);
  m.add_triangle(1, mid, 3);
  m.add_triangle(mid, 2, 3);
  m.add_triangle(mid, 1, 2);
  const auto c = certify(m);
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.inconsistent_edges, 0u);
  EXPECT_EQ(c.degenerate_triangles, 1u);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "1 degenerate (zero-area) triangles, first triangle 5")) << all_problems(c);
}

TEST(Verify, EmptyMeshFails) {
  const auto c = certify(SurfaceMesh{});
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(mentions(c, "empty"));
}

TEST(Verify, CancellationThrows) {
  Progress p;
  p.cancel();
  EXPECT_THROW(certify_mesh(octahedron(), p), Cancelled);
}

// The watertight shared meshes. Expected values are those on which this verifier and the
// independent shared/tools/meshcheck agree (meshcheck 1.0, run by hand 2026-12-13): all are
// closed, manifold, consistently oriented with positive volume; camel (20 pairs), fish (12) and
// octopus (264) are not free of self-intersections in both tools, so they fail certification.
// Genus per Euler summed over components (octopus has 4 components, chi = 8).
TEST(Verify, WatertightSharedMeshes) {
  const auto dir = test::shared_data() / "meshes" / "watertight";
  UM_REQUIRE_PATH(dir);
  struct Expect {
    const char* name;
    std::size_t triangles, components;
    int genus;
    std::size_t self_pairs;
    double volume;
  };
  const Expect E[] = {
      {"camel", 19536, 1, 0, 20, 0.046755745103},     {"elk", 10388, 1, 1, 0, 429313.22197},
      {"fish", 49956, 1, 0, 12, 155748.252797},       {"gargoyle", 20000, 1, 0, 0, 0.0286742294737},
      {"genus3", 13312, 1, 3, 0, 0.0919559942182},    {"high_genus", 3328, 1, 3, 0, 132.798308233},
      {"octopus", 33872, 4, 0, 264, 0.0121027749446}, {"rocker-arm", 20088, 1, 1, 0, 0.0425136262657},
  };
  for (const auto& e : E) {
    SCOPED_TRACE(e.name);
    const auto ms = read_meshes(dir / (std::string(e.name) + ".off"));
    ASSERT_EQ(ms.size(), 1u);
    const auto t0 = std::chrono::steady_clock::now();
    const auto c = certify(ms[0].mesh);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(secs, 5.0);
    EXPECT_EQ(c.triangles, e.triangles);
    EXPECT_TRUE(c.closed);
    EXPECT_TRUE(c.manifold);
    EXPECT_TRUE(c.oriented_outward) << all_problems(c);
    EXPECT_EQ(c.degenerate_triangles, 0u);
    EXPECT_EQ(c.components, e.components);
    EXPECT_EQ(c.genus, e.genus);
    EXPECT_EQ(c.self_intersecting_pairs, e.self_pairs);
    EXPECT_EQ(c.ok(), e.self_pairs == 0) << all_problems(c);
    EXPECT_NEAR(c.volume, e.volume, 1e-9 * std::abs(e.volume));
  }
}

// Quality figures against hand values: an equilateral triangle is perfect in every measure;
// the right isosceles triangle has angles 45/45/90 and r_i = (2 - sqrt 2) / 2, r_c = sqrt 2 / 2.
TEST(MeshQuality, EquilateralAndRightIsosceles) {
  SurfaceMesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0.5, std::sqrt(3.0) / 2, 0});
  m.add_triangle(0, 1, 2);
  MeshQuality q = measure_quality(m);
  EXPECT_EQ(q.triangles, 1u);
  EXPECT_NEAR(q.min_angle_deg, 60, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 60, 1e-9);
  EXPECT_NEAR(q.q_min, 1, 1e-12);
  EXPECT_NEAR(q.ratio_max, 1, 1e-12);
  EXPECT_DOUBLE_EQ(q.fraction_ratio_at_most[0], 1.0);

  SurfaceMesh r;
  r.add_vertex({0, 0, 0});
  r.add_vertex({1, 0, 0});
  r.add_vertex({0, 1, 0});
  r.add_vertex({5, 5, 5});
  r.add_vertex({5, 5, 5});  // a zero-area triangle: counted apart
  r.add_triangle(0, 1, 2);
  r.add_triangle(3, 4, 0);
  q = measure_quality(r);
  EXPECT_EQ(q.triangles, 1u);
  EXPECT_EQ(q.degenerate, 1u);
  const double inradius = (2 - std::sqrt(2.0)) / 2, circumradius = std::sqrt(2.0) / 2;
  EXPECT_NEAR(q.min_angle_deg, 45, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 90, 1e-9);
  EXPECT_NEAR(q.ratio_max, circumradius / (2 * inradius), 1e-12);
  EXPECT_NEAR(q.q_min, 6 / std::sqrt(3.0) * inradius / std::sqrt(2.0), 1e-12);
}

using test::box_mesh;

// The forest certificate: the gap between two boxes is measured exactly, an overlap is counted
// as intersecting triangle pairs, a box inside another is delta away from its walls, and the
// verdict follows delta with the 1 % tolerance.
TEST(ForestCertificate, GapsIntersectionsAndNesting) {
  Progress p;
  const SurfaceMesh a = box_mesh({0, 0, 0}, {1, 1, 1});
  const SurfaceMesh b = box_mesh({1.03, 0.2, 0.2}, {2, 0.8, 0.8});  // 0.03 from a
  const SurfaceMesh c = box_mesh({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5});  // overlaps a
  const SurfaceMesh d = box_mesh({0.3, 0.3, 0.3}, {0.7, 0.7, 0.7});  // inside a, 0.3 from its walls
  ForestCertificate f = certify_forest({&a, &b}, 0.02, p);
  EXPECT_TRUE(f.ok());
  EXPECT_EQ(f.neighbouring_pairs, 0u);  // boxes 0.03 apart do not come within 0.02
  f = certify_forest({&a, &b}, 0.05, p);
  EXPECT_FALSE(f.ok());
  ASSERT_EQ(f.failing.size(), 1u);
  EXPECT_NEAR(f.failing[0].min_gap, 0.03, 1e-12);
  EXPECT_EQ(f.failing[0].intersecting_pairs, 0u);
  f = certify_forest({&a, &b}, 0.0302, p);  // within 1 % of delta passes
  EXPECT_TRUE(f.ok());
  f = certify_forest({&a, &c}, 0.01, p);
  EXPECT_FALSE(f.ok());
  EXPECT_EQ(f.intersecting_object_pairs, 1u);
  EXPECT_GT(f.intersecting_triangle_pairs, 0u);
  EXPECT_EQ(f.min_gap, 0);
  f = certify_forest({&a, &c}, 0, p);  // delta 0: only intersections fail, and their gap is 0
  EXPECT_FALSE(f.ok());
  EXPECT_EQ(f.min_gap, 0);
  f = certify_forest({&a, &d}, 0.25, p);
  EXPECT_TRUE(f.ok());
  f = certify_forest({&a, &d}, 0.35, p);
  ASSERT_EQ(f.failing.size(), 1u);
  EXPECT_NEAR(f.failing[0].min_gap, 0.3, 1e-12);
  // Boxes turned 45 degrees, facing sides 0.03 apart: their triangles' boxes overlap, so pairs
  // 0.03 apart are measured with delta 0.02, but not every pair beyond delta is: the gap is
  // reported as "at least delta", not as a number that could be too large (the certificate
  // said 0.0288 on a forest whose true gap meshcheck measured as 0.0245).
  auto turned = [](SurfaceMesh m, double shift) {
    for (Vec3& q : m.positions()) q = Vec3{(q.x - q.y) / std::sqrt(2.0) + shift, (q.x + q.y) / std::sqrt(2.0) + shift, q.z};
    return m;
  };
  const SurfaceMesh e = turned(box_mesh({0, 0, 0}, {1, 1, 1}), 0), g = turned(box_mesh({1.03, 0, 0}, {2, 1, 1}), 0);
  f = certify_forest({&e, &g}, 0.02, p);
  EXPECT_TRUE(f.ok());
  EXPECT_GT(f.neighbouring_pairs, 0u);
  EXPECT_TRUE(std::isinf(f.min_gap)) << f.min_gap;
  f = certify_forest({&e, &g}, 0.05, p);
  ASSERT_EQ(f.failing.size(), 1u);
  EXPECT_NEAR(f.min_gap, 0.03, 1e-12);
}
