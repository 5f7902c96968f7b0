#pragma once
// A traced object: every contour of one name across the sections, and what is derived from it.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "model/cable_model.h"
#include "model/surface_mesh.h"

namespace um {

using ObjectId = std::uint64_t;

/// Where a contour lives in its Series.
struct ContourRef {
  std::size_t section = 0;  ///< position in Series::sections
  std::size_t contour = 0;  ///< position in Section::contours
};

/// What reconstruction measured about an object's surface (units: series units, squared and
/// cubed). Valid when `measured`.
struct SurfaceFigures {
  bool measured = false;
  double area = 0, volume = 0;
  int genus = 0;
  std::size_t components = 0, triangles = 0;
  bool certified = false;   ///< closed, manifold, outward, no self-intersections, contours reproduced
  std::string problem;      ///< why not certified (empty when certified)
  double min_angle_deg = 0;
  double contour_deviation = 0;  ///< largest distance between the sliced mesh and the contours
  /// The forest certificate's verdict on this object, when the objects were reconstructed
  /// together with a gap delta (series units): the neighbours it meets or comes closer to than
  /// 0.99 delta, with the measured gap (0 when they meet).
  bool forest_checked = false;
  double forest_delta = 0;
  std::vector<std::pair<std::string, double>> forest_failing;
};

struct Object {
  ObjectId id = 0;
  std::string name;
  Color color;
  bool visible = true;
  std::vector<ContourRef> contours;       ///< closed contours, by section order
  std::vector<ContourRef> open_traces;    ///< lines: kept, never reconstructed
  std::shared_ptr<const SurfaceMesh> mesh;  ///< null until reconstructed
  SurfaceFigures figures;                   ///< with the mesh
  /// The cable model of the mesh (Surfaces > Reduce to cable models); null until made, and
  /// dropped with the mesh it was made from.
  std::shared_ptr<const CableModel> cable;
  /// A group per mesh triangle shown in colours (the regions of a κCVT remesh); null when
  /// none, and dropped with the mesh it was made for.
  std::shared_ptr<const std::vector<std::uint32_t>> triangle_group;
};

struct Series;
/// Groups the closed contours of a series by name into objects, in order of first appearance.
/// Object ids are stable for a given series: 1, 2, ... in that order.
std::vector<Object> collect_objects(const Series& series);

}  // namespace um
