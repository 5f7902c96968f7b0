#include "ops/aligned_cells.h"

#include <nlohmann/json.hpp>

#include <cctype>
#include <climits>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "core/errors.h"
#include "ops/gvd.h"
#include "ops/detail/file_names.h"

namespace um::ops {

namespace fs = std::filesystem;
using json = nlohmann::json;

AlignedCells aligned_cells_of(const std::vector<NamedMesh>& meshes, const GvdDiagram& gvd,
                              const AlignedCellOptions& options, Progress& progress) {
  return aligned_cells(gvd, gvd_objects_of(meshes), options, progress);
}

namespace {

// Object names in OBJ group names: spaces would split the name.
std::string obj_name(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isspace(static_cast<unsigned char>(c)) ? '_' : c;
  return out.empty() ? std::string("unnamed") : out;
}

// VTK XML inline binary: base64 of a UInt64 byte count, then base64 of the little-endian values.
void base64(const unsigned char* data, std::size_t n, std::ostream& out) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string line;
  line.reserve(4 * ((n + 2) / 3));
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned b0 = data[i], b1 = i + 1 < n ? data[i + 1] : 0u, b2 = i + 2 < n ? data[i + 2] : 0u;
    line += digits[b0 >> 2];
    line += digits[((b0 & 3u) << 4) | (b1 >> 4)];
    line += i + 1 < n ? digits[((b1 & 15u) << 2) | (b2 >> 6)] : '=';
    line += i + 2 < n ? digits[b2 & 63u] : '=';
  }
  out << line;
}

template <typename T>
void binary_array(std::ostream& out, const char* type, const char* name, int components, const std::vector<T>& values) {
  static_assert(std::is_arithmetic_v<T>);
  out << "<DataArray type=\"" << type << "\" Name=\"" << name << "\"";
  if (components > 1) out << " NumberOfComponents=\"" << components << "\"";
  out << " format=\"binary\">\n";
  const std::uint64_t bytes = values.size() * sizeof(T);
  base64(reinterpret_cast<const unsigned char*>(&bytes), sizeof bytes, out);
  base64(reinterpret_cast<const unsigned char*>(values.data()), bytes, out);
  out << "\n</DataArray>\n";
}

void write_vtu(const AlignedCells& ac, std::ostream& out) {
  const auto& cells = ac.cells;
  std::vector<double> points;
  std::vector<std::int64_t> connectivity, offsets, faces, face_offsets;
  std::vector<std::uint8_t> types(cells.size(), 42);  // VTK_POLYHEDRON
  std::int64_t base = 0;
  for (const AlignedCell& c : cells) {
    for (const Vec3& p : c.vertices) points.insert(points.end(), {p.x, p.y, p.z});
    for (std::size_t i = 0; i < c.vertices.size(); ++i) connectivity.push_back(base + static_cast<std::int64_t>(i));
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    faces.push_back(static_cast<std::int64_t>(c.faces.size()));
    for (const auto& f : c.faces) {
      faces.push_back(static_cast<std::int64_t>(f.size()));
      for (std::uint32_t i : f) faces.push_back(base + i);
    }
    face_offsets.push_back(static_cast<std::int64_t>(faces.size()));
    base += static_cast<std::int64_t>(c.vertices.size());
  }
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "<UnstructuredGrid>\n<FieldData>\n";
  // Object names as a string array (ASCII: each name's bytes, then 0).
  out << "<DataArray type=\"String\" Name=\"object_names\" NumberOfTuples=\"" << ac.object_names.size()
      << "\" format=\"ascii\">\n";
  for (const std::string& name : ac.object_names) {
    for (unsigned char ch : name) out << static_cast<int>(ch) << ' ';
    out << "0\n";
  }
  out << "</DataArray>\n</FieldData>\n";
  out << "<Piece NumberOfPoints=\"" << base << "\" NumberOfCells=\"" << cells.size() << "\">\n<Points>\n";
  binary_array(out, "Float64", "Points", 3, points);
  out << "</Points>\n<Cells>\n";
  // Indices as Int32 while they fit (half the bytes), else Int64.
  const bool narrow = faces.size() < static_cast<std::size_t>(INT32_MAX) && base < INT32_MAX;
  auto index_array = [&](const char* name, const std::vector<std::int64_t>& v) {
    if (!narrow) return binary_array(out, "Int64", name, 1, v);
    binary_array(out, "Int32", name, 1, std::vector<std::int32_t>(v.begin(), v.end()));
  };
  index_array("connectivity", connectivity);
  index_array("offsets", offsets);
  binary_array(out, "UInt8", "types", 1, types);
  index_array("faces", faces);
  index_array("faceoffsets", face_offsets);
  out << "</Cells>\n<CellData Scalars=\"object\">\n";
  auto ints = [&](auto get) {
    std::vector<std::int32_t> v;
    v.reserve(cells.size());
    for (const AlignedCell& c : cells) v.push_back(static_cast<std::int32_t>(get(c)));
    return v;
  };
  auto reals = [&](auto get) {
    std::vector<double> v;
    v.reserve(cells.size());
    for (const AlignedCell& c : cells) v.push_back(get(c));
    return v;
  };
  binary_array(out, "Int32", "object", 1, ints([](const AlignedCell& c) { return c.object; }));
  binary_array(out, "Int32", "site", 1, ints([](const AlignedCell& c) { return c.site; }));
  binary_array(out, "Int32", "boundary_pieces", 1, ints([](const AlignedCell& c) { return c.boundary_pieces; }));
  binary_array(out, "Int32", "other_objects", 1, ints([](const AlignedCell& c) { return c.other_objects; }));
  binary_array(out, "Float64", "volume", 1, reals([](const AlignedCell& c) { return c.volume; }));
  binary_array(out, "Float64", "sphericity", 1, reals([](const AlignedCell& c) { return c.sphericity; }));
  out << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

void write_obj(const AlignedCells& ac, std::ostream& out) {
  out << "# Ultramesh aligned cells: convex cells, each in one object's generalized Voronoi cell; one group per cell\n";
  std::size_t base = 1;
  for (std::size_t i = 0; i < ac.cells.size(); ++i) {
    const AlignedCell& c = ac.cells[i];
    for (const Vec3& p : c.vertices) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    const std::string object =
        c.object >= 0 && static_cast<std::size_t>(c.object) < ac.object_names.size() ? obj_name(ac.object_names[c.object]) : "none";
    out << "o cell_" << i << '_' << object << '\n';
    for (const auto& f : c.faces) {
      out << 'f';
      for (std::uint32_t v : f) out << ' ' << base + v;
      out << '\n';
    }
    base += c.vertices.size();
  }
}

}  // namespace

void write_aligned_cells(const AlignedCells& cells, const fs::path& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext != ".vtu" && ext != ".obj")
    throw InvalidInput(path.string(), 0, "aligned cells are written as .vtu or .obj, not '" + ext + "'",
                       "give -o CELLS.vtu (ParaView, VTK) or CELLS.obj");
  if (path.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
  }
  const fs::path part = path.string() + ".part";
  {
    std::ofstream out(part);
    if (!out) throw IoError(part.string() + ": cannot be written");
    out.precision(17);
    if (ext == ".vtu") write_vtu(cells, out);
    else write_obj(cells, out);
    out.flush();
    if (!out) throw IoError(part.string() + ": writing failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(part, path, ec);
  if (ec) throw IoError(path.string() + ": cannot be written (" + ec.message() + ")");
}

TetgenComparison tetgen_for_box(const std::vector<NamedMesh>& meshes, const Box3& box, const TetOptions& options,
                                const fs::path& outdir, Progress& progress) {
  TetgenComparison c;
  c.radius_edge = options.radius_edge > 0 ? options.radius_edge : 0;
  try {
    const EcsRun ecs = ecs_run(meshes, EcsBox{box.lo, box.hi}, progress);
    if (!ecs.ok()) {
      c.error = "the extracellular space of the box could not be certified: " + ecs_summary(ecs);
      return c;
    }
    const TetMesh m = tetrahedralize(meshes, &ecs, options, outdir, "aligned-cells --compare-tetgen", progress);
    c.ran = true;
    c.tetrahedra = m.tets.size();
    c.nodes = m.nodes.size();
    c.seconds = m.seconds;
    c.command = m.tetgen_command;
  } catch (const Cancelled&) {
    throw;
  } catch (const std::exception& e) {
    c.error = e.what();
  }
  return c;
}

std::string aligned_cells_json(const AlignedCells& ac, const GvdDiagram& gvd, const AlignedCellOptions& options,
                               const std::vector<TetgenComparison>& tetgen, const std::string& command,
                               const std::string& source, double wall_seconds) {
  const AlignedCellStatistics& st = ac.statistics;
  std::vector<std::size_t> per_object(ac.object_names.size(), 0);
  std::size_t unassigned = 0;
  for (const AlignedCell& c : ac.cells) {
    if (c.object >= 0 && static_cast<std::size_t>(c.object) < per_object.size()) ++per_object[c.object];
    else ++unassigned;
  }
  json objects = json::array();
  for (std::size_t o = 0; o < per_object.size(); ++o) objects.push_back({{"name", ac.object_names[o]}, {"cells", per_object[o]}});
  json tets = json::array();
  for (const TetgenComparison& t : tetgen) {
    json j{{"radius_edge", t.radius_edge}, {"ran", t.ran}};
    if (t.ran) {
      j["tetrahedra"] = t.tetrahedra;
      j["nodes"] = t.nodes;
      j["seconds"] = t.seconds;
      j["command"] = t.command;
      j["tetrahedra_per_aligned_cell"] = st.cells ? static_cast<double>(t.tetrahedra) / static_cast<double>(st.cells) : 0.0;
    } else {
      j["error"] = t.error;
    }
    tets.push_back(j);
  }
  json report{
      {"command", command},
      {"source", source},
      {"box", {st.box.lo.x, st.box.lo.y, st.box.lo.z, st.box.hi.x, st.box.hi.y, st.box.hi.z}},
      {"options", {{"margin", options.margin}, {"site_spacing", options.site_spacing},
                   {"gvd_tolerance", options.gvd_tolerance},
                   {"gvd_tolerance_leaves", options.gvd_tolerance_leaves},
                   {"max_boundary_splits", options.max_boundary_splits}}},
      {"gvd", {{"points", gvd.points().size()}, {"facets", gvd.facets().size()}, {"separated", gvd.statistics().separated()},
               {"depth_reached", gvd.statistics().depth_reached}}},
      {"sites", st.sites},
      {"voronoi_cells", st.voronoi_cells},
      {"gvd_cuts", st.gvd_cuts},
      {"rejoined", st.rejoined},
      {"slivers_given_back", st.slivers_given_back},
      {"merged", st.merged},
      {"boundary_splits", st.boundary_splits},
      {"cells", st.cells},
      {"cells_of_no_volume_left_out", st.cells_of_no_volume},
      {"volume_of_cells_left_out", st.volume_of_no_volume_cells},
      {"cells_meeting_boundary", st.cells_meeting_boundary},
      {"cells_with_several_boundary_pieces", st.cells_with_several_pieces},
      {"cells_meeting_other_objects", st.cells_meeting_other_objects},
      {"pieces_labelled_by_point_query", st.unlabelled_by_gvd},
      {"label_conflicts", st.label_conflicts},
      {"aligned", st.aligned()},
      {"volume", {{"box", st.box_volume}, {"cells", st.cells_volume},
                  {"relative_difference", st.box_volume > 0 ? (st.cells_volume - st.box_volume) / st.box_volume : 0.0},
                  {"cell_min", st.volume_min}, {"cell_median", st.volume_median}, {"cell_max", st.volume_max}}},
      {"sphericity", {{"min", st.sphericity_min}, {"p05", st.sphericity_p05}, {"median", st.sphericity_median},
                      {"mean", st.sphericity_mean}}},
      {"faces_per_cell", {{"mean", st.faces_mean}, {"max", st.faces_max}}},
      {"cells_without_object", unassigned},
      {"objects", objects},
      {"tetgen", tets},
      {"times", {{"voronoi_s", st.seconds_voronoi}, {"cells_s", st.seconds_cells}}},
      {"wall_seconds", wall_seconds}};
  return report.dump(2) + "\n";
}

std::string aligned_cells_summary(const AlignedCells& ac, const std::vector<TetgenComparison>& tetgen) {
  const AlignedCellStatistics& st = ac.statistics;
  std::ostringstream s;
  s.precision(4);
  s << st.cells << " aligned cells from " << st.voronoi_cells << " Voronoi cells of " << st.sites
    << " GVD vertices (" << st.gvd_cuts << " GVD cuts, " << st.rejoined + st.merged << " joined again, " << st.boundary_splits
    << " splits for one boundary piece); " << st.cells_meeting_boundary << " meet a boundary; sphericity median "
    << st.sphericity_median << ", 5th percentile " << st.sphericity_p05 << "; volume "
    << st.cells_volume << " of the box's " << st.box_volume << "\n";
  if (st.aligned())
    s << "every cell is convex and meets at most one piece of one object's boundary\n";
  else
    s << "not aligned everywhere: " << st.cells_with_several_pieces << " cell(s) still meet several pieces of their "
      << "object's boundary, " << st.cells_meeting_other_objects << " meet another object's boundary, "
      << st.label_conflicts << " touch GVD facets that disagree on the object\n";
  for (const TetgenComparison& t : tetgen) {
    if (t.ran)
      s << "TetGen (" << (t.radius_edge > 0 ? "-q " + std::to_string(t.radius_edge).substr(0, 4) : std::string("no quality bound"))
        << ") needs " << t.tetrahedra << " tetrahedra for the same box ("
        << (st.cells ? static_cast<double>(t.tetrahedra) / static_cast<double>(st.cells) : 0.0)
        << " per aligned cell), " << t.seconds << " s\n";
    else
      s << "TetGen did not run: " << t.error << "\n";
  }
  return s.str();
}

}  // namespace um::ops
