#pragma once
// Isosurfaces of a sampled field: marching tetrahedra on the Freudenthal (Kuhn) triangulation of
// the grid, each cube cut into six tetrahedra around its main diagonal, the same way in every
// cube, so that neighbouring cubes share their faces' diagonals.
//
// Guarantees, for any field and isovalue: the surface is the level set of the field's piecewise
// linear interpolant on that triangulation, with samples equal to the isovalue counted as above
// it (a symbolic perturbation), so it is a 2-manifold: every edge in exactly two triangles,
// except where it leaves the grid. With `close_at_boundary` the grid is taken as surrounded by
// samples above the isovalue, so the surface is closed, capped on the grid's faces where it is
// cut. Triangles are oriented with their normals towards higher values: outward for a signed
// distance (negative inside). A crossing is kept at least 1e-4 of an edge from its ends, so no two
// vertices coincide.
//
// Cost: one pass over the samples for each row's range, then work proportional to the rows the
// surface passes through; both cores (the output does not depend on the thread count).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"
#include "model/volume.h"

namespace um {

struct IsosurfaceOptions {
  double value = 0;               ///< the isovalue
  bool close_at_boundary = true;  ///< cap the surface where it leaves the grid
  bool components = true;         ///< label connected components (a serial pass; off for interactive use)
  bool vertex_samples = false;    ///< keep, per vertex, the two samples of its edge (Isosurface::vertex_edge)
  /// Vertices are found through two dense tables per thread of 32 bytes per sample of a slice
  /// while they fit this (64 MB: slices up to 1448 x 1448), else by binary search (slower, no
  /// memory); the surface is the same either way.
  std::size_t max_table_bytes = std::size_t{64} << 20;
  std::size_t threads = 0;        ///< 0: one per core
};

struct Isosurface {
  SurfaceMesh mesh;
  std::size_t capped_triangles = 0; ///< triangles on the grid's faces (close_at_boundary)
  std::size_t components = 0;       ///< connected components of the surface (with options.components)
  std::vector<std::uint32_t> component_of_triangle;  ///< numbered in order of first triangle (with options.components)
  /// With options.vertex_samples: per vertex, (below << 32) | above, the volume indices of its
  /// edge's samples below and at-or-above the value; UINT64_MAX on an edge to the grid's outside.
  std::vector<std::uint64_t> vertex_edge;
  double area = 0;                  ///< units^2
  double volume = 0;                ///< enclosed volume below the isovalue (units^3), closed surfaces
  double seconds = 0;
};

/// The isosurface of `volume.values` at `options.value`. Throws InvalidInput for a volume with
/// fewer than 2 samples along an axis; Cancelled.
Isosurface extract_isosurface(const ScalarVolume& volume, const IsosurfaceOptions& options, Progress& progress);

}  // namespace um
