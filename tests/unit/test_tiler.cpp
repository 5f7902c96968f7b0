// The tiler over a corpus ordered by degeneracy: every mesh must certify (closed, manifold,
// outward, no self-intersections), reproduce its contour vertices on their sections with no
// other vertex on a section plane, and enclose a volume close to the prism estimate.
#include <cmath>
#include <set>

#include "algo/phantom.h"
#include "algo/tiler.h"
#include "algo/verify.h"
#include "io/readers.h"
#include "test_support.h"

using namespace um;
namespace fs = std::filesystem;

namespace {

std::vector<Vec2> circle(double cx, double cy, double r, int n, double phase = 0, bool cw = false) {
  std::vector<Vec2> p;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2 * M_PI * i / n;
    p.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  if (cw) std::reverse(p.begin(), p.end());
  return p;
}

struct Stack {
  Series series;
  void section(std::vector<std::vector<Vec2>> rings, double dz = 0.05) {
    Section s;
    s.index = static_cast<int>(series.sections.size()) + 1;
    s.thickness = dz;
    for (auto& r : rings) {
      Contour c;
      c.name = "obj";
      c.points = std::move(r);
      s.contours.push_back(std::move(c));
    }
    series.sections.push_back(std::move(s));
  }
  Series done() {
    apply_reconstruct_z_rule(series);
    return series;
  }
};

void expect_valid(const Series& s, const std::string& name, const std::string& label) {
  Progress p;
  const TiledObject t = tile_object(s, name, {}, p);
  ASSERT_FALSE(t.failed) << label << ": " << (t.warnings.empty() ? "" : t.warnings.front());
  const MeshCertificate c = certify_mesh(t.mesh, p);
  EXPECT_TRUE(c.ok()) << label << ": " << (c.problems.empty() ? "" : c.problems.front()) << " ("
                      << c.problems.size() << " problems)";
  EXPECT_GT(c.volume, 0) << label;
  // Contour vertices are mesh vertices on their section; no other vertex on a section plane.
  std::set<double> planes;
  for (const Section& sec : s.sections) planes.insert(sec.z);
  std::set<std::tuple<double, double, double>> verts;
  for (const Vec3& v : t.mesh.positions()) verts.insert({v.x, v.y, v.z});
  for (const Section& sec : s.sections)
    for (const Contour& ct : sec.contours)
      if (ct.name == name)
        for (const Vec2& q : ct.points) EXPECT_TRUE(verts.count({q.x, q.y, sec.z})) << label << " section " << sec.index;
  std::set<std::pair<double, double>> contour_xy;
  for (const Vec3& v : t.mesh.positions())
    if (planes.count(v.z)) {
      bool found = false;
      for (const Section& sec : s.sections)
        if (sec.z == v.z)
          for (const Contour& ct : sec.contours) {
            if (ct.name != name) continue;
            for (std::size_t i = 0; i < ct.points.size() && !found; ++i) {
              const Vec2 a = ct.points[i], b = ct.points[(i + 1) % ct.points.size()];
              const double cr = (b.x - a.x) * (v.y - a.y) - (b.y - a.y) * (v.x - a.x);
              const double len = std::hypot(b.x - a.x, b.y - a.y);
              const double t2 = ((v.x - a.x) * (b.x - a.x) + (v.y - a.y) * (b.y - a.y)) / (len * len);
              found = std::abs(cr) <= 1e-12 * len && t2 >= -1e-12 && t2 <= 1 + 1e-12;
            }
          }
      EXPECT_TRUE(found) << label << ": a mesh vertex on a section plane is not on a contour";
    }
}

}  // namespace

TEST(Tiler, Cylinder) {
  Stack st;
  for (int i = 0; i < 4; ++i) st.section({circle(0, 0, 1, 32)});
  expect_valid(st.done(), "obj", "cylinder");
}

TEST(Tiler, OffsetAndTwistedStack) {
  Stack st;
  for (int i = 0; i < 6; ++i) st.section({circle(0.3 * i, 0.1 * i, 1, 24, 0.2 * i)});
  expect_valid(st.done(), "obj", "offset twisted");
}

TEST(Tiler, ClockwiseInputIsOrientedByNesting) {
  Stack st;
  for (int i = 0; i < 3; ++i) st.section({circle(0, 0, 1, 20, 0, true)});
  expect_valid(st.done(), "obj", "clockwise");
}

TEST(Tiler, SingleSectionObjectIsCapped) {
  Stack st;
  st.section({circle(0, 0, 1, 16)});
  expect_valid(st.done(), "obj", "single section");
}

TEST(Tiler, BranchOneToTwoAndOneToThree) {
  Stack st;
  st.section({circle(0, 0, 1.2, 30)});
  st.section({circle(-0.7, 0, 0.6, 20), circle(0.7, 0, 0.6, 20)});
  st.section({circle(-0.9, 0, 0.5, 20), circle(0.9, 0, 0.5, 20)});
  expect_valid(st.done(), "obj", "Y");
  Stack three;
  three.section({circle(0, 0, 1.5, 40)});
  three.section({circle(-1, 0, 0.4, 16), circle(0, 0.5, 0.4, 16), circle(1, 0, 0.4, 16)});
  expect_valid(three.done(), "obj", "1-to-3");
}

TEST(Tiler, HolesAndNesting) {
  Stack st;
  st.section({circle(0, 0, 2, 40), circle(0, 0, 1, 24, 0, true)});
  st.section({circle(0, 0, 2, 40), circle(0.2, 0, 1, 24, 0, true)});
  st.section({circle(0, 0, 2, 40)});
  st.section({circle(0, 0, 2, 40), circle(0, 0, 1.2, 24, 0, true), circle(0, 0, 0.5, 12)});
  expect_valid(st.done(), "obj", "holes");
}

TEST(Tiler, GapIsCappedNotBridged) {
  Stack st;
  st.section({circle(0, 0, 1, 16)});
  st.section({});
  st.section({circle(0, 0, 1, 16)});
  expect_valid(st.done(), "obj", "gap");
}

TEST(Tiler, IdenticalContoursMakeVerticalWalls) {
  Stack st;
  const auto sq = std::vector<Vec2>{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  st.section({sq});
  st.section({sq});
  st.section({{{0, 0}, {1, 0}, {1, 1}, {0.5, 1.5}, {0, 1}}});
  expect_valid(st.done(), "obj", "walls");
}

TEST(Tiler, SharedVerticesAndCollinearEdges) {
  Stack st;
  st.section({{{0, 0}, {2, 0}, {2, 2}, {0, 2}}});
  st.section({{{1, 0}, {3, 0}, {3, 2}, {1, 2}}});  // shares half of two edges
  st.section({{{1, 0}, {2, 1}, {1, 2}, {0, 1}}});  // vertices on the edges above
  expect_valid(st.done(), "obj", "shared");
}

TEST(Tiler, DuplicateAndRepeatedPoints) {
  Stack st;
  auto c = circle(0, 0, 1, 12);
  auto rep = c;
  rep.insert(rep.begin() + 3, rep[3]);
  rep.push_back(rep.front());
  st.section({c, c});
  st.section({rep});
  Series s = st.done();
  Progress p;
  const TiledObject t = tile_object(s, "obj", {}, p);
  EXPECT_FALSE(t.failed);
  EXPECT_GE(t.warnings.size(), 2u);
  expect_valid(s, "obj", "duplicates");
}

TEST(Tiler, SelfIntersectingContourIsRepairedAndReported) {
  // A figure of eight traced as one contour: split into its two lobes, reported with its section.
  Stack st;
  st.section({{{0, 0}, {2, 2}, {2, 0}, {0, 2}}});
  st.section({circle(1, 1, 1.6, 24)});
  st.section({circle(1, 1, 1.6, 24)});
  const Series s = st.done();
  Progress p;
  const TiledObject t = tile_object(s, "obj", {}, p);
  EXPECT_FALSE(t.failed) << t.failure;
  bool reported = false;
  for (const std::string& w : t.warnings)
    reported = reported || (w.find("section 1") != std::string::npos && w.find("repaired into 2") != std::string::npos);
  EXPECT_TRUE(reported);
  // A spike that folds back over itself: the small reversed loop is cut off.
  Stack spike;
  spike.section({{{0, 0}, {4, 0}, {4, 4}, {2, 4}, {2, 5}, {2.5, 3}, {0, 4}}});
  spike.section({circle(2, 2, 2.5, 24)});
  const TiledObject u = tile_object(spike.done(), "obj", {}, p);
  EXPECT_FALSE(u.failed) << u.failure;
}

TEST(Tiler, PhantomObjectsOverSeeds) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    PhantomOptions o;
    o.seed = seed;
    o.sections = 30;
    const Series s = generate_phantom(o);
    std::set<std::string> names;
    for (const Section& sec : s.sections)
      for (const Contour& c : sec.contours) names.insert(c.name);
    for (const std::string& n : names) expect_valid(s, n, "phantom seed " + std::to_string(seed) + " " + n);
  }
}

TEST(Tiler, CylinderVolumeIsThePrismPlusCaps) {
  Stack st;
  for (int i = 0; i < 5; ++i) st.section({circle(0, 0, 1, 64)});
  const Series s = st.done();
  Progress p;
  const TiledObject t = tile_object(s, "obj", {}, p);
  const double area = std::abs(signed_area(s.sections[0].contours[0].points));
  const double prism = area * (s.sections.back().z - s.sections.front().z);
  // The caps add a dome of height cap_height x thickness at each end: between 0 and a cylinder.
  const double caps_max = 2 * area * 0.5 * 0.05;
  EXPECT_GT(t.mesh.signed_volume(), prism);
  EXPECT_LT(t.mesh.signed_volume(), prism + caps_max);
}

TEST(Tiler, RealSeriesObjectsCertifyOrReportWhy) {
  struct Case {
    const char* path;
    std::size_t min_certified;  // measured: all objects of these series certify
  };
  const Case cases[] = {
      {"reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Ideal.ser", 1},
      {"reconstruct/synapseweb_small/Mystery-Object-2/mystery2.ser", 1},
      {"reconstruct/synapseweb_small/Mystery-Object-2/bezier_bunny.ser", 1},
      {"reconstruct/mesh_tools_misc/ben_scholl_model_interp/ben_scholl_model_interp.ser", 1},
      {"reconstruct/pyrecon_test_series/curationTool/duplicate/duplicate.ser", 3},
      {"reconstruct/pyrecon_test_series/mergeTool/1/merge.ser", 5},
  };
  for (const Case& c : cases) {
    const fs::path ser = test::shared_data() / c.path;
    if (!fs::exists(ser)) GTEST_SKIP() << "shared data not found at " << ser;
    Progress p;
    const Series s = read_reconstruct(ser, p);
    std::set<std::string> names;
    for (const Section& sec : s.sections)
      for (const Contour& ct : sec.contours)
        if (ct.closed) names.insert(ct.name);
    std::size_t certified = 0;
    for (const std::string& n : names) {
      const TiledObject t = tile_object(s, n, {}, p);
      if (t.failed) {
        EXPECT_FALSE(t.failure.empty()) << n;
        EXPECT_NE(t.failure.find("section"), std::string::npos) << t.failure;
        continue;
      }
      certified += certify_mesh(t.mesh, p).ok();
    }
    EXPECT_GE(certified, c.min_certified) << c.path;
  }
}

TEST(Tiler, CrossingContoursOfOneObjectAreMerged) {
  Stack st;
  st.section({circle(0, 0, 1, 24), circle(1.2, 0, 1, 24)});  // two traces of one object overlap
  st.section({circle(0.6, 0, 1.5, 32)});
  const Series s = st.done();
  Progress p;
  const TiledObject t = tile_object(s, "obj", {}, p);
  ASSERT_FALSE(t.failed) << t.failure;
  bool merged = false;
  for (const std::string& w : t.warnings) merged = merged || w.find("merged 2 crossing contours") != std::string::npos;
  EXPECT_TRUE(merged);
  EXPECT_TRUE(certify_mesh(t.mesh, p).ok());
}

TEST(Tiler, TraceThatRetracesItselfIsSkippedAsZeroArea) {
  Stack st;
  st.section({circle(0, 0, 1, 16), {{3, 3}, {3.1, 3.2}, {3.3, 3.1}, {3.1, 3.2}}});
  st.section({circle(0, 0, 1, 16)});
  Progress p;
  const TiledObject t = tile_object(st.done(), "obj", {}, p);
  ASSERT_FALSE(t.failed) << t.failure;
  bool skipped = false;
  for (const std::string& w : t.warnings) skipped = skipped || w.find("zero area that retraces") != std::string::npos;
  EXPECT_TRUE(skipped);
}
