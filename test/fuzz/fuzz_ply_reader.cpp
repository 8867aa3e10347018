// libFuzzer target (issue 13): the PLY reader (docs/dataset-format.md, "Other capture formats":
// organized PLY) on arbitrary bytes, through loadCapture as a dataset's `cloud:` reaches it.
//
// The reader's promise, as the PCD loader's: whatever the bytes, a capture or a CaptureLoadError
// naming the file; never a crash, a sanitizer report or an allocation beyond -rss_limit_mb (the
// header is checked against the file's size before anything is allocated). The first byte picks
// the declared cloud units (% 3) and whether a 4 x 3 image is given (bit 2: the grid then may come
// from the image's size); the rest is the file. Inputs without the "ply" magic go to the PCD
// loader, which has its own target, so they are skipped.
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/ply_reader.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::filesystem::path scratch(const std::string& suffix) {
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
  if (ec) dir = ".";
  return dir / ("gantrycal_fuzz_ply_" + std::to_string(::getpid()) + suffix);
}

const std::filesystem::path& cloudFile() {
  static const std::filesystem::path file = scratch(".ply");
  return file;
}

const std::filesystem::path& imageFile() {
  static const std::filesystem::path file = [] {
    const auto f = scratch(".png");
    cv::imwrite(f.string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(77)));
    return f;
  }();
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4 || data[1] != 'p' || data[2] != 'l' || data[3] != 'y') return 0;
  gantrycal::filters::CaptureLoadOptions options;
  switch (data[0] % 3) {
    case 0: options.units = gantrycal::filters::CloudUnits::automatic; break;
    case 1: options.units = gantrycal::filters::CloudUnits::mm; break;
    default: options.units = gantrycal::filters::CloudUnits::m; break;
  }
  if (data[0] & 4) options.image_file = imageFile();
  {
    std::ofstream out(cloudFile(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const gantrycal::filters::Capture capture = gantrycal::filters::loadCapture(cloudFile(), options);
    // A loaded capture keeps the loader's guarantees: organized, image pixel-aligned.
    if (!capture.cloud || capture.cloud->width * capture.cloud->height != capture.cloud->size() ||
        capture.cloud->height < 2 || capture.image.cols != static_cast<int>(capture.width()) ||
        capture.image.rows != static_cast<int>(capture.height())) {
      std::fprintf(stderr, "loader returned a capture that breaks its contract\n");
      std::abort();
    }
  } catch (const gantrycal::filters::CaptureLoadError&) {
    // the expected answer to bad bytes
  }
  return 0;
}
