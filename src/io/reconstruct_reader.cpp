// RECONSTRUCT series reader (formats.md §1). Section files are parsed in parallel; results are
// merged in index order so the output does not depend on thread timing.
#include <algorithm>
#include <mutex>
#include <atomic>
#include <exception>
#include <regex>
#include <thread>

#include "core/errors.h"
#include "io/readers.h"
#include "io/detail/streams.h"
#include "io/text_scan.h"
#include "io/xml_util.h"

namespace um {
namespace {

namespace fs = std::filesystem;

SectionTransform read_transform(const pugi::xml_node& t, const std::string& file,
                                const io::LineIndex& lines) {
  SectionTransform tf;
  long long dim = 6;  // DTD default
  if (pugi::xml_attribute a = t.attribute("dim")) {
    if (!io::parse_int(a.value(), dim) || dim < 0 || dim > 6)
      throw InvalidInput(file, lines.line(t.offset_debug()),
                         std::string("Transform dim=\"") + a.value() + "\" is not an integer 0-6",
                         "fix the dim attribute");
  }
  tf.dim = static_cast<int>(dim);
  auto coefs = [&](const char* name, std::array<double, 6>& out) {
    pugi::xml_attribute a = t.attribute(name);
    if (!a) return;  // RECONSTRUCT keeps the identity defaults
    std::vector<double> v;
    if (!io::scan_numbers(a.value(), v) || v.size() > 6)
      throw InvalidInput(file, lines.line(t.offset_debug()),
                         std::string("Transform ") + name + " must hold at most 6 numbers, got \"" +
                             a.value() + "\"",
                         "fix the coefficients");
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i];
  };
  coefs("xcoef", tf.a);
  coefs("ycoef", tf.b);
  return tf;
}

Color read_color(const pugi::xml_node& n, const char* name, Color fallback) {
  pugi::xml_attribute a = n.attribute(name);
  if (!a) return fallback;
  std::vector<double> v;
  if (!io::scan_numbers(a.value(), v) || v.size() < 3) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

struct ContourRead {
  bool ok = false;
  std::string reason;
};

// Reads the attributes and stored points of a Contour element; leaves `points` empty.
ContourRead read_contour_element(const pugi::xml_node& c, const std::string& file,
                                 const io::LineIndex& lines, Contour& out) {
  out.name = c.attribute("name").value();
  out.closed = io::attr_bool(c, "closed", true);
  out.hidden = io::attr_bool(c, "hidden", false);
  out.simplified = io::attr_bool(c, "simplified", false);
  out.comment = c.attribute("comment").value();
  out.border = read_color(c, "border", out.border);
  out.fill = read_color(c, "fill", out.fill);
  long long mode = 9;
  if (pugi::xml_attribute m = c.attribute("mode")) io::parse_int(m.value(), mode);
  out.mode = static_cast<int>(mode);
  out.source_line = lines.line(c.offset_debug());
  std::size_t bad = 0;
  if (!io::scan_points(c.attribute("points").value(), out.stored_points, &bad))
    return {false, "malformed points (a token that is not a number, or an odd count of numbers)"};
  return {true, {}};
}

struct SectionResult {
  Section section;
  std::vector<SkippedItem> skipped;
  std::vector<std::string> warnings;
  bool is_section = false;
};

SectionResult read_section_file(const fs::path& path, long long index_from_name) {
  SectionResult res;
  const std::string file = path.string();
  std::string text = io::read_file(path);
  const std::size_t fixed = io::sanitize_xml(text);  // keeps the line structure
  pugi::xml_document doc;
  io::parse_xml(doc, text, file);
  const io::LineIndex lines(text);
  pugi::xml_node sec = doc.child("Section");
  if (!sec) {
    res.skipped.push_back({file, 1, "file " + path.filename().string(),
                           "named like a section file but holds no <Section> element"});
    return res;
  }
  res.is_section = true;
  if (fixed > 0)
    res.warnings.push_back(file + ": replaced " + std::to_string(fixed) +
                           " control character(s) or bare '&' before parsing");
  Section& s = res.section;
  s.source_file = file;
  long long index = index_from_name;
  if (pugi::xml_attribute a = sec.attribute("index")) {
    long long v = index_from_name;
    if (io::parse_int(a.value(), v)) index = v;
    if (index != index_from_name)
      res.warnings.push_back(file + ": Section index=\"" + a.value() +
                             "\" differs from the file suffix; using the attribute");
  }
  s.index = static_cast<int>(index);
  if (pugi::xml_attribute a = sec.attribute("thickness")) {
    double t;
    if (!io::parse_double(a.value(), t) || t < 0)
      throw InvalidInput(file, lines.line(sec.offset_debug()),
                         std::string("Section thickness=\"") + a.value() + "\" is not a number >= 0",
                         "fix the thickness");
    s.thickness = t;
  }
  s.align_locked = io::attr_bool(sec, "alignLocked", false);

  for (pugi::xml_node t = sec.child("Transform"); t; t = t.next_sibling("Transform")) {
    const SectionTransform tf = read_transform(t, file, lines);
    pugi::xml_node image = t.child("Image");
    if (image) {
      SectionImage img;
      img.src = image.attribute("src").value();
      img.transform = tf;
      if (pugi::xml_attribute a = image.attribute("mag")) {
        if (!io::parse_double(a.value(), img.mag) || img.mag <= 0)
          throw InvalidInput(file, lines.line(image.offset_debug()),
                             std::string("Image mag=\"") + a.value() + "\" is not a positive number",
                             "fix the pixel size");
      }
      io::parse_double(image.attribute("contrast").value(), img.contrast);
      io::parse_double(image.attribute("brightness").value(), img.brightness);
      img.red = io::attr_bool(image, "red", true);
      img.green = io::attr_bool(image, "green", true);
      img.blue = io::attr_bool(image, "blue", true);
      img.proxy_src = image.attribute("proxy_src").value();
      io::parse_double(image.attribute("proxy_scale").value(), img.proxy_scale);
      for (pugi::xml_node c = t.child("Contour"); c; c = c.next_sibling("Contour")) {
        Contour dc;
        ContourRead r = read_contour_element(c, file, lines, dc);
        if (!r.ok) {
          res.skipped.push_back({file, dc.source_line, "image domain '" + dc.name + "'", r.reason});
          continue;
        }
        res.skipped.push_back({file, dc.source_line, "image domain '" + dc.name + "'",
                               "image domain (kept with its image, not an object)"});
        img.domain_name = dc.name;
        img.domain_pixels = dc.stored_points;
        img.domain.reserve(dc.stored_points.size());
        try {
          for (const Vec2& p : dc.stored_points) img.domain.push_back(img.pixel_to_section(p));
        } catch (const Error& e) {
          throw InvalidInput(file, dc.source_line, std::string("image domain: ") + e.what());
        }
        break;  // the DTD allows exactly one domain contour per image
      }
      s.images.push_back(std::move(img));
      continue;
    }
    for (pugi::xml_node c = t.child("Contour"); c; c = c.next_sibling("Contour")) {
      Contour contour;
      contour.transform = tf;
      ContourRead r = read_contour_element(c, file, lines, contour);
      const std::string what = "contour '" + contour.name + "'";
      if (!r.ok) {
        res.skipped.push_back({file, contour.source_line, what, r.reason});
        continue;
      }
      if (contour.name.rfind("domain", 0) == 0) {
        res.skipped.push_back({file, contour.source_line, what, "helper trace named domain*"});
        continue;
      }
      const std::size_t min_points = contour.closed ? 3 : 2;
      if (contour.stored_points.size() < min_points) {
        res.skipped.push_back({file, contour.source_line, what,
                               "only " + std::to_string(contour.stored_points.size()) +
                                   " point(s); a " + (contour.closed ? "closed" : "open") +
                                   " trace needs " + std::to_string(min_points)});
        continue;
      }
      contour.points.reserve(contour.stored_points.size());
      try {
        if (tf.is_identity()) {
          contour.points = contour.stored_points;
        } else {
          for (const Vec2& p : contour.stored_points) contour.points.push_back(tf.inverse(p));
        }
      } catch (const Error& e) {
        res.skipped.push_back({file, contour.source_line, what, e.what()});
        continue;
      }
      s.contours.push_back(std::move(contour));
    }
  }
  return res;
}

void read_series_file(const fs::path& ser, Series& series) {
  const std::string file = ser.string();
  std::string text = io::read_file(ser);
  io::sanitize_xml(text);
  pugi::xml_document doc;
  io::parse_xml(doc, text, file);
  const io::LineIndex lines(text);
  pugi::xml_node node = doc.child("Series");
  if (!node)
    throw InvalidInput(file, 1, "no <Series> element: this is not a RECONSTRUCT series file",
                       "open the .ser file of the series");
  for (pugi::xml_attribute a = node.first_attribute(); a; a = a.next_attribute())
    series.series_attributes.emplace_back(a.name(), a.value());
  if (pugi::xml_attribute a = node.attribute("units"); a && *a.value()) series.units = a.value();
  series.z_mid_section = io::attr_bool(node, "zMidSection", false);
  io::parse_double(node.attribute("defaultThickness").value(), series.default_thickness);
  {
    std::vector<double> v;
    if (io::scan_numbers(node.attribute("offset3D").value(), v) && v.size() == 3)
      series.offset3d = {v[0], v[1], v[2]};
  }
  for (pugi::xml_node c = node.child("Contour"); c; c = c.next_sibling("Contour")) {
    Contour p;
    if (read_contour_element(c, file, lines, p).ok) {
      p.points = p.stored_points;
      series.palette.push_back(std::move(p));
    }
  }
  for (pugi::xml_node z = node.child("ZContour"); z; z = z.next_sibling("ZContour"))
    series.skipped.push_back({file, lines.line(z.offset_debug()),
                              std::string("z-trace '") + z.attribute("name").value() + "'",
                              "z-traces are not reconstructed"});
}

}  // namespace

StreamedSeries detail::stream_reconstruct(const fs::path& ser_in, const SectionVisitor& visit, Progress& progress,
                                          std::size_t threads, const SharedReading* shared) {
  fs::path ser = ser_in;
  std::error_code ec;
  if (fs::is_directory(ser, ec)) {
    std::vector<fs::path> found;
    for (const auto& e : fs::directory_iterator(ser, ec))
      if (e.path().extension() == ".ser") found.push_back(e.path());
    if (found.empty())
      throw InvalidInput(ser.string(), 0, "the folder holds no .ser file", "open a RECONSTRUCT series");
    std::sort(found.begin(), found.end());
    if (found.size() > 1)
      throw InvalidInput(ser.string(), 0,
                         "the folder holds " + std::to_string(found.size()) + " .ser files",
                         "open one of them directly");
    ser = found.front();
  }
  if (!fs::exists(ser, ec)) throw IoError(ser.string() + ": no such file");
  progress.begin_stage("Reading RECONSTRUCT series", 1.0);

  StreamedSeries out;
  Series& series = out.header;
  series.format = "reconstruct";
  series.source_path = ser.string();
  series.name = ser.stem().string();
  read_series_file(ser, series);

  // Section files: <stem>.<integer>. Anything else in the folder is not part of the series.
  const fs::path folder = ser.has_parent_path() ? ser.parent_path() : fs::path(".");
  const std::string stem = series.name;
  std::vector<std::pair<long long, fs::path>> files;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file(ec)) continue;
    const std::string fname = e.path().filename().string();
    if (fname.size() <= stem.size() + 1 || fname.compare(0, stem.size(), stem) != 0 ||
        fname[stem.size()] != '.')
      continue;
    const std::string suffix = fname.substr(stem.size() + 1);
    if (suffix.empty() || !std::all_of(suffix.begin(), suffix.end(), ::isdigit)) continue;
    long long idx;
    if (!io::parse_int(suffix, idx)) continue;
    files.emplace_back(idx, e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) series.warnings.push_back(ser.string() + ": no section files " + stem + ".<N> beside it");

  // Each file is parsed, its contours handed to the visitor and released; what stays is the
  // section's metadata.
  std::vector<SectionResult> results(files.size());
  std::vector<std::exception_ptr> errors(files.size());
  std::atomic<std::size_t> next{0}, done{0};
  auto worker = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= files.size() || progress.cancelled()) return;
      if (SharedReading::leaves(shared, i)) {
        progress.advance(static_cast<double>(++done) / static_cast<double>(files.size()));
        continue;
      }
      try {
        results[i] = read_section_file(files[i].second, files[i].first);
        if (results[i].is_section) {
          std::vector<Contour> contours = std::move(results[i].section.contours);
          results[i].section.contours = std::vector<Contour>();
          Section full = results[i].section;  // the metadata stays
          full.contours = std::move(contours);
          visit(i, std::move(full));
        }
      } catch (...) {
        errors[i] = std::current_exception();
      }
      progress.advance(static_cast<double>(++done) / static_cast<double>(files.size()));
    }
  };
  const unsigned n_threads =
      threads ? static_cast<unsigned>(threads) : std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), 8u));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n_threads && t < files.size(); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  progress.throw_if_cancelled();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
  if (shared && shared->parses && shared->exchange) {
    // The others' sections' metadata from them, this process's to them.
    std::vector<SectionMetadata> own;
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (SharedReading::leaves(shared, i)) continue;
      SectionMetadata m;
      m.item = i;
      m.is_section = results[i].is_section;
      m.section = results[i].section;
      m.section.images.clear();
      m.skipped = results[i].skipped;
      m.warnings = results[i].warnings;
      own.push_back(std::move(m));
    }
    std::vector<char> known(files.size(), 0);
    for (SectionMetadata& m : shared->exchange(std::move(own))) {
      if (m.item >= files.size())
        throw IoError(ser.string() + ": another process read section file " + std::to_string(m.item) + " of only " +
                      std::to_string(files.size()) + " (do all processes see the same folder?)");
      known[m.item] = 1;
      if (!SharedReading::leaves(shared, m.item)) continue;  // its own
      results[m.item].is_section = m.is_section;
      results[m.item].section = std::move(m.section);
      results[m.item].skipped = std::move(m.skipped);
      results[m.item].warnings = std::move(m.warnings);
    }
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!known[i])
        throw IoError(files[i].second.string() + ": no process read this section file (do all processes see the same folder?)");
  }

  std::vector<std::size_t> items;
  for (std::size_t i = 0; i < results.size(); ++i) {
    SectionResult& r = results[i];
    series.skipped.insert(series.skipped.end(), r.skipped.begin(), r.skipped.end());
    series.warnings.insert(series.warnings.end(), r.warnings.begin(), r.warnings.end());
    if (r.is_section) {
      series.sections.push_back(std::move(r.section));
      items.push_back(i);
    }
  }
  // Two files with the same Section index would be ambiguous; keep the first, report the rest.
  std::vector<std::size_t> order(series.sections.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return series.sections[a].index < series.sections[b].index;
  });
  std::vector<Section> sorted;
  for (std::size_t k : order) {
    Section& s = series.sections[k];
    if (!sorted.empty() && sorted.back().index == s.index) {
      series.skipped.push_back({s.source_file, 1, "section " + std::to_string(s.index),
                                "duplicate section index (also in " + sorted.back().source_file + ")"});
      continue;
    }
    sorted.push_back(std::move(s));
    out.item_of.push_back(items[k]);
  }
  series.sections = std::move(sorted);
  apply_reconstruct_z_rule(series);
  progress.advance(1.0);
  return out;
}

Series read_reconstruct(const fs::path& ser, Progress& progress) {
  std::mutex mutex;
  std::vector<std::vector<Contour>> contours;
  StreamedSeries s = detail::stream_reconstruct(ser, [&](std::size_t item, Section&& section) {
    std::lock_guard<std::mutex> lock(mutex);
    if (contours.size() <= item) contours.resize(item + 1);
    contours[item] = std::move(section.contours);
  }, progress);
  return detail::assemble(std::move(s), std::move(contours));
}

}  // namespace um
