// Seeded random mutation of the built-in scenarios: every result is either a
// valid Route or an InputError, never another exception, a crash or a hang.
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/scenario.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace calmride;
using namespace calmride::scenarios;
using nlohmann::json;

namespace {

// All JSON pointers into a document.
void collect(const json& j, const json::json_pointer& at, std::vector<json::json_pointer>& out) {
  out.push_back(at);
  if (j.is_object())
    for (auto it = j.begin(); it != j.end(); ++it) collect(it.value(), at / it.key(), out);
  else if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) collect(j[i], at / i, out);
}

json random_value(std::mt19937& rng) {
  std::uniform_int_distribution<int> kind(0, 11);
  std::uniform_real_distribution<double> real(-1000.0, 1000.0);
  switch (kind(rng)) {
    case 0:
      return 0;
    case 1:
      return -1.5;
    case 2:
      return real(rng);
    case 3:
      return 1e300;
    case 4:
      return "text";
    case 5:
      return nullptr;
    case 6:
      return json::array();
    case 7:
      return json::object();
    case 8:
      return true;
    case 9:
      return 1e-9;
    case 10:
      return std::uniform_real_distribution<double>(0.0, 5.0)(rng);
    default:
      return 361;
  }
}

// 0 = a valid Route, 1 = an InputError; anything else fails the test.
int outcome(const json& document) {
  try {
    const Route route(parse_scenario(document, "mutant.json"));
    EXPECT_GE(route.stations().size(), 2u);
    EXPECT_TRUE(std::isfinite(route.length()));
    return 0;
  } catch (const InputError& e) {
    EXPECT_FALSE(std::string(e.what()).empty());
    return 1;
  }
}

}  // namespace

TEST(ScenarioMutation, RandomTreeMutationsGiveARouteOrAnInputError) {
  std::mt19937 rng(20231);
  int valid = 0, rejected = 0;
  const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const BuiltinInfo& info : builtin_scenarios()) n.push_back(info.name);
    return n;
  }();
  const std::string source_dir = CALMRIDE_SOURCE_DIR;
  for (const std::string& name : names) {
    const json base = read_json_file(source_dir + "/scenarios/data/" + name + ".json");
    std::vector<json::json_pointer> pointers;
    collect(base, json::json_pointer(), pointers);
    for (int trial = 0; trial < 600; ++trial) {
      json mutant = base;
      const int edits = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int e = 0; e < edits; ++e) {
        const json::json_pointer& p = pointers[std::uniform_int_distribution<std::size_t>(1, pointers.size() - 1)(rng)];
        if (!mutant.contains(p)) continue;
        switch (std::uniform_int_distribution<int>(0, 3)(rng)) {
          case 0:
            mutant[p] = random_value(rng);
            break;  // replace
          case 1:   // delete
            if (mutant[p.parent_pointer()].is_object())
              mutant[p.parent_pointer()].erase(p.back());
            else
              mutant[p.parent_pointer()].erase(std::stoul(p.back()));
            break;
          case 2:
            if (mutant[p].is_object()) mutant[p]["extra_key"] = 1;
            break;  // unknown key
          default:
            if (mutant[p].is_number()) mutant[p] = -mutant[p].get<double>();
            break;  // negate
        }
      }
      (outcome(mutant) == 0 ? valid : rejected)++;
    }
  }
  EXPECT_GT(rejected, 100);
  EXPECT_GT(valid, 10);  // some mutations stay valid (e.g. a different description)
}

TEST(ScenarioMutation, RandomTextCorruptionGivesARouteOrAnInputError) {
  std::mt19937 rng(7);
  const std::string source_dir = CALMRIDE_SOURCE_DIR;
  const json base = read_json_file(source_dir + "/scenarios/data/s-bend.json");
  const std::string text = base.dump();
  const std::string alphabet = "{}[],:\"0123456789.-eE ntfa";
  for (int trial = 0; trial < 1500; ++trial) {
    std::string mutant = text;
    const std::size_t pos = std::uniform_int_distribution<std::size_t>(0, mutant.size() - 1)(rng);
    mutant[pos] = alphabet[std::uniform_int_distribution<std::size_t>(0, alphabet.size() - 1)(rng)];
    try {
      outcome(parse_json_text(mutant, "mutant.json"));
    } catch (const InputError&) {}
  }
}
