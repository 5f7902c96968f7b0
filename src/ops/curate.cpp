#include "ops/curate.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

#include "ops/reconstruct.h"

namespace um::ops {

std::string curation_json(const CurationResult& r, double delta) {
  using json = nlohmann::ordered_json;
  json j;
  j["delta"] = delta;
  j["close_pairs_before"] = r.close_pairs;
  j["overlapping_pairs_before"] = r.overlapping_pairs;
  j["nested_pairs"] = r.nested_pairs;
  j["clusters"] = r.clusters;
  j["sections_changed"] = r.sections_changed;
  j["objects_changed_on_sections"] = r.changes.size();
  j["area_removed"] = r.area_removed;
  j["objects_removed"] = r.objects_removed;
  j["close_pairs_after"] = r.remaining.size();
  j["min_gap_after"] = std::isfinite(r.min_gap_after) ? json(r.min_gap_after) : json(nullptr);
  j["ok"] = r.remaining.empty();
  j["seconds"] = r.seconds;
  json changes = json::array();
  for (const CurationChange& c : r.changes) {
    json o;
    o["section"] = c.section;
    o["object"] = c.object;
    o["lines"] = c.lines;
    o["area_before"] = c.area_before;
    o["area_after"] = c.area_after;
    o["area_change"] = c.area_after - c.area_before;
    o["contours_before"] = c.contours_before;
    o["contours_after"] = c.contours_after;
    o["min_gap_before"] = std::isfinite(c.min_gap_before) ? json(c.min_gap_before) : json(nullptr);
    o["neighbours"] = c.neighbours;
    o["what"] = c.what;
    changes.push_back(o);
  }
  j["changes"] = changes;
  json remaining = json::array();
  for (const CloseContourPair& p : r.remaining)
    remaining.push_back({{"section", p.section}, {"a", p.a}, {"b", p.b}, {"distance", p.distance}});
  j["remaining_close_pairs"] = remaining;
  j["warnings"] = r.warnings;
  return j.dump(1) + "\n";
}

std::string curation_csv(const CurationResult& r) {
  std::ostringstream out;
  out.precision(10);
  out << "section,object,lines,area_before,area_after,area_change,contours_before,contours_after,"
         "min_gap_before,neighbours,what\n";
  for (const CurationChange& c : r.changes) {
    std::string lines, nb;
    for (int l : c.lines) lines += (lines.empty() ? "" : " ") + std::to_string(l);
    for (const std::string& n : c.neighbours) nb += (nb.empty() ? "" : "; ") + n;
    out << c.section << ',' << csv_field(c.object) << ',' << lines << ',' << c.area_before << ','
        << c.area_after << ',' << (c.area_after - c.area_before) << ',' << c.contours_before << ','
        << c.contours_after << ',';
    if (std::isfinite(c.min_gap_before)) out << c.min_gap_before;
    out << ',' << csv_field(nb) << ',' << csv_field(c.what) << '\n';
  }
  return out.str();
}

std::string curation_summary(const CurationResult& r, double delta) {
  std::ostringstream out;
  out << "curation (delta " << delta << "): " << r.close_pairs << " object pairs closer than delta on a section ("
      << r.overlapping_pairs << " overlapping, " << r.nested_pairs << " nested); " << r.changes.size()
      << " object-sections changed on " << r.sections_changed << " sections, area removed " << r.area_removed
      << ", " << r.objects_removed.size() << " objects left with no contour"
      << "; after: " << r.remaining.size() << " pairs closer than delta";
  if (std::isfinite(r.min_gap_after)) out << ", smallest gap " << r.min_gap_after;
  out << " (" << r.seconds << " s)";
  return out.str();
}

}  // namespace um::ops
