// libFuzzer target (issue 7): the capture loader on arbitrary bytes as a PCD file.
//
// The loader's promise: whatever the bytes, it returns a capture or throws CaptureLoadError with
// a message naming the file. Any other exception, a crash, a sanitizer report or an allocation
// beyond -rss_limit_mb is a finding. The bytes go through a real file because that is the
// loader's interface (PCL reads files); the first byte picks the declared cloud units.
#include <gantrycal/filters/capture_loader.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

const std::filesystem::path& scratchFile() {
  static const std::filesystem::path file = [] {
    std::error_code ec;
    std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    if (ec) dir = ".";
    return dir / ("gantrycal_fuzz_capture_" + std::to_string(::getpid()) + ".pcd");
  }();
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  gantrycal::filters::CaptureLoadOptions options;
  switch (data[0] % 3) {
    case 0: options.units = gantrycal::filters::CloudUnits::automatic; break;
    case 1: options.units = gantrycal::filters::CloudUnits::mm; break;
    default: options.units = gantrycal::filters::CloudUnits::m; break;
  }
  {
    std::ofstream out(scratchFile(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const gantrycal::filters::Capture capture = gantrycal::filters::loadCapture(scratchFile(), options);
    // A loaded capture keeps the loader's guarantees: organized, image pixel-aligned.
    if (!capture.cloud || capture.cloud->width * capture.cloud->height != capture.cloud->size() ||
        capture.image.cols != static_cast<int>(capture.width()) ||
        capture.image.rows != static_cast<int>(capture.height())) {
      std::fprintf(stderr, "loader returned a capture that breaks its contract\n");
      std::abort();
    }
  } catch (const gantrycal::filters::CaptureLoadError&) {
    // the expected answer to bad bytes
  }
  return 0;
}
