#pragma once
// The one error type for bad user input (files, fields, values). Commands map it
// to exit code 2; anything else escaping is an internal failure (exit code 1).
#include <stdexcept>
#include <string>

namespace calmride {

class InputError : public std::runtime_error {
 public:
  // source: file name (or "<built-in NAME>"); field: JSON path such as
  // "segments[3].radius" (may be empty); value: the offending value as text.
  InputError(std::string source, std::string field, std::string value, const std::string& problem);

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_, field_, value_, problem_;
};

}  // namespace calmride
