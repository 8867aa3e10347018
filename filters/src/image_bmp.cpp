// BMP decoded here (Windows bitmap: BITMAPFILEHEADER, then BITMAPCOREHEADER (12 bytes) or
// BITMAPINFOHEADER (40) and its V2..V5 extensions (52, 56, 108, 124 bytes); all little-endian).
// Uncompressed (BI_RGB) 1, 4, 8-bit palette, 16 (5-5-5), 24 and 32-bit pixels, and BI_BITFIELDS
// 16-bit 5-6-5 / 5-5-5 and 32-bit B G R A, as cv::imread gives them: a palette of greys gives one
// channel, other palettes and 16/24-bit pixels B G R, 32-bit BI_RGB B G R (its fourth byte is
// unused by the format), 32-bit BI_BITFIELDS B G R A; and run-length encoded 8 and 4-bit bitmaps
// (BI_RLE8, BI_RLE4), pixels the runs skip left at palette entry 0.
#include "image_codecs.h"

#include <array>
#include <cstring>

namespace gantrycal::filters {

namespace {

std::uint16_t u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

constexpr std::uint32_t kBiRgb = 0, kBiRle8 = 1, kBiRle4 = 2, kBiBitfields = 3;

/// What the headers say.
struct BmpHeader {
  std::uint32_t pixels_offset = 0;   // bfOffBits
  std::uint32_t header_size = 0;     // biSize
  std::int64_t width = 0, height = 0;  // height < 0: rows stored top-down
  std::uint16_t bits = 0;            // biBitCount
  std::uint32_t compression = kBiRgb;
  std::uint32_t colours_used = 0;    // biClrUsed (0: 2^bits)
  std::uint32_t masks[4] = {0, 0, 0, 0};  // R G B A of BI_BITFIELDS
  std::size_t palette_offset = 0;
  int palette_entry = 4;             // RGBQUAD; RGBTRIPLE after a BITMAPCOREHEADER
};

BmpHeader readBmpHeader(const std::uint8_t* d, std::size_t n, const std::string& name) {
  if (n < 26) throw ImageIoError(name, "truncated BMP (the file ends inside its headers)");
  BmpHeader h;
  h.pixels_offset = u32(d + 10);
  h.header_size = u32(d + 14);
  const std::uint8_t* info = d + 14;
  if (h.header_size == 12) {  // BITMAPCOREHEADER: 16-bit width and height, no compression
    h.width = u16(info + 4);
    h.height = u16(info + 6);
    h.bits = u16(info + 10);
    h.palette_entry = 3;
  } else if (h.header_size >= 40 && h.header_size <= 124) {
    if (n < 14 + static_cast<std::size_t>(h.header_size)) throw ImageIoError(name, "truncated BMP (the file ends inside its headers)");
    h.width = static_cast<std::int32_t>(u32(info + 4));
    h.height = static_cast<std::int32_t>(u32(info + 8));
    h.bits = u16(info + 14);
    h.compression = u32(info + 16);
    h.colours_used = u32(info + 32);
    // BI_BITFIELDS: the R G B masks follow a header too short to hold them (BITMAPINFOHEADER);
    // from BITMAPV2INFOHEADER (52 bytes) on they are its bytes 40..51, the alpha mask 52..55 (V3).
    const bool masks_after = h.header_size < 52 && h.compression == kBiBitfields;
    if (h.compression == kBiBitfields) {
      const std::size_t at = masks_after ? 14 + static_cast<std::size_t>(h.header_size) : 14 + 40;
      if (n < at + 12) throw ImageIoError(name, "truncated BMP (the file ends inside its colour masks)");
      for (int i = 0; i < 3; ++i) h.masks[i] = u32(d + at + 4 * static_cast<std::size_t>(i));
      if (h.header_size >= 56) h.masks[3] = u32(info + 52);
    }
    h.palette_offset = 14 + h.header_size + (masks_after ? 12 : 0);
  } else {
    throw ImageIoError(name, "BMP header of " + std::to_string(h.header_size) + " bytes not supported (not a Windows bitmap?)");
  }
  if (h.palette_offset == 0) h.palette_offset = 14 + h.header_size;
  return h;
}

/// The palette (unused entries black, as 2^bits zeroed entries), B G R order; whether all greys.
bool readPalette(const std::uint8_t* d, std::size_t n, const BmpHeader& h, std::array<std::uint8_t, 256 * 3>& bgr,
                 const std::string& name) {
  bgr.fill(0);
  const std::size_t max_entries = std::size_t{1} << h.bits;
  std::size_t count = h.colours_used == 0 ? max_entries : std::min<std::size_t>(h.colours_used, max_entries);
  if (h.palette_offset + count * static_cast<std::size_t>(h.palette_entry) > n) {
    throw ImageIoError(name, "truncated BMP (the file ends inside its palette)");
  }
  for (std::size_t i = 0; i < count; ++i) {
    std::memcpy(&bgr[3 * i], d + h.palette_offset + i * static_cast<std::size_t>(h.palette_entry), 3);
  }
  for (std::size_t i = 0; i < max_entries; ++i) {
    if (bgr[3 * i] != bgr[3 * i + 1] || bgr[3 * i] != bgr[3 * i + 2]) return false;
  }
  return true;
}

/// 16-bit pixel to B G R, its 5 or 6-bit fields shifted to the top of the byte (as cv::imread).
void put16(std::uint16_t t, bool is565, std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>((t << 3) & 0xF8);
  if (is565) {
    out[1] = static_cast<std::uint8_t>((t >> 3) & 0xFC);
    out[2] = static_cast<std::uint8_t>((t >> 8) & 0xF8);
  } else {
    out[1] = static_cast<std::uint8_t>((t >> 2) & 0xF8);
    out[2] = static_cast<std::uint8_t>((t >> 7) & 0xF8);
  }
}

/// One stored row of `h.bits`-bit pixels into `out` (`channels` bytes a pixel).
void decodeRow(const std::uint8_t* in, const BmpHeader& h, const std::array<std::uint8_t, 256 * 3>& palette,
               int channels, std::uint8_t* out) {
  const auto w = static_cast<std::size_t>(h.width);
  if (h.bits <= 8) {
    const unsigned per_byte = 8u / h.bits, mask = (1u << h.bits) - 1u;
    for (std::size_t x = 0; x < w; ++x) {
      const unsigned shift = 8u - h.bits * (1u + static_cast<unsigned>(x % per_byte));  // leftmost pixel in the high bits
      const unsigned index = (in[x / per_byte] >> shift) & mask;
      if (channels == 1) {
        out[x] = palette[3 * index];
      } else {
        std::memcpy(out + 3 * x, &palette[3 * index], 3);
      }
    }
  } else if (h.bits == 16) {
    const bool is565 = h.compression == kBiBitfields && h.masks[1] == 0x07E0;
    for (std::size_t x = 0; x < w; ++x) put16(u16(in + 2 * x), is565, out + 3 * x);
  } else if (h.bits == 24) {
    std::memcpy(out, in, 3 * w);
  } else if (channels == 4) {
    std::memcpy(out, in, 4 * w);
  } else {  // 32-bit BI_RGB: B G R and an unused byte
    for (std::size_t x = 0; x < w; ++x) std::memcpy(out + 3 * x, in + 4 * x, 3);
  }
}

/// Throws unless `h` is a kind of bitmap decodeRow() or decodeRle() reads.
void checkSupported(const BmpHeader& h, const std::string& name) {
  if ((h.compression == kBiRle8 && h.bits != 8) || (h.compression == kBiRle4 && h.bits != 4)) {
    throw ImageIoError(name, "BMP with RLE compression " + std::to_string(h.compression) + " and " +
                                 std::to_string(h.bits) + "-bit pixels is inconsistent: a corrupt file");
  }
  if (h.compression == kBiRle8 || h.compression == kBiRle4) return;
  const bool bits_ok = h.bits == 1 || h.bits == 4 || h.bits == 8 || h.bits == 16 || h.bits == 24 || h.bits == 32;
  if (!bits_ok) throw ImageIoError(name, "BMP bit depth " + std::to_string(h.bits) + " not supported");
  if (h.compression == kBiBitfields) {
    const bool ok16 = h.bits == 16 && h.masks[2] == 0x001F &&
                      ((h.masks[0] == 0xF800 && h.masks[1] == 0x07E0) || (h.masks[0] == 0x7C00 && h.masks[1] == 0x03E0));
    const bool ok32 = h.bits == 32 && h.masks[0] == 0x00FF0000 && h.masks[1] == 0x0000FF00 && h.masks[2] == 0x000000FF;
    if (!ok16 && !ok32) throw ImageIoError(name, "BMP with these BI_BITFIELDS colour masks not supported; save it as 24-bit");
  } else if (h.compression != kBiRgb) {
    throw ImageIoError(name, "BMP compression " + std::to_string(h.compression) + " not supported (e.g. embedded JPEG/PNG)");
  }
}

/// The palette indices of a BI_RLE8 or BI_RLE4 bitmap (rows bottom-up, as stored), w x rows,
/// from the runs of the BITMAPINFOHEADER's RLE schemes: (count, index) pairs, and escapes after
/// a 0 count: 0 end of line, 1 end of bitmap, 2 move by (dx, dy), n >= 3 n literal indices
/// padded to a 16-bit boundary. Indices outside the grid are dropped; missing data is an error.
std::vector<std::uint8_t> decodeRle(const std::uint8_t* d, std::size_t n, const BmpHeader& h, std::size_t w,
                                    std::size_t rows, const std::string& name) {
  std::vector<std::uint8_t> index(w * rows, 0);
  const bool four = h.bits == 4;
  std::size_t p = h.pixels_offset, x = 0, y = 0;
  auto put = [&](std::uint8_t v) {
    if (x < w && y < rows) index[y * w + x] = v;
    ++x;
  };
  auto need = [&](std::size_t k) {
    if (p + k > n) throw ImageIoError(name, "truncated BMP (the file ends inside its run-length encoded pixels)");
  };
  while (y < rows) {
    need(2);
    const std::uint8_t count = d[p], value = d[p + 1];
    p += 2;
    if (count > 0) {  // a run: `count` pixels of value (RLE4: its two nibbles in turn)
      for (unsigned i = 0; i < count; ++i) put(four ? static_cast<std::uint8_t>(i % 2 ? value & 15 : value >> 4) : value);
    } else if (value == 0) {  // end of line
      x = 0;
      ++y;
    } else if (value == 1) {  // end of bitmap
      break;
    } else if (value == 2) {  // delta
      need(2);
      x += d[p];
      y += d[p + 1];
      p += 2;
    } else {  // absolute mode: `value` indices, the bytes padded to an even count
      const std::size_t bytes = four ? (value + 1u) / 2u : value;
      need(bytes + (bytes & 1u));
      for (unsigned i = 0; i < value; ++i) {
        put(four ? static_cast<std::uint8_t>(i % 2 ? d[p + i / 2] & 15 : d[p + i / 2] >> 4) : d[p + i]);
      }
      p += bytes + (bytes & 1u);
    }
  }
  return index;
}

/// A whole RLE bitmap into `image` through the palette (bottom-up rows).
void decodeRleImage(const std::uint8_t* d, std::size_t n, const BmpHeader& h,
                    const std::array<std::uint8_t, 256 * 3>& palette, cv::Mat& image, const std::string& name) {
  const auto w = static_cast<std::size_t>(image.cols), rows = static_cast<std::size_t>(image.rows);
  const std::vector<std::uint8_t> index = decodeRle(d, n, h, w, rows, name);
  for (std::size_t r = 0; r < rows; ++r) {
    std::uint8_t* out = image.ptr<std::uint8_t>(static_cast<int>(rows - 1 - r));
    for (std::size_t x = 0; x < w; ++x) {
      const std::uint8_t* c = &palette[3u * index[r * w + x]];
      if (image.channels() == 1) {
        out[x] = c[0];
      } else {
        std::memcpy(out + 3 * x, c, 3);
      }
    }
  }
}

}  // namespace

namespace detail {

cv::Mat decodeBmp(const std::uint8_t* d, std::size_t n, const std::string& name) {
  const BmpHeader h = readBmpHeader(d, n, name);
  checkSupported(h, name);
  const std::int64_t rows = h.height < 0 ? -h.height : h.height;
  std::array<std::uint8_t, 256 * 3> palette{};
  const bool grey = h.bits <= 8 && readPalette(d, n, h, palette, name);
  const int channels = grey ? 1 : (h.bits == 32 && h.compression == kBiBitfields) ? 4 : 3;
  if (h.width <= 0) throw ImageIoError(name, "the BMP header says the image is " + std::to_string(h.width) + " pixels wide");
  checkImageSize(name, static_cast<std::uint64_t>(h.width), static_cast<std::uint64_t>(rows), channels, 1, n);
  if (h.compression == kBiRle8 || h.compression == kBiRle4) {
    if (h.height < 0) throw ImageIoError(name, "a run-length encoded BMP cannot be stored top-down: a corrupt file");
    if (h.pixels_offset >= n) throw ImageIoError(name, "truncated BMP (no pixel data)");
    cv::Mat image(static_cast<int>(rows), static_cast<int>(h.width), CV_8UC(channels));
    decodeRleImage(d, n, h, palette, image, name);
    return image;
  }
  // Each stored row is padded to a multiple of 4 bytes (BITMAPINFOHEADER, "biBitCount").
  const std::uint64_t stride = (static_cast<std::uint64_t>(h.width) * h.bits + 31) / 32 * 4;
  if (h.pixels_offset > n || stride * static_cast<std::uint64_t>(rows) > n - h.pixels_offset) {
    throw ImageIoError(name, "truncated BMP: " + std::to_string(rows) + " rows of " + std::to_string(stride) +
                                 " bytes do not fit the file (" + std::to_string(n) + " bytes)");
  }
  cv::Mat image(static_cast<int>(rows), static_cast<int>(h.width), CV_8UC(channels));
  for (std::int64_t r = 0; r < rows; ++r) {
    const std::int64_t y = h.height < 0 ? r : rows - 1 - r;  // bottom-up unless the height is negative
    decodeRow(d + h.pixels_offset + static_cast<std::size_t>(r) * stride, h, palette, channels,
              image.ptr<std::uint8_t>(static_cast<int>(y)));
  }
  return image;
}

}  // namespace detail

}  // namespace gantrycal::filters
