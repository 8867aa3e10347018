#pragma once
// The message a capture that cannot be loaded is refused with (test/filters).
#include <gantrycal/filters/capture_loader.h>

#include <filesystem>
#include <string>

namespace gantrycal::test {

/// The CaptureLoadError of loading `file`, or "no error" when it loads.
inline std::string loadError(const std::filesystem::path& file, const filters::CaptureLoadOptions& options = {}) {
  try {
    filters::loadCapture(file, options);
  } catch (const filters::CaptureLoadError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace gantrycal::test
