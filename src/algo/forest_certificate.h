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

/// A measured gap at least this fraction of delta passes (issue 4 allows 1 %).
constexpr double kGapPassFraction = 0.99;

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

/// The certificate of `objects` objects from their neighbouring pairs (each pair once): the
/// counts, the smallest gap, and the failing pairs (intersecting, or closer than
/// kGapPassFraction·delta) in the order given.
ForestCertificate certificate_from_pairs(const std::vector<ForestPair>& pairs, std::size_t objects, double delta);

/// A part of one object's surface, for certificates made piece by piece (blocks of slabs).
struct ForestPiece {
  const SurfaceMesh* mesh = nullptr;
  std::size_t object = 0;  ///< ForestPair::a and ::b are these
  /// Context only: another block owns it and checks it against its own neighbours; a pair of
  /// two context pieces is not checked here (so that no triangle pair is counted twice).
  bool context = false;
};
/// The same over pieces: pairs of pieces of one object are not checked (they are one surface),
/// nor pairs of two context pieces; the results of pieces of the same two objects are summed
/// (intersections) and taken at their minimum (gap). `objects` is the number of objects. With
/// `pairs`, every neighbouring object pair (failing or not) goes there too.
ForestCertificate certify_forest_pieces(const std::vector<ForestPiece>& pieces, std::size_t objects, double delta,
                                        Progress& progress, std::vector<ForestPair>* pairs = nullptr);

}  // namespace um
