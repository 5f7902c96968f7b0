#include "algo/contact_regions.h"

#include <CGAL/squared_distance_3.h>

#include <cmath>
#include <stdexcept>

#include "algo/detail/triangle_boxes.h"
#include "core/parallel.h"

namespace um {

std::vector<ContactRegion> find_contact_regions(const std::vector<const SurfaceMesh*>& meshes, double distance,
                                                Progress& progress, std::size_t threads) {
  if (!(distance > 0) || !std::isfinite(distance))
    throw std::invalid_argument("find_contact_regions: the distance must be positive");
  // Boxes padded by half the distance overlap exactly when the unpadded boxes are within it.
  const double pad = distance / 2;
  const auto candidates = detail::neighbouring_meshes(meshes, pad);
  progress.begin_stage("Finding contact regions");
  std::vector<ContactRegion> found(candidates.size());
  const double limit2 = distance * distance;
  auto one_pair = [&](std::size_t c) {
    const auto [a, b] = candidates[c];
    const SurfaceMesh& A = *meshes[a];
    const SurfaceMesh& B = *meshes[b];
    ContactRegion& r = found[c];
    r.a = a;
    r.b = b;
    // Membership is all that is asked: once both triangles of a candidate pair are in, the
    // pair cannot add anything, and a pair with two corners within the distance is in without
    // the triangle-to-triangle distance. In a wide contact most pairs end at one of the two.
    std::vector<char> in_a(A.num_triangles(), 0), in_b(B.num_triangles(), 0);
    const auto& PA = A.positions();
    const auto& PB = B.positions();
    detail::visit_facing_triangle_pairs(A, B, pad, progress, [&](std::size_t i, std::size_t j) {
      if (in_a[i] && in_b[j]) return;
      bool within = false;
      for (std::uint32_t u : A.triangles()[i])
        for (std::uint32_t v : B.triangles()[j]) {
          const Vec3 d = PA[u] - PB[v];
          within = within || dot(d, d) <= limit2;
        }
      if (!within) {
        const auto ta = detail::epick_triangle(A, i);
        const auto tb = detail::epick_triangle(B, j);
        within = CGAL::do_intersect(ta, tb) || CGAL::to_double(CGAL::squared_distance(ta, tb)) <= limit2;
      }
      if (within) in_a[i] = in_b[j] = 1;
    });
    for (std::size_t t = 0; t < in_a.size(); ++t)
      if (in_a[t]) r.triangles_a.push_back(static_cast<std::uint32_t>(t));
    for (std::size_t t = 0; t < in_b.size(); ++t)
      if (in_b[t]) r.triangles_b.push_back(static_cast<std::uint32_t>(t));
  };
  parallel_for(candidates.size(), threads, one_pair, progress);
  progress.throw_if_cancelled();
  std::vector<ContactRegion> out;
  for (auto& r : found)
    if (!r.triangles_a.empty()) out.push_back(std::move(r));
  return out;
}

}  // namespace um
