#include "ops/mesh_ops.h"

#include <nlohmann/json.hpp>

#include <cctype>
#include <chrono>
#include <iomanip>
#include <set>
#include <cstdio>
#include <sstream>

#include "algo/contour_reproduction.h"
#include "core/errors.h"
#include "ops/detail/report_json.h"
#include "ops/reconstruct.h"

namespace um::ops {

namespace fs = std::filesystem;

void write_mesh_file(const std::vector<NamedMesh>& meshes, const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  if (ext == ".obj") {
    std::vector<const NamedMesh*> ms;
    for (const auto& m : meshes) ms.push_back(&m);
    write_obj(ms, path);
    return;
  }
  if (ext != ".off" && ext != ".ply" && ext != ".stl")
    throw InvalidInput(path.string(), 0, "unknown mesh format '" + ext + "'", "name the output .obj, .off, .ply or .stl");
  if (meshes.size() != 1)
    throw InvalidInput(path.string(), 0,
                       std::to_string(meshes.size()) + " objects cannot go into one " + ext + " file",
                       "name the output .obj: it keeps one group per object");
  if (ext == ".off") write_off(meshes[0], path);
  else if (ext == ".ply") write_ply(meshes[0], path);
  else write_stl(meshes[0], path);
}

fs::path report_path_for(const fs::path& output, const std::string& what) {
  return output.parent_path() / (output.stem().string() + "." + what + ".json");
}

std::vector<NamedMesh> repair_meshes(const std::vector<NamedMesh>& meshes, const RepairOptions& options,
                                     std::vector<RepairedObject>& reports, Progress& progress) {
  std::vector<NamedMesh> out;
  reports.clear();
  progress.set_total_weight(static_cast<double>(std::max<std::size_t>(1, meshes.size())));
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    progress.begin_stage("repairing " + meshes[i].name, 1);
    Progress inner;
    inner.follow_cancellation_of(&progress);
    RepairedObject r;
    r.name = meshes[i].name;
    out.push_back({meshes[i].name, repair_mesh(meshes[i].mesh, options, r.report, inner)});
    reports.push_back(std::move(r));
    progress.advance(1);
  }
  return out;
}

nlohmann::ordered_json detail::certificate_json(const MeshCertificate& c) {
  nlohmann::ordered_json j;
  j["ok"] = c.ok();
  j["triangles"] = c.triangles;
  j["vertices"] = c.vertices;
  j["components"] = c.components;
  j["closed"] = c.closed;
  j["manifold"] = c.manifold;
  j["oriented_outward"] = c.oriented_outward;
  j["boundary_edges"] = c.boundary_edges;
  j["non_manifold_edges"] = c.non_manifold_edges;
  j["non_manifold_vertices"] = c.non_manifold_vertices;
  j["self_intersecting_pairs"] = c.self_intersecting_pairs;
  j["degenerate_triangles"] = c.degenerate_triangles;
  if (c.closed && c.manifold) j["genus"] = c.genus;
  j["area"] = c.area;
  j["volume"] = c.volume;
  j["problems"] = c.problems;
  return j;
}

using detail::certificate_json;

std::string repair_json(const std::vector<RepairedObject>& reports, const std::string& command) {
  nlohmann::ordered_json root;
  root["command"] = command;
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const auto& o : reports) {
    const RepairReport& r = o.report;
    nlohmann::ordered_json j;
    j["object"] = o.name;
    j["ok"] = r.ok();
    j["before"] = certificate_json(r.before);
    j["after"] = certificate_json(r.after);
    j["merge_distance"] = r.merge_distance;
    j["vertices_welded"] = r.vertices_welded;
    j["collapsed_triangles_removed"] = r.collapsed_triangles_removed;
    j["degenerate_triangles_removed"] = r.degenerate_triangles_removed;
    j["duplicate_triangles_removed"] = r.duplicate_triangles_removed;
    j["vertices_split"] = r.vertices_split;
    j["triangles_reoriented"] = r.triangles_reoriented;
    j["self_intersecting_pairs_found"] = r.self_intersecting_pairs_found;
    j["self_intersection_rounds"] = r.self_intersection_rounds;
    j["holes_found"] = r.holes_found;
    j["holes_filled"] = r.holes_filled;
    j["hole_triangles_added"] = r.hole_triangles_added;
    j["holes_not_faired"] = r.holes_not_faired;
    j["flat_components_removed"] = r.flat_components_removed;
    j["actions"] = r.actions;
    j["remaining"] = r.remaining;
    arr.push_back(std::move(j));
  }
  root["objects"] = std::move(arr);
  return root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string repair_summary(const std::vector<RepairedObject>& reports) {
  std::ostringstream s;
  for (const auto& o : reports) {
    const RepairReport& r = o.report;
    s << (r.ok() ? "PASS " : "FAIL ") << o.name << ": " << r.before.triangles << " -> " << r.after.triangles
      << " triangles; before: " << (r.before.ok() ? "certified" : "not certified") << " (" << r.before.boundary_edges
      << " boundary edges, " << r.before.non_manifold_vertices + r.before.non_manifold_edges
      << " non-manifold vertices/edges, " << r.before.self_intersecting_pairs << " self-intersecting pairs)\n";
    if (r.actions.empty()) s << "  nothing to do\n";
    for (const auto& a : r.actions) s << "  " << a << "\n";
    for (const auto& a : r.remaining) s << "  remaining: " << a << "\n";
    if (!r.ok())
      for (const auto& p : r.after.problems) s << "  problem: " << p << "\n";
  }
  return s.str();
}

bool ImproveRun::ok() const {
  for (const auto& o : objects)
    if (!o.certificate.ok()) return false;
  return !forest_checked || forest.ok();
}

std::vector<NamedMesh> improve_run(const std::vector<NamedMesh>& meshes, const ImproveOptions& options,
                                   const Series* series, ImproveRun& run, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  run = ImproveRun{};
  run.delta = options.delta;
  progress.set_total_weight(10);
  progress.begin_stage("improving", 8);
  std::vector<const SurfaceMesh*> inputs;
  for (const auto& m : meshes) inputs.push_back(&m.mesh);
  std::vector<ImprovedObject> stats;
  Progress inner;
  inner.follow_cancellation_of(&progress);
  struct Forward : Progress {
    Progress* outer = nullptr;
    void report(const std::string&, double overall) override { outer->advance(overall); }
  } forward;
  forward.outer = &progress;
  forward.follow_cancellation_of(&progress);
  std::vector<SurfaceMesh> results = improve_meshes(inputs, options, stats, forward);
  std::set<std::string> traced;  // objects of the series with a closed contour
  if (series)
    for (const Section& sec : series->sections)
      for (const Contour& c : sec.contours)
        if (c.closed) traced.insert(c.name);
  std::vector<NamedMesh> out;
  progress.begin_stage("certifying", 2);
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    ImprovedMesh im;
    im.name = meshes[i].name;
    im.stats = stats[i];
    im.certificate = certify_mesh(results[i], inner);
    if (series) {
      if (traced.count(meshes[i].name)) {
        const ContourReproduction rep = check_contour_reproduction(results[i], *series, meshes[i].name, {}, inner);
        im.contours_checked = true;
        im.contour_deviation = rep.max_deviation;
        im.contour_deviation_section = rep.worst_section;
      }
    }
    run.objects.push_back(std::move(im));
    out.push_back({meshes[i].name, std::move(results[i])});
    progress.advance(double(i + 1) / (meshes.size() + 1));
  }
  if (options.delta >= 0 && out.size() > 1) {
    std::vector<const SurfaceMesh*> ms;
    for (const auto& m : out) ms.push_back(&m.mesh);
    run.forest = certify_forest(ms, options.delta, inner);
    run.forest_checked = true;
  }
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::string improve_json(const ImproveRun& run, const std::string& command) {
  nlohmann::ordered_json root;
  root["command"] = command;
  root["ok"] = run.ok();
  root["delta"] = run.delta;
  root["wall_seconds"] = run.wall_seconds;
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  std::vector<std::string> names;
  for (const auto& o : run.objects) {
    const ImprovedObject& s = o.stats;
    names.push_back(o.name);
    nlohmann::ordered_json j;
    j["object"] = o.name;
    j["ok"] = o.certificate.ok();
    j["improved"] = s.improved;
    if (!s.skipped.empty()) j["skipped"] = s.skipped;
    j["triangles_before"] = s.triangles_before;
    j["triangles_after"] = s.triangles_after;
    j["collapses"] = s.collapses;
    j["collapses_refused"] = s.collapses_refused;
    j["flips"] = s.flips;
    j["flips_refused"] = s.flips_refused;
    j["moves"] = s.moves;
    j["moves_refused"] = s.moves_refused;
    j["hausdorff"] = s.hausdorff;
    j["area_before"] = s.area_before;
    j["area_after"] = s.area_after;
    j["volume_before"] = s.volume_before;
    j["volume_after"] = s.volume_after;
    j["seconds"] = s.seconds;
    j["quality_before"] = nlohmann::ordered_json::parse(quality_json(s.quality_before));
    j["quality_after"] = nlohmann::ordered_json::parse(quality_json(s.quality_after));
    j["certificate"] = certificate_json(o.certificate);
    if (o.contours_checked) {
      j["contour_deviation"] = o.contour_deviation;
      j["contour_deviation_section"] = o.contour_deviation_section;
    }
    arr.push_back(std::move(j));
  }
  root["objects"] = std::move(arr);
  if (run.forest_checked) root["forest"] = nlohmann::ordered_json::parse(forest_json(run.forest, names));
  return root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string improve_summary(const ImproveRun& run) {
  std::ostringstream s;
  s << std::setprecision(4);
  for (const auto& o : run.objects) {
    const ImprovedObject& st = o.stats;
    s << (o.certificate.ok() ? "PASS " : "FAIL ") << o.name << ": ";
    if (!st.improved) {
      s << "left as it was: " << st.skipped << "\n";
      continue;
    }
    s << st.triangles_before << " -> " << st.triangles_after << " triangles; min angle " << st.quality_before.min_angle_deg
      << " -> " << st.quality_after.min_angle_deg << " deg, mean min angle " << st.quality_before.mean_min_angle_deg
      << " -> " << st.quality_after.mean_min_angle_deg << ", Q mean " << st.quality_before.q_mean << " -> "
      << st.quality_after.q_mean << "; Hausdorff " << st.hausdorff << "; volume " << st.volume_before << " -> "
      << st.volume_after;
    if (o.contours_checked) s << "; contours within " << o.contour_deviation;
    s << "\n  " << st.collapses << " collapses (" << st.collapses_refused << " refused), " << st.flips << " flips ("
      << st.flips_refused << " refused), " << st.moves << " moves (" << st.moves_refused << " refused); " << st.seconds
      << " s\n";
    for (const auto& p : o.certificate.problems) s << "  problem: " << p << "\n";
  }
  if (run.forest_checked) s << forest_summary(run.forest) << "\n";
  return s.str();
}

std::string quality_table_json(const std::vector<NamedMesh>& meshes) {
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const auto& m : meshes) {
    nlohmann::ordered_json j;
    j["object"] = m.name;
    j["triangles"] = m.mesh.num_triangles();
    j["vertices"] = m.mesh.num_vertices();
    const nlohmann::ordered_json q = nlohmann::ordered_json::parse(quality_json(measure_quality(m.mesh)));
    for (auto it = q.begin(); it != q.end(); ++it) j[it.key()] = it.value();
    arr.push_back(std::move(j));
  }
  return arr.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string quality_table_text(const std::vector<NamedMesh>& meshes) {
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-24s %9s %8s %9s %8s %9s %7s %7s %8s %8s %6s\n", "object", "triangles",
                "min-ang", "mean-min", "max-ang", "mean-max", "Q-min", "Q-mean", "ratio-md", "ratio-mx", "<=2");
  s << line;
  for (const auto& m : meshes) {
    const MeshQuality q = measure_quality(m.mesh);
    std::string name = m.name.size() > 24 ? m.name.substr(0, 21) + "..." : m.name;
    std::snprintf(line, sizeof line, "%-24s %9zu %8.3f %9.3f %8.3f %9.3f %7.4f %7.4f %8.4f %8.3g %5.1f%%\n",
                  name.c_str(), m.mesh.num_triangles(), q.min_angle_deg, q.mean_min_angle_deg, q.max_angle_deg,
                  q.mean_max_angle_deg, q.q_min, q.q_mean, q.ratio_median, q.ratio_max,
                  100 * q.fraction_ratio_at_most[1]);
    s << line;
    if (q.degenerate) s << "  " << q.degenerate << " degenerate triangle(s) left out\n";
  }
  return s.str();
}

bool RemeshRun::ok() const {
  for (const RemeshedObject& o : objects)
    if (!o.certificate.ok() || (!o.rolled_back && o.result.quality.errors > 0)) return false;
  return !forest_checked || forest.ok();
}

std::vector<NamedMesh> remesh_run(const std::vector<NamedMesh>& meshes, const RemeshOptions& options, double delta,
                                  RemeshRun& run, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  run = RemeshRun{};
  run.options = options;
  run.delta = delta;
  std::vector<double> area(meshes.size());
  double total = 0;
  for (std::size_t i = 0; i < meshes.size(); ++i) total += area[i] = meshes[i].mesh.area();
  std::vector<NamedMesh> out;
  progress.set_total_weight(static_cast<double>(meshes.size()) + 1);
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    progress.begin_stage("remeshing " + meshes[i].name, 1);
    RemeshedObject o;
    o.name = meshes[i].name;
    o.samples = meshes.size() == 1 ? options.samples
                                   : std::max<std::size_t>(8, static_cast<std::size_t>(std::llround(
                                                                  static_cast<double>(options.samples) * area[i] / total)));
    RemeshOptions mine = options;
    mine.samples = o.samples;
    Progress inner;
    inner.follow_cancellation_of(&progress);
    try {
      o.result = remesh(meshes[i].mesh, mine, inner);
    } catch (const InvalidInput& e) {
      throw InvalidInput("", 0, "object '" + meshes[i].name + "': " + e.what());
    }
    o.input_quality = measure_quality(meshes[i].mesh);
    o.certificate = o.result.certificate;
    out.push_back({o.name, o.result.mesh});
    run.objects.push_back(std::move(o));
  }
  progress.begin_stage("forest certificate", 1);
  if (delta >= 0 && out.size() > 1) {
    std::vector<const SurfaceMesh*> ms;
    for (const NamedMesh& m : out) ms.push_back(&m.mesh);
    Progress inner;
    inner.follow_cancellation_of(&progress);
    run.forest = certify_forest(ms, delta, inner);
    run.forest_checked = true;
    // An object whose new surface meets another or comes closer than delta is rolled back
    // to its input surface (both of a pair), and the forest is certified again.
    if (!run.forest.ok()) {
      std::vector<char> back(out.size(), 0);
      for (const ForestPair& pair : run.forest.failing) back[pair.a] = back[pair.b] = 1;
      for (std::size_t i = 0; i < out.size(); ++i) {
        if (!back[i]) continue;
        out[i].mesh = meshes[i].mesh;
        RemeshedObject& o = run.objects[i];
        o.rolled_back = true;
        o.certificate = certify_mesh(out[i].mesh, inner);
      }
      run.forest = certify_forest(ms, delta, inner);
    }
  }
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::string remesh_json(const RemeshRun& run, const std::string& command) {
  nlohmann::ordered_json root;
  root["command"] = command;
  root["method"] = remesh_method_name(run.options.method);
  root["samples"] = run.options.samples;
  root["seed"] = run.options.seed;
  root["lloyd_iterations"] = run.options.lloyd_iterations;
  root["lbfgs_iterations"] = run.options.lbfgs_iterations;
  root["ok"] = run.ok();
  root["wall_seconds"] = run.wall_seconds;
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const RemeshedObject& o : run.objects) {
    const RemeshResult& r = o.result;
    const RemeshQuality& q = r.quality;
    nlohmann::ordered_json j;
    j["object"] = o.name;
    j["samples"] = o.samples;
    j["vertices"] = q.vertices;
    j["triangles"] = q.triangles;
    j["errors"] = q.errors;
    j["non_manifold_edges"] = q.nonmanifold_edges;
    j["non_manifold_vertices"] = q.nonmanifold_vertices;
    j["h_mean"] = q.h_mean;
    j["h_rms"] = q.h_rms;
    j["h_max"] = q.h_max;
    j["distance_samples"] = q.distance_samples;
    j["q_min"] = q.q_min;
    j["q_mean"] = q.q_mean;
    j["min_angle_deg"] = q.min_angle_deg;
    j["mean_min_angle_deg"] = q.mean_min_angle_deg;
    j["input"] = {{"triangles", o.input_quality.triangles},
                  {"q_min", o.input_quality.q_min},
                  {"q_mean", o.input_quality.q_mean},
                  {"min_angle_deg", o.input_quality.min_angle_deg},
                  {"mean_min_angle_deg", o.input_quality.mean_min_angle_deg}};
    if (run.options.method != RemeshMethod::isotropic) {
      j["cvt"] = {{"energy_initial", r.cvt.energy_initial},
                  {"energy_final", r.cvt.energy_final},
                  {"lloyd_iterations", r.cvt.lloyd_done},
                  {"lbfgs_iterations", r.cvt.lbfgs_done},
                  {"evaluations", r.cvt.evaluations},
                  {"cells_not_disks", r.cvt.topology.cells_not_disks.size()},
                  {"empty_cells", r.cvt.topology.empty_cells},
                  {"repeated_triangles", r.cvt.topology.repeated_triangles},
                  {"cancelled_triangles", r.cvt.topology.cancelled_triangles},
                  {"seeds_added", r.cvt.seeds_added},
                  {"topology_rounds", r.cvt.topology_rounds_done}};
      if (run.options.method == RemeshMethod::kcvt)
        j["segmentation"] = {{"regions", r.regions},
                             {"incompatible_pairs", r.incompatible_pairs},
                             {"stitch_triangles", r.cvt.topology.stitch_triangles},
                             {"junctions", r.cvt.topology.junctions},
                             {"connector_triangles", r.cvt.topology.junction_triangles},
                             {"degenerate_connectors", r.cvt.topology.degenerate_triangles},
                             {"seconds", r.segmentation_seconds}};
    } else {
      j["edge_length"] = r.edge_length;
    }
    j["seconds"] = {{"density", r.density_seconds},
                    {"segmentation", r.segmentation_seconds},
                    {"remesh", r.remesh_seconds},
                    {"measure", r.measure_seconds}};
    j["self_intersections_repaired"] = r.self_intersections_repaired;
    j["repair_actions"] = r.repair_actions;
    j["components_kept"] = r.components_kept;
    j["seeds_added_for_components"] = r.seeds_added_for_components;
    j["certificate"] = certificate_json(o.certificate);
    if (run.forest_checked) j["rolled_back"] = o.rolled_back;
    arr.push_back(std::move(j));
  }
  root["objects"] = std::move(arr);
  if (run.forest_checked) {
    std::vector<std::string> names;
    for (const RemeshedObject& o : run.objects) names.push_back(o.name);
    root["forest"] = nlohmann::ordered_json::parse(forest_json(run.forest, names));
  }
  return root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string remesh_summary(const RemeshRun& run) {
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-20s %-9s %7s %7s %6s %8s %8s %6s %6s %6s %6s %5s %7s\n", "object", "method", "samples",
                "tris", "errors", "Hmean*1e3", "Hrms*1e3", "Qmin", "Qave", "θmin", "θminav", "!disk", "seconds");
  s << line;
  for (const RemeshedObject& o : run.objects) {
    const RemeshQuality& q = o.result.quality;
    std::string name = o.name.size() > 20 ? o.name.substr(0, 17) + "..." : o.name;
    std::snprintf(line, sizeof line, "%-20s %-9s %7zu %7zu %6zu %8.3f %8.3f %6.3f %6.3f %6.1f %6.1f %5zu %7.2f\n", name.c_str(),
                  remesh_method_name(run.options.method), o.samples, q.triangles, q.errors, 1e3 * q.h_mean, 1e3 * q.h_rms,
                  q.q_min, q.q_mean, q.min_angle_deg, q.mean_min_angle_deg, o.result.cvt.topology.cells_not_disks.size(),
                  o.result.density_seconds + o.result.segmentation_seconds + o.result.remesh_seconds);
    s << line;
    if (run.options.method == RemeshMethod::kcvt)
      s << "  " << o.result.regions << " regions (" << o.result.incompatible_pairs << " incompatible triangle pairs), "
        << o.result.cvt.topology.stitch_triangles << " stitches, " << o.result.cvt.topology.junctions << " junctions\n";
    if (o.result.components_kept > 0)
      s << "  " << o.result.components_kept
        << " component(s) kept as they were (too few vertices for a remesh of their own at this count)\n";
    if (o.result.self_intersections_repaired > 0)
      s << "  " << o.result.self_intersections_repaired
        << " self-intersecting triangle pair(s) repaired (cut out with a ring around them, the hole re-filled)\n";
    if (!o.certificate.ok())
      s << "  FAIL " << o.name << ": " << (o.certificate.problems.empty() ? "not certified" : o.certificate.problems.front())
        << "\n";
  }
  if (run.forest_checked) {
    s << "forest (delta " << run.delta << "): " << (run.forest.ok() ? "PASS" : "FAIL");
    std::vector<std::string> back;
    for (const RemeshedObject& o : run.objects)
      if (o.rolled_back) back.push_back(o.name);
    if (!back.empty()) {
      s << "; " << back.size() << " object(s) kept their input surface (the remesh came closer than delta to a "
        << "neighbour):";
      for (std::size_t k = 0; k < back.size() && k < 10; ++k) s << " " << back[k];
      if (back.size() > 10) s << " ...";
    }
    if (!run.forest.ok()) s << "; still failing: " << run.forest.failing.size() << " pair(s) (the input was not a certified forest)";
    s << "\n";
  }
  return s.str();
}

}  // namespace um::ops
