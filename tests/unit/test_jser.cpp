#include <fstream>

#include "core/errors.h"
#include "io/readers.h"
#include "test_support.h"

using namespace um;
namespace fs = std::filesystem;

namespace {
struct Expected {
  const char* path;
  std::size_t sections, contours, points, objects, open;
};
// Counted with /usr/bin/python3's json module, apart from this reader: closed traces with >= 3
// points, open traces with >= 2, over the non-null sections (both layouts).
const Expected kReal[] = {
    {"pyreconstruct_jser/class_series.jser", 198, 228, 20097, 8, 0},
    {"pyreconstruct_jser/shapes1.jser", 5, 15, 1094, 3, 5},
    {"pyreconstruct_jser/shapes2.jser", 5, 28, 1215, 6, 13},
};
void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}
}  // namespace

TEST(Jser, FormatExampleSquare) {
  const fs::path f = test::shared_docs() / "format-examples/pyreconstruct-jser/demo.jser";
  UM_REQUIRE_PATH(f);
  Progress p;
  Series s = read_jser(f, p);
  ASSERT_EQ(s.sections.size(), 2u);
  for (const Section& sec : s.sections) {
    ASSERT_EQ(sec.contours.size(), 1u);
    const Box2 b = bounding_box(sec.contours[0].points);
    EXPECT_NEAR(b.lo.x, 0.5, 1e-5);
    EXPECT_NEAR(b.hi.x, 1.5, 1e-5);
    EXPECT_NEAR(b.lo.y, 0.5, 1e-5);
    EXPECT_NEAR(b.hi.y, 1.5, 1e-5);
  }
}

TEST(Jser, SameAsTheReconstructExample) {
  const fs::path j = test::shared_docs() / "format-examples/pyreconstruct-jser/demo.jser";
  const fs::path r = test::shared_docs() / "format-examples/reconstruct/demo.ser";
  UM_REQUIRE_PATH(j);
  Progress p;
  Series a = read_jser(j, p), b = read_reconstruct(r, p);
  for (std::size_t s = 0; s < 2; ++s)
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_NEAR(a.sections[s].contours[0].points[i].x, b.sections[s].contours[0].points[i].x, 1e-5);
      EXPECT_NEAR(a.sections[s].contours[0].points[i].y, b.sections[s].contours[0].points[i].y, 1e-5);
    }
}

TEST(Jser, RealSeriesBothLayoutsCountsMatch) {
  for (const Expected& e : kReal) {
    const fs::path f = test::shared_data() / e.path;
    if (!fs::exists(f)) GTEST_SKIP() << "shared data not found at " << f;
    Progress p;
    Series s = read_jser(f, p);
    const SeriesStats st = compute_stats(s);
    EXPECT_EQ(st.sections, e.sections) << e.path;
    EXPECT_EQ(st.contours, e.contours) << e.path;
    EXPECT_EQ(st.points, e.points) << e.path;
    EXPECT_EQ(st.objects, e.objects) << e.path;
    EXPECT_EQ(st.open_traces, e.open) << e.path;
  }
}

TEST(Jser, NegativeFlagMakesHolesClockwise) {
  const fs::path dir = test::temp_dir("neg");
  write(dir / "n.jser", R"({"series": {"alignment": "default"}, "sections": [null,
    {"thickness": 0.05, "tforms": {"default": [1,0,0,0,1,0]}, "contours": {"m 1": [
      [[0,4,4,0],[0,0,4,4],[255,0,0],true,false,false,["none","none"],[]],
      [[1,3,3,1],[1,1,3,3],[255,0,0],true,true,false,["none","none"],[]]]}}]})");
  Progress p;
  Series s = read_jser(dir / "n.jser", p);
  ASSERT_EQ(s.sections.at(0).contours.size(), 2u);
  EXPECT_EQ(s.sections[0].contours[0].name, "m_1");
  EXPECT_GT(s.sections[0].contours[0].signed_area(), 0);
  EXPECT_LT(s.sections[0].contours[1].signed_area(), 0);
}

TEST(Jser, MalformedInputsGiveErrors) {
  const fs::path dir = test::temp_dir("bad");
  Progress p;
  write(dir / "a.jser", "{\"series\": {}, \"sections\": [\n null,\n {\"contours\": ");
  try {
    read_jser(dir / "a.jser", p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("a.jser:3"), std::string::npos) << e.what();
  }
  write(dir / "b.jser", "[1,2]");
  EXPECT_THROW(read_jser(dir / "b.jser", p), InvalidInput);
  write(dir / "c.jser", R"({"series": {}, "sections": [{"tforms": {"default": [1,2]}, "contours": {}}]})");
  EXPECT_THROW(read_jser(dir / "c.jser", p), InvalidInput);
  write(dir / "d.jser", R"({"series": {}, "sections": [{"contours": {"a": [[[0,1],[0],[1,2,3],true]]}}]})");
  Series s = read_jser(dir / "d.jser", p);
  EXPECT_EQ(s.skipped.size(), 1u);  // bad trace reported, not dropped silently
}
