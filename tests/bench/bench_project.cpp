// Saving and opening a project against what a user would do without one, in the same run:
// reconstructing the series again from its traces (what RECONSTRUCT and PyReconstruct users do
// each session), and exporting the surfaces as one OBJ beside the series and reading them back.
//
// usage: bench_project [SERIES] [--certify] [--forest D]   (default: the excel series of
// ../shared/data; --certify: reconstruct with certification, as the app's Reconstruct does;
// --forest D: as a certified forest with gap D, as Surfaces > Reconstruct as a forest does)
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "core/progress.h"
#include "io/mesh_io.h"
#include "io/project_io.h"
#include "io/readers.h"
#include "model/object.h"
#include "ops/reconstruct.h"

using namespace um;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  fs::path series_path = fs::path(ULTRAMESH_SHARED_DATA) / "reconstruct/pyrecon_test_series/excelTool/excel.ser";
  bool certify = false;
  double forest = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--certify") certify = true;
    else if (a == "--forest" && i + 1 < argc) forest = std::atof(argv[++i]), certify = true;
    else series_path = a;
  }
  if (!fs::exists(series_path)) {
    std::fprintf(stderr, "%s not found (give a series)\n", series_path.string().c_str());
    return 2;
  }
  NullProgress progress;
  double t0 = bench::now();
  const Series series = read_any(series_path, progress);
  const double read_s = bench::now() - t0;
  ops::ReconstructOptions options = forest > 0 ? ops::forest_options(forest) : ops::ReconstructOptions{};
  options.certify = certify;
  t0 = bench::now();
  const ops::ReconstructResult rec = ops::reconstruct(series, options, progress);
  const double reconstruct_s = bench::now() - t0;

  std::vector<std::shared_ptr<const Object>> objects;
  std::vector<const NamedMesh*> named;
  std::vector<NamedMesh> meshes;
  meshes.reserve(rec.objects.size());
  std::size_t triangles = 0;
  for (Object& o : collect_objects(series)) {
    for (const auto& r : rec.objects)
      if (r.name == o.name && !r.tiled.failed) {
        o.mesh = std::make_shared<const SurfaceMesh>(r.tiled.mesh);
        o.figures.measured = true;
        o.figures.area = r.tiled.mesh.area();
        o.figures.volume = r.tiled.mesh.signed_volume();
        o.figures.triangles = r.tiled.mesh.num_triangles();
        o.figures.certified = r.certified();
        triangles += r.tiled.mesh.num_triangles();
        meshes.push_back({o.name, r.tiled.mesh});
      }
    objects.push_back(std::make_shared<const Object>(std::move(o)));
  }
  for (const NamedMesh& m : meshes) named.push_back(&m);

  const fs::path dir = fs::temp_directory_path() / "ultramesh_bench_project";
  fs::create_directories(dir);
  const fs::path project = dir / "p.umproj", obj = dir / "surfaces.obj";
  t0 = bench::now();
  write_project(series, objects, "{}", project, progress);
  const double save_s = bench::now() - t0;
  t0 = bench::now();
  const ProjectData back = read_project(project, progress);
  const double open_s = bench::now() - t0;
  t0 = bench::now();
  write_obj(named, obj);
  const double obj_write_s = bench::now() - t0;
  t0 = bench::now();
  const std::vector<NamedMesh> obj_back = read_meshes(obj);
  const double obj_read_s = bench::now() - t0;
  std::size_t back_triangles = 0;
  for (const Object& o : back.objects) back_triangles += o.mesh ? o.mesh->num_triangles() : 0;

  std::printf("series %s: %zu sections, %zu objects, %zu with surfaces, %zu triangles (%s)\n",
              series_path.filename().string().c_str(), series.sections.size(), objects.size(), meshes.size(), triangles,
              forest > 0 ? "certified forest" : certify ? "certified" : "not certified");
  std::printf("read the series            %8.2f s\n", read_s);
  std::printf("reconstruct again          %8.2f s  (%zu threads)\n", reconstruct_s, rec.threads);
  std::printf("save the project           %8.2f s  %8.1f MB\n", save_s, fs::file_size(project) / 1048576.0);
  std::printf("open the project           %8.2f s  (%zu triangles back)\n", open_s, back_triangles);
  std::printf("write surfaces as OBJ      %8.2f s  %8.1f MB\n", obj_write_s, fs::file_size(obj) / 1048576.0);
  std::printf("read the OBJ back          %8.2f s  (%zu objects)\n", obj_read_s, obj_back.size());
  std::printf("opening the project vs reading the series and reconstructing: %.1fx faster\n",
              (read_s + reconstruct_s) / open_s);
  std::printf("opening the project vs reading the series and the OBJ: %.1fx faster\n", (read_s + obj_read_s) / open_s);
  std::printf("saving the project vs writing the OBJ: %.1fx faster\n", obj_write_s / save_s);
  std::printf("peak resident memory %.0f MB\n", bench::peak_rss_kb() / 1024.0);
  fs::remove_all(dir);
  return back_triangles == triangles ? 0 : 1;
}
