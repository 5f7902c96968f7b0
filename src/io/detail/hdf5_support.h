#pragma once
// Internal to um_io (.cpp files only; it brings the HDF5 C API in): silencing HDF5's own error
// printing, turning its error stack into a sentence, and closing handles on every path.
#include <hdf5.h>

#include <string>

namespace um::detail {

/// Silences HDF5's automatic error printing for the lifetime of the object.
class Hdf5Quiet {
 public:
  Hdf5Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Hdf5Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Hdf5Quiet(const Hdf5Quiet&) = delete;
  Hdf5Quiet& operator=(const Hdf5Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

inline herr_t hdf5_error_walk(unsigned n, const H5E_error2_t* err, void* data) {
  auto* s = static_cast<std::string*>(data);
  if (n == 0 && err && err->desc) *s = err->desc;
  return 0;
}

/// " (HDF5's innermost error message)" or "", and clears the error stack.
inline std::string hdf5_last_error() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, hdf5_error_walk, &s);
  H5Eclear2(H5E_DEFAULT);
  return s.empty() ? std::string() : " (" + s + ")";
}

/// An HDF5 identifier closed with H5Idec_ref when it goes out of scope (any kind of object).
class Hdf5Handle {
 public:
  Hdf5Handle() = default;
  explicit Hdf5Handle(hid_t id) : id_(id) {}
  ~Hdf5Handle() { reset(); }
  Hdf5Handle(Hdf5Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Hdf5Handle& operator=(Hdf5Handle&& o) noexcept {
    if (this != &o) { reset(); id_ = o.id_; o.id_ = -1; }
    return *this;
  }
  Hdf5Handle(const Hdf5Handle&) = delete;
  Hdf5Handle& operator=(const Hdf5Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0) H5Idec_ref(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
};

}  // namespace um::detail
