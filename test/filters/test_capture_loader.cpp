// The capture loader on real PCD files and on a corpus of broken files written here.
#include "load_error.h"
#include "test_support.h"

#include <gantrycal/filters/capture_loader.h>

#include <pcl/io/pcd_io.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;

namespace {

/// A small organized cloud 40 x 30 at ~400 mm, intensity a ramp, a few NaN points.
pcl::PointCloud<pcl::PointXYZI> makeCloud(float scale = 1.0f) {
  pcl::PointCloud<pcl::PointXYZI> cloud(40, 30);
  for (int v = 0; v < 30; ++v) {
    for (int u = 0; u < 40; ++u) {
      auto& p = cloud.at(u, v);
      p.x = scale * (u - 20) * 0.5f;
      p.y = scale * (v - 15) * 0.5f;
      p.z = scale * (400.0f + 0.01f * u);
      p.intensity = static_cast<float>(u + 40 * v);
    }
  }
  cloud.at(3, 4).x = cloud.at(3, 4).y = cloud.at(3, 4).z = std::numeric_limits<float>::quiet_NaN();
  cloud.is_dense = false;
  return cloud;
}

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

std::string readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

using test::loadError;

}  // namespace

TEST_CASE("loader reads an organized cloud in every PCD encoding, keeping it organized", "[loader]") {
  const auto dir = test::scratchDir("loader_encodings");
  const auto cloud = makeCloud();
  for (const auto& [name, mode] : std::vector<std::pair<std::string, int>>{
           {"ascii", 0}, {"binary", 1}, {"binary_compressed", 2}}) {
    const fs::path file = dir / (name + ".pcd");
    if (mode == 0) pcl::io::savePCDFileASCII(file.string(), cloud);
    if (mode == 1) pcl::io::savePCDFileBinary(file.string(), cloud);
    if (mode == 2) pcl::io::savePCDFileBinaryCompressed(file.string(), cloud);
    const filters::Capture cap = filters::loadCapture(file, {filters::CloudUnits::mm, std::nullopt});
    INFO(name);
    CHECK(cap.pcd_data == name);
    REQUIRE(cap.width() == 40);
    REQUIRE(cap.height() == 30);
    CHECK(cap.cloud->isOrganized());
    CHECK(cap.valid_points == 40 * 30 - 1);
    CHECK(std::isnan(cap.cloud->at(3, 4).z));
    CHECK(cap.cloud->at(10, 20).x == Approx(cloud.at(10, 20).x));
    CHECK(cap.cloud->at(10, 20).z == Approx(cloud.at(10, 20).z));
    CHECK(cap.image_source == filters::ImageSource::pcd_intensity);
    REQUIRE(cap.image.type() == CV_32FC1);
    CHECK(cap.image.at<float>(20, 10) == Approx(10 + 40 * 20));
    CHECK(cap.image.at<float>(4, 3) == Approx(3 + 40 * 4));  // an invalid point keeps its pixel
    CHECK(cap.depth_min_mm == Approx(400.0).margin(1e-3));
    CHECK(cap.depth_max_mm == Approx(400.39).margin(1e-3));
    CHECK(cap.warnings.empty());
  }
}

TEST_CASE("loader decides units automatically and scales metres to millimetres", "[loader]") {
  const auto dir = test::scratchDir("loader_units");
  pcl::io::savePCDFileBinary((dir / "m.pcd").string(), makeCloud(0.001f));
  pcl::io::savePCDFileBinary((dir / "mm.pcd").string(), makeCloud(1.0f));

  const filters::Capture in_m = filters::loadCapture(dir / "m.pcd");
  CHECK(in_m.units == filters::CloudUnits::m);
  CHECK(in_m.units_decided_automatically);
  CHECK(in_m.cloud->at(10, 20).z == Approx(400.1).margin(1e-3));  // in mm now

  const filters::Capture in_mm = filters::loadCapture(dir / "mm.pcd");
  CHECK(in_mm.units == filters::CloudUnits::mm);
  CHECK(in_mm.cloud->at(10, 20).z == Approx(400.1).margin(1e-3));

  SECTION("an explicit unit that contradicts the data is kept, with a warning saying what to set") {
    const filters::Capture forced = filters::loadCapture(dir / "m.pcd", {filters::CloudUnits::mm, std::nullopt});
    CHECK(forced.units == filters::CloudUnits::mm);
    CHECK_FALSE(forced.units_decided_automatically);
    CHECK(forced.cloud->at(10, 20).z == Approx(0.4001).margin(1e-6));
    REQUIRE(forced.warnings.size() == 1);
    CHECK_THAT(forced.warnings[0], Contains("looks like metres") && Contains("cloud_units: m"));
  }
}

TEST_CASE("loader reads rgb and rgba fields as a BGR image", "[loader]") {
  const auto dir = test::scratchDir("loader_rgb");
  pcl::PointCloud<pcl::PointXYZRGB> rgb(8, 6);
  pcl::PointCloud<pcl::PointXYZRGBA> rgba(8, 6);
  for (int i = 0; i < 48; ++i) {
    rgb[i].x = rgba[i].x = 1;
    rgb[i].y = rgba[i].y = 2;
    rgb[i].z = rgba[i].z = 300;
    rgb[i].r = rgba[i].r = static_cast<std::uint8_t>(i);
    rgb[i].g = rgba[i].g = 100;
    rgb[i].b = rgba[i].b = 200;
    rgba[i].a = 7;
  }
  pcl::io::savePCDFileBinaryCompressed((dir / "rgb.pcd").string(), rgb);
  pcl::io::savePCDFileASCII((dir / "rgba.pcd").string(), rgba);
  const filters::Capture a = filters::loadCapture(dir / "rgb.pcd");
  const filters::Capture b = filters::loadCapture(dir / "rgba.pcd");
  CHECK(a.image_source == filters::ImageSource::pcd_rgb);
  CHECK(b.image_source == filters::ImageSource::pcd_rgba);
  for (const filters::Capture* c : {&a, &b}) {
    REQUIRE(c->image.type() == CV_8UC3);
    const auto px = c->image.at<cv::Vec3b>(2, 5);  // point 21
    CHECK(px[0] == 200);
    CHECK(px[1] == 100);
    CHECK(px[2] == 21);
  }
}

TEST_CASE("loader reads uint8 and uint16 intensity fields", "[loader]") {
  const auto dir = test::scratchDir("loader_intensity_types");
  for (const auto& [type, size, cvtype] : std::vector<std::tuple<char, int, int>>{{'U', 1, CV_8UC1}, {'U', 2, CV_16UC1}}) {
    std::string text = "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 " + std::to_string(size) + "\nTYPE F F F " +
                       type + "\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 2\nPOINTS 6\nDATA ascii\n";
    for (int i = 0; i < 6; ++i) text += "1 2 500 " + std::to_string(i * 40) + "\n";
    const fs::path file = dir / ("i" + std::to_string(size) + ".pcd");
    writeText(file, text);
    const filters::Capture c = filters::loadCapture(file);
    REQUIRE(c.image.type() == cvtype);
    if (size == 1) CHECK(c.image.at<std::uint8_t>(1, 2) == 200);
    if (size == 2) CHECK(c.image.at<std::uint16_t>(1, 2) == 200);
  }
}

TEST_CASE("loader takes a separate pixel-aligned image, 8 or 16 bit, grey or colour", "[loader]") {
  const auto dir = test::scratchDir("loader_image");
  pcl::PointCloud<pcl::PointXYZ> xyz(40, 30);
  for (auto& p : xyz) p = pcl::PointXYZ(1, 2, 400);
  pcl::io::savePCDFileBinary((dir / "xyz.pcd").string(), xyz);

  cv::Mat grey16(30, 40, CV_16UC1, cv::Scalar(40000));
  cv::imwrite((dir / "grey16.png").string(), grey16);
  cv::Mat colour8(30, 40, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::imwrite((dir / "colour8.tiff").string(), colour8);

  const filters::Capture a = filters::loadCapture(dir / "xyz.pcd", {filters::CloudUnits::automatic, dir / "grey16.png"});
  CHECK(a.image_source == filters::ImageSource::image_file);
  REQUIRE(a.image.type() == CV_16UC1);
  CHECK(a.image.at<std::uint16_t>(5, 5) == 40000);
  CHECK(a.image_description == "image 16-bit grey");

  const filters::Capture b = filters::loadCapture(dir / "xyz.pcd", {filters::CloudUnits::automatic, dir / "colour8.tiff"});
  REQUIRE(b.image.type() == CV_8UC3);
  CHECK(b.image_description == "image 8-bit colour");

  SECTION("an image overrides the PCD's own intensity") {
    pcl::io::savePCDFileBinary((dir / "xyzi.pcd").string(), makeCloud());
    const filters::Capture c = filters::loadCapture(dir / "xyzi.pcd", {filters::CloudUnits::automatic, dir / "grey16.png"});
    CHECK(c.image_source == filters::ImageSource::image_file);
  }
}

namespace {

/// A good cloud written binary, binary_compressed and ascii in a scratch folder, to break.
struct BrokenFiles {
  explicit BrokenFiles(const std::string& scratch) : dir(test::scratchDir(scratch)), cloud(makeCloud()) {
    pcl::io::savePCDFileBinary((dir / "good_binary.pcd").string(), cloud);
    pcl::io::savePCDFileBinaryCompressed((dir / "good_compressed.pcd").string(), cloud);
    pcl::io::savePCDFileASCII((dir / "good_ascii.pcd").string(), cloud);
    binary = readBytes(dir / "good_binary.pcd");
    compressed = readBytes(dir / "good_compressed.pcd");
    ascii = readBytes(dir / "good_ascii.pcd");
    header = binary.substr(0, binary.find("DATA binary\n") + 12);
  }
  /// `bytes` written as `name` is refused with a message naming the file and holding `words`.
  void check(const std::string& name, const std::string& bytes, const std::string& words,
             const filters::CaptureLoadOptions& options = {}) const {
    const fs::path file = dir / name;
    writeText(file, bytes);
    const std::string msg = loadError(file, options);
    INFO(name << ": " << msg);
    CHECK_THAT(msg, Contains(file.string()) && Contains(words));
  }
  fs::path dir;
  pcl::PointCloud<pcl::PointXYZI> cloud;
  std::string binary, compressed, ascii, header;
};

}  // namespace

TEST_CASE("loader rejects broken files and headers with a message naming the file and what to do",
          "[loader][errors]") {
  const BrokenFiles f("loader_broken");
  const auto& [dir, cloud, binary, compressed, ascii, header] = f;
  const auto check = [&f](auto&&... args) { f.check(args...); };

  SECTION("missing and empty") {
    CHECK_THAT(loadError(dir / "nope.pcd"), Contains("nope.pcd") && Contains("not found"));
    check("empty.pcd", "", "empty");
  }
  SECTION("not a PCD") {
    check("png.pcd", "\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "not a PCD");
    check("text.pcd", "hello world\nthis is not a cloud\n", "not a PCD");
  }
  SECTION("truncated") {
    check("truncated_binary.pcd", binary.substr(0, binary.size() / 2), "truncated");
    check("truncated_compressed.pcd", compressed.substr(0, compressed.size() - 100), "truncated");
    check("truncated_ascii.pcd", ascii.substr(0, ascii.size() / 3), "truncated");
  }
  SECTION("corrupt compressed data") {
    std::string bad = compressed;
    for (std::size_t i = bad.size() - 200; i < bad.size(); ++i) bad[i] = static_cast<char>(0xff);
    check("garbled_compressed.pcd", bad, "corrupt");
  }
  SECTION("header fields that disagree") {
    std::string bad = binary;
    bad.replace(bad.find("SIZE 4 4 4 4"), 12, "SIZE 4 4 4");
    check("size_count.pcd", bad, "SIZE has 3");
    bad = binary;
    bad.replace(bad.find("TYPE F F F F"), 12, "TYPE F F F Q");
    check("bad_type.pcd", bad, "TYPE Q");
    bad = binary;
    bad.replace(bad.find("SIZE 4 4 4 4"), 12, "SIZE 4 4 4 3");
    check("bad_size.pcd", bad, "SIZE 3");
  }
  SECTION("WIDTH x HEIGHT not matching POINTS") {
    std::string bad = binary;
    bad.replace(bad.find("POINTS 1200"), 11, "POINTS 1100");
    check("points.pcd", bad, "does not match POINTS 1100");
  }
  SECTION("a header claiming gigabytes is refused before allocating") {
    std::string bad = binary;
    bad.replace(bad.find("WIDTH 40"), 8, "WIDTH 400000");
    bad.replace(bad.find("HEIGHT 30"), 9, "HEIGHT 300000");
    bad.replace(bad.find("POINTS 1200"), 11, "POINTS 120000000000");
    check("gigabytes.pcd", bad, "truncated");
    std::string bad_c = compressed;
    bad_c.replace(bad_c.find("WIDTH 40"), 8, "WIDTH 400000");
    bad_c.replace(bad_c.find("HEIGHT 30"), 9, "HEIGHT 300000");
    bad_c.replace(bad_c.find("POINTS 1200"), 11, "POINTS 120000000000");
    check("gigabytes_compressed.pcd", bad_c, "corrupt");
  }
}

TEST_CASE("loader rejects clouds it cannot use and broken data with a message naming the file and what to do",
          "[loader][errors]") {
  const BrokenFiles f("loader_broken_data");
  const auto& [dir, cloud, binary, compressed, ascii, header] = f;
  const auto check = [&f](auto&&... args) { f.check(args...); };
  SECTION("HEIGHT 1: not organized, with the hint that the grid is needed") {
    pcl::PointCloud<pcl::PointXYZI> flat = cloud;
    flat.width = 1200;
    flat.height = 1;
    pcl::io::savePCDFileBinary((dir / "flat.pcd").string(), flat);
    const std::string msg = loadError(dir / "flat.pcd");
    CHECK_THAT(msg, Contains("flat.pcd") && Contains("not organized") && Contains("HEIGHT"));
  }
  SECTION("all points invalid") {
    pcl::PointCloud<pcl::PointXYZI> nan = cloud;
    for (auto& p : nan) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    pcl::io::savePCDFileBinary((dir / "nan.pcd").string(), nan);
    CHECK_THAT(loadError(dir / "nan.pcd"), Contains("nan.pcd") && Contains("all 1200 points are invalid"));
  }
  SECTION("infinities in xyz are invalid points, and said") {
    pcl::PointCloud<pcl::PointXYZI> inf = cloud;
    inf.at(5, 5).z = std::numeric_limits<float>::infinity();
    pcl::io::savePCDFileBinary((dir / "inf.pcd").string(), inf);
    const filters::Capture c = filters::loadCapture(dir / "inf.pcd");
    CHECK(std::isnan(c.cloud->at(5, 5).z));
    CHECK(c.valid_points == 1200 - 2);
    REQUIRE(c.warnings.size() == 1);
    CHECK_THAT(c.warnings[0], Contains("infinite"));
  }
  SECTION("no colour field and no image") {
    pcl::PointCloud<pcl::PointXYZ> xyz(4, 3);
    for (auto& p : xyz) p = pcl::PointXYZ(1, 2, 400);
    pcl::io::savePCDFileBinary((dir / "xyz.pcd").string(), xyz);
    CHECK_THAT(loadError(dir / "xyz.pcd"), Contains("xyz.pcd") && Contains("no rgb, rgba or intensity") &&
                                              Contains("image:"));
  }
  SECTION("image of another size, and an unreadable image") {
    cv::imwrite((dir / "small.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
    const std::string msg = loadError(dir / "good_binary.pcd", {filters::CloudUnits::automatic, dir / "small.png"});
    CHECK_THAT(msg, Contains("small.png") && Contains("10 x 10") && Contains("40 x 30") && Contains("pixel-aligned"));
    writeText(dir / "junk.png", "not an image");
    CHECK_THAT(loadError(dir / "good_binary.pcd", {filters::CloudUnits::automatic, dir / "junk.png"}),
               Contains("junk.png") && Contains("not a readable image"));
    CHECK_THAT(loadError(dir / "good_binary.pcd", {filters::CloudUnits::automatic, dir / "missing.png"}),
               Contains("missing.png") && Contains("not found"));
  }
  SECTION("a file cut inside its header") {
    check("cut_header.pcd", header.substr(0, 120), "no DATA line");
  }
  SECTION("malformed ascii data: named by line, never read out of bounds") {
    // The fuzzer's first finding (test/fuzz/corpus/capture_loader/regressions): a valid header
    // followed by lines that are not points made PCL 1.13's reader read out of bounds.
    const std::string ascii_header = ascii.substr(0, ascii.find("DATA ascii\n") + 11);
    const std::string body = ascii.substr(ascii_header.size());
    check("junk_line.pcd", ascii_header + std::string("COLUMNS\0\0\0 0\n", 13) + body, "data line 1");
    check("short_line.pcd", ascii_header + "1 2\n" + body, "has 2 values but the header's fields need 4");
    check("bad_number.pcd", ascii_header + "1 2 4x0 7\n" + body, "'4x0' is not a float value for field 'z'");
    check("extra_lines.pcd", ascii + "1 2 3 4\n", "beyond the 1200 points");
    std::string blank_lines = ascii_header + "\n\n" + body;
    writeText(dir / "blank_lines.pcd", blank_lines);
    CHECK(filters::loadCapture(dir / "blank_lines.pcd").valid_points == 1200 - 1);  // blank lines are allowed, as in PCL
  }
  SECTION("binary_compressed block that does not unpack to its announced size") {
    std::string bad = compressed;
    const std::size_t data = bad.find("DATA binary_compressed\n") + 23;
    std::uint32_t packed = 0;
    std::memcpy(&packed, bad.data() + data, 4);
    packed -= 7;  // the block is cut short inside a valid-looking file
    std::memcpy(bad.data() + data, &packed, 4);
    check("short_block.pcd", bad, "does not unpack");
  }
}

TEST_CASE("loader on PCL's real organized test clouds (rgba, packed-float rgb, binary_compressed)", "[loader][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("pcl_test/office1.pcd");
  const fs::path dir = test::realDataDir() / "pcl_test";
  struct Case { const char* file; filters::ImageSource source; };
  for (const Case& c : {Case{"office1.pcd", filters::ImageSource::pcd_rgb}, Case{"five_people.pcd", filters::ImageSource::pcd_rgba},
                        Case{"table_scene_mug_stereo_textured.pcd", filters::ImageSource::pcd_rgba},
                        Case{"milk_cartoon_all_small_clorox.pcd", filters::ImageSource::pcd_rgba},
                        Case{"grabber_frame_20121214T142255.814212.pcd", filters::ImageSource::pcd_rgba}}) {
    INFO(c.file);
    const filters::Capture cap = filters::loadCapture(dir / c.file);
    CHECK(cap.pcd_data == "binary_compressed");
    CHECK(cap.width() == 640);
    CHECK(cap.height() == 480);
    CHECK(cap.units == filters::CloudUnits::m);  // Kinect / stereo clouds are in metres
    CHECK(cap.units_decided_automatically);
    CHECK(cap.image_source == c.source);
    REQUIRE(cap.image.type() == CV_8UC3);
    CHECK(cap.validRatio() > 0.3);
    CHECK(cap.validRatio() < 1.0);
    CHECK(cap.depth_min_mm > 100.0);
    CHECK(cap.depth_max_mm < 20000.0);
    // The image is colour, not a constant.
    cv::Scalar mean, stddev;
    cv::meanStdDev(cap.image, mean, stddev);
    CHECK(stddev[0] > 5.0);
  }
}

TEST_CASE("loader keeps the colour of NaN points (the image has no holes where the cloud has)", "[loader][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("pcl_test/table_scene_mug_stereo_textured.pcd");
  const filters::Capture cap = filters::loadCapture(test::realDataDir() / "pcl_test/table_scene_mug_stereo_textured.pcd");
  std::size_t nan_points = 0, nan_with_colour = 0;
  for (int v = 0; v < static_cast<int>(cap.height()); ++v) {
    for (int u = 0; u < static_cast<int>(cap.width()); ++u) {
      if (!std::isnan(cap.cloud->at(u, v).z)) continue;
      ++nan_points;
      const auto px = cap.image.at<cv::Vec3b>(v, u);
      if (px[0] + px[1] + px[2] > 0) ++nan_with_colour;
    }
  }
  REQUIRE(nan_points > 1000);
  CHECK(nan_with_colour > nan_points / 2);
}

TEST_CASE("loader on the real structured-light captures with a separate BMP image", "[loader][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  const fs::path dir = test::realDataDir() / "open3dv_eye_to_hand";
  for (int i = 0; i < 3; ++i) {
    const fs::path pcd = dir / ("pos" + std::to_string(i) + ".pcd");
    const fs::path bmp = dir / ("pos" + std::to_string(i) + ".bmp");
    INFO(pcd);
    const filters::Capture cap = filters::loadCapture(pcd, {filters::CloudUnits::automatic, bmp});
    CHECK(cap.width() == 1022);
    CHECK(cap.height() == 768);
    CHECK(cap.units == filters::CloudUnits::mm);
    CHECK(cap.image_source == filters::ImageSource::image_file);
    CHECK(cap.image.cols == 1022);
    CHECK(cap.image.rows == 768);
    // 58-64 % holes (README).
    CHECK(cap.validRatio() > 0.30);
    CHECK(cap.validRatio() < 0.45);
    CHECK(cap.depth_min_mm > 200.0);
    CHECK(cap.depth_max_mm < 3000.0);
    // Without the BMP its rgb field (uint32) is used.
    const filters::Capture own = filters::loadCapture(pcd);
    CHECK(own.image_source == filters::ImageSource::pcd_rgb);
    CHECK(own.image_description == "rgb (packed uint32)");
  }
}

TEST_CASE("loader: the real captures' clouds agree with their float depth TIFFs (z = depth x 1000)", "[loader][real]") {
  // posN.tiff is the sensor's own float32 depth in metres (holes 0); posN.pcd was made from it
  // (data README). The decoded cloud must give the same z at every pixel and the same holes.
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.tiff");
  const fs::path dir = test::realDataDir() / "open3dv_eye_to_hand";
  for (int i = 0; i < 3; ++i) {
    const std::string stem = "pos" + std::to_string(i);
    INFO(stem);
    const filters::Capture cap = filters::loadCapture(dir / (stem + ".pcd"), {filters::CloudUnits::mm, dir / (stem + ".bmp")});
    const cv::Mat depth = cv::imread((dir / (stem + ".tiff")).string(), cv::IMREAD_UNCHANGED);
    REQUIRE(depth.type() == CV_32FC1);
    REQUIRE(depth.cols == static_cast<int>(cap.width()));
    REQUIRE(depth.rows == static_cast<int>(cap.height()));
    std::size_t holes_agree = 0, compared = 0;
    double worst_mm = 0.0;
    for (int v = 0; v < depth.rows; ++v) {
      for (int u = 0; u < depth.cols; ++u) {
        const float d = depth.at<float>(v, u);
        const float z = cap.cloud->at(u, v).z;
        const bool hole = !(d > 0.0f) || !std::isfinite(d);
        if (hole) {
          holes_agree += std::isnan(z) ? 1 : 0;
          continue;
        }
        ++compared;
        worst_mm = std::max(worst_mm, std::abs(static_cast<double>(z) - 1000.0 * d));
      }
    }
    const std::size_t holes = depth.total() - compared;
    CHECK(holes_agree == holes);
    CHECK(compared == cap.valid_points);
    CHECK(worst_mm < 1e-3);  // float rounding of mm values ~ 1000 mm
  }
}
