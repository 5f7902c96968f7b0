#include "algo/mesh_improve.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "algo/detail/cgal_surface_mesh.h"
#include "algo/detail/grid_cell.h"
#include "algo/detail/triangle_pairs.h"
#include "algo/verify.h"

namespace um {

namespace {

namespace SMS = CGAL::Surface_mesh_simplification;
using detail::CgalKernel;
using detail::CgalPoint;
using Mesh = detail::CgalSurfaceMesh;
using V = Mesh::Vertex_index;
using F = Mesh::Face_index;
using H = Mesh::Halfedge_index;
using detail::IndexedTriangle;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<CgalKernel, CGAL::AABB_face_graph_triangle_primitive<Mesh>>>;

constexpr std::uint32_t kPlacedVertex = std::numeric_limits<std::uint32_t>::max() - 1;
constexpr double kPi = 3.14159265358979323846;

Vec3 vec(const CgalPoint& p) { return {p.x(), p.y(), p.z()}; }
CgalPoint point(const Vec3& v) { return {v.x, v.y, v.z}; }

Box3 box_of(const IndexedTriangle& t, double pad = 0) {
  Box3 b;
  for (const Vec3& p : t.p) b.extend(p);
  b.lo = b.lo - Vec3{pad, pad, pad};
  b.hi = b.hi + Vec3{pad, pad, pad};
  return b;
}

bool boxes_meet(const Box3& a, const Box3& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z &&
         b.lo.z <= a.hi.z;
}

bool box_inside(const Box3& inner, const Box3& outer) {
  return inner.lo.x >= outer.lo.x && inner.lo.y >= outer.lo.y && inner.lo.z >= outer.lo.z &&
         inner.hi.x <= outer.hi.x && inner.hi.y <= outer.hi.y && inner.hi.z <= outer.hi.z;
}

/// Ids (faces, or obstacle triangles) by the cubic cells their boxes overlap. Removal needs the
/// box the id was inserted with, kept here.
class SpatialGrid {
 public:
  explicit SpatialGrid(double cell) : cell_(cell > 0 ? cell : 1.0) {}
  void insert(std::uint32_t id, const Box3& b) {
    if (id >= boxes_.size()) {
      boxes_.resize(id + 1);
      stamp_.resize(id + 1, 0);
    }
    boxes_[id] = b;
    for_cells(b, [&](const Key& k) { cells_[k].push_back(id); });
  }
  void remove(std::uint32_t id) {
    for_cells(boxes_[id], [&](const Key& k) {
      auto& v = cells_[k];
      auto it = std::find(v.begin(), v.end(), id);
      if (it != v.end()) {
        *it = v.back();
        v.pop_back();
      }
    });
  }
  const Box3& box(std::uint32_t id) const { return boxes_[id]; }
  /// Calls fn(id) once for every id whose box meets b.
  template <class Fn>
  bool visit_until(const Box3& b, Fn fn) {
    ++round_;
    bool stopped = false;
    for_cells(b, [&](const Key& k) {
      if (stopped) return;
      auto it = cells_.find(k);
      if (it == cells_.end()) return;
      for (std::uint32_t id : it->second) {
        if (stamp_[id] == round_) continue;
        stamp_[id] = round_;
        if (boxes_meet(boxes_[id], b) && fn(id)) {
          stopped = true;
          return;
        }
      }
    });
    return stopped;
  }

 private:
  using Key = detail::GridCell;
  template <class Fn>
  void for_cells(const Box3& b, Fn fn) const {
    const Key lo = detail::grid_cell(b.lo, cell_), hi = detail::grid_cell(b.hi, cell_);
    for (long long x = lo.x; x <= hi.x; ++x)
      for (long long y = lo.y; y <= hi.y; ++y)
        for (long long z = lo.z; z <= hi.z; ++z) fn(Key{x, y, z});
  }
  double cell_;
  std::unordered_map<Key, std::vector<std::uint32_t>, detail::GridCellHash> cells_;
  std::vector<Box3> boxes_;
  std::vector<std::uint64_t> stamp_;
  std::uint64_t round_ = 0;
};

/// The triangles of the other objects near one object, fixed while it is improved.
struct Obstacles {
  double delta = -1;
  Box3 region;  ///< candidate triangles must stay inside: obstacles are collected around it
  std::vector<CgalKernel::Triangle_3> triangles;
  SpatialGrid grid{1.0};
};

/// Tests changes to one object's mesh before they are made; see the header.
class Guard {
 public:
  Guard(const Mesh& sm, double cell, const Obstacles* obstacles) : sm_(sm), own_(cell), obstacles_(obstacles) {
    build(cell);
  }
  /// Re-indexes the live faces with another cell size: decimation grows the triangles, and a
  /// grid of the old size would put each in many cells.
  void build(double cell) {
    own_ = SpatialGrid(cell);
    built_with_ = 0;
    for (F f : sm_.faces())
      if (!sm_.is_removed(f)) {
        own_.insert(f.idx(), box_of(face_triangle(f)));
        ++built_with_;
      }
  }
  std::size_t built_with() const { return built_with_; }
  IndexedTriangle face_triangle(F f) const {
    IndexedTriangle t;
    int k = 0;
    for (V v : sm_.vertices_around_face(sm_.halfedge(f))) {
      t.id[k] = v.idx();
      t.p[k] = vec(sm_.point(v));
      ++k;
    }
    return t;
  }
  /// Whether `candidates` may replace the faces `replaced` (which leave the mesh).
  bool accepts(const std::vector<IndexedTriangle>& candidates, const std::vector<F>& replaced) {
    using K = CgalKernel;
    for (const IndexedTriangle& c : candidates)
      if (CGAL::collinear(point(c.p[0]), point(c.p[1]), point(c.p[2]))) return false;
    for (std::size_t i = 0; i < candidates.size(); ++i)
      for (std::size_t j = i + 1; j < candidates.size(); ++j)
        if (detail::triangles_meet(candidates[i], candidates[j])) return false;
    for (const IndexedTriangle& c : candidates) {
      const bool meets = own_.visit_until(box_of(c), [&](std::uint32_t id) {
        if (sm_.is_removed(F(id))) return false;  // CGAL's zero-length collapses do not say which go
        if (std::find(replaced.begin(), replaced.end(), F(id)) != replaced.end()) return false;
        return detail::triangles_meet(c, face_triangle(F(id)));
      });
      if (meets) return false;
    }
    if (!obstacles_ || obstacles_->delta < 0) return true;
    const double d2 = obstacles_->delta * obstacles_->delta;
    for (const IndexedTriangle& c : candidates) {
      const Box3 b = box_of(c, obstacles_->delta);
      if (!box_inside(box_of(c), obstacles_->region)) return false;
      const K::Triangle_3 tc(point(c.p[0]), point(c.p[1]), point(c.p[2]));
      const bool too_close = const_cast<SpatialGrid&>(obstacles_->grid).visit_until(b, [&](std::uint32_t id) {
        const K::Triangle_3& o = obstacles_->triangles[id];
        return CGAL::do_intersect(tc, o) || CGAL::squared_distance(tc, o) < d2;
      });
      if (too_close) return false;
    }
    return true;
  }
  void remove(F f) { own_.remove(f.idx()); }
  void insert(F f) { own_.insert(f.idx(), box_of(face_triangle(f))); }

 private:
  const Mesh& sm_;
  SpatialGrid own_;
  const Obstacles* obstacles_;
  std::size_t built_with_ = 0;
};

std::vector<F> faces_around(const Mesh& sm, std::initializer_list<V> vs) {
  std::vector<F> out;
  for (V v : vs)
    for (F f : sm.faces_around_target(sm.halfedge(v)))
      if (f != Mesh::null_face() && std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  return out;
}

double min_angle_deg(const std::array<Vec3, 3>& p) {
  double m = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec3 a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
    const double na = norm(a), nb = norm(b);
    if (!(na > 0) || !(nb > 0)) return 0;
    m = std::min(m, std::acos(std::clamp(dot(a, b) / (na * nb), -1.0, 1.0)) * 180 / kPi);
  }
  return m;
}

Vec3 normal_of(const std::array<Vec3, 3>& p) { return cross(p[1] - p[0], p[2] - p[0]); }

/// The mean length of the edges not removed (during a collapse run nothing is collected).
double mean_live_edge(const Mesh& sm) {
  double sum = 0;
  std::size_t n = 0;
  for (auto e : sm.edges()) {
    if (sm.is_removed(e)) continue;
    sum += std::sqrt(CGAL::squared_distance(sm.point(sm.source(sm.halfedge(e))), sm.point(sm.target(sm.halfedge(e)))));
    ++n;
  }
  return n ? sum / n : 1.0;
}

// ---- decimation --------------------------------------------------------------------------

struct CollapseStop {
  std::size_t target_edges = 0;
  double max_error2 = -1;
  const Progress* progress = nullptr;
  template <class Profile>
  bool operator()(const double& cost, const Profile&, std::size_t, std::size_t current_edges) const {
    if (progress->cancelled()) return true;
    if (current_edges <= target_edges) return true;
    return max_error2 >= 0 && cost > max_error2;
  }
};

struct CollapseFilter {
  Guard* guard = nullptr;
  std::size_t* refused = nullptr;
  template <class Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile,
                                                      boost::optional<typename Profile::Point> op) const {
    if (!op) return op;
    const auto& sm = profile.surface_mesh();
    const auto& tris = profile.triangles();
    std::size_t skip = (profile.left_face_exists() ? 1 : 0) + (profile.right_face_exists() ? 1 : 0);
    std::vector<IndexedTriangle> candidates;
    for (std::size_t i = skip; i < tris.size(); ++i) {
      const auto& t = tris[i];
      const std::array<Vec3, 3> before{vec(sm.point(t.v0)), vec(sm.point(t.v1)), vec(sm.point(t.v2))};
      IndexedTriangle c{{static_cast<std::uint32_t>(t.v0.idx()), kPlacedVertex, static_cast<std::uint32_t>(t.v2.idx())},
                        {before[0], vec(*op), before[2]}};
      if (!(dot(normal_of(before), normal_of(c.p)) > 0)) {
        ++*refused;
        return boost::none;
      }
      candidates.push_back(c);
    }
    if (!guard->accepts(candidates, faces_around(sm, {profile.v0(), profile.v1()}))) {
      ++*refused;
      return boost::none;
    }
    return op;
  }
};

struct CollapseVisitor : SMS::Edge_collapse_visitor_base<Mesh> {
  Guard* guard = nullptr;
  Mesh* sm = nullptr;
  std::size_t* collapses = nullptr;
  Progress* progress = nullptr;
  std::size_t target_edges = 0;
  std::size_t live_faces = 0;
  void OnSelected(const Profile&, const boost::optional<double>&, std::size_t initial, std::size_t current) {
    if (initial > target_edges)
      progress->advance(double(initial - current) / double(initial - target_edges));
  }
  void OnCollapsing(const Profile& profile, const boost::optional<Point>&) {
    for (F f : faces_around(*sm, {profile.v0(), profile.v1()})) guard->remove(f);
  }
  void OnCollapsed(const Profile&, const V& v) {
    // CGAL collapses zero-length edges first without OnCollapsing: the faces it removes then
    // stay in the grid (the guard skips removed faces) and the survivors are re-inserted here.
    for (F f : faces_around(*sm, {v})) {
      guard->remove(f);
      guard->insert(f);
    }
    ++*collapses;
    live_faces -= 2;
    if (live_faces * 2 < guard->built_with()) guard->build(2 * mean_live_edge(*sm));
  }
};

// ---- flips and relaxation ----------------------------------------------------------------

/// One sweep of flips over the edges in index order; returns the flips made.
std::size_t flip_sweep(Mesh& sm, Guard& guard, double max_dihedral_deg, ImprovedObject& stats, Progress& progress) {
  const double cos_max = std::cos(max_dihedral_deg * kPi / 180);
  std::size_t flips = 0;
  std::size_t n = 0;
  for (auto e : sm.edges()) {
    if (++n % 4096 == 0) progress.throw_if_cancelled();
    const H h = sm.halfedge(e), o = sm.opposite(h);
    if (sm.is_border(h) || sm.is_border(o)) continue;
    const V a = sm.source(h), b = sm.target(h), c = sm.target(sm.next(h)), d = sm.target(sm.next(o));
    if (c == d || sm.degree(a) <= 3 || sm.degree(b) <= 3) continue;
    if (sm.halfedge(c, d) != Mesh::null_halfedge()) continue;  // the new edge exists already
    const Vec3 pa = vec(sm.point(a)), pb = vec(sm.point(b)), pc = vec(sm.point(c)), pd = vec(sm.point(d));
    const Vec3 n1 = normal_of({pa, pb, pc}), n2 = normal_of({pb, pa, pd});
    const double l1 = norm(n1), l2 = norm(n2);
    if (!(l1 > 0) || !(l2 > 0) || dot(n1, n2) < cos_max * l1 * l2) continue;
    const double before = std::min(min_angle_deg({pa, pb, pc}), min_angle_deg({pb, pa, pd}));
    // Faces (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
    const IndexedTriangle t1{{static_cast<std::uint32_t>(c.idx()), static_cast<std::uint32_t>(a.idx()), static_cast<std::uint32_t>(d.idx())}, {pc, pa, pd}};
    const IndexedTriangle t2{{static_cast<std::uint32_t>(d.idx()), static_cast<std::uint32_t>(b.idx()), static_cast<std::uint32_t>(c.idx())}, {pd, pb, pc}};
    const double after = std::min(min_angle_deg(t1.p), min_angle_deg(t2.p));
    if (!(after > before + 1e-9)) continue;
    if (!(dot(normal_of(t1.p), n1 + n2) > 0) || !(dot(normal_of(t2.p), n1 + n2) > 0)) continue;
    const F f1 = sm.face(h), f2 = sm.face(o);
    if (!guard.accepts({t1, t2}, {f1, f2})) {
      ++stats.flips_refused;
      continue;
    }
    guard.remove(f1);
    guard.remove(f2);
    CGAL::Euler::flip_edge(h, sm);
    guard.insert(f1);
    guard.insert(f2);
    ++flips;
  }
  stats.flips += flips;
  return flips;
}

/// One sweep of tangential relaxation over the vertices in index order; returns the moves made.
std::size_t relax_sweep(Mesh& sm, Guard& guard, const Tree& input_surface, ImprovedObject& stats, Progress& progress) {
  std::size_t moves = 0;
  std::size_t n = 0;
  for (V v : sm.vertices()) {
    if (++n % 2048 == 0) progress.throw_if_cancelled();
    if (sm.is_border(v)) continue;
    const Vec3 p = vec(sm.point(v));
    Vec3 centroid{0, 0, 0}, normal{0, 0, 0};
    double area = 0;
    std::vector<F> star;
    for (F f : sm.faces_around_target(sm.halfedge(v))) {
      const IndexedTriangle t = guard.face_triangle(f);
      const Vec3 nf = normal_of(t.p);
      const double a = 0.5 * norm(nf);
      centroid = centroid + (a / 3.0) * (t.p[0] + t.p[1] + t.p[2]);
      normal = normal + nf;
      area += a;
      star.push_back(f);
    }
    if (!(area > 0) || !(norm(normal) > 0)) continue;
    centroid = (1.0 / area) * centroid;
    const Vec3 nn = (1.0 / norm(normal)) * normal;
    const Vec3 tangent_target = centroid - dot(centroid - p, nn) * nn;
    const Vec3 on_input = vec(input_surface.closest_point(point(tangent_target)));
    // The enclosed volume is linear in this vertex's position: V = p . G + const with
    // G = sum over its triangles (v, a, b) of (a x b) / 6. Removing the move's component along
    // G keeps the volume exactly (on thin neurites the plain move onto the input surface lost
    // 3 % of the volume, chords cutting inside).
    Vec3 gradient{0, 0, 0};
    for (F f : star) {
      const IndexedTriangle t = guard.face_triangle(f);
      int k = 0;
      while (t.id[k] != v.idx()) ++k;
      gradient = gradient + (1.0 / 6.0) * cross(t.p[(k + 1) % 3], t.p[(k + 2) % 3]);
    }
    Vec3 d = on_input - p;
    const double g2 = dot(gradient, gradient);
    if (g2 > 0) d = d - (dot(d, gradient) / g2) * gradient;
    const Vec3 q = p + d;
    if (!(norm(q - p) > 1e-12 * (1 + norm(p)))) continue;
    // The move must raise the smallest angle of the star and turn no triangle over.
    double before = 180, after = 180;
    std::vector<IndexedTriangle> candidates;
    bool turned = false;
    for (F f : star) {
      IndexedTriangle t = guard.face_triangle(f);
      before = std::min(before, min_angle_deg(t.p));
      const Vec3 n0 = normal_of(t.p);
      for (int k = 0; k < 3; ++k)
        if (t.id[k] == v.idx()) t.p[k] = q;
      after = std::min(after, min_angle_deg(t.p));
      if (!(dot(n0, normal_of(t.p)) > 0)) turned = true;
      candidates.push_back(t);
    }
    if (turned || !(after > before + 1e-9)) continue;
    if (!guard.accepts(candidates, star)) {
      ++stats.moves_refused;
      continue;
    }
    for (F f : star) guard.remove(f);
    sm.point(v) = point(q);
    for (F f : star) guard.insert(f);
    ++moves;
  }
  stats.moves += moves;
  return moves;
}


/// The largest distance from a vertex of `from` to the surface of `to`.
double one_sided_distance(const Mesh& from, const Tree& to) {
  double d2 = 0;
  for (V v : from.vertices()) d2 = std::max(d2, CGAL::to_double(to.squared_distance(from.point(v))));
  return std::sqrt(d2);
}

Box3 padded(Box3 b, double pad) {
  b.lo = b.lo - Vec3{pad, pad, pad};
  b.hi = b.hi + Vec3{pad, pad, pad};
  return b;
}

/// The triangles of the other meshes (as they are now) whose boxes meet `around`.
void collect_obstacles(const std::vector<SurfaceMesh>& current, std::size_t self, const Box3& around, Obstacles& obs,
                       double cell) {
  obs.grid = SpatialGrid(cell);
  obs.triangles.clear();
  for (std::size_t j = 0; j < current.size(); ++j) {
    if (j == self || !boxes_meet(current[j].bounding_box(), around)) continue;
    const auto& P = current[j].positions();
    for (const auto& t : current[j].triangles()) {
      const IndexedTriangle it{t, {P[t[0]], P[t[1]], P[t[2]]}};
      const Box3 b = box_of(it);
      if (!boxes_meet(b, around)) continue;
      obs.grid.insert(static_cast<std::uint32_t>(obs.triangles.size()), b);
      obs.triangles.emplace_back(point(it.p[0]), point(it.p[1]), point(it.p[2]));
    }
  }
}

}  // namespace

std::vector<SurfaceMesh> improve_meshes(const std::vector<const SurfaceMesh*>& meshes, const ImproveOptions& options,
                                        std::vector<ImprovedObject>& stats, Progress& progress) {
  std::vector<SurfaceMesh> current;
  for (const SurfaceMesh* m : meshes) current.push_back(*m);
  stats.assign(meshes.size(), ImprovedObject{});
  double total = 0;
  for (const SurfaceMesh* m : meshes) total += static_cast<double>(m->num_triangles()) + 1;
  progress.set_total_weight(std::max(1.0, total));
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ImprovedObject& st = stats[i];
    const SurfaceMesh& input = *meshes[i];
    st.triangles_before = st.triangles_after = input.num_triangles();
    st.quality_before = st.quality_after = measure_quality(input);
    st.area_before = st.area_after = input.area();
    st.volume_before = st.volume_after = input.signed_volume();
    const double weight = static_cast<double>(input.num_triangles()) + 1;
    Mesh sm;
    try {
      sm = detail::to_cgal(input);
    } catch (const std::invalid_argument&) {
      st.skipped = "not manifold: repair it first (ultramesh-cli repair)";
    }
    if (st.skipped.empty() && (input.num_triangles() == 0 || !CGAL::is_closed(sm)))
      st.skipped = "not closed: repair it first (ultramesh-cli repair)";
    if (!st.skipped.empty()) {
      progress.begin_stage("object " + std::to_string(i + 1) + ": skipped", weight);
      continue;
    }
    const Mesh original = sm;
    const Tree input_tree(faces(original).first, faces(original).second, original);

    Obstacles obstacles;
    obstacles.delta = options.delta;
    if (options.delta >= 0) {
      const Box3 b = input.bounding_box();
      obstacles.region = padded(b, std::max(options.delta, 0.05 * norm(b.hi - b.lo)));
      collect_obstacles(current, i, padded(obstacles.region, options.delta), obstacles,
                        std::max(options.delta, 2 * mean_live_edge(sm)));
    }

    const bool decimate = options.keep_fraction < 1 || options.max_error >= 0;
    const double share = decimate ? 0.5 : 0.0;
    if (decimate) {
      progress.begin_stage("object " + std::to_string(i + 1) + ": decimating", weight * share);
      Guard guard(sm, 2 * mean_live_edge(sm), &obstacles);
      const std::size_t initial_edges = sm.number_of_edges();
      CollapseStop stop;
      stop.target_edges = static_cast<std::size_t>(std::max(0.0, options.keep_fraction) * initial_edges);
      stop.max_error2 = options.max_error >= 0 ? options.max_error * options.max_error : -1;
      stop.progress = &progress;
      CollapseFilter filter;
      filter.guard = &guard;
      filter.refused = &st.collapses_refused;
      CollapseVisitor visitor;
      visitor.guard = &guard;
      visitor.sm = &sm;
      visitor.collapses = &st.collapses;
      visitor.progress = &progress;
      visitor.target_edges = stop.target_edges;
      visitor.live_faces = sm.number_of_faces();
      SMS::GarlandHeckbert_plane_policies<Mesh, CgalKernel> gh(sm);
      SMS::edge_collapse(sm, stop,
                         CGAL::parameters::get_cost(gh.get_cost()).get_placement(gh.get_placement()).filter(filter).visitor(visitor));
      progress.throw_if_cancelled();
      sm.collect_garbage();
    }
    if (options.iterations > 0) {
      progress.begin_stage("object " + std::to_string(i + 1) + ": improving triangles", weight * (1 - share));
      Guard guard(sm, 2 * mean_live_edge(sm), &obstacles);
      for (int it = 0; it < options.iterations; ++it) {
        const std::size_t f = flip_sweep(sm, guard, options.max_flip_dihedral_deg, st, progress);
        const std::size_t m = relax_sweep(sm, guard, input_tree, st, progress);
        progress.advance(double(it + 1) / options.iterations);
        if (f == 0 && m == 0) break;
      }
    }
    const Tree result_tree(faces(sm).first, faces(sm).second, sm);
    st.hausdorff = std::max(one_sided_distance(sm, input_tree), one_sided_distance(original, result_tree));
    current[i] = detail::from_cgal(sm);
    st.improved = true;
    st.triangles_after = current[i].num_triangles();
    st.quality_after = measure_quality(current[i]);
    st.area_after = current[i].area();
    st.volume_after = current[i].signed_volume();
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return current;
}

SurfaceMesh decimate_with_cgal_alone(const SurfaceMesh& mesh, double keep_fraction) {
  Mesh sm = detail::to_cgal(mesh);
  SMS::GarlandHeckbert_plane_policies<Mesh, CgalKernel> gh(sm);
  SMS::Count_ratio_stop_predicate<Mesh> stop(keep_fraction);
  SMS::edge_collapse(sm, stop, CGAL::parameters::get_cost(gh.get_cost()).get_placement(gh.get_placement()));
  sm.collect_garbage();
  return detail::from_cgal(sm);
}

}  // namespace um
