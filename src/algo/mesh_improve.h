#pragma once
// Decimation and quality improvement of certified surfaces, one object or a forest, that keep
// every surface free of self-intersections and (for a forest) every pair of objects at least
// delta apart (issue 7; dissertation §2.4.8, §6.2.2 and the future work of §2.6).
//
// Per object, in input order (each object sees the others as they are by then):
//  1. decimation: Garland-Heckbert edge collapse (CGAL Surface_mesh_simplification, plane
//     quadrics) down to a fraction of the triangles and/or until the next collapse would move
//     the surface more than an error bound;
//  2. `iterations` sweeps of
//     a. edge flips where the two triangles are nearly coplanar (dihedral angle below a bound)
//        and the flip raises their smaller minimum angle;
//     b. tangential relaxation: each vertex moved toward the area-weighted centroid of its
//        ring, in its tangent plane, then onto the input surface (closest point), less the
//        part of the move that would change the enclosed volume (so relaxation keeps the
//        volume exactly), when that raises the smallest angle of its triangles.
// Every collapse, flip and move is tested before it is made (the guard): its new triangles
// must not meet any other triangle of the object (exact predicates, as the certificate tests)
// nor come within delta of another object (triangle distances), and no triangle may turn over.
// A change that fails is refused and counted, so a certified input stays certified.
//
// The contours are no longer reproduced exactly afterwards: the ops layer measures by how
// much. Units: the meshes'. Deterministic (vertices, edges and objects in index order).
#include <cstddef>
#include <string>
#include <vector>

#include "algo/mesh_quality.h"
#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct ImproveOptions {
  /// Smallest gap kept between objects (mesh units). Negative: objects are improved
  /// independently (each stays free of self-intersections; distances between objects are not
  /// watched).
  double delta = -1;
  /// Decimation target: the fraction of the triangles kept (1: no decimation).
  double keep_fraction = 1;
  /// Decimation also stops before a collapse whose quadric error (a distance, mesh units)
  /// exceeds this. Negative: no bound.
  double max_error = -1;
  /// Sweeps of flips and relaxation (0: decimation only).
  int iterations = 3;
  /// Flips only between triangles whose normals differ by less than this (degrees), so that
  /// the shape is kept.
  double max_flip_dihedral_deg = 10;
};

struct ImprovedObject {
  bool improved = false;       ///< false: left as it was (see `skipped`)
  std::string skipped;         ///< why it was left as it was
  std::size_t triangles_before = 0, triangles_after = 0;
  MeshQuality quality_before, quality_after;
  std::size_t collapses = 0, collapses_refused = 0;  ///< refused by the guard
  std::size_t flips = 0, flips_refused = 0;
  std::size_t moves = 0, moves_refused = 0;
  /// Symmetric Hausdorff distance between the input and the result (vertices of each to the
  /// other surface: a lower bound of the true one, exact at the vertices).
  double hausdorff = 0;
  double area_before = 0, area_after = 0, volume_before = 0, volume_after = 0;
  double seconds = 0;
};

/// Improves the meshes (each must be closed and manifold; an object that is not is left as
/// it was, with the reason). Returns the results in input order. Throws Cancelled.
std::vector<SurfaceMesh> improve_meshes(const std::vector<const SurfaceMesh*>& meshes, const ImproveOptions& options,
                                        std::vector<ImprovedObject>& stats, Progress& progress);

/// The baseline a user would otherwise run: CGAL's Garland-Heckbert edge collapse alone, to
/// `keep_fraction` of the triangles, with no guard (for benchmarks and tests).
/// Precondition: closed and manifold.
SurfaceMesh decimate_with_cgal_alone(const SurfaceMesh& mesh, double keep_fraction);

}  // namespace um
