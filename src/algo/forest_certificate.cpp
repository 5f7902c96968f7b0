#include "algo/forest_certificate.h"

#include "algo/detail/triangle_boxes.h"
#include "core/parallel.h"

#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace um {
namespace {

using K = detail::EpickKernel;

}  // namespace

ForestCertificate certify_forest(const std::vector<const SurfaceMesh*>& meshes, double delta, Progress& progress) {
  ForestCertificate out;
  out.delta = delta;
  out.objects = meshes.size();
  out.min_gap = std::numeric_limits<double>::infinity();
  const double pad = delta / 2;
  const auto candidates = detail::neighbouring_meshes(meshes, pad);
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
    ForestPair& pr = results[c];
    pr.a = a;
    pr.b = b;
    double min2 = std::numeric_limits<double>::infinity();
    detail::visit_facing_triangle_pairs(A, B, pad, progress, [&](std::size_t i, std::size_t j) {
      const K::Triangle_3 ta = detail::epick_triangle(A, i), tb = detail::epick_triangle(B, j);
      if (CGAL::do_intersect(ta, tb)) {
        ++pr.intersecting_pairs;
        min2 = 0;
        return;
      }
      if (min2 > 0) min2 = std::min(min2, CGAL::to_double(CGAL::squared_distance(ta, tb)));
    });
    // Every triangle pair closer than delta is visited (their boxes, grown by delta / 2, meet),
    // so a gap below delta is exact; above it only some pairs were measured, and the number
    // would be an upper bound, not the gap: "at least delta" (infinity) instead.
    pr.min_gap = std::sqrt(min2);
    if (pr.intersecting_pairs == 0 && !(pr.min_gap < delta)) pr.min_gap = std::numeric_limits<double>::infinity();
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
