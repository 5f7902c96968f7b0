// Generalized Voronoi diagrams on an adaptive octree (issue 9): bisectors whose shape is known,
// adaptivity, the distance bound of §5.5, separation checked independently (segments between
// objects and a voxel flood fill that does not use the octree), closed cells around nested
// objects, touching objects reported, bad input, determinism, cancellation, a real forest.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <map>
#include <random>
#include <set>

#include "algo/gvd.h"
#include "core/errors.h"
#include "gvd_inputs.h"
#include "implicit_mesh.h"
#include "io/readers.h"
#include "ops/reconstruct.h"
#include "test_support.h"

using namespace um;
using um::test::box_mesh;
using um::test::regular_polygon;
using um::test::implicit_mesh;

namespace {

constexpr double kPi = 3.14159265358979323846;

SurfaceMesh sphere_mesh(Vec3 c, double r, double h) {
  return implicit_mesh([=](Vec3 p) { return norm(p - c) - r; }, c - Vec3{r + 2 * h, r + 2 * h, r + 2 * h},
                       c + Vec3{r + 2 * h, r + 2 * h, r + 2 * h}, h);
}

/// Whether segment pq meets triangle abc (Möller-Trumbore, with a small tolerance so that a
/// segment through a shared edge is not missed between its two triangles).
bool segment_meets_triangle(Vec3 p, Vec3 q, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 d = q - p, e1 = b - a, e2 = c - a;
  const Vec3 h = cross(d, e2);
  const double det = dot(e1, h);
  if (std::abs(det) < 1e-300) return false;
  const double f = 1 / det;
  const Vec3 s = p - a;
  const double u = f * dot(s, h);
  const Vec3 qv = cross(s, e1);
  const double v = f * dot(d, qv), t = f * dot(e2, qv);
  const double tol = 1e-9;
  return u >= -tol && v >= -tol && u + v <= 1 + tol && t >= -tol && t <= 1 + tol;
}

bool segments_meet(Vec3 p, Vec3 q, Vec3 a, Vec3 b) {
  auto orient = [](Vec3 x, Vec3 y, Vec3 z) { return (y.x - x.x) * (z.y - x.y) - (y.y - x.y) * (z.x - x.x); };
  const double d1 = orient(a, b, p), d2 = orient(a, b, q), d3 = orient(p, q, a), d4 = orient(p, q, b);
  return ((d1 <= 0 && d2 >= 0) || (d1 >= 0 && d2 <= 0)) && ((d3 <= 0 && d4 >= 0) || (d3 >= 0 && d4 <= 0));
}

/// Every straight path between a point of one object and a point of another crosses the GVD.
/// Returns the number of segments that did not.
std::size_t uncrossed_segments(const GvdDiagram& g, const std::vector<std::pair<Vec3, int>>& object_points,
                               std::size_t pairs, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, object_points.size() - 1);
  std::size_t missed = 0, tried = 0;
  const auto& pts = g.points();
  while (tried < pairs) {
    const auto& [p, i] = object_points[pick(rng)];
    const auto& [q, j] = object_points[pick(rng)];
    if (i == j) continue;
    ++tried;
    bool crossed = false;
    for (const GvdFacet& f : g.facets()) {
      crossed = g.dimension() == 2 ? segments_meet(p, q, pts[f.v[0]], pts[f.v[1]])
                                   : segment_meets_triangle(p, q, pts[f.v[0]], pts[f.v[1]], pts[f.v[2]]);
      if (crossed) break;
    }
    missed += !crossed;
  }
  return missed;
}

/// An independent check of separation: voxels (n per axis over the objects' box) touched by the
/// GVD are walls; a 6-connected (2-D: 4-connected) flood fill from the free voxels holding
/// points of `from` must not reach a free voxel holding points of another object. The GVD is
/// rasterised by dense sampling (spacing a sixth of a voxel), not by the octree.
bool flood_fill_separates(const GvdDiagram& g, const std::vector<std::pair<Vec3, int>>& object_points, int from, int n,
                          Vec3* leak = nullptr) {
  const bool planar = g.dimension() == 2;
  Box3 box;
  for (const auto& [p, o] : object_points) box.extend(p);
  // Inside the root box (the objects' box with a margin of 10 %), where the GVD ends: a path
  // around the root box would go round the diagram.
  const Vec3 pad = 0.05 * (box.hi - box.lo);
  box.lo = box.lo - pad, box.hi = box.hi + pad;
  if (planar) box.lo.z = -1, box.hi.z = 1;
  const int nz = planar ? 1 : n;
  const Vec3 size = box.hi - box.lo;
  const Vec3 h{size.x / n, size.y / n, size.z / nz};
  auto index = [&](Vec3 p, int& i) {
    const int x = static_cast<int>(std::floor((p.x - box.lo.x) / h.x));
    const int y = static_cast<int>(std::floor((p.y - box.lo.y) / h.y));
    const int z = planar ? 0 : static_cast<int>(std::floor((p.z - box.lo.z) / h.z));
    if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= nz) return false;
    i = (z * n + y) * n + x;
    return true;
  };
  std::vector<char> wall(static_cast<std::size_t>(n) * n * nz, 0), owner_other(wall.size(), 0), seed(wall.size(), 0);
  const double step = std::min(h.x, h.y) / 6;
  const auto& pts = g.points();
  for (const GvdFacet& f : g.facets()) {
    const Vec3 a = pts[f.v[0]], b = pts[f.v[1]], c = pts[f.v[2]];
    const int k = std::max(1, static_cast<int>(std::ceil(std::max({norm(b - a), norm(c - a), norm(c - b)}) / step)));
    for (int u = 0; u <= k; ++u)
      for (int v = 0; u + v <= k; ++v) {
        const Vec3 p = a + (static_cast<double>(u) / k) * (b - a) + (static_cast<double>(v) / k) * (c - a);
        int i;
        if (index(p, i)) wall[i] = 1;
      }
  }
  for (const auto& [p, o] : object_points) {
    int i;
    if (!index(p, i) || wall[i]) continue;
    (o == from ? seed : owner_other)[i] = 1;
  }
  std::vector<char> seen(wall.size(), 0);
  std::deque<int> queue;
  for (std::size_t i = 0; i < seed.size(); ++i)
    if (seed[i]) seen[i] = 1, queue.push_back(static_cast<int>(i));
  if (queue.empty()) return true;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    const int x = i % n, y = (i / n) % n, z = i / (n * n);
    if (owner_other[i]) {
      if (leak) *leak = box.lo + Vec3{(x + 0.5) * h.x, (y + 0.5) * h.y, (z + 0.5) * h.z};
      return false;
    }
    const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const auto& d : nb) {
      const int X = x + d[0], Y = y + d[1], Z = z + d[2];
      if (X < 0 || Y < 0 || Z < 0 || X >= n || Y >= n || Z >= nz) continue;
      const int j = (Z * n + Y) * n + X;
      if (!seen[j] && !wall[j]) seen[j] = 1, queue.push_back(j);
    }
  }
  return true;
}

std::vector<std::pair<Vec3, int>> mesh_points(const std::vector<GvdMeshObject>& objects) {
  std::vector<std::pair<Vec3, int>> out;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto& m = objects[i].mesh;
    for (const auto& t : m.triangles())
      out.push_back({(1.0 / 3) * (m.positions()[t[0]] + m.positions()[t[1]] + m.positions()[t[2]]), static_cast<int>(i)});
  }
  return out;
}

std::vector<std::pair<Vec3, int>> polygon_points(const std::vector<GvdPolygonObject>& objects) {
  std::vector<std::pair<Vec3, int>> out;
  for (std::size_t i = 0; i < objects.size(); ++i)
    for (const auto& ring : objects[i].rings)
      for (const Vec2& p : ring) out.push_back({{p.x, p.y, 0}, static_cast<int>(i)});
  return out;
}

/// Edges of a triangle set used other than twice (0 for a closed, manifold surface).
std::size_t open_edges(const SurfaceMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles())
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  std::size_t open = 0;
  for (const auto& [e, n] : uses) open += n != 2;
  return open;
}

}  // namespace

TEST(Gvd2, TwoPointsGiveTheirPerpendicularBisector) {
  const Vec2 a{0.3, 0.2}, b{-0.5, 0.9};
  const std::vector<GvdPolygonObject> objects{{"a", {regular_polygon(a, 1e-7, 4)}}, {"b", {regular_polygon(b, 1e-7, 4)}}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 10;
  const GvdDiagram g = GvdDiagram::of_polygons(objects, options, progress);
  ASSERT_FALSE(g.facets().empty());
  EXPECT_TRUE(g.statistics().separated());
  const Vec3 a3{a.x, a.y, 0}, b3{b.x, b.y, 0};
  for (const Vec3& q : g.points()) EXPECT_NEAR(norm(q - a3), norm(q - b3), 1e-6) << q.x << " " << q.y;
  // The cell boundary of a faces a: every segment has a on its left (inside the cell).
  for (const GvdFacet& f : g.facets()) {
    const Vec3 p = g.points()[f.v[0]], q = g.points()[f.v[1]];
    const Vec3 inner = f.inner == 0 ? a3 : b3;
    const double left = (q.x - p.x) * (inner.y - p.y) - (q.y - p.y) * (inner.x - p.x);
    if (norm(q - p) > 1e-9) {
      EXPECT_GT(left, 0);
    }
  }
  EXPECT_EQ(uncrossed_segments(g, polygon_points(objects), 200, 1), 0u);
}

TEST(Gvd3, TwoSpheresAreSeparatedByThePlaneBetweenThem) {
  std::vector<GvdMeshObject> objects{{"left", sphere_mesh({-1.5, 0, 0}, 1, 0.1)},
                                     {"right", sphere_mesh({1.5, 0, 0}, 1, 0.1)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 7;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  const GvdStatistics& st = g.statistics();
  EXPECT_TRUE(st.separated()) << st.unresolved_leaves << " unresolved, " << st.unseparated_leaves << " unseparated";
  ASSERT_FALSE(g.facets().empty());
  // Equal spheres: the bisector is the plane x = 0, up to the meshes' chords near the spheres
  // and, far from them, the wavefront's closest points (within a few per cent of the distance).
  for (const Vec3& q : g.points()) {
    const double distance = norm(q - Vec3{-1.5, 0, 0}) - 1;
    EXPECT_NEAR(q.x, 0.0, 0.03 + 0.04 * distance) << q.y << " " << q.z;
  }
  // The left cell's boundary faces into the left cell (-x).
  const SurfaceMesh left = g.cell_boundary(0);
  std::size_t facing = 0, total = 0;
  for (const auto& t : left.triangles()) {
    const Vec3 n = cross(left.positions()[t[1]] - left.positions()[t[0]], left.positions()[t[2]] - left.positions()[t[0]]);
    if (norm(n) < 1e-12) continue;
    ++total;
    facing += n.x < 0;
  }
  EXPECT_GT(total, 10u);
  EXPECT_EQ(facing, total);
  const auto adj = g.adjacency();
  ASSERT_EQ(adj.size(), 1u);
  EXPECT_GT(adj[0].measure, 4.0);  // the plane within the root box
  const auto pts = mesh_points(objects);
  EXPECT_EQ(uncrossed_segments(g, pts, 300, 2), 0u);
  EXPECT_TRUE(flood_fill_separates(g, pts, 0, 48));
  EXPECT_TRUE(flood_fill_separates(g, pts, 1, 48));
}

TEST(Gvd3, DistanceErrorIsWithinHalfTheDistance) {
  const Vec3 c0{-1.5, 0, 0}, c1{1.2, 0.4, 0.1};
  const double r0 = 1, r1 = 0.6;
  std::vector<GvdMeshObject> objects{{"a", sphere_mesh(c0, r0, 0.08)}, {"b", sphere_mesh(c1, r1, 0.08)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 7;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  std::size_t checked = 0;
  for (const auto& s : g.samples()) {
    const double d0 = std::abs(norm(s.position - c0) - r0), d1 = std::abs(norm(s.position - c1) - r1);
    const double exact = std::min(d0, d1);
    // The meshes' chords are within ~0.01 of the spheres.
    EXPECT_LE(std::abs(s.distance - exact), 0.5 * exact + 0.01) << s.position.x << " " << s.position.y;
    EXPECT_GE(s.distance, exact - 0.01);
    if (std::abs(d0 - d1) > 0.05) {
      EXPECT_EQ(s.object, d0 < d1 ? 0 : 1);
    }
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  // Point queries agree with the exact nearest object away from the bisector.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-2.5, 1.8), u(-1, 1);
  for (int i = 0; i < 500; ++i) {
    const Vec3 p{ux(rng), u(rng), u(rng)};
    const GvdQuery q = g.query(p);
    ASSERT_TRUE(q.inside);
    const double d0 = std::abs(norm(p - c0) - r0), d1 = std::abs(norm(p - c1) - r1);
    const double exact = std::min(d0, d1), bound = 1.5 * exact + 2.5 * std::sqrt(3.0) * q.leaf_width + 0.01;
    EXPECT_GE(q.distance, exact - 0.01);
    EXPECT_LE(q.distance, bound);
    // The nearest object is right wherever the other is beyond the bound.
    if (std::max(d0, d1) > bound) {
      EXPECT_EQ(q.object, d0 < d1 ? 0 : 1);
    }
  }
  EXPECT_FALSE(g.query({100, 0, 0}).inside);
}

TEST(Gvd3, DepthGrowsOnlyWhereObjectsComeClose) {
  // Two plates a thousandth apart at x = 0, opening to 0.3 at x = 1.
  const double gap = 1e-3, angle = 0.3;
  SurfaceMesh lower = box_mesh({0, 0, -0.1}, {1, 1, 0});
  SurfaceMesh upper = box_mesh({0, 0, 0}, {1, 1, 0.1});
  for (std::uint32_t v = 0; v < upper.num_vertices(); ++v) {
    const Vec3 p = upper.positions()[v];
    upper.positions()[v] = Vec3{p.x * std::cos(angle) - p.z * std::sin(angle), p.y,
                           gap + p.x * std::sin(angle) + p.z * std::cos(angle)};
  }
  const std::vector<GvdMeshObject> objects{{"lower", lower}, {"upper", upper}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 16;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  const GvdStatistics& st = g.statistics();
  EXPECT_TRUE(st.separated()) << st.unresolved_leaves << " unresolved, " << st.unseparated_leaves << " unseparated";
  EXPECT_GE(st.depth_reached, 10);  // cells of 1.5e-3 / 2^... at the gap
  EXPECT_LT(static_cast<double>(st.leaves), 1e-4 * static_cast<double>(st.uniform_cells));
  std::size_t deep = 0;
  const double finest = 1.0 * (1 + 0.2) / std::ldexp(1.0, st.depth_reached);
  for (const auto& l : g.leaves())
    if (l.hi.x - l.lo.x < 1.01 * 4 * finest) {
      ++deep;
      EXPECT_LT(l.lo.x, 0.1) << "a deep leaf far from where the plates come close";
    }
  EXPECT_GT(deep, 0u);
  EXPECT_EQ(uncrossed_segments(g, mesh_points(objects), 300, 4), 0u);
}

TEST(Gvd2, HundredsOfPolygonsOfWidelyVaryingSizeAndSpacing) {
  // 400 polygons on a jittered 20 x 20 layout, radii over three orders of magnitude, and in 20
  // of them a second polygon as close as 1e-7 (Fig. 5.11's depth 24).
  int close_pairs = 0;
  const std::vector<GvdPolygonObject> objects = test::scattered_polygons(20, 8, &close_pairs);
  ASSERT_EQ(close_pairs, 20);
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 28;
  const GvdDiagram g = GvdDiagram::of_polygons(objects, options, progress);
  const GvdStatistics& st = g.statistics();
  EXPECT_TRUE(st.separated()) << st.unresolved_leaves << " unresolved, " << st.unseparated_leaves << " unseparated";
  EXPECT_GE(st.depth_reached, 22);
  EXPECT_LT(st.leaves, 400000u);
  // Every polygon has a cell, and its neighbours on the layout are adjacent to it.
  std::set<int> with_cell;
  for (const auto& a : g.adjacency()) with_cell.insert(a.a), with_cell.insert(a.b);
  EXPECT_EQ(with_cell.size(), objects.size());
  const auto pts = polygon_points(objects);
  EXPECT_EQ(uncrossed_segments(g, pts, 400, 5), 0u);
  // The closest pair (1e-7 apart) is separated too.
  const int q_last = static_cast<int>(objects.size()) - 1;
  std::vector<std::pair<Vec3, int>> pair_points;
  for (const auto& [p, o] : pts)
    if (o == q_last || o == q_last - 1) pair_points.push_back({p, o});
  EXPECT_EQ(uncrossed_segments(g, pair_points, 100, 6), 0u);
  Vec3 leak{};
  EXPECT_TRUE(flood_fill_separates(g, pts, 0, 512, &leak)) << "reached another object at " << leak.x << " " << leak.y;
}

TEST(Gvd3, NestedObjectsCellIsClosed) {
  // A small sphere inside a large one: the inner cell is bounded by a closed surface near
  // radius 1 (the bisector of radii 0.5 and 1.5), with no cracks between cells of different
  // size.
  const std::vector<GvdMeshObject> objects{{"inner", sphere_mesh({0, 0, 0}, 0.5, 0.08)},
                                           {"outer", sphere_mesh({0, 0, 0}, 1.5, 0.12)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 7;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  EXPECT_TRUE(g.statistics().separated());
  const SurfaceMesh inner = g.cell_boundary(0);
  ASSERT_GT(inner.num_triangles(), 50u);
  EXPECT_EQ(open_edges(inner), 0u);
  for (const Vec3& p : inner.positions()) EXPECT_NEAR(norm(p), 1.0, 0.1);
  // Oriented into the inner cell: the enclosed volume is negative, about a unit ball's.
  EXPECT_NEAR(-inner.signed_volume(), 4.0 / 3.0 * kPi, 0.15 * 4.0 / 3.0 * kPi);
  const auto pts = mesh_points(objects);
  EXPECT_TRUE(flood_fill_separates(g, pts, 0, 48));
}

TEST(Gvd3, TouchingObjectsAreReportedNotHidden) {
  const std::vector<GvdMeshObject> objects{{"a", sphere_mesh({-0.5, 0, 0}, 0.55, 0.1)},
                                           {"b", sphere_mesh({0.5, 0, 0}, 0.55, 0.1)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 6;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  EXPECT_FALSE(g.statistics().separated());
  EXPECT_GT(g.statistics().unresolved_leaves, 0u);
  EXPECT_FALSE(g.facets().empty());
}

TEST(Gvd, BadInputIsNamed) {
  NullProgress progress;
  try {
    GvdDiagram::of_meshes({{"only", sphere_mesh({0, 0, 0}, 1, 0.3)}}, GvdOptions{}, progress);
    FAIL() << "one object accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("at least two objects"), std::string::npos);
  }
  try {
    GvdDiagram::of_meshes({{"a", sphere_mesh({0, 0, 0}, 1, 0.3)}, {"empty one", SurfaceMesh{}}}, GvdOptions{}, progress);
    FAIL() << "an empty object accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("empty one"), std::string::npos);
  }
  GvdOptions deep;
  deep.max_depth = 40;
  EXPECT_THROW(GvdDiagram::of_polygons({{"a", {regular_polygon({0, 0}, 1, 5)}}, {"b", {regular_polygon({3, 0}, 1, 5)}}},
                                       deep, progress),
               InvalidInput);
}

TEST(Gvd, SameInputSameDiagram) {
  const std::vector<GvdMeshObject> objects{{"a", sphere_mesh({-1.2, 0, 0}, 1, 0.15)},
                                           {"b", sphere_mesh({1.1, 0.3, 0}, 0.8, 0.15)},
                                           {"c", sphere_mesh({0, 1.9, 0.2}, 0.7, 0.15)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 6;
  const GvdDiagram one = GvdDiagram::of_meshes(objects, options, progress);
  const GvdDiagram two = GvdDiagram::of_meshes(objects, options, progress);
  ASSERT_EQ(one.points().size(), two.points().size());
  ASSERT_EQ(one.facets().size(), two.facets().size());
  for (std::size_t i = 0; i < one.points().size(); ++i) ASSERT_EQ(one.points()[i], two.points()[i]);
  for (std::size_t i = 0; i < one.facets().size(); ++i) {
    ASSERT_EQ(one.facets()[i].v, two.facets()[i].v);
    ASSERT_EQ(one.facets()[i].inner, two.facets()[i].inner);
  }
  EXPECT_EQ(one.adjacency().size(), 3u);
}

TEST(Gvd, CancelledThrows) {
  const std::vector<GvdMeshObject> objects{{"a", sphere_mesh({-1.2, 0, 0}, 1, 0.15)},
                                           {"b", sphere_mesh({1.1, 0.3, 0}, 0.8, 0.15)}};
  NullProgress progress;
  progress.cancel();
  EXPECT_THROW(GvdDiagram::of_meshes(objects, GvdOptions{}, progress), Cancelled);
}

TEST(GvdReal, CalibrationForestIsSeparated) {
  const auto ser = test::shared_data() / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
  if (!std::filesystem::exists(ser)) GTEST_SKIP() << "shared data absent: " << ser;
  NullProgress progress;
  const Series series = read_reconstruct(ser, progress);
  ops::ReconstructOptions ro;
  ro.objects_regex = "^d(04|30)$";
  ro.first_section = 40, ro.last_section = 60;
  const ops::ReconstructResult rec = ops::reconstruct(series, ro, progress);
  std::vector<GvdMeshObject> objects;
  for (const auto& o : rec.objects)
    if (!o.tiled.failed && o.tiled.mesh.num_triangles() > 0) objects.push_back({o.name, o.tiled.mesh});
  ASSERT_GE(objects.size(), 2u);
  GvdOptions options;
  options.max_depth = 12;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  const GvdStatistics& st = g.statistics();
  EXPECT_TRUE(st.separated()) << st.unresolved_leaves << " unresolved, " << st.unseparated_leaves << " unseparated";
  EXPECT_FALSE(g.facets().empty());
  const auto pts = mesh_points(objects);
  EXPECT_EQ(uncrossed_segments(g, pts, 200, 7), 0u);
  for (int o = 0; o < static_cast<int>(objects.size()); ++o) EXPECT_TRUE(flood_fill_separates(g, pts, o, 96));
}

TEST(Gvd2, ShortestPathStaysOnTheDiagramAndOffTheObjects) {
  // A wall of three squares between the two ends: the path goes round them on the GVD.
  std::vector<GvdPolygonObject> objects;
  for (int i = 0; i < 3; ++i)
    objects.push_back({"s" + std::to_string(i), {regular_polygon({0, -1.0 + i}, 0.45, 4, kPi / 4)}});
  objects.push_back({"left", {regular_polygon({-2, 0}, 0.2, 6)}});
  objects.push_back({"right", {regular_polygon({2, 0}, 0.2, 6)}});
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 9;
  const GvdDiagram g = GvdDiagram::of_polygons(objects, options, progress);
  const Vec3 from{-1.2, 0.05, 0}, to{1.2, -0.05, 0};
  const GvdPath path = shortest_gvd_path(g.points(), g.edges(), from, to);
  ASSERT_TRUE(path.found);
  ASSERT_GE(path.points.size(), 4u);
  EXPECT_GT(path.length, norm(to - from));
  // Apart from the two legs onto the diagram, no step crosses an object's boundary.
  for (std::size_t i = 1; i + 2 < path.points.size(); ++i)
    for (const auto& o : objects)
      for (const auto& ring : o.rings)
        for (std::size_t k = 0; k < ring.size(); ++k) {
          const Vec2 a = ring[k], b = ring[(k + 1) % ring.size()];
          EXPECT_FALSE(segments_meet(path.points[i], path.points[i + 1], {a.x, a.y, 0}, {b.x, b.y, 0}))
              << "step " << i << " crosses " << o.name;
        }
}

TEST(Gvd3, ExplodedViewMovesRingsAwayFromTheAnchor) {
  const std::vector<GvdMeshObject> objects{{"left", sphere_mesh({-2.2, 0, 0}, 0.8, 0.15)},
                                           {"anchor", sphere_mesh({0, 0, 0}, 0.8, 0.15)},
                                           {"right", sphere_mesh({2.2, 0.1, 0}, 0.8, 0.15)},
                                           {"far right", sphere_mesh({4.4, -0.1, 0}, 0.8, 0.15)}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 6;
  const GvdDiagram g = GvdDiagram::of_meshes(objects, options, progress);
  const std::vector<int> rings = g.rings_from(1);
  EXPECT_EQ(rings, (std::vector<int>{1, 0, 1, 2}));
  const std::vector<Vec3> d = g.explode(1, 0.5);
  EXPECT_EQ(d[1], Vec3{});
  EXPECT_LT(d[0].x, -0.3);
  EXPECT_GT(d[2].x, 0.3);
  EXPECT_GT(d[3].x, d[2].x + 0.2);  // the outer ring moves further
  for (const Vec3& v : d) EXPECT_LT(std::abs(v.z), 0.2);
}

TEST(Gvd2, OverlappingObjectsAtGreatDepthStopAtTheLeafBudget) {
  // Traced contours of neighbours often overlap: the quadtree would follow the overlap to the
  // maximum depth (2^28 along each crossing). Before the budget a section of real tracings at
  // depth 24 took 24 GB and was killed.
  // Two squares whose facing edges run a billionth apart along their whole length.
  const std::vector<GvdPolygonObject> objects{{"a", {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}}},
                                              {"b", {{{1 + 1e-9, 0}, {2, 0}, {2, 1}, {1 + 1e-9, 1}}}}};
  NullProgress progress;
  GvdOptions options;
  options.max_depth = 28;
  options.max_leaves = 20000;
  try {
    GvdDiagram::of_polygons(objects, options, progress);
    FAIL() << "no error past the leaf budget";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("touch or overlap"), std::string::npos) << e.what();
  }
  options.max_depth = 10;  // within the budget: a diagram, reported as not separated
  const GvdDiagram g = GvdDiagram::of_polygons(objects, options, progress);
  EXPECT_FALSE(g.statistics().separated());
  EXPECT_GT(g.statistics().unresolved_leaves, 0u);
}
