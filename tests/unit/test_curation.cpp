// 2-D curation over a corpus ordered by degeneracy: apart, near, touching along an edge,
// crossing, three meeting at a point, nested, duplicated; then real series. Every result must
// have all pairs of objects at least δ apart on every section (checked independently by
// check_section_gaps), simple contours, the losses shared symmetrically, and no dependence on
// the order of objects or contours.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "algo/contour_validity.h"
#include "algo/curation.h"
#include "algo/phantom.h"
#include "io/label_polygons.h"
#include "io/readers.h"
#include "ops/reconstruct.h"
#include "label_images.h"
#include "test_support.h"

using namespace um;

namespace {

constexpr double kDelta = 0.01;

std::vector<Vec2> rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

std::vector<Vec2> circle(double cx, double cy, double r, int n, double phase = 0) {
  std::vector<Vec2> p;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2 * M_PI * i / n;
    p.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  return p;
}

struct OneSection {
  std::vector<std::pair<std::string, std::vector<Vec2>>> contours;
  Series series() const {
    Series s;
    Section sec;
    sec.index = 1;
    int line = 10;
    for (const auto& [name, pts] : contours) {
      Contour c;
      c.name = name;
      c.points = pts;
      c.source_line = line++;
      sec.contours.push_back(c);
    }
    s.sections.push_back(sec);
    apply_reconstruct_z_rule(s);
    return s;
  }
};

double object_area(const Series& s, const std::string& name) {
  // even-odd over the object's contours of the first section (they do not cross)
  double a = 0;
  const auto& cs = s.sections.front().contours;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    if (cs[i].name != name) continue;
    int depth = 0;
    for (std::size_t j = 0; j < cs.size(); ++j)
      if (j != i && cs[j].name == name) {
        // containment by one vertex (contours of one object do not cross after curation)
        bool in = false;
        const auto& r = cs[j].points;
        const Vec2 p = cs[i].points.front();
        for (std::size_t k = 0, l = r.size() - 1; k < r.size(); l = k++)
          if ((r[k].y > p.y) != (r[l].y > p.y) &&
              p.x < (r[l].x - r[k].x) * (p.y - r[k].y) / (r[l].y - r[k].y) + r[k].x)
            in = !in;
        depth += in;
      }
    a += (depth % 2 ? -1 : 1) * std::abs(signed_area(cs[i].points));
  }
  return a;
}

std::size_t contour_count(const Series& s, const std::string& name) {
  std::size_t n = 0;
  for (const Contour& c : s.sections.front().contours) n += c.name == name;
  return n;
}

// The curated series satisfies criterion 4 by the independent check, and its contours are simple.
void expect_separated(const CurationResult& r, const std::string& label) {
  EXPECT_TRUE(r.remaining.empty()) << label << ": " << r.remaining.size() << " pairs still closer than delta, first "
                                   << (r.remaining.empty() ? "" : r.remaining.front().a + " / " + r.remaining.front().b);
  Progress p;
  double gap = 0;
  EXPECT_TRUE(check_section_gaps(r.series, kDelta, &gap, 1, p).empty()) << label;
  EXPECT_GE(gap, kDelta) << label;
  const ContourValidityReport v = check_contours(r.series, p);
  EXPECT_EQ(v.self_intersecting, 0u) << label;
  EXPECT_EQ(v.zero_area, 0u) << label;
}

CurationResult run(const Series& s, std::size_t threads = 1, double simplify = CurationOptions{}.simplify) {
  Progress p;
  CurationOptions o;
  o.delta = kDelta;
  o.threads = threads;
  o.simplify = simplify;
  return curate(s, o, p);
}

std::size_t point_count(const Series& s) {
  std::size_t n = 0;
  for (const Section& sec : s.sections)
    for (const Contour& c : sec.contours) n += c.points.size();
  return n;
}

// One section of a label image (Voronoi cells of random seeds, with random pixels flipped to a
// neighbour's label: staircases, saddles, one-pixel necks and islands) traced as exact
// pixel-boundary rings, pixels `pixel` wide.
using um::test::label_image_section;

// The object's contours as a canonical set of point lists (start at the smallest point).
std::vector<std::vector<Vec2>> canonical(const Series& s, const std::string& name) {
  std::vector<std::vector<Vec2>> out;
  for (const Contour& c : s.sections.front().contours) {
    if (c.name != name) continue;
    auto pts = c.points;
    auto less = [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
    std::rotate(pts.begin(), std::min_element(pts.begin(), pts.end(), less), pts.end());
    out.push_back(pts);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.front().x < b.front().x || (a.front().x == b.front().x && a.front().y < b.front().y);
  });
  return out;
}

}  // namespace

TEST(Curation, ApartObjectsKeepTheirPointsExactly) {
  OneSection in;
  in.contours = {{"a", rect(0, 0, 1, 1)}, {"b", rect(1 + 1.5 * kDelta, 0, 2, 1)}};
  const Series s = in.series();
  const CurationResult r = run(s);
  expect_separated(r, "apart");
  EXPECT_TRUE(r.changes.empty());
  EXPECT_EQ(r.series.sections.front().contours.size(), 2u);
  EXPECT_EQ(r.series.sections.front().contours[0].points, s.sections.front().contours[0].points);
  EXPECT_EQ(r.series.sections.front().contours[1].points, s.sections.front().contours[1].points);
}

TEST(Curation, NearMissIsSplitInTheMiddle) {
  OneSection in;
  in.contours = {{"a", rect(0, 0, 1, 1)}, {"b", rect(1 + 0.4 * kDelta, 0, 2, 1)}};
  const CurationResult r = run(in.series(), 1, 0);  // no simplification: the trims are exactly as needed
  expect_separated(r, "near");
  ASSERT_EQ(r.changes.size(), 2u);
  const double la = 1 - object_area(r.series, "a"), lb = (1 - 0.4 * kDelta) - object_area(r.series, "b");
  // each must lose at least (δ - gap)/2 = 0.3δ of its side, and not much more: the cells are
  // placed within a growth step (δ/8) and the polygonal discs add a little
  EXPECT_GE(la, 0.3 * kDelta);
  EXPECT_LE(la, (0.3 + 0.125) * kDelta);
  EXPECT_NEAR(la, lb, 1e-9);
  EXPECT_LE(r.min_gap_after, 1.25 * kDelta) << "trimmed much more than needed";
}

TEST(Curation, SharedEdgeIsSplitSymmetrically) {
  // label-volume outlines share edges exactly
  OneSection in;
  in.contours = {{"a", rect(0, 0, 1, 1)}, {"b", rect(1, 0, 2, 1)}};
  const CurationResult r = run(in.series(), 1, 0);
  expect_separated(r, "shared edge");
  const double la = 1 - object_area(r.series, "a"), lb = 1 - object_area(r.series, "b");
  EXPECT_NEAR(la, 0.5 * kDelta, 0.1 * kDelta);
  EXPECT_NEAR(lb, la, 0.02 * kDelta) << "the split must not favour either side";
}

TEST(Curation, CrossingTracesShareTheOverlap) {
  OneSection in;
  in.contours = {{"a", circle(0, 0, 0.3, 64)}, {"b", circle(0.5, 0, 0.3, 64, 0.01)}};
  const Series s = in.series();
  const CurationResult r = run(s);
  expect_separated(r, "crossing");
  EXPECT_EQ(r.overlapping_pairs, 1u);
  const double la = object_area(s, "a") - object_area(r.series, "a");
  const double lb = object_area(s, "b") - object_area(r.series, "b");
  EXPECT_GT(la, 0);
  EXPECT_NEAR(la, lb, 0.02 * std::max(la, lb)) << "mirror-image traces must lose the same area";
  EXPECT_EQ(contour_count(r.series, "a"), 1u);
  EXPECT_EQ(contour_count(r.series, "b"), 1u);
}

TEST(Curation, DoesNotDependOnTheOrderOfObjectsOrContours) {
  OneSection in;
  in.contours = {{"a", circle(0, 0, 0.3, 50)}, {"b", circle(0.5, 0.05, 0.3, 61)}, {"c", circle(0.25, 0.4, 0.25, 40)}};
  const CurationResult r1 = run(in.series());
  OneSection swapped;
  swapped.contours = {in.contours[2], in.contours[0], in.contours[1]};
  for (auto& c : swapped.contours) std::reverse(c.second.begin(), c.second.end());  // orientation too
  const CurationResult r2 = run(swapped.series());
  expect_separated(r1, "order 1");
  expect_separated(r2, "order 2");
  for (const char* name : {"a", "b", "c"}) {
    const auto c1 = canonical(r1.series, name), c2 = canonical(r2.series, name);
    ASSERT_EQ(c1.size(), c2.size()) << name;
    for (std::size_t i = 0; i < c1.size(); ++i) {
      // the same region: equal areas and the same point set up to the ring's direction
      EXPECT_NEAR(std::abs(signed_area(c1[i])), std::abs(signed_area(c2[i])), 1e-12) << name;
      auto s1 = c1[i], s2 = c2[i];
      auto less = [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
      std::sort(s1.begin(), s1.end(), less);
      std::sort(s2.begin(), s2.end(), less);
      EXPECT_EQ(s1, s2) << name;
    }
  }
}

TEST(Curation, ThreeObjectsMeetingAtOnePoint) {
  // three wedges that overlap around the origin
  OneSection in;
  for (int k = 0; k < 3; ++k) {
    const double a0 = 2 * M_PI * k / 3 - 0.2, a1 = 2 * M_PI * (k + 1) / 3 + 0.2;
    std::vector<Vec2> w{{0.02 * std::cos(a0 + M_PI), 0.02 * std::sin(a0 + M_PI)}};
    for (int i = 0; i <= 20; ++i) {
      const double a = a0 + (a1 - a0) * i / 20;
      w.push_back({0.5 * std::cos(a), 0.5 * std::sin(a)});
    }
    in.contours.push_back({std::string(1, char('a' + k)), w});
  }
  const Series s = in.series();
  const CurationResult r = run(s);
  if (std::getenv("UM_TEST_DUMP")) {
    Progress p;
    write_reconstruct(r.series, "/tmp/three", "three", p);
    write_reconstruct(s, "/tmp/three_in", "three", p);
  }
  expect_separated(r, "three");
  std::vector<double> loss;
  for (const char* n : {"a", "b", "c"}) {
    loss.push_back(object_area(s, n) - object_area(r.series, n));
    EXPECT_EQ(contour_count(r.series, n), 1u) << n;
  }
  for (double l : loss) EXPECT_NEAR(l, loss[0], 0.05 * loss[0]) << "rotational symmetry";
}

TEST(Curation, NestedObjectKeepsItsAreaAndTheContainerGetsAHole) {
  OneSection in;
  in.contours = {{"dendrite", circle(0, 0, 1, 80)}, {"mito", circle(0.2, 0.1, 0.2, 40)}};
  const Series s = in.series();
  const CurationResult r = run(s);
  expect_separated(r, "nested");
  EXPECT_EQ(r.nested_pairs, 1u);
  EXPECT_NEAR(object_area(r.series, "mito"), object_area(s, "mito"), 1e-12) << "the organelle keeps its trace";
  EXPECT_EQ(contour_count(r.series, "dendrite"), 2u) << "outline and a hole";
  const double hole = object_area(s, "dendrite") - object_area(r.series, "dendrite");
  EXPECT_GT(hole, object_area(s, "mito"));
  EXPECT_LT(hole, M_PI * std::pow(0.2 + 1.2 * kDelta, 2));
  bool reported = false;
  for (const std::string& w : r.warnings) reported = reported || w.find("criterion 5") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Curation, DuplicateTraceGoesToTheFirstName) {
  OneSection in;
  in.contours = {{"z_copy", rect(0, 0, 1, 1)}, {"a", rect(0, 0, 1, 1)}};
  const CurationResult r = run(in.series());
  expect_separated(r, "duplicate");
  EXPECT_NEAR(object_area(r.series, "a"), 1.0, 1e-12);
  EXPECT_EQ(contour_count(r.series, "z_copy"), 0u);
  ASSERT_EQ(r.objects_removed.size(), 1u);
  EXPECT_EQ(r.objects_removed.front(), "z_copy");
  bool reported = false;
  for (const std::string& w : r.warnings) reported = reported || w.find("z_copy") != std::string::npos;
  EXPECT_TRUE(reported) << "a removed trace must be reported";
}

TEST(Curation, OverlappingContoursOfOneObjectAreMerged) {
  OneSection in;
  in.contours = {{"a", rect(0, 0, 1, 1)}, {"a", rect(0.5, 0.5, 1.5, 1.5)}};
  const CurationResult r = run(in.series());
  expect_separated(r, "same object");
  EXPECT_EQ(contour_count(r.series, "a"), 1u);
  EXPECT_NEAR(object_area(r.series, "a"), 1.75, 1e-12);
  ASSERT_EQ(r.changes.size(), 1u);
}

TEST(Curation, SameResultOnOneAndTwoThreads) {
  PhantomOptions po;
  po.seed = 5;
  po.overlap_pairs = 3;
  po.min_gap = 0.004;
  const Series s = generate_phantom(po);
  const CurationResult a = run(s, 1), b = run(s, 2);
  expect_separated(a, "phantom");
  ASSERT_EQ(a.series.sections.size(), b.series.sections.size());
  for (std::size_t i = 0; i < a.series.sections.size(); ++i) {
    const auto& ca = a.series.sections[i].contours;
    const auto& cb = b.series.sections[i].contours;
    ASSERT_EQ(ca.size(), cb.size());
    for (std::size_t k = 0; k < ca.size(); ++k) EXPECT_EQ(ca[k].points, cb[k].points);
  }
}

TEST(Curation, RejectsANonPositiveDelta) {
  OneSection in;
  in.contours = {{"a", rect(0, 0, 1, 1)}};
  Progress p;
  CurationOptions o;
  o.delta = 0;
  EXPECT_THROW(curate(in.series(), o, p), InvalidInput);
}

TEST(Curation, RealSeriesEndSeparated) {
  const auto path = test::shared_data() / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  UM_REQUIRE_PATH(path);
  Progress p;
  Series s = read_reconstruct(path, p);
  s.sections.resize(std::min<std::size_t>(s.sections.size(), 30));  // the first 30 sections: ~5 s
  const CurationResult r = run(s, 0);
  EXPECT_GT(r.close_pairs, 100u) << "real tracings overlap";
  expect_separated(r, "excel");
}

TEST(Curation, EveryPieceOfAManyPieceObjectIsCheckedForNesting) {
  // Microtubule dots traced as one object: the first dot lies outside the dendrite, the second
  // inside it with its outline far from the dendrite's. Only the first ring was tested once, and
  // the inner dot was left overlapping the dendrite (excel D07 / D07_MT_High, section 199).
  OneSection in;
  in.contours = {{"dendrite", circle(0, 0, 1, 80)}, {"dots", circle(1.5, 0, 0.05, 16)}, {"dots", circle(0.2, 0.1, 0.05, 16)}};
  const CurationResult r = run(in.series());
  expect_separated(r, "dots");
  EXPECT_GE(r.close_pairs, 1u);
  // The dendrite no longer covers the inner dot's centre.
  const auto& cs = r.series.sections.front().contours;
  bool inside = false;
  for (const Contour& c : cs)
    if (c.name == "dendrite") {
      const Vec2 p{0.2, 0.1};
      bool in_ring = false;
      const auto& q = c.points;
      for (std::size_t k = 0, l = q.size() - 1; k < q.size(); l = k++)
        if ((q[k].y > p.y) != (q[l].y > p.y) && p.x < (q[l].x - q[k].x) * (p.y - q[k].y) / (q[l].y - q[k].y) + q[k].x)
          in_ring = !in_ring;
      inside = inside != in_ring;
    }
  EXPECT_FALSE(inside);
}

TEST(Curation, SimplifiedTrimsOfPixelOutlinesKeepTheGapWithFewerPoints) {
  // Label images share every boundary, pixel staircases included; the trims' rounded corners
  // multiplied the points of the pinky40 labels 7.6 times. Simplified within δ/8 (the trims
  // reaching δ/8 further), the contours must stay simple, apart and nested, lose at most about
  // δ/8 more of their sides, and keep fewer points. Over seeds: saddles, necks, islands.
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const Series s = label_image_section(seed, 24, 5, 0.032);
    const std::string label = "seed " + std::to_string(seed);
    const CurationResult exact = run(s, 1, 0), simple = run(s, 1, 0.125);
    expect_separated(exact, label + " (not simplified)");
    expect_separated(simple, label + " (simplified)");
    EXPECT_GE(simple.min_gap_after, kDelta) << label;
    EXPECT_LT(point_count(simple.series), 0.7 * point_count(exact.series)) << label;
    // The extra loss is at most a strip of δ/8 (and the rounding of the polygonal discs) along
    // the boundary: bounded by the perimeter of everything traced.
    double perimeter = 0;
    for (const Contour& c : s.sections.front().contours)
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const Vec2 d = c.points[(i + 1) % c.points.size()] - c.points[i];
        perimeter += std::hypot(d.x, d.y);
      }
    EXPECT_LE(simple.area_removed - exact.area_removed, 0.2 * kDelta * perimeter) << label;
    EXPECT_GE(simple.area_removed, exact.area_removed * 0.999) << label;
    // Same result whatever the thread count.
    const CurationResult again = run(s, 2, 0.125);
    for (const auto& [name, unused] : std::map<std::string, int>{{"label_1", 0}, {"label_3", 0}})
      EXPECT_EQ(canonical(again.series, name), canonical(simple.series, name)) << label;
  }
}

TEST(Curation, APointTrimmedAlikeOnTwoSectionsGetsTheSameCoordinates) {
  // Each cluster of objects is curated in coordinates relative to its own centre. The same trim
  // point on two sections (a shared label boundary, with the clusters' boxes differing) came back
  // as two doubles a unit in the last place apart; the tiler then found a vertex of one section
  // exactly on the other's edge next to a vertex of its own it could not separate ("a constraint
  // was split during triangulation": pinky40 label_43, sections 5-6).
  Series s;
  for (int k = 0; k < 2; ++k) {
    const double right = k == 0 ? 2.0 : 2.7;  // different cluster boxes, hence centres
    const double x = 5.344;                    // a pixel boundary of pinky40 (32 nm pixels)
    OneSection in;
    in.contours = {{"a", rect(x - 1.3, 7.1, x, 7.343384675)}, {"b", rect(x, 7.2, x + right, 7.39)}};
    s.sections.push_back(in.series().sections.front());
    s.sections.back().index = k + 1;
  }
  apply_reconstruct_z_rule(s);
  for (double simplify : {0.0, 0.125}) {
    const CurationResult r = run(s, 1, simplify);
    ASSERT_TRUE(r.remaining.empty());
    // The trimmed corner of a near (x - δ/2, 7.2 - δ/2) is made on both sections the same way.
    std::vector<std::vector<Vec2>> made(2);
    for (int k = 0; k < 2; ++k)
      for (const Contour& c : r.series.sections[static_cast<std::size_t>(k)].contours)
        if (c.name == "a")
          for (const Vec2& p : c.points)
            if (p.x > 5.344 - kDelta && p.x < 5.344) made[static_cast<std::size_t>(k)].push_back(p);
    ASSERT_FALSE(made[0].empty());
    auto less = [](const Vec2& p, const Vec2& q) { return p.x < q.x || (p.x == q.x && p.y < q.y); };
    for (auto& m : made) std::sort(m.begin(), m.end(), less);
    EXPECT_EQ(made[0], made[1]) << "simplify " << simplify;
  }
}

TEST(Curation, RandomLabelVolumesComeOutACertifiedForest) {
  // Label volumes as forests: a few slices of random label images (the same cells, the flipped
  // pixels changing from slice to slice), with pixels of 1 (gala: voxel
  // units) and 0.032 (pinky40: microns), curated 1.5 δ apart, tiled, separated along z and
  // certified. (The failures of gala's labels on the old curation grid need its own geometry:
  // cli.forest_real.gala_train has them; this corpus passed on the old grid too.)
  for (double pixel : {1.0, 0.032})
    for (unsigned seed = 1; seed <= 6; ++seed) {
      const Series s = um::test::label_image_stack(seed, 5, 24, 5, pixel);
      Progress p;
      const ops::ReconstructResult r = ops::reconstruct(s, ops::forest_options(kDelta), p);
      const std::string label = "pixel " + std::to_string(pixel) + " seed " + std::to_string(seed);
      ASSERT_FALSE(r.objects.empty()) << label;
      for (const ops::ObjectReport& o : r.objects)
        EXPECT_TRUE(o.certified()) << label << ": " << o.name << ": " << o.first_problem();
      const ops::ReconstructedForest f = ops::certify_reconstructed_forest(r, kDelta, p);
      EXPECT_TRUE(f.certificate.ok()) << label << ": " << f.certificate.failing.size() << " pairs fail";
    }
}
