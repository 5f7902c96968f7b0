#pragma once
// A scalar field sampled on a regular grid: a signed distance volume, an EM image stack, or any
// field read from HDF5. Plain data, no dependency: the engine's volume operations (algo/sdf.h,
// algo/isosurface.h, algo/contour_tree.h) and readers (io/volume_io.h) share it.
//
// Layout: sample (i, j, k) is at origin + (i sx, j sy, k sz) in `units` (sample centres, not
// voxel corners), stored at index i + nx (j + ny k): x fastest. Values are float32 (a distance
// to within 1e-7 relative, an image's grey level exactly up to 2^24).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.h"

namespace um {

struct ScalarVolume {
  std::array<int, 3> dims{0, 0, 0};  ///< nx, ny, nz samples
  Vec3 origin;                       ///< position of sample (0, 0, 0)
  Vec3 spacing{1, 1, 1};             ///< sample distance along x, y, z; all > 0
  std::string units = "microns";
  std::string field = "distance";  ///< what the values are: "distance" (signed, negative inside) or "intensity"
  std::vector<float> values;       ///< dims[0] * dims[1] * dims[2], x fastest

  /// Optional, empty or the same size as `values`: the index into `label_names` of the
  /// object nearest each sample (-1: none).
  std::vector<std::int32_t> labels;
  std::vector<std::string> label_names;

  std::string source;   ///< what the field was made from (file names)
  std::string command;  ///< the command line that made it

  std::size_t num_samples() const {
    return static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) * static_cast<std::size_t>(dims[2]);
  }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(dims[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims[1]) * k);
  }
  Vec3 point(int i, int j, int k) const {
    return {origin.x + i * spacing.x, origin.y + j * spacing.y, origin.z + k * spacing.z};
  }
  float at(int i, int j, int k) const { return values[index(i, j, k)]; }
  /// The smallest and largest finite value ({0, 0} when there is none).
  std::pair<double, double> finite_range() const {
    double lo = 0, hi = 0;
    bool any = false;
    for (float f : values)
      if (std::isfinite(f)) {
        lo = any ? std::min<double>(lo, f) : f;
        hi = any ? std::max<double>(hi, f) : f;
        any = true;
      }
    return {lo, hi};
  }
  /// The box spanned by the sample centres.
  Box3 bounds() const {
    Box3 b;
    b.extend(origin);
    b.extend(point(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    return b;
  }
};

}  // namespace um
