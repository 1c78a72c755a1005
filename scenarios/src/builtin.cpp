#include "calmride/core/input_error.hpp"
#include "calmride/core/input_file.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/scenario.hpp"
#include "files.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace calmride::scenarios {
namespace internal {
const std::vector<std::pair<std::string, std::string>>& builtin_scenario_texts();  // generated
const std::vector<std::pair<std::string, std::string>>& builtin_file_texts();      // generated

opendrive::Network network_for(const std::string& file, const std::string& source) {
  if (source.rfind("<built-in ", 0) == 0) {
    for (const auto& [name, text] : builtin_file_texts())
      if (name == file) return opendrive::parse_network(text, "<built-in " + name + ">");
    throw InputError(source, "opendrive.file", file, "no such built-in file");
  }
  const std::filesystem::path path = std::filesystem::path(source).parent_path() / file;
  if (!std::filesystem::exists(path))
    throw InputError(source, "opendrive.file", file, "no such file (looked for " + path.string() + ")");
  return opendrive::read_network(path.string());
}
}  // namespace internal

namespace {

Scenario parse_builtin(const std::string& name, const std::string& text, const RoadSelection& selection) {
  const std::string source = "<built-in " + name + ">";
  return parse_scenario(parse_json_text(text, source), source, selection);
}

bool is_opendrive_file(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".xodr" || ext == ".XODR";
}

bool is_lane_csv(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".csv" || ext == ".CSV";
}

// A bare OpenDRIVE file as a scenario: the defaults of JSON scenarios, the
// speed limit at the start as the initial speed, the final speed free.
Scenario opendrive_scenario(const std::string& path, const RoadSelection& selection) {
  if (!selection.commonroad_empty())
    throw InputError(path, "--lanelet/--planning-problem/--centre-band", to_string(ScenarioRef{"", selection}),
                     "apply to CommonRoad files; an OpenDRIVE route is named by --road and --lane");
  Scenario s;
  s.source = path;
  s.name = std::filesystem::path(path).stem().string();
  opendrive::import_route(opendrive::read_network(path), selection, s);
  s.initial_speed = s.primitives.front().v_max.value_or(s.v_max);
  return s;
}

// A road file that is XML, by its root element.
Scenario xml_scenario(const std::string& path, const std::string& root, const RoadSelection& selection) {
  if (root == "OpenDRIVE") return opendrive_scenario(path, selection);
  if (root == "commonRoad") return commonroad::import_route(commonroad::read_document(path), selection);
  const std::string accepted =
      "calmride reads scenario JSON, OpenDRIVE (root <OpenDRIVE>), CommonRoad (root <commonRoad>) and lane CSVs "
      "(x,y; .csv)";
  throw InputError(path, "<" + root + ">", "", "is the root of an XML file no road format has; " + accepted);
}

}  // namespace

namespace {

// A reference's path and values are percent-encoded where they hold its separators, so
// no value can forge another selection and any path reads back.
constexpr const char* kPathSeparators = "%#";
constexpr const char* kValueSeparators = "%#&=,";

std::string encoded(const std::string& text, const char* separators) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (const char c : text)
    if (std::strchr(separators, c) != nullptr)
      out += {'%', hex[static_cast<unsigned char>(c) >> 4], hex[static_cast<unsigned char>(c) & 15]};
    else
      out += c;
  return out;
}

std::string decoded(const std::string& text, const std::string& source) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out += text[i];
      continue;
    }
    const std::string digits = text.substr(i + 1, 2);
    if (digits.size() != 2 || !std::isxdigit(static_cast<unsigned char>(digits[0])) ||
        !std::isxdigit(static_cast<unsigned char>(digits[1])))
      throw InputError(source, "reference", text, "a '%' must begin an escape %XX (two hexadecimal digits)");
    out += static_cast<char>(std::stoi(digits, nullptr, 16));
    i += 2;
  }
  return out;
}

std::vector<std::string> decoded_ids(const std::string& value, const std::string& source, const std::string& field) {
  std::vector<std::string> ids = parse_road_ids(value, source, field);
  for (std::string& id : ids) id = decoded(id, source);
  return ids;
}

}  // namespace

ScenarioRef parse_scenario_ref(const std::string& text) {
  ScenarioRef ref;
  if (text.find('#') != std::string::npos && std::filesystem::is_regular_file(text)) {  // a path holding '#'
    ref.name_or_path = text;
    return ref;
  }
  const std::size_t hash = text.find('#');
  ref.name_or_path = hash == std::string::npos ? text : decoded(text.substr(0, hash), text);
  if (hash == std::string::npos) return ref;
  std::string rest = text.substr(hash + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const std::string item = rest.substr(0, amp);
    rest = amp == std::string::npos ? "" : rest.substr(amp + 1);
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq), value = eq == std::string::npos ? "" : item.substr(eq + 1);
    if (key == "road") {
      ref.selection.roads = decoded_ids(value, text, "road");
    } else if (key == "lanelet") {
      ref.selection.lanelets = decoded_ids(value, text, "lanelet");
    } else if (key == "band") {
      const std::optional<double> band = core::finite_number(value.c_str());
      if (!band) throw InputError(text, "band", value, "expected a distance in m");
      ref.selection.centre_band = checked_centre_band(*band, text);
    } else if (key == "problem") {
      if (value.empty()) throw InputError(text, "problem", value, "expected a planning problem id");
      ref.selection.planning_problem = decoded(value, text);
    } else if (key == "lane") {
      char* end = nullptr;
      const long lane = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0') throw InputError(text, "lane", value, "expected an integer lane id");
      ref.selection.lane = checked_lane_id(lane, text);
    } else {
      throw InputError(
          text, key, value,
          "unknown road selection (expected road=ID[,ID...] and lane=N, or lanelet=ID[,ID...], problem=ID and "
          "band=M, after '#')");
    }
  }
  return ref;
}

std::vector<std::string> parse_road_ids(const std::string& text, const std::string& source, const std::string& field) {
  std::vector<std::string> ids;
  std::size_t from = 0;
  while (from <= text.size()) {
    const std::size_t comma = std::min(text.find(',', from), text.size());
    const std::string id = text.substr(from, comma - from);
    if (id.empty()) throw InputError(source, field, text, "expected " + field + " ids separated by commas");
    ids.push_back(id);
    from = comma + 1;
  }
  return ids;
}

double checked_centre_band(double band, const std::string& source) {
  if (!(band > 0.0 && band <= 1.0))
    throw InputError(source, "--centre-band", number_text(band), "expected a distance within (0, 1] m");
  return band;
}

int checked_lane_id(long lane, const std::string& source) {
  if (lane == 0 || lane < -1000 || lane > 1000)
    throw InputError(source, "lane", std::to_string(lane), "expected a non-zero integer lane id within [-1000, 1000]");
  return static_cast<int>(lane);
}

std::string to_string(const ScenarioRef& ref) {
  const RoadSelection& r = ref.selection;
  if (r.empty()) return ref.name_or_path;  // a plain name or path, as given
  std::string out = encoded(ref.name_or_path, kPathSeparators);
  std::string sep = "#";  // before the first selection, "&" between them
  const auto add = [&](const std::string& item) { out += sep + item, sep = "&"; };
  const auto ids = [](const std::vector<std::string>& v) {
    std::string joined;
    for (const std::string& id : v) joined += (joined.empty() ? "" : ",") + encoded(id, kValueSeparators);
    return joined;
  };
  if (!r.roads.empty()) add("road=" + ids(r.roads));
  if (r.lane) add("lane=" + std::to_string(*r.lane));
  if (!r.lanelets.empty()) add("lanelet=" + ids(r.lanelets));
  if (r.planning_problem) add("problem=" + encoded(*r.planning_problem, kValueSeparators));
  if (r.centre_band) add("band=" + number_text(*r.centre_band));
  return out;
}

std::vector<BuiltinInfo> builtin_scenarios() {
  std::vector<BuiltinInfo> out;
  for (const auto& [name, text] : internal::builtin_scenario_texts())
    out.push_back({name, parse_builtin(name, text, {}).description});
  return out;
}

bool is_builtin(const std::string& name) {
  for (const auto& [builtin, text] : internal::builtin_scenario_texts())
    if (builtin == name) return true;
  return false;
}

Scenario load_scenario(const ScenarioRef& ref) {
  const std::string& name = ref.name_or_path;
  for (const auto& [builtin, text] : internal::builtin_scenario_texts())
    if (builtin == name) return parse_builtin(builtin, text, ref.selection);
  if (std::filesystem::exists(name)) {
    if (is_lane_csv(name)) {
      if (!ref.selection.empty())
        throw InputError(name, "road selection", to_string(ref), "a lane CSV has no roads or lanes to select");
      return points_scenario(read_lane_points(name), name);
    }
    if (is_opendrive_file(name)) return opendrive_scenario(name, ref.selection);
    if (const std::string root = xml_root_element(name); !root.empty()) return xml_scenario(name, root, ref.selection);
    return read_scenario_file(name, ref.selection);
  }
  std::string names;
  for (const auto& [builtin, text] : internal::builtin_scenario_texts()) names += (names.empty() ? "" : ", ") + builtin;
  throw InputError(name, "--scenario", name,
                   "no such file and no built-in scenario of that name (built-ins: " + names + ")");
}

std::string describe_road_file(const std::string& path) {
  const std::string root = xml_root_element(path);
  if (root == "commonRoad") return commonroad::describe(commonroad::read_document(path));
  if (root == "OpenDRIVE" || is_opendrive_file(path)) return opendrive::describe_roads(opendrive::read_network(path));
  throw InputError(path, root.empty() ? "" : "<" + root + ">", "",
                   "is neither an OpenDRIVE file (root <OpenDRIVE>) nor a CommonRoad scenario (root <commonRoad>)");
}

Scenario load_scenario(const std::string& ref_text) { return load_scenario(parse_scenario_ref(ref_text)); }

}  // namespace calmride::scenarios
