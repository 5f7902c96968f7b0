#pragma once
// The traced input: a Series of Sections, each holding Contours. Coordinates are in series
// units (Series::units, usually "microns"), in section (aligned) coordinates, y up.
//
// Orientation rule (RECONSTRUCT's): a closed contour is a filled region when counter-clockwise
// and a hole of its object when clockwise. Readers of other formats produce the same rule.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/transform.h"

namespace um {

struct Contour {
  std::string name;     ///< object name; contours with the same name form one object
  bool closed = true;   ///< open traces are kept as lines and never reconstructed
  std::vector<Vec2> points;  ///< section coordinates, series units

  // Round-trip data: how the contour was stored in its source file.
  SectionTransform transform;        ///< stored = transform.forward(points)
  std::vector<Vec2> stored_points;   ///< as read (empty if synthesised)
  Color border{1, 0, 1}, fill{1, 0, 1};
  int mode = 9;
  bool hidden = false;
  bool simplified = false;
  std::string comment;
  int source_line = 0;  ///< 1-based line in the source file, 0 when unknown

  double signed_area() const { return um::signed_area(points); }
  /// Clockwise in section coordinates. RECONSTRUCT writes filled traces counter-clockwise and
  /// holes clockwise, but real series hold many clockwise traces that are not holes: whether a
  /// contour is a hole is decided by nesting (the tiler), not by this alone.
  bool is_clockwise() const { return closed && signed_area() < 0; }
};

/// An image of a section with its placement.
struct SectionImage {
  std::string src;          ///< image file: as written by RECONSTRUCT/PyReconstruct (relative to the
                            ///< series folder), resolved to a full path by the TrakEM2 reader
  double mag = 1.0;         ///< size of a (square) pixel in series units
  SectionTransform transform;  ///< stored transform of the image (pixel*mag = forward(section))
  std::vector<Vec2> domain_pixels;  ///< the domain contour as stored, in image pixels
  std::vector<Vec2> domain;         ///< the domain in section coordinates
  std::string domain_name = "domain1";
  double contrast = 1, brightness = 0;
  bool red = true, green = true, blue = true;
  std::string proxy_src;
  double proxy_scale = 1;
  /// Section coordinates of a pixel corner given in image pixels (origin bottom-left, y up).
  Vec2 pixel_to_section(Vec2 pixel) const { return transform.inverse({pixel.x * mag, pixel.y * mag}); }
};

/// Where an image of `width` x `height` pixels lies on its section: the section coordinates of
/// the outer corners of its top-left, top-right and bottom-left pixels as a file stores them (row
/// 0 at the top; RECONSTRUCT counts pixel rows up from the bottom, so row 0 is pixel row
/// `height`). When `affine`, the map from (column, row) to section coordinates is the affine one
/// these three corners define; otherwise (a polynomial transform, dim 4-6 with non-affine terms)
/// place each pixel by SectionImage::transform.forward, as the section view does.
struct ImageFrame {
  Vec2 top_left, top_right, bottom_left;
  bool affine = true;
};
ImageFrame image_frame(const SectionImage& image, int width, int height);

struct Section {
  int index = 0;            ///< the section number of the source (file suffix for RECONSTRUCT)
  double z = 0;             ///< z of the section plane, series units (see Series::z_rule)
  double thickness = 0.05;  ///< series units
  bool align_locked = false;
  std::vector<SectionImage> images;
  std::vector<Contour> contours;
  std::string source_file;
};

/// An item a reader left out, with where it was and why. Nothing is dropped silently.
struct SkippedItem {
  std::string file;
  int line = 0;
  std::string item;    ///< e.g. "contour 'domain1'"
  std::string reason;  ///< e.g. "image domain"
};

struct Series {
  std::string name;
  std::string units = "microns";
  std::string source_path;  ///< what was opened
  std::string format;       ///< "reconstruct", "pyreconstruct-jser", "trakem2", "label-volume", ...
  std::string z_rule;       ///< how z was computed, stated in every output
  std::vector<Section> sections;  ///< sorted by index
  std::vector<SkippedItem> skipped;
  std::vector<std::string> warnings;

  // RECONSTRUCT series-level state kept for a faithful round trip.
  bool z_mid_section = false;
  double default_thickness = 0.05;
  Vec3 offset3d;
  std::vector<std::pair<std::string, std::string>> series_attributes;  ///< in file order
  std::vector<Contour> palette;

  const Section* find_section(int index) const;
};

/// Counts that `ultramesh-cli info` prints. `contours` counts the closed traces of objects
/// (what will be reconstructed); `objects` the names that own at least one of them.
struct SeriesStats {
  std::size_t sections = 0;
  std::size_t objects = 0;
  std::size_t contours = 0;
  std::size_t points = 0;        ///< points of the counted contours
  std::size_t open_traces = 0;   ///< open traces of objects (kept as lines)
  std::size_t clockwise = 0;     ///< counted contours that are clockwise
  std::size_t images = 0;
  double z_min = 0, z_max = 0;
  Box2 bbox;                     ///< of the counted contours, section coordinates
};

SeriesStats compute_stats(const Series& series);

/// Section z values by RECONSTRUCT's rule (formats.md §1.7): sorted by index, a leading
/// section 0 skipped, z(n) = sum of thickness of present sections with smaller index (and
/// index > 0 if 0 is skipped), plus thickness(n) (top) or thickness(n)/2 (zMidSection).
/// Sets Section::z and Series::z_rule. A section 0 keeps z = 0.
void apply_reconstruct_z_rule(Series& series);

}  // namespace um
