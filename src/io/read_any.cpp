#include <algorithm>
#include <mutex>
#include <type_traits>

#include "core/parallel.h"

#include "core/errors.h"
#include "io/readers.h"
#include "io/project_io.h"
#include "io/detail/streams.h"

namespace um {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
bool is_label_volume_name(const std::string& lower_name) {
  for (const char* ext : {".nrrd", ".nhdr", ".h5", ".hdf5", ".hdf", ".tif", ".tiff"})
    if (ends_with(lower_name, ext)) return true;
  return false;
}

// The series without its contours (not copied first: they may be most of the memory). Every
// field of Series and Section but Section::contours (model/series.h).
StreamedSeries metadata_of(const Series& series) {
  StreamedSeries out;
  Series& h = out.header;
  h.name = series.name;
  h.units = series.units;
  h.source_path = series.source_path;
  h.format = series.format;
  h.z_rule = series.z_rule;
  h.skipped = series.skipped;
  h.warnings = series.warnings;
  h.z_mid_section = series.z_mid_section;
  h.default_thickness = series.default_thickness;
  h.offset3d = series.offset3d;
  h.series_attributes = series.series_attributes;
  h.palette = series.palette;
  for (const Section& s : series.sections) {
    Section m;
    m.index = s.index;
    m.z = s.z;
    m.thickness = s.thickness;
    m.align_locked = s.align_locked;
    m.images = s.images;
    m.source_file = s.source_file;
    out.item_of.push_back(h.sections.size());
    h.sections.push_back(std::move(m));
  }
  return out;
}
}  // namespace

Series read_any(const std::filesystem::path& path, Progress& progress,
                const LabelVolumeOptions& label_options) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path.string() + ": no such file or folder");
  if (std::filesystem::is_directory(path, ec)) return read_reconstruct(path, progress);
  const std::string name = lower(path.filename().string());
  if (ends_with(name, ".ser")) return read_reconstruct(path, progress);
  if (ends_with(name, ".jser")) return read_jser(path, progress);
  if (ends_with(name, ".xml") || ends_with(name, ".xml.gz")) return read_trakem2(path, progress);
  // A project: its series as saved (its surfaces are the app's; commands rebuild what they need).
  if (ends_with(name, kProjectExtension)) return read_project(path, progress).series;
  if (is_label_volume_name(name)) return read_label_volume(path, label_options, progress);
  throw InvalidInput(path.string(), 0, "unknown file type",
                     "open a RECONSTRUCT .ser, a PyReconstruct .jser, a TrakEM2 .xml, an Ultramesh project "
                     "(.umproj) or a label volume (.nrrd, .nhdr, .h5, .tif)");
}


Series detail::assemble(StreamedSeries&& streamed, std::vector<std::vector<Contour>>&& contours_by_item) {
  Series series = std::move(streamed.header);
  for (std::size_t k = 0; k < series.sections.size(); ++k) {
    const std::size_t item = streamed.item_of[k];
    if (item < contours_by_item.size()) series.sections[k].contours = std::move(contours_by_item[item]);
  }
  return series;
}

namespace {
// Hands the sections of a series in memory to `visit`: copies, or (owned) moved out and released.
template <class SeriesRef>
StreamedSeries hand_out(SeriesRef& series, const SectionVisitor& visit, std::size_t threads, Progress& progress,
                        const SharedReading* shared) {
  StreamedSeries out = metadata_of(series);
  progress.begin_stage("Reading sections");
  parallel_for(series.sections.size(), threads, [&](std::size_t k) {
    progress.throw_if_cancelled();
    if (SharedReading::leaves(shared, k)) return;
    if constexpr (std::is_const_v<SeriesRef>) {
      visit(k, Section(series.sections[k]));
    } else {
      visit(k, std::move(series.sections[k]));
      series.sections[k] = Section();
    }
  }, progress);
  progress.throw_if_cancelled();
  return out;
}
}  // namespace

StreamedSeries stream_series(const Series& series, const SectionVisitor& visit, std::size_t threads,
                             Progress& progress, const SharedReading* shared) {
  return hand_out(series, visit, threads, progress, shared);
}

StreamedSeries stream_any(const std::filesystem::path& path, const SectionVisitor& visit, Progress& progress,
                          const LabelVolumeOptions& label_options, std::size_t threads, const SharedReading* shared) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path.string() + ": no such file or folder");
  const std::string name = lower(path.filename().string());
  if (std::filesystem::is_directory(path, ec) || ends_with(name, ".ser"))
    return detail::stream_reconstruct(path, visit, progress, threads, shared);
  if (is_label_volume_name(name))
    return detail::stream_label_volume(path, label_options, visit, progress, threads, shared);
  // One file holding every section: read whole, then handed out and released section by section.
  Series whole = read_any(path, progress, label_options);
  return hand_out(whole, visit, threads, progress, shared);
}

}  // namespace um
