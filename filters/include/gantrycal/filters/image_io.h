#pragma once
// Reading and writing images and depth maps without OpenCV's imgcodecs (issue 17: that module
// loads GDAL and ~140 shared libraries into every process). PNG through libpng, JPEG through
// libjpeg-turbo, TIFF through libtiff (Debian's libpng-dev, libjpeg62-turbo-dev, libtiff-dev)
// and BMP decoded here. The format is told by the file's first bytes, never by its name.
//
// What readImage() returns is what cv::imread(file, cv::IMREAD_UNCHANGED) returns for the same
// file, pixel for pixel (test/filters/test_image_io.cpp holds it to that):
//   - depth: 8-bit (CV_8U) or 16-bit (CV_16U) samples as stored; TIFF also 32-bit float (CV_32F),
//     16-bit signed, 32-bit signed and 64-bit float samples;
//   - channels: 1 (grey), 3 (colour, in OpenCV's B G R order) or 4 (colour and alpha, B G R A);
//     PNG grey+alpha becomes B G R A, PNG palettes are expanded to B G R (B G R A with a tRNS
//     chunk), PNG 1/2/4-bit grey is scaled to 8 bits; BMP palettes of greys give 1 channel.
//   - no EXIF orientation is applied (as IMREAD_UNCHANGED does not).
#include <gantrycal/filters/capture_error.h>

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace gantrycal::filters {

/// Thrown when an image cannot be read or written. A CaptureLoadError, so every caller that
/// catches a capture's load error catches it too. what() is "NAME: REASON" (NAME the file, or
/// what the bytes are, e.g. "thumbnail"); reason() is the part after the name.
class ImageIoError : public CaptureLoadError {
 public:
  ImageIoError(const std::string& name, const std::string& reason)
      : CaptureLoadError(name + ": " + reason), reason_(reason) {}
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

/// The image formats this layer knows, told from the first bytes (PNG signature, JPEG SOI
/// marker, TIFF byte-order mark "II*\0" / "MM\0*", BMP "BM").
enum class ImageFormat { unknown, png, jpeg, tiff, bmp };

/// The format of `size` bytes at `data`, from their first bytes only.
ImageFormat sniffImageFormat(const std::uint8_t* data, std::size_t size);

/// The image in `file`, as cv::imread(file, cv::IMREAD_UNCHANGED) gives it (see the top of this
/// header). Throws ImageIoError naming the file for a missing or unreadable file, an unknown
/// format, a truncated or corrupt file, a kind of pixel not supported (e.g. a 12-bit JPEG), or a
/// header whose size is implausible (checked before any pixel memory is allocated: at most
/// 65535 pixels a side and 1 GiB of pixels, and no more than 4096 times the file's size).
cv::Mat readImage(const std::filesystem::path& file);

/// readImage() of bytes in memory; `name` is what the error messages call them.
cv::Mat decodeImage(const std::uint8_t* data, std::size_t size, const std::string& name);

/// `image` (CV_8U or CV_16U; 1, 3 (B G R) or 4 (B G R A) channels) as a PNG file's bytes.
/// Throws ImageIoError for any other type.
std::vector<std::uint8_t> encodePng(const cv::Mat& image);

/// `image` (CV_8U; 1 or 3 (B G R) channels) as a baseline JPEG's bytes at `quality` (1..100).
/// Throws ImageIoError for any other type or quality.
std::vector<std::uint8_t> encodeJpeg(const cv::Mat& image, int quality = 95);

/// `image` as a TIFF file's bytes (LZW-compressed): CV_8U or CV_16U with 1, 3 or 4 channels, or
/// one channel of CV_32F (depth maps in metres). Throws ImageIoError for any other type.
std::vector<std::uint8_t> encodeTiff(const cv::Mat& image);

/// Writes `image` to `file` in the format its extension names (.png, .jpg/.jpeg, .tif/.tiff; as
/// cv::imwrite chooses), through a temporary file beside it renamed into place, so a reader
/// never sees half an image. Throws ImageIoError naming the file when the extension is not one
/// of those, the image's type does not fit the format, or the file cannot be written.
void writeImage(const std::filesystem::path& file, const cv::Mat& image, int jpeg_quality = 95);

}  // namespace gantrycal::filters
