// Repair of meshes made elsewhere (issue 7): a corpus ordered by how broken it is, from a clean
// mesh (nothing to do) through soups, noise, holes, flips, bow-ties, fins and flat pieces to a
// self-intersection, then the broken neuropil meshes of the Kinney mesh tools, which must all
// certify afterwards (and keep their area and volume).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include "algo/mesh_repair.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "implicit_mesh.h"
#include "test_support.h"

using namespace um;

namespace {

/// The unit sphere: an octahedron split `levels` times, vertices pushed onto the sphere. Unlike
/// marching tetrahedra it has no tiny edges, so a soup of it can be welded unambiguously.
SurfaceMesh ball(int levels = 4) {
  std::vector<Vec3> P = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::array<std::uint32_t, 3>> T = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                                 {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const Vec3 m = 0.5 * (P[a] + P[b]);
      P.push_back((1.0 / norm(m)) * m);
      return mid[key] = static_cast<std::uint32_t>(P.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> next;
    for (const auto& t : T) {
      const std::uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    T.swap(next);
  }
  SurfaceMesh m;
  for (const Vec3& p : P) m.add_vertex(p);
  for (const auto& t : T) m.add_triangle(t[0], t[1], t[2]);
  return m;
}

SurfaceMesh repaired(const SurfaceMesh& m, RepairReport& r, RepairOptions o = {}) {
  NullProgress p;
  return repair_mesh(m, o, r, p);
}

/// Every triangle with its own three vertices (what STL-like exports and a006.mesh look like).
SurfaceMesh soup_of(const SurfaceMesh& m, double noise = 0) {
  SurfaceMesh s;
  std::uint64_t state = 12345;
  auto jitter = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return noise * (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5);
  };
  for (const auto& t : m.triangles()) {
    std::uint32_t c[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = m.positions()[t[k]];
      c[k] = s.add_vertex({p.x + jitter(), p.y + jitter(), p.z + jitter()});
    }
    s.add_triangle(c[0], c[1], c[2]);
  }
  return s;
}

SurfaceMesh without_triangles(const SurfaceMesh& m, const std::function<bool(std::size_t)>& drop) {
  SurfaceMesh s;
  for (const Vec3& p : m.positions()) s.add_vertex(p);
  for (std::size_t i = 0; i < m.num_triangles(); ++i)
    if (!drop(i)) s.add_triangle(m.triangles()[i][0], m.triangles()[i][1], m.triangles()[i][2]);
  return s;
}

SurfaceMesh with_flipped(const SurfaceMesh& m, const std::function<bool(std::size_t)>& flip) {
  SurfaceMesh s;
  for (const Vec3& p : m.positions()) s.add_vertex(p);
  for (std::size_t i = 0; i < m.num_triangles(); ++i) {
    const auto& t = m.triangles()[i];
    if (flip(i)) s.add_triangle(t[0], t[2], t[1]);
    else s.add_triangle(t[0], t[1], t[2]);
  }
  return s;
}

}  // namespace

TEST(Repair, CleanMeshIsLeftAsItIs) {
  const SurfaceMesh m = ball();
  RepairReport r;
  const SurfaceMesh out = repaired(m, r);
  ASSERT_TRUE(r.before.ok());
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.actions.empty()) << r.actions.front();
  EXPECT_EQ(out.num_triangles(), m.num_triangles());
  EXPECT_DOUBLE_EQ(out.area(), m.area());
  EXPECT_NEAR(out.signed_volume(), m.signed_volume(), 1e-12);
}

/// The shortest edge: the soups below are only unambiguous when it is far above the weld distance.
double shortest_edge(const SurfaceMesh& m) {
  double e = 1e300;
  for (const auto& t : m.triangles())
    for (int k = 0; k < 3; ++k) e = std::min(e, norm(m.positions()[t[k]] - m.positions()[t[(k + 1) % 3]]));
  return e;
}

TEST(Repair, TriangleSoupIsWelded) {
  const SurfaceMesh m = ball();
  ASSERT_GT(shortest_edge(m), 1e-2);  // the default weld distance here is 1e-6 x 3.5
  RepairReport r;
  const SurfaceMesh out = repaired(soup_of(m), r);
  EXPECT_FALSE(r.before.ok());
  EXPECT_TRUE(r.ok()) << (r.after.problems.empty() ? "" : r.after.problems.front());
  EXPECT_EQ(r.vertices_welded, 3 * m.num_triangles() - m.num_vertices());
  EXPECT_EQ(out.num_vertices(), m.num_vertices());
  EXPECT_EQ(out.num_triangles(), m.num_triangles());
  EXPECT_NEAR(out.signed_volume(), m.signed_volume(), 1e-12);
}

TEST(Repair, FloatNoiseBelowTheMergeDistanceIsWelded) {
  const SurfaceMesh m = ball();
  RepairReport r;
  const SurfaceMesh out = repaired(soup_of(m, 1e-7), r);  // the default weld distance is 3.5e-6
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(out.num_vertices(), m.num_vertices());
  EXPECT_NEAR(out.area(), m.area(), 1e-5 * m.area());
}

TEST(Repair, HolesAreFilledFollowingTheSurface) {
  const SurfaceMesh m = ball();
  // A cap of triangles around +z cut away: one hole.
  auto in_cap = [&](std::size_t i) {
    const auto& t = m.triangles()[i];
    for (int k = 0; k < 3; ++k)
      if (m.positions()[t[k]].z < 0.8) return false;
    return true;
  };
  const SurfaceMesh holed = without_triangles(m, in_cap);
  ASSERT_LT(holed.num_triangles(), m.num_triangles());
  RepairReport r;
  const SurfaceMesh out = repaired(holed, r);
  EXPECT_TRUE(r.ok()) << (r.after.problems.empty() ? "" : r.after.problems.front());
  EXPECT_EQ(r.holes_found, 1u);
  EXPECT_EQ(r.holes_filled, 1u);
  EXPECT_GT(r.hole_triangles_added, 0u);
  // A faired patch bulges like the cap it replaces: the volume comes back within 1 %.
  EXPECT_NEAR(out.signed_volume(), m.signed_volume(), 0.01 * m.signed_volume());
}

TEST(Repair, FlippedTrianglesAndInsideOutMeshesFaceOutward) {
  const SurfaceMesh m = ball();
  for (bool all : {false, true}) {
    RepairReport r;
    const SurfaceMesh out = repaired(with_flipped(m, [&](std::size_t i) { return all || i % 7 == 3; }), r);
    EXPECT_TRUE(r.ok()) << all;
    EXPECT_GT(r.triangles_reoriented, 0u);
    EXPECT_NEAR(out.signed_volume(), m.signed_volume(), 1e-12) << all;
  }
}

TEST(Repair, BowTieVertexIsSplit) {
  // Two boxes sharing one corner vertex: a non-manifold vertex.
  SurfaceMesh a = test::box_mesh({0, 0, 0}, {1, 1, 1});
  const SurfaceMesh b = test::box_mesh({1, 1, 1}, {2, 2, 2});
  std::vector<std::uint32_t> index(b.num_vertices());
  for (std::size_t i = 0; i < b.num_vertices(); ++i)
    index[i] = i == 0 ? 7 : a.add_vertex(b.positions()[i]);  // b's corner 0 is a's corner 7
  for (const auto& t : b.triangles()) a.add_triangle(index[t[0]], index[t[1]], index[t[2]]);
  RepairReport r;
  const SurfaceMesh out = repaired(a, r);
  EXPECT_FALSE(r.before.manifold);
  EXPECT_EQ(r.vertices_welded, 0u);
  EXPECT_EQ(r.vertices_split, 1u);  // one copy of the corner per fan
  EXPECT_TRUE(r.after.manifold);
  EXPECT_TRUE(r.after.closed);
  EXPECT_EQ(r.after.components, 2u);
  EXPECT_NEAR(out.signed_volume(), 2.0, 1e-12);
}

TEST(Repair, RepeatedTrianglesAndFinsGo) {
  SurfaceMesh m = test::box_mesh({0, 0, 0}, {1, 1, 1});
  m.add_triangle(m.triangles()[0][0], m.triangles()[0][1], m.triangles()[0][2]);  // repeated
  const Vec3 tip{0.5, 0.5, 3};
  const std::uint32_t t = m.add_vertex(tip);
  m.add_triangle(0, 1, t);  // a fin on an edge: both sides
  m.add_triangle(1, 0, t);
  RepairReport r;
  const SurfaceMesh out = repaired(m, r);
  EXPECT_EQ(r.duplicate_triangles_removed, 3u);  // the repeat, and both sides of the fin
  EXPECT_TRUE(r.ok()) << (r.after.problems.empty() ? "" : r.after.problems.front());
  EXPECT_EQ(out.num_triangles(), 12u);
  EXPECT_NEAR(out.signed_volume(), 1.0, 1e-12);
}

TEST(Repair, FlatPiecesAreRemovedAndSaid) {
  SurfaceMesh m = test::box_mesh({0, 0, 0}, {1, 1, 1});
  const std::uint32_t a = m.add_vertex({3, 0, 0}), b = m.add_vertex({4, 0, 0}), c = m.add_vertex({3, 1, 0});
  m.add_triangle(a, b, c);  // a lone triangle: no volume however it is closed
  RepairReport r;
  const SurfaceMesh out = repaired(m, r);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.flat_components_removed, 1u);
  EXPECT_EQ(out.num_triangles(), 12u);

  SurfaceMesh lone;
  lone.add_vertex({0, 0, 0});
  lone.add_vertex({1, 0, 0});
  lone.add_vertex({0, 1, 0});
  lone.add_triangle(0, 1, 2);
  RepairReport r2;
  EXPECT_EQ(repaired(lone, r2).num_triangles(), 0u);
  EXPECT_FALSE(r2.ok());
  ASSERT_FALSE(r2.remaining.empty());
  EXPECT_NE(r2.remaining.front().find("flat pieces only"), std::string::npos);
}

TEST(Repair, SelfIntersectionIsCutOutAndRefilled) {
  SurfaceMesh m = ball();
  // Push the vertex nearest +x through the ball: its star pierces the far side.
  std::size_t v = 0;
  for (std::size_t i = 1; i < m.num_vertices(); ++i)
    if (m.positions()[i].x > m.positions()[v].x) v = i;
  m.positions()[v] = {-1.3, m.positions()[v].y, m.positions()[v].z};
  RepairReport r;
  const SurfaceMesh out = repaired(m, r);
  EXPECT_FALSE(r.before.self_intersection_free);
  EXPECT_GT(r.self_intersecting_pairs_found, 0u);
  EXPECT_TRUE(r.ok()) << (r.after.problems.empty() ? "" : r.after.problems.front());
  EXPECT_NEAR(out.signed_volume(), ball().signed_volume(), 0.05 * ball().signed_volume());
}

TEST(Repair, SameInputSameOutputAndCancellable) {
  SurfaceMesh m = soup_of(without_triangles(ball(), [](std::size_t i) { return i % 97 == 5; }), 1e-7);
  RepairReport r1, r2;
  const SurfaceMesh a = repaired(m, r1), b = repaired(m, r2);
  ASSERT_EQ(a.num_triangles(), b.num_triangles());
  EXPECT_EQ(a.positions(), b.positions());
  EXPECT_EQ(a.triangles(), b.triangles());
  EXPECT_TRUE(r1.ok());

  Progress cancelled;
  cancelled.cancel();
  RepairReport r3;
  EXPECT_THROW(repair_mesh(m, RepairOptions{}, r3, cancelled), Cancelled);
}

// The broken meshes of mcellteam/mesh_tools (meshheal, meshfuse): soups, float-noise cracks,
// bow-ties, self-intersections. Every one certifies after repair, with the area and volume of
// the input (nothing real is cut away), and the meshes meshheal "healed" (which still
// self-intersect) certify too.
TEST(RepairReal, KinneyBrokenMeshesCertify) {
  const auto root = test::shared_data() / "meshes/neuropil_kinney";
  UM_REQUIRE_PATH(root);
  const char* files[] = {"meshheal/a001.mesh", "meshheal/a003.mesh", "meshheal/a004.mesh", "meshheal/a006.mesh",
                         "meshheal/a023.mesh", "meshheal/d000.mesh", "meshfuse/g.mesh", "meshheal/a001_healed.mesh",
                         "meshheal/a004_healed.mesh"};
  for (const char* f : files) {
    if (!std::filesystem::exists(root / f)) continue;
    const auto meshes = read_meshes(root / f);
    ASSERT_EQ(meshes.size(), 1u) << f;
    RepairReport r;
    const SurfaceMesh out = repaired(meshes[0].mesh, r);
    EXPECT_FALSE(r.before.ok()) << f;
    EXPECT_TRUE(r.ok()) << f << ": " << (r.after.problems.empty() ? "" : r.after.problems.front());
    // Cutting out a fold loses the area counted twice in it (a003: 0.6 %); the volume stays.
    EXPECT_NEAR(out.area(), meshes[0].mesh.area(), 0.01 * meshes[0].mesh.area()) << f;
    EXPECT_NEAR(std::abs(out.signed_volume()), std::abs(meshes[0].mesh.signed_volume()),
                0.002 * std::abs(meshes[0].mesh.signed_volume()))
        << f;
  }
  // meshheal's a003 "healed" file is its error log: read, it is refused with file and line.
  if (std::filesystem::exists(root / "meshheal/a003_healed.mesh"))
    EXPECT_THROW(read_meshes(root / "meshheal/a003_healed.mesh"), InvalidInput);
}
