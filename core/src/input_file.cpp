#include "calmride/core/input_file.hpp"

#include "calmride/core/input_error.hpp"

#include <sys/stat.h>

#include <fstream>
#include <sstream>

namespace calmride {

void require_regular_file(const std::string& path, const std::string& what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) throw InputError(path, "", "", "cannot open for reading (no such file?)");
  if (S_ISDIR(info.st_mode)) throw InputError(path, "", "", "is a directory, expected " + what);
  if (!S_ISREG(info.st_mode))
    throw InputError(path, "", "", "is not a regular file (a device, FIFO or socket), expected " + what);
  if (static_cast<long long>(info.st_size) > kMaxInputFileBytes)
    throw InputError(path, "", std::to_string(info.st_size) + " bytes",
                     "is larger than " + std::to_string(kMaxInputFileBytes) + " bytes");
}

std::string read_input_file(const std::string& path, const std::string& what) {
  require_regular_file(path, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "", "cannot open for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace calmride
