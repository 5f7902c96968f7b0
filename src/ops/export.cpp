#include "ops/export.h"

#include <chrono>
#include <cmath>
#include <set>

#include "algo/contact_regions.h"
#include "core/errors.h"
#include "io/mdl_io.h"
#include "io/text_scan.h"
#include "ops/reconstruct.h"

namespace um::ops {

namespace fs = std::filesystem;

const std::vector<std::string>& export_formats() {
  static const std::vector<std::string> f{"obj", "off", "ply", "stl", "mdl"};
  return f;
}

std::string safe_file_name(std::string n) {
  for (char& c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  if (n.empty() || n == "." || n == "..") n = "_" + n;
  return n;
}

ExportOptions mdl_export_options(const std::string& units, double contact_distance, double microns_per_unit_override,
                                 const std::string& provenance) {
  ExportOptions eo;
  eo.format = "mdl";
  const double scale =
      microns_per_unit_override > 0 ? microns_per_unit_override : units.empty() ? 1.0 : microns_per_unit(units);
  if (scale <= 0)
    throw InvalidInput("", 0, "the series unit '" + units + "' is not one MCell's microns can be derived from",
                       "use --microns-per-unit S");
  eo.microns_per_unit = scale;
  eo.contact_distance = contact_distance >= 0 ? contact_distance : 0.03 / scale;
  std::string d;
  io::append_number(d, eo.contact_distance * scale);
  eo.header = "Written by " + provenance + "\nLengths in microns. Regions contact_A_B: the triangles of A within " + d +
              " microns of B, and of B within it of A.";
  return eo;
}

namespace {

double triangles_area(const SurfaceMesh& m, const std::vector<std::uint32_t>& tris) {
  double a = 0;
  const auto& P = m.positions();
  for (std::uint32_t t : tris) {
    const auto& tri = m.triangles()[t];
    a += 0.5 * norm(cross(P[tri[1]] - P[tri[0]], P[tri[2]] - P[tri[0]]));
  }
  return a;
}

}  // namespace

ExportResult export_meshes(const std::vector<NamedMesh>& meshes, const fs::path& dir, const std::string& base_name,
                           const ExportOptions& options, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& formats = export_formats();
  if (std::find(formats.begin(), formats.end(), options.format) == formats.end())
    throw InvalidInput("", 0, "unknown export format '" + options.format + "'", "use obj, off, ply, stl or mdl");
  if (options.single_file && options.format != "obj")
    throw InvalidInput("", 0, "one file for all objects needs the obj format", "or write one file per object");
  if (options.contact_distance < 0 || !std::isfinite(options.contact_distance))
    throw InvalidInput("", 0, "the contact distance must be zero or positive");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create the folder (" + ec.message() + ")");
  ExportResult out;
  if (options.format == "mdl") {
    std::vector<MdlObjectView> views;
    for (const NamedMesh& m : meshes) views.push_back({m.name, &m.mesh, {}});
    std::vector<ContactRegion> contacts;
    if (options.contact_distance > 0) {
      std::vector<const SurfaceMesh*> ms;
      for (const NamedMesh& m : meshes) ms.push_back(&m.mesh);
      contacts = find_contact_regions(ms, options.contact_distance, progress, options.threads);
    }
    // Region names are made of the objects' names as write_mdl will write them.
    std::vector<std::string> names;
    for (const NamedMesh& m : meshes) names.push_back(m.name);
    const std::vector<std::string> mdl_names = mdl_object_names(names);
    for (const ContactRegion& c : contacts) {
      const std::string region = "contact_" + mdl_names[c.a] + "_" + mdl_names[c.b];
      views[c.a].regions.push_back({region, c.triangles_a});
      views[c.b].regions.push_back({region, c.triangles_b});
      ContactSummary s;
      s.a = meshes[c.a].name;
      s.b = meshes[c.b].name;
      s.region = region;
      s.triangles_a = c.triangles_a.size();
      s.triangles_b = c.triangles_b.size();
      s.area_a = triangles_area(meshes[c.a].mesh, c.triangles_a);
      s.area_b = triangles_area(meshes[c.b].mesh, c.triangles_b);
      out.contacts.push_back(std::move(s));
    }
    progress.begin_stage("Writing the MCell model");
    MdlWriteOptions wo;
    wo.microns_per_unit = options.microns_per_unit;
    wo.header = options.header;
    const MdlWriteResult w = write_mdl(views, dir, wo);
    out.files = w.files;
    out.renamed = w.renamed;
    if (options.contact_distance > 0) {
      const fs::path csv = dir / "contacts.csv";
      io::write_file(csv, contacts_csv(out.contacts));
      out.files.push_back(csv);
    }
  } else {
    progress.begin_stage("Writing meshes");
    if (options.single_file) {
      std::vector<const NamedMesh*> all;
      for (const auto& m : meshes) all.push_back(&m);
      const fs::path p = dir / (safe_file_name(base_name) + ".obj");
      write_obj(all, p);
      out.files.push_back(p);
    } else {
      std::vector<std::string> names;
      for (const NamedMesh& m : meshes) names.push_back(m.name);
      const std::vector<std::string> stems = unique_file_stems(names);
      for (std::size_t i = 0; i < meshes.size(); ++i) {
        progress.throw_if_cancelled();
        const NamedMesh& m = meshes[i];
        if (stems[i] != m.name) out.renamed.push_back(m.name + " -> " + stems[i] + "." + options.format);
        out.files.push_back(write_one_mesh(m, dir, stems[i], options.format));
        progress.advance(double(i + 1) / double(meshes.size()));
      }
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<std::string> unique_file_stems(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  std::set<std::string> used;
  for (const std::string& n : names) {
    const std::string stem = safe_file_name(n);
    // Two names that differ only in unsafe characters must not overwrite each other.
    std::string unique = stem;
    for (int k = 2; used.count(unique); ++k) unique = stem + "_" + std::to_string(k);
    used.insert(unique);
    out.push_back(unique);
  }
  return out;
}

fs::path write_one_mesh(const NamedMesh& mesh, const fs::path& dir, const std::string& stem, const std::string& format) {
  const fs::path p = dir / (stem + "." + format);
  if (format == "obj") write_obj({&mesh}, p);
  else if (format == "off") write_off(mesh, p);
  else if (format == "ply") write_ply(mesh, p);
  else if (format == "stl") write_stl(mesh, p);
  else throw InvalidInput("", 0, "'" + format + "' is not a format of one mesh per file", "obj, off, ply or stl");
  return p;
}

std::string contacts_csv(const std::vector<ContactSummary>& contacts) {
  std::string out = "object_a,object_b,region,triangles_a,triangles_b,area_a,area_b\n";
  for (const ContactSummary& c : contacts) {
    out += csv_field(c.a) + "," + csv_field(c.b) + "," + csv_field(c.region) + "," + std::to_string(c.triangles_a) + "," +
           std::to_string(c.triangles_b) + ",";
    io::append_number(out, c.area_a);
    out += ",";
    io::append_number(out, c.area_b);
    out += "\n";
  }
  return out;
}

}  // namespace um::ops
