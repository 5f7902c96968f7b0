#include "algo/cvt.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <lbfgs.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <unordered_map>

#include "algo/detail/triangle_adjacency.h"
#include "algo/detail/triangle_tree.h"
#include "algo/detail/union_find.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;

/// A vertex of a clipped polygon: position, density there, and the tag of the edge that
/// leaves it (< 0: edge -1-k of the mesh triangle; >= 0: the bisector with that seed).
struct PolyVertex {
  Vec3 p;
  double rho;
  std::int64_t out_tag;
};

/// Keeps the side of the bisector of z_i and z_j nearer z_i.
void clip(const std::vector<PolyVertex>& in, std::vector<PolyVertex>& out, const Vec3& zi, const Vec3& zj,
          std::int64_t j) {
  out.clear();
  const Vec3 n = zj - zi;
  const double d = 0.5 * (dot(n, zi) + dot(n, zj));
  const std::size_t m = in.size();
  for (std::size_t k = 0; k < m; ++k) {
    const PolyVertex& a = in[k];
    const PolyVertex& b = in[(k + 1) % m];
    const double da = dot(n, a.p) - d, db = dot(n, b.p) - d;
    if (da <= 0) out.push_back(a);
    if ((da <= 0) != (db <= 0)) {
      const double t = da / (da - db);
      PolyVertex x{a.p + t * (b.p - a.p), a.rho + t * (b.rho - a.rho), da <= 0 ? j : a.out_tag};
      out.push_back(x);
    }
  }
}

/// ∫ρ, ∫ρx and ∫ρ|x - z|² over the triangle (a, b, c) with ρ linear.
void integrate(const PolyVertex& a, const PolyVertex& b, const PolyVertex& c, const Vec3& z, double& mass, Vec3& moment,
               double& energy) {
  const double area = 0.5 * norm(cross(b.p - a.p, c.p - a.p));
  if (area <= 0) return;
  const double r[3] = {a.rho, b.rho, c.rho};
  const Vec3 p[3] = {a.p, b.p, c.p};
  const double s = r[0] + r[1] + r[2];
  mass += area * s / 3;
  for (int j = 0; j < 3; ++j) moment = moment + (area / 12 * (s + r[j])) * p[j];
  // ∫ λi λj λk = A/10 (i = j = k), A/30 (two equal), A/60 (all different).
  const Vec3 u[3] = {p[0] - z, p[1] - z, p[2] - z};
  double e = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const int distinct = 1 + (j != i) + (k != i && k != j);
        const double w = distinct == 1 ? 1.0 / 10 : distinct == 2 ? 1.0 / 30 : 1.0 / 60;
        e += w * r[i] * dot(u[j], u[k]);
      }
  energy += area * e;
}

/// A piece of a restricted cell: the part of one cell inside one triangle.
struct Piece {
  std::uint32_t cell, triangle;
  std::uint8_t mesh_edges;  ///< bit k: the piece reaches mesh edge k
  std::uint8_t corners;     ///< bit k: the piece holds corner k of the triangle
};

/// Where a cell meets a mesh edge between two regions: the interval [t0, t1] of the edge
/// from its smaller vertex index to its larger, on one side.
struct EdgeInterval {
  std::uint64_t edge;       ///< (smaller vertex << 32) | larger vertex
  bool left;                ///< the triangle on this side runs the edge from smaller to larger
  double t0, t1;
  std::uint32_t cell;
};

struct ChunkSums {
  std::vector<double> mass;
  std::vector<Vec3> moment;
  double energy = 0;
  std::vector<std::array<std::uint32_t, 3>> triples;
  std::vector<Piece> pieces;
  std::vector<EdgeInterval> intervals;
  std::size_t uncovered = 0;
};

constexpr std::uint32_t kNoTriangle = UINT32_MAX;

class RvdComputer {
 public:
  /// `triangle_region`: a region per triangle (empty: one region); cells of a region's seeds
  /// are restricted to the region.
  RvdComputer(const SurfaceMesh& mesh, const std::vector<double>& density, std::vector<std::uint32_t> triangle_region = {})
      : mesh_(mesh), density_(density), neighbours_(detail::triangle_neighbours(mesh)), region_(std::move(triangle_region)) {
    if (density.size() != mesh.num_vertices()) throw InvalidInput("", 0, "the density has the wrong number of values");
    for (double r : density)
      if (!(r > 0) || !std::isfinite(r)) throw InvalidInput("", 0, "the density must be positive and finite everywhere");
    if (region_.empty()) region_.assign(mesh.num_triangles(), 0);
    if (region_.size() != mesh.num_triangles()) throw InvalidInput("", 0, "the regions have the wrong number of values");
    regions_ = 1 + *std::max_element(region_.begin(), region_.end());
  }

  std::uint32_t regions() const { return regions_; }
  std::uint32_t region_of(std::uint32_t t) const { return region_[t]; }

  /// `seed_region`: the region of each seed (empty: all in region 0).
  RvdSums compute(const std::vector<Vec3>& seeds, const std::vector<std::uint32_t>& seed_region, RvdTopology* topology,
                  std::size_t threads) {
    const std::size_t n = seeds.size();
    build_seed_structure(seeds, seed_region);
    const auto& tris = mesh_.triangles();
    const std::size_t chunk_count = std::min<std::size_t>(16, std::max<std::size_t>(1, tris.size() / 256));
    std::vector<ChunkSums> chunks(chunk_count);
    Progress quiet;
    parallel_for(chunk_count, threads, [&](std::size_t c) {
      ChunkSums& sums = chunks[c];
      sums.mass.assign(n, 0);
      sums.moment.assign(n, Vec3{});
      const std::size_t begin = tris.size() * c / chunk_count, end = tris.size() * (c + 1) / chunk_count;
      std::vector<std::uint32_t> hints(regions_);
      for (std::uint32_t r = 0; r < regions_; ++r) hints[r] = region_first_seed_[r];
      std::vector<PolyVertex> poly, scratch;
      std::vector<std::uint32_t> queue;
      for (std::size_t t = begin; t < end; ++t)
        triangle_cells(static_cast<std::uint32_t>(t), seeds, hints[region_[t]], poly, scratch, queue, sums, topology != nullptr);
    }, quiet);
    RvdSums out;
    out.mass.assign(n, 0);
    out.moment.assign(n, Vec3{});
    for (const ChunkSums& c : chunks) {
      for (std::size_t i = 0; i < n; ++i) {
        out.mass[i] += c.mass[i];
        out.moment[i] = out.moment[i] + c.moment[i];
      }
      out.energy += c.energy;
    }
    if (topology) collect_topology(chunks, seeds, *topology);
    return out;
  }

 private:
  void build_seed_structure(const std::vector<Vec3>& seeds, const std::vector<std::uint32_t>& seed_region) {
    region_first_seed_.assign(regions_, UINT32_MAX);
    seed_neighbours_.assign(seeds.size(), {});
    std::vector<std::vector<std::pair<Point, std::uint32_t>>> points(regions_);
    for (std::uint32_t i = 0; i < seeds.size(); ++i) {
      const std::uint32_t r = seed_region.empty() ? 0 : seed_region[i];
      if (r >= regions_) throw std::invalid_argument("restricted_voronoi: a seed's region does not exist");
      points[r].push_back({Point(seeds[i].x, seeds[i].y, seeds[i].z), i});
    }
    std::vector<Delaunay::Vertex_handle> adjacent;
    for (std::uint32_t r = 0; r < regions_; ++r) {
      if (points[r].empty()) continue;
      // Delaunay neighbours by distance: clipping stops at the first one beyond twice the
      // polygon's radius (the security radius of Lévy and Bao). A duplicate seed is dropped by
      // the triangulation: it has no neighbours and no cell.
      const Delaunay dt(points[r].begin(), points[r].end());
      region_first_seed_[r] = dt.finite_vertices_begin()->info();
      for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) {
        const std::uint32_t i = v->info();
        adjacent.clear();
        dt.finite_adjacent_vertices(v, std::back_inserter(adjacent));
        auto& list = seed_neighbours_[i];
        for (const auto& a : adjacent) {
          const Vec3 d = seeds[a->info()] - seeds[i];
          list.push_back({dot(d, d), a->info()});
        }
        std::sort(list.begin(), list.end());
      }
    }
  }

  void triangle_cells(std::uint32_t t, const std::vector<Vec3>& seeds, std::uint32_t& hint, std::vector<PolyVertex>& poly,
                      std::vector<PolyVertex>& scratch, std::vector<std::uint32_t>& queue, ChunkSums& sums,
                      bool with_topology) const {
    if (hint == UINT32_MAX) {
      ++sums.uncovered;  // a region without seeds
      return;
    }
    const auto& tri = mesh_.triangles()[t];
    const auto& pos = mesh_.positions();
    const Vec3 centre = (1.0 / 3) * (pos[tri[0]] + pos[tri[1]] + pos[tri[2]]);
    // The seed nearest the centre, whose cell holds it: a greedy walk over the Delaunay graph
    // from the last triangle's, exact on a Delaunay graph (a vertex that is not the nearest
    // has a nearer neighbour). CGAL's nearest_vertex is not used: its walk draws from a random
    // generator the triangulation owns, which two threads would share.
    std::uint32_t nearest = hint;
    double best = dot(seeds[nearest] - centre, seeds[nearest] - centre);
    for (bool moved = true; moved;) {
      moved = false;
      for (const auto& [d2, j] : seed_neighbours_[nearest]) {
        const double dj = dot(seeds[j] - centre, seeds[j] - centre);
        if (dj < best) best = dj, nearest = j, moved = true;
      }
    }
    hint = nearest;
    queue.assign(1, nearest);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::uint32_t i = queue[q];
      const Vec3& zi = seeds[i];
      poly.clear();
      for (int k = 0; k < 3; ++k) poly.push_back({pos[tri[k]], density_[tri[k]], -1 - k});
      for (const auto& [d2, j] : seed_neighbours_[i]) {
        double r2 = 0;
        for (const PolyVertex& v : poly) r2 = std::max(r2, dot(v.p - zi, v.p - zi));
        if (d2 > 4 * r2) break;
        clip(poly, scratch, zi, seeds[j], j);
        poly.swap(scratch);
        if (poly.empty()) break;
      }
      if (poly.size() < 3) continue;
      double mass = 0, energy = 0;
      Vec3 moment{};
      for (std::size_t k = 1; k + 1 < poly.size(); ++k) integrate(poly[0], poly[k], poly[k + 1], zi, mass, moment, energy);
      sums.mass[i] += mass;
      sums.moment[i] = sums.moment[i] + moment;
      sums.energy += energy;
      const std::size_t m = poly.size();
      std::uint8_t edges = 0, corners = 0;
      for (std::size_t k = 0; k < m; ++k) {
        const std::int64_t in = poly[(k + m - 1) % m].out_tag, out = poly[k].out_tag;
        if (out >= 0) {
          if (std::find(queue.begin(), queue.end(), static_cast<std::uint32_t>(out)) == queue.end())
            queue.push_back(static_cast<std::uint32_t>(out));
        } else {
          const int e = static_cast<int>(-1 - out);
          edges |= static_cast<std::uint8_t>(1u << e);
          const std::uint32_t across = neighbours_[t][e];
          if (with_topology && across != kNoTriangle && region_[across] != region_[t]) {
            // The part of the mesh edge this cell holds, for the stitches to the other region.
            const std::uint32_t u = tri[e], w = tri[(e + 1) % 3];
            const Vec3 a = pos[std::min(u, w)], b = pos[std::max(u, w)];
            const double len2 = dot(b - a, b - a);
            const double s0 = dot(poly[k].p - a, b - a) / len2, s1 = dot(poly[(k + 1) % m].p - a, b - a) / len2;
            if (std::abs(s1 - s0) > 1e-12) sums.intervals.push_back({(static_cast<std::uint64_t>(std::min(u, w)) << 32) | std::max(u, w), u < w,
                                      std::min(s0, s1), std::max(s0, s1), i});
          }
        }
        if (in >= 0 && out >= 0 && in != out) {
          // Three cells meet here: i, then the cell across the incoming edge, then the one
          // across the outgoing edge, counter-clockwise seen from outside. The cell of the
          // smallest seed reports it.
          const auto a = static_cast<std::uint32_t>(in), b = static_cast<std::uint32_t>(out);
          if (i < a && i < b) sums.triples.push_back({i, a, b});
        }
        if (in < 0 && out < 0) corners |= static_cast<std::uint8_t>(1u << (-1 - out));
      }
      if (with_topology) sums.pieces.push_back({i, t, edges, corners});
    }
  }

  /// The stitches between two regions along their shared mesh edges: where the cells of one
  /// side change, the cell of the other side there closes a triangle.
  void stitch_edges(std::vector<EdgeInterval>& intervals, std::vector<std::array<std::uint32_t, 3>>& out) const {
    std::sort(intervals.begin(), intervals.end(), [](const EdgeInterval& x, const EdgeInterval& y) {
      return std::tie(x.edge, x.left, x.t0, x.t1, x.cell) < std::tie(y.edge, y.left, y.t0, y.t1, y.cell);
    });
    auto cell_at = [](const std::vector<const EdgeInterval*>& side, double t) {
      const EdgeInterval* best = nullptr;
      double miss = HUGE_VAL;
      for (const EdgeInterval* e : side) {
        const double d = t < e->t0 ? e->t0 - t : t > e->t1 ? t - e->t1 : 0;
        if (d < miss) miss = d, best = e;
      }
      return best ? best->cell : UINT32_MAX;
    };
    std::vector<const EdgeInterval*> left, right;
    for (std::size_t a = 0; a < intervals.size();) {
      std::size_t b = a;
      left.clear();
      right.clear();
      for (; b < intervals.size() && intervals[b].edge == intervals[a].edge; ++b)
        (intervals[b].left ? left : right).push_back(&intervals[b]);
      // Left side (the triangle running the edge forward): cells a then b at t, the right
      // side's c there: (a, c, b) counter-clockwise. Right side: c then d, the left's a:
      // (a, c, d).
      for (std::size_t k = 0; k + 1 < left.size(); ++k) {
        const std::uint32_t c = cell_at(right, 0.5 * (left[k]->t1 + left[k + 1]->t0));
        if (c != UINT32_MAX && left[k]->cell != left[k + 1]->cell) out.push_back({left[k]->cell, c, left[k + 1]->cell});
      }
      for (std::size_t k = 0; k + 1 < right.size(); ++k) {
        const std::uint32_t c = cell_at(left, 0.5 * (right[k]->t1 + right[k + 1]->t0));
        if (c != UINT32_MAX && right[k]->cell != right[k + 1]->cell) out.push_back({c, right[k]->cell, right[k + 1]->cell});
      }
      a = b;
    }
  }

  /// Connectors: around a mesh vertex where three or more regions meet, the cells holding the
  /// vertex, one per region in counter-clockwise order, make a polygon, triangulated to the
  /// smallest Σ area · Q^-γ (eq. 3.6, γ = 0.5) when it has more than three corners.
  void stitch_junctions(const std::vector<Piece>& pieces, const std::vector<Vec3>& seeds,
                        std::vector<std::array<std::uint32_t, 3>>& out, RvdTopology& topo) const {
    const auto& tris = mesh_.triangles();
    std::vector<std::uint32_t> corner_cell(3 * tris.size(), UINT32_MAX);
    for (const Piece& p : pieces)
      for (int k = 0; k < 3; ++k)
        if (p.corners & (1u << k)) corner_cell[3 * p.triangle + k] = p.cell;
    std::vector<char> done(mesh_.num_vertices(), 0);
    std::vector<std::uint32_t> ring_region, ring_cell;
    for (std::uint32_t t0 = 0; t0 < tris.size(); ++t0)
      for (int k0 = 0; k0 < 3; ++k0) {
        const std::uint32_t v = tris[t0][k0];
        if (done[v]) continue;
        done[v] = 1;
        // Around v counter-clockwise: from (v, a, b) across edge b-v.
        ring_region.clear();
        ring_cell.clear();
        std::uint32_t t = t0;
        int k = k0;
        for (std::size_t guard = 0; guard < 1000; ++guard) {
          ring_region.push_back(region_[t]);
          ring_cell.push_back(corner_cell[3 * t + k]);
          const std::uint32_t next = neighbours_[t][(k + 2) % 3];
          int kn = 0;
          while (kn < 3 && tris[next][kn] != v) ++kn;
          t = next, k = kn;
          if (t == t0) break;
        }
        // Runs of one region, cyclically.
        std::vector<std::uint32_t> cells;
        const std::size_t m = ring_region.size();
        std::size_t start = 0;
        while (start < m && ring_region[start] == ring_region[(start + m - 1) % m]) ++start;
        if (start == m) continue;  // one region all round
        for (std::size_t j = 0; j < m; ++j) {
          const std::size_t at = (start + j) % m;
          if (j == 0 || ring_region[at] != ring_region[(at + m - 1) % m]) cells.push_back(ring_cell[at]);
        }
        if (cells.size() < 3) continue;
        ++topo.junctions;
        if (std::find(cells.begin(), cells.end(), UINT32_MAX) != cells.end()) continue;
        triangulate_polygon(cells, seeds, out);
      }
  }

  static void triangulate_polygon(const std::vector<std::uint32_t>& cells, const std::vector<Vec3>& seeds,
                                  std::vector<std::array<std::uint32_t, 3>>& out) {
    const std::size_t n = cells.size();
    auto cost = [&](std::size_t a, std::size_t b, std::size_t c) {
      const Vec3 &p = seeds[cells[a]], &q = seeds[cells[b]], &r = seeds[cells[c]];
      const double area = 0.5 * norm(cross(q - p, r - p));
      const double la = norm(q - p), lb = norm(r - q), lc = norm(p - r);
      const double inradius = 2 * area / std::max(1e-300, la + lb + lc);
      const double q_measure = 6 / std::sqrt(3.0) * inradius / std::max({la, lb, lc, 1e-300});
      return area * std::pow(std::max(q_measure, 1e-6), -0.5);
    };
    // Convex-polygon dynamic programme over the corners in order.
    std::vector<double> best(n * n, 0);
    std::vector<std::size_t> split(n * n, 0);
    for (std::size_t len = 2; len < n; ++len)
      for (std::size_t a = 0; a + len < n; ++a) {
        const std::size_t b = a + len;
        best[a * n + b] = HUGE_VAL;
        for (std::size_t m = a + 1; m < b; ++m) {
          const double c = best[a * n + m] + best[m * n + b] + cost(a, m, b);
          if (c < best[a * n + b]) best[a * n + b] = c, split[a * n + b] = m;
        }
      }
    std::vector<std::pair<std::size_t, std::size_t>> stack{{0, n - 1}};
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      if (b < a + 2) continue;
      const std::size_t m = split[a * n + b];
      out.push_back({cells[a], cells[m], cells[b]});
      stack.push_back({a, m});
      stack.push_back({m, b});
    }
  }

  void collect_topology(std::vector<ChunkSums>& chunks, const std::vector<Vec3>& seeds, RvdTopology& topo) const {
    const std::size_t n = seeds.size();
    topo = RvdTopology{};
    std::vector<std::array<std::uint32_t, 3>> all;
    std::vector<EdgeInterval> intervals;
    std::vector<Piece> pieces;
    for (ChunkSums& c : chunks) {
      all.insert(all.end(), c.triples.begin(), c.triples.end());
      intervals.insert(intervals.end(), c.intervals.begin(), c.intervals.end());
      pieces.insert(pieces.end(), c.pieces.begin(), c.pieces.end());
      topo.uncovered_triangles += c.uncovered;
    }
    const std::size_t inside = all.size();
    stitch_edges(intervals, all);
    topo.stitch_triangles = all.size() - inside;
    const std::size_t before_junctions = all.size();
    stitch_junctions(pieces, seeds, all, topo);
    topo.junction_triangles = all.size() - before_junctions;
    // A polygon around a junction where one region comes round twice names its cell twice:
    // nothing to make there (the output shows a hole, counted as an error).
    const std::size_t before_degenerate = all.size();
    all.erase(std::remove_if(all.begin(), all.end(),
                             [](const std::array<std::uint32_t, 3>& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }),
              all.end());
    topo.degenerate_triangles = before_degenerate - all.size();
    // The same three cells found at several places. Among stitches, copies that turn both ways
    // equally cancel (a cell whose border crosses a jagged region boundary twice makes a fold
    // there, a b a along the boundary: (a, c, b) then (b, c, a)); otherwise one copy, the
    // way the majority turns, is kept. Either is counted.
    auto orient = [](std::array<std::uint32_t, 3> t) {
      // +1 when t is an even permutation of its sorted order.
      int swaps = 0;
      if (t[0] > t[1]) std::swap(t[0], t[1]), ++swaps;
      if (t[1] > t[2]) std::swap(t[1], t[2]), ++swaps;
      if (t[0] > t[1]) std::swap(t[0], t[1]), ++swaps;
      return std::make_pair(t, swaps % 2 == 0 ? 1 : -1);
    };
    std::vector<std::tuple<std::array<std::uint32_t, 3>, int, std::size_t>> keyed;
    keyed.reserve(all.size());
    for (std::size_t k = 0; k < all.size(); ++k) {
      const auto [key, sign] = orient(all[k]);
      keyed.emplace_back(key, sign, k);
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<char> keep(all.size(), 0);
    for (std::size_t a = 0; a < keyed.size();) {
      std::size_t b = a;
      int net = 0;
      bool stitched = false;
      for (; b < keyed.size() && std::get<0>(keyed[b]) == std::get<0>(keyed[a]); ++b) {
        net += std::get<1>(keyed[b]);
        stitched = stitched || std::get<2>(keyed[b]) >= inside;
      }
      // Inside a region a triple found twice is a Voronoi edge crossing the surface twice (the
      // topological ball property fails): one copy is kept and the output shows the error.
      if (!stitched && net == 0) net = std::get<1>(keyed[a]);
      if (b - a > 1) {
        if (net == 0) topo.cancelled_triangles += b - a;
        else topo.repeated_triangles += b - a - 1;
      }
      // The first copy that turns the way of the majority.
      for (std::size_t k = a; k < b && net != 0; ++k)
        if (std::get<1>(keyed[k]) == (net > 0 ? 1 : -1)) {
          keep[std::get<2>(keyed[k])] = 1;
          break;
        }
      a = b;
    }
    for (std::size_t k = 0; k < all.size(); ++k)
      if (keep[k]) topo.triangles.push_back(all[k]);
    // The cells at the output's non-manifold edges and vertices: where the topology mode adds
    // seeds even when each cell is a disk (a cell across a narrow region meets its border
    // twice, and its stitches on the two sides fold onto each other).
    const detail::ManifoldErrors errors = detail::manifold_errors(topo.triangles, n);
    for (std::size_t f = 0; f < topo.triangles.size(); ++f)
      if (errors.bad_face[f]) topo.cells_at_errors.insert(topo.cells_at_errors.end(), topo.triangles[f].begin(), topo.triangles[f].end());
    std::sort(topo.cells_at_errors.begin(), topo.cells_at_errors.end());
    topo.cells_at_errors.erase(std::unique(topo.cells_at_errors.begin(), topo.cells_at_errors.end()), topo.cells_at_errors.end());

    // Topological ball property: each cell one piece-complex with Euler characteristic 1.
    std::unordered_map<std::uint64_t, std::uint32_t> piece_of;
    piece_of.reserve(2 * pieces.size());
    auto key = [](std::uint32_t cell, std::uint32_t tri) { return (static_cast<std::uint64_t>(cell) << 32) | tri; };
    for (std::uint32_t p = 0; p < pieces.size(); ++p) piece_of[key(pieces[p].cell, pieces[p].triangle)] = p;
    detail::UnionFind uf(pieces.size());
    std::vector<long> euler(n, 0);   // F - E + V per cell
    std::vector<char> has_piece(n, 0);
    for (std::uint32_t p = 0; p < pieces.size(); ++p) {
      const Piece& pc = pieces[p];
      has_piece[pc.cell] = 1;
      euler[pc.cell] += 1;
      for (int k = 0; k < 3; ++k) {
        if (pc.mesh_edges & (1u << k)) {
          const std::uint32_t across = neighbours_[pc.triangle][k];
          const auto other = across == kNoTriangle ? piece_of.end() : piece_of.find(key(pc.cell, across));
          if (other != piece_of.end()) {
            uf.unite(p, other->second);
            // Each shared edge is seen from both of its triangles: count it once.
            if (p < other->second) euler[pc.cell] -= 1;
          }
        }
      }
    }
    // A mesh vertex inside a cell closes the fan of its pieces around it (+1); one on a region
    // boundary is on the cell's border, where the fan stays open, and counts nothing.
    std::vector<char> on_region_border(mesh_.num_vertices(), 0);
    const auto& tris = mesh_.triangles();
    for (std::uint32_t t = 0; t < tris.size(); ++t)
      for (int k = 0; k < 3; ++k)
        if (neighbours_[t][k] == kNoTriangle || region_[neighbours_[t][k]] != region_[t])
          on_region_border[tris[t][k]] = on_region_border[tris[t][(k + 1) % 3]] = 1;
    std::vector<std::uint32_t> vertex_cell(mesh_.num_vertices(), UINT32_MAX);
    for (const Piece& pc : pieces)
      for (int k = 0; k < 3; ++k)
        if (pc.corners & (1u << k)) vertex_cell[tris[pc.triangle][k]] = pc.cell;
    for (std::uint32_t v = 0; v < vertex_cell.size(); ++v)
      if (vertex_cell[v] != UINT32_MAX && !on_region_border[v]) euler[vertex_cell[v]] += 1;
    topo.vertex_cell = std::move(vertex_cell);
    std::vector<std::uint32_t> root_of(n, UINT32_MAX);
    std::vector<char> several(n, 0);
    for (std::uint32_t p = 0; p < pieces.size(); ++p) {
      const std::uint32_t cell = pieces[p].cell, root = static_cast<std::uint32_t>(uf.find(p));
      if (root_of[cell] == UINT32_MAX) root_of[cell] = root;
      else if (root_of[cell] != root) several[cell] = 1;
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      if (!has_piece[i]) {
        ++topo.empty_cells;
        continue;
      }
      if (several[i] || euler[i] != 1) topo.cells_not_disks.push_back(i);
    }
  }

  const SurfaceMesh& mesh_;
  const std::vector<double>& density_;
  std::vector<std::array<std::uint32_t, 3>> neighbours_;
  std::vector<std::uint32_t> region_;
  std::uint32_t regions_ = 1;
  std::vector<std::uint32_t> region_first_seed_;  ///< a seed of each region (UINT32_MAX: none)
  std::vector<std::vector<std::pair<double, std::uint32_t>>> seed_neighbours_;
};

/// Uniform doubles in [0, 1) from a 64-bit engine, the same on every platform (the standard
/// distributions are not).
double unit_random(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

RvdSums restricted_voronoi(const SurfaceMesh& mesh, const std::vector<double>& density, const std::vector<Vec3>& seeds,
                           RvdTopology* topology, std::size_t threads) {
  RvdComputer computer(mesh, density);
  return computer.compute(seeds, {}, topology, threads);
}

RvdSums segmented_restricted_voronoi(const SurfaceMesh& mesh, const std::vector<double>& density,
                                     const std::vector<std::uint32_t>& triangle_region, const std::vector<Vec3>& seeds,
                                     const std::vector<std::uint32_t>& seed_region, RvdTopology* topology,
                                     std::size_t threads) {
  RvdComputer computer(mesh, density, triangle_region);
  return computer.compute(seeds, seed_region, topology, threads);
}

namespace {

/// `n` points on the triangles listed (all when `subset` is null), by density times area.
std::vector<Vec3> sample_triangles(const SurfaceMesh& mesh, const std::vector<double>& density,
                                   const std::vector<std::uint32_t>* subset, std::size_t n, std::uint64_t seed) {
  const auto& tris = mesh.triangles();
  const auto& pos = mesh.positions();
  const std::size_t count = subset ? subset->size() : tris.size();
  auto triangle = [&](std::size_t k) { return subset ? (*subset)[k] : static_cast<std::uint32_t>(k); };
  std::vector<double> cumulative(count);
  double total = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const auto& c = tris[triangle(k)];
    const double area = 0.5 * norm(cross(pos[c[1]] - pos[c[0]], pos[c[2]] - pos[c[0]]));
    total += area * (density[c[0]] + density[c[1]] + density[c[2]]) / 3;
    cumulative[k] = total;
  }
  std::mt19937_64 rng(seed);
  std::vector<Vec3> out;
  if (!(total > 0)) return out;
  out.reserve(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double u = unit_random(rng) * total;
    // The first triangle whose running total passes u (a zero-area one is never chosen).
    const std::size_t k = std::min<std::size_t>(
        count - 1, static_cast<std::size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin()));
    double a = unit_random(rng), b = unit_random(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const auto& c = tris[triangle(k)];
    out.push_back(pos[c[0]] + a * (pos[c[1]] - pos[c[0]]) + b * (pos[c[2]] - pos[c[0]]));
  }
  return out;
}

}  // namespace

std::vector<Vec3> sample_surface(const SurfaceMesh& mesh, const std::vector<double>& density, std::size_t n,
                                 std::uint64_t seed) {
  return sample_triangles(mesh, density, nullptr, n, seed);
}

std::vector<Vec3> sample_region(const SurfaceMesh& mesh, const std::vector<double>& density,
                                const std::vector<std::uint32_t>& triangle_region, std::uint32_t region, std::size_t n,
                                std::uint64_t seed) {
  std::vector<std::uint32_t> subset;
  for (std::uint32_t t = 0; t < triangle_region.size(); ++t)
    if (triangle_region[t] == region) subset.push_back(t);
  return sample_triangles(mesh, density, &subset, n, seed);
}

namespace {

struct LbfgsState {
  RvdComputer* computer;
  const std::vector<std::uint32_t>* seed_region;
  std::size_t threads;
  Progress* progress;
  bool cancelled = false;
  int evaluations = 0, iterations = 0, max_iterations = 0;
  double last_energy = 0;
};

lbfgsfloatval_t evaluate(void* instance, const lbfgsfloatval_t* x, lbfgsfloatval_t* g, const int n, const lbfgsfloatval_t) {
  auto* s = static_cast<LbfgsState*>(instance);
  if (s->cancelled || s->progress->cancelled()) {
    // No exception through C: a zero gradient ends the line search, the caller throws.
    s->cancelled = true;
    std::fill(g, g + n, 0.0);
    return s->last_energy;
  }
  std::vector<Vec3> seeds(static_cast<std::size_t>(n / 3));
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds[i] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
  const RvdSums sums = s->computer->compute(seeds, *s->seed_region, nullptr, s->threads);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const Vec3 d = sums.gradient(i, seeds[i]);
    g[3 * i] = d.x, g[3 * i + 1] = d.y, g[3 * i + 2] = d.z;
  }
  ++s->evaluations;
  s->last_energy = sums.energy;
  return sums.energy;
}

int report(void* instance, const lbfgsfloatval_t*, const lbfgsfloatval_t*, const lbfgsfloatval_t, const lbfgsfloatval_t,
           const lbfgsfloatval_t, const lbfgsfloatval_t, int, int k, int) {
  auto* s = static_cast<LbfgsState*>(instance);
  s->iterations = k;
  s->progress->advance(static_cast<double>(k) / std::max(1, s->max_iterations));
  if (s->progress->cancelled()) s->cancelled = true;
  return s->cancelled ? 1 : 0;
}

}  // namespace

CvtResult centroidal_voronoi_remesh(const SurfaceMesh& input, const std::vector<double>& density, const CvtOptions& options,
                                    Progress& progress, const CvtRegions* regions) {
  if (!regions && options.samples < 4) throw InvalidInput("", 0, "a remesh needs at least 4 samples");
  // Work in a frame where the surface spans about 1: the energy is then of order 1 / samples
  // whatever the units, which keeps L-BFGS's tolerances meaningful.
  Box3 box;
  for (const Vec3& p : input.positions()) box.extend(p);
  const Vec3 centre = 0.5 * (box.lo + box.hi);
  const double scale = std::max(1e-300, norm(box.hi - box.lo));
  SurfaceMesh mesh;
  for (const Vec3& p : input.positions()) mesh.add_vertex((1 / scale) * (p - centre));
  for (const auto& t : input.triangles()) mesh.add_triangle(t[0], t[1], t[2]);

  RvdComputer computer(mesh, density, regions ? regions->triangle_region : std::vector<std::uint32_t>{});
  progress.set_total_weight(options.lloyd_iterations + options.lbfgs_iterations + 2.0);
  progress.begin_stage("sampling", 1);
  CvtResult out;
  std::vector<Vec3> seeds;
  if (regions) {
    if (regions->seeds.size() != computer.regions())
      throw std::invalid_argument("centroidal_voronoi_remesh: seeds per region do not match the regions");
    // Triangles bucketed by region once (an object of many pieces has a region per piece).
    std::vector<std::vector<std::uint32_t>> region_triangles(computer.regions());
    for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t) region_triangles[regions->triangle_region[t]].push_back(t);
    for (std::uint32_t r = 0; r < computer.regions(); ++r) {
      // Each region its own stream, so a region's seeds do not depend on the others' counts.
      const std::vector<Vec3> mine =
          sample_triangles(mesh, density, &region_triangles[r], regions->seeds[r], options.seed * 1000003u + r);
      seeds.insert(seeds.end(), mine.begin(), mine.end());
      out.seed_region.insert(out.seed_region.end(), mine.size(), r);
    }
  } else {
    seeds = sample_surface(mesh, density, options.samples, options.seed);
  }
  std::vector<std::uint32_t>& seed_region = out.seed_region;
  const int rounds = std::max(0, options.topology_rounds);
  const double stage_weight = 1.0 / (1 + rounds);
  // Lloyd steps then L-BFGS from the current seeds.
  auto optimise = [&](int lloyd, int lbfgs_iterations) {
    progress.begin_stage("Lloyd iterations", lloyd * stage_weight);
    for (int it = 0; it < lloyd; ++it) {
      progress.throw_if_cancelled();
      const RvdSums sums = computer.compute(seeds, seed_region, nullptr, options.threads);
      if (out.evaluations == 0) out.energy_initial = sums.energy;
      for (std::size_t i = 0; i < seeds.size(); ++i)
        if (sums.mass[i] > 0) seeds[i] = (1 / sums.mass[i]) * sums.moment[i];
      ++out.lloyd_done;
      ++out.evaluations;
      progress.advance(static_cast<double>(it + 1) / lloyd);
    }
    if (lbfgs_iterations <= 0) return;
    progress.begin_stage("L-BFGS", lbfgs_iterations * stage_weight);
    const int n = static_cast<int>(3 * seeds.size());
    lbfgsfloatval_t* x = lbfgs_malloc(n);
    if (!x) throw std::bad_alloc();
    for (std::size_t i = 0; i < seeds.size(); ++i) x[3 * i] = seeds[i].x, x[3 * i + 1] = seeds[i].y, x[3 * i + 2] = seeds[i].z;
    lbfgs_parameter_t param;
    lbfgs_parameter_init(&param);
    param.m = options.lbfgs_memory;
    param.max_iterations = lbfgs_iterations;
    param.epsilon = 1e-7;
    param.max_linesearch = 20;
    LbfgsState state{&computer, &seed_region, options.threads, &progress};
    state.max_iterations = lbfgs_iterations;
    lbfgsfloatval_t fx = 0;
    lbfgs(n, x, &fx, evaluate, report, &state, &param);
    // Whatever L-BFGS's return code (a line search that cannot improve is the usual end), x
    // holds the best point it reached.
    for (std::size_t i = 0; i < seeds.size(); ++i) seeds[i] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
    lbfgs_free(x);
    if (state.cancelled) throw Cancelled();
    out.lbfgs_done += state.iterations;
    out.evaluations += state.evaluations;
  };
  optimise(options.lloyd_iterations, options.lbfgs_iterations);
  progress.begin_stage("restricted Delaunay triangulation", 1);
  RvdSums final_sums = computer.compute(seeds, seed_region, &out.topology, options.threads);
  // Topology mode (Yan et al.): where a cell is not a disk or has a face with a non-manifold
  // edge or vertex, a seed is added at the mesh vertex
  // of that cell farthest from its seed, and the seeds are optimised again.
  auto cells_to_split = [&] {
    std::vector<std::uint32_t> cells = out.topology.cells_not_disks;
    cells.insert(cells.end(), out.topology.cells_at_errors.begin(), out.topology.cells_at_errors.end());
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    return cells;
  };
  for (int round = 0; round < rounds && !cells_to_split().empty(); ++round) {
    std::vector<double> farthest(seeds.size(), -1);
    std::vector<std::uint32_t> at(seeds.size(), UINT32_MAX);
    const auto& vc = out.topology.vertex_cell;
    for (std::uint32_t v = 0; v < vc.size(); ++v) {
      if (vc[v] == UINT32_MAX) continue;
      const Vec3 d = mesh.positions()[v] - seeds[vc[v]];
      if (dot(d, d) > farthest[vc[v]]) farthest[vc[v]] = dot(d, d), at[vc[v]] = v;
    }
    std::size_t added = 0;
    for (std::uint32_t cell : cells_to_split()) {
      if (at[cell] == UINT32_MAX) continue;
      seeds.push_back(mesh.positions()[at[cell]]);
      if (!seed_region.empty()) seed_region.push_back(seed_region[cell]);
      ++added;
    }
    if (added == 0) break;
    out.seeds_added += added;
    ++out.topology_rounds_done;
    optimise(std::max(1, options.lloyd_iterations / 2), options.lbfgs_iterations / 2);
    final_sums = computer.compute(seeds, seed_region, &out.topology, options.threads);
  }
  out.energy_final = final_sums.energy;
  if (out.evaluations == 0) out.energy_initial = final_sums.energy;

  // Output vertices: the seeds with a cell, onto the surface when asked.
  std::vector<Vec3> placed = seeds;
  if (options.project_seeds && !regions) {
    const detail::TriangleTree tree(mesh);
    for (Vec3& p : placed) p = tree.closest_point(p);
  } else if (options.project_seeds) {
    // Each seed onto its own region: the nearest point of the whole surface may be on the
    // other sheet of a thin part.
    // Triangles and seeds bucketed by region once: a part per region holds only its own
    // vertices (an object of many pieces has a region per piece).
    std::vector<std::vector<std::uint32_t>> region_triangles(computer.regions()), region_seeds(computer.regions());
    for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t) region_triangles[regions->triangle_region[t]].push_back(t);
    for (std::uint32_t i = 0; i < placed.size(); ++i) region_seeds[seed_region[i]].push_back(i);
    std::vector<std::uint32_t> local(mesh.num_vertices(), UINT32_MAX);
    for (std::uint32_t r = 0; r < computer.regions(); ++r) {
      if (region_triangles[r].empty() || region_seeds[r].empty()) continue;
      SurfaceMesh part;
      std::vector<std::uint32_t> used;
      for (std::uint32_t t : region_triangles[r]) {
        std::array<std::uint32_t, 3> c{};
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t v = mesh.triangles()[t][k];
          if (local[v] == UINT32_MAX) local[v] = part.add_vertex(mesh.positions()[v]), used.push_back(v);
          c[k] = local[v];
        }
        part.add_triangle(c[0], c[1], c[2]);
      }
      for (std::uint32_t v : used) local[v] = UINT32_MAX;
      const detail::TriangleTree tree(part);
      for (std::uint32_t i : region_seeds[r]) placed[i] = tree.closest_point(placed[i]);
    }
  }
  std::vector<std::uint32_t> index(seeds.size(), UINT32_MAX);
  for (const auto& t : out.topology.triangles)
    for (std::uint32_t v : t)
      if (index[v] == UINT32_MAX) {
        index[v] = static_cast<std::uint32_t>(out.mesh.add_vertex(centre + scale * placed[v]));
        if (!seed_region.empty()) out.vertex_region.push_back(seed_region[v]);
      }
  for (auto& t : out.topology.triangles) {
    t = {index[t[0]], index[t[1]], index[t[2]]};
    out.mesh.add_triangle(t[0], t[1], t[2]);
  }
  for (Vec3& z : seeds) z = centre + scale * z;
  out.seeds = std::move(seeds);
  // Energies back in mesh units (area × length²).
  const double s4 = scale * scale * scale * scale;
  out.energy_initial *= s4;
  out.energy_final *= s4;
  return out;
}

}  // namespace um
