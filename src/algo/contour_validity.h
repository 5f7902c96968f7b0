#pragma once
// Validity of traced contours, decided with exact predicates: what the tilers and the 2-D
// curation need to know before they use a contour, and what a user should fix in the tracing.
#include <cstddef>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/series.h"

namespace um {

struct ContourProblem {
  std::size_t section = 0;   ///< position in Series::sections
  std::size_t contour = 0;   ///< position in Section::contours
  int section_index = 0;     ///< the section's own number
  std::string object;
  std::string file;
  int line = 0;
  std::string kind;          ///< "repeated points", "zero area", "self-intersecting"
  std::string detail;
};

struct ContourValidityReport {
  std::size_t checked = 0;
  std::size_t repeated_points = 0;   ///< contours with consecutive equal points (or last == first)
  std::size_t zero_area = 0;         ///< contours whose points are all collinear
  std::size_t self_intersecting = 0; ///< contours whose boundary crosses or touches itself
  std::vector<ContourProblem> problems;  ///< one entry per contour and kind
};

/// Checks every closed contour of the series: consecutive repeated points, zero area (all
/// points collinear), and self-intersection of the closed polygon after repeated points are
/// removed (exact orientation predicates; touching counts as intersecting). O(n log n) per
/// contour. Reads only; progress per section.
ContourValidityReport check_contours(const Series& series, Progress& progress);

}  // namespace um
