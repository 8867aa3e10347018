// gantrycal's own PCD writer and LZF codec (issue 17: no pcl_io in the tool), and the loader's
// one pass (units decided from a sample, each point constructed once, already in mm).
#include "test_support.h"

#include "../../filters/src/lzf.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/depth_map.h>
#include <gantrycal/filters/pcd_writer.h>

#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;
namespace gd = gantrycal::filters::detail;

namespace {

std::vector<std::uint8_t> roundTrip(const std::vector<std::uint8_t>& in, std::size_t* compressed_size = nullptr) {
  std::vector<std::uint8_t> packed(gd::lzfCompressBound(in.size()));
  const std::size_t c = gd::lzfCompress(in.data(), in.size(), packed.data(), packed.size());
  if (compressed_size) *compressed_size = c;
  std::vector<std::uint8_t> out(in.size() + 1);
  const std::size_t d = gd::lzfDecompress(packed.data(), c, out.data(), in.size());
  out.resize(d);
  return out;
}

template <typename PointT>
pcl::PointCloud<PointT> testCloud(std::uint32_t w, std::uint32_t h) {
  pcl::PointCloud<PointT> cloud(w, h);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> noise(-0.25f, 0.25f);
  for (std::uint32_t v = 0; v < h; ++v) {
    for (std::uint32_t u = 0; u < w; ++u) {
      auto& p = cloud.at(u, v);
      p.x = (static_cast<float>(u) - 20.0f) * 0.5f + noise(rng);
      p.y = (static_cast<float>(v) - 15.0f) * 0.5f + noise(rng);
      p.z = 400.0f + 0.013f * static_cast<float>(u) + noise(rng);
      if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) p.intensity = static_cast<float>(u * 7 + v);
      if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB> || std::is_same_v<PointT, pcl::PointXYZRGBA>) {
        p.r = static_cast<std::uint8_t>(u * 5);
        p.g = static_cast<std::uint8_t>(v * 3);
        p.b = static_cast<std::uint8_t>(u + v);
        p.a = 255;
      }
    }
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.at(3, 4).x = cloud.at(3, 4).y = cloud.at(3, 4).z = nan;
  cloud.at(0, 0).x = cloud.at(0, 0).y = cloud.at(0, 0).z = nan;
  cloud.is_dense = false;
  return cloud;
}

bool sameFloat(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

template <typename PointT>
void checkSame(const pcl::PointCloud<PointT>& a, const pcl::PointCloud<PointT>& b) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    bool same = sameFloat(a[i].x, b[i].x) && sameFloat(a[i].y, b[i].y) && sameFloat(a[i].z, b[i].z);
    if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) same = same && a[i].intensity == b[i].intensity;
    if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) same = same && a[i].r == b[i].r && a[i].g == b[i].g && a[i].b == b[i].b;
    if constexpr (std::is_same_v<PointT, pcl::PointXYZRGBA>) same = same && a[i].rgba == b[i].rgba;
    differ += same ? 0 : 1;
  }
  CHECK(differ == 0);
}

template <typename PointT>
void writeAndReadBack(const std::string& type_name) {
  const auto dir = test::scratchDir("pcd_writer_" + type_name);
  const auto cloud = testCloud<PointT>(40, 30);
  for (const auto& [name, format] : std::vector<std::pair<std::string, filters::PcdDataFormat>>{
           {"ascii", filters::PcdDataFormat::ascii},
           {"binary", filters::PcdDataFormat::binary},
           {"binary_compressed", filters::PcdDataFormat::binary_compressed}}) {
    INFO(type_name << " " << name);
    const fs::path file = dir / (name + ".pcd");
    filters::savePcd(file, cloud, format);
    // PCL reads it as it reads its own files: every value bit for bit (ascii too: shortest
    // round-trip text).
    pcl::PointCloud<PointT> by_pcl;
    REQUIRE(pcl::io::loadPCDFile(file.string(), by_pcl) == 0);
    checkSame(cloud, by_pcl);
    // And so does gantrycal's loader.
    filters::CaptureLoadOptions options{filters::CloudUnits::mm, std::nullopt};
    options.geometry_only = std::is_same_v<PointT, pcl::PointXYZ>;
    const filters::Capture c = filters::loadCapture(file, options);
    CHECK(c.pcd_data == name);
    CHECK(c.valid_points == 40 * 30 - 2);
    CHECK(c.cloud->at(10, 20).z == cloud.at(10, 20).z);
    CHECK(std::isnan(c.cloud->at(3, 4).z));
    if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB> || std::is_same_v<PointT, pcl::PointXYZRGBA>) {
      REQUIRE(c.image.type() == CV_8UC3);
      const auto bgr = c.image.at<cv::Vec3b>(20, 10);
      CHECK(bgr == cv::Vec3b(cloud.at(10, 20).b, cloud.at(10, 20).g, cloud.at(10, 20).r));
    }
    if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) {
      REQUIRE(c.image.type() == CV_32FC1);
      CHECK(c.image.at<float>(20, 10) == cloud.at(10, 20).intensity);
    }
  }
}

std::string firstLines(const fs::path& file, int n) {
  std::ifstream in(file, std::ios::binary);
  std::string out, line;
  for (int i = 0; i < n && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

}  // namespace

TEST_CASE("lzf: what is compressed unpacks to the same bytes, repetitive data shrinks", "[lzf]") {
  std::mt19937 rng(11);
  std::vector<std::vector<std::uint8_t>> inputs;
  inputs.push_back({7});
  inputs.push_back({1, 2});
  inputs.push_back({1, 2, 3});
  inputs.push_back(std::vector<std::uint8_t>(100000, 0));  // one long run: back references overlapping themselves
  std::vector<std::uint8_t> random(70000);
  for (auto& b : random) b = static_cast<std::uint8_t>(rng());
  inputs.push_back(random);  // incompressible: literals only
  std::vector<std::uint8_t> pattern(50000);
  for (std::size_t i = 0; i < pattern.size(); ++i) pattern[i] = static_cast<std::uint8_t>((i % 37) * 3 + (i / 5000));
  inputs.push_back(pattern);
  std::vector<std::uint8_t> mixed(90000);
  for (std::size_t i = 0; i < mixed.size(); ++i) mixed[i] = (i / 300) % 2 ? static_cast<std::uint8_t>(rng() % 4) : 0;
  inputs.push_back(mixed);
  for (const auto& in : inputs) {
    INFO(in.size() << " bytes");
    std::size_t c = 0;
    CHECK(roundTrip(in, &c) == in);
    CHECK(c <= gd::lzfCompressBound(in.size()));
  }
  std::size_t zeros = 0;
  roundTrip(inputs[3], &zeros);
  CHECK(zeros < inputs[3].size() / 50);
  // Too little room is refused, not overrun.
  std::vector<std::uint8_t> small(10);
  CHECK(gd::lzfCompress(random.data(), random.size(), small.data(), small.size()) == 0);
  CHECK(gd::lzfCompress(random.data(), 0, small.data(), small.size()) == 0);
}

TEST_CASE("lzf: a corrupt stream is refused without reading or writing outside the buffers", "[lzf]") {
  std::vector<std::uint8_t> out(16);
  const std::uint8_t literal_beyond_input[] = {5, 'a', 'b'};  // 6 literals announced, 2 there
  CHECK(gd::lzfDecompress(literal_beyond_input, sizeof literal_beyond_input, out.data(), out.size()) == 0);
  const std::uint8_t reference_before_start[] = {0, 'a', 0x20, 0x05};  // 1 literal, then back 6
  CHECK(gd::lzfDecompress(reference_before_start, sizeof reference_before_start, out.data(), out.size()) == 0);
  const std::uint8_t reference_cut[] = {0, 'a', 0xe0};  // a long reference without its bytes
  CHECK(gd::lzfDecompress(reference_cut, sizeof reference_cut, out.data(), out.size()) == 0);
  const std::uint8_t beyond_output[] = {0, 'a', 0xe0, 0x40, 0x00};  // 1 + (7 + 64 + 2) bytes > 16
  CHECK(gd::lzfDecompress(beyond_output, sizeof beyond_output, out.data(), out.size()) == 0);
  const std::uint8_t fine[] = {0, 'a', 0x40, 0x00};  // 'a' then 4 more copies of it
  REQUIRE(gd::lzfDecompress(fine, sizeof fine, out.data(), out.size()) == 5);
  CHECK(std::string(out.begin(), out.begin() + 5) == "aaaaa");
}

TEST_CASE("pcd writer: every encoding of every point type reads back bit for bit in PCL and in the loader",
          "[pcd_writer]") {
  writeAndReadBack<pcl::PointXYZ>("xyz");
  writeAndReadBack<pcl::PointXYZI>("xyzi");
  writeAndReadBack<pcl::PointXYZRGB>("xyzrgb");
  writeAndReadBack<pcl::PointXYZRGBA>("xyzrgba");
}

TEST_CASE("pcd writer: the header is laid out as PCL lays it out, rgb typed U", "[pcd_writer]") {
  const auto dir = test::scratchDir("pcd_writer_header");
  filters::savePcd(dir / "c.pcd", testCloud<pcl::PointXYZRGB>(40, 30), filters::PcdDataFormat::binary_compressed);
  CHECK(firstLines(dir / "c.pcd", 11) ==
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\n"
        "COUNT 1 1 1 1\nWIDTH 40\nHEIGHT 30\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1200\nDATA binary_compressed\n");
  const auto header = filters::readPcdHeader(dir / "c.pcd");
  CHECK(header.points == 1200);
}

TEST_CASE("pcd writer: a file that cannot be written, or a cloud whose grid is not its size, is refused by name",
          "[pcd_writer]") {
  const auto dir = test::scratchDir("pcd_writer_errors");
  const auto cloud = testCloud<pcl::PointXYZ>(40, 30);
  try {
    filters::savePcd(dir / "no_such_folder" / "c.pcd", cloud, filters::PcdDataFormat::binary);
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Contains("no_such_folder/c.pcd") && Contains("cannot write"));
  }
  CHECK_FALSE(fs::exists(dir / "no_such_folder"));
  auto broken = cloud;
  broken.width = 41;
  try {
    filters::savePcd(dir / "broken.pcd", broken, filters::PcdDataFormat::ascii);
    FAIL("no error");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Contains("broken.pcd") && Contains("41 x 30") && Contains("1200"));
  }
  CHECK_FALSE(fs::exists(dir / "broken.pcd"));
  // A refused write leaves the file that was there (a temporary file is renamed over it on success only).
  filters::savePcd(dir / "kept.pcd", cloud, filters::PcdDataFormat::binary);
  CHECK_THROWS(filters::savePcd(dir / "kept.pcd", broken, filters::PcdDataFormat::binary));
  CHECK(filters::readPcdHeader(dir / "kept.pcd").width == 40);
}

TEST_CASE("loader one pass: a cloud in metres is in mm as each point is built, its unit decided from a sample",
          "[loader][one_pass]") {
  const auto dir = test::scratchDir("loader_one_pass");
  // 512 x 512 at ~0.4 m, most points holes (0 0 0) so the sample of 64 Ki points finds few valid
  // ones and the loader reads them all.
  pcl::PointCloud<pcl::PointXYZ> sparse(512, 512);
  for (auto& p : sparse.points) p.x = p.y = p.z = 0.0f;
  std::size_t valid = 0;
  for (std::uint32_t v = 100; v < 110; ++v) {
    for (std::uint32_t u = 201; u < 231; ++u) {
      sparse.at(u, v) = pcl::PointXYZ(0.001f * static_cast<float>(u), -0.002f * static_cast<float>(v), 0.4f + 1e-4f * static_cast<float>(u));
      ++valid;
    }
  }
  filters::savePcd(dir / "sparse_m.pcd", sparse, filters::PcdDataFormat::binary);
  filters::CaptureLoadOptions options;
  options.geometry_only = true;
  const filters::Capture c = filters::loadCapture(dir / "sparse_m.pcd", options);
  CHECK(c.units == filters::CloudUnits::m);
  CHECK(c.valid_points == valid);
  CHECK(c.median_range_in_file == Approx(0.517).margin(0.01));
  // Scaled as float(x) * 1000, the way a cloud in metres was scaled after loading before.
  CHECK(c.cloud->at(210, 105).x == static_cast<float>(0.001f * 210.0f) * 1000.0f);
  CHECK(c.cloud->at(210, 105).z == (0.4f + 1e-4f * 210.0f) * 1000.0f);
  CHECK(std::isnan(c.cloud->at(0, 0).x));
  CHECK(c.cloud->width == 512);
  CHECK(c.cloud->height == 512);
  CHECK(c.cloud->size() == 512u * 512u);
  CHECK(c.depth_min_mm == Approx(420.1f));
  CHECK(c.depth_max_mm == Approx(423.0f));

  // Nothing valid at all: said before a cloud is built.
  pcl::PointCloud<pcl::PointXYZ> empty(64, 64);
  for (auto& p : empty.points) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  filters::savePcd(dir / "empty.pcd", empty, filters::PcdDataFormat::binary);
  CHECK_THROWS_WITH(filters::loadCapture(dir / "empty.pcd", options),
                    Contains("empty.pcd") && Contains("all 4096 points are invalid"));
}

TEST_CASE("depth back-projection gives the same cloud fresh and reused", "[depth][one_pass]") {
  cv::Mat depth(48, 64, CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = (u + v) % 9 == 0 ? 0.0f : 0.4f + 0.001f * static_cast<float>(u);
  }
  filters::DepthIntrinsics k;
  k.fx = k.fy = 80;
  k.cx = 31.5;
  k.cy = 23.5;
  const filters::DepthBackProjector projector(k, depth.cols, depth.rows);
  pcl::PointCloud<pcl::PointXYZ> fresh, reused(64, 48);
  pcl::PointCloud<pcl::PointXYZ> smaller(3, 2);  // another size: rebuilt
  const std::size_t valid = projector.project(depth, 1000.0, fresh);
  CHECK(projector.project(depth, 1000.0, reused) == valid);
  CHECK(projector.project(depth, 1000.0, smaller) == valid);
  checkSame(fresh, reused);
  checkSame(fresh, smaller);
  CHECK(fresh.size() == 64u * 48u);
  CHECK(std::isnan(fresh.at(0, 0).z));
  CHECK(fresh.at(10, 5).z == Approx(410.0f));
  CHECK(fresh.at(10, 5).x == Approx(410.0f * (10 - 31.5f) / 80.0f));
}
