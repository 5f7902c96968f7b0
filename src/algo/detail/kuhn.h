#pragma once
// Internal to um_algo: the Freudenthal (Kuhn) triangulation of a cubic grid that the isosurfaces,
// the contour spectrum and the contour tree share. Cube corners are numbered by bits (x = 1,
// y = 2, z = 4); the six tetrahedra run from corner 0 to corner 7 adding one axis at a time, so
// every edge (u, v) of a tetrahedron has u's bits inside v's and v ^ u names its lattice
// direction (1..7). The lattice neighbours of a sample are therefore +-(each of the 7 directions).
#include <array>

namespace um::detail {

constexpr std::array<std::array<int, 4>, 6> kKuhnTets = {{
    {0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7},
}};

}  // namespace um::detail
