// Issue 13's speed figures (docs/benchmarks.md): loading the same capture as binary PLY and as
// binary PCD (budget: PLY <= 1.1 x PCD), and back-projecting a 5 MP depth map with intrinsics
// (budget < 50 ms; the rays of a grid are computed once, measured on their own too).
// Every file of gantrycal_bench enables benchmarking before including Catch (bench_main.cpp too).
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/depth_map.h>

#include "../../filters/src/fresh_memory.h"
#include <gantrycal/filters/ply_reader.h>

#include "bench_support.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;

namespace {

/// Capture 0 of the 2448x2048 set, written again as binary PCD (x y z rgb) and binary little-endian
/// PLY (x y z float, red green blue uchar, obj_info grid): the same points and colours in both.
struct SameCapture {
  fs::path pcd, ply;
  filters::Capture capture;
};

const SameCapture& sameCapture() {
  static const SameCapture same = [] {
    const auto& set = bench::simulated().get(2448);
    SameCapture s;
    filters::CaptureLoadOptions options;
    options.units = set.dataset.cloud_units;
    s.capture = filters::loadCapture(set.dataset.captures.at(0).cloud, options);
    const auto& c = s.capture;
    const std::size_t n = c.cloud->size();
    pcl::PointCloud<pcl::PointXYZRGB> rgb(c.cloud->width, c.cloud->height);
    std::vector<float> xyz(3 * n);
    std::vector<std::uint8_t> bgr(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = (*c.cloud)[i];
      const cv::Vec3b colour = c.image.type() == CV_8UC3 ? c.image.at<cv::Vec3b>(static_cast<int>(i))
                                                          : cv::Vec3b(0, 0, 0);
      rgb[i].x = xyz[3 * i] = p.x;
      rgb[i].y = xyz[3 * i + 1] = p.y;
      rgb[i].z = xyz[3 * i + 2] = p.z;
      rgb[i].b = bgr[3 * i] = colour[0];
      rgb[i].g = bgr[3 * i + 1] = colour[1];
      rgb[i].r = bgr[3 * i + 2] = colour[2];
    }
    rgb.is_dense = false;
    s.pcd = bench::simulated().root() / "same_capture_binary.pcd";
    s.ply = bench::simulated().root() / "same_capture_binary.ply";
    pcl::io::savePCDFileBinary(s.pcd.string(), rgb);
    filters::writeOrganizedPly(s.ply, c.cloud->width, c.cloud->height, xyz.data(), nullptr, bgr.data());
    return s;
  }();
  return same;
}

}  // namespace

TEST_CASE("load: the same capture as binary PLY and as binary PCD", "[bench][load][formats]") {
  const SameCapture& s = sameCapture();
  const filters::CaptureLoadOptions mm{filters::CloudUnits::mm, std::nullopt};
  REQUIRE(filters::loadCapture(s.ply, mm).valid_points == filters::loadCapture(s.pcd, mm).valid_points);
  BENCHMARK("load 2448x2048: binary PCD (x y z rgb), loadCapture") { return filters::loadCapture(s.pcd, mm).valid_points; };
  BENCHMARK("load 2448x2048: binary PLY (x y z red green blue), loadCapture") {
    return filters::loadCapture(s.ply, mm).valid_points;
  };
}

TEST_CASE("depth back-projection of a 5 MP depth map", "[bench][depth]") {
  const SameCapture& s = sameCapture();
  const int w = static_cast<int>(s.capture.width()), h = static_cast<int>(s.capture.height());  // 2448 x 2048
  cv::Mat depth(h, w, CV_32FC1);
  for (int i = 0; i < w * h; ++i) {
    const float z = (*s.capture.cloud)[static_cast<std::size_t>(i)].z;
    depth.at<float>(i) = std::isfinite(z) ? 0.001f * z : 0.0f;  // metres, holes 0
  }
  cv::Mat depth16;
  depth.convertTo(depth16, CV_16UC1, 10000.0);  // 0.1 mm
  filters::DepthIntrinsics k;
  k.fx = k.fy = 1.328125 * w;
  k.cx = 0.5 * (w - 1);
  k.cy = 0.5 * (h - 1);
  filters::DepthIntrinsics distorted = k;
  distorted.distortion = {-0.08, 0.02, 0.0005, -0.0003, 0.0};
  filters::depthToOrganizedCloud(depth, k, 1000.0);  // the grid's rays, once
  // The floor of any fresh 5 MP cloud (80 MB): allocating and initialising it.
  BENCHMARK("depth 2448x2048: a fresh pcl::PointCloud<PointXYZ> of the grid (allocation floor)") {
    return pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)).size();
  };
  // The same cloud without value-initialisation: reserve, then each point constructed once (how
  // the loader and depthToOrganizedCloud build theirs), without and with the huge-page advice.
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  BENCHMARK("depth 2448x2048: a fresh cloud, reserve + emplace_back (no zero-fill), 4 KiB pages") {
    pcl::PointCloud<pcl::PointXYZ> c;
    c.points.reserve(n);
    for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(nan, nan, nan);
    return c.size();
  };
  BENCHMARK("depth 2448x2048: a fresh cloud, reserve + emplace_back, huge pages advised") {
    pcl::PointCloud<pcl::PointXYZ> c;
    c.points.reserve(n);
    filters::detail::adviseHugePages(c.points.data(), n * sizeof(pcl::PointXYZ));
    for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(nan, nan, nan);
    return c.size();
  };
  BENCHMARK("depth 2448x2048: depthToOrganizedCloud, float metres") {
    return filters::depthToOrganizedCloud(depth, k, 1000.0)->size();
  };
  BENCHMARK("depth 2448x2048: depthToOrganizedCloud, 16-bit 0.1 mm") {
    return filters::depthToOrganizedCloud(depth16, k, 0.1)->size();
  };
  const filters::DepthBackProjector projector(distorted, w, h);
  pcl::PointCloud<pcl::PointXYZ> out;
  BENCHMARK("depth 2448x2048: DepthBackProjector::project into a reused cloud, distorted") {
    return projector.project(depth, 1000.0, out);
  };
  BENCHMARK("depth 2448x2048: the grid's rays, no distortion (once per grid)") {
    return filters::DepthBackProjector(k, w, h).width();
  };
  BENCHMARK("depth 2448x2048: the grid's rays, cv::undistortPoints (once per grid)") {
    return filters::DepthBackProjector(distorted, w, h).width();
  };
}
