#pragma once
// Triangle quality as the dissertation reports it: minimum and maximum angles and their means
// over triangles (Table 6.2), the triangle ratio r_c / (2 r_i) of circumradius to twice the
// inradius (Fig. 6.11b: 1 for an equilateral triangle, growing without bound for slivers), and
// Q = (6 / sqrt 3) r_i / h, h the longest edge (eq. 3.7: 1 for an equilateral triangle, 0 for a
// degenerate one). Triangles with zero area are counted apart and left out of the figures.
#include <array>
#include <cstddef>

#include "model/mesh_pieces.h"
#include "model/surface_mesh.h"

namespace um {

struct MeshQuality {
  std::size_t triangles = 0;    ///< non-degenerate triangles measured
  std::size_t degenerate = 0;   ///< zero-area triangles (left out)
  double min_angle_deg = 0, mean_min_angle_deg = 0;
  double max_angle_deg = 0, mean_max_angle_deg = 0;
  double q_min = 0, q_mean = 0;
  double ratio_max = 0, ratio_mean = 0, ratio_median = 0;
  /// Fractions of the triangles whose ratio is at most 1.5, 2, 5 and 10 (the cumulative curve
  /// of Fig. 6.11b at four points).
  static constexpr std::array<double, 4> kRatioMarks{1.5, 2, 5, 10};
  std::array<double, 4> fraction_ratio_at_most{};
};

MeshQuality measure_quality(const SurfaceMesh& mesh);
/// The same figures of the welded surface of `pieces`, two passes over them (the second finds
/// the median ratio exactly among the triangles of its bin, 2^-12 wide relative to the ratio),
/// without the surface in memory.
MeshQuality measure_quality(const WeldedPieces& pieces);

}  // namespace um
