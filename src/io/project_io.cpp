#include "io/project_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <set>
#include <system_error>

#include "core/errors.h"
#include "io/detail/hdf5_support.h"

namespace um {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using detail::Hdf5Handle;
using detail::hdf5_last_error;

constexpr const char* kFormat = "ultramesh-project";
constexpr int kVersion = 1;
constexpr hsize_t kChunkRows = 1 << 16;

// ---- JSON of the small parts ----------------------------------------------------------------

json color_json(const Color& c) { return json::array({c.r, c.g, c.b}); }
Color color_of(const json& j) { return {j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>()}; }
json vec2_list(const std::vector<Vec2>& v) {
  json a = json::array();
  for (const Vec2& p : v) a.push_back(json::array({p.x, p.y}));
  return a;
}
std::vector<Vec2> vec2_list_of(const json& j) {
  std::vector<Vec2> v;
  for (const json& p : j) v.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
  return v;
}
json vec3_json(const Vec3& p) { return json::array({p.x, p.y, p.z}); }
Vec3 vec3_of(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }
json transform_json(const SectionTransform& t) { return {{"dim", t.dim}, {"a", t.a}, {"b", t.b}}; }
SectionTransform transform_of(const json& j) {
  SectionTransform t;
  t.dim = j.at("dim").get<int>();
  t.a = j.at("a").get<std::array<double, 6>>();
  t.b = j.at("b").get<std::array<double, 6>>();
  return t;
}

/// A contour's attributes; its points go to the bulk arrays (or inline for the palette).
json contour_json(const Contour& c) {
  return {{"name", c.name},         {"closed", c.closed},         {"transform", transform_json(c.transform)},
          {"border", color_json(c.border)}, {"fill", color_json(c.fill)}, {"mode", c.mode},
          {"hidden", c.hidden},     {"simplified", c.simplified}, {"comment", c.comment},
          {"source_line", c.source_line}};
}
Contour contour_of(const json& j) {
  Contour c;
  c.name = j.at("name").get<std::string>();
  c.closed = j.at("closed").get<bool>();
  c.transform = transform_of(j.at("transform"));
  c.border = color_of(j.at("border"));
  c.fill = color_of(j.at("fill"));
  c.mode = j.at("mode").get<int>();
  c.hidden = j.at("hidden").get<bool>();
  c.simplified = j.at("simplified").get<bool>();
  c.comment = j.at("comment").get<std::string>();
  c.source_line = j.at("source_line").get<int>();
  return c;
}

json image_json(const SectionImage& im) {
  return {{"src", im.src},
          {"mag", im.mag},
          {"transform", transform_json(im.transform)},
          {"domain_pixels", vec2_list(im.domain_pixels)},
          {"domain", vec2_list(im.domain)},
          {"domain_name", im.domain_name},
          {"contrast", im.contrast},
          {"brightness", im.brightness},
          {"rgb", {im.red, im.green, im.blue}},
          {"proxy_src", im.proxy_src},
          {"proxy_scale", im.proxy_scale}};
}
SectionImage image_of(const json& j) {
  SectionImage im;
  im.src = j.at("src").get<std::string>();
  im.mag = j.at("mag").get<double>();
  im.transform = transform_of(j.at("transform"));
  im.domain_pixels = vec2_list_of(j.at("domain_pixels"));
  im.domain = vec2_list_of(j.at("domain"));
  im.domain_name = j.at("domain_name").get<std::string>();
  im.contrast = j.at("contrast").get<double>();
  im.brightness = j.at("brightness").get<double>();
  im.red = j.at("rgb").at(0).get<bool>();
  im.green = j.at("rgb").at(1).get<bool>();
  im.blue = j.at("rgb").at(2).get<bool>();
  im.proxy_src = j.at("proxy_src").get<std::string>();
  im.proxy_scale = j.at("proxy_scale").get<double>();
  return im;
}

json refs_json(const std::vector<ContourRef>& refs) {
  json a = json::array();
  for (const ContourRef& r : refs) a.push_back(json::array({r.section, r.contour}));
  return a;
}
std::vector<ContourRef> refs_of(const json& j) {
  std::vector<ContourRef> refs;
  for (const json& r : j) refs.push_back({r.at(0).get<std::size_t>(), r.at(1).get<std::size_t>()});
  return refs;
}

json figures_json(const SurfaceFigures& f) {
  json failing = json::array();
  for (const auto& [name, gap] : f.forest_failing) failing.push_back(json::array({name, gap}));
  return {{"measured", f.measured},
          {"area", f.area},
          {"volume", f.volume},
          {"genus", f.genus},
          {"components", f.components},
          {"triangles", f.triangles},
          {"certified", f.certified},
          {"problem", f.problem},
          {"min_angle_deg", f.min_angle_deg},
          {"contour_deviation", f.contour_deviation},
          {"forest_checked", f.forest_checked},
          {"forest_delta", f.forest_delta},
          {"forest_failing", failing}};
}
SurfaceFigures figures_of(const json& j) {
  SurfaceFigures f;
  f.measured = j.at("measured").get<bool>();
  f.area = j.at("area").get<double>();
  f.volume = j.at("volume").get<double>();
  f.genus = j.at("genus").get<int>();
  f.components = j.at("components").get<std::size_t>();
  f.triangles = j.at("triangles").get<std::size_t>();
  f.certified = j.at("certified").get<bool>();
  f.problem = j.at("problem").get<std::string>();
  f.min_angle_deg = j.at("min_angle_deg").get<double>();
  f.contour_deviation = j.at("contour_deviation").get<double>();
  f.forest_checked = j.at("forest_checked").get<bool>();
  f.forest_delta = j.at("forest_delta").get<double>();
  for (const json& p : j.at("forest_failing")) f.forest_failing.emplace_back(p.at(0).get<std::string>(), p.at(1).get<double>());
  return f;
}

/// A cable model but its per-triangle sections (bulk).
json cable_json(const CableModel& m) {
  json sections = json::array(), interfaces = json::array(), axes = json::array();
  for (const CableSection& s : m.sections) {
    json axis = json::array();
    for (const Vec3& p : s.axis) axis.push_back(vec3_json(p));
    sections.push_back({{"parent", s.parent},
                        {"parent_x", s.parent_x},
                        {"parent_interface", s.parent_interface},
                        {"area", s.area},
                        {"volume", s.volume},
                        {"length", s.length},
                        {"diameter", s.diameter},
                        {"axis_length", s.axis_length},
                        {"axis", axis},
                        {"triangles", s.triangles},
                        {"interfaces", s.interfaces}});
  }
  for (const CableInterface& i : m.interfaces)
    interfaces.push_back({{"a", i.a}, {"b", i.b}, {"edges", i.edges}, {"perimeter", i.perimeter},
                          {"centroid", vec3_json(i.centroid)}, {"cut", i.cut}});
  return {{"sections", sections},
          {"interfaces", interfaces},
          {"mesh_area", m.mesh_area},
          {"mesh_volume", m.mesh_volume},
          {"counts",
           {m.skeleton_vertices, m.skeleton_edges, m.contraction_iterations, m.initial_regions, m.merged_illegal,
            m.merged_short, m.cavities_merged, m.planes_cut, m.planes_kept, m.cycles_cut, m.components,
            m.handles_inside_sections}},
          {"genus", m.genus},
          {"input_self_intersecting_pairs", m.input_self_intersecting_pairs},
          {"input_degenerate_triangles", m.input_degenerate_triangles},
          {"seconds", {m.seconds_contraction, m.seconds_regions, m.seconds_fitting}},
          {"warnings", m.warnings}};
}
CableModel cable_of(const json& j) {
  CableModel m;
  for (const json& s : j.at("sections")) {
    CableSection c;
    c.parent = s.at("parent").get<int>();
    c.parent_x = s.at("parent_x").get<double>();
    c.parent_interface = s.at("parent_interface").get<int>();
    c.area = s.at("area").get<double>();
    c.volume = s.at("volume").get<double>();
    c.length = s.at("length").get<double>();
    c.diameter = s.at("diameter").get<double>();
    c.axis_length = s.at("axis_length").get<double>();
    for (const json& p : s.at("axis")) c.axis.push_back(vec3_of(p));
    c.triangles = s.at("triangles").get<std::size_t>();
    c.interfaces = s.at("interfaces").get<std::vector<int>>();
    m.sections.push_back(std::move(c));
  }
  for (const json& i : j.at("interfaces")) {
    CableInterface c;
    c.a = i.at("a").get<int>();
    c.b = i.at("b").get<int>();
    c.edges = i.at("edges").get<std::size_t>();
    c.perimeter = i.at("perimeter").get<double>();
    c.centroid = vec3_of(i.at("centroid"));
    c.cut = i.at("cut").get<bool>();
    m.interfaces.push_back(c);
  }
  m.mesh_area = j.at("mesh_area").get<double>();
  m.mesh_volume = j.at("mesh_volume").get<double>();
  const auto counts = j.at("counts").get<std::vector<std::size_t>>();
  if (counts.size() != 12) throw std::out_of_range("cable counts");
  m.skeleton_vertices = counts[0], m.skeleton_edges = counts[1], m.contraction_iterations = counts[2];
  m.initial_regions = counts[3], m.merged_illegal = counts[4], m.merged_short = counts[5];
  m.cavities_merged = counts[6], m.planes_cut = counts[7], m.planes_kept = counts[8];
  m.cycles_cut = counts[9], m.components = counts[10], m.handles_inside_sections = counts[11];
  m.genus = j.at("genus").get<int>();
  m.input_self_intersecting_pairs = j.at("input_self_intersecting_pairs").get<long>();
  m.input_degenerate_triangles = j.at("input_degenerate_triangles").get<long>();
  const auto seconds = j.at("seconds").get<std::vector<double>>();
  if (seconds.size() != 3) throw std::out_of_range("cable seconds");
  m.seconds_contraction = seconds[0], m.seconds_regions = seconds[1], m.seconds_fitting = seconds[2];
  m.warnings = j.at("warnings").get<std::vector<std::string>>();
  return m;
}

// ---- HDF5 bulk arrays -------------------------------------------------------------------------

/// The HDF5 file type and memory type of an element type.
template <class T>
struct H5Types;
template <>
struct H5Types<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <>
struct H5Types<std::uint32_t> {
  static hid_t file() { return H5T_STD_U32LE; }
  static hid_t memory() { return H5T_NATIVE_UINT32; }
};
template <>
struct H5Types<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t memory() { return H5T_NATIVE_INT32; }
};
template <>
struct H5Types<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t memory() { return H5T_NATIVE_UINT64; }
};
template <>
struct H5Types<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t memory() { return H5T_NATIVE_UINT8; }
};

/// Writes `rows` x `columns` values as a dataset with the Fletcher-32 checksum (chunked; an
/// empty array is written contiguous, which HDF5 requires).
template <class T>
void write_array(hid_t file_id, const std::string& name, const T* data, std::size_t rows, int columns,
                 const std::string& file) {
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(columns)};
  Hdf5Handle space(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr));
  Hdf5Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Hdf5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(dims[0], kChunkRows), dims[1]};
    H5Pset_chunk(dcpl.get(), columns > 1 ? 2 : 1, chunk);
    H5Pset_fletcher32(dcpl.get());
  }
  Hdf5Handle d(H5Dcreate2(file_id, name.c_str(), H5Types<T>::file(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!d.valid()) throw IoError(file + ": cannot create dataset " + name + hdf5_last_error());
  if (rows > 0 && H5Dwrite(d.get(), H5Types<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw IoError(file + ": cannot write dataset " + name + hdf5_last_error());
}

/// A project file that is wrong in some part: names the file and the part.
[[noreturn]] void damaged(const std::string& file, const std::string& what) {
  throw InvalidInput(file, 0, "the project is damaged or not one Ultramesh wrote: " + what,
                     "open the autosaved copy if there is one (File > Recover autosaved work), or the series it was made from");
}

/// Reads a dataset of `columns` columns (1: a plain list) into a vector; checks its shape. The
/// checksum is verified by HDF5 on reading: a damaged chunk fails the read.
template <class T>
std::vector<T> read_array(hid_t file_id, const std::string& name, int columns, const std::string& file) {
  if (H5Lexists(file_id, name.c_str(), H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    damaged(file, "dataset " + name + " is missing");
  }
  Hdf5Handle d(H5Dopen2(file_id, name.c_str(), H5P_DEFAULT));
  if (!d.valid()) damaged(file, "dataset " + name + " cannot be opened" + hdf5_last_error());
  Hdf5Handle space(H5Dget_space(d.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 1};
  if (rank != (columns > 1 ? 2 : 1) || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
      (columns > 1 && dims[1] != static_cast<hsize_t>(columns)))
    damaged(file, "dataset " + name + " has the wrong shape");
  std::vector<T> out(static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(columns));
  if (!out.empty() && H5Dread(d.get(), H5Types<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    damaged(file, "dataset " + name + " cannot be read (a failed checksum means the file was damaged)" +
                      hdf5_last_error());
  return out;
}

void write_root_attributes(hid_t f, const std::string& file) {
  detail::write_string_attribute(f, "format", kFormat, file);
  Hdf5Handle space(H5Screate(H5S_SCALAR));
  Hdf5Handle attr(H5Acreate2(f, "version", H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  const int version = kVersion;
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_INT, &version) < 0)
    throw IoError(file + ": cannot write attribute version" + hdf5_last_error());
}

std::string read_format(hid_t f) { return detail::read_string_attribute(f, "format").value_or(""); }

/// Flushes a closed file's data to the disk (so that the rename cannot outlive it on a crash).
void sync_to_disk(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;  // best effort for the directory; the file was just written
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_project(const Series& series, const std::vector<std::shared_ptr<const Object>>& objects,
                   const std::string& settings, const fs::path& path, Progress& progress) {
  const std::string file = path.string();
  progress.begin_stage("saving the project", 1.0);
  // The JSON of everything small, and the bulk arrays in the same order.
  json sections = json::array(), contours = json::array();
  std::vector<std::uint32_t> point_counts, stored_counts;
  std::vector<double> points, stored_points;
  for (const Section& s : series.sections) {
    json images = json::array();
    for (const SectionImage& im : s.images) images.push_back(image_json(im));
    sections.push_back({{"index", s.index},
                        {"z", s.z},
                        {"thickness", s.thickness},
                        {"align_locked", s.align_locked},
                        {"source_file", s.source_file},
                        {"images", images},
                        {"contours", s.contours.size()}});
    for (const Contour& c : s.contours) {
      contours.push_back(contour_json(c));
      point_counts.push_back(static_cast<std::uint32_t>(c.points.size()));
      for (const Vec2& p : c.points) points.push_back(p.x), points.push_back(p.y);
      stored_counts.push_back(static_cast<std::uint32_t>(c.stored_points.size()));
      for (const Vec2& p : c.stored_points) stored_points.push_back(p.x), stored_points.push_back(p.y);
    }
  }
  json palette = json::array();
  for (const Contour& c : series.palette) {
    json j = contour_json(c);
    j["points"] = vec2_list(c.points);
    j["stored_points"] = vec2_list(c.stored_points);
    palette.push_back(j);
  }
  json skipped = json::array();
  for (const SkippedItem& s : series.skipped)
    skipped.push_back({{"file", s.file}, {"line", s.line}, {"item", s.item}, {"reason", s.reason}});
  json attributes = json::array();
  for (const auto& [k, v] : series.series_attributes) attributes.push_back(json::array({k, v}));
  json series_json = {{"name", series.name},
                      {"units", series.units},
                      {"source_path", series.source_path},
                      {"format", series.format},
                      {"z_rule", series.z_rule},
                      {"z_mid_section", series.z_mid_section},
                      {"default_thickness", series.default_thickness},
                      {"offset3d", vec3_json(series.offset3d)},
                      {"series_attributes", attributes},
                      {"palette", palette},
                      {"skipped", skipped},
                      {"warnings", series.warnings},
                      {"sections", sections}};

  json objects_json = json::array();
  std::vector<std::uint64_t> vertex_counts, triangle_counts;
  std::size_t vertices = 0, triangles = 0;
  for (const auto& o : objects)
    if (o->mesh) vertices += o->mesh->num_vertices(), triangles += o->mesh->num_triangles();
  std::vector<double> positions;
  std::vector<std::uint32_t> corners, groups;
  std::vector<std::int32_t> triangle_sections;
  positions.reserve(3 * vertices);
  corners.reserve(3 * triangles);
  for (const auto& o : objects) {
    json j = {{"id", o->id},
              {"name", o->name},
              {"color", color_json(o->color)},
              {"visible", o->visible},
              {"contours", refs_json(o->contours)},
              {"open_traces", refs_json(o->open_traces)},
              {"figures", figures_json(o->figures)},
              {"mesh", static_cast<bool>(o->mesh)},
              {"triangle_group", static_cast<bool>(o->triangle_group)}};
    if (o->mesh) {
      vertex_counts.push_back(o->mesh->num_vertices());
      triangle_counts.push_back(o->mesh->num_triangles());
      for (const Vec3& p : o->mesh->positions()) positions.insert(positions.end(), {p.x, p.y, p.z});
      for (const auto& t : o->mesh->triangles()) corners.insert(corners.end(), t.begin(), t.end());
    }
    if (o->cable) {
      j["cable"] = cable_json(*o->cable);
      j["cable"]["triangle_sections"] = o->cable->triangle_section.size();
      triangle_sections.insert(triangle_sections.end(), o->cable->triangle_section.begin(),
                               o->cable->triangle_section.end());
    }
    if (o->triangle_group) {
      j["triangle_groups"] = o->triangle_group->size();
      groups.insert(groups.end(), o->triangle_group->begin(), o->triangle_group->end());
    }
    objects_json.push_back(std::move(j));
  }
  const std::string text = json{{"series", series_json},
                                {"contours", contours},
                                {"objects", objects_json},
                                {"settings", settings}}
                               .dump();
  progress.advance(0.2);
  progress.throw_if_cancelled();

  detail::Hdf5Quiet quiet;
  // Beside the target, renamed over it only when complete and on the disk.
  const fs::path tmp = path.string() + ".saving";
  std::error_code ec;
  try {
    {
      Hdf5Handle f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
      if (!f.valid()) throw IoError(file + ": cannot create the file" + hdf5_last_error());
      write_root_attributes(f.get(), file);
      write_array(f.get(), "/project", reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), 1, file);
      write_array(f.get(), "/contours/point_counts", point_counts.data(), point_counts.size(), 1, file);
      write_array(f.get(), "/contours/points", points.data(), points.size() / 2, 2, file);
      write_array(f.get(), "/contours/stored_counts", stored_counts.data(), stored_counts.size(), 1, file);
      write_array(f.get(), "/contours/stored_points", stored_points.data(), stored_points.size() / 2, 2, file);
      progress.advance(0.4);
      progress.throw_if_cancelled();
      write_array(f.get(), "/meshes/vertex_counts", vertex_counts.data(), vertex_counts.size(), 1, file);
      write_array(f.get(), "/meshes/triangle_counts", triangle_counts.data(), triangle_counts.size(), 1, file);
      write_array(f.get(), "/meshes/positions", positions.data(), positions.size() / 3, 3, file);
      progress.advance(0.7);
      progress.throw_if_cancelled();
      write_array(f.get(), "/meshes/triangles", corners.data(), corners.size() / 3, 3, file);
      write_array(f.get(), "/cables/triangle_section", triangle_sections.data(), triangle_sections.size(), 1, file);
      write_array(f.get(), "/groups/triangle_group", groups.data(), groups.size(), 1, file);
      if (H5Fflush(f.get(), H5F_SCOPE_GLOBAL) < 0) throw IoError(file + ": cannot write the file" + hdf5_last_error());
    }
    progress.throw_if_cancelled();
    sync_to_disk(tmp, false);
    fs::rename(tmp, path, ec);
    if (ec) throw IoError(file + ": cannot write the file (" + ec.message() + ")");
    sync_to_disk(path.has_parent_path() ? path.parent_path() : fs::path("."), true);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  progress.advance(1.0);
}

bool is_project_file(const fs::path& path) {
  detail::Hdf5Quiet quiet;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  Hdf5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  const bool ours = f.valid() && read_format(f.get()) == kFormat;
  H5Eclear2(H5E_DEFAULT);
  return ours;
}

ProjectData read_project(const fs::path& path, Progress& progress) {
  const std::string file = path.string();
  detail::Hdf5Quiet quiet;
  progress.begin_stage("opening the project", 1.0);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InvalidInput(file, 0, "no such file", "check the path");
  if (H5Fis_hdf5(file.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InvalidInput(file, 0, "not an Ultramesh project (not an HDF5 file)",
                       "open a .umproj file saved by Ultramesh (File > Save project), or open the series itself");
  }
  Hdf5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) damaged(file, "HDF5 cannot open it" + hdf5_last_error());
  if (read_format(f.get()) != kFormat)
    throw InvalidInput(file, 0, "an HDF5 file, but not an Ultramesh project (its format attribute is not \"" +
                                    std::string(kFormat) + "\")",
                       "open a .umproj file saved by Ultramesh, or open volumes with Volume > Open volume");
  int version = 0;
  {
    Hdf5Handle attr(H5Aopen(f.get(), "version", H5P_DEFAULT));
    if (!attr.valid() || H5Aread(attr.get(), H5T_NATIVE_INT, &version) < 0) damaged(file, "no version attribute");
  }
  if (version > kVersion)
    throw InvalidInput(file, 0,
                       "the project was saved by a newer Ultramesh (project version " + std::to_string(version) +
                           ", this one reads up to " + std::to_string(kVersion) + ")",
                       "open it with that version, or update Ultramesh");

  const std::vector<std::uint8_t> bytes = read_array<std::uint8_t>(f.get(), "/project", 1, file);
  json root;
  try {
    root = json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    damaged(file, std::string("its /project text is not JSON (") + e.what() + ")");
  }
  progress.advance(0.1);
  const auto point_counts = read_array<std::uint32_t>(f.get(), "/contours/point_counts", 1, file);
  const auto points = read_array<double>(f.get(), "/contours/points", 2, file);
  const auto stored_counts = read_array<std::uint32_t>(f.get(), "/contours/stored_counts", 1, file);
  const auto stored_points = read_array<double>(f.get(), "/contours/stored_points", 2, file);
  progress.advance(0.3);
  progress.throw_if_cancelled();
  const auto vertex_counts = read_array<std::uint64_t>(f.get(), "/meshes/vertex_counts", 1, file);
  const auto triangle_counts = read_array<std::uint64_t>(f.get(), "/meshes/triangle_counts", 1, file);
  const auto positions = read_array<double>(f.get(), "/meshes/positions", 3, file);
  progress.advance(0.5);
  progress.throw_if_cancelled();
  const auto corners = read_array<std::uint32_t>(f.get(), "/meshes/triangles", 3, file);
  const auto triangle_sections = read_array<std::int32_t>(f.get(), "/cables/triangle_section", 1, file);
  const auto groups = read_array<std::uint32_t>(f.get(), "/groups/triangle_group", 1, file);
  progress.advance(0.8);
  progress.throw_if_cancelled();

  ProjectData out;
  try {
    const json& sj = root.at("series");
    Series& s = out.series;
    s.name = sj.at("name").get<std::string>();
    s.units = sj.at("units").get<std::string>();
    s.source_path = sj.at("source_path").get<std::string>();
    s.format = sj.at("format").get<std::string>();
    s.z_rule = sj.at("z_rule").get<std::string>();
    s.z_mid_section = sj.at("z_mid_section").get<bool>();
    s.default_thickness = sj.at("default_thickness").get<double>();
    s.offset3d = vec3_of(sj.at("offset3d"));
    for (const json& a : sj.at("series_attributes")) s.series_attributes.emplace_back(a.at(0).get<std::string>(), a.at(1).get<std::string>());
    for (const json& c : sj.at("palette")) {
      Contour p = contour_of(c);
      p.points = vec2_list_of(c.at("points"));
      p.stored_points = vec2_list_of(c.at("stored_points"));
      s.palette.push_back(std::move(p));
    }
    for (const json& k : sj.at("skipped"))
      s.skipped.push_back({k.at("file").get<std::string>(), k.at("line").get<int>(), k.at("item").get<std::string>(),
                           k.at("reason").get<std::string>()});
    s.warnings = sj.at("warnings").get<std::vector<std::string>>();
    const json& contours = root.at("contours");
    if (contours.size() != point_counts.size() || contours.size() != stored_counts.size())
      damaged(file, "the contours and their point counts disagree");
    std::size_t next = 0, point = 0, stored = 0;
    for (const json& sec : sj.at("sections")) {
      Section section;
      section.index = sec.at("index").get<int>();
      section.z = sec.at("z").get<double>();
      section.thickness = sec.at("thickness").get<double>();
      section.align_locked = sec.at("align_locked").get<bool>();
      section.source_file = sec.at("source_file").get<std::string>();
      for (const json& im : sec.at("images")) section.images.push_back(image_of(im));
      const std::size_t n = sec.at("contours").get<std::size_t>();
      if (next + n > contours.size()) damaged(file, "section " + std::to_string(section.index) + " claims more contours than there are");
      for (std::size_t i = 0; i < n; ++i, ++next) {
        Contour c = contour_of(contours[next]);
        if (point + point_counts[next] > points.size() / 2 || stored + stored_counts[next] > stored_points.size() / 2)
          damaged(file, "contour '" + c.name + "' on section " + std::to_string(section.index) + " has points past the end of /contours");
        for (std::uint32_t k = 0; k < point_counts[next]; ++k, ++point) c.points.push_back({points[2 * point], points[2 * point + 1]});
        for (std::uint32_t k = 0; k < stored_counts[next]; ++k, ++stored)
          c.stored_points.push_back({stored_points[2 * stored], stored_points[2 * stored + 1]});
        section.contours.push_back(std::move(c));
      }
      s.sections.push_back(std::move(section));
    }
    if (next != contours.size() || point != points.size() / 2 || stored != stored_points.size() / 2)
      damaged(file, "the sections do not account for every contour and point");

    std::size_t mesh = 0, vertex = 0, corner = 0, triangle_section = 0, group = 0;
    std::set<ObjectId> ids;
    for (const json& oj : root.at("objects")) {
      Object o;
      o.id = oj.at("id").get<ObjectId>();
      o.name = oj.at("name").get<std::string>();
      if (!ids.insert(o.id).second) damaged(file, "two objects have the id " + std::to_string(o.id));
      o.color = color_of(oj.at("color"));
      o.visible = oj.at("visible").get<bool>();
      o.contours = refs_of(oj.at("contours"));
      o.open_traces = refs_of(oj.at("open_traces"));
      for (const auto* refs : {&o.contours, &o.open_traces})
        for (const ContourRef& r : *refs)
          if (r.section >= s.sections.size() || r.contour >= s.sections[r.section].contours.size())
            damaged(file, "object '" + o.name + "' refers to a contour that is not there");
      o.figures = figures_of(oj.at("figures"));
      if (oj.at("mesh").get<bool>()) {
        if (mesh >= vertex_counts.size() || mesh >= triangle_counts.size()) damaged(file, "object '" + o.name + "' has no mesh counts");
        const std::size_t nv = vertex_counts[mesh], nt = triangle_counts[mesh];
        ++mesh;
        if (vertex + nv > positions.size() / 3 || corner + nt > corners.size() / 3)
          damaged(file, "the mesh of object '" + o.name + "' runs past the end of /meshes");
        auto m = std::make_shared<SurfaceMesh>();
        m->reserve(nv, nt);
        for (std::size_t v = 0; v < nv; ++v, ++vertex) m->add_vertex({positions[3 * vertex], positions[3 * vertex + 1], positions[3 * vertex + 2]});
        std::vector<SurfaceMesh::Triangle> tris(nt);
        for (std::size_t t = 0; t < nt; ++t, ++corner) tris[t] = {corners[3 * corner], corners[3 * corner + 1], corners[3 * corner + 2]};
        try {
          m->add_triangles(tris.data(), tris.data() + tris.size());
        } catch (const std::invalid_argument&) {
          damaged(file, "the mesh of object '" + o.name + "' has a triangle with a wrong vertex index");
        }
        o.mesh = std::move(m);
      }
      if (oj.contains("cable")) {
        auto cable = std::make_shared<CableModel>(cable_of(oj.at("cable")));
        const std::size_t n = oj.at("cable").at("triangle_sections").get<std::size_t>();
        if (triangle_section + n > triangle_sections.size()) damaged(file, "the cable model of '" + o.name + "' runs past /cables");
        cable->triangle_section.assign(triangle_sections.begin() + static_cast<std::ptrdiff_t>(triangle_section),
                                       triangle_sections.begin() + static_cast<std::ptrdiff_t>(triangle_section + n));
        triangle_section += n;
        o.cable = std::move(cable);
      }
      if (oj.at("triangle_group").get<bool>()) {
        const std::size_t n = oj.at("triangle_groups").get<std::size_t>();
        if (group + n > groups.size()) damaged(file, "the region groups of '" + o.name + "' run past /groups");
        o.triangle_group = std::make_shared<const std::vector<std::uint32_t>>(
            groups.begin() + static_cast<std::ptrdiff_t>(group), groups.begin() + static_cast<std::ptrdiff_t>(group + n));
        group += n;
      }
      out.objects.push_back(std::move(o));
    }
    if (mesh != vertex_counts.size() || vertex != positions.size() / 3 || corner != corners.size() / 3 ||
        triangle_section != triangle_sections.size() || group != groups.size())
      damaged(file, "the objects do not account for every mesh, cable and group array");
    out.settings = root.at("settings").get<std::string>();
  } catch (const json::exception& e) {
    damaged(file, std::string("a field is missing or of the wrong type (") + e.what() + ")");
  } catch (const std::out_of_range& e) {
    damaged(file, std::string("a list has the wrong length (") + e.what() + ")");
  }
  progress.advance(1.0);
  return out;
}

}  // namespace um
