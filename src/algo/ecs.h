#pragma once
// The extracellular space (ECS) of a forest inside a box (issue 7; dissertation §6.2.2): the
// box minus the objects, as one closed, manifold polyhedron, with the objects clipped at the
// box beside it, so that together they tile the box.
//
// The box and the objects are corefined once (CGAL Polygon Mesh Processing, exact
// constructions), so the ECS and each clipped object share the very same triangles where they
// meet: the result is a conforming complex a tetrahedral mesher accepts. Each ECS triangle has
// a region: one of the six box faces, or the wall of one object; each clipped object triangle
// is on the object's own surface or on the cut with the box.
//
// Preconditions: every object closed, manifold, outward and free of self-intersections; the
// objects pairwise disjoint (a certified forest). Objects entirely outside the box are left
// out and named. Units: the meshes'.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct EcsBox {
  Vec3 lo, hi;  ///< lo < hi in every coordinate
};

/// Region ids of ECS triangles: 0..5 the box faces x-, x+, y-, y+, z-, z+; 6 + k the wall of
/// object k (its position in the input).
constexpr int kEcsFirstWall = 6;

struct EcsResult {
  SurfaceMesh ecs;                        ///< outward from the space (walls face into the objects)
  std::vector<std::int32_t> ecs_region;   ///< per ECS triangle, see kEcsFirstWall
  std::vector<int> object_of;             ///< input position of each clipped object
  std::vector<SurfaceMesh> clipped;       ///< the objects inside the box, in input order
  /// Per clipped-object triangle: 0 its own surface, 1 + f on box face f (the cut).
  std::vector<std::vector<std::int32_t>> clipped_region;
  std::vector<int> outside;               ///< objects entirely outside the box (left out)
  double box_volume = 0, ecs_volume = 0, objects_volume = 0;
  /// |box - (ecs + objects)| / box: 0 up to rounding when the pieces tile the box.
  double volume_mismatch() const;
};

/// Names of the six box faces ("box_xmin", ...), by region id.
const std::array<const char*, 6>& ecs_box_face_names();

/// Throws InvalidInput when the box is empty or an object lies on a box face (coplanar
/// pieces: the classification is ambiguous; move the box slightly), Cancelled.
EcsResult extracellular_space(const std::vector<const SurfaceMesh*>& objects, const EcsBox& box, Progress& progress);

/// A point strictly inside the closed mesh (exact side test), near its largest triangle.
/// Throws std::runtime_error when none is found.
Vec3 point_inside(const SurfaceMesh& mesh);

/// One point strictly inside each piece of the closed mesh that encloses material (connected
/// components of positive volume; cavity walls enclose none), in component order.
std::vector<Vec3> points_inside_each_piece(const SurfaceMesh& mesh);

/// Whether p lies strictly inside the closed mesh (exact side test; on the surface is not inside).
bool contains_point(const SurfaceMesh& mesh, const Vec3& p);

}  // namespace um
