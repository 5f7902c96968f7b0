#pragma once
// RECONSTRUCT's section transform ("Nform"): X(x,y) = sum a_i * basis_i, Y = sum b_i * basis_i,
// basis [1, x, y, x*y, x^2, y^2], with only the terms that `dim` selects (formats.md §1.4).
//
// Direction: the stored polynomial maps section (aligned) coordinates to the coordinates a
// contour or image is stored in, so   stored = forward(section),  section = inverse(stored).
#include <array>
#include <string>

#include "core/geometry.h"

namespace um {

struct SectionTransform {
  int dim = 0;  ///< 0..6; see the table in formats.md §1.4
  std::array<double, 6> a{0, 1, 0, 0, 0, 0};  ///< xcoef
  std::array<double, 6> b{0, 0, 1, 0, 0, 0};  ///< ycoef

  static SectionTransform identity() { return {}; }
  /// Affine transform x' = a0 + a1 x + a2 y, y' = b0 + b1 x + b2 y (stored as dim 3).
  static SectionTransform affine(double a0, double a1, double a2, double b0, double b1, double b2);

  /// True when the transform, as evaluated for its dim, is the identity map.
  bool is_identity() const;
  /// True when the evaluated map is affine (dim <= 3, or non-affine terms are zero).
  bool is_affine() const;

  /// Stored coordinates from section coordinates.
  Vec2 forward(Vec2 section) const;
  /// Section coordinates from stored coordinates. Exact for affine maps; Newton iteration
  /// started from the inverse of the affine part for dim 4-6, converging to |residual| below
  /// 1e-12 relative to the coordinate scale. Throws um::Error if the affine part is singular
  /// or Newton fails to converge (the caller names the file and contour).
  Vec2 inverse(Vec2 stored) const;

  /// The six evaluated coefficients after applying the dim rule (terms past dim zeroed, and
  /// dim 0/1/2 expanded), i.e. the map as a dim-6 polynomial.
  SectionTransform normalized() const;

  friend bool operator==(const SectionTransform& p, const SectionTransform& q) {
    return p.dim == q.dim && p.a == q.a && p.b == q.b;
  }
};

/// The inverse of an affine transform, as a dim-3 SectionTransform. Throws if singular.
SectionTransform inverse_affine(const SectionTransform& t);

}  // namespace um
