#pragma once
// Aligned cells (dissertation §5.1, Fig. 5.1g and 5.2, §7.1): a decomposition of a box around
// packed objects into convex cells, each of which meets at most one connected piece of one
// object's boundary, for immersed-boundary methods that need far fewer cells than a
// constrained, conforming tetrahedralisation of the same region.
//
// Construction (Fig. 5.2):
// 1. Sites: the vertices of the GVD's bisector B_G (GvdDiagram::points) inside the box,
//    optionally thinned to a minimum spacing.
// 2. V_O: their ordinary Voronoi diagram clipped to the box (voro++, cell by cell; each face's
//    plane is the bisector voro++ cut with, not a fit to its vertices).
// 3. B_G ∪ B_O: every Voronoi cell is cut by the plane of each GVD triangle that crosses its
//    interior (a binary partition, so every piece stays convex: the dissertation's "edges from
//    existing vertices to ensure convexity"); two sibling pieces on the same side of the GVD
//    are joined again, and any two pieces of one object cut apart along one GVD plane are
//    joined where their union is convex (the intersection of their other faces' half-spaces
//    holds both and has just their volume), so cuts that only extend a GVD plane beyond its
//    triangle are undone where they separate nothing.
// 4. Each piece lies in one generalized Voronoi cell (its interior meets no GVD triangle) and
//    takes that cell's object, read off the GVD triangle it touches (the facet's inner/outer).
// 5. Property 2 is checked, not assumed: the object's triangles inside a cell are clipped to it
//    and their connected pieces in the closed cell counted; a cell meeting two pieces is split
//    by the plane in the middle of the widest gap between two of them (over 66 directions),
//    up to `max_boundary_splits` times. A cell meeting
//    another object's boundary (only where the GVD did not separate the objects) is counted.
//
// Geometry in doubles in coordinates scaled to the box (unit largest side): cells are for
// numerical simulation, not for exact decisions. Tolerances, in box units: 1e-12 for "on a
// plane"; sites closer than 1e-6 are one; cell vertices closer than 1e-9 are welded; a plane
// cuts only what reaches 1e-7 past it on both sides; a piece of under a millionth of its
// sibling's volume goes back to the sibling; cells of no volume (<= 1e-15) are left out and
// counted. Every cell is closed, outward and convex within 1e-7 of the box, and the cells tile
// the box (the summed volume is reported beside the box's; the tests sample points).
//
// Units: those of the objects. Deterministic: the same input gives the same cells in the same
// order on any number of threads (cells are listed by site, then by their place in the
// partition).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "algo/gvd.h"
#include "core/geometry.h"
#include "core/progress.h"

namespace um {

struct AlignedCellOptions {
  /// The region to decompose (object units). When empty(), the objects' bounding box grown by
  /// `margin` times its largest side on every side.
  Box3 box;
  double margin = 0.05;
  /// Sites closer than this (object units) are thinned to the first of them (0: every GVD
  /// vertex, bar those within 1e-6 of the box of another). Fewer sites make fewer, larger
  /// Voronoi cells; the GVD still cuts them, so both properties hold at any spacing (larger
  /// cells meet more pieces of surface and are split more often).
  double site_spacing = 0;
  /// A GVD plane cuts a piece only where the piece reaches more than this (object units) past it
  /// on both sides (at least 1e-7 of the box). The GVD itself is only as exact as its finest
  /// leaves: a tolerance of a fraction of a leaf leaves far fewer, rounder cells, which may reach
  /// that far across the bisector (their GVD contacts then disagree: counted as label conflicts).
  double gvd_tolerance = 0;
  /// The same tolerance as a fraction of the GVD's octree leaf at each facet (0: off): fine where
  /// objects come close and the leaves are small, coarse far from them. The larger of the two.
  double gvd_tolerance_leaves = 0;
  /// A cell meeting two or more pieces of its object's boundary is split at most this many
  /// times in a row (each split halves the pieces between the halves); what is left is counted.
  int max_boundary_splits = 6;
  /// Threads (0: one per core). The cells do not depend on it.
  std::size_t threads = 0;
};

/// What separates a cell from its neighbour across one face.
enum class AlignedFaceKind : std::uint8_t {
  voronoi = 0,   ///< a face of the ordinary Voronoi diagram V_O
  gvd = 1,       ///< on the plane of a GVD triangle (the bisector B_G or its extension)
  box = 2,       ///< the region's boundary
  split = 3,     ///< a split made for property 2
};

struct AlignedCell {
  std::vector<Vec3> vertices;                     ///< object units
  std::vector<std::vector<std::uint32_t>> faces;  ///< convex loops, counter-clockwise seen from outside
  std::vector<AlignedFaceKind> face_kinds;
  std::int32_t object = -1;      ///< the generalized Voronoi cell holding it (-1: none found)
  std::uint32_t site = 0;        ///< index into GvdDiagram::points of the Voronoi site
  double volume = 0, area = 0;
  /// pi^(1/3) (6 V)^(2/3) / A: 1 for a ball, 0.806 for a cube, 0.671 for a regular tetrahedron.
  double sphericity = 0;
  int boundary_pieces = 0;       ///< connected pieces of its object's surface inside it
  int other_objects = 0;         ///< other objects whose surface enters it (0 when separated)
};

struct AlignedCellStatistics {
  Box3 box;
  std::size_t sites = 0;               ///< GVD points inside the box (after merging coincident ones)
  std::size_t voronoi_cells = 0;       ///< cells of V_O
  std::size_t gvd_cuts = 0;            ///< plane cuts made by GVD triangles
  std::size_t rejoined = 0;            ///< sibling pieces joined again (same object, convex parent)
  /// Pieces of less than a millionth of their sibling's volume (needles where GVD planes nearly
  /// coincide near a Voronoi edge) given back to the sibling, which keeps its object.
  std::size_t slivers_given_back = 0;
  std::size_t merged = 0;              ///< pieces of one object joined where their union is convex
  std::size_t boundary_splits = 0;     ///< cuts made for property 2
  std::size_t cells = 0;
  /// Cells of no volume (at most 1e-15 of the box's largest side cubed) left out, and their sum.
  std::size_t cells_of_no_volume = 0;
  double volume_of_no_volume_cells = 0;
  std::size_t cells_meeting_boundary = 0;     ///< cells with at least one piece of surface
  std::size_t cells_with_several_pieces = 0;  ///< property 2 still violated (after the splits)
  std::size_t cells_meeting_other_objects = 0;
  std::size_t unlabelled_by_gvd = 0;   ///< pieces touching no GVD triangle: object by point query
  std::size_t label_conflicts = 0;     ///< pieces touching GVD triangles that name different objects
  double box_volume = 0, cells_volume = 0;
  double sphericity_min = 0, sphericity_p05 = 0, sphericity_median = 0, sphericity_mean = 0;
  double volume_min = 0, volume_median = 0, volume_max = 0;
  double faces_mean = 0;
  std::size_t faces_max = 0;
  double seconds_voronoi = 0, seconds_cells = 0;
  /// Both properties hold for every cell: convex (by construction), one object, one piece.
  bool aligned() const {
    return cells_with_several_pieces == 0 && cells_meeting_other_objects == 0 && label_conflicts == 0;
  }
};

struct AlignedCells {
  std::vector<AlignedCell> cells;
  std::vector<std::string> object_names;
  AlignedCellStatistics statistics;
};

/// Builds the aligned cells of `objects` (the same objects, in the same order, as `gvd` was
/// computed from). Throws InvalidInput when the box is empty or holds no GVD point, or the
/// object count differs from the GVD's; Cancelled when cancelled.
AlignedCells aligned_cells(const GvdDiagram& gvd, const std::vector<GvdMeshObject>& objects,
                           const AlignedCellOptions& options, Progress& progress);

}  // namespace um
