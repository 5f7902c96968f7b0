#include "io/volume_io.h"

#include <algorithm>
#include <cctype>
#include <array>
#include <cstring>
#include <optional>
#include <system_error>
#include <vector>

#include "core/errors.h"
#include "io/detail/hdf5_support.h"
#include "io/readers.h"

namespace um {
namespace {

namespace fs = std::filesystem;
using detail::Hdf5Handle;
using detail::hdf5_last_error;
using detail::read_string_attribute;
using detail::write_string_attribute;

constexpr const char* kFormat = "ultramesh-volume";
constexpr int kVersion = 1;

// --- writing

void check(herr_t status, const std::string& file, const std::string& what) {
  if (status < 0) throw IoError(file + ": cannot write " + what + hdf5_last_error());
}

void write_doubles_attribute(hid_t obj, const char* name, const std::array<double, 3>& v, const std::string& file) {
  const hsize_t n = 3;
  Hdf5Handle space(H5Screate_simple(1, &n, nullptr));
  Hdf5Handle attr(H5Acreate2(obj, name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid()) throw IoError(file + ": cannot write attribute " + name + hdf5_last_error());
  check(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, v.data()), file, std::string("attribute ") + name);
}

void write_int_attribute(hid_t obj, const char* name, int v, const std::string& file) {
  Hdf5Handle space(H5Screate(H5S_SCALAR));
  Hdf5Handle attr(H5Acreate2(obj, name, H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid()) throw IoError(file + ": cannot write attribute " + name + hdf5_last_error());
  check(H5Awrite(attr.get(), H5T_NATIVE_INT, &v), file, std::string("attribute ") + name);
}

Hdf5Handle create_dataset(hid_t file_id, const char* name, hid_t file_type, const ScalarVolume& v,
                          const VolumeWriteOptions& o, const std::string& file) {
  const hsize_t dims[3] = {static_cast<hsize_t>(v.dims[2]), static_cast<hsize_t>(v.dims[1]),
                           static_cast<hsize_t>(v.dims[0])};
  const int c = std::max(1, o.chunk);
  const hsize_t chunk[3] = {std::min<hsize_t>(dims[0], c), std::min<hsize_t>(dims[1], c),
                            std::min<hsize_t>(dims[2], c)};
  Hdf5Handle space(H5Screate_simple(3, dims, nullptr));
  Hdf5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl.get(), 3, chunk);
  if (o.compression > 0) {
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), static_cast<unsigned>(std::min(9, o.compression)));
  }
  Hdf5Handle d(H5Dcreate2(file_id, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
  if (!d.valid()) throw IoError(file + ": cannot create dataset " + name + hdf5_last_error());
  return d;
}

// --- reading

std::optional<std::array<double, 3>> read_doubles_attribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return std::nullopt;
  Hdf5Handle attr(H5Aopen(obj, name, H5P_DEFAULT));
  Hdf5Handle space(H5Aget_space(attr.get()));
  if (H5Sget_simple_extent_npoints(space.get()) != 3) return std::nullopt;
  std::array<double, 3> v{};
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, v.data()) < 0) return std::nullopt;
  return v;
}

struct DatasetSearch {
  std::string found;
  std::vector<std::string> seen;
};

herr_t find_3d_numeric(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto* st = static_cast<DatasetSearch*>(data);
  if (info->type != H5L_TYPE_HARD || std::strcmp(name, "labels") == 0) return 0;
  Hdf5Handle obj(H5Oopen(group, name, H5P_DEFAULT));
  if (!obj.valid() || H5Iget_type(obj.get()) != H5I_DATASET) return 0;
  Hdf5Handle type(H5Dget_type(obj.get())), space(H5Dget_space(obj.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  const bool numeric = cls == H5T_INTEGER || cls == H5T_FLOAT;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[8] = {0};
  int big = 0;
  if (rank >= 3 && rank <= 8 && H5Sget_simple_extent_dims(space.get(), dims, nullptr) == rank)
    for (int a = 0; a < rank; ++a) big += dims[a] > 1;
  if (numeric && (rank == 3 || big == 3)) {
    st->found = std::string("/") + name;
    return 1;
  }
  if (st->seen.size() < 8)
    st->seen.push_back(std::string("/") + name + (numeric ? "" : " (not numeric)") +
                       (rank == 3 || big == 3 ? "" : " (rank " + std::to_string(rank) + ")"));
  return 0;
}

/// The shape of a dataset: its dimensions and which three are the volume's z, y, x (the others
/// are 1, like ilastik's channel axis).
struct DatasetShape {
  int rank = 0;
  hsize_t dims[8] = {0};
  int axis[3] = {0, 1, 2};  ///< the file axes of z, y, x
  hsize_t n(int i) const { return dims[axis[i]]; }
};

/// Reads the dataset slab by slab of chunks along z into `out` (converted to `mem_type`).
template <class T>
void read_slabs(hid_t dset, hid_t mem_type, const DatasetShape& shape, std::vector<T>& out, const std::string& file,
                const std::string& name, Progress& progress, double stage_start, double stage_share) {
  hsize_t slab = 16;
  Hdf5Handle dcpl(H5Dget_create_plist(dset));
  if (dcpl.valid() && H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
    hsize_t cd[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    if (H5Pget_chunk(dcpl.get(), shape.rank, cd) == shape.rank) slab = std::max<hsize_t>(1, cd[shape.axis[0]]);
  }
  H5Eclear2(H5E_DEFAULT);
  Hdf5Handle fspace(H5Dget_space(dset));
  const hsize_t nz = shape.n(0);
  const std::size_t plane = static_cast<std::size_t>(shape.n(1)) * shape.n(2);
  for (hsize_t z0 = 0; z0 < nz; z0 += slab) {
    progress.throw_if_cancelled();
    const hsize_t h = std::min(slab, nz - z0);
    hsize_t start[8] = {0}, count[8];
    for (int a = 0; a < shape.rank; ++a) count[a] = 1;
    start[shape.axis[0]] = z0;
    count[shape.axis[0]] = h;
    count[shape.axis[1]] = shape.n(1);
    count[shape.axis[2]] = shape.n(2);
    H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hsize_t mcount[3] = {h, shape.n(1), shape.n(2)};
    Hdf5Handle mspace(H5Screate_simple(3, mcount, nullptr));
    if (H5Dread(dset, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, out.data() + z0 * plane) < 0)
      throw InvalidInput(file, 0, "cannot read sections " + std::to_string(z0) + "-" + std::to_string(z0 + h - 1) +
                                      " of dataset " + name + hdf5_last_error(),
                         "the file may be truncated or use a filter this HDF5 library lacks");
    progress.advance(stage_start + stage_share * static_cast<double>(z0 + h) / static_cast<double>(nz));
  }
}

/// The shape of `dset`, or an InvalidInput saying why it is not a volume.
DatasetShape volume_shape(hid_t dset, const std::string& file, const std::string& name) {
  DatasetShape sh;
  Hdf5Handle space(H5Dget_space(dset));
  sh.rank = H5Sget_simple_extent_ndims(space.get());
  if (sh.rank < 1 || sh.rank > 8 || H5Sget_simple_extent_dims(space.get(), sh.dims, nullptr) != sh.rank)
    throw InvalidInput(file, 0, "dataset '" + name + "' has an unusable shape", "a volume is a (z, y, x) dataset");
  std::vector<int> big;
  for (int a = 0; a < sh.rank; ++a)
    if (sh.dims[a] > 1) big.push_back(a);
  // Singleton axes are dropped; a 3-D dataset keeps its axes even when some have size 1.
  if (sh.rank == 3) big = {0, 1, 2};
  if (big.size() != 3) {
    std::string shape;
    for (int a = 0; a < sh.rank; ++a) shape += (a ? " x " : "") + std::to_string(sh.dims[a]);
    throw InvalidInput(file, 0, "dataset '" + name + "' (" + shape + ") is not a 3-D volume",
                       "a volume has three axes of more than one sample (z, y, x); others must have size 1");
  }
  for (int i = 0; i < 3; ++i) sh.axis[i] = big[static_cast<std::size_t>(i)];
  return sh;
}

}  // namespace

void write_volume_hdf5(const ScalarVolume& v, const fs::path& path, const VolumeWriteOptions& options) {
  const std::string file = path.string();
  if (v.dims[0] < 1 || v.dims[1] < 1 || v.dims[2] < 1 || v.values.size() != v.num_samples())
    throw InvalidInput(file, 0, "the volume's sizes and its values disagree");
  if (!v.labels.empty() && v.labels.size() != v.num_samples())
    throw InvalidInput(file, 0, "the volume's labels and its values disagree");
  detail::Hdf5Quiet quiet;
  // Written next to the target and renamed, so a failed or cancelled run leaves no half file.
  const fs::path tmp = path.string() + ".part";
  {
    Hdf5Handle f(H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    if (!f.valid()) throw IoError(file + ": cannot create the file" + hdf5_last_error());
    write_string_attribute(f.get(), "format", kFormat, file);
    write_int_attribute(f.get(), "version", kVersion, file);
    write_string_attribute(f.get(), "field", v.field, file);
    write_string_attribute(f.get(), "units", v.units, file);
    write_doubles_attribute(f.get(), "origin", {v.origin.x, v.origin.y, v.origin.z}, file);
    write_doubles_attribute(f.get(), "spacing", {v.spacing.x, v.spacing.y, v.spacing.z}, file);
    write_string_attribute(f.get(), "source", v.source, file);
    write_string_attribute(f.get(), "command", v.command, file);
    const std::string field = v.field.empty() ? "values" : v.field;
    {
      Hdf5Handle d = create_dataset(f.get(), field.c_str(), H5T_IEEE_F32LE, v, options, file);
      check(H5Dwrite(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.values.data()), file,
            "dataset " + field);
      if (v.units == "microns" || v.units == "um" || v.units == "µm")
        write_doubles_attribute(d.get(), "element_size_um", {v.spacing.z, v.spacing.y, v.spacing.x}, file);
    }
    if (!v.labels.empty()) {
      Hdf5Handle d = create_dataset(f.get(), "labels", H5T_STD_I32LE, v, options, file);
      check(H5Dwrite(d.get(), H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.labels.data()), file,
            "dataset labels");
      Hdf5Handle type(H5Tcopy(H5T_C_S1));
      H5Tset_size(type.get(), H5T_VARIABLE);
      H5Tset_cset(type.get(), H5T_CSET_UTF8);
      const hsize_t n = v.label_names.size();
      Hdf5Handle space(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL));
      Hdf5Handle attr(H5Acreate2(d.get(), "names", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
      std::vector<const char*> names;
      for (const auto& s : v.label_names) names.push_back(s.c_str());
      if (!attr.valid() || (n && H5Awrite(attr.get(), type.get(), names.data()) < 0))
        throw IoError(file + ": cannot write the label names" + hdf5_last_error());
    }
    if (H5Fflush(f.get(), H5F_SCOPE_GLOBAL) < 0) throw IoError(file + ": cannot write the file" + hdf5_last_error());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(file + ": cannot write the file (" + ec.message() + ")");
  }
}

ScalarVolume read_volume_hdf5(const fs::path& path, const VolumeReadOptions& options, Progress& progress) {
  const std::string file = path.string();
  detail::Hdf5Quiet quiet;
  if (!fs::exists(path)) throw InvalidInput(file, 0, "no such file", "check the path");
  if (H5Fis_hdf5(file.c_str()) <= 0)
    throw InvalidInput(file, 0, "not an HDF5 file" + hdf5_last_error(), "give a volume written by `ultramesh-cli sdf` "
                                                                        "or another HDF5 file with a 3-D dataset");
  Hdf5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw InvalidInput(file, 0, "cannot open the HDF5 file" + hdf5_last_error());

  ScalarVolume v;
  const bool ours = read_string_attribute(f.get(), "format").value_or("") == kFormat;
  std::string name = options.dataset;
  if (name.empty() && ours) {
    const std::string field = read_string_attribute(f.get(), "field").value_or("");
    if (!field.empty() && H5Lexists(f.get(), field.c_str(), H5P_DEFAULT) > 0) name = "/" + field;
  }
  if (name.empty()) {
    DatasetSearch st;
    H5Lvisit(f.get(), H5_INDEX_NAME, H5_ITER_INC, find_3d_numeric, &st);
    H5Eclear2(H5E_DEFAULT);
    if (st.found.empty()) {
      std::string seen;
      for (const auto& s : st.seen) seen += (seen.empty() ? "" : ", ") + s;
      throw InvalidInput(file, 0, "no 3-D numeric dataset in the file" + (seen.empty() ? "" : "; it has " + seen),
                         "name the dataset to read");
    }
    name = st.found;
  }
  Hdf5Handle d(H5Dopen2(f.get(), name.c_str(), H5P_DEFAULT));
  if (!d.valid())
    throw InvalidInput(file, 0, "no dataset '" + name + "' in the file" + hdf5_last_error(),
                       "list the datasets with h5ls and name one");
  Hdf5Handle type(H5Dget_type(d.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT)
    throw InvalidInput(file, 0, "dataset '" + name + "' is not numeric", "name a dataset of numbers");
  const DatasetShape shape = volume_shape(d.get(), file, name);
  const hsize_t dims[3] = {shape.n(0), shape.n(1), shape.n(2)};
  const double samples = static_cast<double>(dims[0]) * dims[1] * dims[2];
  if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0 || samples > static_cast<double>(options.max_samples))
    throw InvalidInput(file, 0,
                       "dataset '" + name + "' of " + std::to_string(dims[2]) + " x " + std::to_string(dims[1]) + " x " +
                           std::to_string(dims[0]) + " samples is empty or larger than the limit of " +
                           std::to_string(options.max_samples),
                       "crop the volume, or raise the limit");
  v.dims = {static_cast<int>(dims[2]), static_cast<int>(dims[1]), static_cast<int>(dims[0])};
  v.source = file;
  v.field = name.substr(name.find_last_of('/') + 1);
  if (ours) {
    v.field = read_string_attribute(f.get(), "field").value_or(v.field);
    v.units = read_string_attribute(f.get(), "units").value_or("microns");
    v.command = read_string_attribute(f.get(), "command").value_or("");
    v.source = read_string_attribute(f.get(), "source").value_or(file);
    if (const auto o = read_doubles_attribute(f.get(), "origin")) v.origin = {(*o)[0], (*o)[1], (*o)[2]};
    if (const auto s = read_doubles_attribute(f.get(), "spacing")) v.spacing = {(*s)[0], (*s)[1], (*s)[2]};
  } else if (const auto e = read_doubles_attribute(d.get(), "element_size_um")) {
    v.units = "microns";
    v.spacing = {(*e)[2], (*e)[1], (*e)[0]};
  } else {
    v.units = "voxels";
  }
  if (!(v.spacing.x > 0 && v.spacing.y > 0 && v.spacing.z > 0))
    throw InvalidInput(file, 0, "the volume's spacing is not positive", "fix the spacing attribute");
  H5Eclear2(H5E_DEFAULT);

  const bool labels = options.labels && ours && H5Lexists(f.get(), "labels", H5P_DEFAULT) > 0;
  progress.begin_stage("reading " + path.filename().string(), 1.0);
  v.values.resize(v.num_samples());
  read_slabs(d.get(), H5T_NATIVE_FLOAT, shape, v.values, file, name, progress, 0.0, labels ? 0.7 : 1.0);
  if (labels) {
    Hdf5Handle ld(H5Dopen2(f.get(), "labels", H5P_DEFAULT));
    const DatasetShape lshape = volume_shape(ld.get(), file, "/labels");
    if (lshape.n(0) != dims[0] || lshape.n(1) != dims[1] || lshape.n(2) != dims[2])
      throw InvalidInput(file, 0, "dataset /labels does not have the shape of " + name, "rewrite the volume");
    v.labels.resize(v.num_samples());
    read_slabs(ld.get(), H5T_NATIVE_INT32, lshape, v.labels, file, "/labels", progress, 0.7, 0.3);
    if (H5Aexists(ld.get(), "names") > 0) {
      Hdf5Handle attr(H5Aopen(ld.get(), "names", H5P_DEFAULT));
      Hdf5Handle as(H5Aget_space(attr.get()));
      const hssize_t n = H5Sget_simple_extent_npoints(as.get());
      if (n > 0) {
        Hdf5Handle ftype(H5Aget_type(attr.get()));
        Hdf5Handle mem(H5Tcopy(H5T_C_S1));
        H5Tset_size(mem.get(), H5T_VARIABLE);
        H5Tset_cset(mem.get(), H5Tget_cset(ftype.get()));
        std::vector<char*> names(static_cast<std::size_t>(n), nullptr);
        if (H5Aread(attr.get(), mem.get(), names.data()) >= 0) {
          for (char* s : names) v.label_names.emplace_back(s ? s : "");
          H5Dvlen_reclaim(mem.get(), as.get(), H5P_DEFAULT, names.data());
        }
      }
    }
  }
  H5Eclear2(H5E_DEFAULT);
  return v;
}

ScalarVolume read_volume_any(const fs::path& path, const std::string& dataset,
                             const std::array<double, 3>& default_voxel_size, bool with_labels,
                             std::vector<std::string>& warnings, Progress& progress, bool voxel_size_given) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return read_image_stack(path, default_voxel_size, voxel_size_given, warnings, progress);
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".h5" || ext == ".hdf5" || ext == ".hdf") {
    VolumeReadOptions o;
    o.dataset = dataset;
    o.labels = with_labels;
    return read_volume_hdf5(path, o, progress);
  }
  if (ext == ".nrrd" || ext == ".nhdr" || ext == ".tif" || ext == ".tiff") {
    LabelVolumeOptions o;
    o.default_voxel_size = default_voxel_size;
    return read_sample_volume(path, o, warnings, progress);
  }
  if (ext == ".png")
    throw InvalidInput(path.string(), 0, "is one image, not a volume", "give the folder that holds the stack's images");
  throw InvalidInput(path.string(), 0, "not a volume this program reads",
                     "give an HDF5 (.h5), NRRD (.nrrd/.nhdr) or multi-page TIFF (.tif) volume, or a folder of images");
}

}  // namespace um
