#pragma once
// Scalar volumes in HDF5 (the layout below, written and read), and any 3-D numeric dataset of
// someone else's HDF5 file read as a volume.
//
// Layout (version 1), every name at the file's root so that `h5py.File(f)["distance"]` works:
//   /<field>   float32 dataset, shape (nz, ny, nx) (x fastest, as C and h5py index it),
//              chunked (at most 32 x 32 x 32), shuffled and deflated; <field> is the volume's
//              field ("distance": signed, negative inside; "intensity": an image).
//   /labels    optional int32 dataset of the same shape and chunks: the index of the nearest
//              object (-1: none), with attribute `names` (variable-length strings, index order).
//   attributes of the root group:
//     format  "ultramesh-volume"       version  1 (int)
//     field   the field's name          units    e.g. "microns"
//     origin  double[3] x, y, z of sample (0, 0, 0)
//     spacing double[3] sample distances along x, y, z
//     source  what the field was made from      command  the command line that made it
//   and on the field dataset, `element_size_um` double[3] (z, y, x) when the units are microns,
//   the convention ilastik, CREMI and the label-volume reader use.
//
// Reading goes slab by slab of chunks straight into the volume's array, so a volume is never
// held twice; other files' datasets (any integer or float type, rank 3) are converted to float.
#include <cstddef>
#include <filesystem>
#include <array>
#include <string>
#include <vector>

#include "core/progress.h"
#include "model/volume.h"

namespace um {

struct VolumeWriteOptions {
  int compression = 4;  ///< deflate level 0 (none) .. 9
  int chunk = 32;       ///< chunk edge (samples)
};

/// Writes the volume (throws IoError naming the file; InvalidInput for an inconsistent volume).
void write_volume_hdf5(const ScalarVolume& volume, const std::filesystem::path& path,
                       const VolumeWriteOptions& options = {});

struct VolumeReadOptions {
  std::string dataset;           ///< the dataset to read (default: the layout's field, else the first 3-D numeric one)
  std::size_t max_samples = std::size_t{1} << 31;  ///< refuse larger volumes (4 bytes each)
  bool labels = true;            ///< also read /labels when present
};

/// Reads a volume written by write_volume_hdf5, or a 3-D dataset of any HDF5 file (then origin
/// 0 and spacing from `element_size_um` or 1, units "voxels" unless stated). Throws InvalidInput
/// naming the file and what is wrong; Cancelled.
ScalarVolume read_volume_hdf5(const std::filesystem::path& path, const VolumeReadOptions& options,
                              Progress& progress);

/// An EM image stack given as a folder of images, one slice each in name order (numbers in
/// names compared as numbers): PNG (8- or 16-bit grey; colour turned grey) and TIFF (the first
/// page of each; integer grey levels). The voxel size is `voxel_size` (microns; a folder of
/// images does not state it, so a warning says so unless `voxel_size_given`). Field
/// "intensity", samples at voxel centres. Throws InvalidInput naming the file that differs in
/// size or does not decode; Cancelled.
ScalarVolume read_image_stack(const std::filesystem::path& folder, const std::array<double, 3>& voxel_size,
                              bool voxel_size_given, std::vector<std::string>& warnings, Progress& progress);

/// A volume from any file the engine reads as one: `.h5`/`.hdf5`/`.hdf` by read_volume_hdf5
/// (float or integer datasets; `label_options.hdf5_dataset` names one), `.nrrd`/`.nhdr`/`.tif`/
/// `.tiff` (EM image stacks, label volumes) by read_sample_volume, a folder by read_image_stack,
/// with `default_voxel_size` where the file states none. `with_labels`: also an HDF5 file's /labels. Warnings are appended. Throws InvalidInput naming the file.
ScalarVolume read_volume_any(const std::filesystem::path& path, const std::string& dataset,
                             const std::array<double, 3>& default_voxel_size, bool with_labels,
                             std::vector<std::string>& warnings, Progress& progress, bool voxel_size_given = false);

}  // namespace um
