// Aligned cells benchmark (issue 9, deliverable 6): the GVD and its aligned cells against the
// tetrahedra TetGen needs for the same box (the extracellular space of the box and the objects,
// meshed together by Debian's `tetgen`, run as a separate process), in the same run: counts,
// cell quality (sphericity: 1 a ball, 0.806 a cube, 0.671 a regular tetrahedron) and times.
//
// usage: bench_aligned_cells [--quality Q] [--keep DIR]
//   --quality Q  also run tetgen -q Q (a radius-edge bound: the quality a simulation needs;
//                it can take very long on packed neurites); default: tetgen -p only.
// Inputs (reconstructed here as forests: curated and separated, delta 0.01 um):
//  * the bundled phantom's 4 neurites d01, a01, a02, a03 and all its 10 objects;
//  * calibration d04 + d30, sections 40-60 (real, ../shared/data; skipped when absent);
//  * an excel window (x 8-9, y 4-5 um, sections 60-80; real; skipped when absent).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "algo/aligned_cells.h"
#include "algo/gvd.h"
#include "bench_common.h"
#include "io/readers.h"
#include "ops/aligned_cells.h"
#include "ops/gvd.h"
#include "ops/reconstruct.h"

namespace fs = std::filesystem;
using namespace um;
using um::bench::now;
using um::bench::peak_rss_kb;

namespace {

struct Input {
  std::string name;
  fs::path series;
  std::string regex;
  std::optional<int> first, last;
  std::optional<Box2> window;
};

std::vector<NamedMesh> forest(const Input& in) {
  Progress progress;
  const Series s = read_any(in.series, progress);
  ops::ReconstructOptions o = ops::forest_options(0.01);
  o.objects_regex = in.regex;
  o.first_section = in.first;
  o.last_section = in.last;
  o.window = in.window;
  const auto r = ops::reconstruct(s, o, progress);
  std::vector<NamedMesh> out;
  for (const auto& obj : r.objects)
    if (obj.certified()) out.push_back({obj.name, obj.tiled.mesh});
  return out;
}

// Sphericity of a tetrahedron: pi^(1/3) (6 V)^(2/3) / A.
double tet_sphericity(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double v = std::abs(dot(b - a, cross(c - a, d - a))) / 6.0;
  auto area = [](const Vec3& p, const Vec3& q, const Vec3& r) { return 0.5 * norm(cross(q - p, r - p)); };
  const double s = area(a, b, c) + area(a, b, d) + area(a, c, d) + area(b, c, d);
  return s > 0 ? std::cbrt(3.14159265358979323846) * std::pow(6.0 * v, 2.0 / 3.0) / s : 0.0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The tetgen mesh's sphericity median, read back from mesh.node / mesh.ele.
double tetgen_median_sphericity(const fs::path& dir) {
  std::FILE* nf = std::fopen((dir / "mesh.node").c_str(), "r");
  std::FILE* ef = std::fopen((dir / "mesh.ele").c_str(), "r");
  if (!nf || !ef) {
    if (nf) std::fclose(nf);
    if (ef) std::fclose(ef);
    return 0;
  }
  long n = 0, dim = 0, attrs = 0, marks = 0;
  std::vector<double> sph;
  if (std::fscanf(nf, "%ld %ld %ld %ld", &n, &dim, &attrs, &marks) == 4) {
    std::vector<Vec3> p(static_cast<std::size_t>(n));
    long base = 0;  // tetgen numbers from 0 or 1, as the .node file's first line says
    for (long i = 0; i < n; ++i) {
      long id = 0;
      if (std::fscanf(nf, "%ld %lf %lf %lf", &id, &p[i].x, &p[i].y, &p[i].z) != 4) break;
      if (i == 0) base = id;
      for (long k = 0; k < attrs + marks; ++k) {
        double skip = 0;
        if (std::fscanf(nf, "%lf", &skip) != 1) break;
      }
    }
    long t = 0, per = 0, region = 0;
    if (std::fscanf(ef, "%ld %ld %ld", &t, &per, &region) == 3) {
      for (long i = 0; i < t; ++i) {
        long id = 0, v[4] = {0, 0, 0, 0};
        if (std::fscanf(ef, "%ld %ld %ld %ld %ld", &id, &v[0], &v[1], &v[2], &v[3]) != 5) break;
        for (long k = 0; k < region; ++k) {
          double skip = 0;
          if (std::fscanf(ef, "%lf", &skip) != 1) break;
        }
        auto at = [&](long k) -> const Vec3& { return p[static_cast<std::size_t>(std::clamp(k - base, 0L, n - 1))]; };
        sph.push_back(tet_sphericity(at(v[0]), at(v[1]), at(v[2]), at(v[3])));
      }
    }
  }
  std::fclose(nf);
  std::fclose(ef);
  return median(sph);
}

}  // namespace

int main(int argc, char** argv) {
  double quality = 0;
  fs::path keep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quality" && i + 1 < argc) quality = std::atof(argv[++i]);
    else if (a == "--keep" && i + 1 < argc) keep = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_aligned_cells [--quality Q] [--keep DIR]\n");
      return 2;
    }
  }
  const fs::path phantom = fs::path(ULTRAMESH_SOURCE_DIR) / "sample_data/phantom/phantom.ser";
  const fs::path shared = ULTRAMESH_SHARED_DATA;
  const fs::path calibration = shared / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
  const fs::path excel = shared / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  std::vector<Input> inputs{{"phantom, 4 neurites", phantom, "^(d01|a01|a02|a03)$", {}, {}, {}},
                            {"phantom, 10 objects", phantom, "", {}, {}, {}}};
  if (fs::exists(calibration)) inputs.push_back({"calibration d04+d30, sections 40-60", calibration, "^d(04|30)$", 40, 60, {}});
  else std::printf("calibration absent (%s): skipped\n", calibration.c_str());
  if (fs::exists(excel)) {
    Box2 w;
    w.extend(Vec2{8, 4});
    w.extend(Vec2{9, 5});
    inputs.push_back({"excel window x 8-9 y 4-5, sections 60-80", excel, "", 60, 80, w});
  } else {
    std::printf("excel absent (%s): skipped\n", excel.c_str());
  }
  const fs::path work = keep.empty() ? fs::temp_directory_path() / "bench_aligned_cells" : keep;
  std::printf("%-42s %7s %9s | %7s %6s | %8s %8s %6s %6s %5s %6s | %9s %6s %6s", "input", "objects", "triangles", "gvd s",
              "depth", "Voronoi", "cells", "sph", "bad", "cells s", "", "tetgen -p", "sph", "s");
  if (quality > 0) std::printf(" | %9s %6s %6s", "tetgen -q", "sph", "s");
  std::printf("\n");
  for (const Input& in : inputs) {
    const std::vector<NamedMesh> meshes = forest(in);
    std::size_t triangles = 0;
    for (const auto& m : meshes) triangles += m.mesh.num_triangles();
    Progress progress;
    GvdOptions go;
    go.max_depth = 12;
    const double t0 = now();
    const GvdDiagram g = ops::gvd_of_meshes(meshes, go, progress);
    const double t1 = now();
    const AlignedCells ac = ops::aligned_cells_of(meshes, g, AlignedCellOptions{}, progress);
    const double t2 = now();
    const AlignedCellStatistics& st = ac.statistics;
    const std::size_t bad = st.cells_with_several_pieces + st.cells_meeting_other_objects;
    std::printf("%-42s %7zu %9zu | %7.2f %6d | %8zu %8zu %6.3f %6zu %5.2f %6s |", in.name.c_str(), meshes.size(), triangles,
                t1 - t0, g.statistics().depth_reached, st.voronoi_cells, st.cells, st.sphericity_median, bad, t2 - t1,
                g.statistics().separated() ? "sep" : "NOSEP");
    std::fflush(stdout);
    std::vector<double> bounds{0.0};
    if (quality > 0) bounds.push_back(quality);
    for (double q : bounds) {
      ops::TetOptions to;
      to.radius_edge = q;
      const fs::path dir = work / (std::to_string(&in - inputs.data()) + (q > 0 ? "-q" : "-p"));
      const ops::TetgenComparison t = ops::tetgen_for_box(meshes, st.box, to, dir, progress);
      if (t.ran)
        std::printf(" %9zu %6.3f %6.1f", t.tetrahedra, tetgen_median_sphericity(dir), t.seconds);
      else
        std::printf(" %9s %6s %6s (%.60s)", "failed", "-", "-", t.error.c_str());
      std::printf(q == bounds.back() ? "\n" : " |");
      std::fflush(stdout);
    }
  }
  std::printf("peak RSS %.0f MB\n", peak_rss_kb() / 1024.0);
  return 0;
}
