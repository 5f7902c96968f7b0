#include "ops/reconstruct.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "algo/predicates.h"
#include "core/memory.h"
#include "core/parallel.h"
#include "core/errors.h"

namespace um::ops {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

ReconstructOptions forest_options(double delta, double margin) {
  if (!(margin >= 0) || !std::isfinite(margin))
    throw InvalidInput("", 0, "the curation margin must be zero or positive (got " + std::to_string(margin) + ")",
                       "e.g. 0.5: contours curated 1.5 delta apart");
  ReconstructOptions o;
  CurationOptions c;
  c.delta = delta * (1 + margin);
  o.curation = c;
  o.separation_delta = delta;
  return o;
}

std::function<bool(const std::string&)> object_filter(const ReconstructOptions& options) {
  if (options.objects_regex.empty()) return [](const std::string&) { return true; };
  try {
    auto re = std::make_shared<const std::regex>(options.objects_regex, std::regex::ECMAScript);
    return [re](const std::string& name) { return std::regex_search(name, *re); };
  } catch (const std::regex_error& e) {
    throw InvalidInput("", 0, "--objects '" + options.objects_regex + "' is not a valid regular expression",
                       e.what());
  }
}

Series select(const Series& series, const ReconstructOptions& options) {
  const auto wanted = object_filter(options);
  Series out = series;
  out.sections.clear();
  for (const Section& s : series.sections) {
    if (options.first_section && s.index < *options.first_section) continue;
    if (options.last_section && s.index > *options.last_section) continue;
    out.sections.push_back(s);
  }
  std::set<std::string> keep;
  for (const Section& s : out.sections)
    for (const Contour& c : s.contours) {
      if (!c.closed || keep.count(c.name)) continue;
      if (!wanted(c.name)) continue;
      if (options.window && !ring_meets_box(c.points, *options.window)) continue;
      keep.insert(c.name);
    }
  for (Section& s : out.sections) {
    std::vector<Contour> kept;
    for (Contour& c : s.contours)
      if (c.closed && keep.count(c.name)) kept.push_back(std::move(c));
    s.contours = std::move(kept);
  }
  return out;
}

Series select_and_curate(const Series& series, const ReconstructOptions& options, ReconstructResult& result,
                         Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Series chosen = select(series, options);
  result.sections_used = chosen.sections.size();
  result.select_seconds = seconds_since(t0);
  if (options.curation) {
    auto tc = std::chrono::steady_clock::now();
    CurationOptions co = *options.curation;
    co.threads = options.threads;
    Progress inner;
    inner.follow_cancellation_of(&progress);
    progress.begin_stage("Curating contours", 0.2);
    result.curation = curate(chosen, co, inner);
    chosen = result.curation->series;
    result.curate_seconds = seconds_since(tc);
  }
  return chosen;
}

void certify_object(ObjectReport& r, const Series& series, const SectionOutlines& outlines, Progress& progress) {
  Progress inner;
  inner.follow_cancellation_of(&progress);
  const auto t0 = std::chrono::steady_clock::now();
  r.certificate = certify_mesh(r.tiled.mesh, inner);
  r.reproduction = check_contour_reproduction(r.tiled.mesh, series, outlines, {}, inner);
  r.quality = measure_quality(r.tiled.mesh);
  r.certify_seconds = seconds_since(t0);
}

void certify_object(ObjectReport& r, const Series& series, const SectionOutlines& outlines, const WeldedPieces& pieces,
                    Progress& progress) {
  Progress inner;
  inner.follow_cancellation_of(&progress);
  const auto t0 = std::chrono::steady_clock::now();
  r.certificate = certify_mesh(pieces, inner);
  r.reproduction = check_contour_reproduction(pieces, series, outlines, {}, inner);
  r.quality = measure_quality(pieces);
  r.certify_seconds = seconds_since(t0);
}

std::vector<std::string> object_names(const Series& series) {
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (const Section& s : series.sections)
    for (const Contour& c : s.contours)
      if (seen.insert(c.name).second) names.push_back(c.name);
  return names;
}

ReconstructResult reconstruct(const Series& series, const ReconstructOptions& options, Progress& progress) {
  ReconstructResult result;
  auto t0 = std::chrono::steady_clock::now();
  progress.set_total_weight((options.curation ? 1.2 : 1.0) + (options.separation_delta > 0 ? 0.6 : 0.0));
  const Series chosen = select_and_curate(series, options, result, progress);
  const std::vector<std::string> names = object_names(chosen);
  // Names that differ only by blanks, found once (not per pair of objects).
  std::map<std::string, std::vector<std::string>> by_trimmed;
  for (const std::string& n : names) by_trimmed[trim_blanks(n)].push_back(n);

  // Objects are independent: workers take them in turn and each result goes to its own slot,
  // so the output is the same, byte for byte, whatever the number of threads.
  std::vector<ObjectReport> reports(names.size());
  const std::size_t threads = parallel_threads(names.size(), options.threads);
  progress.begin_stage("Reconstructing " + std::to_string(names.size()) + " objects", 1.0);
  const bool separate = options.separation_delta > 0;
  std::vector<SectionOutlines> kept_outlines(separate ? names.size() : 0);
  auto certify_one = [&](std::size_t k, const SectionOutlines& outlines) {
    if (options.certify && !reports[k].tiled.failed) certify_object(reports[k], chosen, outlines, progress);
  };
  auto reconstruct_one = [&](std::size_t k) {
    const std::string& name = names[k];
    ObjectReport& r = reports[k];
    r.name = name;
    Progress inner;  // per-object stages are not shown; cancelling the run cancels them
    inner.follow_cancellation_of(&progress);
    auto t1 = std::chrono::steady_clock::now();
    SectionOutlines outlines = clean_outlines(chosen, name);  // for the tiler and the check
    r.tiled = tile_object(chosen, name, outlines, options.tiler, inner);
    for (const std::string& other : by_trimmed[trim_blanks(name)])
      if (other != name)
        r.tiled.warnings.push_back("another object, '" + other +
                                   "', has the same name but for blanks; the two are reconstructed "
                                   "separately (rename one to merge them)");
    r.tile_seconds = seconds_since(t1);
    if (separate) kept_outlines[k] = std::move(outlines);  // certified after the separation
    else certify_one(k, outlines);
  };
  parallel_for(names.size(), threads, reconstruct_one, progress);
  progress.throw_if_cancelled();
  if (separate) {
    // All objects together: moved apart along z, then each certified.
    std::vector<SurfaceMesh> meshes;
    std::vector<std::size_t> slot;
    for (std::size_t k = 0; k < reports.size(); ++k)
      if (!reports[k].tiled.failed) {
        meshes.push_back(std::move(reports[k].tiled.mesh));
        slot.push_back(k);
      }
    SeparationOptions so;
    so.delta = options.separation_delta;
    so.threads = options.threads;
    for (const Section& s : chosen.sections) so.planes.push_back(s.z);
    Progress inner;
    inner.follow_cancellation_of(&progress);
    progress.begin_stage("Separating objects along z", 0.3);
    result.separation = separate_forest(meshes, so, inner);
    for (std::size_t i = 0; i < slot.size(); ++i) reports[slot[i]].tiled.mesh = std::move(meshes[i]);
    progress.begin_stage("Certifying " + std::to_string(names.size()) + " objects", 0.3);
    parallel_for(names.size(), threads, [&](std::size_t k) { certify_one(k, kept_outlines[k]); }, progress);
    progress.throw_if_cancelled();
  }
  for (ObjectReport& r : reports) {
    result.tile_seconds += r.tile_seconds;
    result.certify_seconds += r.certify_seconds;
    result.objects.push_back(std::move(r));
  }
  result.wall_seconds = seconds_since(t0);
  result.threads = threads;
  return result;
}

std::string report_json(const Series& series, const ReconstructResult& result, const ForestCertificate* forest,
                        double forest_seconds) {
  using json = nlohmann::ordered_json;
  json j;
  j["series"] = series.source_path;
  j["units"] = series.units;
  j["z_rule"] = series.z_rule;
  j["sections"] = result.sections_used;
  if (result.curation) {
    const CurationResult& c = *result.curation;
    j["curation"] = {{"delta", c.delta}, {"close_pairs_before", c.close_pairs},
                     {"overlapping_pairs_before", c.overlapping_pairs},
                     {"nested_pairs", c.nested_pairs},
                     {"objects_changed_on_sections", c.changes.size()},
                     {"area_removed", c.area_removed},
                     {"objects_removed", c.objects_removed},
                     {"close_pairs_after", c.remaining.size()},
                     {"ok", c.remaining.empty()},
                     {"details", "curation.json"}};
  }
  if (result.separation) {
    const SeparationReport& sp = *result.separation;
    j["separation"] = json::parse(separation_json(sp));
  }
  json objs = json::array();
  std::size_t ok = 0, failed = 0, triangles = 0;
  for (const ObjectReport& r : result.objects) {
    const MeshCertificate& c = r.certificate;
    json o;
    o["name"] = r.name;
    o["failed"] = r.tiled.failed;
    if (r.tiled.failed) o["failure"] = r.tiled.failure;
    const MeshFigures f = r.figures();
    o["triangles"] = f.triangles;
    o["vertices"] = f.vertices;
    o["area"] = f.area;
    o["volume"] = f.volume;
    o["genus"] = c.genus;
    o["components"] = c.components;
    o["closed"] = c.closed;
    o["manifold"] = c.manifold;
    o["oriented"] = c.oriented_outward;
    o["self_intersection_free"] = c.self_intersection_free;
    o["min_angle_deg"] = c.min_angle_deg;
    o["quality"] = json::parse(quality_json(r.quality));
    o["contours_reproduced"] = !r.tiled.failed && r.reproduction.ok();
    o["contour_deviation"] = r.reproduction.max_deviation;
    o["contour_deviation_section"] = r.reproduction.worst_section;
    o["ok"] = r.certified();
    o["slabs"] = r.tiled.slabs;
    o["caps"] = r.tiled.caps;
    o["warnings"] = r.tiled.warnings;
    json problems = c.problems;
    for (const std::string& p : r.reproduction.problems) problems.push_back(p);
    o["problems"] = problems;
    o["seconds"] = {{"tile", r.tile_seconds}, {"certify", r.certify_seconds}};
    (o["ok"].get<bool>() ? ok : failed)++;
    triangles += f.triangles;
    objs.push_back(o);
  }
  j["summary"] = {{"objects", result.objects.size()}, {"ok", ok}, {"failed", failed}, {"triangles", triangles}};
  j["seconds"] = {{"select", result.select_seconds}, {"curation", result.curate_seconds},
                  {"separation", result.separation ? result.separation->seconds : 0.0},
                  {"tile", result.tile_seconds}, {"certify", result.certify_seconds},
                  {"wall", result.wall_seconds}};
  if (forest) {
    j["seconds"]["forest_certificate"] = forest_seconds;
    j["forest"] = {{"delta", forest->delta},
                   {"verdict", forest->ok() ? "PASS" : "FAIL"},
                   {"objects", forest->objects},
                   {"intersecting_object_pairs", forest->intersecting_object_pairs},
                   {"pairs_below_delta", forest->pairs_below_delta},
                   {"details", "certificate.json"}};
  }
  j["threads"] = result.threads;
  j["peak_memory_bytes"] = peak_memory_bytes();
  j["objects"] = objs;
  return j.dump(2, ' ', false, json::error_handler_t::replace);
}

ReconstructedForest certify_reconstructed_forest(const ReconstructResult& result, double delta, Progress& progress) {
  ReconstructedForest out;
  std::vector<const SurfaceMesh*> meshes;
  for (const ObjectReport& o : result.objects)
    if (!o.tiled.failed) {
      meshes.push_back(&o.tiled.mesh);
      out.names.push_back(o.name);
    }
  out.certificate = certify_forest(meshes, delta, progress);
  return out;
}

std::string forest_json(const ForestCertificate& c, const std::vector<std::string>& names) {
  using json = nlohmann::ordered_json;
  json j;
  j["delta"] = c.delta;
  j["verdict"] = c.ok() ? "PASS" : "FAIL";
  j["objects"] = c.objects;
  j["neighbouring_pairs"] = c.neighbouring_pairs;
  j["intersecting_object_pairs"] = c.intersecting_object_pairs;
  j["intersecting_triangle_pairs"] = c.intersecting_triangle_pairs;
  j["pairs_below_delta"] = c.pairs_below_delta;
  if (std::isfinite(c.min_gap)) j["min_gap"] = c.min_gap;
  else j["min_gap"] = nullptr;  // no pair closer than delta
  json pairs = json::array();
  for (const ForestPair& p : c.failing) {
    json o;
    o["a"] = p.a < names.size() ? names[p.a] : std::to_string(p.a);
    o["b"] = p.b < names.size() ? names[p.b] : std::to_string(p.b);
    o["intersecting_triangle_pairs"] = p.intersecting_pairs;
    o["min_gap"] = p.min_gap;
    pairs.push_back(o);
  }
  j["failing_pairs"] = pairs;
  return j.dump(2, ' ', false, json::error_handler_t::replace);
}

std::string forest_summary(const ForestCertificate& c) {
  std::ostringstream o;
  o.precision(6);
  o << "forest (delta " << c.delta << "): " << (c.ok() ? "PASS" : "FAIL") << "; " << c.objects << " objects, "
    << c.neighbouring_pairs << " neighbouring pairs, " << c.intersecting_object_pairs << " intersecting ("
    << c.intersecting_triangle_pairs << " triangle pairs), " << c.pairs_below_delta << " closer than delta; min gap ";
  if (std::isfinite(c.min_gap)) o << c.min_gap;
  else o << ">= delta";
  return o.str();
}

std::string separation_json(const SeparationReport& sp) {
  nlohmann::ordered_json j = {{"zone_triangle_pairs", sp.zone_pairs}, {"cross_plane_pairs", sp.cross_plane_pairs},
                              {"moves_undone", sp.moves_undone}, {"vertices_lowered", sp.vertices_lowered},
                              {"vertices_raised", sp.vertices_raised}, {"edges_split", sp.edges_split},
                              {"held_triangles", sp.held_triangles}, {"thin_slabs", sp.thin_slabs},
                              {"largest_move", sp.largest_move}, {"seconds", sp.seconds}, {"warnings", sp.warnings}};
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string quality_json(const MeshQuality& q) {
  nlohmann::ordered_json j;
  j["min_angle_deg"] = q.min_angle_deg;
  j["mean_min_angle_deg"] = q.mean_min_angle_deg;
  j["max_angle_deg"] = q.max_angle_deg;
  j["mean_max_angle_deg"] = q.mean_max_angle_deg;
  j["q_min"] = q.q_min;
  j["q_mean"] = q.q_mean;
  j["ratio_max"] = q.ratio_max;
  j["ratio_mean"] = q.ratio_mean;
  j["ratio_median"] = q.ratio_median;
  for (std::size_t k = 0; k < MeshQuality::kRatioMarks.size(); ++k) {
    char key[48];
    std::snprintf(key, sizeof key, "fraction_ratio_at_most_%g", MeshQuality::kRatioMarks[k]);
    j[key] = q.fraction_ratio_at_most[k];
  }
  j["degenerate"] = q.degenerate;
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string trim_blanks(const std::string& t) {
  const auto b = t.find_first_not_of(" \t"), e = t.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"") == std::string::npos) return text;
  std::string q = "\"";
  for (char ch : text) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string report_csv(const ReconstructResult& result) {
  std::ostringstream o;
  o.precision(12);
  o << "name,ok,failed,triangles,area,volume,genus,components,closed,manifold,oriented,self_intersection_free,contours_reproduced,contour_deviation,min_angle_deg,mean_min_angle_deg,q_min,q_mean,ratio_median,warnings\n";
  for (const ObjectReport& r : result.objects) {
    const MeshCertificate& c = r.certificate;
    const MeshFigures f = r.figures();
    o << csv_field(r.name) << ',' << r.certified() << ',' << r.tiled.failed << ',' << f.triangles
      << ',' << f.area << ',' << f.volume << ',' << c.genus << ','
      << c.components << ',' << c.closed << ',' << c.manifold << ',' << c.oriented_outward << ','
      << c.self_intersection_free << ',' << r.reproduction.ok() << ',' << r.reproduction.max_deviation << ','
      << r.quality.min_angle_deg << ',' << r.quality.mean_min_angle_deg << ',' << r.quality.q_min << ','
      << r.quality.q_mean << ',' << r.quality.ratio_median << ',' << r.tiled.warnings.size() << '\n';
  }
  return o.str();
}

}  // namespace um::ops
