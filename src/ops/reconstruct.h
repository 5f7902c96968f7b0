#pragma once
// The reconstruction operation shared by `ultramesh-cli reconstruct` and the app: selects the
// objects and sections, tiles each object, certifies each mesh, and reports.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "algo/contour_reproduction.h"
#include "algo/curation.h"
#include "algo/forest_separation.h"
#include "algo/forest_certificate.h"
#include "algo/mesh_quality.h"
#include "algo/tiler.h"
#include "algo/verify.h"
#include "core/progress.h"
#include "model/series.h"

namespace um::ops {

struct ReconstructOptions {
  std::string objects_regex;            ///< ECMAScript regex on object names; empty = all
  std::optional<int> first_section, last_section;  ///< section numbers (inclusive)
  std::optional<Box2> window;           ///< keep objects with a contour meeting this xy box
  bool certify = true;
  /// Objects reconstructed at once (0: one per core). The output does not depend on it.
  std::size_t threads = 0;
  TilerOptions tiler;
  /// When set, the selected sections are curated first (2-D, every pair of objects at least
  /// delta apart on each section) and the objects are tiled from the curated contours.
  std::optional<CurationOptions> curation;
  /// When > 0, all objects are tiled first and then moved apart along z (forest_separation.h)
  /// so that no two intersect within a slab and they keep this gap there, before certification.
  double separation_delta = 0;
};

/// A surface's size, area and volume (series units).
struct MeshFigures {
  std::size_t triangles = 0, vertices = 0;
  double area = 0, volume = 0;
};

struct ObjectReport {
  std::string name;
  TiledObject tiled;
  /// Set when the mesh was written and released before the report (reconstruction in blocks
  /// with one file per object): its figures.
  std::optional<MeshFigures> released;
  MeshFigures figures() const {
    if (released) return *released;
    return {tiled.mesh.num_triangles(), tiled.mesh.num_vertices(), tiled.mesh.area(), tiled.mesh.signed_volume()};
  }
  MeshCertificate certificate;  ///< valid when certified and not failed
  ContourReproduction reproduction;  ///< the mesh sliced at each section against the contours
  MeshQuality quality;               ///< triangle quality (with the certificate)
  double tile_seconds = 0, certify_seconds = 0;
  /// Tiled, its certificate holds and it reproduces the contours on their sections (false when
  /// the run skipped certification).
  bool certified() const { return !tiled.failed && certificate.ok() && reproduction.ok(); }
  /// Why it is not certified: the tiler's failure, else the first problem of the certificate,
  /// else of the contour reproduction; empty when certified.
  std::string first_problem() const {
    if (tiled.failed) return tiled.failure;
    if (!certificate.problems.empty()) return certificate.problems.front();
    if (!reproduction.problems.empty()) return reproduction.problems.front();
    return certified() ? std::string() : std::string("not certified");
  }
};

struct ReconstructResult {
  std::vector<ObjectReport> objects;
  std::size_t sections_used = 0;
  /// tile and certify: summed over objects (core-seconds); wall: the whole run.
  double select_seconds = 0, tile_seconds = 0, certify_seconds = 0, wall_seconds = 0;
  std::size_t threads = 1;
  std::optional<CurationResult> curation;  ///< when ReconstructOptions::curation was set
  double curate_seconds = 0;
  std::optional<SeparationReport> separation;  ///< when ReconstructOptions::separation_delta > 0
};

/// How much further than the forest's gap δ the contours are curated apart, as a fraction of δ.
/// Contours exactly δ apart leave the z separation no room: a surface leaving one of them toward
/// the other keeps the gap only as a vertical wall, which the separation approaches by splitting
/// edges down to δ/32 along every such stretch (every shared boundary of a label volume). With
/// the margin a collar of finite slope keeps δ: on the pinky40 labels (8 sections) the separation
/// takes 27 s instead of 109 s at 0.5 (and 0.3 GB instead of 5.8), excel's 24 s instead of 96 s.
constexpr double kForestCurationMargin = 0.5;

/// The options of a forest with gap `delta`: every section curated (contours of different
/// objects at least (1 + margin)·delta apart), the objects tiled, then moved apart along z so
/// that every pair is at least delta apart.
ReconstructOptions forest_options(double delta, double margin = kForestCurationMargin);

/// Restricts the series to the selected sections (their contours only) and objects.
Series select(const Series& series, const ReconstructOptions& options);

/// Whether an object name passes ReconstructOptions::objects_regex (all do when it is empty).
/// Throws InvalidInput for a regular expression that does not parse.
std::function<bool(const std::string&)> object_filter(const ReconstructOptions& options);

/// select, then (with options.curation) curate: the sections the objects are tiled from. Fills
/// the result's sections_used, select and curation figures. Throws Cancelled.
Series select_and_curate(const Series& series, const ReconstructOptions& options, ReconstructResult& result,
                         Progress& progress);
/// Certifies r's mesh (certify_mesh), checks that it reproduces `outlines` (clean_outlines of
/// `series`, the contours it was tiled from) and measures its quality, with the time taken.
void certify_object(ObjectReport& r, const Series& series, const SectionOutlines& outlines, Progress& progress);
/// The same for r's surface held as pieces (an object reconstructed in blocks), which is not
/// loaded whole: r.tiled.mesh is left as it is.
void certify_object(ObjectReport& r, const Series& series, const SectionOutlines& outlines, const WeldedPieces& pieces,
                    Progress& progress);
/// The names of the objects with contours, in order of first appearance (section by section).
std::vector<std::string> object_names(const Series& series);

ReconstructResult reconstruct(const Series& series, const ReconstructOptions& options, Progress& progress);

/// report.json: per object name, triangles, vertices, area, volume, genus, components, closed,
/// manifold, oriented, self_intersection_free, ok, warnings; and the time per stage.
/// With `forest`, also the forest certificate's verdict and counts (details in certificate.json)
/// and its time. `peak_memory_bytes` is the process's peak when the report is made.
std::string report_json(const Series& series, const ReconstructResult& result,
                        const ForestCertificate* forest = nullptr, double forest_seconds = 0);
/// The forest certificate of the objects a reconstruction tiled (failed ones are left out), with
/// their names in the certificate's order (ForestPair::a and ::b index them).
struct ReconstructedForest {
  ForestCertificate certificate;
  std::vector<std::string> names;
};
ReconstructedForest certify_reconstructed_forest(const ReconstructResult& result, double delta, Progress& progress);

/// certificate.json of a forest: delta, the verdict, counts, and every failing pair by name with
/// its intersecting triangle pairs and measured gap (null gap: at least delta).
std::string forest_json(const ForestCertificate& c, const std::vector<std::string>& names);
/// One line: the verdict and the counts.
std::string forest_summary(const ForestCertificate& c);

/// The separation's figures as a JSON object (the "separation" of report.json).
std::string separation_json(const SeparationReport& sp);
/// The triangle-quality figures as a JSON object (the "quality" of report.json and verify --json).
std::string quality_json(const MeshQuality& q);
/// A CSV field: quoted (with quotes doubled) when it holds a comma or a quote.
std::string csv_field(const std::string& text);
/// The text without leading and trailing blanks (spaces and tabs).
std::string trim_blanks(const std::string& text);

/// report.csv: one row per object with the same figures.
std::string report_csv(const ReconstructResult& result);

}  // namespace um::ops
