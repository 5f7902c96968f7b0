// TrakEM2 project XML reader (formats.md §3).
//
// Pipeline: read the file (gunzip when it starts with the gzip magic bytes), convert
// ISO-8859-1 to UTF-8 when the declaration says so and the bytes are not UTF-8, run
// io::sanitize_xml, blank the internal DTD (keeping every newline so that offsets and line
// numbers stay those of the text parsed), parse with pugixml. Lines are always computed on
// that final text.
//
// Geometry: local px --transform matrix(a,b,c,d,e,f)--> world px (y down)
//           --x*pixelWidth, -y*pixelHeight, unit factor--> section coordinates (y up, microns).
// The y flip reverses orientation, so every closed ring is re-oriented from its computed
// nesting depth: outer (even depth) counter-clockwise, hole (odd depth) clockwise.
//
// Cubic Bezier segments (t2_profile, and any `C` in other paths) are sampled with 8 points per
// segment (t = 1/8 ... 8/8 after the segment's start point): enough for the smooth hand-drawn
// outlines TrakEM2 profiles are, while keeping point counts comparable to traced contours.
#include <pugixml.hpp>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/errors.h"
#include "io/readers.h"
#include "io/text_scan.h"

namespace um {
namespace {

namespace fs = std::filesystem;

constexpr int kBezierSamples = 8;  // points per cubic segment (see the file comment)

// ---------------------------------------------------------------------------------------------
// Text helpers

/// Line numbers by binary search over line starts (io::line_of_offset is linear per call, and
/// a project can hold hundreds of thousands of paths).
class LineIndex {
 public:
  explicit LineIndex(std::string_view text) {
    starts_.push_back(0);
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') starts_.push_back(i + 1);
  }
  int line(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    auto it = std::upper_bound(starts_.begin(), starts_.end(), static_cast<std::size_t>(offset));
    return static_cast<int>(it - starts_.begin());
  }

 private:
  std::vector<std::size_t> starts_;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

/// The whole file, inflated when it is gzip data (one or more concatenated members).
std::string read_project_bytes(const fs::path& path) {
  std::string raw = io::read_file(path);
  if (raw.size() < 2 || static_cast<unsigned char>(raw[0]) != 0x1f ||
      static_cast<unsigned char>(raw[1]) != 0x8b)
    return raw;
  std::string out;
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK)
    throw IoError(path.string() + ": cannot initialise zlib");
  zs.next_in = reinterpret_cast<Bytef*>(raw.data());
  zs.avail_in = static_cast<uInt>(std::min<std::size_t>(raw.size(), UINT32_MAX));
  std::vector<char> buf(1 << 16);
  int rc = Z_OK;
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*>(buf.data());
    zs.avail_out = static_cast<uInt>(buf.size());
    rc = inflate(&zs, Z_NO_FLUSH);
    out.append(buf.data(), buf.size() - zs.avail_out);
    if (rc == Z_STREAM_END) {
      // Another member may follow (gzip files may be concatenated).
      const std::size_t used = static_cast<std::size_t>(zs.next_in - reinterpret_cast<Bytef*>(raw.data()));
      if (used + 2 <= raw.size() && static_cast<unsigned char>(raw[used]) == 0x1f &&
          static_cast<unsigned char>(raw[used + 1]) == 0x8b) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (rc != Z_OK) {
      const std::string msg = zs.msg ? zs.msg : (rc == Z_BUF_ERROR ? "unexpected end of data" : "error " + std::to_string(rc));
      inflateEnd(&zs);
      throw InvalidInput(path.string(), 0, "the gzip data is truncated or corrupt (zlib: " + msg + ")",
                         "re-save the project in TrakEM2 or decompress it with gunzip to check it");
    }
    const std::size_t used_in = static_cast<std::size_t>(zs.next_in - reinterpret_cast<Bytef*>(raw.data()));
    if (zs.avail_in == 0 && used_in < raw.size()) {  // inputs over 4 GiB: feed the rest
      zs.avail_in = static_cast<uInt>(std::min<std::size_t>(raw.size() - used_in, UINT32_MAX));
      continue;
    }
    if (zs.avail_in == 0 && zs.avail_out != 0) {
      // Input exhausted before the end of the stream: truncated.
      inflateEnd(&zs);
      throw InvalidInput(path.string(), 0, "the gzip data is truncated (unexpected end of the compressed stream)",
                         "re-save the project in TrakEM2 or copy the file again");
    }
  }
  inflateEnd(&zs);
  return out;
}

bool is_valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int n = 0;
    if (c < 0x80) n = 0;
    else if ((c & 0xE0) == 0xC0 && c >= 0xC2) n = 1;
    else if ((c & 0xF0) == 0xE0) n = 2;
    else if ((c & 0xF8) == 0xF0 && c <= 0xF4) n = 3;
    else return false;
    if (i + n >= s.size()) return false;
    for (int k = 1; k <= n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return false;
    i += n + 1;
  }
  return true;
}

/// ISO-8859-1 -> UTF-8 when the declaration names a Latin-1 family encoding and the bytes are
/// not already UTF-8 (TrakEM2 declares ISO-8859-1 but often writes pure ASCII).
void to_utf8_if_latin1(std::string& text) {
  const std::string head = lower(std::string_view(text).substr(0, std::min<std::size_t>(text.size(), 200)));
  const std::size_t decl_end = head.find("?>");
  if (head.rfind("<?xml", 0) != 0 || decl_end == std::string::npos) return;
  const std::string decl = head.substr(0, decl_end);
  const bool latin1 = decl.find("iso-8859-1") != std::string::npos ||
                      decl.find("latin1") != std::string::npos ||
                      decl.find("latin-1") != std::string::npos ||
                      decl.find("windows-1252") != std::string::npos;
  if (!latin1 || is_valid_utf8(text)) return;
  std::string out;
  out.reserve(text.size() + text.size() / 16);
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c < 0x80) {
      out.push_back(ch);
    } else {
      out.push_back(static_cast<char>(0xC0 | (c >> 6)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
    }
  }
  text.swap(out);
}

/// Replaces the `<!DOCTYPE ... [ ... ] >` block by blanks, keeping newlines (offsets unchanged).
/// TrakEM2's DTD holds no `]` inside (its own DTDParser relies on that). A DOCTYPE that does not
/// close is left for pugixml to report.
void blank_doctype(std::string& text) {
  const std::size_t start = text.find("<!DOCTYPE");
  if (start == std::string::npos) return;
  // Only before the document element.
  const std::size_t first_elem = [&] {
    for (std::size_t i = text.find('<'); i != std::string::npos; i = text.find('<', i + 1))
      if (i + 1 < text.size() && text[i + 1] != '?' && text[i + 1] != '!') return i;
    return std::string::npos;
  }();
  if (first_elem != std::string::npos && first_elem < start) return;
  std::size_t end = std::string::npos;
  const std::size_t gt = text.find('>', start);
  const std::size_t br = text.find('[', start);
  if (br != std::string::npos && (gt == std::string::npos || br < gt)) {
    const std::size_t close = text.find(']', br);
    if (close == std::string::npos) return;
    end = text.find('>', close);
  } else {
    end = gt;
  }
  if (end == std::string::npos) return;
  for (std::size_t i = start; i <= end; ++i)
    if (text[i] != '\n' && text[i] != '\r') text[i] = ' ';
}

std::string decode_title(std::string s) {
  for (std::size_t p = s.find("^#^"); p != std::string::npos; p = s.find("^#^", p + 1))
    s.replace(p, 3, "\"");
  return s;
}

// ---------------------------------------------------------------------------------------------
// Geometry helpers

/// SVG/Java AffineTransform matrix(a,b,c,d,e,f): x' = a x + c y + e, y' = b x + d y + f.
struct Affine {
  double a = 1, b = 0, c = 0, d = 1, e = 0, f = 0;
  Vec2 apply(Vec2 p) const { return {a * p.x + c * p.y + e, b * p.x + d * p.y + f}; }
  bool is_translation_scale() const { return b == 0 && c == 0; }
};

bool parse_matrix(std::string_view s, Affine& m) {
  s = trim(s);
  if (s.empty()) { m = Affine{}; return true; }
  if (s.substr(0, 7) != "matrix(" || s.back() != ')') return false;
  s = s.substr(7, s.size() - 8);
  double v[6];
  for (int i = 0; i < 6; ++i) {
    const std::size_t comma = s.find(',');
    if ((comma == std::string_view::npos) != (i == 5)) return false;
    if (!io::parse_double(s.substr(0, comma), v[i])) return false;
    if (comma != std::string_view::npos) s.remove_prefix(comma + 1);
  }
  m = Affine{v[0], v[1], v[2], v[3], v[4], v[5]};
  return true;
}

struct Segment {
  bool cubic = false;
  Vec2 c1, c2, p;
};
struct Subpath {
  Vec2 start;
  std::vector<Segment> segments;
  bool closed = false;
};

/// Parses SVG-like path data with absolute M, L, C and Z (TrakEM2 writes only those). Numbers may
/// be separated by blanks or commas; a command's arguments may repeat (implicit repetition).
/// On failure returns false with `error` describing the problem.
bool parse_path(std::string_view d, std::vector<Subpath>& out, std::string& error) {
  struct Tok {
    char cmd;  // 0 = number
    double v;
    std::size_t at;
  };
  std::vector<Tok> toks;
  const char* base = d.data();
  std::size_t i = 0;
  while (i < d.size()) {
    const char ch = d[i];
    if (std::isspace(static_cast<unsigned char>(ch)) || ch == ',') { ++i; continue; }
    if (std::isalpha(static_cast<unsigned char>(ch))) {
      if (std::strchr("MLCZz", ch) == nullptr) {
        error = std::string("unsupported path command '") + ch + "' at character " + std::to_string(i + 1);
        return false;
      }
      toks.push_back({ch, 0, i});
      ++i;
      continue;
    }
    if ((ch >= '0' && ch <= '9') || ch == '-' || ch == '+' || ch == '.') {
      std::size_t j = i + (ch == '+' ? 1 : 0);
      double v = 0;
      auto res = std::from_chars(base + j, base + d.size(), v);
      const std::size_t stop = static_cast<std::size_t>(res.ptr - base);
      const bool glued = stop < d.size() && !std::isspace(static_cast<unsigned char>(d[stop])) &&
                         d[stop] != ',' && d[stop] != '-' && d[stop] != '+' &&
                         std::strchr("MLCZz", d[stop]) == nullptr;
      if (res.ec != std::errc() || !std::isfinite(v) || glued) {
        std::size_t e = i;
        while (e < d.size() && !std::isspace(static_cast<unsigned char>(d[e])) && d[e] != ',') ++e;
        error = "malformed number '" + std::string(d.substr(i, std::min<std::size_t>(e - i, 24))) +
                "' at character " + std::to_string(i + 1);
        return false;
      }
      toks.push_back({0, v, i});
      i = stop;
      continue;
    }
    error = std::string("unexpected character '") + ch + "' at character " + std::to_string(i + 1);
    return false;
  }

  out.clear();
  Subpath cur;
  bool have_current = false;  // a subpath is being drawn
  bool have_point = false;    // a current point exists (after M, or after Z: the subpath start)
  Vec2 last_start;
  char cmd = 0;
  std::size_t k = 0;
  auto need = [&](std::size_t n, const char* what) -> bool {
    for (std::size_t q = 0; q < n; ++q)
      if (k + q >= toks.size() || toks[k + q].cmd != 0) {
        error = std::string("'") + what + "' needs " + std::to_string(n) + " numbers (at character " +
                std::to_string((k + q < toks.size() ? toks[k + q].at : d.size()) + 1) + ")";
        return false;
      }
    return true;
  };
  while (k < toks.size()) {
    if (toks[k].cmd != 0) {
      cmd = toks[k].cmd;
      ++k;
      if (cmd == 'Z' || cmd == 'z') {
        if (!have_current) {
          if (!have_point) { error = "'z' before any 'M'"; return false; }
          continue;  // "z z": nothing to close
        }
        cur.closed = true;
        out.push_back(std::move(cur));
        cur = Subpath{};
        have_current = false;
        cmd = 0;
        continue;
      }
      if (k >= toks.size() || toks[k].cmd != 0) {
        error = std::string("'") + cmd + "' without coordinates";
        return false;
      }
    } else if (cmd == 0) {
      error = "numbers without a command at character " + std::to_string(toks[k].at + 1);
      return false;
    }
    if (cmd == 'M') {
      if (!need(2, "M")) return false;
      if (have_current) out.push_back(std::move(cur));
      cur = Subpath{};
      cur.start = {toks[k].v, toks[k + 1].v};
      last_start = cur.start;
      have_current = have_point = true;
      k += 2;
      cmd = 'L';  // implicit lineto after moveto
    } else {
      if (!have_point) { error = std::string("'") + cmd + "' before any 'M'"; return false; }
      if (!have_current) {  // drawing after 'z' continues from the closed subpath's start
        cur = Subpath{};
        cur.start = last_start;
        have_current = true;
      }
      Segment s;
      if (cmd == 'L') {
        if (!need(2, "L")) return false;
        s.p = {toks[k].v, toks[k + 1].v};
        k += 2;
      } else {  // 'C'
        if (!need(6, "C")) return false;
        s.cubic = true;
        s.c1 = {toks[k].v, toks[k + 1].v};
        s.c2 = {toks[k + 2].v, toks[k + 3].v};
        s.p = {toks[k + 4].v, toks[k + 5].v};
        k += 6;
      }
      cur.segments.push_back(s);
    }
  }
  if (have_current) out.push_back(std::move(cur));
  return true;
}

std::vector<Vec2> flatten(const Subpath& sp) {
  std::vector<Vec2> pts{sp.start};
  Vec2 p0 = sp.start;
  for (const Segment& s : sp.segments) {
    if (!s.cubic) {
      pts.push_back(s.p);
    } else {
      for (int k = 1; k <= kBezierSamples; ++k) {
        const double t = static_cast<double>(k) / kBezierSamples, u = 1 - t;
        const double w0 = u * u * u, w1 = 3 * u * u * t, w2 = 3 * u * t * t, w3 = t * t * t;
        pts.push_back(k == kBezierSamples ? s.p
                                          : Vec2{w0 * p0.x + w1 * s.c1.x + w2 * s.c2.x + w3 * s.p.x,
                                                 w0 * p0.y + w1 * s.c1.y + w2 * s.c2.y + w3 * s.p.y});
      }
    }
    p0 = s.p;
  }
  return pts;
}

/// Removes consecutive duplicates and, for rings, a closing point equal to the first.
void clean_points(std::vector<Vec2>& pts, bool ring) {
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (ring) while (pts.size() > 1 && pts.back() == pts.front()) pts.pop_back();
}

bool on_segment(Vec2 p, Vec2 a, Vec2 b, double eps) {
  const double cr = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  if (std::fabs(cr) > eps * std::max(len, 1e-300)) return false;
  return p.x >= std::min(a.x, b.x) - eps && p.x <= std::max(a.x, b.x) + eps &&
         p.y >= std::min(a.y, b.y) - eps && p.y <= std::max(a.y, b.y) + eps;
}

bool on_boundary(Vec2 p, const std::vector<Vec2>& ring, double eps) {
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if (on_segment(p, ring[j], ring[i], eps)) return true;
  return false;
}

bool inside(Vec2 p, const std::vector<Vec2>& ring) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2 a = ring[i], b = ring[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) in = !in;
    }
  }
  return in;
}

bool parse_color(std::string_view hex, Color& c) {
  hex = trim(hex);
  if (hex.size() != 7 || hex[0] != '#') return false;
  unsigned v = 0;
  auto res = std::from_chars(hex.data() + 1, hex.data() + 7, v, 16);
  if (res.ec != std::errc() || res.ptr != hex.data() + 7) return false;
  c = Color{((v >> 16) & 0xFF) / 255.0f, ((v >> 8) & 0xFF) / 255.0f, (v & 0xFF) / 255.0f};
  return true;
}

/// Colours from `style` ("stroke:#rrggbb;fill:#rrggbb;..."). A missing one takes the other's.
void parse_style(std::string_view style, Color& border, Color& fill) {
  bool has_stroke = false, has_fill = false;
  Color s = border, f = fill;
  while (!style.empty()) {
    const std::size_t semi = style.find(';');
    std::string_view item = style.substr(0, semi);
    style = semi == std::string_view::npos ? std::string_view{} : style.substr(semi + 1);
    const std::size_t colon = item.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string key = lower(trim(item.substr(0, colon)));
    const std::string_view val = item.substr(colon + 1);
    if (key == "stroke") has_stroke = parse_color(val, s) || has_stroke;
    else if (key == "fill") has_fill = parse_color(val, f) || has_fill;
  }
  if (has_stroke && !has_fill) f = s;
  if (has_fill && !has_stroke) s = f;
  if (has_stroke || has_fill) { border = s; fill = f; }
}

// ---------------------------------------------------------------------------------------------
// The reader

struct Displayable {
  std::string kind;   // "t2_area_list", ...
  std::string title;  // decoded
  std::string oid;
  int line = 0;
  Affine local_to_world;
  Color border{1, 0, 1}, fill{1, 0, 1};
  bool hidden = false;
  std::string label() const {
    return kind + " '" + title + "' (oid " + (oid.empty() ? "?" : oid) + ")";
  }
};

struct Ring {
  std::vector<Vec2> local;  // px in the displayable's frame
  std::vector<Vec2> out;    // section coordinates
  int line = 0;
  Box2 box;
};

class Reader {
 public:
  Reader(const fs::path& path, Progress& progress) : path_(path), file_(path.string()), progress_(progress) {}

  Series run();

 private:
  int line(const pugi::xml_node& n) const { return lines_ ? lines_->line(n.offset_debug()) : 0; }
  void skip(int line, std::string item, std::string reason) {
    series_.skipped.push_back({file_, line, std::move(item), std::move(reason)});
  }
  [[noreturn]] void fail(int line, const std::string& what, const std::string& todo = {}) const {
    throw InvalidInput(file_, line, what, todo);
  }
  std::string at(int line) const { return file_ + (line > 0 ? ":" + std::to_string(line) : std::string()); }

  void read_calibration(const pugi::xml_node& ls);
  void read_layers(const pugi::xml_node& ls);
  bool read_displayable_header(const pugi::xml_node& n, Displayable& d);
  Vec2 to_section(const Displayable& d, Vec2 local) const {
    const Vec2 w = d.local_to_world.apply(local);
    return {w.x * sx_, 0.0 - w.y * sy_};  // 0.0 - : no negative zero
  }
  SectionTransform stored_transform(const Displayable& d) const;

  void read_zdisplayable(const pugi::xml_node& n);
  void read_layer_contents(const pugi::xml_node& layer, std::size_t section);
  void read_area_list(const pugi::xml_node& n);
  void read_tree(const pugi::xml_node& n);
  void read_line3d(const pugi::xml_node& n);
  void read_profile(const pugi::xml_node& n, std::size_t section);
  void read_patch(const pugi::xml_node& n, std::size_t section);
  /// One area (all t2_path children of `area`) of displayable `d` on section `section`.
  void read_area(const pugi::xml_node& area, const Displayable& d, std::size_t section);
  void tick() {
    progress_.throw_if_cancelled();
    ++done_;
    if (total_ > 0) progress_.advance(static_cast<double>(done_) / static_cast<double>(total_));
  }

  fs::path path_;
  std::string file_;
  Progress& progress_;
  std::string text_;
  std::unique_ptr<LineIndex> lines_;
  Series series_;
  double sx_ = 1, sy_ = 1, unit_factor_ = 1;
  std::unordered_map<std::string, std::size_t> layer_section_;  // layer oid -> section position
  std::vector<pugi::xml_node> layer_nodes_;                     // by section position
  std::size_t total_ = 0, done_ = 0;
  std::size_t patches_not_kept_ = 0;
  std::string first_patch_not_kept_;
  std::map<std::string, std::vector<std::string>> area_titles_;  // title -> oids
};

Series Reader::run() {
  progress_.begin_stage("Reading TrakEM2 project");
  text_ = read_project_bytes(path_);
  to_utf8_if_latin1(text_);
  const std::size_t fixed = io::sanitize_xml(text_);
  blank_doctype(text_);
  progress_.throw_if_cancelled();

  pugi::xml_document doc;
  const pugi::xml_parse_result res =
      doc.load_buffer(text_.data(), text_.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!res) {
    fail(io::line_of_offset(text_, static_cast<std::size_t>(std::max<std::ptrdiff_t>(res.offset, 0))),
         std::string("XML parse error: ") + res.description(),
         "the file may be truncated or damaged; re-save the project in TrakEM2");
  }
  lines_ = std::make_unique<LineIndex>(text_);

  series_.name = path_.stem().string();
  if (path_.extension() == ".gz") series_.name = fs::path(series_.name).stem().string();
  series_.source_path = path_.string();
  series_.format = "trakem2";
  if (fixed > 0)
    series_.warnings.push_back(file_ + ": replaced " + std::to_string(fixed) +
                               " control characters or bare '&' so that the XML parses");

  const pugi::xml_node root = doc.document_element();
  if (!root || std::string_view(root.name()) != "trakem2")
    fail(root ? line(root) : 0,
         std::string("not a TrakEM2 project: the root element is <") + (root ? root.name() : "") +
             ">, not <trakem2>",
         "open a project XML saved by TrakEM2 (File > Save)");
  pugi::xml_node ls;
  for (pugi::xml_node c : root.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view name = c.name();
    if (name == "t2_layer_set") {
      if (!ls) ls = c;
      else skip(line(c), "t2_layer_set (oid " + std::string(c.attribute("oid").value()) + ")",
                "a second top-level layer set; only the first is read");
    }
  }
  if (!ls)
    fail(line(root), "not a TrakEM2 project: <trakem2> holds no <t2_layer_set>",
         "open a project XML saved by TrakEM2 (File > Save)");

  // Count the work for progress: layer-set children plus layer children.
  for (pugi::xml_node c : ls.children()) {
    ++total_;
    if (std::string_view(c.name()) == "t2_layer")
      total_ += static_cast<std::size_t>(std::distance(c.children().begin(), c.children().end()));
  }

  read_calibration(ls);
  read_layers(ls);

  // Second pass: ZDisplayables (they reference layers that appear after them), then layers.
  for (pugi::xml_node c : ls.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view name = c.name();
    if (name == "t2_layer") continue;
    read_zdisplayable(c);
    tick();
  }
  for (std::size_t s = 0; s < layer_nodes_.size(); ++s) {
    read_layer_contents(layer_nodes_[s], s);
    tick();
  }

  if (patches_not_kept_ > 0)
    series_.warnings.push_back(
        file_ + ": " + std::to_string(patches_not_kept_) +
        " image patch(es) have rotated, sheared or non-linear transforms that are not representable; "
        "their images are listed with identity transforms (first: " + first_patch_not_kept_ + ")");
  for (const auto& [title, oids] : area_titles_) {
    if (oids.size() < 2) continue;
    std::string list;
    for (std::size_t i = 0; i < oids.size() && i < 5; ++i) list += (i ? ", " : "") + oids[i];
    if (oids.size() > 5) list += ", ...";
    series_.warnings.push_back(file_ + ": " + std::to_string(oids.size()) + " area lists share the title '" +
                               title + "' (oids " + list + "); their contours form one object");
  }
  if (series_.sections.empty()) series_.warnings.push_back(file_ + ": the project has no layers");
  else series_.default_thickness = series_.sections.front().thickness;
  progress_.advance(1.0);
  return std::move(series_);
}

void Reader::read_calibration(const pugi::xml_node& ls) {
  const pugi::xml_node cal = ls.child("t2_calibration");
  double pw = 1, ph = 1;
  std::string unit = "pixel";
  if (!cal) {
    series_.warnings.push_back(at(line(ls)) + ": no t2_calibration; coordinates kept in pixels");
  } else {
    auto num = [&](const char* name, double& v) {
      const pugi::xml_attribute a = cal.attribute(name);
      if (!a) return;
      double x = 0;
      if (!io::parse_double(a.value(), x) || !(x > 0)) {
        series_.warnings.push_back(at(line(cal)) + ": t2_calibration " + name + "=\"" + a.value() +
                                   "\" is not a positive number; 1 used");
        return;
      }
      v = x;
    };
    num("pixelWidth", pw);
    ph = pw;
    if (cal.attribute("pixelHeight")) num("pixelHeight", ph);
    const std::string u(trim(cal.attribute("unit").value()));
    if (!u.empty()) unit = u;
  }
  const std::string lu = lower(unit);
  double f = 0;
  if (lu == "nm" || lu == "nanometer" || lu == "nanometers" || lu == "nanometre" || lu == "nanometres")
    f = 0.001;
  else if (lu == "micron" || lu == "microns" || lu == "um" || lu == "\xC2\xB5m" || lu == "\xCE\xBCm" ||
           lu == "micrometer" || lu == "micrometers" || lu == "micrometre" || lu == "micrometres")
    f = 1;
  else if (lu == "mm" || lu == "millimeter" || lu == "millimeters" || lu == "millimetre" || lu == "millimetres")
    f = 1000;
  if (f > 0) {
    unit_factor_ = f;
    series_.units = "microns";
  } else {
    unit_factor_ = 1;
    series_.units = unit;
    series_.warnings.push_back(at(cal ? line(cal) : line(ls)) + ": calibration unit '" + unit +
                               "' is not a known length unit; coordinates kept in '" + unit + "'");
  }
  sx_ = pw * unit_factor_;
  sy_ = ph * unit_factor_;
  series_.z_rule = "z = t2_layer z \xC3\x97 pixelWidth (TrakEM2's calibrated z, not pixelDepth), thickness = "
                   "t2_layer thickness \xC3\x97 pixelWidth, in " + series_.units;
}

void Reader::read_layers(const pugi::xml_node& ls) {
  struct Rec {
    pugi::xml_node node;
    std::string oid;
    double z, thickness;
  };
  std::vector<Rec> recs;
  for (pugi::xml_node c : ls.children("t2_layer")) {
    progress_.throw_if_cancelled();
    const int ln = line(c);
    const std::string oid(trim(c.attribute("oid").value()));
    double z = 0, th = 0;
    const pugi::xml_attribute za = c.attribute("z");
    if (!za || !io::parse_double(za.value(), z))
      fail(ln, "t2_layer (oid " + (oid.empty() ? std::string("?") : oid) + ") has " +
                   (za ? "a malformed z=\"" + std::string(za.value()) + "\"" : std::string("no z")),
           "every layer needs a numeric z");
    const pugi::xml_attribute ta = c.attribute("thickness");
    if (!ta) {
      th = 1;
      series_.warnings.push_back(at(ln) + ": t2_layer (oid " + oid + ") has no thickness; 1 px used");
    } else if (!io::parse_double(ta.value(), th) || th < 0) {
      fail(ln, "t2_layer (oid " + oid + ") has a malformed thickness=\"" + std::string(ta.value()) + "\"",
           "the thickness must be a non-negative number");
    }
    if (oid.empty())
      series_.warnings.push_back(at(ln) + ": t2_layer without oid; nothing can refer to it");
    recs.push_back({c, oid, z, th});
  }
  std::stable_sort(recs.begin(), recs.end(), [](const Rec& a, const Rec& b) { return a.z < b.z; });
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Rec& r = recs[i];
    if (!r.oid.empty() && !layer_section_.emplace(r.oid, i).second)
      fail(line(r.node), "two t2_layer elements have oid " + r.oid, "layer oids must be unique");
    Section s;
    s.index = static_cast<int>(i);
    s.z = r.z * sx_;
    s.thickness = r.thickness * sx_;
    s.source_file = path_.filename().string();
    series_.sections.push_back(std::move(s));
    layer_nodes_.push_back(r.node);
    tick();
  }
}

bool Reader::read_displayable_header(const pugi::xml_node& n, Displayable& d) {
  d.kind = n.name();
  d.line = line(n);
  d.oid = std::string(trim(n.attribute("oid").value()));
  d.title = decode_title(n.attribute("title").value());
  d.hidden = std::string_view(n.attribute("visible").value()) == "false";
  parse_style(n.attribute("style").value(), d.border, d.fill);
  if (!parse_matrix(n.attribute("transform").value(), d.local_to_world)) {
    skip(d.line, d.label(), "malformed transform=\"" + std::string(n.attribute("transform").value()) +
                                "\" (expected matrix(a,b,c,d,e,f))");
    return false;
  }
  return true;
}

SectionTransform Reader::stored_transform(const Displayable& d) const {
  // section = S (A local + t), S = diag(sx, -sy); stored (local) = inverse of that.
  const Affine& m = d.local_to_world;
  try {
    return inverse_affine(SectionTransform::affine(sx_ * m.e, sx_ * m.a, sx_ * m.c, -sy_ * m.f, -sy_ * m.b,
                                                   -sy_ * m.d));
  } catch (const std::exception&) {
    return SectionTransform::identity();
  }
}

std::string object_name(const Displayable& d) {
  if (!d.title.empty()) return d.title;
  std::string k = d.kind.rfind("t2_", 0) == 0 ? d.kind.substr(3) : d.kind;
  return k + "_" + (d.oid.empty() ? "unnamed" : d.oid);
}

void Reader::read_zdisplayable(const pugi::xml_node& n) {
  const std::string_view name = n.name();
  if (n.type() != pugi::node_element) return;
  if (name == "t2_calibration" || name == "t2_prop" || name == "t2_linked_prop" || name == "t2_annot") return;
  if (name == "t2_area_list") return read_area_list(n);
  if (name == "t2_treeline" || name == "t2_areatree") return read_tree(n);
  if (name == "t2_polyline" || name == "t2_pipe") return read_line3d(n);
  const std::string item = std::string(name) + " '" + decode_title(n.attribute("title").value()) + "' (oid " +
                           n.attribute("oid").value() + ")";
  if (name == "t2_connector") skip(line(n), item, "connector (link between objects), not a contour");
  else if (name == "t2_ball") skip(line(n), item, "balls (spheres) are not contours");
  else if (name == "t2_dissector") skip(line(n), item, "dissector counting marks are not contours");
  else if (name == "t2_stack") skip(line(n), item, "image stacks are not read");
  else if (name == "t2_label") skip(line(n), item, "text label");
  else skip(line(n), std::string("<") + std::string(name) + ">", "unknown element in t2_layer_set");
}

void Reader::read_area_list(const pugi::xml_node& n) {
  Displayable d;
  if (!read_displayable_header(n, d)) return;
  area_titles_[object_name(d)].push_back(d.oid.empty() ? "?" : d.oid);
  for (pugi::xml_node area : n.children()) {
    progress_.throw_if_cancelled();
    if (area.type() != pugi::node_element) continue;
    if (std::string_view(area.name()) != "t2_area") continue;  // t2_prop, t2_annot, ...
    const std::string lid(trim(area.attribute("layer_id").value()));
    const auto it = layer_section_.find(lid);
    if (it == layer_section_.end()) {
      skip(line(area), "t2_area of " + d.label(),
           lid.empty() ? "no layer_id attribute"
                       : "layer_id " + lid + " is not the oid of any t2_layer of this project");
      continue;
    }
    read_area(area, d, it->second);
  }
}

void Reader::read_area(const pugi::xml_node& area, const Displayable& d, std::size_t section) {
  std::vector<Ring> rings;
  std::vector<Subpath> subs;
  std::string err;
  for (pugi::xml_node p : area.children("t2_path")) {
    const int ln = line(p);
    const pugi::xml_attribute da = p.attribute("d");
    if (!da) { skip(ln, "t2_path of " + d.label(), "no d attribute"); continue; }
    if (!parse_path(da.value(), subs, err)) {
      skip(ln, "t2_path of " + d.label(), "malformed path data: " + err);
      continue;
    }
    for (const Subpath& sp : subs) {
      if (!sp.closed) {
        skip(ln, "t2_path of " + d.label(), "a subpath does not end in 'z' (TrakEM2 requires closed area paths)");
        continue;
      }
      Ring r;
      r.local = flatten(sp);
      clean_points(r.local, true);
      if (r.local.size() < 3) {
        skip(ln, "t2_path of " + d.label(),
             "ring with " + std::to_string(r.local.size()) + " distinct point(s); at least 3 are needed");
        continue;
      }
      if (signed_area(r.local) == 0) {
        skip(ln, "t2_path of " + d.label(), "ring of zero area (collinear points)");
        continue;
      }
      r.line = ln;
      r.box = bounding_box(r.local);
      rings.push_back(std::move(r));
    }
  }
  // Even-odd nesting among the rings of this area (nesting is affine-invariant: use local px).
  std::vector<int> depth(rings.size(), 0);
  for (std::size_t i = 0; i < rings.size(); ++i) {
    if ((i & 63) == 0) progress_.throw_if_cancelled();
    for (std::size_t j = 0; j < rings.size(); ++j) {
      if (i == j) continue;
      const Ring& o = rings[j];
      const Box2& b = rings[i].box;
      if (b.lo.x < o.box.lo.x || b.hi.x > o.box.hi.x || b.lo.y < o.box.lo.y || b.hi.y > o.box.hi.y) continue;
      const double eps = 1e-9 * std::max({1.0, o.box.hi.x - o.box.lo.x, o.box.hi.y - o.box.lo.y});
      for (const Vec2& v : rings[i].local) {
        if (on_boundary(v, o.local, eps)) continue;
        if (inside(v, o.local)) ++depth[i];
        break;
      }
    }
  }
  const SectionTransform tf = stored_transform(d);
  for (std::size_t i = 0; i < rings.size(); ++i) {
    Ring& r = rings[i];
    Contour c;
    c.name = object_name(d);
    c.closed = true;
    c.points.reserve(r.local.size());
    for (const Vec2& v : r.local) c.points.push_back(to_section(d, v));
    const double a = signed_area(c.points);
    const bool hole = depth[i] % 2 == 1;
    if ((hole && a > 0) || (!hole && a < 0)) {
      std::reverse(c.points.begin(), c.points.end());
      std::reverse(r.local.begin(), r.local.end());
    }
    c.stored_points = std::move(r.local);
    c.transform = tf;
    c.border = d.border;
    c.fill = d.fill;
    c.hidden = d.hidden;
    c.comment = d.kind + " oid " + d.oid;
    c.source_line = r.line;
    series_.sections[section].contours.push_back(std::move(c));
  }
}

void Reader::read_tree(const pugi::xml_node& n) {
  Displayable d;
  const bool header_ok = read_displayable_header(n, d);
  const bool areatree = d.kind == "t2_areatree";
  // Iterative walk: trees can be thousands of nodes deep.
  std::size_t nodes = 0;
  std::vector<pugi::xml_node> stack;
  for (pugi::xml_node c : n.children("t2_node")) stack.push_back(c);
  while (!stack.empty()) {
    const pugi::xml_node node = stack.back();
    stack.pop_back();
    ++nodes;
    if ((nodes & 1023) == 0) progress_.throw_if_cancelled();
    for (pugi::xml_node c : node.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string_view cn = c.name();
      if (cn == "t2_node") {
        stack.push_back(c);
      } else if (cn == "t2_area" && areatree && header_ok) {
        const std::string lid(trim(node.attribute("lid").value()));
        const auto it = layer_section_.find(lid);
        if (it == layer_section_.end()) {
          skip(line(c), "t2_area of a node of " + d.label(),
               lid.empty() ? "the node has no lid attribute"
                           : "node lid " + lid + " is not the oid of any t2_layer of this project");
          continue;
        }
        read_area(c, d, it->second);
      }
    }
  }
  const std::string type = areatree ? "areatree" : "treeline";
  skip(d.line, d.kind + " '" + d.title + "' (oid " + (d.oid.empty() ? "?" : d.oid) + ", " + std::to_string(nodes) +
                   " nodes)",
       "3-D skeleton (" + type + "), kept for cable export in a later release");
}

void Reader::read_line3d(const pugi::xml_node& n) {
  Displayable d;
  d.kind = n.name();
  d.oid = std::string(trim(n.attribute("oid").value()));
  d.title = decode_title(n.attribute("title").value());
  const std::string_view ids = trim(n.attribute("layer_ids").value());
  std::size_t points = ids.empty() ? 0 : 1 + static_cast<std::size_t>(std::count(ids.begin(), ids.end(), ','));
  const std::string type = d.kind == "t2_pipe" ? "pipe" : "polyline";
  skip(line(n), d.kind + " '" + d.title + "' (oid " + (d.oid.empty() ? "?" : d.oid) + ", " + std::to_string(points) +
                    " points)",
       "3-D skeleton (" + type + "), kept for cable export in a later release");
}

void Reader::read_layer_contents(const pugi::xml_node& layer, std::size_t section) {
  const std::string layer_oid = layer.attribute("oid").value();
  for (pugi::xml_node c : layer.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view name = c.name();
    if (name == "t2_patch") read_patch(c, section);
    else if (name == "t2_profile") read_profile(c, section);
    else if (name == "t2_prop" || name == "t2_linked_prop" || name == "t2_annot") { /* metadata */ }
    else if (name == "t2_layer_set")
      skip(line(c), "nested t2_layer_set '" + decode_title(c.attribute("title").value()) + "' (oid " +
                        c.attribute("oid").value() + ") in layer oid " + layer_oid,
           "nested layer sets are not read");
    else if (name == "t2_label")
      skip(line(c), "t2_label '" + decode_title(c.attribute("title").value()) + "' (oid " +
                        c.attribute("oid").value() + ")", "text label");
    else
      skip(line(c), std::string("<") + std::string(name) + "> in layer oid " + layer_oid,
           "unknown element in t2_layer");
    tick();
  }
}

void Reader::read_profile(const pugi::xml_node& n, std::size_t section) {
  Displayable d;
  if (!read_displayable_header(n, d)) return;
  const pugi::xml_attribute da = n.attribute("d");
  if (!da) { skip(d.line, d.label(), "no d attribute"); return; }
  std::vector<Subpath> subs;
  std::string err;
  if (!parse_path(da.value(), subs, err)) {
    skip(d.line, d.label(), "malformed path data: " + err);
    return;
  }
  const SectionTransform tf = stored_transform(d);
  for (const Subpath& sp : subs) {
    std::vector<Vec2> local = flatten(sp);
    clean_points(local, sp.closed);
    const std::size_t need = sp.closed ? 3 : 2;
    if (local.size() < need) {
      skip(d.line, d.label(), std::string(sp.closed ? "closed" : "open") + " outline with " +
                                  std::to_string(local.size()) + " distinct point(s); at least " +
                                  std::to_string(need) + " are needed");
      continue;
    }
    Contour c;
    c.name = object_name(d);
    c.closed = sp.closed;
    for (const Vec2& v : local) c.points.push_back(to_section(d, v));
    if (sp.closed) {
      const double a = signed_area(c.points);
      if (a == 0) { skip(d.line, d.label(), "closed outline of zero area"); continue; }
      if (a < 0) std::reverse(c.points.begin(), c.points.end());  // a profile is a filled region
    }
    c.transform = tf;  // stored_points left empty: the points are sampled from Bezier curves
    c.border = d.border;
    c.fill = d.fill;
    c.hidden = d.hidden;
    c.comment = d.kind + " oid " + d.oid;
    c.source_line = d.line;
    series_.sections[section].contours.push_back(std::move(c));
  }
}

void Reader::read_patch(const pugi::xml_node& n, std::size_t section) {
  const int ln = line(n);
  const std::string oid = n.attribute("oid").value();
  const std::string fp(trim(n.attribute("file_path").value()));
  if (fp.empty()) {
    skip(ln, "t2_patch (oid " + oid + ")", "no file_path attribute");
    return;
  }
  fs::path p(fp);
  if (p.is_relative()) p = path_.parent_path() / p;
  SectionImage img;
  img.src = p.lexically_normal().generic_string();
  img.mag = sx_;
  series_.sections[section].images.push_back(std::move(img));
  Affine m;
  const bool ok = parse_matrix(n.attribute("transform").value(), m);
  const bool nonlinear = n.child("ict_transform") || n.child("ict_transform_list");
  if (!ok || !m.is_translation_scale() || nonlinear) {
    if (patches_not_kept_++ == 0) first_patch_not_kept_ = "oid " + oid + ", line " + std::to_string(ln);
  }
}

}  // namespace

Series read_trakem2(const std::filesystem::path& xml, Progress& progress) {
  Reader reader(xml, progress);
  return reader.run();
}

}  // namespace um
