// PyReconstruct .jser reader (formats.md §2). Both layouts: {"series", "sections"} and the older
// one key per file ("<name>.ser", "<name>.<n>").
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "io/readers.h"
#include "io/text_scan.h"

namespace um {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string normalise_name(std::string s) {
  for (char& c : s)
    if (c == ',' || std::isspace(static_cast<unsigned char>(c))) c = '_';
  return s;
}

struct JserContext {
  std::string file;
  std::string alignment = "default";
  Series* series = nullptr;
};

Color color_255(const json& c, Color fallback) {
  if (!c.is_array() || c.size() < 3 || !c[0].is_number() || !c[1].is_number() || !c[2].is_number())
    return fallback;
  return {static_cast<float>(c[0].get<double>() / 255.0), static_cast<float>(c[1].get<double>() / 255.0),
          static_cast<float>(c[2].get<double>() / 255.0)};
}

bool read_coords(const json& xs, const json& ys, std::vector<Vec2>& out) {
  if (!xs.is_array() || !ys.is_array() || xs.size() != ys.size()) return false;
  out.reserve(xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!xs[i].is_number() || !ys[i].is_number()) return false;
    const double x = xs[i].get<double>(), y = ys[i].get<double>();
    if (!std::isfinite(x) || !std::isfinite(y)) return false;
    out.push_back({x, y});
  }
  return true;
}

// Returns false with a reason when the trace cannot be read.
bool read_trace(const json& t, Contour& c, bool& negative, std::string& reason) {
  negative = false;
  if (t.is_array()) {
    if (t.size() < 4) {
      reason = "a trace array needs at least [x, y, colour, closed]";
      return false;
    }
    if (!read_coords(t[0], t[1], c.stored_points)) {
      reason = "x and y lists are missing, of different lengths or not numbers";
      return false;
    }
    c.border = c.fill = color_255(t[2], c.border);
    c.closed = t[3].is_boolean() ? t[3].get<bool>() : true;
    if (t.size() > 4 && t[4].is_boolean()) negative = t[4].get<bool>();
    if (t.size() > 5 && t[5].is_boolean()) c.hidden = t[5].get<bool>();
    if (t.size() > 6 && t[6].is_array() && !t[6].empty() && t[6][0].is_string()) {
      const std::string style = t[6][0].get<std::string>();
      c.mode = style == "none" ? 11 : style == "solid" ? 13 : 9;
    }
    return true;
  }
  if (t.is_object()) {
    if (!read_coords(t.value("x", json()), t.value("y", json()), c.stored_points)) {
      reason = "the trace has no numeric x and y lists of equal length";
      return false;
    }
    c.border = c.fill = color_255(t.value("color", json()), c.border);
    if (t.contains("closed") && t["closed"].is_boolean()) c.closed = t["closed"].get<bool>();
    if (t.contains("negative") && t["negative"].is_boolean()) negative = t["negative"].get<bool>();
    if (t.contains("hidden") && t["hidden"].is_boolean()) c.hidden = t["hidden"].get<bool>();
    return true;
  }
  reason = "a trace must be a list or an object";
  return false;
}

// A jser tform [a,b,c,d,e,f] maps stored to field: x' = a x + b y + c, y' = d x + e y + f.
// Our SectionTransform maps section (field) to stored, so it is the inverse.
SectionTransform stored_transform(const json& tf, const std::string& where, const std::string& file) {
  if (!tf.is_array() || tf.size() != 6 ||
      !std::all_of(tf.begin(), tf.end(), [](const json& v) { return v.is_number(); }))
    throw InvalidInput(file, 0, where + ": a tform must be a list of 6 numbers [a, b, c, d, e, f]",
                       "fix the section's tforms entry");
  const SectionTransform to_field = SectionTransform::affine(
      tf[2].get<double>(), tf[0].get<double>(), tf[1].get<double>(), tf[5].get<double>(),
      tf[3].get<double>(), tf[4].get<double>());
  try {
    return inverse_affine(to_field);
  } catch (const Error& e) {
    throw InvalidInput(file, 0, where + ": " + e.what());
  }
}

void read_section(const json& s, int number, JserContext& ctx) {
  const std::string where = "section " + std::to_string(number);
  if (!s.is_object()) throw InvalidInput(ctx.file, 0, where + " is not a JSON object", "fix or remove it");
  Section sec;
  sec.index = number;
  sec.source_file = ctx.file;
  if (s.contains("thickness") && s["thickness"].is_number()) sec.thickness = s["thickness"].get<double>();
  if (!(sec.thickness >= 0) || !std::isfinite(sec.thickness))
    throw InvalidInput(ctx.file, 0, where + ": thickness must be a number >= 0");
  if (s.contains("align_locked") && s["align_locked"].is_boolean()) sec.align_locked = s["align_locked"].get<bool>();

  SectionTransform tf;
  const json tforms = s.value("tforms", json::object());
  if (tforms.is_object() && tforms.contains(ctx.alignment)) {
    tf = stored_transform(tforms[ctx.alignment], where + " tform '" + ctx.alignment + "'", ctx.file);
  } else if (tforms.is_object() && tforms.contains("default")) {
    ctx.series->warnings.push_back(ctx.file + ": " + where + " has no alignment '" + ctx.alignment +
                                   "'; used 'default'");
    tf = stored_transform(tforms["default"], where + " tform 'default'", ctx.file);
  } else {
    ctx.series->warnings.push_back(ctx.file + ": " + where + " has no tform; used the identity");
  }
  if (tf.is_identity()) tf = SectionTransform::identity();

  if (s.contains("src") && s["src"].is_string() && !s["src"].get<std::string>().empty()) {
    SectionImage img;
    img.src = s["src"].get<std::string>();
    if (s.contains("mag") && s["mag"].is_number()) img.mag = s["mag"].get<double>();
    img.transform = tf;
    sec.images.push_back(std::move(img));
  }

  const json contours = s.value("contours", json::object());
  if (!contours.is_object()) throw InvalidInput(ctx.file, 0, where + ": 'contours' must be an object");
  for (auto it = contours.begin(); it != contours.end(); ++it) {
    const std::string name = normalise_name(it.key());
    if (!it.value().is_array()) {
      ctx.series->skipped.push_back({ctx.file, 0, where + " object '" + name + "'", "traces are not a list"});
      continue;
    }
    int k = 0;
    for (const json& t : it.value()) {
      ++k;
      Contour c;
      c.name = name;
      c.transform = tf;
      bool negative = false;
      std::string reason;
      const std::string what = where + " trace " + std::to_string(k) + " of '" + name + "'";
      if (!read_trace(t, c, negative, reason)) {
        ctx.series->skipped.push_back({ctx.file, 0, what, reason});
        continue;
      }
      const std::size_t min_points = c.closed ? 3 : 2;
      if (c.stored_points.size() < min_points) {
        ctx.series->skipped.push_back({ctx.file, 0, what,
                                       "only " + std::to_string(c.stored_points.size()) + " point(s)"});
        continue;
      }
      c.points.reserve(c.stored_points.size());
      for (const Vec2& p : c.stored_points) c.points.push_back(tf.inverse(p));
      // PyReconstruct's negative flag is authoritative: holes clockwise, filled traces CCW.
      if (c.closed && ((c.signed_area() < 0) != negative)) {
        std::reverse(c.points.begin(), c.points.end());
        std::reverse(c.stored_points.begin(), c.stored_points.end());
      }
      sec.contours.push_back(std::move(c));
    }
  }
  ctx.series->sections.push_back(std::move(sec));
}

}  // namespace

Series read_jser(const fs::path& path, Progress& progress) {
  progress.begin_stage("Reading PyReconstruct series", 1.0);
  const std::string file = path.string();
  const std::string text = io::read_file(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
    throw InvalidInput(file, io::line_of_offset(text, at),
                       std::string("not valid JSON: ") + e.what(), "the file may be truncated");
  }
  if (!root.is_object()) throw InvalidInput(file, 1, "a .jser file must hold a JSON object");

  Series series;
  series.format = "pyreconstruct-jser";
  series.source_path = file;
  series.name = path.stem().string();
  JserContext ctx{file, "default", &series};

  std::vector<std::pair<int, const json*>> sections;
  const json* ser = nullptr;
  if (root.contains("series") && root.contains("sections")) {
    ser = &root["series"];
    const json& list = root["sections"];
    if (!list.is_array()) throw InvalidInput(file, 0, "'sections' must be a list");
    for (std::size_t i = 0; i < list.size(); ++i)
      if (!list[i].is_null()) sections.emplace_back(static_cast<int>(i), &list[i]);
  } else {
    // Older layout: "<name>.ser" and "<name>.<n>" keys.
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string& key = it.key();
      const std::size_t dot = key.rfind('.');
      if (dot == std::string::npos) {
        series.skipped.push_back({file, 0, "key '" + key + "'", "not a series or section entry"});
        continue;
      }
      const std::string suffix = key.substr(dot + 1);
      long long n;
      if (suffix == "ser") {
        ser = &it.value();
        series.name = key.substr(0, dot);
      } else if (io::parse_int(suffix, n) && n >= 0) {
        if (!it.value().is_null()) sections.emplace_back(static_cast<int>(n), &it.value());
      } else {
        series.skipped.push_back({file, 0, "key '" + key + "'", "not a series or section entry"});
      }
    }
    if (!ser) throw InvalidInput(file, 0, "no series entry: neither a 'series' key nor a '<name>.ser' key",
                                 "this does not look like a PyReconstruct series");
  }
  if (ser && ser->is_object() && ser->contains("alignment") && (*ser)["alignment"].is_string())
    ctx.alignment = (*ser)["alignment"].get<std::string>();
  if (ser && ser->is_object() && ser->contains("ztraces")) {
    const json& z = (*ser)["ztraces"];
    const std::size_t n = z.is_object() || z.is_array() ? z.size() : 0;
    for (std::size_t i = 0; i < n; ++i)
      series.skipped.push_back({file, 0, "z-trace " + std::to_string(i + 1), "z-traces are not reconstructed"});
  }
  std::sort(sections.begin(), sections.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::size_t done = 0;
  for (const auto& [n, s] : sections) {
    progress.throw_if_cancelled();
    read_section(*s, n, ctx);
    progress.advance(static_cast<double>(++done) / static_cast<double>(sections.size()));
  }
  // PyReconstruct's 3-D export rule: z = section number x mean thickness.
  double mean = 0;
  for (const Section& s : series.sections) mean += s.thickness;
  if (!series.sections.empty()) mean /= static_cast<double>(series.sections.size());
  for (Section& s : series.sections) s.z = s.index * mean;
  series.default_thickness = mean > 0 ? mean : 0.05;
  series.z_rule = "PyReconstruct: z = section number x mean section thickness";
  return series;
}

}  // namespace um
