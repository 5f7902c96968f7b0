// Pixel-boundary polygons of a labelled slice; see label_polygons.h.
//
// Every pixel side that separates a label from a different label (or from outside the slice)
// is a directed boundary edge with its pixel on the left. Edge (pixel p, side s) has a unique
// successor found from the three pixels around its end corner (turn left around p if possible,
// else go straight on the next pixel, else turn right onto the diagonal pixel), so the edges
// form disjoint cycles that are walked once each: O(pixels + edges), with a visited bit per
// pixel side and a per-corner stamp that splits a walk at a repeated corner.
#include "io/label_polygons.h"

#include <cstddef>

namespace um::io {
namespace {

// Side s of a pixel: 0 bottom (+x), 1 right (+y), 2 top (-x), 3 left (-y). The direction of
// travel along side s is (DX[s], DY[s]); its start corner is the pixel origin + (CX[s], CY[s]).
// The pixel across side s is p + d[(s + 3) % 4].
constexpr int DX[4] = {1, 0, -1, 0};
constexpr int DY[4] = {0, 1, 0, -1};
constexpr int CX[4] = {0, 1, 1, 0};
constexpr int CY[4] = {0, 0, 1, 1};

struct Workspace {
  std::vector<std::uint8_t> visited;  // bit s: side s of the pixel was walked
  std::vector<std::uint32_t> stamp;   // corner id -> position in `path` (validated, never cleared)
  std::vector<std::int64_t> path;     // corner ids of the current walk
};

thread_local Workspace t_ws;

}  // namespace

void trace_label_boundaries(const std::uint64_t* slice, int nx, int ny, bool ignore_zero,
                            std::vector<LabelRing>& out) {
  if (nx <= 0 || ny <= 0 || slice == nullptr) return;
  Workspace& ws = t_ws;
  const std::size_t npix = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  const std::int64_t W = static_cast<std::int64_t>(nx) + 1;
  const std::size_t ncorners = static_cast<std::size_t>(W) * (static_cast<std::size_t>(ny) + 1);
  ws.visited.assign(npix, 0);
  if (ws.stamp.size() < ncorners) ws.stamp.assign(ncorners, 0);
  std::vector<std::int64_t>& path = ws.path;
  std::uint32_t* stamp = ws.stamp.data();
  std::uint8_t* visited = ws.visited.data();

  auto at = [&](int i, int j) { return slice[static_cast<std::size_t>(j) * nx + i]; };
  auto is_label = [&](int i, int j, std::uint64_t L) {
    return i >= 0 && j >= 0 && i < nx && j < ny && at(i, j) == L;
  };

  // Emits path[b, e) (a closed walk without repeated corners) with collinear corners removed.
  auto emit = [&](std::size_t b, std::size_t e, std::uint64_t L) {
    const std::size_t n = e - b;
    if (n < 4) return;  // cannot happen for a closed rectilinear walk; defensive
    auto corner = [&](std::size_t k) {
      const std::int64_t cur = path[b + k];
      const std::int64_t prev = path[b + (k == 0 ? n - 1 : k - 1)];
      const std::int64_t next = path[b + (k + 1 == n ? 0 : k + 1)];
      return cur - prev != next - cur;  // false when the walk goes straight through
    };
    std::size_t ncorners = 0;
    for (std::size_t k = 0; k < n; ++k) ncorners += corner(k);
    LabelRing r;
    r.label = L;
    r.ring.reserve(ncorners);
    std::int64_t twice = 0;
    std::int64_t ox = 0, oy = 0;
    bool first = true;
    std::int64_t px = 0, py = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!corner(k)) continue;
      const std::int64_t cur = path[b + k];
      const std::int64_t x = cur % W, y = cur / W;
      if (first) {
        ox = x; oy = y; first = false;
      } else {
        twice += (px - ox) * (y - oy) - (py - oy) * (x - ox);
      }
      px = x; py = y;
      r.ring.push_back(Vec2{static_cast<double>(x), static_cast<double>(y)});
    }
    r.hole = twice < 0;
    out.push_back(std::move(r));
  };

  for (int j = 0; j < ny; ++j) {
    const std::uint64_t* row = slice + static_cast<std::size_t>(j) * nx;
    const std::uint64_t* below = j > 0 ? row - nx : nullptr;
    const std::uint64_t* above = j + 1 < ny ? row + nx : nullptr;
    for (int i = 0; i < nx; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * nx + i;
      const std::uint64_t L = row[i];
      if (ignore_zero && L == 0) continue;
      // Boundary sides of this pixel not walked yet.
      unsigned pending = 0;
      if (!below || below[i] != L) pending |= 1u;
      if (i + 1 == nx || row[i + 1] != L) pending |= 2u;
      if (!above || above[i] != L) pending |= 4u;
      if (i == 0 || row[i - 1] != L) pending |= 8u;
      pending &= ~static_cast<unsigned>(visited[p]);
      if (pending == 0) continue;
      for (int s = 0; s < 4; ++s) {
        if (!(pending & (1u << s)) || (visited[p] & (1u << s))) continue;
        // Walk the cycle of boundary edges starting at (i, j, s).
        path.clear();
        int ci = i, cj = j, cs = s;
        do {
          visited[static_cast<std::size_t>(cj) * nx + ci] |= static_cast<std::uint8_t>(1u << cs);
          const std::int64_t v = static_cast<std::int64_t>(cj + CY[cs]) * W + (ci + CX[cs]);
          const std::uint32_t pos = stamp[v];
          if (pos < path.size() && path[pos] == v) {
            // The walk came back to a corner it passed: split off that closed piece.
            emit(pos, path.size(), L);
            path.resize(pos);
          }
          stamp[v] = static_cast<std::uint32_t>(path.size());
          path.push_back(v);
          const int qi = ci + DX[cs], qj = cj + DY[cs];
          if (!is_label(qi, qj, L)) {
            cs = (cs + 1) & 3;  // turn left around the same pixel
          } else {
            const int t = (cs + 3) & 3;
            const int ri = qi + DX[t], rj = qj + DY[t];
            if (!is_label(ri, rj, L)) {
              ci = qi; cj = qj;  // straight on along the next pixel
            } else {
              ci = ri; cj = rj; cs = t;  // turn right onto the diagonal pixel
            }
          }
        } while (!(ci == i && cj == j && cs == s));
        emit(0, path.size(), L);
      }
    }
  }
}

}  // namespace um::io
