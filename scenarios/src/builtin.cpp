#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/scenario.hpp"

#include <filesystem>

namespace calmride::scenarios {
namespace internal {
const std::vector<std::pair<std::string, std::string>>& builtin_scenario_texts();  // generated
}

std::vector<BuiltinInfo> builtin_scenarios() {
  std::vector<BuiltinInfo> out;
  for (const auto& [name, text] : internal::builtin_scenario_texts()) {
    const Scenario s = parse_scenario(parse_json_text(text, "<built-in " + name + ">"), "<built-in " + name + ">");
    out.push_back({name, s.description});
  }
  return out;
}

Scenario load_scenario(const std::string& name_or_path) {
  for (const auto& [name, text] : internal::builtin_scenario_texts())
    if (name == name_or_path) return parse_scenario(parse_json_text(text, "<built-in " + name + ">"), "<built-in " + name + ">");
  if (std::filesystem::exists(name_or_path)) return read_scenario_file(name_or_path);
  std::string names;
  for (const auto& [name, text] : internal::builtin_scenario_texts()) names += (names.empty() ? "" : ", ") + name;
  throw InputError(name_or_path, "--scenario", name_or_path, "no such file and no built-in scenario of that name (built-ins: " + names + ")");
}

}  // namespace calmride::scenarios
