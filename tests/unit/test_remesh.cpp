// CVT remeshing (issue 8): the restricted Voronoi diagram's sums are exact (mass = area,
// moments and energy against closed forms), its gradient matches finite differences, the
// restricted Delaunay triangulation of a well-sampled sphere is a closed manifold of good
// triangles, a thin box under-sampled breaks the topological ball property and says so, the
// curvature and local feature size of a sphere are 1/R and R, runs are deterministic on any
// number of threads, and the shared watertight meshes remesh with every method.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "algo/curvature.h"
#include "algo/cvt.h"
#include "algo/remesh.h"
#include "algo/segmentation.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "io/mesh_io.h"
#include "test_support.h"

using namespace um;
using um::test::icosphere;

namespace {


/// A box split into a grid of (2n x 2n) triangles per face... as two triangles per face:
/// box_mesh; refined by midpoint subdivision so that cells see many triangles.
SurfaceMesh subdivided(SurfaceMesh m, int levels) {
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    SurfaceMesh out;
    for (const Vec3& p : m.positions()) out.add_vertex(p);
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      return mid[key] = out.add_vertex(0.5 * (m.positions()[a] + m.positions()[b]));
    };
    for (const auto& c : m.triangles()) {
      const std::uint32_t ab = middle(c[0], c[1]), bc = middle(c[1], c[2]), ca = middle(c[2], c[0]);
      out.add_triangle(c[0], ab, ca);
      out.add_triangle(c[1], bc, ab);
      out.add_triangle(c[2], ca, bc);
      out.add_triangle(ab, bc, ca);
    }
    m = std::move(out);
  }
  return m;
}

std::vector<double> ones(const SurfaceMesh& m) { return std::vector<double>(m.num_vertices(), 1.0); }

bool certified(const SurfaceMesh& m) {
  NullProgress p;
  return certify_mesh(m, p).ok();
}

}  // namespace

TEST(Rvd, OneSeedIntegratesTheWholeSurfaceExactly) {
  // The cube [-1, 1]^3 and one seed at its centre: mass 24, moment 0, and on each face
  // ∫∫ (x² + y² + 1) = 20/3, so the energy is 40.
  const SurfaceMesh cube = subdivided(test::box_mesh({-1, -1, -1}, {1, 1, 1}), 2);
  const RvdSums one = restricted_voronoi(cube, ones(cube), {{0, 0, 0}}, nullptr);
  EXPECT_NEAR(one.mass[0], 24, 1e-12);
  EXPECT_NEAR(norm(one.moment[0]), 0, 1e-12);
  EXPECT_NEAR(one.energy, 40, 1e-11);
  // Two seeds on the z axis split it at z = 0 into halves of equal mass.
  const RvdSums two = restricted_voronoi(cube, ones(cube), {{0, 0, -0.5}, {0, 0, 0.5}}, nullptr);
  EXPECT_NEAR(two.mass[0], 12, 1e-12);
  EXPECT_NEAR(two.mass[1], 12, 1e-12);
  // The upper half: top face (area 4, z = 1) and four half side faces (area 2 each,
  // mean z 0.5): ∫ z = 4 + 4 = 8.
  EXPECT_NEAR(two.moment[1].z, 8, 1e-12);
}

TEST(Rvd, LinearDensityIsIntegratedExactly) {
  // ρ = 2 + x on the cube (linear, so exact on every triangle): ∫ρ = 2·24 + ∫x = 48, and
  // ∫ρ x = ∫ x² + 2∫x = 6 faces' ∫x²: two faces at x = ±1 (4 each) and four faces with
  // ∫∫x² = 4/3 each: 8 + 16/3.
  const SurfaceMesh cube = subdivided(test::box_mesh({-1, -1, -1}, {1, 1, 1}), 1);
  std::vector<double> rho;
  for (const Vec3& p : cube.positions()) rho.push_back(2 + p.x);
  const RvdSums s = restricted_voronoi(cube, rho, {{0.1, -0.2, 0.05}}, nullptr);
  EXPECT_NEAR(s.mass[0], 48, 1e-12);
  EXPECT_NEAR(s.moment[0].x, 8 + 16.0 / 3, 1e-12);
}

TEST(Rvd, GradientMatchesFiniteDifferences) {
  const SurfaceMesh sphere = icosphere(3, 1.0);
  std::vector<double> rho;
  for (const Vec3& p : sphere.positions()) rho.push_back(1.5 + p.z);  // not uniform
  std::vector<Vec3> seeds = sample_surface(sphere, rho, 40, 3);
  const RvdSums s = restricted_voronoi(sphere, rho, seeds, nullptr);
  const double h = 1e-6;
  for (std::size_t i : {0u, 7u, 23u}) {
    const Vec3 g = s.gradient(i, seeds[i]);
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<Vec3> plus = seeds, minus = seeds;
      double* cp = axis == 0 ? &plus[i].x : axis == 1 ? &plus[i].y : &plus[i].z;
      double* cm = axis == 0 ? &minus[i].x : axis == 1 ? &minus[i].y : &minus[i].z;
      *cp += h;
      *cm -= h;
      const double fd = (restricted_voronoi(sphere, rho, plus, nullptr).energy -
                         restricted_voronoi(sphere, rho, minus, nullptr).energy) / (2 * h);
      const double analytic = axis == 0 ? g.x : axis == 1 ? g.y : g.z;
      EXPECT_NEAR(fd, analytic, 1e-5 * (1 + std::abs(analytic))) << "seed " << i << " axis " << axis;
    }
  }
}

TEST(Rvd, SumsTileTheSurfaceAndCellsAreDisksWhenWellSampled) {
  const SurfaceMesh sphere = icosphere(4, 2.0);
  double area = 0;
  for (const auto& t : sphere.triangles()) {
    const auto& p = sphere.positions();
    area += 0.5 * norm(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
  }
  const std::vector<Vec3> seeds = sample_surface(sphere, ones(sphere), 300, 11);
  RvdTopology topo;
  const RvdSums s = restricted_voronoi(sphere, ones(sphere), seeds, &topo);
  double mass = 0;
  for (double m : s.mass) mass += m;
  EXPECT_NEAR(mass, area, 1e-10 * area);
  EXPECT_TRUE(topo.cells_not_disks.empty()) << topo.cells_not_disks.size() << " cells are not disks";
  EXPECT_EQ(topo.repeated_triangles, 0u);
  // Euler: a sphere's RDT over V seeds has 2V - 4 triangles.
  EXPECT_EQ(topo.triangles.size(), 2 * (seeds.size() - topo.empty_cells) - 4);
}

TEST(Cvt, UniformSphereIsAClosedManifoldOfGoodTriangles) {
  const SurfaceMesh sphere = icosphere(4, 1.0);
  RemeshOptions o;
  o.samples = 500;
  NullProgress p;
  const RemeshResult r = remesh(sphere, o, p);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(r.cvt.topology.cells_not_disks.empty());
  EXPECT_TRUE(certified(r.mesh));
  EXPECT_EQ(r.mesh.num_vertices(), 500u);
  EXPECT_LT(r.cvt.energy_final, r.cvt.energy_initial);
  EXPECT_GT(r.quality.q_mean, 0.85);
  EXPECT_GT(r.quality.min_angle_deg, 20);
  EXPECT_LT(r.quality.h_mean, 2e-3);
}

TEST(Cvt, DeterministicOnAnyNumberOfThreads) {
  const SurfaceMesh sphere = icosphere(3, 1.0);
  RemeshOptions o;
  o.samples = 200;
  o.lbfgs_iterations = 10;
  NullProgress p;
  o.threads = 1;
  const RemeshResult a = remesh(sphere, o, p);
  o.threads = 2;
  const RemeshResult b = remesh(sphere, o, p);
  ASSERT_EQ(a.mesh.num_triangles(), b.mesh.num_triangles());
  EXPECT_EQ(a.mesh.positions(), b.mesh.positions());
  EXPECT_EQ(a.mesh.triangles(), b.mesh.triangles());
  o.seed = 2;
  const RemeshResult c = remesh(sphere, o, p);
  EXPECT_NE(a.mesh.positions(), c.mesh.positions());
}

TEST(Cvt, UnderSampledThinBoxBreaksTheTopologicalBallPropertyAndSaysSo) {
  // Fig. 3.2: two sheets 0.02 apart; a few seeds per sheet give cells that reach both sheets.
  const SurfaceMesh thin = subdivided(test::box_mesh({0, 0, 0}, {1, 1, 0.02}), 4);
  RemeshOptions o;
  o.samples = 40;
  NullProgress p;
  const RemeshResult r = remesh(thin, o, p);
  EXPECT_FALSE(r.cvt.topology.cells_not_disks.empty());
  EXPECT_GT(r.quality.errors + r.cvt.topology.repeated_triangles, 0u);
  // Enough seeds for the thickness: fine again.
  o.samples = 6000;
  o.lbfgs_iterations = 10;
  const RemeshResult fine = remesh(thin, o, p);
  EXPECT_TRUE(fine.cvt.topology.cells_not_disks.empty()) << fine.cvt.topology.cells_not_disks.size();
  EXPECT_EQ(fine.quality.errors, 0u);
}

TEST(Kcvt, RegionsOfASphereAreStitchedIntoOneClosedSurface) {
  // Five regions: four quarters round the equator and a polar cap; every cell stays in its
  // region and the stitches and connectors close the surface: Euler's 2V - 4 triangles.
  const SurfaceMesh sphere = icosphere(4, 1.0);
  CvtRegions regions;
  for (const auto& t : sphere.triangles()) {
    const Vec3 c = (1.0 / 3) * (sphere.positions()[t[0]] + sphere.positions()[t[1]] + sphere.positions()[t[2]]);
    const double angle = std::atan2(c.y, c.x) + M_PI;
    regions.triangle_region.push_back(c.z > 0.7 ? 4u : std::min<std::uint32_t>(3, static_cast<std::uint32_t>(angle / (M_PI / 2))));
  }
  regions.seeds.assign(5, 120);
  NullProgress p;
  const CvtResult r = centroidal_voronoi_remesh(sphere, ones(sphere), CvtOptions{}, p, &regions);
  EXPECT_EQ(r.mesh.num_vertices(), 600u);
  EXPECT_EQ(r.mesh.num_triangles(), 2 * 600u - 4);
  EXPECT_GT(r.topology.stitch_triangles, 50u);
  EXPECT_EQ(r.topology.junctions, 5u);  // four round the cap, one at the south pole (4 regions)
  EXPECT_TRUE(r.topology.cells_not_disks.empty());
  EXPECT_TRUE(certified(r.mesh));
  // Every seed's cell is in its own region: each region's seeds are where its triangles are.
  for (std::size_t i = 0; i < r.seeds.size(); ++i)
    if (r.seed_region[i] == 4) EXPECT_GT(r.seeds[i].z, 0.6);
}

TEST(Kcvt, ThinBoxSheetsAreSeparatedAndRemeshedWithoutErrors) {
  // Fig. 3.2: uniform CVT with few seeds joins the sheets; the segmentation puts them in
  // different regions and κCVT's output is one closed manifold.
  const SurfaceMesh thin = subdivided(test::box_mesh({0, 0, 0}, {1, 1, 0.02}), 4);
  NullProgress p;
  const auto lfs = local_feature_size(thin, p);
  const Segmentation seg = curvature_dominant_segmentation(thin, lfs, SegmentationOptions{}, p);
  EXPECT_GE(seg.regions, 2u);
  EXPECT_GT(seg.incompatible_pairs, 0u);
  std::set<std::uint32_t> top, bottom;
  for (std::size_t t = 0; t < thin.num_triangles(); ++t) {
    const auto& c = thin.triangles()[t];
    const double z = (thin.positions()[c[0]].z + thin.positions()[c[1]].z + thin.positions()[c[2]].z) / 3;
    const double x = (thin.positions()[c[0]].x + thin.positions()[c[1]].x + thin.positions()[c[2]].x) / 3;
    const double y = (thin.positions()[c[0]].y + thin.positions()[c[1]].y + thin.positions()[c[2]].y) / 3;
    if (std::abs(x - 0.5) < 0.3 && std::abs(y - 0.5) < 0.3) (z > 0.01 ? top : bottom).insert(seg.triangle_region[t]);
  }
  for (std::uint32_t r : top) EXPECT_EQ(bottom.count(r), 0u) << "region " << r << " holds both sheets";
  RemeshOptions o;
  o.method = RemeshMethod::kcvt;
  o.samples = 200;
  const RemeshResult r = remesh(thin, o, p);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(certified(r.mesh));
}

// A closed cylinder as a tiler makes it between two far sections: one row of tall slivers round
// the side and fans of long thin triangles on the caps. It is convex, so every ball about a
// point of it meets it in one piece: no pair of triangles may be incompatible, with r_A equal to
// the radius (the ball about a rim point passes through the cap's centre vertex). The first
// segmentation found 47 pairs here (a breadth-first pass that cannot settle slivers waiting for
// each other), the fixed point without the looser propagation radius 35.
TEST(Segmentation, ConvexSliverCylinderIsOneRegion) {
  const int n = 64;
  const double r = 0.3, h = 2.0;
  SurfaceMesh m;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    m.add_vertex({r * std::cos(a), r * std::sin(a), 0});
    m.add_vertex({r * std::cos(a), r * std::sin(a), h});
  }
  const std::uint32_t bottom = m.add_vertex({0, 0, 0}), top = m.add_vertex({0, 0, h});
  for (int k = 0; k < n; ++k) {
    const auto a = static_cast<std::uint32_t>(2 * k), b = a + 1, c = static_cast<std::uint32_t>(2 * ((k + 1) % n)), d = c + 1;
    m.add_triangle(a, c, d);
    m.add_triangle(a, d, b);
    m.add_triangle(bottom, c, a);
    m.add_triangle(top, b, d);
  }
  ASSERT_TRUE(certified(m));
  NullProgress p;
  SegmentationOptions o;
  o.radius_cap = r;
  const Segmentation seg = curvature_dominant_segmentation(m, std::vector<double>(m.num_vertices(), 1.0), o, p);
  EXPECT_EQ(seg.incompatible_pairs, 0u);
  EXPECT_EQ(seg.regions, 1u);
}

// Regions are grown breadth-first. Merging single triangles in the mesh's order instead grows
// many regions at once along that order, which lock each other out where the sheets come
// close: the fish's sides came out as interleaved stripes (16 regions, 14 error faces at 1000
// samples), and this thin lens (a sphere flattened to 5 %) with its triangles shuffled in 12.
TEST(Segmentation, ThinLensInAnyTriangleOrderIsTwoCompactRegions) {
  SurfaceMesh ordered = icosphere(5, 1.0);
  for (std::size_t v = 0; v < ordered.num_vertices(); ++v) ordered.positions()[v].z *= 0.05;
  std::vector<std::uint32_t> order(ordered.num_triangles());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(5);
  std::shuffle(order.begin(), order.end(), rng);
  SurfaceMesh thin;
  for (const Vec3& p : ordered.positions()) thin.add_vertex(p);
  for (std::uint32_t t : order) thin.add_triangle(ordered.triangles()[t][0], ordered.triangles()[t][1], ordered.triangles()[t][2]);
  NullProgress p;
  const Segmentation seg = curvature_dominant_segmentation(thin, local_feature_size(thin, p), SegmentationOptions{}, p);
  EXPECT_GE(seg.regions, 2u);
  EXPECT_LE(seg.regions, 4u);
  // Each side's middle is one region.
  std::set<std::uint32_t> top, bottom;
  for (std::size_t t = 0; t < thin.num_triangles(); ++t) {
    const auto& c = thin.triangles()[t];
    const Vec3 m = (1.0 / 3) * (thin.positions()[c[0]] + thin.positions()[c[1]] + thin.positions()[c[2]]);
    if (m.x * m.x + m.y * m.y < 0.5) (m.z > 0 ? top : bottom).insert(seg.triangle_region[t]);
  }
  EXPECT_EQ(top.size(), 1u);
  EXPECT_EQ(bottom.size(), 1u);
  EXPECT_NE(*top.begin(), *bottom.begin());
}

TEST(Curvature, SphereOfRadiusTwo) {
  const SurfaceMesh sphere = icosphere(4, 2.0);
  NullProgress p;
  const auto k = vertex_curvatures(sphere, p);
  for (std::size_t v = 0; v < k.size(); v += 97) {
    EXPECT_NEAR(k[v].kappa(), 0.5, 0.02) << v;
    EXPECT_NEAR(std::abs(k[v].k2), 0.5, 0.02) << v;
  }
  const auto lfs = local_feature_size(sphere, p);
  for (std::size_t v = 0; v < lfs.size(); v += 97) EXPECT_NEAR(lfs[v], 2.0, 0.1) << v;
}

TEST(Curvature, ThinBoxHasSmallFeatureSizeAndFlatSheets) {
  const SurfaceMesh thin = subdivided(test::box_mesh({0, 0, 0}, {1, 1, 0.02}), 4);
  NullProgress p;
  const auto lfs = local_feature_size(thin, p);
  const auto k = vertex_curvatures(thin, p);
  std::size_t centre = 0;
  for (std::size_t v = 0; v < thin.num_vertices(); ++v) {
    const Vec3& q = thin.positions()[v];
    if (std::abs(q.x - 0.5) < 0.2 && std::abs(q.y - 0.5) < 0.2) {
      // The medial sheet is 0.01 away; the poles of a grid of spacing 1/16 lie at the centres of
      // its squares, sqrt(0.01² + 0.044²) = 0.045 away: the thickness, not the extent (0.5).
      EXPECT_LT(lfs[v], 0.05) << v;
      EXPECT_LT(k[v].kappa(), 1e-6) << v;
      ++centre;
    }
  }
  EXPECT_GT(centre, 10u);
}

// A many-piece object (a punctum traced as specks): seeds shared by area gave a speck none, and
// it vanished from the output without a word; a piece with a dozen triangles and 2-3 seeds came
// out with holes. Pieces too small for a remesh of their own are kept as they are, and said so.
TEST(Remesh, SpecksTooSmallToRemeshAreKeptNotLost) {
  SurfaceMesh two = icosphere(3, 1.0);
  const SurfaceMesh speck = icosphere(1, 0.02);
  const auto base = static_cast<std::uint32_t>(two.num_vertices());
  for (const Vec3& p : speck.positions()) two.add_vertex(p + Vec3{3, 0, 0});
  for (const auto& t : speck.triangles()) two.add_triangle(base + t[0], base + t[1], base + t[2]);
  ASSERT_TRUE(certified(two));
  for (RemeshMethod m : {RemeshMethod::uniform, RemeshMethod::kcvt}) {
    RemeshOptions o;
    o.method = m;
    o.samples = 200;
    NullProgress p;
    const RemeshResult r = remesh(two, o, p);
    SCOPED_TRACE(remesh_method_name(m));
    EXPECT_EQ(r.components_kept, 1u);
    EXPECT_EQ(r.certificate.components, 2u);
    EXPECT_TRUE(r.certificate.ok());
    EXPECT_EQ(r.quality.errors, 0u);
    EXPECT_NEAR(r.mesh.num_vertices(), 200.0 + speck.num_vertices(), 20.0);
    if (m == RemeshMethod::kcvt) EXPECT_EQ(r.triangle_region.size(), two.num_triangles());
    if (m == RemeshMethod::kcvt) EXPECT_EQ(r.output_region.size(), r.mesh.num_triangles());
  }
}

TEST(Remesh, IsotropicHitsTheVertexCountAndBadNamesAreExplained) {
  const SurfaceMesh sphere = icosphere(4, 1.0);
  RemeshOptions o;
  o.method = RemeshMethod::isotropic;
  o.samples = 800;
  NullProgress p;
  const RemeshResult r = remesh(sphere, o, p);
  EXPECT_NEAR(static_cast<double>(r.mesh.num_vertices()), 800.0, 160.0);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(certified(r.mesh));
  EXPECT_EQ(parse_remesh_method("kcvt"), RemeshMethod::kcvt);
  EXPECT_THROW(parse_remesh_method("voronoi"), InvalidInput);
  // An open surface is refused with what to do.
  SurfaceMesh open = sphere;
  SurfaceMesh cut;
  for (const Vec3& q : open.positions()) cut.add_vertex(q);
  for (std::size_t t = 1; t < open.num_triangles(); ++t) cut.add_triangle(open.triangles()[t][0], open.triangles()[t][1], open.triangles()[t][2]);
  o.method = RemeshMethod::uniform;
  try {
    remesh(cut, o, p);
    FAIL() << "an open surface was remeshed";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
}

TEST(RemeshReal, KcvtRemeshesTheElkWithoutErrors) {
  // Table 3.1: κCVT at 2000 samples has 0 errors on the elk where uniform CVT has 400 (ours:
  // 167); H_mean 0.76e-3 there.
  const auto path = test::shared_data() / "meshes" / "watertight" / "elk.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path;
  const SurfaceMesh input = read_meshes(path).front().mesh;
  RemeshOptions o;
  o.method = RemeshMethod::kcvt;
  o.samples = 2000;
  NullProgress p;
  const RemeshResult r = remesh(input, o, p);
  EXPECT_GE(r.regions, 2u);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(certified(r.mesh));
  EXPECT_LT(r.quality.h_mean, 1e-3);
  o.method = RemeshMethod::uniform;
  const RemeshResult u = remesh(input, o, p);
  EXPECT_GT(u.quality.errors, 0u);  // the case κCVT is for
}

TEST(RemeshReal, KcvtRemeshesTheFishAt1000WithoutErrors) {
  // Table 3.1's fish at 1000 samples: 0 errors for κCVT. Before regions were grown
  // breadth-first, the fish's sides were stripes and the stitches folded (14 error faces).
  const auto path = test::shared_data() / "meshes" / "watertight" / "fish.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path;
  const SurfaceMesh input = read_meshes(path).front().mesh;
  RemeshOptions o;
  o.method = RemeshMethod::kcvt;
  o.samples = 1000;
  NullProgress p;
  const RemeshResult r = remesh(input, o, p);
  EXPECT_GE(r.regions, 2u);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(r.certificate.ok());
  EXPECT_TRUE(certified(r.mesh));
  EXPECT_LT(r.quality.h_mean, 1.2e-3);
}

TEST(RemeshReal, SelfIntersectionsOfAManifoldRemeshAreRepaired) {
  // The elk's κCVT at 8000 samples is closed and manifold but two triangle pairs cross (the
  // projected seeds of a tight fold); they are cut out and the holes re-filled, and said so.
  const auto path = test::shared_data() / "meshes" / "watertight" / "elk.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path;
  const SurfaceMesh input = read_meshes(path).front().mesh;
  RemeshOptions o;
  o.method = RemeshMethod::kcvt;
  o.samples = 8000;
  o.repair_self_intersections = false;
  NullProgress p;
  const RemeshResult raw = remesh(input, o, p);
  EXPECT_EQ(raw.quality.errors, 0u);
  EXPECT_FALSE(raw.certificate.self_intersection_free);
  EXPECT_EQ(raw.self_intersections_repaired, 0u);
  o.repair_self_intersections = true;
  const RemeshResult fixed = remesh(input, o, p);
  EXPECT_EQ(fixed.self_intersections_repaired, raw.certificate.self_intersecting_pairs);
  EXPECT_TRUE(fixed.certificate.ok());
  EXPECT_TRUE(certified(fixed.mesh));
  EXPECT_EQ(fixed.output_region.size(), fixed.mesh.num_triangles());
  EXPECT_NEAR(fixed.quality.h_mean, raw.quality.h_mean, 0.05 * raw.quality.h_mean);
}

TEST(RemeshReal, TopologyModeAddsSeedsWhereCellsAreNotDisks) {
  const auto path = test::shared_data() / "meshes" / "watertight" / "fish.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path;
  const SurfaceMesh input = read_meshes(path).front().mesh;
  RemeshOptions o;
  o.samples = 1000;
  NullProgress p;
  const RemeshResult plain = remesh(input, o, p);
  o.topology_rounds = 5;
  const RemeshResult fixed = remesh(input, o, p);
  EXPECT_GT(plain.quality.errors, 0u);
  EXPECT_GT(fixed.cvt.seeds_added, 0u);
  EXPECT_LT(fixed.cvt.topology.cells_not_disks.size(), plain.cvt.topology.cells_not_disks.size());
  EXPECT_LT(fixed.quality.errors, plain.quality.errors / 2);
}

TEST(RemeshReal, TopologyModeAlsoSplitsCellsAtNonManifoldEdges) {
  // Uniform CVT of the elk at 2000 samples: 191 error faces. Seeds added only where cells are
  // not disks left 135 after 5 rounds (a cell can be a disk and still have two stitches of
  // the same pair of neighbours); with seeds also in the cells at non-manifold edges, none.
  const auto path = test::shared_data() / "meshes" / "watertight" / "elk.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path;
  const SurfaceMesh input = read_meshes(path).front().mesh;
  RemeshOptions o;
  o.samples = 2000;
  o.topology_rounds = 5;
  NullProgress p;
  const RemeshResult r = remesh(input, o, p);
  EXPECT_GT(r.cvt.seeds_added, 0u);
  EXPECT_LT(r.cvt.seeds_added, 200u);
  EXPECT_EQ(r.quality.errors, 0u);
  EXPECT_TRUE(r.certificate.ok());
}

TEST(RemeshReal, SharedWatertightMeshesWithEveryMethod) {
  const auto dir = test::shared_data() / "meshes" / "watertight";
  if (!std::filesystem::exists(dir / "elk.off")) GTEST_SKIP() << "shared meshes absent: " << dir;
  for (const char* name : {"elk.off", "genus3.off"}) {
    const SurfaceMesh input = read_meshes(dir / name).front().mesh;
    for (RemeshMethod m : {RemeshMethod::uniform, RemeshMethod::lfs, RemeshMethod::curvature, RemeshMethod::kcvt,
                           RemeshMethod::isotropic}) {
      RemeshOptions o;
      o.method = m;
      o.samples = 2000;
      o.lbfgs_iterations = 15;
      NullProgress p;
      const RemeshResult r = remesh(input, o, p);
      SCOPED_TRACE(std::string(name) + " " + remesh_method_name(m));
      EXPECT_GT(r.mesh.num_triangles(), 3000u);
      EXPECT_LT(r.quality.h_mean, 5e-3);
      EXPECT_GT(r.quality.q_mean, 0.7);
    }
  }
}
