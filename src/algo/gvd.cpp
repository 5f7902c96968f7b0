#include "algo/gvd.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <queue>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>

#include "core/errors.h"
#include "core/parallel.h"

namespace um {

namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;

template <int D>
using Coord = std::array<std::uint32_t, D>;
template <int D>
using Point = std::array<double, D>;
/// Morton (Z-order) code of a cell's low corner: D interleaved 30-bit coordinates.
template <int D>
using Morton = std::conditional_t<D == 2, std::uint64_t, unsigned __int128>;

constexpr int kMaxDepth = 30;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <int D>
double distance2(const Point<D>& a, const Point<D>& b) {
  double s = 0;
  for (int k = 0; k < D; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return s;
}

template <int D>
Morton<D> morton(const Coord<D>& c) {
  Morton<D> m = 0;
  for (int bit = kMaxDepth - 1; bit >= 0; --bit)
    for (int k = 0; k < D; ++k) m = (m << 1) | static_cast<Morton<D>>((c[k] >> bit) & 1u);
  return m;
}

/// A segment (2-D) or a triangle (3-D) of one object, with its bounding box.
template <int D>
struct Primitive {
  std::array<Point<D>, D> v;
  Point<D> lo, hi;
  std::int32_t object = -1;
};

template <int D>
Primitive<D> make_primitive(const std::array<Point<D>, D>& v, std::int32_t object) {
  Primitive<D> p;
  p.v = v;
  p.object = object;
  p.lo = p.hi = v[0];
  for (const auto& q : v)
    for (int k = 0; k < D; ++k) p.lo[k] = std::min(p.lo[k], q[k]), p.hi[k] = std::max(p.hi[k], q[k]);
  return p;
}

/// Whether the primitive meets the closed box [lo, hi] (exact predicates).
/// Whether the primitive's bounding box lies inside the box: then it meets the box (the quick
/// accept that spares the exact test near the root, where nearly every primitive is inside).
template <int D>
bool box_inside(const Primitive<D>& p, const Point<D>& lo, const Point<D>& hi) {
  for (int k = 0; k < D; ++k)
    if (p.lo[k] < lo[k] || p.hi[k] > hi[k]) return false;
  return true;
}

bool meets_box(const Primitive<2>& p, const Point<2>& lo, const Point<2>& hi) {
  for (int k = 0; k < 2; ++k)
    if (p.hi[k] < lo[k] || p.lo[k] > hi[k]) return false;
  if (box_inside<2>(p, lo, hi)) return true;
  const Epick::Iso_rectangle_2 box(Epick::Point_2(lo[0], lo[1]), Epick::Point_2(hi[0], hi[1]));
  return CGAL::do_intersect(box, Epick::Segment_2(Epick::Point_2(p.v[0][0], p.v[0][1]),
                                                  Epick::Point_2(p.v[1][0], p.v[1][1])));
}

bool meets_box(const Primitive<3>& p, const Point<3>& lo, const Point<3>& hi) {
  for (int k = 0; k < 3; ++k)
    if (p.hi[k] < lo[k] || p.lo[k] > hi[k]) return false;
  if (box_inside<3>(p, lo, hi)) return true;
  const CGAL::Bbox_3 box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
  auto pt = [&](int i) { return Epick::Point_3(p.v[i][0], p.v[i][1], p.v[i][2]); };
  return CGAL::do_intersect(Epick::Triangle_3(pt(0), pt(1), pt(2)), box);
}

Point<2> closest_on(const Primitive<2>& s, const Point<2>& q) {
  const double dx = s.v[1][0] - s.v[0][0], dy = s.v[1][1] - s.v[0][1];
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((q[0] - s.v[0][0]) * dx + (q[1] - s.v[0][1]) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return {s.v[0][0] + t * dx, s.v[0][1] + t * dy};
}

Point<3> closest_on(const Primitive<3>& t, const Point<3>& q) {
  auto v = [](const Point<3>& x) { return Vec3{x[0], x[1], x[2]}; };
  // A construction, not a decision: plain doubles (CGAL's projected point was five times slower).
  const Vec3 c = closest_point_on_triangle(v(q), v(t.v[0]), v(t.v[1]), v(t.v[2]));
  return {c.x, c.y, c.z};
}

template <int D>
Vec3 to_vec3(const Point<D>& p) {
  if constexpr (D == 2)
    return {p[0], p[1], 0.0};
  else
    return {p[0], p[1], p[2]};
}

/// Hash of a small array of integers (cell or face keys).
template <class A>
struct ArrayHash {
  std::size_t operator()(const A& a) const {
    std::size_t h = 1469598103934665603ull;
    for (auto x : a) h = (h ^ static_cast<std::size_t>(x)) * 1099511628211ull;
    return h;
  }
};

/// The octree, its distance field and the GVD, in D dimensions.
template <int D>
class Engine {
 public:
  static constexpr int kCorners = 1 << D;
  struct Leaf {
    Coord<D> lo{};
    std::uint8_t level = 0;
    bool unresolved = false;   ///< at the finest level with another object within one cell
    bool pending = false;      ///< while building: a subtree handed to a thread, spliced in later
    std::int32_t object = -1;  ///< -1 meets nothing, >= 0 the object it meets, -2 several
  };

  Engine(std::vector<Primitive<D>> primitives, const GvdOptions& options)
      : prims_(std::move(primitives)), options_(options) {
    if (!(options.max_depth >= 1 && options.max_depth <= kMaxDepth))
      throw InvalidInput("", 0, "the maximum depth must be between 1 and " + std::to_string(kMaxDepth),
                         "give --max-depth in that range");
    M_ = options.max_depth;
    Point<D> lo, hi;
    lo.fill(std::numeric_limits<double>::infinity());
    hi.fill(-std::numeric_limits<double>::infinity());
    for (const auto& p : prims_)
      for (int k = 0; k < D; ++k) lo[k] = std::min(lo[k], p.lo[k]), hi[k] = std::max(hi[k], p.hi[k]);
    double extent = 0;
    for (int k = 0; k < D; ++k) extent = std::max(extent, hi[k] - lo[k]);
    if (!(extent > 0)) extent = 1;
    const double margin = std::max(0.0, options.margin) * extent;
    // A root width of the extent plus margins, slightly enlarged so that no object touches
    // the root box (its vertices must be able to take any label).
    const double width = (extent + 2 * margin) * (1 + 1e-9) + 2e-3 * extent + 1e-300;
    // The root is shifted off the objects' centre by an irrational fraction of its width
    // (different per axis), so that symmetric inputs do not put octree vertices exactly on
    // their bisectors, where a tie would leave a facet lying in an octree face, unoriented.
    const double shift[3] = {0.41421356237 * 1e-3, 0.73205080757 * 1e-3, 0.23606797750 * 1e-3};
    for (int k = 0; k < D; ++k) origin_[k] = 0.5 * (lo[k] + hi[k]) - 0.5 * width + shift[k] * extent;
    unit_ = width / static_cast<double>(1u << M_);
  }

  void run(Progress& progress, GvdStatistics& stats) {
    stats.dimension = D;
    auto t0 = std::chrono::steady_clock::now();
    build_bvh();
    build_octree(progress);
    stats.seconds_octree = seconds_since(t0);
    for (int round = 0;; ++round) {
      t0 = std::chrono::steady_clock::now();
      compute_distances(progress);
      (round == 0 ? stats.seconds_distance : stats.seconds_refinement) += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
      std::vector<std::uint32_t> to_split = unseparated_leaves();
      building_ = false;  // this pass only finds the ambiguous faces
      extract_surface(progress, &to_split);
      stats.seconds_refinement += seconds_since(t0);
      std::sort(to_split.begin(), to_split.end());
      to_split.erase(std::unique(to_split.begin(), to_split.end()), to_split.end());
      to_split.erase(std::remove_if(to_split.begin(), to_split.end(), [&](std::uint32_t l) { return leaves_[l].level >= M_; }),
                     to_split.end());
      if (to_split.empty() || round >= options_.max_refinement_rounds) break;
      if (leaves_.size() + to_split.size() * (kCorners - 1) > options_.max_leaves / 2) {
        stats.refinement_stopped_at_budget = true;
        break;
      }
      t0 = std::chrono::steady_clock::now();
      refine(to_split, progress);
      stats.seconds_refinement += seconds_since(t0);
      ++stats.refinement_rounds;
    }
    t0 = std::chrono::steady_clock::now();
    building_ = true;
    std::vector<std::uint32_t> unused;
    extract_surface(progress, &unused);
    stats.seconds_surface = seconds_since(t0);
    // Final figures.
    stats.leaves = leaves_.size();
    stats.vertices = vertex_keys_.size();
    stats.closest_points = closest_.size();
    stats.unresolved_leaves = unresolved_;
    stats.unseparated_leaves = unseparated_leaves().size();
    stats.ambiguous_faces = ambiguous_faces_;
    stats.nonempty_leaves = 0;
    int depth = 0;
    for (const Leaf& l : leaves_) {
      depth = std::max<int>(depth, l.level);
      stats.nonempty_leaves += l.object != -1;
    }
    stats.depth_reached = depth;
    const double per_axis = std::ldexp(1.0, depth);
    const double uniform = std::pow(per_axis, D);
    stats.uniform_cells = uniform >= static_cast<double>(std::numeric_limits<std::size_t>::max())
                              ? std::numeric_limits<std::size_t>::max()
                              : static_cast<std::size_t>(uniform);
    stats.memory_bytes = leaves_.size() * (sizeof(Leaf) + sizeof(Morton<D>)) +
                         leaf_prims_.size() * sizeof(std::uint32_t) + leaf_prim_offset_.size() * sizeof(std::uint32_t) +
                         vertex_keys_.size() * sizeof(Coord<D>) + vertex_hash_.size() * sizeof(std::uint32_t) +
                         corners_.size() * sizeof(std::uint32_t) +
                         orthants_.size() * sizeof(std::int32_t) + boundary_offset_.size() * sizeof(std::uint32_t) +
                         boundary_.size() * sizeof(std::uint32_t) +
                         vertex_point_.size() * (sizeof(std::int32_t) + sizeof(double)) +
                         closest_.size() * (sizeof(Point<D>) + sizeof(std::int32_t));
  }

  // ---- results --------------------------------------------------------------------------
  std::vector<Vec3> points;
  std::vector<GvdFacet> facets;

  std::vector<GvdDiagram::LeafBox> leaf_boxes() const {
    std::vector<GvdDiagram::LeafBox> out;
    out.reserve(leaves_.size());
    for (const Leaf& l : leaves_) {
      Coord<D> hi = l.lo;
      for (int k = 0; k < D; ++k) hi[k] += width_of(l.level);
      out.push_back({to_vec3<D>(position(l.lo)), to_vec3<D>(position(hi)), l.object < 0 ? -1 : l.object});
    }
    return out;
  }

  std::vector<GvdDiagram::Sample> samples() const {
    std::vector<GvdDiagram::Sample> out(vertex_keys_.size());
    for (std::size_t v = 0; v < out.size(); ++v) {
      out[v].position = to_vec3<D>(position(vertex_keys_[v]));
      out[v].distance = std::sqrt(vertex_dist2_[v]);
      out[v].object = vertex_label(static_cast<std::uint32_t>(v));
    }
    return out;
  }

  GvdQuery query(Vec3 q3) const {
    GvdQuery r;
    Point<D> q;
    q[0] = q3.x, q[1] = q3.y;
    if constexpr (D == 3) q[2] = q3.z;
    Coord<D> voxel;
    const double n = static_cast<double>(1u << M_);
    for (int k = 0; k < D; ++k) {
      const double c = (q[k] - origin_[k]) / unit_;
      if (!(c >= 0 && c <= n)) return r;
      voxel[k] = static_cast<std::uint32_t>(std::min(std::floor(c), n - 1));
    }
    const std::int32_t leaf = locate(voxel);
    if (leaf < 0) return r;
    r.leaf_width = unit_ * width_of(leaves_[leaf].level);
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t i = boundary_offset_[leaf]; i < boundary_offset_[leaf + 1]; ++i) {
      const std::int32_t p = vertex_point_[boundary_[i]];
      if (p < 0) continue;
      const double d = distance2<D>(q, closest_[p]);
      if (d < best) best = d, r.object = closest_object_[p], r.closest = to_vec3<D>(closest_[p]);
    }
    for (std::uint32_t i = leaf_prim_offset_[leaf]; i < leaf_prim_offset_[leaf + 1]; ++i) {
      const Primitive<D>& prim = prims_[leaf_prims_[i]];
      const Point<D> c = closest_on(prim, q);
      const double d = distance2<D>(q, c);
      if (d < best) best = d, r.object = prim.object, r.closest = to_vec3<D>(c);
    }
    r.inside = r.object >= 0;
    r.distance = std::sqrt(best);
    return r;
  }

 private:
  std::vector<Primitive<D>> prims_;
  GvdOptions options_;
  int M_ = 0;
  Point<D> origin_{};
  double unit_ = 1;

  std::vector<Leaf> leaves_;              // in Morton order
  std::vector<Morton<D>> codes_;          // of the leaves' low corners
  std::vector<std::uint32_t> leaf_prim_offset_, leaf_prims_;  // primitives meeting each leaf
  std::vector<Coord<D>> vertex_keys_;
  static constexpr std::uint32_t kNoVertex = 0xffffffffu;
  // The previous round's vertices and exact closest points, and which leaves a refinement made.
  std::vector<char> fresh_leaf_;
  std::vector<Coord<D>> previous_keys_;
  std::vector<std::uint32_t> previous_hash_;
  std::vector<Point<D>> previous_own_;
  std::vector<std::int32_t> previous_own_object_;
  std::vector<double> previous_own_dist2_;
  std::int32_t previous_vertex(const Coord<D>& c) const {
    if (previous_hash_.empty()) return -1;
    const std::size_t mask = previous_hash_.size() - 1;
    for (std::size_t slot = key_hash(c) & mask;; slot = (slot + 1) & mask) {
      const std::uint32_t id = previous_hash_[slot];
      if (id == kNoVertex) return -1;
      if (previous_keys_[id] == c) return static_cast<std::int32_t>(id);
    }
  }
  std::vector<std::uint32_t> vertex_hash_;  // open addressing, at most half full: vertex ids by key

  static std::size_t key_hash(const Coord<D>& c) {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < D; ++k) {
      h ^= c[k] + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      h *= 0xbf58476d1ce4e5b9ull;
      h ^= h >> 31;
    }
    return static_cast<std::size_t>(h);
  }
  std::uint32_t insert_vertex(const Coord<D>& c) {
    const std::int32_t found = vertex_id(c);
    if (found >= 0) return static_cast<std::uint32_t>(found);
    const auto id = static_cast<std::uint32_t>(vertex_keys_.size());
    vertex_keys_.push_back(c);
    if (2 * vertex_keys_.size() > vertex_hash_.size()) {
      vertex_hash_.assign(vertex_hash_.size() * 2, kNoVertex);
      for (std::uint32_t v = 0; v < vertex_keys_.size(); ++v) place(v);
    } else {
      place(id);
    }
    return id;
  }
  void place(std::uint32_t v) {
    const std::size_t mask = vertex_hash_.size() - 1;
    std::size_t slot = key_hash(vertex_keys_[v]) & mask;
    while (vertex_hash_[slot] != kNoVertex) slot = (slot + 1) & mask;
    vertex_hash_[slot] = v;
  }
  std::vector<std::uint32_t> corners_;    // kCorners vertex ids per leaf
  std::vector<std::int32_t> orthants_;    // kCorners leaf ids per vertex (-1: outside the root)
  std::vector<std::uint32_t> boundary_offset_, boundary_;  // vertices on each leaf's boundary
  std::vector<std::int32_t> vertex_point_;  // closest point per vertex (-1: none yet)
  std::vector<double> vertex_dist2_;
  std::vector<Point<D>> closest_;
  std::vector<std::int32_t> closest_object_;
  std::size_t unresolved_ = 0, ambiguous_faces_ = 0;
  // Primitives' bounding-volume hierarchy, for the candidates of a cell refined later.
  struct BvhNode {
    Point<D> lo, hi;
    std::uint32_t first = 0, count = 0;  // a leaf's range in bvh_order_
    std::int32_t left = -1, right = -1;
    std::int32_t object = -2;  ///< the one object of all its primitives, or -2 for several
  };
  std::vector<BvhNode> bvh_;
  mutable std::atomic<std::size_t> built_leaves_{0};  // leaves made by the build, on all threads
  std::vector<std::uint32_t> bvh_order_;

  void build_bvh() {
    bvh_order_.resize(prims_.size());
    for (std::size_t i = 0; i < prims_.size(); ++i) bvh_order_[i] = static_cast<std::uint32_t>(i);
    bvh_.clear();
    bvh_build(0, static_cast<std::uint32_t>(prims_.size()));
  }
  std::int32_t bvh_build(std::uint32_t first, std::uint32_t last) {
    BvhNode node;
    node.lo = prims_[bvh_order_[first]].lo, node.hi = prims_[bvh_order_[first]].hi;
    for (std::uint32_t i = first; i < last; ++i)
      for (int k = 0; k < D; ++k)
        node.lo[k] = std::min(node.lo[k], prims_[bvh_order_[i]].lo[k]), node.hi[k] = std::max(node.hi[k], prims_[bvh_order_[i]].hi[k]);
    node.object = prims_[bvh_order_[first]].object;
    for (std::uint32_t i = first; i < last; ++i)
      if (prims_[bvh_order_[i]].object != node.object) node.object = -2;
    const auto id = static_cast<std::int32_t>(bvh_.size());
    bvh_.push_back(node);
    if (last - first <= 8) {
      bvh_[id].first = first, bvh_[id].count = last - first;
      return id;
    }
    int axis = 0;
    for (int k = 1; k < D; ++k)
      if (node.hi[k] - node.lo[k] > node.hi[axis] - node.lo[axis]) axis = k;
    const std::uint32_t mid = first + (last - first) / 2;
    std::nth_element(bvh_order_.begin() + first, bvh_order_.begin() + mid, bvh_order_.begin() + last,
                     [&](std::uint32_t a, std::uint32_t b) {
                       const double ca = prims_[a].lo[axis] + prims_[a].hi[axis], cb = prims_[b].lo[axis] + prims_[b].hi[axis];
                       return ca < cb || (ca == cb && a < b);
                     });
    const std::int32_t left = bvh_build(first, mid), right = bvh_build(mid, last);
    bvh_[id].left = left, bvh_[id].right = right;
    return id;
  }
  /// Whether primitives of two different objects meet the closed box [lo, hi] (exact), given
  /// `known`, an object known to meet it, or -1. Subtrees of the known object alone are skipped,
  /// and the search stops at the second object: a cell of one object costs the other objects'
  /// primitives near it, not all the primitives near it.
  bool two_objects_meet(const Point<D>& lo, const Point<D>& hi, std::int32_t known) const {
    if (bvh_.empty()) return false;
    std::int32_t first = known;
    std::array<std::int32_t, 128> stack;  // the median-split hierarchy is at most 33 deep
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const BvhNode& n = bvh_[stack[--top]];
      if (n.object >= 0 && n.object == first) continue;
      bool overlaps = true;
      for (int k = 0; k < D; ++k) overlaps = overlaps && n.lo[k] <= hi[k] && lo[k] <= n.hi[k];
      if (!overlaps) continue;
      if (n.left >= 0) {
        stack[top++] = n.left, stack[top++] = n.right;
        continue;
      }
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const Primitive<D>& p = prims_[bvh_order_[i]];
        if (p.object == first || !meets_box(p, lo, hi)) continue;
        if (first >= 0) return true;
        first = p.object;
      }
    }
    return false;
  }

  /// Primitives whose bounding boxes meet the box (unordered).
  void bvh_query(const Point<D>& lo, const Point<D>& hi, std::vector<std::uint32_t>& out) const {
    if (bvh_.empty()) return;
    std::vector<std::int32_t> stack{0};
    while (!stack.empty()) {
      const BvhNode& n = bvh_[stack.back()];
      stack.pop_back();
      bool overlaps = true;
      for (int k = 0; k < D; ++k) overlaps = overlaps && n.lo[k] <= hi[k] && lo[k] <= n.hi[k];
      if (!overlaps) continue;
      if (n.left < 0) {
        for (std::uint32_t i = n.first; i < n.first + n.count; ++i) out.push_back(bvh_order_[i]);
      } else {
        stack.push_back(n.left), stack.push_back(n.right);
      }
    }
  }

  std::uint32_t width_of(int level) const { return 1u << (M_ - level); }
  Point<D> position(const Coord<D>& c) const {
    Point<D> p;
    for (int k = 0; k < D; ++k) p[k] = origin_[k] + unit_ * static_cast<double>(c[k]);
    return p;
  }
  std::int32_t vertex_id(const Coord<D>& c) const {
    const std::size_t mask = vertex_hash_.size() - 1;
    for (std::size_t slot = key_hash(c) & mask;; slot = (slot + 1) & mask) {
      const std::uint32_t id = vertex_hash_[slot];
      if (id == kNoVertex) return -1;
      if (vertex_keys_[id] == c) return static_cast<std::int32_t>(id);
    }
  }
  /// The leaf containing the finest-level voxel with low corner `voxel`.
  std::int32_t locate(const Coord<D>& voxel) const {
    auto it = std::upper_bound(codes_.begin(), codes_.end(), morton<D>(voxel));
    if (it == codes_.begin()) return -1;
    return static_cast<std::int32_t>(it - codes_.begin()) - 1;
  }
  std::int32_t vertex_label(std::uint32_t v) const {
    const std::int32_t p = vertex_point_[v];
    return p < 0 ? -1 : closest_object_[p];
  }

  // ---- 1. octree ---------------------------------------------------------------------------
  struct Subtree {
    std::vector<Leaf> leaves;
    std::vector<std::vector<std::uint32_t>> prims;
  };

  /// A cell whose subtree is built on its own (by one thread of build_octree).
  struct Task {
    Coord<D> lo;
    int level;
    std::vector<std::uint32_t> candidates;
  };

  /// The closed box of the cell at `lo` of width `w`, dilated by `grow` cell widths on each side
  /// (the same arithmetic wherever a cell's box is needed, so that decisions agree).
  void cell_box(const Coord<D>& lo, std::uint32_t w, double grow, Point<D>& blo, Point<D>& bhi) const {
    for (int k = 0; k < D; ++k) {
      blo[k] = origin_[k] + unit_ * (static_cast<double>(lo[k]) - grow * w);
      bhi[k] = origin_[k] + unit_ * (static_cast<double>(lo[k]) + (1.0 + grow) * w);
    }
  }

  /// The primitives among `candidates` that meet the closed box [lo, hi], in their order.
  std::vector<std::uint32_t> meeting(const std::vector<std::uint32_t>& candidates, const Point<D>& lo,
                                     const Point<D>& hi) const {
    std::vector<std::uint32_t> out;
    for (std::uint32_t p : candidates)
      if (meets_box(prims_[p], lo, hi)) out.push_back(p);
    return out;
  }

  /// Builds the subtree of the cell at `lo`, `level` into `out` (leaves in Morton order);
  /// `candidates` are exactly the primitives that meet the cell's closed box.
  /// With `tasks`, a cell reached at `hand_out_level` is not built but left as a pending leaf and
  /// listed in `tasks`.
  void subdivide(const Coord<D>& lo, int level, const std::vector<std::uint32_t>& candidates, Subtree& out,
                 const Progress& progress, bool forced = false, std::vector<Task>* tasks = nullptr,
                 int hand_out_level = -1) const {
    if (tasks && level == hand_out_level) {
      Leaf pending;
      pending.lo = lo;
      pending.level = static_cast<std::uint8_t>(level);
      pending.pending = true;
      out.leaves.push_back(pending);
      out.prims.emplace_back();
      tasks->push_back({lo, level, candidates});
      return;
    }
    if ((out.leaves.size() & 1023u) == 0) progress.throw_if_cancelled();
    const std::uint32_t w = width_of(level);
    // Whether two objects meet the cell's box dilated by its width: among the candidates (those
    // meeting the cell itself), else through the hierarchy.
    const std::int32_t first = candidates.empty() ? -1 : prims_[candidates.front()].object;
    bool several = false;
    for (std::uint32_t p : candidates)
      if (prims_[p].object != first) {
        several = true;
        break;
      }
    const bool split_anyway = forced && level < M_;
    if (!several && !split_anyway) {
      Point<D> dlo, dhi;
      cell_box(lo, w, 1.0, dlo, dhi);
      several = two_objects_meet(dlo, dhi, first);
    }
    Leaf leaf;
    leaf.lo = lo;
    leaf.level = static_cast<std::uint8_t>(level);
    if ((several || forced) && level < M_) {
      // Each candidate's bounding box is read once and sorted into the children it may meet; the
      // exact test runs only where it neither misses a child's box nor lies inside it.
      const std::uint32_t h = w / 2;
      std::array<Coord<D>, kCorners> child;
      std::array<Point<D>, kCorners> clo, chi;
      std::array<std::vector<std::uint32_t>, kCorners> near;
      for (int c = 0; c < kCorners; ++c) {
        child[c] = lo;
        for (int k = 0; k < D; ++k)
          if ((c >> (D - 1 - k)) & 1) child[c][k] += h;  // Morton order of the children
        cell_box(child[c], h, 0.0, clo[c], chi[c]);
      }
      for (std::uint32_t p : candidates) {
        const Primitive<D>& prim = prims_[p];
        for (int c = 0; c < kCorners; ++c) {
          bool overlaps = true, inside = true;
          for (int k = 0; k < D; ++k) {
            overlaps = overlaps && prim.hi[k] >= clo[c][k] && prim.lo[k] <= chi[c][k];
            inside = inside && prim.lo[k] >= clo[c][k] && prim.hi[k] <= chi[c][k];
          }
          if (overlaps && (inside || meets_box(prim, clo[c], chi[c]))) near[c].push_back(p);
        }
      }
      for (int c = 0; c < kCorners; ++c) subdivide(child[c], level + 1, near[c], out, progress, false, tasks, hand_out_level);
      return;
    }
    std::vector<std::uint32_t> inside = candidates;
    for (std::uint32_t p : inside) {
      const std::int32_t o = prims_[p].object;
      leaf.object = leaf.object == -1 ? o : (leaf.object == o ? o : -2);
    }
    leaf.unresolved = several;  // at the finest level, another object within one cell
    if (built_leaves_.fetch_add(1, std::memory_order_relaxed) + 1 > options_.max_leaves)
      throw InvalidInput("", 0,
                         "the octree passed " + std::to_string(options_.max_leaves) + " leaves at depth " +
                             std::to_string(level) + " of " + std::to_string(M_) +
                             ": the octree is finest wherever two objects come within a cell of each other, and "
                             "here that is too much of the volume (objects that touch or overlap, followed to the "
                             "maximum depth along every contact, or a dense forest at this depth)",
                         "separate touching objects first (reconstruct --delta D --curate --separate; for sections, "
                         "curate), or lower --max-depth, or raise --max-leaves (about 500 bytes a leaf)");
    out.leaves.push_back(leaf);
    out.prims.push_back(std::move(inside));
  }

  void build_octree(Progress& progress) {
    progress.begin_stage("octree", 0.3);
    std::vector<std::uint32_t> all(prims_.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
    // The top of the tree is built here; the cells it reaches at hand_out_level (up to 64) are
    // independent subtrees, built on the cores in any order and spliced back in Morton order:
    // the same octree on any number of threads.
    built_leaves_ = 0;
    const int hand_out_level = std::min(M_, D == 3 ? 2 : 3);
    std::vector<Task> tasks;
    Subtree top;
    Point<D> rlo, rhi;
    cell_box(Coord<D>{}, width_of(0), 0.0, rlo, rhi);
    subdivide(Coord<D>{}, 0, meeting(all, rlo, rhi), top, progress, true, &tasks, hand_out_level);
    std::vector<Subtree> parts(tasks.size());
    parallel_for(
        tasks.size(), 0,
        [&](std::size_t k) { subdivide(tasks[k].lo, tasks[k].level, tasks[k].candidates, parts[k], progress); },
        progress);
    leaves_.clear();
    std::vector<std::vector<std::uint32_t>> prims;
    std::size_t next = 0;
    for (std::size_t i = 0; i < top.leaves.size(); ++i) {
      if (!top.leaves[i].pending) {
        leaves_.push_back(top.leaves[i]);
        prims.push_back(std::move(top.prims[i]));
        continue;
      }
      Subtree& part = parts[next++];
      leaves_.insert(leaves_.end(), part.leaves.begin(), part.leaves.end());
      for (auto& p : part.prims) prims.push_back(std::move(p));
    }
    set_leaf_primitives(prims);
    index_octree();
    progress.advance(1.0);
  }

  void set_leaf_primitives(const std::vector<std::vector<std::uint32_t>>& prims) {
    leaf_prim_offset_.assign(1, 0);
    leaf_prims_.clear();
    for (const auto& p : prims) {
      leaf_prims_.insert(leaf_prims_.end(), p.begin(), p.end());
      leaf_prim_offset_.push_back(static_cast<std::uint32_t>(leaf_prims_.size()));
    }
    unresolved_ = 0;
    for (const Leaf& l : leaves_) unresolved_ += l.unresolved;
  }

  /// Subdivides the given leaves (sorted indices) once more and on by the predicate, in place:
  /// the octree a rebuild with these cells forced would give, at the cost of these cells only.
  void refine(const std::vector<std::uint32_t>& split, Progress& progress) {
    progress.begin_stage("refining", 0.1);
    built_leaves_ = leaves_.size() - split.size();
    std::vector<Subtree> parts(split.size());
    parallel_for(
        split.size(), 0,
        [&](std::size_t k) {
          const Leaf& leaf = leaves_[split[k]];
          Point<D> dlo, dhi;
          cell_box(leaf.lo, width_of(leaf.level), 0.0, dlo, dhi);
          std::vector<std::uint32_t> candidates;
          bvh_query(dlo, dhi, candidates);
          std::sort(candidates.begin(), candidates.end());  // the order the initial build uses
          subdivide(leaf.lo, leaf.level, meeting(candidates, dlo, dhi), parts[k], progress, true);
        },
        progress);
    std::vector<Leaf> leaves;
    std::vector<std::vector<std::uint32_t>> prims;
    std::vector<char> fresh;
    std::size_t next = 0;
    for (std::size_t l = 0; l < leaves_.size(); ++l) {
      if (next < split.size() && split[next] == l) {
        Subtree& part = parts[next++];
        fresh.insert(fresh.end(), part.leaves.size(), 1);
        leaves.insert(leaves.end(), part.leaves.begin(), part.leaves.end());
        for (auto& p : part.prims) prims.push_back(std::move(p));
        continue;
      }
      fresh.push_back(0);
      leaves.push_back(leaves_[l]);
      prims.emplace_back(leaf_prims_.begin() + leaf_prim_offset_[l], leaf_prims_.begin() + leaf_prim_offset_[l + 1]);
    }
    leaves_ = std::move(leaves);
    fresh_leaf_ = std::move(fresh);
    previous_keys_ = std::move(vertex_keys_);
    previous_hash_ = std::move(vertex_hash_);
    set_leaf_primitives(prims);
    index_octree();
    progress.advance(1.0);
  }

  /// Morton codes, vertices, corners, orthants and boundary lists of the current leaves.
  void index_octree() {
    codes_.resize(leaves_.size());
    for (std::size_t i = 0; i < leaves_.size(); ++i) codes_[i] = morton<D>(leaves_[i].lo);
    // Vertices: every leaf corner, numbered in the order the leaves (in Morton order) first
    // reach them, found through an open-addressing hash of their keys.
    vertex_keys_.clear();
    vertex_hash_.assign(std::size_t{1} << 10, kNoVertex);
    corners_.resize(leaves_.size() * kCorners);
    for (std::size_t i = 0; i < leaves_.size(); ++i)
      for (int c = 0; c < kCorners; ++c) corners_[i * kCorners + c] = insert_vertex(corner_of(leaves_[i], c));
    orthants_.assign(vertex_keys_.size() * kCorners, -1);
    for (std::size_t i = 0; i < leaves_.size(); ++i)
      for (int c = 0; c < kCorners; ++c) {
        // The leaf lies on the + side of its corner c along axis k where c's bit k is 0.
        const std::uint32_t v = corners_[i * kCorners + c];
        orthants_[static_cast<std::size_t>(v) * kCorners + (kCorners - 1 - c)] = static_cast<std::int32_t>(i);
      }
    // Orthants not filled by a corner: the vertex hangs on a coarser leaf's face or edge.
    const std::uint32_t n = 1u << M_;
    for (std::size_t v = 0; v < vertex_keys_.size(); ++v)
      for (int o = 0; o < kCorners; ++o) {
        std::int32_t& slot = orthants_[v * kCorners + o];
        if (slot >= 0) continue;
        Coord<D> voxel = vertex_keys_[v];
        bool in = true;
        for (int k = 0; k < D; ++k) {
          const bool plus = (o >> (D - 1 - k)) & 1;
          if (plus) {
            in = in && voxel[k] < n;
          } else if (voxel[k] == 0) {
            in = false;
          } else {
            --voxel[k];
          }
        }
        if (in) slot = locate(voxel);
      }
    // Each leaf's boundary vertices (corners and hanging vertices), from the orthants.
    std::vector<std::uint32_t> count(leaves_.size() + 1, 0);
    auto each_leaf_of = [&](std::size_t v, auto&& fn) {
      for (int o = 0; o < kCorners; ++o) {
        const std::int32_t l = orthants_[v * kCorners + o];
        if (l < 0) continue;
        bool seen = false;
        for (int p = 0; p < o; ++p) seen = seen || orthants_[v * kCorners + p] == l;
        if (!seen) fn(static_cast<std::uint32_t>(l));
      }
    };
    for (std::size_t v = 0; v < vertex_keys_.size(); ++v) each_leaf_of(v, [&](std::uint32_t l) { ++count[l + 1]; });
    for (std::size_t i = 1; i < count.size(); ++i) count[i] += count[i - 1];
    boundary_offset_ = count;
    boundary_.resize(count.back());
    for (std::size_t v = 0; v < vertex_keys_.size(); ++v)
      each_leaf_of(v, [&](std::uint32_t l) { boundary_[count[l]++] = static_cast<std::uint32_t>(v); });
  }

  Coord<D> corner_of(const Leaf& l, int c) const {
    Coord<D> p = l.lo;
    const std::uint32_t w = width_of(l.level);
    for (int k = 0; k < D; ++k)
      if ((c >> (D - 1 - k)) & 1) p[k] += w;
    return p;
  }

  // ---- 2. distance transform -------------------------------------------------------------
  /// Exact closest point of vertex v on the primitives of its non-empty orthant leaves (or the
  /// previous round's, when none of those leaves is new).
  void closest_of_vertex(std::size_t v, std::vector<Point<D>>& own, std::vector<std::int32_t>& own_object) {
    const Point<D> q = position(vertex_keys_[v]);
    if (!fresh_leaf_.empty()) {
      bool touched = false;
      for (int o = 0; o < kCorners && !touched; ++o) {
        const std::int32_t l = orthants_[v * kCorners + o];
        touched = l >= 0 && fresh_leaf_[l];
      }
      const std::int32_t old = touched ? -1 : previous_vertex(vertex_keys_[v]);
      if (old >= 0) {
        vertex_dist2_[v] = previous_own_dist2_[old], own[v] = previous_own_[old], own_object[v] = previous_own_object_[old];
        return;
      }
    }
    for (int o = 0; o < kCorners; ++o) {
      const std::int32_t l = orthants_[v * kCorners + o];
      if (l < 0 || leaves_[l].object == -1) continue;
      for (std::uint32_t i = leaf_prim_offset_[l]; i < leaf_prim_offset_[l + 1]; ++i) {
        const Primitive<D>& p = prims_[leaf_prims_[i]];
        const Point<D> c = closest_on(p, q);
        const double d = distance2<D>(q, c);
        if (d < vertex_dist2_[v]) vertex_dist2_[v] = d, own[v] = c, own_object[v] = p.object;
      }
    }
  }

  void compute_distances(Progress& progress) {
    progress.begin_stage("distance transform", 0.4);
    const std::size_t nv = vertex_keys_.size();
    vertex_point_.assign(nv, -1);
    vertex_dist2_.assign(nv, std::numeric_limits<double>::infinity());
    std::vector<Point<D>> own(nv);
    std::vector<std::int32_t> own_object(nv, -1);
    // Exact closest points of non-empty vertices: over the primitives of their incident
    // leaves. Per vertex, so the loop runs on both cores with no shared writes. After a
    // refinement, a vertex none of whose leaves is new keeps what it had (the same leaves, the
    // same primitives, the same result).
    // In blocks of vertices: one progress step (a lock) per block, not per vertex.
    constexpr std::size_t kBlock = 2048;
    parallel_for(
        (nv + kBlock - 1) / kBlock, 0,
        [&](std::size_t block) {
          for (std::size_t v = block * kBlock; v < std::min(nv, (block + 1) * kBlock); ++v) closest_of_vertex(v, own, own_object);
        },
        progress);
    previous_own_ = own, previous_own_object_ = own_object, previous_own_dist2_ = vertex_dist2_;
    closest_.clear();
    closest_object_.clear();
    using Entry = std::pair<double, std::uint32_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> front;
    for (std::size_t v = 0; v < nv; ++v)
      if (own_object[v] >= 0) {
        vertex_point_[v] = static_cast<std::int32_t>(closest_.size());
        closest_.push_back(own[v]);
        closest_object_.push_back(own_object[v]);
        front.push({vertex_dist2_[v], static_cast<std::uint32_t>(v)});
      }
    // Wavefront: the vertex nearest its closest point pushes that point to the corners of
    // its incident leaves.
    std::size_t popped = 0;
    while (!front.empty()) {
      const auto [d, v] = front.top();
      front.pop();
      if (d != vertex_dist2_[v]) continue;
      if ((++popped & 4095u) == 0) progress.throw_if_cancelled();
      const Point<D>& c = closest_[vertex_point_[v]];
      for (int o = 0; o < kCorners; ++o) {
        const std::int32_t l = orthants_[static_cast<std::size_t>(v) * kCorners + o];
        if (l < 0) continue;
        for (int k = 0; k < kCorners; ++k) {
          const std::uint32_t a = corners_[static_cast<std::size_t>(l) * kCorners + k];
          if (a == v) continue;
          const double da = distance2<D>(position(vertex_keys_[a]), c);
          if (da < vertex_dist2_[a]) {
            vertex_dist2_[a] = da;
            vertex_point_[a] = vertex_point_[v];
            front.push({da, a});
          }
        }
      }
    }
    progress.advance(1.0);
  }

  // ---- 3. separation -----------------------------------------------------------------------
  /// Leaves that meet one object but have a boundary vertex of another label.
  std::vector<std::uint32_t> unseparated_leaves() const {
    std::vector<std::uint32_t> out;
    for (std::size_t l = 0; l < leaves_.size(); ++l) {
      const std::int32_t o = leaves_[l].object;
      if (o < 0) continue;
      for (std::uint32_t i = boundary_offset_[l]; i < boundary_offset_[l + 1]; ++i)
        if (vertex_label(boundary_[i]) != o) {
          out.push_back(static_cast<std::uint32_t>(l));
          break;
        }
    }
    return out;
  }

  // ---- 4. the GVD surface ------------------------------------------------------------------
  std::unordered_map<std::uint64_t, std::uint32_t> edge_point_;
  /// False while a refinement round only looks for leaves to split (no points or facets made).
  bool building_ = true;
  using FaceKey = std::array<std::uint32_t, D + 2>;  // low corner, level, normal axis
  std::unordered_map<FaceKey, std::uint32_t, ArrayHash<FaceKey>> face_point_;

  /// The bisector point of the vertices a and b (labels differ): on segment ab, equidistant
  /// from their closest points (eq. 5.1 for any segment), shared by all cells.
  std::uint32_t bisector(std::uint32_t a, std::uint32_t b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = (static_cast<std::uint64_t>(a) << 32) | b;
    auto it = edge_point_.find(key);
    if (it != edge_point_.end()) return it->second;
    const Point<D> pa = position(vertex_keys_[a]), pb = position(vertex_keys_[b]);
    const Point<D>& A = closest_[vertex_point_[a]];
    const Point<D>& B = closest_[vertex_point_[b]];
    double num = 0, den = 0;
    for (int k = 0; k < D; ++k) {
      const double ak = A[k] - pa[k], bk = B[k] - pa[k];
      num += bk * bk - ak * ak;
      den += 2 * (pb[k] - pa[k]) * (bk - ak);
    }
    const double t = den != 0 ? std::clamp(num / den, 0.0, 1.0) : 0.5;
    Point<D> q;
    for (int k = 0; k < D; ++k) q[k] = pa[k] + t * (pb[k] - pa[k]);
    const auto id = static_cast<std::uint32_t>(points.size());
    points.push_back(to_vec3<D>(q));
    edge_point_.emplace(key, id);
    return id;
  }

  struct LabelledPoint {
    std::uint32_t point;
    std::uint32_t a_vertex, b_vertex;  ///< the edge's ends labelled a and b
    std::int32_t a, b;
  };

  /// Bisector points on the minimal edges of the segment from `lo` along `axis`, `length`
  /// long (split wherever a vertex lies at its midpoint).
  void edge_bisectors(Coord<D> lo, int axis, std::uint32_t length, std::vector<LabelledPoint>& out) {
    Coord<D> hi = lo;
    hi[axis] += length;
    if (length > 1) {
      Coord<D> mid = lo;
      mid[axis] += length / 2;
      if (vertex_id(mid) >= 0) {
        edge_bisectors(lo, axis, length / 2, out);
        edge_bisectors(mid, axis, length / 2, out);
        return;
      }
    }
    const std::int32_t a = vertex_id(lo), b = vertex_id(hi);
    if (a < 0 || b < 0) return;  // not an octree edge (cannot happen for a leaf's boundary)
    const std::int32_t la = vertex_label(a), lb = vertex_label(b);
    if (la == lb || la < 0 || lb < 0) return;
    out.push_back({building_ ? bisector(a, b) : 0u, static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), la, lb});
  }

  Vec3 centroid_of(const std::vector<LabelledPoint>& pts) const {
    Vec3 c{};
    for (const auto& p : pts) c = c + points[p.point];
    return (1.0 / static_cast<double>(pts.size())) * c;
  }

  void add_facet(std::uint32_t p, std::uint32_t q, std::uint32_t r, const LabelledPoint& lp) {
    // Oriented towards the cell of the `a` label: the normal along the octree edge from its
    // b end to its a end (robust where the bisector point falls on an end, e.g. a vertex on
    // the bisector); the a end itself decides only when the edge lies in the facet's plane.
    const Vec3 a_end = to_vec3<D>(position(vertex_keys_[lp.a_vertex]));
    const Vec3 towards_a = a_end - to_vec3<D>(position(vertex_keys_[lp.b_vertex]));
    GvdFacet f;
    f.inner = lp.a, f.outer = lp.b;
    if constexpr (D == 2) {
      const Vec3 d = points[q] - points[p];
      const Vec3 left{-d.y, d.x, 0};
      double side = dot(left, towards_a);
      if (side == 0) side = dot(left, a_end - points[p]);
      const bool flip = side < 0;
      f.v = {flip ? q : p, flip ? p : q, flip ? p : q};
    } else {
      const Vec3 n = cross(points[q] - points[p], points[r] - points[p]);
      double side = dot(n, towards_a);
      if (side == 0) side = dot(n, a_end - points[r]);
      const bool flip = side < 0;
      f.v = {p, flip ? r : q, flip ? q : r};
    }
    facets.push_back(f);
  }

  void extract_surface(Progress& progress, std::vector<std::uint32_t>* to_split) {
    progress.begin_stage("GVD surface", 0.3);
    points.clear();
    facets.clear();
    edge_point_.clear();
    face_point_.clear();
    ambiguous_faces_ = 0;
    for (std::size_t l = 0; l < leaves_.size(); ++l) {
      if ((l & 4095u) == 0) {
        progress.throw_if_cancelled();
        progress.advance(static_cast<double>(l) / leaves_.size());
      }
      std::int32_t first = -2;
      bool mixed = false;
      for (std::uint32_t i = boundary_offset_[l]; i < boundary_offset_[l + 1] && !mixed; ++i) {
        const std::int32_t lab = vertex_label(boundary_[i]);
        if (first == -2) first = lab;
        else mixed = lab != first;
      }
      if (!mixed) continue;
      const Leaf& leaf = leaves_[l];
      const std::uint32_t w = width_of(leaf.level);
      if constexpr (D == 2) {
        std::vector<LabelledPoint> pts;
        for (int axis = 0; axis < 2; ++axis)
          for (int side = 0; side < 2; ++side) {
            Coord<D> lo = leaf.lo;
            lo[1 - axis] += side * w;
            edge_bisectors(lo, axis, w, pts);
          }
        if (pts.empty()) continue;
        if (pts.size() > 3) {
          if (leaf.level < M_) to_split->push_back(static_cast<std::uint32_t>(l));
          else ++ambiguous_faces_;
        }
        if (!building_) continue;
        const auto rc = static_cast<std::uint32_t>(points.size());
        points.push_back(centroid_of(pts));
        for (const auto& p : pts) add_facet(p.point, rc, rc, p);
      } else {
        // Faces of the leaf, split as finely as either side is subdivided.
        struct FaceEdges {
          std::uint32_t rf;
          std::vector<LabelledPoint> pts;
        };
        std::vector<FaceEdges> faces;
        std::vector<LabelledPoint> all;
        for (int axis = 0; axis < 3; ++axis)
          for (int side = 0; side < 2; ++side) {
            Coord<D> lo = leaf.lo;
            lo[axis] += side * w;
            collect_faces(lo, axis, w, faces, all, l, to_split);
          }
        if (!building_ || all.empty()) continue;
        // The cell's centroid: of the distinct bisector points on its boundary.
        std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.point < y.point; });
        all.erase(std::unique(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.point == y.point; }),
                  all.end());
        const auto rc = static_cast<std::uint32_t>(points.size());
        points.push_back(centroid_of(all));
        for (const FaceEdges& f : faces)
          for (const auto& p : f.pts) add_facet(p.point, f.rf, rc, p);
      }
    }
    progress.advance(1.0);
  }

  /// 3-D: the minimal faces of the square at `lo` with normal `axis` and side `size`, with
  /// their bisector points and centroid.
  template <class FaceEdges>
  void collect_faces(Coord<D> lo, int axis, std::uint32_t size, std::vector<FaceEdges>& faces,
                     std::vector<LabelledPoint>& all, std::size_t leaf, std::vector<std::uint32_t>* to_split) {
    const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
    if (size > 1) {
      Coord<D> centre = lo;
      centre[t1] += size / 2, centre[t2] += size / 2;
      if (vertex_id(centre) >= 0) {
        for (int q = 0; q < 4; ++q) {
          Coord<D> sub = lo;
          sub[t1] += (q & 1) * (size / 2), sub[t2] += (q >> 1) * (size / 2);
          collect_faces(sub, axis, size / 2, faces, all, leaf, to_split);
        }
        return;
      }
    }
    std::vector<LabelledPoint> pts;
    for (int side = 0; side < 2; ++side) {
      Coord<D> a = lo;
      a[t2] += side * size;
      edge_bisectors(a, t1, size, pts);
      Coord<D> b = lo;
      b[t1] += side * size;
      edge_bisectors(b, t2, size, pts);
    }
    if (pts.empty()) return;
    if (pts.size() > 3) {
      // Ambiguous (§5.6): split the cells on both sides of the face.
      if (leaves_[leaf].level < M_) to_split->push_back(static_cast<std::uint32_t>(leaf));
      else ++ambiguous_faces_;
    }
    if (!building_) return;
    FaceKey key;
    for (int k = 0; k < 3; ++k) key[k] = lo[k];
    key[3] = size, key[4] = static_cast<std::uint32_t>(axis);
    auto it = face_point_.find(key);
    std::uint32_t rf;
    if (it != face_point_.end()) {
      rf = it->second;
    } else {
      rf = static_cast<std::uint32_t>(points.size());
      points.push_back(centroid_of(pts));
      face_point_.emplace(key, rf);
    }
    all.insert(all.end(), pts.begin(), pts.end());
    faces.push_back({rf, std::move(pts)});
  }
};

template <int D>
void check_objects(const std::vector<std::size_t>& counts, const std::vector<std::string>& names) {
  if (names.size() < 2)
    throw InvalidInput("", 0, "a generalized Voronoi diagram needs at least two objects, got " +
                                  std::to_string(names.size()),
                       "give two or more meshes (or objects)");
  for (std::size_t i = 0; i < names.size(); ++i)
    if (counts[i] == 0)
      throw InvalidInput("", 0,
                         std::string("object '") + names[i] + "' has no usable " + (D == 2 ? "segment" : "triangle") +
                             " (empty, or every one degenerate)",
                         "leave it out or repair it");
}

bool finite(const Vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

struct GvdDiagram::Impl {
  int dimension = 3;
  std::vector<std::string> names;
  GvdStatistics stats;
  std::vector<Vec3> points;
  std::vector<GvdFacet> facets;
  std::unique_ptr<Engine<2>> engine2;
  std::unique_ptr<Engine<3>> engine3;

  /// Runs the engine of dimension D on the primitives; keeps its points and facets here.
  template <int D>
  std::unique_ptr<Engine<D>> run(std::vector<Primitive<D>> prims, std::vector<std::string> object_names,
                                 const GvdOptions& options, Progress& progress) {
    dimension = D;
    names = std::move(object_names);
    auto engine = std::make_unique<Engine<D>>(std::move(prims), options);
    engine->run(progress, stats);
    points = std::move(engine->points);
    facets = std::move(engine->facets);
    return engine;
  }
};

GvdDiagram::GvdDiagram() : impl_(std::make_unique<Impl>()) {}
GvdDiagram::~GvdDiagram() = default;
GvdDiagram::GvdDiagram(GvdDiagram&&) noexcept = default;
GvdDiagram& GvdDiagram::operator=(GvdDiagram&&) noexcept = default;

GvdDiagram GvdDiagram::of_polygons(const std::vector<GvdPolygonObject>& objects, const GvdOptions& options,
                                   Progress& progress) {
  std::vector<Primitive<2>> prims;
  std::vector<std::size_t> counts(objects.size(), 0);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    names.push_back(objects[i].name);
    for (const auto& ring : objects[i].rings)
      for (std::size_t k = 0; k < ring.size(); ++k) {
        const Vec2 a = ring[k], b = ring[(k + 1) % ring.size()];
        if (!std::isfinite(a.x) || !std::isfinite(a.y))
          throw InvalidInput("", 0, "object '" + objects[i].name + "' has a non-finite point");
        if (a == b) continue;
        prims.push_back(make_primitive<2>({Point<2>{a.x, a.y}, Point<2>{b.x, b.y}}, static_cast<std::int32_t>(i)));
        ++counts[i];
      }
  }
  check_objects<2>(counts, names);
  GvdDiagram d;
  d.impl_->engine2 = d.impl_->run(std::move(prims), std::move(names), options, progress);
  return d;
}

GvdDiagram GvdDiagram::of_meshes(const std::vector<GvdMeshObject>& objects, const GvdOptions& options,
                                 Progress& progress) {
  std::vector<Primitive<3>> prims;
  std::vector<std::size_t> counts(objects.size(), 0);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    names.push_back(objects[i].name);
    const auto& pos = objects[i].mesh.positions();
    for (const auto& t : objects[i].mesh.triangles()) {
      const Vec3 a = pos[t[0]], b = pos[t[1]], c = pos[t[2]];
      if (!finite(a) || !finite(b) || !finite(c))
        throw InvalidInput("", 0, "object '" + objects[i].name + "' has a non-finite vertex");
      const Vec3 n = cross(b - a, c - a);
      if (n.x == 0 && n.y == 0 && n.z == 0) continue;  // its points lie on its neighbours' edges
      prims.push_back(make_primitive<3>({Point<3>{a.x, a.y, a.z}, Point<3>{b.x, b.y, b.z}, Point<3>{c.x, c.y, c.z}},
                                        static_cast<std::int32_t>(i)));
      ++counts[i];
    }
  }
  check_objects<3>(counts, names);
  GvdDiagram d;
  d.impl_->engine3 = d.impl_->run(std::move(prims), std::move(names), options, progress);
  return d;
}

int GvdDiagram::dimension() const { return impl_->dimension; }
const std::vector<std::string>& GvdDiagram::object_names() const { return impl_->names; }
const std::vector<Vec3>& GvdDiagram::points() const { return impl_->points; }
const std::vector<GvdFacet>& GvdDiagram::facets() const { return impl_->facets; }
const GvdStatistics& GvdDiagram::statistics() const { return impl_->stats; }

SurfaceMesh GvdDiagram::cell_boundary(std::int32_t object) const {
  SurfaceMesh mesh;
  if (impl_->dimension != 3) return mesh;
  std::unordered_map<std::uint32_t, std::uint32_t> local;
  auto vertex = [&](std::uint32_t p) {
    auto [it, fresh] = local.emplace(p, static_cast<std::uint32_t>(mesh.num_vertices()));
    if (fresh) mesh.add_vertex(impl_->points[p]);
    return it->second;
  };
  for (const GvdFacet& f : impl_->facets) {
    if (f.inner != object && f.outer != object) continue;
    const bool reversed = f.outer == object;
    const std::uint32_t a = vertex(f.v[0]);
    const std::uint32_t b = vertex(reversed ? f.v[2] : f.v[1]);
    const std::uint32_t c = vertex(reversed ? f.v[1] : f.v[2]);
    mesh.add_triangle(a, b, c);
  }
  return mesh;
}

std::vector<std::array<Vec3, 2>> GvdDiagram::cell_boundary_segments(std::int32_t object) const {
  std::vector<std::array<Vec3, 2>> out;
  if (impl_->dimension != 2) return out;
  for (const GvdFacet& f : impl_->facets) {
    if (f.inner == object) out.push_back({impl_->points[f.v[0]], impl_->points[f.v[1]]});
    else if (f.outer == object) out.push_back({impl_->points[f.v[1]], impl_->points[f.v[0]]});
  }
  return out;
}

std::vector<GvdDiagram::LeafBox> GvdDiagram::leaves() const {
  return impl_->engine2 ? impl_->engine2->leaf_boxes() : impl_->engine3->leaf_boxes();
}

std::vector<GvdDiagram::Sample> GvdDiagram::samples() const {
  return impl_->engine2 ? impl_->engine2->samples() : impl_->engine3->samples();
}

GvdQuery GvdDiagram::query(Vec3 p) const {
  return impl_->engine2 ? impl_->engine2->query(p) : impl_->engine3->query(p);
}

std::vector<GvdDiagram::Adjacency> GvdDiagram::adjacency() const {
  std::map<std::pair<std::int32_t, std::int32_t>, double> sums;
  for (const GvdFacet& f : impl_->facets) {
    const auto key = std::minmax(f.inner, f.outer);
    const Vec3 a = impl_->points[f.v[0]], b = impl_->points[f.v[1]], c = impl_->points[f.v[2]];
    sums[{key.first, key.second}] += impl_->dimension == 2 ? norm(b - a) : 0.5 * norm(cross(b - a, c - a));
  }
  std::vector<Adjacency> out;
  for (const auto& [k, m] : sums) out.push_back({k.first, k.second, m});
  return out;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> GvdDiagram::edges() const {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (const GvdFacet& f : impl_->facets) {
    if (impl_->dimension == 2) {
      out.push_back(std::minmax(f.v[0], f.v[1]));
      continue;
    }
    for (int k = 0; k < 3; ++k) out.push_back(std::minmax(f.v[k], f.v[(k + 1) % 3]));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<int> GvdDiagram::rings_from(std::int32_t object) const {
  const std::size_t n = impl_->names.size();
  std::vector<int> ring(n, -1);
  if (object < 0 || static_cast<std::size_t>(object) >= n) return ring;
  std::vector<std::vector<std::int32_t>> neighbours(n);
  for (const Adjacency& a : adjacency())
    if (a.a >= 0 && a.b >= 0) neighbours[a.a].push_back(a.b), neighbours[a.b].push_back(a.a);
  std::deque<std::int32_t> queue{object};
  ring[object] = 0;
  while (!queue.empty()) {
    const std::int32_t o = queue.front();
    queue.pop_front();
    for (std::int32_t m : neighbours[o])
      if (ring[m] < 0) ring[m] = ring[o] + 1, queue.push_back(m);
  }
  return ring;
}

std::vector<Vec3> GvdDiagram::explode(std::int32_t anchor, double lambda) const {
  const std::size_t n = impl_->names.size();
  std::vector<Vec3> displacement(n, Vec3{});
  const std::vector<int> ring = rings_from(anchor);
  // Per ordered pair (from, to): the sum of n_t A_t with normals towards `to`, and the area.
  std::map<std::pair<std::int32_t, std::int32_t>, std::pair<Vec3, double>> towards;
  for (const GvdFacet& f : impl_->facets) {
    const Vec3 a = impl_->points[f.v[0]], b = impl_->points[f.v[1]], c = impl_->points[f.v[2]];
    Vec3 weighted;  // normal times area (2-D: left normal times length), towards f.inner
    if (impl_->dimension == 2) {
      const Vec3 d = b - a;
      weighted = Vec3{-d.y, d.x, 0};
    } else {
      weighted = 0.5 * cross(b - a, c - a);
    }
    const double measure = norm(weighted);
    auto& in = towards[{f.outer, f.inner}];
    in.first = in.first + weighted, in.second += measure;
    auto& out = towards[{f.inner, f.outer}];
    out.first = out.first - weighted, out.second += measure;
  }
  std::vector<Vec3> direction(n, Vec3{});
  int deepest = 0;
  for (int r : ring) deepest = std::max(deepest, r);
  for (int i = 1; i <= deepest; ++i)
    for (std::size_t d = 0; d < n; ++d) {
      if (ring[d] != i) continue;
      Vec3 sum{};
      double weight = 0;
      for (std::size_t m = 0; m < n; ++m) {
        if (ring[m] != i - 1) continue;
        auto it = towards.find({static_cast<std::int32_t>(m), static_cast<std::int32_t>(d)});
        if (it == towards.end() || !(it->second.second > 0)) continue;
        // Ring 1: the anchor's facet normals; further out: the inner neighbours' directions.
        sum = sum + (i == 1 ? it->second.first : it->second.second * direction[m]);
        weight += it->second.second;
      }
      if (weight > 0) direction[d] = (1.0 / weight) * sum;
      displacement[d] = (lambda * i) * direction[d];
    }
  return displacement;
}

GvdPath shortest_gvd_path(const std::vector<Vec3>& points, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges,
                          Vec3 from, Vec3 to, const std::vector<std::uint32_t>& from_candidates,
                          const std::vector<std::uint32_t>& to_candidates) {
  GvdPath path;
  if (points.empty() || edges.empty()) return path;
  auto nearest = [&](Vec3 q, const std::vector<std::uint32_t>& candidates) {
    std::uint32_t best = 0;
    double bd = std::numeric_limits<double>::infinity();
    auto consider = [&](std::uint32_t i) {
      const double d = norm(points[i] - q);
      if (d < bd) bd = d, best = i;
    };
    if (candidates.empty())
      for (std::uint32_t i = 0; i < points.size(); ++i) consider(i);
    else
      for (std::uint32_t i : candidates) consider(i);
    return best;
  };
  const std::uint32_t s = nearest(from, from_candidates), t = nearest(to, to_candidates);
  std::vector<std::vector<std::pair<std::uint32_t, double>>> adjacent(points.size());
  for (const auto& [a, b] : edges) {
    const double w = norm(points[a] - points[b]);
    adjacent[a].push_back({b, w});
    adjacent[b].push_back({a, w});
  }
  std::vector<double> dist(points.size(), std::numeric_limits<double>::infinity());
  std::vector<std::int64_t> previous(points.size(), -1);
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> front;
  dist[s] = 0;
  front.push({0, s});
  while (!front.empty()) {
    const auto [d, v] = front.top();
    front.pop();
    if (d != dist[v]) continue;
    if (v == t) break;
    for (const auto& [w, len] : adjacent[v])
      if (d + len < dist[w]) dist[w] = d + len, previous[w] = v, front.push({d + len, w});
  }
  if (!std::isfinite(dist[t])) return path;
  std::vector<Vec3> reversed;
  for (std::int64_t v = t; v >= 0; v = previous[static_cast<std::size_t>(v)]) reversed.push_back(points[v]);
  path.found = true;
  path.points.push_back(from);
  path.points.insert(path.points.end(), reversed.rbegin(), reversed.rend());
  path.points.push_back(to);
  path.snap_from = norm(points[s] - from);
  path.snap_to = norm(points[t] - to);
  path.length = dist[t] + path.snap_from + path.snap_to;
  return path;
}

}  // namespace um
