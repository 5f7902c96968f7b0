#include <algorithm>

#include "core/errors.h"
#include "io/readers.h"
#include "io/project_io.h"

namespace um {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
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
  for (const char* ext : {".nrrd", ".nhdr", ".h5", ".hdf5", ".hdf", ".tif", ".tiff"})
    if (ends_with(name, ext)) return read_label_volume(path, label_options, progress);
  throw InvalidInput(path.string(), 0, "unknown file type",
                     "open a RECONSTRUCT .ser, a PyReconstruct .jser, a TrakEM2 .xml, an Ultramesh project "
                     "(.umproj) or a label volume (.nrrd, .nhdr, .h5, .tif)");
}

}  // namespace um
