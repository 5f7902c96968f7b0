#include <set>

#include "algo/contour_validity.h"
#include "algo/phantom.h"
#include "io/readers.h"
#include "test_support.h"

using namespace um;
namespace fs = std::filesystem;

namespace {
Series one_section(std::vector<std::vector<Vec2>> rings) {
  Series s;
  Section sec;
  sec.index = 1;
  for (auto& r : rings) {
    Contour c;
    c.name = "c" + std::to_string(sec.contours.size());
    c.points = std::move(r);
    sec.contours.push_back(std::move(c));
  }
  s.sections.push_back(std::move(sec));
  return s;
}
}  // namespace

TEST(ContourValidity, DegeneracyCorpus) {
  Progress p;
  const Series s = one_section({
      {{0, 0}, {1, 0}, {1, 1}, {0, 1}},                  // c0 fine
      {{0, 0}, {1, 0}, {1, 0}, {1, 1}, {0, 0}},          // c1 repeated (inner and closing)
      {{0, 0}, {1, 1}, {2, 2}},                          // c2 collinear: zero area
      {{0, 0}, {2, 2}, {2, 0}, {0, 2}},                  // c3 bow tie
      {{0, 0}, {2, 0}, {2, 2}, {1, 0}, {0, 2}},          // c4 touches itself at (1, 0)
      {{0, 0}, {1e-9, 0}, {1e-9, 1e-9}},                 // c5 tiny but valid
      {{0, 0}, {3, 0}, {3, 3}, {0, 3}, {0, 0}, {1, 1}},  // c6 revisits a vertex
  });
  const ContourValidityReport r = check_contours(s, p);
  EXPECT_EQ(r.checked, 7u);
  EXPECT_EQ(r.repeated_points, 1u);
  EXPECT_EQ(r.zero_area, 1u);
  EXPECT_EQ(r.self_intersecting, 3u);
  std::set<std::string> bad;
  for (const auto& pr : r.problems)
    if (pr.kind == "self-intersecting") bad.insert(pr.object);
  EXPECT_EQ(bad, (std::set<std::string>{"c3", "c4", "c6"}));
}

TEST(ContourValidity, PhantomContoursAreAllSimple) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    PhantomOptions o;
    o.seed = seed;
    Progress p;
    const ContourValidityReport r = check_contours(generate_phantom(o), p);
    EXPECT_GT(r.checked, 100u);
    EXPECT_EQ(r.self_intersecting + r.zero_area + r.repeated_points, 0u) << "seed " << seed;
  }
}

TEST(ContourValidity, RealSeriesProblemsNameSectionAndLine) {
  const fs::path ser = test::shared_data() / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  UM_REQUIRE_PATH(ser);
  Progress p;
  const Series s = read_reconstruct(ser, p);
  const ContourValidityReport r = check_contours(s, p);
  EXPECT_EQ(r.checked, compute_stats(s).contours);
  for (const auto& pr : r.problems) {
    EXPECT_GT(pr.line, 0);
    EXPECT_FALSE(pr.file.empty());
    EXPECT_FALSE(pr.object.empty());
  }
}
