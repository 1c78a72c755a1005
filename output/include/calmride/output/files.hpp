#pragma once
// Run directories and atomic file writes: every file appears whole or not at
// all (written to a temporary file in the same directory, then renamed).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace calmride::output {

// A file or directory that cannot be written (bad output path: exit code 2).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Creates `dir` (and parents) if needed; throws OutputError if it is not a writable directory.
void prepare_directory(const std::filesystem::path& dir);

void write_file_atomic(const std::filesystem::path& path, std::string_view contents);
// Pretty-printed with 2-space indent and a trailing newline; key order is sorted, so output is stable.
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

// A numeric table written as CSV with a fixed number format (byte-stable output).
class CsvTable {
 public:
  explicit CsvTable(std::vector<std::string> columns);
  void add_row(const std::vector<double>& values);  // must match the column count
  std::size_t rows() const { return rows_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::string text() const;

 private:
  std::vector<std::string> columns_;
  std::string body_;
  std::size_t rows_ = 0;
};

// Formats a double with 10 significant digits ("%.10g"); -0 prints as 0.
std::string format_number(double value);

}  // namespace calmride::output
