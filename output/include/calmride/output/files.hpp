#pragma once
// Run directories and atomic file writes: every file appears whole or not at
// all (written to a temporary file in the same directory, then renamed).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace calmride::output {

// A file or directory that cannot be written (bad output path: exit code 2).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Creates `dir` (and parents) if needed; throws OutputError if it is not a writable directory.
void prepare_directory(const std::filesystem::path& dir);

// Checks, creating nothing, that `dir` is or can become a writable directory
// (so a command can fail on a bad output path before doing its work).
void check_output_directory(const std::filesystem::path& dir);

// The permissions open(2) with mode 0666 gives under this process's umask: for
// files made with mkstemp (0600), so ours are as readable as any other output.
unsigned created_file_mode();

void write_file_atomic(const std::filesystem::path& path, std::string_view contents);
// Pretty-printed with 2-space indent and a trailing newline; key order is sorted, so output is stable.
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

// Files that appear together or not at all: each is written to a temporary
// beside its target first; commit() checks every target, then moves them all
// into place. Destroyed uncommitted (a write failed), it removes its
// temporaries and every target is as it was.
class FileSet {
 public:
  FileSet() = default;
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;
  ~FileSet();
  void add(const std::filesystem::path& path, std::string_view contents);
  void add_json(const std::filesystem::path& path, const nlohmann::json& value);
  void commit();

 private:
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // temporary, target
};

}  // namespace calmride::output
