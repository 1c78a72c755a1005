#include "calmride/core/json_fields.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/input_file.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace calmride {

namespace {
// Edit distance, to point at a likely typo when a required key is missing.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}
}  // namespace

std::string number_text(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

std::string json_text(const nlohmann::json& value, int indent) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string json_excerpt(const nlohmann::json& value) {
  std::string text = json_text(value);
  if (text.size() > 80) text = text.substr(0, 77) + "...";
  return text;
}

nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  // Nesting is bounded while parsing: a deep document would otherwise overflow
  // the stack wherever it is later walked recursively (printing, destruction).
  const auto bounded = [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > max_json_depth)
      throw InputError(source, "", "", "JSON nested deeper than " + std::to_string(max_json_depth) + " levels");
    return true;
  };
  try {
    return nlohmann::json::parse(text, bounded);
  } catch (const nlohmann::json::exception& e) {
    // Syntax errors carry "at line L, column C"; out_of_range covers numbers like 1e999.
    std::string message = e.what();
    const auto cut = message.find(']');
    const auto first = text.find_first_not_of(" \t\r\n");
    const std::string hint = first != std::string::npos && text[first] == '<'
                                 ? " (this looks like XML: OpenDRIVE roads are read from files named .xodr)"
                                 : "";
    throw InputError(source, "", "",
                     "malformed JSON: " + (cut == std::string::npos ? message : message.substr(cut + 2)) + hint);
  }
}

nlohmann::json read_json_file(const std::string& path) {
  return parse_json_text(read_input_file(path, "a JSON file"), path);
}

JsonFields::JsonFields(const nlohmann::json& object, std::string source, std::string path)
    : object_(object), source_(std::move(source)), path_(std::move(path)) {
  if (!object_.is_object())
    throw InputError(source_, path_.empty() ? "(top level)" : path_, json_excerpt(object_), "expected a JSON object");
}

std::string JsonFields::path_of(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void JsonFields::fail(const std::string& key, const std::string& value, const std::string& problem) const {
  throw InputError(source_, path_of(key), value, problem);
}

const nlohmann::json* JsonFields::find(const std::string& key) const {
  read_.insert(key);  // every key asked for is known, present or not (the suggestions of reject_unknown_keys)
  auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

bool JsonFields::has(const std::string& key) const {
  read_.insert(key);  // known, as in find()
  return object_.contains(key);
}

std::string JsonFields::value_text(const std::string& key) const {
  auto it = object_.find(key);
  return it == object_.end() ? "" : json_excerpt(*it);
}

const nlohmann::json* JsonFields::raw(const std::string& key) const { return find(key); }

std::optional<double> JsonFields::optional_number(const std::string& key) const {
  const nlohmann::json* value = find(key);
  if (!value) return std::nullopt;
  if (!value->is_number()) fail(key, json_excerpt(*value), "expected a number");
  const double number = value->get<double>();
  if (!std::isfinite(number)) fail(key, number_text(number), "must be a finite number");
  return number;
}

namespace {
// The candidate nearest to `name` if it is close: a few edits away, or one name
// inside the other (sweep_angle_deg for angle_deg); empty if none is.
std::string nearest(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    const std::size_t shorter = std::min(name.size(), c.size());
    const bool close = d <= std::max<std::size_t>(1, c.size() / 3) ||
                       (shorter >= 3 && (name.find(c) != std::string::npos || c.find(name) != std::string::npos));
    if (close && d < best_distance) best = c, best_distance = d;
  }
  return best;
}
}  // namespace

void JsonFields::fail_missing(const std::string& key) const {
  std::vector<std::string> unread;
  for (auto it = object_.begin(); it != object_.end(); ++it)
    if (!read_.count(it.key())) unread.push_back(it.key());
  const std::string guess = nearest(key, unread);
  fail(key, "",
       guess.empty() ? "required field is missing"
                     : "required field is missing (is \"" + guess + "\" a misspelling of it?)");
}

double JsonFields::number(const std::string& key) const {
  auto value = optional_number(key);
  if (!value) fail_missing(key);
  return *value;
}

double JsonFields::number(const std::string& key, double fallback) const {
  return optional_number(key).value_or(fallback);
}

int JsonFields::integer(const std::string& key, int fallback) const {
  const nlohmann::json* value = find(key);
  if (!value) return fallback;
  // Unsigned values are compared as unsigned: 2^64 - 1 must not wrap to -1.
  const bool in_range =
      value->is_number_unsigned()
          ? value->get<unsigned long long>() <= static_cast<unsigned long long>(std::numeric_limits<int>::max())
          : value->is_number_integer() && value->get<long long>() <= std::numeric_limits<int>::max() &&
                value->get<long long>() >= std::numeric_limits<int>::min();
  if (!in_range) fail(key, json_excerpt(*value), "expected an integer within [-2^31, 2^31)");
  return value->get<int>();
}

std::string JsonFields::string(const std::string& key) const {
  const nlohmann::json* value = find(key);
  if (!value) fail_missing(key);
  if (!value->is_string()) fail(key, json_excerpt(*value), "expected a string");
  return value->get<std::string>();
}

std::string JsonFields::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

bool JsonFields::boolean(const std::string& key, bool fallback) const {
  const nlohmann::json* value = find(key);
  if (!value) return fallback;
  if (!value->is_boolean()) fail(key, json_excerpt(*value), "expected true or false");
  return value->get<bool>();
}

const nlohmann::json& JsonFields::array(const std::string& key) const {
  const nlohmann::json* value = find(key);
  if (!value) fail_missing(key);
  if (!value->is_array()) fail(key, json_excerpt(*value), "expected an array");
  if (value->empty()) fail(key, "[]", "must not be empty");
  return *value;
}

JsonFields JsonFields::object(const std::string& key) const {
  const nlohmann::json* value = find(key);
  if (!value) fail_missing(key);
  return JsonFields(*value, source_, path_of(key));
}

JsonFields JsonFields::element(const nlohmann::json& array, std::size_t index, const std::string& key) const {
  return JsonFields(array.at(index), source_, path_of(key) + "[" + std::to_string(index) + "]");
}

void JsonFields::reject_unknown_keys() const {
  for (auto it = object_.begin(); it != object_.end(); ++it) {
    if (read_.count(it.key())) continue;
    const std::string guess = nearest(it.key(), std::vector<std::string>(read_.begin(), read_.end()));
    fail(it.key(), json_excerpt(it.value()),
         guess.empty() ? "unknown key (is it misspelt?)" : "unknown key (did you mean \"" + guess + "\"?)");
  }
}

}  // namespace calmride
