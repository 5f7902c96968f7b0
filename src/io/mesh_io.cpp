#include "io/mesh_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string_view>
#include <unordered_map>

#include "core/errors.h"
#include "io/mdl_io.h"
#include "io/text_scan.h"

namespace um {
namespace {

namespace fs = std::filesystem;
using Tri = std::array<std::uint32_t, 3>;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------- text helpers

/// Splits text into lines (LF or CRLF), with 1-based line numbers.
class Lines {
 public:
  explicit Lines(std::string_view t, std::size_t start = 0, int first_line = 1)
      : t_(t), pos_(start), line_(first_line - 1) {}
  bool next(std::string_view& out) {
    if (pos_ >= t_.size()) return false;
    std::size_t e = t_.find('\n', pos_);
    if (e == std::string_view::npos) e = t_.size();
    out = t_.substr(pos_, e - pos_);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    pos_ = e + 1;
    ++line_;
    return true;
  }
  int line() const { return line_; }

 private:
  std::string_view t_;
  std::size_t pos_;
  int line_;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

void split(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    std::size_t j = i;
    while (j < s.size() && !is_space(s[j])) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
}

std::string_view strip_comment(std::string_view s) {
  const std::size_t h = s.find('#');
  return h == std::string_view::npos ? s : s.substr(0, h);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool to_double(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

bool to_int(std::string_view s, long long& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string quote(std::string_view s) {
  std::string q(s.substr(0, 40));
  if (s.size() > 40) q += "...";
  return "'" + q + "'";
}

// ---------------------------------------------------------------- mesh building

/// Adds a triangle; if it names a vertex twice, the repeat becomes a fresh copy (see header).
void add_tri(SurfaceMesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (a == b || a == c) a = m.add_vertex(m.positions()[a]);
  if (b == c) b = m.add_vertex(m.positions()[b]);
  m.add_triangle(a, b, c);
}

/// An indexed face list over one global vertex array, split into objects.
struct Soup {
  std::vector<Vec3> verts;
  struct Object {
    std::string name;
    std::vector<Tri> tris;  // global indices, validated
  };
  std::vector<Object> objects;
};

/// Each object keeps only the vertices its triangles use, in ascending global order.
std::vector<NamedMesh> build(const Soup& s, const std::string& default_name) {
  std::vector<NamedMesh> out;
  std::vector<std::uint32_t> remap(s.verts.size(), UINT32_MAX);
  bool any_faces = false;
  for (const auto& o : s.objects) {
    if (o.tris.empty()) continue;
    any_faces = true;
    std::vector<std::uint32_t> used;
    used.reserve(o.tris.size() * 3);
    for (const Tri& t : o.tris) used.insert(used.end(), t.begin(), t.end());
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    NamedMesh nm;
    nm.name = o.name.empty() ? default_name : o.name;
    for (std::uint32_t g : used) remap[g] = nm.mesh.add_vertex(s.verts[g]);
    for (const Tri& t : o.tris) add_tri(nm.mesh, remap[t[0]], remap[t[1]], remap[t[2]]);
    for (std::uint32_t g : used) remap[g] = UINT32_MAX;
    out.push_back(std::move(nm));
  }
  if (!any_faces) {
    NamedMesh nm;
    nm.name = s.objects.empty() || s.objects.front().name.empty() ? default_name
                                                                  : s.objects.front().name;
    for (const Vec3& p : s.verts) nm.mesh.add_vertex(p);
    out.push_back(std::move(nm));
  }
  return out;
}

// ---------------------------------------------------------------- OBJ

std::vector<NamedMesh> read_obj(const std::string& file, const std::string& text,
                                const std::string& stem) {
  Soup s;
  s.objects.push_back({});
  struct Pending {
    Tri t;
    int line;
    std::size_t object;
  };
  std::vector<std::pair<long long, int>> corners;  // index, line (positive ones checked later)
  std::vector<Pending> pending;
  Lines lines(text);
  std::string_view ln;
  std::vector<std::string_view> tok;
  while (lines.next(ln)) {
    split(strip_comment(ln), tok);
    if (tok.empty()) continue;
    const int line = lines.line();
    const std::string_view k = tok[0];
    if (k == "v") {
      double c[4] = {0, 0, 0, 1};
      if (tok.size() < 4)
        throw InvalidInput(file, line, "vertex with fewer than 3 coordinates", "write 'v x y z'");
      for (std::size_t i = 1; i < 4; ++i)
        if (!to_double(tok[i], c[i - 1]))
          throw InvalidInput(file, line, "bad vertex coordinate " + quote(tok[i]));
      if (tok.size() == 5) {
        if (!to_double(tok[4], c[3]) || c[3] == 0)
          throw InvalidInput(file, line, "bad vertex weight " + quote(tok[4]));
      }
      s.verts.push_back({c[0] / c[3], c[1] / c[3], c[2] / c[3]});
    } else if (k == "f" || k == "fo") {
      if (tok.size() < 4) throw InvalidInput(file, line, "face with fewer than 3 corners");
      std::vector<std::uint32_t> idx;
      for (std::size_t i = 1; i < tok.size(); ++i) {
        std::string_view c = tok[i];
        const std::size_t slash = c.find('/');
        if (slash != std::string_view::npos) c = c.substr(0, slash);
        long long v = 0;
        if (!to_int(c, v) || v == 0)
          throw InvalidInput(file, line, "bad face index " + quote(tok[i]),
                             "OBJ indices are 1-based, or negative for relative");
        const long long n = static_cast<long long>(s.verts.size());
        long long g = v > 0 ? v - 1 : n + v;
        if (g < 0 || g >= UINT32_MAX)
          throw InvalidInput(file, line,
                             "face index " + std::to_string(v) + " out of range (" +
                                 std::to_string(n) + " vertices so far)");
        idx.push_back(static_cast<std::uint32_t>(g));
      }
      for (std::size_t i = 1; i + 1 < idx.size(); ++i)
        pending.push_back({{idx[0], idx[i], idx[i + 1]}, line, s.objects.size() - 1});
    } else if (k == "o" || k == "g") {
      // The name is the rest of the line after the keyword's blank, kept as written (trailing
      // blanks too, so that names such as RECONSTRUCT's "d23sph30 " round-trip; our writer puts
      // names verbatim) apart from a line end's carriage return.
      std::string_view rest = ln.substr(ln.find(k) + 1);
      while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
      while (!rest.empty() && (rest.back() == '\r' || rest.back() == '\n')) rest.remove_suffix(1);
      std::string name(rest);
      if (trim(name).empty()) name.clear();
      if (name.empty()) name = k == "g" ? "default" : stem;
      s.objects.push_back({name, {}});
    }
    // vt, vn, vp, l, p, s, usemtl, mtllib and unknown statements are ignored.
  }
  for (const Pending& p : pending) {
    for (std::uint32_t g : p.t)
      if (g >= s.verts.size())
        throw InvalidInput(file, p.line,
                           "face index " + std::to_string(g + 1) + " out of range (" +
                               std::to_string(s.verts.size()) + " vertices)");
    s.objects[p.object].tris.push_back(p.t);
  }
  return build(s, stem);
}

// ---------------------------------------------------------------- OFF

std::vector<NamedMesh> read_off(const std::string& file, const std::string& text,
                                const std::string& stem) {
  Lines lines(text);
  std::string_view ln;
  std::vector<std::string_view> tok;
  auto next_tokens = [&]() -> bool {
    while (lines.next(ln)) {
      split(strip_comment(ln), tok);
      if (!tok.empty()) return true;
    }
    return false;
  };
  if (!next_tokens()) throw InvalidInput(file, 0, "empty OFF file");
  std::size_t t0 = 0;
  int dims = 3;
  {
    std::string h(tok[0]);
    long long dummy;
    if (to_int(h, dummy)) {
      // Header keyword omitted (Geomview allows it): the line holds the counts.
    } else {
      if (h.size() < 3 || h.substr(h.size() - 3) != "OFF")
        throw InvalidInput(file, lines.line(), "not an OFF file: header " + quote(h),
                           "the first line should be 'OFF'");
      std::string pre = h.substr(0, h.size() - 3);
      if (pre.rfind("ST", 0) == 0) pre = pre.substr(2);
      if (!pre.empty() && pre[0] == 'C') pre = pre.substr(1);
      if (!pre.empty() && pre[0] == 'N') pre = pre.substr(1);
      if (!pre.empty() && pre[0] == 'C') pre = pre.substr(1);
      if (pre == "4") dims = 4;
      else if (!pre.empty())
        throw InvalidInput(file, lines.line(), "unsupported OFF variant " + quote(h));
      if (tok.size() > 1 && tok[1] == "BINARY")
        throw InvalidInput(file, lines.line(), "binary OFF is not supported",
                           "convert it to ASCII OFF");
      t0 = 1;
      if (tok.size() == 1) {
        if (!next_tokens()) throw InvalidInput(file, lines.line(), "missing vertex and face counts");
        t0 = 0;
      }
    }
  }
  if (tok.size() < t0 + 2)
    throw InvalidInput(file, lines.line(), "expected 'NV NF NE' counts");
  long long nv = 0, nf = 0;
  if (!to_int(tok[t0], nv) || !to_int(tok[t0 + 1], nf) || nv < 0 || nf < 0)
    throw InvalidInput(file, lines.line(), "bad vertex or face count");
  if (static_cast<unsigned long long>(nv) > text.size() / 2 ||
      static_cast<unsigned long long>(nf) > text.size() / 2)
    throw InvalidInput(file, lines.line(), "counts larger than the file can hold");
  Soup s;
  s.verts.reserve(static_cast<std::size_t>(nv));
  s.objects.push_back({stem, {}});
  for (long long i = 0; i < nv; ++i) {
    if (!next_tokens())
      throw InvalidInput(file, lines.line(),
                         "file ends after " + std::to_string(i) + " of " + std::to_string(nv) +
                             " vertices");
    if (tok.size() < static_cast<std::size_t>(dims))
      throw InvalidInput(file, lines.line(), "vertex with fewer than 3 coordinates");
    double c[4] = {0, 0, 0, 1};
    for (int j = 0; j < dims; ++j)
      if (!to_double(tok[j], c[j]))
        throw InvalidInput(file, lines.line(), "bad vertex coordinate " + quote(tok[j]));
    if (c[3] == 0) throw InvalidInput(file, lines.line(), "zero homogeneous coordinate");
    s.verts.push_back({c[0] / c[3], c[1] / c[3], c[2] / c[3]});
  }
  for (long long i = 0; i < nf; ++i) {
    if (!next_tokens())
      throw InvalidInput(file, lines.line(),
                         "file ends after " + std::to_string(i) + " of " + std::to_string(nf) +
                             " faces");
    long long n = 0;
    if (!to_int(tok[0], n) || n < 3)
      throw InvalidInput(file, lines.line(), "bad face corner count " + quote(tok[0]),
                         "faces need at least 3 corners");
    if (tok.size() < static_cast<std::size_t>(n) + 1)
      throw InvalidInput(file, lines.line(), "face lists fewer indices than its count");
    std::vector<std::uint32_t> idx;
    for (long long j = 1; j <= n; ++j) {
      long long v = 0;
      if (!to_int(tok[j], v)) throw InvalidInput(file, lines.line(), "bad face index " + quote(tok[j]));
      if (v < 0 || v >= nv)
        throw InvalidInput(file, lines.line(),
                           "face index " + std::to_string(v) + " out of range (" +
                               std::to_string(nv) + " vertices, 0-based)");
      idx.push_back(static_cast<std::uint32_t>(v));
    }
    for (std::size_t j = 1; j + 1 < idx.size(); ++j)
      s.objects[0].tris.push_back({idx[0], idx[j], idx[j + 1]});
  }
  return build(s, stem);
}

// ---------------------------------------------------------------- PLY

enum class PType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool ptype(std::string_view s, PType& t) {
  static const std::pair<const char*, PType> names[] = {
      {"char", PType::I8},    {"int8", PType::I8},     {"uchar", PType::U8},
      {"uint8", PType::U8},   {"short", PType::I16},   {"int16", PType::I16},
      {"ushort", PType::U16}, {"uint16", PType::U16},  {"int", PType::I32},
      {"int32", PType::I32},  {"uint", PType::U32},    {"uint32", PType::U32},
      {"float", PType::F32},  {"float32", PType::F32}, {"double", PType::F64},
      {"float64", PType::F64}};
  for (const auto& [n, v] : names)
    if (s == n) {
      t = v;
      return true;
    }
  return false;
}

std::size_t psize(PType t) {
  switch (t) {
    case PType::I8: case PType::U8: return 1;
    case PType::I16: case PType::U16: return 2;
    case PType::I32: case PType::U32: case PType::F32: return 4;
    case PType::F64: return 8;
  }
  return 1;
}

bool is_int(PType t) { return t != PType::F32 && t != PType::F64; }

struct PProp {
  std::string name;
  bool list = false;
  PType count{}, item{};
};
struct PElem {
  std::string name;
  long long count = 0;
  std::vector<PProp> props;
  int line = 0;
};

/// Reads PLY values from an ascii token stream or a binary body.
class PlyIn {
 public:
  PlyIn(const std::string& file, const std::string& text, std::size_t body, int body_line,
        int format)
      : file_(file), text_(text), pos_(body), lines_(text, body, body_line), format_(format) {}

  double value(PType t) {
    if (format_ == 0) {
      const std::string_view s = token();
      double v = 0;
      if (is_int(t)) {
        long long i = 0;
        if (!to_int(s, i)) throw InvalidInput(file_, line_, "bad integer " + quote(s));
        v = static_cast<double>(i);
      } else if (!to_double(s, v)) {
        throw InvalidInput(file_, line_, "bad number " + quote(s));
      }
      return v;
    }
    const std::size_t n = psize(t);
    if (pos_ + n > text_.size())
      throw InvalidInput(file_, 0, "binary body ends early at byte " + std::to_string(pos_),
                         "the file is truncated");
    unsigned char b[8];
    std::memcpy(b, text_.data() + pos_, n);
    const bool big = format_ == 2;
    if (big) std::reverse(b, b + n);  // assemble as little endian below
    const std::size_t at = pos_;
    pos_ += n;
    std::uint64_t u = 0;
    for (std::size_t i = 0; i < n; ++i) u |= static_cast<std::uint64_t>(b[i]) << (8 * i);
    switch (t) {
      case PType::I8: return static_cast<std::int8_t>(u);
      case PType::U8: return static_cast<std::uint8_t>(u);
      case PType::I16: return static_cast<std::int16_t>(u);
      case PType::U16: return static_cast<std::uint16_t>(u);
      case PType::I32: return static_cast<std::int32_t>(u);
      case PType::U32: return static_cast<std::uint32_t>(u);
      case PType::F32: {
        float f;
        const std::uint32_t u32 = static_cast<std::uint32_t>(u);
        std::memcpy(&f, &u32, 4);
        if (!std::isfinite(f))
          throw InvalidInput(file_, 0, "non-finite number at byte " + std::to_string(at));
        return f;
      }
      case PType::F64: {
        double d;
        std::memcpy(&d, &u, 8);
        if (!std::isfinite(d))
          throw InvalidInput(file_, 0, "non-finite number at byte " + std::to_string(at));
        return d;
      }
    }
    return 0;
  }
  int line() const { return format_ == 0 ? line_ : 0; }
  std::string where() const {
    return format_ == 0 ? std::string() : " at byte " + std::to_string(pos_);
  }

 private:
  std::string_view token() {
    while (ti_ >= tok_.size()) {
      std::string_view ln;
      if (!lines_.next(ln)) throw InvalidInput(file_, lines_.line(), "file ends early");
      split(ln, tok_);
      ti_ = 0;
      line_ = lines_.line();
    }
    return tok_[ti_++];
  }
  const std::string& file_;
  const std::string& text_;
  std::size_t pos_;
  Lines lines_;
  int format_;  // 0 ascii, 1 little, 2 big
  std::vector<std::string_view> tok_;
  std::size_t ti_ = 0;
  int line_ = 0;
};

std::vector<NamedMesh> read_ply(const std::string& file, const std::string& text,
                                const std::string& stem) {
  Lines lines(text);
  std::string_view ln;
  std::vector<std::string_view> tok;
  if (!lines.next(ln) || trim(ln) != "ply")
    throw InvalidInput(file, 1, "not a PLY file", "the first line must be 'ply'");
  int format = -1;
  std::vector<PElem> elems;
  bool ended = false;
  while (lines.next(ln)) {
    split(ln, tok);
    const int line = lines.line();
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") {
      ended = true;
      break;
    }
    if (tok[0] == "format") {
      if (tok.size() < 2) throw InvalidInput(file, line, "bad format line");
      if (tok[1] == "ascii") format = 0;
      else if (tok[1] == "binary_little_endian") format = 1;
      else if (tok[1] == "binary_big_endian") format = 2;
      else throw InvalidInput(file, line, "unknown PLY format " + quote(tok[1]));
    } else if (tok[0] == "element") {
      PElem e;
      if (tok.size() != 3 || !to_int(tok[2], e.count) || e.count < 0)
        throw InvalidInput(file, line, "bad element line", "write 'element NAME COUNT'");
      e.name = std::string(tok[1]);
      e.line = line;
      elems.push_back(e);
    } else if (tok[0] == "property") {
      if (elems.empty()) throw InvalidInput(file, line, "property before any element");
      PProp p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.list = true;
        if (!ptype(tok[2], p.count) || !ptype(tok[3], p.item) || !is_int(p.count))
          throw InvalidInput(file, line, "bad list property types");
        p.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        if (!ptype(tok[1], p.item)) throw InvalidInput(file, line, "unknown type " + quote(tok[1]));
        p.name = std::string(tok[2]);
      } else {
        throw InvalidInput(file, line, "bad property line");
      }
      elems.back().props.push_back(p);
    } else {
      throw InvalidInput(file, line, "unknown header line " + quote(ln));
    }
  }
  if (!ended) throw InvalidInput(file, lines.line(), "no end_header line");
  if (format < 0) throw InvalidInput(file, 2, "no format line");
  // Body start: just after the end_header line.
  std::size_t body = static_cast<std::size_t>(ln.data() + ln.size() - text.data());
  if (body < text.size() && text[body] == '\r') ++body;
  if (body < text.size() && text[body] == '\n') ++body;

  Soup s;
  s.objects.push_back({stem, {}});
  PlyIn in(file, text, body, lines.line() + 1, format);
  struct PendingFace { Tri t; int line; };
  std::vector<PendingFace> faces;
  bool have_vertex = false;
  for (const PElem& e : elems) {
    const std::size_t remaining = text.size() - std::min(text.size(), body);
    if (static_cast<unsigned long long>(e.count) > remaining)
      throw InvalidInput(file, e.line,
                         "element '" + e.name + "' count " + std::to_string(e.count) +
                             " exceeds what the file can hold");
    const bool is_v = e.name == "vertex", is_f = e.name == "face";
    int xi = -1, yi = -1, zi = -1, fi = -1;
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      const auto& p = e.props[i];
      if (is_v && !p.list && p.name == "x") xi = static_cast<int>(i);
      if (is_v && !p.list && p.name == "y") yi = static_cast<int>(i);
      if (is_v && !p.list && p.name == "z") zi = static_cast<int>(i);
      if (is_f && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        if (!is_int(p.item)) throw InvalidInput(file, e.line, "face indices are not integers");
        fi = static_cast<int>(i);
      }
    }
    if (is_v && (xi < 0 || yi < 0 || zi < 0))
      throw InvalidInput(file, e.line, "vertex element lacks x, y or z");
    if (is_f && fi < 0)
      throw InvalidInput(file, e.line, "face element lacks a vertex_indices list");
    if (is_v) {
      have_vertex = true;
      s.verts.reserve(static_cast<std::size_t>(e.count));
    }
    std::vector<std::uint32_t> idx;
    for (long long r = 0; r < e.count; ++r) {
      double c[3] = {0, 0, 0};
      for (std::size_t i = 0; i < e.props.size(); ++i) {
        const auto& p = e.props[i];
        if (p.list) {
          const double n = in.value(p.count);
          const int line = in.line();
          if (n < 0) throw InvalidInput(file, line, "negative list length" + in.where());
          if (static_cast<int>(i) == fi) {
            if (n < 3) throw InvalidInput(file, line, "face with fewer than 3 corners" + in.where());
            idx.clear();
            for (long long j = 0; j < static_cast<long long>(n); ++j) {
              const double v = in.value(p.item);
              if (v < 0 || v >= UINT32_MAX)
                throw InvalidInput(file, in.line(), "face index " + std::to_string(static_cast<long long>(v)) +
                                                        " out of range" + in.where());
              idx.push_back(static_cast<std::uint32_t>(v));
            }
            for (std::size_t j = 1; j + 1 < idx.size(); ++j)
              faces.push_back({{idx[0], idx[j], idx[j + 1]}, in.line()});
          } else {
            for (long long j = 0; j < static_cast<long long>(n); ++j) in.value(p.item);
          }
        } else {
          const double v = in.value(p.item);
          if (static_cast<int>(i) == xi) c[0] = v;
          if (static_cast<int>(i) == yi) c[1] = v;
          if (static_cast<int>(i) == zi) c[2] = v;
        }
      }
      if (is_v) s.verts.push_back({c[0], c[1], c[2]});
    }
  }
  if (!have_vertex) throw InvalidInput(file, 0, "no vertex element");
  for (const auto& f : faces)
    for (std::uint32_t g : f.t)
      if (g >= s.verts.size())
        throw InvalidInput(file, f.line,
                           "face index " + std::to_string(g) + " out of range (" +
                               std::to_string(s.verts.size()) + " vertices, 0-based)");
  for (const auto& f : faces) s.objects[0].tris.push_back(f.t);
  return build(s, stem);
}

// ---------------------------------------------------------------- STL

struct VecHash {
  std::size_t operator()(const Vec3& p) const {
    std::uint64_t h = 1469598103934665603ull;
    for (double d : {p.x, p.y, p.z}) {
      std::uint64_t u;
      std::memcpy(&u, &d, 8);
      h = (h ^ u) * 1099511628211ull;
      h ^= h >> 29;
    }
    return static_cast<std::size_t>(h);
  }
};

class StlMerger {
 public:
  void add(Vec3 a, Vec3 b, Vec3 c) {
    const std::uint32_t i = index(a), j = index(b), k = index(c);
    add_tri(mesh, i, j, k);
  }
  SurfaceMesh mesh;

 private:
  std::uint32_t index(Vec3 p) {
    p = {p.x + 0.0, p.y + 0.0, p.z + 0.0};  // -0 -> +0
    auto [it, fresh] = map_.emplace(p, 0u);
    if (fresh) it->second = mesh.add_vertex(p);
    return it->second;
  }
  std::unordered_map<Vec3, std::uint32_t, VecHash> map_;
};

std::vector<NamedMesh> read_stl(const std::string& file, const std::string& text,
                                const std::string& stem) {
  std::vector<NamedMesh> out;
  if (text.size() >= 84) {
    std::uint32_t n = 0;
    for (int i = 0; i < 4; ++i)
      n |= static_cast<std::uint32_t>(static_cast<unsigned char>(text[80 + i])) << (8 * i);
    if (84ull + 50ull * n == text.size()) {
      StlMerger m;
      for (std::uint32_t t = 0; t < n; ++t) {
        const std::size_t base = 84 + 50ull * t + 12;
        Vec3 v[3];
        for (int c = 0; c < 3; ++c) {
          float f[3];
          for (int k = 0; k < 3; ++k) {
            std::uint32_t u = 0;
            const std::size_t at = base + 12 * c + 4 * k;
            for (int i = 0; i < 4; ++i)
              u |= static_cast<std::uint32_t>(static_cast<unsigned char>(text[at + i])) << (8 * i);
            std::memcpy(&f[k], &u, 4);
            if (!std::isfinite(f[k]))
              throw InvalidInput(file, 0, "non-finite coordinate at byte " + std::to_string(at));
          }
          v[c] = {f[0], f[1], f[2]};
        }
        m.add(v[0], v[1], v[2]);
      }
      out.push_back({stem, std::move(m.mesh)});
      return out;
    }
  }
  // ASCII.
  std::size_t first = 0;
  while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
  if (text.compare(first, 5, "solid") != 0)
    throw InvalidInput(file, 1,
                       "neither binary STL (size " + std::to_string(text.size()) +
                           " is not 84 + 50 x triangle count) nor ASCII STL (no 'solid')",
                       "the file may be truncated");
  Lines lines(text);
  std::string_view ln;
  std::vector<std::string_view> tok;
  enum { Outside, InSolid, InFacet, InLoop } st = Outside;
  std::unique_ptr<StlMerger> m;
  std::string name;
  Vec3 v[3];
  int nv = 0;
  auto finish = [&]() {
    out.push_back({name.empty() ? stem : name, std::move(m->mesh)});
    m.reset();
  };
  while (lines.next(ln)) {
    split(ln, tok);
    if (tok.empty()) continue;
    const int line = lines.line();
    const std::string_view k = tok[0];
    auto bad = [&](const std::string& what) { return InvalidInput(file, line, what); };
    if (k == "solid") {
      if (st != Outside) throw bad("'solid' inside a solid");
      name = std::string(trim(trim(ln).substr(5)));
      m = std::make_unique<StlMerger>();
      st = InSolid;
    } else if (k == "facet") {
      if (st != InSolid) throw bad("'facet' outside a solid");
      if (tok.size() != 5 || tok[1] != "normal") throw bad("expected 'facet normal nx ny nz'");
      double d;
      for (int i = 2; i < 5; ++i)
        if (!to_double(tok[i], d)) throw bad("bad normal component " + quote(tok[i]));
      st = InFacet;
    } else if (k == "outer") {
      if (st != InFacet || tok.size() != 2 || tok[1] != "loop") throw bad("unexpected 'outer'");
      st = InLoop;
      nv = 0;
    } else if (k == "vertex") {
      if (st != InLoop) throw bad("'vertex' outside 'outer loop'");
      if (nv == 3) throw bad("more than 3 vertices in a facet");
      if (tok.size() != 4) throw bad("expected 'vertex x y z'");
      double c[3];
      for (int i = 0; i < 3; ++i)
        if (!to_double(tok[i + 1], c[i])) throw bad("bad vertex coordinate " + quote(tok[i + 1]));
      v[nv++] = {c[0], c[1], c[2]};
    } else if (k == "endloop") {
      if (st != InLoop) throw bad("unexpected 'endloop'");
      if (nv != 3) throw bad("facet with " + std::to_string(nv) + " vertices, expected 3");
      st = InFacet;
    } else if (k == "endfacet") {
      if (st != InFacet || nv != 3) throw bad("unexpected 'endfacet'");
      m->add(v[0], v[1], v[2]);
      nv = 0;
      st = InSolid;
    } else if (k == "endsolid") {
      if (st != InSolid) throw bad("unexpected 'endsolid'");
      finish();
      st = Outside;
    } else {
      throw bad("unknown STL keyword " + quote(k));
    }
  }
  if (st == InFacet || st == InLoop)
    throw InvalidInput(file, lines.line(), "file ends inside a facet", "the file is truncated");
  if (st == InSolid) finish();  // tolerate a missing 'endsolid'
  return out;
}

// ---------------------------------------------------------------- Kinney .mesh

std::vector<NamedMesh> read_kinney(const std::string& file, const std::string& text,
                                   const std::string& stem) {
  Soup s;
  s.objects.push_back({stem, {}});
  std::unordered_map<long long, std::uint32_t> ids;
  struct PendingFace { long long id[3]; int line; };
  std::vector<PendingFace> faces;
  Lines lines(text);
  std::string_view ln;
  std::vector<std::string_view> tok;
  while (lines.next(ln)) {
    split(ln, tok);
    if (tok.empty()) continue;
    const int line = lines.line();
    if (tok[0] == "Vertex") {
      long long id = 0;
      double c[3];
      if (tok.size() < 5 || !to_int(tok[1], id) || !to_double(tok[2], c[0]) ||
          !to_double(tok[3], c[1]) || !to_double(tok[4], c[2]))
        throw InvalidInput(file, line, "bad vertex line " + quote(ln), "write 'Vertex ID x y z'");
      if (!ids.emplace(id, static_cast<std::uint32_t>(s.verts.size())).second)
        throw InvalidInput(file, line, "vertex id " + std::to_string(id) + " defined twice");
      s.verts.push_back({c[0], c[1], c[2]});
    } else if (tok[0] == "Face") {
      PendingFace f{{0, 0, 0}, line};
      long long id;
      if (tok.size() < 5 || !to_int(tok[1], id) || !to_int(tok[2], f.id[0]) ||
          !to_int(tok[3], f.id[1]) || !to_int(tok[4], f.id[2]))
        throw InvalidInput(file, line, "bad face line " + quote(ln), "write 'Face ID a b c'");
      faces.push_back(f);
    } else {
      throw InvalidInput(file, line, "unexpected line " + quote(ln),
                         "a .mesh file holds only 'Vertex' and 'Face' lines");
    }
  }
  for (const auto& f : faces) {
    Tri t;
    for (int i = 0; i < 3; ++i) {
      auto it = ids.find(f.id[i]);
      if (it == ids.end())
        throw InvalidInput(file, f.line, "face names undefined vertex " + std::to_string(f.id[i]));
      t[i] = it->second;
    }
    s.objects[0].tris.push_back(t);
  }
  return build(s, stem);
}

// ---------------------------------------------------------------- writing helpers

using io::append_number;
using io::append_xyz;

template <class T>
void append_le(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  // std::memcpy gives host order; emit little endian regardless of the host.
  const std::uint16_t probe = 1;
  const bool host_little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
  if (!host_little) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}


std::string one_line(const std::string& s) {
  std::string r = s;
  for (char& c : r)
    if (c == '\n' || c == '\r') c = ' ';
  return r;
}

}  // namespace

std::vector<NamedMesh> read_meshes(const fs::path& path) {
  const std::string file = path.string();
  const std::string ext = lower(path.extension().string());
  if (ext == ".mdl") {
    std::vector<NamedMesh> out;
    for (MdlObject& o : read_mdl(path)) out.push_back({std::move(o.name), std::move(o.mesh)});
    return out;
  }
  const std::string text = io::read_file(path);
  const std::string stem = path.stem().string();
  if (ext == ".obj") return read_obj(file, text, stem);
  if (ext == ".off") return read_off(file, text, stem);
  if (ext == ".ply") return read_ply(file, text, stem);
  if (ext == ".stl") return read_stl(file, text, stem);
  if (ext == ".mesh") return read_kinney(file, text, stem);
  throw InvalidInput(file, 0, "unknown mesh format '" + ext + "'",
                     "use .obj, .off, .ply, .stl, .mesh or .mdl");
}

void write_obj(const std::vector<const NamedMesh*>& meshes, const fs::path& path) {
  std::string out = "# written by ultramesh\n";
  std::size_t base = 1;
  for (const NamedMesh* nm : meshes) {
    out += "o " + (nm->name.empty() ? std::string("object") : one_line(nm->name)) + "\n";
    for (const Vec3& p : nm->mesh.positions()) {
      out += "v ";
      append_xyz(out, p.x, p.y, p.z);
      out += '\n';
    }
    for (const auto& t : nm->mesh.triangles())
      out += "f " + std::to_string(t[0] + base) + " " + std::to_string(t[1] + base) + " " +
             std::to_string(t[2] + base) + "\n";
    base += nm->mesh.num_vertices();
  }
  io::write_file(path, out);
}

// One binary STL facet: unit normal, corners as floats, no attribute.
static void append_stl_facet(std::string& out, const std::vector<Vec3>& P, const SurfaceMesh::Triangle& t) {
  Vec3 n = cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
  const double l = norm(n);
  n = l > 0 ? (1.0 / l) * n : Vec3{0, 0, 0};
  for (double c : {n.x, n.y, n.z}) append_le(out, static_cast<float>(c));
  for (std::uint32_t i : t)
    for (double c : {P[i].x, P[i].y, P[i].z}) append_le(out, static_cast<float>(c));
  append_le(out, static_cast<std::uint16_t>(0));
}

void write_mesh_pieces(const std::string& name, const WeldedPieces& pieces, const fs::path& path,
                       const std::string& format) {
  if (format != "obj" && format != "off" && format != "ply" && format != "stl")
    throw InvalidInput("", 0, "'" + format + "' is not a format of one mesh per file", "obj, off, ply or stl");
  if (format == "ply" && pieces.vertices() > static_cast<std::size_t>(INT32_MAX))
    throw IoError(path.string() + ": too many vertices for PLY int indices");
  // The header: what the whole-mesh writers put before the vertices.
  std::string head;
  if (format == "obj") {
    head = "# written by ultramesh\no " + (name.empty() ? std::string("object") : one_line(name)) + "\n";
  } else if (format == "off") {
    head = "OFF\n" + std::to_string(pieces.vertices()) + " " + std::to_string(pieces.triangles()) + " 0\n";
  } else if (format == "ply") {
    head = "ply\nformat binary_little_endian 1.0\ncomment written by ultramesh";
    if (!name.empty()) head += ", object " + one_line(name);
    head += "\nelement vertex " + std::to_string(pieces.vertices()) +
            "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
            std::to_string(pieces.triangles()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  } else {
    head = "binary STL written by ultramesh";
    if (!name.empty()) head += ": " + one_line(name);
    head.resize(80, '\0');
    append_le(head, static_cast<std::uint32_t>(pieces.triangles()));
  }
  // Vertices go to the file, faces to a second one appended after them (STL has faces only).
  auto add_vertex = [&](std::string& v, const Vec3& q) {
    if (format == "obj") v += "v ";
    if (format == "ply") {
      append_le(v, q.x);
      append_le(v, q.y);
      append_le(v, q.z);
      return;
    }
    if (format == "stl") return;
    append_xyz(v, q.x, q.y, q.z);
    v += '\n';
  };
  auto add_face = [&](std::string& f, const WeldedPiece& p, const SurfaceMesh::Triangle& t) {
    const std::uint32_t a = p.global(t[0]), b = p.global(t[1]), c = p.global(t[2]);
    if (format == "obj") {
      f += "f " + std::to_string(a + 1) + " " + std::to_string(b + 1) + " " + std::to_string(c + 1) + "\n";
    } else if (format == "off") {
      f += "3 " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(c) + "\n";
    } else if (format == "ply") {
      f += static_cast<char>(3);
      for (std::uint32_t i : {a, b, c}) append_le(f, static_cast<std::int32_t>(i));
    } else {
      append_stl_facet(f, p.positions(), t);
    }
  };
  fs::path tmp = path, faces_tmp = path;
  tmp += ".partial";
  faces_tmp += ".faces.partial";
  auto remove_both = [&] {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    fs::remove(faces_tmp, ignored);
  };
  auto fail = [&](const std::string& what) {
    remove_both();
    throw IoError(path.string() + ": " + what);
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc), faces(faces_tmp, std::ios::binary | std::ios::trunc);
    if (!out || !faces) fail(std::string("cannot create the file (") + std::strerror(errno) + ")");
    out.write(head.data(), static_cast<std::streamsize>(head.size()));
    std::size_t face_bytes = 0;
    try {
      std::string v, f;
      for (std::size_t k = 0; k < pieces.count(); ++k) {
        const WeldedPiece p = pieces.piece(k);
        for (std::uint32_t i = 0; i < p.num_vertices(); ++i)
          if (!p.imported(i)) add_vertex(v, p.positions()[i]);
        for (const auto& t : p.triangles()) add_face(f, p, t);
        out.write(v.data(), static_cast<std::streamsize>(v.size()));
        faces.write(f.data(), static_cast<std::streamsize>(f.size()));
        face_bytes += f.size();
        v.clear();
        f.clear();
      }
    } catch (...) {  // a piece that cannot be read: nothing is left behind
      out.close();
      faces.close();
      remove_both();
      throw;
    }
    faces.close();
    if (!faces) fail("write failed (disk full?)");
    std::ifstream in(faces_tmp, std::ios::binary);
    if (face_bytes > 0) out << in.rdbuf();  // (inserting nothing would set failbit)
    out.close();
    if (!out) fail("write failed (disk full?)");
  }
  std::error_code ec;
  fs::remove(faces_tmp, ec);
  fs::rename(tmp, path, ec);
  if (ec) fail("cannot rename " + tmp.string() + " (" + ec.message() + ")");
}

void write_off(const NamedMesh& nm, const fs::path& path) {
  const SurfaceMesh& m = nm.mesh;
  std::string out = "OFF\n" + std::to_string(m.num_vertices()) + " " +
                    std::to_string(m.num_triangles()) + " 0\n";
  for (const Vec3& p : m.positions()) {
    append_xyz(out, p.x, p.y, p.z);
    out += '\n';
  }
  for (const auto& t : m.triangles())
    out += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
           "\n";
  io::write_file(path, out);
}

void write_ply(const NamedMesh& nm, const fs::path& path, const PlyFaceLabels* labels) {
  const SurfaceMesh& m = nm.mesh;
  if (labels && labels->values.size() != m.num_triangles())
    throw std::invalid_argument("write_ply: one label per triangle expected");
  if (m.num_vertices() > static_cast<std::size_t>(INT32_MAX))
    throw IoError(path.string() + ": too many vertices for PLY int indices");
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by ultramesh";
  if (!nm.name.empty()) out += ", object " + one_line(nm.name);
  out += "\nelement vertex " + std::to_string(m.num_vertices()) +
         "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
         std::to_string(m.num_triangles()) + "\nproperty list uchar int vertex_indices\n";
  if (labels) out += "property int " + labels->name + "\n";
  out += "end_header\n";
  out.reserve(out.size() + 24 * m.num_vertices() + 17 * m.num_triangles());
  for (const Vec3& p : m.positions()) {
    append_le(out, p.x);
    append_le(out, p.y);
    append_le(out, p.z);
  }
  for (std::size_t f = 0; f < m.num_triangles(); ++f) {
    out += static_cast<char>(3);
    for (std::uint32_t i : m.triangles()[f]) append_le(out, static_cast<std::int32_t>(i));
    if (labels) append_le(out, labels->values[f]);
  }
  io::write_file(path, out);
}

void write_stl(const NamedMesh& nm, const fs::path& path) {
  const SurfaceMesh& m = nm.mesh;
  if (m.num_triangles() > UINT32_MAX) throw IoError(path.string() + ": too many triangles for STL");
  std::string header = "binary STL written by ultramesh";
  if (!nm.name.empty()) header += ": " + one_line(nm.name);
  header.resize(80, '\0');
  std::string out = header;
  out.reserve(84 + 50 * m.num_triangles());
  append_le(out, static_cast<std::uint32_t>(m.num_triangles()));
  for (const auto& t : m.triangles()) append_stl_facet(out, m.positions(), t);
  io::write_file(path, out);
}

}  // namespace um
