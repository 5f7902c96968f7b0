#include "ops/gvd.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "core/errors.h"
#include "ops/detail/file_names.h"

namespace um::ops {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::vector<GvdMeshObject> gvd_objects_of(const std::vector<NamedMesh>& meshes) {
  std::vector<GvdMeshObject> objects;
  objects.reserve(meshes.size());
  for (const NamedMesh& m : meshes) objects.push_back({m.name, m.mesh});
  return objects;
}

GvdDiagram gvd_of_meshes(const std::vector<NamedMesh>& meshes, const GvdOptions& options, Progress& progress) {
  return GvdDiagram::of_meshes(gvd_objects_of(meshes), options, progress);
}

GvdDiagram gvd_of_section(const Series& series, int section, const GvdOptions& options, Progress& progress) {
  const Section* s = series.find_section(section);
  if (!s)
    throw InvalidInput("", 0, "the series has no section " + std::to_string(section),
                       "give --section with one of its section numbers (`ultramesh-cli info` lists them)");
  std::map<std::string, std::size_t> index;
  std::vector<GvdPolygonObject> objects;
  for (const Contour& c : s->contours) {
    if (!c.closed || c.points.size() < 3) continue;
    auto [it, fresh] = index.emplace(c.name, objects.size());
    if (fresh) objects.push_back({c.name, {}});
    objects[it->second].rings.push_back(c.points);
  }
  if (objects.size() < 2)
    throw InvalidInput(s->source_file, 0,
                       "section " + std::to_string(section) + " has " + std::to_string(objects.size()) +
                           " object(s) with closed contours; a GVD needs two or more",
                       "choose another section");
  return GvdDiagram::of_polygons(objects, options, progress);
}

namespace {

std::ofstream open_for_writing(const fs::path& path) {
  if (path.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
  }
  std::ofstream out(path);
  if (!out) throw IoError(path.string() + ": cannot be written");
  out.precision(17);
  return out;
}

}  // namespace

void write_gvd(const GvdDiagram& gvd, const fs::path& path) {
  const std::string ext = detail::lower_extension(path);
  const bool planar = gvd.dimension() == 2;
  const auto& pts = gvd.points();
  const auto& facets = gvd.facets();
  if (ext == ".obj") {
    std::ofstream out = open_for_writing(path);
    out << "# Ultramesh generalized Voronoi diagram: one group per object's cell, facets oriented into the cell\n";
    for (const Vec3& p : pts) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    const auto& names = gvd.object_names();
    // Each cell's facets, found in one pass (a forest has thousands of cells).
    std::vector<std::vector<std::uint32_t>> of_cell(names.size());
    for (std::uint32_t i = 0; i < facets.size(); ++i) {
      if (facets[i].inner >= 0) of_cell[facets[i].inner].push_back(i);
      if (facets[i].outer >= 0 && facets[i].outer != facets[i].inner) of_cell[facets[i].outer].push_back(i);
    }
    for (std::size_t o = 0; o < names.size(); ++o) {
      out << "o " << (names[o].empty() ? "object" + std::to_string(o) : names[o]) << '\n';
      for (std::uint32_t i : of_cell[o]) {
        const GvdFacet& f = facets[i];
        const bool in = f.inner == static_cast<std::int32_t>(o);
        if (planar) {
          out << "l " << (in ? f.v[0] : f.v[1]) + 1 << ' ' << (in ? f.v[1] : f.v[0]) + 1 << '\n';
        } else {
          out << "f " << f.v[0] + 1 << ' ' << (in ? f.v[1] : f.v[2]) + 1 << ' ' << (in ? f.v[2] : f.v[1]) + 1 << '\n';
        }
      }
    }
    if (!out) throw IoError(path.string() + ": write failed");
  } else if (ext == ".ply") {
    std::ofstream out = open_for_writing(path);
    out << "ply\nformat ascii 1.0\ncomment Ultramesh generalized Voronoi diagram: inner/outer are object indices";
    for (std::size_t o = 0; o < gvd.object_names().size(); ++o) out << "\ncomment object " << o << ' ' << gvd.object_names()[o];
    out << "\nelement vertex " << pts.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
    if (planar)
      out << "element edge " << facets.size() << "\nproperty int vertex1\nproperty int vertex2\n";
    else
      out << "element face " << facets.size() << "\nproperty list uchar int vertex_indices\n";
    out << "property int inner\nproperty int outer\nend_header\n";
    for (const Vec3& p : pts) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (const GvdFacet& f : facets) {
      if (planar) out << f.v[0] << ' ' << f.v[1];
      else out << "3 " << f.v[0] << ' ' << f.v[1] << ' ' << f.v[2];
      out << ' ' << f.inner << ' ' << f.outer << '\n';
    }
    if (!out) throw IoError(path.string() + ": write failed");
  } else if (ext == ".vtk") {
    std::ofstream out = open_for_writing(path);
    out << "# vtk DataFile Version 3.0\nUltramesh generalized Voronoi diagram\nASCII\nDATASET POLYDATA\nPOINTS "
        << pts.size() << " double\n";
    for (const Vec3& p : pts) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
    const int n = planar ? 2 : 3;
    out << (planar ? "LINES " : "POLYGONS ") << facets.size() << ' ' << facets.size() * (n + 1) << '\n';
    for (const GvdFacet& f : facets) {
      out << n;
      for (int k = 0; k < n; ++k) out << ' ' << f.v[k];
      out << '\n';
    }
    out << "CELL_DATA " << facets.size() << "\nSCALARS inner int 1\nLOOKUP_TABLE default\n";
    for (const GvdFacet& f : facets) out << f.inner << '\n';
    out << "SCALARS outer int 1\nLOOKUP_TABLE default\n";
    for (const GvdFacet& f : facets) out << f.outer << '\n';
    if (!out) throw IoError(path.string() + ": write failed");
  } else {
    throw InvalidInput(path.string(), 0, "unknown GVD file type '" + ext + "'", "use .obj, .ply or .vtk");
  }
}

std::string gvd_report_json(const GvdDiagram& gvd, const GvdOptions& options, const std::string& command,
                            const std::string& source, double wall_seconds) {
  const GvdStatistics& st = gvd.statistics();
  const auto& names = gvd.object_names();
  std::vector<json> per(names.size());
  std::vector<json> neighbours(names.size(), json::array());
  std::vector<std::size_t> facets(names.size(), 0);
  for (const GvdFacet& f : gvd.facets()) {
    if (f.inner >= 0) ++facets[f.inner];
    if (f.outer >= 0) ++facets[f.outer];
  }
  for (const auto& a : gvd.adjacency()) {
    if (a.a < 0 || a.b < 0) continue;
    neighbours[a.a].push_back({{"name", names[a.b]}, {"shared", a.measure}});
    neighbours[a.b].push_back({{"name", names[a.a]}, {"shared", a.measure}});
  }
  json objects = json::array();
  for (std::size_t o = 0; o < names.size(); ++o)
    objects.push_back({{"name", names[o]}, {"cell_facets", facets[o]}, {"neighbours", neighbours[o]}});
  json report{{"command", command},
              {"source", source},
              {"dimension", st.dimension},
              {"options", {{"max_depth", options.max_depth}, {"margin", options.margin}, {"max_leaves", options.max_leaves},
                           {"max_refinement_rounds", options.max_refinement_rounds}}},
              {"octree", {{"depth_reached", st.depth_reached},
                          {"leaves", st.leaves},
                          {"nonempty_leaves", st.nonempty_leaves},
                          {"vertices", st.vertices},
                          {"closest_points", st.closest_points},
                          {"memory_bytes", st.memory_bytes},
                          {"uniform_grid_cells_at_finest_leaf", st.uniform_cells}}},
              {"refinement_rounds", st.refinement_rounds},
              {"refinement_stopped_at_leaf_budget", st.refinement_stopped_at_budget},
              {"unresolved_leaves", st.unresolved_leaves},
              {"unseparated_leaves", st.unseparated_leaves},
              {"ambiguous_faces", st.ambiguous_faces},
              {"separated", st.separated()},
              {"gvd", {{"points", gvd.points().size()}, {"facets", gvd.facets().size()}}},
              {"objects", objects},
              {"times", {{"octree_s", st.seconds_octree},
                         {"distance_s", st.seconds_distance},
                         {"refinement_s", st.seconds_refinement},
                         {"surface_s", st.seconds_surface}}},
              {"wall_seconds", wall_seconds}};
  return report.dump(2) + "\n";
}

GvdComplex read_gvd_complex(const fs::path& obj) {
  std::ifstream in(obj);
  if (!in) throw IoError(obj.string() + ": cannot be read");
  GvdComplex c;
  std::string line;
  std::size_t number = 0;
  std::vector<std::vector<long>> polylines;
  std::vector<std::size_t> where;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      Vec3 p;
      if (!(ls >> p.x >> p.y >> p.z))
        throw InvalidInput(obj.string(), static_cast<int>(number), "a vertex needs three coordinates", "fix or rewrite the file");
      c.points.push_back(p);
    } else if (tag == "f" || tag == "l") {
      std::vector<long> ids;
      std::string item;
      while (ls >> item) {
        try {
          ids.push_back(std::stol(item.substr(0, item.find('/'))));
        } catch (const std::exception&) {
          throw InvalidInput(obj.string(), static_cast<int>(number), "'" + item + "' is not a vertex index");
        }
      }
      if (ids.size() < 2) throw InvalidInput(obj.string(), static_cast<int>(number), "a face or line needs two or more vertices");
      if (tag == "f") ids.push_back(ids.front());  // closed
      polylines.push_back(std::move(ids));
      where.push_back(number);
    }
  }
  const long n = static_cast<long>(c.points.size());
  for (std::size_t k = 0; k < polylines.size(); ++k) {
    auto& ids = polylines[k];
    for (long& i : ids) {
      i = i < 0 ? n + i : i - 1;
      if (i < 0 || i >= n)
        throw InvalidInput(obj.string(), static_cast<int>(where[k]), "a vertex index is out of range (" + std::to_string(n) + " vertices)");
    }
    for (std::size_t j = 0; j + 1 < ids.size(); ++j)
      if (ids[j] != ids[j + 1])
        c.edges.push_back(std::minmax(static_cast<std::uint32_t>(ids[j]), static_cast<std::uint32_t>(ids[j + 1])));
  }
  std::sort(c.edges.begin(), c.edges.end());
  c.edges.erase(std::unique(c.edges.begin(), c.edges.end()), c.edges.end());
  if (c.edges.empty()) throw InvalidInput(obj.string(), 0, "no faces or lines: not a GVD complex", "write one with `ultramesh-cli gvd ... -o GVD.obj`");
  return c;
}

std::vector<NamedMesh> exploded_meshes(const std::vector<NamedMesh>& meshes, const GvdDiagram& gvd,
                                       const std::string& anchor, double lambda) {
  std::int32_t a = -1;
  std::string known;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (meshes[i].name == anchor) a = static_cast<std::int32_t>(i);
    known += (i ? ", " : "") + meshes[i].name;
  }
  if (a < 0) throw InvalidInput("", 0, "no object named '" + anchor + "'", "give --anchor one of: " + known);
  const std::vector<Vec3> d = gvd.explode(a, lambda);
  std::vector<NamedMesh> out = meshes;
  for (std::size_t i = 0; i < out.size(); ++i)
    for (Vec3& p : out[i].mesh.positions()) p = p + d[i];
  return out;
}

}  // namespace um::ops
