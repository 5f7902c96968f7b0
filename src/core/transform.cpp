#include "core/transform.h"

#include <cmath>

#include "core/errors.h"

namespace um {

SectionTransform SectionTransform::affine(double a0, double a1, double a2, double b0, double b1,
                                          double b2) {
  SectionTransform t;
  t.dim = 3;
  t.a = {a0, a1, a2, 0, 0, 0};
  t.b = {b0, b1, b2, 0, 0, 0};
  return t;
}

SectionTransform SectionTransform::normalized() const {
  SectionTransform n;
  n.dim = 6;
  switch (dim) {
    case 0:
      break;
    case 1:
      n.a = {a[0], 1, 0, 0, 0, 0};
      n.b = {b[0], 0, 1, 0, 0, 0};
      break;
    case 2:  // RECONSTRUCT's forward uses b1 (the "x" slot of ycoef) to scale y.
      n.a = {a[0], a[1], 0, 0, 0, 0};
      n.b = {b[0], 0, b[1], 0, 0, 0};
      break;
    default: {
      const int terms = dim >= 6 ? 6 : (dim <= 3 ? 3 : dim);
      n.a = {0, 0, 0, 0, 0, 0};
      n.b = {0, 0, 0, 0, 0, 0};
      for (int i = 0; i < terms; ++i) {
        n.a[i] = a[i];
        n.b[i] = b[i];
      }
    }
  }
  return n;
}

bool SectionTransform::is_affine() const {
  const SectionTransform n = normalized();
  return n.a[3] == 0 && n.a[4] == 0 && n.a[5] == 0 && n.b[3] == 0 && n.b[4] == 0 && n.b[5] == 0;
}

bool SectionTransform::is_identity() const {
  const SectionTransform n = normalized();
  return n.a == std::array<double, 6>{0, 1, 0, 0, 0, 0} &&
         n.b == std::array<double, 6>{0, 0, 1, 0, 0, 0};
}

Vec2 SectionTransform::forward(Vec2 p) const {
  const SectionTransform n = dim == 6 ? *this : normalized();
  const double x = p.x, y = p.y;
  return {n.a[0] + n.a[1] * x + n.a[2] * y + n.a[3] * x * y + n.a[4] * x * x + n.a[5] * y * y,
          n.b[0] + n.b[1] * x + n.b[2] * y + n.b[3] * x * y + n.b[4] * x * x + n.b[5] * y * y};
}

SectionTransform inverse_affine(const SectionTransform& t) {
  const SectionTransform n = t.normalized();
  const double det = n.a[1] * n.b[2] - n.a[2] * n.b[1];
  const double scale = std::abs(n.a[1] * n.b[2]) + std::abs(n.a[2] * n.b[1]);
  if (!(std::abs(det) > 1e-14 * scale) || !std::isfinite(det))
    throw Error("section transform is singular (determinant " + std::to_string(det) +
                "); fix the alignment of this section");
  const double i11 = n.b[2] / det, i12 = -n.a[2] / det;
  const double i21 = -n.b[1] / det, i22 = n.a[1] / det;
  return SectionTransform::affine(-(i11 * n.a[0] + i12 * n.b[0]), i11, i12,
                                  -(i21 * n.a[0] + i22 * n.b[0]), i21, i22);
}

Vec2 SectionTransform::inverse(Vec2 q) const {
  if (dim == 0) return q;
  if (dim == 1) return {q.x - a[0], q.y - b[0]};
  const SectionTransform n = normalized();
  const SectionTransform affine_inverse = inverse_affine(n);
  Vec2 u = affine_inverse.forward(q);
  if (n.a[3] == 0 && n.a[4] == 0 && n.a[5] == 0 && n.b[3] == 0 && n.b[4] == 0 && n.b[5] == 0)
    return u;
  // Newton on F(u) = forward(u) - q, started from the affine inverse. A damped step keeps
  // it stable for the mildly non-linear warps real alignments have.
  const double scale = 1.0 + std::abs(q.x) + std::abs(q.y);
  for (int iter = 0; iter < 100; ++iter) {
    const Vec2 f = n.forward(u) - q;
    const double err = std::abs(f.x) + std::abs(f.y);
    if (err <= 1e-13 * scale) return u;
    const double x = u.x, y = u.y;
    const double j11 = n.a[1] + n.a[3] * y + 2 * n.a[4] * x;
    const double j12 = n.a[2] + n.a[3] * x + 2 * n.a[5] * y;
    const double j21 = n.b[1] + n.b[3] * y + 2 * n.b[4] * x;
    const double j22 = n.b[2] + n.b[3] * x + 2 * n.b[5] * y;
    const double det = j11 * j22 - j12 * j21;
    if (!std::isfinite(det) || det == 0) break;
    Vec2 step{(j22 * f.x - j12 * f.y) / det, (-j21 * f.x + j11 * f.y) / det};
    double lambda = 1.0;
    for (int k = 0; k < 30; ++k) {
      const Vec2 trial = u - lambda * step;
      const Vec2 g = n.forward(trial) - q;
      if (std::abs(g.x) + std::abs(g.y) < err) {
        u = trial;
        break;
      }
      lambda *= 0.5;
      if (k == 29) u = trial;
    }
  }
  const Vec2 f = n.forward(u) - q;
  if (std::abs(f.x) + std::abs(f.y) <= 1e-9 * scale) return u;
  throw Error("the non-linear section transform cannot be inverted at (" + std::to_string(q.x) +
              ", " + std::to_string(q.y) + "); the point lies outside the region where the warp is one-to-one");
}

}  // namespace um
