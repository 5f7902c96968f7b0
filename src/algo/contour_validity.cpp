#include "algo/contour_validity.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_2;

}  // namespace

ContourValidityReport check_contours(const Series& series, Progress& progress) {
  ContourValidityReport report;
  progress.begin_stage("Checking contours");
  for (std::size_t si = 0; si < series.sections.size(); ++si) {
    progress.throw_if_cancelled();
    const Section& sec = series.sections[si];
    for (std::size_t ci = 0; ci < sec.contours.size(); ++ci) {
      const Contour& c = sec.contours[ci];
      if (!c.closed) continue;
      ++report.checked;
      auto add = [&](const std::string& kind, const std::string& detail) {
        report.problems.push_back({si, ci, sec.index, c.name, sec.source_file, c.source_line, kind, detail});
      };
      std::vector<Point> pts;
      pts.reserve(c.points.size());
      std::size_t repeats = 0;
      for (const Vec2& p : c.points) {
        const Point q(p.x, p.y);
        if (!pts.empty() && pts.back() == q) {
          ++repeats;
          continue;
        }
        pts.push_back(q);
      }
      while (pts.size() > 1 && pts.front() == pts.back()) {
        pts.pop_back();
        ++repeats;
      }
      if (repeats) {
        ++report.repeated_points;
        add("repeated points", std::to_string(repeats) + " repeated consecutive point(s)");
      }
      bool collinear = true;
      for (std::size_t i = 2; i < pts.size() && collinear; ++i)
        collinear = CGAL::collinear(pts[0], pts[1], pts[i]);
      if (pts.size() < 3 || collinear) {
        ++report.zero_area;
        add("zero area", std::to_string(pts.size()) + " distinct point(s), all on one line");
        continue;
      }
      const CGAL::Polygon_2<K> polygon(pts.begin(), pts.end());
      if (!polygon.is_simple()) {
        ++report.self_intersecting;
        add("self-intersecting", "the outline crosses or touches itself");
      }
    }
    progress.advance(static_cast<double>(si + 1) / static_cast<double>(series.sections.size()));
  }
  return report;
}

}  // namespace um
