// The tiler over a corpus ordered by degeneracy: every mesh must certify (closed, manifold,
// outward, no self-intersections), reproduce its contour vertices on their sections with no
// other vertex on a section plane, and enclose a volume close to the prism estimate.
#include <cmath>
#include <set>

#include "algo/contour_reproduction.h"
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

// exact_vertices: every contour vertex is a mesh vertex bit for bit (not where touching
// contours are pulled apart by 1e-9: the reproduction check then bounds the move).
void expect_valid(const Series& s, const std::string& name, const std::string& label, bool exact_vertices = true) {
  Progress p;
  const TiledObject t = tile_object(s, name, {}, p);
  ASSERT_FALSE(t.failed) << label << ": " << (t.warnings.empty() ? "" : t.warnings.front());
  const MeshCertificate c = certify_mesh(t.mesh, p);
  EXPECT_TRUE(c.ok()) << label << ": " << (c.problems.empty() ? "" : c.problems.front()) << " ("
                      << c.problems.size() << " problems)";
  EXPECT_GT(c.volume, 0) << label;
  const ContourReproduction rep = check_contour_reproduction(t.mesh, s, name, {}, p);
  EXPECT_TRUE(rep.ok()) << label << ": " << (rep.problems.empty() ? "" : rep.problems.front());
  EXPECT_LE(rep.max_deviation, 1e-8 * (1 + 10)) << label;
  if (!exact_vertices) return;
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
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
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

namespace {
std::vector<Vec2> rect(double x0, double y0, double x1, double y1, bool cw = false) {
  std::vector<Vec2> r{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (cw) std::reverse(r.begin(), r.end());
  return r;
}
}  // namespace

// Pixel outlines: a one-pixel hole touching its outline at a corner from inside (two reflex
// corners meet). The pull-apart once moved both copies into each other and was reverted, which
// left a non-manifold vertex (pinky40 label_1316).
TEST(Tiler, HoleTouchingTheOutlineAtACornerIsPulledApart) {
  Stack st;
  std::vector<Vec2> outer{{0, 0}, {3, 0}, {3, 2}, {2, 2}, {2, 3}, {0, 3}};  // 3x3 minus the top-right pixel
  std::vector<Vec2> hole = rect(1, 1, 2, 2, /*cw=*/true);                    // touches (2,2)
  st.section({rect(0, 0, 3, 3)});
  st.section({outer, hole});
  st.section({outer, hole});
  st.section({rect(0, 0, 3, 3)});
  expect_valid(st.done(), "obj", "hole touching outline", /*exact_vertices=*/false);
}

// Two diagonal pixels of one object touch at a corner; the section above has a vertex exactly
// there. Moving both copies along the one diagonal put them in line with it (gala label_13).
TEST(Tiler, DiagonalPixelsUnderAVertexOfTheNextSection) {
  Stack st;
  st.section({rect(0, 0, 1, 1), rect(1, 1, 2, 2)});
  st.section({std::vector<Vec2>{{0, 0}, {2, 0}, {2, 2}, {1, 2}, {1, 1}, {0, 1}}});
  expect_valid(st.done(), "obj", "diagonal pixels", /*exact_vertices=*/false);
}

// A straight edge shared by more than 16 sections (a cropped volume's boundary): every
// section's vertices on it must reach every other section; the augmentation once stopped
// after 16 rounds and left holes (pinky40 label_118).
TEST(Tiler, CollinearEdgesOverManySectionsConform) {
  Stack st;
  for (int i = 0; i < 40; ++i) {
    const double y = 0.2 + 0.04 * i;  // a different vertex on the x = 0 edge on every section
    st.section({std::vector<Vec2>{{0, 0}, {1 + 0.01 * i, 0}, {1, 2}, {0, 2}, {0, y}}});
  }
  expect_valid(st.done(), "obj", "collinear stack");
}

// The same contour through two transforms: vertices of adjacent sections that differ in the
// last bits (calibration d04, sections 68-69) bounded slivers no interior vertex fits in.
TEST(Tiler, VerticesOneUlpApartAcrossSections) {
  Stack st;
  std::vector<Vec2> a = circle(7.4, 5.3, 0.5, 40);
  std::vector<Vec2> b = a;
  for (std::size_t i = 0; i < b.size(); i += 3) b[i].x = std::nextafter(b[i].x, 100.0);
  std::vector<Vec2> c = circle(7.45, 5.31, 0.45, 37);
  st.section({c});
  st.section({a});
  st.section({b});
  st.section({c});
  expect_valid(st.done(), "obj", "one ulp apart", /*exact_vertices=*/false);  // snapped by an ulp
}

// The reproduction check fails when the mesh does not pass through a section's contours.
TEST(ContourReproduction, DetectsAMeshOffItsContours) {
  Stack st;
  for (int i = 0; i < 3; ++i) st.section({circle(0, 0, 1, 24)});
  Series s = st.done();
  Progress p;
  TiledObject t = tile_object(s, "obj", {}, p);
  ASSERT_FALSE(t.failed);
  EXPECT_TRUE(check_contour_reproduction(t.mesh, s, "obj", {}, p).ok());
  // Contours of another radius on the middle section: the mesh no longer reproduces them.
  Series other = s;
  other.sections[1].contours[0].points = circle(0, 0, 1.1, 24);
  const ContourReproduction bad = check_contour_reproduction(t.mesh, other, "obj", {}, p);
  EXPECT_FALSE(bad.ok());
  EXPECT_NEAR(bad.max_deviation, 0.1, 1e-9);
  EXPECT_EQ(bad.worst_section, other.sections[1].index);
  // A section where the object has no contour must not be crossed.
  Series missing = s;
  missing.sections[1].contours.clear();
  EXPECT_FALSE(check_contour_reproduction(t.mesh, missing, "obj", {}, p).ok());
}

// Volumes against the exact values of the linear interpolation between two sections (caps made
// negligible with cap_height 1e-6). Identical contours are exact (vertical walls); similar
// concentric contours are a frustum, which the distance-ratio heights reproduce exactly (the
// height is linear along every normal between parallel edges); shifted contours are a sheared prism (Cavalieri:
// area x height), which the surface over the two crescents approximates.
namespace {
double tiled_volume(const Series& s, double* area = nullptr) {
  Progress p;
  TilerOptions o;
  o.cap_height = 1e-6;
  const TiledObject t = tile_object(s, "obj", o, p);
  EXPECT_FALSE(t.failed);
  EXPECT_TRUE(certify_mesh(t.mesh, p).ok());
  if (area) *area = t.mesh.area();
  return t.mesh.signed_volume();
}
}  // namespace

TEST(TilerVolume, PrismIsExact) {
  Stack st;
  st.section({circle(0, 0, 1, 48)}, 0.05);
  st.section({circle(0, 0, 1, 48)}, 0.05);
  const Series s = st.done();
  const double A = std::abs(signed_area(s.sections[0].contours[0].points));
  double perimeter = 0;
  const auto& pts = s.sections[0].contours[0].points;
  for (std::size_t i = 0; i < pts.size(); ++i)
    perimeter += std::hypot(pts[(i + 1) % pts.size()].x - pts[i].x, pts[(i + 1) % pts.size()].y - pts[i].y);
  const double h = s.sections[1].z - s.sections[0].z;
  double area = 0;
  const double v = tiled_volume(s, &area);
  EXPECT_NEAR(v, A * h, 2 * A * 1e-6 * 0.05 + 1e-12);   // plus the two 1e-6 caps at most
  EXPECT_NEAR(area, perimeter * h + 2 * A, 1e-6 * A);    // walls plus the (flat) caps
}

TEST(TilerVolume, FrustumOfSimilarContours) {
  for (int n : {8, 32, 96}) {
    Stack st;
    st.section({circle(0, 0, 1, n)}, 0.05);
    st.section({circle(0, 0, 0.5, n)}, 0.05);
    const Series s = st.done();
    const double A0 = std::abs(signed_area(s.sections[0].contours[0].points));
    const double A1 = std::abs(signed_area(s.sections[1].contours[0].points));
    const double h = s.sections[1].z - s.sections[0].z;
    const double exact = h / 3 * (A0 + A1 + std::sqrt(A0 * A1));
    const double v = tiled_volume(s);
    EXPECT_NEAR(v / exact, 1.0, 1e-5) << n << "-gon: " << v << " vs " << exact;
  }
}

TEST(TilerVolume, ShearedPrismOfShiftedContours) {
  for (double shift : {0.1, 0.3, 0.6}) {
    Stack st;
    st.section({circle(0, 0, 1, 64)}, 0.05);
    st.section({circle(shift, 0, 1, 64)}, 0.05);
    const Series s = st.done();
    const double A = std::abs(signed_area(s.sections[0].contours[0].points));
    const double h = s.sections[1].z - s.sections[0].z;
    const double v = tiled_volume(s);
    // measured 0.99955, 0.99255, 0.96891: the deficit grows as the shift squared
    EXPECT_NEAR(v / (A * h), 1.0, 0.1 * shift * shift) << "shift " << shift << ": " << v << " vs " << A * h;
  }
}

// Phantom seed 4 (60 sections) clips an axon at the box edge x = 3, where the contours of
// adjacent sections run along x = 3 and x = 3 - 1 ulp. A pair of sections was marked settled
// right after its own check had added points, which can meet the other ring's edges anew: 26
// boundary edges were left open.
TEST(Tiler, PhantomSeed4AxonAtTheBoxEdge) {
  PhantomOptions o;
  o.seed = 4;
  const Series s = generate_phantom(o);
  expect_valid(s, "a06", "phantom seed 4 a06");
}
