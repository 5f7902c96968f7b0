#include "algo/segmentation.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "algo/detail/triangle_adjacency.h"
#include "algo/detail/triangle_tree.h"
#include "algo/detail/union_find.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {

namespace {

constexpr int kRaster = 9;  // (9 + 1)(9 + 2) / 2 = 55 sample points: one 64-bit mask
using Mask = std::uint64_t;
constexpr Mask kUnknown = ~Mask{0};  // an edge mask not computed yet (55 points never fill 64 bits)
constexpr std::uint32_t kNone = UINT32_MAX;

double squared_distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(p - a, ab) / len2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  const Vec3 d = p - (a + t * ab);
  return dot(d, d);
}

/// Squared distance from p to the triangle (a, b, c) (Ericson's closest point by regions).
double squared_distance_to_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  auto sq = [&](const Vec3& q) { return dot(p - q, p - q); };
  if (d1 <= 0 && d2 <= 0) return sq(a);
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return sq(b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return sq(a + (d1 / (d1 - d3)) * ab);
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return sq(c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return sq(a + (d2 / (d2 - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return sq(b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  const double denom = 1 / (va + vb + vc);
  return sq(a + (vb * denom) * ab + (vc * denom) * ac);
}

class Compatibility {
 public:
  Compatibility(const SurfaceMesh& mesh, const std::vector<double>& lfs, const SegmentationOptions& options)
      : mesh_(mesh), neighbours_(detail::triangle_neighbours(mesh)), tree_(mesh) {
    radius_.resize(mesh.num_triangles());
    for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
      double r = HUGE_VAL;
      for (std::uint32_t v : mesh.triangles()[t]) r = std::min(r, 2 * options.alpha * lfs[v]);
      if (options.radius_cap > 0) r = std::min(r, options.radius_cap);
      radius_[t] = r;
    }
  }

  /// The triangles incompatible with A (sorted).
  std::vector<std::uint32_t> incompatible_with(std::uint32_t a) const {
    const auto& tri = mesh_.triangles()[a];
    const auto& pos = mesh_.positions();
    const double r = radius_[a], r2 = r * r;
    // Propagation tests use a radius a little larger than the one P_{A,B} is measured with: a
    // ball passing through a vertex (exactly, up to rounding) must not find a triangle at that
    // vertex "within" while the edges that lead to it are "outside".
    const double loose2 = r2 * (1 + 1e-9), r_loose = r * (1 + 1e-9);
    // A's raster.
    Vec3 samples[64];
    int count = 0;
    for (int i = 0; i <= kRaster; ++i)
      for (int j = 0; i + j <= kRaster; ++j)
        samples[count++] = pos[tri[0]] + (static_cast<double>(i) / kRaster) * (pos[tri[1]] - pos[tri[0]]) +
                           (static_cast<double>(j) / kRaster) * (pos[tri[2]] - pos[tri[0]]);
    // Candidates: boxes within r of A's box.
    const std::vector<std::uint32_t> hits = tree_.triangles_near(a, r_loose);
    // The near triangles get a slot in small arrays; `slot` maps a triangle to it (one array
    // per thread, put back to "none" at the end: no hashing in the inner loops).
    thread_local std::vector<std::uint32_t> slot;
    if (slot.size() < mesh_.num_triangles()) slot.assign(mesh_.num_triangles(), kNone);
    std::vector<std::uint32_t> near;
    std::vector<Mask> within, loose, reach;
    std::vector<std::array<Mask, 3>> edge;  // kUnknown until computed
    auto add = [&](std::uint32_t t, Mask m, Mask l) {
      slot[t] = static_cast<std::uint32_t>(near.size());
      near.push_back(t);
      within.push_back(m);
      loose.push_back(l);
      reach.push_back(0);
      edge.push_back({kUnknown, kUnknown, kUnknown});
    };
    const Mask all = count == 64 ? ~Mask{0} : (Mask{1} << count) - 1;
    add(a, all, all);
    reach[0] = all;
    // Every sample point of A is within r of a point q when A's corners are (the ball is
    // convex): then a mask is full without testing its points, which is the case for most
    // triangles well inside the ball.
    auto corners_within = [&](const Vec3& q, double bound2) {
      for (std::uint32_t v : tri)
        if (!(dot(pos[v] - q, pos[v] - q) < bound2)) return false;
      return true;
    };
    // And none is within reach of B when their bounding spheres are farther apart than r
    // (the boxes the tree finds reach into the corners of A's box grown by r).
    const Vec3 centre_a = (1.0 / 3) * (pos[tri[0]] + pos[tri[1]] + pos[tri[2]]);
    double radius_a = 0;
    for (std::uint32_t v : tri) radius_a = std::max(radius_a, norm(pos[v] - centre_a));
    for (const std::uint32_t b : hits) {
      if (b == a) continue;
      const auto& tb = mesh_.triangles()[b];
      const Vec3 centre_b = (1.0 / 3) * (pos[tb[0]] + pos[tb[1]] + pos[tb[2]]);
      double radius_b = 0;
      for (std::uint32_t v : tb) radius_b = std::max(radius_b, norm(pos[v] - centre_b));
      if (norm(centre_b - centre_a) - radius_a - radius_b > r_loose * (1 + 1e-12)) continue;
      if (corners_within(pos[tb[0]], r2)) {
        add(b, all, all);
        continue;
      }
      Mask m = 0, l = 0;
      const double far = r_loose * (1 + 1e-12) + radius_b;
      for (int s = 0; s < count; ++s) {
        // A point farther from B's centre than r + B's radius is beyond reach.
        if (dot(samples[s] - centre_b, samples[s] - centre_b) > far * far) continue;
        const double d2 = squared_distance_to_triangle(samples[s], pos[tb[0]], pos[tb[1]], pos[tb[2]]);
        if (d2 < r2) m |= Mask{1} << s;
        if (d2 < loose2) l |= Mask{1} << s;
      }
      if (l) add(b, m, l);
    }
    auto edge_mask = [&](std::uint32_t local, int k) {
      Mask& m = edge[local][k];
      if (m != kUnknown) return m;
      const auto& tb = mesh_.triangles()[near[local]];
      const Vec3 &p = pos[tb[k]], &q = pos[tb[(k + 1) % 3]];
      if (corners_within(p, loose2)) return m = all;
      m = 0;
      for (int s = 0; s < count; ++s)
        if (squared_distance_to_segment(samples[s], p, q) < loose2) m |= Mask{1} << s;
      return m;
    };
    // For each sample point p separately (a bit of the masks): the triangles whose part in the
    // ball B(p, r_A) is joined to A inside the ball. A triangle reaches p through a neighbour
    // that reaches it when the ball meets their shared edge (both parts are convex and share
    // that point). Propagated to a fixed point, so a triangle waiting for a neighbour that
    // waits for it (slivers: the nearest part of B is across another of its edges) is settled
    // too, which a single breadth-first pass cannot do.
    std::vector<std::uint32_t> queue;
    for (std::uint32_t n : neighbours_[a])
      if (slot[n] != kNone) queue.push_back(slot[n]);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::uint32_t lb = queue[q];
      const std::uint32_t b = near[lb];
      Mask got = reach[lb];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t c = slot[neighbours_[b][k]];
        if (c == kNone || (reach[c] & loose[lb] & ~got) == 0) continue;
        got |= reach[c] & loose[lb] & edge_mask(lb, k);
      }
      if (got == reach[lb]) continue;
      reach[lb] = got;
      for (std::uint32_t n : neighbours_[b])
        if (slot[n] != kNone && slot[n] != 0) queue.push_back(slot[n]);
    }
    std::vector<std::uint32_t> out;
    for (std::size_t l = 1; l < near.size(); ++l)
      if ((within[l] & ~reach[l]) != 0) out.push_back(near[l]);
    for (std::uint32_t t : near) slot[t] = kNone;
    std::sort(out.begin(), out.end());
    return out;
  }

  const std::vector<std::array<std::uint32_t, 3>>& neighbours() const { return neighbours_; }

 private:
  const SurfaceMesh& mesh_;
  std::vector<std::array<std::uint32_t, 3>> neighbours_;
  detail::TriangleTree tree_;
  std::vector<double> radius_;
};

}  // namespace

Segmentation curvature_dominant_segmentation(const SurfaceMesh& mesh, const std::vector<double>& lfs,
                                             const SegmentationOptions& options, Progress& progress) {
  if (lfs.size() != mesh.num_vertices()) throw std::invalid_argument("segmentation: one lfs per vertex");
  const std::size_t n = mesh.num_triangles();
  progress.set_total_weight(10);
  progress.begin_stage("compatibility of triangle pairs", 8);
  const Compatibility compatibility(mesh, lfs, options);
  std::vector<std::vector<std::uint32_t>> incompatible(n);
  parallel_for(n, options.threads, [&](std::size_t a) {
    progress.throw_if_cancelled();
    incompatible[a] = compatibility.incompatible_with(static_cast<std::uint32_t>(a));
  }, progress);
  // Symmetric: a pair is incompatible when either triangle finds it so.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b : incompatible[a]) pairs.push_back({std::min(a, b), std::max(a, b)});
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<std::vector<std::uint32_t>> triangle_conflicts(n);
  for (const auto& [a, b] : pairs) {
    triangle_conflicts[a].push_back(b);
    triangle_conflicts[b].push_back(a);
  }
  progress.begin_stage("region merging", 2);
  Segmentation out;
  out.incompatible_pairs = pairs.size();
  detail::UnionFind regions(n);
  const auto& nb = compatibility.neighbours();
  // Regions grown breadth-first, each from the first triangle not yet taken: a triangle joins
  // when no triangle of the region is incompatible with it. Growth by rings keeps regions
  // compact (a thin plate's side is one region, its rim wrapped a little), where merging
  // single triangles in index order makes stripes along the mesh's order, and a stripe
  // narrower than a Voronoi cell folds its stitches.
  {
    std::vector<std::uint32_t> grown(n, kNone), refused(n, kNone), queue;
    for (std::uint32_t start = 0; start < n; ++start) {
      if (grown[start] != kNone) continue;
      grown[start] = start;
      queue.assign(1, start);
      for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::uint32_t u : nb[queue[q]]) {
          if (grown[u] != kNone || refused[u] == start) continue;
          bool fits = true;
          for (std::uint32_t b : triangle_conflicts[u]) fits = fits && grown[b] != start;
          if (!fits) {
            refused[u] = start;
            continue;
          }
          grown[u] = start;
          regions.unite(start, u);
          queue.push_back(u);
        }
    }
  }
  std::vector<std::vector<std::uint32_t>> conflicts(n);  // per region root
  for (std::uint32_t t = 0; t < n; ++t) {
    auto& list = conflicts[regions.find(t)];
    list.insert(list.end(), triangle_conflicts[t].begin(), triangle_conflicts[t].end());
  }
  auto compatible = [&](std::size_t ra, std::size_t rb) {
    // Scan the shorter list: a symmetric table holds every offending pair in both.
    const auto& list = conflicts[ra].size() <= conflicts[rb].size() ? conflicts[ra] : conflicts[rb];
    const std::size_t other = conflicts[ra].size() <= conflicts[rb].size() ? rb : ra;
    for (std::uint32_t t : list)
      if (regions.find(t) == other) return false;
    return true;
  };
  for (bool merged = true; merged;) {
    merged = false;
    ++out.merge_passes;
    progress.throw_if_cancelled();
    for (std::uint32_t t = 0; t < n; ++t)
      for (std::uint32_t u : nb[t]) {
        const std::size_t ra = regions.find(t), rb = regions.find(u);
        if (ra == rb || !compatible(ra, rb)) continue;
        regions.unite(ra, rb);
        const std::size_t root = regions.find(ra), gone = root == ra ? rb : ra;
        auto& keep = conflicts[root];
        auto& from = conflicts[gone];
        keep.insert(keep.end(), from.begin(), from.end());
        from.clear();
        from.shrink_to_fit();
        merged = true;
      }
  }
  // Boundaries smoothed: a triangle with two or three edges on another region joins it when it
  // is compatible with all of it (a triangle-wide notch in a boundary makes a cell meet the
  // boundary twice, and the stitch there folds).
  std::vector<std::size_t> root(n);
  for (std::uint32_t t = 0; t < n; ++t) root[t] = regions.find(t);
  for (int pass = 0; pass < 10; ++pass) {
    std::size_t moved = 0;
    for (std::uint32_t t = 0; t < n; ++t)
      for (int k = 0; k < 3; ++k) {
        const std::size_t r = root[nb[t][k]];
        if (r == root[t]) continue;
        int sides = 0;
        for (std::uint32_t u : nb[t]) sides += root[u] == r ? 1 : 0;
        if (sides < 2) continue;
        bool fits = true;
        for (std::uint32_t b : triangle_conflicts[t]) fits = fits && root[b] != r;
        if (!fits) continue;
        root[t] = r;
        ++moved;
        break;
      }
    out.smoothed_triangles += moved;
    if (moved == 0) break;
  }
  // Regions numbered by their first triangle.
  std::vector<std::uint32_t> label(n, UINT32_MAX);
  out.triangle_region.resize(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    if (label[root[t]] == UINT32_MAX) label[root[t]] = static_cast<std::uint32_t>(out.regions++);
    out.triangle_region[t] = label[root[t]];
  }
  return out;
}

}  // namespace um
