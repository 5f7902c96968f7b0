#include <cmath>
#include <fstream>
#include <set>

#include "algo/phantom.h"
#include "core/errors.h"
#include "io/readers.h"
#include "model/object.h"
#include "ops/reconstruct.h"
#include "test_support.h"

using namespace um;
namespace fs = std::filesystem;

namespace {

std::string io_read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

const char* kSer =
    "<?xml version=\"1.0\"?>\n<!DOCTYPE Series SYSTEM \"series.dtd\">\n<Series index=\"1\" "
    "units=\"microns\" defaultThickness=\"0.05\" zMidSection=\"false\">\n</Series>\n";

std::string section(int index, const std::string& body, double thickness = 0.05) {
  return "<?xml version=\"1.0\"?>\n<!DOCTYPE Section SYSTEM \"section.dtd\">\n<Section index=\"" +
         std::to_string(index) + "\" thickness=\"" + std::to_string(thickness) + "\" alignLocked=\"false\">\n" +
         body + "</Section>\n";
}

std::string contour(const std::string& name, const std::string& points, bool closed = true) {
  return "<Contour name=\"" + name + "\" hidden=\"false\" closed=\"" + (closed ? "true" : "false") +
         "\" simplified=\"false\" border=\"1 0 0\" fill=\"1 0 0\" mode=\"9\"\n points=\"" + points + "\"/>\n";
}

std::string transform(int dim, const std::string& x, const std::string& y, const std::string& body) {
  return "<Transform dim=\"" + std::to_string(dim) + "\"\n xcoef=\"" + x + "\"\n ycoef=\"" + y + "\">\n" +
         body + "</Transform>\n";
}

struct Expected {
  const char* path;
  std::size_t sections, contours, points, objects;
};

// Counted by ../shared/tools/count_series.py (Python's own XML parser, written apart from
// this reader): closed object traces with >= 3 points, not image domains, not domain*.
const Expected kReal[] = {
    {"reconstruct/mesh_tools_misc/ben_scholl_model_interp/ben_scholl_model_interp.ser", 32, 30, 4144, 1},
    {"reconstruct/mesh_tools_misc/ben_scholl_model/ben_scholl_model.ser", 32, 590, 27486, 36},
    {"reconstruct/mesh_tools_misc/Mito9_series/mito9.ser", 121, 313, 55758, 3},
    {"reconstruct/synapseweb_small/Simple-Shapes/min_oct_simplify.ser", 3, 0, 0, 0},
    {"reconstruct/synapseweb_small/Simple-Shapes/min_oct_no_simplify.ser", 3, 0, 0, 0},
    {"reconstruct/synapseweb_small/Simple-Shapes/simple_shapes.ser", 3, 0, 0, 0},
    {"reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Slices.ser", 16, 0, 0, 0},
    {"reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Ideal.ser", 16, 16, 275, 1},
    {"reconstruct/synapseweb_small/Reconstruct-experiments/organelle_series/calibrated_organelle.ser", 25, 39, 2798, 3},
    {"reconstruct/synapseweb_small/Mystery-Object-2/mystery2.ser", 41, 46, 6329, 1},
    {"reconstruct/synapseweb_small/Mystery-Object-2/bezier_bunny.ser", 41, 46, 1874, 1},
    {"reconstruct/pyrecon_test_series/curationTool/distant/distant.ser", 212, 95, 4032, 5},
    {"reconstruct/pyrecon_test_series/curationTool/duplicate/duplicate.ser", 11, 36, 752, 3},
    {"reconstruct/pyrecon_test_series/curationTool/reverse/reverse.ser", 11, 16, 258, 8},
    {"reconstruct/pyrecon_test_series/mergeTool/2/merge.ser", 11, 32, 604, 5},
    {"reconstruct/pyrecon_test_series/mergeTool/1/merge.ser", 11, 34, 633, 5},
    {"reconstruct/pyrecon_test_series/calibrationTool/calibration.ser", 200, 10734, 735219, 1364},
    {"reconstruct/pyrecon_test_series/excelTool/excel.ser", 201, 19162, 661911, 2008},
};

void expect_same_contours(const Series& a, const Series& b, double rel) {
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t s = 0; s < a.sections.size(); ++s) {
    const Section &sa = a.sections[s], &sb = b.sections[s];
    EXPECT_EQ(sa.index, sb.index);
    EXPECT_NEAR(sa.z, sb.z, 1e-12);
    EXPECT_DOUBLE_EQ(sa.thickness, sb.thickness);
    ASSERT_EQ(sa.contours.size(), sb.contours.size()) << "section " << sa.index;
    for (std::size_t c = 0; c < sa.contours.size(); ++c) {
      const Contour &ca = sa.contours[c], &cb = sb.contours[c];
      EXPECT_EQ(ca.name, cb.name);
      EXPECT_EQ(ca.closed, cb.closed);
      ASSERT_EQ(ca.points.size(), cb.points.size());
      for (std::size_t i = 0; i < ca.points.size(); ++i) {
        const double scale = 1 + std::abs(ca.points[i].x) + std::abs(ca.points[i].y);
        ASSERT_NEAR(ca.points[i].x, cb.points[i].x, rel * scale) << ca.name << " section " << sa.index;
        ASSERT_NEAR(ca.points[i].y, cb.points[i].y, rel * scale) << ca.name << " section " << sa.index;
      }
    }
  }
}

}  // namespace

TEST(Reconstruct, FormatExampleSquareOnBothSections) {
  const fs::path ser = test::shared_docs() / "format-examples/reconstruct/demo.ser";
  UM_REQUIRE_PATH(ser);
  Progress p;
  Series s = read_reconstruct(ser, p);
  ASSERT_EQ(s.sections.size(), 2u);
  for (const Section& sec : s.sections) {
    ASSERT_EQ(sec.contours.size(), 1u);
    const Contour& c = sec.contours[0];
    EXPECT_EQ(c.name, "cube");
    const Box2 b = bounding_box(c.points);
    EXPECT_NEAR(b.lo.x, 0.5, 1e-5);
    EXPECT_NEAR(b.lo.y, 0.5, 1e-5);
    EXPECT_NEAR(b.hi.x, 1.5, 1e-5);
    EXPECT_NEAR(b.hi.y, 1.5, 1e-5);
    EXPECT_GT(c.signed_area(), 0);  // CCW in the file = filled
    ASSERT_EQ(sec.images.size(), 1u);
    EXPECT_DOUBLE_EQ(sec.images[0].mag, 0.005);
  }
  EXPECT_NEAR(s.sections[0].z, 0.05, 1e-15);
  EXPECT_NEAR(s.sections[1].z, 0.10, 1e-15);
  // The image domain of section 2 is the 400x400 px square rotated back by the inverse.
  const SectionImage& img = s.sections[1].images[0];
  ASSERT_EQ(img.domain.size(), 4u);
  const Vec2 corner = img.transform.inverse({2.0, 0.0});
  EXPECT_NEAR(img.domain[1].x, corner.x, 1e-12);
  EXPECT_EQ(s.skipped.size(), 2u);  // the two image domains, counted
}

TEST(Reconstruct, RealSeriesCountsMatchIndependentCounter) {
  for (const Expected& e : kReal) {
    const fs::path ser = test::shared_data() / e.path;
    if (!fs::exists(ser)) GTEST_SKIP() << "shared data not found at " << ser;
    Progress p;
    Series s = read_reconstruct(ser, p);
    const SeriesStats st = compute_stats(s);
    EXPECT_EQ(st.sections, e.sections) << e.path;
    EXPECT_EQ(st.contours, e.contours) << e.path;
    EXPECT_EQ(st.points, e.points) << e.path;
    EXPECT_EQ(st.objects, e.objects) << e.path;
    for (std::size_t i = 1; i < s.sections.size(); ++i)
      EXPECT_LT(s.sections[i - 1].index, s.sections[i].index);
  }
}

TEST(Reconstruct, NonAffineRealSectionsInvertExactly) {
  const fs::path ser = test::shared_data() / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
  UM_REQUIRE_PATH(ser);
  Progress p;
  Series s = read_reconstruct(ser, p);
  std::size_t non_affine = 0;
  for (const Section& sec : s.sections)
    for (const Contour& c : sec.contours) {
      if (c.transform.is_affine()) continue;
      ++non_affine;
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const Vec2 f = c.transform.forward(c.points[i]);
        ASSERT_NEAR(f.x, c.stored_points[i].x, 1e-10);
        ASSERT_NEAR(f.y, c.stored_points[i].y, 1e-10);
      }
    }
  EXPECT_GT(non_affine, 0u) << "the calibration series has non-affine (dim 4-6) sections";
}

TEST(Reconstruct, DimOneTranslationIsApplied) {
  const fs::path dir = test::temp_dir("dim1");
  write(dir / "t.ser", kSer);
  write(dir / "t.1", section(1, transform(1, "0.02 5 5 0 0 0", "-0.03 5 5 0 0 0",
                                            contour("a", "1 1, 2 1, 2 2, 1 2,"))));
  Progress p;
  Series s = read_reconstruct(dir / "t.ser", p);
  ASSERT_EQ(s.sections.at(0).contours.size(), 1u);
  EXPECT_NEAR(s.sections[0].contours[0].points[0].x, 1 - 0.02, 1e-15);
  EXPECT_NEAR(s.sections[0].contours[0].points[0].y, 1 + 0.03, 1e-15);
}

TEST(Reconstruct, ZRuleSkipsSectionZeroAndHonoursGapsAndMidSection) {
  const fs::path dir = test::temp_dir("zrule");
  std::string ser = kSer;
  write(dir / "t.ser", ser);
  write(dir / "t.0", section(0, "", 0.5));
  write(dir / "t.1", section(1, "", 0.05));
  write(dir / "t.3", section(3, "", 0.07));
  write(dir / "t.notes", "stray file");
  write(dir / "t.4~", "backup file");
  Progress p;
  Series s = read_reconstruct(dir / "t.ser", p);
  ASSERT_EQ(s.sections.size(), 3u);
  EXPECT_NEAR(s.sections[1].z, 0.05, 1e-15);
  EXPECT_NEAR(s.sections[2].z, 0.05 + 0.07, 1e-15);
  ser.replace(ser.find("zMidSection=\"false\""), 19, "zMidSection=\"true\"");
  write(dir / "t.ser", ser);
  s = read_reconstruct(dir / "t.ser", p);
  EXPECT_NEAR(s.sections[2].z, 0.05 + 0.035, 1e-15);
}

TEST(Reconstruct, OpenTracesKeptDomainsAndTinyTracesSkippedAndCounted) {
  const fs::path dir = test::temp_dir("skips");
  write(dir / "t.ser", kSer);
  write(dir / "t.1", section(1, transform(0, "0 1 0 0 0 0", "0 0 1 0 0 0",
                                            contour("axis", "0 0, 1 1,", false) +
                                                contour("domain7", "0 0, 1 0, 1 1,") +
                                                contour("tiny", "0 0, 1 1,") +
                                                contour("bad", "0 0, 1 1.2.3, 1 1,") +
                                                contour("ok", "0 0, 1 0, 1 1,"))));
  Progress p;
  Series s = read_reconstruct(dir / "t.ser", p);
  const SeriesStats st = compute_stats(s);
  EXPECT_EQ(st.contours, 1u);
  EXPECT_EQ(st.open_traces, 1u);
  ASSERT_EQ(s.skipped.size(), 3u);
  for (const SkippedItem& k : s.skipped) {
    EXPECT_GT(k.line, 0);
    EXPECT_NE(k.file.find("t.1"), std::string::npos);
    EXPECT_FALSE(k.reason.empty());
  }
}

TEST(Reconstruct, ToleratesControlCharactersAndAmpersands) {
  const fs::path dir = test::temp_dir("ctrl");
  write(dir / "t.ser", kSer);
  write(dir / "t.1", section(1, transform(0, "0 1 0 0 0 0", "0 0 1 0 0 0",
                                            contour("d01 & \x02spine", "0 0, 1 0, 1 1,"))));
  Progress p;
  Series s = read_reconstruct(dir / "t.ser", p);
  ASSERT_EQ(s.sections[0].contours.size(), 1u);
  EXPECT_EQ(s.sections[0].contours[0].name, "d01 &  spine");
}

TEST(Reconstruct, MalformedFilesNameFileAndLine) {
  const fs::path dir = test::temp_dir("bad");
  write(dir / "t.ser", kSer);
  write(dir / "t.1", "<?xml version=\"1.0\"?>\n<Section index=\"1\">\n<Transform dim=\"0\">\n<Contour name=\"a\" points=\"0 0, 1 0, 1 1\"\n</Section>\n");
  Progress p;
  try {
    read_reconstruct(dir / "t.ser", p);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("t.1:"), std::string::npos) << e.what();
    EXPECT_GT(e.line(), 1);
  }
  write(dir / "t.1", section(1, transform(9, "0 1 0 0 0 0", "0 0 1 0 0 0", "")));
  EXPECT_THROW(read_reconstruct(dir / "t.ser", p), InvalidInput);
  write(dir / "t.ser", "<NotASeries/>");
  EXPECT_THROW(read_reconstruct(dir / "t.ser", p), InvalidInput);
  EXPECT_THROW(read_reconstruct(dir / "missing.ser", p), IoError);
}

TEST(Reconstruct, RoundTripDemoAndRealSeries) {
  for (const fs::path& ser : {test::shared_docs() / "format-examples/reconstruct/demo.ser",
                             test::shared_data() / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser",
                             test::shared_data() / "reconstruct/mesh_tools_misc/Mito9_series/mito9.ser"}) {
    if (!fs::exists(ser)) GTEST_SKIP() << "shared data not found at " << ser;
    Progress p;
    Series a = read_reconstruct(ser, p);
    const fs::path dir = test::temp_dir(ser.stem().string());
    write_reconstruct(a, dir, a.name, p);
    Series b = read_reconstruct(dir / (a.name + ".ser"), p);
    expect_same_contours(a, b, 1e-9);
    EXPECT_EQ(a.units, b.units);
    EXPECT_EQ(compute_stats(a).images, compute_stats(b).images);
    // Writing what was read back gives byte-identical files: the writer is deterministic.
    const fs::path dir2 = test::temp_dir(ser.stem().string() + "2");
    write_reconstruct(b, dir2, a.name, p);
    EXPECT_EQ(io_read(dir / (a.name + ".ser")), io_read(dir2 / (a.name + ".ser")));
  }
}

TEST(Reconstruct, CancelStopsReading) {
  const fs::path ser = test::shared_data() / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  UM_REQUIRE_PATH(ser);
  Progress p;
  p.cancel();
  EXPECT_THROW(read_reconstruct(ser, p), Cancelled);
}

TEST(Reconstruct, RoundTripPhantomWithAffineAndNonLinearSections) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    PhantomOptions o;
    o.seed = seed;
    o.sections = 40;
    const Series a = generate_phantom(o);
    Progress p;
    const fs::path dir = test::temp_dir("phantom" + std::to_string(seed));
    write_reconstruct(a, dir, "phantom", p);
    const Series b = read_reconstruct(dir / "phantom.ser", p);
    expect_same_contours(a, b, 1e-12);
    std::size_t non_affine = 0;
    for (const Section& s : b.sections)
      for (const Contour& c : s.contours) non_affine += !c.transform.is_affine();
    EXPECT_GT(non_affine, 0u);
  }
}

// --window keeps objects whose contour region meets the rectangle: an edge passing near the
// window does not count (the bounding-box test once did), a contour enclosing it does.
TEST(ReconstructSelect, WindowUsesTheContourNotItsBoundingBox) {
  Series s;
  Section sec;
  sec.index = 1;
  sec.thickness = 0.05;
  auto contour = [](const char* name, std::vector<Vec2> pts) {
    Contour c;
    c.name = name;
    c.points = std::move(pts);
    return c;
  };
  // A thin diagonal sliver whose bounding box covers the window but which misses it.
  sec.contours.push_back(contour("diagonal", {{0, 0}, {10, 10}, {10, 10.5}}));
  // A big square that encloses the window without any vertex or edge in it.
  sec.contours.push_back(contour("around", {{-100, -100}, {100, -100}, {100, 100}, {-100, 100}}));
  // A contour with one vertex inside.
  sec.contours.push_back(contour("inside", {{7, 2}, {20, 2}, {20, 20}}));
  s.sections.push_back(sec);
  apply_reconstruct_z_rule(s);
  ops::ReconstructOptions o;
  o.window = Box2{{6, 1}, {8, 3}};
  const Series chosen = ops::select(s, o);
  std::set<std::string> names;
  for (const Contour& c : chosen.sections[0].contours) names.insert(c.name);
  EXPECT_EQ(names, (std::set<std::string>{"around", "inside"}));
}

// Objects are reconstructed on several threads; the meshes and figures must not depend on it.
TEST(ReconstructThreads, OutputIsTheSameOnOneAndTwoThreads) {
  PhantomOptions po;
  po.seed = 2;
  po.sections = 20;
  const Series s = generate_phantom(po);
  ops::ReconstructOptions o;
  o.threads = 1;
  Progress p;
  const ops::ReconstructResult one = ops::reconstruct(s, o, p);
  o.threads = 2;
  const ops::ReconstructResult two = ops::reconstruct(s, o, p);
  ASSERT_EQ(one.objects.size(), two.objects.size());
  ASSERT_GT(one.objects.size(), 2u);
  for (std::size_t i = 0; i < one.objects.size(); ++i) {
    const auto &a = one.objects[i], &b = two.objects[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.certified(), b.certified());
    EXPECT_EQ(a.tiled.warnings, b.tiled.warnings);
    EXPECT_EQ(a.tiled.mesh.positions(), b.tiled.mesh.positions()) << a.name;
    EXPECT_EQ(a.tiled.mesh.triangles(), b.tiled.mesh.triangles()) << a.name;
  }
  EXPECT_EQ(two.threads, 2u);
}
