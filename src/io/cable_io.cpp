#include "io/cable_io.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "io/text_scan.h"

namespace um {

namespace {

constexpr double kPi = CableModel::kPi;

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

/// The d_lambda rule (Hines and Carnevale): segments no longer than a tenth of the AC length
/// constant at 100 Hz, odd.
int nseg_d_lambda(double length_um, double diam_um) {
  const double ra = 35.4, cm = 1.0, f = 100.0;
  if (!(diam_um > 0) || !(length_um > 0)) return 1;
  const double lambda_f = 1e5 * std::sqrt(diam_um / (4 * kPi * f * ra * cm));
  return static_cast<int>((length_um / (0.1 * lambda_f) + 0.9) / 2) * 2 + 1;
}

/// The index of the point of a polyline nearest (by arc length) to the fraction x of its length.
std::size_t polyline_point_at(const std::vector<Vec3>& line, double x) {
  double total = 0;
  for (std::size_t k = 1; k < line.size(); ++k) total += norm(line[k] - line[k - 1]);
  if (line.size() <= 1 || !(total > 0)) return x < 0.5 ? 0 : line.size() - 1;
  const double target = x * total;
  double along = 0, best = -1;
  std::size_t best_k = 0;
  for (std::size_t k = 0; k < line.size(); ++k) {
    if (k > 0) along += norm(line[k] - line[k - 1]);
    const double d = std::fabs(along - target);
    if (best < 0 || d < best) best = d, best_k = k;
  }
  return best_k;
}

struct SwcPoint {
  Vec3 p;
  double radius;
  long parent;  // 1-based SWC id, -1 for none
};

/// The SWC samples of the model, in microns. Points follow each section's axis; the section's
/// radius is the one for which the frustums NEURON builds from them (Import3d keeps every point,
/// and a section's first point hangs from its parent's point) have the region's area, bounded to
/// [1/4, 4] times the equivalent cylinder's radius.
std::vector<SwcPoint> swc_points(const CableModel& model, double scale, int tree_root) {
  std::vector<SwcPoint> pts;
  const std::vector<int> root_of = model.section_roots();
  // Per section: the 1-based ids of its points and the full axis (microns) they lie on, with
  // the point ids along it (a section's first point may be its parent's).
  std::vector<std::vector<Vec3>> full_axis(model.sections.size());
  std::vector<std::vector<long>> ids_on_axis(model.sections.size());
  for (std::size_t i = 0; i < model.sections.size(); ++i) {
    if (root_of[i] != tree_root) continue;
    const CableSection& s = model.sections[i];
    std::vector<Vec3> axis;
    for (const Vec3& p : s.axis) axis.push_back(scale * p);
    // An axis of no length (a blob with no interface) gets its equivalent length along x.
    if (axis.size() < 2 || !(s.axis_length > 0)) {
      axis.resize(1);
      axis.push_back(axis[0] + Vec3{s.length * scale, 0, 0});
    }
    long parent = -1;
    double link = 0, parent_radius = 0;
    if (s.parent >= 0) {
      parent = ids_on_axis[s.parent][polyline_point_at(full_axis[s.parent], s.parent_x)];
      const SwcPoint& pp = pts[static_cast<std::size_t>(parent - 1)];
      // A first point on the parent's point would make a zero-length frustum, an annulus of
      // area pi |r_parent^2 - r^2| in NEURON: the section starts from the parent's point instead.
      if (norm(axis[0] - pp.p) <= 1e-9 * (1 + norm(pp.p)) && axis.size() > 1) {
        axis.erase(axis.begin());
        full_axis[i].push_back(pp.p);
        ids_on_axis[i].push_back(parent);
      }
      link = norm(axis[0] - pp.p);
      parent_radius = pp.radius;
    }
    double own = 0;
    for (std::size_t k = 1; k < axis.size(); ++k) own += norm(axis[k] - axis[k - 1]);
    const double area = s.area * scale * scale;
    auto frustum_area = [&](double r) {
      const double to_parent =
          parent < 0 ? 0.0 : kPi * (parent_radius + r) * std::sqrt((parent_radius - r) * (parent_radius - r) + link * link);
      return to_parent + 2 * kPi * r * own;
    };
    const double r_eq = 0.5 * s.diameter * scale;
    double lo = 0.25 * r_eq, hi = 4 * r_eq, r = r_eq;
    if (frustum_area(lo) >= area) r = lo;
    else if (frustum_area(hi) <= area) r = hi;
    else {
      for (int it = 0; it < 100; ++it) {
        r = 0.5 * (lo + hi);
        (frustum_area(r) < area ? lo : hi) = r;
      }
    }
    for (std::size_t k = 0; k < axis.size(); ++k) {
      pts.push_back({axis[k], r, k == 0 ? parent : static_cast<long>(pts.size())});
      full_axis[i].push_back(axis[k]);
      ids_on_axis[i].push_back(static_cast<long>(pts.size()));
    }
  }
  return pts;
}

const std::set<std::string>& hoc_taken_names() {
  static const std::set<std::string> names{
      "L", "diam", "nseg", "Ra", "cm", "v", "t", "dt", "x", "y", "z", "area", "ri", "celsius", "secname",
      "access", "create", "connect", "insert", "uninsert", "forall", "forsec", "ifsec", "objref", "objectvar",
      "proc", "func", "iterator", "return", "break", "continue", "stop", "if", "else", "for", "while",
      "double", "strdef", "print", "delete", "read", "debug", "em", "depvar", "eqn", "local", "help",
      "begintemplate", "endtemplate", "public", "external", "new", "setpointer", "soma", "dend", "axon",
      "PI", "E", "GAMMA", "DEG", "PHI", "FARADAY", "R", "pt3dadd", "n3d", "hoc_ac_"};
  return names;
}

}  // namespace

std::string hoc_identifier(const std::string& object_name) {
  std::string id;
  for (char c : object_name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    id += ok ? c : '_';
  }
  if (id.empty()) id = "object";
  if (!((id[0] >= 'a' && id[0] <= 'z') || (id[0] >= 'A' && id[0] <= 'Z'))) id = "n" + id;
  if (hoc_taken_names().count(id)) id += "_sec";
  return id;
}

std::string cable_hoc(const CableModel& model, const std::string& object_name, double scale,
                      const std::string& source) {
  const std::string id = hoc_identifier(object_name);
  std::string out;
  out += "// Ultramesh cable model of \"" + object_name + "\" from " + source + "\n";
  out += "// " + std::to_string(model.sections.size()) +
         " sections. Each is the cylinder with its mesh region's lateral area and volume\n";
  out += "// (L = A^2 / (4 pi V), diam = 4 V / A, microns); NAME_regions.csv and the section\n";
  out += "// property of NAME_sections.ply map every section to its triangles.\n";
  out += "// mesh area " + num(model.mesh_area * scale * scale) + " um2, volume " +
         num(model.mesh_volume * scale * scale * scale) + " um3; cable area " +
         num(model.cable_area() * scale * scale) + " um2, volume " + num(model.cable_volume() * scale * scale * scale) +
         " um3\n";
  if (model.cycles_cut > 0)
    out += "// " + std::to_string(model.cycles_cut) +
           " interface(s) were cut to break cycles of the mesh (handles); see the regions table\n";
  out += "\ncreate " + id + "[" + std::to_string(model.sections.size()) + "]\n\n";
  for (std::size_t i = 0; i < model.sections.size(); ++i) {
    const CableSection& s = model.sections[i];
    const double L = s.length * scale, d = s.diameter * scale;
    out += id + "[" + std::to_string(i) + "] {\n  L = " + num(L) + "\n  diam = " + num(d) +
           "\n  nseg = " + std::to_string(nseg_d_lambda(L, d)) + "\n}\n";
  }
  out += "\n";
  for (std::size_t i = 0; i < model.sections.size(); ++i) {
    const CableSection& s = model.sections[i];
    if (s.parent < 0) continue;
    out += "connect " + id + "[" + std::to_string(i) + "](0), " + id + "[" + std::to_string(s.parent) + "](" +
           num(s.parent_x) + ")\n";
  }
  return out;
}

std::vector<int> cable_trees(const CableModel& model) {
  std::vector<int> roots;
  std::vector<double> area(model.sections.size(), 0.0);
  const std::vector<int> root_of = model.section_roots();
  for (std::size_t i = 0; i < model.sections.size(); ++i) {
    if (model.sections[i].parent < 0) roots.push_back(static_cast<int>(i));
    area[root_of[i]] += model.sections[i].area;
  }
  std::stable_sort(roots.begin(), roots.end(), [&](int a, int b) { return area[a] > area[b]; });
  return roots;
}

std::string cable_swc(const CableModel& model, const std::string& object_name, double scale, const std::string& source,
                      int tree_root) {
  std::string out = "# Ultramesh cable model of \"" + object_name + "\" from " + source + "\n";
  out += "# id type x y z radius parent (microns; type 3 = dendrite). Points run along each section's\n";
  out += "# axis; its radius gives NEURON's frustums the mesh region's area (the volume then differs,\n";
  out += "# see report.json); NAME.hoc keeps both area and volume.\n";
  const auto pts = swc_points(model, scale, tree_root);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    out += std::to_string(i + 1) + " 3 ";
    io::append_xyz(out, pts[i].p.x, pts[i].p.y, pts[i].p.z);
    out += " " + num(pts[i].radius) + " " + std::to_string(pts[i].parent) + "\n";
  }
  return out;
}

SwcFigures swc_figures(const CableModel& model, double scale) {
  SwcFigures f;
  std::vector<SwcPoint> pts;
  for (int root : cable_trees(model)) {
    const auto tree = swc_points(model, scale, root);
    const long offset = static_cast<long>(pts.size());
    for (SwcPoint p : tree) {
      if (p.parent > 0) p.parent += offset;
      pts.push_back(p);
    }
  }
  for (const SwcPoint& p : pts) {
    if (p.parent < 0) continue;
    const SwcPoint& q = pts[static_cast<std::size_t>(p.parent - 1)];
    const double h = norm(p.p - q.p), r1 = q.radius, r2 = p.radius;
    f.length += h;
    f.area += kPi * (r1 + r2) * std::sqrt((r1 - r2) * (r1 - r2) + h * h);
    f.volume += kPi * h * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0;
  }
  return f;
}

std::string cable_regions_csv(const CableModel& model, const std::string& object_name, double scale) {
  const std::string id = hoc_identifier(object_name);
  std::string out =
      "section,name,parent,parent_x,L_um,diam_um,area_um2,volume_um3,axis_length_um,triangles,interfaces\n";
  for (std::size_t i = 0; i < model.sections.size(); ++i) {
    const CableSection& s = model.sections[i];
    out += std::to_string(i) + "," + id + "[" + std::to_string(i) + "]," + std::to_string(s.parent) + "," +
           num(s.parent_x) + "," + num(s.length * scale) + "," + num(s.diameter * scale) + "," +
           num(s.area * scale * scale) + "," + num(s.volume * scale * scale * scale) + "," +
           num(s.axis_length * scale) + "," + std::to_string(s.triangles) + ",";
    for (std::size_t k = 0; k < s.interfaces.size(); ++k) out += (k ? " " : "") + std::to_string(s.interfaces[k]);
    out += "\n";
  }
  out += "\ninterface,section_a,section_b,cut,edges,perimeter_um,cx_um,cy_um,cz_um\n";
  for (std::size_t g = 0; g < model.interfaces.size(); ++g) {
    const CableInterface& c = model.interfaces[g];
    out += std::to_string(g) + "," + std::to_string(c.a) + "," + std::to_string(c.b) + "," + (c.cut ? "1" : "0") +
           "," + std::to_string(c.edges) + "," + num(c.perimeter * scale) + "," + num(c.centroid.x * scale) + "," +
           num(c.centroid.y * scale) + "," + num(c.centroid.z * scale) + "\n";
  }
  return out;
}

}  // namespace um
