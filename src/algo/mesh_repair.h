#pragma once
// Repair of surface meshes made elsewhere (issue 7), so that they certify (algo/verify.h):
//  1. weld: boundary vertices (on an edge of one triangle) closer than the merge distance
//     become one (other tools write the two copies of a shared vertex with float noise between
//     them, or one copy per triangle); vertices inside the surface are never moved;
//  2. triangles that the weld collapsed, collinear triangles and repeated triangles are
//     removed (a triangle repeated with the opposite orientation is a zero-thickness fin: both
//     go);
//  3. orientation made consistent and non-manifold vertices and edges split
//     (CGAL's orient_polygon_soup, which duplicates a vertex where its triangles form several
//     fans);
//  4. self-intersections removed: the triangles involved are cut out with a ring around them
//     and the hole re-filled (CGAL's remove_self_intersections, experimental in CGAL 5.5);
//  5. holes filled: each boundary cycle triangulated (minimum-area, Liepa), refined and faired
//     (CGAL's triangulate_refine_and_fair_hole), so the patch follows the surface around it;
//  6. every closed component oriented outward, cavities inward (orient_to_bound_a_volume).
// Pieces that enclose no volume once closed (a lone triangle or sheet, whose filled hole lies
// on it) are removed and counted. Each step reports what it changed. Nothing is dropped silently: a hole or intersection the
// steps cannot remove stays and is named in `remaining`, and the after-certificate says why the
// mesh still fails.
//
// Units: the mesh's. Deterministic: the same input gives the same output.
#include <cstddef>
#include <string>
#include <vector>

#include "algo/verify.h"
#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct RepairOptions {
  /// Boundary vertices this close (mesh units) are welded. Negative: 1e-6 of the bounding box
  /// diagonal (float and printing noise), at most 1e-3 of the mean edge length.
  double merge_distance = -1;
  bool remove_self_intersections = true;
  bool fill_holes = true;
  /// Fair the hole patches (smooth continuation of the surface); else only triangulate and refine.
  bool fair_holes = true;
  /// Rounds of (self-intersection removal, hole filling) while either still changes something.
  int max_rounds = 4;
};

struct RepairReport {
  MeshCertificate before, after;
  double merge_distance = 0;                 ///< the distance used
  std::size_t vertices_welded = 0;           ///< vertices merged into another
  std::size_t collapsed_triangles_removed = 0;   ///< two corners welded together
  std::size_t degenerate_triangles_removed = 0;  ///< collinear corners
  std::size_t duplicate_triangles_removed = 0;   ///< repeated triangles, and fins (both copies)
  std::size_t vertices_split = 0;            ///< copies made to split non-manifold vertices and edges
  std::size_t triangles_reoriented = 0;      ///< flipped to agree with their neighbours or to face outward
  std::size_t self_intersecting_pairs_found = 0;  ///< before step 4 (CGAL's count: touching counts)
  std::size_t self_intersection_rounds = 0;
  std::size_t holes_found = 0, holes_filled = 0;
  std::size_t hole_triangles_added = 0;
  std::size_t holes_not_faired = 0;          ///< filled, but the fairing failed (flat patch kept)
  std::size_t flat_components_removed = 0;   ///< closed pieces enclosing no volume (a lone sheet, filled)
  std::vector<std::string> actions;          ///< one line per step that changed something
  std::vector<std::string> remaining;        ///< what could not be repaired
  bool ok() const { return after.ok(); }
};

/// Repairs a copy of `mesh` and certifies it before and after. Throws Cancelled.
SurfaceMesh repair_mesh(const SurfaceMesh& mesh, const RepairOptions& options, RepairReport& report,
                        Progress& progress);

}  // namespace um
