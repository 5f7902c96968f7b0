#pragma once
// Removal of intersections between objects by moving vertices along z only (dissertation
// §2.4.3-2.4.6), for meshes made by the slab tiler from curated contours.
//
// Between two sections each object's surface is the graph of a height function over the part of
// the plane inside one section only (solid below the graph over the lower section's region,
// above it over the upper one's), plus vertical walls where the outlines coincide. With curated
// contours, two objects can come closer than δ inside a slab only where one's graph with solid
// below (g, over its lower-section-only region) comes within δ in xy of another's graph with
// solid above (y, over its upper-section-only region): that is where traced regions on adjacent
// sections overlap, and where the tiled surfaces intersect.
//
// The sandwich: every triangle of g in that zone has its vertices lowered to at most δ/2 below
// the slab's mid-plane, every triangle of y raised to at least δ/2 above it, so the two are
// separated by a horizontal layer of height δ. Lowering a graph with solid below (raising one with
// solid above) keeps it strictly between the sections: each mesh stays embedded, closed,
// manifold and outward, and every contour vertex stays on its section (contours are reproduced
// exactly). Every move shrinks a solid, so no distance to any other object decreases (the
// dissertation's theorem 3). A triangle of the zone held by a contour vertex on the far section
// is split along its edges leaving that vertex (never a contour edge, so no T-junction) until,
// as clamped, it is δ from the other triangle (the pieces at the vertex become a steep collar)
// or the edges reach `min_edge`.
//
// Pairs across a section plane (a graph with solid below touching it from under, another
// object's graph with solid above touching it from over, leaning toward each other) are treated
// the same way; a fold guard undoes clamps that would turn a wall piece over.
//
// Not handled (reported by the certificate): slabs thinner than 1.01 δ (a warning), contour
// vertices within δ of another object's footprint on the next section, end caps beyond the
// first and last sections.
#include <cstddef>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct SeparationOptions {
  double delta = 0.01;           ///< target gap between objects, series units
  std::vector<double> planes;    ///< the section z values
  std::size_t max_split_rounds = 12;
  double min_edge = -1;          ///< edges are not split below this length (default δ/32)
  /// Beyond this many triangle pairs the separation stops with um::Error (memory: about 32 bytes
  /// a pair, several times that while refining). 100 M pairs fit the 24 GiB machines.
  std::size_t max_zone_pairs = 100'000'000;
  std::size_t threads = 0;       ///< 0: one per core; the result does not depend on it
};

struct SeparationReport {
  std::size_t zone_pairs = 0;         ///< triangle pairs (footprints within δ, opposite facing) found first
  std::size_t cross_plane_pairs = 0;  ///< pairs across a section plane, leaning toward each other, closer than δ
  std::size_t vertices_lowered = 0, vertices_raised = 0;
  std::size_t edges_split = 0;
  std::size_t moves_undone = 0;       ///< clamps undone because they would turn a triangle over
  std::size_t held_triangles = 0;     ///< zone triangles still held by a contour vertex at the end
  std::size_t thin_slabs = 0;         ///< slabs not treated: thinner than 1.01 δ
  double largest_move = 0;            ///< series units
  double seconds = 0;
  std::vector<std::string> warnings;
};

/// The warning for SeparationReport::held_triangles (a run in blocks sums it over the blocks).
std::string held_triangles_warning(std::size_t held);

/// Separates the meshes (one per object, tiled from curated contours over `options.planes`) in
/// place. Throws Cancelled when cancelled, and um::Error when the zone exceeds max_zone_pairs.
SeparationReport separate_forest(std::vector<SurfaceMesh>& meshes, const SeparationOptions& options,
                                 Progress& progress);

}  // namespace um
