#pragma once
// Surface reconstruction of one object from its contours (dissertation §2.3-2.4.2).
//
// Between two adjacent sections z0 < z1 the surface is the graph of a height function over the
// symmetric difference of the two sections' regions (every vertical segment between the
// sections meets it at most once), with vertical walls only where the two sections' outlines
// coincide. The overlay of both sections' outlines is triangulated exactly (constrained
// Delaunay, exact predicates); regions inside one section only are subdivided with interior
// vertices whose heights lie strictly between the sections, so contour vertices are mesh
// vertices and no other vertex lies on a section plane. Branching, holes, caps and gaps follow
// from the overlay, with no correspondence heuristics. Crossing points of the outlines of
// adjacent sections are inserted into both contours first, so that the slabs above and below a
// section share its vertices and the mesh is closed and manifold.
//
// Preconditions reported, not assumed: the contours of one object on one section must be simple
// and must not cross each other (repeated points and exact duplicates are removed; crossing or
// self-intersecting contours make the object fail with the section and contour named — the 2-D
// curation of issue 4 repairs them).
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/series.h"
#include "model/surface_mesh.h"

namespace um {

struct TilerOptions {
  /// Height of an end cap above (below) the last (first) section of an object, as a fraction of
  /// the distance to the next section (of the section thickness where there is none).
  double cap_height = 0.5;
};

struct TiledObject {
  std::string name;
  SurfaceMesh mesh;   ///< empty when failed
  bool failed = false;
  std::string failure;  ///< why, when failed (the first reason; all are in warnings)
  std::vector<std::string> warnings;  ///< every repair and every skipped contour, with its section
  std::size_t slabs = 0, caps = 0, walls = 0;
};

/// The outlines of one object that the tiler reproduces, per section (indexed like
/// series.sections): its closed contours with repeated points and exact duplicates removed,
/// traces of zero area skipped, self-intersecting contours split into simple loops at their
/// crossings and contours that cross each other merged into their union. Every change is a
/// warning naming the section and the contour's line. `failed` (with the first reason in
/// `failure`) when a contour cannot be repaired.
struct SectionOutlines {
  std::vector<std::vector<std::vector<Vec2>>> rings;
  std::vector<std::string> warnings;
  bool failed = false;
  std::string failure;
};
SectionOutlines clean_outlines(const Series& series, const std::string& name);

/// The outlines as the tiler triangulates them: vertices within the snap tolerance of the
/// section below's made equal to them, rings that touch at a vertex pulled apart (1e-9 of the
/// coordinate scale), and the crossing points of adjacent sections' outlines inserted into both
/// until none changes (points added to a section can create new crossings with its other
/// neighbour, so this is the one step of the tiler that is not local to a slab). Every change is
/// a warning; `failed` when the crossing points do not settle. Settling settled outlines changes
/// nothing, so tiling a run of sections from them gives the triangles the whole series would
/// (ops/blocks.h). Throws Cancelled.
SectionOutlines settle_outlines(const Series& series, const SectionOutlines& cleaned, Progress& progress);

/// Tiles the object `name` over the sections of `series` (all of them, in order). Throws
/// Cancelled when cancelled.
TiledObject tile_object(const Series& series, const std::string& name, const TilerOptions& options,
                        Progress& progress);
/// The same from outlines already cleaned: clean_outlines(series, name).
TiledObject tile_object(const Series& series, const std::string& name, const SectionOutlines& outlines,
                        const TilerOptions& options, Progress& progress);

}  // namespace um
