#include "calmride/core/input_file.hpp"

#include "calmride/core/input_error.hpp"

#include <sys/stat.h>

#include <filesystem>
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

// The root element's name of an XML file ("" when it is not a regular file or does not start as XML:
// after an optional UTF-8 byte order mark and white space, a '<'), from its first 64 KiB.
std::string xml_root_element(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return "";  // a FIFO would block; its reader says what it is
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::size_t at = head.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  at = head.find_first_not_of(" \t\r\n", at);
  if (at == std::string::npos || head[at] != '<') return "";
  while (at != std::string::npos && at + 1 < head.size() && (head[at + 1] == '?' || head[at + 1] == '!'))
    at = head.find('<', head.find('>', at));  // the declaration, comments, a DOCTYPE
  if (at == std::string::npos || at + 1 >= head.size()) return "<unknown>";
  const std::size_t end = head.find_first_of(" \t\r\n/>", at + 1);
  return head.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1);
}

}  // namespace calmride
