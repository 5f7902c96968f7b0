#pragma once
// 2-D curation (dissertation §2.4.1, criterion 4): on every section, the regions of different
// objects end at least δ apart in xy, changed only where they came closer.
//
// The split is symmetric and does not depend on the order of the objects. On each section the
// objects that come closer than δ (or overlap) form clusters; within a cluster each object's
// exclusive part (its region minus the others') grows at equal speed, in steps of δ/8, and every
// contested point goes to the object whose front reaches it first: an approximation of the
// generalized Voronoi partition of the exclusive parts that errs by at most δ/16 toward either
// side. Each object then loses what lies within δ/2 of the others' cells (dilate δ/2, clip,
// erode, in one step). Two regions so trimmed are at least δ apart whatever the cells are, and
// the result is checked exactly afterwards (check_section_gaps), so the guarantee does not rest
// on the approximation. Three or more objects meeting at a point are handled by the same growth.
//
// Nesting (criterion 5): where two objects overlap on a section by more than
// `nested_fraction` of the smaller one's area (an organelle traced inside a dendrite, a spine
// head traced over its spine, a duplicate trace), the smaller keeps the overlap and the larger
// gets a hole at least δ around it (on equal areas the name that sorts first keeps it); this is
// reported. Smaller overlaps are split between the two by the equal-speed growth.
//
// The new vertices are simplified within `simplify` δ (see CurationOptions).
//
// Same-object contours that cross are merged into their union, as the tiler reads them
// (clean_outlines). Contours of objects that need no change keep their points exactly.
//
// Units: δ and every area and distance are in series units (usually microns).
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/series.h"

namespace um {

struct CurationOptions {
  double delta = 0.01;            ///< minimum xy gap between objects on a section; > 0
  double nested_fraction = 0.5;   ///< see the header comment (nesting)
  /// Pieces of a trimmed region smaller than this area (default δ², below tracing resolution)
  /// are dropped and reported.
  double min_piece_area = -1;
  std::size_t threads = 0;        ///< sections curated at once (0: one per core); same output
  /// The vertices curation makes (along trims and around holes) are simplified within this
  /// fraction of δ (Douglas-Peucker; the input's vertices stay), and the trims reach that much
  /// further so that the gap stays at least δ. Curved trims of traced or pixel outlines otherwise
  /// multiply the points several times, and the surfaces' triangles with them. An object's
  /// simplified contours are used only if they stay simple, apart and nested as before
  /// (checked exactly). 0: off; at most 0.25.
  double simplify = 0.125;
};

/// A pair of objects on one section whose closed contours are closer than δ in xy.
struct CloseContourPair {
  int section = 0;
  std::string a, b;     ///< a < b
  double distance = 0;  ///< smallest distance between their outlines; 0 when the regions overlap
  bool overlap = false; ///< the regions share interior points (crossing or nested)
};

/// What curation did to one object on one section.
struct CurationChange {
  int section = 0;                 ///< section index
  std::string object;
  std::vector<int> lines;          ///< source lines of the object's original contours there
  double area_before = 0, area_after = 0;
  std::size_t contours_before = 0, contours_after = 0;
  double min_gap_before = 0;       ///< smallest xy distance to another object before (0: overlap)
  std::vector<std::string> neighbours;  ///< objects it was closer than δ to
  std::string what;                ///< e.g. "trimmed", "merged 2 contours", "nested inside d01"
};

struct CurationResult {
  double delta = 0;                ///< the gap the contours were curated to (CurationOptions::delta)
  Series series;                   ///< the curated series (unchanged contours kept exactly)
  std::vector<CurationChange> changes;   ///< sorted by section, then object
  std::vector<std::string> warnings;     ///< every dropped piece, fallback and nesting
  /// The first outline_warning_objects.size() warnings are the outlines' (clean_outlines: merged
  /// or repaired contours), object by object in name order, each of this object; the rest are
  /// the sections'.
  std::vector<std::string> outline_warning_objects;
  std::size_t close_pairs = 0;     ///< object pairs closer than δ on a section, before
  std::size_t overlapping_pairs = 0;   ///< of them, pairs whose traces overlapped
  std::size_t nested_pairs = 0;
  std::size_t clusters = 0;
  std::size_t sections_changed = 0;
  double area_removed = 0;         ///< total area taken from objects (most of it holes for nested ones)
  /// Objects that had closed contours before and have none after (duplicate or nested traces
  /// of other objects on every section they were on); each is also a warning.
  std::vector<std::string> objects_removed;
  double seconds = 0;
  /// After curation (check_section_gaps): pairs still closer than δ (none when curation worked).
  std::vector<CloseContourPair> remaining;
  double min_gap_after = 0;        ///< smallest xy gap between objects after (inf when none)
};

/// Curates every section of `series`. Throws Cancelled when cancelled, InvalidInput for δ ≤ 0.
CurationResult curate(const Series& series, const CurationOptions& options, Progress& progress);

/// Curation is per section: this is curate() of `series` but for the one series-wide figure,
/// `objects_removed` (left empty), so that a series read one section at a time can be curated
/// section by section and give what curate() of the whole would (ops/blocks). The caller adds
/// up the figures, puts the warnings in curate()'s order (outline warnings by object, then the
/// sections') and lists the removed objects itself (removed_object_warning).
CurationResult curate_sections(const Series& series, const CurationOptions& options, Progress& progress);
/// The warning curate() gives for an object with no contour left after curation.
std::string removed_object_warning(const std::string& name);

/// Independent check of criterion 4: every pair of different objects' closed contours on each
/// section, with their smallest xy distance, exact (filtered, then exact arithmetic near δ).
/// Returns the pairs closer than δ; `min_gap` receives the smallest gap found between objects
/// whose boxes come within δ (infinity when there is none).
std::vector<CloseContourPair> check_section_gaps(const Series& series, double delta, double* min_gap,
                                                 std::size_t threads, Progress& progress);

}  // namespace um
