#pragma once
// Small, fast text helpers shared by the readers: number scanning that tolerates RECONSTRUCT's
// separators, line numbers from byte offsets, and whole-file reads with clear errors.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.h"

namespace um::io {

/// Reads a whole file. Throws IoError naming the file when it cannot be opened or read.
std::string read_file(const std::filesystem::path& path);

/// Writes `data` to `path` whole: into a temporary file beside it, renamed over `path` once
/// complete, so that a crash or a full disk never leaves a half-written file under the real
/// name. Throws IoError naming the file.
void write_file(const std::filesystem::path& path, const std::string& data);

/// 1-based line number of byte `offset` in `text` (a linear scan: for one-off messages).
int line_of_offset(std::string_view text, std::size_t offset);

/// Line numbers of many offsets in one text: O(log lines) per look-up.
class LineIndex {
 public:
  explicit LineIndex(std::string_view text);
  int line(std::size_t offset) const;

 private:
  std::vector<std::size_t> newlines_;
};

/// Parses every number in `text` the way RECONSTRUCT does: any character that cannot start a
/// number (comma, space, tab, newline, ...) separates. Returns false on a token that starts
/// like a number but is not one (e.g. "1.2.3" or "nan"), with `bad_at` its offset.
bool scan_numbers(std::string_view text, std::vector<double>& out, std::size_t* bad_at = nullptr);

/// Parses `text` as pairs "x y, x y, ..."; false if the count of numbers is odd or a token is bad.
bool scan_points(std::string_view text, std::vector<Vec2>& out, std::size_t* bad_at = nullptr);

/// Parses one number, allowing surrounding blanks. False if `text` is not exactly one number.
bool parse_double(std::string_view text, double& value);
bool parse_int(std::string_view text, long long& value);

/// Appends the shortest decimal that reads back to exactly `v`.
void append_number(std::string& out, double v);
/// Appends "x y z" (shortest decimals, one space between).
void append_xyz(std::string& out, double x, double y, double z);

/// Replaces control characters other than tab, CR and LF by spaces, and '&' that does not
/// start an XML entity by "&amp;", so that real files with such bytes parse. Returns the
/// number of replacements.
std::size_t sanitize_xml(std::string& text);

}  // namespace um::io
