// Aligned cells (issue 9, deliverable 6): the properties checked from the cells alone, not from
// how they were built: each cell a closed convex polyhedron, oriented outward; the cells tile the
// box (volumes sum to the box's, and random points fall in exactly one cell); each cell on its
// object's side of the bisector; one piece of boundary per cell; the property-2 check can fail;
// determinism over thread counts; bad input; cancellation.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "algo/aligned_cells.h"
#include "algo/gvd.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "io/readers.h"
#include "ops/reconstruct.h"
#include "test_support.h"

using namespace um;
using um::test::implicit_mesh;

namespace {

SurfaceMesh sphere(Vec3 c, double r, double h) {
  return implicit_mesh([=](Vec3 p) { return norm(p - c) - r; }, c - Vec3{r + 2 * h, r + 2 * h, r + 2 * h},
                       c + Vec3{r + 2 * h, r + 2 * h, r + 2 * h}, h);
}

Vec3 face_normal(const AlignedCell& c, const std::vector<std::uint32_t>& f) {
  Vec3 n{};
  for (std::size_t i = 0; i < f.size(); ++i) n = n + cross(c.vertices[f[i]], c.vertices[f[(i + 1) % f.size()]]);
  return n;
}

// Every face's plane has all the cell's vertices on its inner side (convex), every edge is used
// once in each direction (closed), and the divergence volume is positive (outward).
struct CellShape {
  std::size_t not_convex = 0, not_closed = 0, inward = 0;
};
CellShape check_shapes(const AlignedCells& ac, double tolerance) {
  CellShape s;
  for (const AlignedCell& c : ac.cells) {
    bool convex = true;
    double area = 0;
    for (const auto& f : c.faces) area += 0.5 * norm(face_normal(c, f));
    for (const auto& f : c.faces) {
      const Vec3 n = face_normal(c, f);
      const double len = norm(n);
      // A face of (numerically) no area, its vertices on a line, has no plane to be convex against.
      if (0.5 * len <= 1e-10 * area) continue;
      const Vec3 u = (1.0 / len) * n;
      const double d = dot(u, c.vertices[f[0]]);
      for (const Vec3& v : c.vertices) convex &= dot(u, v) - d <= tolerance;
    }
    s.not_convex += !convex;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const auto& f : c.faces)
      for (std::size_t i = 0; i < f.size(); ++i) ++edges[{f[i], f[(i + 1) % f.size()]}];
    bool closed = true;
    for (const auto& [e, n] : edges) closed &= n == 1 && edges.count({e.second, e.first}) == 1;
    s.not_closed += !closed;
    double volume = 0;
    for (const auto& f : c.faces)
      for (std::size_t i = 1; i + 1 < f.size(); ++i)
        volume += dot(c.vertices[f[0]], cross(c.vertices[f[i]], c.vertices[f[i + 1]])) / 6.0;
    s.inward += volume <= 0;
  }
  return s;
}

bool contains(const AlignedCell& c, const Vec3& p) {
  for (const auto& f : c.faces) {
    const Vec3 n = face_normal(c, f);
    if (dot(n, p - c.vertices[f[0]]) > 0) return false;
  }
  return true;
}

// How many random points of the box fall in no cell or in several.
std::size_t badly_covered_points(const AlignedCells& ac, int samples) {
  const Box3& b = ac.statistics.box;
  std::vector<Box3> boxes;
  for (const AlignedCell& c : ac.cells) {
    Box3 bb;
    for (const Vec3& v : c.vertices) bb.extend(v);
    boxes.push_back(bb);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t bad = 0;
  for (int i = 0; i < samples; ++i) {
    const Vec3 p{b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y), b.lo.z + u(rng) * (b.hi.z - b.lo.z)};
    int in = 0;
    for (std::size_t k = 0; k < ac.cells.size(); ++k) {
      const Box3& bb = boxes[k];
      if (p.x < bb.lo.x || p.y < bb.lo.y || p.z < bb.lo.z || p.x > bb.hi.x || p.y > bb.hi.y || p.z > bb.hi.z) continue;
      in += contains(ac.cells[k], p);
    }
    bad += in != 1;
  }
  return bad;
}

Vec3 centroid_of_vertices(const AlignedCell& c) {
  Vec3 s{};
  for (const Vec3& v : c.vertices) s = s + v;
  return (1.0 / static_cast<double>(c.vertices.size())) * s;
}

struct TwoSpheres {
  std::vector<GvdMeshObject> objects{{"left", sphere({-1.5, 0, 0}, 1, 0.12)}, {"right", sphere({1.5, 0, 0}, 1, 0.12)}};
  GvdDiagram gvd;
  TwoSpheres() {
    NullProgress progress;
    GvdOptions options;
    options.max_depth = 6;
    gvd = GvdDiagram::of_meshes(objects, options, progress);
  }
};

}  // namespace

TEST(AlignedCells, TwoSpheresGiveConvexCellsThatTileTheBoxOnTheirObjectsSide) {
  const TwoSpheres in;
  NullProgress progress;
  const AlignedCells ac = aligned_cells(in.gvd, in.objects, AlignedCellOptions{}, progress);
  const AlignedCellStatistics& st = ac.statistics;
  ASSERT_GT(st.cells, 50u);
  EXPECT_GE(st.cells, st.voronoi_cells);  // every Voronoi cell the GVD crosses is cut
  EXPECT_GT(st.gvd_cuts, 0u);
  EXPECT_TRUE(st.aligned()) << st.cells_with_several_pieces << " several pieces, " << st.cells_meeting_other_objects
                            << " other objects, " << st.label_conflicts << " conflicts";
  EXPECT_GT(st.cells_meeting_boundary, 10u);
  const double side = st.box.hi.x - st.box.lo.x;
  const CellShape shape = check_shapes(ac, 1e-7 * side);
  EXPECT_EQ(shape.not_convex, 0u);
  EXPECT_EQ(shape.not_closed, 0u);
  EXPECT_EQ(shape.inward, 0u);
  EXPECT_NEAR(st.cells_volume, st.box_volume, 1e-9 * st.box_volume);
  EXPECT_EQ(badly_covered_points(ac, 1500), 0u);
  // The bisector of two equal spheres is x = 0: a cell of the left sphere lies at x <= 0 up to
  // the GVD's resolution (finest leaves of 1/64 of the root box, a few hundredths here).
  for (const AlignedCell& c : ac.cells) {
    ASSERT_GE(c.object, 0);
    const double sign = c.object == 0 ? 1.0 : -1.0;
    for (const Vec3& v : c.vertices) EXPECT_LE(sign * v.x, 0.15) << "cell of " << c.object;
    EXPECT_LE(c.boundary_pieces, 1);
    EXPECT_EQ(c.other_objects, 0);
    EXPECT_GT(c.sphericity, 0.0);
    EXPECT_LE(c.sphericity, 1.0);
  }
  // A cell touching a sphere's surface belongs to that sphere.
  for (const AlignedCell& c : ac.cells)
    if (c.boundary_pieces > 0) {
      EXPECT_LT((c.object == 0 ? 1 : -1) * centroid_of_vertices(c).x, 0.5);
    }
}

TEST(AlignedCells, NestedSphereCellsStayInsideTheBisector) {
  const std::vector<GvdMeshObject> objects{{"inner", sphere({0, 0, 0}, 0.5, 0.08)}, {"outer", sphere({0, 0, 0}, 1.5, 0.12)}};
  NullProgress progress;
  GvdOptions go;
  go.max_depth = 6;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, go, progress);
  const AlignedCells ac = aligned_cells(g, objects, AlignedCellOptions{}, progress);
  const AlignedCellStatistics& st = ac.statistics;
  EXPECT_TRUE(st.aligned());
  EXPECT_NEAR(st.cells_volume, st.box_volume, 1e-9 * st.box_volume);
  // The inner sphere's cells fill the ball of the bisector (radius 1): their volume is about
  // 4/3 pi, and none reaches far past radius 1.
  double inner = 0;
  for (const AlignedCell& c : ac.cells)
    if (c.object == 0) {
      inner += c.volume;
      for (const Vec3& v : c.vertices) EXPECT_LT(norm(v), 1.2);
    }
  EXPECT_NEAR(inner, 4.0 / 3.0 * 3.14159265358979 , 0.15 * 4.0 / 3.0 * 3.14159265358979);
}

TEST(AlignedCells, ACellMeetingTwoPiecesOfItsBoundaryIsSplitAndWithoutSplitsReported) {
  // A thin slab beside a large sphere: the GVD's vertices are few and far from the slab's far
  // face, so Voronoi cells reach through the slab and meet both its faces.
  const auto slab = implicit_mesh(
      [](Vec3 p) { return std::max({std::abs(p.x) - 0.08, std::abs(p.y) - 1.0, std::abs(p.z) - 1.0}); },
      {-0.3, -1.3, -1.3}, {0.3, 1.3, 1.3}, 0.05);
  const std::vector<GvdMeshObject> objects{{"slab", slab}, {"ball", sphere({1.6, 0, 0}, 1.0, 0.15)}};
  NullProgress progress;
  GvdOptions go;
  go.max_depth = 5;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, go, progress);
  AlignedCellOptions none;
  none.max_boundary_splits = 0;
  const AlignedCells unsplit = aligned_cells(g, objects, none, progress);
  EXPECT_GT(unsplit.statistics.cells_with_several_pieces, 0u) << "the check found no cell with two pieces";
  EXPECT_FALSE(unsplit.statistics.aligned());
  const AlignedCells split = aligned_cells(g, objects, AlignedCellOptions{}, progress);
  EXPECT_GT(split.statistics.boundary_splits, 0u);
  EXPECT_EQ(split.statistics.cells_with_several_pieces, 0u);
  EXPECT_GT(split.statistics.cells, unsplit.statistics.cells);
  EXPECT_NEAR(split.statistics.cells_volume, split.statistics.box_volume, 1e-9 * split.statistics.box_volume);
  const CellShape shape = check_shapes(split, 1e-7 * (split.statistics.box.hi.x - split.statistics.box.lo.x));
  EXPECT_EQ(shape.not_convex + shape.not_closed + shape.inward, 0u);
}

TEST(AlignedCells, AToleranceAtTheGvdsResolutionGivesFewerRounderCellsThatStillTile) {
  const TwoSpheres in;
  NullProgress progress;
  const AlignedCells strict = aligned_cells(in.gvd, in.objects, AlignedCellOptions{}, progress);
  AlignedCellOptions loose;
  loose.gvd_tolerance = 0.02;  // a third of the finest leaf (1/64 of the ~4.3 root box)
  const AlignedCells ac = aligned_cells(in.gvd, in.objects, loose, progress);
  EXPECT_LT(ac.statistics.cells, strict.statistics.cells);
  EXPECT_GE(ac.statistics.sphericity_median, strict.statistics.sphericity_median);
  EXPECT_NEAR(ac.statistics.cells_volume, ac.statistics.box_volume, 1e-9 * ac.statistics.box_volume);
  const CellShape shape = check_shapes(ac, 1e-7 * (ac.statistics.box.hi.x - ac.statistics.box.lo.x));
  EXPECT_EQ(shape.not_convex + shape.not_closed + shape.inward, 0u);
  // Cells reach across the bisector x = 0 by at most the tolerance (plus the GVD's own error).
  for (const AlignedCell& c : ac.cells)
    for (const Vec3& v : c.vertices) EXPECT_LE((c.object == 0 ? 1.0 : -1.0) * v.x, 0.15 + 0.02);
}

TEST(AlignedCells, AToleranceInLeavesFollowsTheOctree) {
  const TwoSpheres in;
  NullProgress progress;
  const AlignedCells strict = aligned_cells(in.gvd, in.objects, AlignedCellOptions{}, progress);
  AlignedCellOptions leaves;
  leaves.gvd_tolerance_leaves = 0.5;
  const AlignedCells ac = aligned_cells(in.gvd, in.objects, leaves, progress);
  EXPECT_LT(ac.statistics.cells, strict.statistics.cells);
  EXPECT_NEAR(ac.statistics.cells_volume, ac.statistics.box_volume, 1e-9 * ac.statistics.box_volume);
  const CellShape shape = check_shapes(ac, 1e-7 * (ac.statistics.box.hi.x - ac.statistics.box.lo.x));
  EXPECT_EQ(shape.not_convex + shape.not_closed + shape.inward, 0u);
  EXPECT_EQ(ac.statistics.cells_meeting_other_objects, 0u);
}

TEST(AlignedCells, SameCellsOnAnyThreadCount) {
  const TwoSpheres in;
  NullProgress progress;
  AlignedCellOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const AlignedCells a = aligned_cells(in.gvd, in.objects, one, progress);
  const AlignedCells b = aligned_cells(in.gvd, in.objects, two, progress);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    ASSERT_EQ(a.cells[i].vertices, b.cells[i].vertices) << i;
    ASSERT_EQ(a.cells[i].faces, b.cells[i].faces) << i;
    ASSERT_EQ(a.cells[i].object, b.cells[i].object) << i;
  }
}

TEST(AlignedCells, BadInputIsNamedAndCancellationStops) {
  const TwoSpheres in;
  NullProgress progress;
  const std::vector<GvdMeshObject> one{in.objects.front()};
  EXPECT_THROW(aligned_cells(in.gvd, one, AlignedCellOptions{}, progress), InvalidInput);
  AlignedCellOptions far;
  far.box.extend({50, 50, 50});
  far.box.extend({51, 51, 51});
  try {
    aligned_cells(in.gvd, in.objects, far, progress);
    FAIL() << "a box without GVD vertices was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("no vertex of the GVD"), std::string::npos) << e.what();
  }
  NullProgress cancelled;
  cancelled.cancel();
  EXPECT_THROW(aligned_cells(in.gvd, in.objects, AlignedCellOptions{}, cancelled), Cancelled);
}

TEST(AlignedCellsReal, CalibrationPairIsDecomposedIntoAlignedCells) {
  const auto ser = test::shared_data() / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
  if (!std::filesystem::exists(ser)) GTEST_SKIP() << "shared data absent: " << ser;
  NullProgress progress;
  const Series series = read_reconstruct(ser, progress);
  ops::ReconstructOptions ro = ops::forest_options(0.01);
  ro.objects_regex = "^d(04|30)$";
  ro.first_section = 40, ro.last_section = 60;
  const ops::ReconstructResult rec = ops::reconstruct(series, ro, progress);
  std::vector<GvdMeshObject> objects;
  for (const auto& o : rec.objects)
    if (o.certified()) objects.push_back({o.name, o.tiled.mesh});
  ASSERT_EQ(objects.size(), 2u);
  GvdOptions go;
  go.max_depth = 12;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, go, progress);
  ASSERT_TRUE(g.statistics().separated());
  const AlignedCells ac = aligned_cells(g, objects, AlignedCellOptions{}, progress);
  const AlignedCellStatistics& st = ac.statistics;
  EXPECT_TRUE(st.aligned()) << st.cells_with_several_pieces << " several pieces, " << st.cells_meeting_other_objects
                            << " other objects, " << st.label_conflicts << " conflicts";
  EXPECT_GT(st.cells_meeting_boundary, 0u);
  EXPECT_NEAR(st.cells_volume, st.box_volume, 1e-9 * st.box_volume);
  const CellShape shape = check_shapes(ac, 1e-7 * (st.box.hi.x - st.box.lo.x));
  EXPECT_EQ(shape.not_convex + shape.not_closed + shape.inward, 0u);
  EXPECT_EQ(badly_covered_points(ac, 1000), 0u);
  // Both objects have cells, and every cell touching a surface touches its own object's only.
  std::size_t of[2] = {0, 0};
  for (const AlignedCell& c : ac.cells) {
    ASSERT_GE(c.object, 0);
    ++of[c.object];
    EXPECT_EQ(c.other_objects, 0);
  }
  EXPECT_GT(of[0], 0u);
  EXPECT_GT(of[1], 0u);
}
