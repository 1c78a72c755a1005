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

// Checks, creating nothing, that `dir` is or can become a writable directory
// (so a command can fail on a bad output path before doing its work).
void check_output_directory(const std::filesystem::path& dir);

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

// A numeric CSV file read back: header names and rows of finite numbers.
struct NumericCsv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t index(const std::string& column) const;  // throws if absent (checked by read_numeric_csv)
};
// Reads `path`; throws CsvError naming the file, the row and the column when a
// required column is missing, a value is not a finite number, or a row is short.
NumericCsv read_numeric_csv(const std::filesystem::path& path, const std::vector<std::string>& required);

class CsvError : public std::runtime_error {
 public:
  CsvError(std::string file, std::string where, std::string value, const std::string& problem);
  const std::string& file() const { return file_; }
  const std::string& where() const { return where_; }
  const std::string& value() const { return value_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_, where_, value_, problem_;
};

// Formats a double with 10 significant digits ("%.10g"); -0 prints as 0.
std::string format_number(double value);

}  // namespace calmride::output
