// Mesh file readers and writers: round trips, format features, malformed input.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "io/text_scan.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace um;

namespace {

fs::path put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  const fs::path p = dir / name;
  std::ofstream f(p, std::ios::binary);
  f << bytes;
  return p;
}

/// Awkward coordinates: not exactly representable in decimal or float, tiny, large, negative zero.
NamedMesh awkward_mesh(const std::string& name, double shift) {
  NamedMesh nm{name, {}};
  auto& m = nm.mesh;
  m.add_vertex({0.1 + shift, 1.0 / 3.0, -0.0});
  m.add_vertex({5000.000001, 3029.54342921533 + shift, 1e-300});
  m.add_vertex({-2.5e17, 7.0 / 9.0, 6372.86796139907});
  m.add_vertex({std::nextafter(1.0, 2.0), -1.0 / 7.0, 2.0 / 3.0 + shift});
  m.add_triangle(0, 2, 1);
  m.add_triangle(0, 1, 3);
  m.add_triangle(0, 3, 2);
  m.add_triangle(1, 2, 3);
  return nm;
}

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(const SurfaceMesh& a, const SurfaceMesh& b, bool bits) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.triangles(), b.triangles());
  for (std::size_t i = 0; i < a.num_vertices(); ++i) {
    const Vec3 p = a.positions()[i], q = b.positions()[i];
    if (bits) {
      // -0.0 must come back as -0.0 too.
      EXPECT_TRUE(bit_equal(p.x, q.x) && bit_equal(p.y, q.y) && bit_equal(p.z, q.z)) << "vertex " << i;
    } else {
      EXPECT_EQ(p, q) << "vertex " << i;
    }
  }
}

template <class F>
void expect_invalid(const fs::path& p, F&& check_message) {
  try {
    read_meshes(p);
    ADD_FAILURE() << p << " was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    check_message(std::string(e.what()), e.line());
  } catch (const std::exception& e) {
    ADD_FAILURE() << p << ": wrong exception type: " << e.what();
  }
}

void expect_invalid(const fs::path& p) {
  expect_invalid(p, [](const std::string&, int) {});
}

template <class T>
void le(std::string& s, T v, bool big = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // the test hosts are little endian
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

}  // namespace

TEST(MeshIo, ObjRoundTripIsBitExactWithObjects) {
  const auto dir = test::temp_dir("obj");
  const NamedMesh a = awkward_mesh("first object", 0), b = awkward_mesh("second", 0.25);
  write_obj({&a, &b}, dir / "two.obj");
  const auto back = read_meshes(dir / "two.obj");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "first object");
  EXPECT_EQ(back[1].name, "second");
  expect_same(a.mesh, back[0].mesh, true);
  expect_same(b.mesh, back[1].mesh, true);
}

// RECONSTRUCT names such as "d23sph30 " (trailing blank) are distinct objects from "d23sph30";
// the OBJ reader once trimmed them, so verify --series matched the wrong object.
TEST(MeshIo, ObjNamesKeepTrailingBlanks) {
  const auto dir = test::temp_dir("obj_blank");
  const NamedMesh a = awkward_mesh("d23sph30", 0), b = awkward_mesh("d23sph30 ", 0.25);
  write_obj({&a, &b}, dir / "two.obj");
  const auto back = read_meshes(dir / "two.obj");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "d23sph30");
  EXPECT_EQ(back[1].name, "d23sph30 ");
}

TEST(MeshIo, OffRoundTripIsBitExactAndHasNoComments) {
  const auto dir = test::temp_dir("off");
  const NamedMesh a = awkward_mesh("a", 0);
  write_off(a, dir / "a.off");
  const std::string text = io::read_file(dir / "a.off");
  EXPECT_EQ(text.find('#'), std::string::npos);
  EXPECT_EQ(text.rfind("OFF\n4 4 0\n", 0), 0u);
  const auto back = read_meshes(dir / "a.off");
  ASSERT_EQ(back.size(), 1u);
  expect_same(a.mesh, back[0].mesh, true);
}

TEST(MeshIo, PlyRoundTripIsBitExactBecauseCoordinatesAreDoubles) {
  const auto dir = test::temp_dir("ply");
  const NamedMesh a = awkward_mesh("a", 0);
  write_ply(a, dir / "a.ply");
  EXPECT_EQ(io::read_file(dir / "a.ply").rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const auto back = read_meshes(dir / "a.ply");
  ASSERT_EQ(back.size(), 1u);
  expect_same(a.mesh, back[0].mesh, true);
}

TEST(MeshIo, StlRoundTripKeepsFloatPrecision) {
  // STL stores float32: each coordinate comes back as the nearest float. Vertices are merged by
  // exact equality, so the vertex order is that of first use; compare triangle corners.
  const auto dir = test::temp_dir("stl");
  const NamedMesh a = awkward_mesh("a", 0);
  write_stl(a, dir / "a.stl");
  EXPECT_EQ(fs::file_size(dir / "a.stl"), 84u + 50u * 4u);
  const std::string head = io::read_file(dir / "a.stl").substr(0, 5);
  EXPECT_NE(head, "solid");
  const auto back = read_meshes(dir / "a.stl");
  ASSERT_EQ(back.size(), 1u);
  const auto& m = back[0].mesh;
  ASSERT_EQ(m.num_triangles(), 4u);
  EXPECT_EQ(m.num_vertices(), 4u);
  for (std::size_t t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = a.mesh.positions()[a.mesh.triangles()[t][k]];
      const Vec3 q = m.positions()[m.triangles()[t][k]];
      EXPECT_EQ(q.x, static_cast<double>(static_cast<float>(p.x)));
      EXPECT_EQ(q.y, static_cast<double>(static_cast<float>(p.y)));
      EXPECT_EQ(q.z, static_cast<double>(static_cast<float>(p.z)));
    }
}

TEST(MeshIo, ReadsTheTetraExamplesInAllFormats) {
  const auto dir = test::shared_docs() / "format-examples" / "mesh";
  UM_REQUIRE_PATH(dir);
  for (const char* f : {"tetra.off", "tetra.obj", "tetra.ply", "tetra.stl"}) {
    const auto ms = read_meshes(dir / f);
    ASSERT_EQ(ms.size(), 1u) << f;
    EXPECT_EQ(ms[0].mesh.num_vertices(), 4u) << f;
    EXPECT_EQ(ms[0].mesh.num_triangles(), 4u) << f;
    EXPECT_NEAR(ms[0].mesh.signed_volume(), 1.0 / 6.0, 1e-15) << f;
  }
}

TEST(MeshIo, ObjFeatures) {
  const auto dir = test::temp_dir("objf");
  // Faces before any 'o' go to an object named after the file; quads are fanned; v/vt/vn and
  // negative indices; an empty group is dropped; only used vertices join an object.
  const auto p = put(dir, "feat.obj",
                     "# comment\r\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 # trailing comment\n"
                     "vt 0 0\nvn 0 0 1\n"
                     "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                     "g empty\n"
                     "o second\nv 0 0 1\nv 2 0 2 2\n"
                     "f -2//1 -1//1 1//1\n"
                     "usemtl x\ns off\n");
  const auto ms = read_meshes(p);
  ASSERT_EQ(ms.size(), 2u);
  EXPECT_EQ(ms[0].name, "feat");
  EXPECT_EQ(ms[0].mesh.num_vertices(), 4u);
  ASSERT_EQ(ms[0].mesh.num_triangles(), 2u);
  EXPECT_EQ(ms[0].mesh.triangles()[0], (SurfaceMesh::Triangle{0, 1, 2}));
  EXPECT_EQ(ms[0].mesh.triangles()[1], (SurfaceMesh::Triangle{0, 2, 3}));
  EXPECT_EQ(ms[1].name, "second");
  ASSERT_EQ(ms[1].mesh.num_vertices(), 3u);  // global vertices 0, 4, 5 in file order
  EXPECT_EQ(ms[1].mesh.positions()[0], (Vec3{0, 0, 0}));
  EXPECT_EQ(ms[1].mesh.positions()[2], (Vec3{1, 0, 1}));  // w = 2 divides
  EXPECT_EQ(ms[1].mesh.triangles()[0], (SurfaceMesh::Triangle{1, 2, 0}));
}

TEST(MeshIo, OffVariantsAndComments) {
  const auto dir = test::temp_dir("offv");
  const auto a = put(dir, "c.off",
                     "# leading comment\nOFF\n# counts next\n4 4 6\n0 0 0\n1 0 0 # x\n0 1 0\n0 0 1\n"
                     "3 0 2 1\n3 0 1 3 255 0 0\n3 0 3 2\n3 1 2 3\n");
  const auto b = put(dir, "n.off",
                     "NOFF 4 4 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n0 0 1 0 0 1\n"
                     "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const auto c = put(dir, "q.off",
                     "COFF\n4 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n1 1 0 1 1 1 1\n0 1 0 1 1 1 1\n"
                     "4 0 1 2 3\n");
  for (const auto& p : {a, b}) {
    const auto ms = read_meshes(p);
    ASSERT_EQ(ms.size(), 1u);
    EXPECT_EQ(ms[0].mesh.num_triangles(), 4u);
    EXPECT_NEAR(ms[0].mesh.signed_volume(), 1.0 / 6.0, 1e-15);
  }
  EXPECT_EQ(read_meshes(c)[0].mesh.num_triangles(), 2u);
}

TEST(MeshIo, PlyAsciiAndBinaryBothEndians) {
  const auto dir = test::temp_dir("plyv");
  const std::string header_common =
      "comment test\nelement vertex 4\nproperty float x\nproperty uchar red\nproperty float y\n"
      "property double z\nelement face 4\nproperty list uchar uint vertex_index\n"
      "element extra 1\nproperty list int short junk\nend_header\n";
  const double V[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int F[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string ascii = "ply\nformat ascii 1.0\n" + header_common;
  for (auto& v : V) ascii += std::to_string(v[0]) + " 7 " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (auto& f : F) ascii += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
  ascii += "2 5 6\n";
  std::vector<fs::path> files{put(dir, "a.ply", ascii)};
  for (bool big : {false, true}) {
    std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\n" + header_common;
    for (auto& v : V) {
      le(s, static_cast<float>(v[0]), big);
      s += '\x07';
      le(s, static_cast<float>(v[1]), big);
      le(s, v[2], big);
    }
    for (auto& f : F) {
      s += '\x03';
      for (int i : f) le(s, static_cast<std::uint32_t>(i), big);
    }
    le(s, std::int32_t{2}, big);
    le(s, std::int16_t{5}, big);
    le(s, std::int16_t{6}, big);
    files.push_back(put(dir, big ? "be.ply" : "le.ply", s));
  }
  for (const auto& p : files) {
    const auto ms = read_meshes(p);
    ASSERT_EQ(ms.size(), 1u) << p;
    EXPECT_EQ(ms[0].mesh.num_triangles(), 4u) << p;
    EXPECT_EQ(ms[0].mesh.positions()[3], (Vec3{0, 0, 1})) << p;
    EXPECT_NEAR(ms[0].mesh.signed_volume(), 1.0 / 6.0, 1e-15) << p;
  }
  // Truncated binary: the message gives the byte offset.
  std::string cut = io::read_file(files[1]);
  cut.resize(cut.size() - 9);
  expect_invalid(put(dir, "cut.ply", cut), [](const std::string& m, int) {
    EXPECT_NE(m.find("byte"), std::string::npos) << m;
  });
}

TEST(MeshIo, StlBinaryWithSolidHeaderAndAsciiMerging) {
  const auto dir = test::temp_dir("stlv");
  // Binary whose 80-byte header starts with "solid" (as trimesh's unit_cube.STL does).
  std::string s = "solid but actually binary";
  s.resize(80, ' ');
  const float V[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0f, 0, 1}};
  const int F[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  le(s, std::uint32_t{4});
  for (auto& f : F) {
    for (int k = 0; k < 3; ++k) le(s, 0.0f);
    for (int i : f)
      for (float c : V[i]) le(s, c);
    le(s, std::uint16_t{0});
  }
  const auto b = read_meshes(put(dir, "b.stl", s));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].mesh.num_vertices(), 4u);  // -0 merged with +0 where equal
  EXPECT_NEAR(b[0].mesh.signed_volume(), 1.0 / 6.0, 1e-15);
  // ASCII with two solids.
  const std::string tri =
      "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";
  const auto a = read_meshes(put(dir, "a.stl", "solid one\n" + tri + tri + "endsolid one\nsolid two\n" + tri + "endsolid\n"));
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].name, "one");
  EXPECT_EQ(a[0].mesh.num_vertices(), 3u);
  EXPECT_EQ(a[0].mesh.num_triangles(), 2u);
}

TEST(MeshIo, RepeatedVertexInAFaceIsKeptAsADegenerateTriangle) {
  const auto dir = test::temp_dir("rep");
  const auto ms = read_meshes(put(dir, "r.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 2\n"));
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_EQ(ms[0].mesh.num_triangles(), 2u);
  EXPECT_EQ(ms[0].mesh.num_vertices(), 4u);
  EXPECT_EQ(ms[0].mesh.positions()[3], ms[0].mesh.positions()[1]);
}

TEST(MeshIo, KinneyMeshReadsIdsAndRejectsLogText) {
  const auto dir = test::temp_dir("kin");
  const auto ms = read_meshes(put(dir, "k.mesh",
                                  "Vertex 1 0 0 0\nVertex 5 1 0 0\nVertex 7 0 1 0\nVertex 9 0 0 1\n"
                                  "Face 1 1 7 5\nFace 2 1 5 9\nFace 3 1 9 7\nFace 4 5 7 9\n"));
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_NEAR(ms[0].mesh.signed_volume(), 1.0 / 6.0, 1e-15);
  const auto healed = test::shared_data() / "meshes" / "neuropil_kinney" / "meshheal" / "a003_healed.mesh";
  if (fs::exists(healed)) expect_invalid(healed);
}

TEST(MeshIo, MalformedFilesOfEachFormatNameTheFileAndLine) {
  const auto dir = test::temp_dir("bad");
  struct Case {
    const char* name;
    std::string text;
    int line;  // expected line, -1 = do not check
  };
  std::string stl_bin(84, '\0');
  stl_bin[80] = 2;  // claims 2 triangles, has none: size mismatch, no "solid" -> not STL
  const std::vector<Case> cases = {
      {"v.obj", "v 0 0 0\nv 1 zero 0\n", 2},
      {"f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", 4},
      {"range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4},
      {"neg.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n", 3},
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4},
      {"head.off", "OFFX\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 1},
      {"short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", 4},
      {"range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", 6},
      {"nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", 4},
      {"huge.off", "OFF\n999999999999 1 0\n", 2},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", -1},
      {"range.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n",
       13},
      {"nox.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\nend_header\n0 0\n", 3},
      {"huge.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n",
       3},
      {"kw.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertx 1 0 0\n", 5},
      {"three.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n", 6},
      {"bin.stl", stl_bin, 1},
      {"bad.mesh", "Vertex 1 0 0 0\nVertex 2 1 0 0\nVertex 3 0 1 0\nFace 1 1 2 4\n", 4},
      {"unknown.xyz", "1 2 3\n", 0},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    expect_invalid(put(dir, c.name, c.text), [&](const std::string& m, int line) {
      if (c.line >= 0) {
        EXPECT_EQ(line, c.line) << m;
      }
    });
  }
  EXPECT_THROW(read_meshes(dir / "missing.obj"), IoError);
}

TEST(MeshIo, WritersReportFailures) {
  const NamedMesh a = awkward_mesh("a", 0);
  const fs::path bad = "/nonexistent-dir-ultramesh/x";
  EXPECT_THROW(write_obj({&a}, bad.string() + ".obj"), IoError);
  EXPECT_THROW(write_off(a, bad.string() + ".off"), IoError);
  EXPECT_THROW(write_ply(a, bad.string() + ".ply"), IoError);
  EXPECT_THROW(write_stl(a, bad.string() + ".stl"), IoError);
}
