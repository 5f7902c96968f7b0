#include "io/mdl_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <deque>
#include <string_view>
#include <set>
#include <stdexcept>

#include "core/errors.h"
#include "io/text_scan.h"

namespace um {
namespace {

namespace fs = std::filesystem;

// The reserved words of MCell 3's lexer (mdllex.l): a name spelled like one of them is not an
// identifier there. "Scene" is not a keyword but the world object our files instantiate.
const char* const kReserved[] = {
    "ABS", "ABSORPTIVE", "ACCURATE_3D_REACTIONS", "ACOS", "ALL_CROSSINGS", "ALL_DATA", "ALL_ELEMENTS",
    "ALL_ENCLOSED", "ALL_EVENTS", "ALL_HITS", "ALL_ITERATIONS", "ALL_MESHES", "ALL_MOLECULES", "ALL_TIMES",
    "AREA_OCCUPIED", "ASCII", "ASIN", "ASPECT_RATIO", "ATAN", "BACK", "BACK_CROSSINGS", "BACK_HITS",
    "BINDING_POLE", "BOTH_POLES", "BOTTOM", "BOX", "CEIL", "CENTER_MOLECULES_ON_GRID", "CHARGE",
    "CHECKPOINT_INFILE", "CHECKPOINT_ITERATIONS", "CHECKPOINT_OUTFILE", "COLOR", "COLOR_EFFECTOR", "COLOR_SIDE",
    "COMPARTMENT", "CONCENTRATION", "CORNERS", "COS", "COUNT", "CUBIC", "CUBIC_RELEASE_SITE",
    "CUMULATE_FOR_EACH_TIME_STEP", "CUSTOM_RK", "CUSTOM_SPACE_STEP", "CUSTOM_TIME_STEP", "DEFINE",
    "DEFINE_EFFECTOR_SITE_POSITIONS", "DEFINE_MOLECULE", "DEFINE_MOLECULES", "DEFINE_REACTIONS",
    "DEFINE_RELEASE_PATTERN", "DEFINE_SURFACE_CLASS", "DEFINE_SURFACE_CLASSES", "DEFINE_SURFACE_REGIONS",
    "DELAY", "DENSITY", "DIFFUSION_CONSTANT", "DIFFUSION_CONSTANT_2D", "DIFFUSION_CONSTANT_3D", "DREAMM_V3",
    "DX", "D_2D", "D_3D", "EFFECTOR", "EFFECTOR_GRID_DENSITY", "EFFECTOR_POSITIONS", "EFFECTOR_STATE",
    "EFFECTOR_STATES", "EITHER_POLE", "ELEMENT", "ELEMENT_CONNECTIONS", "ELEMENT_LIST", "ELLIPTIC",
    "ELLIPTIC_RELEASE_SITE", "EXCLUDE_ELEMENTS", "EXCLUDE_PATCH", "EXCLUDE_REGION", "EXP", "EXPRESSION",
    "FALSE", "FILENAME", "FLOOR", "FOR_EACH_EFFECTOR", "FOR_EACH_LIGAND", "FOR_EACH_MOLECULE",
    "FOR_EACH_TIME_STEP", "FRAME_DATA", "FRONT", "FRONT_CROSSINGS", "FRONT_HITS", "FULLY_RANDOM",
    "GAUSSIAN_RELEASE_NUMBER", "GEOMETRY", "INCLUDE_ELEMENTS", "INCLUDE_FILE", "INCLUDE_PATCH",
    "INCLUDE_REGION", "INITIAL_EVENTS", "INPUT_FILE", "INSTANTIATE", "INTERACTION_RADIUS", "INTERIM_EVENTS",
    "IRIT", "ITERATIONS", "ITERATION_FRAME_DATA", "ITERATION_LIST", "ITERATION_NUMBERS", "LEFT", "LIGAND",
    "LIGAND_POSITIONS", "LIGAND_STATES", "LIST", "LOCATION", "LOG", "LOG10", "MAX", "MCELL_GENERIC",
    "MEAN_DIAMETER", "MEAN_NUMBER", "MESHES", "MIN", "MOD", "MODE", "MODIFY_SURFACE_REGIONS", "MOLECULE",
    "MOLECULES", "MOLECULE_DENSITY", "MOLECULE_FILE_PREFIX", "MOLECULE_NUMBER", "MOLECULE_POSITIONS",
    "MOLECULE_POSITIONS_STATES", "MOLECULE_STATES", "NAME", "NAME_LIST", "NEGATIVE_POLE", "NO", "NONE",
    "NORMAL", "NULL", "NUMBER", "NUMBER_BOUND", "NUMBER_OF_TRAINS", "NUMBER_TO_RELEASE", "OBJECT",
    "OBJECT_FILE_PREFIXES", "ORIENTATION", "ORIENTATIONS", "OUTPUT_BUFFER_SIZE", "PARALLEL_PARTITION", "PART",
    "PARTITION_X", "PARTITION_Y", "PARTITION_Z", "PARTS", "PI", "POLE_ORIENTATION", "POLYGON_LIST",
    "POSITIONS", "POSITIVE_BACK", "POSITIVE_FRONT", "POSITIVE_POLE", "POVRAY", "RADIAL_DIRECTIONS",
    "RADIAL_SUBDIVISIONS", "RADIANCE", "RAND_GAUSSIAN", "RAND_UNIFORM", "RAYSHADE", "REACTION_DATA_OUTPUT",
    "REACTION_GROUP", "RECTANGULAR", "RECTANGULAR_RELEASE_SITE", "REFERENCE_DIFFUSION_CONSTANT",
    "REFERENCE_STATE", "REFLECTIVE", "REGION_DATA", "RELEASE_INTERVAL", "RELEASE_PATTERN",
    "RELEASE_PROBABILITY", "RELEASE_SITE", "REMOVE_ELEMENTS", "RENDERMAN", "RIGHT", "ROTATE", "ROUND_OFF",
    "SCALE", "SEED", "SHAPE", "SIN", "SITE_DIAMETER", "SPACE_STEP", "SPECIFIED_EFFECTORS",
    "SPECIFIED_LIGANDS", "SPECIFIED_MOLECULES", "SPHERICAL", "SPHERICAL_RELEASE_SITE", "SPHERICAL_SHELL",
    "SPHERICAL_SHELL_SITE", "SQRT", "STANDARD_DEVIATION", "STATE", "STATE_VALUES", "STEP", "STRING_TO_NUM",
    "SUM_OVER_ALL_EFFECTORS", "SUM_OVER_ALL_LIGANDS", "SUM_OVER_ALL_MOLECULES", "SUM_OVER_ALL_TIME_STEPS",
    "SURFACE_CLASS", "SURFACE_MOLECULE_AREA", "SURFACE_POSITIONS", "SURFACE_STATES", "TAN", "TARGET_ONLY",
    "TET_ELEMENT_CONNECTIONS", "TIME_LIST", "TIME_POINTS", "TIME_STEP", "TIME_STEP_MAX", "TO", "TOP",
    "TRAIN_DURATION", "TRAIN_INTERVAL", "TRANSFORM", "TRANSLATE", "TRANSPARENT", "TRUE", "UNLIMITED",
    "VACANCY_SEARCH_DISTANCE", "VERTEX_LIST", "VIZ_DATA_OUTPUT", "VIZ_OUTPUT", "VIZ_VALUE",
    "VOLUME_DEPENDENT_RELEASE_NUMBER", "VOXEL_IMAGE_MODE", "VOXEL_LIST", "VOXEL_VOLUME_MODE", "WORLD", "X",
    "XY", "XYZ", "XZ", "Y", "YES", "YZ", "Z", "fclose", "fprint_time", "fprintf", "print_time", "printf",
    "sprintf", "Scene", "ALL"};

bool reserved(const std::string& s) {
  for (const char* k : kReserved)
    if (s == k) return true;
  return false;
}

// ------------------------------------------------------------------------------ tokens

enum class Tok { Ident, Number, String, Punct, End };

struct Token {
  Tok kind = Tok::End;
  std::string_view text;  ///< into the file's text, which the parser keeps
  int line = 0;
};

/// MDL's lexical rules (mdllex.l): nested /* */ comments, // to the end of the line,
/// identifiers [A-Za-z_][A-Za-z0-9_.]*, unsigned numbers (a sign is its own token), strings.
/// Tokens are produced on demand: a model of millions of triangles is a hundred million tokens.
class Lexer {
 public:
  Lexer(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  Token next() {
    const std::string_view& text = text_;
    const std::size_t n = text.size();
    std::size_t& i = i_;
    while (i < n) {
      const char c = text[i];
      if (c == '\n') {
        ++line_;
        ++i;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++i;
      } else if (c == '/' && i + 1 < n && text[i + 1] == '*') {
        const int start = line_;
        int depth = 1;
        i += 2;
        while (i < n && depth > 0) {
          if (text[i] == '\n') ++line_;
          if (text[i] == '*' && i + 1 < n && text[i + 1] == '/') {
            --depth;
            i += 2;
          } else if (text[i] == '/' && i + 1 < n && text[i + 1] == '*') {
            ++depth;
            i += 2;
          } else {
            ++i;
          }
        }
        if (depth > 0) throw InvalidInput(file_, start, "unterminated comment", "close it with */");
      } else if (c == '/' && i + 1 < n && text[i + 1] == '/') {
        while (i < n && text[i] != '\n') ++i;
      } else {
        break;
      }
    }
    Token t;
    t.line = line_;
    if (i >= n) return t;
    const char c = text[i];
    auto digit = [&](std::size_t k) { return k < n && std::isdigit(static_cast<unsigned char>(text[k])); };
    std::size_t j = i;
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      while (j < n && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_' || text[j] == '.')) ++j;
      t.kind = Tok::Ident;
      t.text = text.substr(i, j - i);
    } else if (digit(i) || (c == '.' && digit(i + 1))) {
      while (digit(j)) ++j;
      if (j < n && text[j] == '.') {
        ++j;
        while (digit(j)) ++j;
      }
      if (j < n && (text[j] == 'e' || text[j] == 'E')) {
        std::size_t k = j + 1;
        if (k < n && (text[k] == '+' || text[k] == '-')) ++k;
        if (digit(k)) {
          while (digit(k)) ++k;
          j = k;
        }
      }
      t.kind = Tok::Number;
      t.text = text.substr(i, j - i);
    } else if (c == '"') {
      ++j;
      while (j < n && text[j] != '"') {
        if (text[j] == '\\' && j + 1 < n) ++j;
        if (text[j] == '\n') ++line_;
        ++j;
      }
      if (j >= n) throw InvalidInput(file_, t.line, "unterminated string", "close it with \"");
      t.kind = Tok::String;
      t.text = text.substr(i + 1, j - i - 1);
      ++j;
    } else {
      t.kind = Tok::Punct;
      t.text = text.substr(i, 1);
      ++j;
    }
    i = j;
    return t;
  }

 private:
  std::string_view text_;
  std::string file_;
  std::size_t i_ = 0;
  int line_ = 1;
};

// ------------------------------------------------------------------------------ parser

class Parser {
 public:
  Parser(fs::path file, std::vector<MdlObject>& out, std::vector<fs::path>& stack)
      : text_(io::read_file(file)), lexer_(text_, file.string()), file_(std::move(file)), name_(file_.string()),
        out_(out), stack_(stack) {}

  void parse_file() {
    while (peek().kind != Tok::End) {
      const Token& a = peek();
      if (a.kind == Tok::Ident && a.text == "INCLUDE_FILE" && peek(1).text == "=" && peek(2).kind == Tok::String) {
        const int line = a.line;
        next();
        next();
        include(std::string(next().text), line);
      } else if (a.kind == Tok::Ident && peek(1).kind == Tok::Ident && peek(1).text == "POLYGON_LIST") {
        MdlObject o;
        o.name = std::string(a.text);
        o.file = file_;
        o.line = a.line;
        next();
        next();
        parse_polygon_list(o);
        out_.push_back(std::move(o));
      } else if (a.kind == Tok::Ident && (a.text == "TRANSLATE" || a.text == "SCALE" || a.text == "ROTATE") &&
                 peek(1).text == "=") {
        fail(a.line, std::string(a.text) + " is not supported: the objects would be read without their transformation",
             "export the model with the transformation applied to the vertices (CellBlender does)");
      } else {
        next();
      }
    }
  }

 private:
  /// The k-th token ahead (k < 3). Tokens are returned by value: they are small views.
  Token peek(std::size_t k = 0) {
    while (ahead_.size() <= k) ahead_.push_back(ahead_.empty() || ahead_.back().kind != Tok::End ? lexer_.next() : ahead_.back());
    return ahead_[k];
  }
  Token next() {
    const Token t = peek();
    if (t.kind != Tok::End) ahead_.pop_front();
    return t;
  }
  [[noreturn]] void fail(int line, const std::string& what, const std::string& todo = {}) const {
    throw InvalidInput(name_, line, what, todo);
  }
  std::string describe(const Token& t) const {
    if (t.kind == Tok::End) return "the end of the file";
    if (t.kind == Tok::String) return "the string \"" + std::string(t.text) + "\"";
    return "'" + std::string(t.text) + "'";
  }
  void expect(const std::string& s) {
    const Token& t = next();
    if (t.kind == Tok::String || t.text != s) fail(t.line, "expected '" + s + "', found " + describe(t));
  }

  void include(const std::string& relative, int line) {
    fs::path p = fs::path(relative);
    if (p.is_relative()) p = file_.parent_path() / p;
    p = p.lexically_normal();
    if (std::find(stack_.begin(), stack_.end(), p) != stack_.end())
      fail(line, "INCLUDE_FILE \"" + relative + "\" includes itself (through " + std::to_string(stack_.size()) +
                     " files)");
    if (stack_.size() > 64) fail(line, "INCLUDE_FILE nested more than 64 deep");
    if (!fs::exists(p)) fail(line, "INCLUDE_FILE \"" + relative + "\": no such file (" + p.string() + ")");
    stack_.push_back(p);
    Parser inner(p, out_, stack_);
    inner.parse_file();
    stack_.pop_back();
  }

  double number() {
    double sign = 1;
    while (peek().kind == Tok::Punct && (peek().text == "-" || peek().text == "+")) {
      if (next().text == "-") sign = -sign;
    }
    const Token& t = next();
    if (t.kind != Tok::Number)
      fail(t.line, "expected a number, found " + describe(t),
           "only plain numbers are read in VERTEX_LIST; evaluate expressions before export");
    double v = 0;
    if (!io::parse_double(t.text, v) || !std::isfinite(v)) fail(t.line, "bad number '" + std::string(t.text) + "'");
    return sign * v;
  }

  long long integer() {
    const Token& t = next();
    long long v = 0;
    if (t.kind != Tok::Number || !io::parse_int(t.text, v) || v < 0)
      fail(t.line, "expected an element index (a non-negative integer), found " + describe(t));
    return v;
  }

  /// At `open`: skips past the matching `close`, nested pairs included.
  void skip_balanced(const char* open, const char* close) {
    const int line = peek().line;
    expect(open);
    for (int depth = 1; depth > 0;) {
      const Token& t = next();
      if (t.kind == Tok::End) fail(line, std::string("this '") + open + "' is never closed");
      if (t.kind == Tok::Punct && t.text == open) ++depth;
      if (t.kind == Tok::Punct && t.text == close) --depth;
    }
  }
  void skip_block() { skip_balanced("{", "}"); }

  /// Skips one statement we do not interpret: `KEY { ... }`, `KEY = value`, or a lone token.
  void skip_statement() {
    next();
    if (peek().text == "{" && peek().kind == Tok::Punct) {
      skip_block();
      return;
    }
    if (!(peek().kind == Tok::Punct && peek().text == "=")) return;
    next();
    for (;;) {  // a value: operands joined by arithmetic operators
      while (peek().kind == Tok::Punct && (peek().text == "-" || peek().text == "+")) next();
      if (peek().kind == Tok::Punct && peek().text == "[") skip_balanced("[", "]");
      else if (peek().kind == Tok::Punct && peek().text == "{") skip_block();
      else next();
      if (peek().kind == Tok::Punct && peek().text == "(") skip_balanced("(", ")");
      while (peek().kind == Tok::Punct && (peek().text == "'" || peek().text == ",") && peek(1).kind != Tok::Number &&
             peek(1).text != "[")
        next();  // orientation marks after a molecule name
      const Token opt = peek();
      const std::string_view op = opt.text;
      if (peek().kind == Tok::Punct && (op == "+" || op == "-" || op == "*" || op == "/" || op == "^")) {
        next();
        continue;
      }
      return;
    }
  }

  bool at(const char* s) { return peek().kind == Tok::Punct && peek().text == s; }

  /// `[ a, b TO c, ALL_ELEMENTS ]` → sorted, unique indices (checked against the count).
  std::vector<std::uint32_t> element_list(std::size_t triangles, const std::string& object) {
    std::vector<std::uint32_t> out;
    expect("[");
    while (!at("]")) {
      if (peek().kind == Tok::Ident && peek().text == "ALL_ELEMENTS") {
        next();
        for (std::size_t i = 0; i < triangles; ++i) out.push_back(static_cast<std::uint32_t>(i));
      } else {
        const int line = peek().line;
        const long long a = integer();
        long long b = a;
        if (peek().kind == Tok::Ident && peek().text == "TO") {
          next();
          b = integer();
        }
        if (b < a) fail(line, "element range " + std::to_string(a) + " TO " + std::to_string(b) + " is empty");
        if (static_cast<std::size_t>(b) >= triangles)
          fail(line, "element " + std::to_string(b) + " of '" + object + "' does not exist (it has " +
                         std::to_string(triangles) + " elements, numbered from 0)");
        for (long long i = a; i <= b; ++i) out.push_back(static_cast<std::uint32_t>(i));
      }
      if (at(",")) next();
      else if (!at("]")) fail(peek().line, "expected ',' or ']' in an element list, found " + describe(peek()));
    }
    expect("]");
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  static std::vector<std::uint32_t> unite(std::vector<std::uint32_t> a, const std::vector<std::uint32_t>& b) {
    std::vector<std::uint32_t> r;
    std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(r));
    return r;
  }
  static std::vector<std::uint32_t> subtract(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
    std::vector<std::uint32_t> r;
    std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(r));
    return r;
  }

  /// The statements of a region body or a REMOVE_ELEMENTS block, up to its closing brace.
  std::vector<std::uint32_t> element_specs(const MdlObject& o, std::size_t triangles) {
    std::vector<std::uint32_t> set;
    expect("{");
    while (!at("}")) {
      const Token& k = peek();
      if (k.kind == Tok::End) fail(k.line, "unexpected end of the file in a region of '" + o.name + "'");
      const bool include = k.text == "ELEMENT_LIST" || k.text == "INCLUDE_ELEMENTS";
      const bool exclude = k.text == "EXCLUDE_ELEMENTS";
      const bool inc_region = k.text == "INCLUDE_REGION", exc_region = k.text == "EXCLUDE_REGION";
      if (k.kind == Tok::Ident && (include || exclude)) {
        next();
        expect("=");
        const auto list = element_list(triangles, o.name);
        set = include ? unite(std::move(set), list) : subtract(set, list);
      } else if (k.kind == Tok::Ident && (inc_region || exc_region)) {
        const int line = k.line;
        next();
        expect("=");
        const Token& r = next();
        if (r.kind != Tok::Ident) fail(r.line, "expected a region name, found " + describe(r));
        auto it = std::find_if(o.regions.begin(), o.regions.end(), [&](const MdlRegion& x) { return x.name == r.text; });
        if (it == o.regions.end())
          fail(line, "region '" + std::string(r.text) + "' of '" + o.name + "' is not defined before this point");
        set = inc_region ? unite(std::move(set), it->triangles) : subtract(set, it->triangles);
      } else if (k.kind == Tok::Ident && (k.text == "INCLUDE_PATCH" || k.text == "EXCLUDE_PATCH")) {
        fail(k.line, std::string(k.text) + " is not supported", "list the elements with ELEMENT_LIST");
      } else {
        skip_statement();
      }
    }
    expect("}");
    return set;
  }

  void parse_polygon_list(MdlObject& o) {
    expect("{");
    std::vector<std::array<long long, 3>> elements;
    std::vector<int> element_lines;
    std::vector<std::uint32_t> removed;
    bool have_vertices = false, have_elements = false;
    while (!at("}")) {
      const Token& k = peek();
      if (k.kind == Tok::End) fail(o.line, "POLYGON_LIST '" + o.name + "' is never closed");
      if (k.kind == Tok::Ident && k.text == "VERTEX_LIST") {
        next();
        expect("{");
        while (!at("}")) {
          expect("[");
          Vec3 p;
          p.x = number();
          expect(",");
          p.y = number();
          expect(",");
          p.z = number();
          expect("]");
          o.mesh.add_vertex(p);
        }
        expect("}");
        have_vertices = true;
      } else if (k.kind == Tok::Ident && k.text == "ELEMENT_CONNECTIONS") {
        next();
        expect("{");
        while (!at("}")) {
          const int line = peek().line;
          expect("[");
          std::vector<long long> idx;
          while (!at("]")) {
            idx.push_back(integer());
            if (at(",")) next();
            else if (!at("]")) fail(peek().line, "expected ',' or ']' in an element, found " + describe(peek()));
          }
          expect("]");
          if (idx.size() != 3)
            fail(line, "element " + std::to_string(elements.size()) + " of '" + o.name + "' has " +
                           std::to_string(idx.size()) + " corners; MCell takes triangles only",
                 "triangulate the polygon list");
          elements.push_back({idx[0], idx[1], idx[2]});
          element_lines.push_back(line);
        }
        expect("}");
        have_elements = true;
      } else if (k.kind == Tok::Ident && k.text == "DEFINE_SURFACE_REGIONS") {
        if (!have_elements) fail(k.line, "DEFINE_SURFACE_REGIONS before ELEMENT_CONNECTIONS in '" + o.name + "'");
        next();
        expect("{");
        while (!at("}")) {
          const Token& r = next();
          if (r.kind != Tok::Ident) fail(r.line, "expected a region name, found " + describe(r));
          MdlRegion region;
          region.name = r.text;
          region.triangles = element_specs(o, elements.size());
          o.regions.push_back(std::move(region));
        }
        expect("}");
      } else if (k.kind == Tok::Ident && k.text == "REMOVE_ELEMENTS") {
        if (!have_elements) fail(k.line, "REMOVE_ELEMENTS before ELEMENT_CONNECTIONS in '" + o.name + "'");
        next();
        removed = unite(std::move(removed), element_specs(o, elements.size()));
      } else if (k.kind == Tok::Ident && (k.text == "TRANSLATE" || k.text == "SCALE" || k.text == "ROTATE")) {
        fail(k.line, std::string(k.text) + " in POLYGON_LIST '" + o.name + "' is not supported",
             "export the model with the transformation applied to the vertices");
      } else {
        skip_statement();
      }
    }
    expect("}");
    if (!have_vertices || !have_elements)
      fail(o.line, "POLYGON_LIST '" + o.name + "' has no " + std::string(have_vertices ? "ELEMENT_CONNECTIONS" : "VERTEX_LIST"));
    const std::size_t nv = o.mesh.num_vertices();
    // Removed elements go; region indices are renumbered to the kept triangles.
    std::vector<std::int64_t> new_index(elements.size(), -1);
    std::size_t r = 0;
    for (std::size_t e = 0; e < elements.size(); ++e) {
      if (r < removed.size() && removed[r] == e) {
        ++r;
        continue;
      }
      const auto& el = elements[e];
      for (long long v : el)
        if (static_cast<std::size_t>(v) >= nv)
          fail(element_lines[e], "element " + std::to_string(e) + " of '" + o.name + "' names vertex " + std::to_string(v) +
                                     ", but there are " + std::to_string(nv) + " (numbered from 0)");
      std::uint32_t a = static_cast<std::uint32_t>(el[0]), b = static_cast<std::uint32_t>(el[1]),
                    c = static_cast<std::uint32_t>(el[2]);
      // A triangle that names a vertex twice is kept, with a copy of the vertex, so that the
      // certificate reports it as degenerate instead of the reader hiding it.
      if (a == b || a == c) a = o.mesh.add_vertex(o.mesh.positions()[a]);
      if (b == c) b = o.mesh.add_vertex(o.mesh.positions()[b]);
      new_index[e] = static_cast<std::int64_t>(o.mesh.add_triangle(a, b, c));
    }
    if (!removed.empty())
      for (MdlRegion& reg : o.regions) {
        std::vector<std::uint32_t> kept;
        for (std::uint32_t t : reg.triangles)
          if (new_index[t] >= 0) kept.push_back(static_cast<std::uint32_t>(new_index[t]));
        reg.triangles = std::move(kept);
      }
  }

  std::string text_;
  Lexer lexer_;
  std::deque<Token> ahead_;
  fs::path file_;
  std::string name_;
  std::vector<MdlObject>& out_;
  std::vector<fs::path>& stack_;
};

std::string header_comment(const std::string& header) {
  if (header.empty()) return {};
  std::string out = "/*\n";
  std::size_t i = 0;
  while (i <= header.size()) {
    std::size_t e = header.find('\n', i);
    if (e == std::string::npos) e = header.size();
    std::string line = header.substr(i, e - i);
    for (std::size_t p; (p = line.find("*/")) != std::string::npos;) line.replace(p, 2, "* /");
    for (std::size_t p; (p = line.find("/*")) != std::string::npos;) line.replace(p, 2, "/ *");
    out += " * " + line + "\n";
    i = e + 1;
  }
  return out + " */\n\n";
}

}  // namespace

std::string mdl_identifier(const std::string& name, std::vector<std::string>& taken) {
  std::string s;
  for (char c : name) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) s = "o_" + s;
  if (reserved(s)) s += "_";
  std::string candidate = s;
  for (int k = 2; std::find(taken.begin(), taken.end(), candidate) != taken.end(); ++k)
    candidate = s + "_" + std::to_string(k);
  taken.push_back(candidate);
  return candidate;
}

std::vector<std::string> mdl_object_names(const std::vector<std::string>& names) {
  std::vector<std::string> taken, out;
  for (const std::string& n : names) out.push_back(mdl_identifier(n, taken));
  return out;
}

double microns_per_unit(const std::string& units) {
  std::string u;
  for (char c : units) u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (u == "microns" || u == "micron" || u == "um" || u == "µm" || u == "micrometers" || u == "micrometres" ||
      u == "micrometer")
    return 1.0;
  if (u == "nm" || u == "nanometers" || u == "nanometres" || u == "nanometer") return 1e-3;
  if (u == "mm" || u == "millimeters" || u == "millimetres") return 1e3;
  if (u == "m" || u == "meters" || u == "metres") return 1e6;
  if (u == "cm" || u == "centimeters" || u == "centimetres") return 1e4;
  return 0.0;
}

MdlWriteResult write_mdl(const std::vector<MdlObjectView>& objects, const fs::path& dir,
                         const MdlWriteOptions& options) {
  if (!(options.microns_per_unit > 0) || !std::isfinite(options.microns_per_unit))
    throw std::invalid_argument("write_mdl: microns_per_unit must be positive");
  MdlWriteResult result;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create the folder (" + ec.message() + ")");
  const std::string head = header_comment(options.header);
  std::vector<std::string> input_names;
  for (const MdlObjectView& o : objects) input_names.push_back(o.name);
  result.object_names = mdl_object_names(input_names);
  std::string geometry = head;
  const double s = options.microns_per_unit;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const MdlObjectView& o = objects[k];
    if (!o.mesh) throw std::invalid_argument("write_mdl: object '" + o.name + "' has no mesh");
    const std::string& name = result.object_names[k];
    if (name != o.name) result.renamed.push_back(o.name + " -> " + name);
    geometry += name + " POLYGON_LIST\n{\n  VERTEX_LIST\n  {\n";
    for (const Vec3& p : o.mesh->positions()) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw std::invalid_argument("write_mdl: object '" + o.name + "' has a vertex that is not a finite number");
      geometry += "    [ ";
      io::append_number(geometry, s == 1.0 ? p.x : p.x * s);
      geometry += ", ";
      io::append_number(geometry, s == 1.0 ? p.y : p.y * s);
      geometry += ", ";
      io::append_number(geometry, s == 1.0 ? p.z : p.z * s);
      geometry += " ]\n";
    }
    geometry += "  }\n  ELEMENT_CONNECTIONS\n  {\n";
    for (const auto& t : o.mesh->triangles())
      geometry += "    [ " + std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]) + " ]\n";
    geometry += "  }\n";
    std::vector<std::string> region_names;
    std::string regions;
    for (const MdlRegion& r : o.regions) {
      if (r.triangles.empty()) continue;  // MCell rejects an empty ELEMENT_LIST
      const std::string rname = mdl_identifier(r.name, region_names);
      if (rname != r.name) result.renamed.push_back(o.name + "[" + r.name + "] -> " + name + "[" + rname + "]");
      regions += "    " + rname + "\n    {\n      ELEMENT_LIST = [";
      // Consecutive runs as `a TO b` keep contact regions of big meshes short.
      if (!std::is_sorted(r.triangles.begin(), r.triangles.end()) || r.triangles.back() >= o.mesh->num_triangles())
        throw std::invalid_argument("write_mdl: region '" + r.name + "' of '" + o.name +
                                    "' must list existing triangles in ascending order");
      std::size_t items = 0;
      for (std::size_t i = 0; i < r.triangles.size();) {
        std::size_t j = i;
        while (j + 1 < r.triangles.size() && r.triangles[j + 1] <= r.triangles[j] + 1) ++j;
        if (items > 0) regions += ",";
        regions += (items > 0 && items % 16 == 0) ? "\n        " : " ";
        ++items;
        regions += std::to_string(r.triangles[i]);
        if (j > i) regions += " TO " + std::to_string(r.triangles[j]);
        i = j + 1;
      }
      regions += " ]\n    }\n";
    }
    if (!regions.empty()) geometry += "  DEFINE_SURFACE_REGIONS\n  {\n" + regions + "  }\n";
    geometry += "}\n\n";
  }
  std::string inst = head + "INSTANTIATE Scene OBJECT\n{\n";
  for (const std::string& n : result.object_names) inst += "  " + n + " OBJECT " + n + " {}\n";
  inst += "}\n";
  std::string main = head;
  main += "ITERATIONS = " + std::to_string(options.iterations) + "\nTIME_STEP = ";
  io::append_number(main, options.time_step);
  main += "\n\nINCLUDE_FILE = \"Scene.geometry.mdl\"\n\nINCLUDE_FILE = \"Scene.instantiation.mdl\"\n";
  const fs::path g = dir / "Scene.geometry.mdl", in = dir / "Scene.instantiation.mdl", m = dir / "Scene.main.mdl";
  io::write_file(g, geometry);
  io::write_file(in, inst);
  io::write_file(m, main);
  result.files = {m, g, in};
  return result;
}

std::vector<MdlObject> read_mdl(const fs::path& path) {
  std::vector<MdlObject> out;
  std::vector<fs::path> stack{path.lexically_normal()};
  Parser p(path, out, stack);
  p.parse_file();
  return out;
}

}  // namespace um
