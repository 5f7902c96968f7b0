// Decimation and quality improvement under the guard (issue 7): the result of a certified
// input stays certified, a forest keeps its gap delta (and the test shows that without the
// guard it would not), quality rises, the shape stays within a bound, runs are deterministic
// and can be cancelled.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "algo/forest_certificate.h"
#include "algo/mesh_improve.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "ops/mesh_ops.h"
#include "test_support.h"

using namespace um;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A closed, outward surface from a map of the torus [0,1)^2 (both directions wrap).
SurfaceMesh torus_grid(int nu, int nv, const std::function<Vec3(double, double)>& f) {
  SurfaceMesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) m.add_vertex(f(double(i) / nu, double(j) / nv));
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.add_triangle(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_triangle(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  if (m.signed_volume() < 0) {
    SurfaceMesh flipped;
    for (const Vec3& p : m.positions()) flipped.add_vertex(p);
    for (const auto& t : m.triangles()) flipped.add_triangle(t[0], t[2], t[1]);
    return flipped;
  }
  return m;
}

SurfaceMesh torus(double R, double r, int nu, int nv) {
  return torus_grid(nu, nv, [=](double u, double v) {
    const double a = 2 * kPi * u, b = 2 * kPi * v;
    return Vec3{(R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a), r * std::sin(b)};
  });
}

/// A capsule along z from z0 to z1 of radius r: `rings` latitude rings on each cap, `rows` rings
/// along the cylinder, `segments` around. Few rows and many segments give the long, thin
/// triangles a tiler makes between sections far apart.
/// With `jitter` > 0 the cylinder's vertices are moved on the cylinder by up to that fraction
/// of the spacing along and around it (deterministically): bad angles on the exact surface.
SurfaceMesh capsule_mesh(double z0, double z1, double r, int rings, int rows, int segments, Vec3 offset = {0, 0, 0},
                         double jitter = 0) {
  std::uint64_t state = 987654321;
  auto random = [&]() {  // in [-1, 1)
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return 2 * (static_cast<double>(state >> 11) / 9007199254740992.0) - 1;
  };
  std::vector<std::pair<double, double>> profile;  // (z, radius), south pole excluded
  for (int k = 1; k <= rings; ++k) {
    const double t = kPi / 2 * k / rings;
    profile.push_back({z0 - r * std::cos(t), r * std::sin(t)});
  }
  for (int k = 1; k < rows; ++k) profile.push_back({z0 + (z1 - z0) * k / rows, r});
  for (int k = rings; k >= 1; --k) {
    const double t = kPi / 2 * k / rings;
    profile.push_back({z1 + r * std::cos(t), r * std::sin(t)});
  }
  SurfaceMesh m;
  const std::uint32_t south = m.add_vertex(offset + Vec3{0, 0, z0 - r});
  const double row = (z1 - z0) / rows;
  for (std::size_t k = 0; k < profile.size(); ++k)
    for (int s = 0; s < segments; ++s) {
      const auto [z, rad] = profile[k];
      const bool inner_row = k >= static_cast<std::size_t>(rings) && k + rings < profile.size();
      const double a = 2 * kPi * (s + (inner_row ? jitter * random() : 0)) / segments;
      const double zz = z + (inner_row ? jitter * row * random() : 0);
      m.add_vertex(offset + Vec3{rad * std::cos(a), rad * std::sin(a), zz});
    }
  const std::uint32_t north = m.add_vertex(offset + Vec3{0, 0, z1 + r});
  auto id = [&](std::size_t ring, int s) { return static_cast<std::uint32_t>(1 + ring * segments + (s % segments)); };
  for (int s = 0; s < segments; ++s) m.add_triangle(south, id(0, s + 1), id(0, s));
  for (std::size_t k = 0; k + 1 < profile.size(); ++k)
    for (int s = 0; s < segments; ++s) {
      m.add_triangle(id(k, s), id(k, s + 1), id(k + 1, s + 1));
      m.add_triangle(id(k, s), id(k + 1, s + 1), id(k + 1, s));
    }
  const std::size_t last = profile.size() - 1;
  for (int s = 0; s < segments; ++s) m.add_triangle(north, id(last, s), id(last, s + 1));
  return m;
}

bool certified(const SurfaceMesh& m) {
  NullProgress p;
  return certify_mesh(m, p).ok();
}

std::vector<SurfaceMesh> improved(const std::vector<const SurfaceMesh*>& in, const ImproveOptions& o,
                                  std::vector<ImprovedObject>& stats) {
  NullProgress p;
  return improve_meshes(in, o, stats, p);
}

}  // namespace

TEST(Improve, RelaxationRaisesQualityAndKeepsTheShape) {
  // Vertices moved on the cylinder by up to 0.3 of their spacing: bad angles, no fold.
  const SurfaceMesh m = capsule_mesh(0, 2, 0.5, 8, 24, 64, {0, 0, 0}, 0.3);
  NullProgress p;
  const MeshCertificate c = certify_mesh(m, p);
  ASSERT_TRUE(c.ok()) << (c.problems.empty() ? std::string() : c.problems.front());
  ImproveOptions o;
  o.iterations = 5;
  std::vector<ImprovedObject> st;
  const auto out = improved({&m}, o, st);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(st[0].improved);
  EXPECT_TRUE(certified(out[0]));
  EXPECT_EQ(out[0].num_triangles(), m.num_triangles());  // flips and moves only
  EXPECT_GT(st[0].flips + st[0].moves, 0u);
  EXPECT_GT(st[0].quality_after.mean_min_angle_deg, st[0].quality_before.mean_min_angle_deg + 5);
  EXPECT_GT(st[0].quality_after.q_mean, st[0].quality_before.q_mean);
  EXPECT_GE(st[0].quality_after.min_angle_deg, st[0].quality_before.min_angle_deg);  // moves never lower it
  EXPECT_LT(st[0].hausdorff, 0.01);
  EXPECT_NEAR(out[0].signed_volume(), m.signed_volume(), 0.02 * m.signed_volume());
}

TEST(Improve, DecimationReachesItsTargetAndStaysCertified) {
  // (Not the capsule: its cylinder is made of nearly coplanar quads, and every guard test
  // there needs exact arithmetic.)
  const SurfaceMesh m = torus(1, 0.4, 160, 64);
  ASSERT_TRUE(certified(m));
  ImproveOptions o;
  o.keep_fraction = 0.1;
  std::vector<ImprovedObject> st;
  const auto out = improved({&m}, o, st);
  EXPECT_TRUE(certified(out[0]));
  EXPECT_LE(out[0].num_triangles(), static_cast<std::size_t>(0.12 * m.num_triangles()));
  EXPECT_GT(st[0].collapses, 0u);
  EXPECT_LT(st[0].hausdorff, 0.02);
  EXPECT_NEAR(out[0].signed_volume(), m.signed_volume(), 0.02 * m.signed_volume());  // chords: -1.1 %

  // An error bound stops it earlier.
  ImproveOptions bounded = o;
  bounded.max_error = 1e-4;
  std::vector<ImprovedObject> st2;
  const auto out2 = improved({&m}, bounded, st2);
  EXPECT_GT(out2[0].num_triangles(), out[0].num_triangles());
  EXPECT_TRUE(certified(out2[0]));
}

// A rod through the hole of a torus, 0.03 from its inner wall, delta 0.02. Around the hole
// the torus is concave: coarse chords there move toward the rod, so decimating each object
// alone (no guard between objects) brings them closer than delta; with the guard the forest
// still passes.
TEST(Improve, ForestKeepsItsGapOnlyWithTheGuard) {
  const double R = 1, r = 0.4, gap = 0.03, delta = 0.02;
  const SurfaceMesh ring = torus(R, r, 128, 32);
  const SurfaceMesh rod = capsule_mesh(-0.6, 0.6, R - r - gap, 12, 24, 128);
  NullProgress p;
  ASSERT_TRUE(certified(ring));
  ASSERT_TRUE(certified(rod));
  ASSERT_TRUE(certify_forest({&ring, &rod}, delta, p).ok());
  ImproveOptions o;
  o.keep_fraction = 0.05;
  o.iterations = 2;
  std::vector<ImprovedObject> st;
  const auto free = improved({&ring, &rod}, o, st);
  const ForestCertificate unguarded = certify_forest({&free[0], &free[1]}, delta, p);
  EXPECT_FALSE(unguarded.ok()) << "the test needs a case the guard must prevent; gap " << unguarded.min_gap;

  o.delta = delta;
  const auto kept = improved({&ring, &rod}, o, st);
  const ForestCertificate guarded = certify_forest({&kept[0], &kept[1]}, delta, p);
  EXPECT_TRUE(guarded.ok()) << "gap " << guarded.min_gap;
  EXPECT_GE(guarded.min_gap, delta);
  EXPECT_GT(st[0].collapses_refused + st[1].collapses_refused + st[0].moves_refused + st[1].moves_refused, 0u);
  EXPECT_TRUE(certified(kept[0]));
  EXPECT_TRUE(certified(kept[1]));
  EXPECT_LT(kept[0].num_triangles(), ring.num_triangles() / 4);
}

// The same torus and rod remeshed coarsely: the ring's chords round the hole move toward the
// rod, so with the forest's delta the remesher must give the ring (and the rod) back their
// input surfaces and certify the forest again (issue 8: remeshed forests certified, or the
// exceptions reported).
TEST(RemeshForest, ObjectsThatComeTooCloseKeepTheirInputSurface) {
  const double R = 1, r = 0.4, gap = 0.03, delta = 0.02;
  const std::vector<NamedMesh> forest{{"ring", torus(R, r, 128, 32)}, {"rod", capsule_mesh(-0.6, 0.6, R - r - gap, 12, 24, 128)}};
  RemeshOptions o;
  o.samples = 300;
  o.lbfgs_iterations = 10;
  NullProgress p;
  ops::RemeshRun unguarded;
  const auto free = ops::remesh_run(forest, o, -1, unguarded, p);
  ASSERT_FALSE(certify_forest({&free[0].mesh, &free[1].mesh}, delta, p).ok()) << "the test needs a remesh that comes too close";
  ops::RemeshRun run;
  const auto out = ops::remesh_run(forest, o, delta, run, p);
  EXPECT_TRUE(run.forest_checked);
  EXPECT_TRUE(run.forest.ok());
  EXPECT_TRUE(certify_forest({&out[0].mesh, &out[1].mesh}, delta, p).ok());
  EXPECT_TRUE(run.objects[0].rolled_back || run.objects[1].rolled_back);
  for (std::size_t i = 0; i < 2; ++i)
    if (run.objects[i].rolled_back) EXPECT_EQ(out[i].mesh.triangles(), forest[i].mesh.triangles());
  EXPECT_NE(ops::remesh_summary(run).find("kept their input surface"), std::string::npos);
}

TEST(Improve, OpenOrNonManifoldInputIsLeftAsItWasAndSaid) {
  SurfaceMesh open = test::box_mesh({0, 0, 0}, {1, 1, 1});
  SurfaceMesh cut;
  for (const Vec3& p : open.positions()) cut.add_vertex(p);
  for (std::size_t i = 1; i < open.num_triangles(); ++i)
    cut.add_triangle(open.triangles()[i][0], open.triangles()[i][1], open.triangles()[i][2]);
  std::vector<ImprovedObject> st;
  const auto out = improved({&cut}, ImproveOptions{}, st);
  EXPECT_FALSE(st[0].improved);
  EXPECT_NE(st[0].skipped.find("not closed"), std::string::npos);
  EXPECT_EQ(out[0].triangles(), cut.triangles());
}

TEST(Improve, SameInputSameOutputAndCancellable) {
  const SurfaceMesh m = capsule_mesh(0, 1, 0.4, 8, 10, 48);
  ImproveOptions o;
  o.keep_fraction = 0.3;
  std::vector<ImprovedObject> s1, s2;
  const auto x = improved({&m}, o, s1), y = improved({&m}, o, s2);
  EXPECT_EQ(x[0].positions(), y[0].positions());
  EXPECT_EQ(x[0].triangles(), y[0].triangles());

  Progress cancelled;
  cancelled.cancel();
  std::vector<ImprovedObject> s3;
  EXPECT_THROW(improve_meshes({&m}, o, s3, cancelled), Cancelled);
}
