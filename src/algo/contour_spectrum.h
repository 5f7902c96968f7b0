#pragma once
// The contour spectrum of a sampled field (Bajaj, Pascucci and Schikore 1997): for evenly spaced
// isovalues v, the area of the level set {f = v}, the volume of {f < v} and the integral of the
// gradient's magnitude over {f = v}.
//
// Exact for the piecewise linear interpolant on the isosurfaces' triangulation (algo/detail/
// kuhn.h): per tetrahedron the gradient is constant, the level set a planar triangle or
// quadrilateral whose area is computed at each isovalue in the tetrahedron's range, the volume
// below it a tetrahedron or a convex wedge. The domain is the grid (the level sets are not capped
// where they leave it). Units: area in units^2, volume in units^3, gradient integral in
// value x units.
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "core/progress.h"
#include "model/volume.h"

namespace um {

struct ContourSpectrumOptions {
  int samples = 256;                               ///< isovalues (>= 2)
  std::optional<std::pair<double, double>> range;  ///< first and last isovalue (default: the field's min and max)
  std::size_t threads = 0;                         ///< 0: one per core; the result is the same
};

struct ContourSpectrum {
  std::vector<double> values;    ///< the isovalues, increasing
  std::vector<double> area;      ///< area of {f = v}
  std::vector<double> volume;    ///< volume of {f < v}
  std::vector<double> gradient;  ///< integral of |grad f| over {f = v}
  double seconds = 0;
};

/// The spectrum of `volume.values`; tetrahedra with a non-finite sample are left out. Throws InvalidInput for fewer than 2 samples along an axis or fewer than 2
/// isovalues; Cancelled.
ContourSpectrum compute_contour_spectrum(const ScalarVolume& volume, const ContourSpectrumOptions& options,
                                         Progress& progress);

}  // namespace um
