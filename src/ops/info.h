#pragma once
// The description of a loaded series that `ultramesh-cli info` prints and the app shows.
#include <string>

#include "algo/contour_validity.h"
#include "model/series.h"

namespace um::ops {

/// One JSON object with the keys sections, objects, contours, points, units, z_min, z_max,
/// skipped (a count), and details: format, name, source, z_rule, open_traces, clockwise, images,
/// bbox, warnings, skipped_items (each with file, line, item, reason) and skipped_by_reason.
/// `max_items` limits the listed skipped items (the count stays exact); 0 = no limit.
/// With `validity`, adds "contour_problems": counts by kind and the problems (same limit).
std::string info_json(const Series& series, std::size_t max_items = 0,
                      const ContourValidityReport* validity = nullptr);

/// The same as readable text; lists at most `max_items` skipped items (0 = all).
std::string info_text(const Series& series, std::size_t max_items = 20,
                      const ContourValidityReport* validity = nullptr);

}  // namespace um::ops
