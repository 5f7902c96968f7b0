// Forest benchmark (issue 4): the whole certified, intersection-free forest of a series, stage
// by stage, against the route a PyReconstruct or TrakEM2 user takes to a neuropil model
// (rasterise every object's traces at 10 nm and run discrete marching cubes on each), on the
// same contours in the same run, with the baseline's own count of intersections between objects.
//
// usage: bench_forest [SERIES] [--delta D] [--pixel UM] [--threads N] [--no-baseline] [--mdl DIR]
//        (default: excel, delta 0.01 um, pixel 0.01 um, one thread per core)
//
// Ours: curate (delta) -> tile every object -> separate along z -> certify each object (closed,
// manifold, outward, no self-intersections, curated contours reproduced) -> certify the forest
// (intersections and gaps between objects) [-> MCell model with contact regions into DIR].
// Baseline: per object, raster + vtkDiscreteFlyingEdges3D of the raw traces (as exported from
// PyReconstruct), then the same forest certificate on its surfaces. Times are wall clock.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "algo/forest_certificate.h"
#include "algo/verify.h"
#include "bench_mc.h"
#include "core/parallel.h"
#include "io/readers.h"
#include "model/object.h"
#include "ops/export.h"
#include "ops/reconstruct.h"

namespace fs = std::filesystem;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double peak_gib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / (1024.0 * 1024.0);
}

}  // namespace

int main(int argc, char** argv) {
  fs::path series_path = fs::path(ULTRAMESH_SHARED_DATA) / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  double delta = 0.01, px = 0.01;
  std::size_t threads = 0;
  bool baseline = true;
  std::string mdl_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--delta" && i + 1 < argc) delta = std::atof(argv[++i]);
    else if (a == "--pixel" && i + 1 < argc) px = std::atof(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = static_cast<std::size_t>(std::atoi(argv[++i]));
    else if (a == "--no-baseline") baseline = false;
    else if (a == "--mdl" && i + 1 < argc) mdl_dir = argv[++i];
    else series_path = a;
  }
  um::Progress progress;
  double t0 = now();
  const um::Series s = um::read_any(series_path, progress);
  const double read_s = now() - t0;

  // ---- ours
  um::ops::ReconstructOptions ro = um::ops::forest_options(delta);
  ro.curation->threads = threads;
  ro.threads = threads;
  t0 = now();
  const um::ops::ReconstructResult r = um::ops::reconstruct(s, ro, progress);
  const double reconstruct_s = now() - t0;
  std::size_t certified = 0, triangles = 0;
  for (const auto& o : r.objects) {
    certified += o.certified();
    triangles += o.tiled.mesh.num_triangles();
  }
  t0 = now();
  const um::ForestCertificate fc = um::ops::certify_reconstructed_forest(r, delta, progress).certificate;
  const double forest_s = now() - t0;
  double export_s = 0;
  std::size_t contacts = 0;
  if (!mdl_dir.empty()) {
    std::vector<um::NamedMesh> named;
    for (const auto& o : r.objects)
      if (!o.tiled.failed) named.push_back({o.name, o.tiled.mesh});
    um::ops::ExportOptions eo;
    eo.format = "mdl";
    eo.contact_distance = 0.03;
    eo.threads = threads;
    t0 = now();
    contacts = um::ops::export_meshes(named, mdl_dir, "forest", eo, progress).contacts.size();
    export_s = now() - t0;
  }
  const double ours_s = reconstruct_s + forest_s;
  const double ours_peak = peak_gib();

  std::printf("series %s: %zu sections, delta %g, %zu thread(s)\n\n", series_path.filename().string().c_str(),
              s.sections.size(), delta, um::parallel_threads(1000, threads));
  std::printf("| stage (ours) | seconds |\n|---|---|\n");
  std::printf("| read | %.2f |\n| curate | %.2f |\n| tile (core-seconds summed over objects) | %.2f |\n", read_s,
              r.curate_seconds, r.tile_seconds);
  std::printf("| separate along z | %.2f |\n| certify each object (core-seconds) | %.2f |\n",
              r.separation ? r.separation->seconds : 0.0, r.certify_seconds);
  std::printf("| reconstruct, wall (the rows above) | %.2f |\n| forest certificate | %.2f |\n", reconstruct_s, forest_s);
  if (!mdl_dir.empty()) std::printf("| MCell model with %zu contact regions | %.2f |\n", contacts, export_s);
  std::printf("\nours: %zu objects, %zu certified, %zu triangles; forest: %zu intersecting object pairs (%zu triangle pairs), "
              "%zu pairs closer than %.2g delta, smallest gap %.6g; %.1f s to a certified forest; peak memory %.2f GiB\n",
              r.objects.size(), certified, triangles, fc.intersecting_object_pairs, fc.intersecting_triangle_pairs,
              fc.pairs_below_delta, 0.99, fc.min_gap, ours_s, ours_peak);

  if (!baseline) return 0;
  // ---- baseline, on the raw traces
  std::vector<std::string> names;
  for (const auto& o : um::collect_objects(s)) names.push_back(o.name);
  const double dz = um::bench::mean_section_spacing(s);
  std::vector<um::bench::MarchingCubesSurface> mc(names.size());
  t0 = now();
  um::parallel_for(names.size(), threads, [&](std::size_t i) { mc[i] = um::bench::marching_cubes_surface(s, names[i], px, dz); },
                   progress);
  const double mc_s = now() - t0;
  std::vector<const um::SurfaceMesh*> theirs;
  std::size_t mc_triangles = 0;
  for (const auto& m : mc)
    if (m.mesh.num_triangles()) {
      theirs.push_back(&m.mesh);
      mc_triangles += m.mesh.num_triangles();
    }
  t0 = now();
  std::vector<char> mc_ok(mc.size(), 0);
  um::parallel_for(mc.size(), threads, [&](std::size_t i) { mc_ok[i] = um::certify_mesh(mc[i].mesh, progress).ok(); }, progress);
  std::size_t mc_certified = 0;
  for (char ok : mc_ok) mc_certified += ok;
  const double mc_cert_s = now() - t0;
  t0 = now();
  const um::ForestCertificate mf = um::certify_forest(theirs, delta, progress);
  const double mc_forest_s = now() - t0;
  std::printf("\nbaseline (raster %g um + discrete flying edges, raw traces): %zu objects, %.1f s, %zu triangles; "
              "%zu of them closed, manifold and free of self-intersections (%.1f s to check); forest: %zu intersecting "
              "object pairs (%zu triangle pairs), %zu pairs closer than 0.99 delta (%.1f s to check); peak memory %.2f GiB\n",
              px, names.size(), mc_s, mc_triangles, mc_certified, mc_cert_s, mf.intersecting_object_pairs,
              mf.intersecting_triangle_pairs, mf.pairs_below_delta, mc_forest_s, peak_gib());
  std::printf("\ntime to a certified forest (ours) over time to the marching-cubes surfaces (uncertified): %.2f\n",
              mc_s > 0 ? ours_s / mc_s : 0.0);
  return 0;
}
