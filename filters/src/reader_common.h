#pragma once
// What the capture readers (PCD, PLY) share: how they refuse a file (one CaptureLoadError naming
// the file, what is wrong and what to do) and how they split a header line. Internal to filters/src.
#include <gantrycal/filters/capture_error.h>
#include "gantrycal/filters/file_kind.h"

#include <cstdint>
#include <filesystem>
#include <system_error>
#include <sstream>
#include <string>
#include <vector>

namespace gantrycal::filters::detail {

[[noreturn]] inline void failLoading(const std::filesystem::path& file, const std::string& what) {
  throw CaptureLoadError(file.string() + ": " + what);
}

/// A header that cannot describe its data (`format`: "PCD", "PLY"): what is wrong, then what to do.
[[noreturn]] inline void failHeader(const std::filesystem::path& file, const char* format, const std::string& what) {
  failLoading(file, std::string("corrupt ") + format + " header: " + what + "; the file is damaged or was not written by a " +
                        format + " writer: copy the capture again, or export it again from the sensor's software");
}

/// The size of `file`, bytes, after checking that it is a regular file with something in it.
inline std::uint64_t checkedFileSize(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(file, ec)) failLoading(file, "not found; check the path (relative paths start at the dataset's folder)");
  if (!fs::is_regular_file(file, ec)) failLoading(file, notAFileProblem(file));
  const std::uint64_t file_size = fs::file_size(file, ec);
  if (ec) failLoading(file, "cannot read its size: " + ec.message());
  if (file_size == 0) failLoading(file, "is empty (0 bytes); the capture was not written");
  return file_size;
}

/// A header line's words, split at white space.
inline std::vector<std::string> headerTokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

}  // namespace gantrycal::filters::detail
