#pragma once
// A region of a surface grown from a clicked point within a geodesic radius, and its measures:
// what the app's region pick reads (issue 5). Units are the mesh's (lengths, units², units³).
//
// Distances are exact geodesics on the triangulated surface (CGAL's Surface_mesh_shortest_path,
// the Xin-Wang algorithm) from the clicked point, inserted as a vertex, over the triangles of
// its connected component that meet the ball of the radius around it (a path no longer than the
// radius cannot leave that ball). The patch is where their piecewise-linear interpolation is
// below the radius, cut along that isoline (not whole triangles). CGAL's heat method was tried
// first: on a 20k-triangle sphere and a flat grid its smoothing made the patch areas 2.6-3.2 %
// too large.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "model/surface_mesh.h"

namespace um {

struct GeodesicPatch {
  /// Per vertex of the mesh: its geodesic distance from the point where it is within the ball
  /// of the radius, infinity elsewhere and off the clicked triangle's component.
  std::vector<double> distance;
  /// Triangles wholly or partly within the radius.
  std::vector<std::uint32_t> triangles;
  /// Area of the surface within the radius (the triangles on the isoline cut along it).
  double area = 0;
  /// Volume enclosed by the patch with each boundary loop closed by a fan to the loop's centroid
  /// (signed by the mesh's orientation: positive for a cap of an outward surface). The whole
  /// component's enclosed volume when the radius takes all of it.
  double volume = 0;
  std::size_t boundary_loops = 0;
  double boundary_length = 0;
  bool whole_component = false;  ///< the radius reaches every vertex of the component
};

/// The triangle of `mesh` nearest to `point` (ties: the lowest index), and the nearest point on
/// it; for placing a patch at a point given by coordinates. Precondition: the mesh has triangles.
std::pair<std::uint32_t, Vec3> nearest_triangle(const SurfaceMesh& mesh, Vec3 point);

/// The patch of `mesh` within geodesic `radius` of `point` on triangle `triangle`.
/// Preconditions: `triangle` < mesh.num_triangles(); `radius` > 0; the component of `triangle`
/// is an edge-manifold triangle mesh (std::invalid_argument otherwise). `point` is projected onto
/// the triangle first.
GeodesicPatch geodesic_patch(const SurfaceMesh& mesh, std::uint32_t triangle, Vec3 point, double radius);

}  // namespace um
