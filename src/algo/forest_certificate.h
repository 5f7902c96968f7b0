#pragma once
// The certificate of a forest: several objects' surfaces meant to be disjoint and at least
// delta apart (issue 4). Per pair of neighbouring objects (bounding boxes within delta): the
// number of intersecting triangle pairs (exact predicates; touching counts) and the measured
// minimum gap between the surfaces (triangle-to-triangle distance, double precision), reported
// only where it is below delta, else "at least delta". Independent of how the forest was
// built; the per-object checks are certify_mesh's.
#include <cstddef>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct ForestPair {
  std::size_t a = 0, b = 0;             ///< object positions in the input
  std::size_t intersecting_pairs = 0;   ///< triangle pairs of a and b that meet
  /// 0 when they meet; exact below delta; infinity ("at least delta") otherwise: pairs farther
  /// apart than delta are not all measured.
  double min_gap = 0;
};

struct ForestCertificate {
  double delta = 0;
  std::size_t objects = 0;
  std::size_t neighbouring_pairs = 0;   ///< object pairs whose boxes come within delta
  std::vector<ForestPair> failing;      ///< pairs that intersect or are closer than delta
  std::size_t intersecting_object_pairs = 0, intersecting_triangle_pairs = 0;
  std::size_t pairs_below_delta = 0;    ///< including the intersecting ones
  double min_gap = 0;                   ///< smallest over neighbouring pairs; infinity: at least delta
  bool ok() const { return failing.empty(); }
};

/// Certifies that the surfaces do not meet and stay at least delta apart (delta >= 0; with
/// delta 0 only intersections fail). A measured gap within 1 % of delta passes. Throws
/// Cancelled when cancelled.
ForestCertificate certify_forest(const std::vector<const SurfaceMesh*>& meshes, double delta, Progress& progress);

}  // namespace um
