#pragma once
// Curvature-dominant segmentation (dissertation §3.4): the surface divided into regions such
// that, for any point p of a triangle A in a region, the ball B(p, r_A) meets the region in one
// connected piece (Condition 1 of §3.3.1), so that a CVT of each region with the curvature
// density cannot join two sheets that pass close to each other.
//
// r_A = min over A's corners of 2 α lfs (α = 1.1), capped at `radius_cap` when given (the
// remesher passes twice the expected seed spacing: compatibility beyond a Voronoi cell's reach
// does not change the topological ball property, and the cap keeps the work per triangle
// bounded where lfs is large). Triangles B within r_A of A are found with an AABB tree; each
// is rasterised as a set of sample points of A (a barycentric grid of 55 points, a 64-bit mask),
// P_{A,B} = points within r_A of B and P_{A,CB} = points within r_A of the edge B shares with C.
// Per sample point p (one bit of the masks), the triangles whose part in the ball B(p, r_A) is
// joined to A inside the ball are found by propagation to a fixed point: B reaches p through an
// edge-neighbour C that reaches p when p ∈ P_{A,CB}. B is compatible with A when it reaches
// every point of P_{A,B} (Fig. 3.7's test, P_{A,B} ⊆ ∪ P_{A,CB}, made exact: a single
// breadth-first pass cannot settle a triangle that waits for a neighbour waiting for it, which
// slivers make common). Every other triangle within r_A is incompatible with A. Regions are
// first grown breadth-first, each from the first triangle not yet taken, a triangle joining
// when no triangle of the region is incompatible with it (growth by rings keeps regions
// compact; single triangles merged in index order make stripes along the mesh's order, and a
// stripe narrower than a Voronoi cell folds its stitches). Region merging (Algorithm 2) then
// joins neighbouring regions while no triangle of one is incompatible with a triangle of the
// other, until nothing merges. Last, a
// triangle with two or three edges on another region it is compatible with joins it (up to
// 10 passes): smoother boundaries, fewer cells that meet a boundary twice.
#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct SegmentationOptions {
  double alpha = 1.1;
  double radius_cap = -1;   ///< largest r_A (mesh units); <= 0: none
  std::size_t threads = 0;
};

struct Segmentation {
  std::vector<std::uint32_t> triangle_region;  ///< 0 .. regions-1, numbered by first triangle
  std::size_t regions = 0;
  std::size_t incompatible_pairs = 0;          ///< unordered triangle pairs
  std::size_t merge_passes = 0;
  std::size_t smoothed_triangles = 0;          ///< moved to the region round two of their edges
};

/// Precondition: closed, manifold, consistently oriented; `lfs` per vertex (> 0).
Segmentation curvature_dominant_segmentation(const SurfaceMesh& mesh, const std::vector<double>& lfs,
                                             const SegmentationOptions& options, Progress& progress);

}  // namespace um
