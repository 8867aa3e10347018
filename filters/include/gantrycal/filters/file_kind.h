#pragma once
// What a path that should name a file names instead, in the words a message uses: every reader
// of a dataset's files (dataset.yaml, clouds, depth maps, images) says it the same way.
#include <filesystem>
#include <string>

namespace gantrycal::filters {

/// "a folder", "a named pipe (FIFO)", "a device", "a socket", "not a regular file" -- or empty
/// for a regular file (after following links) or a path that does not exist.
inline std::string notAFileKind(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status) || fs::is_regular_file(status)) return {};
  if (fs::is_directory(status)) return "a folder";
  if (fs::is_fifo(status)) return "a named pipe (FIFO)";
  if (fs::is_block_file(status) || fs::is_character_file(status)) return "a device";
  if (fs::is_socket(status)) return "a socket";
  return "not a regular file";
}

/// ": it is a folder, not a file; ..." for the message about `path`, empty for a regular file.
inline std::string notAFileProblem(const std::filesystem::path& path) {
  const std::string kind = notAFileKind(path);
  if (kind.empty()) return {};
  return "it is " + kind + ", not a file; give the path of the file itself";
}

}  // namespace gantrycal::filters
