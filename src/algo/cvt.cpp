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
#include <unordered_map>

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

/// Per triangle, the triangle across each edge k (t[k] -> t[k+1]).
std::vector<std::array<std::uint32_t, 3>> triangle_neighbours(const SurfaceMesh& mesh) {
  const auto& tris = mesh.triangles();
  std::unordered_map<std::uint64_t, std::uint32_t> directed;
  directed.reserve(3 * tris.size());
  auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (!directed.emplace(key(tris[t][k], tris[t][(k + 1) % 3]), t).second)
        throw InvalidInput("", 0, "the surface has a non-manifold or inconsistently oriented edge (triangle " +
                                      std::to_string(t) + ")",
                           "repair it first (ultramesh-cli repair)");
  std::vector<std::array<std::uint32_t, 3>> out(tris.size());
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto it = directed.find(key(tris[t][(k + 1) % 3], tris[t][k]));
      if (it == directed.end())
        throw InvalidInput("", 0, "the surface is not closed: edge " + std::to_string(tris[t][k]) + "-" +
                                      std::to_string(tris[t][(k + 1) % 3]) + " has one triangle",
                           "repair it first (ultramesh-cli repair)");
      out[t][k] = it->second;
    }
  return out;
}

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

struct ChunkSums {
  std::vector<double> mass;
  std::vector<Vec3> moment;
  double energy = 0;
  std::vector<std::array<std::uint32_t, 3>> triples;
  std::vector<Piece> pieces;
};

class RvdComputer {
 public:
  RvdComputer(const SurfaceMesh& mesh, const std::vector<double>& density)
      : mesh_(mesh), density_(density), neighbours_(triangle_neighbours(mesh)) {
    if (density.size() != mesh.num_vertices()) throw InvalidInput("", 0, "the density has the wrong number of values");
    for (double r : density)
      if (!(r > 0) || !std::isfinite(r)) throw InvalidInput("", 0, "the density must be positive and finite everywhere");
  }

  RvdSums compute(const std::vector<Vec3>& seeds, RvdTopology* topology, std::size_t threads) {
    const std::size_t n = seeds.size();
    build_seed_structure(seeds);
    const auto& tris = mesh_.triangles();
    const std::size_t chunk_count = std::min<std::size_t>(16, std::max<std::size_t>(1, tris.size() / 256));
    std::vector<ChunkSums> chunks(chunk_count);
    Progress quiet;
    parallel_for(chunk_count, threads, [&](std::size_t c) {
      ChunkSums& sums = chunks[c];
      sums.mass.assign(n, 0);
      sums.moment.assign(n, Vec3{});
      const std::size_t begin = tris.size() * c / chunk_count, end = tris.size() * (c + 1) / chunk_count;
      std::uint32_t hint = first_seed_;
      std::vector<PolyVertex> poly, scratch;
      std::vector<std::uint32_t> queue;
      for (std::size_t t = begin; t < end; ++t) triangle_cells(static_cast<std::uint32_t>(t), seeds, hint, poly, scratch,
                                                               queue, sums, topology != nullptr);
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
    if (topology) collect_topology(chunks, n, *topology);
    return out;
  }

 private:
  void build_seed_structure(const std::vector<Vec3>& seeds) {
    std::vector<std::pair<Point, std::uint32_t>> points;
    points.reserve(seeds.size());
    for (std::uint32_t i = 0; i < seeds.size(); ++i) points.push_back({Point(seeds[i].x, seeds[i].y, seeds[i].z), i});
    dt_ = Delaunay(points.begin(), points.end());
    handle_.assign(seeds.size(), Delaunay::Vertex_handle());
    for (auto v = dt_.finite_vertices_begin(); v != dt_.finite_vertices_end(); ++v) handle_[v->info()] = v;
    first_seed_ = dt_.finite_vertices_begin()->info();
    // Delaunay neighbours by distance: clipping stops at the first one beyond twice the
    // polygon's radius (the security radius of Lévy and Bao).
    seed_neighbours_.assign(seeds.size(), {});
    std::vector<Delaunay::Vertex_handle> adjacent;
    for (std::uint32_t i = 0; i < seeds.size(); ++i) {
      if (handle_[i] == Delaunay::Vertex_handle() || handle_[i]->info() != i) continue;  // a duplicate seed
      adjacent.clear();
      dt_.finite_adjacent_vertices(handle_[i], std::back_inserter(adjacent));
      auto& list = seed_neighbours_[i];
      for (const auto& a : adjacent) {
        const Vec3 d = seeds[a->info()] - seeds[i];
        list.push_back({dot(d, d), a->info()});
      }
      std::sort(list.begin(), list.end());
    }
  }

  void triangle_cells(std::uint32_t t, const std::vector<Vec3>& seeds, std::uint32_t& hint,
                      std::vector<PolyVertex>& poly, std::vector<PolyVertex>& scratch, std::vector<std::uint32_t>& queue,
                      ChunkSums& sums, bool with_topology) const {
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
          edges |= static_cast<std::uint8_t>(1u << (-1 - out));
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

  void collect_topology(const std::vector<ChunkSums>& chunks, std::size_t n, RvdTopology& topo) const {
    topo = RvdTopology{};
    std::vector<std::array<std::uint32_t, 3>> all;
    for (const ChunkSums& c : chunks) all.insert(all.end(), c.triples.begin(), c.triples.end());
    // The same triple in another order is the same triangle (or its reverse): keep the first.
    auto canonical = [](std::array<std::uint32_t, 3> t) {
      std::sort(t.begin(), t.end());
      return t;
    };
    std::vector<std::pair<std::array<std::uint32_t, 3>, std::size_t>> keyed;
    keyed.reserve(all.size());
    for (std::size_t k = 0; k < all.size(); ++k) keyed.push_back({canonical(all[k]), k});
    std::sort(keyed.begin(), keyed.end());
    std::vector<char> keep(all.size(), 0);
    for (std::size_t k = 0; k < keyed.size(); ++k) {
      if (k > 0 && keyed[k].first == keyed[k - 1].first) {
        ++topo.repeated_triangles;
        continue;
      }
      keep[keyed[k].second] = 1;
    }
    for (std::size_t k = 0; k < all.size(); ++k)
      if (keep[k]) topo.triangles.push_back(all[k]);

    // Topological ball property: each cell one piece-complex with Euler characteristic 1.
    std::vector<Piece> pieces;
    for (const ChunkSums& c : chunks) pieces.insert(pieces.end(), c.pieces.begin(), c.pieces.end());
    std::unordered_map<std::uint64_t, std::uint32_t> piece_of;
    piece_of.reserve(2 * pieces.size());
    auto key = [](std::uint32_t cell, std::uint32_t tri) { return (static_cast<std::uint64_t>(cell) << 32) | tri; };
    for (std::uint32_t p = 0; p < pieces.size(); ++p) piece_of[key(pieces[p].cell, pieces[p].triangle)] = p;
    detail::UnionFind uf(pieces.size());
    std::vector<long> euler(n, 0);   // F - E + V per cell
    std::vector<char> has_piece(n, 0);
    std::vector<std::uint32_t> vertex_cell(mesh_.num_vertices(), UINT32_MAX);
    for (std::uint32_t p = 0; p < pieces.size(); ++p) {
      const Piece& pc = pieces[p];
      has_piece[pc.cell] = 1;
      euler[pc.cell] += 1;
      const auto& tri = mesh_.triangles()[pc.triangle];
      for (int k = 0; k < 3; ++k) {
        if (pc.mesh_edges & (1u << k)) {
          const auto other = piece_of.find(key(pc.cell, neighbours_[pc.triangle][k]));
          if (other != piece_of.end()) {
            uf.unite(p, other->second);
            // Each shared edge is seen from both of its triangles: half an edge each time.
            if (p < other->second) euler[pc.cell] -= 1;
          }
        }
        if (pc.corners & (1u << k)) vertex_cell[tri[k]] = pc.cell;
      }
    }
    for (std::uint32_t v = 0; v < vertex_cell.size(); ++v)
      if (vertex_cell[v] != UINT32_MAX) euler[vertex_cell[v]] += 1;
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
  Delaunay dt_;
  std::vector<Delaunay::Vertex_handle> handle_;
  std::uint32_t first_seed_ = 0;
  std::vector<std::vector<std::pair<double, std::uint32_t>>> seed_neighbours_;
};

/// Uniform doubles in [0, 1) from a 64-bit engine, the same on every platform (the standard
/// distributions are not).
double unit_random(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

RvdSums restricted_voronoi(const SurfaceMesh& mesh, const std::vector<double>& density, const std::vector<Vec3>& seeds,
                           RvdTopology* topology, std::size_t threads) {
  RvdComputer computer(mesh, density);
  return computer.compute(seeds, topology, threads);
}

std::vector<Vec3> sample_surface(const SurfaceMesh& mesh, const std::vector<double>& density, std::size_t n,
                                 std::uint64_t seed) {
  const auto& tris = mesh.triangles();
  const auto& pos = mesh.positions();
  std::vector<double> cumulative(tris.size());
  double total = 0;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const auto& c = tris[t];
    const double area = 0.5 * norm(cross(pos[c[1]] - pos[c[0]], pos[c[2]] - pos[c[0]]));
    total += area * (density[c[0]] + density[c[1]] + density[c[2]]) / 3;
    cumulative[t] = total;
  }
  std::mt19937_64 rng(seed);
  std::vector<Vec3> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double u = unit_random(rng) * total;
    const std::size_t t = std::min<std::size_t>(
        tris.size() - 1, static_cast<std::size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin()));
    double a = unit_random(rng), b = unit_random(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const auto& c = tris[t];
    out.push_back(pos[c[0]] + a * (pos[c[1]] - pos[c[0]]) + b * (pos[c[2]] - pos[c[0]]));
  }
  return out;
}

namespace {

struct LbfgsState {
  RvdComputer* computer;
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
  const RvdSums sums = s->computer->compute(seeds, nullptr, s->threads);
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
                                    Progress& progress) {
  if (options.samples < 4) throw InvalidInput("", 0, "a remesh needs at least 4 samples");
  // Work in a frame where the surface spans about 1: the energy is then of order 1 / samples
  // whatever the units, which keeps L-BFGS's tolerances meaningful.
  Box3 box;
  for (const Vec3& p : input.positions()) box.extend(p);
  const Vec3 centre = 0.5 * (box.lo + box.hi);
  const double scale = std::max(1e-300, norm(box.hi - box.lo));
  SurfaceMesh mesh;
  for (const Vec3& p : input.positions()) mesh.add_vertex((1 / scale) * (p - centre));
  for (const auto& t : input.triangles()) mesh.add_triangle(t[0], t[1], t[2]);

  RvdComputer computer(mesh, density);
  progress.set_total_weight(options.lloyd_iterations + options.lbfgs_iterations + 2.0);
  progress.begin_stage("sampling", 1);
  std::vector<Vec3> seeds = sample_surface(mesh, density, options.samples, options.seed);
  CvtResult out;
  progress.begin_stage("Lloyd iterations", options.lloyd_iterations);
  for (int it = 0; it < options.lloyd_iterations; ++it) {
    progress.throw_if_cancelled();
    const RvdSums sums = computer.compute(seeds, nullptr, options.threads);
    if (it == 0) out.energy_initial = sums.energy;
    for (std::size_t i = 0; i < seeds.size(); ++i)
      if (sums.mass[i] > 0) seeds[i] = (1 / sums.mass[i]) * sums.moment[i];
    ++out.lloyd_done;
    ++out.evaluations;
    progress.advance(static_cast<double>(it + 1) / options.lloyd_iterations);
  }
  if (options.lbfgs_iterations > 0) {
    progress.begin_stage("L-BFGS", options.lbfgs_iterations);
    const int n = static_cast<int>(3 * seeds.size());
    lbfgsfloatval_t* x = lbfgs_malloc(n);
    if (!x) throw std::bad_alloc();
    for (std::size_t i = 0; i < seeds.size(); ++i) x[3 * i] = seeds[i].x, x[3 * i + 1] = seeds[i].y, x[3 * i + 2] = seeds[i].z;
    lbfgs_parameter_t param;
    lbfgs_parameter_init(&param);
    param.m = options.lbfgs_memory;
    param.max_iterations = options.lbfgs_iterations;
    param.epsilon = 1e-7;
    param.max_linesearch = 20;
    LbfgsState state{&computer, options.threads, &progress};
    state.max_iterations = options.lbfgs_iterations;
    lbfgsfloatval_t fx = 0;
    lbfgs(n, x, &fx, evaluate, report, &state, &param);
    // Whatever L-BFGS's return code (a line search that cannot improve is the usual end), x
    // holds the best point it reached.
    for (std::size_t i = 0; i < seeds.size(); ++i) seeds[i] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
    lbfgs_free(x);
    if (state.cancelled) throw Cancelled();
    out.lbfgs_done = state.iterations;
    out.evaluations += state.evaluations;
  }
  progress.begin_stage("restricted Delaunay triangulation", 1);
  const RvdSums final_sums = computer.compute(seeds, &out.topology, options.threads);
  out.energy_final = final_sums.energy;
  if (out.lloyd_done == 0) out.energy_initial = final_sums.energy;

  // Output vertices: the seeds with a cell, onto the surface when asked.
  std::vector<Vec3> placed = seeds;
  if (options.project_seeds) {
    const detail::TriangleTree tree(mesh);
    for (Vec3& p : placed) p = tree.closest_point(p);
  }
  std::vector<std::uint32_t> index(seeds.size(), UINT32_MAX);
  for (const auto& t : out.topology.triangles)
    for (std::uint32_t v : t)
      if (index[v] == UINT32_MAX) index[v] = static_cast<std::uint32_t>(out.mesh.add_vertex(centre + scale * placed[v]));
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
