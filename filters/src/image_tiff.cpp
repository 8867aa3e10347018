// TIFF through libtiff 4.5 (TIFF 6.0; libtiff's TIFFClientOpenExt over bytes in memory). The first
// image (IFD) of the file is read, as cv::imread reads it: 8-bit samples that are not plain grey
// (RGB, palette, YCbCr, CMYK, min-is-white) and 1..4-bit ones through TIFFReadRGBAImage (which
// premultiplies an alpha marked unassociated, as cv::imread returns it); 8-bit grey and all 16,
// 32 and 64-bit samples as stored, strip by strip or tile by tile.
#include "image_codecs.h"

#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>

namespace gantrycal::filters {

namespace {

/// The bytes libtiff reads from (data) or writes into (out), and the first error it reported.
struct TiffStream {
  const std::uint8_t* data = nullptr;
  std::vector<std::uint8_t>* out = nullptr;
  std::uint64_t size = 0;
  std::uint64_t pos = 0;
  char error[256] = {};
};

TiffStream& stream(thandle_t h) { return *static_cast<TiffStream*>(h); }

tmsize_t tiffRead(thandle_t h, void* buf, tmsize_t n) {
  TiffStream& s = stream(h);
  const std::uint8_t* base = s.out ? s.out->data() : s.data;
  const std::uint64_t avail = s.pos < s.size ? s.size - s.pos : 0;
  const std::uint64_t k = std::min<std::uint64_t>(avail, static_cast<std::uint64_t>(n));
  if (k) std::memcpy(buf, base + s.pos, k);
  s.pos += k;
  return static_cast<tmsize_t>(k);
}

tmsize_t tiffWrite(thandle_t h, void* buf, tmsize_t n) {
  TiffStream& s = stream(h);
  if (!s.out) return 0;
  const std::uint64_t end = s.pos + static_cast<std::uint64_t>(n);
  if (end > s.out->size()) {
    try {
      s.out->resize(end);
    } catch (const std::bad_alloc&) {  // an exception must not cross libtiff's C frames
      if (!s.error[0]) std::snprintf(s.error, sizeof(s.error), "out of memory growing the encoded TIFF");
      return 0;  // a short write: libtiff fails the call that wrote
    }
  }
  std::memcpy(s.out->data() + s.pos, buf, static_cast<std::size_t>(n));
  s.pos = end;
  s.size = std::max(s.size, end);
  return n;
}

toff_t tiffSeek(thandle_t h, toff_t off, int whence) {
  TiffStream& s = stream(h);
  const std::uint64_t base = whence == SEEK_CUR ? s.pos : whence == SEEK_END ? s.size : 0;
  s.pos = base + off;
  return s.pos;
}

int tiffClose(thandle_t) { return 0; }
toff_t tiffSize(thandle_t h) { return stream(h).size; }
int tiffMap(thandle_t, void**, toff_t*) { return 0; }
void tiffUnmap(thandle_t, void*, toff_t) {}

int onTiffError(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* s = static_cast<TiffStream*>(user);
  if (s->error[0] == '\0') {
    char text[200];
    std::vsnprintf(text, sizeof(text), fmt, ap);
    std::snprintf(s->error, sizeof(s->error), "%s%s%s", module ? module : "", module ? ": " : "", text);
  }
  return 1;
}

int onTiffWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }  // e.g. unknown tags

/// Opens `s` with libtiff, its messages going into s.error; nullptr when it cannot.
TIFF* openTiff(TiffStream& s, const char* name, const char* mode) {
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(opts, onTiffError, &s);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, onTiffWarning, &s);
  // libtiff's own buffers (strips, the RGBA path's tiles) bounded like ours (image_io.cpp: 1 GiB).
  TIFFOpenOptionsSetMaxSingleMemAlloc(opts, tmsize_t{1} << 30);
  TIFF* tif = TIFFClientOpenExt(name, mode, &s, tiffRead, tiffWrite, tiffSeek, tiffClose, tiffSize, tiffMap, tiffUnmap, opts);
  TIFFOpenOptionsFree(opts);
  return tif;
}

struct TiffGuard {
  TIFF* tif;
  ~TiffGuard() {
    if (tif) TIFFClose(tif);
  }
};

/// The baseline fields of the first IFD (TIFF 6.0 section 8) this reader decides by.
struct TiffLayout {
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 1, samples = 1, format = SAMPLEFORMAT_UINT, photometric = PHOTOMETRIC_MINISBLACK;
  std::uint16_t planar = PLANARCONFIG_CONTIG;
  bool tiled = false;
};

TiffLayout tiffLayout(TIFF* tif) {
  TiffLayout l;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &l.width);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &l.height);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &l.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &l.samples);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &l.format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &l.planar);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &l.photometric)) l.photometric = PHOTOMETRIC_MINISBLACK;
  l.tiled = TIFFIsTiled(tif) != 0;
  return l;
}

/// The cv::Mat depth of stored samples, or -1 when there is none.
int cvDepth(const TiffLayout& l) {
  if (l.format == SAMPLEFORMAT_IEEEFP) return l.bits == 32 ? CV_32F : l.bits == 64 ? CV_64F : -1;
  if (l.format == SAMPLEFORMAT_INT) return l.bits == 8 ? CV_8S : l.bits == 16 ? CV_16S : l.bits == 32 ? CV_32S : -1;
  if (l.format == SAMPLEFORMAT_UINT) return l.bits == 8 ? CV_8U : l.bits == 16 ? CV_16U : -1;
  return -1;
}

/// Channels out of `samples` stored: grey (+ extra samples dropped), B G R, or B G R A.
int outChannels(const TiffLayout& l) { return l.samples >= 4 ? 4 : l.samples == 3 ? 3 : 1; }

/// Copies one stored row of `samples`-sample pixels into `out` (channels of `elem` bytes),
/// R and B swapped for colour.
void storeRow(const std::uint8_t* in, std::uint8_t* out, std::uint32_t width, int samples, int channels, int elem) {
  for (std::uint32_t x = 0; x < width; ++x) {
    const std::uint8_t* p = in + static_cast<std::size_t>(x) * samples * elem;
    std::uint8_t* q = out + static_cast<std::size_t>(x) * channels * elem;
    for (int c = 0; c < channels; ++c) {
      const int from = channels >= 3 && c < 3 ? 2 - c : c;  // R G B (A) -> B G R (A)
      std::memcpy(q + c * elem, p + from * elem, static_cast<std::size_t>(elem));
    }
  }
}

/// The samples as stored (libtiff undoes compression, predictor and byte order).
bool readStored(TIFF* tif, const TiffLayout& l, cv::Mat& image) {
  const int elem = static_cast<int>(image.elemSize1());
  const int channels = image.channels();
  if (!l.tiled) {
    std::vector<std::uint8_t> line(static_cast<std::size_t>(TIFFScanlineSize64(tif)));
    if (line.size() < static_cast<std::size_t>(l.width) * l.samples * elem) return false;
    for (std::uint32_t y = 0; y < l.height; ++y) {
      if (TIFFReadScanline(tif, line.data(), y, 0) < 0) return false;
      storeRow(line.data(), image.ptr<std::uint8_t>(static_cast<int>(y)), l.width, l.samples, channels, elem);
    }
    return true;
  }
  std::uint32_t tw = 0, th = 0;
  TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tw);
  TIFFGetField(tif, TIFFTAG_TILELENGTH, &th);
  // Tiles may overhang a small image (256 x 256 tiles on a 100 x 100 image are common), but a
  // header's huge tiles are not allocated: at most 4x the image's samples (checked before), or
  // 16 MiB for small images.
  const std::uint64_t image_bytes = static_cast<std::uint64_t>(l.width) * l.height * l.samples * elem;
  const std::uint64_t tile_bytes = static_cast<std::uint64_t>(TIFFTileSize64(tif));
  if (tw == 0 || th == 0 || tile_bytes == 0 || tile_bytes > std::max<std::uint64_t>(std::uint64_t{16} << 20, 4 * image_bytes)) {
    return false;
  }
  std::vector<std::uint8_t> tile(static_cast<std::size_t>(TIFFTileSize64(tif)));
  const std::size_t tile_row = static_cast<std::size_t>(tw) * l.samples * elem;
  if (tile.size() < tile_row * th) return false;
  for (std::uint32_t y0 = 0; y0 < l.height; y0 += th) {
    for (std::uint32_t x0 = 0; x0 < l.width; x0 += tw) {
      if (TIFFReadTile(tif, tile.data(), x0, y0, 0, 0) < 0) return false;
      const std::uint32_t w = std::min(tw, l.width - x0), hh = std::min(th, l.height - y0);
      for (std::uint32_t y = 0; y < hh; ++y) {
        std::uint8_t* out = image.ptr<std::uint8_t>(static_cast<int>(y0 + y)) + static_cast<std::size_t>(x0) * channels * elem;
        storeRow(tile.data() + y * tile_row, out, w, l.samples, channels, elem);
      }
    }
  }
  return true;
}

/// libtiff's RGBA rendering (any photometric, 1..8 bits) into 8-bit grey, B G R or B G R A.
bool readRgba(TIFF* tif, const TiffLayout& l, cv::Mat& image) {
  std::vector<std::uint32_t> raster(static_cast<std::size_t>(l.width) * l.height);
  // stop_on_error 1: a strip or tile that cannot be read fails the image (cv::imread refuses such
  // a file too) instead of leaving its rows blank.
  if (!TIFFReadRGBAImageOriented(tif, l.width, l.height, raster.data(), ORIENTATION_TOPLEFT, 1)) return false;
  const int channels = image.channels();
  for (std::uint32_t y = 0; y < l.height; ++y) {
    std::uint8_t* out = image.ptr<std::uint8_t>(static_cast<int>(y));
    const std::uint32_t* in = raster.data() + static_cast<std::size_t>(y) * l.width;
    for (std::uint32_t x = 0; x < l.width; ++x, out += channels) {
      const std::uint32_t p = in[x];
      if (channels == 1) {
        out[0] = static_cast<std::uint8_t>(TIFFGetR(p));
        continue;
      }
      out[0] = static_cast<std::uint8_t>(TIFFGetB(p));
      out[1] = static_cast<std::uint8_t>(TIFFGetG(p));
      out[2] = static_cast<std::uint8_t>(TIFFGetR(p));
      if (channels == 4) out[3] = static_cast<std::uint8_t>(TIFFGetA(p));
    }
  }
  return true;
}

}  // namespace

namespace detail {

cv::Mat decodeTiff(const std::uint8_t* data, std::size_t size, const std::string& name) {
  TiffStream s;
  s.data = data;
  s.size = size;
  TiffGuard g{openTiff(s, name.c_str(), "rm")};
  if (!g.tif) throw ImageIoError(name, std::string("not a readable TIFF: ") + (s.error[0] ? s.error : "bad header"));
  const TiffLayout l = tiffLayout(g.tif);
  const bool grey = l.photometric == PHOTOMETRIC_MINISBLACK;
  const bool rgba = l.bits < 8 || (l.bits == 8 && !grey);
  const int depth = rgba ? CV_8U : cvDepth(l);
  if (depth < 0) {
    throw ImageIoError(name, "TIFF with " + std::to_string(l.bits) + "-bit samples of format " +
                                 std::to_string(l.format) + " not supported (8/16-bit integer or 32/64-bit float expected)");
  }
  if (!rgba && l.planar != PLANARCONFIG_CONTIG && l.samples > 1) {
    throw ImageIoError(name, "TIFF with separate colour planes (PlanarConfiguration 2) not supported; save it interleaved");
  }
  if (!rgba && !grey && l.photometric != PHOTOMETRIC_RGB) {
    throw ImageIoError(name, "TIFF of photometric interpretation " + std::to_string(l.photometric) + " with " +
                                 std::to_string(l.bits) + "-bit samples not supported");
  }
  int channels = outChannels(l);
  if (rgba && l.photometric != PHOTOMETRIC_MINISBLACK && l.photometric != PHOTOMETRIC_MINISWHITE) {
    channels = l.samples >= 4 ? 4 : 3;
  }
  checkImageSize(name, l.width, l.height, rgba ? 4 : std::max<int>(channels, l.samples), rgba ? 1 : l.bits / 8, size);
  cv::Mat image(static_cast<int>(l.height), static_cast<int>(l.width), CV_MAKETYPE(depth, channels));
  if (!(rgba ? readRgba(g.tif, l, image) : readStored(g.tif, l, image))) {
    throw ImageIoError(name, std::string("not a readable TIFF (truncated or corrupt): ") +
                                 (s.error[0] ? s.error : "its image data cannot be decoded"));
  }
  return image;
}

std::vector<std::uint8_t> encodeTiff(const cv::Mat& image, const std::string& name) {
  const int d = image.depth(), n = image.channels();
  const bool integer = (d == CV_8U || d == CV_16U) && (n == 1 || n == 3 || n == 4);
  if (image.empty() || !(integer || (d == CV_32F && n == 1))) {
    throw ImageIoError(name, "TIFF is written for 8/16-bit images of 1, 3 or 4 channels or 32-bit float grey; this one is " +
                                 (image.empty() ? std::string("empty") : "of OpenCV type " + std::to_string(image.type())));
  }
  std::vector<std::uint8_t> out;
  TiffStream s;
  s.out = &out;
  TIFF* tif = openTiff(s, name.c_str(), "w");
  if (!tif) throw ImageIoError(name, std::string("cannot start the TIFF encoder: ") + s.error);
  TiffGuard g{tif};
  const int elem = static_cast<int>(image.elemSize1());
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(image.cols));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(image.rows));
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, static_cast<std::uint16_t>(8 * elem));
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(n));
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, static_cast<std::uint16_t>(d == CV_32F ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT));
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, static_cast<std::uint16_t>(n == 1 ? PHOTOMETRIC_MINISBLACK : PHOTOMETRIC_RGB));
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, static_cast<std::uint16_t>(PLANARCONFIG_CONTIG));
  TIFFSetField(tif, TIFFTAG_COMPRESSION, static_cast<std::uint16_t>(COMPRESSION_LZW));
  if (integer) TIFFSetField(tif, TIFFTAG_PREDICTOR, static_cast<std::uint16_t>(PREDICTOR_HORIZONTAL));
  // No ExtraSamples tag for the fourth channel, as cv::imwrite writes none: libtiff's RGBA
  // reader (and so cv::imread) then returns it as stored, not premultiplied.
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
  std::vector<std::uint8_t> line(image.cols * image.elemSize());
  for (int y = 0; y < image.rows; ++y) {
    storeRow(image.ptr<std::uint8_t>(y), line.data(), static_cast<std::uint32_t>(image.cols), n, n, elem);  // B G R -> R G B
    if (TIFFWriteScanline(tif, line.data(), static_cast<std::uint32_t>(y), 0) < 0) {
      throw ImageIoError(name, std::string("cannot encode the TIFF: ") + s.error);
    }
  }
  g.tif = nullptr;
  TIFFClose(tif);
  if (s.error[0]) throw ImageIoError(name, std::string("cannot encode the TIFF: ") + s.error);
  out.resize(s.size);
  return out;
}

}  // namespace detail

}  // namespace gantrycal::filters
