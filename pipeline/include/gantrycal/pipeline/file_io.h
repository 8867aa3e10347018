#pragma once
// Small file helpers shared by the pipeline's writers.
#include <filesystem>
#include <string>
#include <string_view>

namespace gantrycal::pipeline {

/// Writes `content` to `file` atomically: a temporary file in the same folder, flushed, then
/// renamed over `file`. Readers see the old file or the new one, never half of it. Throws
/// std::runtime_error naming the file when the folder is missing or not writable.
void writeFileAtomically(const std::filesystem::path& file, std::string_view content);

/// The whole content of `file`; throws std::runtime_error naming it when it cannot be read.
std::string readFile(const std::filesystem::path& file);

}  // namespace gantrycal::pipeline
