// The board found wherever it is in real scenes (issue 24): a Kinect v2's IR + depth frames of a
// hand-held chessboard in a room (../shared/data/real/kinect2_ir), where the nearest and the
// largest planes in view are a chair, a door frame and the walls, and the board's white squares
// often return no depth. In every frame where OpenCV's detectors find the board on the image
// alone, gantrycal must find it with all 35 markers measured in 3D, on the board.
#include "test_support.h"

#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/runner.h>

#include <fmt/format.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

using namespace gantrycal;
namespace fs = std::filesystem;

namespace {

constexpr double kSquareMm = 30.0;  // iai_kinect2's chess5x7x0.03 (README of the folder)

struct Intrinsics {
  double fx, fy, cx, cy;
  std::vector<double> distortion;  // k1 k2 p1 p2 k3
};

/// The IR camera's intrinsics as the folder's README (calib_ir.yaml) gives them.
Intrinsics readmeIntrinsics() {
  return {378.4166, 383.1919, 253.6689, 190.0547, {0.102083, -0.203103, -0.0112517, 0.00363722, -0.111378}};
}

std::vector<std::string> frames() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(test::realDataDir() / "kinect2_ir")) {
    const std::string name = e.path().filename().string();
    if (name.size() > 10 && name.substr(name.size() - 10) == "_depth.png") out.push_back(name.substr(0, name.size() - 10));
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// A dataset of every frame as a capture of a fixed sensor (eye_to_hand needs no robot moves;
/// its three contacts are never solved: only the per-capture stages run).
pipeline::Dataset kinectDataset(const std::vector<std::string>& names, const Intrinsics& k, const std::string& scratch) {
  const fs::path dir = test::scratchDir(scratch);
  const fs::path data = test::realDataDir() / "kinect2_ir";
  std::string yaml = fmt::format(
      "format: gantrycal-dataset/1\nmounting: eye_to_hand\nsensor:\n  depth_units: mm\n"
      "  intrinsics: {{fx: {}, fy: {}, cx: {}, cy: {}, distortion: [{}, {}, {}, {}, {}]}}\n"
      "board: {{pattern: chessboard, rows: 7, cols: 5, spacing: {}}}\ncaptures:\n",
      k.fx, k.fy, k.cx, k.cy, k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3], k.distortion[4],
      kSquareMm);
  for (const auto& n : names)
    yaml += fmt::format("  - id: f{}\n    depth: {}\n    image: {}\n", n, (data / (n + "_depth.png")).string(),
                        (data / (n + "_ir.png")).string());
  yaml += "contacts:\n  - {marker: [0, 0], base: [0, 0, 0]}\n  - {marker: [0, 4], base: [120, 0, 0]}\n"
          "  - {marker: [6, 0], base: [0, 180, 0]}\n";
  pipeline::writeFileAtomically(dir / "dataset.yaml", yaml);
  return pipeline::loadDataset(dir / "dataset.yaml");
}

/// OpenCV's detectors on the IR image alone, as the folder's README measured them: the 16-bit
/// amplitude scaled to 8 bits by its 99th percentile, findChessboardCorners and
/// findChessboardCornersSB with their default flags; found by either.
bool openCvFinds(const std::string& name) {
  const cv::Mat ir = cv::imread((test::realDataDir() / "kinect2_ir" / (name + "_ir.png")).string(), cv::IMREAD_UNCHANGED);
  REQUIRE(!ir.empty());
  std::vector<std::uint16_t> v(ir.begin<std::uint16_t>(), ir.end<std::uint16_t>());
  const auto p99 = v.begin() + static_cast<long>(v.size() * 99 / 100);
  std::nth_element(v.begin(), p99, v.end());
  cv::Mat grey;
  ir.convertTo(grey, CV_8U, 255.0 / std::max<double>(1.0, *p99));
  std::vector<cv::Point2f> corners;
  return cv::findChessboardCorners(grey, cv::Size(5, 7), corners) ||
         cv::findChessboardCornersSB(grey, cv::Size(5, 7), corners);
}

/// The mean distance of grid neighbours (along rows and columns) among the valid markers, mm.
double pitchMm(const pipeline::CaptureResult& c) {
  std::map<std::pair<int, int>, Eigen::Vector3d> at;
  for (const auto& m : c.markers)
    if (m.valid()) at[{m.row, m.col}] = Eigen::Vector3d(m.x, m.y, m.z);
  double sum = 0;
  int n = 0;
  for (const auto& [rc, p] : at)
    for (const auto& next : {std::make_pair(rc.first, rc.second + 1), std::make_pair(rc.first + 1, rc.second)})
      if (const auto it = at.find(next); it != at.end()) {
        sum += (it->second - p).norm();
        ++n;
      }
  return n ? sum / n : 0.0;
}

}  // namespace

TEST_CASE("real scenes: the Kinect v2 frames' board is found wherever it is, all 35 markers on it",
          "[real][pipeline][scenes]") {
  GANTRYCAL_REQUIRE_REAL_DATA("kinect2_ir/0000_ir.png");
  const std::vector<std::string> names = frames();
  REQUIRE(names.size() == 34);
  const pipeline::Dataset ds = kinectDataset(names, readmeIntrinsics(), "real_kinect2_readme");
  const std::vector<pipeline::CaptureResult> captures = pipeline::runCaptureStages(ds, pipeline::PipelineConfig{});
  REQUIRE(captures.size() == names.size());

  int reference = 0, found = 0, measured = 0, within_2 = 0;
  std::cout << "kinect2_ir, the README's intrinsics: frame, OpenCV finds, gantrycal markers measured, pitch (mm), "
               "board noise (mm), where found\n";
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto& c = captures[k];
    const bool opencv = openCvFinds(names[k]);
    const double pitch = c.ok ? pitchMm(c) : 0.0;
    std::cout << fmt::format("  {} {} {:2d}/35 {:7.3f} {:5.2f} {}\n", names[k], opencv ? "yes" : "no ",
                             c.markers_valid, pitch, c.plane_noise_mm,
                             c.ok ? (c.found_in_region == 0 ? "whole image" : fmt::format("segment {}", c.found_in_region - 1))
                                  : c.error);
    if (!opencv) continue;
    ++reference;
    INFO("frame " << names[k] << ": " << c.error);
    CHECK(c.ok);
    if (!c.ok) continue;
    ++found;
    CHECK(c.markers_found == 35);
    CHECK(c.markers_valid == 35);
    measured += c.markers_valid == 35 ? 1 : 0;
    // Never on another surface (the door frame gave 20 or 106 mm): within 5 % here, whatever the
    // sensor's own scale; within 2 % is counted (the depth's own scale: see below).
    CHECK(std::abs(pitch / kSquareMm - 1.0) < 0.05);
    within_2 += std::abs(pitch / kSquareMm - 1.0) <= 0.02 ? 1 : 0;
  }
  std::cout << fmt::format("kinect2_ir: OpenCV finds the board in {} of {} frames; gantrycal finds it in {} of them "
                           "with all 35 markers measured in {}; pitch within 2 % of {} mm in {}\n",
                           reference, names.size(), found, measured, kSquareMm, within_2);
  CHECK(reference >= 32);  // as the README measured (33 with these exact flags)
  CHECK(found == reference);
  CHECK(measured == reference);

  // The planar segments are only where the markers are looked for first: without them (the
  // whole image searched at once) every frame gives the same markers.
  pipeline::PipelineConfig whole_image;
  whole_image.set("segment.max_planes=0");
  // And the pitch is the depth's own: the markers read from the raw cloud around them (the
  // published area ratio, no plane) give it within 1 %. A Kinect v2 reads short by a few per cent
  // at 1-1.4 m (its depth and the intrinsics given); a robot's moves measure and correct such a
  // sensor scale in a calibration (docs/accuracy.md, "Real scenes").
  pipeline::PipelineConfig raw = whole_image;
  raw.set("interpolate.method=area_ratio");
  const auto searched = pipeline::runCaptureStages(ds, whole_image);
  const auto area_ratio = pipeline::runCaptureStages(ds, raw);
  double raw_sum = 0, plane_sum = 0;
  int compared = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto& c = captures[k];
    if (!c.ok) continue;
    INFO("frame " << names[k]);
    const auto& w = searched[k];
    REQUIRE(w.ok);
    CHECK(w.found_in_region == 0);
    CHECK(w.markers_valid == c.markers_valid);
    CHECK(pitchMm(w) == Approx(pitchMm(c)).margin(0.05));
    const auto& a = area_ratio[k];
    REQUIRE(a.ok);
    if (a.markers_valid >= 20) {
      CHECK(pitchMm(a) == Approx(pitchMm(c)).epsilon(0.02));
      raw_sum += pitchMm(a);
      plane_sum += pitchMm(c);
      ++compared;
    }
  }
  REQUIRE(compared >= 25);
  std::cout << fmt::format("kinect2_ir: mean pitch over {} frames {:.3f} mm from the raw cloud (area ratio), {:.3f} mm "
                           "on the fitted plane (ray_plane)\n",
                           compared, raw_sum / compared, plane_sum / compared);
  CHECK(plane_sum / compared == Approx(raw_sum / compared).epsilon(0.005));
}
