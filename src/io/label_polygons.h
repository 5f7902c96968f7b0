#pragma once
// Exact pixel-boundary polygons of a labelled 2-D slice.
//
// Pixel (i, j) (column i, row j) covers the square [i, i+1] x [j, j+1]; ring vertices are pixel
// corners (integers stored as double). The frame is read as a y-up math frame (x = column,
// y = row), so outer rings are counter-clockwise (signed_area > 0) and holes clockwise.
//
// Connectivity: pixels of a label that touch only diagonally are NOT connected (4-connectivity
// for the label): at a saddle corner the ring turns so as to keep its own pixel on its left.
// A walk that would pass the same corner twice is split there, so every ring is simple (no
// repeated vertex); the pieces keep their orientation, hence for every label the sum of the
// signed ring areas equals its pixel count. Collinear consecutive edges are merged (only
// corners remain).
//
// Cost: linear in the number of pixels plus boundary edges; no allocation per pixel. Work
// buffers are per thread and reused, so slices may be traced concurrently from several threads.
#include <cstdint>
#include <vector>

#include "core/geometry.h"

namespace um::io {

struct LabelRing {
  std::uint64_t label = 0;
  std::vector<um::Vec2> ring;  ///< pixel-corner coordinates, integers stored as double
  bool hole = false;           ///< clockwise (signed area < 0)
};

/// Appends to `out` the rings of every label of `slice` (row-major ny x nx, x fastest), in a
/// deterministic order (by the raster position of each ring's first boundary edge). With
/// `ignore_zero`, label 0 is background and gets no rings.
void trace_label_boundaries(const std::uint64_t* slice, int nx, int ny, bool ignore_zero,
                            std::vector<LabelRing>& out);

}  // namespace um::io
