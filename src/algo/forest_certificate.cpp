#include "algo/forest_certificate.h"

#include "core/parallel.h"

#include <CGAL/Box_intersection_d/Box_with_info_d.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t>;

K::Triangle_3 triangle(const SurfaceMesh& m, std::size_t t) {
  const auto& tri = m.triangles()[t];
  const auto& P = m.positions();
  auto p = [&](std::uint32_t v) { return K::Point_3(P[v].x, P[v].y, P[v].z); };
  return {p(tri[0]), p(tri[1]), p(tri[2])};
}

std::vector<Box> triangle_boxes(const SurfaceMesh& m, double pad) {
  std::vector<Box> out;
  out.reserve(m.num_triangles());
  const auto& P = m.positions();
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const auto& tri = m.triangles()[t];
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      const double c[3] = {P[tri[0]].x, P[tri[0]].y, P[tri[0]].z};
      lo[k] = hi[k] = c[k];
    }
    for (int v = 1; v < 3; ++v) {
      const double c[3] = {P[tri[v]].x, P[tri[v]].y, P[tri[v]].z};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k]);
        hi[k] = std::max(hi[k], c[k]);
      }
    }
    for (int k = 0; k < 3; ++k) {
      lo[k] -= pad;
      hi[k] += pad;
    }
    out.emplace_back(lo, hi, t);
  }
  return out;
}

}  // namespace

ForestCertificate certify_forest(const std::vector<const SurfaceMesh*>& meshes, double delta, Progress& progress) {
  ForestCertificate out;
  out.delta = delta;
  out.objects = meshes.size();
  out.min_gap = std::numeric_limits<double>::infinity();
  const double pad = delta / 2;
  // Object boxes, padded so that boxes of objects within delta overlap.
  std::vector<Box> object_boxes;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (!meshes[i] || meshes[i]->num_triangles() == 0) continue;
    double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
    double hi[3] = {-lo[0], -lo[1], -lo[2]};
    for (const Vec3& p : meshes[i]->positions()) {
      const double c[3] = {p.x, p.y, p.z};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k] - pad);
        hi[k] = std::max(hi[k], c[k] + pad);
      }
    }
    object_boxes.emplace_back(lo, hi, i);
  }
  std::vector<std::pair<std::size_t, std::size_t>> candidates;
  CGAL::box_self_intersection_d(object_boxes.begin(), object_boxes.end(), [&](const Box& x, const Box& y) {
    candidates.emplace_back(std::min(x.info(), y.info()), std::max(x.info(), y.info()));
  });
  std::sort(candidates.begin(), candidates.end());  // deterministic order of the report
  out.neighbouring_pairs = candidates.size();
  const double threshold = delta * 0.99;  // issue 4 allows a measured gap within 1 % of delta
  progress.begin_stage("Checking pairs of objects");
  // Pairs are independent: each result goes to its own slot and the report is assembled in
  // pair order, so it does not depend on the number of threads.
  std::vector<ForestPair> results(candidates.size());
  auto check_pair = [&](std::size_t c) {
    const auto [a, b] = candidates[c];
    const SurfaceMesh& A = *meshes[a];
    const SurfaceMesh& B = *meshes[b];
    std::vector<Box> ba = triangle_boxes(A, pad), bb = triangle_boxes(B, pad);
    ForestPair& pr = results[c];
    pr.a = a;
    pr.b = b;
    double min2 = std::numeric_limits<double>::infinity();
    std::size_t calls = 0;
    CGAL::box_intersection_d(ba.begin(), ba.end(), bb.begin(), bb.end(), [&](const Box& x, const Box& y) {
      if (++calls % 65536 == 0) progress.throw_if_cancelled();
      const K::Triangle_3 ta = triangle(A, x.info()), tb = triangle(B, y.info());
      if (CGAL::do_intersect(ta, tb)) {
        ++pr.intersecting_pairs;
        min2 = 0;
        return;
      }
      if (min2 > 0) min2 = std::min(min2, CGAL::to_double(CGAL::squared_distance(ta, tb)));
    });
    pr.min_gap = std::sqrt(min2);
  };
  parallel_for(candidates.size(), 0, check_pair, progress);
  progress.throw_if_cancelled();
  for (const ForestPair& pr : results) {
    out.min_gap = std::min(out.min_gap, pr.min_gap);
    if (pr.intersecting_pairs) {
      ++out.intersecting_object_pairs;
      out.intersecting_triangle_pairs += pr.intersecting_pairs;
    }
    if (pr.intersecting_pairs > 0 || pr.min_gap < threshold) {
      ++out.pairs_below_delta;
      out.failing.push_back(pr);
    }
  }
  return out;
}

}  // namespace um
