#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/progress.h"
#include "io/label_polygons.h"
#include "io/readers.h"

namespace fs = std::filesystem;
using um::io::LabelRing;

namespace {

// ---------------------------------------------------------------------------------------------
// Tracing helpers

std::vector<LabelRing> trace(const std::vector<std::uint64_t>& s, int nx, int ny, bool ignore_zero = true) {
  std::vector<LabelRing> out;
  um::io::trace_label_boundaries(s.data(), nx, ny, ignore_zero, out);
  return out;
}

/// Winding number of the closed ring around point p (not on the ring).
int winding(const std::vector<um::Vec2>& r, um::Vec2 p) {
  int w = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const um::Vec2 a = r[i], b = r[(i + 1) % r.size()];
    const double cr = (b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y);
    if (a.y <= p.y) {
      if (b.y > p.y && cr > 0) ++w;
    } else if (b.y <= p.y && cr < 0) {
      --w;
    }
  }
  return w;
}

/// Checks every invariant of the traced rings of a slice; returns the number of rings.
std::size_t check_invariants(const std::vector<std::uint64_t>& s, int nx, int ny, bool ignore_zero = true) {
  const auto rings = trace(s, nx, ny, ignore_zero);
  std::map<std::uint64_t, long long> pixels;
  for (auto v : s)
    if (!(ignore_zero && v == 0)) ++pixels[v];
  std::map<std::uint64_t, double> area;
  for (const LabelRing& r : rings) {
    EXPECT_GE(r.ring.size(), 4u);
    const double a = um::signed_area(r.ring);
    EXPECT_NE(a, 0.0);
    EXPECT_EQ(r.hole, a < 0) << "label " << r.label;
    area[r.label] += a;
    std::set<std::pair<double, double>> seen;
    for (std::size_t i = 0; i < r.ring.size(); ++i) {
      const um::Vec2 p = r.ring[i], q = r.ring[(i + 1) % r.ring.size()],
                     o = r.ring[(i + r.ring.size() - 1) % r.ring.size()];
      EXPECT_EQ(p.x, std::floor(p.x));
      EXPECT_EQ(p.y, std::floor(p.y));
      EXPECT_TRUE(p.x >= 0 && p.x <= nx && p.y >= 0 && p.y <= ny);
      EXPECT_TRUE(p.x == q.x || p.y == q.y) << "edge not axis-aligned";
      EXPECT_NE(p, q);
      // corners only: the edges before and after a vertex are not collinear
      const bool in_h = o.y == p.y, out_h = p.y == q.y;
      EXPECT_NE(in_h, out_h) << "collinear vertex kept";
      EXPECT_TRUE(seen.insert({p.x, p.y}).second) << "ring of label " << r.label << " repeats a vertex";
    }
  }
  EXPECT_EQ(area.size(), pixels.size());
  for (const auto& [label, n] : pixels) EXPECT_DOUBLE_EQ(area[label], static_cast<double>(n)) << "label " << label;
  // Exactness: the winding number of a label's rings at a pixel centre is 1 inside, 0 outside.
  if (static_cast<long long>(nx) * ny <= 400) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& [label, n] : pixels) {
          int w = 0;
          for (const LabelRing& r : rings)
            if (r.label == label) w += winding(r.ring, {i + 0.5, j + 0.5});
          EXPECT_EQ(w, s[static_cast<std::size_t>(j) * nx + i] == label ? 1 : 0)
              << "pixel " << i << "," << j << " label " << label;
        }
  }
  return rings.size();
}

std::size_t count_label(const std::vector<LabelRing>& rings, std::uint64_t label, bool hole) {
  return static_cast<std::size_t>(std::count_if(rings.begin(), rings.end(), [&](const LabelRing& r) {
    return r.label == label && r.hole == hole;
  }));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Tracing

TEST(LabelTrace, SinglePixel) {
  const std::vector<std::uint64_t> s = {7};
  const auto rings = trace(s, 1, 1);
  ASSERT_EQ(rings.size(), 1u);
  EXPECT_EQ(rings[0].label, 7u);
  EXPECT_FALSE(rings[0].hole);
  ASSERT_EQ(rings[0].ring.size(), 4u);
  EXPECT_DOUBLE_EQ(um::signed_area(rings[0].ring), 1.0);
  check_invariants(s, 1, 1);
  // A lone pixel inside background
  const std::vector<std::uint64_t> t = {0, 0, 0, 0, 3, 0, 0, 0, 0};
  const auto r2 = trace(t, 3, 3);
  ASSERT_EQ(r2.size(), 1u);
  std::set<std::pair<double, double>> v;
  for (auto p : r2[0].ring) v.insert({p.x, p.y});
  EXPECT_EQ(v, (std::set<std::pair<double, double>>{{1, 1}, {2, 1}, {2, 2}, {1, 2}}));
}

TEST(LabelTrace, LShape) {
  // rows (y) 0..2, x fastest
  const std::vector<std::uint64_t> s = {1, 0, 0,
                                        1, 0, 0,
                                        1, 1, 1};
  const auto rings = trace(s, 3, 3);
  ASSERT_EQ(rings.size(), 1u);
  EXPECT_EQ(rings[0].ring.size(), 6u);  // an L has 6 corners
  EXPECT_DOUBLE_EQ(um::signed_area(rings[0].ring), 5.0);
  check_invariants(s, 3, 3);
}

TEST(LabelTrace, RingWithHole) {
  const std::vector<std::uint64_t> s = {2, 2, 2, 2,
                                        2, 0, 0, 2,
                                        2, 0, 0, 2,
                                        2, 2, 2, 2};
  const auto rings = trace(s, 4, 4);
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_EQ(count_label(rings, 2, false), 1u);
  EXPECT_EQ(count_label(rings, 2, true), 1u);
  for (const auto& r : rings) {
    EXPECT_EQ(r.ring.size(), 4u);
    EXPECT_DOUBLE_EQ(um::signed_area(r.ring), r.hole ? -4.0 : 16.0);
  }
  check_invariants(s, 4, 4);
  // With label 0 traced too, the hole's pixels become a CCW region of label 0.
  const auto all = trace(s, 4, 4, false);
  EXPECT_EQ(all.size(), 3u);
  EXPECT_EQ(count_label(all, 0, false), 1u);
  check_invariants(s, 4, 4, false);
}

TEST(LabelTrace, TwoLabelsSharingAnEdge) {
  const std::vector<std::uint64_t> s = {1, 1, 2,
                                        1, 1, 2};
  const auto rings = trace(s, 3, 2);
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_EQ(count_label(rings, 1, false), 1u);
  EXPECT_EQ(count_label(rings, 2, false), 1u);
  check_invariants(s, 3, 2);
  // The shared edge x = 2 appears in both rings, in opposite directions.
  for (const auto& r : rings) {
    bool has = false;
    for (auto p : r.ring) has |= p.x == 2;
    EXPECT_TRUE(has);
  }
}

TEST(LabelTrace, DiagonalOnlyContactDoesNotConnect) {
  const std::vector<std::uint64_t> s = {1, 2,
                                        2, 1};
  const auto rings = trace(s, 2, 2);
  ASSERT_EQ(rings.size(), 4u);  // four unit squares
  for (const auto& r : rings) {
    EXPECT_FALSE(r.hole);
    EXPECT_EQ(r.ring.size(), 4u);
    EXPECT_DOUBLE_EQ(um::signed_area(r.ring), 1.0);
  }
  EXPECT_EQ(check_invariants(s, 2, 2), 4u);
  // A larger checkerboard: every pixel its own square.
  std::vector<std::uint64_t> c(6 * 5);
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 6; ++i) c[j * 6 + i] = 1 + ((i + j) & 1);
  EXPECT_EQ(check_invariants(c, 6, 5), 30u);
}

TEST(LabelTrace, SaddleOnOneRingIsSplitIntoSimpleRings) {
  // Label 1 surrounds pixel (1,2) on four sides; (1,2) touches the outside only diagonally
  // through corner (2,2), where the label's pixels (1,1) and (2,2) meet diagonally. The walk
  // passes that corner twice, so it is split there into an outer ring and a one-pixel hole.
  const std::vector<std::uint64_t> s = {0, 0, 0, 0,
                                        1, 1, 0, 0,
                                        1, 0, 1, 0,
                                        1, 1, 1, 0};
  const auto rings = trace(s, 4, 4);
  check_invariants(s, 4, 4);
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_EQ(count_label(rings, 1, false), 1u);
  EXPECT_EQ(count_label(rings, 1, true), 1u);
  for (const auto& r : rings) EXPECT_DOUBLE_EQ(um::signed_area(r.ring), r.hole ? -1.0 : 8.0);
}

TEST(LabelTrace, LabelTouchingTheBorder) {
  const std::vector<std::uint64_t> s = {5, 5, 5,
                                        0, 0, 5,
                                        0, 0, 5};
  const auto rings = trace(s, 3, 3);
  ASSERT_EQ(rings.size(), 1u);
  EXPECT_DOUBLE_EQ(um::signed_area(rings[0].ring), 5.0);
  for (auto p : rings[0].ring) EXPECT_TRUE(p.x >= 0 && p.x <= 3 && p.y >= 0 && p.y <= 3);
  check_invariants(s, 3, 3);
  // A label filling the whole slice
  const std::vector<std::uint64_t> f(12, 9);
  const auto rf = trace(f, 4, 3);
  ASSERT_EQ(rf.size(), 1u);
  EXPECT_EQ(rf[0].ring.size(), 4u);
  EXPECT_DOUBLE_EQ(um::signed_area(rf[0].ring), 12.0);
}

TEST(LabelTrace, LabelWithTwoComponents) {
  const std::vector<std::uint64_t> s = {4, 4, 0, 0, 4,
                                        4, 4, 0, 3, 4};
  const auto rings = trace(s, 5, 2);
  EXPECT_EQ(count_label(rings, 4, false), 2u);
  EXPECT_EQ(count_label(rings, 3, false), 1u);
  check_invariants(s, 5, 2);
}

TEST(LabelTrace, NestedLabelsAndHoles) {
  // label 1 ring, holding label 2 which holds label 1 again
  std::vector<std::uint64_t> s(7 * 7, 1);
  for (int j = 1; j < 6; ++j)
    for (int i = 1; i < 6; ++i) s[j * 7 + i] = 2;
  s[3 * 7 + 3] = 1;
  const auto rings = trace(s, 7, 7);
  EXPECT_EQ(count_label(rings, 1, false), 2u);
  EXPECT_EQ(count_label(rings, 1, true), 1u);
  EXPECT_EQ(count_label(rings, 2, false), 1u);
  EXPECT_EQ(count_label(rings, 2, true), 1u);
  check_invariants(s, 7, 7);
}

TEST(LabelTrace, RandomSlicesKeepAllInvariants) {
  std::mt19937 rng(12345);
  for (int iter = 0; iter < 150; ++iter) {
    const int nx = 1 + static_cast<int>(rng() % 17), ny = 1 + static_cast<int>(rng() % 13);
    const int nlabels = 1 + static_cast<int>(rng() % 4);
    std::vector<std::uint64_t> s(static_cast<std::size_t>(nx) * ny);
    for (auto& v : s) v = rng() % (nlabels + 1);
    check_invariants(s, nx, ny, iter % 2 == 0);
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "failed at iteration " << iter;
      return;
    }
  }
}

TEST(LabelTrace, LargeSliceIsLinear) {
  // 512 x 512 with many blobby labels: checks the area identity (no timing assertion).
  const int n = 512;
  std::vector<std::uint64_t> s(static_cast<std::size_t>(n) * n);
  std::mt19937 rng(7);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(j) * n + i] = 1 + (i / 9) * 64 + (j / 7) % 64 + (rng() % 7 == 0);
  std::vector<LabelRing> rings;
  um::io::trace_label_boundaries(s.data(), n, n, true, rings);
  std::map<std::uint64_t, double> area;
  for (const auto& r : rings) area[r.label] += um::signed_area(r.ring);
  std::map<std::uint64_t, double> count;
  for (auto v : s) count[v] += 1;
  EXPECT_EQ(area, count);
}

// ---------------------------------------------------------------------------------------------
// NRRD

namespace {

struct Volume {
  int nx = 7, ny = 5, nz = 3;
  std::vector<std::uint64_t> v;  // x fastest
  std::uint64_t at(int i, int j, int k) const { return v[(static_cast<std::size_t>(k) * ny + j) * nx + i]; }
};

Volume make_volume(int nx = 7, int ny = 5, int nz = 3, std::uint64_t max_label = 6, unsigned seed = 3) {
  Volume vol;
  vol.nx = nx; vol.ny = ny; vol.nz = nz;
  std::mt19937 rng(seed);
  vol.v.resize(static_cast<std::size_t>(nx) * ny * nz);
  for (auto& x : vol.v) x = rng() % (max_label + 1);
  return vol;
}

std::string encode(const Volume& vol, int bytes, bool big) {
  std::string out;
  for (auto x : vol.v)
    for (int b = 0; b < bytes; ++b) {
      const int shift = big ? 8 * (bytes - 1 - b) : 8 * b;
      out.push_back(static_cast<char>((x >> shift) & 0xff));
    }
  return out;
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream o(p, std::ios::binary);
  o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool have_gzip() { return std::system("gzip --version > /dev/null 2>&1") == 0; }

std::string gzip_bytes(const fs::path& dir, const std::string& data) {
  write_file(dir / "payload.bin", data);
  const std::string cmd = "gzip -c '" + (dir / "payload.bin").string() + "' > '" + (dir / "payload.gz").string() + "'";
  if (std::system(cmd.c_str()) != 0) return {};
  return slurp(dir / "payload.gz");
}

std::string header(const Volume& vol, const std::string& type, const std::string& extra) {
  return "NRRD0004\n# test volume\ntype: " + type + "\ndimension: 3\nsizes: " + std::to_string(vol.nx) +
         " " + std::to_string(vol.ny) + " " + std::to_string(vol.nz) + "\n" + extra;
}

/// Per section, per label: sum of signed contour areas must equal pixel count * sx * sy.
void check_series(const um::Series& s, const Volume& vol, double sx, double sy, double sz) {
  ASSERT_EQ(s.sections.size(), static_cast<std::size_t>(vol.nz));
  EXPECT_EQ(s.format, "label-volume");
  EXPECT_EQ(s.units, "microns");
  EXPECT_FALSE(s.z_rule.empty());
  for (int k = 0; k < vol.nz; ++k) {
    const um::Section& sec = s.sections[k];
    EXPECT_EQ(sec.index, k);
    EXPECT_NEAR(sec.z, (k + 0.5) * sz, 1e-12);
    EXPECT_NEAR(sec.thickness, sz, 1e-12);
    std::map<std::string, double> expect, got;
    for (int j = 0; j < vol.ny; ++j)
      for (int i = 0; i < vol.nx; ++i)
        if (vol.at(i, j, k) != 0) expect["label_" + std::to_string(vol.at(i, j, k))] += sx * sy;
    for (const auto& c : sec.contours) {
      EXPECT_TRUE(c.closed);
      EXPECT_EQ(c.mode, 9);
      got[c.name] += c.signed_area();
    }
    ASSERT_EQ(got.size(), expect.size()) << "slice " << k;
    for (const auto& [name, a] : expect) EXPECT_NEAR(got[name], a, 1e-9 * std::max(1.0, a)) << name << " slice " << k;
  }
}

um::Series read(const fs::path& p, um::LabelVolumeOptions opt = {}) {
  um::Progress progress;
  return um::read_label_volume(p, opt, progress);
}

}  // namespace

TEST(LabelVolumeNrrd, AttachedRawInNanometres) {
  const auto dir = um::test::temp_dir("attached");
  const Volume vol = make_volume();
  write_file(dir / "v.nrrd", header(vol, "uint16", "spacings: 32 32 40\nspace units: \"nm\" \"nm\" \"nm\"\nendian: little\nencoding: raw\n\n") +
                                 encode(vol, 2, false));
  const um::Series s = read(dir / "v.nrrd");
  EXPECT_EQ(s.name, "v");
  check_series(s, vol, 0.032, 0.032, 0.040);
  EXPECT_EQ(s.sections[0].source_file, (dir / "v.nrrd").string());
  // colours are deterministic per label
  std::map<std::string, um::Color> colours;
  for (const auto& sec : s.sections)
    for (const auto& c : sec.contours) {
      auto [it, fresh] = colours.emplace(c.name, c.border);
      EXPECT_TRUE(it->second == c.border);
    }
}

TEST(LabelVolumeNrrd, DetachedRawSpaceDirectionsAndAliases) {
  const auto dir = um::test::temp_dir("detached");
  fs::create_directories(dir / "data");
  const Volume vol = make_volume(9, 4, 4, 300, 5);
  write_file(dir / "data" / "v.raw", encode(vol, 4, true));
  write_file(dir / "v.nhdr", header(vol, "unsigned int",
                                    "space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.25,0) (0,0,2)\n"
                                    "space units: \"mm\" \"mm\" \"mm\"\nkinds: domain domain domain\n"
                                    "endian: big\nencoding: raw\ndata file: data/v.raw\n"));
  const um::Series s = read(dir / "v.nhdr");
  check_series(s, vol, 500.0, 250.0, 2000.0);
}

TEST(LabelVolumeNrrd, ByteSkipMinusOneLineSkipAndUint8) {
  const auto dir = um::test::temp_dir("skip");
  const Volume vol = make_volume(6, 6, 2, 200, 9);
  write_file(dir / "v.raw", "junk line one\nsecond\n" + std::string(13, 'x') + encode(vol, 1, false));
  write_file(dir / "a.nhdr", header(vol, "uchar", "spacings: 1 2 3\nencoding: raw\nbyte skip: -1\ndata file: v.raw\n"));
  check_series(read(dir / "a.nhdr"), vol, 1, 2, 3);
  write_file(dir / "b.nhdr", header(vol, "uint8", "spacings: 1 2 3\nencoding: raw\nline skip: 2\nbyte skip: 13\ndata file: v.raw\n"));
  check_series(read(dir / "b.nhdr"), vol, 1, 2, 3);
}

TEST(LabelVolumeNrrd, SignedTypesAndDefaultVoxelSize) {
  const auto dir = um::test::temp_dir("signed");
  const Volume vol = make_volume(5, 5, 3, 40, 11);
  write_file(dir / "v.nrrd", header(vol, "short", "endian: little\nencoding: raw\n\n") + encode(vol, 2, false));
  um::LabelVolumeOptions opt;
  opt.default_voxel_size = {0.1, 0.2, 0.3};
  check_series(read(dir / "v.nrrd", opt), vol, 0.1, 0.2, 0.3);
}

TEST(LabelVolumeNrrd, GzipAttachedAndDetached) {
  if (!have_gzip()) GTEST_SKIP() << "gzip not available";
  const auto dir = um::test::temp_dir("gzip");
  const Volume vol = make_volume(33, 21, 5, 9, 21);
  const std::string gz = gzip_bytes(dir, encode(vol, 2, false));
  ASSERT_FALSE(gz.empty());
  write_file(dir / "a.nrrd", header(vol, "ushort", "spacings: 32 32 40\nspace units: \"nm\" \"nm\" \"nm\"\nendian: little\nencoding: gzip\n\n") + gz);
  check_series(read(dir / "a.nrrd"), vol, 0.032, 0.032, 0.04);
  write_file(dir / "v.raw.gz", gz);
  write_file(dir / "b.nhdr", header(vol, "uint16", "spacings: 32 32 40\nspace units: \"nm\" \"nm\" \"nm\"\nendian: little\nencoding: gz\ndata file: v.raw.gz\n"));
  check_series(read(dir / "b.nhdr"), vol, 0.032, 0.032, 0.04);
  // truncated gzip payload
  write_file(dir / "c.nrrd", header(vol, "uint16", "endian: little\nencoding: gzip\n\n") + gz.substr(0, gz.size() / 2));
  EXPECT_THROW(read(dir / "c.nrrd"), um::InvalidInput);
}

TEST(LabelVolumeNrrd, UnknownUnitIsKeptWithAWarning) {
  const auto dir = um::test::temp_dir("unit");
  const Volume vol = make_volume(4, 4, 2, 3, 1);
  write_file(dir / "v.nrrd", header(vol, "uint8", "spacings: 2 2 5\nspace units: \"furlong\" \"furlong\" \"furlong\"\nencoding: raw\n\n") + encode(vol, 1, false));
  const um::Series s = read(dir / "v.nrrd");
  EXPECT_EQ(s.units, "furlong");
  EXPECT_FALSE(s.warnings.empty());
  ASSERT_EQ(s.sections.size(), 2u);
  EXPECT_DOUBLE_EQ(s.sections[1].z, 7.5);
}

TEST(LabelVolumeNrrd, EmptySlicesGiveEmptySections) {
  const auto dir = um::test::temp_dir("empty");
  Volume vol = make_volume(4, 3, 3, 3, 1);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) vol.v[(1 * 3 + j) * 4 + i] = 0;
  write_file(dir / "v.nrrd", header(vol, "uint8", "encoding: raw\n\n") + encode(vol, 1, false));
  const um::Series s = read(dir / "v.nrrd");
  ASSERT_EQ(s.sections.size(), 3u);
  EXPECT_TRUE(s.sections[1].contours.empty());
  EXPECT_EQ(s.sections[1].index, 1);
}

TEST(LabelVolumeNrrd, CancelStopsReading) {
  const auto dir = um::test::temp_dir("cancel");
  const Volume vol = make_volume(4, 3, 3, 3, 1);
  write_file(dir / "v.nrrd", header(vol, "uint8", "encoding: raw\n\n") + encode(vol, 1, false));
  um::Progress progress;
  progress.cancel();
  EXPECT_THROW(um::read_label_volume(dir / "v.nrrd", {}, progress), um::Cancelled);
}

// ---------------------------------------------------------------------------------------------
// Malformed input

namespace {
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const um::InvalidInput& e) {
    return std::string("InvalidInput:") + std::to_string(e.line()) + ":" + e.what();
  } catch (const um::Error& e) {
    return std::string("Error:") + e.what();
  }
  return "no error";
}
}  // namespace

TEST(LabelVolumeMalformed, NrrdHeaderErrors) {
  const auto dir = um::test::temp_dir("bad");
  const Volume vol = make_volume(4, 4, 2, 3, 1);
  const std::string data = encode(vol, 1, false);

  write_file(dir / "float.nrrd", header(vol, "float", "encoding: raw\n\n") + data);
  std::string e = error_of([&] { read(dir / "float.nrrd"); });
  EXPECT_EQ(e.rfind("InvalidInput:3:", 0), 0u) << e;  // line of the type field
  EXPECT_NE(e.find("float.nrrd"), std::string::npos) << e;

  write_file(dir / "quat.nrrd", header(vol, "quaternion", "encoding: raw\n\n") + data);
  e = error_of([&] { read(dir / "quat.nrrd"); });
  EXPECT_EQ(e.rfind("InvalidInput:3:", 0), 0u) << e;

  write_file(dir / "nosizes.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n\n" + data);
  e = error_of([&] { read(dir / "nosizes.nrrd"); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("sizes"), std::string::npos) << e;

  write_file(dir / "dim2.nrrd", "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n" + data);
  EXPECT_EQ(error_of([&] { read(dir / "dim2.nrrd"); }).rfind("InvalidInput:3:", 0), 0u);

  write_file(dir / "ascii.nrrd", header(vol, "uint8", "encoding: ascii\n\n") + "1 2 3");
  EXPECT_EQ(error_of([&] { read(dir / "ascii.nrrd"); }).rfind("InvalidInput:6:", 0), 0u);

  write_file(dir / "list.nhdr", header(vol, "uint8", "encoding: raw\ndata file: LIST\na.raw\nb.raw\n"));
  EXPECT_EQ(error_of([&] { read(dir / "list.nhdr"); }).rfind("InvalidInput:7:", 0), 0u);

  write_file(dir / "nodata.nhdr", header(vol, "uint8", "encoding: raw\ndata file: missing.raw\n"));
  e = error_of([&] { read(dir / "nodata.nhdr"); });
  EXPECT_NE(e.find("missing.raw"), std::string::npos) << e;

  write_file(dir / "notnrrd.nrrd", "hello\n");
  EXPECT_EQ(error_of([&] { read(dir / "notnrrd.nrrd"); }).rfind("InvalidInput:1:", 0), 0u);
}

TEST(LabelVolumeMalformed, TruncatedRawData) {
  const auto dir = um::test::temp_dir("trunc");
  const Volume vol = make_volume(8, 8, 4, 3, 1);
  const std::string data = encode(vol, 2, false);
  write_file(dir / "short_data.raw", data.substr(0, data.size() - 5));
  write_file(dir / "t.nhdr", header(vol, "uint16", "endian: little\nencoding: raw\ndata file: short_data.raw\n"));
  std::string e = error_of([&] { read(dir / "t.nhdr"); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("short_data.raw"), std::string::npos) << e;
  write_file(dir / "t.nrrd", header(vol, "uint16", "endian: little\nencoding: raw\n\n") + data.substr(0, 17));
  e = error_of([&] { read(dir / "t.nrrd"); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("t.nrrd"), std::string::npos) << e;
}

TEST(LabelVolumeMalformed, NotHdf5AndMissingFiles) {
  const auto dir = um::test::temp_dir("nothdf5");
  write_file(dir / "fake.h5", "this is not an HDF5 file\n");
  std::string e = error_of([&] { read(dir / "fake.h5"); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("fake.h5"), std::string::npos) << e;

  write_file(dir / "fake.tif", "not a tiff either");
  e = error_of([&] { read(dir / "fake.tif"); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("fake.tif"), std::string::npos) << e;

  e = error_of([&] { read(dir / "nowhere.nrrd"); });
  EXPECT_NE(e, "no error");
  EXPECT_NE(e.find("nowhere.nrrd"), std::string::npos) << e;
  e = error_of([&] { read(dir / "nowhere.h5"); });
  EXPECT_NE(e.find("nowhere.h5"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------------
// Multi-page TIFF (written by hand: baseline, uncompressed, one strip per page)

namespace {

void put16(std::string& s, std::size_t at, std::uint16_t v) { s[at] = char(v & 0xff); s[at + 1] = char(v >> 8); }
void put32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) s[at + b] = char((v >> (8 * b)) & 0xff);
}

/// Little-endian multi-page 16-bit TIFF of `vol` with a description and X/YResolution
/// xres_num / xres_den pixels per unit; strips (one per page) or 16 x 16 tiles.
std::string make_tiff(const Volume& vol, const std::string& description, std::uint32_t xres_num,
                      std::uint32_t xres_den, bool tiled = false) {
  std::string f(8, '\0');
  f[0] = 'I'; f[1] = 'I'; put16(f, 2, 42);
  std::size_t prev_next = 4;  // where to write the offset of the next IFD
  const std::size_t slice_bytes = static_cast<std::size_t>(vol.nx) * vol.ny * 2;
  for (int k = 0; k < vol.nz; ++k) {
    // data
    const std::uint32_t data_at = static_cast<std::uint32_t>(f.size());
    const int T = 16;  // tile size
    const int tx = (vol.nx + T - 1) / T, ty = (vol.ny + T - 1) / T;
    std::vector<std::uint32_t> tile_offsets;
    if (!tiled) {
      for (int j = 0; j < vol.ny; ++j)
        for (int i = 0; i < vol.nx; ++i) {
          const auto v = static_cast<std::uint16_t>(vol.at(i, j, k));
          f.push_back(char(v & 0xff)); f.push_back(char(v >> 8));
        }
    } else {
      for (int b = 0; b < ty; ++b)
        for (int a = 0; a < tx; ++a) {
          tile_offsets.push_back(static_cast<std::uint32_t>(f.size()));
          for (int j = b * T; j < (b + 1) * T; ++j)
            for (int i = a * T; i < (a + 1) * T; ++i) {
              const auto v = (i < vol.nx && j < vol.ny) ? static_cast<std::uint16_t>(vol.at(i, j, k)) : std::uint16_t{0};
              f.push_back(char(v & 0xff)); f.push_back(char(v >> 8));
            }
        }
    }
    const std::uint32_t offsets_at = static_cast<std::uint32_t>(f.size());
    for (auto o : tile_offsets) { f.append(4, '\0'); put32(f, f.size() - 4, o); }
    const std::uint32_t counts_at = static_cast<std::uint32_t>(f.size());
    for (std::size_t t = 0; t < tile_offsets.size(); ++t) { f.append(4, '\0'); put32(f, f.size() - 4, T * T * 2); }
    const std::uint32_t desc_at = static_cast<std::uint32_t>(f.size());
    f += description; f.push_back('\0');
    if (f.size() % 2) f.push_back('\0');
    const std::uint32_t rat_at = static_cast<std::uint32_t>(f.size());
    f.append(8, '\0'); put32(f, rat_at, xres_num); put32(f, rat_at + 4, xres_den);
    // IFD
    const std::uint32_t ifd = static_cast<std::uint32_t>(f.size());
    put32(f, prev_next, ifd);
    struct E { std::uint16_t tag, type; std::uint32_t count, value; };
    std::vector<E> entries = {
        {256, 4, 1, static_cast<std::uint32_t>(vol.nx)}, {257, 4, 1, static_cast<std::uint32_t>(vol.ny)},
        {258, 3, 1, 16}, {259, 3, 1, 1}, {262, 3, 1, 1},
        {270, 2, static_cast<std::uint32_t>(description.size() + 1), desc_at},
        {273, 4, 1, data_at}, {277, 3, 1, 1}, {278, 4, 1, static_cast<std::uint32_t>(vol.ny)},
        {279, 4, 1, static_cast<std::uint32_t>(slice_bytes)}, {282, 5, 1, rat_at}, {283, 5, 1, rat_at},
        {296, 3, 1, 1}};
    if (tiled) {
      const auto n = static_cast<std::uint32_t>(tile_offsets.size());
      entries.erase(std::remove_if(entries.begin(), entries.end(),
                                   [](const E& e) { return e.tag == 273 || e.tag == 278 || e.tag == 279; }),
                    entries.end());
      entries.push_back({322, 3, 1, static_cast<std::uint32_t>(T)});
      entries.push_back({323, 3, 1, static_cast<std::uint32_t>(T)});
      entries.push_back({324, 4, n, n == 1 ? tile_offsets[0] : offsets_at});
      entries.push_back({325, 4, n, n == 1 ? static_cast<std::uint32_t>(T * T * 2) : counts_at});
    }
    f.append(2 + entries.size() * 12 + 4, '\0');
    put16(f, ifd, static_cast<std::uint16_t>(entries.size()));
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const std::size_t at = ifd + 2 + e * 12;
      put16(f, at, entries[e].tag); put16(f, at + 2, entries[e].type); put32(f, at + 4, entries[e].count);
      if (entries[e].type == 3) put16(f, at + 8, static_cast<std::uint16_t>(entries[e].value));
      else put32(f, at + 8, entries[e].value);
    }
    prev_next = ifd + 2 + entries.size() * 12;
  }
  return f;
}

}  // namespace

TEST(LabelVolumeTiff, MultiPageImageJCalibration) {
  const auto dir = um::test::temp_dir("tiff");
  const Volume vol = make_volume(11, 7, 4, 1000, 17);
  write_file(dir / "v.tif", make_tiff(vol, "ImageJ=1.53t\nimages=4\nslices=4\nunit=nm\nspacing=40\n", 1, 32));
  check_series(read(dir / "v.tif"), vol, 0.032, 0.032, 0.04);
  // Without an ImageJ description: default voxel size.
  write_file(dir / "w.tif", make_tiff(vol, "plain", 1, 32));
  um::LabelVolumeOptions opt;
  opt.default_voxel_size = {2, 3, 4};
  check_series(read(dir / "w.tif", opt), vol, 2, 3, 4);
  // Tiled (16 x 16 tiles, partial tiles at the right and bottom edges).
  const Volume big = make_volume(37, 20, 3, 50, 19);
  write_file(dir / "t.tif", make_tiff(big, "ImageJ=1.53t\nimages=3\nunit=micron\nspacing=0.05\n", 200, 1, true));
  check_series(read(dir / "t.tif"), big, 0.005, 0.005, 0.05);
}

TEST(LabelVolumeTiff, AnImageStackReadsAsAVolumeOfSamples) {
  // An EM image stack is a multi-page TIFF of grey levels: read as samples (issue 10), with the
  // voxel size of its ImageJ calibration and each sample at its voxel's centre.
  const auto dir = um::test::temp_dir("stack");
  const Volume vol = make_volume(11, 7, 4, 60000, 23);
  write_file(dir / "em.tif", make_tiff(vol, "ImageJ=1.53t\nimages=4\nslices=4\nunit=nm\nspacing=40\n", 1, 32));
  um::Progress p;
  std::vector<std::string> warnings;
  const um::ScalarVolume v = um::read_sample_volume(dir / "em.tif", {}, warnings, p);
  ASSERT_EQ(v.dims, (std::array<int, 3>{11, 7, 4}));
  EXPECT_EQ(v.field, "intensity");
  EXPECT_EQ(v.units, "microns");
  EXPECT_NEAR(v.spacing.x, 0.032, 1e-9);
  EXPECT_NEAR(v.spacing.z, 0.04, 1e-12);
  EXPECT_NEAR(v.origin.x, 0.016, 1e-9);
  EXPECT_NEAR(v.origin.z, 0.02, 1e-12);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 11; ++i) ASSERT_EQ(v.at(i, j, k), static_cast<float>(vol.at(i, j, k)));
  write_file(dir / "bad.tif", "not a tiff");
  EXPECT_THROW(um::read_sample_volume(dir / "bad.tif", {}, warnings, p), um::InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// Real data

TEST(LabelVolumeReal, Pinky40CutoutNrrd) {
  const fs::path dir = um::test::shared_data() / "labels" / "pinky40_cutout";
  const fs::path nhdr = dir / "connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.nhdr";
  const fs::path raw = dir / "connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.raw";
  UM_REQUIRE_PATH(nhdr);
  UM_REQUIRE_PATH(raw);
  const int nx = 256, ny = 256, nz = 64;
  // Independent count straight from the raw file (uint16 little endian, z y x).
  std::ifstream in(raw, std::ios::binary);
  std::vector<unsigned char> bytes(static_cast<std::size_t>(nx) * ny * nz * 2);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_EQ(static_cast<std::size_t>(in.gcount()), bytes.size());
  auto value = [&](std::size_t idx) { return static_cast<unsigned>(bytes[2 * idx] | (bytes[2 * idx + 1] << 8)); };
  std::set<unsigned> distinct;
  for (std::size_t i = 0; i < bytes.size() / 2; ++i)
    if (value(i)) distinct.insert(value(i));
  EXPECT_EQ(distinct.size(), 188u);  // as stated for this cutout

  const um::Series s = read(nhdr);
  ASSERT_EQ(s.sections.size(), 64u);
  EXPECT_EQ(s.units, "microns");
  EXPECT_NEAR(s.sections[0].z, 0.02, 1e-12);
  EXPECT_NEAR(s.sections[63].z, 63.5 * 0.04, 1e-12);
  std::set<std::string> names;
  for (const auto& sec : s.sections)
    for (const auto& c : sec.contours) names.insert(c.name);
  EXPECT_EQ(names.size(), distinct.size());
  for (unsigned v : {*distinct.begin(), *distinct.rbegin()}) EXPECT_TRUE(names.count("label_" + std::to_string(v)));

  for (int k : {0, 1, 31, 63}) {
    std::map<std::string, double> expect, got;
    for (std::size_t p = 0; p < static_cast<std::size_t>(nx) * ny; ++p) {
      const unsigned v = value(static_cast<std::size_t>(k) * nx * ny + p);
      if (v) expect["label_" + std::to_string(v)] += 0.032 * 0.032;
    }
    for (const auto& c : s.sections[k].contours) got[c.name] += c.signed_area();
    ASSERT_EQ(got.size(), expect.size()) << "slice " << k;
    for (const auto& [name, a] : expect) EXPECT_NEAR(got[name], a, 1e-9) << name << " slice " << k;
  }
}

TEST(LabelVolumeReal, GalaHdf5) {
  const fs::path h5 = um::test::shared_data() / "labels" / "gala_fibsem" / "train-gt.gzip.h5";
  UM_REQUIRE_PATH(h5);
  // Reference numbers computed once with h5py:
  //   a = h5py.File("train-gt.gzip.h5")["stack"][...]   # int32 (50, 100, 200), gzip, no attributes
  //   len(np.unique(a[a != 0])) == 87;  (a != 0).sum() == 932864;  (a == 1).sum() == 234
  //   s = a[10]: 39 nonzero labels; label 2 has 78 pixels, label 3 250, label 4 336
  const um::Series s = read(h5);
  ASSERT_EQ(s.sections.size(), 50u);
  EXPECT_EQ(s.units, "microns");
  std::set<std::string> names;
  double total = 0, label1 = 0;
  for (const auto& sec : s.sections)
    for (const auto& c : sec.contours) {
      names.insert(c.name);
      total += c.signed_area();
      if (c.name == "label_1") label1 += c.signed_area();
    }
  EXPECT_EQ(names.size(), 87u);
  EXPECT_NEAR(total, 932864.0, 1e-6);  // default voxel size 1 x 1 x 1
  EXPECT_NEAR(label1, 234.0, 1e-9);
  std::map<std::string, double> a10;
  for (const auto& c : s.sections[10].contours) a10[c.name] += c.signed_area();
  EXPECT_EQ(a10.size(), 39u);
  EXPECT_NEAR(a10["label_2"], 78.0, 1e-9);
  EXPECT_NEAR(a10["label_3"], 250.0, 1e-9);
  EXPECT_NEAR(a10["label_4"], 336.0, 1e-9);

  um::LabelVolumeOptions opt;
  opt.hdf5_dataset = "/stack";
  opt.default_voxel_size = {0.01, 0.01, 0.05};
  const um::Series t = read(h5, opt);
  ASSERT_EQ(t.sections.size(), 50u);
  EXPECT_NEAR(t.sections[2].z, 2.5 * 0.05, 1e-12);
  opt.hdf5_dataset = "/nope";
  const std::string e = error_of([&] { read(h5, opt); });
  EXPECT_EQ(e.rfind("InvalidInput:", 0), 0u) << e;
  EXPECT_NE(e.find("nope"), std::string::npos) << e;
}

// Streamed slice by slice (reconstruct in blocks), a volume gives the sections read whole gives.
TEST(LabelVolumeNrrd, StreamedSlicesAreTheSectionsReadWhole) {
  const auto dir = um::test::temp_dir("stream");
  const Volume vol = make_volume(12, 9, 7, 40, 11);
  write_file(dir / "v.raw", encode(vol, 2, false));
  write_file(dir / "v.nhdr", header(vol, "uint16", "spacings: 0.032 0.032 0.04\nencoding: raw\ndata file: v.raw\n"));
  const um::Series whole = read(dir / "v.nhdr");
  std::mutex mutex;
  std::map<std::size_t, std::vector<um::Contour>> visited;
  um::Progress p;
  const um::StreamedSeries s = um::stream_any(dir / "v.nhdr", [&](std::size_t item, um::Section&& sec) {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_TRUE(visited.emplace(item, std::move(sec.contours)).second) << "item " << item << " visited twice";
  }, p);
  ASSERT_EQ(s.header.sections.size(), whole.sections.size());
  EXPECT_EQ(s.header.z_rule, whole.z_rule);
  for (std::size_t k = 0; k < whole.sections.size(); ++k) {
    EXPECT_TRUE(s.header.sections[k].contours.empty());
    EXPECT_EQ(s.header.sections[k].z, whole.sections[k].z);
    const auto& got = visited.at(s.item_of[k]);
    ASSERT_EQ(got.size(), whole.sections[k].contours.size());
    for (std::size_t c = 0; c < got.size(); ++c) {
      EXPECT_EQ(got[c].name, whole.sections[k].contours[c].name);
      EXPECT_EQ(got[c].points, whole.sections[k].contours[c].points);
    }
  }
}
