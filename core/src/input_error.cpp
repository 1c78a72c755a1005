#include "calmride/core/input_error.hpp"

namespace calmride {
namespace {
std::string compose(const std::string& source, const std::string& field, const std::string& value,
                    const std::string& problem) {
  std::string text = source;
  if (!field.empty()) text += ": " + field;
  if (!value.empty()) text += " = " + value;
  return text + ": " + problem;
}
}  // namespace

InputError::InputError(std::string source, std::string field, std::string value, const std::string& problem)
    : std::runtime_error(compose(source, field, value, problem)),
      source_(std::move(source)),
      field_(std::move(field)),
      value_(std::move(value)),
      problem_(problem) {}

}  // namespace calmride
