#pragma once
// Inputs for the GVD tests and benchmark (issue 9): regular polygons, and Fig. 5.11's kind of
// layout, hundreds of polygons whose sizes and spacings vary over orders of magnitude.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "algo/gvd.h"

namespace um::test {

inline std::vector<Vec2> regular_polygon(Vec2 c, double r, int n, double phase = 0) {
  std::vector<Vec2> ring;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2 * 3.14159265358979323846 * i / n;
    ring.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  return ring;
}

/// side x side polygons of `edges` edges on a jittered layout in the unit square, radii over
/// three orders of magnitude (0.02 down to 2e-5 of the square), and beside every 20th a second
/// one, the k-th of them 10^-(3 + 4 k / (pairs - 1)) away: down to 1e-7 (Fig. 5.11 needed depth
/// 24). Deterministic.
inline std::vector<GvdPolygonObject> scattered_polygons(int side, int edges, int* close_pairs = nullptr) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<GvdPolygonObject> objects;
  const int pairs = side * side / 20;
  int made = 0;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const double r = 0.02 * std::pow(10.0, -3 * unit(rng)) * 20.0 / side;
      const Vec2 c{(i + 0.5) / side + 0.4 / side * (unit(rng) - 0.5), (j + 0.5) / side + 0.4 / side * (unit(rng) - 0.5)};
      objects.push_back({"p" + std::to_string(objects.size()), {regular_polygon(c, r, edges)}});
      if ((i * side + j) % 20 == 7 && made < pairs) {
        const double g = std::pow(10.0, -3 - 4 * (made++ / std::max(1.0, pairs - 1.0)));
        const double r2 = 0.5 * r;
        objects.push_back({"q" + std::to_string(objects.size()),
                           {regular_polygon({c.x + r + g + r2, c.y}, r2, edges, 3.14159265358979323846)}});
      }
    }
  if (close_pairs) *close_pairs = made;
  return objects;
}

}  // namespace um::test
