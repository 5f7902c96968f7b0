// MCell MDL: writing a model, reading it back, reading MCell's own test models, rejecting what
// MCell would reject; contact regions between objects; the export operation.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "algo/contact_regions.h"
#include "core/errors.h"
#include "io/mdl_io.h"
#include "io/mesh_io.h"
#include "io/text_scan.h"
#include "ops/export.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace um;

namespace {

/// An axis-aligned box, triangles counter-clockwise seen from outside.
SurfaceMesh box(Vec3 lo, Vec3 hi) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i)
    m.add_vertex({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.add_triangle(q[0], q[1], q[2]);
    m.add_triangle(q[0], q[2], q[3]);
  }
  return m;
}

fs::path put(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string expect_invalid(const fs::path& p) {
  try {
    read_mdl(p);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  ADD_FAILURE() << p << " was accepted";
  return {};
}

const char* kTet = R"(/* one tetrahedron /* nested comment */ still a comment */
Tet POLYGON_LIST  // trailing comment
{
  VERTEX_LIST
  {
    [ 0.0, 0.0, 0.0 ]
    [ 0.1, 0.0, 0.0 ]
    [ 0.0, 0.1, 0.0 ]
    [ 0.0, -0.0, 1e-1 ]
  }
  ELEMENT_CONNECTIONS
  {
    [ 0, 2, 1 ]
    [ 0, 1, 3 ]
    [ 0, 3, 2 ]
    [ 1, 2, 3 ]
  }
  DEFINE_SURFACE_REGIONS
  {
    base { ELEMENT_LIST = [0] SURFACE_CLASS = reflect_A }
    sides { ELEMENT_LIST = [1 TO 3] MOLECULE_DENSITY { A' = 1000 } }
    not_base { INCLUDE_REGION = sides EXCLUDE_ELEMENTS = [2] }
  }
}
)";

}  // namespace

TEST(Mdl, ReadsPolygonListWithRegionsAndComments) {
  const fs::path dir = um::test::temp_dir("mdl");
  const auto objs = read_mdl(put(dir, "tet.mdl", kTet));
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].name, "Tet");
  EXPECT_EQ(objs[0].mesh.num_vertices(), 4u);
  ASSERT_EQ(objs[0].mesh.num_triangles(), 4u);
  EXPECT_EQ(objs[0].mesh.positions()[3].z, 0.1);
  EXPECT_TRUE(std::signbit(objs[0].mesh.positions()[3].y));
  EXPECT_EQ(objs[0].mesh.triangles()[0], (SurfaceMesh::Triangle{0, 2, 1}));
  ASSERT_EQ(objs[0].regions.size(), 3u);
  EXPECT_EQ(objs[0].regions[0].triangles, (std::vector<std::uint32_t>{0}));
  EXPECT_EQ(objs[0].regions[1].triangles, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(objs[0].regions[2].triangles, (std::vector<std::uint32_t>{1, 3}));
  EXPECT_GT(objs[0].mesh.signed_volume(), 0);  // MCell's convention: outward normals
}

TEST(Mdl, FollowsIncludesAndRemovesElements) {
  const fs::path dir = um::test::temp_dir("mdl");
  fs::create_directories(dir / "sub");
  std::string tet = kTet;
  tet.insert(tet.rfind('}'), "  REMOVE_ELEMENTS { ELEMENT_LIST = [2] }\n");
  put(dir / "sub", "geometry.mdl", tet);
  put(dir, "main.mdl", "ITERATIONS = 10\nINCLUDE_FILE = \"sub/geometry.mdl\"\nINSTANTIATE Scene OBJECT { Tet OBJECT Tet {} }\n");
  const auto objs = read_mdl(dir / "main.mdl");
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].mesh.num_triangles(), 3u);
  // Region indices follow the renumbering: old 1 and 3 are now 1 and 2.
  EXPECT_EQ(objs[0].regions[1].triangles, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(objs[0].file.filename(), "geometry.mdl");
  EXPECT_EQ(objs[0].line, 2);
}

TEST(Mdl, RejectsWhatMcellRejectsWithFileAndLine) {
  const fs::path dir = um::test::temp_dir("mdl");
  std::string quad = kTet;
  quad.replace(quad.find("[ 1, 2, 3 ]"), 11, "[ 1, 2, 3, 0 ]");
  EXPECT_NE(expect_invalid(put(dir, "quad.mdl", quad)).find("quad.mdl:16: element 3 of 'Tet' has 4 corners"), std::string::npos);
  std::string range = kTet;
  range.replace(range.find("[ 1, 2, 3 ]"), 11, "[ 1, 2, 4 ]");
  EXPECT_NE(expect_invalid(put(dir, "range.mdl", range)).find("names vertex 4, but there are 4"), std::string::npos);
  std::string region = kTet;
  region.replace(region.find("[1 TO 3]"), 8, "[1 TO 4]");
  EXPECT_NE(expect_invalid(put(dir, "region.mdl", region)).find("element 4 of 'Tet' does not exist"), std::string::npos);
  EXPECT_NE(expect_invalid(put(dir, "comment.mdl", "/* open\nTet POLYGON_LIST {}")).find("comment.mdl:1: unterminated comment"),
            std::string::npos);
  std::string expr = kTet;
  expr.replace(expr.find("0.1, 0.0, 0.0"), 13, "0.1, x, 0.0");
  EXPECT_NE(expect_invalid(put(dir, "expr.mdl", expr)).find("expected a number"), std::string::npos);
  EXPECT_NE(expect_invalid(put(dir, "loop.mdl", "INCLUDE_FILE = \"loop.mdl\"\n")).find("includes itself"), std::string::npos);
  EXPECT_NE(expect_invalid(put(dir, "missing.mdl", "INCLUDE_FILE = \"nope.mdl\"\n")).find("no such file"), std::string::npos);
  EXPECT_NE(expect_invalid(put(dir, "open.mdl", "Tet POLYGON_LIST {\n VERTEX_LIST { [0,0,0] }\n")).find("never closed"),
            std::string::npos);
  EXPECT_NE(expect_invalid(put(dir, "moved.mdl", std::string(kTet) + "INSTANTIATE Scene OBJECT { Tet OBJECT Tet { TRANSLATE = [1, 0, 0] } }\n"))
                .find("TRANSLATE is not supported"),
            std::string::npos);
}

TEST(Mdl, WriteThenReadGivesTheSameModel) {
  const fs::path dir = um::test::temp_dir("mdl");
  SurfaceMesh a = box({0, 0, 0}, {1.0 / 3.0, 1, 1}), b = box({0.5, 0, 0}, {1, 1, 1e-7});
  // Names that are not MDL identifiers, a keyword, and two that collide after cleaning.
  std::vector<MdlObjectView> objs = {{"d01 spine", &a, {{"top", {2, 3}}, {"1st", {0, 1, 2, 5, 7, 8, 9}}}},
                                     {"TOP", &b, {}},
                                     {"d01-spine", &b, {}},
                                     {"7", &a, {}}};
  const MdlWriteResult w = write_mdl(objs, dir);
  EXPECT_EQ(w.object_names, (std::vector<std::string>{"d01_spine", "TOP_", "d01_spine_2", "o_7"}));
  EXPECT_EQ(w.renamed.size(), 5u);  // four objects and the region "1st"
  const auto back = read_mdl(dir / "Scene.main.mdl");
  ASSERT_EQ(back.size(), 4u);
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].name, w.object_names[i]);
    const SurfaceMesh& src = *objs[i].mesh;
    ASSERT_EQ(back[i].mesh.triangles(), src.triangles());  // 0-based, same order and orientation
    for (std::size_t v = 0; v < src.num_vertices(); ++v) EXPECT_EQ(back[i].mesh.positions()[v], src.positions()[v]);
  }
  ASSERT_EQ(back[0].regions.size(), 2u);
  EXPECT_EQ(back[0].regions[0].name, "top");
  EXPECT_EQ(back[0].regions[0].triangles, (std::vector<std::uint32_t>{2, 3}));
  EXPECT_EQ(back[0].regions[1].name, "o_1st");
  EXPECT_EQ(back[0].regions[1].triangles, (std::vector<std::uint32_t>{0, 1, 2, 5, 7, 8, 9}));
  const std::string inst = io::read_file(dir / "Scene.instantiation.mdl");
  for (const auto& n : w.object_names) EXPECT_NE(inst.find("  " + n + " OBJECT " + n + " {}"), std::string::npos) << n;
  // Scaling to microns: a nanometre mesh comes out a thousand times smaller.
  MdlWriteOptions nm;
  nm.microns_per_unit = microns_per_unit("nm");
  write_mdl({{"a", &a, {}}}, dir / "nm", nm);
  EXPECT_DOUBLE_EQ(read_mdl(dir / "nm" / "Scene.main.mdl")[0].mesh.positions()[7].x, 1.0 / 3.0 * 1e-3);
}

TEST(Mdl, ReadsMcellTestModels) {
  const fs::path models = um::test::shared_data() / "mcell_mdl";
  UM_REQUIRE_PATH(models);
  const auto cube = read_mdl(models / "1700_count_surf_mol_w_regions" / "Scene.main.mdl");
  ASSERT_EQ(cube.size(), 1u);
  EXPECT_EQ(cube[0].name, "Cube");
  EXPECT_EQ(cube[0].mesh.num_triangles(), 12u);
  ASSERT_EQ(cube[0].regions.size(), 1u);
  EXPECT_EQ(cube[0].regions[0].name, "top0");
  EXPECT_EQ(cube[0].regions[0].triangles, (std::vector<std::uint32_t>{11}));
  EXPECT_GT(cube[0].mesh.signed_volume(), 0);
  const auto nmj = read_mdl(models / "0307_1_mol_in_rat_nmj_long" / "Scene.main.mdl");
  ASSERT_EQ(nmj.size(), 4u);
  std::size_t triangles = 0;
  for (const auto& o : nmj) triangles += o.mesh.num_triangles();
  EXPECT_EQ(triangles, 1381u + 25365u + 3363u + 24840u);
  const auto boxes = read_mdl(models / "0050_automatic_partition_size" / "Scene.main.mdl");
  EXPECT_EQ(boxes.size(), 42u);
}

TEST(ContactRegions, FacingWallsWithinTheDistanceOnly) {
  // Two unit cubes 0.02 apart along x, and a third far away.
  const SurfaceMesh a = box({0, 0, 0}, {1, 1, 1}), b = box({1.02, 0, 0}, {2.02, 1, 1}), c = box({5, 5, 5}, {6, 6, 6});
  NullProgress progress;
  const auto none = find_contact_regions({&a, &b, &c}, 0.01, progress);
  EXPECT_TRUE(none.empty());
  const auto found = find_contact_regions({&a, &b, &c}, 0.03, progress, 1);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].a, 0u);
  EXPECT_EQ(found[0].b, 1u);
  // a's +x face (triangles 10, 11) faces b's -x face (triangles 8, 9); the side faces of a meet
  // the +x face at its edges, which are also within 0.03 of b.
  for (std::uint32_t t : {10u, 11u})
    EXPECT_TRUE(std::binary_search(found[0].triangles_a.begin(), found[0].triangles_a.end(), t)) << t;
  for (std::uint32_t t : {8u, 9u})
    EXPECT_TRUE(std::binary_search(found[0].triangles_b.begin(), found[0].triangles_b.end(), t)) << t;
  EXPECT_FALSE(std::binary_search(found[0].triangles_a.begin(), found[0].triangles_a.end(), 8u));  // a's -x face
  EXPECT_EQ(find_contact_regions({&a, &b, &c}, 0.03, progress, 2)[0].triangles_a, found[0].triangles_a);
}

TEST(Export, MdlModelWithContactRegionsReadsBack) {
  const fs::path dir = um::test::temp_dir("export");
  std::vector<NamedMesh> meshes = {{"axon A", box({0, 0, 0}, {1, 1, 1})}, {"axon B", box({1.02, 0, 0}, {2, 1, 1})}};
  ops::ExportOptions eo;
  eo.format = "mdl";
  eo.contact_distance = 0.03;
  NullProgress progress;
  const auto w = ops::export_meshes(meshes, dir, "x", eo, progress);
  ASSERT_EQ(w.contacts.size(), 1u);
  EXPECT_EQ(w.contacts[0].region, "contact_axon_A_axon_B");
  EXPECT_GE(w.contacts[0].area_a, 1.0);
  const auto back = read_mdl(dir / "Scene.main.mdl");
  ASSERT_EQ(back.size(), 2u);
  for (const auto& o : back) {
    ASSERT_EQ(o.regions.size(), 1u) << o.name;
    EXPECT_EQ(o.regions[0].name, "contact_axon_A_axon_B");
  }
  EXPECT_TRUE(fs::exists(dir / "contacts.csv"));
  // The other formats, one file per object, names made safe without collisions.
  eo.format = "ply";
  meshes.push_back({"axon/A", box({5, 5, 5}, {6, 6, 6})});
  const auto p = ops::export_meshes(meshes, dir / "ply", "x", eo, progress);
  ASSERT_EQ(p.files.size(), 3u);
  EXPECT_EQ(p.files[0].filename(), "axon_A.ply");
  EXPECT_EQ(p.files[2].filename(), "axon_A_2.ply");
  EXPECT_EQ(read_meshes(p.files[2])[0].mesh.num_triangles(), 12u);
  eo.single_file = true;
  EXPECT_THROW(ops::export_meshes(meshes, dir / "bad", "x", eo, progress), InvalidInput);
}
