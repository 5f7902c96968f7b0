#include "ops/cable.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <regex>

#include "core/errors.h"
#include "core/parallel.h"
#include "io/text_scan.h"
#include "ops/export.h"

namespace um::ops {

namespace {

/// A file name for the object, unique among those handed out with the same `taken`.
std::string unique_stem(const std::string& name, std::map<std::string, int>& taken) {
  std::string stem = safe_file_name(name);
  if (taken[stem]++ > 0) stem += "_" + std::to_string(taken[stem] - 1);
  return stem;
}

}  // namespace

std::string swc_file_name(const std::string& stem, std::size_t tree) {
  return tree == 0 ? stem + ".swc" : stem + "_tree" + std::to_string(tree + 1) + ".swc";
}

CableRunResult reduce_to_cables(const std::vector<NamedMesh>& meshes, const CableRunOptions& options,
                                Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  CableRunResult result;
  result.microns_per_unit = options.microns_per_unit;
  if (!(options.microns_per_unit > 0))
    throw InvalidInput("", 0, "the unit scale must be positive", "give --microns-per-unit, e.g. 0.001 for nanometres");
  std::regex pattern;
  try {
    pattern = std::regex(options.objects_regex.empty() ? ".*" : options.objects_regex);
  } catch (const std::regex_error& e) {
    throw InvalidInput("", 0, "--objects '" + options.objects_regex + "' is not a valid regular expression");
  }
  std::vector<std::size_t> chosen;
  std::map<std::string, int> stems;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (!std::regex_match(meshes[i].name, pattern)) {
      result.not_selected.push_back(meshes[i].name);
      continue;
    }
    chosen.push_back(i);
    CableObjectResult r;
    r.name = meshes[i].name;
    r.file_stem = unique_stem(r.name, stems);
    r.triangles = meshes[i].mesh.num_triangles();
    result.objects.push_back(std::move(r));
  }
  // One object reports its own stages (a large dendrite takes seconds); several report one step
  // per object done.
  const bool single = chosen.size() == 1;
  if (!single) progress.begin_stage("reducing to cables");
  parallel_for(
      chosen.size(), options.threads,
      [&](std::size_t k) {
        CableObjectResult& r = result.objects[k];
        const auto s0 = std::chrono::steady_clock::now();
        Progress inner;
        inner.follow_cancellation_of(&progress);
        try {
          r.model = build_cable_model(meshes[chosen[k]].mesh, options.cable, single ? progress : inner);
          r.swc = swc_figures(r.model, options.microns_per_unit);
        } catch (const Cancelled&) {
          throw;
        } catch (const Error& e) {
          r.failed = true;
          r.failure = e.what();
        }
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
      },
      progress);
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

CableTotals cable_totals(const CableRunResult& result) {
  CableTotals t;
  for (const CableObjectResult& o : result.objects) {
    if (o.failed) {
      ++t.failed;
      continue;
    }
    ++t.reduced;
    t.sections += o.model.sections.size();
    t.cycles_cut += o.model.cycles_cut;
    t.mesh_area += o.model.mesh_area, t.mesh_volume += o.model.mesh_volume;
    t.cable_area += o.model.cable_area(), t.cable_volume += o.model.cable_volume();
  }
  return t;
}

CableRunResult cable_result_of(const std::vector<std::pair<std::string, std::shared_ptr<const CableModel>>>& models,
                               double microns_per_unit) {
  CableRunResult result;
  result.microns_per_unit = microns_per_unit;
  std::map<std::string, int> stems;
  for (const auto& [name, model] : models) {
    CableObjectResult r;
    r.name = name;
    r.file_stem = unique_stem(name, stems);
    r.triangles = model->triangle_section.size();
    r.model = *model;
    r.swc = swc_figures(r.model, microns_per_unit);
    result.objects.push_back(std::move(r));
  }
  return result;
}

void write_cable_outputs(const CableRunResult& result, const std::vector<NamedMesh>& meshes,
                         const std::filesystem::path& dir, const CableRunOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create the output folder: " + ec.message());
  std::map<std::string, const NamedMesh*> by_name;
  for (const NamedMesh& m : meshes) by_name.emplace(m.name, &m);
  const double s = result.microns_per_unit;
  for (const CableObjectResult& r : result.objects) {
    if (r.failed) continue;
    if (options.write_hoc) io::write_file(dir / (r.file_stem + ".hoc"), cable_hoc(r.model, r.name, s, options.source));
    if (options.write_swc) {
      const std::vector<int> trees = cable_trees(r.model);
      for (std::size_t k = 0; k < trees.size(); ++k)
        io::write_file(dir / swc_file_name(r.file_stem, k), cable_swc(r.model, r.name, s, options.source, trees[k]));
    }
    io::write_file(dir / (r.file_stem + "_regions.csv"), cable_regions_csv(r.model, r.name, s));
    const PlyFaceLabels labels{"section", r.model.triangle_section};
    write_ply(*by_name.at(r.name), dir / (r.file_stem + "_sections.ply"), &labels);
  }
  io::write_file(dir / "report.json", cable_report_json(result, options));
}

std::string cable_report_json(const CableRunResult& result, const CableRunOptions& options) {
  using nlohmann::json;
  const double s = result.microns_per_unit;
  json objects = json::array();
  std::size_t failed = 0;
  for (const CableObjectResult& r : result.objects) {
    json o{{"name", r.name}, {"file", r.file_stem}, {"triangles", r.triangles}, {"seconds", r.seconds}};
    if (r.failed) {
      ++failed;
      o["failed"] = true;
      o["failure"] = r.failure;
      objects.push_back(o);
      continue;
    }
    const CableModel& m = r.model;
    const double ma = m.mesh_area * s * s, mv = m.mesh_volume * s * s * s;
    const double ca = m.cable_area() * s * s, cv = m.cable_volume() * s * s * s;
    const std::size_t roots = cable_trees(m).size();
    o["failed"] = false;
    o["mesh_area_um2"] = ma;
    o["mesh_volume_um3"] = mv;
    o["cable_area_um2"] = ca;
    o["cable_volume_um3"] = cv;
    o["area_error"] = ma > 0 ? (ca - ma) / ma : 0.0;
    o["volume_error"] = mv > 0 ? (cv - mv) / mv : 0.0;
    o["swc"] = {{"area_um2", r.swc.area}, {"volume_um3", r.swc.volume}, {"length_um", r.swc.length},
                {"area_error", ma > 0 ? (r.swc.area - ma) / ma : 0.0},
                {"volume_error", mv > 0 ? (r.swc.volume - mv) / mv : 0.0}};
    o["sections"] = m.sections.size();
    json swc_files = json::array();
    if (options.write_swc)
      for (std::size_t k = 0; k < roots; ++k) swc_files.push_back(swc_file_name(r.file_stem, k));
    o["swc_files"] = swc_files;
    o["trees"] = roots;
    o["mesh_components"] = m.components;
    o["interfaces"] = m.interfaces.size();
    o["cycles_cut"] = m.cycles_cut;
    o["genus"] = m.genus;
    o["handles_inside_sections"] = m.handles_inside_sections;
    if (m.input_self_intersecting_pairs >= 0)
      o["input_check"] = {{"self_intersecting_pairs", m.input_self_intersecting_pairs},
                          {"degenerate_triangles", m.input_degenerate_triangles}};
    o["skeleton"] = {{"vertices", m.skeleton_vertices}, {"edges", m.skeleton_edges},
                     {"contraction_iterations", m.contraction_iterations}};
    o["regions"] = {{"initial", m.initial_regions}, {"merged_illegal_interface", m.merged_illegal},
                    {"merged_short", m.merged_short}, {"planes_cut", m.planes_cut},
                    {"planes_kept", m.planes_kept},
                    {"cavities_merged", m.cavities_merged}};
    o["times"] = {{"contraction_s", m.seconds_contraction}, {"regions_s", m.seconds_regions},
                  {"fitting_s", m.seconds_fitting}};
    o["warnings"] = m.warnings;
    objects.push_back(o);
  }
  json report{{"command", options.command},
              {"source", options.source},
              {"microns_per_unit", s},
              {"objects", objects},
              {"reduced", result.objects.size() - failed},
              {"failed", failed},
              {"not_selected", result.not_selected.size()},
              {"wall_seconds", result.wall_seconds}};
  return report.dump(2) + "\n";
}

}  // namespace um::ops
