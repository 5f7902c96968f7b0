#pragma once
// A synthetic serial-section series that looks like real neuropil to the algorithms: tortuous,
// branching, tightly packed neurites (axons passing within tens of nanometres of each other
// and of a spiny dendrite), sections ~45-50 nm apart, a few nm of xy detail. Deterministic for
// a given seed. Units: microns.
#include <cstdint>

#include "model/series.h"

namespace um {

struct PhantomOptions {
  std::uint64_t seed = 1;
  int sections = 60;               ///< number of sections
  double section_thickness = 0.045;///< microns; each section's thickness is jittered by ±10 %
  double field_size = 3.0;         ///< side of the square field of view, microns
  int axons = 8;                   ///< number of passing axons (some of them branch)
  int dendrite_spines = 6;         ///< spines on the dendrite
  double min_gap = 0.02;           ///< target smallest gap between different objects, microns
  double xy_noise = 0.003;         ///< amplitude of xy detail, microns
  int points_per_micron = 120;     ///< contour sampling density along the outline (min 12 points)
  /// Number of pairs of neighbouring objects made to overlap slightly (by `overlap_depth`) on
  /// one section each, like real tracings; 0 (default) keeps every gap >= min_gap. Each
  /// deliberate overlap is listed in Series::warnings ("phantom: deliberate overlap ...").
  int overlap_pairs = 0;
  double overlap_depth = 0.02;     ///< microns of interpenetration of a deliberate overlap
};

/// Generates the phantom. Contours of different objects never overlap; the smallest gap
/// between them is at least `min_gap` (the 2D curation in issue 4 tests against it), except
/// for the `overlap_pairs` deliberate overlaps. Objects: "d01" (spiny dendrite), "m01"
/// (mitochondrion-like, with a hole on its middle sections), "a01".."aNN" (axons; a01 ends
/// inside the field, a02 is untraced on one section, a03 and a05 branch, a04 has a bouton).
/// Contours the generator had to drop to keep the gap are recorded in Series::skipped.
/// A few sections carry a non-identity transform (dim 3, and one dim 6) with
/// stored_points = transform.forward(points).
Series generate_phantom(const PhantomOptions& options);

}  // namespace um
