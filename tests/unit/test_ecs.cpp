// The extracellular space and the tetrahedral meshes (issue 7): the ECS of boxes inside,
// across and outside the box tiles the box with the clipped objects (volumes add up to
// rounding), carries a region per box face and per object wall, and certifies; the packed
// phantom bundle does the same within 0.1 %; tetgen (a separate program) meshes the ECS and
// the objects with their regions and markers, and input it would reject is explained first.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "algo/ecs.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "ops/reconstruct.h"
#include "ops/simulation_mesh.h"
#include "io/readers.h"
#include "test_support.h"

using namespace um;

namespace {

bool certified(const SurfaceMesh& m) {
  NullProgress p;
  return certify_mesh(m, p).ok();
}

bool have_tetgen() { return std::system("command -v tetgen > /dev/null 2>&1") == 0; }

std::vector<NamedMesh> three_boxes() {
  return {{"inside", test::box_mesh({1, 1, 1}, {2, 2, 2})},
          {"across", test::box_mesh({2.5, 1, 1}, {4.5, 2, 2})},   // the box ends at x = 4
          {"outside", test::box_mesh({6, 6, 6}, {7, 7, 7})}};
}

const EcsBox kBox{{0, 0, 0}, {4, 3, 3}};

}  // namespace

TEST(Ecs, TilesTheBoxWithTheClippedObjects) {
  const auto objects = three_boxes();
  NullProgress p;
  const EcsResult r = extracellular_space({&objects[0].mesh, &objects[1].mesh, &objects[2].mesh}, kBox, p);
  EXPECT_TRUE(certified(r.ecs));
  ASSERT_EQ(r.clipped.size(), 2u);
  EXPECT_EQ(r.object_of, (std::vector<int>{0, 1}));
  EXPECT_EQ(r.outside, (std::vector<int>{2}));
  for (const auto& c : r.clipped) EXPECT_TRUE(certified(c));
  EXPECT_NEAR(r.clipped[0].signed_volume(), 1.0, 1e-12);
  EXPECT_NEAR(r.clipped[1].signed_volume(), 1.5, 1e-12);  // x from 2.5 to 4
  EXPECT_NEAR(r.ecs_volume, 36 - 2.5, 1e-12);
  EXPECT_LT(r.volume_mismatch(), 1e-12);
  // Regions: all six box faces and both walls; the cut of "across" lies on the x+ face.
  const std::set<std::int32_t> regions(r.ecs_region.begin(), r.ecs_region.end());
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(regions.count(f)) << ecs_box_face_names()[f];
  EXPECT_TRUE(regions.count(kEcsFirstWall + 0));
  EXPECT_TRUE(regions.count(kEcsFirstWall + 1));
  EXPECT_FALSE(regions.count(kEcsFirstWall + 2));
  const std::set<std::int32_t> cut(r.clipped_region[1].begin(), r.clipped_region[1].end());
  EXPECT_EQ(cut, (std::set<std::int32_t>{0, 1 + 1}));  // own surface and the x+ face
  EXPECT_EQ(r.ecs_region.size(), r.ecs.num_triangles());
}

TEST(Ecs, BadBoxAndFlatContactAreExplained) {
  const auto objects = three_boxes();
  NullProgress p;
  EXPECT_THROW(extracellular_space({&objects[0].mesh}, EcsBox{{1, 0, 0}, {0, 1, 1}}, p), InvalidInput);
  // An object face on the box face: coplanar pieces, refused with what to do.
  try {
    extracellular_space({&objects[0].mesh}, EcsBox{{0, 0, 0}, {2, 3, 3}}, p);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("move the box"), std::string::npos) << e.what();
  }
}

TEST(Ecs, BoxTextReadsBackAndBadTextIsExplained) {
  const EcsBox box{{0.1, -2, 1e-7}, {1.0 / 3, 5, 2.5}};
  const EcsBox back = ops::parse_ecs_box(ops::ecs_box_text(box));
  EXPECT_EQ(back.lo.x, box.lo.x);
  EXPECT_EQ(back.lo.z, box.lo.z);
  EXPECT_EQ(back.hi.x, box.hi.x);
  EXPECT_EQ(ops::parse_ecs_box(" 1, 2,3,4,5 ,6").hi.z, 6);
  for (const char* bad : {"1,2,3,4,5", "1,2,3,4,5,6,7", "1,2,x,4,5,6", "1,2,3,4,5,6cm", ""}) {
    try {
      ops::parse_ecs_box(bad);
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("six numbers"), std::string::npos) << e.what();
    }
  }
}

TEST(Ecs, BoxAroundHoldsEveryObjectWithItsMargin) {
  const auto objects = three_boxes();
  const EcsBox box = ops::box_around(objects, 0.02);
  const double diagonal = std::sqrt(3 * 6.0 * 6.0);  // (1,1,1)..(7,7,7)
  EXPECT_NEAR(box.lo.x, 1 - 0.02 * diagonal, 1e-12);
  EXPECT_NEAR(box.hi.z, 7 + 0.02 * diagonal, 1e-12);
  // Nothing touches a face, so the space is built with no object cut.
  NullProgress p;
  const ops::EcsRun run = ops::ecs_run(objects, box, p);
  EXPECT_TRUE(run.ok());
  EXPECT_EQ(run.result.clipped.size(), 3u);
  EXPECT_TRUE(run.result.outside.empty());
}

TEST(Ecs, PointInsideThinObject) {
  const SurfaceMesh slab = test::box_mesh({0, 0, 0}, {10, 10, 0.01});
  const Vec3 q = point_inside(slab);
  EXPECT_TRUE(contains_point(slab, q));
  EXPECT_GT(q.z, 0);
  EXPECT_LT(q.z, 0.01);
}

// The bundled phantom reconstructed as a forest: the ECS of a packed bundle of neurites.
TEST(EcsReal, PackedPhantomBundleTilesTheBox) {
  const auto path = test::source_dir() / "sample_data/phantom/phantom.ser";
  UM_REQUIRE_PATH(path);
  NullProgress p;
  const Series s = read_any(path, p, {});
  const ops::ReconstructResult rr = ops::reconstruct(s, ops::forest_options(0.01), p);
  std::vector<NamedMesh> forest;
  for (const auto& o : rr.objects) {
    ASSERT_TRUE(o.certified()) << o.name;
    forest.push_back({o.name, o.tiled.mesh});
  }
  const ops::EcsRun run = ops::ecs_run(forest, EcsBox{{0.5, 0.5, 0.5}, {2.5, 2.5, 2.2}}, p);
  EXPECT_TRUE(run.ecs_certificate.ok()) << run.ecs_certificate.problems.front();
  for (const auto& c : run.clipped_certificates) EXPECT_TRUE(c.ok());
  EXPECT_LT(run.result.volume_mismatch(), 1e-3);
  EXPECT_TRUE(run.ok());
  EXPECT_GT(run.result.clipped.size(), 5u);
}

TEST(TetMesh, EcsAndObjectsWithRegionsAndMarkers) {
  if (!have_tetgen()) GTEST_SKIP() << "tetgen is not installed (apt-get install tetgen)";
  const auto objects = three_boxes();
  NullProgress p;
  const ops::EcsRun ecs = ops::ecs_run(objects, kBox, p);
  ASSERT_TRUE(ecs.ok());
  const auto dir = test::temp_dir("tet");
  ops::TetOptions o;
  o.max_volume = 0.05;
  const ops::TetMesh m = ops::tetrahedralize(objects, &ecs, o, dir, "test", p);
  for (const char* f : {"mesh.node", "mesh.ele", "mesh.face", "mesh.vtu", "mesh.smesh", "report.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  ASSERT_EQ(m.regions.size(), 3u);  // ECS, inside, across
  double total = 0;
  for (const auto& r : m.regions) {
    EXPECT_GT(r.tetrahedra, 0u) << r.name;
    EXPECT_NEAR(r.volume, r.surface_volume, 1e-9) << r.name;
    total += r.volume;
  }
  EXPECT_NEAR(total, 36.0, 1e-9);
  for (int t : m.tet_region) EXPECT_TRUE(t == 1 || t == 2 || t == 3) << t;
  std::set<int> markers(m.face_marker.begin(), m.face_marker.end());
  for (int f = 1; f <= 6; ++f) EXPECT_TRUE(markers.count(f)) << f;
  EXPECT_TRUE(markers.count(12));  // wall of object 1
  EXPECT_TRUE(markers.count(14));  // wall of object 2
  EXPECT_TRUE(markers.count(15));  // cut of object 2 on the box

  // Objects alone.
  const std::vector<NamedMesh> two(objects.begin(), objects.begin() + 2);
  const ops::TetMesh alone = ops::tetrahedralize(two, nullptr, o, test::temp_dir("alone"), "test", p);
  ASSERT_EQ(alone.regions.size(), 2u);
  EXPECT_NEAR(alone.regions[1].volume, 2.0, 1e-9);
}

TEST(TetMesh, InputTetgenWouldRejectIsExplainedFirst) {
  auto objects = three_boxes();
  objects[1].mesh = test::box_mesh({1.5, 1.5, 1.5}, {3, 2.5, 2.5});  // overlaps "inside"
  NullProgress p;
  try {
    ops::tetrahedralize({objects[0], objects[1]}, nullptr, {}, test::temp_dir("bad"), "test", p);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("tetgen would reject"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(test::temp_dir("bad") / "mesh.smesh"));
}
