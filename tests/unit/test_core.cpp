#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>
#include <thread>

#include "core/parallel.h"
#include "core/progress.h"
#include "core/transform.h"
#include "io/text_scan.h"

using namespace um;

TEST(Transform, DimTableForward) {
  SectionTransform t;
  t.a = {1, 2, 3, 4, 5, 6};
  t.b = {7, 8, 9, 10, 11, 12};
  const Vec2 p{0.5, -0.25};
  t.dim = 0;
  EXPECT_EQ(t.forward(p), p);
  t.dim = 1;  // translation only: a1, a2 ignored (the VolRoverN bug dropped this translation)
  EXPECT_EQ(t.forward(p), (Vec2{1.5, 6.75}));
  t.dim = 2;  // b1 scales y
  EXPECT_DOUBLE_EQ(t.forward(p).x, 1 + 2 * 0.5);
  EXPECT_DOUBLE_EQ(t.forward(p).y, 7 + 8 * -0.25);
  t.dim = 3;
  EXPECT_DOUBLE_EQ(t.forward(p).x, 1 + 2 * 0.5 + 3 * -0.25);
  EXPECT_DOUBLE_EQ(t.forward(p).y, 7 + 8 * 0.5 + 9 * -0.25);
  t.dim = 4;
  EXPECT_DOUBLE_EQ(t.forward(p).x, 1 + 1 - 0.75 + 4 * 0.5 * -0.25);
  t.dim = 5;
  EXPECT_DOUBLE_EQ(t.forward(p).x, 1 + 1 - 0.75 - 0.5 + 5 * 0.25);
  t.dim = 6;
  EXPECT_DOUBLE_EQ(t.forward(p).x, 1 + 1 - 0.75 - 0.5 + 1.25 + 6 * 0.0625);
  EXPECT_DOUBLE_EQ(t.forward(p).y, 7 + 4 - 2.25 + 10 * -0.125 + 11 * 0.25 + 12 * 0.0625);
}

TEST(Transform, InverseRoundTripsEveryDim) {
  for (int dim = 0; dim <= 6; ++dim) {
    SectionTransform t;
    t.dim = dim;
    t.a = {0.1, 0.996195, -0.0871557, 0.002, -0.001, 0.0015};
    t.b = {-0.05, 0.0871557, 0.996195, -0.001, 0.002, 0.001};
    if (dim == 2) t.b = {-0.05, 1.01, 0, 0, 0, 0};
    for (double x = -5; x <= 5; x += 0.7)
      for (double y = -5; y <= 5; y += 0.9) {
        const Vec2 s{x, y};
        const Vec2 back = t.inverse(t.forward(s));
        EXPECT_NEAR(back.x, x, 1e-11) << "dim " << dim;
        EXPECT_NEAR(back.y, y, 1e-11) << "dim " << dim;
      }
  }
}

TEST(Transform, StoredDimSixWithZeroQuadraticIsAffine) {
  SectionTransform t;
  t.dim = 6;
  t.a = {1, 1, 0, 0, 0, 0};
  t.b = {2, 0, 1, 0, 0, 0};
  EXPECT_TRUE(t.is_affine());
  EXPECT_FALSE(t.is_identity());
  t.dim = 3;
  t.a[4] = 5;  // beyond dim: ignored
  EXPECT_TRUE(t.is_affine());
}

TEST(Transform, SingularAffineThrows) {
  SectionTransform t = SectionTransform::affine(0, 1, 2, 0, 2, 4);
  EXPECT_THROW(t.inverse({1, 1}), Error);
}

TEST(Transform, FormatExampleRotation) {
  // docs/format-examples/reconstruct/demo.2: the stored points come back as the unit square.
  const SectionTransform t = SectionTransform::affine(0.1, 0.996195, -0.0871557, -0.05, 0.0871557, 0.996195);
  const Vec2 p = t.inverse({0.554519, 0.491675});
  EXPECT_NEAR(p.x, 0.5, 2e-6);
  EXPECT_NEAR(p.y, 0.5, 2e-6);
}

TEST(TextScan, ReconstructSeparators) {
  std::vector<double> v;
  ASSERT_TRUE(io::scan_numbers("0.5 0.5,\r\n\t1.5 -2e-3,\t+3 .25,", v));
  ASSERT_EQ(v.size(), 6u);
  EXPECT_DOUBLE_EQ(v[3], -2e-3);
  EXPECT_DOUBLE_EQ(v[4], 3);
  EXPECT_DOUBLE_EQ(v[5], 0.25);
  v.clear();
  EXPECT_FALSE(io::scan_numbers("1.2.3 4", v));
  v.clear();
  EXPECT_FALSE(io::scan_numbers("12abc 4", v));
  std::vector<Vec2> pts;
  EXPECT_FALSE(io::scan_points("1 2, 3", pts));
}

TEST(TextScan, SanitizeKeepsEntitiesAndLines) {
  std::string s = "a\x01" "b & c &amp; &#38; &lt;\nline2";
  const std::size_t n = io::sanitize_xml(s);
  EXPECT_EQ(n, 2u);
  EXPECT_EQ(s, "a b &amp; c &amp; &#38; &lt;\nline2");
  EXPECT_EQ(io::line_of_offset(s, s.find("line2")), 2);
}

namespace {
class Recording : public Progress {
 public:
  int reports = 0;
  double last = -1;
 protected:
  void report(const std::string&, double overall) override {
    ++reports;
    EXPECT_GE(overall, last);
    last = overall;
  }
};
}  // namespace

TEST(Progress, ThrottledAndMonotone) {
  Recording p;
  p.set_total_weight(2);
  p.begin_stage("a", 1);
  for (int i = 0; i <= 100000; ++i) p.advance(i / 100000.0);
  p.begin_stage("b", 1);
  p.advance(1.0);
  EXPECT_LE(p.reports, 1100);
  EXPECT_DOUBLE_EQ(p.overall(), 1.0);
}

TEST(Progress, CancelFromAnotherThread) {
  Progress p;
  std::thread t([&] { p.cancel(); });
  t.join();
  EXPECT_THROW(p.throw_if_cancelled(), Cancelled);
}

// parallel_for visits every index once on any number of threads, and the first exception of an
// item reaches the caller after the threads have stopped.
TEST(Parallel, VisitsEachIndexOnceAndRethrows) {
  for (std::size_t threads : {1u, 2u, 4u}) {
    std::vector<std::atomic<int>> seen(1000);
    Progress p;
    p.begin_stage("items");
    parallel_for(seen.size(), threads, [&](std::size_t i) { seen[i].fetch_add(1); }, p);
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
    EXPECT_NEAR(p.overall(), 1.0, 1e-9);
  }
  Progress p;
  EXPECT_THROW(parallel_for(100, 2, [](std::size_t i) { if (i == 37) throw InvalidInput("x", 1, "item 37"); }, p),
               InvalidInput);
  Progress cancelled;
  cancelled.cancel();
  EXPECT_THROW(parallel_for(100, 2, [&](std::size_t) { cancelled.throw_if_cancelled(); }, cancelled), Cancelled);
}
