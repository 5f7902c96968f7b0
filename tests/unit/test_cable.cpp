// Cable models (issue 6): analytic shapes whose skeletons and figures are known, invariants of
// every model (area and volume conserved, a tree per component, parents before children,
// every triangle in one section), bad input, determinism and cancellation, the writers, and the
// real shared meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <set>

#include "algo/cable.h"
#include "core/errors.h"
#include "implicit_mesh.h"
#include "io/cable_io.h"
#include "io/mesh_io.h"
#include "test_support.h"

using namespace um;
using um::test::capsule;
using um::test::implicit_mesh;

namespace {

constexpr double kPi = 3.14159265358979323846;

SurfaceMesh capsule_mesh(double length, double radius, double h) {
  return implicit_mesh(capsule({0, 0, 0}, {length, 0, 0}, radius), {-radius - 2 * h, -radius - 2 * h, -radius - 2 * h},
                       {length + radius + 2 * h, radius + 2 * h, radius + 2 * h}, h);
}

/// A Y: a trunk along -x and two branches at +-45 degrees, joined smoothly at the origin.
SurfaceMesh y_mesh(double h) {
  const auto trunk = capsule({-6, 0, 0}, {0, 0, 0}, 1.0);
  const auto up = capsule({0, 0, 0}, {4, 4, 0}, 0.7);
  const auto down = capsule({0, 0, 0}, {4, -4, 0}, 0.7);
  return implicit_mesh([&](Vec3 p) { return std::min({trunk(p), up(p), down(p)}); }, {-7.5, -5.5, -1.5},
                       {5.5, 5.5, 1.5}, h);
}

SurfaceMesh torus_mesh(double R, double r, double h) {
  return implicit_mesh(
      [=](Vec3 p) {
        const double q = std::sqrt(p.x * p.x + p.y * p.y) - R;
        return std::sqrt(q * q + p.z * p.z) - r;
      },
      {-R - r - 2 * h, -R - r - 2 * h, -r - 2 * h}, {R + r + 2 * h, R + r + 2 * h, r + 2 * h}, h);
}

/// `into` with the triangles of `other` appended (reversed when `flip`).
void append_mesh(SurfaceMesh& into, const SurfaceMesh& other, bool flip = false) {
  const auto offset = static_cast<std::uint32_t>(into.num_vertices());
  for (const Vec3& p : other.positions()) into.add_vertex(p);
  for (const auto& t : other.triangles())
    into.add_triangle(t[0] + offset, (flip ? t[2] : t[1]) + offset, (flip ? t[1] : t[2]) + offset);
}

std::size_t children_of(const CableModel& m, std::size_t i) {
  std::size_t n = 0;
  for (const auto& s : m.sections) n += s.parent == static_cast<int>(i);
  return n;
}

/// What every model must satisfy, whatever the shape.
void expect_model_invariants(const SurfaceMesh& mesh, const CableModel& m) {
  ASSERT_FALSE(m.sections.empty());
  EXPECT_NEAR(m.cable_area(), mesh.area(), 1e-9 * mesh.area());
  EXPECT_NEAR(m.cable_volume(), mesh.signed_volume(), 1e-9 * mesh.signed_volume());
  double area = 0, volume = 0;
  std::size_t triangles = 0, roots = 0;
  for (std::size_t i = 0; i < m.sections.size(); ++i) {
    const CableSection& s = m.sections[i];
    area += s.area, volume += s.volume, triangles += s.triangles;
    EXPECT_GT(s.volume, 0) << "section " << i;
    EXPECT_GT(s.length, 0) << "section " << i;
    EXPECT_GT(s.diameter, 0) << "section " << i;
    EXPECT_NEAR(kPi * s.diameter * s.length, s.area, 1e-9 * s.area) << "section " << i;
    EXPECT_NEAR(0.25 * kPi * s.diameter * s.diameter * s.length, s.volume, 1e-9 * s.volume) << "section " << i;
    EXPECT_LT(s.parent, static_cast<int>(i)) << "parents come first";
    EXPECT_GE(s.parent_x, 0.0);
    EXPECT_LE(s.parent_x, 1.0);
    EXPECT_GE(s.axis.size(), 2u);
    roots += s.parent < 0;
  }
  EXPECT_NEAR(area, mesh.area(), 1e-9 * mesh.area());
  EXPECT_NEAR(volume, mesh.signed_volume(), 1e-9 * mesh.signed_volume()) << "the closed regions tessellate the object";
  EXPECT_EQ(triangles, mesh.num_triangles());
  ASSERT_EQ(m.triangle_section.size(), mesh.num_triangles());
  for (std::int32_t s : m.triangle_section) ASSERT_TRUE(s >= 0 && s < static_cast<int>(m.sections.size()));
  // A forest: tree interfaces = sections - trees; the rest are the cycles cut.
  std::size_t tree_interfaces = 0;
  for (const auto& c : m.interfaces) tree_interfaces += !c.cut;
  EXPECT_EQ(tree_interfaces, m.sections.size() - roots);
  EXPECT_EQ(m.interfaces.size() - tree_interfaces, m.cycles_cut);
  EXPECT_EQ(static_cast<std::size_t>(m.genus), m.cycles_cut + m.handles_inside_sections);
}

}  // namespace

TEST(Cable, CapsuleIsOneChainWithItsRadius) {
  const double length = 10, radius = 1;
  const SurfaceMesh mesh = capsule_mesh(length, radius, 0.12);
  NullProgress progress;
  const CableModel m = build_cable_model(mesh, CableOptions{}, progress);
  expect_model_invariants(mesh, m);
  EXPECT_EQ(m.cycles_cut, 0u);
  EXPECT_GE(m.sections.size(), 3u);
  std::size_t roots = 0;
  for (std::size_t i = 0; i < m.sections.size(); ++i) {
    EXPECT_LE(children_of(m, i) + (m.sections[i].parent >= 0), 2u) << "a chain: no section has three neighbours";
    roots += m.sections[i].parent < 0;
  }
  EXPECT_EQ(roots, 1u);
  // Sections away from the caps are cylinders of the capsule's radius.
  for (const CableSection& s : m.sections) {
    const double x = 0.5 * (s.axis.front().x + s.axis.back().x);
    if (x > 2 && x < length - 2) {
      EXPECT_NEAR(s.diameter, 2 * radius, 0.1 * radius) << "at x = " << x;
    }
  }
  // The axes run along the capsule, end to end.
  double along = 0;
  for (const CableSection& s : m.sections) along += s.axis_length;
  EXPECT_NEAR(along, length + 2 * radius, 0.1 * length);
}

TEST(Cable, YHasOneBranchPointAndThreeTips) {
  const SurfaceMesh mesh = y_mesh(0.12);
  NullProgress progress;
  const CableModel m = build_cable_model(mesh, CableOptions{}, progress);
  expect_model_invariants(mesh, m);
  EXPECT_EQ(m.cycles_cut, 0u);
  std::size_t tips = 0, branch_points = 0;
  for (std::size_t i = 0; i < m.sections.size(); ++i) {
    const std::size_t neighbours = children_of(m, i) + (m.sections[i].parent >= 0);
    tips += neighbours == 1;
    branch_points += neighbours >= 3;
  }
  EXPECT_EQ(tips, 3u);
  EXPECT_EQ(branch_points, 1u);
  // The root is the thickest section: on the trunk (radius 1), not on a branch (0.7).
  EXPECT_LT(0.5 * (m.sections[0].axis.front().x + m.sections[0].axis.back().x), 0.5);
}

TEST(Cable, TorusCycleIsCutAndReported) {
  const SurfaceMesh mesh = torus_mesh(3, 0.8, 0.12);
  NullProgress progress;
  const CableModel m = build_cable_model(mesh, CableOptions{}, progress);
  expect_model_invariants(mesh, m);
  EXPECT_EQ(m.genus, 1);
  EXPECT_EQ(m.cycles_cut, 1u) << "genus 1: one cycle, cut at one interface";
  EXPECT_EQ(m.handles_inside_sections, 0u);
  bool warned = false;
  for (const auto& w : m.warnings) warned = warned || w.find("cut to break cycles") != std::string::npos;
  EXPECT_TRUE(warned);
  // The cut is at the weakest (shortest) ring.
  double shortest = 1e300, cut = 0;
  for (const auto& c : m.interfaces) {
    shortest = std::min(shortest, c.perimeter);
    if (c.cut) cut = c.perimeter;
  }
  EXPECT_EQ(cut, shortest);
}

TEST(Cable, ComponentsBecomeSeparateTrees) {
  SurfaceMesh a = capsule_mesh(6, 0.8, 0.15);
  const SurfaceMesh b = implicit_mesh(capsule({0, 5, 0}, {6, 5, 0}, 0.5), {-1, 4, -1}, {7, 6, 1}, 0.15);
  append_mesh(a, b);
  NullProgress progress;
  const CableModel m = build_cable_model(a, CableOptions{}, progress);
  expect_model_invariants(a, m);
  EXPECT_EQ(m.components, 2u);
  std::size_t roots = 0;
  for (const auto& s : m.sections) roots += s.parent < 0;
  EXPECT_EQ(roots, 2u);
}

TEST(Cable, SelfIntersectingInputIsReducedWithAWarning) {
  // Two capsules crossing each other, as one mesh: closed, manifold and outward, but the
  // regions around the crossing overlap in space. Before, the model came without a word.
  SurfaceMesh crossing = capsule_mesh(6, 0.8, 0.15);
  append_mesh(crossing, implicit_mesh(capsule({3, -3, 0}, {3, 3, 0}, 0.6), {1.5, -4, -1.5}, {4.5, 4, 1.5}, 0.15));
  NullProgress progress;
  const CableModel m = build_cable_model(crossing, CableOptions{}, progress);
  expect_model_invariants(crossing, m);
  EXPECT_GT(m.input_self_intersecting_pairs, 0);
  bool warned = false;
  for (const std::string& w : m.warnings) warned = warned || w.find("intersects itself") != std::string::npos;
  EXPECT_TRUE(warned);

  const CableModel clean = build_cable_model(capsule_mesh(6, 0.8, 0.15), CableOptions{}, progress);
  EXPECT_EQ(clean.input_self_intersecting_pairs, 0);
  for (const std::string& w : clean.warnings) EXPECT_EQ(w.find("intersects itself"), std::string::npos) << w;

  CableOptions unchecked;
  unchecked.check_self_intersections = false;
  EXPECT_EQ(build_cable_model(crossing, unchecked, progress).input_self_intersecting_pairs, -1);
}

TEST(Cable, CavityWallHollowsTheSectionAroundIt) {
  // A capsule with a spherical cavity: the cavity's wall is a second component facing inward.
  SurfaceMesh m = capsule_mesh(6, 1, 0.15);
  const SurfaceMesh ball = implicit_mesh([](Vec3 p) { return norm(p - Vec3{3, 0, 0}) - 0.5; }, {2.2, -0.8, -0.8},
                                         {3.8, 0.8, 0.8}, 0.15);
  append_mesh(m, ball, /*flip=*/true);
  NullProgress progress;
  const CableModel model = build_cable_model(m, CableOptions{}, progress);
  expect_model_invariants(m, model);
  EXPECT_EQ(model.cavities_merged, 1u);
  std::size_t roots = 0;
  for (const auto& s : model.sections) roots += s.parent < 0;
  EXPECT_EQ(roots, 1u) << "the cavity is not a cable of its own";
}

TEST(Cable, SameInputSameModel) {
  const SurfaceMesh mesh = y_mesh(0.15);
  NullProgress p1, p2;
  const CableModel a = build_cable_model(mesh, CableOptions{}, p1);
  const CableModel b = build_cable_model(mesh, CableOptions{}, p2);
  EXPECT_EQ(a.triangle_section, b.triangle_section);
  EXPECT_EQ(cable_hoc(a, "y", 1, "test"), cable_hoc(b, "y", 1, "test"));
  EXPECT_EQ(cable_swc(a, "y", 1, "test", 0), cable_swc(b, "y", 1, "test", 0));
}

TEST(Cable, CoarserAspectGivesFewerLongerSections) {
  const SurfaceMesh mesh = capsule_mesh(10, 0.5, 0.1);
  NullProgress p1, p2;
  CableOptions fine, coarse;
  fine.min_aspect = 0.5;
  coarse.min_aspect = 3;
  const CableModel a = build_cable_model(mesh, fine, p1);
  const CableModel b = build_cable_model(mesh, coarse, p2);
  expect_model_invariants(mesh, a);
  expect_model_invariants(mesh, b);
  EXPECT_GT(a.sections.size(), b.sections.size());
}

/// For each pair of sections, the largest |x - mean x| over the vertices of the mesh edges
/// between them: on a capsule along x, how far an interface is from a cross-section.
std::map<std::pair<int, int>, double> interface_x_spread(const SurfaceMesh& mesh, const CableModel& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> by_edge;
  const auto& T = mesh.triangles();
  for (std::size_t t = 0; t < T.size(); ++t)
    for (int k = 0; k < 3; ++k) by_edge[std::minmax(T[t][k], T[t][(k + 1) % 3])].push_back(t);
  std::map<std::pair<int, int>, std::vector<double>> xs;
  for (const auto& [e, ts] : by_edge) {
    const int a = m.triangle_section[ts[0]], b = m.triangle_section[ts[1]];
    if (a == b) continue;
    auto& v = xs[std::minmax(a, b)];
    v.push_back(mesh.positions()[e.first].x);
    v.push_back(mesh.positions()[e.second].x);
  }
  std::map<std::pair<int, int>, double> spread;
  for (const auto& [key, v] : xs) {
    double mean = 0, worst = 0;
    for (double x : v) mean += x / v.size();
    for (double x : v) worst = std::max(worst, std::fabs(x - mean));
    spread[key] = worst;
  }
  return spread;
}

TEST(Cable, PlaneFittingMakesInterfacesCrossSections) {
  const double h = 0.12;
  const SurfaceMesh mesh = capsule_mesh(10, 1, h);
  NullProgress p1, p2;
  CableOptions no_planes;
  no_planes.fit_planes = false;
  const CableModel fitted = build_cable_model(mesh, CableOptions{}, p1);
  const CableModel raw = build_cable_model(mesh, no_planes, p2);
  EXPECT_GT(fitted.planes_cut, 0u);
  EXPECT_EQ(fitted.planes_kept, 0u);
  // Along the capsule the cut rings lie within a triangle of a plane x = const; the rings of
  // the skeleton's own correspondence wander further.
  double worst_fitted = 0, worst_raw = 0;
  for (const auto& [key, spread] : interface_x_spread(mesh, fitted)) worst_fitted = std::max(worst_fitted, spread);
  for (const auto& [key, spread] : interface_x_spread(mesh, raw)) worst_raw = std::max(worst_raw, spread);
  EXPECT_LT(worst_fitted, 1.5 * h);
  EXPECT_LT(worst_fitted, worst_raw);
}

TEST(Cable, OpenMeshIsRefusedWithWhatToDo) {
  SurfaceMesh mesh = capsule_mesh(4, 1, 0.25);
  SurfaceMesh open;
  for (const Vec3& p : mesh.positions()) open.add_vertex(p);
  for (std::size_t t = 1; t < mesh.num_triangles(); ++t)
    open.add_triangle(mesh.triangles()[t][0], mesh.triangles()[t][1], mesh.triangles()[t][2]);
  NullProgress progress;
  try {
    build_cable_model(open, CableOptions{}, progress);
    FAIL() << "an open mesh was accepted";
  } catch (const TopologyError& e) {
    EXPECT_NE(std::string(e.what()).find("boundary edge"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("verify"), std::string::npos) << e.what();
  }
}

TEST(Cable, InwardMeshIsRefused) {
  const SurfaceMesh mesh = capsule_mesh(4, 1, 0.25);
  SurfaceMesh flipped;
  for (const Vec3& p : mesh.positions()) flipped.add_vertex(p);
  for (const auto& t : mesh.triangles()) flipped.add_triangle(t[0], t[2], t[1]);
  NullProgress progress;
  EXPECT_THROW(build_cable_model(flipped, CableOptions{}, progress), TopologyError);
}

TEST(Cable, CancelledBeforeItStartsThrows) {
  const SurfaceMesh mesh = capsule_mesh(4, 1, 0.2);
  NullProgress progress;
  progress.cancel();
  EXPECT_THROW(build_cable_model(mesh, CableOptions{}, progress), Cancelled);
}

TEST(Cable, CancelledDuringContractionThrows) {
  // Cancels at the first progress report of the contraction, i.e. between two of its steps.
  struct CancelOnContraction : Progress {
    int reports = 0;
    void report(const std::string& stage, double) override {
      if (stage.find("contracting") != std::string::npos && ++reports == 2) cancel();
    }
  } progress;
  const SurfaceMesh mesh = capsule_mesh(6, 1, 0.15);
  EXPECT_THROW(build_cable_model(mesh, CableOptions{}, progress), Cancelled);
  EXPECT_EQ(progress.reports, 2);
}

TEST(CableIo, HocDeclaresEverySectionAndConnectsTheTree) {
  const SurfaceMesh mesh = y_mesh(0.15);
  NullProgress progress;
  const CableModel m = build_cable_model(mesh, CableOptions{}, progress);
  const std::string hoc = cable_hoc(m, "d01 spine", 0.001, "test");
  EXPECT_NE(hoc.find("create d01_spine[" + std::to_string(m.sections.size()) + "]"), std::string::npos);
  std::size_t connects = 0, pos = 0;
  while ((pos = hoc.find("\nconnect ", pos)) != std::string::npos) ++connects, ++pos;
  EXPECT_EQ(connects, m.sections.size() - 1);
  // Lengths in microns: a 0.001 scale turns the Y's unit lengths into nanometre-size sections.
  const std::regex length_line("L = ([0-9.e+-]+)");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(hoc, match, length_line));
  EXPECT_NEAR(std::stod(match[1]), m.sections[0].length * 0.001, 1e-12);
}

TEST(CableIo, SwcRadiiGiveTheMeshAreaOnACapsule) {
  const SurfaceMesh mesh = capsule_mesh(10, 1, 0.12);
  NullProgress progress;
  const CableModel m = build_cable_model(mesh, CableOptions{}, progress);
  const SwcFigures f = swc_figures(m, 1.0);
  EXPECT_NEAR(f.area, mesh.area(), 0.01 * mesh.area());
  EXPECT_NEAR(f.length, 12, 1.2);
  const std::string swc = cable_swc(m, "c", 1.0, "test", cable_trees(m).front());
  std::size_t roots = 0, points = 0;
  for (std::size_t at = 0; at < swc.size();) {
    const std::size_t end = swc.find('\n', at);
    const std::string line = swc.substr(at, end - at);
    at = end + 1;
    if (line.empty() || line[0] == '#') continue;
    ++points;
    roots += line.size() >= 3 && line.compare(line.size() - 3, 3, " -1") == 0;
  }
  EXPECT_EQ(roots, 1u);
  EXPECT_GT(points, m.sections.size());
}

TEST(CableIo, HocIdentifiers) {
  EXPECT_EQ(hoc_identifier("d01sp32"), "d01sp32");
  EXPECT_EQ(hoc_identifier("D23a b-c"), "D23a_b_c");
  EXPECT_EQ(hoc_identifier("3spine"), "n3spine");
  EXPECT_EQ(hoc_identifier("area"), "area_sec");
  EXPECT_EQ(hoc_identifier(""), "object");
}

TEST(CableReal, KinneyNeuropilMeshes) {
  const auto dir = test::shared_data() / "meshes/neuropil_kinney/meshheal";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  std::size_t reduced = 0;
  for (const char* name : {"a001_healed.mesh", "a004_healed.mesh"}) {
    const auto path = dir / name;
    if (!std::filesystem::exists(path)) continue;
    for (const NamedMesh& nm : read_meshes(path)) {
      NullProgress progress;
      const CableModel m = build_cable_model(nm.mesh, CableOptions{}, progress);
      SCOPED_TRACE(name);
      expect_model_invariants(nm.mesh, m);
      EXPECT_GE(m.sections.size(), 3u);
      // a001's healed axon has 4 self-intersecting pairs (meshcheck agrees): said, not hidden.
      if (std::string(name) == "a001_healed.mesh") {
        EXPECT_EQ(m.input_self_intersecting_pairs, 4);
      }
      ++reduced;
    }
  }
  EXPECT_GE(reduced, 1u);
}
