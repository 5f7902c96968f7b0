#pragma once
// Internal to um_algo (.cpp files only; it brings CGAL in): an AABB tree over the triangles of
// one SurfaceMesh, for closest points, distances and the triangles near a box (EPICK: exact
// predicates, double constructions). The tree keeps its own copy of the triangles.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <vector>

#include "model/surface_mesh.h"

namespace um::detail {

class TriangleTree {
 public:
  /// Precondition: the mesh has at least one triangle.
  explicit TriangleTree(const SurfaceMesh& mesh) {
    const auto& p = mesh.positions();
    triangles_.reserve(mesh.num_triangles());
    for (const auto& t : mesh.triangles())
      triangles_.emplace_back(point(p[t[0]]), point(p[t[1]]), point(p[t[2]]));
    tree_.insert(triangles_.cbegin(), triangles_.cend());
    tree_.build();
    tree_.accelerate_distance_queries();
  }
  TriangleTree(const TriangleTree&) = delete;
  TriangleTree& operator=(const TriangleTree&) = delete;

  Vec3 closest_point(const Vec3& q) const {
    const Point c = tree_.closest_point(point(q));
    return {c.x(), c.y(), c.z()};
  }
  double distance(const Vec3& q) const { return std::sqrt(tree_.squared_distance(point(q))); }

  /// The triangles (mesh indices) whose bounding boxes meet triangle t's box grown by `margin`.
  std::vector<std::uint32_t> triangles_near(std::uint32_t t, double margin) const {
    const CGAL::Bbox_3 b = triangles_[t].bbox();
    const CGAL::Bbox_3 box(b.xmin() - margin, b.ymin() - margin, b.zmin() - margin, b.xmax() + margin, b.ymax() + margin,
                           b.zmax() + margin);
    std::vector<Tree::Primitive_id> hits;
    tree_.all_intersected_primitives(box, std::back_inserter(hits));
    std::vector<std::uint32_t> out;
    out.reserve(hits.size());
    for (const auto& h : hits) out.push_back(static_cast<std::uint32_t>(h - triangles_.cbegin()));
    return out;
  }

  /// The triangles (mesh indices) that meet the closed box [lo, hi], in increasing order.
  std::vector<std::uint32_t> triangles_in_box(const Vec3& lo, const Vec3& hi) const {
    std::vector<Tree::Primitive_id> hits;
    tree_.all_intersected_primitives(CGAL::Bbox_3(lo.x, lo.y, lo.z, hi.x, hi.y, hi.z), std::back_inserter(hits));
    std::vector<std::uint32_t> out;
    out.reserve(hits.size());
    for (const auto& h : hits) out.push_back(static_cast<std::uint32_t>(h - triangles_.cbegin()));
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = K::Point_3;
  using Triangle = K::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  static Point point(const Vec3& v) { return Point(v.x, v.y, v.z); }
  std::vector<Triangle> triangles_;
  Tree tree_;
};

}  // namespace um::detail
