#include "algo/mesh_quality.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <unordered_map>
#include <cmath>
#include <limits>
#include <vector>

namespace um {

namespace {

struct TriangleQuality {
  bool degenerate = true;
  double amin = 0, amax = 0, ratio = 0, q = 0;
};

TriangleQuality triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  TriangleQuality t;
  const double la = norm(b - c), lb = norm(c - a), lc = norm(a - b);  // opposite each corner
  const double twice_area = norm(cross(b - a, c - a));
  const double longest = std::max({la, lb, lc});
  if (!(twice_area > 0) || !(longest > 0) || twice_area <= 1e-300) return t;
  // Angles from the law of cosines, clamped against rounding.
  auto angle = [](double opposite, double s1, double s2) {
    return std::acos(std::clamp((s1 * s1 + s2 * s2 - opposite * opposite) / (2 * s1 * s2), -1.0, 1.0)) * 180 / M_PI;
  };
  const double A = angle(la, lb, lc), B = angle(lb, lc, la), C = 180 - A - B;
  t.amin = std::min({A, B, C});
  t.amax = std::max({A, B, C});
  const double s = (la + lb + lc) / 2;
  const double inradius = (twice_area / 2) / s;
  const double circumradius = la * lb * lc / (2 * twice_area);
  t.ratio = circumradius / (2 * inradius);
  t.q = 6 / std::sqrt(3.0) * inradius / longest;
  t.degenerate = false;
  return t;
}

// Ratios are positive, so their bit patterns sort as they do; the top 24 bits make bins of
// relative width 2^-12 in which the median is looked for exactly in a second pass.
std::uint64_t ratio_bin(double r) {
  std::uint64_t bits;
  std::memcpy(&bits, &r, sizeof bits);
  return bits >> 40;
}

template <class ForEachTriangle>
MeshQuality measure(ForEachTriangle&& for_each_triangle) {
  MeshQuality q;
  double sum_min = 0, sum_max = 0, sum_q = 0, sum_ratio = 0;
  q.min_angle_deg = 180;
  q.q_min = 1;
  std::array<std::size_t, MeshQuality::kRatioMarks.size()> at_most{};
  std::unordered_map<std::uint64_t, std::size_t> bins;
  for_each_triangle([&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const TriangleQuality t = triangle_quality(a, b, c);
    if (t.degenerate) {
      ++q.degenerate;
      return;
    }
    ++q.triangles;
    q.min_angle_deg = std::min(q.min_angle_deg, t.amin);
    q.max_angle_deg = std::max(q.max_angle_deg, t.amax);
    q.q_min = std::min(q.q_min, t.q);
    q.ratio_max = std::max(q.ratio_max, t.ratio);
    sum_min += t.amin;
    sum_max += t.amax;
    sum_q += t.q;
    sum_ratio += t.ratio;
    for (std::size_t k = 0; k < at_most.size(); ++k) at_most[k] += t.ratio <= MeshQuality::kRatioMarks[k];
    ++bins[ratio_bin(t.ratio)];
  });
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
  for (std::size_t k = 0; k < at_most.size(); ++k) q.fraction_ratio_at_most[k] = static_cast<double>(at_most[k]) / n;
  // The median (element n/2 of the sorted ratios): its bin, then its place in the bin.
  std::vector<std::pair<std::uint64_t, std::size_t>> sorted(bins.begin(), bins.end());
  std::sort(sorted.begin(), sorted.end());
  std::size_t rank = q.triangles / 2, below = 0;
  std::uint64_t bin = sorted.back().first;
  for (const auto& [b, count] : sorted) {
    if (rank < below + count) {
      bin = b;
      break;
    }
    below += count;
  }
  std::vector<double> in_bin;
  for_each_triangle([&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const TriangleQuality t = triangle_quality(a, b, c);
    if (!t.degenerate && ratio_bin(t.ratio) == bin) in_bin.push_back(t.ratio);
  });
  if (in_bin.size() <= rank - below)  // the passes disagree: not possible with the same bits
    throw std::logic_error("measure_quality: the median's bin changed between passes");
  std::nth_element(in_bin.begin(), in_bin.begin() + static_cast<std::ptrdiff_t>(rank - below), in_bin.end());
  q.ratio_median = in_bin[rank - below];
  return q;
}

}  // namespace

MeshQuality measure_quality(const SurfaceMesh& mesh) {
  return measure([&](auto&& visit) {
    const auto& P = mesh.positions();
    for (const auto& t : mesh.triangles()) visit(P[t[0]], P[t[1]], P[t[2]]);
  });
}

MeshQuality measure_quality(const WeldedPieces& pieces) {
  return measure([&](auto&& visit) {
    for (std::size_t k = 0; k < pieces.count(); ++k) {
      const WeldedPiece p = pieces.piece(k);
      const auto& P = p.positions();
      for (const auto& t : p.triangles()) visit(P[t[0]], P[t[1]], P[t[2]]);
    }
  });
}

}  // namespace um
