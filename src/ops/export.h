#pragma once
// Writing a set of surfaces in a chosen format, shared by `ultramesh-cli reconstruct`,
// `ultramesh-cli export` and the app's File > Export.
//
// Formats: obj, off, ply, stl (one file per object, or one OBJ with an `o` group each), and mdl
// (an MCell model folder, io/mdl_io.h) whose objects carry contact regions: for each pair of
// objects that come within `contact_distance`, the triangles of each within that distance of
// the other, as a region named `contact_<A>_<B>` on both (A and B the two objects' MDL names in
// input order), listed with their areas in contacts.csv.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "core/progress.h"
#include "io/mesh_io.h"

namespace um::ops {

struct ExportOptions {
  std::string format = "obj";      ///< obj, off, ply, stl or mdl
  bool single_file = false;        ///< obj only: every object in `<base_name>.obj`
  /// mdl: contact regions for objects closer than this (series units); 0 writes none.
  double contact_distance = 0;
  double microns_per_unit = 1.0;   ///< mdl: scale to MCell's microns
  std::string header;              ///< mdl: provenance comment at the top of each file
  std::size_t threads = 0;         ///< contact search (0: one per core; same output)
};

struct ContactSummary {
  std::string a, b;                ///< object names as written
  std::string region;              ///< the region name on both objects
  std::size_t triangles_a = 0, triangles_b = 0;
  double area_a = 0, area_b = 0;   ///< series units squared
};

struct ExportResult {
  std::vector<std::filesystem::path> files;
  std::vector<std::string> renamed;      ///< names that had to change for the format
  std::vector<ContactSummary> contacts;  ///< mdl with contact_distance > 0
  double seconds = 0;
};

/// Options for an MCell model of meshes in `units` (a RECONSTRUCT unit name; empty: microns):
/// microns per unit from the units unless `microns_per_unit` > 0; the contact distance in those
/// units (negative: the default, 0.03 µm; 0: no contact regions); a header saying "Written by
/// <provenance>", the units and what the contact regions are. Throws InvalidInput when the
/// units cannot be converted to microns.
ExportOptions mdl_export_options(const std::string& units, double contact_distance, double microns_per_unit,
                                 const std::string& provenance);

/// The formats export_meshes writes.
const std::vector<std::string>& export_formats();

/// Writes the meshes into `dir` (created if missing). `base_name` names the single OBJ file.
/// File names are the object names with characters other than letters, digits, '-', '_' and
/// '.' replaced by '_'. Throws InvalidInput for an unknown format or a bad option, IoError,
/// Cancelled.
ExportResult export_meshes(const std::vector<NamedMesh>& meshes, const std::filesystem::path& dir,
                           const std::string& base_name, const ExportOptions& options, Progress& progress);

/// The file stems of objects written one file each, in the order given: unsafe characters
/// replaced (safe_file_name), and stems that then coincide numbered _2, _3, ...
std::vector<std::string> unique_file_stems(const std::vector<std::string>& names);
/// Writes one mesh as dir/stem.format (obj, off, ply or stl) and returns the path. Throws IoError,
/// InvalidInput for another format.
std::filesystem::path write_one_mesh(const NamedMesh& mesh, const std::filesystem::path& dir, const std::string& stem,
                                     const std::string& format);

/// contacts.csv: object_a, object_b, region, and the triangles and area of each side.
std::string contacts_csv(const std::vector<ContactSummary>& contacts);

/// A file name for an object: unsafe characters replaced by '_'.
std::string safe_file_name(std::string name);

}  // namespace um::ops
