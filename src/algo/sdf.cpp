#include "algo/sdf.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <array>
#include <limits>
#include <utility>

#include "algo/detail/triangle_tree.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Undirected edges used by other than exactly two triangles: 0 for a closed surface.
std::size_t open_or_nonmanifold_edges(const SurfaceMesh& m) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  edges.reserve(3 * m.num_triangles());
  for (const auto& t : m.triangles())
    for (int e = 0; e < 3; ++e) edges.emplace_back(std::minmax(t[e], t[(e + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) ++bad;
    i = j;
  }
  return bad;
}

/// Sign of the 2-D orientation of (a, b, p) with p moved by (eps, eps^2), eps -> 0: never 0 for
/// a != b. Two triangles sharing the edge see it with opposite signs, so a perturbed point is
/// inside exactly one of them, and on no vertex or edge.
int perturbed_side(const K::Point_2& a, const K::Point_2& b, const K::Point_2& p) {
  const CGAL::Orientation o = CGAL::orientation(a, b, p);
  if (o != CGAL::COLLINEAR) return o == CGAL::LEFT_TURN ? 1 : -1;
  // orient(a, b, p') = orient(a, b, p) - (b.y - a.y) eps + (b.x - a.x) eps^2
  if (b.y() != a.y()) return b.y() > a.y() ? -1 : 1;
  if (b.x() != a.x()) return b.x() > a.x() ? 1 : -1;
  return 0;
}

struct GridTriangle {
  K::Point_3 a, b, c;
  K::Point_2 pa, pb, pc;  ///< the (y, z) projection
  std::int32_t object = 0;
  double xmin = 0, xmax = 0;
};

/// A bounding volume hierarchy over triangles for exact nearest-triangle queries: median splits
/// on the widest axis of the centroids (deterministic), up to 4 triangles a leaf, nearer child
/// first, and a hint (the answer for a neighbouring sample) that starts the search with a
/// small radius. CGAL's AABB tree answers the same query 4-6x slower here (measured on the
/// calibration dendrite); the answer does not depend on the hint beyond ties.
class NearestTriangleTree {
 public:
  struct Nearest {
    Vec3 point;
    std::uint32_t triangle = 0;
    double d2 = std::numeric_limits<double>::infinity();
  };

  explicit NearestTriangleTree(std::vector<std::array<Vec3, 3>> triangles) : tris_(std::move(triangles)) {
    order_.resize(tris_.size());
    for (std::uint32_t i = 0; i < order_.size(); ++i) order_[i] = i;
    centroids_.reserve(tris_.size());
    for (const auto& t : tris_) centroids_.push_back((1.0 / 3.0) * (t[0] + t[1] + t[2]));
    nodes_.reserve(2 * tris_.size() / kLeaf + 2);
    nodes_.emplace_back();
    build(0, 0, static_cast<std::uint32_t>(tris_.size()));
    // Triangles in leaf order, so a leaf's triangles are contiguous.
    std::vector<std::array<Vec3, 3>> sorted(tris_.size());
    for (std::size_t i = 0; i < order_.size(); ++i) sorted[i] = tris_[order_[i]];
    tris_.swap(sorted);
    std::vector<Vec3>().swap(centroids_);
  }

  Nearest nearest(const Vec3& q, const Nearest* hint) const {
    Nearest best;
    if (hint) {
      best.triangle = hint->triangle;
      best.point = closest(q, hint->triangle);
      best.d2 = d2(q, best.point);
    }
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (box_d2(n, q) >= best.d2) continue;
      if (n.count > 0) {
        for (std::uint32_t t = n.first; t < n.first + n.count; ++t) {
          const Vec3 c = closest(q, t);
          const double dd = d2(q, c);
          if (dd < best.d2) best = {c, t, dd};
        }
        continue;
      }
      const std::uint32_t a = n.first, b = n.first + 1;
      const double da = box_d2(nodes_[a], q), db = box_d2(nodes_[b], q);
      if (da <= db) {
        if (db < best.d2) stack[top++] = b;
        if (da < best.d2) stack[top++] = a;
      } else {
        if (da < best.d2) stack[top++] = a;
        if (db < best.d2) stack[top++] = b;
      }
    }
    return best;
  }
  /// The original index (input order) of a triangle the queries name.
  std::uint32_t original(std::uint32_t t) const { return order_[t]; }

 private:
  static constexpr std::uint32_t kLeaf = 4;
  struct Node {
    double lo[3], hi[3];
    std::uint32_t first = 0;  // leaf: first triangle; inner: first of two consecutive children
    std::uint32_t count = 0;  // leaf: triangles (> 0); inner: 0
  };
  static double d2(const Vec3& a, const Vec3& b) { return dot(a - b, a - b); }
  Vec3 closest(const Vec3& q, std::uint32_t t) const {
    return closest_point_on_triangle(q, tris_[t][0], tris_[t][1], tris_[t][2]);
  }
  static double box_d2(const Node& n, const Vec3& q) {
    const double p[3] = {q.x, q.y, q.z};
    double s = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = p[a] < n.lo[a] ? n.lo[a] - p[a] : p[a] > n.hi[a] ? p[a] - n.hi[a] : 0.0;
      s += d * d;
    }
    return s;
  }
  /// Fills node `slot` with the triangles order_[first, last) (the tree's nodes are made depth first,
  /// the two children of a node next to each other).
  void build(std::uint32_t slot, std::uint32_t first, std::uint32_t last) {
    Node n;
    for (int a = 0; a < 3; ++a) n.lo[a] = std::numeric_limits<double>::infinity(), n.hi[a] = -n.lo[a];
    Box3 cb;
    for (std::uint32_t i = first; i < last; ++i) {
      for (const Vec3& v : tris_[order_[i]]) {
        const double p[3] = {v.x, v.y, v.z};
        for (int a = 0; a < 3; ++a) n.lo[a] = std::min(n.lo[a], p[a]), n.hi[a] = std::max(n.hi[a], p[a]);
      }
      cb.extend(centroids_[order_[i]]);
    }
    if (last - first <= kLeaf) {
      n.first = first;
      n.count = last - first;
      nodes_[slot] = n;
      return;
    }
    const double ext[3] = {cb.hi.x - cb.lo.x, cb.hi.y - cb.lo.y, cb.hi.z - cb.lo.z};
    const int axis = ext[0] >= ext[1] && ext[0] >= ext[2] ? 0 : ext[1] >= ext[2] ? 1 : 2;
    const std::uint32_t mid = first + (last - first) / 2;
    auto key = [&](std::uint32_t t) {
      const Vec3& c = centroids_[t];
      return std::make_pair(axis == 0 ? c.x : axis == 1 ? c.y : c.z, t);
    };
    std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + last,
                     [&](std::uint32_t x, std::uint32_t y) { return key(x) < key(y); });
    n.first = static_cast<std::uint32_t>(nodes_.size());
    n.count = 0;
    nodes_[slot] = n;
    nodes_.emplace_back();
    nodes_.emplace_back();
    build(n.first, first, mid);
    build(n.first + 1, mid, last);
  }

  std::vector<std::array<Vec3, 3>> tris_;
  std::vector<std::uint32_t> order_;
  std::vector<Vec3> centroids_;
  std::vector<Node> nodes_;
};

}  // namespace

SdfResult signed_distance_volume(const std::vector<NamedMesh>& meshes, const SdfOptions& options,
                                 Progress& progress) {
  SdfResult result;
  if (!(options.spacing > 0) || !std::isfinite(options.spacing))
    throw InvalidInput("", 0, "the sample spacing must be a positive number", "give --spacing S in mesh units");

  // Objects, their closedness, and the default box.
  std::vector<const SurfaceMesh*> used;
  std::vector<std::int32_t> object_of_mesh;
  Box3 bounds;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const SurfaceMesh& mesh = meshes[m].mesh;
    if (mesh.num_triangles() == 0) {
      result.warnings.push_back("object " + meshes[m].name + " has no triangles and was left out of the field");
      continue;
    }
    if (const std::size_t bad = open_or_nonmanifold_edges(mesh))
      result.warnings.push_back("object " + meshes[m].name + " is not closed (" + std::to_string(bad) +
                                " edges not in exactly two triangles): its inside is taken from ray parity along x "
                                "and may be wrong; repair it first (ultramesh-cli repair)");
    used.push_back(&mesh);
    object_of_mesh.push_back(static_cast<std::int32_t>(m));
    for (const Vec3& p : mesh.positions()) bounds.extend(p);
  }
  if (used.empty()) throw InvalidInput("", 0, "no triangles to compute a distance to", "give closed surface meshes");

  const double s = options.spacing;
  Box3 box = bounds;
  if (options.box) {
    box = *options.box;
    if (box.empty() || !(box.hi.x >= box.lo.x && box.hi.y >= box.lo.y && box.hi.z >= box.lo.z))
      throw InvalidInput("", 0, "the box is empty", "give --box XMIN YMIN ZMIN XMAX YMAX ZMAX with each max >= min");
  } else {
    const double pad = options.padding >= 0 ? options.padding : 3 * s;
    box.lo = box.lo - Vec3{pad, pad, pad};
    box.hi = box.hi + Vec3{pad, pad, pad};
  }
  const double ext[3] = {box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z};
  double samples = 1;
  int n[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::floor(ext[a] / s) + 1;
    samples *= c;
    n[a] = c < 2e9 ? static_cast<int>(c) : 0;
  }
  if (samples > static_cast<double>(options.max_samples) || n[0] == 0 || n[1] == 0 || n[2] == 0)
    throw InvalidInput("", 0,
                       "a grid of " + std::to_string(static_cast<long long>(std::floor(ext[0] / s) + 1)) + " x " +
                           std::to_string(static_cast<long long>(std::floor(ext[1] / s) + 1)) + " x " +
                           std::to_string(static_cast<long long>(std::floor(ext[2] / s) + 1)) +
                           " samples is more than the limit of " + std::to_string(options.max_samples),
                       "use a larger --spacing or a smaller --box");

  ScalarVolume& vol = result.volume;
  vol.dims = {n[0], n[1], n[2]};
  vol.origin = box.lo;
  vol.spacing = {s, s, s};
  vol.field = "distance";
  const bool with_labels = options.labels && meshes.size() >= 2;
  for (const auto& m : meshes) vol.label_names.push_back(m.name);
  vol.values.assign(vol.num_samples(), 0.0f);
  if (with_labels) vol.labels.assign(vol.num_samples(), -1);
  else vol.label_names.clear();
  const int nx = n[0], ny = n[1], nz = n[2];
  auto coord = [&](int axis, int i) {
    const double o = axis == 0 ? vol.origin.x : axis == 1 ? vol.origin.y : vol.origin.z;
    return o + i * s;  // the one expression every test and query below uses
  };

  // --- index: the triangles, and per grid row the triangles whose (y, z) box it meets (CSR).
  const auto t_index = std::chrono::steady_clock::now();
  progress.begin_stage("signed distance: index", 0.05);
  std::vector<GridTriangle> tris;
  std::vector<std::int32_t> object_of_triangle;
  tris.reserve([&] { std::size_t n = 0; for (const SurfaceMesh* m : used) n += m->num_triangles(); return n; }());
  for (std::size_t u = 0; u < used.size(); ++u) {
    const auto& p = used[u]->positions();
    for (const auto& t : used[u]->triangles()) {
      GridTriangle g;
      const Vec3 a = p[t[0]], b = p[t[1]], c = p[t[2]];
      g.a = K::Point_3(a.x, a.y, a.z);
      g.b = K::Point_3(b.x, b.y, b.z);
      g.c = K::Point_3(c.x, c.y, c.z);
      g.pa = K::Point_2(a.y, a.z);
      g.pb = K::Point_2(b.y, b.z);
      g.pc = K::Point_2(c.y, c.z);
      g.object = static_cast<std::int32_t>(u);
      g.xmin = std::min({a.x, b.x, c.x});
      g.xmax = std::max({a.x, b.x, c.x});
      tris.push_back(g);
      object_of_triangle.push_back(object_of_mesh[u]);
    }
  }
  result.triangles = tris.size();
  std::vector<std::array<Vec3, 3>> corners;
  corners.reserve(tris.size());
  for (const GridTriangle& g : tris)
    corners.push_back({Vec3{g.a.x(), g.a.y(), g.a.z()}, Vec3{g.b.x(), g.b.y(), g.b.z()},
                       Vec3{g.c.x(), g.c.y(), g.c.z()}});
  const NearestTriangleTree tree(std::move(corners));
  const std::size_t rows = static_cast<std::size_t>(ny) * nz;
  auto row_range = [&](double lo, double hi, double o, int count, int& first, int& last) {
    first = std::max(0, static_cast<int>(std::ceil((lo - o) / s)) - 1);
    last = std::min(count - 1, static_cast<int>(std::floor((hi - o) / s)) + 1);
  };
  std::vector<std::uint32_t> row_start(rows + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    std::vector<std::uint32_t> row_tris;
    if (pass == 1) {
      for (std::size_t r = 0; r < rows; ++r) row_start[r + 1] += row_start[r];
      fill.assign(row_start.begin(), row_start.end() - 1);
      row_tris.resize(row_start[rows]);
    }
    for (std::uint32_t t = 0; t < tris.size(); ++t) {
      const GridTriangle& g = tris[t];
      int j0, j1, k0, k1;
      row_range(std::min({g.pa.x(), g.pb.x(), g.pc.x()}), std::max({g.pa.x(), g.pb.x(), g.pc.x()}), vol.origin.y, ny,
                j0, j1);
      row_range(std::min({g.pa.y(), g.pb.y(), g.pc.y()}), std::max({g.pa.y(), g.pb.y(), g.pc.y()}), vol.origin.z, nz,
                k0, k1);
      for (int k = k0; k <= k1; ++k)
        for (int j = j0; j <= j1; ++j) {
          const std::size_t r = static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * k;
          if (pass == 0) ++row_start[r + 1];
          else row_tris[fill[r]++] = t;
        }
    }
    if (pass == 1) {
      // --- sign: per row, where the line crosses each candidate triangle (exactly), then parity.
      result.seconds_index = seconds_since(t_index);
      const auto t_sign = std::chrono::steady_clock::now();
      progress.begin_stage("signed distance: inside test", 0.1);
      parallel_for(static_cast<std::size_t>(nz), options.threads, [&](std::size_t kk) {
        progress.throw_if_cancelled();
        const int k = static_cast<int>(kk);
        std::vector<std::pair<int, std::int32_t>> toggles;  // (first sample past the crossing, object)
        std::vector<char> inside_object(used.size(), 0);
        for (int j = 0; j < ny; ++j) {
          const std::size_t r = static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * k;
          if (row_start[r] == row_start[r + 1]) continue;
          const double y = coord(1, j), z = coord(2, k);
          const K::Point_2 p(y, z);
          toggles.clear();
          for (std::uint32_t e = row_start[r]; e < row_start[r + 1]; ++e) {
            const GridTriangle& g = tris[row_tris[e]];
            const int s0 = perturbed_side(g.pa, g.pb, p);
            if (s0 == 0 || perturbed_side(g.pb, g.pc, p) != s0 || perturbed_side(g.pc, g.pa, p) != s0) continue;
            // The line crosses the triangle's plane once; samples past it are those on the side
            // the normal's x component points to. Outside [xmin, xmax] that needs no test.
            const int i_lo = std::max(0, static_cast<int>(std::ceil((g.xmin - vol.origin.x) / s)) - 1);
            int i = i_lo;
            while (i < nx && coord(0, i) < g.xmin) ++i;
            while (i < nx && coord(0, i) <= g.xmax) {
              const CGAL::Orientation o = CGAL::orientation(g.a, g.b, g.c, K::Point_3(coord(0, i), y, z));
              if (o == CGAL::COPLANAR || (o == CGAL::POSITIVE) == (s0 > 0)) break;
              ++i;
            }
            if (i < nx) toggles.emplace_back(i, g.object);
          }
          if (toggles.empty()) continue;
          std::sort(toggles.begin(), toggles.end());
          std::size_t next = 0;
          int inside = 0;
          float* row = vol.values.data() + vol.index(0, j, k);
          for (int i = 0; i < nx; ++i) {
            while (next < toggles.size() && toggles[next].first == i) {
              char& f = inside_object[static_cast<std::size_t>(toggles[next].second)];
              f ^= 1;
              inside += f ? 1 : -1;
              ++next;
            }
            if (inside > 0) row[i] = -1.0f;  // marks the sign; the distance pass multiplies it in
            if (next == toggles.size() && inside == 0) break;
          }
          std::fill(inside_object.begin(), inside_object.end(), 0);
        }
      }, progress);
      result.seconds_sign = seconds_since(t_sign);
    }
  }

  // --- distance: the exact closest point for every sample, hinted by its neighbour on the row.
  const auto t_dist = std::chrono::steady_clock::now();
  progress.begin_stage("signed distance: distances", 0.85);
  parallel_for(static_cast<std::size_t>(nz), options.threads, [&](std::size_t kk) {
    progress.throw_if_cancelled();
    const int k = static_cast<int>(kk);
    NearestTriangleTree::Nearest hint;
    bool have_hint = false;
    for (int j = 0; j < ny; ++j) {
      const std::size_t base = vol.index(0, j, k);
      for (int i = 0; i < nx; ++i) {
        const Vec3 q{coord(0, i), coord(1, j), coord(2, k)};
        hint = tree.nearest(q, have_hint ? &hint : nullptr);
        have_hint = true;
        const double d = std::sqrt(hint.d2);
        float& v = vol.values[base + i];
        v = static_cast<float>(v < 0 ? -d : d);
        if (with_labels) vol.labels[base + i] = object_of_triangle[tree.original(hint.triangle)];
      }
    }
  }, progress);
  result.seconds_distance = seconds_since(t_dist);
  return result;
}

double hausdorff_distance(const SurfaceMesh& a, const SurfaceMesh& b) {
  if (a.num_triangles() == 0 || b.num_triangles() == 0) {
    if (a.num_triangles() == 0 && b.num_triangles() == 0) return 0;
    return std::numeric_limits<double>::infinity();
  }
  const detail::TriangleTree ta(a), tb(b);
  double d = 0;
  for (const Vec3& p : a.positions()) d = std::max(d, tb.distance(p));
  for (const Vec3& p : b.positions()) d = std::max(d, ta.distance(p));
  return d;
}

}  // namespace um
