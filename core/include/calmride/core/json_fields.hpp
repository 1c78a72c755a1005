#pragma once
// Strict reading of JSON objects into option structs: every key must be read
// (unknown keys are errors, they are usually typos), numbers must be finite,
// and every error names the source, the JSON path and the value.
#include <nlohmann/json.hpp>

#include <optional>
#include <set>
#include <string>

namespace calmride {

// Parses JSON text; syntax errors become InputError with line and column.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);
// Reads and parses a file; an unreadable file is an InputError.
nlohmann::json read_json_file(const std::string& path);

class JsonFields {
 public:
  // `object` must outlive this reader. Throws if it is not a JSON object.
  JsonFields(const nlohmann::json& object, std::string source, std::string path);
  JsonFields(nlohmann::json&&, std::string, std::string) = delete;  // a temporary would dangle

  bool has(const std::string& key) const;
  double number(const std::string& key) const;  // required
  double number(const std::string& key, double fallback) const;
  std::optional<double> optional_number(const std::string& key) const;
  int integer(const std::string& key, int fallback) const;
  std::string string(const std::string& key) const;  // required
  std::string string(const std::string& key, const std::string& fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  const nlohmann::json& array(const std::string& key) const;  // required, non-empty
  JsonFields object(const std::string& key) const;            // required
  JsonFields element(const nlohmann::json& array, std::size_t index, const std::string& key) const;
  const nlohmann::json* raw(const std::string& key) const;  // marks the key as read

  // Throws on the first key that was never read.
  void reject_unknown_keys() const;

  std::string path_of(const std::string& key) const;
  const std::string& source() const { return source_; }
  [[noreturn]] void fail(const std::string& key, const std::string& value, const std::string& problem) const;
  // Value text of a key for messages.
  std::string value_text(const std::string& key) const;

 private:
  const nlohmann::json* find(const std::string& key) const;
  [[noreturn]] void fail_missing(const std::string& key) const;

  const nlohmann::json& object_;
  std::string source_;
  std::string path_;
  mutable std::set<std::string> read_;  // every key asked for, present or not
};

// Text of a number for error messages ("nan", "inf", or shortest round-trip form).
std::string number_text(double value);
// A JSON value as text for messages, at most 80 characters.
std::string json_excerpt(const nlohmann::json& value);
// JSON text (indent < 0: one line); invalid UTF-8 in a string (a path, an id from a file)
// becomes U+FFFD instead of nlohmann's type_error 316: every JSON calmride writes or sends.
std::string json_text(const nlohmann::json& value, int indent = -1);
// Documents nest at most this deep; deeper ones are InputErrors.
inline constexpr int max_json_depth = 64;

}  // namespace calmride
