#include "test_support.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "io/readers.h"

namespace {

namespace fs = std::filesystem;
using um::test::shared_data;
using um::test::shared_docs;
using um::test::temp_dir;

fs::path demo_path() { return shared_docs() / "format-examples" / "trakem2" / "demo_trakem2.xml"; }
fs::path rhizo_path() { return shared_data() / "trakem2_rhizotrak" / "rhizoTrak_t23.xml"; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::size_t count_substr(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

um::Series read(const fs::path& p) {
  um::Progress progress;
  return um::read_trakem2(p, progress);
}

um::Box2 box_of(const um::Contour& c) { return um::bounding_box(c.points); }

// A minimal project around a given layer-set body (calibration 5 nm/px unless given).
std::string project(const std::string& body, const std::string& calibration =
                                                 "<t2_calibration pixelWidth=\"5.0\" pixelHeight=\"5.0\" "
                                                 "pixelDepth=\"5.0\" unit=\"nm\"/>\n") {
  return "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n"
         "<!DOCTYPE trakem2_anything [\n"
         "\t<!ELEMENT trakem2 (project,t2_layer_set,t2_display)>\n"
         "\t<!ATTLIST t2_layer oid NMTOKEN #REQUIRED>\n"
         "] >\n"
         "<trakem2>\n"
         "<project id=\"0\" title=\"t\"/>\n"
         "<t2_layer_set oid=\"3\" transform=\"matrix(1.0,0.0,0.0,1.0,0.0,0.0)\">\n" +
         calibration + body +
         "</t2_layer_set>\n"
         "</trakem2>\n";
}

const char* kTwoLayers =
    "<t2_layer oid=\"6\" thickness=\"10.0\" z=\"0.0\"></t2_layer>\n"
    "<t2_layer oid=\"7\" thickness=\"10.0\" z=\"10.0\"></t2_layer>\n";

}  // namespace

TEST(Trakem2Reader, DemoProject) {
  UM_REQUIRE_PATH(demo_path());
  const um::Series s = read(demo_path());
  EXPECT_EQ(s.format, "trakem2");
  EXPECT_EQ(s.units, "microns");
  EXPECT_EQ(s.name, "demo_trakem2");
  EXPECT_FALSE(s.z_rule.empty());
  EXPECT_NE(s.z_rule.find("pixelWidth"), std::string::npos);
  ASSERT_EQ(s.sections.size(), 2u);
  EXPECT_EQ(s.sections[0].index, 0);
  EXPECT_EQ(s.sections[1].index, 1);
  EXPECT_NEAR(s.sections[0].z, 0.0, 1e-12);
  EXPECT_NEAR(s.sections[1].z, 0.05, 1e-12);
  EXPECT_NEAR(s.sections[0].thickness, 0.05, 1e-12);
  EXPECT_NEAR(s.sections[1].thickness, 0.05, 1e-12);

  // Layer 6: one counter-clockwise square.
  ASSERT_EQ(s.sections[0].contours.size(), 1u);
  const um::Contour& cube = s.sections[0].contours[0];
  EXPECT_EQ(cube.name, "cube");
  EXPECT_TRUE(cube.closed);
  EXPECT_EQ(cube.points.size(), 4u);
  EXPECT_NEAR(cube.signed_area(), 1.0, 1e-9);
  um::Box2 b = box_of(cube);
  EXPECT_NEAR(b.lo.x, 0.5, 1e-12);
  EXPECT_NEAR(b.hi.x, 1.5, 1e-12);
  EXPECT_NEAR(b.lo.y, -1.5, 1e-12);
  EXPECT_NEAR(b.hi.y, -0.5, 1e-12);
  EXPECT_GT(cube.source_line, 0);
  // Fill colour from style "fill:#ffff00".
  EXPECT_FLOAT_EQ(cube.fill.r, 1.0f);
  EXPECT_FLOAT_EQ(cube.fill.g, 1.0f);
  EXPECT_FLOAT_EQ(cube.fill.b, 0.0f);
  // Stored points: the local pixel coordinates, and stored = transform.forward(points).
  ASSERT_EQ(cube.stored_points.size(), cube.points.size());
  for (std::size_t i = 0; i < cube.points.size(); ++i) {
    const um::Vec2 st = cube.transform.forward(cube.points[i]);
    EXPECT_NEAR(st.x, cube.stored_points[i].x, 1e-9);
    EXPECT_NEAR(st.y, cube.stored_points[i].y, 1e-9);
  }

  // Layer 7: outer square CCW and the hole CW.
  ASSERT_EQ(s.sections[1].contours.size(), 2u);
  const um::Contour* outer = nullptr;
  const um::Contour* hole = nullptr;
  for (const um::Contour& c : s.sections[1].contours) (c.signed_area() > 0 ? outer : hole) = &c;
  ASSERT_NE(outer, nullptr);
  ASSERT_NE(hole, nullptr);
  EXPECT_EQ(outer->name, "cube");
  EXPECT_EQ(hole->name, "cube");
  EXPECT_NEAR(outer->signed_area(), 1.0, 1e-9);
  EXPECT_NEAR(hole->signed_area(), -0.25, 1e-9);
  EXPECT_TRUE(hole->is_clockwise());
  b = box_of(*hole);
  EXPECT_NEAR(b.lo.x, 0.75, 1e-12);
  EXPECT_NEAR(b.hi.x, 1.25, 1e-12);
  EXPECT_NEAR(b.lo.y, -1.25, 1e-12);
  EXPECT_NEAR(b.hi.y, -0.75, 1e-12);

  // The treeline is listed as skipped.
  const auto tl = std::find_if(s.skipped.begin(), s.skipped.end(), [](const um::SkippedItem& k) {
    return k.item.find("t2_treeline") != std::string::npos;
  });
  ASSERT_NE(tl, s.skipped.end());
  EXPECT_NE(tl->item.find("axon"), std::string::npos);
  EXPECT_NE(tl->item.find("2 nodes"), std::string::npos);
  EXPECT_NE(tl->reason.find("3-D skeleton"), std::string::npos);
  EXPECT_GT(tl->line, 0);
}

TEST(Trakem2Reader, RhizoTrakRealProject) {
  UM_REQUIRE_PATH(rhizo_path());
  const std::string text = slurp(rhizo_path());
  const std::size_t layers = count_substr(text, "<t2_layer ");
  const std::size_t treelines = count_substr(text, "<t2_treeline");
  ASSERT_GT(layers, 0u);
  ASSERT_GT(treelines, 0u);

  const um::Series s = read(rhizo_path());
  EXPECT_EQ(s.sections.size(), layers);
  for (std::size_t i = 1; i < s.sections.size(); ++i) {
    EXPECT_GT(s.sections[i].z, s.sections[i - 1].z);
    EXPECT_EQ(s.sections[i].index, static_cast<int>(i));
  }
  const std::size_t skipped_treelines =
      std::count_if(s.skipped.begin(), s.skipped.end(), [](const um::SkippedItem& k) {
        return k.item.rfind("t2_treeline", 0) == 0;
      });
  EXPECT_EQ(skipped_treelines, treelines);
  for (const um::SkippedItem& k : s.skipped) EXPECT_GT(k.line, 0) << k.item;
  // Unit "pixel": kept, with a warning.
  EXPECT_EQ(s.units, "pixel");
  EXPECT_FALSE(s.warnings.empty());
  // One patch image per layer, resolved beside the XML.
  for (const um::Section& sec : s.sections) {
    ASSERT_EQ(sec.images.size(), 1u);
    EXPECT_NE(sec.images[0].src.find("trakem2_rhizotrak"), std::string::npos);
    EXPECT_DOUBLE_EQ(sec.images[0].mag, 1.0);
  }
  // No area lists: no contours.
  for (const um::Section& sec : s.sections) EXPECT_TRUE(sec.contours.empty());
}

TEST(Trakem2Reader, GzippedDemoReadsTheSame) {
  UM_REQUIRE_PATH(demo_path());
  if (std::system("gzip --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "gzip not available";
  const fs::path dir = temp_dir("gz");
  const fs::path gz = dir / "demo_trakem2.xml.gz";
  const std::string cmd = "gzip -c '" + demo_path().string() + "' > '" + gz.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const um::Series a = read(demo_path());
  const um::Series b = read(gz);
  EXPECT_EQ(b.name, "demo_trakem2");
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t i = 0; i < a.sections.size(); ++i) {
    EXPECT_EQ(a.sections[i].z, b.sections[i].z);
    ASSERT_EQ(a.sections[i].contours.size(), b.sections[i].contours.size());
    for (std::size_t j = 0; j < a.sections[i].contours.size(); ++j) {
      EXPECT_EQ(a.sections[i].contours[j].points, b.sections[i].contours[j].points);
      EXPECT_EQ(a.sections[i].contours[j].source_line, b.sections[i].contours[j].source_line);
    }
  }
  EXPECT_EQ(a.skipped.size(), b.skipped.size());

  // A truncated gzip file is an InvalidInput, not a crash.
  const std::string bytes = slurp(gz);
  const fs::path cut = dir / "cut.xml.gz";
  write_text(cut, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(read(cut), um::InvalidInput);
}

TEST(Trakem2Reader, TruncatedXmlNamesFileAndLine) {
  UM_REQUIRE_PATH(demo_path());
  const std::string text = slurp(demo_path());
  const fs::path p = temp_dir("trunc") / "truncated.xml";
  write_text(p, text.substr(0, text.find("<t2_layer oid=\"7\"")));
  try {
    read(p);
    FAIL() << "no exception";
  } catch (const um::InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("truncated.xml"), std::string::npos) << what;
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(what.find(":" + std::to_string(e.line())), std::string::npos) << what;
  }
}

TEST(Trakem2Reader, NotATrakem2Project) {
  const fs::path dir = temp_dir("root");
  write_text(dir / "other.xml", "<?xml version=\"1.0\"?>\n<Section index=\"1\"></Section>\n");
  EXPECT_THROW(read(dir / "other.xml"), um::InvalidInput);
  write_text(dir / "nolayerset.xml", "<?xml version=\"1.0\"?>\n<trakem2>\n<project id=\"0\"/>\n</trakem2>\n");
  EXPECT_THROW(read(dir / "nolayerset.xml"), um::InvalidInput);
  write_text(dir / "empty.xml", "");
  EXPECT_THROW(read(dir / "empty.xml"), um::InvalidInput);
}

TEST(Trakem2Reader, GarbageAreaPathDoesNotCrash) {
  const fs::path p = temp_dir("garbage") / "garbage.xml";
  write_text(p, project(
                    "<t2_area_list oid=\"10\" title=\"bad\" transform=\"matrix(1.0,0.0,0.0,1.0,0.0,0.0)\">\n"
                    "<t2_area layer_id=\"6\">\n"
                    "<t2_path d=\"M 0 0 L 1e999 0 L abc 10 L 0 10 z\" />\n"
                    "</t2_area>\n"
                    "<t2_area layer_id=\"7\">\n"
                    "<t2_path d=\"M 0 0 L 10 0 L 10 10 L 0 10\" />\n"
                    "<t2_path d=\"M 0 0 L 10 0 L 0 0 z\" />\n"
                    "<t2_path d=\"M 0 0 L 1.2.3 4 L 0 10 z\" />\n"
                    "</t2_area>\n"
                    "<t2_area layer_id=\"99\">\n"
                    "<t2_path d=\"M 0 0 L 10 0 L 10 10 z\" />\n"
                    "</t2_area>\n"
                    "</t2_area_list>\n" +
                    std::string(kTwoLayers)));
  um::Series s;
  ASSERT_NO_THROW(s = read(p));
  ASSERT_EQ(s.sections.size(), 2u);
  for (const um::Section& sec : s.sections) EXPECT_TRUE(sec.contours.empty());
  EXPECT_EQ(s.skipped.size(), 5u);
  bool unknown_layer = false;
  for (const um::SkippedItem& k : s.skipped) {
    EXPECT_GT(k.line, 0);
    EXPECT_EQ(k.file, p.string());
    if (k.reason.find("99") != std::string::npos) unknown_layer = true;
  }
  EXPECT_TRUE(unknown_layer);
}

TEST(Trakem2Reader, MalformedLayerAndTransform) {
  const fs::path dir = temp_dir("malformed");
  write_text(dir / "badz.xml", project("<t2_layer oid=\"6\" thickness=\"10.0\" z=\"zero\"></t2_layer>\n"));
  try {
    read(dir / "badz.xml");
    FAIL() << "no exception";
  } catch (const um::InvalidInput& e) {
    EXPECT_EQ(e.line(), 10);  // the t2_layer line of project()
  }
  write_text(dir / "badtf.xml",
             project("<t2_area_list oid=\"10\" title=\"x\" transform=\"matrix(1,0,0\">\n"
                     "<t2_area layer_id=\"6\"><t2_path d=\"M 0 0 L 10 0 L 10 10 z\" /></t2_area>\n"
                     "</t2_area_list>\n" + std::string(kTwoLayers)));
  um::Series s;
  ASSERT_NO_THROW(s = read(dir / "badtf.xml"));
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].reason.find("transform"), std::string::npos);
}

TEST(Trakem2Reader, NestedRingsTransformsAndProfiles) {
  // Rotation by 90 degrees (matrix(0,1,-1,0,100,0)): x' = -y + 100, y' = x.
  const fs::path p = temp_dir("nested") / "nested.xml";
  write_text(p, project(
                    "<t2_area_list oid=\"10\" title=\"a ^#^q^#^\" style=\"stroke:#ff0000;fill:#00ff00;\" "
                    "transform=\"matrix(0.0,1.0,-1.0,0.0,100.0,0.0)\">\n"
                    "<t2_area layer_id=\"7\">\n"
                    // outer (depth 0), hole (1), island (2) in one d, in reverse drawing orders.
                    "<t2_path d=\"M 0 0 L 0 60 L 60 60 L 60 0 z M 10 10 L 50 10 L 50 50 L 10 50 z "
                    "M 20 20 L 20 40 L 40 40 L 40 20 L 20 20 z\" />\n"
                    "</t2_area>\n"
                    "</t2_area_list>\n"
                    "<t2_layer oid=\"7\" thickness=\"10.0\" z=\"10.0\">\n"
                    "<t2_profile oid=\"20\" title=\"prof\" transform=\"matrix(1.0,0.0,0.0,1.0,0.0,0.0)\" "
                    "d=\"M 0,0 C 0,0 10,0 10,0 C 10,0 10,10 10,10 C 10,10 0,10 0,10 C 0,10 0,0 0,0 z\" />\n"
                    "<t2_profile oid=\"21\" title=\"open\" transform=\"matrix(1.0,0.0,0.0,1.0,0.0,0.0)\" "
                    "d=\"M 0,0 C 5,5 10,5 20,0\" />\n"
                    "<t2_layer_set oid=\"30\" title=\"inner\"></t2_layer_set>\n"
                    "<t2_label oid=\"31\" title=\"text\"/>\n"
                    "</t2_layer>\n"
                    "<t2_layer oid=\"6\" thickness=\"10.0\" z=\"0.0\"></t2_layer>\n"
                    "<t2_ball oid=\"40\" title=\"b\"/>\n"));
  const um::Series s = read(p);
  ASSERT_EQ(s.sections.size(), 2u);
  EXPECT_NEAR(s.sections[1].z, 0.05, 1e-12);  // sorted by z: layer 7 second
  const auto& cs = s.sections[1].contours;
  ASSERT_EQ(cs.size(), 5u);  // 3 rings + 2 profiles
  // px = 0.005 um: areas 0.3^2, 0.2^2, 0.1^2.
  int outer = 0, hole = 0, island = 0;
  for (const um::Contour& c : cs) {
    if (c.name != "a \"q\"") continue;
    const double a = c.signed_area();
    if (std::abs(a - 0.09) < 1e-9) ++outer;
    if (std::abs(a + 0.04) < 1e-9) ++hole;
    if (std::abs(a - 0.01) < 1e-9) ++island;
    EXPECT_FLOAT_EQ(c.border.r, 1.0f);
    EXPECT_FLOAT_EQ(c.fill.g, 1.0f);
  }
  EXPECT_EQ(outer, 1);
  EXPECT_EQ(hole, 1);
  EXPECT_EQ(island, 1);
  // Rotated: local (0,0) -> world (100,0) -> (0.5, -0) ; local (0,60) -> world (40,0).
  for (const um::Contour& c : cs) {
    if (std::abs(c.signed_area() - 0.09) > 1e-9) continue;
    const um::Box2 b = um::bounding_box(c.points);
    EXPECT_NEAR(b.lo.x, 0.2, 1e-12);
    EXPECT_NEAR(b.hi.x, 0.5, 1e-12);
    EXPECT_NEAR(b.lo.y, -0.3, 1e-12);
    EXPECT_NEAR(b.hi.y, 0.0, 1e-12);
  }
  const auto prof = std::find_if(cs.begin(), cs.end(), [](const um::Contour& c) { return c.name == "prof"; });
  ASSERT_NE(prof, cs.end());
  EXPECT_TRUE(prof->closed);
  EXPECT_GT(prof->signed_area(), 0);
  EXPECT_NEAR(prof->signed_area(), 0.05 * 0.05, 1e-9);  // straight "curves": a 10 px square
  const auto open = std::find_if(cs.begin(), cs.end(), [](const um::Contour& c) { return c.name == "open"; });
  ASSERT_NE(open, cs.end());
  EXPECT_FALSE(open->closed);
  EXPECT_EQ(open->points.size(), 9u);  // start + 8 samples of one cubic
  EXPECT_NEAR(open->points.back().x, 0.1, 1e-12);
  // Nested layer set, label and ball are listed.
  auto has = [&](const std::string& what) {
    return std::any_of(s.skipped.begin(), s.skipped.end(),
                       [&](const um::SkippedItem& k) { return k.item.find(what) != std::string::npos; });
  };
  EXPECT_TRUE(has("nested t2_layer_set"));
  EXPECT_TRUE(has("t2_label"));
  EXPECT_TRUE(has("t2_ball"));
}

TEST(Trakem2Reader, AreaTreeAreasAndUnits) {
  const fs::path p = temp_dir("areatree") / "areatree.xml";
  write_text(p, project("<t2_areatree oid=\"12\" title=\"tree\" transform=\"matrix(1.0,0.0,0.0,1.0,0.0,0.0)\">\n"
                        "<t2_node x=\"5\" y=\"5\" lid=\"6\">\n"
                        "<t2_area><t2_path d=\"M 0 0 L 100 0 L 100 100 L 0 100 z\" /></t2_area>\n"
                        "<t2_node x=\"5\" y=\"5\" lid=\"7\"/>\n"
                        "</t2_node>\n"
                        "</t2_areatree>\n" +
                            std::string(kTwoLayers),
                        "<t2_calibration pixelWidth=\"0.002\" pixelHeight=\"0.004\" unit=\"mm\"/>\n"));
  const um::Series s = read(p);
  EXPECT_EQ(s.units, "microns");
  ASSERT_EQ(s.sections.size(), 2u);
  EXPECT_NEAR(s.sections[1].z, 20.0, 1e-9);  // 10 px * 0.002 mm = 20 um
  ASSERT_EQ(s.sections[0].contours.size(), 1u);
  // 100 px * 2 um by 100 px * 4 um.
  EXPECT_NEAR(s.sections[0].contours[0].signed_area(), 200.0 * 400.0, 1e-6);
  EXPECT_EQ(s.sections[0].contours[0].name, "tree");
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].item.find("2 nodes"), std::string::npos);
}

TEST(Trakem2Reader, CancelledThrows) {
  UM_REQUIRE_PATH(demo_path());
  um::Progress progress;
  progress.cancel();
  EXPECT_THROW(um::read_trakem2(demo_path(), progress), um::Cancelled);
}
