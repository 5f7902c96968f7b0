#include "io/text_scan.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>

#include "core/errors.h"

namespace um::io {

void write_file(const std::filesystem::path& path, const std::string& data) {
  std::filesystem::path tmp = path;
  tmp += ".partial";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw IoError(path.string() + ": cannot create the file (" + std::strerror(errno) + ")");
    f.write(data.data(), static_cast<std::streamsize>(data.size()));
    f.close();
    if (!f) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw IoError(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw IoError(path.string() + ": cannot replace the file (" + ec.message() + ")");
  }
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the file (" + std::strerror(errno) + ")");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError(path.string() + ": cannot read the file size");
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (size > 0 && !in.read(data.data(), size))
    throw IoError(path.string() + ": read error after " + std::to_string(in.gcount()) + " bytes");
  return data;
}

int line_of_offset(std::string_view text, std::size_t offset) {
  if (offset > text.size()) offset = text.size();
  int line = 1;
  for (std::size_t i = 0; i < offset; ++i)
    if (text[i] == '\n') ++line;
  return line;
}

LineIndex::LineIndex(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\n') newlines_.push_back(i);
}

int LineIndex::line(std::size_t offset) const {
  return 1 + static_cast<int>(std::lower_bound(newlines_.begin(), newlines_.end(), offset) - newlines_.begin());
}

static inline bool starts_number(char c) {
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.';
}

bool scan_numbers(std::string_view text, std::vector<double>& out, std::size_t* bad_at) {
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end) {
    if (!starts_number(*p)) {
      ++p;
      continue;
    }
    const char* start = p;
    if (*p == '+') ++p;  // from_chars rejects a leading '+'
    double v;
    auto res = std::from_chars(p, end, v);
    if (res.ec != std::errc() || !std::isfinite(v)) {
      if (bad_at) *bad_at = static_cast<std::size_t>(start - text.data());
      return false;
    }
    p = res.ptr;
    // A number glued to a dot or letter ("1.2.3", "12abc") is malformed; a sign starts the next number.
    if (p < end && (*p == '.' || (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z'))) {
      if (bad_at) *bad_at = static_cast<std::size_t>(start - text.data());
      return false;
    }
    out.push_back(v);
  }
  return true;
}

bool scan_points(std::string_view text, std::vector<Vec2>& out, std::size_t* bad_at) {
  thread_local std::vector<double> nums;
  nums.clear();
  if (!scan_numbers(text, nums, bad_at)) return false;
  if (nums.size() % 2 != 0) {
    if (bad_at) *bad_at = text.size();
    return false;
  }
  out.reserve(out.size() + nums.size() / 2);
  for (std::size_t i = 0; i < nums.size(); i += 2) out.push_back({nums[i], nums[i + 1]});
  return true;
}

static std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view text, double& value) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  return res.ec == std::errc() && res.ptr == text.data() + text.size() && std::isfinite(value);
}

bool parse_int(std::string_view text, long long& value) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  return res.ec == std::errc() && res.ptr == text.data() + text.size();
}

void append_number(std::string& out, double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_xyz(std::string& out, double x, double y, double z) {
  append_number(out, x);
  out += ' ';
  append_number(out, y);
  out += ' ';
  append_number(out, z);
}

std::size_t sanitize_xml(std::string& text) {
  std::size_t changes = 0;
  std::string out;
  bool need_copy = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == '&') {
      need_copy = true;
      break;
    }
  }
  if (!need_copy) return 0;
  out.reserve(text.size() + 64);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') {
      out.push_back(' ');
      ++changes;
    } else if (c == '&') {
      std::size_t j = i + 1;
      bool entity = false;
      if (j < text.size() && text[j] == '#') {
        ++j;
        bool hex = j < text.size() && (text[j] == 'x' || text[j] == 'X');
        if (hex) ++j;
        std::size_t digits = 0;
        while (j < text.size() && (hex ? std::isxdigit(static_cast<unsigned char>(text[j]))
                                       : std::isdigit(static_cast<unsigned char>(text[j])))) {
          ++j;
          ++digits;
        }
        entity = digits > 0 && j < text.size() && text[j] == ';';
      } else {
        for (const char* name : {"amp;", "lt;", "gt;", "quot;", "apos;"})
          if (text.compare(j, std::strlen(name), name) == 0) entity = true;
      }
      if (entity) {
        out.push_back('&');
      } else {
        out += "&amp;";
        ++changes;
      }
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  text.swap(out);
  return changes;
}

}  // namespace um::io
