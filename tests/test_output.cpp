// Atomic writes and the CSV format.
#include "calmride/output/files.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace calmride::output;

namespace {
using calmride::test::slurp;
fs::path scratch(const std::string& name) {
  return calmride::test::scratch_dir() / name;  // not yet created
}
}  // namespace

TEST(Output, AtomicWriteReplacesWholeFileAndLeavesNoTemporaries) {
  const fs::path dir = scratch("atomic");
  write_file_atomic(dir / "a.txt", "first");
  write_file_atomic(dir / "a.txt", "second version");
  EXPECT_EQ(slurp(dir / "a.txt"), "second version");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) (void)entry, ++files;
  EXPECT_EQ(files, 1);
}

TEST(Output, UnwritableTargetThrowsAndKeepsTheOldFile) {
  const fs::path dir = scratch("unwritable");
  write_file_atomic(dir / "keep.txt", "old");
  // A directory where the file should go: rename fails, the temp file is removed.
  fs::create_directories(dir / "blocked.txt");
  fs::create_directories(dir / "blocked.txt" / "inner");
  EXPECT_THROW(write_file_atomic(dir / "blocked.txt", "new"), OutputError);
  EXPECT_EQ(slurp(dir / "keep.txt"), "old");
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  // A file where a directory should be.
  EXPECT_THROW(prepare_directory(dir / "keep.txt"), OutputError);
}

// A set of files is written as one unit: when one target cannot be written
// (a directory stands there), none of the others changes and no temporary is left.
TEST(Output, AFileSetChangesNothingWhenOneFileFails) {
  const fs::path dir = scratch("fileset");
  write_file_atomic(dir / "first.csv", "old first");
  fs::create_directories(dir / "third.json" / "inner");
  {
    FileSet files;
    files.add(dir / "first.csv", "new first");
    files.add(dir / "second.csv", "new second");
    EXPECT_THROW(files.add_json(dir / "third.json", {{"a", 1}}), OutputError);
  }  // abandoned: not committed
  EXPECT_EQ(slurp(dir / "first.csv"), "old first");
  EXPECT_FALSE(fs::exists(dir / "second.csv"));
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  FileSet files;
  files.add(dir / "first.csv", "new first");
  files.add(dir / "second.csv", "new second");
  files.commit();
  EXPECT_EQ(slurp(dir / "first.csv"), "new first");
  EXPECT_EQ(slurp(dir / "second.csv"), "new second");
}

TEST(Output, JsonIsPrettyPrintedWithSortedKeys) {
  const fs::path dir = scratch("json");
  write_json_atomic(dir / "s.json", nlohmann::json{{"z", 1}, {"a", 2}});
  EXPECT_EQ(slurp(dir / "s.json"), "{\n  \"a\": 2,\n  \"z\": 1\n}\n");
}

TEST(Output, CheckOutputDirectoryCreatesNothing) {
  const fs::path dir = scratch("check");
  fs::create_directories(dir);
  EXPECT_NO_THROW(check_output_directory(dir / "a" / "b"));
  EXPECT_FALSE(fs::exists(dir / "a"));
  write_file_atomic(dir / "file", "x");
  EXPECT_THROW(check_output_directory(dir / "file"), OutputError);
  EXPECT_THROW(check_output_directory(dir / "file" / "sub"), OutputError);
}

// Issue 34 item 13: someone who can write into the output directory plants
// symlinks to a file elsewhere, at the finished file's name and at every name
// the old temporary scheme (.NAME.tmp.PID) could choose for the next PIDs.
// Writing never goes through a link: the file elsewhere is unchanged, and the
// finished file is a regular file with the permissions open(2) would give.
TEST(Output, PlantedSymlinksAreNeverWrittenThrough) {
  const fs::path dir = scratch("symlinks"), victim = scratch("victim.txt");
  fs::remove_all(dir);
  fs::create_directories(dir);
  { std::ofstream(victim) << "precious"; }
  fs::create_symlink(victim, dir / "route.csv");
  const int pid = static_cast<int>(::getpid());
  for (int p = pid; p < pid + 2000; ++p) fs::create_symlink(victim, dir / (".route.csv.tmp." + std::to_string(p)));
  write_file_atomic(dir / "route.csv", "s,x\n0,0\n");
  FileSet set;
  set.add(dir / "summary.json", "{}");
  set.commit();
  EXPECT_EQ(slurp(victim), "precious");
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir / "route.csv")));
  EXPECT_EQ(slurp(dir / "route.csv"), "s,x\n0,0\n");
  const mode_t mask = ::umask(022);
  ::umask(mask);
  EXPECT_EQ(static_cast<mode_t>(fs::status(dir / "route.csv").permissions()) & 0777, 0666 & ~mask);
  int left = 0;  // the 2000 planted links, nothing of ours
  for (const auto& entry : fs::directory_iterator(dir))
    left += entry.path().filename().string().find(".tmp.") != std::string::npos;
  EXPECT_EQ(left, 2000);
}
