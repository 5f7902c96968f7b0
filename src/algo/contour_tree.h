#pragma once
// The contour tree of a sampled field (Carr, Snoeyink and Axen 2003): how the connected
// components of the level sets {f = v} are born, merge, split and die as v sweeps the range.
//
// The field is the piecewise linear interpolant on the same Freudenthal triangulation the
// isosurfaces use (algo/isosurface.h), so each arc of the tree is one family of isosurface
// components. Samples are ordered by (value, index): equal values are a symbolic perturbation,
// every sample has a distinct rank, and the tree is unique. The grid is the domain (no padding):
// components that reach the grid's faces are cut there.
//
// Algorithm: join tree (superlevel components, by union-find from the highest sample down)
// and split tree (sublevel, from the lowest up) over all samples, merged leaf by leaf into the
// augmented contour tree, then reduced to its critical nodes. Memory about 40 bytes per sample
// while it runs; time O(n log n) for the sort (both cores), the rest near linear.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "model/volume.h"

namespace um {

enum class CriticalKind : std::uint8_t {
  minimum,  ///< a component is born as v rises
  maximum,  ///< a component dies
  join,     ///< two or more components merge (more arcs below than above)
  split,    ///< a component splits (more arcs above than below)
  saddle,   ///< several arcs above and below at once
};

struct ContourTreeNode {
  std::uint32_t sample = 0;  ///< index into the volume's values (x fastest)
  float value = 0;
  CriticalKind kind = CriticalKind::minimum;
};

struct ContourTreeArc {
  std::uint32_t upper = 0, lower = 0;  ///< node indices; the arc's contours have values between theirs
  std::uint32_t samples = 0;           ///< regular samples on the arc (not counting its nodes)
};

struct ContourTree {
  std::vector<ContourTreeNode> nodes;  ///< in increasing (value, sample index) order
  std::vector<ContourTreeArc> arcs;    ///< ordered by upper node, then by the first sample below it
  /// Per sample, the arc it lies on, or kNode for a node's sample. Empty unless
  /// ContourTreeOptions::arc_of_samples.
  std::vector<std::uint32_t> arc_of_sample;
  static constexpr std::uint32_t kNode = UINT32_MAX;
  double seconds = 0;

  /// The arcs whose contours include value v (upper node's value >= v > lower node's value,
  /// in the perturbed order): one per isosurface component at v.
  std::vector<std::uint32_t> arcs_at(double v) const;
};

struct ContourTreeOptions {
  bool arc_of_samples = false;  ///< also keep each sample's arc (4 bytes per sample)
  std::size_t threads = 0;
};

/// The tree with its short branches pruned (Carr, Snoeyink and Polis 2004: leaf pruning by
/// persistence): repeatedly, the leaf arc whose value span is smallest is removed while that span
/// is below `persistence` (field units) and its saddle keeps two or more other arcs; a node left
/// with one arc above and one below is dissolved and its arcs joined. The global extrema stay.
struct SimplifiedContourTree {
  std::vector<ContourTreeNode> nodes;             ///< the nodes kept, in the tree's order
  std::vector<ContourTreeArc> arcs;               ///< upper, lower: indices into `nodes`; samples summed
  std::vector<std::uint32_t> arc_of_original;     ///< per arc of the tree, its arc here (kPruned: pruned)
  static constexpr std::uint32_t kPruned = UINT32_MAX;
  double persistence = 0;
};
SimplifiedContourTree simplify_contour_tree(const ContourTree& tree, double persistence);

/// The arc of `tree` (built with arc_of_samples) that each component of `surface` (extracted
/// from `volume` at `value` with IsosurfaceOptions::components and vertex_samples) lies on:
/// found from a crossing edge whose end's arc spans `value`; kNone where none does.
struct Isosurface;
std::vector<std::uint32_t> arcs_of_components(const ContourTree& tree, const ScalarVolume& volume,
                                              const Isosurface& surface, double value);
static constexpr std::uint32_t kNoArc = UINT32_MAX;

/// The contour tree of `volume.values`. Throws InvalidInput for an empty volume or one of more
/// than 2^32 - 2 samples; Cancelled.
ContourTree compute_contour_tree(const ScalarVolume& volume, const ContourTreeOptions& options, Progress& progress);

}  // namespace um
