#include "algo/forest_certificate.h"

#include "algo/detail/triangle_boxes.h"
#include "core/parallel.h"

#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace um {
namespace {

using K = detail::EpickKernel;

}  // namespace

ForestCertificate certify_forest_pieces(const std::vector<ForestPiece>& pieces, std::size_t objects, double delta,
                                        Progress& progress, std::vector<ForestPair>* pairs) {
  const double pad = delta / 2;
  std::vector<const SurfaceMesh*> meshes;
  for (const ForestPiece& p : pieces) meshes.push_back(p.mesh);
  std::vector<std::pair<std::size_t, std::size_t>> candidates;
  for (const auto& [i, j] : detail::neighbouring_meshes(meshes, pad))
    if (pieces[i].object != pieces[j].object && !(pieces[i].context && pieces[j].context))
      candidates.emplace_back(i, j);
  progress.begin_stage("Checking pairs of objects");
  // Pairs are independent: each result goes to its own slot and the report is assembled in
  // pair order, so it does not depend on the number of threads.
  std::vector<ForestPair> results(candidates.size());
  auto check_pair = [&](std::size_t c) {
    const auto [a, b] = candidates[c];
    const SurfaceMesh& A = *meshes[a];
    const SurfaceMesh& B = *meshes[b];
    ForestPair& pr = results[c];
    pr.a = std::min(pieces[a].object, pieces[b].object);
    pr.b = std::max(pieces[a].object, pieces[b].object);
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
  // Pieces of the same two objects: one pair, in the order of its first piece pair.
  std::vector<ForestPair> merged;
  std::map<std::pair<std::size_t, std::size_t>, std::size_t> slot;
  for (const ForestPair& pr : results) {
    const auto [it, fresh] = slot.emplace(std::make_pair(pr.a, pr.b), merged.size());
    if (fresh) {
      merged.push_back(pr);
      continue;
    }
    ForestPair& m = merged[it->second];
    m.intersecting_pairs += pr.intersecting_pairs;
    m.min_gap = std::min(m.min_gap, pr.min_gap);
  }
  if (pairs) *pairs = merged;
  return certificate_from_pairs(merged, objects, delta);
}

ForestCertificate certificate_from_pairs(const std::vector<ForestPair>& pairs, std::size_t objects, double delta) {
  ForestCertificate out;
  out.delta = delta;
  out.objects = objects;
  out.min_gap = std::numeric_limits<double>::infinity();
  out.neighbouring_pairs = pairs.size();
  const double threshold = delta * kGapPassFraction;
  for (const ForestPair& pr : pairs) {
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

ForestCertificate certify_forest(const std::vector<const SurfaceMesh*>& meshes, double delta, Progress& progress) {
  std::vector<ForestPiece> pieces;
  for (std::size_t i = 0; i < meshes.size(); ++i) pieces.push_back({meshes[i], i, false});
  return certify_forest_pieces(pieces, meshes.size(), delta, progress);
}

}  // namespace um
