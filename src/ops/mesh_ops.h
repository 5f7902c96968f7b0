#pragma once
// Operations on finished meshes, shared by the CLI and the app (issue 7): repair of meshes made
// elsewhere and the quality table, with their reports; writing a set of named meshes to one
// file chosen by its extension.
#include <filesystem>
#include <string>
#include <vector>

#include "algo/forest_certificate.h"
#include "algo/mesh_improve.h"
#include "algo/mesh_quality.h"
#include "algo/mesh_repair.h"
#include "algo/remesh.h"
#include "model/series.h"
#include "core/progress.h"
#include "io/mesh_io.h"

namespace um::ops {

/// Writes the meshes to `path` by its extension: .obj (one `o` group per object), or .off,
/// .ply, .stl for a single object. Throws InvalidInput naming the path when the extension is
/// unknown or a single-object format is given several objects; IoError.
void write_mesh_file(const std::vector<NamedMesh>& meshes, const std::filesystem::path& path);

/// The file beside `output` that holds an operation's report: `<stem>.<what>.json`.
std::filesystem::path report_path_for(const std::filesystem::path& output, const std::string& what);

struct RepairedObject {
  std::string name;
  RepairReport report;
};

/// Repairs every mesh (in input order). Objects are independent; Cancelled stops the run.
std::vector<NamedMesh> repair_meshes(const std::vector<NamedMesh>& meshes, const RepairOptions& options,
                                     std::vector<RepairedObject>& reports, Progress& progress);

/// JSON array, one entry per object: before/after certificate figures, each step's counts,
/// the actions taken and what remains.
std::string repair_json(const std::vector<RepairedObject>& reports, const std::string& command);

/// One line per object ("PASS name: ..." / "FAIL name: ...") and its actions, indented.
std::string repair_summary(const std::vector<RepairedObject>& reports);

struct ImprovedMesh {
  std::string name;
  ImprovedObject stats;
  MeshCertificate certificate;       ///< of the result
  bool contours_checked = false;     ///< a series was given with an object of this name
  double contour_deviation = 0;      ///< largest slice-to-contour distance afterwards (series units)
  int contour_deviation_section = -1;
};

struct ImproveRun {
  std::vector<ImprovedMesh> objects;   ///< in input order
  bool forest_checked = false;         ///< delta >= 0 and more than one object
  ForestCertificate forest;            ///< of the results, with the options' delta
  double delta = -1;
  double wall_seconds = 0;
  bool ok() const;                     ///< every object certified (and the forest, when checked)
};

/// Improves the meshes (algo/mesh_improve.h), certifies each result and, with delta >= 0, the
/// forest; with `series`, measures how far each result's slices are from its contours.
std::vector<NamedMesh> improve_run(const std::vector<NamedMesh>& meshes, const ImproveOptions& options,
                                   const Series* series, ImproveRun& run, Progress& progress);

std::string improve_json(const ImproveRun& run, const std::string& command);
std::string improve_summary(const ImproveRun& run);

/// The quality table (Table 6.2, Fig. 6.11b, eq. 3.7) of every mesh as JSON, and as text
/// with one row per object.
std::string quality_table_json(const std::vector<NamedMesh>& meshes);
std::string quality_table_text(const std::vector<NamedMesh>& meshes);

struct RemeshedObject {
  std::string name;
  std::size_t samples = 0;          ///< asked for this object
  RemeshResult result;              ///< its mesh, quality (Table 3.1) and CVT figures
  MeshQuality input_quality;
  MeshCertificate certificate;      ///< of the result
  /// With a forest check: the remesh came closer than delta to a neighbour (or met it), so
  /// the object kept its input surface.
  bool rolled_back = false;
};

struct RemeshRun {
  std::vector<RemeshedObject> objects;  ///< in input order
  RemeshOptions options;
  bool forest_checked = false;          ///< delta >= 0 and more than one object
  ForestCertificate forest;             ///< of the results, with `delta`
  double delta = -1;
  double wall_seconds = 0;
  /// Every object certified and without topological errors (and the forest, when checked).
  bool ok() const;
};

/// Remeshes every mesh with `options` (its `samples` shared out over the objects by area, at
/// least 8 each); certifies each result and, with delta >= 0 and several objects, the forest:
/// objects whose new surfaces meet a neighbour or come closer than delta keep their input
/// surfaces (rolled back, listed), and the forest is certified again.
std::vector<NamedMesh> remesh_run(const std::vector<NamedMesh>& meshes, const RemeshOptions& options, double delta,
                                  RemeshRun& run, Progress& progress);
std::string remesh_json(const RemeshRun& run, const std::string& command);
/// Table 3.1's rows, one per object, and what failed.
std::string remesh_summary(const RemeshRun& run);

}  // namespace um::ops
