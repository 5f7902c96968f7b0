// Tiling benchmark: Ultramesh's tiler against the route PyReconstruct and TrakEM2 take
// (rasterise each object's traces at 5 nm pixels, run discrete marching cubes — VTK's
// vtkDiscreteFlyingEdges3D), on the same objects in the same run. Both outputs go through
// certify_mesh; the table lists times, triangles and defects.
//
// usage: bench_tiling [SERIES] [--objects REGEX] [--max N] [--pixel UM] [--rows N]
// (--max 0: every object; --rows: how many table rows to print, the largest objects first)
//        (default: the calibration series, its 12 objects with the most contour points)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <string>

#include "algo/tiler.h"
#include "bench_mc.h"
#include "algo/mesh_quality.h"
#include "algo/verify.h"
#include "io/readers.h"

namespace fs = std::filesystem;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char** argv) {
  fs::path series_path = fs::path(ULTRAMESH_SHARED_DATA) / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
  std::string regex;
  std::size_t max_objects = 12, rows = 1000000;
  double px = 0.005;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--objects" && i + 1 < argc) regex = argv[++i];
    else if (a == "--max" && i + 1 < argc) max_objects = static_cast<std::size_t>(std::atoi(argv[++i]));
    else if (a == "--pixel" && i + 1 < argc) px = std::atof(argv[++i]);
    else if (a == "--rows" && i + 1 < argc) rows = static_cast<std::size_t>(std::atoi(argv[++i]));
    else series_path = a;
  }
  um::Progress progress;
  const um::Series s = um::read_any(series_path, progress);
  // Objects by total contour points, largest first.
  std::map<std::string, std::size_t> points;
  for (const auto& sec : s.sections)
    for (const auto& c : sec.contours)
      if (c.closed && (regex.empty() || std::regex_search(c.name, std::regex(regex)))) points[c.name] += c.points.size();
  std::vector<std::pair<std::size_t, std::string>> order;
  for (const auto& [n, k] : points) order.emplace_back(k, n);
  std::sort(order.rbegin(), order.rend());
  if (max_objects > 0 && order.size() > max_objects) order.resize(max_objects);
  const double mean_dz = um::bench::mean_section_spacing(s);

  std::printf("series %s, pixel %.4g um, z step %.4g um (mean section spacing)\n\n", series_path.filename().string().c_str(), px, mean_dz);
  std::printf("| object | tiler s | tiler triangles | tiler ok | MC s (raster + flying edges) | MC triangles | MC ok | MC defects | ratio MC/tiler |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  double total_t = 0, total_m = 0;
  std::size_t ok_t = 0, ok_m = 0, tris_t = 0, tris_m = 0, defects_m = 0, row = 0;
  double qsum_t[3] = {0, 0, 0}, qsum_m[3] = {0, 0, 0};  // triangle-weighted mean min angle, Q, ratio
  double qmin_t = 180, qmin_m = 180;
  for (const auto& [k, name] : order) {
    double t0 = now();
    const um::TiledObject tiled = um::tile_object(s, name, {}, progress);
    const double tt = now() - t0;
    const um::MeshCertificate ct = um::certify_mesh(tiled.mesh, progress);

    t0 = now();
    um::bench::MarchingCubesSurface baseline = um::bench::marching_cubes_surface(s, name, px, mean_dz);
    const double tm = now() - t0;
    const um::SurfaceMesh& mesh = baseline.mesh;
    const std::size_t skipped = baseline.skipped_cells;
    const um::MeshCertificate cm = um::certify_mesh(mesh, progress);
    const std::size_t defects = cm.boundary_edges + cm.non_manifold_edges + cm.non_manifold_vertices +
                                cm.self_intersecting_pairs + cm.degenerate_triangles + skipped;
    total_t += tt;
    total_m += tm;
    ok_t += ct.ok();
    ok_m += cm.ok();
    tris_t += tiled.mesh.num_triangles();
    tris_m += mesh.num_triangles();
    for (int which = 0; which < 2; ++which) {
      const um::MeshQuality q = um::measure_quality(which == 0 ? tiled.mesh : mesh);
      double* sum = which == 0 ? qsum_t : qsum_m;
      const double n = static_cast<double>(q.triangles);
      sum[0] += q.mean_min_angle_deg * n;
      sum[1] += q.q_mean * n;
      sum[2] += q.ratio_mean * n;
      if (q.triangles) (which == 0 ? qmin_t : qmin_m) = std::min(which == 0 ? qmin_t : qmin_m, q.min_angle_deg);
    }
    defects_m += defects;
    if (row++ < rows)
      std::printf("| %s | %.3f | %zu | %s | %.3f | %zu | %s | %zu | %.1f |\n", name.c_str(), tt, tiled.mesh.num_triangles(),
                  ct.ok() ? "yes" : "no", tm, mesh.num_triangles(), cm.ok() ? "yes" : "no", defects, tt > 0 ? tm / tt : 0.0);
  }
  std::printf("\ntotal over %zu objects: tiler %.2f s, %zu triangles (%.2f M/s), %zu certified; marching cubes %.2f s, "
              "%zu triangles, %zu certified, %zu defects; time ratio MC/tiler %.2f\n",
              order.size(), total_t, tris_t, total_t > 0 ? tris_t / total_t / 1e6 : 0.0, ok_t, total_m, tris_m, ok_m,
              defects_m, total_t > 0 ? total_m / total_t : 0.0);
  std::printf("quality (triangle-weighted means): tiler min angle %.4g deg, mean min angle %.2f deg, mean Q %.3f, mean ratio rc/2ri %.3g;"
              " marching cubes min angle %.4g deg, mean min angle %.2f deg, mean Q %.3f, mean ratio %.3g\n",
              qmin_t, qsum_t[0] / std::max<double>(1, tris_t), qsum_t[1] / std::max<double>(1, tris_t),
              qsum_t[2] / std::max<double>(1, tris_t), qmin_m, qsum_m[0] / std::max<double>(1, tris_m),
              qsum_m[1] / std::max<double>(1, tris_m), qsum_m[2] / std::max<double>(1, tris_m));
  std::printf("(the marching-cubes surfaces do not pass through the traced contours: they are iso-surfaces of a %g um raster)\n", px);
  return 0;
}
