#pragma once
// Contact regions between objects of a forest: the triangles of each object that come within a
// chosen distance of another object. In a neuropil these are the membranes that face each
// other across a narrow gap (synapses, glial wrappings), the surfaces a diffusion model in
// MCell names to place receptors or count hits (issue 4, MDL export).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct ContactRegion {
  std::size_t a = 0, b = 0;                ///< object positions in the input, a < b
  std::vector<std::uint32_t> triangles_a;  ///< triangles of a within the distance of b, ascending
  std::vector<std::uint32_t> triangles_b;  ///< triangles of b within the distance of a, ascending
};

/// For every pair of objects that come within `distance` (series units, > 0) of each other, the
/// triangles of each that lie within `distance` of some triangle of the other (the distance
/// between two triangles is the smallest distance between their points, in double precision;
/// triangles that meet count). The gap itself is the forest certificate's to measure. Pairs are
/// in ascending (a, b) order and the result does not depend on the number of threads (0: one
/// per core). Throws Cancelled when cancelled.
std::vector<ContactRegion> find_contact_regions(const std::vector<const SurfaceMesh*>& meshes, double distance,
                                                Progress& progress, std::size_t threads = 0);

}  // namespace um
