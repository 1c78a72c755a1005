#include "calmride/core/csv.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/input_file.hpp"
#include "calmride/core/text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace calmride::core {
namespace fs = std::filesystem;

namespace {
// "%.10g" (shortest general form, 10 significant digits) without printf's cost.
void append_number(std::string& out, double value) {
  if (value == 0.0) value = 0.0;  // no "-0"
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 10);
  out.append(buffer, result.ptr);
}
}  // namespace

std::string format_number(double value) {
  std::string out;
  append_number(out, value);
  return out;
}

CsvTable::CsvTable(std::vector<std::string> columns) : columns_(std::move(columns)) {}

void CsvTable::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size())
    throw std::logic_error("CsvTable: row has " + std::to_string(values.size()) + " values for " +
                           std::to_string(columns_.size()) + " columns");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) body_ += ',';
    append_number(body_, values[i]);
  }
  body_ += '\n';
  values_.insert(values_.end(), values.begin(), values.end());
  ++rows_;
}

std::vector<double> CsvTable::column(std::size_t i) const {
  if (i >= columns_.size()) throw std::out_of_range("CsvTable: no column " + std::to_string(i));
  std::vector<double> out(rows_);
  for (std::size_t r = 0; r < rows_; ++r) out[r] = values_[r * columns_.size() + i];
  return out;
}

std::string CsvTable::text() const {
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  return header + "\n" + body_;
}

std::optional<std::size_t> NumericCsv::find(const std::string& column) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == column) return i;
  return std::nullopt;
}

std::size_t NumericCsv::index(const std::string& column) const {
  if (const auto i = find(column)) return *i;
  throw std::out_of_range("no column " + column);
}

namespace {

// A line without its end: LF or CRLF (files written on Windows).
bool read_line(std::istream& in, std::string& line) {
  if (!std::getline(in, line)) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

// A line's comma-separated fields, each without surrounding spaces or tabs ("t, fx"
// is a header people write); "a,b," has three fields, the last empty.
std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    std::string field = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t first = field.find_first_not_of(" \t"), last = field.find_last_not_of(" \t");
    fields.push_back(first == std::string::npos ? std::string() : field.substr(first, last - first + 1));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

}  // namespace

NumericCsv read_numeric_csv(const fs::path& path, const std::vector<std::string>& required, bool allow_empty) {
  require_regular_file(path.string(), "a CSV file");
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "file", "", "cannot open for reading");
  NumericCsv csv;
  std::string line;
  read_line(in, line);
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark
  csv.columns = fields_of(line);
  for (std::size_t i = 0; i < csv.columns.size(); ++i)
    if (std::find(csv.columns.begin(), csv.columns.begin() + static_cast<std::ptrdiff_t>(i), csv.columns[i]) !=
        csv.columns.begin() + static_cast<std::ptrdiff_t>(i))
      throw InputError(path.string(), "column " + csv.columns[i], "", "appears twice in the header");
  for (const std::string& name : required)
    if (std::find(csv.columns.begin(), csv.columns.end(), name) == csv.columns.end())
      throw InputError(path.string(), "column " + name, "", "required column is missing from the header");
  for (int row = 2; read_line(in, line); ++row) {
    if (line.empty()) continue;
    std::vector<double> values;
    const std::vector<std::string> cells = fields_of(line);
    if (cells.size() > csv.columns.size())
      throw InputError(path.string(), "row " + std::to_string(row), std::to_string(cells.size()) + " values",
                       "more values than the header's " + std::to_string(csv.columns.size()) + " columns");
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string& cell = cells[i];
      const std::string where = "row " + std::to_string(row) + ", column " + csv.columns[i];
      if (cell.empty() && allow_empty) {
        values.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      // Decimal only (strtod would take hexadecimal, inf, nan, and stop at a NUL).
      const std::size_t from = cell.find_first_not_of(" \t"), to = cell.find_last_not_of(" \t");
      const std::string text = from == std::string::npos ? "" : cell.substr(from, to - from + 1);
      const char* end = text.find('\0') == std::string::npos ? decimal_end(text.c_str()) : nullptr;
      if (end == nullptr || end != text.c_str() + text.size())
        throw InputError(path.string(), where, printable(cell), "not a decimal number");
      const double v = std::strtod(text.c_str(), nullptr);
      if (!std::isfinite(v)) throw InputError(path.string(), where, cell, "must be finite");
      values.push_back(v);
    }
    if (allow_empty)
      values.resize(std::max(values.size(), csv.columns.size()), std::numeric_limits<double>::quiet_NaN());
    if (values.size() < csv.columns.size())
      throw InputError(path.string(), "row " + std::to_string(row) + ", column " + csv.columns[values.size()], "",
                       "missing value");
    csv.rows.push_back(std::move(values));
    csv.lines.push_back(row);
  }
  return csv;
}

}  // namespace calmride::core
