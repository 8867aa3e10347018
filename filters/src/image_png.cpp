// PNG through libpng 1.6 (PNG spec, ISO/IEC 15948 / W3C PNG 2nd edition). libpng reports errors
// by longjmp (libpng manual, "Setting up error handling"): every function here that calls into
// libpng sets its jump point and keeps no C++ object with a destructor in its own frame, so the
// jump skips nothing; the buffers live in the caller.
#include "image_codecs.h"

#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <new>

namespace gantrycal::filters {
namespace detail {

namespace {

/// cv::Mat holds 16-bit samples in the host's order; PNG's are big-endian (PNG spec 7.1).
constexpr bool kLittleEndianHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

/// What the callbacks share: the bytes being read or the buffer being written, and the first
/// error libpng reported.
struct PngIo {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  std::vector<std::uint8_t>* out = nullptr;
  char error[256] = {};
};

void onPngError(png_structp png, png_const_charp message) {
  auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
  if (io->error[0] == '\0') std::snprintf(io->error, sizeof(io->error), "%s", message);
  png_longjmp(png, 1);
}

void onPngWarning(png_structp, png_const_charp) {}  // ancillary-chunk trouble: libpng goes on

void readPngBytes(png_structp png, png_bytep out, std::size_t n) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (n > io->size - io->pos) {
    std::snprintf(io->error, sizeof(io->error), "truncated: the file ends inside a chunk");
    png_longjmp(png, 1);
  }
  std::memcpy(out, io->data + io->pos, n);
  io->pos += n;
}

void writePngBytes(png_structp png, png_bytep in, std::size_t n) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  bool grown = true;
  try {
    io->out->insert(io->out->end(), in, in + n);
  } catch (const std::bad_alloc&) {  // an exception must not cross libpng's C frames
    grown = false;
  }
  if (!grown) {  // outside the handler: the jump leaves no exception half-handled
    std::snprintf(io->error, sizeof(io->error), "out of memory growing the encoded PNG");
    png_longjmp(png, 1);
  }
}

void flushPng(png_structp) {}

/// The IHDR fields (PNG spec 11.2.2) and whether a tRNS chunk (11.3.2.1) came before IDAT.
struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  bool trns = false;
};

bool readPngInfo(png_structp png, png_infop info, PngHeader& h) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  int interlace = 0, compression = 0, filter = 0;
  png_get_IHDR(png, info, &h.width, &h.height, &h.bit_depth, &h.color_type, &interlace, &compression, &filter);
  h.trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  return true;
}

/// The channels cv::imread(IMREAD_UNCHANGED) gives: 4 with an alpha channel or a tRNS chunk on
/// a colour image, 3 for colour and palettes, else 1 (grey, its tRNS ignored).
int pngChannels(const PngHeader& h) {
  if (h.color_type == PNG_COLOR_TYPE_RGB_ALPHA || h.color_type == PNG_COLOR_TYPE_GRAY_ALPHA) return 4;
  if (h.color_type == PNG_COLOR_TYPE_RGB || h.color_type == PNG_COLOR_TYPE_PALETTE) return h.trns ? 4 : 3;
  return 1;
}

/// Sets the transformations to `channels` x 8 or 16 bits in B G R (A) order and reads the rows;
/// false after a libpng error, `rowbytes` what libpng will deliver per row.
bool readPngRows(png_structp png, png_infop info, const PngHeader& h, int channels, png_bytep* rows,
                 std::size_t expected_rowbytes) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (h.color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (h.color_type == PNG_COLOR_TYPE_GRAY && h.bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (channels == 4 && h.trns) png_set_tRNS_to_alpha(png);
  if (channels == 4 && h.color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (channels >= 3) png_set_bgr(png);
  if (h.bit_depth == 16 && kLittleEndianHost) png_set_swap(png);  // PNG stores 16-bit samples big-endian (7.1); cv::Mat is native
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != expected_rowbytes) {
    std::snprintf(static_cast<PngIo*>(png_get_error_ptr(png))->error, sizeof(PngIo::error),
                  "unexpected row size after expansion (colour type %d, %d bits)", h.color_type, h.bit_depth);
    return false;
  }
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

/// Destroys libpng's structures however the decoder or encoder leaves.
struct PngGuard {
  png_structp png = nullptr;
  png_infop info = nullptr;
  bool reading = true;
  ~PngGuard() {
    if (!png) return;
    if (reading) {
      png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    } else {
      png_destroy_write_struct(&png, info ? &info : nullptr);
    }
  }
};

bool writePngRows(png_structp png, png_infop info, const cv::Mat& image, png_bytep* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  const int colour = image.channels() == 1 ? PNG_COLOR_TYPE_GRAY
                     : image.channels() == 3 ? PNG_COLOR_TYPE_RGB
                                             : PNG_COLOR_TYPE_RGB_ALPHA;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows),
               image.depth() == CV_16U ? 16 : 8, colour, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  // Fast and still small for camera images: zlib level 1 with run-length matching, as
  // cv::imwrite writes PNG by default.
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, Z_RLE);
  png_write_info(png, info);
  if (image.channels() >= 3) png_set_bgr(png);
  if (image.depth() == CV_16U && kLittleEndianHost) png_set_swap(png);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

}  // namespace

cv::Mat decodePng(const std::uint8_t* data, std::size_t size, const std::string& name) {
  PngIo io;
  io.data = data;
  io.size = size;
  PngGuard g;
  g.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, onPngError, onPngWarning);
  if (g.png) g.info = png_create_info_struct(g.png);
  if (!g.png || !g.info) throw ImageIoError(name, "out of memory starting the PNG decoder");
  png_set_read_fn(g.png, &io, readPngBytes);
  PngHeader h;
  if (!readPngInfo(g.png, g.info, h)) throw ImageIoError(name, std::string("not a readable PNG: ") + io.error);
  if (h.bit_depth != 1 && h.bit_depth != 2 && h.bit_depth != 4 && h.bit_depth != 8 && h.bit_depth != 16) {
    throw ImageIoError(name, "PNG bit depth " + std::to_string(h.bit_depth) + " not supported");
  }
  const int channels = pngChannels(h);
  const int bytes = h.bit_depth == 16 ? 2 : 1;
  checkImageSize(name, h.width, h.height, channels, bytes, size);
  cv::Mat image(static_cast<int>(h.height), static_cast<int>(h.width), CV_MAKETYPE(bytes == 2 ? CV_16U : CV_8U, channels));
  std::vector<png_bytep> rows(h.height);
  for (int r = 0; r < image.rows; ++r) rows[static_cast<std::size_t>(r)] = image.ptr<png_byte>(r);
  if (!readPngRows(g.png, g.info, h, channels, rows.data(), image.cols * image.elemSize())) {
    throw ImageIoError(name, std::string("not a readable PNG: ") + io.error);
  }
  return image;
}

}  // namespace detail

std::vector<std::uint8_t> encodePng(const cv::Mat& image) {
  using namespace detail;
  const std::string name = "PNG image";
  if (image.empty() || (image.depth() != CV_8U && image.depth() != CV_16U) ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    throw ImageIoError(name, "PNG holds 8 or 16-bit images of 1, 3 or 4 channels; this one is " +
                                 (image.empty() ? std::string("empty") : "of OpenCV type " + std::to_string(image.type())));
  }
  std::vector<std::uint8_t> out;
  PngIo io;
  io.out = &out;
  PngGuard g;
  g.reading = false;
  g.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, onPngError, onPngWarning);
  if (g.png) g.info = png_create_info_struct(g.png);
  if (!g.png || !g.info) throw ImageIoError(name, "out of memory starting the PNG encoder");
  png_set_write_fn(g.png, &io, writePngBytes, flushPng);
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[static_cast<std::size_t>(r)] = const_cast<png_bytep>(image.ptr<png_byte>(r));
  if (!writePngRows(g.png, g.info, image, rows.data())) throw ImageIoError(name, std::string("cannot encode: ") + io.error);
  return out;
}

}  // namespace gantrycal::filters
