// EM image stacks as volumes: a folder of PNG or TIFF images, one slice each, in name order.
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>

#include "core/errors.h"
#include "io/readers.h"
#include "io/volume_io.h"

namespace um {
namespace {

namespace fs = std::filesystem;

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

/// Name order with runs of digits compared as numbers (slice_9 before slice_10).
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && a[i2] == '0') ++i2;
      while (j2 < b.size() && b[j2] == '0') ++j2;
      std::size_t ie = i2, je = j2;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      if (ie - i2 != je - j2) return ie - i2 < je - j2;
      const int c = a.compare(i2, ie - i2, b, j2, je - j2);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

/// One PNG as grey levels (8- or 16-bit; colour converted to grey by libpng).
void read_png(const fs::path& file, int& w, int& h, std::vector<float>& out) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.string().c_str()))
    throw InvalidInput(file.string(), 0, std::string("not a readable PNG image (") + image.message + ")");
  const bool sixteen = (image.format & PNG_FORMAT_FLAG_LINEAR) != 0;
  image.format = sixteen ? PNG_FORMAT_LINEAR_Y : PNG_FORMAT_GRAY;
  w = static_cast<int>(image.width);
  h = static_cast<int>(image.height);
  std::vector<unsigned char> buffer(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr))
    throw InvalidInput(file.string(), 0, std::string("cannot decode the PNG image (") + image.message + ")");
  out.resize(static_cast<std::size_t>(w) * h);
  if (sixteen) {
    const auto* p = reinterpret_cast<const std::uint16_t*>(buffer.data());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = p[i];
  } else {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = buffer[i];
  }
}

}  // namespace

ScalarVolume read_image_stack(const fs::path& folder, const std::array<double, 3>& voxel_size, bool voxel_size_given,
                              std::vector<std::string>& warnings, Progress& progress) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InvalidInput(folder.string(), 0, "is not a folder of images");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string x = lower_ext(e.path());
    if (e.is_regular_file() && (x == ".png" || x == ".tif" || x == ".tiff")) files.push_back(e.path());
  }
  if (files.empty())
    throw InvalidInput(folder.string(), 0, "holds no .png, .tif or .tiff images", "give the folder of the stack's slices");
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
  ScalarVolume v;
  v.field = "intensity";
  v.source = folder.string();
  progress.begin_stage("Reading " + folder.filename().string());
  std::vector<float> slice;
  for (std::size_t k = 0; k < files.size(); ++k) {
    progress.throw_if_cancelled();
    int w = 0, h = 0;
    if (lower_ext(files[k]) == ".png") {
      read_png(files[k], w, h, slice);
    } else {
      LabelVolumeOptions o;
      o.default_voxel_size = voxel_size;
      const ScalarVolume one = read_sample_volume(files[k], o, warnings, progress);
      if (one.dims[2] != 1)
        warnings.push_back(files[k].string() + ": has " + std::to_string(one.dims[2]) +
                           " pages; the stack takes its first as one slice");
      w = one.dims[0];
      h = one.dims[1];
      slice.assign(one.values.begin(), one.values.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(w) * h));
    }
    if (k == 0) {
      if (static_cast<double>(w) * h * files.size() > static_cast<double>(std::size_t{1} << 31))
        throw InvalidInput(folder.string(), 0, "the stack has more than 2^31 samples", "crop it");
      v.dims = {w, h, static_cast<int>(files.size())};
      v.values.resize(v.num_samples());
    } else if (w != v.dims[0] || h != v.dims[1]) {
      throw InvalidInput(files[k].string(), 0,
                         "is " + std::to_string(w) + " x " + std::to_string(h) + " pixels, the first image " +
                             files[0].filename().string() + " " + std::to_string(v.dims[0]) + " x " +
                             std::to_string(v.dims[1]),
                         "every slice of a stack has the same size");
    }
    std::copy(slice.begin(), slice.end(), v.values.begin() + static_cast<std::ptrdiff_t>(k * slice.size()));
    progress.advance(static_cast<double>(k + 1) / files.size());
  }
  // A folder's images do not state the distance between them; the voxel size is the user's.
  v.spacing = {voxel_size[0], voxel_size[1], voxel_size[2]};
  v.origin = 0.5 * v.spacing;
  v.units = "microns";
  if (!voxel_size_given)
    warnings.push_back(folder.string() + ": a folder of images states no voxel size; taken as " +
                       std::to_string(v.spacing.x) + " x " + std::to_string(v.spacing.y) + " x " +
                       std::to_string(v.spacing.z) + " microns (give --voxel-size X Y Z)");
  return v;
}

}  // namespace um
