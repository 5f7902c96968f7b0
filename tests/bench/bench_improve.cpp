// bench_improve MESH [--delta D] [--keep F] [--iterations N]: decimation and improvement of a
// forest (or one object) against CGAL's Garland-Heckbert edge collapse alone (what a user
// would run otherwise), in the same run:
//   1. CGAL alone, to F of the triangles per object, no guard; its forest certified with D;
//   2. ours without a guard between objects (delta < 0), decimation only;
//   3. ours with the guard (delta D), decimation and N sweeps of flips and relaxation;
//      then each object and the forest certified.
// Prints wall times, the ratio to CGAL alone, triangles, quality and the certificates.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "algo/forest_certificate.h"
#include "algo/mesh_improve.h"
#include "algo/mesh_quality.h"
#include "algo/verify.h"
#include "io/mesh_io.h"

using namespace um;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void print_forest(const char* what, const std::vector<const SurfaceMesh*>& ms, double delta, double seconds) {
  NullProgress p;
  std::size_t triangles = 0, certified = 0;
  double mean_min = 0;
  for (const SurfaceMesh* m : ms) {
    triangles += m->num_triangles();
    certified += certify_mesh(*m, p).ok() ? 1 : 0;
    mean_min += measure_quality(*m).mean_min_angle_deg * m->num_triangles();
  }
  const auto t0 = Clock::now();
  const ForestCertificate fc = certify_forest(ms, delta, p);
  std::printf("%-34s %8.2f s  %9zu triangles  mean min angle %5.2f  objects certified %zu/%zu  forest %s "
              "(%zu intersecting pairs, %zu pairs below delta, min gap %.4g; certificate %.2f s)\n",
              what, seconds, triangles, mean_min / std::max<std::size_t>(1, triangles), certified, ms.size(),
              fc.ok() ? "PASS" : "FAIL", fc.intersecting_object_pairs, fc.pairs_below_delta, fc.min_gap, since(t0));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_improve MESH [--delta D] [--keep F] [--iterations N]\n");
    return 2;
  }
  double delta = 0.01, keep = 0.1;
  int iterations = 3;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--delta") delta = std::atof(argv[i + 1]);
    else if (a == "--keep") keep = std::atof(argv[i + 1]);
    else if (a == "--iterations") iterations = std::atoi(argv[i + 1]);
  }
  const std::vector<NamedMesh> meshes = read_meshes(argv[1]);
  std::vector<const SurfaceMesh*> in;
  std::size_t triangles = 0;
  for (const auto& m : meshes) {
    in.push_back(&m.mesh);
    triangles += m.mesh.num_triangles();
  }
  std::printf("%s: %zu objects, %zu triangles; keep %.3g, delta %.4g, %d sweeps\n", argv[1], meshes.size(), triangles,
              keep, delta, iterations);
  print_forest("input", in, delta, 0);

  auto t0 = Clock::now();
  std::vector<SurfaceMesh> cgal;
  for (const SurfaceMesh* m : in) cgal.push_back(decimate_with_cgal_alone(*m, keep));
  const double t_cgal = since(t0);
  std::vector<const SurfaceMesh*> c;
  for (const auto& m : cgal) c.push_back(&m);
  print_forest("1. CGAL edge collapse alone", c, delta, t_cgal);

  NullProgress p;
  std::vector<ImprovedObject> st;
  ImproveOptions free;
  free.keep_fraction = keep;
  free.iterations = 0;
  t0 = Clock::now();
  const std::vector<SurfaceMesh> ours_free = improve_meshes(in, free, st, p);
  const double t_free = since(t0);
  std::vector<const SurfaceMesh*> f;
  for (const auto& m : ours_free) f.push_back(&m);
  print_forest("2. ours, no guard between objects", f, delta, t_free);

  ImproveOptions guarded = free;
  guarded.delta = delta;
  guarded.iterations = iterations;
  t0 = Clock::now();
  const std::vector<SurfaceMesh> ours = improve_meshes(in, guarded, st, p);
  const double t_ours = since(t0);
  std::vector<const SurfaceMesh*> g;
  for (const auto& m : ours) g.push_back(&m);
  print_forest("3. ours, guarded, improved", g, delta, t_ours);
  std::size_t refused = 0;
  for (const auto& s : st) refused += s.collapses_refused + s.flips_refused + s.moves_refused;
  std::printf("ratio to CGAL alone: %.2f (no guard), %.2f (guarded and improved); %zu changes refused by the guard\n",
              t_free / t_cgal, t_ours / t_cgal, refused);
  return 0;
}
