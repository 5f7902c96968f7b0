#pragma once
// Whether a surface mesh reproduces an object's contours (criterion 3 of dissertation §2.3):
// the mesh is sliced at the plane of every section of the series and the slice is compared
// with the object's outlines on that section, as clean_outlines() gives them (so repaired
// self-intersections and merged crossing traces are compared as repaired, and contours of zero
// area, which enclose nothing, are not expected). A section where the object has no contour must
// give an empty slice: caps and gaps are checked too.
//
// The slice of a triangle with a vertex or an edge in the plane is exact; an edge lying in the
// plane belongs to the slice when the surface crosses the plane there (triangles on both
// sides), not where it only touches it. The deviation of a section is the larger of two
// one-sided distances measured at vertices and edge midpoints: from the slice to the outlines
// and from the outlines to the slice (series units). It is zero when the section's contour
// vertices are mesh vertices joined by mesh edges in the plane, as the tiler makes them.
#include <cstddef>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/mesh_pieces.h"
#include "model/series.h"
#include "model/surface_mesh.h"

namespace um {

struct ReproductionOptions {
  /// Largest deviation accepted, relative to 1 + the largest |coordinate| of the outlines
  /// (1e-7: 1e-6 um for coordinates of 10 um; the tiler moves points by at most 1e-9 of it).
  double relative_tolerance = 1e-7;
};

struct ContourReproduction {
  std::size_t sections_checked = 0;  ///< sections whose slice or outlines are not empty
  double max_deviation = 0;          ///< series units; infinity when a slice or outline has no counterpart
  int worst_section = -1;            ///< section number (Section::index) of max_deviation
  double tolerance = 0;              ///< the absolute tolerance used
  std::size_t in_plane_triangles = 0;  ///< triangles lying in a section plane (not sliceable)
  std::vector<std::string> problems;   ///< one per section out of tolerance, with figures
  bool ok() const { return problems.empty() && in_plane_triangles == 0; }
};

/// Slices `mesh` at every section plane of `series` and compares with the outlines of
/// `object`. Throws Cancelled when cancelled.
ContourReproduction check_contour_reproduction(const SurfaceMesh& mesh, const Series& series,
                                               const std::string& object,
                                               const ReproductionOptions& options, Progress& progress);
/// The same against outlines already cleaned (clean_outlines of the object, as the tiler used).
struct SectionOutlines;
ContourReproduction check_contour_reproduction(const SurfaceMesh& mesh, const Series& series,
                                               const SectionOutlines& outlines,
                                               const ReproductionOptions& options, Progress& progress);

/// The same for the welded surface of `pieces`, without it in memory: each section is sliced
/// from the pieces whose z range holds its plane (each piece read about once).
ContourReproduction check_contour_reproduction(const WeldedPieces& pieces, const Series& series,
                                               const SectionOutlines& outlines,
                                               const ReproductionOptions& options, Progress& progress);

}  // namespace um
