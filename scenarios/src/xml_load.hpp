#pragma once
// Loading an XML text for the road readers: a parse error names the source and its line.
#include "calmride/core/input_error.hpp"

#include <pugixml.hpp>

#include <algorithm>
#include <string>

namespace calmride::scenarios::internal {

inline void load_xml(pugi::xml_document& doc, const std::string& xml, const std::string& source) {
  const pugi::xml_parse_result result = doc.load_buffer(xml.data(), xml.size());
  if (result) return;
  const std::ptrdiff_t at = std::min<std::ptrdiff_t>(result.offset, static_cast<std::ptrdiff_t>(xml.size()));
  const long line = 1 + std::count(xml.begin(), xml.begin() + at, '\n');
  throw InputError(source, "", "line " + std::to_string(line), std::string("malformed XML: ") + result.description());
}

}  // namespace calmride::scenarios::internal
