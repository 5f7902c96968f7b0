#pragma once
// Per-vertex curvature and local feature size of a closed triangle surface, the densities of
// the CVT remeshing (issue 8, dissertation §3.3-3.4).
//
// Curvature: principal curvatures by CGAL's Monge jet fitting (Cazals and Pouget, the method
// §3.4 names) of degree 2 over the vertex's 2-ring (grown to 3 rings when the 2-ring holds
// fewer than 15 points). Units 1/length.
// Local feature size: the distance from each vertex to the nearest Voronoi pole of the
// vertices (Amenta and Bern: a vertex's poles are the farthest corners of its Voronoi cell on
// either side of the surface; the poles approximate the medial axis, inside and outside).
// Meaningful when the vertices sample the surface densely; units of length.
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct VertexCurvature {
  double k1 = 0, k2 = 0;  ///< principal curvatures, |k1| >= |k2| (signs follow CGAL's Monge frame)
  /// max(|k1|, |k2|): the κ of §3.4.
  double kappa() const { return std::max(std::abs(k1), std::abs(k2)); }
};

/// Precondition: every vertex is used by a triangle. Vertices whose neighbourhood cannot be
/// fitted (fewer than 6 distinct neighbours within 3 rings) get 0.
std::vector<VertexCurvature> vertex_curvatures(const SurfaceMesh& mesh, Progress& progress);

/// Local feature size per vertex (see above). Vertices on the convex hull have an unbounded
/// Voronoi cell: their outer pole is left out. Throws InvalidInput with fewer than 5 vertices.
std::vector<double> local_feature_size(const SurfaceMesh& mesh, Progress& progress);

}  // namespace um
