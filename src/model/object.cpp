#include "model/object.h"

#include <algorithm>
#include <unordered_map>

#include "model/series.h"

namespace um {

std::vector<Object> collect_objects(const Series& series) {
  std::vector<Object> objects;
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t si = 0; si < series.sections.size(); ++si) {
    const auto& contours = series.sections[si].contours;
    for (std::size_t ci = 0; ci < contours.size(); ++ci) {
      const Contour& c = contours[ci];
      auto [it, inserted] = by_name.try_emplace(c.name, objects.size());
      if (inserted) {
        Object o;
        o.id = objects.size() + 1;
        o.name = c.name;
        o.color = c.border;
        objects.push_back(std::move(o));
      }
      Object& o = objects[it->second];
      (c.closed ? o.contours : o.open_traces).push_back({si, ci});
    }
  }
  // Objects that only own open traces are lines, not objects to reconstruct: keep them last.
  std::stable_partition(objects.begin(), objects.end(),
                        [](const Object& o) { return !o.contours.empty(); });
  return objects;
}

}  // namespace um
