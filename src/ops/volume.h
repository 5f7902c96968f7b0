#pragma once
// The volume operations shared by `ultramesh-cli sdf|isosurface|spectrum|contour-tree` and the
// app: a signed distance volume of meshes with its report; an isosurface of a volume with its
// area, volume, certificate and, when the source mesh is known, its Hausdorff distance to it;
// the contour tree and the contour spectrum as files.
#include <optional>
#include <string>
#include <vector>

#include "algo/contour_spectrum.h"
#include "algo/contour_tree.h"
#include "algo/isosurface.h"
#include "algo/sdf.h"
#include "algo/verify.h"
#include "core/progress.h"
#include "io/mesh_io.h"
#include "model/volume.h"

namespace um::ops {

/// JSON report of a signed distance run: grid, options, triangles, warnings, times.
std::string sdf_report_json(const SdfResult& sdf, const SdfOptions& options, const std::string& output,
                            double wall_seconds);

struct IsosurfaceRun {
  Isosurface surface;
  MeshCertificate certificate;         ///< of the surface (closed, manifold, outward, no self-intersections)
  std::optional<double> hausdorff;     ///< to the compared mesh, when one was given
  double wall_seconds = 0;
};

/// The isosurface, certified, and compared with `compare` (vertex-sampled symmetric Hausdorff
/// distance) when given.
IsosurfaceRun isosurface_of(const ScalarVolume& volume, const IsosurfaceOptions& options,
                            const SurfaceMesh* compare, Progress& progress);

/// JSON report of an isosurface: value, area, enclosed volume, components, capped triangles,
/// certificate, Hausdorff distance, times.
std::string isosurface_report_json(const IsosurfaceRun& run, const ScalarVolume& volume,
                                   const IsosurfaceOptions& options, const std::string& command);

/// The contour tree as JSON: counts per kind, nodes (sample, grid index, position, value, kind)
/// in increasing order, arcs (upper and lower node, regular samples on them), time.
std::string contour_tree_json(const ContourTree& tree, const ScalarVolume& volume, const std::string& command);

/// The spectrum as CSV: value, area, volume_below, gradient_integral (a header line first).
std::string contour_spectrum_csv(const ContourSpectrum& spectrum);

/// All meshes of `meshes` as one (for comparing a forest's isosurface with its objects).
SurfaceMesh merged_mesh(const std::vector<NamedMesh>& meshes);

}  // namespace um::ops
