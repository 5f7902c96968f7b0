#include "algo/mesh_repair.h"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <unordered_map>

#include "algo/detail/cgal_surface_mesh.h"
#include "algo/detail/grid_cell.h"
#include "algo/detail/union_find.h"

namespace um {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using detail::CgalPoint;
using detail::CgalSurfaceMesh;
using Polygon = std::vector<std::size_t>;

double mean_edge_length(const SurfaceMesh& m) {
  const auto& P = m.positions();
  double sum = 0;
  std::size_t n = 0;
  for (const auto& t : m.triangles())
    for (int k = 0; k < 3; ++k) {
      sum += norm(P[t[(k + 1) % 3]] - P[t[k]]);
      ++n;
    }
  return n ? sum / n : 0;
}

/// Float noise: 1e-6 of the bounding box diagonal (float32 keeps 6e-8 of a coordinate, and
/// tools print 6-7 digits), capped at 1e-3 of the mean edge so that no real edge is welded.
double default_merge_distance(const SurfaceMesh& m) {
  const Box3 b = m.bounding_box();
  const double diagonal = m.num_vertices() ? norm(b.hi - b.lo) : 0;
  return std::min(1e-6 * diagonal, 1e-3 * mean_edge_length(m));
}

/// Vertices on an edge that only one triangle uses: the only ones a weld may move, so that a
/// closed mesh with short edges (marching tetrahedra make edges far below the mean) is left
/// as it is.
std::vector<bool> boundary_vertices(const SurfaceMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles())
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  std::vector<bool> on(m.num_vertices(), false);
  for (const auto& [e, n] : uses)
    if (n == 1) on[e.first] = on[e.second] = true;
  return on;
}

/// Representative of every vertex: the smallest index among the candidate vertices within
/// `distance` of it, transitively (so the result does not depend on the visiting order).
/// Exact duplicates are found by the same grid; distance 0 welds only equal positions.
std::vector<std::size_t> weld(const std::vector<Vec3>& P, const std::vector<bool>& candidate, double distance,
                              Progress& progress) {
  detail::UnionFind sets(P.size());
  const double cell = distance > 0 ? distance : 1.0;
  using Key = detail::GridCell;
  auto key_of = [&](const Vec3& p) { return detail::grid_cell(p, cell); };
  std::unordered_map<Key, std::vector<std::size_t>, detail::GridCellHash> grid;
  grid.reserve(P.size());
  for (std::size_t i = 0; i < P.size(); ++i)
    if (candidate[i]) grid[key_of(P[i])].push_back(i);
  const double d2 = distance * distance;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (i % 4096 == 0) progress.throw_if_cancelled();
    if (!candidate[i]) continue;
    const Key k = key_of(P[i]);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(Key{k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (std::size_t j : it->second) {
            if (j <= i) continue;
            const Vec3 d = P[j] - P[i];
            const bool close = distance > 0 ? dot(d, d) <= d2 : (P[j].x == P[i].x && P[j].y == P[i].y && P[j].z == P[i].z);
            if (!close) continue;
            sets.unite(i, j);
          }
        }
  }
  std::vector<std::size_t> representative(P.size());
  for (std::size_t i = 0; i < P.size(); ++i) representative[i] = sets.find(i);
  return representative;
}

std::string plural(std::size_t n, const char* one, const char* many) {
  std::ostringstream s;
  s << n << " " << (n == 1 ? one : many);
  return s.str();
}

struct CancelVisitor : PMP::experimental::Remove_self_intersection_default_visitor<CgalSurfaceMesh> {
  const Progress* progress = nullptr;
  bool stop() const { return progress->cancelled(); }
};

std::size_t count_self_intersections(const CgalSurfaceMesh& sm) {
  std::vector<std::pair<CgalSurfaceMesh::Face_index, CgalSurfaceMesh::Face_index>> pairs;
  PMP::self_intersections(faces(sm), sm, std::back_inserter(pairs));
  return pairs.size();
}

/// Fills every hole; returns the number of boundary cycles found.
std::size_t fill_holes(CgalSurfaceMesh& sm, const RepairOptions& options, RepairReport& report, Progress& progress) {
  std::vector<CgalSurfaceMesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(sm, std::back_inserter(cycles));
  for (auto h : cycles) {
    progress.throw_if_cancelled();
    if (!sm.is_border(h)) continue;  // an earlier patch closed it
    std::vector<CgalSurfaceMesh::Face_index> patch;
    std::vector<CgalSurfaceMesh::Vertex_index> added;
    bool faired = false;
    if (options.fair_holes) {
      faired = std::get<0>(PMP::triangulate_refine_and_fair_hole(sm, h, std::back_inserter(patch), std::back_inserter(added)));
    } else {
      PMP::triangulate_and_refine_hole(sm, h, std::back_inserter(patch), std::back_inserter(added));
    }
    if (patch.empty()) continue;
    ++report.holes_filled;
    report.hole_triangles_added += patch.size();
    if (options.fair_holes && !faired) ++report.holes_not_faired;
  }
  return cycles.size();
}

/// Removes closed components that enclose no volume: a lone triangle or open sheet whose hole
/// was filled becomes two coincident layers (|volume| below 1e-6 of area^1.5, about what a
/// sphere of that area holds times 1e-5). Returns how many went.
std::size_t remove_flat_components(CgalSurfaceMesh& sm) {
  auto fccmap = sm.add_property_map<CgalSurfaceMesh::Face_index, std::size_t>("f:um_cc", 0).first;
  const std::size_t n = PMP::connected_components(sm, fccmap);
  if (n == 0) return 0;
  std::vector<double> area(n, 0), volume(n, 0);
  std::vector<bool> open(n, false), has_origin(n, false);
  std::vector<Vec3> origin(n);  // a vertex of the component: far from the origin the sum cancels badly
  for (auto f : sm.faces()) {
    CgalPoint p[3];
    int k = 0;
    for (auto v : sm.vertices_around_face(sm.halfedge(f))) p[k++] = sm.point(v);
    const std::size_t cc = fccmap[f];
    if (!has_origin[cc]) {
      origin[cc] = {p[0].x(), p[0].y(), p[0].z()};
      has_origin[cc] = true;
    }
    const Vec3 o = origin[cc];
    const Vec3 a = Vec3{p[0].x(), p[0].y(), p[0].z()} - o, b = Vec3{p[1].x(), p[1].y(), p[1].z()} - o,
               c = Vec3{p[2].x(), p[2].y(), p[2].z()} - o;
    area[fccmap[f]] += 0.5 * norm(cross(b - a, c - a));
    volume[fccmap[f]] += dot(a, cross(b, c)) / 6.0;
    for (auto h : sm.halfedges_around_face(sm.halfedge(f)))
      if (sm.is_border(sm.opposite(h))) open[fccmap[f]] = true;
  }
  std::vector<bool> flat(n, false);
  std::size_t count = 0;
  for (std::size_t c = 0; c < n; ++c)
    if (!open[c] && std::abs(volume[c]) <= 1e-6 * std::pow(area[c], 1.5)) {
      flat[c] = true;
      ++count;
    }
  if (count) {
    std::vector<CgalSurfaceMesh::Face_index> doomed;
    for (auto f : sm.faces())
      if (flat[fccmap[f]]) doomed.push_back(f);
    for (auto f : doomed) CGAL::Euler::remove_face(sm.halfedge(f), sm);
    sm.collect_garbage();
  }
  sm.remove_property_map(fccmap);
  return count;
}

}  // namespace

SurfaceMesh repair_mesh(const SurfaceMesh& mesh, const RepairOptions& options, RepairReport& report,
                        Progress& progress) {
  report = RepairReport{};
  progress.set_total_weight(6);
  progress.begin_stage("certifying the input", 1);
  report.before = certify_mesh(mesh, progress);

  // 1-2: weld and clean the triangle soup.
  progress.begin_stage("welding vertices", 0.5);
  const auto& P = mesh.positions();
  report.merge_distance = options.merge_distance >= 0 ? options.merge_distance : default_merge_distance(mesh);
  const std::vector<std::size_t> rep = weld(P, boundary_vertices(mesh), report.merge_distance, progress);
  std::vector<std::size_t> new_index(P.size(), SIZE_MAX);
  std::vector<CgalPoint> points;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (rep[i] == i) {
      new_index[i] = points.size();
      points.emplace_back(P[i].x, P[i].y, P[i].z);
    } else {
      ++report.vertices_welded;
    }
  std::vector<Polygon> polygons;
  std::map<std::array<std::size_t, 3>, std::vector<std::size_t>> by_corners;  // sorted corners -> polygons
  for (const auto& t : mesh.triangles()) {
    const std::size_t a = new_index[rep[t[0]]], b = new_index[rep[t[1]]], c = new_index[rep[t[2]]];
    if (a == b || b == c || a == c) {
      ++report.collapsed_triangles_removed;
      continue;
    }
    if (CGAL::collinear(points[a], points[b], points[c])) {
      ++report.degenerate_triangles_removed;
      continue;
    }
    std::array<std::size_t, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    by_corners[key].push_back(polygons.size());
    polygons.push_back({a, b, c});
  }
  {
    // Same orientation: keep one. Opposite orientations: a fin of zero thickness, drop both.
    std::vector<bool> drop(polygons.size(), false);
    auto same_cycle = [](const Polygon& p, const Polygon& q) {
      for (int r = 0; r < 3; ++r)
        if (p[0] == q[r] && p[1] == q[(r + 1) % 3]) return true;
      return false;
    };
    for (const auto& [key, ids] : by_corners) {
      if (ids.size() < 2) continue;
      std::vector<std::size_t> forward, backward;
      for (std::size_t id : ids) (same_cycle(polygons[id], polygons[ids[0]]) ? forward : backward).push_back(id);
      const std::size_t pairs = std::min(forward.size(), backward.size());
      for (std::size_t k = 0; k < pairs; ++k) drop[forward[forward.size() - 1 - k]] = drop[backward[backward.size() - 1 - k]] = true;
      for (std::size_t k = 1; k + pairs < forward.size(); ++k) drop[forward[k]] = true;
      for (std::size_t k = 1; k + pairs < backward.size(); ++k) drop[backward[k]] = true;
    }
    std::vector<Polygon> kept;
    for (std::size_t i = 0; i < polygons.size(); ++i)
      if (drop[i])
        ++report.duplicate_triangles_removed;
      else
        kept.push_back(std::move(polygons[i]));
    polygons.swap(kept);
  }
  if (report.vertices_welded)
    report.actions.push_back(plural(report.vertices_welded, "vertex", "vertices") + " welded (closer than " +
                             std::to_string(report.merge_distance) + ")");
  if (report.collapsed_triangles_removed)
    report.actions.push_back(plural(report.collapsed_triangles_removed, "triangle", "triangles") +
                             " removed: the weld joined two of its corners");
  if (report.degenerate_triangles_removed)
    report.actions.push_back(plural(report.degenerate_triangles_removed, "degenerate (collinear) triangle",
                                    "degenerate (collinear) triangles") + " removed");
  if (report.duplicate_triangles_removed)
    report.actions.push_back(plural(report.duplicate_triangles_removed, "repeated triangle", "repeated triangles") +
                             " removed (a pair with opposite orientations is a fin: both go)");

  // 3: consistent orientation, non-manifold vertices and edges split.
  progress.begin_stage("orienting and splitting non-manifold vertices", 0.5);
  progress.throw_if_cancelled();
  const std::vector<Polygon> unoriented = polygons;
  const std::size_t points_before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  report.vertices_split = points.size() - points_before;
  // orient_polygon_soup reverses a polygon in place (and may swap a corner for a copy at the
  // same position): compare the cyclic successor of the first corner, by position.
  std::size_t flipped_in_soup = 0;
  for (std::size_t i = 0; i < polygons.size() && i < unoriented.size(); ++i) {
    const Polygon& now = polygons[i];
    const Polygon& was = unoriented[i];
    for (int k = 0; k < 3; ++k)
      if (points[now[k]] == points[was[0]]) {
        if (points[now[(k + 1) % 3]] != points[was[1]]) ++flipped_in_soup;
        break;
      }
  }
  report.triangles_reoriented += flipped_in_soup;
  if (report.vertices_split)
    report.actions.push_back(plural(report.vertices_split, "vertex copy", "vertex copies") +
                             " made to split non-manifold vertices and edges");
  if (flipped_in_soup)
    report.actions.push_back(plural(flipped_in_soup, "triangle", "triangles") + " flipped to agree with their neighbours");
  CgalSurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);

  // 4-5, in rounds: removing intersections opens holes, filling holes can make intersections.
  progress.begin_stage("removing self-intersections and filling holes", 3);
  for (int round = 0; round < std::max(1, options.max_rounds); ++round) {
    progress.advance(double(round) / std::max(1, options.max_rounds));
    bool changed = false;
    if (options.remove_self_intersections) {
      const std::size_t found = count_self_intersections(sm);
      if (round == 0) report.self_intersecting_pairs_found = found;
      if (found) {
        CancelVisitor visitor;
        visitor.progress = &progress;
        const std::size_t faces_before = sm.number_of_faces();
        PMP::experimental::remove_self_intersections(sm, CGAL::parameters::preserve_genus(false).visitor(visitor));
        progress.throw_if_cancelled();
        ++report.self_intersection_rounds;
        std::ostringstream s;
        s << "round " << round + 1 << ": " << found << " self-intersecting triangle pairs; their neighbourhoods re-meshed ("
          << faces_before << " -> " << sm.number_of_faces() << " triangles)";
        report.actions.push_back(s.str());
        sm.collect_garbage();
        changed = true;
      }
    }
    if (options.fill_holes) {
      const std::size_t filled_before = report.holes_filled, added_before = report.hole_triangles_added;
      const std::size_t cycles = fill_holes(sm, options, report, progress);
      if (round == 0) report.holes_found = cycles;
      if (report.holes_filled > filled_before) {
        std::ostringstream s;
        s << "round " << round + 1 << ": " << report.holes_filled - filled_before << " of " << cycles
          << " holes filled with " << report.hole_triangles_added - added_before << " triangles";
        report.actions.push_back(s.str());
        changed = true;
      }
    }
    const std::size_t flat = remove_flat_components(sm);
    if (flat) {
      report.flat_components_removed += flat;
      report.actions.push_back("round " + std::to_string(round + 1) + ": " +
                               plural(flat, "flat component", "flat components") +
                               " removed (a sheet closed onto itself encloses no volume)");
      changed = true;
    }
    if (!changed) break;
  }

  // 6: outward orientation of every closed component.
  progress.begin_stage("orienting outward", 0.5);
  PMP::remove_isolated_vertices(sm);  // CGAL's volume components trip over them
  sm.collect_garbage();
  // CGAL's orientation needs a closed mesh free of self-intersections (it crashes otherwise).
  if (CGAL::is_closed(sm) && !sm.is_empty() && !PMP::does_self_intersect(sm)) {
    // A face's corners in cyclic order, rotated to start at the smallest index: equal before
    // and after exactly when the face kept its orientation.
    auto corners = [&sm](CgalSurfaceMesh::Face_index f) {
      std::array<std::uint32_t, 3> c{};
      int k = 0;
      for (auto v : sm.vertices_around_face(sm.halfedge(f))) c[k++] = v.idx();
      std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
      return c;
    };
    std::vector<std::array<std::uint32_t, 3>> before(sm.number_of_faces() + sm.number_of_removed_faces());
    for (auto f : sm.faces()) before[f.idx()] = corners(f);
    PMP::orient_to_bound_a_volume(sm);
    std::size_t flipped = 0;
    for (auto f : sm.faces())
      if (corners(f) != before[f.idx()]) ++flipped;
    report.triangles_reoriented += flipped;
    if (flipped) report.actions.push_back(plural(flipped, "triangle", "triangles") + " flipped to face outward");
  }

  SurfaceMesh out = detail::from_cgal(sm);
  progress.begin_stage("certifying the result", 1);
  report.after = certify_mesh(out, progress);
  if (report.after.triangles == 0)
    report.remaining.push_back("nothing that encloses a volume is left: the input was flat pieces only");
  else if (!report.after.closed) report.remaining.push_back(plural(report.after.boundary_edges, "boundary edge", "boundary edges") + " left (holes that could not be filled)");
  if (report.after.self_intersecting_pairs)
    report.remaining.push_back(plural(report.after.self_intersecting_pairs, "self-intersecting triangle pair", "self-intersecting triangle pairs") + " left");
  if (!report.after.manifold) report.remaining.push_back("the result is not manifold");
  if (report.after.degenerate_triangles)
    report.remaining.push_back(plural(report.after.degenerate_triangles, "degenerate triangle", "degenerate triangles") + " left");
  if (report.after.closed && report.after.manifold && !report.after.oriented_outward)
    report.remaining.push_back("orientation could not be made outward (components cross each other)");
  return out;
}

}  // namespace um
