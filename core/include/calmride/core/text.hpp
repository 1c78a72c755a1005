#pragma once
// Text for reports printed to people and for free-text cells of our files.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

namespace calmride::core {

// Whether text[0..] starts a decimal number, [+-]digits[.digits][(e|E)[+-]digits] (a point
// with digits on one side at least), and where it ends: no hexadecimal, inf or nan (strtod's).
inline const char* decimal_end(const char* text) {
  const auto digits = [](const char*& p) {
    const char* start = p;
    while (*p >= '0' && *p <= '9') ++p;
    return p != start;
  };
  const char* p = text;
  if (*p == '+' || *p == '-') ++p;
  const bool whole = digits(p);
  const bool fraction = *p == '.' && (++p, digits(p));
  if (!whole && !fraction) return nullptr;
  if (*p == 'e' || *p == 'E') {
    const char* exponent = p + 1;
    if (*exponent == '+' || *exponent == '-') ++exponent;
    if (!digits(exponent)) return nullptr;
    p = exponent;
  }
  return p;
}

// What an XML reader says of a text finite_number refuses.
inline constexpr const char* kNotADecimalNumber = "is not a finite decimal number";

// The finite decimal number a file's text holds (white space around it allowed), or none:
// what the XML readers take from an attribute or an element.
inline std::optional<double> finite_number(const char* text) {
  while (*text != '\0' && std::strchr(" \t\r\n", *text) != nullptr) ++text;
  const char* end = decimal_end(text);
  if (end == nullptr) return std::nullopt;
  while (*end != '\0' && std::strchr(" \t\r\n", *end) != nullptr) ++end;
  if (*end != '\0') return std::nullopt;
  const double v = std::strtod(text, nullptr);
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// value with `decimals` digits after the point ("%.*f").
inline std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

// `text` on one line for a message or a CSV cell: line breaks become spaces,
// commas semicolons, and more than 200 characters end in "...".
inline std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r' || c == ',') c = c == ',' ? ';' : ' ';
  return text.size() > 200 ? text.substr(0, 200) + "..." : text;
}

// `text` safe to print on a terminal: control characters (C0, DEL, and C1 as UTF-8)
// written as escapes (\x1b, \u009b), so that text from a file can neither send
// terminal commands nor, with keep_newlines false, start a line of its own ("\n").
// Tabs stay; with keep_newlines, line breaks too.
inline std::string printable(const std::string& text, bool keep_newlines = false) {
  std::string out;
  out.reserve(text.size());
  char hex[8];
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    const auto next = i + 1 < text.size() ? static_cast<unsigned char>(text[i + 1]) : 0;
    if (c == 0xC2 && next >= 0x80 && next <= 0x9F) {  // U+0080..U+009F
      std::snprintf(hex, sizeof hex, "\\u00%02x", next);
      out += hex;
      ++i;
    } else if ((c < 0x20 && c != '\t' && !(keep_newlines && c == '\n')) || c == 0x7F) {
      if (c == '\n' || c == '\r')
        out += c == '\n' ? "\\n" : "\\r";
      else {
        std::snprintf(hex, sizeof hex, "\\x%02x", c);
        out += hex;
      }
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

}  // namespace calmride::core
