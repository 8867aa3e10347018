// libFuzzer target (issue 17): the image reader (filters/image_io.h) on arbitrary bytes.
//
// The reader's promise: whatever the bytes, it returns an image of a promised kind (8/16-bit or
// float samples; 1, 3 or 4 channels; within the size limits) or throws ImageIoError whose message
// starts with the name it was given. Any other exception, a crash, a sanitizer report or an
// allocation beyond -rss_limit_mb (a corrupt header must not allocate gigabytes) is a finding.
#include <gantrycal/filters/image_io.h>

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string name = "fuzzed image";
  try {
    const cv::Mat image = gantrycal::filters::decodeImage(data, size, name);
    const int d = image.depth(), n = image.channels();
    const bool depth_ok = d == CV_8U || d == CV_8S || d == CV_16U || d == CV_16S || d == CV_32S || d == CV_32F || d == CV_64F;
    if (image.empty() || !depth_ok || (n != 1 && n != 3 && n != 4) || image.cols > 65535 || image.rows > 65535) {
      std::abort();  // an image outside the promise
    }
  } catch (const gantrycal::filters::ImageIoError& e) {
    if (std::string(e.what()).rfind(name + ": ", 0) != 0) std::abort();  // the message must name the bytes
  }
  return 0;
}
