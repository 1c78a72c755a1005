#pragma once
// A fresh scratch directory per call, named after the running test, so suites
// can run in parallel and never see each other's (or an earlier run's) files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace calmride::test {

inline std::filesystem::path scratch_dir(const std::string& tag = "") {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "calmride";
  if (!tag.empty()) name += "." + tag;
  std::string templ = (std::filesystem::temp_directory_path() / ("calmride-" + name + "-XXXXXX")).string();
  if (!::mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed for " + templ);
  return templ;
}

}  // namespace calmride::test
