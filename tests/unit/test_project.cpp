// Projects (.umproj): what is saved comes back exactly; damaged or foreign files are refused with
// a message naming the file; a failed or cancelled save leaves the previous file as it was.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/errors.h"
#include "io/project_io.h"
#include "io/readers.h"
#include "io/volume_io.h"
#include "model/document.h"
#include "ops/reconstruct.h"
#include "test_support.h"

namespace um {
namespace {

namespace fs = std::filesystem;

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void expect_same_transform(const SectionTransform& a, const SectionTransform& b) {
  EXPECT_EQ(a.dim, b.dim);
  EXPECT_EQ(a.a, b.a);
  EXPECT_EQ(a.b, b.b);
}

void expect_same_contour(const Contour& a, const Contour& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.closed, b.closed);
  EXPECT_EQ(a.points, b.points) << a.name;
  EXPECT_EQ(a.stored_points, b.stored_points) << a.name;
  expect_same_transform(a.transform, b.transform);
  EXPECT_EQ(a.border, b.border);
  EXPECT_EQ(a.fill, b.fill);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.hidden, b.hidden);
  EXPECT_EQ(a.simplified, b.simplified);
  EXPECT_EQ(a.comment, b.comment);
  EXPECT_EQ(a.source_line, b.source_line);
}

void expect_same_series(const Series& a, const Series& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.source_path, b.source_path);
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.z_rule, b.z_rule);
  EXPECT_EQ(a.z_mid_section, b.z_mid_section);
  EXPECT_EQ(a.default_thickness, b.default_thickness);
  EXPECT_EQ(a.offset3d, b.offset3d);
  EXPECT_EQ(a.series_attributes, b.series_attributes);
  EXPECT_EQ(a.warnings, b.warnings);
  ASSERT_EQ(a.skipped.size(), b.skipped.size());
  for (std::size_t i = 0; i < a.skipped.size(); ++i) {
    EXPECT_EQ(a.skipped[i].file, b.skipped[i].file);
    EXPECT_EQ(a.skipped[i].line, b.skipped[i].line);
    EXPECT_EQ(a.skipped[i].item, b.skipped[i].item);
    EXPECT_EQ(a.skipped[i].reason, b.skipped[i].reason);
  }
  ASSERT_EQ(a.palette.size(), b.palette.size());
  for (std::size_t i = 0; i < a.palette.size(); ++i) expect_same_contour(a.palette[i], b.palette[i]);
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t s = 0; s < a.sections.size(); ++s) {
    const Section &x = a.sections[s], &y = b.sections[s];
    EXPECT_EQ(x.index, y.index);
    EXPECT_EQ(x.z, y.z);
    EXPECT_EQ(x.thickness, y.thickness);
    EXPECT_EQ(x.align_locked, y.align_locked);
    EXPECT_EQ(x.source_file, y.source_file);
    ASSERT_EQ(x.images.size(), y.images.size());
    for (std::size_t i = 0; i < x.images.size(); ++i) {
      const SectionImage &p = x.images[i], &q = y.images[i];
      EXPECT_EQ(p.src, q.src);
      EXPECT_EQ(p.mag, q.mag);
      expect_same_transform(p.transform, q.transform);
      EXPECT_EQ(p.domain_pixels, q.domain_pixels);
      EXPECT_EQ(p.domain, q.domain);
      EXPECT_EQ(p.domain_name, q.domain_name);
      EXPECT_EQ(p.contrast, q.contrast);
      EXPECT_EQ(p.brightness, q.brightness);
      EXPECT_EQ(p.red, q.red);
      EXPECT_EQ(p.green, q.green);
      EXPECT_EQ(p.blue, q.blue);
      EXPECT_EQ(p.proxy_src, q.proxy_src);
      EXPECT_EQ(p.proxy_scale, q.proxy_scale);
    }
    ASSERT_EQ(x.contours.size(), y.contours.size());
    for (std::size_t c = 0; c < x.contours.size(); ++c) expect_same_contour(x.contours[c], y.contours[c]);
  }
}

void expect_same_object(const Object& a, const Object& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.visible, b.visible);
  ASSERT_EQ(a.contours.size(), b.contours.size());
  for (std::size_t i = 0; i < a.contours.size(); ++i) {
    EXPECT_EQ(a.contours[i].section, b.contours[i].section);
    EXPECT_EQ(a.contours[i].contour, b.contours[i].contour);
  }
  EXPECT_EQ(a.open_traces.size(), b.open_traces.size());
  const SurfaceFigures &f = a.figures, &g = b.figures;
  EXPECT_EQ(f.measured, g.measured);
  EXPECT_EQ(f.area, g.area);
  EXPECT_EQ(f.volume, g.volume);
  EXPECT_EQ(f.genus, g.genus);
  EXPECT_EQ(f.components, g.components);
  EXPECT_EQ(f.triangles, g.triangles);
  EXPECT_EQ(f.certified, g.certified);
  EXPECT_EQ(f.problem, g.problem);
  EXPECT_EQ(f.min_angle_deg, g.min_angle_deg);
  EXPECT_EQ(f.contour_deviation, g.contour_deviation);
  EXPECT_EQ(f.forest_checked, g.forest_checked);
  EXPECT_EQ(f.forest_delta, g.forest_delta);
  EXPECT_EQ(f.forest_failing, g.forest_failing);
  ASSERT_EQ(static_cast<bool>(a.mesh), static_cast<bool>(b.mesh));
  if (a.mesh) {
    EXPECT_EQ(a.mesh->positions(), b.mesh->positions()) << a.name;
    EXPECT_EQ(a.mesh->triangles(), b.mesh->triangles()) << a.name;
  }
  ASSERT_EQ(static_cast<bool>(a.cable), static_cast<bool>(b.cable));
  if (a.cable) {
    EXPECT_EQ(a.cable->triangle_section, b.cable->triangle_section);
    ASSERT_EQ(a.cable->sections.size(), b.cable->sections.size());
    for (std::size_t i = 0; i < a.cable->sections.size(); ++i) {
      EXPECT_EQ(a.cable->sections[i].parent, b.cable->sections[i].parent);
      EXPECT_EQ(a.cable->sections[i].diameter, b.cable->sections[i].diameter);
      EXPECT_EQ(a.cable->sections[i].axis, b.cable->sections[i].axis);
      EXPECT_EQ(a.cable->sections[i].interfaces, b.cable->sections[i].interfaces);
    }
    ASSERT_EQ(a.cable->interfaces.size(), b.cable->interfaces.size());
    for (std::size_t i = 0; i < a.cable->interfaces.size(); ++i) {
      EXPECT_EQ(a.cable->interfaces[i].centroid, b.cable->interfaces[i].centroid);
      EXPECT_EQ(a.cable->interfaces[i].cut, b.cable->interfaces[i].cut);
    }
    EXPECT_EQ(a.cable->genus, b.cable->genus);
    EXPECT_EQ(a.cable->planes_kept, b.cable->planes_kept);
    EXPECT_EQ(a.cable->warnings, b.cable->warnings);
  }
  ASSERT_EQ(static_cast<bool>(a.triangle_group), static_cast<bool>(b.triangle_group));
  if (a.triangle_group) EXPECT_EQ(*a.triangle_group, *b.triangle_group);
}

/// The bundled phantom with the surfaces of its first objects reconstructed, a hand-made cable
/// model and region groups on one, an image, a palette entry, a skipped item and odd values
/// (non-ASCII names, a clockwise hole, a hidden object) that a lossy format would change.
struct Sample {
  Series series;
  std::vector<std::shared_ptr<const Object>> objects;
};

Sample sample_project() {
  NullProgress p;
  Sample s;
  s.series = read_any(test::source_dir() / "sample_data/phantom/phantom.ser", p, {});
  SectionImage im;
  im.src = "images/section 1 µ.tif";
  im.mag = 0.00254;
  im.transform = SectionTransform::affine(0.1, 1.0000001, 1e-7, -0.2, 3e-7, 0.9999999);
  im.domain_pixels = {{0, 0}, {4096, 0}, {4096, 4096}, {0, 4096}};
  im.domain = {{0, 0}, {10.4, 0}, {10.4, 10.4}, {0, 10.4}};
  im.contrast = 1.25;
  im.green = false;
  s.series.sections.front().images.push_back(im);
  Contour palette;
  palette.name = "spine";
  palette.points = {{0.1, 0.2}, {0.3, 0.1}, {0.2, 0.4}};
  s.series.palette.push_back(palette);
  s.series.skipped.push_back({"phantom.7", 12, "contour 'domain1'", "image domain"});
  s.series.warnings.push_back("a warning kept with the series");
  s.series.sections[3].contours.front().comment = "comment with \"quotes\" and ünïcode";
  ops::ReconstructOptions ro;
  ro.objects_regex = "^(d01|a01|a02)$";
  const ops::ReconstructResult rec = ops::reconstruct(s.series, ro, p);
  for (Object& o : collect_objects(s.series)) {
    for (const auto& r : rec.objects)
      if (r.name == o.name && !r.tiled.failed) {
        o.mesh = std::make_shared<const SurfaceMesh>(r.tiled.mesh);
        o.figures.measured = true;
        o.figures.area = r.tiled.mesh.area();
        o.figures.volume = r.tiled.mesh.signed_volume();
        o.figures.triangles = r.tiled.mesh.num_triangles();
        o.figures.certified = r.certified();
        o.figures.problem = r.first_problem();
        o.figures.forest_checked = true;
        o.figures.forest_delta = 0.01;
        o.figures.forest_failing = {{"a02", 0.0043}};
      }
    if (o.name == "a01" && o.mesh) {
      auto cable = std::make_shared<CableModel>();
      CableSection root, child;
      root.diameter = 0.123456789;
      root.axis = {{0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}};
      root.interfaces = {0};
      child.parent = 0;
      child.parent_interface = 0;
      child.diameter = 1.0 / 3.0;
      cable->sections = {root, child};
      CableInterface i;
      i.a = 0, i.b = 1, i.centroid = {1.0 / 7.0, 2.0, 3.0};
      cable->interfaces = {i};
      cable->triangle_section.assign(o.mesh->num_triangles(), 0);
      cable->triangle_section.back() = 1;
      cable->warnings = {"handle inside a section"};
      cable->planes_kept = 3;
      o.cable = cable;
      auto groups = std::make_shared<std::vector<std::uint32_t>>(o.mesh->num_triangles());
      for (std::size_t t = 0; t < groups->size(); ++t) (*groups)[t] = static_cast<std::uint32_t>(t % 7);
      o.triangle_group = groups;
    }
    if (o.name == "a03") o.visible = false;
    s.objects.push_back(std::make_shared<const Object>(std::move(o)));
  }
  return s;
}

TEST(Project, RoundTripGivesBackEverythingExactly) {
  const auto path = test::source_dir() / "sample_data/phantom/phantom.ser";
  UM_REQUIRE_PATH(path);
  const Sample s = sample_project();
  std::size_t meshes = 0;
  for (const auto& o : s.objects) meshes += o->mesh ? 1 : 0;
  ASSERT_EQ(meshes, 3u);
  const fs::path file = test::temp_dir("round") / "phantom.umproj";
  NullProgress p;
  const std::string settings = R"({"gvd_depth":12,"note":"ü"})";
  write_project(s.series, s.objects, settings, file, p);
  EXPECT_TRUE(is_project_file(file));
  EXPECT_FALSE(fs::exists(file.string() + ".saving"));
  const ProjectData back = read_project(file, p);
  expect_same_series(s.series, back.series);
  ASSERT_EQ(back.objects.size(), s.objects.size());
  for (std::size_t i = 0; i < s.objects.size(); ++i) expect_same_object(*s.objects[i], back.objects[i]);
  EXPECT_EQ(back.settings, settings);
  // Saved again, the file is the same: nothing drifts through a round trip.
  std::vector<std::shared_ptr<const Object>> again;
  for (const Object& o : back.objects) again.push_back(std::make_shared<const Object>(o));
  const fs::path second = file.parent_path() / "again.umproj";
  write_project(back.series, again, back.settings, second, p);
  const ProjectData twice = read_project(second, p);
  for (std::size_t i = 0; i < s.objects.size(); ++i) expect_same_object(*s.objects[i], twice.objects[i]);
}

TEST(Project, DocumentLoadKeepsIdsAndClearsHistory) {
  const auto path = test::source_dir() / "sample_data/phantom/phantom.ser";
  UM_REQUIRE_PATH(path);
  NullProgress p;
  Document doc;
  doc.reset(read_any(path, p, {}));
  DocumentState next = doc.state();
  next.objects.erase(next.objects.begin());  // the ids now start at 2
  doc.commit(next, kChangeObjects, "delete");
  std::vector<std::shared_ptr<const Object>> objects;
  for (const auto& [id, o] : doc.state().objects) objects.push_back(o);
  const fs::path file = test::temp_dir("doc") / "p.umproj";
  write_project(doc.series(), objects, "", file, p);
  ProjectData back = read_project(file, p);
  Document reopened;
  reopened.load(std::move(back.series), std::move(back.objects));
  EXPECT_FALSE(reopened.can_undo());
  ASSERT_EQ(reopened.state().objects.size(), doc.state().objects.size());
  auto a = doc.state().objects.begin();
  for (const auto& [id, o] : reopened.state().objects) {
    EXPECT_EQ(id, a->first);
    EXPECT_EQ(o->name, a->second->name);
    ++a;
  }
}

TEST(Project, ForeignAndDamagedFilesAreRefusedWithTheFileNamed) {
  const auto path = test::source_dir() / "sample_data/phantom/phantom.ser";
  UM_REQUIRE_PATH(path);
  const fs::path dir = test::temp_dir("bad");
  NullProgress p;
  auto message_of = [&](const fs::path& f) {
    try {
      read_project(f, p);
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << f << " was read";
    return std::string();
  };
  EXPECT_NE(message_of(dir / "missing.umproj").find("no such file"), std::string::npos);
  write_bytes(dir / "text.umproj", "not a project\n");
  EXPECT_NE(message_of(dir / "text.umproj").find("not an HDF5 file"), std::string::npos);
  // An HDF5 file of another kind: a volume.
  ScalarVolume v;
  v.dims = {2, 2, 2};
  v.values.assign(8, 1.0f);
  write_volume_hdf5(v, dir / "volume.umproj", {});
  EXPECT_FALSE(is_project_file(dir / "volume.umproj"));
  EXPECT_NE(message_of(dir / "volume.umproj").find("not an Ultramesh project"), std::string::npos);

  const Sample s = sample_project();
  const fs::path good = dir / "good.umproj";
  write_project(s.series, s.objects, "", good, p);
  const std::string bytes = bytes_of(good);
  ASSERT_GT(bytes.size(), 100000u);
  // Cut short, as by a copy that stopped.
  write_bytes(dir / "short.umproj", bytes.substr(0, bytes.size() / 2));
  EXPECT_FALSE(message_of(dir / "short.umproj").empty());
  // Bytes changed in the middle (most of the file is mesh data): the checksums catch it.
  for (double at : {0.35, 0.55, 0.75}) {
    std::string bad = bytes;
    const std::size_t k = static_cast<std::size_t>(at * static_cast<double>(bad.size()));
    for (std::size_t i = k; i < k + 16; ++i) bad[i] = static_cast<char>(bad[i] ^ 0x5a);
    const fs::path f = dir / ("flipped" + std::to_string(static_cast<int>(100 * at)) + ".umproj");
    write_bytes(f, bad);
    EXPECT_NE(message_of(f).find("damaged"), std::string::npos) << at;
  }
}

using um::test::CancelAt;

TEST(Project, AFailedOrCancelledSaveLeavesThePreviousFile) {
  const auto path = test::source_dir() / "sample_data/phantom/phantom.ser";
  UM_REQUIRE_PATH(path);
  const Sample s = sample_project();
  const fs::path dir = test::temp_dir("atomic");
  const fs::path file = dir / "p.umproj";
  NullProgress p;
  std::vector<std::shared_ptr<const Object>> first(s.objects.begin(), s.objects.begin() + 2);
  write_project(s.series, first, "first", file, p);
  const std::string before = bytes_of(file);
  for (double at : {0.1, 0.3, 0.6}) {
    CancelAt cancel(at);
    EXPECT_THROW(write_project(s.series, s.objects, "second", file, cancel), Cancelled) << at;
    EXPECT_TRUE(bytes_of(file) == before) << "the previous file changed, cancelled at " << at;
    EXPECT_FALSE(fs::exists(file.string() + ".saving")) << at;
  }
  EXPECT_EQ(read_project(file, p).settings, "first");
  // A folder that does not exist: an error naming the file, nothing written.
  const fs::path nowhere = dir / "no such folder" / "p.umproj";
  try {
    write_project(s.series, s.objects, "", nowhere, p);
    ADD_FAILURE() << "written into a missing folder";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(nowhere.parent_path()));
}

}  // namespace
}  // namespace um

namespace um {
namespace {

// The shared real series of every kind the app opens, saved as projects and read back: every
// section, contour, point, image placement and skipped item as read.
TEST(ProjectReal, EveryKindOfSharedSeriesRoundTrips) {
  const fs::path data = test::shared_data();
  const fs::path dir = test::temp_dir("real");
  NullProgress p;
  int done = 0;
  for (const char* rel : {"reconstruct/pyrecon_test_series/excelTool/excel.ser",
                          "reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Ideal.ser",
                          "pyreconstruct_jser/class_series.jser", "trakem2_rhizotrak/rhizoTrak_t23.xml"}) {
    const fs::path path = data / rel;
    if (!fs::exists(path)) continue;
    const Series s = read_any(path, p, {});
    std::vector<std::shared_ptr<const Object>> objects;
    for (Object& o : collect_objects(s)) objects.push_back(std::make_shared<const Object>(std::move(o)));
    const fs::path file = dir / (path.stem().string() + ".umproj");
    write_project(s, objects, "", file, p);
    const ProjectData back = read_project(file, p);
    expect_same_series(s, back.series);
    ASSERT_EQ(back.objects.size(), objects.size()) << rel;
    for (std::size_t i = 0; i < objects.size(); ++i) expect_same_object(*objects[i], back.objects[i]);
    ++done;
  }
  if (done == 0) GTEST_SKIP() << "shared data not found at " << data << "; skipping";
  EXPECT_EQ(done, 4);
}

}  // namespace
}  // namespace um
