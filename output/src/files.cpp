#include "calmride/output/files.hpp"

#include "calmride/core/json_fields.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>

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
    throw OutputError(dir.string() + ": " +
                      (existing == fs::absolute(dir, ec) ? "exists and is not a directory"
                                                         : existing.string() + " is not a directory"));
  if (::access(existing.c_str(), W_OK) != 0)
    throw OutputError(dir.string() + ": " + existing.string() + " is not writable");
}

namespace {}  // namespace

// The umask from /proc: reading it with umask(2) would change it for other threads.
unsigned created_file_mode() {
  static const mode_t mode = [] {
    mode_t mask = 022;
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("Umask:", 0) == 0) mask = static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
    return static_cast<mode_t>(0666 & ~mask);
  }();
  return mode;
}

namespace {

// Writes `contents` to a new temporary file beside `path` and returns its name.
// mkstemp's name is unpredictable and its O_CREAT|O_EXCL never follows or reuses
// a name someone planted (a symlink to a file elsewhere is never written through).
fs::path write_temporary(const fs::path& path, std::string_view contents) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  prepare_directory(dir);
  // mkstemp's template: it replaces the six X with a unique suffix and creates the file.
  std::string name = (dir / ("." + path.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) throw OutputError(path.string() + ": cannot create a temporary file beside it");
  const fs::path temp(name);
  bool ok = ::fchmod(fd, static_cast<mode_t>(created_file_mode())) == 0;
  for (std::size_t done = 0; ok && done < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    done += ok ? static_cast<std::size_t>(n) : 0;
  }
  ok = (::close(fd) == 0) && ok;
  if (!ok) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw OutputError(path.string() + ": write failed");
  }
  return temp;
}

void check_target(const fs::path& path) {
  std::error_code ignored;
  if (fs::is_directory(path, ignored))
    throw OutputError(path.string() + ": is a directory, cannot be replaced by a file");
}

void move_into_place(const fs::path& temp, const fs::path& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw OutputError(path.string() + ": cannot move the finished file into place: " + ec.message());
  }
}

}  // namespace

void write_file_atomic(const fs::path& path, std::string_view contents) {
  check_target(path);
  move_into_place(write_temporary(path, contents), path);
}

FileSet::~FileSet() {
  for (const auto& [temp, target] : staged_) {
    std::error_code ignored;
    fs::remove(temp, ignored);
  }
}

void FileSet::add(const fs::path& path, std::string_view contents) {
  check_target(path);
  staged_.emplace_back(write_temporary(path, contents), path);
}

void FileSet::add_json(const fs::path& path, const nlohmann::json& value) { add(path, json_text(value, 2) + "\n"); }

void FileSet::commit() {
  for (const auto& [temp, target] : staged_) check_target(target);
  for (const auto& [temp, target] : staged_) move_into_place(temp, target);
  staged_.clear();
}

void write_json_atomic(const fs::path& path, const nlohmann::json& value) {
  write_file_atomic(path, json_text(value, 2) + "\n");
}

}  // namespace calmride::output
