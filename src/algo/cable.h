#pragma once
// 3D to 1D: a cable model (compartments for NEURON) from a closed surface mesh, after
// dissertation chapter 4.
//
//  1. Contraction and surgery: CGAL's mean curvature flow skeletonization (Tagliasacchi et al.
//     2012, after Au et al. 2008), driven one contraction step at a time so that it reports
//     progress and can be cancelled. It maps every mesh vertex to one skeleton vertex.
//  2. Regions: a mesh triangle belongs to the skeleton vertex most of its corners map to; each
//     connected set of triangles of one skeleton vertex is a region.
//  3. Refinement (§4.3.3): an interface (the mesh edges between two regions) is legal when it is
//     one simple ring; the two regions of an illegal interface are merged, smaller into larger,
//     until every interface is legal. Regions shorter than `min_aspect` times their diameter are
//     then merged into the neighbour along their chain of closest diameter, never across a
//     branch point (the merge is refused when it would make an interface illegal).
//  4. Cylinders (§4.3.4): a region's area is the sum of its triangle areas; its volume is that
//     of the region closed by fanning every interface ring to the ring's centroid, the same fan
//     for both sides, so the closed regions tessellate the object and the volumes sum to the
//     mesh's to rounding. The equivalent cylinder has the same lateral area and volume:
//     length L = A^2 / (4 pi V), diameter d = 4 V / A (exact for a cylinder).
//  5. The tree: interfaces weighted by ring perimeter, a maximum spanning forest; the interfaces
//     left out close cycles (handles, genus > 0) and are reported as cut, never dropped silently.
//     The root of each connected piece is its region of largest diameter. A section's 0 end is
//     the ring towards its parent; its 1 end the child ring of perimeter closest to the 0 ring;
//     other children attach at t = (1 - u_l . u_0) / 2 (Fig. 4.7).
//
// Input check: the mesh's self-intersections and degenerate triangles are counted (exactly,
// beside the contraction) and reported in the warnings; the model is built either way.
//
// Not done yet: interfaces follow mesh edges, so a ring cut along its least-squares plane
// zigzags within a triangle of that plane (perimeters are edge-loop lengths); ring centroids
// that fall outside the object are not moved inside (§4.3.4 does); the sums are unaffected.
//
// Units: the mesh's (lengths in units, areas units^2, volumes units^3).
#include <cstddef>

#include "core/progress.h"
#include "model/cable_model.h"
#include "model/surface_mesh.h"

namespace um {

struct CableOptions {
  /// CGAL skeletonization parameters (defaults are CGAL's). `min_edge_length` 0 means CGAL's
  /// default, 0.002 times the bounding-box diagonal.
  double quality_speed_tradeoff = 0.1;
  double medially_centered_speed_tradeoff = 0.2;
  bool medially_centered = true;
  double min_edge_length = 0;
  double area_variation_factor = 1e-4;
  std::size_t max_iterations = 500;
  /// A region (not a branch point) whose equivalent length is below min_aspect times its
  /// diameter is merged along its chain. 0 keeps every skeleton vertex's region.
  double min_aspect = 1.0;
  /// Straighten every interface along its least-squares plane (§4.3.3).
  bool fit_planes = true;
  /// Look for self-intersections and degenerate triangles (the exact test of certify_mesh, run
  /// beside the contraction on a second thread). The model is built either way; where they
  /// are found the warnings say so, since the regions' volumes near them are not meaningful.
  bool check_self_intersections = true;
};

/// Reduces a closed, manifold, outward mesh (any number of components) to a cable model.
/// Throws TopologyError (with what to do) when the mesh is not closed and manifold, and
/// Cancelled when cancelled. Deterministic: the same mesh and options give the same model.
CableModel build_cable_model(const SurfaceMesh& mesh, const CableOptions& options, Progress& progress);

/// The baseline a C++ user reaches for: CGAL's one-call extract_mean_curvature_flow_skeleton
/// with its default parameters (a skeleton and its vertex correspondence, no segmentation, no
/// radii). For benchmarks; returns the skeleton's vertex count.
std::size_t cgal_default_skeleton(const SurfaceMesh& mesh);

}  // namespace um
