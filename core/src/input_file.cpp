#include "calmride/core/input_file.hpp"

#include "calmride/core/input_error.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <cstring>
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
namespace {

// Past XML's prolog from `at`: white space, the declaration and processing instructions
// (<? ... ?>), comments (<!-- ... -->, which may hold '<' and '>'), a DOCTYPE (past an
// internal subset in [ ]). npos when one does not end within `head`.
std::size_t after_prolog(const std::string& head, std::size_t at) {
  const auto past = [&](std::size_t from, const char* end) {
    const std::size_t found = head.find(end, from);
    return found == std::string::npos ? found : found + std::strlen(end);
  };
  for (;;) {
    at = head.find_first_not_of(" \t\r\n", at);
    if (at == std::string::npos || head[at] != '<') return at;
    if (head.compare(at, 4, "<!--") == 0) {
      at = past(at + 4, "-->");
    } else if (head.compare(at, 2, "<?") == 0) {
      at = past(at + 2, "?>");
    } else if (head.compare(at, 2, "<!") == 0) {
      const std::size_t subset = head.find('[', at), close = head.find('>', at);
      at = subset < close ? past(past(subset, "]"), ">") : past(at, ">");
    } else {
      return at;
    }
    if (at == std::string::npos) return at;
  }
}

}  // namespace

std::string xml_root_element(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return "";  // a FIFO would block; its reader says what it is
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t start = head.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  const std::size_t first = head.find_first_not_of(" \t\r\n", start);
  if (first == std::string::npos || head[first] != '<') return "";  // not XML
  const std::size_t at = after_prolog(head, first);
  if (at == std::string::npos || at + 1 >= head.size() || head[at] != '<') return "<unknown>";
  const std::size_t end = head.find_first_of(" \t\r\n/>", at + 1);
  return head.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1);
}

}  // namespace calmride
