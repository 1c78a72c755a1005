#pragma once
// Reading the files users give: only regular files, of bounded size, so a
// device (/dev/zero), a FIFO or a directory is a clear error instead of
// unbounded memory or a read that never returns.
#include <string>

namespace calmride {

inline constexpr long long kMaxInputFileBytes = 1LL << 30;  // 1 GiB: far above any road, plan or log we read

// InputError naming `path` unless it is a regular file of at most kMaxInputFileBytes;
// `what` says what was expected ("a JSON file", "an OpenDRIVE file").
void require_regular_file(const std::string& path, const std::string& what);
// The whole file, after require_regular_file.
std::string read_input_file(const std::string& path, const std::string& what);
// The root element's name of an XML file ("" when it is not a regular file or does
// not start as XML; "<unknown>" when no element follows the prolog in 64 KiB):
// road and trajectory formats are told apart by it, not by the file's name.
std::string xml_root_element(const std::string& path);

}  // namespace calmride
