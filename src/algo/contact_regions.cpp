#include "algo/contact_regions.h"

#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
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
    auto ba = detail::triangle_boxes(A, pad), bb = detail::triangle_boxes(B, pad);
    ContactRegion& r = found[c];
    r.a = a;
    r.b = b;
    double min2 = std::numeric_limits<double>::infinity();
    std::size_t calls = 0;
    CGAL::box_intersection_d(ba.begin(), ba.end(), bb.begin(), bb.end(),
                             [&](const detail::IndexBox3& x, const detail::IndexBox3& y) {
                               if (++calls % 65536 == 0) progress.throw_if_cancelled();
                               const auto ta = detail::epick_triangle(A, x.info());
                               const auto tb = detail::epick_triangle(B, y.info());
                               double d2 = 0;
                               if (!CGAL::do_intersect(ta, tb)) d2 = CGAL::to_double(CGAL::squared_distance(ta, tb));
                               if (d2 > limit2) return;
                               min2 = std::min(min2, d2);
                               r.triangles_a.push_back(static_cast<std::uint32_t>(x.info()));
                               r.triangles_b.push_back(static_cast<std::uint32_t>(y.info()));
                             });
    for (auto* v : {&r.triangles_a, &r.triangles_b}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    r.min_distance = std::sqrt(min2);
  };
  parallel_for(candidates.size(), threads, one_pair, progress);
  progress.throw_if_cancelled();
  std::vector<ContactRegion> out;
  for (auto& r : found)
    if (!r.triangles_a.empty()) out.push_back(std::move(r));
  return out;
}

}  // namespace um
