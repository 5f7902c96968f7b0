#pragma once
// pugixml helpers private to the XML readers (never included by public headers).
#include <pugixml.hpp>

#include <string>
#include <string_view>

#include "core/errors.h"
#include "io/text_scan.h"

namespace um::io {

/// Parses `text` (copied by pugixml). Node offsets are offsets into `text`, so line numbers
/// come from line_of_offset(text, node.offset_debug()). Throws InvalidInput with the line.
inline void parse_xml(pugi::xml_document& doc, const std::string& text, const std::string& file) {
  const unsigned flags = pugi::parse_default | pugi::parse_ws_pcdata_single;
  pugi::xml_parse_result r = doc.load_buffer(text.data(), text.size(), flags, pugi::encoding_latin1);
  if (!r)
    throw InvalidInput(file, line_of_offset(text, static_cast<std::size_t>(r.offset)),
                       std::string("not well-formed XML: ") + r.description(),
                       "repair or remove this file; the rest of the series is fine");
}

inline bool attr_bool(const pugi::xml_node& n, const char* name, bool fallback) {
  pugi::xml_attribute a = n.attribute(name);
  if (!a) return fallback;
  std::string_view v = a.value();
  if (v == "true" || v == "TRUE" || v == "True" || v == "1") return true;
  if (v == "false" || v == "FALSE" || v == "False" || v == "0") return false;
  return fallback;
}

}  // namespace um::io
