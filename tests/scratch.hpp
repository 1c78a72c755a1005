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
#include <system_error>
#include <utility>
#include <vector>

#include <unistd.h>

namespace calmride::test {

// Removes, when the test program ends, the scratch directories of the tests that did
// not fail: a failed test's stay for a look (7 GB of them had piled up in /tmp).
class ScratchRegistry {
 public:
  static ScratchRegistry& instance() {
    static ScratchRegistry registry;  // built after gtest's UnitTest, so destroyed before it
    return registry;
  }
  void add(const ::testing::TestInfo* test, std::filesystem::path dir) { dirs_.emplace_back(test, std::move(dir)); }
  ScratchRegistry(const ScratchRegistry&) = delete;
  ScratchRegistry& operator=(const ScratchRegistry&) = delete;
  ~ScratchRegistry() {
    if (::getpid() != owner_) return;  // a forked child leaves its parent's files alone
    const ::testing::UnitTest& all = *::testing::UnitTest::GetInstance();
    for (const auto& [test, dir] : dirs_)
      if (test ? !test->result()->Failed() : !all.Failed()) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
  }

 private:
  ScratchRegistry() = default;
  pid_t owner_ = ::getpid();
  std::vector<std::pair<const ::testing::TestInfo*, std::filesystem::path>> dirs_;
};

inline std::filesystem::path scratch_dir(const std::string& tag = "") {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "calmride";
  if (!tag.empty()) name += "." + tag;
  for (char& c : name)
    if (c == '/') c = '_';  // parameterised tests: Suite/Test/param
  // mkdtemp replaces the trailing six X with a unique suffix and creates the directory.
  std::string pattern = (std::filesystem::temp_directory_path() / ("calmride-" + name + "-XXXXXX")).string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot create a scratch directory from " + pattern);
  ScratchRegistry::instance().add(info, pattern);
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
