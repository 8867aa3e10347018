#pragma once
// The codecs behind gantrycal/filters/image_io.h, one file each (image_png.cpp, image_jpeg.cpp,
// image_tiff.cpp, image_bmp.cpp). Each decoder gets the whole file in memory, throws
// ImageIoError(name, reason) and calls checkImageSize() before it allocates pixels.
#include <gantrycal/filters/image_io.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gantrycal::filters::detail {

/// Throws ImageIoError when a header's width x height x channels x bytes_per_sample is not
/// plausible for a file of `file_bytes` (see readImage() in image_io.h for the limits).
void checkImageSize(const std::string& name, std::uint64_t width, std::uint64_t height, int channels,
                    int bytes_per_sample, std::size_t file_bytes);

cv::Mat decodePng(const std::uint8_t* data, std::size_t size, const std::string& name);
cv::Mat decodeJpeg(const std::uint8_t* data, std::size_t size, const std::string& name);
cv::Mat decodeTiff(const std::uint8_t* data, std::size_t size, const std::string& name);
cv::Mat decodeBmp(const std::uint8_t* data, std::size_t size, const std::string& name);

/// The libtiff encoder (encodeTiff() in image_io.h); `name` for the messages.
std::vector<std::uint8_t> encodeTiff(const cv::Mat& image, const std::string& name);

}  // namespace gantrycal::filters::detail
