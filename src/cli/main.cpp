// ultramesh-cli: the headless front end of the engine.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <iomanip>
#include <iostream>
#include <new>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "algo/geodesic_patch.h"
#include "algo/contour_validity.h"
#include "algo/curation.h"
#include "algo/phantom.h"
#include "algo/contour_reproduction.h"
#include "algo/forest_certificate.h"
#include "algo/mesh_quality.h"
#include "algo/verify.h"
#include "cli/console_progress.h"
#include "core/errors.h"
#include "io/mdl_io.h"
#include "io/mesh_io.h"
#include "io/text_scan.h"
#include "io/readers.h"
#include "ops/cable.h"
#include "ops/curate.h"
#include "ops/export.h"
#include "ops/aligned_cells.h"
#include "ops/gvd.h"
#include "ops/info.h"
#include "ops/mesh_ops.h"
#include "ops/simulation_mesh.h"
#include "ops/volume.h"
#include "io/volume_io.h"
#include "cli/mpi_session.h"
#include "ops/blocks.h"
#include "ops/reconstruct.h"

namespace fs = std::filesystem;
using namespace um;

namespace {

struct Common {
  bool quiet = false;
  std::string hdf5_dataset;
  std::vector<double> voxel_size;
  LabelVolumeOptions label_options() const {
    LabelVolumeOptions o;
    o.hdf5_dataset = hdf5_dataset;
    if (voxel_size.size() == 3) o.default_voxel_size = {voxel_size[0], voxel_size[1], voxel_size[2]};
    return o;
  }
};

void add_input_options(CLI::App* cmd, Common& c) {
  cmd->add_option("--hdf5-dataset", c.hdf5_dataset, "Dataset of a label volume in an HDF5 file");
  cmd->add_option("--voxel-size", c.voxel_size,
                  "Voxel size x y z in microns, for label volumes whose file states none")
      ->expected(3);
}

/// "FIRST:LAST" (inclusive section numbers) into the options' section range.
void parse_sections(const std::string& text, ops::ReconstructOptions& o) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw InvalidInput("", 0, "--sections must be FIRST:LAST", "e.g. --sections 10:40");
  o.first_section = std::stoi(text.substr(0, colon));
  o.last_section = std::stoi(text.substr(colon + 1));
}


/// "X,Y,Z" (or "X,Y", z = 0) given to `option`, or InvalidInput saying what is wrong.
Vec3 parse_point(const std::string& text, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      v.push_back(std::stod(item));
    } catch (const std::exception&) {
      v.clear();
      break;
    }
  }
  if (v.size() != 2 && v.size() != 3)
    throw InvalidInput("", 0, option + " '" + text + "' is not X,Y,Z", "e.g. " + option + " 1.5,2,0.25");
  return Vec3{v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

std::string command_line(int argc, char** argv) {
  std::string c = "ultramesh-cli";
  for (int i = 1; i < argc; ++i) c += std::string(" ") + argv[i];
  return c;
}

/// The export options of the command line: the format, and for mdl ops::mdl_export_options.
ops::ExportOptions export_options(const std::string& format, bool single_file, double contact_distance,
                                  const std::string& units, double scale_override, const std::string& command) {
  if (format != "mdl") {
    if (contact_distance >= 0) throw InvalidInput("", 0, "--contact-distance needs --format mdl");
    if (scale_override > 0) throw InvalidInput("", 0, "--microns-per-unit needs --format mdl");
  }
  ops::ExportOptions eo = format == "mdl" ? ops::mdl_export_options(units, contact_distance, scale_override, command)
                                          : ops::ExportOptions{};
  eo.format = format;
  eo.single_file = single_file;
  return eo;
}

void print_export(const ops::ExportResult& w, const ops::ExportOptions& eo, const fs::path& dir) {
  for (const std::string& r : w.renamed) std::cerr << "note: renamed for " << eo.format << ": " << r << "\n";
  if (eo.format == "mdl") {
    std::cout << "MCell model in " << (dir / "Scene.main.mdl").string() << " (" << w.contacts.size()
              << " contact regions";
    if (eo.contact_distance > 0) std::cout << " within " << eo.contact_distance << ", listed in contacts.csv";
    std::cout << ")\n";
  }
}

/// The meshes of an INPUT that is a mesh file, or the certified surfaces of a series
/// (reconstructed first; objects whose surface does not certify are named on stderr and
/// skipped). `microns_per_unit` gets the input's unit in microns when it is not set (> 0):
/// .mesh files are in nanometres, series say their unit, other mesh files are taken as microns.
/// `objects_regex` selects the objects of a series, and of a mesh file when `filter_mesh_files`.
/// With `forest_delta` > 0 a series is reconstructed as a forest (curated and separated with
/// that gap); `tiled_series` then gets the contours that were tiled (the curated ones).
std::vector<NamedMesh> read_mesh_input(const std::string& input, const std::string& objects_regex, std::size_t threads,
                                       const Common& common, Progress& progress, double& microns_per_unit_out,
                                       bool filter_mesh_files = true, double forest_delta = 0,
                                       std::optional<Series>* tiled_series = nullptr) {
  static const std::set<std::string> mesh_exts{".obj", ".off", ".ply", ".stl", ".mesh", ".mdl"};
  std::string ext = fs::path(input).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::vector<NamedMesh> meshes;
  if (mesh_exts.count(ext)) {
    meshes = read_meshes(input);
    if (filter_mesh_files && !objects_regex.empty()) {
      const std::regex re(objects_regex, std::regex::ECMAScript);
      std::vector<NamedMesh> kept;
      for (auto& m : meshes)
        if (std::regex_search(m.name, re)) kept.push_back(std::move(m));
      meshes.swap(kept);
    }
    if (microns_per_unit_out <= 0) microns_per_unit_out = ext == ".mesh" ? 0.001 : 1.0;
    return meshes;
  }
  const Series s = read_any(input, progress, common.label_options());
  ops::ReconstructOptions ro = forest_delta > 0 ? ops::forest_options(forest_delta) : ops::ReconstructOptions{};
  ro.objects_regex = objects_regex;
  ro.threads = threads;
  const ops::ReconstructResult r = ops::reconstruct(s, ro, progress);
  if (tiled_series) *tiled_series = r.curation ? r.curation->series : s;
  for (const auto& o : r.objects) {
    if (o.certified()) meshes.push_back({o.name, o.tiled.mesh});
    else std::cerr << "object '" << o.name << "': skipped, its surface is not certified: " << o.first_problem() << "\n";
  }
  if (microns_per_unit_out <= 0) microns_per_unit_out = s.units.empty() ? 1.0 : microns_per_unit(s.units);
  if (microns_per_unit_out <= 0)
    throw InvalidInput(input, 0, "the series unit '" + s.units + "' cannot be converted to microns",
                       "give --microns-per-unit S");
  return meshes;
}

/// The meshes of several inputs (read_mesh_input on each, in order, one thread per object of a
/// series, each input's own unit), all objects together.
std::vector<NamedMesh> read_mesh_inputs(const std::vector<std::string>& inputs, const std::string& objects_regex,
                                        const Common& common, Progress& progress) {
  std::vector<NamedMesh> all;
  for (const std::string& in : inputs) {
    double scale = 0;
    for (auto& m : read_mesh_input(in, objects_regex, 0, common, progress, scale)) all.push_back(std::move(m));
  }
  return all;
}

/// A volume (HDF5, NRRD or multi-page TIFF; read_volume_any), its readers' warnings on stderr.
ScalarVolume read_volume_input(const std::string& path, const std::string& dataset, const Common& common,
                               Progress& progress) {
  std::vector<std::string> warnings;
  std::array<double, 3> voxel{1, 1, 1};
  if (common.voxel_size.size() == 3) voxel = {common.voxel_size[0], common.voxel_size[1], common.voxel_size[2]};
  ScalarVolume v = read_volume_any(path, dataset, voxel, false, warnings, progress, common.voxel_size.size() == 3);
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
  return v;
}

void add_voxel_size_option(CLI::App* cmd, Common& c) {
  cmd->add_option("--voxel-size", c.voxel_size,
                  "Voxel size x y z in microns, for volumes whose files state none (a folder of images)")
      ->expected(3);
}

/// Writes a mesh operation's result to `output` and its JSON report beside it
/// (ops::report_path_for), then prints the summary and where both went.
void write_meshes_and_report(const std::vector<NamedMesh>& meshes, const fs::path& output, const std::string& what,
                             const std::string& json, const std::string& summary) {
  ops::write_mesh_file(meshes, output);
  const fs::path report = ops::report_path_for(output, what);
  io::write_file(report, json);
  std::cout << summary << "wrote " << output.string() << "; report in " << report.string() << "\n";
}

/// Runs a command, turning errors into messages and exit codes: 0 ok, 1 bad input or a failed
/// check, 3 internal error, 130 cancelled.
int guarded(const std::function<int()>& command) {
  try {
    return command();
  } catch (const Cancelled&) {
    std::cerr << "cancelled\n";
    return 130;
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory (the input may state sizes larger than it holds)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ultramesh-cli: analysis-ready models from serial-section tracings.\n"
      "Reads RECONSTRUCT (.ser), PyReconstruct (.jser), TrakEM2 (.xml) and label volumes\n"
      "(.nrrd/.nhdr, .h5, .tif)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ultramesh 0.1.0");
  Common common;
  app.add_flag("-q,--quiet", common.quiet, "No progress line on stderr");

  // info
  std::string info_path;
  bool info_json_flag = false;
  std::size_t info_max = 20;
  auto* info = app.add_subcommand("info", "Sections, objects, contours, points, units, z range, bounding box and skipped items of a series");
  info->add_option("PATH", info_path, "Series to read")->required();
  info->add_flag("--json", info_json_flag, "Print one JSON object (keys sections, objects, contours, points, units, z_min, z_max, skipped, ...)");
  info->add_option("--max-items", info_max, "Skipped items and problems to list (0 = all)")->capture_default_str();
  bool info_check = false;
  info->add_flag("--check", info_check, "Also check every closed contour (exact predicates): self-intersecting, zero-area, repeated points");
  add_input_options(info, common);

  // phantom
  std::string phantom_out;
  PhantomOptions po;
  auto* phantom = app.add_subcommand("phantom", "Write a synthetic series of tightly packed, branching neurites (RECONSTRUCT format)");
  phantom->add_option("-o,--output", phantom_out, "Output folder")->required();
  phantom->add_option("--seed", po.seed, "Random seed")->capture_default_str();
  phantom->add_option("--sections", po.sections, "Number of sections")->capture_default_str();
  phantom->add_option("--thickness", po.section_thickness, "Section thickness, microns")->capture_default_str();
  phantom->add_option("--field", po.field_size, "Side of the field of view, microns")->capture_default_str();
  phantom->add_option("--axons", po.axons, "Number of axons")->capture_default_str();
  phantom->add_option("--spines", po.dendrite_spines, "Spines on the dendrite")->capture_default_str();
  phantom->add_option("--gap", po.min_gap, "Smallest gap between objects, microns")->capture_default_str();
  phantom->add_option("--overlap-pairs", po.overlap_pairs, "Pairs of objects made to overlap on one section, as in real tracings")->capture_default_str();
  phantom->add_option("--noise", po.xy_noise, "Amplitude of xy detail, microns")->capture_default_str();

  // convert
  std::string conv_in, conv_out, conv_name;
  auto* convert = app.add_subcommand("convert", "Read any supported series and write it as a RECONSTRUCT series");
  convert->add_option("PATH", conv_in, "Series to read")->required();
  convert->add_option("-o,--output", conv_out, "Output folder")->required();
  convert->add_option("--name", conv_name, "Series name (default: the input's)");
  add_input_options(convert, common);

  // pipeline
  std::string pipe_in, pipe_out;
  auto* pipeline = app.add_subcommand("pipeline", "The main headless pipeline: read, check, reconstruct, reduce to cable models; write results and a summary to a folder");
  pipeline->add_option("PATH", pipe_in, "Series to read")->required();
  pipeline->add_option("-o,--output", pipe_out, "Output folder")->required();
  add_input_options(pipeline, common);

  // reconstruct
  std::string rec_in, rec_out, rec_format = "obj", rec_sections, rec_window;
  bool rec_single = false, rec_no_certify = false;
  ops::ReconstructOptions ro;
  auto* reconstruct = app.add_subcommand("reconstruct", "Tile each object's contours into a closed, manifold surface and certify it; writes meshes and report.json/report.csv");
  reconstruct->add_option("SERIES", rec_in, "Series to read")->required();
  reconstruct->add_option("-o,--output", rec_out, "Output folder")->required();
  reconstruct->add_option("--objects", ro.objects_regex, "Only objects whose name matches this regular expression");
  reconstruct->add_option("--sections", rec_sections, "Section numbers FIRST:LAST (inclusive)");
  reconstruct->add_option("--window", rec_window, "Only objects with a contour meeting X0,Y0,X1,Y1 (series units)");
  reconstruct->add_option("--format", rec_format,
                          "Mesh format: obj, off, ply, stl, or mdl (an MCell model folder: Scene.main.mdl, "
                          "Scene.geometry.mdl with contact regions, Scene.instantiation.mdl, contacts.csv)")
      ->check(CLI::IsMember(ops::export_formats()))
      ->capture_default_str();
  double rec_contact = -1;
  reconstruct->add_option("--contact-distance", rec_contact,
                          "mdl: name the triangles of each object within this distance of another as a region "
                          "contact_A_B on both (series units; default 0.03 microns; 0: none)");
  double rec_scale = -1;
  reconstruct->add_option("--microns-per-unit", rec_scale,
                          "mdl: microns per series unit (default: from the series' units)");
  reconstruct->add_flag("--single-file", rec_single, "All objects in one OBJ file (one 'o' group each)");
  reconstruct->add_flag("--no-certify", rec_no_certify, "Skip the certificate (faster; report has no verdicts)");
  reconstruct->add_option("--threads", ro.threads, "Objects reconstructed at once (0: one per core; the output is the same)")
      ->capture_default_str();
  double rec_delta = -1;
  reconstruct->add_option("--delta", rec_delta,
                          "Also certify the objects together as a forest: no intersections between objects and a "
                          "gap of at least D (series units) between them; writes certificate.json. Real tracings "
                          "usually fail it as traced: add --curate --separate to make the forest that passes");
  bool rec_curate = false;
  reconstruct->add_flag("--curate", rec_curate,
                        "Curate the contours first (needs --delta): on every section, contours of different objects "
                        "end at least D apart; curation.json and curation.csv list every change");
  double rec_margin = ops::kForestCurationMargin;
  reconstruct->add_option("--curation-margin", rec_margin,
                          "With --curate: contours are curated (1 + F)·D apart, so that the z separation can keep "
                          "every pair D apart without walls of vertical collars (0: exactly D; slower, less area "
                          "trimmed)")
      ->capture_default_str();
  double rec_simplify = CurationOptions{}.simplify;
  reconstruct->add_option("--curation-simplify", rec_simplify,
                          "With --curate: the vertices curation makes are simplified within this fraction of the "
                          "curated gap (0 to 0.25; 0: keep them all)")
      ->capture_default_str();
  bool rec_separate = false;
  reconstruct->add_flag("--separate", rec_separate,
                        "After tiling, move the objects apart along z where one's region on a section overlaps "
                        "another's on the next (needs --delta; use with --curate); then certify");
  std::size_t rec_block_slabs = 0, rec_halo = ops::BlockOptions{}.halo;
  std::string rec_blocks;
  reconstruct->add_option("--block-slabs", rec_block_slabs,
                          "Reconstruct in blocks of N slabs (bounded memory): the input is read one section at a "
                          "time, curated and spooled to OUTDIR/blocks; each block is tiled, separated and "
                          "certified alone, written there and released; a re-run reuses the blocks on "
                          "disk (a killed run resumes). 0: the whole series at once");
  reconstruct->add_option("--halo", rec_halo,
                          "With --block-slabs: sections computed beyond each side of a block and dropped, so that "
                          "neighbouring blocks agree (checked; report.json lists any slab where they differ)")
      ->capture_default_str();
  reconstruct->add_option("--blocks", rec_blocks,
                          "With --block-slabs: compute only blocks A:B (0-based, inclusive; manifest.json lists "
                          "them), or TASK/TASKS: the blocks k with k % TASKS == TASK (one task of an array job); "
                          "the meshes are written by a run that finds every block done");
  bool rec_mpi = false;
  reconstruct->add_flag("--mpi", rec_mpi,
                        "Under mpirun: the blocks (--block-slabs, default 16) are shared out over the ranks, "
                        "which write them to OUTDIR/blocks (a folder every rank sees); rank 0 merges and writes "
                        "the result, the same files as one process");
  add_input_options(reconstruct, common);

  // curate
  std::string cur_in, cur_out, cur_name;
  double cur_delta = 0;
  CurationOptions cur_opts;
  auto* curate_cmd = app.add_subcommand("curate",
      "2-D curation: on every section, contours of different objects end at least DELTA apart (symmetric, "
      "order-independent; overlapping contours of one object merged); writes a RECONSTRUCT series and "
      "curation.json/curation.csv beside it");
  curate_cmd->add_option("SERIES", cur_in, "Series to read")->required();
  curate_cmd->add_option("--delta", cur_delta, "Minimum gap between objects, series units (e.g. 0.01 microns)")->required();
  curate_cmd->add_option("-o,--output", cur_out, "Output: a folder, or a path ending in .ser")->required();
  curate_cmd->add_option("--nested-fraction", cur_opts.nested_fraction,
                         "An object whose overlap with another covers more than this share of its area is nested "
                         "in it: it keeps its area and the container gets a hole")->capture_default_str();
  std::string cur_objects, cur_sections;
  curate_cmd->add_option("--objects", cur_objects, "Only objects whose name matches this regular expression (the others are left out of the output)");
  curate_cmd->add_option("--sections", cur_sections, "Only section numbers FIRST:LAST (inclusive)");
  curate_cmd->add_option("--simplify", cur_opts.simplify,
                         "The vertices curation makes are simplified within this fraction of DELTA (0 to 0.25; the "
                         "trims reach that much further, so the gap stays DELTA; 0: keep them all)")
      ->capture_default_str();
  curate_cmd->add_option("--threads", cur_opts.threads, "Sections curated at once (0: one per core; same output)")
      ->capture_default_str();
  add_input_options(curate_cmd, common);

  // export
  std::vector<std::string> exp_in;
  std::string exp_out, exp_format = "mdl";
  double exp_contact = -1, exp_scale = -1;
  bool exp_single = false;
  auto* export_cmd = app.add_subcommand(
      "export", "Write mesh files (.obj .off .ply .stl .mesh .mdl) in another format; mdl: an MCell model with "
                "contact regions between the objects");
  export_cmd->add_option("MESH", exp_in, "Mesh files; every object of each")->required();
  export_cmd->add_option("-o,--output", exp_out, "Output folder")->required();
  export_cmd->add_option("--format", exp_format, "obj, off, ply, stl or mdl")
      ->check(CLI::IsMember(ops::export_formats()))
      ->capture_default_str();
  export_cmd->add_option("--contact-distance", exp_contact,
                         "mdl: name the triangles of each object within this distance of another as a region "
                         "contact_A_B on both (mesh units; default 0.03 microns; 0: none)");
  export_cmd->add_option("--microns-per-unit", exp_scale, "mdl: microns per mesh unit (default 1: meshes in microns)");
  export_cmd->add_flag("--single-file", exp_single, "obj: all objects in one file");

  // cable
  std::string cab_in, cab_out, cab_format = "both";
  double cab_scale = -1;
  ops::CableRunOptions cab;
  auto* cable_cmd = app.add_subcommand(
      "cable", "Reduce surfaces to 1D cable models for NEURON: per object NAME.hoc, NAME.swc, NAME_regions.csv (each "
               "section's mesh region, area and volume) and NAME_sections.ply (each triangle's section), and "
               "report.json. INPUT is a mesh file or a series (reconstructed first)");
  cable_cmd->add_option("INPUT", cab_in, "A mesh file (.obj .off .ply .stl .mesh .mdl) or a series")->required();
  cable_cmd->add_option("-o,--output", cab_out, "Output folder")->required();
  cable_cmd->add_option("--format", cab_format, "hoc, swc or both")
      ->check(CLI::IsMember({"hoc", "swc", "both"}))
      ->capture_default_str();
  cable_cmd->add_option("--objects", cab.objects_regex, "Only objects whose name matches this regular expression");
  cable_cmd->add_option("--min-aspect", cab.cable.min_aspect,
                        "Merge chain regions shorter than this many diameters (0: one section per skeleton vertex)")
      ->capture_default_str();
  cable_cmd->add_option("--microns-per-unit", cab_scale,
                        "Microns per mesh unit (default: from the series' units; 0.001 for .mesh files, which are in "
                        "nanometres; else 1)");
  cable_cmd->add_option("--threads", cab.threads, "Objects reduced at once (0: one per core; the output is the same)")
      ->capture_default_str();
  add_input_options(cable_cmd, common);

  // gvd, path, explode
  std::vector<std::string> gvd_in;
  std::string gvd_out, gvd_objects;
  int gvd_dim = 3;
  std::optional<int> gvd_section;
  GvdOptions gvd_opts;
  auto* gvd_cmd = app.add_subcommand(
      "gvd", "Generalized Voronoi diagram of the objects on an adaptive octree (2-D: of one section's contours): the "
             "bisector between every pair, each object in its own cell. Writes OUT (.obj: one group per cell named "
             "after its object; .ply: each facet once with the two cells' indices; .vtk) and report.json beside it "
             "(octree depth, leaves, memory, times, separation). Exit 1 when some objects could not be separated "
             "at --max-depth (they touch or are closer than the finest cell)");
  gvd_cmd->add_option("INPUT", gvd_in, "Mesh files (.obj groups, .off .ply .stl .mesh .mdl), or one series "
                                       "(3-D: reconstructed first; 2-D: with --section)")->required();
  gvd_cmd->add_option("-o,--output", gvd_out, "Output file: .obj, .ply or .vtk")->required();
  gvd_cmd->add_option("--dim", gvd_dim, "3: of surfaces; 2: of one section's contours")
      ->check(CLI::IsMember({2, 3}))->capture_default_str();
  gvd_cmd->add_option("--section", gvd_section, "With --dim 2: the section number");
  gvd_cmd->add_option("--max-depth", gvd_opts.max_depth, "Deepest octree level (1-30): finest cells are "
                                                         "2^-depth of the root's width")
      ->check(CLI::Range(1, 30))->capture_default_str();
  gvd_cmd->add_option("--refinement-rounds", gvd_opts.max_refinement_rounds,
                      "Rebuilds to separate cells and resolve ambiguities (0: none)")->capture_default_str();
  gvd_cmd->add_option("--objects", gvd_objects, "Only objects whose name matches this regular expression");
  gvd_cmd->add_option("--max-leaves", gvd_opts.max_leaves,
                      "Stop with an error past this many octree leaves (~500 bytes each while built): touching "
                      "objects make the octree follow every contact to --max-depth")
      ->capture_default_str();
  std::vector<std::string> gvd_queries;
  gvd_cmd->add_option("--query", gvd_queries, "Also print the distance and the nearest object at this point X,Y,Z "
                                              "(X,Y in 2-D), from the octree's distance field; repeatable");
  add_input_options(gvd_cmd, common);

  std::string path_in, path_from, path_to, path_out;
  auto* path_cmd = app.add_subcommand(
      "path", "Shortest path between two points along a GVD that `gvd` wrote as .obj (on the bisectors, away from "
              "the objects): prints its length and writes the polyline with -o (.obj as a line, or .csv)");
  path_cmd->add_option("GVD", path_in, "A GVD written by `ultramesh-cli gvd ... -o GVD.obj`")->required();
  path_cmd->add_option("--from", path_from, "Start point X,Y,Z (X,Y for a 2-D GVD)")->required();
  path_cmd->add_option("--to", path_to, "End point X,Y,Z")->required();
  path_cmd->add_option("-o,--output", path_out, "Write the path (.obj or .csv)");

  std::vector<std::string> expl_in;
  std::string expl_out, expl_anchor, expl_objects;
  double expl_lambda = 1.0;
  GvdOptions expl_opts;
  expl_opts.max_depth = 10;
  auto* explode_cmd = app.add_subcommand(
      "explode", "Exploded view: every object moved away from the anchor along the normals of the GVD between them "
                 "(ring by ring of the cells' dual graph); writes the moved meshes to OUT (.obj)");
  explode_cmd->add_option("MESH", expl_in, "Mesh files or one series (reconstructed first)")->required();
  explode_cmd->add_option("--anchor", expl_anchor, "The object that stays")->required();
  explode_cmd->add_option("--lambda", expl_lambda, "Explosion distance per ring (mesh units)")->capture_default_str();
  explode_cmd->add_option("-o,--output", expl_out, "Output mesh file (.obj for several objects)")->required();
  explode_cmd->add_option("--max-depth", expl_opts.max_depth, "Deepest octree level of the GVD")
      ->check(CLI::Range(1, 30))->capture_default_str();
  explode_cmd->add_option("--objects", expl_objects, "Only objects whose name matches this regular expression");
  add_input_options(explode_cmd, common);

  // aligned-cells
  std::vector<std::string> ac_in;
  std::string ac_out, ac_objects, ac_box_text;
  GvdOptions ac_gvd;
  ac_gvd.max_depth = 12;
  AlignedCellOptions ac_opts;
  bool ac_tetgen = false;
  std::vector<double> ac_radius_edges{0.0};
  auto* ac_cmd = app.add_subcommand(
      "aligned-cells", "Aligned cells (dissertation 5.1, 7.1): the Voronoi diagram of the GVD's vertices cut by the "
                       "GVD, in a box around the objects: convex cells, each meeting at most one piece of one "
                       "object's boundary, for immersed-boundary solvers. Writes OUT (.vtu polyhedra with the cell's "
                       "object, volume and sphericity; or .obj, a group per cell) and OUT's stem + .cells.json "
                       "(counts, properties, quality, times; with --compare-tetgen the tetrahedra TetGen needs for "
                       "the same box). Exit 1 when some cell is not aligned");
  ac_cmd->add_option("MESH", ac_in, "Mesh files (.obj groups, .off .ply .stl .mesh .mdl), or one series "
                                    "(reconstructed first)")->required();
  ac_cmd->add_option("-o,--output", ac_out, "Output file: .vtu or .obj")->required();
  ac_cmd->add_option("--box", ac_box_text, "Region X0,Y0,Z0,X1,Y1,Z1 in mesh units (default: the objects' bounds "
                                           "grown by --margin)");
  ac_cmd->add_option("--margin", ac_opts.margin, "Default box: growth on every side, a fraction of the largest side")
      ->capture_default_str();
  ac_cmd->add_option("--max-depth", ac_gvd.max_depth, "Deepest octree level of the GVD")
      ->check(CLI::Range(1, 30))->capture_default_str();
  ac_cmd->add_option("--site-spacing", ac_opts.site_spacing,
                     "Thin the GVD's vertices to this minimum distance (mesh units) before the Voronoi diagram: "
                     "fewer, larger cells (0: every vertex)")->capture_default_str();
  ac_cmd->add_option("--gvd-tolerance", ac_opts.gvd_tolerance,
                     "A GVD plane cuts a cell only where the cell reaches this far (mesh units) past it on both "
                     "sides: a fraction of the GVD's finest leaf gives fewer, rounder cells that may cross the "
                     "bisector by as much (0: 1e-7 of the box)")->capture_default_str();
  ac_cmd->add_option("--gvd-tolerance-leaves", ac_opts.gvd_tolerance_leaves,
                     "The same as a fraction of the GVD's octree leaf at each facet (e.g. 0.25; 0: off)")
      ->capture_default_str();
  ac_cmd->add_option("--max-boundary-splits", ac_opts.max_boundary_splits,
                     "Splits in a row for a cell that meets two pieces of its object's boundary")->capture_default_str();
  ac_cmd->add_option("--objects", ac_objects, "Only objects whose name matches this regular expression");
  ac_cmd->add_option("--threads", ac_opts.threads, "Threads (0: one per core; the cells are the same)")
      ->capture_default_str();
  ac_cmd->add_flag("--compare-tetgen", ac_tetgen, "Also tetrahedralise the same box (its extracellular space and the "
                                                  "objects) with Debian's tetgen, into OUT's stem + .tetgen/");
  ac_cmd->add_option("--tetgen-radius-edge", ac_radius_edges, "With --compare-tetgen: one run per tetgen -q bound "
                                                              "(0: no quality bound)")->capture_default_str();
  add_input_options(ac_cmd, common);

  // sdf, isosurface
  std::vector<std::string> sdf_in;
  std::string sdf_out, sdf_objects;
  SdfOptions sdf_opts;
  std::vector<double> sdf_box;
  bool sdf_no_labels = false;
  auto* sdf_cmd = app.add_subcommand(
      "sdf", "Signed distance volume of closed meshes (negative inside), exact distances, written to HDF5 with the "
             "index of the nearest object beside it; a report OUT's stem + .sdf.json");
  sdf_cmd->add_option("MESH", sdf_in, "Mesh files (.obj groups, .off .ply .stl .mesh .mdl), or a series "
                                      "(reconstructed first)")->required();
  sdf_cmd->add_option("-o,--output", sdf_out, "Output volume (.h5)")->required();
  sdf_cmd->add_option("--spacing", sdf_opts.spacing, "Sample distance in mesh units (the same along x, y, z)")
      ->required();
  sdf_cmd->add_option("--box", sdf_box, "Sampled box XMIN YMIN ZMIN XMAX YMAX ZMAX (default: the meshes' bounds "
                                        "grown by --padding)")->expected(6);
  sdf_cmd->add_option("--padding", sdf_opts.padding, "Margin around the meshes' bounds (default: 3 spacings)");
  sdf_cmd->add_option("--objects", sdf_objects, "Only objects whose name matches this regular expression");
  sdf_cmd->add_flag("--no-labels", sdf_no_labels, "Do not store the nearest object's index");
  sdf_cmd->add_option("--threads", sdf_opts.threads, "Threads (0: one per core; the volume is the same)")
      ->capture_default_str();
  add_input_options(sdf_cmd, common);

  std::string iso_in, iso_out, iso_dataset, iso_compare;
  IsosurfaceOptions iso_opts;
  bool iso_open = false;
  auto* iso_cmd = app.add_subcommand(
      "isosurface", "The surface where a volume's field equals --value (marching tetrahedra: manifold, oriented "
                    "towards higher values, closed with caps where it leaves the grid unless --open), certified, with "
                    "its area and enclosed volume; a report OUT's stem + .isosurface.json. Exit 1 when the surface "
                    "does not certify");
  iso_cmd->add_option("VOLUME", iso_in, "A volume: HDF5 (`ultramesh-cli sdf`, or any file with a 3-D dataset), "
                                       "NRRD, a multi-page TIFF or a folder of PNG/TIFF images (an EM image stack)")
      ->required();
  add_voxel_size_option(iso_cmd, common);
  iso_cmd->add_option("--value", iso_opts.value, "The isovalue")->capture_default_str();
  iso_cmd->add_option("-o,--output", iso_out, "Output mesh (.obj .off .ply .stl)")->required();
  iso_cmd->add_option("--dataset", iso_dataset, "The dataset to contour (default: the volume's field)");
  iso_cmd->add_flag("--open", iso_open, "Leave the surface open where it leaves the grid");
  iso_cmd->add_option("--compare", iso_compare, "A mesh to report the Hausdorff distance to (e.g. the SDF's source)");

  std::string spec_in, spec_out, spec_dataset;
  ContourSpectrumOptions spec_opts;
  std::vector<double> spec_range;
  auto* spec_cmd = app.add_subcommand(
      "spectrum", "Contour spectrum of a volume (Bajaj, Pascucci and Schikore): for evenly spaced isovalues, the level "
                  "set's area, the volume below it and the integral of the gradient over it, exact for the "
                  "field's piecewise linear interpolant; written as CSV");
  spec_cmd->add_option("VOLUME", spec_in, "A volume: HDF5, NRRD, a multi-page TIFF or a folder of images")->required();
  add_voxel_size_option(spec_cmd, common);
  spec_cmd->add_option("-o,--output", spec_out, "Output .csv (value,area,volume_below,gradient_integral)")->required();
  spec_cmd->add_option("--samples", spec_opts.samples, "Number of isovalues")->check(CLI::Range(2, 1000000))
      ->capture_default_str();
  spec_cmd->add_option("--range", spec_range, "First and last isovalue (default: the field's minimum and maximum)")
      ->expected(2);
  spec_cmd->add_option("--dataset", spec_dataset, "The dataset (default: the volume's field)");

  std::string ct_in, ct_out, ct_dataset;
  auto* ct_cmd = app.add_subcommand(
      "contour-tree", "Contour tree of a volume (Carr, Snoeyink and Axen): the minima, maxima and saddles where the "
                      "isosurface's components are born, merge, split and die, and the arcs between them; JSON");
  ct_cmd->add_option("VOLUME", ct_in, "A volume: HDF5, NRRD, a multi-page TIFF or a folder of images")->required();
  add_voxel_size_option(ct_cmd, common);
  ct_cmd->add_option("-o,--output", ct_out, "Output .json")->required();
  ct_cmd->add_option("--dataset", ct_dataset, "The dataset (default: the volume's field)");

  // repair
  std::string rep_in, rep_out;
  RepairOptions rep_opts;
  bool rep_no_fair = false;
  auto* repair_cmd = app.add_subcommand(
      "repair", "Repair meshes made elsewhere: weld near-duplicate vertices, remove degenerate and repeated triangles, "
                "split non-manifold vertices, make orientation consistent, remove self-intersections, fill holes, "
                "orient outward; certify before and after. Writes OUT and OUT's stem + .repair.json");
  repair_cmd->add_option("MESH", rep_in, "A mesh file (.obj .off .ply .stl .mesh .mdl)")->required();
  repair_cmd->add_option("-o,--output", rep_out, "Output mesh (.obj for several objects, or .off .ply .stl)")->required();
  repair_cmd->add_option("--merge-distance", rep_opts.merge_distance,
                         "Weld vertices closer than this, in mesh units (default: 1e-6 of the bounding box diagonal, at most 1e-3 of the mean edge length); only vertices on holes are welded");
  repair_cmd->add_flag("--no-fair", rep_no_fair, "Fill holes flat (triangulate and refine) instead of fairing the patches");
  repair_cmd->add_flag("--keep-self-intersections", [&](std::int64_t) { rep_opts.remove_self_intersections = false; },
                       "Do not remove self-intersections");
  repair_cmd->add_flag("--keep-holes", [&](std::int64_t) { rep_opts.fill_holes = false; }, "Do not fill holes");

  // improve
  std::string imp_in, imp_out, imp_series, imp_objects;
  ImproveOptions imp;
  double imp_decimate = 1;
  auto* improve_cmd = app.add_subcommand(
      "improve", "Decimate (Garland-Heckbert) and improve triangle quality (flips, tangential relaxation) while keeping "
                 "every surface free of self-intersections and, with --delta, every pair of objects at least D apart; "
                 "certifies the result. Writes OUT and OUT's stem + .improve.json");
  improve_cmd->add_option("MESH", imp_in, "A mesh file (several objects as OBJ groups) or a series (reconstructed first; "
                                           "as a forest with --delta)")->required();
  improve_cmd->add_option("-o,--output", imp_out, "Output mesh (.obj for several objects, or .off .ply .stl)")->required();
  improve_cmd->add_option("--delta", imp.delta, "Keep every pair of objects at least D apart (mesh units)");
  improve_cmd->add_option("--decimate", imp_decimate, "Fraction of the triangles to keep (1: no decimation)")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  improve_cmd->add_option("--max-error", imp.max_error,
                          "Stop decimating before a collapse whose quadric error exceeds this distance (mesh units)");
  improve_cmd->add_option("--iterations", imp.iterations, "Sweeps of flips and relaxation (0: decimation only)")
      ->capture_default_str();
  improve_cmd->add_option("--series", imp_series,
                          "Measure how far the result's slices are from this series' contours (automatic for a series input)");
  improve_cmd->add_option("--objects", imp_objects, "Only objects whose name matches this regular expression");
  add_input_options(improve_cmd, common);

  // remesh
  std::string rem_in, rem_out, rem_objects, rem_method = "uniform";
  RemeshOptions rem;
  double rem_delta = -1;
  auto* remesh_cmd = app.add_subcommand(
      "remesh", "Remesh to about N vertices (issue 8): centroidal Voronoi tessellation restricted to the surface (exact "
                "per triangle, Lloyd then L-BFGS) with density 1 (uniform), 1/lfs^2 (lfs) or sqrt(curvature) "
                "(curvature), kappa-CVT (kcvt: curvature-dominant segmentation, CVT per region, stitching), or CGAL's "
                "isotropic remeshing; prints Table 3.1's columns per object "
                "(errors, H_mean, H_RMS, Q, angles) and writes OUT and OUT's stem + .remesh.json. A result that is "
                "closed and manifold but self-intersecting is repaired (said so); pieces of an object too small for "
                "the count asked are kept as they were (said so)");
  remesh_cmd->add_option("MESH", rem_in, "A closed mesh file (several objects as OBJ groups) or a series (reconstructed first)")
      ->required();
  remesh_cmd->add_option("-o,--output", rem_out, "Output mesh (.obj for several objects, or .off .ply .stl)")->required();
  remesh_cmd->add_option("--samples", rem.samples, "Vertices wanted (shared out over the objects by area)")
      ->capture_default_str()->check(CLI::Range(4, 100000000));
  remesh_cmd->add_option("--method", rem_method, "uniform, lfs, curvature, kcvt or isotropic")->capture_default_str();
  remesh_cmd->add_option("--seed", rem.seed, "Seed of the initial sampling (the same seed gives the same mesh)")
      ->capture_default_str();
  remesh_cmd->add_option("--lloyd", rem.lloyd_iterations, "Lloyd iterations first")->capture_default_str();
  remesh_cmd->add_option("--lbfgs", rem.lbfgs_iterations, "L-BFGS iterations then (0: Lloyd only)")->capture_default_str();
  remesh_cmd->add_option("--fix-topology", rem.topology_rounds,
                         "CVT methods: up to N rounds of a seed added in every cell that is not a disk (Yan et al.), "
                         "then re-optimised; the output may have more vertices than --samples")
      ->capture_default_str();
  remesh_cmd->add_option("--delta", rem_delta, "Certify the remeshed objects as a forest with this gap (mesh units)");
  remesh_cmd->add_option("--objects", rem_objects, "Only objects whose name matches this regular expression");
  add_input_options(remesh_cmd, common);

  // ecs
  std::string ecs_in, ecs_out, ecs_box_text, ecs_objects;
  auto* ecs_cmd = app.add_subcommand(
      "ecs", "The extracellular space inside a box: the box minus the objects as one closed object named 'ecs' "
             "(regions: the six box faces and each object's wall), with the objects clipped at the box beside it; all "
             "certified, and box volume = ECS + objects checked. Writes OUT, OUT's stem + .ecs.json and .ecs_regions.ply");
  ecs_cmd->add_option("MESH", ecs_in, "A mesh file (objects as OBJ groups) or a series (reconstructed as a forest with --delta)")->required();
  ecs_cmd->add_option("--box", ecs_box_text, "X0,Y0,Z0,X1,Y1,Z1 (mesh units)")->required();
  ecs_cmd->add_option("-o,--output", ecs_out, "Output .obj")->required();
  double ecs_delta = 0;
  ecs_cmd->add_option("--delta", ecs_delta, "For a series: reconstruct it as a forest with this gap first");
  ecs_cmd->add_option("--objects", ecs_objects, "Only objects whose name matches this regular expression");
  add_input_options(ecs_cmd, common);

  // tetmesh
  std::string tet_in, tet_out, tet_box_text, tet_objects;
  bool tet_ecs = false;
  double tet_delta = 0;
  ops::TetOptions tet;
  auto* tet_cmd = app.add_subcommand(
      "tetmesh", "Tetrahedral mesh of the objects (and with --ecs of the extracellular space in --box) by Debian's "
                 "tetgen, run as a separate program; input tetgen would reject is explained first. OUTDIR gets "
                 "mesh.node, mesh.ele, mesh.face, mesh.vtu (region and boundary_marker arrays), mesh.smesh and report.json");
  tet_cmd->add_option("MESH", tet_in, "A mesh file (objects as OBJ groups) or a series (reconstructed as a forest with --delta)")->required();
  tet_cmd->add_option("-o,--output", tet_out, "Output folder")->required();
  tet_cmd->add_flag("--ecs", tet_ecs, "Also mesh the extracellular space inside --box");
  tet_cmd->add_option("--box", tet_box_text, "X0,Y0,Z0,X1,Y1,Z1 (mesh units), with --ecs");
  tet_cmd->add_option("--max-volume", tet.max_volume, "Largest tetrahedron volume (mesh units cubed; tetgen -a)");
  tet_cmd->add_option("--radius-edge", tet.radius_edge, "Largest radius-edge ratio (tetgen -q; 0: none, the constrained Delaunay tetrahedra alone)")->capture_default_str();
  tet_cmd->add_option("--delta", tet_delta, "For a series: reconstruct it as a forest with this gap first");
  tet_cmd->add_option("--objects", tet_objects, "Only objects whose name matches this regular expression");
  add_input_options(tet_cmd, common);

  // quality
  std::vector<std::string> qual_in;
  bool qual_json = false;
  std::string qual_objects;
  auto* quality_cmd = app.add_subcommand(
      "quality", "Triangle quality per object as the dissertation reports it: minimum and maximum angles and their "
                 "means (Table 6.2), circumradius over twice the inradius (Fig. 6.11b), Q of eq. 3.7");
  quality_cmd->add_option("MESH", qual_in, "Mesh files or series (reconstructed first)")->required();
  quality_cmd->add_flag("--json", qual_json, "Print a JSON array, one entry per object");
  quality_cmd->add_option("--objects", qual_objects, "Only objects whose name matches this regular expression");
  add_input_options(quality_cmd, common);

  // patch
  std::vector<std::string> patch_in;
  std::string patch_object, patch_at;
  double patch_radius = 0;
  auto* patch_cmd = app.add_subcommand(
      "patch", "A geodesic patch (as a click in the app with a patch radius): the surface of OBJECT within RADIUS, "
               "measured along the surface (exact geodesics), of the point AT (the nearest point of the surface to "
               "it); prints its area, the volume it encloses with each boundary loop closed by a fan, its triangles "
               "and its boundary");
  patch_cmd->add_option("MESH", patch_in, "Mesh files or one series (reconstructed first)")->required();
  patch_cmd->add_option("--object", patch_object, "The object's name")->required();
  patch_cmd->add_option("--at", patch_at, "X,Y,Z (mesh units): the patch grows from the surface point nearest it")->required();
  patch_cmd->add_option("--radius", patch_radius, "Geodesic radius (mesh units, > 0)")->required()->check(CLI::PositiveNumber);
  add_input_options(patch_cmd, common);

  // verify
  std::vector<std::string> verify_paths;
  bool verify_json = false;
  auto* verify = app.add_subcommand("verify", "Certify surface meshes (.obj .off .ply .stl .mesh .mdl): closed, manifold, outward, no self-intersections; exit 0 all pass, 1 some fail, 2 unreadable");
  verify->add_option("MESH", verify_paths, "Mesh files")->required();
  verify->add_flag("--json", verify_json, "Print a JSON array, one object per mesh object");
  std::string verify_series;
  double verify_tolerance = ReproductionOptions{}.relative_tolerance;
  verify->add_option("--series", verify_series,
                     "Also slice each mesh object at every section of this series and compare with the "
                     "contours of the object of the same name (the largest deviation is reported)");
  double verify_delta = -1;
  verify->add_option("--delta", verify_delta,
                     "Also certify all mesh objects together as a forest: no intersections between objects "
                     "and a gap of at least D between them (a measured gap within 1 % of D passes)");
  verify->add_option("--tolerance", verify_tolerance,
                     "Largest contour deviation accepted, relative to 1 + the largest |coordinate|")
      ->capture_default_str();
  add_input_options(verify, common);

  CLI11_PARSE(app, argc, argv);

  cli::ConsoleProgress progress(common.quiet);
  progress.cancel_on_interrupt();
  if (*curate_cmd) {
    return guarded([&]() -> int {
      Series s = read_any(cur_in, progress, common.label_options());
      if (!cur_objects.empty() || !cur_sections.empty()) {
        ops::ReconstructOptions sel;
        sel.objects_regex = cur_objects;
        if (!cur_sections.empty()) parse_sections(cur_sections, sel);
        s = ops::select(s, sel);
      }
      cur_opts.delta = cur_delta;
      if (!(cur_opts.simplify >= 0 && cur_opts.simplify <= 0.25))
        throw InvalidInput("", 0, "--simplify must be between 0 and 0.25", "e.g. 0.125");
      const CurationResult r = curate(s, cur_opts, progress);
      fs::path dir = cur_out, name = s.name.empty() ? "curated" : s.name;
      if (fs::path(cur_out).extension() == ".ser") {
        dir = fs::path(cur_out).parent_path();
        name = fs::path(cur_out).stem();
        if (dir.empty()) dir = ".";
      }
      for (const std::string& w : write_reconstruct(r.series, dir, name.string(), progress)) std::cerr << "warning: " << w << "\n";
      io::write_file(dir / "curation.json", ops::curation_json(r, cur_delta));
      io::write_file(dir / "curation.csv", ops::curation_csv(r));
      std::cout << ops::curation_summary(r, cur_delta) << "\n"
                << "wrote " << (dir / (name.string() + ".ser")).string() << "; changes in "
                << (dir / "curation.json").string() << " and curation.csv\n";
      return r.remaining.empty() ? 0 : 1;
    });
  }
  if (*reconstruct) {
    return guarded([&]() -> int {
      if (rec_curate) {
        if (rec_delta <= 0) throw InvalidInput("", 0, "--curate needs --delta D", "e.g. --curate --delta 0.01");
        if (!(rec_margin >= 0)) throw InvalidInput("", 0, "--curation-margin must be zero or positive", "e.g. 0.5");
        if (!(rec_simplify >= 0 && rec_simplify <= 0.25))
          throw InvalidInput("", 0, "--curation-simplify must be between 0 and 0.25", "e.g. 0.125");
        CurationOptions co;
        co.delta = rec_delta * (1 + rec_margin);
        co.simplify = rec_simplify;
        ro.curation = co;
      }
      if (rec_separate) {
        if (rec_delta <= 0) throw InvalidInput("", 0, "--separate needs --delta D", "e.g. --curate --separate --delta 0.01");
        ro.separation_delta = rec_delta;
      }
      if (!rec_sections.empty()) parse_sections(rec_sections, ro);
      if (!rec_window.empty()) {
        std::vector<double> v;
        std::stringstream ss(rec_window);
        std::string tok;
        while (std::getline(ss, tok, ',')) v.push_back(std::stod(tok));
        if (v.size() != 4) throw InvalidInput("", 0, "--window must be X0,Y0,X1,Y1", "four numbers separated by commas");
        Box2 w;
        w.extend(Vec2{v[0], v[1]});
        w.extend(Vec2{v[2], v[3]});
        ro.window = w;
      }
      ro.certify = !rec_no_certify;
      if (rec_single && rec_format != "obj") throw InvalidInput("", 0, "--single-file needs --format obj");
      // In blocks the input is read section by section inside reconstruct_in_blocks (bounded
      // memory); `s` then gets the series' metadata from it.
      Series s;
      if (rec_block_slabs == 0 && !rec_mpi) s = read_any(rec_in, progress, common.label_options());
      if (!rec_blocks.empty() && rec_block_slabs == 0)
        throw InvalidInput("", 0, "--blocks needs --block-slabs N", "e.g. --block-slabs 16 --blocks 0:3");
      std::optional<ops::BlockedReconstruction> blocked;
      ops::BlockOptions bo;
      std::unique_ptr<cli::MpiSession> mpi;
      if (rec_mpi) {
        if (rec_block_slabs == 0) rec_block_slabs = ops::BlockOptions{}.slabs_per_block;
        mpi = std::make_unique<cli::MpiSession>(argc, argv);
        bo.rank = static_cast<std::size_t>(mpi->rank());
        bo.ranks = static_cast<std::size_t>(mpi->size());
        bo.synchronize = [&] { mpi->barrier(); };
      }
      if (rec_block_slabs > 0) {
        bo.slabs_per_block = rec_block_slabs;
        bo.halo = rec_halo;
        bo.directory = fs::path(rec_out) / "blocks";
        if (!rec_blocks.empty()) {
          const auto colon = rec_blocks.find(':'), slash = rec_blocks.find('/');
          try {
            if (colon != std::string::npos) {
              bo.only = std::make_pair(static_cast<std::size_t>(std::stoul(rec_blocks.substr(0, colon))),
                                       static_cast<std::size_t>(std::stoul(rec_blocks.substr(colon + 1))));
            } else if (slash != std::string::npos && !mpi) {
              bo.rank = static_cast<std::size_t>(std::stoul(rec_blocks.substr(0, slash)));
              bo.ranks = static_cast<std::size_t>(std::stoul(rec_blocks.substr(slash + 1)));
              if (bo.ranks == 0 || bo.rank >= bo.ranks) throw std::invalid_argument("task");
            } else {
              throw std::invalid_argument("neither");
            }
          } catch (const std::exception&) {
            throw InvalidInput("", 0, "--blocks '" + rec_blocks + "' is neither A:B nor TASK/TASKS (TASK < TASKS)",
                               "e.g. --blocks 0:3, or --blocks $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT "
                               "(not with --mpi)");
          }
        }
        try {
          // One file per object: each written as soon as it is merged and certified, then released.
          std::once_flag stems_once;
          std::vector<std::string> stems;
          std::mutex written_mutex;
          std::vector<std::string> renamed;
          const bool stream = !rec_single && rec_format != "mdl";
          if (stream) {
            fs::create_directories(rec_out);
            bo.write_object = [&](const std::vector<std::string>& names, std::size_t i, const ops::ObjectReport& r,
                                  const WeldedPieces& surface) {
              std::call_once(stems_once, [&] { stems = ops::unique_file_stems(names); });
              // Written piece by piece, never whole.
              write_mesh_pieces(r.name, surface, fs::path(rec_out) / (stems[i] + "." + rec_format), rec_format);
              if (stems[i] != r.name) {
                std::lock_guard<std::mutex> lock(written_mutex);
                renamed.push_back(r.name + " -> " + stems[i] + "." + rec_format);
              }
            };
          }
          const LabelVolumeOptions label_options = common.label_options();
          blocked = ops::reconstruct_in_blocks(
              [&](const SectionVisitor& visit, Progress& p, const SharedReading* shared) {
                return stream_any(rec_in, visit, p, label_options, ro.threads, shared);
              },
              ro, rec_delta, bo, progress);
          s = std::move(blocked->series);
          std::sort(renamed.begin(), renamed.end());
          for (const std::string& n : renamed) std::cerr << "note: renamed for " << rec_format << ": " << n << "\n";
        } catch (const std::exception& e) {
          if (!mpi) throw;
          // The other ranks wait at a barrier: end them all.
          std::cerr << "error: rank " << mpi->rank() << ": " << e.what() << "\n";
          mpi->abort(1);
        }
        if (!mpi && bo.rank != 0) {
          std::cout << "task " << bo.rank << " of " << bo.ranks << ": " << blocked->computed << " block(s) computed, "
                    << blocked->reused << " found on disk; run without --blocks to merge\n";
          return 0;
        }
        if (mpi && mpi->rank() != 0) {
          std::cout << "rank " << mpi->rank() << " of " << mpi->size() << ": " << blocked->computed
                    << " block(s) computed, " << blocked->reused << " found on disk, " << blocked->objects_merged
                    << " object(s) merged and written; rank 0 writes the report\n";
          return 0;
        }
        std::cout << "blocks: " << blocked->plan.size() << " blocks of " << bo.slabs_per_block << " slab(s), halo "
                  << bo.halo << "; " << blocked->computed << " computed, " << blocked->reused
                  << " found on disk in " << bo.directory.string() << " (" << blocked->blocks_seconds << " s)\n";
        for (const std::string& m : blocked->boundary_mismatches) std::cerr << "warning: blocks: " << m << "\n";
        if (!blocked->complete()) {
          std::cout << blocked->missing.size() << " block(s) still to compute (first: " << blocked->missing.front()
                    << "); run again without --blocks, or with the missing ones, to merge and write the meshes\n";
          return 0;
        }
      }
      const ops::ReconstructResult r = blocked ? std::move(blocked->result) : ops::reconstruct(s, ro, progress);
      const ops::ExportOptions eo =
          export_options(rec_format, rec_single, rec_contact, s.units, rec_scale, command_line(argc, argv));
      if (!bo.write_object) {  // else every object is written already
        std::vector<NamedMesh> meshes;
        for (const auto& o : r.objects)
          if (!o.tiled.failed) meshes.push_back({o.name, o.tiled.mesh});
        print_export(ops::export_meshes(meshes, rec_out, s.name.empty() ? "series" : s.name, eo, progress), eo, rec_out);
      }
      io::write_file(fs::path(rec_out) / "report.csv", ops::report_csv(r));
      if (r.curation) {
        io::write_file(fs::path(rec_out) / "curation.json", ops::curation_json(*r.curation, ro.curation->delta));
        io::write_file(fs::path(rec_out) / "curation.csv", ops::curation_csv(*r.curation));
        std::cout << ops::curation_summary(*r.curation, ro.curation->delta) << "\n";
      }
      if (r.separation) {
        const SeparationReport& sp = *r.separation;
        std::cout << "separation (delta " << rec_delta << "): " << sp.zone_pairs
                  << " triangle pairs of facing surfaces within delta in xy, " << sp.cross_plane_pairs
                  << " across section planes; " << sp.vertices_lowered << " vertices lowered, "
                  << sp.vertices_raised << " raised (largest move " << sp.largest_move << "), " << sp.edges_split
                  << " edges split, " << sp.moves_undone << " moves undone (they would fold a wall), " << sp.held_triangles << " triangles held by contour vertices ("
                  << sp.seconds << " s)\n";
        for (const std::string& w : sp.warnings) std::cerr << "warning: separation: " << w << "\n";
      }
      std::size_t ok = 0, failed = 0, tris = 0;
      for (const auto& o : r.objects) {
        const bool good = ro.certify ? o.certified() : !o.tiled.failed;
        (good ? ok : failed)++;
        tris += o.figures().triangles;
        if (!good) {
          std::cerr << "object '" << o.name << "': " << (o.tiled.failed ? "not reconstructed" : "certificate failed")
                    << ": " << o.first_problem() << "\n";
        }
      }
      std::cout << r.objects.size() << " objects: " << ok << " ok, " << failed << " failed; " << tris
                << " triangles; tiling " << r.tile_seconds << " s, certificate " << r.certify_seconds
                << " s (summed over objects); " << r.wall_seconds << " s on " << r.threads << " thread(s); report in "
                << (fs::path(rec_out) / "report.json").string() << "\n";
      bool forest_ok = true;
      std::optional<ops::ReconstructedForest> forest;
      double forest_seconds = 0;
      if (blocked && blocked->forest) {
        forest = std::move(blocked->forest);
        forest_seconds = blocked->forest_seconds;
        const ForestCertificate& fc = forest->certificate;
        io::write_file(fs::path(rec_out) / "certificate.json", ops::forest_json(fc, forest->names));
        std::cout << ops::forest_summary(fc) << " (from the blocks); pairs in "
                  << (fs::path(rec_out) / "certificate.json").string() << "\n";
        forest_ok = fc.ok();
      } else if (rec_delta >= 0) {
        const auto t0 = std::chrono::steady_clock::now();
        forest = ops::certify_reconstructed_forest(r, rec_delta, progress);
        const ForestCertificate& fc = forest->certificate;
        forest_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        io::write_file(fs::path(rec_out) / "certificate.json", ops::forest_json(fc, forest->names));
        std::cout << ops::forest_summary(fc) << " (" << forest_seconds << " s); pairs in "
                  << (fs::path(rec_out) / "certificate.json").string() << "\n";
        forest_ok = fc.ok();
      }
      // Last, so that its peak memory covers every stage.
      std::string report = ops::report_json(s, r, forest ? &forest->certificate : nullptr, forest_seconds);
      if (blocked) report = ops::with_blocks(report, ops::blocks_json(*blocked, bo));
      io::write_file(fs::path(rec_out) / "report.json", report);
      const bool blocks_agree = !blocked || blocked->boundary_mismatches.empty();
      return failed || !forest_ok || !blocks_agree ? 1 : 0;
    });
  }
  if (*export_cmd) {
    return guarded([&]() -> int {
      std::vector<NamedMesh> meshes;
      for (const std::string& p : exp_in)
        for (NamedMesh& m : read_meshes(p)) meshes.push_back(std::move(m));
      const ops::ExportOptions eo =
          export_options(exp_format, exp_single, exp_contact, "", exp_scale, command_line(argc, argv));
      const ops::ExportResult w = ops::export_meshes(meshes, exp_out, fs::path(exp_in.front()).stem().string(), eo, progress);
      print_export(w, eo, exp_out);
      std::cout << meshes.size() << " objects written to " << exp_out << " (" << w.files.size() << " files, " << w.seconds
                << " s)\n";
      return 0;
    });
  }
  if (*repair_cmd) {
    return guarded([&]() -> int {
      double scale = 0;
      const std::vector<NamedMesh> meshes = read_mesh_input(rep_in, "", 0, common, progress, scale);
      rep_opts.fair_holes = !rep_no_fair;
      std::vector<ops::RepairedObject> reports;
      const std::vector<NamedMesh> repaired = ops::repair_meshes(meshes, rep_opts, reports, progress);
      write_meshes_and_report(repaired, rep_out, "repair", ops::repair_json(reports, command_line(argc, argv)), ops::repair_summary(reports));
      for (const auto& r : reports)
        if (!r.report.ok()) return 1;
      return 0;
    });
  }
  if (*improve_cmd) {
    return guarded([&]() -> int {
      double scale = 0;
      std::optional<Series> tiled;
      const std::vector<NamedMesh> meshes = read_mesh_input(imp_in, imp_objects, 0, common, progress, scale, true,
                                                            imp.delta > 0 ? imp.delta : 0, &tiled);
      if (!imp_series.empty()) tiled = read_any(imp_series, progress, common.label_options());
      imp.keep_fraction = imp_decimate;
      ops::ImproveRun run;
      const std::vector<NamedMesh> out = ops::improve_run(meshes, imp, tiled ? &*tiled : nullptr, run, progress);
      write_meshes_and_report(out, imp_out, "improve", ops::improve_json(run, command_line(argc, argv)), ops::improve_summary(run));
      return run.ok() ? 0 : 1;
    });
  }
  if (*remesh_cmd) {
    return guarded([&]() -> int {
      double scale = 0;
      rem.method = parse_remesh_method(rem_method);
      const std::vector<NamedMesh> meshes =
          read_mesh_input(rem_in, rem_objects, 0, common, progress, scale, true, rem_delta > 0 ? rem_delta : 0);
      if (meshes.empty()) throw InvalidInput(rem_in, 0, "no object to remesh", "check --objects");
      ops::RemeshRun run;
      const std::vector<NamedMesh> out = ops::remesh_run(meshes, rem, rem_delta, run, progress);
      write_meshes_and_report(out, rem_out, "remesh", ops::remesh_json(run, command_line(argc, argv)), ops::remesh_summary(run));
      return run.ok() ? 0 : 1;
    });
  }
  if (*ecs_cmd) {
    return guarded([&]() -> int {
      double scale = 0;
      const EcsBox box = ops::parse_ecs_box(ecs_box_text);
      const std::vector<NamedMesh> meshes = read_mesh_input(ecs_in, ecs_objects, 0, common, progress, scale, true, ecs_delta);
      const ops::EcsRun run = ops::ecs_run(meshes, box, progress);
      ops::write_ecs(run, ecs_out, command_line(argc, argv));
      std::cout << ops::ecs_summary(run) << "wrote " << ecs_out << "; report in "
                << ops::report_path_for(ecs_out, "ecs").string() << "\n";
      return run.ok() ? 0 : 1;
    });
  }
  if (*tet_cmd) {
    return guarded([&]() -> int {
      if (tet_ecs && tet_box_text.empty()) throw InvalidInput("", 0, "--ecs needs --box X0,Y0,Z0,X1,Y1,Z1");
      if (!tet_ecs && !tet_box_text.empty()) throw InvalidInput("", 0, "--box is for --ecs", "add --ecs");
      double scale = 0;
      const std::vector<NamedMesh> meshes = read_mesh_input(tet_in, tet_objects, 0, common, progress, scale, true, tet_delta);
      std::optional<ops::EcsRun> ecs;
      if (tet_ecs) {
        ecs = ops::ecs_run(meshes, ops::parse_ecs_box(tet_box_text), progress);
        std::cout << ops::ecs_summary(*ecs);
      }
      const ops::TetMesh m = ops::tetrahedralize(meshes, ecs ? &*ecs : nullptr, tet, tet_out, command_line(argc, argv), progress);
      std::cout << ops::tetmesh_summary(m) << "wrote " << (fs::path(tet_out) / "mesh.vtu").string() << " and mesh.node/.ele/.face; report in "
                << (fs::path(tet_out) / "report.json").string() << "\n";
      return 0;
    });
  }
  if (*patch_cmd) {
    return guarded([&]() -> int {
      const std::vector<NamedMesh> all =
          read_mesh_inputs(patch_in, "^" + std::regex_replace(patch_object, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") + "$",
                           common, progress);
      if (all.empty())
        throw InvalidInput(patch_in.front(), 0, "no object named '" + patch_object + "' with a surface",
                           "give --object with one of the names `ultramesh-cli info` lists");
      const Vec3 at = parse_point(patch_at, "--at");
      const auto [triangle, on_surface] = nearest_triangle(all.front().mesh, at);
      const GeodesicPatch p = geodesic_patch(all.front().mesh, triangle, on_surface, patch_radius);
      std::cout.precision(10);
      std::cout << "patch of " << patch_object << " within " << patch_radius << " of (" << on_surface.x << ", "
                << on_surface.y << ", " << on_surface.z << ") on triangle " << triangle << ": area " << p.area
                << ", volume " << p.volume << ", " << p.triangles.size() << " triangles, " << p.boundary_loops
                << " boundary loop(s) of length " << p.boundary_length << (p.whole_component ? " (all of its connected piece of the surface)" : "")
                << "\n";
      return 0;
    });
  }
  if (*quality_cmd) {
    return guarded([&]() -> int {
      const std::vector<NamedMesh> all = read_mesh_inputs(qual_in, qual_objects, common, progress);
      std::cout << (qual_json ? ops::quality_table_json(all) + "\n" : ops::quality_table_text(all));
      return 0;
    });
  }
  if (*cable_cmd) {
    return guarded([&]() -> int {
      double scale = cab_scale;
      // In a mesh file the regex selects objects in reduce_to_cables, which lists those left out.
      std::vector<NamedMesh> meshes =
          read_mesh_input(cab_in, cab.objects_regex, cab.threads, common, progress, scale, false);
      cab.microns_per_unit = scale;
      cab.write_hoc = cab_format != "swc";
      cab.write_swc = cab_format != "hoc";
      cab.source = fs::path(cab_in).filename().string();
      cab.command = command_line(argc, argv);
      const ops::CableRunResult r = ops::reduce_to_cables(meshes, cab, progress);
      ops::write_cable_outputs(r, meshes, cab_out, cab);
      for (const auto& o : r.objects) {
        if (o.failed) std::cerr << "object '" << o.name << "': not reduced: " << o.failure << "\n";
        else
          for (const std::string& w : o.model.warnings) std::cerr << "warning: object '" << o.name << "': " << w << "\n";
      }
      const ops::CableTotals t = ops::cable_totals(r);
      const double s2 = scale * scale, s3 = s2 * scale;
      std::cout << r.objects.size() << " objects: " << t.reduced << " reduced, " << t.failed << " failed; " << t.sections
                << " sections, " << t.cycles_cut << " cycle(s) cut; mesh area " << t.mesh_area * s2 << " um2, volume "
                << t.mesh_volume * s3 << " um3; cable area " << t.cable_area * s2 << " um2, volume " << t.cable_volume * s3
                << " um3; " << r.wall_seconds << " s; report in " << (fs::path(cab_out) / "report.json").string() << "\n";
      if (!r.not_selected.empty()) std::cout << r.not_selected.size() << " object(s) not selected by --objects\n";
      return t.failed ? 1 : 0;
    });
  }
  if (*gvd_cmd) {
    return guarded([&]() -> int {
      const auto t0 = std::chrono::steady_clock::now();
      GvdDiagram g;
      if (gvd_dim == 2) {
        if (gvd_in.size() != 1 || !gvd_section)
          throw InvalidInput("", 0, "--dim 2 takes one series and --section N", "e.g. gvd S.ser --dim 2 --section 40 -o G.obj");
        Series series = read_any(gvd_in.front(), progress, common.label_options());
        if (!gvd_objects.empty()) {
          ops::ReconstructOptions ro;
          ro.objects_regex = gvd_objects;
          series = ops::select(series, ro);
        }
        g = ops::gvd_of_section(series, *gvd_section, gvd_opts, progress);
      } else {
        if (gvd_section) throw InvalidInput("", 0, "--section needs --dim 2");
        g = ops::gvd_of_meshes(read_mesh_inputs(gvd_in, gvd_objects, common, progress), gvd_opts, progress);
      }
      for (const std::string& text : gvd_queries) {
        const GvdQuery q = g.query(parse_point(text, "--query"));
        if (!q.inside)
          std::cout << "query " << text << ": outside the octree's root box\n";
        else
          std::cout << "query " << text << ": nearest object '" << g.object_names()[q.object] << "', distance "
                    << q.distance << ", at " << q.closest.x << "," << q.closest.y << "," << q.closest.z
                    << " (leaf width " << q.leaf_width << ")\n";
      }
      ops::write_gvd(g, gvd_out);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const fs::path report = fs::path(gvd_out).parent_path() / "report.json";
      io::write_file(report, ops::gvd_report_json(g, gvd_opts, command_line(argc, argv),
                                                  fs::path(gvd_in.front()).filename().string(), wall));
      const GvdStatistics& st = g.statistics();
      std::cout << g.object_names().size() << " objects (" << st.dimension << "-D): octree depth " << st.depth_reached
                << ", " << st.leaves << " leaves (a uniform grid at the finest leaf: " << st.uniform_cells << " cells), "
                << std::fixed << std::setprecision(1) << st.memory_bytes / 1048576.0 << " MB; " << g.facets().size()
                << " facets; " << std::defaultfloat << std::setprecision(4) << wall << " s; wrote " << gvd_out
                << "; report in " << report.string() << "\n";
      if (!st.separated()) {
        std::cerr << "warning: not every object is separated: " << st.unresolved_leaves
                  << " finest leaves still meet or touch two objects, " << st.unseparated_leaves
                  << " leaves meet an object but border another's label. Objects that touch or overlap cannot be "
                     "separated: curate or separate them first (`ultramesh-cli curate SERIES --delta D`, or "
                     "`reconstruct --delta D --curate --separate`); objects that are merely close need a larger "
                     "--max-depth\n";
        return 1;
      }
      return 0;
    });
  }
  if (*sdf_cmd) {
    return guarded([&]() -> int {
      const auto t0 = std::chrono::steady_clock::now();
      if (!sdf_box.empty()) {
        Box3 b;
        b.extend({sdf_box[0], sdf_box[1], sdf_box[2]});
        b.extend({sdf_box[3], sdf_box[4], sdf_box[5]});
        sdf_opts.box = b;
      }
      sdf_opts.labels = !sdf_no_labels;
      const std::vector<NamedMesh> meshes = read_mesh_inputs(sdf_in, sdf_objects, common, progress);
      SdfResult r = signed_distance_volume(meshes, sdf_opts, progress);
      for (const std::string& w : r.warnings) std::cerr << "warning: " << w << "\n";
      r.volume.command = command_line(argc, argv);
      std::string source;
      for (const auto& in : sdf_in) source += (source.empty() ? "" : " ") + fs::path(in).filename().string();
      r.volume.source = source;
      write_volume_hdf5(r.volume, sdf_out);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const fs::path report = ops::report_path_for(sdf_out, "sdf");
      io::write_file(report, ops::sdf_report_json(r, sdf_opts, sdf_out, wall));
      const auto& d = r.volume.dims;
      std::cout << meshes.size() << " objects, " << r.triangles << " triangles: " << d[0] << " x " << d[1] << " x "
                << d[2] << " samples at " << sdf_opts.spacing << " (distance " << std::setprecision(3)
                << r.seconds_distance << " s, inside test " << r.seconds_sign << " s, " << wall << " s in all); wrote "
                << sdf_out << "; report in " << report.string() << "\n";
      return 0;
    });
  }
  if (*iso_cmd) {
    return guarded([&]() -> int {
      const ScalarVolume v = read_volume_input(iso_in, iso_dataset, common, progress);
      iso_opts.close_at_boundary = !iso_open;
      std::optional<SurfaceMesh> compare;
      if (!iso_compare.empty()) compare = ops::merged_mesh(read_mesh_inputs({iso_compare}, "", common, progress));
      const ops::IsosurfaceRun run = ops::isosurface_of(v, iso_opts, compare ? &*compare : nullptr, progress);
      std::ostringstream summary;
      summary << "isosurface at " << iso_opts.value << " of " << v.field << ": " << run.surface.mesh.num_triangles()
              << " triangles, " << run.surface.components << " component(s), area " << run.surface.area
              << ", enclosed volume " << run.surface.volume;
      if (run.surface.capped_triangles) summary << ", " << run.surface.capped_triangles << " triangles cap the grid's faces";
      if (run.hausdorff) summary << "; Hausdorff distance to " << iso_compare << ": " << *run.hausdorff;
      summary << "; " << std::setprecision(3) << run.surface.seconds << " s to extract\n"
              << (run.certificate.ok() ? "PASS" : "FAIL") << " certificate: closed, manifold, outward, no "
                 "self-intersections";
      for (const auto& p : run.certificate.problems) summary << "\n  " << p;
      summary << "\n";
      write_meshes_and_report({{fs::path(iso_out).stem().string(), run.surface.mesh}}, iso_out, "isosurface",
                              ops::isosurface_report_json(run, v, iso_opts, command_line(argc, argv)), summary.str());
      return run.certificate.ok() || run.surface.mesh.num_triangles() == 0 ? 0 : 1;
    });
  }
  if (*spec_cmd) {
    return guarded([&]() -> int {
      const ScalarVolume v = read_volume_input(spec_in, spec_dataset, common, progress);
      if (!spec_range.empty()) spec_opts.range = std::make_pair(spec_range[0], spec_range[1]);
      const ContourSpectrum s = compute_contour_spectrum(v, spec_opts, progress);
      io::write_file(spec_out, ops::contour_spectrum_csv(s));
      std::cout << "contour spectrum of " << v.field << " at " << s.values.size() << " values from " << s.values.front()
                << " to " << s.values.back() << " (" << std::setprecision(3) << s.seconds << " s); wrote " << spec_out
                << "\n";
      return 0;
    });
  }
  if (*ct_cmd) {
    return guarded([&]() -> int {
      const ScalarVolume v = read_volume_input(ct_in, ct_dataset, common, progress);
      const ContourTree t = compute_contour_tree(v, {}, progress);
      io::write_file(ct_out, ops::contour_tree_json(t, v, command_line(argc, argv)));
      std::size_t count[5] = {0, 0, 0, 0, 0};
      for (const auto& n : t.nodes) ++count[static_cast<int>(n.kind)];
      std::cout << "contour tree of " << v.field << ": " << t.nodes.size() << " nodes (" << count[0] << " minima, "
                << count[1] << " maxima, " << count[2] << " joins, " << count[3] << " splits, " << count[4]
                << " saddles), " << t.arcs.size() << " arcs (" << std::setprecision(3) << t.seconds << " s); wrote "
                << ct_out << "\n";
      return 0;
    });
  }
  if (*path_cmd) {
    return guarded([&]() -> int {
      const Vec3 from = parse_point(path_from, "--from"), to = parse_point(path_to, "--to");
      const ops::GvdComplex c = ops::read_gvd_complex(path_in);
      const GvdPath p = shortest_gvd_path(c.points, c.edges, from, to);
      if (!p.found) {
        std::cerr << "error: no path on the GVD between the two points (its pieces are not connected)\n";
        return 1;
      }
      std::cout << "path of " << p.points.size() << " points, length " << p.length << " (" << p.snap_from << " and "
                << p.snap_to << " of it from the points onto the GVD)\n";
      if (!path_out.empty()) {
        std::ostringstream out;
        out.precision(17);
        if (fs::path(path_out).extension() == ".csv") {
          out << "x,y,z\n";
          for (const Vec3& q : p.points) out << q.x << ',' << q.y << ',' << q.z << '\n';
        } else {
          for (const Vec3& q : p.points) out << "v " << q.x << ' ' << q.y << ' ' << q.z << '\n';
          out << "l";
          for (std::size_t i = 1; i <= p.points.size(); ++i) out << ' ' << i;
          out << '\n';
        }
        io::write_file(path_out, out.str());
        std::cout << "wrote " << path_out << "\n";
      }
      return 0;
    });
  }
  if (*ac_cmd) {
    return guarded([&]() -> int {
      const auto t0 = std::chrono::steady_clock::now();
      if (!ac_box_text.empty()) {
        const EcsBox b = ops::parse_ecs_box(ac_box_text);
        ac_opts.box.extend(b.lo);
        ac_opts.box.extend(b.hi);
      }
      const std::vector<NamedMesh> meshes = read_mesh_inputs(ac_in, ac_objects, common, progress);
      const GvdDiagram g = ops::gvd_of_meshes(meshes, ac_gvd, progress);
      if (!g.statistics().separated())
        std::cerr << "warning: the GVD did not separate every object (" << g.statistics().unresolved_leaves
                  << " finest leaves meet two objects): cells there may meet two objects' boundaries; raise "
                     "--max-depth, or curate and separate touching objects first\n";
      const AlignedCells cells = ops::aligned_cells_of(meshes, g, ac_opts, progress);
      ops::write_aligned_cells(cells, ac_out);
      std::vector<ops::TetgenComparison> tetgen;
      if (ac_tetgen) {
        for (double q : ac_radius_edges) {
          ops::TetOptions to;
          to.radius_edge = q;
          const fs::path dir = fs::path(ac_out).parent_path() /
                               (fs::path(ac_out).stem().string() + ".tetgen" + (q > 0 ? "-q" + std::to_string(q).substr(0, 3) : std::string()));
          tetgen.push_back(ops::tetgen_for_box(meshes, cells.statistics.box, to, dir, progress));
        }
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const fs::path report = ops::report_path_for(ac_out, "cells");
      io::write_file(report, ops::aligned_cells_json(cells, g, ac_opts, tetgen, command_line(argc, argv),
                                                     fs::path(ac_in.front()).filename().string(), wall));
      std::cout << ops::aligned_cells_summary(cells, tetgen) << std::setprecision(4) << wall << " s; wrote " << ac_out
                << "; report in " << report.string() << "\n";
      return cells.statistics.aligned() ? 0 : 1;
    });
  }
  if (*explode_cmd) {
    return guarded([&]() -> int {
      const std::vector<NamedMesh> meshes = read_mesh_inputs(expl_in, expl_objects, common, progress);
      const GvdDiagram g = ops::gvd_of_meshes(meshes, expl_opts, progress);
      const std::vector<NamedMesh> moved = ops::exploded_meshes(meshes, g, expl_anchor, expl_lambda);
      ops::write_mesh_file(moved, expl_out);
      std::size_t anchor = 0;
      for (std::size_t i = 0; i < meshes.size(); ++i)
        if (meshes[i].name == expl_anchor) anchor = i;
      const std::vector<int> rings = g.rings_from(static_cast<std::int32_t>(anchor));
      const int deepest = rings.empty() ? 0 : *std::max_element(rings.begin(), rings.end());
      std::cout << meshes.size() << " objects exploded around '" << expl_anchor << "' in " << deepest
                << " ring(s) of the GVD's dual graph; wrote " << expl_out << "\n";
      // Objects moving apart in different directions can run into others: say so.
      std::vector<const SurfaceMesh*> moved_meshes;
      for (const auto& m : moved) moved_meshes.push_back(&m.mesh);
      const ForestCertificate fc = certify_forest(moved_meshes, 0.0, progress);
      if (fc.intersecting_object_pairs > 0) {
        const ForestPair& first = fc.failing.front();
        std::cerr << "warning: after the explosion " << fc.intersecting_object_pairs
                  << " pair(s) of objects intersect, " << fc.intersecting_triangle_pairs << " triangle pairs (first: '"
                  << moved[first.a].name << "' and '" << moved[first.b].name << "', " << first.intersecting_pairs
                  << "): a view, not a model; raise --lambda to move the rings further apart\n";
      } else {
        std::cout << "the exploded objects do not intersect one another\n";
      }
      if (!g.statistics().separated())
        std::cerr << "warning: the GVD did not separate every object (raise --max-depth): directions near those may be off\n";
      return 0;
    });
  }
  if (*verify) {
    bool all_ok = true, unreadable = false;
    nlohmann::json arr = nlohmann::json::array();
    std::optional<Series> series;
    std::set<std::string> series_objects;
    if (!verify_series.empty()) {
      try {
        series = read_any(verify_series, progress, common.label_options());
      } catch (const Error& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
      }
      for (const Section& sec : series->sections)
        for (const Contour& c : sec.contours)
          if (c.closed) series_objects.insert(c.name);
    }
    std::vector<NamedMesh> forest;  // every mesh object read, for --delta
    for (const auto& path : verify_paths) {
      std::vector<NamedMesh> meshes;
      try {
        meshes = read_meshes(path);
      } catch (const Error& e) {
        std::cerr << "error: " << e.what() << "\n";
        unreadable = true;
        if (verify_json) arr.push_back({{"file", path}, {"error", e.what()}});
        continue;
      }
      for (const auto& nm : meshes) {
        MeshCertificate c;
        std::optional<ContourReproduction> rep;
        try {
          c = certify_mesh(nm.mesh, progress);
          if (series) {
            // Other tools lose leading and trailing blanks of names ("d19rh14 total "): match on
            // the trimmed name when the exact one is absent and the trimmed one is unique.
            std::string object = nm.name;
            if (!series_objects.count(object)) {
              std::vector<std::string> same;
              for (const std::string& o : series_objects)
                if (ops::trim_blanks(o) == ops::trim_blanks(nm.name)) same.push_back(o);
              if (same.size() == 1) object = same.front();
            }
            if (!series_objects.count(object)) {
              rep = ContourReproduction{};
              rep->problems.push_back("the series has no object named '" + nm.name +
                                      "' (mesh objects are matched to series objects by name)");
            } else {
              ReproductionOptions ro;
              ro.relative_tolerance = verify_tolerance;
              rep = check_contour_reproduction(nm.mesh, *series, object, ro, progress);
            }
          }
        } catch (const Cancelled&) {
          std::cerr << "cancelled\n";
          return 130;
        }
        all_ok = all_ok && c.ok() && (!rep || rep->ok());
        const MeshQuality q = measure_quality(nm.mesh);
        if (verify_json) {
          arr.push_back({{"file", path}, {"object", nm.name}, {"ok", c.ok()},
                         {"vertices", c.vertices}, {"triangles", c.triangles},
                         {"closed", c.closed}, {"manifold", c.manifold},
                         {"oriented_outward", c.oriented_outward},
                         {"self_intersection_free", c.self_intersection_free},
                         {"boundary_edges", c.boundary_edges},
                         {"non_manifold_edges", c.non_manifold_edges},
                         {"non_manifold_vertices", c.non_manifold_vertices},
                         {"inconsistent_edges", c.inconsistent_edges},
                         {"degenerate_triangles", c.degenerate_triangles},
                         {"self_intersecting_pairs", c.self_intersecting_pairs},
                         {"components", c.components}, {"genus", c.genus},
                         {"area", c.area}, {"volume", c.volume},
                         {"min_angle_deg", c.min_angle_deg}, {"max_angle_deg", c.max_angle_deg},
                         {"problems", c.problems}});
          arr.back()["quality"] = nlohmann::json::parse(ops::quality_json(q));
          if (rep) {
            arr.back()["ok"] = c.ok() && rep->ok();
            arr.back()["contours_reproduced"] = rep->ok();
            arr.back()["contour_deviation"] = rep->max_deviation;
            arr.back()["contour_deviation_section"] = rep->worst_section;
            arr.back()["contour_tolerance"] = rep->tolerance;
            arr.back()["sections_checked"] = rep->sections_checked;
            for (const auto& p : rep->problems) arr.back()["problems"].push_back(p);
          }
        } else {
          std::ostringstream line;
          const bool pass = c.ok() && (!rep || rep->ok());
          line << std::setprecision(6) << (pass ? "PASS " : "FAIL ") << path << " [" << nm.name
               << "] triangles=" << c.triangles << " closed=" << (c.closed ? "yes" : "no")
               << " manifold=" << (c.manifold ? "yes" : "no")
               << " oriented=" << (c.oriented_outward ? "yes" : "no")
               << " self-intersections=" << c.self_intersecting_pairs
               << " genus=" << (c.closed && c.manifold ? std::to_string(c.genus) : std::string("n/a"))
               << " components=" << c.components << " area=" << c.area << " volume=" << c.volume
               << " min-angle=" << c.min_angle_deg;
          line << " mean-min-angle=" << q.mean_min_angle_deg << " Q-mean=" << q.q_mean
               << " ratio-median=" << q.ratio_median;
          if (rep)
            line << " contours=" << (rep->ok() ? "reproduced" : "NOT reproduced") << " deviation=" << rep->max_deviation
                 << " (section " << rep->worst_section << ", " << rep->sections_checked << " sections checked)";
          std::cout << line.str() << "\n";
          for (const auto& p : c.problems) std::cout << "  problem: " << p << "\n";
          if (rep)
            for (const auto& p : rep->problems) std::cout << "  problem: " << p << "\n";
        }
      }
      if (verify_delta >= 0)
        for (auto& nm : meshes) forest.push_back(std::move(nm));
    }
    if (verify_delta >= 0 && !unreadable) {
      std::vector<const SurfaceMesh*> ms;
      std::vector<std::string> names;
      for (const auto& nm : forest) {
        ms.push_back(&nm.mesh);
        names.push_back(nm.name);
      }
      ForestCertificate fc;
      try {
        fc = certify_forest(ms, verify_delta, progress);
      } catch (const Cancelled&) {
        std::cerr << "cancelled\n";
        return 130;
      }
      all_ok = all_ok && fc.ok();
      if (verify_json) {
        arr.push_back({{"forest", nlohmann::json::parse(ops::forest_json(fc, names))}});
      } else {
        std::cout << ops::forest_summary(fc) << "\n";
        std::size_t shown = 0;
        for (const ForestPair& p : fc.failing) {
          if (++shown > 20) {
            std::cout << "  ... " << fc.failing.size() - 20 << " more pairs (see --json)\n";
            break;
          }
          std::cout << "  pair: " << names[p.a] << " / " << names[p.b] << ": " << p.intersecting_pairs
                    << " intersecting triangle pairs, gap " << p.min_gap << "\n";
        }
      }
    }
    const int rc = unreadable ? 2 : all_ok ? 0 : 1;
    if (verify_json) std::cout << arr.dump(2) << "\n";
    else std::cout << "verdict: " << (rc == 0 ? "PASS" : rc == 1 ? "FAIL" : "FAIL (unreadable input)") << "\n";
    return rc;
  }
  return guarded([&]() -> int {
    if (*info) {
      Series s = read_any(info_path, progress, common.label_options());
      ContourValidityReport validity;
      if (info_check) validity = check_contours(s, progress);
      const ContourValidityReport* v = info_check ? &validity : nullptr;
      std::cout << (info_json_flag ? ops::info_json(s, info_max, v) + "\n" : ops::info_text(s, info_max, v));
    } else if (*phantom) {
      Series s = generate_phantom(po);
      auto warnings = write_reconstruct(s, phantom_out, "phantom", progress);
      for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
      std::cerr << "wrote " << (fs::path(phantom_out) / "phantom.ser").string() << "\n";
    } else if (*convert) {
      Series s = read_any(conv_in, progress, common.label_options());
      const std::string name = conv_name.empty() ? s.name : conv_name;
      auto warnings = write_reconstruct(s, conv_out, name, progress);
      for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
      std::cerr << "wrote " << (fs::path(conv_out) / (name + ".ser")).string() << " ("
                << s.sections.size() << " sections, " << s.skipped.size() << " skipped items listed by 'info')\n";
    } else if (*pipeline) {
      const auto t0 = std::chrono::steady_clock::now();
      Series s = read_any(pipe_in, progress, common.label_options());
      const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      fs::create_directories(pipe_out);
      ContourValidityReport validity = check_contours(s, progress);
      io::write_file(fs::path(pipe_out) / "info.json", ops::info_json(s, 0, &validity));
      write_reconstruct(s, fs::path(pipe_out) / "series", s.name, progress);
      const auto t1 = std::chrono::steady_clock::now();
      const ops::ReconstructResult rec = ops::reconstruct(s, ops::ReconstructOptions{}, progress);
      const double rec_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      std::vector<NamedMesh> meshes;
      std::size_t ok = 0, tris = 0;
      for (const auto& o : rec.objects)
        if (!o.tiled.failed) {
          meshes.push_back({o.name, o.tiled.mesh});
          ok += o.certified();
          tris += o.tiled.mesh.num_triangles();
        }
      std::vector<const NamedMesh*> all;
      for (const auto& m : meshes) all.push_back(&m);
      write_obj(all, fs::path(pipe_out) / "surfaces.obj");
      io::write_file(fs::path(pipe_out) / "report.json", ops::report_json(s, rec));
      io::write_file(fs::path(pipe_out) / "report.csv", ops::report_csv(rec));
      std::string summary = "Ultramesh pipeline summary\n==========================\n";
      summary += ops::info_text(s, 50, &validity);
      summary += "\nread in " + std::to_string(read_s) + " s\n";
      summary += "surfaces: " + std::to_string(rec.objects.size()) + " objects, " + std::to_string(ok) +
                  " certified (closed, manifold, outward, no self-intersections, contours reproduced), " + std::to_string(tris) +
                 " triangles, in " + std::to_string(rec_s) + " s\n";
      for (const auto& o : rec.objects)
        if (!o.certified())
          summary += "  not certified: " + o.name + ": " + o.first_problem() + "\n";
      // Cable models of the certified surfaces, as `cable` writes them, into cables/.
      std::vector<NamedMesh> certified;
      for (const auto& o : rec.objects)
        if (o.certified()) certified.push_back({o.name, o.tiled.mesh});
      ops::CableRunOptions co;
      co.microns_per_unit = s.units.empty() ? 1.0 : microns_per_unit(s.units);
      if (!(co.microns_per_unit > 0)) co.microns_per_unit = 1.0;
      co.source = fs::path(pipe_in).filename().string();
      co.command = command_line(argc, argv);
      const ops::CableRunResult cables = ops::reduce_to_cables(certified, co, progress);
      ops::write_cable_outputs(cables, certified, fs::path(pipe_out) / "cables", co);
      for (const auto& c : cables.objects)
        if (c.failed) summary += "  no cable model: " + c.name + ": " + c.failure + "\n";
      const ops::CableTotals ct = ops::cable_totals(cables);
      summary += "cable models (NEURON hoc, SWC): " + std::to_string(ct.reduced) + " objects, " + std::to_string(ct.sections) +
                 " sections, cable area / mesh area " +
                 std::to_string(ct.mesh_area > 0 ? ct.cable_area / ct.mesh_area : 0.0) +
                 ", in " + std::to_string(cables.wall_seconds) + " s\n";
      summary += "wrote: info.json, series/" + s.name + ".ser (RECONSTRUCT copy), surfaces.obj, report.json, report.csv, "
                 "cables/ (NAME.hoc, NAME.swc, NAME_regions.csv, NAME_sections.ply, report.json)\n";
      summary += "next steps for simulation: ultramesh-cli improve, remesh (CVT, kappa-CVT), ecs and tetmesh; for "
                 "each object's Voronoi cell: gvd, path, explode, aligned-cells (convex cells for immersed-boundary "
                 "solvers); for volumes: sdf (signed distance, HDF5), isosurface, contour-tree, spectrum (see --help); "
                 "a forest with a guaranteed gap: reconstruct --curate --separate --delta 0.01, and for whole "
                 "volumes in bounded memory add --block-slabs 16 (resumable; --blocks for array jobs, --mpi)\n";
      io::write_file(fs::path(pipe_out) / "summary.txt", summary);
      std::cout << summary;
    }
    return 0;
  });
}
