#pragma once
// Numeric CSV tables: written with a fixed number format (byte-stable output)
// and read back strictly (every error names the file, the row and the column).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace calmride::core {

// A numeric table written as CSV with a fixed number format (byte-stable output).
class CsvTable {
 public:
  explicit CsvTable(std::vector<std::string> columns);
  void add_row(const std::vector<double>& values);  // must match the column count
  std::size_t rows() const { return rows_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::string text() const;
  // Column i's values at full precision (the text keeps 10 significant digits).
  std::vector<double> column(std::size_t i) const;

 private:
  std::vector<std::string> columns_;
  std::string body_;
  std::vector<double> values_;  // row-major
  std::size_t rows_ = 0;
};

// A numeric CSV file read back: header names and rows of finite numbers.
struct NumericCsv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;                              // the file's line number of each row (for messages)
  std::size_t index(const std::string& column) const;  // throws if absent (checked by read_numeric_csv)
  std::optional<std::size_t> find(const std::string& column) const;
};
// Reads `path`; throws InputError naming the file, the row and the column when a
// required column is missing, a value is not a finite number, or a row is short.
// With allow_empty, empty cells read as NaN (absent values); otherwise they are errors.
NumericCsv read_numeric_csv(const std::filesystem::path& path, const std::vector<std::string>& required,
                            bool allow_empty = false);

// Formats a double with 10 significant digits ("%.10g"); -0 prints as 0.
std::string format_number(double value);

}  // namespace calmride::core
