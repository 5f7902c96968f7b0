#pragma once
// Internal to um_ops: the writers that pick a format by the output's extension.
#include <cctype>
#include <filesystem>
#include <string>

namespace um::ops::detail {

/// The extension with its dot, lower-cased (".VTU" -> ".vtu"; "" when there is none).
inline std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace um::ops::detail
