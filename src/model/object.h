#pragma once
// A traced object: every contour of one name across the sections, and what is derived from it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "model/surface_mesh.h"

namespace um {

using ObjectId = std::uint64_t;

/// Where a contour lives in its Series.
struct ContourRef {
  std::size_t section = 0;  ///< position in Series::sections
  std::size_t contour = 0;  ///< position in Section::contours
};

struct Object {
  ObjectId id = 0;
  std::string name;
  Color color;
  bool visible = true;
  std::vector<ContourRef> contours;       ///< closed contours, by section order
  std::vector<ContourRef> open_traces;    ///< lines: kept, never reconstructed
  std::shared_ptr<const SurfaceMesh> mesh;  ///< null until reconstructed
};

struct Series;
/// Groups the closed contours of a series by name into objects, in order of first appearance.
/// Object ids are stable for a given series: 1, 2, ... in that order.
std::vector<Object> collect_objects(const Series& series);

}  // namespace um
