// filters/image_io.h against OpenCV's imgcodecs as the independent reference: every format,
// depth and channel count the docs promise, the real captures, and bad files.
#include <gantrycal/filters/image_io.h>

#include "test_support.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <jpeglib.h>
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;
namespace filters = gantrycal::filters;
namespace test = gantrycal::test;
using Catch::Matchers::Contains;

namespace {

/// A deterministic test image: every pixel and channel different, using the type's full range.
cv::Mat pattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  const int n = m.channels();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      for (int k = 0; k < n; ++k) {
        const unsigned v = static_cast<unsigned>(r * 7919 + c * 104729 + k * 15485863) * 2654435761u;
        std::uint8_t* p = m.ptr<std::uint8_t>(r) + (static_cast<std::size_t>(c) * n + k) * m.elemSize1();
        switch (m.depth()) {
          case CV_8U: *p = static_cast<std::uint8_t>(v >> 24); break;
          case CV_16U: *reinterpret_cast<std::uint16_t*>(p) = static_cast<std::uint16_t>(v >> 16); break;
          case CV_32F: *reinterpret_cast<float*>(p) = static_cast<float>(v >> 8) * 1e-4f - 3.0f; break;
          default: FAIL("pattern: unexpected depth");
        }
      }
    }
  }
  return m;
}

/// Same type, size and every byte.
bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

std::string describe(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " type " + std::to_string(m.type());
}

void requireSameAsOpenCv(const fs::path& file) {
  INFO(file.string());
  const cv::Mat reference = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  REQUIRE(!reference.empty());
  const cv::Mat ours = filters::readImage(file);
  INFO("ours " << describe(ours) << ", OpenCV " << describe(reference));
  CHECK(identical(ours, reference));
}

void writeBytes(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

/// The ImageIoError message readImage(file) throws ("" when it does not throw).
std::string readError(const fs::path& file) {
  try {
    filters::readImage(file);
  } catch (const filters::ImageIoError& e) {
    return e.what();
  }
  return "";
}

// ---- PNG files cv::imwrite cannot write, made with libpng (palette, low bit depth, tRNS, interlace)

struct PngSpec {
  int bit_depth, colour_type;
  bool interlace = false;
  int palette_size = 0;  // palette PNGs
  int trns = 0;          // tRNS entries (palette) or 1 (grey/RGB)
};

void pngError(png_structp png, png_const_charp) { png_longjmp(png, 1); }

bool pngWriteAll(png_structp png, png_infop info, const PngSpec& s, int w, int h, std::vector<png_bytep>& rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), s.bit_depth, s.colour_type,
               s.interlace ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_color palette[256];
  png_byte alpha[256];
  for (int i = 0; i < 256; ++i) {
    palette[i] = {static_cast<png_byte>(i * 37), static_cast<png_byte>(255 - i), static_cast<png_byte>(i * 11)};
    alpha[i] = static_cast<png_byte>(255 - 3 * i);
  }
  if (s.palette_size) png_set_PLTE(png, info, palette, s.palette_size);
  if (s.trns && s.colour_type == PNG_COLOR_TYPE_PALETTE) png_set_tRNS(png, info, alpha, s.trns, nullptr);
  png_color_16 key{0, 1, 1, 1, 1};
  if (s.trns && s.colour_type != PNG_COLOR_TYPE_PALETTE) png_set_tRNS(png, info, nullptr, 0, &key);
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, info);
  return true;
}

void writeSpecialPng(const fs::path& file, const PngSpec& s, int w, int h) {
  const int channels = s.colour_type == PNG_COLOR_TYPE_RGB ? 3 : s.colour_type == PNG_COLOR_TYPE_RGB_ALPHA ? 4
                       : s.colour_type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2 : 1;
  const std::size_t rowbytes = (static_cast<std::size_t>(w) * channels * s.bit_depth + 7) / 8;
  std::vector<std::vector<png_byte>> data(static_cast<std::size_t>(h), std::vector<png_byte>(rowbytes));
  std::vector<png_bytep> rows;
  for (int r = 0; r < h; ++r) {
    for (std::size_t i = 0; i < rowbytes; ++i) data[r][i] = static_cast<png_byte>((r * 31 + i * 17) * 2654435761u >> 24);
    if (s.palette_size) {  // indices within the palette
      const int per = 8 / s.bit_depth;
      for (std::size_t i = 0; i < rowbytes; ++i) {
        png_byte b = 0;
        for (int k = 0; k < per; ++k) b = static_cast<png_byte>((b << s.bit_depth) | ((r + i * per + k) % s.palette_size));
        data[r][i] = b;
      }
    }
    rows.push_back(data[r].data());
  }
  std::FILE* f = std::fopen(file.string().c_str(), "wb");
  REQUIRE(f);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, pngError, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  const bool ok = pngWriteAll(png, info, s, w, h, rows);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
  REQUIRE(ok);
}

// ---- BMP files written by hand (BITMAPINFOHEADER; cv::imwrite only writes 8 and 24-bit ones)

void put16(std::vector<std::uint8_t>& v, unsigned x) {
  v.push_back(static_cast<std::uint8_t>(x));
  v.push_back(static_cast<std::uint8_t>(x >> 8));
}
void put32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  put16(v, x & 0xFFFF);
  put16(v, x >> 16);
}

/// A BMP of w x h with `bits` per pixel; `palette` entries (B G R), BI_BITFIELDS `masks` when given.
std::vector<std::uint8_t> makeBmp(int w, int h, int bits, int palette, const std::vector<std::uint32_t>& masks,
                                  bool top_down = false) {
  const std::uint32_t stride = (static_cast<std::uint32_t>(w) * bits + 31) / 32 * 4;
  const std::uint32_t offset = 14 + 40 + 4 * static_cast<std::uint32_t>(masks.size() + palette);
  std::vector<std::uint8_t> v;
  v.push_back('B');
  v.push_back('M');
  put32(v, offset + stride * h);
  put32(v, 0);
  put32(v, offset);
  put32(v, 40);
  put32(v, static_cast<std::uint32_t>(w));
  put32(v, static_cast<std::uint32_t>(top_down ? -h : h));
  put16(v, 1);
  put16(v, static_cast<unsigned>(bits));
  put32(v, masks.empty() ? 0 : 3);
  put32(v, stride * h);
  put32(v, 2835);
  put32(v, 2835);
  put32(v, static_cast<std::uint32_t>(palette));
  put32(v, 0);
  for (const std::uint32_t m : masks) put32(v, m);
  for (int i = 0; i < palette; ++i) put32(v, static_cast<std::uint32_t>((i * 0x3F1D27u) & 0xFFFFFF));
  for (std::uint32_t i = 0; i < stride * h; ++i) {
    std::uint8_t b = static_cast<std::uint8_t>((i * 2654435761u) >> 24);
    if (bits == 4) b = static_cast<std::uint8_t>((((b >> 4) % palette) << 4) | ((b & 15) % palette));
    if (bits == 8 && palette) b = static_cast<std::uint8_t>(b % palette);
    v.push_back(b);
  }
  return v;
}

}  // namespace

TEST_CASE("image_io reads what cv::imwrite writes exactly as cv::imread does", "[image_io]") {
  const auto dir = test::scratchDir("image_io_opencv_written");
  struct Case {
    const char* ext;
    int type;
  };
  const Case cases[] = {
      {"png", CV_8UC1},  {"png", CV_8UC3},  {"png", CV_8UC4},  {"png", CV_16UC1}, {"png", CV_16UC3},
      {"png", CV_16UC4}, {"tiff", CV_8UC1}, {"tiff", CV_8UC3}, {"tiff", CV_8UC4}, {"tiff", CV_16UC1},
      {"tiff", CV_16UC3}, {"tiff", CV_16UC4}, {"tiff", CV_32FC1}, {"tif", CV_32FC1}, {"jpg", CV_8UC1},
      {"jpg", CV_8UC3}, {"bmp", CV_8UC1}, {"bmp", CV_8UC3}, {"bmp", CV_8UC4},
  };
  int i = 0;
  for (const Case& c : cases) {
    const cv::Mat image = pattern(37, 53, c.type);  // odd sizes: row padding
    const fs::path file = dir / ("case" + std::to_string(i++) + "." + c.ext);
    REQUIRE(cv::imwrite(file.string(), image));
    requireSameAsOpenCv(file);
  }
}

TEST_CASE("image_io writes PNG, TIFF and JPEG that cv::imread reads back as written", "[image_io]") {
  const auto dir = test::scratchDir("image_io_ours_written");
  int i = 0;
  for (const char* ext : {"png", "tiff"}) {
    for (const int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4, CV_32FC1}) {
      if (std::string(ext) == "png" && type == CV_32FC1) continue;
      const cv::Mat image = pattern(29, 41, type);
      const fs::path file = dir / ("ours" + std::to_string(i++) + "." + ext);
      filters::writeImage(file, image);
      INFO(file.string() << " type " << type);
      CHECK(identical(cv::imread(file.string(), cv::IMREAD_UNCHANGED), image));
      CHECK(identical(filters::readImage(file), image));
    }
  }
  for (const int type : {CV_8UC1, CV_8UC3}) {
    cv::Mat smooth(48, 64, type);
    for (int r = 0; r < smooth.rows; ++r) {
      for (int c = 0; c < smooth.cols * smooth.channels(); ++c) smooth.ptr<std::uint8_t>(r)[c] = static_cast<std::uint8_t>(r + c / 2);
    }
    const fs::path file = dir / ("ours" + std::to_string(i++) + ".jpg");
    filters::writeImage(file, smooth, 95);
    const cv::Mat reference = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    CHECK(identical(filters::readImage(file), reference));  // the same libjpeg-turbo decodes both
    CHECK(cv::norm(reference, smooth, cv::NORM_INF) <= 8);
    const std::vector<std::uint8_t> q10 = filters::encodeJpeg(smooth, 10), q95 = filters::encodeJpeg(smooth, 95);
    CHECK(q10.size() < q95.size());
  }
  const std::vector<std::uint8_t> png = filters::encodePng(pattern(5, 7, CV_16UC1));
  CHECK(identical(cv::imdecode(png, cv::IMREAD_UNCHANGED), pattern(5, 7, CV_16UC1)));
  CHECK(identical(filters::decodeImage(png.data(), png.size(), "bytes"), pattern(5, 7, CV_16UC1)));
}

TEST_CASE("image_io keeps the simulator's depth maps and images as written", "[image_io]") {
  // pipeline/src/simulator.cpp: NAME.depth.png (16-bit grey, 0.1 mm), NAME.tiff (float metres),
  // NAME.png (8 or 16-bit grey).
  const auto dir = test::scratchDir("image_io_simulator_files");
  cv::Mat depth16 = pattern(48, 64, CV_16UC1), depth32 = pattern(48, 64, CV_32FC1);
  depth16.at<std::uint16_t>(0, 0) = 0;
  depth32.at<float>(0, 0) = 0.0f;
  filters::writeImage(dir / "00_a.depth.png", depth16);
  filters::writeImage(dir / "00_a.tiff", depth32);
  filters::writeImage(dir / "00_a.png", pattern(48, 64, CV_8UC1));
  filters::writeImage(dir / "01_a.png", pattern(48, 64, CV_16UC1));
  CHECK(identical(filters::readImage(dir / "00_a.depth.png"), depth16));
  CHECK(identical(filters::readImage(dir / "00_a.tiff"), depth32));
  CHECK(identical(filters::readImage(dir / "00_a.png"), pattern(48, 64, CV_8UC1)));
  CHECK(identical(filters::readImage(dir / "01_a.png"), pattern(48, 64, CV_16UC1)));
  for (const char* f : {"00_a.depth.png", "00_a.tiff", "00_a.png", "01_a.png"}) requireSameAsOpenCv(dir / f);
  // The format follows the bytes, not the name.
  fs::copy_file(dir / "00_a.tiff", dir / "tiff_named.png");
  CHECK(identical(filters::readImage(dir / "tiff_named.png"), depth32));
  CHECK_THROWS_WITH(filters::writeImage(dir / "x.bmp", depth16), Contains("x.bmp") && Contains("use .png, .jpg or .tiff"));
  CHECK_THROWS_WITH(filters::writeImage(dir / "x.png", depth32), Contains("x.png") && Contains("PNG holds"));
  CHECK_THROWS_WITH(filters::writeImage(dir / "x.jpg", depth16), Contains("x.jpg") && Contains("JPEG holds"));
  CHECK(!fs::exists(dir / "x.png"));
}

TEST_CASE("image_io reads palette, low-bit, alpha, tRNS and interlaced PNG as cv::imread does", "[image_io]") {
  const auto dir = test::scratchDir("image_io_png_kinds");
  const PngSpec specs[] = {
      {8, PNG_COLOR_TYPE_PALETTE, false, 200, 0},  {4, PNG_COLOR_TYPE_PALETTE, false, 16, 0},
      {8, PNG_COLOR_TYPE_PALETTE, false, 100, 60}, {2, PNG_COLOR_TYPE_PALETTE, true, 4, 3},
      {1, PNG_COLOR_TYPE_GRAY, false, 0, 0},       {2, PNG_COLOR_TYPE_GRAY, false, 0, 0},
      {4, PNG_COLOR_TYPE_GRAY, true, 0, 0},        {8, PNG_COLOR_TYPE_GRAY, false, 0, 1},
      {8, PNG_COLOR_TYPE_GRAY_ALPHA, false, 0, 0}, {16, PNG_COLOR_TYPE_GRAY_ALPHA, false, 0, 0},
      {8, PNG_COLOR_TYPE_RGB, true, 0, 0},         {8, PNG_COLOR_TYPE_RGB, false, 0, 1},
      {16, PNG_COLOR_TYPE_RGB, true, 0, 0},        {16, PNG_COLOR_TYPE_RGB_ALPHA, false, 0, 0},
  };
  int i = 0;
  for (const PngSpec& s : specs) {
    const fs::path file = dir / ("kind" + std::to_string(i++) + ".png");
    writeSpecialPng(file, s, 23, 11);
    requireSameAsOpenCv(file);
  }
}

TEST_CASE("image_io reads 1, 4, 8, 16, 24 and 32-bit BMP as cv::imread does", "[image_io]") {
  const auto dir = test::scratchDir("image_io_bmp_kinds");
  struct Case {
    int bits, palette;
    std::vector<std::uint32_t> masks;
    bool top_down;
  };
  const Case cases[] = {
      {1, 2, {}, false},  {4, 16, {}, false}, {4, 9, {}, true},   {8, 256, {}, false},
      {8, 100, {}, false}, {16, 0, {}, false}, {16, 0, {0xF800, 0x07E0, 0x001F}, false},
      {24, 0, {}, true},  {32, 0, {}, false}, {32, 0, {0xFF0000, 0xFF00, 0xFF}, false},
  };
  int i = 0;
  for (const Case& c : cases) {
    const fs::path file = dir / ("kind" + std::to_string(i++) + ".bmp");
    writeBytes(file, makeBmp(13, 7, c.bits, c.palette, c.masks, c.top_down));
    requireSameAsOpenCv(file);
  }
  // A palette of greys gives one channel.
  std::vector<std::uint8_t> grey = makeBmp(10, 4, 8, 256, {});
  for (int k = 0; k < 256; ++k) {
    for (int b = 0; b < 3; ++b) grey[54 + 4 * k + b] = static_cast<std::uint8_t>(k);
  }
  writeBytes(dir / "grey.bmp", grey);
  requireSameAsOpenCv(dir / "grey.bmp");
  CHECK(filters::readImage(dir / "grey.bmp").type() == CV_8UC1);
}

TEST_CASE("image_io reads run-length encoded BMP as cv::imread does", "[image_io]") {
  const auto dir = test::scratchDir("image_io_bmp_rle");
  // 9 x 4 pixels, 16 colours; runs, absolute runs (odd lengths: padding), a delta, early ends of
  // line and of the bitmap. (A delta that moves down from the start of a line is left out of
  // the RLE4 case: OpenCV 4.6 places the next run one line higher than the BMP scheme says;
  // gantrycal follows the scheme.)
  const std::vector<std::uint8_t> rle8 = {3, 5, 0, 3, 1, 2, 3, 0, 3, 7, 0, 0,  // row 0: 5 5 5 | 1 2 3 | 7 7 7
                                          2, 9, 0, 2, 3, 1, 4, 4, 0, 0,         // row 1: 9 9, delta to row 2: 4 4 4 4
                                          5, 11, 0, 1};                         // row 3: 11 x 5, end of bitmap
  const std::vector<std::uint8_t> rle4 = {5, 0x12, 0, 3, 0x34, 0x50, 1, 0x77, 0, 0,  // row 0: 1 2 1 2 1 | 3 4 5 | 7
                                          2, 0x00, 4, 0xAB, 0, 0,                   // row 1: 0 0 A B A B, end of line
                                          9, 0xCD, 0, 0, 0, 1};                     // row 2: C D C D ..., end
  int k = 0;
  for (const auto* body : {&rle8, &rle4}) {
    const bool four = body == &rle4;
    std::vector<std::uint8_t> v = makeBmp(9, 4, four ? 4 : 8, 16, {});
    v.resize(14 + 40 + 16 * 4);
    v[30] = four ? 2 : 1;  // biCompression BI_RLE4 / BI_RLE8
    v.insert(v.end(), body->begin(), body->end());
    const fs::path file = dir / ("rle" + std::to_string(k++) + ".bmp");
    writeBytes(file, v);
    requireSameAsOpenCv(file);
  }
  std::vector<std::uint8_t> cut = makeBmp(9, 4, 8, 16, {});
  cut.resize(14 + 40 + 16 * 4);
  cut[30] = 1;
  cut.insert(cut.end(), {3, 5, 0, 9, 1, 2});  // absolute run of 9 that the file does not hold
  writeBytes(dir / "cut_rle.bmp", cut);
  CHECK_THAT(readError(dir / "cut_rle.bmp"), Contains("cut_rle.bmp") && Contains("truncated BMP"));
}

TEST_CASE("image_io reads a CMYK JPEG as cv::imread does", "[image_io]") {
  const auto dir = test::scratchDir("image_io_cmyk_jpeg");
  const cv::Mat cmyk = pattern(16, 24, CV_8UC4);
  jpeg_compress_struct cinfo{};
  jpeg_error_mgr err{};
  cinfo.err = jpeg_std_error(&err);
  jpeg_create_compress(&cinfo);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&cinfo, &buffer, &size);
  cinfo.image_width = 24;
  cinfo.image_height = 16;
  cinfo.input_components = 4;
  cinfo.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&cinfo);
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(cmyk.ptr<JSAMPLE>(static_cast<int>(cinfo.next_scanline)));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  writeBytes(dir / "cmyk.jpg", std::vector<std::uint8_t>(buffer, buffer + size));
  std::free(buffer);
  requireSameAsOpenCv(dir / "cmyk.jpg");
}

TEST_CASE("image_io reads the real captures as cv::imread does", "[image_io][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.bmp");
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    requireSameAsOpenCv(test::realDataDir() / "open3dv_eye_to_hand" / (std::string(name) + ".bmp"));
    requireSameAsOpenCv(test::realDataDir() / "open3dv_eye_to_hand" / (std::string(name) + ".tiff"));
  }
  CHECK(filters::readImage(test::realDataDir() / "open3dv_eye_to_hand/pos0.tiff").type() == CV_32FC1);
  CHECK(filters::readImage(test::realDataDir() / "open3dv_eye_to_hand/pos0.bmp").type() == CV_8UC3);
  GANTRYCAL_REQUIRE_REAL_DATA("charuco_images/charuco_unobscured.jpg");
  for (const auto& entry : fs::directory_iterator(test::realDataDir() / "charuco_images")) {
    if (entry.path().extension() == ".jpg") requireSameAsOpenCv(entry.path());
  }
  GANTRYCAL_REQUIRE_REAL_DATA("opencv_chessboards/left01.jpg");
  for (const auto& entry : fs::directory_iterator(test::realDataDir() / "opencv_chessboards")) {
    if (entry.path().extension() == ".jpg") requireSameAsOpenCv(entry.path());
  }
}

TEST_CASE("image_io refuses bad files with a message naming the file and what is wrong", "[image_io]") {
  const auto dir = test::scratchDir("image_io_bad_files");
  std::vector<std::uint8_t> png;
  REQUIRE(cv::imencode(".png", pattern(64, 64, CV_8UC3), png));
  SECTION("missing, empty, unknown magic") {
    CHECK_THAT(readError(dir / "nothing.png"), Contains("nothing.png") && Contains("not found"));
    writeBytes(dir / "empty.png", {});
    CHECK_THAT(readError(dir / "empty.png"), Contains("empty.png") && Contains("empty"));
    writeBytes(dir / "text.png", {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'});
    CHECK_THAT(readError(dir / "text.png"), Contains("text.png") && Contains("unknown image format"));
  }
  SECTION("TIFFs a review found: huge tiles on a 16 x 16 image, an RGB image whose strips end past the file") {
    // Kept in the fuzz corpus (test/fuzz/corpus/image_io/regressions). The tiles were allocated
    // (4 GiB zero-filled, or std::bad_alloc) before any check; the missing strips came back as
    // blank rows where cv::imread refuses the file.
    const fs::path found = test::sourceDir() / "test/fuzz/corpus/image_io/regressions";
    for (const char* name : {"tiff_tiles_64k_on_16x16.tiff.seed", "tiff_tiles_8k_on_16x16.tiff.seed",
                             "tiff_rgb_strips_past_end.tiff.seed", "tiff_rgb_strips_past_end_small.tiff.seed"}) {
      INFO(name);
      CHECK_THAT(readError(found / name), Contains(name) && Contains("TIFF"));
    }
  }
  SECTION("truncated PNG, TIFF, BMP") {
    writeBytes(dir / "cut.png", std::vector<std::uint8_t>(png.begin(), png.begin() + static_cast<long>(png.size() / 2)));
    CHECK_THAT(readError(dir / "cut.png"), Contains("cut.png") && Contains("truncated"));
    writeBytes(dir / "header_only.png", std::vector<std::uint8_t>(png.begin(), png.begin() + 20));
    CHECK_THAT(readError(dir / "header_only.png"), Contains("header_only.png") && Contains("not a readable PNG"));
    const std::vector<std::uint8_t> tiff = filters::encodeTiff(pattern(64, 64, CV_16UC1));
    writeBytes(dir / "cut.tiff", std::vector<std::uint8_t>(tiff.begin(), tiff.begin() + static_cast<long>(tiff.size() / 2)));
    CHECK_THAT(readError(dir / "cut.tiff"), Contains("cut.tiff") && Contains("TIFF"));
    std::vector<std::uint8_t> bmp = makeBmp(64, 64, 24, 0, {});
    bmp.resize(bmp.size() - 100);
    writeBytes(dir / "cut.bmp", bmp);
    CHECK_THAT(readError(dir / "cut.bmp"), Contains("cut.bmp") && Contains("truncated BMP"));
    writeBytes(dir / "stub.bmp", {'B', 'M', 0, 0});
    CHECK_THAT(readError(dir / "stub.bmp"), Contains("stub.bmp") && Contains("truncated BMP"));
  }
  SECTION("a header claiming a huge image allocates nothing") {
    std::vector<std::uint8_t> huge = png;  // IHDR at byte 8: length, "IHDR", width, height, ...; CRC after
    for (int k = 0; k < 2; ++k) {
      const std::uint32_t v = 60000;
      for (int b = 0; b < 4; ++b) huge[16 + 4 * k + b] = static_cast<std::uint8_t>(v >> (24 - 8 * b));
    }
    const uLong crc = crc32(0L, huge.data() + 12, 17);
    for (int b = 0; b < 4; ++b) huge[29 + b] = static_cast<std::uint8_t>(crc >> (24 - 8 * b));
    writeBytes(dir / "huge.png", huge);
    CHECK_THAT(readError(dir / "huge.png"), Contains("huge.png") && Contains("60000 x 60000") && Contains("corrupt"));
    std::vector<std::uint8_t> bmp = makeBmp(8, 8, 24, 0, {});
    bmp[18] = bmp[19] = bmp[22] = bmp[23] = 0xEE;  // 61166 x 61166
    writeBytes(dir / "huge.bmp", bmp);
    CHECK_THAT(readError(dir / "huge.bmp"), Contains("huge.bmp") && Contains("corrupt"));
    bmp[20] = 0x7F;  // ~2^31 wide
    writeBytes(dir / "wide.bmp", bmp);
    CHECK_THAT(readError(dir / "wide.bmp"), Contains("wide.bmp") && Contains("corrupt"));
  }
  SECTION("kinds not supported are named") {
    std::vector<std::uint8_t> rle = makeBmp(8, 8, 8, 4, {});
    rle[30] = 2;  // BI_RLE4 on 8-bit pixels
    writeBytes(dir / "rle.bmp", rle);
    CHECK_THAT(readError(dir / "rle.bmp"), Contains("rle.bmp") && Contains("inconsistent"));
    std::vector<std::uint8_t> odd = makeBmp(8, 8, 24, 0, {});
    odd[28] = 7;  // 7 bits per pixel
    writeBytes(dir / "odd.bmp", odd);
    std::vector<std::uint8_t> masks = makeBmp(8, 8, 16, 0, {0xF800, 0x07E0, 0x001F});
    masks[14] = 44;  // a 44-byte header with BI_BITFIELDS: the masks would lie past the file
    masks.resize(14 + 44 + 6);
    writeBytes(dir / "masks.bmp", masks);
    CHECK_THAT(readError(dir / "masks.bmp"), Contains("masks.bmp") && Contains("truncated BMP"));
    CHECK_THAT(readError(dir / "odd.bmp"), Contains("odd.bmp") && Contains("bit depth 7 not supported"));
  }
  SECTION("a corrupt PNG data stream") {
    std::vector<std::uint8_t> bad = png;
    bad[bad.size() / 2] ^= 0xFF;  // inside IDAT: the CRC no longer matches
    writeBytes(dir / "crc.png", bad);
    CHECK_THAT(readError(dir / "crc.png"), Contains("crc.png") && Contains("not a readable PNG"));
  }
}
