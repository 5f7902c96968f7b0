#pragma once
// The cable operation shared by `ultramesh-cli cable` and the app: reduces each selected object
// to a cable model (algo/cable.h) and writes, per object, NAME.hoc, NAME.swc, NAME_regions.csv
// and NAME_sections.ply (the mesh with each triangle's section), and one report.json. An object
// of several pieces (a tree each) gets NAME_tree2.swc, ... beside NAME.swc.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "algo/cable.h"
#include "core/progress.h"
#include "io/cable_io.h"
#include "io/mesh_io.h"

namespace um::ops {

struct CableRunOptions {
  std::string objects_regex;       ///< ECMAScript regex on object names; empty = all
  CableOptions cable;
  double microns_per_unit = 1.0;   ///< the meshes' unit in microns (NEURON works in microns)
  bool write_hoc = true, write_swc = true;
  std::size_t threads = 0;         ///< objects reduced at once (0: one per core; same output)
  std::string source;              ///< where the meshes came from, for the file headers
  std::string command;             ///< the command line, for report.json
};

struct CableObjectResult {
  std::string name;
  std::string file_stem;           ///< safe file name, unique within the run
  std::size_t triangles = 0;
  bool failed = false;
  std::string failure;             ///< why, when failed
  CableModel model;
  SwcFigures swc;                  ///< microns
  double seconds = 0;
};

struct CableRunResult {
  std::vector<CableObjectResult> objects;  ///< in input order
  std::vector<std::string> not_selected;   ///< names the regex left out
  double wall_seconds = 0;
  double microns_per_unit = 1.0;
};

/// Sums over the objects of a run (areas and volumes in the meshes' units).
struct CableTotals {
  std::size_t reduced = 0, failed = 0, sections = 0, cycles_cut = 0;
  double mesh_area = 0, mesh_volume = 0, cable_area = 0, cable_volume = 0;
};
CableTotals cable_totals(const CableRunResult& result);

/// Reduces the selected meshes. An object that cannot be reduced (open, non-manifold, inward)
/// is marked failed with the reason and the others go on; Cancelled stops the run.
CableRunResult reduce_to_cables(const std::vector<NamedMesh>& meshes, const CableRunOptions& options,
                                Progress& progress);

/// A run's result from cable models made earlier (the app keeps them in its objects), with the
/// same file names reduce_to_cables gives, so that write_cable_outputs writes the same files.
CableRunResult cable_result_of(const std::vector<std::pair<std::string, std::shared_ptr<const CableModel>>>& models,
                               double microns_per_unit);

/// The SWC file of the k-th tree (largest area first) of an object: STEM.swc for the first,
/// STEM_tree2.swc, STEM_tree3.swc, ... for the others (NEURON's Import3d reads one tree per file).
std::string swc_file_name(const std::string& stem, std::size_t tree);

/// Writes the files of every reduced object into `dir` (created) and report.json.
void write_cable_outputs(const CableRunResult& result, const std::vector<NamedMesh>& meshes,
                         const std::filesystem::path& dir, const CableRunOptions& options);

/// report.json: per object the mesh area and volume, the cable area and volume and their
/// relative errors, the SWC's, sections, cycles cut, merges, warnings and the time per stage.
std::string cable_report_json(const CableRunResult& result, const CableRunOptions& options);

}  // namespace um::ops
