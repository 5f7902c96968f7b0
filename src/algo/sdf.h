#pragma once
// Signed distance volumes of closed surfaces (dissertation §6.2.4), and distances between meshes.
//
// Distance: the Euclidean distance from each sample to the nearest triangle of any mesh, exact
// up to the rounding of one closest-point construction (CGAL's AABB tree; no band, no
// propagation, no approximation far from the surface).
// Sign: negative inside any object, by ray parity along +x per grid row. Whether a row's line
// crosses a triangle is decided with exact 2-D orientations of the triangle's (y, z) projection,
// ties broken by a symbolic perturbation of the row's line, so that a line through an edge or a
// vertex of a closed surface is counted exactly once; whether a sample lies before or after a
// crossing is an exact 3-D orientation where the rounded crossing is too close to tell. Parity
// is counted per object, so overlapping objects give the inside of their union.
//
// Precondition for a correct sign: each object is closed (every edge in two triangles). Open
// objects are still computed, named in the warnings: their "inside" is where rays along +x
// cross them an odd number of times.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/progress.h"
#include "io/mesh_io.h"
#include "model/volume.h"

namespace um {

struct SdfOptions {
  double spacing = 0;         ///< sample distance (mesh units, > 0); the same along x, y and z
  std::optional<Box3> box;    ///< the box to sample (default: the meshes' bounds grown by `padding`)
  double padding = -1;        ///< margin around the meshes' bounds (default, < 0: 3 spacings)
  bool labels = true;         ///< also store the index of the nearest object (when there are 2 or more)
  std::size_t threads = 0;    ///< 0: one per core; the volume is the same for any count
  std::size_t max_samples = std::size_t{1} << 30;  ///< refuse larger grids (8 bytes per sample with labels)
};

struct SdfResult {
  ScalarVolume volume;                ///< field "distance", negative inside
  std::vector<std::string> warnings;  ///< open objects, empty objects
  std::size_t triangles = 0;
  double seconds_index = 0, seconds_sign = 0, seconds_distance = 0;
};

/// The signed distance volume of the meshes. Throws InvalidInput when there is no triangle,
/// the spacing is not positive, the box is empty or the grid exceeds max_samples; Cancelled.
SdfResult signed_distance_volume(const std::vector<NamedMesh>& meshes, const SdfOptions& options,
                                 Progress& progress);

/// The largest distance from a vertex of one mesh to the surface of the other, both ways: the
/// vertex-sampled symmetric Hausdorff distance (exact closest points; 0 for two empty meshes).
double hausdorff_distance(const SurfaceMesh& a, const SurfaceMesh& b);

}  // namespace um
