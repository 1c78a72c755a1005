#pragma once
// A fresh scratch directory per call, named after the running test, so suites
// can run in parallel and never see each other's (or an earlier run's) files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace calmride::test {

inline std::filesystem::path scratch_dir(const std::string& tag = "") {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "calmride";
  if (!tag.empty()) name += "." + tag;
  for (char& c : name)
    if (c == '/') c = '_';  // parameterised tests: Suite/Test/param
  // mkdtemp replaces the trailing six X with a unique suffix and creates the directory.
  std::string pattern = (std::filesystem::temp_directory_path() / ("calmride-" + name + "-XXXXXX")).string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot create a scratch directory from " + pattern);
  return pattern;
}

// A file's bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace calmride::test
