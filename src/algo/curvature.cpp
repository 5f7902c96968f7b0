#include "algo/curvature.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/errors.h"
#include "core/parallel.h"

namespace um {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

/// Vertex neighbours from the triangles, each list sorted and unique.
std::vector<std::vector<std::uint32_t>> vertex_neighbours(const SurfaceMesh& mesh) {
  std::vector<std::vector<std::uint32_t>> nb(mesh.num_vertices());
  for (const auto& t : mesh.triangles())
    for (int k = 0; k < 3; ++k) {
      nb[t[k]].push_back(t[(k + 1) % 3]);
      nb[t[k]].push_back(t[(k + 2) % 3]);
    }
  for (auto& list : nb) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return nb;
}

}  // namespace

std::vector<VertexCurvature> vertex_curvatures(const SurfaceMesh& mesh, Progress& progress) {
  using Monge = CGAL::Monge_via_jet_fitting<K>;
  const auto nb = vertex_neighbours(mesh);
  const auto& pos = mesh.positions();
  std::vector<VertexCurvature> out(mesh.num_vertices());
  parallel_for(mesh.num_vertices(), 0, [&](std::size_t v) {
    // Rings by breadth-first search; a vertex marks itself with its ring number.
    std::vector<std::uint32_t> ring{static_cast<std::uint32_t>(v)}, frontier{static_cast<std::uint32_t>(v)};
    for (int r = 1; r <= 3; ++r) {
      if (r == 3 && ring.size() >= 15) break;
      std::vector<std::uint32_t> next;
      for (std::uint32_t a : frontier)
        for (std::uint32_t b : nb[a])
          if (std::find(ring.begin(), ring.end(), b) == ring.end() && std::find(next.begin(), next.end(), b) == next.end())
            next.push_back(b);
      ring.insert(ring.end(), next.begin(), next.end());
      frontier = std::move(next);
    }
    if (ring.size() < 7) return;  // degree 2 needs 6 points and the vertex
    std::vector<Point> points;
    points.reserve(ring.size());
    for (std::uint32_t i : ring) points.emplace_back(pos[i].x, pos[i].y, pos[i].z);
    try {
      Monge monge;
      const Monge::Monge_form form = monge(points.begin(), points.end(), 2, 2);
      double a = form.principal_curvatures(0), b = form.principal_curvatures(1);
      if (!std::isfinite(a) || !std::isfinite(b)) return;
      if (std::abs(b) > std::abs(a)) std::swap(a, b);
      out[v] = {a, b};
    } catch (const std::exception&) {
      // A degenerate neighbourhood (collinear points): left at 0.
    }
  }, progress);
  return out;
}

std::vector<double> local_feature_size(const SurfaceMesh& mesh, Progress& progress) {
  if (mesh.num_vertices() < 5) throw InvalidInput("", 0, "local feature size needs at least 5 vertices");
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb>;
  using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;
  const auto& pos = mesh.positions();
  std::vector<std::pair<Point, std::uint32_t>> points;
  points.reserve(pos.size());
  for (std::uint32_t i = 0; i < pos.size(); ++i) points.push_back({Point(pos[i].x, pos[i].y, pos[i].z), i});
  progress.throw_if_cancelled();
  const Delaunay dt(points.begin(), points.end());
  progress.throw_if_cancelled();

  // Vertex normals (area-weighted) tell the two sides apart when the outer pole is missing.
  std::vector<Vec3> normal(pos.size());
  for (const auto& t : mesh.triangles()) {
    const Vec3 n = cross(pos[t[1]] - pos[t[0]], pos[t[2]] - pos[t[0]]);
    for (int k = 0; k < 3; ++k) normal[t[k]] = normal[t[k]] + n;
  }
  std::vector<Point> poles;
  poles.reserve(2 * pos.size());
  std::vector<Delaunay::Cell_handle> cells;
  for (auto vh = dt.finite_vertices_begin(); vh != dt.finite_vertices_end(); ++vh) {
    cells.clear();
    dt.incident_cells(vh, std::back_inserter(cells));
    const Point& p = vh->point();
    const Vec3 pv{p.x(), p.y(), p.z()};
    bool unbounded = false;
    double best = -1;
    Vec3 first{};
    std::vector<Vec3> centres;
    for (const auto& c : cells) {
      if (dt.is_infinite(c)) {
        unbounded = true;
        continue;
      }
      const Point cc = CGAL::circumcenter(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                          c->vertex(3)->point());
      centres.push_back({cc.x(), cc.y(), cc.z()});
    }
    if (centres.empty()) continue;
    // The first pole: the farthest corner (or, for an unbounded cell, the outward normal).
    Vec3 axis;
    if (unbounded) {
      axis = normal[vh->info()];
    } else {
      for (const Vec3& c : centres)
        if (const double d = norm(c - pv); d > best) best = d, first = c;
      poles.emplace_back(first.x, first.y, first.z);
      axis = first - pv;
    }
    // The second: the farthest corner on the other side.
    double best2 = -1;
    Vec3 second{};
    for (const Vec3& c : centres)
      if (dot(c - pv, axis) < 0)
        if (const double d = norm(c - pv); d > best2) best2 = d, second = c;
    if (best2 > 0) poles.emplace_back(second.x, second.y, second.z);
  }
  if (poles.empty()) throw InvalidInput("", 0, "local feature size: the vertices have no Voronoi poles (flat input?)");
  using Traits = CGAL::Search_traits_3<K>;
  using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
  Search::Tree tree(poles.begin(), poles.end());
  tree.build();  // the tree builds itself on the first query otherwise: not from two threads
  std::vector<double> lfs(pos.size(), 0);
  parallel_for(pos.size(), 0, [&](std::size_t i) {
    const Search search(tree, Point(pos[i].x, pos[i].y, pos[i].z), 1);
    lfs[i] = std::sqrt(search.begin()->second);
  }, progress);
  return lfs;
}

}  // namespace um
