// Label volumes (NRRD raw/gzip attached or detached, HDF5, multi-page TIFF) read slice by slice
// into exact pixel-boundary contours; see readers.h for the contract.
//
// Each format is a SliceSource that hands out one z slice at a time as uint64 labels; the
// driver reads a small batch of slices sequentially (compressed streams must be read in order),
// traces them on up to two threads into their own Section, and drops the pixels. The output
// does not depend on the number of threads.
#include <mutex>
#include <hdf5.h>
#include <tiffio.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "core/errors.h"
#include "io/detail/hdf5_support.h"
#include "io/label_polygons.h"
#include "io/readers.h"
#include "io/detail/streams.h"
#include "io/text_scan.h"

namespace um {
namespace {

// One slice is held as 64-bit labels while it is traced; refuse slices that cannot fit before
// any buffer is allocated (a corrupt header often states absurd sizes).
constexpr std::size_t kMaxSlicePixels = std::size_t{1} << 28;  // 16384 x 16384, 2 GiB as uint64
void check_slice_size(long long nx, long long ny, const std::string& file, int line) {
  if (static_cast<unsigned long long>(nx) * static_cast<unsigned long long>(ny) > kMaxSlicePixels)
    throw InvalidInput(file, line,
                       "a z slice of " + std::to_string(nx) + " x " + std::to_string(ny) +
                           " pixels is larger than the reader handles (" +
                           std::to_string(kMaxSlicePixels) + " pixels)",
                       "check the sizes in the header, or crop the volume into tiles");
}

namespace fs = std::filesystem;

// ------------------------------------------------------------------------------------------
// Common pieces

struct VolumeInfo {
  int nx = 0, ny = 0, nz = 0;
  double sx = 1, sy = 1, sz = 1;  ///< in `units`
  std::string units = "microns";
  std::vector<std::string> warnings;
  std::string spacing_source;     ///< for the z rule sentence
};

class SliceSource {
 public:
  virtual ~SliceSource() = default;
  /// Reads slice k into out[nx * ny]; called with k = 0, 1, 2, ... in order.
  virtual void read_slice(int k, std::uint64_t* out) = 0;
  VolumeInfo info;
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

/// Factor from a length unit to microns; false when the unit is unknown.
bool unit_to_microns(const std::string& unit, double& factor) {
  std::string u = lower(trim(unit));
  if (u == "nm" || u == "nanometer" || u == "nanometers" || u == "nanometre" || u == "nanometres") {
    factor = 1e-3;
  } else if (u == "um" || u == "micron" || u == "microns" || u == "micrometer" ||
             u == "micrometers" || u == "micrometre" || u == "micrometres" || u == "\xc2\xb5m" ||
             u == "\xce\xbcm" || u == "\\u00b5m" || u == "µm") {
    factor = 1.0;
  } else if (u == "mm" || u == "millimeter" || u == "millimeters" || u == "millimetre" ||
             u == "millimetres") {
    factor = 1e3;
  } else if (u == "m" || u == "meter" || u == "meters" || u == "metre" || u == "metres") {
    factor = 1e6;
  } else {
    return false;
  }
  return true;
}

/// Converts info's spacing to microns when `unit` is known; keeps it with a warning otherwise.
/// An empty unit means the file stated none (spacing taken as microns).
void apply_unit(VolumeInfo& info, const std::string& unit, const std::string& file) {
  if (unit.empty()) {
    info.units = "microns";
    return;
  }
  double f = 1.0;
  if (unit_to_microns(unit, f)) {
    info.sx *= f;
    info.sy *= f;
    info.sz *= f;
    info.units = "microns";
  } else {
    info.units = unit;
    info.warnings.push_back(file + ": unknown length unit '" + unit +
                            "'; kept as the series unit without conversion");
  }
}

/// Deterministic distinct colour of a label: golden-ratio hue, fixed saturation and value.
Color label_color(std::uint64_t id) {
  double h = std::fmod(static_cast<double>(id % 1000003u) * 0.6180339887498949 + 0.13, 1.0);
  const double s = 0.65, v = 0.95;
  return Color::from_hsv(h, s, v);
}

// Integer sample types of the NRRD and TIFF readers.
struct SampleType {
  int bytes = 0;
  bool is_signed = false;
};

/// Converts `n` samples of `t` at `src` (endianness `big`) to uint64 labels. Signed values
/// are sign-extended and reinterpreted (negative labels are unusual; they stay distinct).
void convert_samples(const unsigned char* src, std::size_t n, SampleType t, bool big,
                     std::uint64_t* out) {
  const int nb = t.bytes;
  for (std::size_t i = 0; i < n; ++i, src += nb) {
    std::uint64_t v = 0;
    if (big) {
      for (int b = 0; b < nb; ++b) v = (v << 8) | src[b];
    } else {
      for (int b = nb - 1; b >= 0; --b) v = (v << 8) | src[b];
    }
    if (t.is_signed && nb < 8 && (v >> (nb * 8 - 1)) & 1u) v |= ~std::uint64_t{0} << (nb * 8);
    out[i] = v;
  }
}

// Fast paths for the common little-endian unsigned cases.
void convert_fast(const unsigned char* src, std::size_t n, SampleType t, bool big,
                  std::uint64_t* out) {
  if (!t.is_signed && !big && t.bytes == 1) {
    for (std::size_t i = 0; i < n; ++i) out[i] = src[i];
  } else if (!t.is_signed && !big && t.bytes == 2) {
    for (std::size_t i = 0; i < n; ++i)
      out[i] = static_cast<std::uint64_t>(src[2 * i]) | (static_cast<std::uint64_t>(src[2 * i + 1]) << 8);
  } else {
    convert_samples(src, n, t, big, out);
  }
}

// ------------------------------------------------------------------------------------------
// NRRD

/// Streaming gzip/zlib decoder over an open file (concatenated members allowed).
class Inflater {
 public:
  Inflater(std::ifstream& in, std::string file) : in_(in), file_(std::move(file)), buf_(1 << 18) {
    std::memset(&zs_, 0, sizeof zs_);
    if (inflateInit2(&zs_, 15 + 32) != Z_OK) throw Error(file_ + ": cannot initialise zlib");
  }
  ~Inflater() { inflateEnd(&zs_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;

  /// Decodes up to n bytes into dst; returns how many were produced (less at end of data).
  std::size_t read(unsigned char* dst, std::size_t n) {
    std::size_t produced = 0;
    while (produced < n && !ended_) {
      if (zs_.avail_in == 0) {
        if (!in_.eof()) {
          in_.read(reinterpret_cast<char*>(buf_.data()), static_cast<std::streamsize>(buf_.size()));
          zs_.next_in = buf_.data();
          zs_.avail_in = static_cast<uInt>(in_.gcount());
        }
        if (zs_.avail_in == 0) break;  // no more input
      }
      zs_.next_out = dst + produced;
      const std::size_t want = std::min<std::size_t>(n - produced, 1u << 30);
      zs_.avail_out = static_cast<uInt>(want);
      const int ret = inflate(&zs_, Z_NO_FLUSH);
      produced += want - zs_.avail_out;
      if (ret == Z_STREAM_END) {
        // Another gzip member may follow.
        if (zs_.avail_in == 0 && !in_.eof()) {
          in_.read(reinterpret_cast<char*>(buf_.data()), static_cast<std::streamsize>(buf_.size()));
          zs_.next_in = buf_.data();
          zs_.avail_in = static_cast<uInt>(in_.gcount());
        }
        if (zs_.avail_in >= 2 && zs_.next_in[0] == 0x1f && zs_.next_in[1] == 0x8b) {
          inflateReset(&zs_);
        } else {
          ended_ = true;
        }
      } else if (ret == Z_BUF_ERROR) {
        if (zs_.avail_in == 0 && in_.eof()) break;
      } else if (ret != Z_OK) {
        throw InvalidInput(file_, 0,
                           std::string("corrupt gzip data: ") + (zs_.msg ? zs_.msg : "inflate failed"),
                           "check that the file was copied completely");
      }
    }
    return produced;
  }

 private:
  std::ifstream& in_;
  std::string file_;
  std::vector<unsigned char> buf_;
  z_stream zs_;
  bool ended_ = false;
};

bool nrrd_type(const std::string& raw, SampleType& t) {
  const std::string s = lower(raw);
  // collapse blanks
  std::string n;
  for (const std::string& w : split_ws(s)) n += (n.empty() ? "" : " ") + w;
  struct Alias { const char* name; int bytes; bool sign; };
  static const Alias aliases[] = {
      {"signed char", 1, true}, {"int8", 1, true}, {"int8_t", 1, true},
      {"uchar", 1, false}, {"unsigned char", 1, false}, {"uint8", 1, false}, {"uint8_t", 1, false},
      {"short", 2, true}, {"short int", 2, true}, {"signed short", 2, true},
      {"signed short int", 2, true}, {"int16", 2, true}, {"int16_t", 2, true},
      {"ushort", 2, false}, {"unsigned short", 2, false}, {"unsigned short int", 2, false},
      {"uint16", 2, false}, {"uint16_t", 2, false},
      {"int", 4, true}, {"signed int", 4, true}, {"int32", 4, true}, {"int32_t", 4, true},
      {"uint", 4, false}, {"unsigned int", 4, false}, {"uint32", 4, false}, {"uint32_t", 4, false},
      {"longlong", 8, true}, {"long long", 8, true}, {"long long int", 8, true},
      {"signed long long", 8, true}, {"signed long long int", 8, true}, {"int64", 8, true},
      {"int64_t", 8, true},
      {"ulonglong", 8, false}, {"unsigned long long", 8, false},
      {"unsigned long long int", 8, false}, {"uint64", 8, false}, {"uint64_t", 8, false},
  };
  for (const Alias& a : aliases) {
    if (n == a.name) {
      t.bytes = a.bytes;
      t.is_signed = a.sign;
      return true;
    }
  }
  return false;
}

/// Numbers of a NRRD vector list "(a,b,c) (d,e,f) ..."; "none" gives an empty vector.
bool nrrd_vectors(const std::string& s, std::vector<std::vector<double>>& out) {
  std::size_t i = 0;
  while (i < s.size()) {
    if (std::isspace(static_cast<unsigned char>(s[i]))) { ++i; continue; }
    if (s[i] == '(') {
      const std::size_t e = s.find(')', i);
      if (e == std::string::npos) return false;
      std::vector<double> v;
      std::string inner = s.substr(i + 1, e - i - 1);
      std::stringstream ss(inner);
      std::string tok;
      while (std::getline(ss, tok, ',')) {
        double d = 0;
        if (!io::parse_double(tok, d)) return false;
        v.push_back(d);
      }
      out.push_back(v);
      i = e + 1;
    } else if (lower(s.substr(i, 4)) == "none") {
      out.emplace_back();
      i += 4;
    } else {
      return false;
    }
  }
  return true;
}

/// The quoted strings of a NRRD "space units" / "units" field.
std::vector<std::string> nrrd_quoted(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while ((i = s.find('"', i)) != std::string::npos) {
    const std::size_t e = s.find('"', i + 1);
    if (e == std::string::npos) break;
    out.push_back(s.substr(i + 1, e - i - 1));
    i = e + 1;
  }
  if (out.empty()) out = split_ws(s);
  return out;
}

class NrrdSource : public SliceSource {
 public:
  NrrdSource(const fs::path& path, const LabelVolumeOptions& options) : header_(path.string()) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(header_ + ": cannot open file");
    std::string line;
    int lineno = 0;
    bool blank_seen = false;
    std::uint64_t data_offset = 0;
    int type_line = 0, sizes_line = 0, encoding_line = 0, data_line = 0;
    std::string type_s, sizes_s, spacings_s, directions_s, units_s, endian_s, encoding_s = "raw",
                data_file_s;
    long long line_skip = 0, byte_skip = 0;
    int dimension = -1, dimension_line = 0, spacing_line = 0, byte_skip_line = 0;
    bool have_endian = false;
    while (std::getline(in, line)) {
      ++lineno;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (lineno == 1) {
        if (line.compare(0, 4, "NRRD") != 0)
          throw InvalidInput(header_, 1, "not a NRRD file (the first line must start with 'NRRD')",
                             "open a .nrrd or .nhdr file");
        continue;
      }
      if (trim(line).empty()) {
        blank_seen = true;
        break;
      }
      if (line[0] == '#') continue;
      if (line.find(":=") != std::string::npos) continue;  // key/value pair: not needed
      const std::size_t colon = line.find(": ");
      if (colon == std::string::npos)
        throw InvalidInput(header_, lineno, "malformed NRRD header line '" + line + "'",
                           "header lines are 'field: value'");
      const std::string key = lower(trim(line.substr(0, colon)));
      const std::string value = trim(line.substr(colon + 2));
      if (key == "type") { type_s = value; type_line = lineno; }
      else if (key == "dimension") {
        long long d = 0;
        if (!io::parse_int(value, d))
          throw InvalidInput(header_, lineno, "bad dimension '" + value + "'");
        dimension = static_cast<int>(d);
        dimension_line = lineno;
      } else if (key == "sizes") { sizes_s = value; sizes_line = lineno; }
      else if (key == "spacings") { spacings_s = value; spacing_line = lineno; }
      else if (key == "space directions") { directions_s = value; spacing_line = lineno; }
      else if (key == "space units" || key == "units") { if (units_s.empty() || key == "space units") units_s = value; }
      else if (key == "endian") { endian_s = lower(value); have_endian = true;
        if (endian_s != "little" && endian_s != "big")
          throw InvalidInput(header_, lineno, "unknown endian '" + value + "'", "use little or big");
      } else if (key == "encoding") { encoding_s = lower(value); encoding_line = lineno; }
      else if (key == "data file" || key == "datafile") {
        data_file_s = value;
        data_line = lineno;
        if (lower(value.substr(0, 4)) == "list")  // the file names follow: stop here
          throw InvalidInput(header_, lineno, "multi-file NRRD data ('data file: LIST') is not supported",
                             "join the slices into one data file");
      }
      else if (key == "line skip" || key == "lineskip") {
        if (!io::parse_int(value, line_skip) || line_skip < 0)
          throw InvalidInput(header_, lineno, "bad line skip '" + value + "'");
      } else if (key == "byte skip" || key == "byteskip") {
        if (!io::parse_int(value, byte_skip) || byte_skip < -1)
          throw InvalidInput(header_, lineno, "bad byte skip '" + value + "'");
        byte_skip_line = lineno;
      }
      // other fields (space, space origin, kinds, centers, ...) do not matter here
    }
    const int last_line = lineno;
    if (blank_seen) data_offset = static_cast<std::uint64_t>(in.tellg());

    // type
    if (type_s.empty()) throw InvalidInput(header_, last_line, "NRRD header has no 'type' field");
    if (!nrrd_type(type_s, type_)) {
      const std::string t = lower(type_s);
      if (t == "float" || t == "double" || t == "block")
        throw InvalidInput(header_, type_line, "type '" + type_s + "' is not an integer label type",
                           "a label volume needs integer labels (uint8 ... uint64)");
      throw InvalidInput(header_, type_line, "unknown NRRD type '" + type_s + "'",
                         "use an integer type such as uint16 or uint32");
    }
    if (dimension != -1 && dimension != 3)
      throw InvalidInput(header_, dimension_line,
                         "dimension " + std::to_string(dimension) + " is not supported",
                         "a label volume must have dimension 3 (x y z)");
    // sizes
    if (sizes_s.empty())
      throw InvalidInput(header_, last_line, "NRRD header has no 'sizes' field",
                         "add 'sizes: nx ny nz'");
    {
      const auto tok = split_ws(sizes_s);
      long long v[3] = {0, 0, 0};
      if (tok.size() != 3 || !io::parse_int(tok[0], v[0]) || !io::parse_int(tok[1], v[1]) ||
          !io::parse_int(tok[2], v[2]) || v[0] <= 0 || v[1] <= 0 || v[2] <= 0 ||
          v[0] > (1 << 30) || v[1] > (1 << 30) || v[2] > (1 << 30))
        throw InvalidInput(header_, sizes_line, "bad sizes '" + sizes_s + "'",
                           "expected three positive integers 'nx ny nz'");
      check_slice_size(v[0], v[1], header_, sizes_line);
      info.nx = static_cast<int>(v[0]);
      info.ny = static_cast<int>(v[1]);
      info.nz = static_cast<int>(v[2]);
    }
    // spacing
    std::array<double, 3> sp = options.default_voxel_size;
    bool have_spacing = false;
    if (!spacings_s.empty()) {
      const auto tok = split_ws(spacings_s);
      if (tok.size() != 3)
        throw InvalidInput(header_, spacing_line, "bad spacings '" + spacings_s + "'",
                           "expected three numbers");
      for (int a = 0; a < 3; ++a) {
        double d = 0;
        if (lower(tok[a]) == "nan") continue;
        if (!io::parse_double(tok[a], d) || !(d > 0))
          throw InvalidInput(header_, spacing_line, "bad spacing '" + tok[a] + "'",
                             "spacings must be positive numbers");
        sp[a] = d;
        have_spacing = true;
      }
    } else if (!directions_s.empty()) {
      std::vector<std::vector<double>> vecs;
      if (!nrrd_vectors(directions_s, vecs) || vecs.size() != 3)
        throw InvalidInput(header_, spacing_line, "bad space directions '" + directions_s + "'",
                           "expected three vectors like (sx,0,0) (0,sy,0) (0,0,sz)");
      bool off_diagonal = false;
      for (int a = 0; a < 3; ++a) {
        if (vecs[a].empty()) continue;
        double n2 = 0;
        for (std::size_t c = 0; c < vecs[a].size(); ++c) {
          n2 += vecs[a][c] * vecs[a][c];
          if (static_cast<int>(c) != a && vecs[a][c] != 0) off_diagonal = true;
        }
        if (n2 > 0) { sp[a] = std::sqrt(n2); have_spacing = true; }
      }
      if (off_diagonal)
        info.warnings.push_back(header_ + ":" + std::to_string(spacing_line) +
                                ": space directions are not axis-aligned; only their lengths are used");
    }
    info.sx = sp[0]; info.sy = sp[1]; info.sz = sp[2];
    std::string unit;
    if (have_spacing) {
      const auto units = nrrd_quoted(units_s);
      if (!units.empty()) {
        unit = units[0];
        for (const auto& u : units)
          if (lower(u) != lower(unit))
            info.warnings.push_back(header_ + ": axes have different units; '" + unit + "' used");
      }
      info.spacing_source = "from the NRRD header";
      apply_unit(info, unit, header_);
      if (unit.empty())
        info.warnings.push_back(header_ + ": no space units stated; spacing taken as microns");
    } else {
      info.spacing_source = "the default voxel size (the NRRD header states none)";
    }
    big_ = have_endian && endian_s == "big";
    if (!have_endian && type_.bytes > 1)
      info.warnings.push_back(header_ + ": no endian field; little endian assumed");

    // encoding
    if (encoding_s == "gzip" || encoding_s == "gz") gzip_ = true;
    else if (encoding_s != "raw")
      throw InvalidInput(header_, encoding_line, "unsupported NRRD encoding '" + encoding_s + "'",
                         "re-save the volume with encoding raw or gzip");
    if (gzip_ && byte_skip == -1)
      throw InvalidInput(header_, byte_skip_line, "byte skip -1 is only allowed with raw encoding");

    // data location
    fs::path data_path = path;
    if (!data_file_s.empty()) {
      const auto tok = split_ws(data_file_s);
      if (lower(data_file_s.substr(0, 4)) == "list" ||
          (tok.size() > 1 && data_file_s.find('%') != std::string::npos))
        throw InvalidInput(header_, data_line, "multi-file NRRD data ('" + data_file_s + "') is not supported",
                           "join the slices into one data file");
      data_path = fs::path(data_file_s);
      if (data_path.is_relative()) data_path = path.parent_path() / data_path;
      data_offset = 0;
    } else if (!blank_seen) {
      throw InvalidInput(header_, last_line, "NRRD header has no data (no blank line and no 'data file')",
                         "a detached header (.nhdr) needs 'data file: <name>'");
    }
    data_ = data_path.string();
    in_.open(data_path, std::ios::binary);
    if (!in_)
      throw InvalidInput(header_, data_line, "cannot open the data file '" + data_ + "'",
                         "check that the data file is beside the header");
    in_.seekg(static_cast<std::streamoff>(data_offset));
    for (long long l = 0; l < line_skip; ++l) {
      std::string skipped;
      if (!std::getline(in_, skipped))
        throw InvalidInput(data_, 0, "data ends within the " + std::to_string(line_skip) +
                                      " skipped lines (header " + header_ + ")");
    }
    const std::uint64_t start = static_cast<std::uint64_t>(in_.tellg());
    slice_bytes_ = static_cast<std::uint64_t>(info.nx) * info.ny * type_.bytes;
    const std::uint64_t total = slice_bytes_ * info.nz;
    if (!gzip_) {
      in_.seekg(0, std::ios::end);
      const std::uint64_t size = static_cast<std::uint64_t>(in_.tellg());
      std::uint64_t offset = start + static_cast<std::uint64_t>(std::max(0LL, byte_skip));
      if (byte_skip == -1) offset = size >= total ? size - total : 0;
      if (size < offset || size - offset < total)
        throw InvalidInput(data_, 0,
                           "data is truncated: " + std::to_string(size > offset ? size - offset : 0) +
                               " bytes where the header " + header_ + " (sizes " + sizes_s +
                               ", type " + type_s + ") needs " + std::to_string(total),
                           "check that the file was copied completely");
      in_.seekg(static_cast<std::streamoff>(offset));
    } else {
      inflater_ = std::make_unique<Inflater>(in_, data_);
      std::vector<unsigned char> tmp(1 << 16);
      long long left = byte_skip;
      while (left > 0) {
        const std::size_t n = inflater_->read(tmp.data(), static_cast<std::size_t>(std::min<long long>(left, tmp.size())));
        if (n == 0) throw InvalidInput(data_, 0, "gzip data ends within the byte skip");
        left -= static_cast<long long>(n);
      }
    }
    buf_.resize(slice_bytes_);
  }

  void read_slice(int k, std::uint64_t* out) override {
    std::size_t got = 0;
    if (gzip_) {
      got = inflater_->read(buf_.data(), buf_.size());
    } else {
      in_.read(reinterpret_cast<char*>(buf_.data()), static_cast<std::streamsize>(buf_.size()));
      got = static_cast<std::size_t>(in_.gcount());
    }
    if (got != buf_.size())
      throw InvalidInput(data_, 0,
                         "data is truncated: slice " + std::to_string(k) + " of " +
                             std::to_string(info.nz) + " has " + std::to_string(got) + " of " +
                             std::to_string(buf_.size()) + " bytes (header " + header_ + ")",
                         "check that the file was copied completely");
    convert_fast(buf_.data(), static_cast<std::size_t>(info.nx) * info.ny, type_, big_, out);
  }

 private:
  std::string header_, data_;
  SampleType type_;
  bool big_ = false, gzip_ = false;
  std::ifstream in_;
  std::unique_ptr<Inflater> inflater_;
  std::uint64_t slice_bytes_ = 0;
  std::vector<unsigned char> buf_;
};

// ------------------------------------------------------------------------------------------
// HDF5

using detail::Hdf5Quiet;
using detail::hdf5_last_error;

struct Hdf5Search {
  std::string found;
  std::vector<std::string> seen;  // datasets that did not qualify, for the error message
};

herr_t hdf5_visit(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto* st = static_cast<Hdf5Search*>(data);
  if (info->type != H5L_TYPE_HARD) return 0;
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0) { H5Eclear2(H5E_DEFAULT); return 0; }
  int stop = 0;
  if (H5Iget_type(obj) == H5I_DATASET) {
    const hid_t type = H5Dget_type(obj);
    const hid_t space = H5Dget_space(obj);
    const bool integer = type >= 0 && H5Tget_class(type) == H5T_INTEGER;
    const int rank = space >= 0 ? H5Sget_simple_extent_ndims(space) : -1;
    if (integer && rank == 3) {
      st->found = std::string("/") + name;
      stop = 1;
    } else if (st->seen.size() < 8) {
      st->seen.push_back(std::string("/") + name + (integer ? "" : " (not integer)") +
                         (rank == 3 ? "" : " (rank " + std::to_string(rank) + ")"));
    }
    if (type >= 0) H5Tclose(type);
    if (space >= 0) H5Sclose(space);
  }
  H5Oclose(obj);
  return stop;
}

double shortest_double_of_float(float f) {
  for (int digits = 6; digits <= 9; ++digits) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(f));
    const double d = std::strtod(buf, nullptr);
    if (static_cast<float>(d) == f) return d;
  }
  return static_cast<double>(f);
}

class Hdf5Source : public SliceSource {
 public:
  Hdf5Source(const fs::path& path, const LabelVolumeOptions& options) : file_name_(path.string()) {
    const htri_t is = H5Fis_hdf5(file_name_.c_str());
    if (is <= 0)
      throw InvalidInput(file_name_, 0, "not an HDF5 file" + hdf5_last_error(),
                         "open an HDF5 (.h5) label volume");
    file_ = H5Fopen(file_name_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file_ < 0)
      throw InvalidInput(file_name_, 0, "cannot open the HDF5 file" + hdf5_last_error());
    std::string name = options.hdf5_dataset;
    if (name.empty()) {
      Hdf5Search st;
      H5Lvisit(file_, H5_INDEX_NAME, H5_ITER_INC, hdf5_visit, &st);
      H5Eclear2(H5E_DEFAULT);
      if (st.found.empty()) {
        std::string seen;
        for (const auto& s : st.seen) seen += (seen.empty() ? "" : ", ") + s;
        throw InvalidInput(file_name_, 0,
                           "no 3-D integer dataset in the HDF5 file" +
                               (seen.empty() ? std::string() : "; datasets: " + seen),
                           "name the dataset to read");
      }
      name = st.found;
    }
    dataset_name_ = name;
    dset_ = H5Dopen2(file_, name.c_str(), H5P_DEFAULT);
    if (dset_ < 0)
      throw InvalidInput(file_name_, 0, "no dataset '" + name + "' in the HDF5 file" + hdf5_last_error(),
                         "list the datasets with h5ls and name one");
    const hid_t type = H5Dget_type(dset_);
    const bool integer = type >= 0 && H5Tget_class(type) == H5T_INTEGER;
    if (type >= 0) H5Tclose(type);
    if (!integer)
      throw InvalidInput(file_name_, 0, "dataset '" + name + "' is not of an integer type",
                         "a label volume needs integer labels");
    fspace_ = H5Dget_space(dset_);
    hsize_t dims[3] = {0, 0, 0};
    if (H5Sget_simple_extent_ndims(fspace_) != 3 || H5Sget_simple_extent_dims(fspace_, dims, nullptr) != 3)
      throw InvalidInput(file_name_, 0, "dataset '" + name + "' is not 3-D",
                         "a label volume is a (z, y, x) dataset");
    if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0 || dims[0] > (1u << 30) ||
        dims[1] > (1u << 30) || dims[2] > (1u << 30))
      throw InvalidInput(file_name_, 0, "dataset '" + name + "' has an unusable shape");
    check_slice_size(static_cast<long long>(dims[2]), static_cast<long long>(dims[1]), file_name_, 0);
    info.nz = static_cast<int>(dims[0]);
    info.ny = static_cast<int>(dims[1]);
    info.nx = static_cast<int>(dims[2]);

    // A chunk cache holding one z slab of chunks, so that each chunk is decoded once.
    const hid_t dcpl = H5Dget_create_plist(dset_);
    if (dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED) {
      hsize_t cd[3] = {1, 1, 1};
      if (H5Pget_chunk(dcpl, 3, cd) == 3) {
        const hid_t t = H5Dget_type(dset_);
        const std::size_t esize = t >= 0 ? H5Tget_size(t) : 8;
        if (t >= 0) H5Tclose(t);
        const std::size_t nchunks = ((dims[1] + cd[1] - 1) / cd[1]) * ((dims[2] + cd[2] - 1) / cd[2]);
        const std::size_t bytes = nchunks * cd[0] * cd[1] * cd[2] * esize;
        if (bytes > (1u << 20) && bytes < (std::size_t{1} << 31)) {
          const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
          H5Pset_chunk_cache(dapl, nchunks * 10 + 1, bytes + bytes / 4 + (1u << 20), 1.0);
          const hid_t d2 = H5Dopen2(file_, name.c_str(), dapl);
          if (d2 >= 0) { H5Dclose(dset_); dset_ = d2; }
          H5Pclose(dapl);
        }
      }
    }
    if (dcpl >= 0) H5Pclose(dcpl);
    H5Eclear2(H5E_DEFAULT);

    // Voxel size: element_size_um (z, y, x) if present.
    std::array<double, 3> sp = options.default_voxel_size;
    info.spacing_source = "the default voxel size (no element_size_um attribute)";
    if (H5Aexists(dset_, "element_size_um") > 0) {
      const hid_t a = H5Aopen(dset_, "element_size_um", H5P_DEFAULT);
      const hid_t as = a >= 0 ? H5Aget_space(a) : -1;
      double v[3] = {0, 0, 0};
      const hid_t at = a >= 0 ? H5Aget_type(a) : -1;
      const bool single = at >= 0 && H5Tget_class(at) == H5T_FLOAT && H5Tget_size(at) == 4;
      if (at >= 0) H5Tclose(at);
      bool read_ok = false;
      if (a >= 0 && as >= 0 && H5Sget_simple_extent_npoints(as) == 3) {
        if (single) {
          // float32 (what Fiji and h5py usually write): take the shortest decimal that gives
          // the same float, so that 0.05f becomes 0.05 rather than 0.0500000007.
          float f[3] = {0, 0, 0};
          read_ok = H5Aread(a, H5T_NATIVE_FLOAT, f) >= 0;
          for (int c = 0; c < 3 && read_ok; ++c) v[c] = shortest_double_of_float(f[c]);
        } else {
          read_ok = H5Aread(a, H5T_NATIVE_DOUBLE, v) >= 0;
        }
      }
      if (read_ok && v[0] > 0 && v[1] > 0 && v[2] > 0) {
        sp = {v[2], v[1], v[0]};
        info.spacing_source = "from the element_size_um attribute";
      } else {
        info.warnings.push_back(file_name_ + ": dataset '" + name +
                                "' has an unusable element_size_um attribute; default voxel size used");
      }
      if (as >= 0) H5Sclose(as);
      if (a >= 0) H5Aclose(a);
      H5Eclear2(H5E_DEFAULT);
    }
    info.sx = sp[0]; info.sy = sp[1]; info.sz = sp[2];
    info.units = "microns";
    const hsize_t mdims[2] = {dims[1], dims[2]};
    mspace_ = H5Screate_simple(2, mdims, nullptr);
  }

  ~Hdf5Source() override {
    if (mspace_ >= 0) H5Sclose(mspace_);
    if (fspace_ >= 0) H5Sclose(fspace_);
    if (dset_ >= 0) H5Dclose(dset_);
    if (file_ >= 0) H5Fclose(file_);
  }

  void read_slice(int k, std::uint64_t* out) override {
    const hsize_t start[3] = {static_cast<hsize_t>(k), 0, 0};
    const hsize_t count[3] = {1, static_cast<hsize_t>(info.ny), static_cast<hsize_t>(info.nx)};
    if (H5Sselect_hyperslab(fspace_, H5S_SELECT_SET, start, nullptr, count, nullptr) < 0 ||
        H5Dread(dset_, H5T_NATIVE_UINT64, mspace_, fspace_, H5P_DEFAULT, out) < 0)
      throw InvalidInput(file_name_, 0,
                         "cannot read slice " + std::to_string(k) + " of dataset '" + dataset_name_ +
                             "'" + hdf5_last_error(),
                         "the file may be damaged or use an unavailable compression filter");
  }

 private:
  std::string file_name_, dataset_name_;
  hid_t file_ = -1, dset_ = -1, fspace_ = -1, mspace_ = -1;
};

// ------------------------------------------------------------------------------------------
// TIFF

thread_local std::string t_tiff_error;
thread_local std::vector<std::string>* t_tiff_warnings = nullptr;

void tiff_error_handler(const char* module, const char* fmt, va_list ap) {
  char buf[1024];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  t_tiff_error = (module ? std::string(module) + ": " : std::string()) + buf;
}

void tiff_warning_handler(const char* module, const char* fmt, va_list ap) {
  if (!t_tiff_warnings || t_tiff_warnings->size() >= 20) return;
  char buf[1024];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  t_tiff_warnings->push_back(std::string("TIFF: ") + (module ? std::string(module) + ": " : "") + buf);
}

class TiffHandlers {
 public:
  explicit TiffHandlers(std::vector<std::string>* warnings) {
    t_tiff_error.clear();
    t_tiff_warnings = warnings;
    old_error_ = TIFFSetErrorHandler(tiff_error_handler);
    old_warning_ = TIFFSetWarningHandler(tiff_warning_handler);
  }
  ~TiffHandlers() {
    TIFFSetErrorHandler(old_error_);
    TIFFSetWarningHandler(old_warning_);
    t_tiff_warnings = nullptr;
  }

 private:
  TIFFErrorHandler old_error_ = nullptr, old_warning_ = nullptr;
};

std::string tiff_error() { return t_tiff_error.empty() ? std::string() : " (" + t_tiff_error + ")"; }

class TiffSource : public SliceSource {
 public:
  TiffSource(const fs::path& path, const LabelVolumeOptions& options)
      : file_(path.string()), handlers_(&info.warnings) {
    tif_ = TIFFOpen(file_.c_str(), "r");
    if (!tif_) throw InvalidInput(file_, 0, "not a readable TIFF file" + tiff_error());
    const tdir_t n = TIFFNumberOfDirectories(tif_);
    if (n == 0) throw InvalidInput(file_, 0, "TIFF file has no images");
    uint32_t w = 0, h = 0;
    TIFFGetField(tif_, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif_, TIFFTAG_IMAGELENGTH, &h);
    if (w == 0 || h == 0 || w > (1u << 30) || h > (1u << 30))
      throw InvalidInput(file_, 0, "TIFF image has an unusable size");
    check_slice_size(w, h, file_, 0);
    info.nx = static_cast<int>(w);
    info.ny = static_cast<int>(h);
    info.nz = static_cast<int>(n);

    std::array<double, 3> sp = options.default_voxel_size;
    info.spacing_source = "the default voxel size (no ImageJ calibration in the TIFF)";
    char* desc = nullptr;
    if (TIFFGetField(tif_, TIFFTAG_IMAGEDESCRIPTION, &desc) == 1 && desc &&
        std::strncmp(desc, "ImageJ=", 7) == 0) {
      std::string unit;
      double spacing = 0;
      std::istringstream in(desc);
      std::string l;
      while (std::getline(in, l)) {
        const std::size_t eq = l.find('=');
        if (eq == std::string::npos) continue;
        const std::string key = trim(l.substr(0, eq)), value = trim(l.substr(eq + 1));
        if (key == "unit") unit = value;
        else if (key == "spacing") io::parse_double(value, spacing);
      }
      float xr = 0, yr = 0;
      const bool hx = TIFFGetField(tif_, TIFFTAG_XRESOLUTION, &xr) == 1 && xr > 0;
      const bool hy = TIFFGetField(tif_, TIFFTAG_YRESOLUTION, &yr) == 1 && yr > 0;
      double f = 1.0;
      const bool known = !unit.empty() && unit_to_microns(unit, f);
      if (hx || hy || spacing > 0) {
        // Values are in `unit`; the defaults are in microns, convert them to `unit` first.
        const double to_unit = known ? 1.0 / f : 1.0;
        // XResolution is a float rational in pixels per unit: keep float precision.
        auto inv = [](float r) { return shortest_double_of_float(static_cast<float>(1.0 / r)); };
        info.sx = hx ? inv(xr) : sp[0] * to_unit;
        info.sy = hy ? inv(yr) : (hx ? info.sx : sp[1] * to_unit);
        info.sz = spacing > 0 ? spacing : sp[2] * to_unit;
        info.spacing_source = "from the ImageJ calibration of the TIFF";
        if (unit == "pixel" || unit.empty()) {
          info.units = "microns";
          info.warnings.push_back(file_ + ": the ImageJ calibration has no length unit; taken as microns");
        } else {
          apply_unit(info, unit, file_);
        }
        return;
      }
    }
    info.sx = sp[0]; info.sy = sp[1]; info.sz = sp[2];
    info.units = "microns";
  }

  ~TiffSource() override {
    if (tif_) TIFFClose(tif_);
  }

  void read_slice(int k, std::uint64_t* out) override {
    if (k != current_) {
      const bool ok = (k == current_ + 1) ? TIFFReadDirectory(tif_) == 1
                                          : TIFFSetDirectory(tif_, static_cast<tdir_t>(k)) == 1;
      if (!ok) fail(k, "cannot read the image directory");
      current_ = k;
    }
    uint32_t w = 0, h = 0;
    uint16_t spp = 1, bps = 1, fmt = SAMPLEFORMAT_UINT;
    TIFFGetField(tif_, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif_, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif_, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(tif_, TIFFTAG_BITSPERSAMPLE, &bps);
    TIFFGetFieldDefaulted(tif_, TIFFTAG_SAMPLEFORMAT, &fmt);
    if (static_cast<int>(w) != info.nx || static_cast<int>(h) != info.ny)
      fail(k, "image size " + std::to_string(w) + "x" + std::to_string(h) +
                  " differs from the first image (" + std::to_string(info.nx) + "x" +
                  std::to_string(info.ny) + ")");
    if (spp != 1) fail(k, "image has " + std::to_string(spp) + " samples per pixel, a label image has 1");
    if (bps != 8 && bps != 16 && bps != 32) fail(k, std::to_string(bps) + "-bit samples are not supported (8, 16 or 32)");
    if (fmt != SAMPLEFORMAT_UINT && fmt != SAMPLEFORMAT_INT) fail(k, "samples are not integers");
    const SampleType t{bps / 8, fmt == SAMPLEFORMAT_INT};
    const std::size_t row_bytes = static_cast<std::size_t>(w) * t.bytes;
    const bool big = false;  // libtiff hands out native (little-endian here) samples
    const bool host_big = [] { const std::uint16_t x = 1; unsigned char c; std::memcpy(&c, &x, 1); return c == 0; }();
    if (TIFFIsTiled(tif_)) {
      uint32_t tw = 0, th = 0;
      TIFFGetField(tif_, TIFFTAG_TILEWIDTH, &tw);
      TIFFGetField(tif_, TIFFTAG_TILELENGTH, &th);
      if (tw == 0 || th == 0) fail(k, "bad tile size");
      buf_.resize(static_cast<std::size_t>(TIFFTileSize(tif_)));
      std::vector<std::uint64_t> row(tw);
      for (uint32_t y0 = 0; y0 < h; y0 += th) {
        for (uint32_t x0 = 0; x0 < w; x0 += tw) {
          if (TIFFReadTile(tif_, buf_.data(), x0, y0, 0, 0) < 0) fail(k, "cannot read a tile");
          const uint32_t cw = std::min(tw, w - x0), ch = std::min(th, h - y0);
          for (uint32_t y = 0; y < ch; ++y) {
            convert_fast(buf_.data() + static_cast<std::size_t>(y) * tw * t.bytes, cw, t,
                         host_big || big, out + static_cast<std::size_t>(y0 + y) * w + x0);
          }
        }
      }
    } else {
      uint32_t rps = h;
      TIFFGetFieldDefaulted(tif_, TIFFTAG_ROWSPERSTRIP, &rps);
      if (rps == 0 || rps > h) rps = h;
      buf_.resize(static_cast<std::size_t>(TIFFStripSize(tif_)));
      const tstrip_t nstrips = TIFFNumberOfStrips(tif_);
      for (tstrip_t s = 0; s < nstrips; ++s) {
        const std::size_t y0 = static_cast<std::size_t>(s) * rps;
        if (y0 >= h) break;
        const std::size_t rows = std::min<std::size_t>(rps, h - y0);
        const tmsize_t got = TIFFReadEncodedStrip(tif_, s, buf_.data(), static_cast<tmsize_t>(rows * row_bytes));
        if (got < 0 || static_cast<std::size_t>(got) < rows * row_bytes) fail(k, "cannot read a strip");
        convert_fast(buf_.data(), rows * w, t, host_big || big, out + y0 * w);
      }
    }
  }

 private:
  [[noreturn]] void fail(int k, const std::string& what) {
    throw InvalidInput(file_, 0, "image " + std::to_string(k) + ": " + what + tiff_error(),
                       "a label stack is single-channel 8/16/32-bit integer images of one size");
  }

  std::string file_;
  TiffHandlers handlers_;
  TIFF* tif_ = nullptr;
  int current_ = 0;
  std::vector<unsigned char> buf_;
};

// ------------------------------------------------------------------------------------------
// Driver

enum class Kind { Nrrd, Hdf5, Tiff, Unknown };

Kind detect(const fs::path& path) {
  const std::string name = lower(path.filename().string());
  auto ends = [&](const char* e) {
    const std::size_t n = std::strlen(e);
    return name.size() >= n && name.compare(name.size() - n, n, e) == 0;
  };
  if (ends(".nrrd") || ends(".nhdr")) return Kind::Nrrd;
  if (ends(".h5") || ends(".hdf5") || ends(".hdf") || ends(".he5")) return Kind::Hdf5;
  if (ends(".tif") || ends(".tiff")) return Kind::Tiff;
  std::ifstream in(path, std::ios::binary);
  char m[8] = {0};
  in.read(m, 8);
  if (std::memcmp(m, "NRRD", 4) == 0) return Kind::Nrrd;
  if (std::memcmp(m, "\x89HDF\r\n\x1a\n", 8) == 0) return Kind::Hdf5;
  if (std::memcmp(m, "II*\0", 4) == 0 || std::memcmp(m, "MM\0*", 4) == 0 ||
      std::memcmp(m, "II+\0", 4) == 0 || std::memcmp(m, "MM\0+", 4) == 0)
    return Kind::Tiff;
  return Kind::Unknown;
}

std::string fmt_num(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

void trace_into_section(const std::vector<std::uint64_t>& pixels, int nx, int ny, bool ignore_zero,
                        double sx, double sy, Section& section,
                        std::vector<io::LabelRing>& rings) {
  rings.clear();
  io::trace_label_boundaries(pixels.data(), nx, ny, ignore_zero, rings);
  std::stable_sort(rings.begin(), rings.end(),
                   [](const io::LabelRing& a, const io::LabelRing& b) { return a.label < b.label; });
  section.contours.reserve(rings.size());
  std::uint64_t last = 0;
  bool have_last = false;
  std::string name;
  Color color;
  for (io::LabelRing& r : rings) {
    if (!have_last || r.label != last) {
      name = "label_" + std::to_string(r.label);
      color = label_color(r.label);
      last = r.label;
      have_last = true;
    }
    Contour c;
    c.name = name;
    c.closed = true;
    c.points.resize(r.ring.size());
    for (std::size_t i = 0; i < r.ring.size(); ++i) c.points[i] = Vec2{r.ring[i].x * sx, r.ring[i].y * sy};
    c.border = color;
    c.fill = color;
    c.mode = 9;
    section.contours.push_back(std::move(c));
  }
}

std::unique_ptr<SliceSource> open_slice_source(const fs::path& path, const LabelVolumeOptions& options) {
  const std::string file = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(file + ": no such file");
  if (fs::is_directory(path, ec))
    throw InvalidInput(file, 0, "is a folder, not a label volume",
                       "open a .nrrd/.nhdr, .h5 or .tif file");
  switch (detect(path)) {
    case Kind::Nrrd: return std::make_unique<NrrdSource>(path, options);
    case Kind::Hdf5: return std::make_unique<Hdf5Source>(path, options);
    case Kind::Tiff: return std::make_unique<TiffSource>(path, options);
    default:
      throw InvalidInput(file, 0, "not a known label volume format",
                         "open a NRRD (.nrrd/.nhdr), HDF5 (.h5) or multi-page TIFF (.tif) file");
  }
}

}  // namespace

ScalarVolume read_sample_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                                std::vector<std::string>& warnings, Progress& progress) {
  Hdf5Quiet quiet;
  const std::unique_ptr<SliceSource> src = open_slice_source(path, options);
  const VolumeInfo& info = src->info;
  ScalarVolume v;
  v.dims = {info.nx, info.ny, info.nz};
  v.spacing = {info.sx, info.sy, info.sz};
  v.origin = {0.5 * info.sx, 0.5 * info.sy, 0.5 * info.sz};  // voxel centres, as the label reader's voxels
  v.units = info.units;
  v.field = "intensity";
  v.source = path.string();
  warnings.insert(warnings.end(), info.warnings.begin(), info.warnings.end());
  if (v.num_samples() > (std::size_t{1} << 31))
    throw InvalidInput(v.source, 0, "the volume has more than 2^31 samples", "crop it");
  v.values.resize(v.num_samples());
  progress.begin_stage("Reading " + path.filename().string());
  const std::size_t npix = static_cast<std::size_t>(info.nx) * info.ny;
  std::vector<std::uint64_t> slice(npix);
  for (int k = 0; k < info.nz; ++k) {
    progress.throw_if_cancelled();
    src->read_slice(k, slice.data());
    float* out = v.values.data() + static_cast<std::size_t>(k) * npix;
    for (std::size_t i = 0; i < npix; ++i) out[i] = static_cast<float>(slice[i]);
    progress.advance(static_cast<double>(k + 1) / info.nz);
  }
  return v;
}

StreamedSeries detail::stream_label_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                                           const SectionVisitor& visit, Progress& progress, std::size_t threads_wanted,
                                           const SharedReading* shared) {
  const std::string file = path.string();
  Hdf5Quiet quiet;
  const std::unique_ptr<SliceSource> src = open_slice_source(path, options);
  const VolumeInfo& info = src->info;

  StreamedSeries out;
  Series& series = out.header;
  series.name = path.stem().string();
  series.source_path = file;
  series.format = "label-volume";
  series.units = info.units;
  series.warnings = info.warnings;
  series.default_thickness = info.sz;
  series.z_rule = "label volume: slice k is section k at z = (k + 0.5) * " + fmt_num(info.sz) + " " +
                  info.units + " (voxel size " + fmt_num(info.sx) + " x " + fmt_num(info.sy) + " x " +
                  fmt_num(info.sz) + " " + info.units + ", " + info.spacing_source +
                  "), thickness " + fmt_num(info.sz);
  series.sections.resize(static_cast<std::size_t>(info.nz));
  for (int k = 0; k < info.nz; ++k) {
    Section& s = series.sections[static_cast<std::size_t>(k)];
    s.index = k;
    s.z = (k + 0.5) * info.sz;
    s.thickness = info.sz;
    s.source_file = file;
    out.item_of.push_back(static_cast<std::size_t>(k));
  }

  progress.begin_stage("Reading label volume");
  const int nx = info.nx, ny = info.ny, nz = info.nz;
  const std::size_t npix = static_cast<std::size_t>(nx) * ny;
  const unsigned hw = std::thread::hardware_concurrency();
  const int threads = (threads_wanted != 1 && hw >= 2 && nz >= 2 && npix >= 4096) ? 2 : 1;
  // Batches of a few slices (bounded memory: at most ~64 MB of uint64 pixels per batch).
  int batch = std::max(1, std::min<int>(8, static_cast<int>((std::size_t{64} << 20) / (npix * 8 + 1))));
  if (threads > 1) batch = std::max(batch, 2);
  std::vector<std::vector<std::uint64_t>> slices(static_cast<std::size_t>(batch));
  std::vector<std::vector<io::LabelRing>> rings(static_cast<std::size_t>(threads));

  for (int k0 = 0; k0 < nz; k0 += batch) {
    const int kn = std::min(nz, k0 + batch);
    for (int k = k0; k < kn; ++k) {
      progress.throw_if_cancelled();
      // Every slice is read (sources read in order: gzip streams, HDF5 chunks), but only this
      // process's are traced.
      auto& buf = slices[static_cast<std::size_t>(k - k0)];
      buf.resize(npix);
      src->read_slice(k, buf.data());
    }
    auto work = [&](int t) {
      for (int k = k0 + t; k < kn; k += threads) {
        if (progress.cancelled()) return;
        // Shared: this process traces only its slices (the header has every slice's metadata).
        if (SharedReading::leaves(shared, static_cast<std::size_t>(k))) continue;
        Section section = series.sections[static_cast<std::size_t>(k)];
        trace_into_section(slices[static_cast<std::size_t>(k - k0)], nx, ny, options.ignore_zero,
                           info.sx, info.sy, section, rings[static_cast<std::size_t>(t)]);
        visit(static_cast<std::size_t>(k), std::move(section));
      }
    };
    if (threads > 1 && kn - k0 > 1) {
      std::exception_ptr failure;
      std::thread helper([&] {
        try { work(1); } catch (...) { failure = std::current_exception(); }
      });
      try { work(0); } catch (...) { helper.join(); throw; }
      helper.join();
      if (failure) std::rethrow_exception(failure);
    } else {
      work(0);
    }
    progress.advance(static_cast<double>(kn) / nz);
    progress.throw_if_cancelled();
  }
  return out;
}

Series read_label_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                         Progress& progress) {
  std::vector<std::vector<Contour>> contours;
  std::mutex mutex;
  StreamedSeries s = detail::stream_label_volume(path, options, [&](std::size_t item, Section&& section) {
    std::lock_guard<std::mutex> lock(mutex);
    if (contours.size() <= item) contours.resize(item + 1);
    contours[item] = std::move(section.contours);
  }, progress);
  return detail::assemble(std::move(s), std::move(contours));
}

}  // namespace um
