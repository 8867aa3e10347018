// Format sniffing, size limits and file handling of gantrycal/filters/image_io.h; the codecs are
// in image_png.cpp, image_jpeg.cpp, image_tiff.cpp and image_bmp.cpp.
#include "image_codecs.h"
#include "gantrycal/filters/file_kind.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <system_error>

namespace gantrycal::filters {

namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kMaxSide = 65535;                // JPEG's own limit; far beyond any sensor
constexpr std::uint64_t kMaxPixelBytes = 1ull << 30;     // 1 GiB of decoded pixels
constexpr std::uint64_t kMaxExpansion = 4096;            // above deflate's 1032:1 and LZW's ~2700:1
constexpr std::uint64_t kSmallImageBytes = 16ull << 20;  // a tiny file may always claim 16 MiB

std::vector<std::uint8_t> readFileBytes(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw ImageIoError(file.string(), "image not found; check the path");
  if (!fs::is_regular_file(file, ec)) throw ImageIoError(file.string(), notAFileProblem(file));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ImageIoError(file.string(), "cannot be opened for reading; check its permissions");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ImageIoError(file.string(), "read error");
  return bytes;
}

std::string lowerExtension(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

namespace detail {

void checkImageSize(const std::string& name, std::uint64_t width, std::uint64_t height, int channels,
                    int bytes_per_sample, std::size_t file_bytes) {
  if (width == 0 || height == 0) throw ImageIoError(name, "the header says the image is empty (0 pixels wide or high)");
  if (width > kMaxSide || height > kMaxSide) {
    throw ImageIoError(name, "the header says " + std::to_string(width) + " x " + std::to_string(height) +
                                 " pixels (more than " + std::to_string(kMaxSide) +
                                 " a side): a corrupt file; export the image again");
  }
  const std::uint64_t bytes = width * height * static_cast<std::uint64_t>(channels) *
                              static_cast<std::uint64_t>(bytes_per_sample);
  const std::uint64_t plausible = std::max<std::uint64_t>(kSmallImageBytes, kMaxExpansion * file_bytes);
  if (bytes > kMaxPixelBytes || bytes > plausible) {
    throw ImageIoError(name, "the header says " + std::to_string(width) + " x " + std::to_string(height) +
                                 " pixels, " + std::to_string(bytes >> 20) + " MiB, from a file of " +
                                 std::to_string(file_bytes) + " bytes: a corrupt or truncated file");
  }
}

}  // namespace detail

ImageFormat sniffImageFormat(const std::uint8_t* d, std::size_t n) {
  // PNG spec 5.2: the 8-byte signature 137 80 78 71 13 10 26 10.
  static const std::uint8_t png[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  if (n >= 8 && std::equal(png, png + 8, d)) return ImageFormat::png;
  // JPEG (ITU T.81 B.1.1.2): every file starts with the SOI marker FF D8, then another marker.
  if (n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return ImageFormat::jpeg;
  // TIFF 6.0 section 2: "II" or "MM", then 42 in that byte order (BigTIFF: 43).
  if (n >= 4 && ((d[0] == 'I' && d[1] == 'I' && (d[2] == 42 || d[2] == 43) && d[3] == 0) ||
                 (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && (d[3] == 42 || d[3] == 43)))) {
    return ImageFormat::tiff;
  }
  // BMP: BITMAPFILEHEADER's bfType "BM".
  if (n >= 2 && d[0] == 'B' && d[1] == 'M') return ImageFormat::bmp;
  return ImageFormat::unknown;
}

cv::Mat decodeImage(const std::uint8_t* data, std::size_t size, const std::string& name) {
  if (size == 0) throw ImageIoError(name, "the file is empty");
  switch (sniffImageFormat(data, size)) {
    case ImageFormat::png: return detail::decodePng(data, size, name);
    case ImageFormat::jpeg: return detail::decodeJpeg(data, size, name);
    case ImageFormat::tiff: return detail::decodeTiff(data, size, name);
    case ImageFormat::bmp: return detail::decodeBmp(data, size, name);
    case ImageFormat::unknown: break;
  }
  throw ImageIoError(name, "unknown image format (its first bytes are not those of a PNG, JPEG, TIFF or BMP "
                           "file); save the image as one of those");
}

cv::Mat readImage(const fs::path& file) {
  const std::vector<std::uint8_t> bytes = readFileBytes(file);
  return decodeImage(bytes.data(), bytes.size(), file.string());
}

std::vector<std::uint8_t> encodeTiff(const cv::Mat& image) { return detail::encodeTiff(image, "TIFF image"); }

void writeImage(const fs::path& file, const cv::Mat& image, int jpeg_quality) {
  const std::string ext = lowerExtension(file);
  std::vector<std::uint8_t> bytes;
  try {
    if (ext == ".png") {
      bytes = encodePng(image);
    } else if (ext == ".jpg" || ext == ".jpeg") {
      bytes = encodeJpeg(image, jpeg_quality);
    } else if (ext == ".tif" || ext == ".tiff") {
      bytes = detail::encodeTiff(image, file.string());
    } else {
      throw ImageIoError(file.string(), "cannot write images as '" + ext + "'; use .png, .jpg or .tiff");
    }
  } catch (const ImageIoError& e) {
    throw ImageIoError(file.string(), e.reason());
  }
  fs::path tmp = file;
  tmp += ".tmp" + std::to_string(::getpid());  // two writers of one file do not share a temporary
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw ImageIoError(file.string(), "cannot be written; check that the folder exists and is writable");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw ImageIoError(file.string(), "cannot be written (rename failed: " + ec.message() + ")");
  }
}

}  // namespace gantrycal::filters
