#include "model/series.h"

#include <algorithm>
#include <set>

namespace um {

const Section* Series::find_section(int index) const {
  for (const Section& s : sections)
    if (s.index == index) return &s;
  return nullptr;
}

SeriesStats compute_stats(const Series& series) {
  SeriesStats st;
  st.sections = series.sections.size();
  std::set<std::string> names;
  bool first = true;
  for (const Section& s : series.sections) {
    st.images += s.images.size();
    if (first) {
      st.z_min = st.z_max = s.z;
      first = false;
    }
    st.z_min = std::min(st.z_min, s.z);
    st.z_max = std::max(st.z_max, s.z);
    for (const Contour& c : s.contours) {
      if (!c.closed) {
        ++st.open_traces;
        continue;
      }
      ++st.contours;
      st.points += c.points.size();
      if (c.signed_area() < 0) ++st.clockwise;
      names.insert(c.name);
      for (const Vec2& p : c.points) st.bbox.extend(p);
    }
  }
  st.objects = names.size();
  return st;
}

void apply_reconstruct_z_rule(Series& series) {
  std::sort(series.sections.begin(), series.sections.end(),
            [](const Section& a, const Section& b) { return a.index < b.index; });
  double below = 0.0;
  for (Section& s : series.sections) {
    if (s.index == 0) {  // RECONSTRUCT skips a leading section 0 (often a calibration grid)
      s.z = 0;
      continue;
    }
    s.z = below + (series.z_mid_section ? 0.5 * s.thickness : s.thickness);
    below += s.thickness;
  }
  series.z_rule = series.z_mid_section
                      ? "RECONSTRUCT: z = sum of thicknesses of the sections below + half its own (zMidSection)"
                      : "RECONSTRUCT: z = sum of thicknesses of the sections below + its own (top of section)";
}

ImageFrame image_frame(const SectionImage& image, int width, int height) {
  ImageFrame f;
  const double w = width, h = height;
  f.top_left = image.pixel_to_section({0, h});
  f.top_right = image.pixel_to_section({w, h});
  f.bottom_left = image.pixel_to_section({0, 0});
  f.affine = image.transform.is_affine();
  return f;
}

}  // namespace um
