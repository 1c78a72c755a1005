#include "calmride/output/files.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <cstdio>
#include <fstream>
#include <system_error>
#include <unistd.h>

namespace calmride::output {
namespace fs = std::filesystem;

void prepare_directory(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw OutputError(dir.string() + ": exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(dir.string() + ": cannot create directory: " + ec.message());
  if (::access(dir.c_str(), W_OK) != 0) throw OutputError(dir.string() + ": directory is not writable");
}

void check_output_directory(const fs::path& dir) {
  std::error_code ec;
  fs::path existing = fs::absolute(dir, ec);
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  if (existing.empty() || !fs::is_directory(existing, ec))
    throw OutputError(dir.string() + ": " + (existing == fs::absolute(dir, ec) ? "exists and is not a directory" : existing.string() + " is not a directory"));
  if (::access(existing.c_str(), W_OK) != 0) throw OutputError(dir.string() + ": " + existing.string() + " is not writable");
}

void write_file_atomic(const fs::path& path, std::string_view contents) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  prepare_directory(dir);
  const fs::path temp = dir / ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(temp.string() + ": cannot open for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(temp, ignored);
      throw OutputError(path.string() + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw OutputError(path.string() + ": cannot move the finished file into place: " + ec.message());
  }
}

void write_json_atomic(const fs::path& path, const nlohmann::json& value) {
  write_file_atomic(path, value.dump(2) + "\n");
}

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
  ++rows_;
}

std::string CsvTable::text() const {
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  return header + "\n" + body_;
}

CsvError::CsvError(std::string file, std::string where, std::string value, const std::string& problem)
    : std::runtime_error(file + ": " + where + (value.empty() ? "" : " = " + value) + ": " + problem),
      file_(std::move(file)), where_(std::move(where)), value_(std::move(value)), problem_(problem) {}

std::size_t NumericCsv::index(const std::string& column) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == column) return i;
  throw std::out_of_range("no column " + column);
}

NumericCsv read_numeric_csv(const fs::path& path, const std::vector<std::string>& required) {
  std::ifstream in(path);
  if (!in) throw CsvError(path.string(), "file", "", "cannot open for reading");
  NumericCsv csv;
  std::string line;
  std::getline(in, line);
  {
    std::stringstream header(line);
    std::string name;
    while (std::getline(header, name, ',')) csv.columns.push_back(name);
  }
  for (const std::string& name : required)
    if (std::find(csv.columns.begin(), csv.columns.end(), name) == csv.columns.end())
      throw CsvError(path.string(), "column " + name, "", "required column is missing from the header");
  for (int row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    std::vector<double> values;
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t i = 0; std::getline(ss, cell, ','); ++i) {
      const std::string where = "row " + std::to_string(row) + ", column " + (i < csv.columns.size() ? csv.columns[i] : std::to_string(i + 1));
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0') throw CsvError(path.string(), where, cell, "not a number");
      if (!std::isfinite(v)) throw CsvError(path.string(), where, cell, "must be finite");
      values.push_back(v);
    }
    if (values.size() < csv.columns.size())
      throw CsvError(path.string(), "row " + std::to_string(row) + ", column " + csv.columns[values.size()], "", "missing value");
    csv.rows.push_back(std::move(values));
  }
  return csv;
}

}  // namespace calmride::output
