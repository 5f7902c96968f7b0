#include "ops/info.h"

#include <nlohmann/json.hpp>

#include <cctype>
#include <map>
#include <sstream>

namespace um::ops {

using json = nlohmann::ordered_json;

namespace {
std::map<std::string, std::size_t> by_reason(const Series& s) {
  std::map<std::string, std::size_t> m;
  for (const SkippedItem& k : s.skipped) {
    // Reasons that carry numbers ("only 2 point(s)") are grouped with digits as N.
    // Only standalone numbers count: "3-D" and "t2_area" stay as they are.
    const std::string& in = k.reason;
    std::string r;
    for (std::size_t i = 0; i < in.size();) {
      const bool word_start = i == 0 || (!std::isalnum(static_cast<unsigned char>(in[i - 1])) && in[i - 1] != '_');
      std::size_t j = i;
      while (j < in.size() && (std::isdigit(static_cast<unsigned char>(in[j])) || (j > i && in[j] == '.'))) ++j;
      const bool word_end = j == in.size() || !(std::isalnum(static_cast<unsigned char>(in[j])) || in[j] == '_' || in[j] == '-');
      if (j > i && word_start && word_end) {
        r += 'N';
        i = j;
      } else {
        r.push_back(in[i++]);
      }
    }
    ++m[r];
  }
  return m;
}
}  // namespace

std::string info_json(const Series& series, std::size_t max_items,
                      const ContourValidityReport* validity) {
  const SeriesStats st = compute_stats(series);
  json j;
  j["sections"] = st.sections;
  j["objects"] = st.objects;
  j["contours"] = st.contours;
  j["points"] = st.points;
  j["units"] = series.units;
  j["z_min"] = st.z_min;
  j["z_max"] = st.z_max;
  j["skipped"] = series.skipped.size();
  j["format"] = series.format;
  j["name"] = series.name;
  j["source"] = series.source_path;
  j["z_rule"] = series.z_rule;
  j["open_traces"] = st.open_traces;
  j["clockwise"] = st.clockwise;
  j["images"] = st.images;
  if (!st.bbox.empty())
    j["bbox"] = {{"x_min", st.bbox.lo.x}, {"y_min", st.bbox.lo.y}, {"x_max", st.bbox.hi.x},
                 {"y_max", st.bbox.hi.y}};
  else
    j["bbox"] = nullptr;
  j["warnings"] = series.warnings;
  json reasons = json::object();
  for (const auto& [r, n] : by_reason(series)) reasons[r] = n;
  j["skipped_by_reason"] = reasons;
  json items = json::array();
  for (const SkippedItem& k : series.skipped) {
    if (max_items && items.size() >= max_items) break;
    items.push_back({{"file", k.file}, {"line", k.line}, {"item", k.item}, {"reason", k.reason}});
  }
  j["skipped_items"] = items;
  if (validity) {
    json v;
    v["checked"] = validity->checked;
    v["repeated_points"] = validity->repeated_points;
    v["zero_area"] = validity->zero_area;
    v["self_intersecting"] = validity->self_intersecting;
    json list = json::array();
    for (const ContourProblem& p : validity->problems) {
      if (max_items && list.size() >= max_items) break;
      list.push_back({{"section", p.section_index}, {"object", p.object}, {"file", p.file},
                      {"line", p.line}, {"kind", p.kind}, {"detail", p.detail}});
    }
    v["problems"] = list;
    j["contour_problems"] = v;
  }
  return j.dump(2, ' ', false, json::error_handler_t::replace);
}

std::string info_text(const Series& series, std::size_t max_items,
                      const ContourValidityReport* validity) {
  const SeriesStats st = compute_stats(series);
  std::ostringstream o;
  o << series.name << " (" << series.format << ", " << series.source_path << ")\n";
  o << "  sections     " << st.sections << "\n";
  o << "  objects      " << st.objects << "\n";
  o << "  contours     " << st.contours << " closed (" << st.clockwise << " clockwise), " << st.open_traces
    << " open traces\n";
  o << "  points       " << st.points << "\n";
  o << "  units        " << series.units << "\n";
  o << "  z range      " << st.z_min << " .. " << st.z_max << " " << series.units << "\n";
  o << "  z rule       " << series.z_rule << "\n";
  if (!st.bbox.empty())
    o << "  bounding box x " << st.bbox.lo.x << " .. " << st.bbox.hi.x << ", y " << st.bbox.lo.y
      << " .. " << st.bbox.hi.y << " " << series.units << "\n";
  o << "  images       " << st.images << "\n";
  o << "  skipped      " << series.skipped.size() << "\n";
  for (const auto& [r, n] : by_reason(series)) o << "    " << n << " x " << r << "\n";
  std::size_t shown = 0;
  for (const SkippedItem& k : series.skipped) {
    if (max_items && shown++ >= max_items) {
      o << "    ... (" << series.skipped.size() - max_items << " more; use --json for all)\n";
      break;
    }
    o << "    " << k.file;
    if (k.line > 0) o << ":" << k.line;
    o << ": " << k.item << ": " << k.reason << "\n";
  }
  if (validity) {
    o << "  contour check " << validity->checked << " closed contours: " << validity->self_intersecting
      << " self-intersecting, " << validity->zero_area << " zero-area, " << validity->repeated_points
      << " with repeated points\n";
    std::size_t n = 0;
    for (const ContourProblem& p : validity->problems) {
      if (max_items && n++ >= max_items) {
        o << "    ... (" << validity->problems.size() - max_items << " more; use --json for all)\n";
        break;
      }
      o << "    " << p.file;
      if (p.line > 0) o << ":" << p.line;
      o << ": section " << p.section_index << ", '" << p.object << "': " << p.kind << " (" << p.detail << ")\n";
    }
  }
  for (const std::string& w : series.warnings) o << "  warning: " << w << "\n";
  return o.str();
}

}  // namespace um::ops
