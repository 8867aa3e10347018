#pragma once
// Small file helpers shared by the pipeline's writers.
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gantrycal::pipeline {

/// Writes `content` to `file` atomically: a temporary file in the same folder, flushed, then
/// renamed over `file`. Readers see the old file or the new one, never half of it. Throws
/// std::runtime_error naming the file when the folder is missing or not writable. A content that
/// starts with "#!" (a script) is made executable for whoever may read it.
void writeFileAtomically(const std::filesystem::path& file, std::string_view content);

/// Writes several files as one: every content goes to a temporary file first, and only when all
/// of them are written are they renamed into place. A failure leaves every target as it was.
void writeFilesAtomically(const std::vector<std::pair<std::filesystem::path, std::string>>& files);

/// The whole content of `file`; throws std::runtime_error naming it when it cannot be read.
std::string readFile(const std::filesystem::path& file);

}  // namespace gantrycal::pipeline
