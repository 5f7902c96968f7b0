#include "model/surface_mesh.h"

namespace um {

double SurfaceMesh::area() const {
  double a = 0;
  for (const Triangle& t : triangles_)
    a += 0.5 * norm(cross(positions_[t[1]] - positions_[t[0]], positions_[t[2]] - positions_[t[0]]));
  return a;
}

double SurfaceMesh::signed_volume() const {
  if (positions_.empty()) return 0;
  const Vec3 o = positions_[0];  // shifted origin limits cancellation
  double v = 0;
  for (const Triangle& t : triangles_)
    v += dot(positions_[t[0]] - o, cross(positions_[t[1]] - o, positions_[t[2]] - o));
  return v / 6.0;
}

}  // namespace um
