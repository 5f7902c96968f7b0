// z-only separation of a forest: objects whose regions on adjacent sections overlap intersect
// between the sections after tiling; separated, they must not, and each must stay a certified
// mesh that reproduces its contours exactly.
#include <cmath>
#include <functional>

#include "algo/contour_reproduction.h"
#include "algo/forest_certificate.h"
#include "algo/forest_separation.h"
#include "algo/tiler.h"
#include "algo/verify.h"
#include "test_support.h"

using namespace um;

namespace {

void add_contour(Section& sec, const std::string& name, std::vector<Vec2> pts) {
  Contour c;
  c.name = name;
  c.points = std::move(pts);
  sec.contours.push_back(c);
}

std::vector<Vec2> rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// g on sections 1-3, y on sections 3-5; on section 3 they are 2δ apart, but y's region on
// section 4 reaches back over g's on section 3, so y's surface between 3 and 4 crosses g's cap.
/// Sections 1..n, 0.05 thick; `fill(k, add)` adds section k's contours with add(name, points).
using AddContour = std::function<void(const std::string&, std::vector<Vec2>)>;
Series five_sections(const std::function<void(int, const AddContour&)>& fill) {
  Series s;
  for (int k = 1; k <= 5; ++k) {
    Section sec;
    sec.index = k;
    sec.thickness = 0.05;
    fill(k, [&](const std::string& name, std::vector<Vec2> pts) { add_contour(sec, name, std::move(pts)); });
    s.sections.push_back(sec);
  }
  apply_reconstruct_z_rule(s);
  return s;
}

Series staircase(double delta, double apart_on_shared = 2.0) {
  return five_sections([&](int k, const AddContour& add) {
    if (k <= 3) add("g", rect(0, 0, 1, 1));
    if (k == 3) add("y", rect(1 + apart_on_shared * delta, 0, 2, 1));
    if (k >= 4) add("y", rect(0.05, 0.1, 1.5, 0.9));
  });
}

/// Each mesh (named g and y) still certifies on its own and reproduces its contours.
void expect_each_certified(const std::vector<SurfaceMesh>& meshes, const Series& s) {
  Progress p;
  const char* names[] = {"g", "y"};
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const MeshCertificate c = certify_mesh(meshes[i], p);
    EXPECT_TRUE(c.ok()) << names[i] << ": " << (c.problems.empty() ? "" : c.problems.front());
    const ContourReproduction rep = check_contour_reproduction(meshes[i], s, names[i], {}, p);
    EXPECT_TRUE(rep.ok()) << names[i] << ": " << (rep.problems.empty() ? "" : rep.problems.front());
  }
}

/// Tiles g and y, separates them with gap delta, and returns the forest certificate after.
ForestCertificate separate_and_certify(const Series& s, double delta, std::vector<SurfaceMesh>& meshes) {
  Progress p;
  meshes.clear();
  for (const char* name : {"g", "y"}) meshes.push_back(tile_object(s, name, {}, p).mesh);
  SeparationOptions o;
  o.delta = delta;
  for (const Section& sec : s.sections) o.planes.push_back(sec.z);
  separate_forest(meshes, o, p);
  return certify_forest({&meshes[0], &meshes[1]}, delta, p);
}

}  // namespace

TEST(Separation, OverlapOnAdjacentSectionsIsRemoved) {
  const double delta = 0.01;
  const Series s = staircase(delta);
  Progress p;
  std::vector<SurfaceMesh> meshes;
  for (const char* name : {"g", "y"}) {
    const TiledObject t = tile_object(s, name, {}, p);
    ASSERT_FALSE(t.failed) << t.failure;
    meshes.push_back(t.mesh);
  }
  const ForestCertificate before = certify_forest({&meshes[0], &meshes[1]}, delta, p);
  ASSERT_GT(before.intersecting_triangle_pairs, 0u) << "the fixture must intersect before";

  SeparationOptions o;
  o.delta = delta;
  for (const Section& sec : s.sections) o.planes.push_back(sec.z);
  const SeparationReport r = separate_forest(meshes, o, p);
  EXPECT_GT(r.zone_pairs, 0u);
  EXPECT_GT(r.vertices_lowered + r.vertices_raised, 0u);

  const ForestCertificate after = certify_forest({&meshes[0], &meshes[1]}, delta, p);
  EXPECT_EQ(after.intersecting_triangle_pairs, 0u);
  // Contours 2δ apart on the shared section leave room for the full gap (measured 0.019).
  EXPECT_GE(after.min_gap, 0.99 * delta);
  expect_each_certified(meshes, s);
}

// The tight case curation leaves: contours only just δ apart on the shared section. Near the
// section, y's surface climbs from its contour over g's region below; it must leave the contour
// steeply enough to stay δ from g's contour edge (the first version stopped refining once the
// footprints were δ/2 apart and left 0.58-0.99 δ on real series, and 0.986 δ here).
TEST(Separation, ContoursJustDeltaApartKeepTheFullGap) {
  const double delta = 0.01;
  const Series s = staircase(delta, 1.0001);
  std::vector<SurfaceMesh> meshes;
  const ForestCertificate after = separate_and_certify(s, delta, meshes);
  EXPECT_EQ(after.intersecting_triangle_pairs, 0u);
  EXPECT_GE(after.min_gap, 0.99 * delta);
  expect_each_certified(meshes, s);
}

// g ends on section 3 after a wider section 2 that reaches under the start of y, whose first
// contour is just δ from g's on section 3: g's surface leans under y's end cap.
TEST(Separation, SurfaceUnderTheStartOfAnotherObjectKeepsTheFullGap) {
  const double delta = 0.01;
  const Series s = five_sections([&](int k, const AddContour& add) {
    if (k <= 2) add("g", rect(0, 0, 1.5, 1));
    if (k == 3) add("g", rect(0, 0, 1, 1));
    if (k >= 3) add("y", rect(1 + 1.0001 * delta, 0, 2, 1));
  });
  Progress p;
  std::vector<SurfaceMesh> meshes;
  for (const char* name : {"g", "y"}) meshes.push_back(tile_object(s, name, {}, p).mesh);
  const ForestCertificate before = certify_forest({&meshes[0], &meshes[1]}, delta, p);
  ASSERT_LT(before.min_gap, 0.99 * delta) << "the fixture must be too close before";
  const ForestCertificate after = separate_and_certify(s, delta, meshes);
  EXPECT_EQ(after.intersecting_triangle_pairs, 0u);
  EXPECT_GE(after.min_gap, 0.99 * delta);
  expect_each_certified(meshes, s);
}

TEST(Separation, ApartObjectsAreLeftAlone) {
  const double delta = 0.01;
  Series s;
  for (int k = 1; k <= 3; ++k) {
    Section sec;
    sec.index = k;
    for (const auto& [name, x] : {std::pair<const char*, double>{"a", 0.0}, {"b", 1.5}}) {
      Contour c;
      c.name = name;
      c.points = rect(x, 0, x + 1, 1);
      sec.contours.push_back(c);
    }
    s.sections.push_back(sec);
  }
  apply_reconstruct_z_rule(s);
  Progress p;
  std::vector<SurfaceMesh> meshes;
  for (const char* name : {"a", "b"}) meshes.push_back(tile_object(s, name, {}, p).mesh);
  const std::vector<Vec3> before = meshes[0].positions();
  SeparationOptions o;
  o.delta = delta;
  for (const Section& sec : s.sections) o.planes.push_back(sec.z);
  const SeparationReport r = separate_forest(meshes, o, p);
  EXPECT_EQ(r.zone_pairs, 0u);
  EXPECT_EQ(meshes[0].positions(), before);
}

TEST(Separation, SameMeshesOnOneAndTwoThreads) {
  // The split decisions, the pieces of split pairs and the clamps run on every core; the zone's
  // order, hence every split and vertex, must not depend on the number of threads. A staircase
  // pair plus a second pair beside it across the slabs.
  const double delta = 0.01;
  const Series s = five_sections([&](int k, const AddContour& add) {
    if (k <= 3) add("g", rect(0, 0, 1, 1));
    if (k == 3) add("y", rect(1 + 2 * delta, 0, 2, 1));
    if (k >= 4) add("y", rect(0.05, 0.1, 1.5, 0.9));
    if (k >= 2) add("h", rect(2.1 + 0.2 * (k % 2), 0, 3, 1));
    if (k <= 4) add("i", rect(3 + 2 * delta, 0.1 * (k % 3), 4, 1));
  });
  std::vector<std::vector<SurfaceMesh>> runs;
  std::vector<SeparationReport> reports;
  for (std::size_t threads : {1u, 2u}) {
    Progress p;
    std::vector<SurfaceMesh> meshes;
    for (const char* name : {"g", "y", "h", "i"}) meshes.push_back(tile_object(s, name, {}, p).mesh);
    SeparationOptions o;
    o.delta = delta;
    o.threads = threads;
    for (const Section& sec : s.sections) o.planes.push_back(sec.z);
    reports.push_back(separate_forest(meshes, o, p));
    runs.push_back(std::move(meshes));
  }
  ASSERT_GT(reports[0].edges_split, 0u) << "the corpus must make the separation split";
  EXPECT_EQ(reports[0].edges_split, reports[1].edges_split);
  EXPECT_EQ(reports[0].vertices_lowered, reports[1].vertices_lowered);
  for (std::size_t m = 0; m < runs[0].size(); ++m) {
    EXPECT_EQ(runs[0][m].positions(), runs[1][m].positions()) << "mesh " << m;
    EXPECT_EQ(runs[0][m].triangles(), runs[1][m].triangles()) << "mesh " << m;
  }
}
