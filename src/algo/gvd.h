#pragma once
// Generalized Voronoi diagram (GVD) of a set of objects on an adaptive octree (quadtree in
// 2-D), dissertation chapter 5 (§5.4-5.7): the bisector between every pair of objects, which
// gives each object its own generalized Voronoi cell.
//
// 1. Octree (§5.4). Integer cell coordinates at the resolution of the maximum depth M (a cell
//    of level l has width 2^(M-l) units). A cell is subdivided while the box of the cell
//    dilated by its own width meets more than one object. So every leaf meets at most one
//    object, and every leaf touching it (across a face, an edge or a corner) meets that object
//    or none: the buffer of §5.4's test (1b), here also across corners. Depth grows only
//    where objects come close; a single object's own narrow features do not subdivide.
//    Storage: leaves sorted by Morton code (point location by binary search, O(log N)) and
//    vertices as sorted integer keys (no hierarchy, no stored positions); per vertex a label
//    and an index into a shared array of closest points.
// 2. Distance transform (Algorithm 3). Every vertex of a leaf that meets an object gets its
//    exact closest point on the object's primitives in its incident leaves; a Dijkstra-like
//    wavefront then pushes closest points from each vertex to the corners of its incident
//    leaves. The error bound of §5.5 (error <= distance / 2) is checked in the tests.
// 3. Separation and ambiguities (§5.6). A leaf that meets object i but has a boundary vertex
//    (a corner, or a vertex of a finer neighbour lying on its boundary) labelled otherwise,
//    and the leaves around a face with four or more bisector points, are subdivided and the
//    octree rebuilt, up to the maximum depth and max_refinement_rounds. What is left is
//    counted in the statistics, never hidden.
// 4. The GVD surface (§5.7). A bisector point on every minimal octree edge whose end labels
//    differ (the point equidistant from the two ends' closest points, eq. 5.1); on every
//    minimal face, edges from its bisector points to their centroid; in every cell, triangles
//    from those edges to the cell's centroid (in 2-D: segments from the bisector points to the
//    cell's centroid). Faces and edges are split wherever a finer neighbour has a vertex on
//    them, on both sides alike, so the surface has no cracks between cells of different size.
//    The result partitions space into label regions; where every leaf that meets object i has
//    all its boundary vertices labelled i (checked, see 3.), object i lies inside its own
//    region and every path from it to another object crosses the GVD.
//
// Units: those of the input (the series' or mesh file's). Objects are polygon rings (2-D) or
// triangle meshes (3-D); they need not be closed: the GVD is the bisector of their point sets.
// Deterministic: the same input and options give the same output.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct GvdOptions {
  /// Deepest octree level; cells at the finest level are 2^-max_depth of the root's width.
  /// At most 30. Objects closer than a finest cell are reported as unresolved.
  int max_depth = 14;
  /// Room around the objects, as a fraction of the largest extent of their bounding box, so
  /// that the outermost cells are closed by the root box.
  double margin = 0.1;
  /// Rounds of subdivision for separation and ambiguities (step 3); 0 leaves the octree of
  /// step 1 as it is.
  int max_refinement_rounds = 8;
  /// Leaves the octree may have (about 250 bytes each, and as much again while it is built).
  /// Objects that touch or overlap make the octree go to the maximum depth all along the
  /// contact; past this many leaves the build stops with an error that says so (and
  /// refinement rounds stop at half of it), instead of exhausting memory.
  std::size_t max_leaves = 8'000'000;
};

/// A 2-D object: closed polygon rings (orientation does not matter).
struct GvdPolygonObject {
  std::string name;
  std::vector<std::vector<Vec2>> rings;
};

/// A 3-D object: its triangles.
struct GvdMeshObject {
  std::string name;
  SurfaceMesh mesh;
};

/// A facet of the GVD between two generalized Voronoi cells: a triangle (3-D) or a segment
/// (2-D, v[2] unused). Oriented with its normal (3-D: counter-clockwise; 2-D: the left of
/// v0->v1) towards the cell of `inner`; `outer` is the cell on the other side.
struct GvdFacet {
  std::array<std::uint32_t, 3> v{};
  std::int32_t inner = -1, outer = -1;
};

struct GvdStatistics {
  int dimension = 3;
  int depth_reached = 0;               ///< deepest leaf level
  std::size_t leaves = 0, vertices = 0, closest_points = 0;
  std::size_t nonempty_leaves = 0;     ///< leaves that meet an object
  std::size_t memory_bytes = 0;        ///< octree + distance field as stored (not the GVD)
  std::size_t uniform_cells = 0;       ///< cells of a uniform grid at the finest leaf's size (saturates)
  std::size_t refinement_rounds = 0;   ///< rebuilds for separation or ambiguity
  std::size_t unresolved_leaves = 0;   ///< finest leaves still meeting or touching two objects
  std::size_t unseparated_leaves = 0;  ///< leaves meeting an object with a boundary vertex of another label
  std::size_t ambiguous_faces = 0;     ///< minimal faces (2-D: cells) with 4+ bisector points left
  bool refinement_stopped_at_budget = false;  ///< rounds stopped at half of GvdOptions::max_leaves
  double seconds_octree = 0, seconds_distance = 0, seconds_refinement = 0, seconds_surface = 0;
  /// True when every object is guaranteed its own region: nothing unresolved or unseparated.
  bool separated() const { return unresolved_leaves == 0 && unseparated_leaves == 0; }
};

/// Distance and nearest object at any point inside the root box (§5.5's query: the closest of
/// the closest points of the containing leaf's boundary vertices, and, in a leaf that meets an
/// object, of the object's primitives there; not continuous across leaves, but critical points
/// may lie inside leaves). `closest` is a point of `object`, so `distance` is never below the
/// true distance d; from §5.5's vertex bound it is at most 1.5 d + 2.5 times the leaf's diagonal.
struct GvdQuery {
  bool inside = false;   ///< false outside the root box: the other fields are unset
  std::int32_t object = -1;
  double distance = 0;
  Vec3 closest{};
  double leaf_width = 0;  ///< of the leaf holding the point: the resolution there
};

class GvdDiagram {
 public:
  GvdDiagram();
  ~GvdDiagram();
  GvdDiagram(GvdDiagram&&) noexcept;
  GvdDiagram& operator=(GvdDiagram&&) noexcept;

  /// Computes the GVD of 2-D polygon objects (z = 0 in the output points). Throws
  /// InvalidInput naming the object when it has no usable segment or there are fewer than two
  /// objects; Cancelled when cancelled.
  static GvdDiagram of_polygons(const std::vector<GvdPolygonObject>& objects, const GvdOptions& options,
                                Progress& progress);
  /// Computes the GVD of 3-D triangle objects. Same errors.
  static GvdDiagram of_meshes(const std::vector<GvdMeshObject>& objects, const GvdOptions& options,
                              Progress& progress);

  int dimension() const;
  const std::vector<std::string>& object_names() const;
  /// The GVD's points (edge bisector points and centroids), shared by the facets.
  const std::vector<Vec3>& points() const;
  /// Every facet once, with the two cells it separates.
  const std::vector<GvdFacet>& facets() const;
  const GvdStatistics& statistics() const;

  /// 3-D: the boundary of one object's cell, the facets that bound it oriented into the cell,
  /// as a triangle mesh sharing the GVD's points (open where the cell reaches the root box).
  /// 2-D: an empty mesh (see cell_boundary_segments).
  SurfaceMesh cell_boundary(std::int32_t object) const;
  /// 2-D: the segments bounding one object's cell, each with the cell on its left.
  std::vector<std::array<Vec3, 2>> cell_boundary_segments(std::int32_t object) const;
  /// The octree's leaves as boxes (for display): lo, hi and the object each meets (-1 none).
  struct LeafBox {
    Vec3 lo, hi;
    std::int32_t object = -1;
  };
  std::vector<LeafBox> leaves() const;
  GvdQuery query(Vec3 p) const;
  /// The distance field as computed: per octree vertex its position, its distance to its
  /// closest point and that point's object (the wavefront's result, within §5.5's bound).
  struct Sample {
    Vec3 position;
    double distance = 0;
    std::int32_t object = -1;
  };
  std::vector<Sample> samples() const;

  /// Adjacent cells: pairs (a < b) of objects whose cells share GVD facets, with the summed
  /// facet area (3-D; length in 2-D). Sorted.
  struct Adjacency {
    std::int32_t a = -1, b = -1;
    double measure = 0;
  };
  std::vector<Adjacency> adjacency() const;

  /// The unique edges of the facets (the GVD's boundary complex as a graph), sorted.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges() const;

  /// Rings of the dual graph (§5.8.2) around `object`: 0 for it, 1 for the objects whose cells
  /// share facets with its cell, ...; -1 for objects not connected to it.
  std::vector<int> rings_from(std::int32_t object) const;

  /// Exploded view (§5.8.3) around `anchor`: a displacement per object. A neighbour D of the
  /// anchor C moves along D1(D) = (sum of n_t A_t over the facets between C and D, normals
  /// towards D) / (their area); an object in ring i along the area-weighted mean Di of the
  /// D(i-1) of its ring i-1 neighbours. The displacement is lambda * i * Di, so each ring moves
  /// further than the one inside it and the rings come apart (the dissertation leaves the
  /// magnitude open). The anchor and unconnected objects do not move.
  std::vector<Vec3> explode(std::int32_t anchor, double lambda) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// A shortest path along the edges of a GVD's boundary complex (§5.8.1).
struct GvdPath {
  bool found = false;
  std::vector<Vec3> points;  ///< from, the complex's vertices along the way, to
  double length = 0;         ///< of the whole polyline
  double snap_from = 0, snap_to = 0;  ///< the legs from `from` and to `to` onto the complex
};

/// Dijkstra over the complex (points and edges) from its vertex nearest `from` to its vertex
/// nearest `to` (nearest among `from_candidates` / `to_candidates` when given, e.g. the
/// vertices of the cell holding the point). The legs onto the complex are straight and may
/// cross an object; the rest lies on the GVD, as far as it can be from the objects.
GvdPath shortest_gvd_path(const std::vector<Vec3>& points, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges,
                          Vec3 from, Vec3 to, const std::vector<std::uint32_t>& from_candidates = {},
                          const std::vector<std::uint32_t>& to_candidates = {});

}  // namespace um
