#pragma once
// Internal to um_algo: the integer cell of a uniform 3-D grid that holds a point, and its hash,
// for the hash grids of the repair's weld and the improvement's guard.
#include <cmath>
#include <cstddef>
#include <functional>

#include "core/geometry.h"

namespace um::detail {

struct GridCell {
  long long x, y, z;
  bool operator==(const GridCell& o) const { return x == o.x && y == o.y && z == o.z; }
};

struct GridCellHash {
  std::size_t operator()(const GridCell& k) const {
    return std::hash<long long>()(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
  }
};

/// Precondition: cell > 0.
inline GridCell grid_cell(const Vec3& p, double cell) {
  return {static_cast<long long>(std::floor(p.x / cell)), static_cast<long long>(std::floor(p.y / cell)),
          static_cast<long long>(std::floor(p.z / cell))};
}

}  // namespace um::detail
