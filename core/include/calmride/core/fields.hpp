#pragma once
// Options structs that list their fields once. A struct S provides
// visit_fields (see FieldsOf), calling v(name, member, rule) for each number
// (double, int, or std::optional<double>: unset = a default decided elsewhere,
// written as null), v(name, member) for each flag and each Band, and
// v(name, member, names) for each enum with its name table, where name is
// a JSON path ("section.key"). JSON reading, JSON writing, validation and
// lookups by name (search spaces) are then written once, here.
#include "calmride/core/enum_names.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>

namespace calmride::core {

// For the declaration of S's field list, on S and const S alike:
//   template <class Self, class Visitor, core::FieldsOf<Self, S> = 0> void visit_fields(Self&, Visitor&&);
template <class Self, class S>
using FieldsOf = std::enable_if_t<std::is_same_v<std::remove_const_t<Self>, S>, int>;

enum class Rule { positive, non_negative, finite };  // what a number field must be (an int: >= 1, >= 0, any)

inline bool allowed(double value, Rule rule) {
  if (!std::isfinite(value)) return false;
  return rule == Rule::finite || (rule == Rule::positive ? value > 0.0 : value >= 0.0);
}
inline const char* describe(Rule rule) {
  switch (rule) {
    case Rule::positive:
      return "must be a positive number";
    case Rule::non_negative:
      return "must be a non-negative number";
    case Rule::finite:
      return "must be a finite number";
  }
  return "";
}

// A frequency band [low, high], written [low, high] in JSON; needs 0 < low < high.
struct Band {
  double low = 0.0, high = 0.0;
};
inline void to_json(nlohmann::json& j, const Band& b) { j = nlohmann::json::array({b.low, b.high}); }
inline std::string band_text(const Band& b) { return "[" + number_text(b.low) + ", " + number_text(b.high) + "]"; }
// Empty if the band is valid, else what is wrong. Nearly equal edges are
// rejected: a band-pass filter of that band has a repeated eigenvalue.
inline std::string band_problem(const Band& b) {
  if (!(b.low > 0.0) || !std::isfinite(b.high)) return "band edges must be positive and finite";
  if (!(b.high > b.low * (1.0 + 1e-6)))
    return "needs low < high (equal edges give tau1 == tau2, a repeated eigenvalue)";
  return "";
}

namespace internal {

// Reads fields from a JSON object, one JsonFields reader per section.
class FieldReader {
 public:
  FieldReader(const nlohmann::json& document, const std::string& source) : top_(document, source, "") {}
  void operator()(const std::string& name, double& value, Rule) { value = section(name).number(key(name), value); }
  void operator()(const std::string& name, int& value, Rule) { value = section(name).integer(key(name), value); }
  void operator()(const std::string& name, std::optional<double>& value, Rule) {
    const JsonFields& f = section(name);
    const nlohmann::json* raw = f.raw(key(name));
    if (!raw) return;
    value = raw->is_null() ? std::nullopt : f.optional_number(key(name));  // null: back to the default
  }
  void operator()(const std::string& name, bool& value) { value = section(name).boolean(key(name), value); }
  void operator()(const std::string& name, Band& value) {
    const JsonFields& f = section(name);
    const nlohmann::json* band = f.raw(key(name));
    if (!band) return;
    if (!band->is_array() || band->size() != 2 || !(*band)[0].is_number() || !(*band)[1].is_number())
      f.fail(key(name), json_excerpt(*band), "expected [low, high]");
    value = {(*band)[0].get<double>(), (*band)[1].get<double>()};
  }
  template <class E, std::size_t N>
  void operator()(const std::string& name, E& value, const std::array<EnumName<E>, N>& names) {
    const JsonFields& f = section(name);
    const nlohmann::json* text = f.raw(key(name));
    if (!text) return;
    if (text->is_string())
      for (const EnumName<E>& n : names)
        if (text->get<std::string>() == n.name) {
          value = n.value;
          return;
        }
    f.fail(key(name), json_excerpt(*text), "expected " + enum_choices(names));
  }
  void finish() const {
    for (const auto& [name, fields] : sections_) fields->reject_unknown_keys();
    top_.reject_unknown_keys();
  }

 private:
  static std::string key(const std::string& name) { return name.substr(name.find('.') + 1); }
  const JsonFields& section(const std::string& name) {
    const std::size_t dot = name.find('.');
    if (dot == std::string::npos) return top_;
    const std::string part = name.substr(0, dot);
    auto it = sections_.find(part);
    if (it == sections_.end()) {
      static const nlohmann::json empty = nlohmann::json::object();
      it = sections_
               .emplace(part, std::make_unique<JsonFields>(top_.has(part) ? top_.object(part)
                                                                          : JsonFields(empty, top_.source(), part)))
               .first;
    }
    return *it->second;
  }
  JsonFields top_;
  std::map<std::string, std::unique_ptr<JsonFields>> sections_;
};

}  // namespace internal

namespace internal {

struct FieldCheck {
  const std::string& source;
  void operator()(const std::string& name, const double& value, Rule rule) const {
    if (!allowed(value, rule)) throw InputError(source, name, number_text(value), describe(rule));
  }
  void operator()(const std::string& name, const int& value, Rule rule) const {
    if (rule != Rule::finite && value < (rule == Rule::positive ? 1 : 0))
      throw InputError(source, name, std::to_string(value),
                       rule == Rule::positive ? "must be at least 1" : "must not be negative");
  }
  void operator()(const std::string& name, const std::optional<double>& value, Rule rule) const {
    if (value) (*this)(name, *value, rule);
  }
  void operator()(const std::string& name, const Band& value) const {
    if (const std::string problem = band_problem(value); !problem.empty())
      throw InputError(source, name, band_text(value), problem);
  }
  void operator()(const std::string&, const bool&) const {}
  template <class E, std::size_t N>
  void operator()(const std::string&, const E&, const std::array<EnumName<E>, N>&) const {}  // read from its table
};

struct FieldPut {
  nlohmann::json& j;
  void set(const std::string& name, nlohmann::json value) const {
    const std::size_t dot = name.find('.');
    if (dot == std::string::npos)
      j[name] = std::move(value);
    else
      j[name.substr(0, dot)][name.substr(dot + 1)] = std::move(value);
  }
  template <class T>
  void operator()(const std::string& name, const T& value, Rule) const {
    set(name, value);
  }
  void operator()(const std::string& name, const std::optional<double>& value, Rule) const {
    set(name, value ? nlohmann::json(*value) : nlohmann::json());
  }
  void operator()(const std::string& name, const bool& value) const { set(name, value); }
  void operator()(const std::string& name, const Band& value) const { set(name, value); }
  template <class E, std::size_t N>
  void operator()(const std::string& name, const E& value, const std::array<EnumName<E>, N>& names) const {
    set(name, enum_name(names, value));
  }
};

struct NumberFinder {
  const std::string& name;
  double* found = nullptr;
  void operator()(const std::string& n, double& value, Rule) {
    if (n == name) found = &value;
  }
  void operator()(const std::string&, int&, Rule) {}
  void operator()(const std::string&, std::optional<double>&, Rule) {}
  void operator()(const std::string&, bool&) {}
  void operator()(const std::string&, Band&) {}
  template <class E, std::size_t N>
  void operator()(const std::string&, E&, const std::array<EnumName<E>, N>&) {}
};

}  // namespace internal

// Checks every number against its rule; InputError names `source`, the field and the value.
template <class S>
void validate_fields(const S& s, const std::string& source) {
  visit_fields(s, internal::FieldCheck{source});
}

// Applies a JSON object's fields onto `s` (unknown keys, non-finite values and
// unknown enum names are InputErrors naming `source`), then validates.
template <class S>
void read_fields(const nlohmann::json& document, const std::string& source, S& s) {
  internal::FieldReader reader(document, source);
  visit_fields(s, reader);
  reader.finish();
  validate_fields(s, source);
}

// Every field, nested by section (enums by name).
template <class S>
nlohmann::json fields_json(const S& s) {
  nlohmann::json j = nlohmann::json::object();
  visit_fields(s, internal::FieldPut{j});
  return j;
}

// The number field called `name`, or nullptr.
template <class S>
double* find_number(S& s, const std::string& name) {
  internal::NumberFinder find{name};
  visit_fields(s, find);
  return find.found;
}

}  // namespace calmride::core
