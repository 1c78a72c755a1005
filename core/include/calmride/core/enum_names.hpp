#pragma once
// Enums spelled as text in files and on the command line: one name table per
// enum serves parsing (with an error naming the choices) and printing.
#include "calmride/core/input_error.hpp"

#include <array>
#include <string>

namespace calmride::core {

template <class E>
struct EnumName {
  const char* name;
  E value;
};

// "a, b or c" from a name table.
template <class E, std::size_t N>
std::string enum_choices(const std::array<EnumName<E>, N>& names) {
  std::string text;
  for (std::size_t i = 0; i < N; ++i) text += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + names[i].name;
  return text;
}

// The value named `text`; InputError naming `source`, `field`, the text and the choices otherwise.
template <class E, std::size_t N>
E parse_enum(const std::array<EnumName<E>, N>& names, const std::string& text, const std::string& source,
             const std::string& field) {
  for (const EnumName<E>& n : names)
    if (text == n.name) return n.value;
  throw InputError(source, field, text, "expected " + enum_choices(names));
}

template <class E, std::size_t N>
const char* enum_name(const std::array<EnumName<E>, N>& names, E value) {
  for (const EnumName<E>& n : names)
    if (n.value == value) return n.name;
  return "?";
}

}  // namespace calmride::core
