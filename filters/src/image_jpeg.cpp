// JPEG through libjpeg-turbo's libjpeg 6.2 API (ITU T.81 / JFIF 1.02; libjpeg.txt, "Decompression
// details"). libjpeg reports a fatal error through error_exit, which must not return: it
// longjmps back here (libjpeg.txt, "Error handling"), so the functions that set the jump point
// keep no C++ object with a destructor in their own frame. Warnings (e.g. a file truncated after
// its header: libjpeg fills the rest grey) are not fatal, as they are not for cv::imread.
#include "image_codecs.h"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>

namespace gantrycal::filters {

namespace {

struct JpegError {
  jpeg_error_mgr mgr;  // first, so a j_common_ptr's err points at the whole struct
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
};

void onJpegError(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}

void onJpegMessage(j_common_ptr, int) {}  // warnings and traces: not shown

/// Creates the decompressor over `size` bytes; false after a libjpeg error (out of memory, or an
/// empty source). jpeg_create_* may already call error_exit, so it runs behind a jump point too.
bool createJpegDecompress(jpeg_decompress_struct* cinfo, JpegError* err, const std::uint8_t* data, std::size_t size) {
  if (setjmp(err->jump)) return false;
  jpeg_create_decompress(cinfo);
  jpeg_mem_src(cinfo, data, static_cast<unsigned long>(size));
  return true;
}

/// Creates the compressor; false after a libjpeg error (out of memory).
bool createJpegCompress(jpeg_compress_struct* cinfo, JpegError* err) {
  if (setjmp(err->jump)) return false;
  jpeg_create_compress(cinfo);
  return true;
}

/// Reads the header; false after a libjpeg error.
bool readJpegHeader(jpeg_decompress_struct* cinfo, JpegError* err) {
  if (setjmp(err->jump)) return false;
  jpeg_read_header(cinfo, TRUE);
  return true;
}

/// Decodes into `rows` (one per scanline, out_color_components bytes a pixel); false after a
/// libjpeg error.
bool readJpegRows(jpeg_decompress_struct* cinfo, JpegError* err, JSAMPROW* rows) {
  if (setjmp(err->jump)) return false;
  jpeg_start_decompress(cinfo);
  while (cinfo->output_scanline < cinfo->output_height) {
    jpeg_read_scanlines(cinfo, rows + cinfo->output_scanline, cinfo->output_height - cinfo->output_scanline);
  }
  jpeg_finish_decompress(cinfo);
  return true;
}

bool writeJpegRows(jpeg_compress_struct* cinfo, JpegError* err, const cv::Mat& image, int quality,
                   unsigned char** buffer, unsigned long* size) {
  if (setjmp(err->jump)) return false;
  jpeg_mem_dest(cinfo, buffer, size);
  cinfo->image_width = static_cast<JDIMENSION>(image.cols);
  cinfo->image_height = static_cast<JDIMENSION>(image.rows);
  cinfo->input_components = image.channels();
  cinfo->in_color_space = image.channels() == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;  // libjpeg-turbo's extension
  jpeg_set_defaults(cinfo);
  jpeg_set_quality(cinfo, quality, TRUE);
  jpeg_start_compress(cinfo, TRUE);
  while (cinfo->next_scanline < cinfo->image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(image.ptr<JSAMPLE>(static_cast<int>(cinfo->next_scanline)));
    jpeg_write_scanlines(cinfo, &row, 1);
  }
  jpeg_finish_compress(cinfo);
  return true;
}

/// Adobe CMYK/YCCK as libjpeg returns it (inverted: 255 = no ink) to B G R, as cv::imread does.
cv::Mat cmykToBgr(const cv::Mat& cmyk) {
  cv::Mat bgr(cmyk.rows, cmyk.cols, CV_8UC3);
  for (int r = 0; r < cmyk.rows; ++r) {
    const std::uint8_t* in = cmyk.ptr<std::uint8_t>(r);
    std::uint8_t* out = bgr.ptr<std::uint8_t>(r);
    for (int c = 0; c < cmyk.cols; ++c, in += 4, out += 3) {
      const int k = in[3];
      out[2] = static_cast<std::uint8_t>(k - ((255 - in[0]) * k >> 8));
      out[1] = static_cast<std::uint8_t>(k - ((255 - in[1]) * k >> 8));
      out[0] = static_cast<std::uint8_t>(k - ((255 - in[2]) * k >> 8));
    }
  }
  return bgr;
}

struct DecompressGuard {
  jpeg_decompress_struct* cinfo;
  ~DecompressGuard() { jpeg_destroy_decompress(cinfo); }
};

}  // namespace

namespace detail {

cv::Mat decodeJpeg(const std::uint8_t* data, std::size_t size, const std::string& name) {
  jpeg_decompress_struct cinfo{};
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = onJpegError;
  err.mgr.emit_message = onJpegMessage;
  DecompressGuard guard{&cinfo};  // jpeg_destroy_* frees what a failed create left (cinfo starts zeroed)
  if (!createJpegDecompress(&cinfo, &err, data, size)) {
    throw ImageIoError(name, std::string("cannot start the JPEG decoder: ") + err.message);
  }
  if (!readJpegHeader(&cinfo, &err)) throw ImageIoError(name, std::string("not a readable JPEG: ") + err.message);
  const bool cmyk = cinfo.jpeg_color_space == JCS_CMYK || cinfo.jpeg_color_space == JCS_YCCK;
  const bool grey = cinfo.jpeg_color_space == JCS_GRAYSCALE;
  if (!cmyk && !grey && cinfo.num_components != 3) {
    throw ImageIoError(name, "JPEG with " + std::to_string(cinfo.num_components) + " components not supported");
  }
  cinfo.out_color_space = grey ? JCS_GRAYSCALE : cmyk ? JCS_CMYK : JCS_EXT_BGR;
  const int channels = grey ? 1 : cmyk ? 4 : 3;
  checkImageSize(name, cinfo.image_width, cinfo.image_height, channels, 1, size);
  cv::Mat image(static_cast<int>(cinfo.image_height), static_cast<int>(cinfo.image_width), CV_8UC(channels));
  std::vector<JSAMPROW> rows(static_cast<std::size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[static_cast<std::size_t>(r)] = image.ptr<JSAMPLE>(r);
  if (!readJpegRows(&cinfo, &err, rows.data())) throw ImageIoError(name, std::string("not a readable JPEG: ") + err.message);
  return cmyk ? cmykToBgr(image) : image;
}

}  // namespace detail

std::vector<std::uint8_t> encodeJpeg(const cv::Mat& image, int quality) {
  const std::string name = "JPEG image";
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    throw ImageIoError(name, "JPEG holds 8-bit grey or B G R images; this one is " +
                                 (image.empty() ? std::string("empty") : "of OpenCV type " + std::to_string(image.type())));
  }
  if (quality < 1 || quality > 100) throw ImageIoError(name, "JPEG quality " + std::to_string(quality) + " is not in 1..100");
  jpeg_compress_struct cinfo{};
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = onJpegError;
  err.mgr.emit_message = onJpegMessage;
  if (!createJpegCompress(&cinfo, &err)) {
    jpeg_destroy_compress(&cinfo);
    throw ImageIoError(name, std::string("cannot start the JPEG encoder: ") + err.message);
  }
  // Our own buffer, larger than any baseline JPEG of the image: jpeg_mem_dest then never grows it
  // (when libjpeg grows its own, an error before jpeg_finish_compress leaves the caller a pointer
  // to the buffer it freed). Untouched pages of it are never resident.
  const std::size_t bound = image.total() * image.elemSize() * 2 + 65536;
  unsigned char* const own = static_cast<unsigned char*>(std::malloc(bound));
  if (own == nullptr) {
    jpeg_destroy_compress(&cinfo);
    throw ImageIoError(name, "cannot encode: out of memory");
  }
  unsigned char* buffer = own;
  unsigned long size = static_cast<unsigned long>(bound);
  const bool ok = writeJpegRows(&cinfo, &err, image, quality, &buffer, &size);
  jpeg_destroy_compress(&cinfo);
  std::vector<std::uint8_t> out;
  if (ok) out.assign(buffer, buffer + size);
  if (buffer != own) std::free(buffer);  // libjpeg grew it after all: the new buffer is ours too (libjpeg.txt)
  std::free(own);
  if (!ok) throw ImageIoError(name, std::string("cannot encode: ") + err.message);
  return out;
}

}  // namespace gantrycal::filters
