#include "algo/mesh_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace um {

MeshQuality measure_quality(const SurfaceMesh& mesh) {
  MeshQuality q;
  const auto& P = mesh.positions();
  std::vector<double> ratios;
  ratios.reserve(mesh.num_triangles());
  double sum_min = 0, sum_max = 0, sum_q = 0, sum_ratio = 0;
  q.min_angle_deg = 180;
  q.q_min = 1;
  for (const auto& t : mesh.triangles()) {
    const Vec3 a = P[t[0]], b = P[t[1]], c = P[t[2]];
    const double la = norm(b - c), lb = norm(c - a), lc = norm(a - b);  // opposite each corner
    const double twice_area = norm(cross(b - a, c - a));
    const double longest = std::max({la, lb, lc});
    if (!(twice_area > 0) || !(longest > 0) || twice_area <= 1e-300) {
      ++q.degenerate;
      continue;
    }
    // Angles from the law of cosines, clamped against rounding.
    auto angle = [](double opposite, double s1, double s2) {
      return std::acos(std::clamp((s1 * s1 + s2 * s2 - opposite * opposite) / (2 * s1 * s2), -1.0, 1.0)) * 180 / M_PI;
    };
    const double A = angle(la, lb, lc), B = angle(lb, lc, la), C = 180 - A - B;
    const double amin = std::min({A, B, C}), amax = std::max({A, B, C});
    const double s = (la + lb + lc) / 2;
    const double inradius = (twice_area / 2) / s;
    const double circumradius = la * lb * lc / (2 * twice_area);
    const double ratio = circumradius / (2 * inradius);
    const double Q = 6 / std::sqrt(3.0) * inradius / longest;
    ++q.triangles;
    q.min_angle_deg = std::min(q.min_angle_deg, amin);
    q.max_angle_deg = std::max(q.max_angle_deg, amax);
    q.q_min = std::min(q.q_min, Q);
    q.ratio_max = std::max(q.ratio_max, ratio);
    sum_min += amin;
    sum_max += amax;
    sum_q += Q;
    sum_ratio += ratio;
    ratios.push_back(ratio);
  }
  if (q.triangles == 0) {
    q.min_angle_deg = 0;
    q.q_min = 0;
    return q;
  }
  const double n = static_cast<double>(q.triangles);
  q.mean_min_angle_deg = sum_min / n;
  q.mean_max_angle_deg = sum_max / n;
  q.q_mean = sum_q / n;
  q.ratio_mean = sum_ratio / n;
  std::sort(ratios.begin(), ratios.end());
  q.ratio_median = ratios[ratios.size() / 2];
  for (std::size_t k = 0; k < MeshQuality::kRatioMarks.size(); ++k)
    q.fraction_ratio_at_most[k] =
        static_cast<double>(std::upper_bound(ratios.begin(), ratios.end(), MeshQuality::kRatioMarks[k]) - ratios.begin()) / n;
  return q;
}

}  // namespace um
