#include "ops/volume.h"

#include <nlohmann/json.hpp>

#include <chrono>

#include "ops/detail/report_json.h"

namespace um::ops {

using json = nlohmann::ordered_json;

namespace {
json grid_json(const ScalarVolume& v) {
  json g;
  g["dims"] = {v.dims[0], v.dims[1], v.dims[2]};
  g["origin"] = {v.origin.x, v.origin.y, v.origin.z};
  g["spacing"] = {v.spacing.x, v.spacing.y, v.spacing.z};
  g["units"] = v.units;
  g["samples"] = v.num_samples();
  return g;
}
}  // namespace

std::string sdf_report_json(const SdfResult& sdf, const SdfOptions& options, const std::string& output,
                            double wall_seconds) {
  json j;
  j["command"] = sdf.volume.command;
  j["source"] = sdf.volume.source;
  j["output"] = output;
  j["grid"] = grid_json(sdf.volume);
  j["spacing"] = options.spacing;
  j["labels"] = !sdf.volume.labels.empty();
  j["objects"] = sdf.volume.label_names;
  j["triangles"] = sdf.triangles;
  float lo = 0, hi = 0;
  if (!sdf.volume.values.empty()) {
    const auto [a, b] = std::minmax_element(sdf.volume.values.begin(), sdf.volume.values.end());
    lo = *a;
    hi = *b;
  }
  j["range"] = {lo, hi};
  j["warnings"] = sdf.warnings;
  j["seconds"] = {{"index", sdf.seconds_index}, {"sign", sdf.seconds_sign}, {"distance", sdf.seconds_distance},
                  {"wall", wall_seconds}};
  return j.dump(2) + "\n";
}

IsosurfaceRun isosurface_of(const ScalarVolume& volume, const IsosurfaceOptions& options,
                            const SurfaceMesh* compare, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  IsosurfaceRun run;
  progress.set_total_weight(compare ? 3.0 : 2.0);
  run.surface = extract_isosurface(volume, options, progress);
  progress.begin_stage("certifying the isosurface", 1.0);
  Progress inner;
  inner.follow_cancellation_of(&progress);
  run.certificate = certify_mesh(run.surface.mesh, inner);
  if (compare) {
    progress.begin_stage("Hausdorff distance to the mesh", 1.0);
    progress.throw_if_cancelled();
    run.hausdorff = hausdorff_distance(run.surface.mesh, *compare);
  }
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

std::string isosurface_report_json(const IsosurfaceRun& run, const ScalarVolume& volume,
                                   const IsosurfaceOptions& options, const std::string& command) {
  json j;
  j["command"] = command;
  j["volume"] = volume.source;
  j["field"] = volume.field;
  j["grid"] = grid_json(volume);
  j["value"] = options.value;
  j["closed_at_boundary"] = options.close_at_boundary;
  j["triangles"] = run.surface.mesh.num_triangles();
  j["vertices"] = run.surface.mesh.num_vertices();
  j["components"] = run.surface.components;
  j["capped_triangles"] = run.surface.capped_triangles;
  j["area"] = run.surface.area;
  j["volume"] = run.surface.volume;
  if (run.hausdorff) j["hausdorff_to_mesh"] = *run.hausdorff;
  j["certificate"] = detail::certificate_json(run.certificate);
  j["seconds"] = {{"extraction", run.surface.seconds}, {"wall", run.wall_seconds}};
  return j.dump(2) + "\n";
}

SurfaceMesh merged_mesh(const std::vector<NamedMesh>& meshes) {
  SurfaceMesh out;
  for (const NamedMesh& m : meshes) {
    const auto base = static_cast<std::uint32_t>(out.num_vertices());
    for (const Vec3& p : m.mesh.positions()) out.add_vertex(p);
    for (const auto& t : m.mesh.triangles()) out.add_triangle(base + t[0], base + t[1], base + t[2]);
  }
  return out;
}

}  // namespace um::ops
