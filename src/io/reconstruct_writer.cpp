// RECONSTRUCT writer: mimics RECONSTRUCT's own layout (formats.md §1.1) so that RECONSTRUCT,
// PyReconstruct and Fiji read what we write; numbers are written as the shortest decimal that
// reads back to the same double.
#include <charconv>
#include <fstream>
#include <set>

#include "core/errors.h"
#include "io/readers.h"
#include "io/text_scan.h"

namespace um {
namespace {

namespace fs = std::filesystem;

void put_number(std::string& out, double v) { io::append_number(out, v); }

// RECONSTRUCT reads attributes by substring search and does not decode entities, so the
// characters that would break its parser (and XML) are replaced.
std::string clean_name(const std::string& s, std::vector<std::string>* warnings) {
  std::string out = s;
  bool changed = false;
  for (char& c : out)
    if (c == '&' || c == '<' || c == '>' || c == '"' || (static_cast<unsigned char>(c) < 0x20)) {
      c = '_';
      changed = true;
    }
  if (changed && warnings) warnings->push_back("name '" + s + "' written as '" + out + "'");
  return out;
}

const char* b(bool v) { return v ? "true" : "false"; }

void put_color(std::string& out, const Color& c) {
  put_number(out, c.r);
  out += ' ';
  put_number(out, c.g);
  out += ' ';
  put_number(out, c.b);
}

void put_transform_open(std::string& out, const SectionTransform& t) {
  // dim 2 is inconsistent inside RECONSTRUCT (formats.md §1.4): write it as the equivalent dim 3.
  SectionTransform w = t;
  if (w.dim == 2) w = SectionTransform::affine(t.a[0], t.a[1], 0, t.b[0], 0, t.b[1]);
  out += "<Transform dim=\"" + std::to_string(w.dim) + "\"\n xcoef=\"";
  for (double v : w.a) { out += ' '; put_number(out, v); }
  out += "\"\n ycoef=\"";
  for (double v : w.b) { out += ' '; put_number(out, v); }
  out += "\">\n";
}

void put_contour(std::string& out, const Contour& c, const std::vector<Vec2>& stored,
                 std::vector<std::string>* warnings) {
  out += "<Contour name=\"" + clean_name(c.name, warnings) + "\"";
  if (!c.comment.empty()) out += " comment=\"" + clean_name(c.comment, nullptr) + "\"";
  out += std::string(" hidden=\"") + b(c.hidden) + "\" closed=\"" + b(c.closed) +
         "\" simplified=\"" + b(c.simplified) + "\" border=\"";
  put_color(out, c.border);
  out += "\" fill=\"";
  put_color(out, c.fill);
  out += "\" mode=\"" + std::to_string(c.mode) + "\"\n points=\"";
  for (const Vec2& p : stored) {
    put_number(out, p.x);
    out += ' ';
    put_number(out, p.y);
    out += ",\n\t";
  }
  out += "\"/>\n";
}


}  // namespace

std::vector<std::string> write_reconstruct(const Series& series, const fs::path& dir,
                                           const std::string& name, Progress& progress) {
  std::vector<std::string> warnings;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create the folder (" + ec.message() + ")");
  progress.begin_stage("Writing RECONSTRUCT series", 1.0);

  std::string ser = "<?xml version=\"1.0\"?>\n<!DOCTYPE Series SYSTEM \"series.dtd\">\n\n<Series";
  std::set<std::string> written;
  auto attr = [&](const std::string& k, const std::string& v) {
    if (!written.insert(k).second) return;
    ser += " " + k + "=\"" + clean_name(v, nullptr) + "\"\n\t";
  };
  for (const auto& [k, v] : series.series_attributes) {
    if (k == "units" || k == "zMidSection" || k == "defaultThickness" || k == "offset3D") continue;
    attr(k, v);
  }
  if (!written.count("index"))
    attr("index", series.sections.empty() ? "0" : std::to_string(series.sections.front().index));
  attr("units", series.units);
  attr("zMidSection", b(series.z_mid_section));
  {
    std::string t;
    put_number(t, series.default_thickness);
    attr("defaultThickness", t);
    std::string o;
    io::append_xyz(o, series.offset3d.x, series.offset3d.y, series.offset3d.z);
    attr("offset3D", o);
  }
  ser += ">\n";
  for (const Contour& p : series.palette) put_contour(ser, p, p.points, &warnings);
  ser += "</Series>\n";
  io::write_file(dir / (name + ".ser"), ser);

  std::size_t done = 0;
  for (const Section& s : series.sections) {
    progress.throw_if_cancelled();
    std::string out = "<?xml version=\"1.0\"?>\n<!DOCTYPE Section SYSTEM \"section.dtd\">\n\n";
    out += "<Section index=\"" + std::to_string(s.index) + "\" thickness=\"";
    put_number(out, s.thickness);
    out += std::string("\" alignLocked=\"") + b(s.align_locked) + "\">\n";
    for (const SectionImage& img : s.images) {
      put_transform_open(out, img.transform);
      out += "<Image mag=\"";
      put_number(out, img.mag);
      out += "\" contrast=\"";
      put_number(out, img.contrast);
      out += "\" brightness=\"";
      put_number(out, img.brightness);
      out += std::string("\" red=\"") + b(img.red) + "\" green=\"" + b(img.green) + "\" blue=\"" +
             b(img.blue) + "\"";
      if (!img.proxy_src.empty()) {
        out += "\n proxy_src=\"" + clean_name(img.proxy_src, nullptr) + "\" proxy_scale=\"";
        put_number(out, img.proxy_scale);
        out += "\"";
      }
      out += "\n src=\"" + clean_name(img.src, nullptr) + "\" />\n";
      Contour domain;
      domain.name = img.domain_name;
      domain.mode = 11;
      put_contour(out, domain, img.domain_pixels, nullptr);
      out += "</Transform>\n\n";
    }
    // One Transform element per run of contours sharing a transform, in contour order.
    std::size_t i = 0;
    while (i < s.contours.size()) {
      const SectionTransform& t = s.contours[i].transform;
      put_transform_open(out, t);
      std::vector<Vec2> stored;
      for (; i < s.contours.size() && s.contours[i].transform == t; ++i) {
        const Contour& c = s.contours[i];
        stored.clear();
        stored.reserve(c.points.size());
        if (t.is_identity()) {
          stored = c.points;
        } else {
          for (const Vec2& p : c.points) stored.push_back(t.forward(p));
        }
        put_contour(out, c, stored, &warnings);
      }
      out += "</Transform>\n\n";
    }
    out += "</Section>\n";
    io::write_file(dir / (name + "." + std::to_string(s.index)), out);
    progress.advance(static_cast<double>(++done) / static_cast<double>(series.sections.size()));
  }
  return warnings;
}

}  // namespace um
