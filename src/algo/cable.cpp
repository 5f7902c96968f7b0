#include "algo/cable.h"

#include <CGAL/Mean_curvature_flow_skeletonization.h>
#include <CGAL/extract_mean_curvature_flow_skeleton.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <numeric>
#include <queue>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include "algo/verify.h"
#include "core/errors.h"

namespace um::cable_detail {
using Kernel = CGAL::Simple_cartesian<double>;
using CgalMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Skeletonization = CGAL::Mean_curvature_flow_skeletonization<CgalMesh>;
using Skeleton = Skeletonization::Skeleton;
using MesoEdge = boost::graph_traits<Skeletonization::Meso_skeleton>::edge_descriptor;
}  // namespace um::cable_detail

// CGAL 5.5 collapses the meso-skeleton's short edges in the order of a std::set of edge
// descriptors, which compares halfedge addresses: the skeleton then depends on where the heap
// put them, and two runs in one process can differ. Ordering the edges by their halfedge ids
// makes the contraction deterministic: the skeletonization numbers the halfedges in list order
// when it starts and at the end of every split phase, and collapsing (the only user of the set)
// creates none, so the ids are unique and fixed while the set lives.
template <>
struct std::less<um::cable_detail::MesoEdge> {
  bool operator()(const um::cable_detail::MesoEdge& a, const um::cable_detail::MesoEdge& b) const {
    return key(a) < key(b);
  }
  static std::size_t key(const um::cable_detail::MesoEdge& e) {
    const auto h = e.halfedge();
    return std::min<std::size_t>(h->id(), h->opposite()->id());
  }
};

namespace um {

namespace {

using namespace cable_detail;

constexpr double kPi = 3.14159265358979323846;
// Components this small are one compartment each: contraction has nothing to work with.
constexpr std::size_t kMinTrianglesToSkeletonize = 16;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// One undirected mesh edge: u -> v is its direction in triangle t0, v -> u in t1.
struct MeshEdge {
  std::uint32_t u, v, t0, t1;
};

/// The edges of a closed, manifold, consistently oriented mesh, or a TopologyError that says
/// where it is not.
std::vector<MeshEdge> paired_edges(const SurfaceMesh& mesh) {
  const auto& tris = mesh.triangles();
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> half;  // (from, to, triangle)
  half.reserve(tris.size() * 3);
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) half.emplace_back(tris[t][k], tris[t][(k + 1) % 3], t);
  std::sort(half.begin(), half.end());
  auto find_half = [&](std::uint32_t a, std::uint32_t b) {
    auto it = std::lower_bound(half.begin(), half.end(), std::make_tuple(a, b, std::uint32_t{0}));
    std::size_t n = 0;
    std::uint32_t t = 0;
    for (; it != half.end() && std::get<0>(*it) == a && std::get<1>(*it) == b; ++it, ++n) t = std::get<2>(*it);
    return std::make_pair(n, t);
  };
  const std::string todo = "the cable reduction needs a closed, manifold, outward mesh: certify it with "
                           "`ultramesh-cli verify` and reconstruct or repair it first";
  std::vector<MeshEdge> edges;
  edges.reserve(tris.size() * 3 / 2);
  for (const auto& [a, b, t] : half) {
    const auto [same, t_same] = find_half(a, b);
    if (same != 1)
      throw TopologyError("edge " + std::to_string(a) + "-" + std::to_string(b) + " is used " +
                          std::to_string(same) + " times in the same direction (" + todo + ")");
    const auto [opposite, t_opp] = find_half(b, a);
    if (opposite != 1)
      throw TopologyError("edge " + std::to_string(a) + "-" + std::to_string(b) +
                          (opposite == 0 ? " is a boundary edge" : " is non-manifold") + " (" + todo + ")");
    if (a < b) edges.push_back({a, b, t, t_opp});
  }
  return edges;
}

double tet_volume(Vec3 o, Vec3 a, Vec3 b, Vec3 c) { return dot(a - o, cross(b - o, c - o)) / 6.0; }

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  /// Joins the sets of a and b under the smaller root (so roots, and what is ordered by them,
  /// do not depend on the order of the unions). Returns false when they were one set already.
  bool unite(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    parent[std::max(a, b)] = std::min(a, b);
    return true;
  }
};

/// The mesh edges between two regions and whether they form one simple ring.
struct InterfaceGroup {
  int a, b;                       // region roots, a < b
  std::vector<std::uint32_t> edges;  // indices into the edge list
  bool ring = false;
  double perimeter = 0;
  Vec3 centroid{};
};

/// Sets the ring's perimeter and its length-weighted centroid (kept as it was for a ring of no
/// length).
void measure_ring(InterfaceGroup& g, const std::vector<MeshEdge>& edges, const std::vector<Vec3>& pos) {
  g.perimeter = 0;
  Vec3 weighted{};
  for (std::uint32_t e : g.edges) {
    const Vec3 p = pos[edges[e].u], q = pos[edges[e].v];
    const double len = norm(q - p);
    g.perimeter += len;
    weighted = weighted + (0.5 * len) * (p + q);
  }
  if (g.perimeter > 0) g.centroid = (1.0 / g.perimeter) * weighted;
}

/// Groups the edges whose two triangles lie in different regions by the pair of regions.
std::vector<InterfaceGroup> interfaces_of(const std::vector<MeshEdge>& edges, const std::vector<int>& region_of_triangle,
                                          const std::vector<Vec3>& pos) {
  std::vector<std::tuple<int, int, std::uint32_t>> keyed;
  for (std::uint32_t e = 0; e < edges.size(); ++e) {
    const int r0 = region_of_triangle[edges[e].t0], r1 = region_of_triangle[edges[e].t1];
    if (r0 != r1) keyed.emplace_back(std::min(r0, r1), std::max(r0, r1), e);
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<InterfaceGroup> groups;
  for (std::size_t i = 0; i < keyed.size();) {
    InterfaceGroup g{std::get<0>(keyed[i]), std::get<1>(keyed[i]), {}, false, 0, {}};
    for (; i < keyed.size() && std::get<0>(keyed[i]) == g.a && std::get<1>(keyed[i]) == g.b; ++i)
      g.edges.push_back(std::get<2>(keyed[i]));
    // A simple ring: every vertex of the group meets exactly two of its edges, and walking from
    // one edge visits them all.
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> at_vertex;
    for (std::uint32_t e : g.edges) {
      at_vertex[edges[e].u].push_back(e);
      at_vertex[edges[e].v].push_back(e);
    }
    bool degree_two = true;
    for (const auto& kv : at_vertex) degree_two = degree_two && kv.second.size() == 2;
    if (degree_two && at_vertex.size() == g.edges.size()) {
      std::size_t walked = 0;
      std::uint32_t e = g.edges.front(), v = edges[e].v;
      do {
        ++walked;
        const auto& two = at_vertex[v];
        e = two[0] == e ? two[1] : two[0];
        v = edges[e].u == v ? edges[e].v : edges[e].u;
      } while (e != g.edges.front() && walked <= g.edges.size());
      g.ring = walked == g.edges.size();
    }
    g.centroid = pos[edges[g.edges.front()].u];
    measure_ring(g, edges, pos);
    groups.push_back(std::move(g));
  }
  return groups;
}

struct RegionStats {
  double area = 0, volume = 0;
  Vec3 weighted_centroids{};  // sum of triangle centroids times triangle areas
  Vec3 centroid() const { return area > 0 ? (1.0 / area) * weighted_centroids : weighted_centroids; }
  std::size_t triangles = 0;
  std::map<int, int> neighbours;  // neighbour region -> interface group index
  double diameter() const { return area > 0 ? 4.0 * volume / area : 0.0; }
  double length() const { return volume > 0 ? area * area / (4.0 * kPi * volume) : 0.0; }
  /// Length over diameter of the equivalent cylinder; 0 when the closed volume is not positive.
  double aspect() const { return volume > 0 && area > 0 ? length() / diameter() : 0.0; }
};

/// Area, closed volume and neighbours of every region root.
std::map<int, RegionStats> region_stats(const SurfaceMesh& mesh, const std::vector<MeshEdge>& edges,
                                        const std::vector<int>& region_of_triangle,
                                        const std::vector<InterfaceGroup>& groups, Vec3 origin) {
  const auto& pos = mesh.positions();
  const auto& tris = mesh.triangles();
  std::map<int, RegionStats> stats;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    RegionStats& s = stats[region_of_triangle[t]];
    const Vec3 a = pos[tris[t][0]], b = pos[tris[t][1]], c = pos[tris[t][2]];
    const double triangle_area = 0.5 * norm(cross(b - a, c - a));
    s.area += triangle_area;
    s.weighted_centroids = s.weighted_centroids + (triangle_area / 3.0) * (a + b + c);
    s.volume += tet_volume(origin, a, b, c);
    ++s.triangles;
  }
  for (std::size_t g = 0; g < groups.size(); ++g) {
    stats[groups[g].a].neighbours[groups[g].b] = static_cast<int>(g);
    stats[groups[g].b].neighbours[groups[g].a] = static_cast<int>(g);
    for (std::uint32_t e : groups[g].edges) {
      // The fan triangle closing the region of t0 runs v -> u -> centroid (the edge reversed,
      // outward for that region); the region of t1 gets the same triangle reversed.
      const MeshEdge& me = edges[e];
      const double v = tet_volume(origin, pos[me.v], pos[me.u], groups[g].centroid);
      stats[region_of_triangle[me.t0]].volume += v;
      stats[region_of_triangle[me.t1]].volume -= v;
    }
  }
  return stats;
}

/// The connected components of the mesh by shared edges, as triangle lists.
std::vector<std::vector<std::uint32_t>> edge_components(std::size_t triangles, const std::vector<MeshEdge>& edges) {
  UnionFind uf(triangles);
  for (const MeshEdge& e : edges) uf.unite(static_cast<int>(e.t0), static_cast<int>(e.t1));
  std::map<int, std::vector<std::uint32_t>> by_root;
  for (std::uint32_t t = 0; t < triangles; ++t) by_root[uf.find(static_cast<int>(t))].push_back(t);
  std::vector<std::vector<std::uint32_t>> out;
  for (auto& kv : by_root) out.push_back(std::move(kv.second));
  return out;
}

struct SkeletonPoint {
  Vec3 position;
};

/// Contracts one component and returns, for each of its mesh vertices (global index), the
/// global index of the skeleton vertex it collapsed to; appends the skeleton points.
void skeletonize_component(const SurfaceMesh& mesh, const std::vector<std::uint32_t>& component_triangles,
                           const CableOptions& options, Progress& progress, std::vector<int>& skeleton_of_vertex,
                           std::vector<SkeletonPoint>& skeleton_points,
                           std::vector<std::pair<int, int>>& skeleton_edges,
                           std::size_t& iterations, double progress_from, double progress_to) {
  const auto& pos = mesh.positions();
  const auto& tris = mesh.triangles();
  CgalMesh sm;
  std::unordered_map<std::uint32_t, CgalMesh::Vertex_index> local;
  std::vector<std::uint32_t> global_of_local;
  for (std::uint32_t t : component_triangles)
    for (std::uint32_t v : tris[t])
      if (local.find(v) == local.end()) {
        local[v] = sm.add_vertex(Kernel::Point_3(pos[v].x, pos[v].y, pos[v].z));
        global_of_local.push_back(v);
      }
  for (std::uint32_t t : component_triangles)
    if (sm.add_face(local[tris[t][0]], local[tris[t][1]], local[tris[t][2]]) == CgalMesh::null_face())
      throw TopologyError("triangle " + std::to_string(t) + " could not join its neighbours (a non-manifold vertex?); "
                          "certify the mesh with `ultramesh-cli verify` and repair it first");

  Skeletonization mcs(sm);
  mcs.set_quality_speed_tradeoff(options.quality_speed_tradeoff);
  mcs.set_medially_centered_speed_tradeoff(options.medially_centered_speed_tradeoff);
  mcs.set_is_medially_centered(options.medially_centered);
  mcs.set_area_variation_factor(options.area_variation_factor);
  mcs.set_max_iterations(options.max_iterations);
  if (options.min_edge_length > 0) mcs.set_min_edge_length(options.min_edge_length);

  // contract_until_convergence(), one step at a time so that it can be cancelled.
  const double original_area = CGAL::Polygon_mesh_processing::area(sm);
  double last_area = 0;
  for (std::size_t it = 0;; ++it) {
    progress.throw_if_cancelled();
    mcs.contract_geometry();
    mcs.collapse_edges();
    mcs.split_faces();
    mcs.detect_degeneracies();
    ++iterations;
    const double area = CGAL::Polygon_mesh_processing::area(mcs.meso_skeleton());
    const double ratio = original_area > 0 ? std::fabs(last_area - area) / original_area : 0;
    // The area change falls roughly geometrically to the threshold: report its logarithm.
    const double done = ratio > 0 ? std::log(ratio) / std::log(options.area_variation_factor) : 1.0;
    progress.advance(progress_from + (progress_to - progress_from) * std::clamp(done, 0.0, 1.0));
    if (ratio < options.area_variation_factor || it + 1 >= options.max_iterations) break;
    last_area = area;
  }
  Skeleton skeleton;
  mcs.convert_to_skeleton(skeleton);
  const int offset = static_cast<int>(skeleton_points.size());
  std::vector<int> skeleton_of_local(global_of_local.size(), -1);
  for (auto vd : boost::make_iterator_range(boost::vertices(skeleton))) {
    const auto& p = skeleton[vd].point;
    skeleton_points.push_back({{p.x(), p.y(), p.z()}});
    for (auto input : skeleton[vd].vertices) skeleton_of_local[input.idx()] = offset + static_cast<int>(vd);
  }
  for (std::size_t v = 0; v < global_of_local.size(); ++v)
    skeleton_of_vertex[global_of_local[v]] = skeleton_of_local[v];
  for (auto ed : boost::make_iterator_range(boost::edges(skeleton)))
    skeleton_edges.emplace_back(offset + static_cast<int>(boost::source(ed, skeleton)),
                                offset + static_cast<int>(boost::target(ed, skeleton)));
}

/// Groups of skeleton vertices (see step 2 of build_cable_model): an id per skeleton vertex.
std::vector<int> skeleton_groups(const std::vector<SkeletonPoint>& points, const std::vector<std::pair<int, int>>& skel_edges,
                                 const std::vector<int>& skeleton_of_vertex, const std::vector<Vec3>& pos,
                                 double min_aspect) {
  const int S = static_cast<int>(points.size());
  std::vector<std::vector<int>> adj(S);
  for (const auto& [a, b] : skel_edges)
    if (a != b) adj[a].push_back(b), adj[b].push_back(a);
  for (auto& n : adj) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  // Local radius: the mean distance from a skeleton vertex to the mesh vertices it holds.
  std::vector<double> radius(S, 0.0);
  std::vector<std::size_t> held(S, 0);
  for (std::size_t v = 0; v < pos.size(); ++v) {
    const int s = skeleton_of_vertex[v];
    if (s < 0) continue;
    radius[s] += norm(pos[v] - points[s].position);
    ++held[s];
  }
  for (int s = 0; s < S; ++s) radius[s] = held[s] ? radius[s] / held[s] : 0.0;

  std::vector<int> group(S, -1);
  int next = 0;
  auto is_node = [&](int s) { return adj[s].size() != 2; };
  for (int s = 0; s < S; ++s)
    if (adj[s].size() >= 3 || adj[s].empty()) group[s] = next++;
  // Walks the chain that leaves `from` through `first`, grouping its degree-2 vertices.
  auto walk = [&](int from, int first) {
    std::vector<int> chain;
    int prev = from, cur = first;
    while (!is_node(cur) && group[cur] < 0) {
      chain.push_back(cur);
      group[cur] = -2;  // on this walk
      const int nxt = adj[cur][0] == prev ? adj[cur][1] : adj[cur][0];
      prev = cur, cur = nxt;
    }
    const int end = cur;
    std::vector<std::size_t> starts;  // index in chain where each new group starts
    double along = 0, radius_sum = 0;
    std::size_t in_group = 0;
    for (std::size_t k = 0; k < chain.size(); ++k) {
      const int v = chain[k];
      const Vec3 before = k == 0 ? points[from].position : points[chain[k - 1]].position;
      if (k == 0) {
        starts.push_back(0);
      } else {
        along += norm(points[v].position - before);
        const double diameter = 2 * radius_sum / static_cast<double>(std::max<std::size_t>(in_group, 1));
        if (along >= min_aspect * diameter) {
          starts.push_back(k);
          along = 0, radius_sum = 0, in_group = 0;
        }
      }
      radius_sum += radius[v];
      ++in_group;
    }
    // A short remainder at the end of the chain joins the group before it.
    if (starts.size() >= 2 && min_aspect > 0) {
      double rest = 0, rsum = 0;
      for (std::size_t k = starts.back(); k < chain.size(); ++k) {
        rsum += radius[chain[k]];
        if (k > starts.back()) rest += norm(points[chain[k]].position - points[chain[k - 1]].position);
      }
      const double diameter = 2 * rsum / static_cast<double>(chain.size() - starts.back());
      if (rest < 0.5 * min_aspect * diameter) starts.pop_back();
    }
    int current = -1;
    for (std::size_t k = 0, si = 0; k < chain.size(); ++k) {
      if (si < starts.size() && starts[si] == k) current = next++, ++si;
      group[chain[k]] = current;
    }
    // A tip joins the group next to it.
    const int near_from = chain.empty() ? group[end] : group[chain.front()];
    const int near_end = chain.empty() ? group[from] : group[chain.back()];
    if (adj[from].size() == 1 && group[from] < 0 && near_from >= 0) group[from] = near_from;
    if (adj[end].size() == 1 && group[end] < 0 && near_end >= 0) group[end] = near_end;
  };
  for (int s = 0; s < S; ++s)
    if (is_node(s) && !adj[s].empty())
      for (int n : adj[s])
        if (group[n] < 0 || (is_node(n) && group[n] < 0)) walk(s, n);
  // Two tips joined directly, and closed loops with no node.
  for (int s = 0; s < S; ++s) {
    if (group[s] >= 0) continue;
    if (is_node(s)) {
      group[s] = next++;
      for (int n : adj[s])
        if (group[n] < 0) group[n] = group[s];
      continue;
    }
    group[s] = next++;  // a cycle: s starts it, the walk groups the rest
    walk(s, adj[s][0]);
  }
  return group;
}

/// Regions from triangle groups: edge-connected pieces of one group, each piece other than the
/// largest of its group merged into the neighbouring piece it shares most edges with. Returns a
/// region id per triangle (0..count-1).
std::vector<int> absorbed_pieces(const std::vector<int>& group_of_triangle, const std::vector<MeshEdge>& edges,
                                 std::size_t& count) {
  const std::size_t T = group_of_triangle.size();
  UnionFind pieces(T);
  for (const MeshEdge& e : edges)
    if (group_of_triangle[e.t0] == group_of_triangle[e.t1]) pieces.unite(static_cast<int>(e.t0), static_cast<int>(e.t1));
  std::vector<int> piece(T);
  std::unordered_map<int, int> id_of_root;
  for (std::size_t t = 0; t < T; ++t) {
    const int root = pieces.find(static_cast<int>(t));
    auto it = id_of_root.find(root);
    if (it == id_of_root.end()) it = id_of_root.emplace(root, static_cast<int>(id_of_root.size())).first;
    piece[t] = it->second;
  }
  const std::size_t P = id_of_root.size();
  std::vector<std::size_t> size(P, 0);
  std::vector<int> group_of_piece(P);
  for (std::size_t t = 0; t < T; ++t) ++size[piece[t]], group_of_piece[piece[t]] = group_of_triangle[t];
  std::map<int, int> largest;  // group -> its largest piece
  for (std::size_t p = 0; p < P; ++p) {
    auto it = largest.find(group_of_piece[p]);
    if (it == largest.end() || size[p] > size[it->second]) largest[group_of_piece[p]] = static_cast<int>(p);
  }
  std::map<std::pair<int, int>, std::size_t> shared;  // (fragment, neighbour piece) -> edges
  for (const MeshEdge& e : edges) {
    const int a = piece[e.t0], b = piece[e.t1];
    if (a == b) continue;
    shared[{a, b}]++;
    shared[{b, a}]++;
  }
  UnionFind merged(P);
  std::map<int, std::pair<std::size_t, int>> best;  // fragment -> (edges, neighbour)
  for (const auto& [key, n] : shared) {
    const int frag = key.first;
    if (largest[group_of_piece[frag]] == frag) continue;
    auto& b = best[frag];
    if (n > b.first) b = {n, key.second};
  }
  for (const auto& [frag, b] : best) {
    const int x = merged.find(frag), y = merged.find(b.second);
    if (x != y) merged.parent[x] = y;
  }
  std::unordered_map<int, int> compact;
  std::vector<int> region(T);
  for (std::size_t t = 0; t < T; ++t) {
    const int root = merged.find(piece[t]);
    auto it = compact.find(root);
    if (it == compact.end()) it = compact.emplace(root, static_cast<int>(compact.size())).first;
    region[t] = it->second;
  }
  count = compact.size();
  return region;
}

Vec3 triangle_centroid(const SurfaceMesh& mesh, std::size_t t) {
  const auto& tri = mesh.triangles()[t];
  const auto& p = mesh.positions();
  return (1.0 / 3.0) * (p[tri[0]] + p[tri[1]] + p[tri[2]]);
}

/// The triangles reached from `seed` across mesh edges, in the order they are reached
/// (depth first): `may_enter(edge, triangle)` says whether the walk may cross that edge into
/// that triangle.
template <class MayEnter>
std::vector<std::uint32_t> flood_triangles(std::uint32_t seed, const std::vector<MeshEdge>& edges,
                                           const std::vector<std::array<std::uint32_t, 3>>& edges_of_triangle,
                                           MayEnter may_enter) {
  std::vector<std::uint32_t> reached, stack{seed};
  std::unordered_set<std::uint32_t> visited{seed};
  while (!stack.empty()) {
    const std::uint32_t t = stack.back();
    stack.pop_back();
    reached.push_back(t);
    for (std::uint32_t e : edges_of_triangle[t]) {
      const std::uint32_t o = edges[e].t0 == t ? edges[e].t1 : edges[e].t0;
      if (may_enter(e, o) && visited.insert(o).second) stack.push_back(o);
    }
  }
  return reached;
}

/// Straightens the interface `g` (a legal ring between regions g.a and g.b): fits a plane to
/// the ring by least squares, and moves the boundary between the two regions to the loop of
/// edges where their triangles change side of that plane (the loop nearest the ring's
/// centroid). Refused, leaving everything as it was, when that loop is not one simple ring, does
/// not split the two regions into two connected pieces, or would move a triangle that touches a
/// third region. Returns whether the interface moved; updates `g` when it did.
bool cut_along_fitted_plane(InterfaceGroup& g, const SurfaceMesh& mesh, const std::vector<MeshEdge>& edges,
                            const std::vector<std::array<std::uint32_t, 3>>& edges_of_triangle,
                            std::vector<int>& region_of_triangle) {
  if (!g.ring || g.edges.size() < 3) return false;
  const auto& pos = mesh.positions();
  const int a = g.a, b = g.b;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::uint32_t e : g.edges) {
    const Vec3 p = pos[edges[e].u], q = pos[edges[e].v];
    const Vec3 d = 0.5 * (p + q) - g.centroid;
    const Eigen::Vector3d dv(d.x, d.y, d.z);
    cov += norm(q - p) * dv * dv.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d nv = eig.eigenvectors().col(0);
  Vec3 n{nv.x(), nv.y(), nv.z()};
  double towards_b = 0;
  for (std::uint32_t e : g.edges) {
    const MeshEdge& me = edges[e];
    const bool t0_in_b = region_of_triangle[me.t0] == b;
    const Vec3 cb = triangle_centroid(mesh, t0_in_b ? me.t0 : me.t1);
    const Vec3 ca = triangle_centroid(mesh, t0_in_b ? me.t1 : me.t0);
    towards_b += dot(cb - ca, n);
  }
  if (towards_b < 0) n = -1.0 * n;
  if (!(norm(n) > 0)) return false;

  // The two regions (they are edge-connected) and each triangle's side.
  const std::vector<std::uint32_t> united =
      flood_triangles(edges[g.edges.front()].t0, edges, edges_of_triangle, [&](std::uint32_t, std::uint32_t o) {
        return region_of_triangle[o] == a || region_of_triangle[o] == b;
      });
  std::unordered_map<std::uint32_t, bool> plus_side;
  for (std::uint32_t t : united) plus_side[t] = dot(triangle_centroid(mesh, t) - g.centroid, n) >= 0;
  // Edges where the side changes, grouped into connected loops by shared vertices.
  std::vector<std::uint32_t> change;
  for (std::uint32_t t : united)
    for (std::uint32_t e : edges_of_triangle[t]) {
      const MeshEdge& me = edges[e];
      if (me.t0 != t) continue;  // each edge once
      auto o = plus_side.find(me.t1);
      if (o != plus_side.end() && o->second != plus_side[t]) change.push_back(e);
    }
  if (change.empty()) return false;
  std::unordered_map<std::uint32_t, int> vertex_slot;
  for (std::uint32_t e : change)
    for (std::uint32_t v : {edges[e].u, edges[e].v}) vertex_slot.emplace(v, static_cast<int>(vertex_slot.size()));
  UnionFind loops(vertex_slot.size());
  for (std::uint32_t e : change) {
    const int x = loops.find(vertex_slot[edges[e].u]), y = loops.find(vertex_slot[edges[e].v]);
    if (x != y) loops.parent[x] = y;
  }
  std::map<int, double> nearest;  // loop -> smallest distance of an edge midpoint to the centroid
  for (std::uint32_t e : change) {
    const int l = loops.find(vertex_slot[edges[e].u]);
    const double d = norm(0.5 * (pos[edges[e].u] + pos[edges[e].v]) - g.centroid);
    auto it = nearest.find(l);
    if (it == nearest.end() || d < it->second) nearest[l] = d;
  }
  int chosen = nearest.begin()->first;
  for (const auto& [l, d] : nearest)
    if (d < nearest[chosen]) chosen = l;
  std::vector<std::uint32_t> loop;
  for (std::uint32_t e : change)
    if (loops.find(vertex_slot[edges[e].u]) == chosen) loop.push_back(e);
  {
    std::unordered_map<std::uint32_t, int> degree;
    for (std::uint32_t e : loop) ++degree[edges[e].u], ++degree[edges[e].v];
    for (const auto& kv : degree)
      if (kv.second != 2) return false;
    if (degree.size() != loop.size()) return false;  // one cycle: as many vertices as edges, connected
  }
  // Flood the minus side of the loop without crossing it: that becomes region a.
  const std::unordered_set<std::uint32_t> is_loop_edge(loop.begin(), loop.end());
  const MeshEdge& first = edges[loop.front()];
  const std::uint32_t seed = plus_side[first.t0] ? first.t1 : first.t0;
  const std::vector<std::uint32_t> side_a =
      flood_triangles(seed, edges, edges_of_triangle,
                      [&](std::uint32_t e, std::uint32_t o) { return !is_loop_edge.count(e) && plus_side.count(o); });
  const std::unordered_set<std::uint32_t> in_a(side_a.begin(), side_a.end());
  for (std::uint32_t e : loop)
    if (in_a.count(edges[e].t0) && in_a.count(edges[e].t1)) return false;  // the loop does not separate
  if (in_a.size() == united.size()) return false;
  // The rest must be connected, and no triangle next to a third region may change region.
  {
    std::uint32_t start = 0;
    for (std::uint32_t t : united)
      if (!in_a.count(t)) {
        start = t;
        break;
      }
    const std::size_t side_b =
        flood_triangles(start, edges, edges_of_triangle,
                        [&](std::uint32_t, std::uint32_t o) { return plus_side.count(o) && !in_a.count(o); })
            .size();
    if (side_b + in_a.size() != united.size()) return false;
  }
  for (std::uint32_t t : united) {
    const bool to_a = in_a.count(t) != 0;
    if (to_a == (region_of_triangle[t] == a)) continue;
    for (std::uint32_t e : edges_of_triangle[t]) {
      const std::uint32_t o = edges[e].t0 == t ? edges[e].t1 : edges[e].t0;
      const int r = region_of_triangle[o];
      if (r != a && r != b) return false;
    }
  }
  for (std::uint32_t t : united) region_of_triangle[t] = in_a.count(t) ? a : b;
  g.edges = loop;
  measure_ring(g, edges, pos);
  g.ring = true;
  return true;
}

}  // namespace

CableModel build_cable_model(const SurfaceMesh& mesh, const CableOptions& options, Progress& progress) {
  CableModel model;
  if (mesh.num_triangles() == 0) throw TopologyError("the mesh has no triangles: nothing to reduce to a cable");
  const auto& pos = mesh.positions();
  const auto& tris = mesh.triangles();
  const std::vector<MeshEdge> edges = paired_edges(mesh);
  model.mesh_area = mesh.area();
  model.mesh_volume = mesh.signed_volume();
  if (!(model.mesh_volume > 0))
    throw TopologyError("the mesh encloses a volume of " + std::to_string(model.mesh_volume) +
                        ": its triangles face inward (reverse them, or certify the mesh with `ultramesh-cli verify`)");
  const Box3 box = mesh.bounding_box();
  const Vec3 origin = 0.5 * (box.lo + box.hi);

  // The contraction runs on one core; the exact self-intersection test runs beside it on the
  // other and costs no wall time. (A future from std::async waits for its task when destroyed,
  // so an exception below leaves no thread behind; cancellation reaches it through `checking`.)
  Progress checking;
  checking.follow_cancellation_of(&progress);
  std::future<MeshCertificate> input_check;
  if (options.check_self_intersections)
    input_check = std::async(std::launch::async, [&] { return certify_mesh(mesh, checking); });

  // 1. Contraction and surgery, per connected component.
  auto t0 = std::chrono::steady_clock::now();
  progress.begin_stage("contracting the mesh to a skeleton", 0.85);
  const auto components = edge_components(tris.size(), edges);
  model.components = components.size();
  std::vector<int> skeleton_of_vertex(pos.size(), -1);
  std::vector<SkeletonPoint> skeleton_points;
  std::vector<std::pair<int, int>> skeleton_edges;
  std::size_t done_triangles = 0;
  for (const auto& comp : components) {
    const double from = static_cast<double>(done_triangles) / tris.size();
    done_triangles += comp.size();
    const double to = static_cast<double>(done_triangles) / tris.size();
    if (comp.size() < kMinTrianglesToSkeletonize) {
      // One skeleton point at the component's vertex mean holds all its vertices.
      Vec3 mean{};
      std::size_t n = 0;
      for (std::uint32_t t : comp)
        for (std::uint32_t v : tris[t]) mean = mean + pos[v], ++n;
      skeleton_points.push_back({(1.0 / n) * mean});
      for (std::uint32_t t : comp)
        for (std::uint32_t v : tris[t]) skeleton_of_vertex[v] = static_cast<int>(skeleton_points.size() - 1);
      continue;
    }
    skeletonize_component(mesh, comp, options, progress, skeleton_of_vertex, skeleton_points, skeleton_edges,
                          model.contraction_iterations, from, to);
  }
  model.skeleton_vertices = skeleton_points.size();
  model.skeleton_edges = skeleton_edges.size();
  // A vertex the skeletonization did not list takes the skeleton vertex of a listed neighbour.
  for (bool changed = true; changed;) {
    changed = false;
    for (const MeshEdge& e : edges) {
      int& su = skeleton_of_vertex[e.u];
      int& sv = skeleton_of_vertex[e.v];
      if (su < 0 && sv >= 0) su = sv, changed = true;
      if (sv < 0 && su >= 0) sv = su, changed = true;
    }
  }
  model.seconds_contraction = seconds_since(t0);

  // 2. Regions. The skeleton's chains (paths between branch points and tips) are cut into
  // groups of consecutive skeleton vertices at least min_aspect local diameters long; a branch
  // point is a group of its own and a tip joins its chain's last group. A triangle belongs to
  // the group of most of its corners; each edge-connected piece of one group is a region, and
  // a group's pieces other than its largest (fragments the contraction scattered) join the
  // neighbouring piece they share most edges with.
  t0 = std::chrono::steady_clock::now();
  progress.begin_stage("segmenting the surface", 0.1);
  std::vector<int> group_of_skeleton = skeleton_groups(skeleton_points, skeleton_edges, skeleton_of_vertex, pos,
                                                       options.min_aspect);
  std::vector<int> skeleton_of_triangle(tris.size()), group_of_triangle(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const int a = skeleton_of_vertex[tris[t][0]], b = skeleton_of_vertex[tris[t][1]], c = skeleton_of_vertex[tris[t][2]];
    skeleton_of_triangle[t] = (a == b || a == c) ? a : (b == c ? b : std::min({a, b, c}));
    const int ga = group_of_skeleton[a], gb = group_of_skeleton[b], gc = group_of_skeleton[c];
    group_of_triangle[t] = (ga == gb || ga == gc) ? ga : (gb == gc ? gb : std::min({ga, gb, gc}));
  }
  std::vector<int> region_of_triangle = absorbed_pieces(group_of_triangle, edges, model.initial_regions);
  std::vector<std::array<std::uint32_t, 3>> edges_of_triangle(tris.size());
  {
    std::vector<int> filled(tris.size(), 0);
    for (std::uint32_t e = 0; e < edges.size(); ++e) {
      edges_of_triangle[edges[e].t0][filled[edges[e].t0]++] = e;
      edges_of_triangle[edges[e].t1][filled[edges[e].t1]++] = e;
    }
  }

  // 3. Refinement: merge until every interface is one ring, then merge short pieces.
  UnionFind regions(model.initial_regions);
  auto relabel = [&] {
    for (std::size_t t = 0; t < tris.size(); ++t) region_of_triangle[t] = regions.find(region_of_triangle[t]);
  };
  bool planes_fitted = !options.fit_planes;
  std::vector<InterfaceGroup> groups;
  std::map<int, RegionStats> stats;
  auto merge_into = [&](int from, int into) { regions.parent[regions.find(from)] = regions.find(into); };
  for (;;) {
    progress.throw_if_cancelled();
    relabel();
    groups = interfaces_of(edges, region_of_triangle, pos);
    stats = region_stats(mesh, edges, region_of_triangle, groups, origin);
    // Illegal interfaces first: the smaller region (by area) joins the larger; one merge per
    // region per round so that the decisions of a round do not depend on each other.
    std::vector<std::size_t> illegal;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (!groups[g].ring) illegal.push_back(g);
    auto smaller_first = [&](int a, int b) {
      const double aa = stats[a].area, ab = stats[b].area;
      return aa != ab ? aa < ab : a > b;
    };
    if (!illegal.empty()) {
      std::sort(illegal.begin(), illegal.end(), [&](std::size_t x, std::size_t y) {
        const double sx = std::min(stats[groups[x].a].area, stats[groups[x].b].area);
        const double sy = std::min(stats[groups[y].a].area, stats[groups[y].b].area);
        return sx != sy ? sx < sy : x < y;
      });
      std::vector<char> touched(model.initial_regions, 0);
      for (std::size_t g : illegal) {
        const int a = groups[g].a, b = groups[g].b;
        if (touched[a] || touched[b]) continue;
        touched[a] = touched[b] = 1;
        if (smaller_first(a, b)) merge_into(a, b);
        else merge_into(b, a);
        ++model.merged_illegal;
      }
      continue;
    }
    if (!planes_fitted) {
      // Every ring is legal: straighten each along its least-squares plane (§4.3.3).
      planes_fitted = true;
      for (InterfaceGroup& g : groups) {
        progress.throw_if_cancelled();
        if (cut_along_fitted_plane(g, mesh, edges, edges_of_triangle, region_of_triangle)) ++model.planes_cut;
        else ++model.planes_kept;
      }
      continue;
    }
    // Short pieces, and any region whose closed volume is not positive, join the neighbour of
    // closest diameter. Only regions with at most two neighbours (chain pieces and tips) are
    // merged, and not into a neighbour they share a third region with (that would leave two
    // rings between one pair of regions).
    std::vector<int> candidates;
    for (const auto& [r, s] : stats)
      if (s.volume <= 0 || (options.min_aspect > 0 && s.neighbours.size() <= 2 && !s.neighbours.empty() &&
                            s.aspect() < options.min_aspect))
        candidates.push_back(r);
    std::sort(candidates.begin(), candidates.end(), [&](int x, int y) {
      const double ax = stats[x].aspect(), ay = stats[y].aspect();
      return ax != ay ? ax < ay : x < y;
    });
    std::vector<char> touched(model.initial_regions, 0);
    std::size_t merged = 0;
    for (int r : candidates) {
      if (touched[r]) continue;
      const RegionStats& s = stats[r];
      const bool must = s.volume <= 0;
      if (must && s.neighbours.empty()) {
        // A whole component enclosing no volume of its own: the wall of a cavity inside another
        // component. It joins the nearest region with volume, which its negative volume hollows.
        int nearest = -1;
        double best_d = 0;
        for (const auto& [n, ns] : stats) {
          if (n == r || touched[n] || ns.volume <= 0) continue;
          const double d = norm(ns.centroid() - s.centroid());
          if (nearest < 0 || d < best_d) nearest = n, best_d = d;
        }
        if (nearest < 0) continue;
        touched[r] = touched[nearest] = 1;
        merge_into(r, nearest);
        ++model.cavities_merged;
        ++merged;
        continue;
      }
      int best = -1;
      double best_gap = 0;
      for (const auto& [n, g] : s.neighbours) {
        if (touched[n]) continue;
        bool shares = false;
        for (const auto& kv : stats[n].neighbours) shares = shares || (kv.first != r && s.neighbours.count(kv.first));
        if (shares && !must) continue;
        const double gap = std::fabs(stats[n].diameter() - s.diameter());
        if (best < 0 || gap < best_gap) best = n, best_gap = gap;
      }
      if (best < 0) continue;
      touched[r] = touched[best] = 1;
      merge_into(r, best);
      ++merged;
    }
    model.merged_short += merged;
    if (merged == 0) break;
  }
  for (const auto& [r, s] : stats)
    if (!(s.volume > 0))
      throw TopologyError("a region of " + std::to_string(s.triangles) + " triangles closes to a volume of " +
                          std::to_string(s.volume) +
                          " and joins no neighbour: no cylinder has its area and volume (is the mesh outward and "
                          "free of self-intersections? certify it with `ultramesh-cli verify`)");
  model.seconds_regions = seconds_since(t0);

  // 4-5. The tree and the cylinders.
  t0 = std::chrono::steady_clock::now();
  progress.begin_stage("fitting cylinders", 0.05);
  std::vector<int> roots;
  for (const auto& kv : stats) roots.push_back(kv.first);
  std::unordered_map<int, int> compact;  // region root -> 0..R-1 in ascending root order
  for (std::size_t i = 0; i < roots.size(); ++i) compact[roots[i]] = static_cast<int>(i);
  const std::size_t R = roots.size();

  // Maximum spanning forest by ring perimeter; the interfaces left out are cut.
  std::vector<std::size_t> by_perimeter(groups.size());
  std::iota(by_perimeter.begin(), by_perimeter.end(), 0);
  std::sort(by_perimeter.begin(), by_perimeter.end(), [&](std::size_t x, std::size_t y) {
    return groups[x].perimeter != groups[y].perimeter ? groups[x].perimeter > groups[y].perimeter : x < y;
  });
  UnionFind forest(R);
  std::vector<char> in_tree(groups.size(), 0);
  for (std::size_t g : by_perimeter) {
    if (forest.unite(compact[groups[g].a], compact[groups[g].b])) in_tree[g] = 1;
  }
  std::vector<std::vector<std::size_t>> tree_groups(R), all_groups(R);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const int a = compact[groups[g].a], b = compact[groups[g].b];
    all_groups[a].push_back(g);
    all_groups[b].push_back(g);
    if (in_tree[g]) {
      tree_groups[a].push_back(g);
      tree_groups[b].push_back(g);
    } else {
      ++model.cycles_cut;
    }
  }
  std::vector<double> diameter(R), area(R), volume(R);
  std::vector<std::size_t> triangle_count(R);
  for (std::size_t i = 0; i < R; ++i) {
    const RegionStats& s = stats[roots[i]];
    diameter[i] = s.diameter(), area[i] = s.area, volume[i] = s.volume, triangle_count[i] = s.triangles;
  }
  // Skeleton points by region: the region holding most triangles of that skeleton vertex.
  std::vector<std::vector<Vec3>> skeleton_in_region(R);
  {
    std::map<std::pair<int, int>, std::size_t> count;  // (skeleton vertex, region) -> triangles
    for (std::size_t t = 0; t < tris.size(); ++t) ++count[{skeleton_of_triangle[t], compact[region_of_triangle[t]]}];
    std::map<int, std::pair<std::size_t, int>> best;
    for (const auto& [key, n] : count) {
      auto& b = best[key.first];
      if (n > b.first) b = {n, key.second};
    }
    for (const auto& [s, b] : best) skeleton_in_region[b.second].push_back(skeleton_points[s].position);
  }

  // Mesh vertices by region (a vertex in every region of its triangles) and their centroid.
  std::vector<std::vector<Vec3>> vertices_in_region(R);
  std::vector<Vec3> region_centroid(R);
  {
    std::vector<std::pair<int, std::uint32_t>> owned;
    for (std::size_t t = 0; t < tris.size(); ++t)
      for (std::uint32_t v : tris[t]) owned.emplace_back(compact[region_of_triangle[t]], v);
    std::sort(owned.begin(), owned.end());
    owned.erase(std::unique(owned.begin(), owned.end()), owned.end());
    for (const auto& [r, v] : owned) vertices_in_region[r].push_back(pos[v]);
    for (std::size_t r = 0; r < R; ++r) {
      Vec3 sum{};
      for (const Vec3& p : vertices_in_region[r]) sum = sum + p;
      region_centroid[r] = vertices_in_region[r].empty() ? sum : (1.0 / vertices_in_region[r].size()) * sum;
    }
  }
  // Roots: per tree the region of largest diameter; sections in breadth-first order.
  std::map<int, int> tree_root;  // forest root -> region
  for (std::size_t i = 0; i < R; ++i) {
    const int f = forest.find(static_cast<int>(i));
    auto it = tree_root.find(f);
    if (it == tree_root.end() || diameter[i] > diameter[it->second]) tree_root[f] = static_cast<int>(i);
  }
  std::vector<int> section_of_region(R, -1);
  std::vector<double> attach_t(groups.size(), 1.0);  // where the child of each tree interface attaches
  auto other_side = [&](std::size_t g, int region) {
    const int a = compact[groups[g].a], b = compact[groups[g].b];
    return a == region ? b : a;
  };
  for (const auto& [f, root] : tree_root) {
    std::queue<std::pair<int, int>> todo;  // (region, interface towards the parent or -1)
    todo.push({root, -1});
    while (!todo.empty()) {
      const auto [r, up] = todo.front();
      todo.pop();
      CableSection sec;
      sec.parent_interface = up;
      sec.area = area[r], sec.volume = volume[r], sec.triangles = triangle_count[r];
      sec.diameter = diameter[r];
      sec.length = volume[r] > 0 ? area[r] * area[r] / (4 * kPi * volume[r]) : 0.0;
      for (std::size_t g : all_groups[r]) sec.interfaces.push_back(static_cast<int>(g));
      std::vector<std::size_t> children;
      for (std::size_t g : tree_groups[r])
        if (static_cast<int>(g) != up) children.push_back(g);
      // The 0 and 1 rings.
      int ring0 = up, ring1 = -1;
      if (up >= 0) {
        double best = 0;
        for (std::size_t g : children) {
          const double d = std::fabs(groups[g].perimeter - groups[up].perimeter);
          if (ring1 < 0 || d < best) ring1 = static_cast<int>(g), best = d;
        }
      } else if (children.size() >= 2) {
        double best = -1;
        for (std::size_t i = 0; i < children.size(); ++i)
          for (std::size_t j = i + 1; j < children.size(); ++j) {
            const double d = norm(groups[children[i]].centroid - groups[children[j]].centroid);
            if (d > best) best = d, ring0 = static_cast<int>(children[i]), ring1 = static_cast<int>(children[j]);
          }
      } else if (children.size() == 1) {
        ring1 = static_cast<int>(children[0]);
      }
      // The axis: ring centroids at the ends, the region's skeleton points between, ordered
      // along the direction from one end to the other and kept between the two. At an open end
      // (a tip) the axis runs on to the region's farthest extent in its direction, since the
      // skeleton stops about a radius short of the surface; a region with no ring spans its
      // vertices along their principal direction.
      const std::vector<Vec3>& inner_all = skeleton_in_region[r];
      const std::vector<Vec3>& verts = vertices_in_region[r];
      auto extent_from = [&](Vec3 from, Vec3 towards) {
        const Vec3 d = normalized(towards - from);
        double reach = norm(towards - from);
        for (const Vec3& v : verts) reach = std::max(reach, dot(v - from, d));
        return from + reach * d;
      };
      Vec3 start{}, end{};
      if (ring0 >= 0) start = groups[ring0].centroid;
      if (ring1 >= 0) end = groups[ring1].centroid;
      if (ring0 >= 0 && ring1 < 0) {  // a leaf
        Vec3 far = start;
        for (const Vec3& p : inner_all)
          if (norm(p - start) > norm(far - start)) far = p;
        if (far == start) far = region_centroid[r];
        end = extent_from(start, far);
      } else if (ring0 < 0 && ring1 >= 0) {  // a root at a tip
        Vec3 far = end;
        for (const Vec3& p : inner_all)
          if (norm(p - end) > norm(far - end)) far = p;
        if (far == end) far = region_centroid[r];
        start = extent_from(end, far);
      } else if (ring0 < 0 && ring1 < 0) {  // a whole component
        const Vec3 c = region_centroid[r];
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (const Vec3& v : verts) {
          const Eigen::Vector3d d(v.x - c.x, v.y - c.y, v.z - c.z);
          cov += d * d.transpose();
        }
        const Eigen::Vector3d major = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
        const Vec3 u{major.x(), major.y(), major.z()};
        double lo = 0, hi = 0;
        for (const Vec3& v : verts) lo = std::min(lo, dot(v - c, u)), hi = std::max(hi, dot(v - c, u));
        start = c + lo * u, end = c + hi * u;
      }
      const Vec3 dir = end - start;
      const double dir2 = dot(dir, dir);
      std::vector<std::pair<double, Vec3>> inner;
      for (const Vec3& p : inner_all) {
        const double t = dir2 > 0 ? dot(p - start, dir) / dir2 : 0.5;
        if (t > 0 && t < 1) inner.emplace_back(t, p);
      }
      std::stable_sort(inner.begin(), inner.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
      sec.axis.push_back(start);
      for (const auto& tp : inner) sec.axis.push_back(tp.second);
      sec.axis.push_back(end);
      for (std::size_t k = 1; k < sec.axis.size(); ++k) sec.axis_length += norm(sec.axis[k] - sec.axis[k - 1]);

      const int me = static_cast<int>(model.sections.size());
      section_of_region[r] = me;
      if (up >= 0) {
        const int parent_region = other_side(static_cast<std::size_t>(up), r);
        sec.parent = section_of_region[parent_region];
        sec.parent_x = attach_t[static_cast<std::size_t>(up)];
      }
      model.sections.push_back(std::move(sec));
      // Where each child attaches (Fig. 4.7); children queue in interface order.
      const Vec3 c0 = ring0 >= 0 ? groups[ring0].centroid : start;
      const Vec3 c1 = ring1 >= 0 ? groups[ring1].centroid : end;
      const Vec3 q = 0.5 * (c0 + c1);
      const Vec3 u0 = normalized(c0 - q);
      std::sort(children.begin(), children.end());
      for (std::size_t g : children) todo.push({other_side(g, r), static_cast<int>(g)});
      for (std::size_t g : children) {
        double t = 0.5 * (1.0 - dot(normalized(groups[g].centroid - q), u0));
        if (static_cast<int>(g) == ring1) t = 1.0;
        if (static_cast<int>(g) == ring0) t = 0.0;
        attach_t[g] = std::clamp(t, 0.0, 1.0);
      }
    }
  }
  model.interfaces.resize(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    CableInterface& ci = model.interfaces[g];
    const int a = section_of_region[compact[groups[g].a]], b = section_of_region[compact[groups[g].b]];
    ci.a = std::min(a, b), ci.b = std::max(a, b);
    ci.edges = groups[g].edges.size();
    ci.perimeter = groups[g].perimeter;
    ci.centroid = groups[g].centroid;
    ci.cut = !in_tree[g];
  }
  model.triangle_section.resize(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) model.triangle_section[t] = section_of_region[compact[region_of_triangle[t]]];
  {
    // Euler: V - E + F = 2 C - 2 g over the C components.
    std::vector<char> used(pos.size(), 0);
    for (const auto& t : tris) used[t[0]] = used[t[1]] = used[t[2]] = 1;
    const long V = std::count(used.begin(), used.end(), 1), E = static_cast<long>(edges.size()),
               F = static_cast<long>(tris.size());
    model.genus = static_cast<int>((2 * static_cast<long>(model.components) - (V - E + F)) / 2);
    if (model.genus > static_cast<int>(model.cycles_cut)) {
      model.handles_inside_sections = static_cast<std::size_t>(model.genus) - model.cycles_cut;
      model.warnings.push_back("the mesh has genus " + std::to_string(model.genus) + " but " +
                               std::to_string(model.handles_inside_sections) +
                               " of its handles lie inside single sections (small loops the segmentation "
                               "merged into one region); those sections are not tubes");
    }
  }
  if (model.cycles_cut > 0)
    model.warnings.push_back(std::to_string(model.cycles_cut) + " interface(s) cut to break cycles (the mesh has handles): "
                             "the cable is a tree, the cut rings are listed in the regions table");
  model.seconds_fitting = seconds_since(t0);
  if (input_check.valid()) {
    const MeshCertificate cert = input_check.get();
    model.input_self_intersecting_pairs = static_cast<long>(cert.self_intersecting_pairs);
    model.input_degenerate_triangles = static_cast<long>(cert.degenerate_triangles);
    if (cert.self_intersecting_pairs > 0) {
      const auto& first = cert.intersecting_pairs.front();
      model.warnings.push_back(
          "the mesh intersects itself (" + std::to_string(cert.self_intersecting_pairs) +
          " triangle pair(s), the first " + std::to_string(first.first) + " and " + std::to_string(first.second) +
          "): the sections' areas and volumes still sum to the mesh's, but the regions around the crossing "
          "overlap in space; repair the mesh first (`ultramesh-cli repair`) for a faithful cable");
    }
    if (cert.degenerate_triangles > 0)
      model.warnings.push_back("the mesh has " + std::to_string(cert.degenerate_triangles) +
                               " degenerate triangle(s) (collinear corners); `ultramesh-cli repair` removes them");
  }
  progress.advance(1.0);
  return model;
}

std::size_t cgal_default_skeleton(const SurfaceMesh& mesh) {
  CgalMesh sm;
  for (const Vec3& p : mesh.positions()) sm.add_vertex(Kernel::Point_3(p.x, p.y, p.z));
  for (const auto& t : mesh.triangles())
    sm.add_face(CgalMesh::Vertex_index(t[0]), CgalMesh::Vertex_index(t[1]), CgalMesh::Vertex_index(t[2]));
  Skeleton skeleton;
  CGAL::extract_mean_curvature_flow_skeleton(sm, skeleton);
  return boost::num_vertices(skeleton);
}

}  // namespace um
