#pragma once
// Certification of a triangle surface: the checks every mesh Ultramesh writes must pass.
//
// Topology comes from our own edge map (edge -> incident triangles with direction) and vertex
// umbrellas; geometry uses CGAL's exact predicates (Epick) inside verify.cpp only.
//  * closed: no boundary edge (an edge with one triangle).
//  * manifold: no edge with more than two triangles and no vertex whose triangles form more
//    than one fan (bow-tie).
//  * oriented_outward: closed, manifold, every edge used once in each direction (consistent
//    orientation) and every connected component has the signed volume its nesting calls for:
//    > 0 for a component not inside any other, < 0 for one inside an odd number of other
//    closed components (a cavity wall faces into the cavity, i.e. away from the material),
//    > 0 again at even depth. Component A is nested in B when A's bounding box lies in B's
//    and up to 8 sampled vertices of A all have |generalised winding number| > 1/2 with
//    respect to B. Components that cross (some samples in, some out, e.g. octopus's eyes
//    sunk into its body) count as not nested; the crossing shows up as self-intersections.
//  * self_intersection_free: no pair of non-degenerate triangles meets other than in their
//    shared vertices/edge (exact predicates; coplanar overlaps count). Degenerate triangles
//    are counted separately and left out of this test.
//  * degenerate_triangles: three collinear corners (exact test), including repeated positions.
//  * genus: components - chi/2 summed over the mesh, valid when closed and manifold.
//  * area, volume: sum of triangle areas and signed volume (SurfaceMesh). Angles over the
//    non-degenerate triangles.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/progress.h"
#include "model/mesh_pieces.h"
#include "model/surface_mesh.h"

namespace um {

struct MeshCertificate {
  bool closed = false, manifold = false, oriented_outward = false, self_intersection_free = false;
  std::size_t triangles = 0, vertices = 0;
  std::size_t boundary_edges = 0, non_manifold_edges = 0, non_manifold_vertices = 0,
              inconsistent_edges = 0, degenerate_triangles = 0, self_intersecting_pairs = 0,
              components = 0, isolated_vertices = 0;
  int genus = 0;  ///< per Euler; valid when closed && manifold
  double area = 0, volume = 0;
  double min_angle_deg = 0, max_angle_deg = 0;
  /// The first kMaxListedPairs intersecting triangle pairs (all are counted).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> intersecting_pairs;
  std::vector<std::string> problems;  ///< concrete, human-readable; empty when ok()
  static constexpr std::size_t kMaxListedPairs = 100;

  /// Closed, manifold, outward, free of self-intersections and degenerate triangles, and not
  /// empty.
  bool ok() const {
    return triangles > 0 && closed && manifold && oriented_outward && self_intersection_free &&
           degenerate_triangles == 0;
  }
};

/// Certifies one mesh. Calls progress.throw_if_cancelled() between stages and in its loops.
/// Where a problem names its first element (edge, vertex, triangle, listed pairs) it is the
/// one with the smallest number.
MeshCertificate certify_mesh(const SurfaceMesh& mesh, Progress& progress);

/// Certifies the welded surface of `pieces` (weld_pieces) without holding it: the same
/// certificate as certify_mesh(weld_pieces(pieces)) but for the components' signed volumes,
/// summed piece by piece (rounding), which only decide signs. Memory: about two pieces, plus
/// what crosses the planes between pieces (their shared edges and vertices) and a few numbers
/// per component. Each piece is read once for the edges, vertices and triangles, again for
/// each pair of pieces whose boxes meet (intersections between pieces) and, when components
/// may be nested, up to nine times more for the winding numbers.
MeshCertificate certify_mesh(const WeldedPieces& pieces, Progress& progress);

}  // namespace um
