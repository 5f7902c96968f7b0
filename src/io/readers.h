#pragma once
// Readers and writers of traced series. Every reader returns a Series in section coordinates
// (transforms applied), sorted by section index, with z set and Series::z_rule stating how,
// and lists in Series::skipped every item it left out and why. Malformed input throws
// um::InvalidInput naming the file and line; a reader never crashes on bad bytes.
//
// Units: RECONSTRUCT and PyReconstruct series keep their own unit (usually microns).
// TrakEM2 projects and label volumes are converted to microns when their header states a known
// length unit (nm, um/micron, mm); otherwise the stated unit is kept.
#include <array>
#include <filesystem>
#include <functional>
#include <string>

#include "core/progress.h"
#include "model/series.h"
#include "model/volume.h"

namespace um {

/// RECONSTRUCT series: `ser` is the `.ser` file; the section files `<stem>.<N>` beside it are
/// read in parallel. Open traces are kept (closed = false); image domains, `domain*` contours
/// and traces with fewer than 3 points are skipped and listed.
Series read_reconstruct(const std::filesystem::path& ser, Progress& progress);

/// PyReconstruct `.jser`, both layouts (`{"series","sections"}` and one key per file).
Series read_jser(const std::filesystem::path& jser, Progress& progress);

/// TrakEM2 project XML (optionally gzipped). `t2_area_list` areas become contours (outer
/// rings counter-clockwise, holes clockwise, even-odd), `t2_profile` Bezier outlines are
/// sampled into closed or open contours. Treelines, area-tree skeletons, polylines and pipes are
/// 3-D skeletons, listed in Series::skipped until the cable export reads them.
/// y is flipped so that the result is y up like RECONSTRUCT. z = calibrated layer z.
Series read_trakem2(const std::filesystem::path& xml, Progress& progress);

struct LabelVolumeOptions {
  std::string hdf5_dataset;  ///< dataset path inside an HDF5 file; empty = the only/first 3-D integer dataset
  /// Voxel size (x, y, z) used when the file states none; series units (microns).
  std::array<double, 3> default_voxel_size{1.0, 1.0, 1.0};
  bool ignore_zero = true;   ///< label 0 is background
};

/// A label volume (NRRD `.nrrd`/`.nhdr` raw or gzip, attached or detached; HDF5; multi-page
/// TIFF), streamed slice by slice. Every label on every z slice becomes exact pixel-boundary
/// polygons: outer rings counter-clockwise, holes clockwise, each label an object named
/// `label_<id>`. Voxel (i, j, k) covers x in [i, i+1)·sx, y in [j, j+1)·sy; slice k is the
/// section with index k at z = (k + 0.5)·sz, thickness sz.
Series read_label_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                         Progress& progress);

/// The samples of an integer volume (NRRD, HDF5 integer dataset, multi-page TIFF: an EM image
/// stack or a label volume) as a ScalarVolume of field "intensity": sample (i, j, k) at the
/// voxel's centre ((i + 0.5) sx, (j + 0.5) sy, (k + 0.5) sz), the voxel size and units as
/// read_label_volume finds them. Read slice by slice into place. The readers' warnings (a
/// missing unit, ...) are appended to `warnings`.
ScalarVolume read_sample_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                                std::vector<std::string>& warnings, Progress& progress);

/// A series read one section at a time (issue 11: whole volumes in bounded memory). `header` is
/// the series with every section's metadata (index, z, thickness, images, source file) but no
/// contours, sorted and with z set as the whole reader would; `item_of[k]` is the item (the
/// number the visitor was given) that header.sections[k] came from. Items the reader dropped
/// (a duplicate section index, a file holding no section) are in header.skipped and in no
/// item_of.
struct StreamedSeries {
  Series header;
  std::vector<std::size_t> item_of;
};
/// Called once per section the reader parsed, with its contours (item: 0, 1, ... in the reader's
/// order, which is not always the final one), before the reader has ordered the sections, set
/// their z or dropped duplicates: only the items in StreamedSeries::item_of are the series'.
/// From worker threads, in no fixed order, so it must be thread-safe. What it throws is thrown
/// again once the read ends (a RECONSTRUCT read finishes the files in hand first).
using SectionVisitor = std::function<void(std::size_t item, Section&& section)>;

/// What a reader knows of one item once it has parsed it: the section (metadata only: no
/// contours, no images) unless the item held none, and what the reader skipped or warned of there.
struct SectionMetadata {
  std::size_t item = 0;
  bool is_section = false;
  Section section;
  std::vector<SkippedItem> skipped;
  std::vector<std::string> warnings;
};
/// A series read by several processes together (MPI ranks), each parsing and visiting only
/// some of the items. `parses(item)`: whether this process parses it. Where the sections'
/// metadata is only known by parsing them (RECONSTRUCT section files), `exchange` is called
/// once, from the reading thread, with the metadata of the items this process parsed, and
/// must return every item's (its own and the others'), in any order; the reader then orders the
/// sections as if it had read them all. Readers that know every section from a header (label
/// volumes) or a single file (read whole) do not call it.
struct SharedReading {
  std::function<bool(std::size_t item)> parses;
  std::function<std::vector<SectionMetadata>(std::vector<SectionMetadata>&& own)> exchange;
  /// Another process parses `item` (never when there is no SharedReading or no `parses`).
  static bool leaves(const SharedReading* shared, std::size_t item) {
    return shared && shared->parses && !shared->parses(item);
  }
};

/// Reads the series at `path` (anything read_any reads) section by section: RECONSTRUCT section
/// files and label volume slices are read, handed to `visit` and released, so that no more than
/// a few sections are held at once; the other formats are single files, read whole and then
/// handed out section by section. Every section read_any would return is visited once, with the
/// contours read_any would give it. `threads`: sections read (and visited) at once, 0 for one
/// per core. Throws what the readers throw, and Cancelled.
/// With `shared`, only the items shared->parses() are parsed and visited (the header is still
/// the whole series').
StreamedSeries stream_any(const std::filesystem::path& path, const SectionVisitor& visit, Progress& progress,
                          const LabelVolumeOptions& label_options = {}, std::size_t threads = 0,
                          const SharedReading* shared = nullptr);
/// The same over a series already in memory (each section copied to `visit`).
StreamedSeries stream_series(const Series& series, const SectionVisitor& visit, std::size_t threads,
                             Progress& progress, const SharedReading* shared = nullptr);

/// Chooses the reader from the path: a `.ser` file or a folder holding one, `.jser`, `.xml` or
/// `.xml.gz` (TrakEM2), `.nrrd`/`.nhdr`/`.h5`/`.hdf5`/`.tif`/`.tiff` (label volume).
Series read_any(const std::filesystem::path& path, Progress& progress,
                const LabelVolumeOptions& label_options = {});

/// Writes a RECONSTRUCT series `<dir>/<name>.ser` and `<dir>/<name>.<index>`. Contours are
/// written through their own transform (stored = transform.forward(points)) with 17
/// significant digits, so that reading back gives the same section coordinates within 1e-12
/// relative; image transforms and domains are kept. Creates `dir` if needed. Returns warnings
/// (e.g. names with characters RECONSTRUCT cannot read, which are replaced by '_').
std::vector<std::string> write_reconstruct(const Series& series, const std::filesystem::path& dir,
                       const std::string& name, Progress& progress);

}  // namespace um
