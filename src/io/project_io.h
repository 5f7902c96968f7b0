#pragma once
// Ultramesh projects (.umproj): one HDF5 file with the traced series (every section, contour and
// image placement, with what a RECONSTRUCT round trip needs), the objects (names, colours,
// visibility, their contours, and the results: surface meshes with their figures and
// certificate state, cable models, κCVT region groups) and the application's own settings (an
// opaque JSON text). What is derived and large (GVDs, extracellular spaces, volumes) is not
// kept: it is computed again from what is.
//
// Layout (h5py reads it; see docs/user-guide.md): root attributes `format` = "ultramesh-project"
// and `version`; `/project`, the JSON of everything but bulk arrays, as UTF-8 bytes; bulk arrays
// `/contours/{point_counts,points,stored_counts,stored_points}`,
// `/meshes/{vertex_counts,triangle_counts,positions,triangles}`, `/cables/triangle_section`,
// `/groups/triangle_group`. Every dataset carries HDF5's Fletcher-32 checksum, so a damaged
// file is refused rather than read wrong.
//
// Guarantees: what write_project wrote, read_project gives back exactly (doubles bit for bit,
// object ids, order). Saving is atomic: the file is written beside the target, flushed to disk
// and renamed over it, so a crash, a full disk or a cancel leaves the previous file as it was.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/object.h"
#include "model/series.h"

namespace um {

inline constexpr const char* kProjectExtension = ".umproj";

struct ProjectData {
  Series series;
  std::vector<Object> objects;  ///< as saved: ids, order, meshes and results
  std::string settings;         ///< the application's settings, JSON text ("" when none)
};

/// Writes a project (atomically, see above). Throws IoError naming the file when it cannot be
/// written (nothing is left behind then), Cancelled when `progress` is cancelled.
void write_project(const Series& series, const std::vector<std::shared_ptr<const Object>>& objects,
                   const std::string& settings, const std::filesystem::path& path, Progress& progress);

/// Reads a project. Throws InvalidInput naming the file and what is wrong (not a project, a
/// newer version, a damaged dataset, counts or indices that disagree) and what to do.
ProjectData read_project(const std::filesystem::path& path, Progress& progress);

/// Whether the file starts like an HDF5 file with format "ultramesh-project" (cheap: for
/// choosing a reader by content).
bool is_project_file(const std::filesystem::path& path);

}  // namespace um
