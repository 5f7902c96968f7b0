// bench_remesh: Table 3.1 of the dissertation reproduced on the shared watertight meshes (elk
// at 2000 and 8000 samples, fish at 1000 and 4000), every method side by side in the same run
// (uniform, lfs and curvature CVT, κCVT, and CGAL's isotropic remeshing at the same vertex
// count, the alternative a user would pick), with time; then the speed goal: a
// 50k-triangle dendrite remeshed to 5k vertices (uniform CVT, goal < 2 s).
//
//   bench_remesh [SHARED_DATA_DIR] [DENDRITE_50K.obj]
//   bench_remesh --all [SHARED_DATA_DIR]   every shared watertight mesh at 2000 samples
//
// Prints a Markdown table. The dendrite is optional (the calibration series' d30 decimated to
// 50,000 triangles: `ultramesh-cli improve d30.obj --decimate 0.37`).
#include <chrono>
#include <algorithm>
#include <cstdio>
#include <vector>
#include <filesystem>
#include <string>

#include "algo/remesh.h"
#include "algo/verify.h"
#include "io/mesh_io.h"

using namespace um;

namespace {

void row(const std::string& model, std::size_t samples, const SurfaceMesh& input, RemeshMethod method) {
  RemeshOptions o;
  o.method = method;
  o.samples = samples;
  NullProgress p;
  const auto t0 = std::chrono::steady_clock::now();
  const RemeshResult r = remesh(input, o, p);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - r.measure_seconds;
  const MeshCertificate& c = r.certificate;  // remesh certifies what it returns
  const RemeshQuality& q = r.quality;
  std::printf("| %s | %zu | %s | %zu | %.2f | %.2f | %.3f | %.3f | %.1f | %.1f | %s | %.2f |\n", model.c_str(), samples,
              remesh_method_name(method), q.errors, 1e3 * q.h_mean, 1e3 * q.h_rms, q.q_min, q.q_mean, q.min_angle_deg,
              q.mean_min_angle_deg, c.ok() ? "yes" : "no", seconds);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const bool all = argc > 1 && std::string(argv[1]) == "--all";
  if (all) ++argv, --argc;
  const std::filesystem::path shared = argc > 1 ? argv[1] : "../shared/data";
  const auto dir = shared / "meshes" / "watertight";
  if (all) {
    std::printf("| model | samples | method | errors | H_mean ×10³ | H_RMS ×10³ | Q_min | Q_ave | θ_min | θ_min,ave | certified | seconds |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".off") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const SurfaceMesh input = read_meshes(f).front().mesh;
      for (RemeshMethod m : {RemeshMethod::uniform, RemeshMethod::lfs, RemeshMethod::curvature, RemeshMethod::kcvt,
                             RemeshMethod::isotropic})
        row(f.stem().string() + " (" + std::to_string(input.num_triangles()) + ")", 2000, input, m);
    }
    return 0;
  }
  std::printf("| model | samples | method | errors | H_mean ×10³ | H_RMS ×10³ | Q_min | Q_ave | θ_min | θ_min,ave | certified | seconds |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  const RemeshMethod methods[] = {RemeshMethod::uniform, RemeshMethod::lfs, RemeshMethod::curvature, RemeshMethod::kcvt,
                                  RemeshMethod::isotropic};
  for (const auto& [name, counts] : {std::pair<const char*, std::array<std::size_t, 2>>{"elk", {2000, 8000}},
                                     std::pair<const char*, std::array<std::size_t, 2>>{"fish", {1000, 4000}}}) {
    const auto path = dir / (std::string(name) + ".off");
    if (!std::filesystem::exists(path)) {
      std::fprintf(stderr, "%s absent: skipped\n", path.string().c_str());
      continue;
    }
    const SurfaceMesh input = read_meshes(path).front().mesh;
    for (std::size_t n : counts)
      for (RemeshMethod m : methods) row(name, n, input, m);
  }
  if (argc > 2) {
    const SurfaceMesh dendrite = read_meshes(argv[2]).front().mesh;
    const std::string label = "dendrite (" + std::to_string(dendrite.num_triangles()) + " triangles)";
    for (RemeshMethod m : methods) row(label, 5000, dendrite, m);
  }
  return 0;
}
