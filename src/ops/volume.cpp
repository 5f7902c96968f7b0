#include "ops/volume.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>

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
  const auto [lo, hi] = sdf.volume.finite_range();
  j["range"] = {static_cast<float>(lo), static_cast<float>(hi)};  // the samples are float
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
  j["volume_file"] = volume.source;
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

std::string contour_tree_json(const ContourTree& tree, const ScalarVolume& volume, const std::string& command) {
  static const char* kinds[] = {"minimum", "maximum", "join", "split", "saddle"};
  json j;
  j["command"] = command;
  j["volume_file"] = volume.source;
  j["field"] = volume.field;
  j["grid"] = grid_json(volume);
  std::size_t count[5] = {0, 0, 0, 0, 0};
  for (const auto& n : tree.nodes) ++count[static_cast<int>(n.kind)];
  json c;
  static const char* plural[] = {"minima", "maxima", "joins", "splits", "saddles"};
  for (int k = 0; k < 5; ++k) c[plural[k]] = count[k];
  c["nodes"] = tree.nodes.size();
  c["arcs"] = tree.arcs.size();
  j["counts"] = c;
  json nodes = json::array();
  const std::size_t nx = static_cast<std::size_t>(volume.dims[0]), ny = static_cast<std::size_t>(volume.dims[1]);
  for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
    const auto& n = tree.nodes[i];
    const int x = static_cast<int>(n.sample % nx), y = static_cast<int>(n.sample / nx % ny),
              z = static_cast<int>(n.sample / (nx * ny));
    const Vec3 p = volume.point(x, y, z);
    nodes.push_back({{"id", i}, {"kind", kinds[static_cast<int>(n.kind)]}, {"value", n.value},
                     {"sample", {x, y, z}}, {"position", {p.x, p.y, p.z}}});
  }
  j["nodes"] = std::move(nodes);
  json arcs = json::array();
  for (const auto& a : tree.arcs) arcs.push_back({{"upper", a.upper}, {"lower", a.lower}, {"samples", a.samples}});
  j["arcs"] = std::move(arcs);
  j["seconds"] = tree.seconds;
  return j.dump(1) + "\n";
}

std::string contour_spectrum_csv(const ContourSpectrum& s) {
  std::string out = "value,area,volume_below,gradient_integral\n";
  char line[160];
  for (std::size_t q = 0; q < s.values.size(); ++q) {
    std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g,%.9g\n", s.values[q], s.area[q], s.volume[q], s.gradient[q]);
    out += line;
  }
  return out;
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
