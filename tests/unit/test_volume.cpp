// Volumes (issue 10): signed distance volumes against exact formulas (a box whose edges and
// vertices the grid rows pass through, a sphere), labels, determinism; isosurfaces certified on
// analytic, degenerate and random fields, converging in area and volume; the HDF5 layout read
// back, foreign files and bad input.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "algo/contour_spectrum.h"
#include "algo/contour_tree.h"
#include "algo/isosurface.h"
#include "algo/sdf.h"
#include "algo/verify.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "io/volume_io.h"
#include "test_support.h"

using namespace um;
using um::test::box_mesh;
using um::test::field_volume;
using um::test::implicit_mesh;

namespace {

constexpr double kPi = 3.14159265358979323846;

double box_sdf(Vec3 p, Vec3 lo, Vec3 hi) {
  const Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const Vec3 q{std::abs(p.x - c.x) - h.x, std::abs(p.y - c.y) - h.y, std::abs(p.z - c.z) - h.z};
  const Vec3 outside{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
  return norm(outside) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}

MeshCertificate certify(const SurfaceMesh& m) {
  Progress p;
  return certify_mesh(m, p);
}

std::string problems(const MeshCertificate& c) {
  std::string s;
  for (const auto& p : c.problems) s += p + "; ";
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Signed distance

TEST(Sdf, BoxMatchesTheExactFormulaWithRowsThroughItsEdgesAndVertices) {
  // Samples every 0.25 from -1.5: rows run exactly along the box's edges, through its corners
  // and along the diagonals of its faces' triangles, where ray parity is easy to get wrong.
  const Vec3 lo{-1, -1, -1}, hi{1, 1, 1};
  SdfOptions o;
  o.spacing = 0.25;
  Box3 b;
  b.extend({-1.5, -1.5, -1.5});
  b.extend({1.5, 1.5, 1.5});
  o.box = b;
  Progress p;
  const SdfResult r = signed_distance_volume({{"box", box_mesh(lo, hi)}}, o, p);
  EXPECT_TRUE(r.warnings.empty());
  const ScalarVolume& v = r.volume;
  ASSERT_EQ(v.dims[0], 13);
  EXPECT_TRUE(v.labels.empty());  // one object: no labels
  std::size_t checked = 0;
  for (int k = 0; k < 13; ++k)
    for (int j = 0; j < 13; ++j)
      for (int i = 0; i < 13; ++i) {
        const double exact = box_sdf(v.point(i, j, k), lo, hi);
        ASSERT_NEAR(v.at(i, j, k), exact, 1e-6) << "at sample " << i << "," << j << "," << k;
        if (exact != 0) {
          ASSERT_EQ(v.at(i, j, k) < 0, exact < 0) << "sign at sample " << i << "," << j << "," << k;
        }
        ++checked;
      }
  EXPECT_EQ(checked, 13u * 13 * 13);
}

TEST(Sdf, SphereIsWithinTheMeshsOwnDeviationOfTheExactFormula) {
  const double r = 1.0, h = 0.08;
  const SurfaceMesh sphere = implicit_mesh([&](Vec3 q) { return norm(q) - r; }, {-1.3, -1.3, -1.3}, {1.3, 1.3, 1.3}, h);
  // The mesh lies within eps of the sphere: its vertices are on the sphere to interpolation
  // error, its flat triangles at most an edge's sagitta inside it.
  double eps = 0, longest = 0;
  for (const Vec3& q : sphere.positions()) eps = std::max(eps, std::abs(norm(q) - r));
  for (const auto& t : sphere.triangles())
    for (int e = 0; e < 3; ++e)
      longest = std::max(longest, norm(sphere.positions()[t[e]] - sphere.positions()[t[(e + 1) % 3]]));
  eps += longest * longest / (8 * r) + 1e-6;
  SdfOptions o;
  o.spacing = 0.1;
  Progress p;
  const SdfResult res = signed_distance_volume({{"sphere", sphere}}, o, p);
  const ScalarVolume& v = res.volume;
  EXPECT_GT(v.num_samples(), 15000u);
  std::size_t inside = 0;
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i) {
        const double exact = norm(v.point(i, j, k)) - r;
        ASSERT_NEAR(v.at(i, j, k), exact, eps) << "at " << i << "," << j << "," << k;
        if (std::abs(exact) > eps) {
          ASSERT_EQ(v.at(i, j, k) < 0, exact < 0);
        }
        inside += v.at(i, j, k) < 0;
      }
  // The count of inside samples is the sphere's volume over a sample's, within the shell.
  EXPECT_NEAR(inside * std::pow(o.spacing, 3), 4.0 / 3.0 * kPi, 0.1);
}

TEST(Sdf, NearestObjectIsLabelledAndOverlappingObjectsGiveTheirUnion) {
  const SurfaceMesh a = box_mesh({0, 0, 0}, {1, 1, 1}), b = box_mesh({0.5, 0.2, 0.2}, {1.7, 0.8, 0.8});
  SdfOptions o;
  o.spacing = 0.05;
  Progress p;
  const SdfResult r = signed_distance_volume({{"a", a}, {"b", b}}, o, p);
  const ScalarVolume& v = r.volume;
  ASSERT_EQ(v.labels.size(), v.num_samples());
  ASSERT_EQ(v.label_names, (std::vector<std::string>{"a", "b"}));
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i) {
        const Vec3 q = v.point(i, j, k);
        const double da = box_sdf(q, {0, 0, 0}, {1, 1, 1}), db = box_sdf(q, {0.5, 0.2, 0.2}, {1.7, 0.8, 0.8});
        // Inside the union exactly when inside either box (b pokes through a's face).
        const bool in_union = da < 0 || db < 0;
        if (std::abs(da) > 1e-9 && std::abs(db) > 1e-9) {
          ASSERT_EQ(v.at(i, j, k) < 0, in_union) << i << "," << j << "," << k;
        }
        // The label names the object whose surface is nearest.
        if (std::abs(std::abs(da) - std::abs(db)) > 1e-6) {
          ASSERT_EQ(v.labels[v.index(i, j, k)], std::abs(da) < std::abs(db) ? 0 : 1) << i << "," << j << "," << k;
        }
      }
}

TEST(Sdf, TheVolumeDoesNotDependOnTheThreadCount) {
  const SurfaceMesh s1 = implicit_mesh([](Vec3 q) { return norm(q) - 0.6; }, {-1, -1, -1}, {1, 1, 1}, 0.1);
  const SurfaceMesh s2 = implicit_mesh([](Vec3 q) { return norm(q - Vec3{1.4, 0.2, 0}) - 0.5; }, {0.5, -1, -1},
                                       {2.2, 1, 1}, 0.1);
  SdfOptions o;
  o.spacing = 0.07;
  Progress p;
  o.threads = 1;
  const SdfResult one = signed_distance_volume({{"s1", s1}, {"s2", s2}}, o, p);
  o.threads = 2;
  const SdfResult two = signed_distance_volume({{"s1", s1}, {"s2", s2}}, o, p);
  EXPECT_EQ(one.volume.values, two.volume.values);
  EXPECT_EQ(one.volume.labels, two.volume.labels);
}

TEST(Sdf, OpenAndEmptyObjectsAreNamedAndBadOptionsRefused) {
  SurfaceMesh open = box_mesh({0, 0, 0}, {1, 1, 1});
  SurfaceMesh cut;
  for (const Vec3& q : open.positions()) cut.add_vertex(q);
  for (std::size_t t = 0; t + 2 < open.num_triangles(); ++t)
    cut.add_triangle(open.triangles()[t][0], open.triangles()[t][1], open.triangles()[t][2]);
  SdfOptions o;
  o.spacing = 0.1;
  Progress p;
  const SdfResult r = signed_distance_volume({{"lid_missing", cut}, {"nothing", SurfaceMesh{}}}, o, p);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("lid_missing"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("not closed"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("nothing"), std::string::npos) << r.warnings[1];

  o.spacing = 0;
  EXPECT_THROW(signed_distance_volume({{"box", open}}, o, p), InvalidInput);
  o.spacing = 1e-6;  // 10^18 samples
  try {
    signed_distance_volume({{"box", open}}, o, p);
    FAIL() << "a grid of 10^18 samples was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("--spacing"), std::string::npos) << e.what();
  }
  o.spacing = 0.1;
  EXPECT_THROW(signed_distance_volume({{"nothing", SurfaceMesh{}}}, o, p), InvalidInput);
}

TEST(Sdf, CancellationStopsTheRun) {
  SdfOptions o;
  o.spacing = 0.01;
  Progress p;
  p.cancel();
  EXPECT_THROW(signed_distance_volume({{"box", box_mesh({0, 0, 0}, {1, 1, 1})}}, o, p), Cancelled);
}

// ---------------------------------------------------------------------------------------------
// Isosurfaces

TEST(Isosurface, SphereFieldIsCertifiedAndConvergesInAreaAndVolume) {
  const double r = 1.0;
  double last_area_err = 1e9, last_volume_err = 1e9;
  for (double h : {0.2, 0.1, 0.05}) {
    const ScalarVolume v = field_volume([&](Vec3 q) { return norm(q) - r; }, {-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}, h);
    Progress p;
    const Isosurface s = extract_isosurface(v, {}, p);
    const MeshCertificate c = certify(s.mesh);
    EXPECT_TRUE(c.ok()) << "h " << h << ": " << problems(c);
    EXPECT_EQ(s.components, 1u);
    EXPECT_EQ(s.capped_triangles, 0u);
    for (const Vec3& q : s.mesh.positions()) ASSERT_NEAR(norm(q), r, h) << "h " << h;  // within one voxel
    const double area_err = std::abs(s.area - 4 * kPi * r * r) / (4 * kPi * r * r);
    const double volume_err = std::abs(s.volume - 4.0 / 3.0 * kPi * r * r * r) / (4.0 / 3.0 * kPi * r * r * r);
    EXPECT_LT(area_err, last_area_err) << "h " << h;
    EXPECT_LT(volume_err, last_volume_err) << "h " << h;
    last_area_err = area_err;
    last_volume_err = volume_err;
  }
  EXPECT_LT(last_area_err, 0.01);
  EXPECT_LT(last_volume_err, 0.01);
}

TEST(Isosurface, ASurfaceCutByTheGridIsCappedOrLeftOpen) {
  // A sphere of radius 1 in a grid that ends at x = 0.5: capped, it is closed and certified.
  const ScalarVolume v = field_volume([](Vec3 q) { return norm(q) - 1.0; }, {-1.3, -1.3, -1.3}, {0.5, 1.3, 1.3}, 0.1);
  Progress p;
  const Isosurface capped = extract_isosurface(v, {}, p);
  const MeshCertificate c = certify(capped.mesh);
  EXPECT_TRUE(c.ok()) << problems(c);
  EXPECT_GT(capped.capped_triangles, 0u);
  IsosurfaceOptions o;
  o.close_at_boundary = false;
  const Isosurface open = extract_isosurface(v, o, p);
  const MeshCertificate oc = certify(open.mesh);
  EXPECT_FALSE(oc.closed);
  EXPECT_GT(oc.boundary_edges, 0u);
  EXPECT_EQ(oc.non_manifold_edges, 0u);
  EXPECT_EQ(oc.self_intersecting_pairs, 0u);
}

TEST(Isosurface, SamplesEqualToTheIsovalueStillGiveAClosedManifold) {
  // An integer field (a rounded octahedral distance) contoured at integers: every contour passes
  // through samples; they count as above the value.
  for (double value : {1.0, 2.0, 3.0}) {
    const ScalarVolume v = field_volume([](Vec3 q) { return std::round(std::abs(q.x) + std::abs(q.y) + std::abs(q.z)); },
                                        {-5, -5, -5}, {5, 5, 5}, 1.0);
    IsosurfaceOptions o;
    o.value = value;
    Progress p;
    const Isosurface s = extract_isosurface(v, o, p);
    const MeshCertificate c = certify(s.mesh);
    EXPECT_TRUE(c.ok()) << "value " << value << ": " << problems(c);
    EXPECT_GT(s.volume, 0);
  }
}

TEST(Isosurface, RandomFieldsGiveClosedManifoldsWithoutSelfIntersections) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int trial = 0; trial < 6; ++trial) {
    ScalarVolume v;
    v.dims = {9, 8, 7};
    v.spacing = {0.3, 0.5, 0.7};  // anisotropic
    v.values.resize(v.num_samples());
    for (float& f : v.values) f = trial % 2 ? std::round(u(rng) * 2) / 2 : u(rng);  // with ties at 0 half the time
    Progress p;
    const Isosurface s = extract_isosurface(v, {}, p);
    const MeshCertificate c = certify(s.mesh);
    EXPECT_TRUE(c.closed && c.manifold && c.self_intersection_free && c.degenerate_triangles == 0)
        << "trial " << trial << ": " << problems(c);
    EXPECT_EQ(s.components, c.components) << "trial " << trial;
    // Normals point towards higher values: the enclosed (below) volume is positive.
    EXPECT_GT(s.volume, 0) << "trial " << trial;
  }
}

TEST(Isosurface, ZeroSetOfAMeshsSdfIsWithinOneSampleOfTheMesh) {
  const SurfaceMesh torus = implicit_mesh(
      [](Vec3 q) { return std::hypot(std::hypot(q.x, q.y) - 0.7, q.z) - 0.25; }, {-1.1, -1.1, -0.5}, {1.1, 1.1, 0.5},
      0.05);
  SdfOptions so;
  so.spacing = 0.04;
  Progress p;
  const SdfResult sdf = signed_distance_volume({{"torus", torus}}, so, p);
  const Isosurface s = extract_isosurface(sdf.volume, {}, p);
  const MeshCertificate c = certify(s.mesh);
  EXPECT_TRUE(c.ok()) << problems(c);
  EXPECT_EQ(c.genus, 1);
  EXPECT_LT(hausdorff_distance(s.mesh, torus), so.spacing);
  EXPECT_NEAR(s.volume, torus.signed_volume(), 0.02 * torus.signed_volume());
  EXPECT_NEAR(s.area, torus.area(), 0.03 * torus.area());
}

TEST(Isosurface, TheSurfaceDoesNotDependOnTheThreadCount) {
  const ScalarVolume v = field_volume(
      [](Vec3 q) { return std::sin(3 * q.x) * std::cos(2 * q.y) + 0.5 * std::sin(4 * q.z); }, {-2, -2, -2}, {2, 2, 2},
      0.1);
  IsosurfaceOptions o;
  o.value = 1.2;  // isolated caps of the field's maxima
  Progress p;
  o.threads = 1;
  const Isosurface a = extract_isosurface(v, o, p);
  o.threads = 2;
  const Isosurface b = extract_isosurface(v, o, p);
  EXPECT_EQ(a.mesh.positions(), b.mesh.positions());
  EXPECT_EQ(a.mesh.triangles(), b.mesh.triangles());
  EXPECT_GT(a.components, 1u);
}

TEST(Isosurface, WideSlicesWithoutDenseTablesGiveTheSameSurface) {
  const ScalarVolume v = field_volume(
      [](Vec3 q) { return std::sin(3 * q.x) * std::cos(2 * q.y) + 0.5 * std::sin(4 * q.z); }, {-2, -2, -1}, {2, 2, 1},
      0.1);
  Progress p;
  IsosurfaceOptions dense, search;
  search.max_table_bytes = 0;
  const Isosurface a = extract_isosurface(v, dense, p), b = extract_isosurface(v, search, p);
  EXPECT_EQ(a.mesh.triangles(), b.mesh.triangles());
  EXPECT_EQ(a.mesh.positions(), b.mesh.positions());
  EXPECT_GT(a.mesh.num_triangles(), 1000u);
}

TEST(Isosurface, TooSmallVolumesAreRefused) {
  ScalarVolume v;
  v.dims = {1, 5, 5};
  v.values.assign(25, 0.f);
  Progress p;
  EXPECT_THROW(extract_isosurface(v, {}, p), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// HDF5

TEST(VolumeIo, RoundTripKeepsValuesLabelsAndAttributes) {
  ScalarVolume v = field_volume([](Vec3 q) { return q.x * q.y - q.z; }, {0.1, -0.2, 0.3}, {4.1, 2.8, 1.3}, 0.1);
  v.spacing = {0.1, 0.1, 0.1};
  v.units = "microns";
  v.labels.resize(v.num_samples());
  for (std::size_t i = 0; i < v.labels.size(); ++i) v.labels[i] = static_cast<std::int32_t>(i % 3) - 1;
  v.label_names = {"d01", "a01 (axon)"};
  v.source = "phantom.ser";
  v.command = "ultramesh-cli sdf phantom.ser -o x.h5 --spacing 0.1";
  const auto dir = test::temp_dir("h5");
  const auto file = dir / "v.h5";
  write_volume_hdf5(v, file);
  EXPECT_FALSE(std::filesystem::exists(dir / "v.h5.part"));
  Progress p;
  const ScalarVolume r = read_volume_hdf5(file, {}, p);
  EXPECT_EQ(r.dims, v.dims);
  EXPECT_EQ(r.values, v.values);
  EXPECT_EQ(r.labels, v.labels);
  EXPECT_EQ(r.label_names, v.label_names);
  EXPECT_EQ(r.origin, v.origin);
  EXPECT_EQ(r.spacing, v.spacing);
  EXPECT_EQ(r.units, "microns");
  EXPECT_EQ(r.field, "distance");
  EXPECT_EQ(r.source, v.source);
  EXPECT_EQ(r.command, v.command);
  VolumeReadOptions no_labels;
  no_labels.labels = false;
  EXPECT_TRUE(read_volume_hdf5(file, no_labels, p).labels.empty());
}

TEST(VolumeIo, ForeignDatasetsAreReadWithSingletonAxesDropped) {
  const auto f = test::shared_data() / "formats" / "hdf5" / "ilastik4ij_test_axes.h5";
  UM_REQUIRE_PATH(f);
  Progress p;
  VolumeReadOptions o;
  o.dataset = "/exported_data";  // (256, 256, 256, 1): ilastik's channel axis last
  const ScalarVolume v = read_volume_hdf5(f, o, p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{256, 256, 256}));
  EXPECT_EQ(v.units, "voxels");
  o.dataset = "/dataset_without_axes";  // 64 x 64: not a volume
  try {
    read_volume_hdf5(f, o, p);
    FAIL() << "a 2-D dataset was read as a volume";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("dataset_without_axes"), std::string::npos) << e.what();
  }
  // (7, 6, 5, 4, 3) has five axes of more than one sample.
  const auto five = test::shared_data() / "formats" / "hdf5" / "ilastik4ij_test.h5";
  EXPECT_THROW(read_volume_hdf5(five, {}, p), InvalidInput);
}

TEST(VolumeIo, BadFilesAreNamed) {
  const auto dir = test::temp_dir("bad");
  const auto text = dir / "not_hdf5.h5";
  std::ofstream(text) << "hello\n";
  Progress p;
  try {
    read_volume_hdf5(text, {}, p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("not_hdf5.h5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_volume_hdf5(dir / "missing.h5", {}, p), InvalidInput);
  ScalarVolume v;
  v.dims = {2, 2, 2};
  v.values.assign(8, 1.f);
  EXPECT_THROW(write_volume_hdf5(v, dir / "no_such_dir" / "v.h5"), IoError);
  v.values.resize(7);
  EXPECT_THROW(write_volume_hdf5(v, dir / "v.h5"), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// Contour tree and contour spectrum

namespace {

ScalarVolume random_field(unsigned seed, bool ties) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  ScalarVolume v;
  v.dims = {7, 6, 5};
  v.spacing = {0.5, 0.4, 0.3};
  v.values.resize(v.num_samples());
  for (float& f : v.values) f = ties ? std::round(u(rng) * 3) / 3 : u(rng);
  return v;
}

}  // namespace

TEST(ContourTree, TwoGaussiansMergeAtTheSaddleBetweenThem) {
  // Peaks at x = -/+1 of width 0.8; the grid has a sample at the midpoint, where the two
  // superlevel components meet at 2 exp(-1 / 0.64).
  const double w = 0.8;
  const ScalarVolume v = field_volume(
      [&](Vec3 q) {
        return std::exp(-(dot(q - Vec3{-1, 0, 0}, q - Vec3{-1, 0, 0})) / (w * w)) +
               std::exp(-(dot(q - Vec3{1, 0, 0}, q - Vec3{1, 0, 0})) / (w * w));
      },
      {-2.5, -1.5, -1.5}, {2.5, 1.5, 1.5}, 0.1);
  Progress p;
  const ContourTree t = compute_contour_tree(v, {}, p);
  std::vector<const ContourTreeNode*> maxima, splits;
  for (const auto& n : t.nodes) {
    if (n.kind == CriticalKind::maximum) maxima.push_back(&n);
    if (n.kind == CriticalKind::split || n.kind == CriticalKind::saddle) splits.push_back(&n);
  }
  ASSERT_EQ(maxima.size(), 2u);
  EXPECT_NEAR(maxima[0]->value, 1 + std::exp(-4 / (w * w)), 1e-6);  // each peak plus the tail of the other
  // The highest split is where the two peaks' components merge.
  ASSERT_FALSE(splits.empty());
  const auto top = std::max_element(splits.begin(), splits.end(),
                                    [](const auto* a, const auto* b) { return a->value < b->value; });
  EXPECT_NEAR((*top)->value, 2 * std::exp(-1 / (w * w)), 1e-6);
  const Vec3 at = v.point(static_cast<int>((*top)->sample % v.dims[0]), static_cast<int>((*top)->sample / v.dims[0] % v.dims[1]),
                          static_cast<int>((*top)->sample / (v.dims[0] * v.dims[1])));
  EXPECT_NEAR(at.x, 0, 1e-9);
  // Above the saddle two contours, just below it one.
  EXPECT_EQ(t.arcs_at((*top)->value + 1e-4).size(), 2u);
  EXPECT_EQ(t.arcs_at((*top)->value - 1e-4).size(), 1u);
}

TEST(ContourTree, ArcsAtAValueCountTheIsosurfaceComponents) {
  // The tree's arcs crossing v are the components of {f = v} in the grid: compared with the
  // open isosurfaces' components on random fields, with and without ties, at values that are
  // and are not sample values.
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const ScalarVolume v = random_field(seed, seed % 2 == 0);
    Progress p;
    ContourTreeOptions co;
    co.arc_of_samples = true;
    const ContourTree t = compute_contour_tree(v, co, p);
    ASSERT_EQ(t.nodes.size(), t.arcs.size() + 1) << "seed " << seed;
    std::size_t on_arcs = 0;
    for (const auto& a : t.arcs) {
      EXPECT_GE(t.nodes[a.upper].value, t.nodes[a.lower].value);
      EXPECT_GT(a.upper, a.lower);  // nodes are in increasing order
      on_arcs += a.samples;
    }
    EXPECT_EQ(on_arcs + t.nodes.size(), v.num_samples());
    std::vector<std::uint32_t> per_arc(t.arcs.size(), 0);
    for (std::uint32_t a : t.arc_of_sample)
      if (a != ContourTree::kNode) ++per_arc[a];
    for (std::size_t a = 0; a < t.arcs.size(); ++a) EXPECT_EQ(per_arc[a], t.arcs[a].samples);
    IsosurfaceOptions io;
    io.close_at_boundary = false;
    for (double value : {-0.77, -1.0 / 3, -0.1, 0.0, 0.25, 1.0 / 3, 0.6}) {
      io.value = static_cast<float>(value);
      const Isosurface s = extract_isosurface(v, io, p);
      EXPECT_EQ(t.arcs_at(static_cast<float>(value)).size(), s.components) << "seed " << seed << " value " << value;
    }
  }
}

TEST(ContourTree, IsTheSameOnOneAndTwoThreadsAndCancels) {
  const ScalarVolume v = random_field(3, true);
  Progress p;
  ContourTreeOptions one;
  one.threads = 1;
  const ContourTree a = compute_contour_tree(v, one, p), b = compute_contour_tree(v, {}, p);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t i = 0; i < a.nodes.size(); ++i) EXPECT_EQ(a.nodes[i].sample, b.nodes[i].sample);
  ASSERT_EQ(a.arcs.size(), b.arcs.size());
  for (std::size_t i = 0; i < a.arcs.size(); ++i) {
    EXPECT_EQ(a.arcs[i].upper, b.arcs[i].upper);
    EXPECT_EQ(a.arcs[i].lower, b.arcs[i].lower);
  }
  Progress cancelled;
  cancelled.cancel();
  EXPECT_THROW(compute_contour_tree(v, {}, cancelled), Cancelled);
}

TEST(ContourTree, EachIsosurfaceComponentFindsItsOwnArc) {
  for (unsigned seed = 11; seed <= 16; ++seed) {
    const ScalarVolume v = random_field(seed, seed % 2 == 0);
    Progress p;
    ContourTreeOptions co;
    co.arc_of_samples = true;
    const ContourTree t = compute_contour_tree(v, co, p);
    for (double value : {-0.5, -1.0 / 3, 0.0, 0.2, 1.0 / 3}) {
      IsosurfaceOptions io;
      io.close_at_boundary = false;
      io.vertex_samples = true;
      io.value = static_cast<float>(value);
      const Isosurface s = extract_isosurface(v, io, p);
      const auto arcs = arcs_of_components(t, v, s, static_cast<float>(value));
      std::vector<std::uint32_t> expected = t.arcs_at(static_cast<float>(value)), got = arcs;
      std::sort(expected.begin(), expected.end());
      std::sort(got.begin(), got.end());
      // One arc per component, every arc crossing the value once.
      EXPECT_EQ(got, expected) << "seed " << seed << " value " << value;
    }
  }
}

TEST(ContourTree, SimplificationKeepsTheTwoPeaksOfANoisyField) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  const double w = 0.8;
  ScalarVolume v = field_volume(
      [&](Vec3 q) {
        return std::exp(-(dot(q - Vec3{-1, 0, 0}, q - Vec3{-1, 0, 0})) / (w * w)) +
               std::exp(-(dot(q - Vec3{1, 0, 0}, q - Vec3{1, 0, 0})) / (w * w)) + noise(rng);
      },
      {-2.5, -1.5, -1.5}, {2.5, 1.5, 1.5}, 0.1);
  Progress p;
  const ContourTree t = compute_contour_tree(v, {}, p);
  ASSERT_GT(t.nodes.size(), 100u);  // the noise's extrema
  const SimplifiedContourTree s = simplify_contour_tree(t, 0.1);
  std::size_t maxima = 0, minima = 0;
  for (const auto& n : s.nodes) {
    maxima += n.kind == CriticalKind::maximum;
    minima += n.kind == CriticalKind::minimum;
  }
  EXPECT_EQ(maxima, 2u);
  EXPECT_EQ(minima, 1u);
  EXPECT_EQ(s.nodes.size(), s.arcs.size() + 1);
  std::size_t kept = 0;
  for (std::uint32_t a : s.arc_of_original) kept += a != SimplifiedContourTree::kPruned;
  EXPECT_GE(kept, s.arcs.size());
  // Nothing pruned below a persistence of 0.
  EXPECT_EQ(simplify_contour_tree(t, 0).arcs.size(), t.arcs.size());
}

TEST(ContourSpectrum, SphereCurvesMatchTheExactAreaAndVolume) {
  const double h = 0.05;
  const ScalarVolume v = field_volume([](Vec3 q) { return norm(q) - 1.0; }, {-2, -2, -2}, {2, 2, 2}, h);
  ContourSpectrumOptions o;
  o.samples = 21;
  o.range = std::make_pair(-0.5, 0.5);
  Progress p;
  const ContourSpectrum s = compute_contour_spectrum(v, o, p);
  ASSERT_EQ(s.values.size(), 21u);
  for (std::size_t q = 0; q < s.values.size(); ++q) {
    const double r = 1.0 + s.values[q];
    EXPECT_NEAR(s.area[q], 4 * kPi * r * r, 0.01 * 4 * kPi * r * r) << "v " << s.values[q];
    EXPECT_NEAR(s.volume[q], 4.0 / 3.0 * kPi * r * r * r, 0.01 * 4.0 / 3.0 * kPi * r * r * r) << "v " << s.values[q];
    EXPECT_NEAR(s.gradient[q], s.area[q], 0.01 * s.area[q]);  // |grad f| = 1
    if (q > 0) EXPECT_GE(s.volume[q], s.volume[q - 1]);
  }
}

TEST(ContourSpectrum, AgreesWithTheIsosurfacesAreaAndEnclosedVolume) {
  const ScalarVolume v = field_volume(
      [](Vec3 q) { return std::sin(3 * q.x) * std::cos(2 * q.y) + 0.5 * std::sin(4 * q.z) + dot(q, q); }, {-2, -2, -2},
      {2, 2, 2}, 0.1);
  ContourSpectrumOptions o;
  o.samples = 9;
  o.range = std::make_pair(0.0, 2.0);  // sublevel sets well inside the grid
  Progress p;
  const ContourSpectrum s = compute_contour_spectrum(v, o, p);
  for (std::size_t q = 0; q < s.values.size(); ++q) {
    IsosurfaceOptions io;
    io.value = s.values[q];
    const Isosurface iso = extract_isosurface(v, io, p);
    EXPECT_EQ(iso.capped_triangles, 0u);
    // The same level set of the same interpolant (the isosurface's crossings are kept 1e-4 of
    // an edge off the samples).
    EXPECT_NEAR(s.area[q], iso.area, 1e-3 * iso.area + 1e-9) << "v " << s.values[q];
    EXPECT_NEAR(s.volume[q], iso.volume, 1e-3 * iso.volume + 1e-9) << "v " << s.values[q];
  }
  ContourSpectrumOptions one = o;
  one.threads = 1;
  const ContourSpectrum s1 = compute_contour_spectrum(v, one, p);
  EXPECT_EQ(s1.area, s.area);
  EXPECT_EQ(s1.volume, s.volume);
  EXPECT_EQ(s1.gradient, s.gradient);
  // Below the minimum nothing; above the maximum the whole grid.
  ContourSpectrumOptions wide;
  wide.samples = 2;
  wide.range = std::make_pair(-10.0, 100.0);
  const ContourSpectrum w = compute_contour_spectrum(v, wide, p);
  EXPECT_EQ(w.volume[0], 0);
  EXPECT_NEAR(w.volume[1], 64.0, 1e-9);
  EXPECT_EQ(w.area[1], 0);
}

TEST(VolumeIo, AFolderOfPngImagesIsAStackInNameOrder) {
  const auto dir = test::temp_dir("png_stack");
  auto write_png = [&](const std::string& name, int w, int h, bool sixteen, int base) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = static_cast<png_uint_32>(w);
    image.height = static_cast<png_uint_32>(h);
    image.format = sixteen ? PNG_FORMAT_LINEAR_Y : PNG_FORMAT_GRAY;
    std::vector<std::uint16_t> p16(static_cast<std::size_t>(w) * h);
    std::vector<std::uint8_t> p8(p16.size());
    for (std::size_t i = 0; i < p16.size(); ++i) {
      p16[i] = static_cast<std::uint16_t>(base * 1000 + i);
      p8[i] = static_cast<std::uint8_t>(base * 10 + i);
    }
    ASSERT_TRUE(png_image_write_to_file(&image, (dir / name).string().c_str(), 0,
                                        sixteen ? static_cast<const void*>(p16.data()) : p8.data(), 0, nullptr))
        << image.message;
  };
  // Numbered without padding: slice_10 comes after slice_9.
  for (int k : {1, 2, 9, 10}) write_png("slice_" + std::to_string(k) + ".png", 5, 4, false, k);
  Progress p;
  std::vector<std::string> warnings;
  const ScalarVolume v = read_image_stack(dir, {0.004, 0.004, 0.03}, true, warnings, p);
  ASSERT_EQ(v.dims, (std::array<int, 3>{5, 4, 4}));
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(v.field, "intensity");
  EXPECT_EQ(v.at(3, 2, 0), 1 * 10 + 13);   // slice_1
  EXPECT_EQ(v.at(3, 2, 2), 9 * 10 + 13);   // slice_9
  EXPECT_EQ(v.at(0, 0, 3), 10 * 10 + 0);   // slice_10 last
  EXPECT_NEAR(v.spacing.z, 0.03, 1e-15);
  EXPECT_NEAR(v.origin.z, 0.015, 1e-15);
  // Without a voxel size: read, and said.
  read_image_stack(dir, {1, 1, 1}, false, warnings, p);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("--voxel-size"), std::string::npos);
  // 16-bit grey levels are kept.
  const auto dir16 = test::temp_dir("png16");
  for (int k : {0, 1}) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = 3;
    image.height = 2;
    image.format = PNG_FORMAT_LINEAR_Y;
    const std::uint16_t px[6] = {0, 1, 4095, 40000, 65535, static_cast<std::uint16_t>(k)};
    ASSERT_TRUE(png_image_write_to_file(&image, (dir16 / ("z" + std::to_string(k) + ".png")).string().c_str(), 0, px, 0,
                                        nullptr));
  }
  const ScalarVolume v16 = read_image_stack(dir16, {1, 1, 1}, true, warnings, p);
  EXPECT_EQ(v16.at(2, 0, 0), 4095.0f);
  EXPECT_EQ(v16.at(0, 1, 0), 40000.0f);
  EXPECT_EQ(v16.at(2, 1, 1), 1.0f);
  // A slice of another size is named.
  write_png("slice_11.png", 6, 4, false, 11);
  try {
    read_image_stack(dir, {1, 1, 1}, true, warnings, p);
    FAIL() << "a stack of two sizes was read";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("slice_11.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_volume_any(dir / "slice_1.png", "", {1, 1, 1}, false, warnings, p), InvalidInput);
}
