// Organized PLY captures and depth maps with intrinsics (docs/dataset-format.md, "Other capture
// formats"): every encoding read back to the points written, holes, the grid from obj_info or the
// image, the refusals (each naming the file and what to do), and the real Open3DV depth maps.
#include "stage_setup.h"
#include "load_error.h"
#include "test_support.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/depth_map.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/filters/ply_reader.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;

namespace {

constexpr int kW = 40, kH = 30;

/// 40 x 30 points at ~400 mm (x y z, row order), one NaN hole at (3, 4), one 0 0 0 hole at (5, 6);
/// grey = u + 3 v.
struct Grid {
  std::vector<float> xyz;
  std::vector<std::uint8_t> grey, bgr;
};
Grid makeGrid() {
  Grid g;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      g.xyz.insert(g.xyz.end(), {0.5f * (u - 20) + 0.001f * v, 0.5f * (v - 15), 400.0f + 0.01f * u});
      g.grey.push_back(static_cast<std::uint8_t>(u + 3 * v));
      g.bgr.insert(g.bgr.end(), {static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(v), 200});
    }
  }
  for (int k = 0; k < 3; ++k) g.xyz[3 * (4 * kW + 3) + k] = nan;
  for (int k = 0; k < 3; ++k) g.xyz[3 * (6 * kW + 5) + k] = 0.0f;
  return g;
}

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

using test::loadError;

void checkGrid(const filters::Capture& cap, const Grid& g) {
  REQUIRE(cap.width() == kW);
  REQUIRE(cap.height() == kH);
  CHECK(cap.valid_points == kW * kH - 2);
  CHECK(std::isnan(cap.cloud->at(3, 4).z));
  CHECK(std::isnan(cap.cloud->at(5, 6).z));
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{39, 0}, std::pair{17, 29}, std::pair{39, 29}}) {
    const std::size_t i = static_cast<std::size_t>(v * kW + u);
    CHECK(cap.cloud->at(u, v).x == g.xyz[3 * i]);
    CHECK(cap.cloud->at(u, v).y == g.xyz[3 * i + 1]);
    CHECK(cap.cloud->at(u, v).z == g.xyz[3 * i + 2]);
  }
}

/// A binary little-endian PLY of 2 x 2 vertices (obj_info 2 x 2) with `properties` declared and
/// `record` bytes per vertex (zeros: every point a hole except x = 1 of vertex 0 ...), and
/// whatever `extra` header lines and `tail` data follow.
std::string smallPly(const std::string& vertex_lines, std::size_t record, const std::string& extra_header = {},
                     std::size_t vertices = 4) {
  std::string s = "ply\nformat binary_little_endian 1.0\nobj_info num_cols 2\nobj_info num_rows 2\nelement vertex " +
                  std::to_string(vertices) + "\n" + vertex_lines + extra_header + "end_header\n";
  std::string body(record * vertices, '\0');
  for (std::size_t i = 0; i < vertices; ++i) {
    const float p[3] = {1.0f, 2.0f, 500.0f};
    if (record >= 12) std::memcpy(&body[i * record], p, 12);
  }
  return s + body;
}

/// A plane z = 500 + 0.2 x (mm) seen by `k`, as a depth map of `type` (`mm_per_unit` mm per value).
cv::Mat planeDepth(const filters::DepthIntrinsics& k, int w, int h, int type, double mm_per_unit) {
  cv::Mat depth(h, w, type);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      // Undistorted ray of (u, v) through OpenCV, then the plane: z (1 - 0.2 rx) = 500.
      std::vector<cv::Point2d> px{{static_cast<double>(u), static_cast<double>(v)}}, n;
      const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      cv::undistortPoints(px, n, K, k.distortion, cv::noArray(), cv::noArray(),
                          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
      const double z = 500.0 / (1.0 - 0.2 * n[0].x) / mm_per_unit;
      if (type == CV_16UC1) {
        depth.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(z));
      } else {
        depth.at<float>(v, u) = static_cast<float>(z);
      }
    }
  }
  return depth;
}

filters::DepthIntrinsics sampleIntrinsics(bool distorted) {
  filters::DepthIntrinsics k;
  k.fx = 300.0;
  k.fy = 310.0;
  k.cx = 31.5;
  k.cy = 23.25;
  if (distorted) k.distortion = {-0.2, 0.05, 0.001, -0.002, 0.01};
  return k;
}

}  // namespace

TEST_CASE("PLY: ascii, little and big endian, float and double read back to the points written", "[loader][ply]") {
  const auto dir = test::scratchDir("ply_encodings");
  const Grid g = makeGrid();
  using F = filters::PlyHeader::Format;
  for (const F format : {F::ascii, F::binary_little_endian, F::binary_big_endian}) {
    for (const bool doubles : {false, true}) {
      const std::string name = std::string(filters::toString(format)) + (doubles ? "_double" : "_float");
      CAPTURE(name);
      const fs::path grey = dir / (name + "_grey.ply"), colour = dir / (name + "_rgb.ply");
      filters::writeOrganizedPly(grey, kW, kH, g.xyz.data(), g.grey.data(), nullptr, {format, doubles, true});
      filters::writeOrganizedPly(colour, kW, kH, g.xyz.data(), nullptr, g.bgr.data(), {format, doubles, true});
      const filters::Capture a = filters::loadCapture(grey, {filters::CloudUnits::mm, std::nullopt});
      checkGrid(a, g);
      CHECK(a.format == filters::CaptureFormat::ply);
      CHECK_THAT(a.format_description, Contains(std::string(filters::toString(format))));
      CHECK(a.image_source == filters::ImageSource::ply_intensity);
      REQUIRE(a.image.type() == CV_8UC1);
      CHECK(a.image.at<std::uint8_t>(7, 11) == 11 + 3 * 7);
      const filters::Capture b = filters::loadCapture(colour, {filters::CloudUnits::mm, std::nullopt});
      checkGrid(b, g);
      CHECK(b.image_source == filters::ImageSource::ply_rgb);
      REQUIRE(b.image.type() == CV_8UC3);
      CHECK(b.image.at<cv::Vec3b>(7, 11) == cv::Vec3b(11, 7, 200));  // BGR as written
    }
  }
}

TEST_CASE("PLY: metres are scaled, the grid comes from the image when obj_info is missing", "[loader][ply]") {
  const auto dir = test::scratchDir("ply_grid");
  Grid g = makeGrid();
  for (float& c : g.xyz) c *= 0.001f;
  const fs::path file = dir / "no_grid.ply";
  filters::writeOrganizedPly(file, kW, kH, g.xyz.data(), nullptr, nullptr,
                             {filters::PlyHeader::Format::binary_little_endian, false, false});
  // No obj_info and no image: refused, naming both ways out.
  const std::string msg = loadError(file);
  CHECK_THAT(msg, Contains(file.string()));
  CHECK_THAT(msg, Contains("obj_info num_cols"));
  CHECK_THAT(msg, Contains("image:"));
  const fs::path image = dir / "image.png";
  cv::imwrite(image.string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(90)));
  filters::CaptureLoadOptions o;
  o.image_file = image;
  const filters::Capture cap = filters::loadCapture(file, o);
  REQUIRE(cap.width() == kW);
  CHECK(cap.units == filters::CloudUnits::m);
  CHECK(cap.cloud->at(39, 29).z == Approx(1000.0f * g.xyz[3 * (29 * kW + 39) + 2]));
  // An image whose size does not give W x H vertices.
  cv::imwrite((dir / "small.png").string(), cv::Mat(kH, kW - 1, CV_8UC1, cv::Scalar(90)));
  o.image_file = dir / "small.png";
  CHECK_THAT(loadError(file, o), Contains("1200 vertices but its grid is 39 x 30"));
}

TEST_CASE("PLY: other vertex properties and elements before and after the vertices are skipped", "[loader][ply]") {
  const auto dir = test::scratchDir("ply_extra");
  // Binary: a fixed element before, normals and a ushort intensity among the vertex properties,
  // faces with lists after.
  std::ostringstream h;
  h << "ply\nformat binary_big_endian 1.0\ncomment made by hand\nobj_info num_cols 3\nobj_info num_rows 2\n"
    << "element camera 1\nproperty float view_px\nproperty double k1\n"
    << "element vertex 6\nproperty float nx\nproperty double x\nproperty float y\nproperty float z\n"
    << "property ushort scalar_intensity\nproperty uchar quality\n"
    << "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  std::string data = h.str();
  auto be = [&](const void* p, std::size_t n) {
    const char* b = static_cast<const char*>(p);
    for (std::size_t k = 0; k < n; ++k) data.push_back(b[n - 1 - k]);
  };
  const float view = 1.0f;
  const double k1 = 0.5;
  be(&view, 4);
  be(&k1, 8);
  for (int i = 0; i < 6; ++i) {
    const float nx = 0.0f, y = i == 4 ? 0.0f : static_cast<float>(i), z = i == 4 ? 0.0f : 700.0f + i;
    const double x = i == 4 ? 0.0 : 10.0 * i;
    const std::uint16_t grey = static_cast<std::uint16_t>(1000 * i);
    be(&nx, 4);
    be(&x, 8);
    be(&y, 4);
    be(&z, 4);
    be(&grey, 2);
    data.push_back('\x07');
  }
  data += std::string("\x03\0\0\0\0\0\0\0\x01\0\0\0\x02", 13);  // face 0 (the rest missing: never read)
  const fs::path file = dir / "extras.ply";
  writeText(file, data);
  const filters::Capture cap = filters::loadCapture(file, {filters::CloudUnits::mm, std::nullopt});
  REQUIRE(cap.width() == 3);
  REQUIRE(cap.height() == 2);
  CHECK(cap.valid_points == 5);  // vertex 4 is 0 0 0: a hole
  CHECK(std::isnan(cap.cloud->at(1, 1).z));
  CHECK(cap.cloud->at(2, 1).x == 50.0f);
  CHECK(cap.cloud->at(2, 1).z == 705.0f);
  REQUIRE(cap.image.type() == CV_16UC1);
  CHECK(cap.image.at<std::uint16_t>(1, 2) == 5000);

  // Ascii with a face element after the vertices and comments; holes as 0 0 0.
  writeText(dir / "ascii.ply",
            "ply\nformat ascii 1.0\nelement info 2\nproperty int a\nobj_info num_cols 2\nobj_info num_rows 2\n"
            "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar intensity\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n7\n8\n"
            "1 2 500 9\n0 0 0 10\n\n3 4 +501.5 11\nnan 1 2 12\n3 0 1 2\n");
  const filters::Capture a = filters::loadCapture(dir / "ascii.ply", {filters::CloudUnits::mm, std::nullopt});
  CHECK(a.valid_points == 2);
  CHECK(a.cloud->at(0, 1).z == 501.5f);
  CHECK(a.image.at<std::uint8_t>(1, 1) == 12);
}

TEST_CASE("PLY written by PCL's PLYWriter of an organized cloud: read, or refused saying why", "[loader][ply]") {
  const auto dir = test::scratchDir("ply_pcl");
  pcl::PointCloud<pcl::PointXYZRGB> cloud(kW, kH);
  const Grid g = makeGrid();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cloud[i].x = g.xyz[3 * i] == 0 ? 0.1f : g.xyz[3 * i];  // no 0 0 0 hole: PCL drops none then
    cloud[i].y = g.xyz[3 * i + 1];
    cloud[i].z = std::isnan(g.xyz[3 * i + 2]) ? 450.0f : g.xyz[3 * i + 2];
    if (std::isnan(cloud[i].x)) cloud[i].x = cloud[i].y = 0.2f;
    cloud[i].r = 10;
    cloud[i].g = 20;
    cloud[i].b = g.grey[i];
  }
  cloud.is_dense = true;
  for (const auto& [binary, camera] : {std::pair{false, false}, std::pair{true, false}, std::pair{true, true}}) {
    CAPTURE(binary, camera);
    const fs::path file = dir / ((binary ? "pcl_binary" : "pcl_ascii") + std::string(camera ? "_camera.ply" : ".ply"));
    pcl::PLYWriter writer;
    REQUIRE(writer.write(file.string(), cloud, binary, camera) == 0);
    filters::CaptureLoadOptions o;
    if (camera) {
      // pcl::io::savePLYFile's default: the grid only in its camera element, which is not read.
      CHECK_THAT(loadError(file), Contains("use_camera false"));
      o.image_file = dir / "image.png";
      cv::imwrite(o.image_file->string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(9)));
    }
    const filters::Capture cap = filters::loadCapture(file, o);
    REQUIRE(cap.width() == kW);
    REQUIRE(cap.height() == kH);
    CHECK(cap.valid_points == kW * kH);
    CHECK(cap.cloud->at(17, 29).z == cloud.at(17, 29).z);
    if (!camera) {
      REQUIRE(cap.image.type() == CV_8UC3);
      CHECK(cap.image.at<cv::Vec3b>(29, 17) == cv::Vec3b(g.grey[29 * kW + 17], 20, 10));
    }
  }
}

TEST_CASE("PLY: broken or unusable files are refused naming the file and what to do", "[loader][ply][errors]") {
  const auto dir = test::scratchDir("ply_errors");
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  struct Case {
    std::string name, content, expect;
  };
  const std::vector<Case> cases = {
      {"count.ply", smallPly(xyz + "property uchar intensity\n", 13, {}, 5), "5 vertices but its grid is 2 x 2"},
      {"no_z.ply", smallPly("property float x\nproperty float y\nproperty uchar intensity\n", 9), "no vertex property 'z'"},
      {"int_x.ply", smallPly("property int x\nproperty float y\nproperty float z\n", 12), "x y z must be float or double"},
      {"type.ply", smallPly(xyz + "property float16 intensity\n", 14), "unknown type 'float16'"},
      {"list.ply", smallPly(xyz + "property list uchar int idx\n", 12), "list property 'idx'"},
      {"truncated.ply", smallPly(xyz + "property uchar intensity\n", 13).substr(0, 200), "truncated"},
      {"huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n" + xyz + "end_header\nxx",
       "truncated, or its header is corrupt"},
      {"format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "binary_middle_endian"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + xyz, "no end_header"},
      {"no_vertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no 'element vertex'"},
      {"no_colour.ply", smallPly(xyz, 12), "no usable colour or intensity"},
      {"red16.ply", smallPly(xyz + "property ushort red\nproperty ushort green\nproperty ushort blue\n", 18),
       "red green blue must be uchar"},
      {"row.ply", "ply\nformat ascii 1.0\nobj_info num_cols 4\nobj_info num_rows 1\nelement vertex 4\n" + xyz +
                      "property uchar intensity\nend_header\n1 1 1 1\n1 1 1 1\n1 1 1 1\n1 1 1 1\n",
       "not organized"},
      {"ascii_bad.ply", "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 2\nelement vertex 4\n" + xyz +
                            "property uchar intensity\nend_header\n1 1 1 1\n1 1 1 300\n1 1 1 1\n1 1 1 1\n",
       "'300' is not a uchar value"},
      {"ascii_short.ply", "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 2\nelement vertex 4\n" + xyz +
                              "property uchar intensity\nend_header\n1.000000 1.000000 1.000000 1\n1.000000 1.000000 1\n",
       "has 3 values but the vertex element has 4"},
      {"ascii_cut.ply", "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 2\nelement vertex 4\n" + xyz +
                            "property uchar intensity\nend_header\n1.0000 1.0000 1.0000 1\n1.0000 1.0000 1.0000 1\n1 1 1 1\n",
       "holds 3 of the 4 vertices"},
      {"empty.ply", "", "is empty"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.name);
    const fs::path file = dir / c.name;
    writeText(file, c.content);
    const std::string msg = loadError(file);
    CHECK_THAT(msg, Contains(file.string()));
    CHECK_THAT(msg, Contains(c.expect));
  }
  // An image given as a cloud: said so, with where a depth map goes.
  cv::imwrite((dir / "depth.png").string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(500)));
  CHECK_THAT(loadError(dir / "depth.png"), Contains("give it as 'depth:'"));
}

TEST_CASE("depth maps: 16-bit PNG and float TIFF back-projected with and without distortion", "[loader][depth]") {
  const auto dir = test::scratchDir("depth_maps");
  const int w = 64, h = 48;
  cv::imwrite((dir / "image.png").string(), cv::Mat(h, w, CV_8UC1, cv::Scalar(128)));
  for (const bool distorted : {false, true}) {
    const filters::DepthIntrinsics k = sampleIntrinsics(distorted);
    struct Form {
      std::string file;
      int type;
      double mm_per_unit;
      double tolerance_mm;  // 16-bit: half a unit of 0.1 mm along the ray
    };
    for (const Form& f : {Form{"d16.png", CV_16UC1, 0.1, 0.06}, Form{"d16.tiff", CV_16UC1, 1.0, 0.6},
                          Form{"dm.tiff", CV_32FC1, 1000.0, 1e-3}}) {
      CAPTURE(distorted, f.file);
      cv::Mat depth = planeDepth(k, w, h, f.type, f.mm_per_unit);
      if (f.type == CV_16UC1) depth.at<std::uint16_t>(5, 7) = 0;
      if (f.type == CV_32FC1) depth.at<float>(5, 7) = std::numeric_limits<float>::quiet_NaN();
      REQUIRE(cv::imwrite((dir / f.file).string(), depth));
      filters::CaptureLoadOptions o;
      o.image_file = dir / "image.png";
      o.depth = filters::DepthMapOptions{k, f.mm_per_unit};
      const filters::Capture cap = filters::loadCapture(dir / f.file, o);
      CHECK(cap.format == filters::CaptureFormat::depth);
      CHECK(cap.units_conflict.empty());
      REQUIRE(cap.width() == static_cast<std::size_t>(w));
      REQUIRE(cap.height() == static_cast<std::size_t>(h));
      CHECK(std::isnan(cap.cloud->at(7, 5).z));
      // Every point on the plane and on its pixel's ray: projected back to (u, v).
      double worst_plane = 0, worst_px = 0;
      const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      for (int v = 0; v < h; v += 3) {
        for (int u = 0; u < w; u += 3) {
          const auto& p = cap.cloud->at(u, v);
          if (!std::isfinite(p.z)) continue;
          worst_plane = std::max(worst_plane, std::abs(p.z - 0.2 * p.x - 500.0));
          std::vector<cv::Point3d> obj{{p.x, p.y, p.z}};
          std::vector<cv::Point2d> img;
          cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, k.distortion, img);
          worst_px = std::max(worst_px, std::hypot(img[0].x - u, img[0].y - v));
        }
      }
      CHECK(worst_plane < f.tolerance_mm);
      CHECK(worst_px < 1e-3);
    }
  }
}

TEST_CASE("depth maps: a range map back-projects to the points of the z map of the same scene",
          "[loader][depth][range]") {
  const auto dir = test::scratchDir("depth_range");
  const int w = 64, h = 48;
  cv::imwrite((dir / "image.png").string(), cv::Mat(h, w, CV_8UC1, cv::Scalar(128)));
  CHECK(filters::parseDepthKind("z") == filters::DepthKind::z);
  CHECK(filters::parseDepthKind("range") == filters::DepthKind::range);
  CHECK_FALSE(filters::parseDepthKind("radial"));
  CHECK(filters::toString(filters::DepthKind::range) == "range");
  for (const bool distorted : {false, true}) {
    CAPTURE(distorted);
    const filters::DepthIntrinsics k = sampleIntrinsics(distorted);
    // The plane as z (metres), and as the range along each pixel's ray: z |(x, y, 1)| with (x, y)
    // what OpenCV's undistortion gives for the pixel, independently of the back-projector.
    cv::Mat z = planeDepth(k, w, h, CV_32FC1, 1000.0);
    cv::Mat range(h, w, CV_32FC1);
    const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        std::vector<cv::Point2d> px{{static_cast<double>(u), static_cast<double>(v)}}, n;
        cv::undistortPoints(px, n, K, k.distortion, cv::noArray(), cv::noArray(),
                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
        const double norm = std::sqrt(n[0].x * n[0].x + n[0].y * n[0].y + 1.0);
        range.at<float>(v, u) = static_cast<float>(static_cast<double>(z.at<float>(v, u)) * norm);
      }
    }
    z.at<float>(5, 7) = 0.0f;
    range.at<float>(5, 7) = 0.0f;
    REQUIRE(cv::imwrite((dir / "z.tiff").string(), z));
    REQUIRE(cv::imwrite((dir / "range.tiff").string(), range));
    filters::CaptureLoadOptions o;
    o.image_file = dir / "image.png";
    o.depth = filters::DepthMapOptions{k, 1000.0};
    const filters::Capture from_z = filters::loadCapture(dir / "z.tiff", o);
    o.depth->kind = filters::DepthKind::range;
    const filters::Capture from_range = filters::loadCapture(dir / "range.tiff", o);
    CHECK(from_z.format_description == "depth float x 1000 mm");
    CHECK(from_range.format_description == "range float x 1000 mm");  // what validate shows
    REQUIRE(from_range.width() == static_cast<std::size_t>(w));
    REQUIRE(from_range.height() == static_cast<std::size_t>(h));
    CHECK(from_range.valid_points == from_z.valid_points);
    CHECK(std::isnan(from_range.cloud->at(7, 5).z));
    // The same points within float rounding (a few units in the last place of ~500 mm).
    double worst = 0;
    for (std::size_t i = 0; i < from_z.cloud->size(); ++i) {
      const auto& a = (*from_z.cloud)[i];
      const auto& b = (*from_range.cloud)[i];
      REQUIRE(std::isfinite(a.z) == std::isfinite(b.z));
      if (!std::isfinite(a.z)) continue;
      worst = std::max(worst, static_cast<double>((a.getVector3fMap() - b.getVector3fMap()).norm() /
                                                  a.getVector3fMap().norm()));
    }
    CHECK(worst < 1e-6);
    // Read as z, the range map's points lie off the plane: the kind is what tells them apart.
    const auto as_z = filters::depthToOrganizedCloud(range, k, 1000.0);
    CHECK(as_z->at(0, 0).z > from_z.cloud->at(0, 0).z + 1.0f);
    // The projector of one grid and kind: a range projector gives the same points as the loader.
    const filters::DepthBackProjector projector(k, w, h, filters::DepthKind::range);
    CHECK(projector.kind() == filters::DepthKind::range);
    pcl::PointCloud<pcl::PointXYZ> reused = *as_z;  // the grid's size: its points are overwritten
    CHECK(projector.project(range, 1000.0, reused) == from_range.valid_points);
    CHECK(reused.at(40, 30).x == from_range.cloud->at(40, 30).x);
    CHECK(reused.at(40, 30).z == from_range.cloud->at(40, 30).z);
  }
}

TEST_CASE("depthToOrganizedCloud: the library function for users' own PCL code", "[depth]") {
  const filters::DepthIntrinsics k = sampleIntrinsics(false);
  cv::Mat depth(48, 64, CV_32FC1, cv::Scalar(0.8f));
  depth.at<float>(0, 0) = 0.0f;
  depth.at<float>(1, 0) = -1.0f;
  depth.at<float>(2, 0) = std::numeric_limits<float>::infinity();
  const auto cloud = filters::depthToOrganizedCloud(depth, k, 1000.0);
  REQUIRE(cloud->width == 64);
  REQUIRE(cloud->height == 48);
  CHECK_FALSE(cloud->is_dense);
  CHECK(std::isnan(cloud->at(0, 0).z));
  CHECK(std::isnan(cloud->at(0, 1).z));
  CHECK(std::isnan(cloud->at(0, 2).z));
  CHECK(cloud->at(40, 30).z == Approx(800.0));
  CHECK(cloud->at(40, 30).x == Approx(800.0 * (40 - k.cx) / k.fx));
  CHECK(cloud->at(40, 30).y == Approx(800.0 * (30 - k.cy) / k.fy));
  // Reused grid, other intrinsics: the rays follow the intrinsics.
  filters::DepthIntrinsics k2 = k;
  k2.cx = 10.0;
  CHECK(filters::depthToOrganizedCloud(depth, k2, 1000.0)->at(40, 30).x == Approx(800.0 * 30.0 / k.fx));
  k2.fx = 0.0;
  CHECK_THROWS_AS(filters::depthToOrganizedCloud(depth, k2, 1000.0), std::invalid_argument);
  CHECK_THROWS_AS(filters::depthToOrganizedCloud(cv::Mat(4, 4, CV_8UC1), k, 1.0), std::invalid_argument);
  CHECK(filters::parseDepthUnits("m") == 1000.0);
  CHECK(filters::parseDepthUnits("mm") == 1.0);
  CHECK(filters::parseDepthUnits("0.1") == 0.1);
  CHECK_FALSE(filters::parseDepthUnits("cm"));
  CHECK_FALSE(filters::parseDepthUnits("-1"));
  CHECK_FALSE(filters::parseDepthUnits("0"));
}

TEST_CASE("depth maps: refusals name the file and what to do", "[loader][depth][errors]") {
  const auto dir = test::scratchDir("depth_errors");
  const filters::DepthIntrinsics k = sampleIntrinsics(false);
  cv::imwrite((dir / "d.png").string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(5000)));
  cv::imwrite((dir / "zero.png").string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(0)));
  cv::imwrite((dir / "d8.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(50)));
  cv::imwrite((dir / "rgb.png").string(), cv::Mat(48, 64, CV_16UC3, cv::Scalar(50, 50, 50)));
  cv::imwrite((dir / "image.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(128)));
  cv::imwrite((dir / "small.png").string(), cv::Mat(47, 64, CV_8UC1, cv::Scalar(128)));
  writeText(dir / "junk.png", "not an image at all");
  auto opts = [&](const std::string& image, filters::DepthIntrinsics in = sampleIntrinsics(false), double mm = 0.1) {
    filters::CaptureLoadOptions o;
    if (!image.empty()) o.image_file = dir / image;
    o.depth = filters::DepthMapOptions{in, mm};
    return o;
  };
  filters::DepthIntrinsics bad = k;
  bad.fx = 0;
  struct Case {
    std::string file;
    filters::CaptureLoadOptions options;
    std::string names, expect;
  };
  const std::vector<Case> cases = {
      {"d.png", opts("small.png"), "small.png", "the depth map " + (dir / "d.png").string() + " is 64 x 48"},
      {"d.png", opts(""), "d.png", "add 'image:'"},
      {"d.png", opts("image.png", bad), "d.png", "fx and fy must be positive"},
      {"d.png", opts("image.png", k, -1.0), "d.png", "set sensor.depth_units"},
      {"d8.png", opts("image.png"), "d8.png", "8-bit"},
      {"rgb.png", opts("image.png"), "rgb.png", "one channel"},
      {"junk.png", opts("image.png"), "junk.png", "not a readable depth map"},
      {"missing.png", opts("image.png"), "missing.png", "not found"},
      {"zero.png", opts("image.png"), "zero.png", "are holes"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.file, c.expect);
    const std::string msg = loadError(dir / c.file, c.options);
    CHECK_THAT(msg, Contains(c.names));
    CHECK_THAT(msg, Contains(c.expect));
  }
  // Values in metres declared as mm (a float map): loaded, with the conflict named.
  cv::imwrite((dir / "metres.tiff").string(), cv::Mat(48, 64, CV_32FC1, cv::Scalar(0.5f)));
  const filters::Capture cap = filters::loadCapture(dir / "metres.tiff", opts("image.png", k, 1.0));
  CHECK_THAT(cap.units_conflict, Contains("depth_units: m"));
}

TEST_CASE("real Open3DV depth maps (posN.tiff, metres, param.txt) give the 77 circles and the PCDs' spacing",
          "[loader][depth][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.tiff");
  namespace open3dv = gantrycal::test::open3dv;
  // param.txt: fx 0 cx 0 fy cy 0 0 1, then k1 k2 p1 p2 k3.
  std::ifstream param(open3dv::dir() / "param.txt");
  double m[14] = {};
  for (double& x : m) REQUIRE(static_cast<bool>(param >> x));
  filters::DepthIntrinsics k;
  k.fx = m[0];
  k.cx = m[2];
  k.fy = m[4];
  k.cy = m[5];
  for (int i = 0; i < 5; ++i) k.distortion[static_cast<std::size_t>(i)] = m[9 + i];
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    CAPTURE(name);
    filters::CaptureLoadOptions o;
    o.image_file = open3dv::dir() / (std::string(name) + ".bmp");
    o.depth = filters::DepthMapOptions{k, 1000.0};
    const filters::Capture cap = filters::loadCapture(open3dv::dir() / (std::string(name) + ".tiff"), o);
    CHECK(cap.units_conflict.empty());
    // The same points as the PCD made from this depth map (float precision, mm).
    const auto pcd = open3dv::cloud(name);
    REQUIRE(pcd->width == cap.cloud->width);
    REQUIRE(pcd->height == cap.cloud->height);
    double worst = 0;
    std::size_t both = 0, pcd_valid = 0;
    for (std::size_t i = 0; i < pcd->size(); ++i) {
      const auto& a = (*pcd)[i];
      const auto& b = (*cap.cloud)[i];
      pcd_valid += std::isfinite(a.z) ? 1 : 0;
      if (!std::isfinite(a.z) || !std::isfinite(b.z)) continue;
      ++both;
      worst = std::max(worst, static_cast<double>((a.getVector3fMap() - b.getVector3fMap()).norm()));
    }
    CHECK(both == pcd_valid);
    CHECK(cap.valid_points == pcd_valid);
    CHECK(worst < 1e-3);
    if (test::printFigures()) std::cout << "FIGURE real " << name << " depth vs pcd worst " << worst << " mm\n";

    const auto stages = gantrycal::test::segmentThenExtract(cap.cloud, cap.image, open3dv::board(), name,
                                                            open3dv::kMinBoardSizeMm);
    REQUIRE(stages.markers->size() == 77);
    filters::MarkerInterpolation<pcl::PointXYZ> interp;
    interp.setInputCloud(cap.cloud);
    interp.setInputMarkers(stages.markers);
    interp.setBoardPlane(stages.plane.plane);
    pcl::PointCloud<filters::PointMarker> measured;
    const auto r = interp.compute(measured);
    REQUIRE(r.ok);
    CHECK(r.markers_valid == 77);
    double mean = 0;
    int n = 0;
    for (int row = 0; row < 11; ++row) {
      for (int col = 0; col + 1 < 7; ++col) {
        const auto& a = measured[static_cast<std::size_t>(row * 7 + col)];
        const auto& b = measured[static_cast<std::size_t>(row * 7 + col + 1)];
        if (!a.valid() || !b.valid()) continue;
        mean += (a.getVector3fMap() - b.getVector3fMap()).norm();
        ++n;
      }
    }
    CHECK(n == 66);
    mean /= n;
    CHECK(mean == Approx(39.8).margin(0.3));  // as the PCDs (test_marker_interpolation.cpp)
  }
}

TEST_CASE("PLY and PCD are told apart by their magic, not by the file's extension", "[loader][ply]") {
  const auto dir = test::scratchDir("ply_magic");
  const Grid g = makeGrid();
  const fs::path ply_named_pcd = dir / "really_a_ply.pcd";
  filters::writeOrganizedPly(ply_named_pcd, kW, kH, g.xyz.data(), g.grey.data(), nullptr);
  const filters::Capture a = filters::loadCapture(ply_named_pcd, {filters::CloudUnits::mm, std::nullopt});
  CHECK(a.format == filters::CaptureFormat::ply);
  checkGrid(a, g);
  CHECK(filters::isPlyFile(ply_named_pcd));
  pcl::PointCloud<pcl::PointXYZI> cloud(kW, kH);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cloud[i].x = g.xyz[3 * i];
    cloud[i].y = g.xyz[3 * i + 1];
    cloud[i].z = g.xyz[3 * i + 2];
    cloud[i].intensity = g.grey[i];
  }
  const fs::path pcd_named_ply = dir / "really_a_pcd.ply";
  REQUIRE(pcl::io::savePCDFileBinary(pcd_named_ply.string(), cloud) == 0);
  CHECK_FALSE(filters::isPlyFile(pcd_named_ply));
  const filters::Capture b = filters::loadCapture(pcd_named_ply, {filters::CloudUnits::mm, std::nullopt});
  CHECK(b.format == filters::CaptureFormat::pcd);
  checkGrid(b, g);
}
