// Accuracy of the per-capture stages (filters/) against the simulator's ground truth, at the
// issue's operating point: 1280 x 1024, a 9 x 7 board, ~0.24 mm per pixel. The figures printed
// with GANTRYCAL_PRINT_FIGURES=1 are the ones in docs/accuracy.md. The stages run as gantrycal
// calibrate runs them (pipeline::runCaptureStages with the default PipelineConfig), so the figures
// are those of the shipped configuration.
#include "test_support.h"

#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

namespace gp = gantrycal::pipeline;
using gantrycal::calib::Board;

namespace {
bool printFigures() { return std::getenv("GANTRYCAL_PRINT_FIGURES") != nullptr; }

// The true board plane of one capture, through the true marker positions (sensor frame).
Eigen::Vector3d truePlaneNormal(const gp::TruthCapture& c) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& m : c.markers) mean += m.sensor_mm;
  mean /= static_cast<double>(c.markers.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& m : c.markers) cov += (m.sensor_mm - mean) * (m.sensor_mm - mean).transpose();
  Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
  return n.dot(mean) > 0 ? Eigen::Vector3d(-n) : n;
}

struct Figures {
  double uv_rms_px = 0, ray_rms_mm = 0, area_rms_mm = 0, hole_max_mm = 0, normal_max_deg = 0, plane_rms_mm = 0;
  int markers = 0, area_valid = 0, hole_markers = 0;
};

// Simulates a dataset and runs the per-capture stages on every capture, as calibrate runs them
// (runCaptureStages: segment, extract, plane, interpolate), once with each interpolation method.
Figures run(gp::SimulatorOptions o, const std::string& name) {
  o.command_line = "test_stage_accuracy " + name;
  const auto sim = gp::simulateDataset(o, gantrycal::test::scratchDir("stage_accuracy_" + name));
  gp::RunOptions quiet;
  quiet.thumbnails = false;
  const gp::PipelineConfig config;  // the shipped defaults: ray_plane
  gp::PipelineConfig area_config;
  area_config.set("interpolate.method=area_ratio");
  const auto ray = gp::runCaptureStages(sim.dataset, config, quiet);
  const auto area = gp::runCaptureStages(sim.dataset, area_config, quiet);
  Figures f;
  double uv_ss = 0, ray_ss = 0, area_ss = 0;
  int ray_n = 0;
  for (std::size_t k = 0; k < sim.dataset.captures.size(); ++k) {
    const auto& truth = sim.truth.captures[k];
    const auto& c = ray[k];
    CAPTURE(name, c.id);
    INFO(c.error);
    REQUIRE(c.ok);
    REQUIRE(area[k].ok);
    const Eigen::Vector3d n_true = truePlaneNormal(truth);
    f.normal_max_deg = std::max(f.normal_max_deg, std::acos(std::min(1.0, c.plane.normal.dot(n_true))) * 180.0 / M_PI);
    f.plane_rms_mm = std::max(f.plane_rms_mm, c.plane_rms_mm);
    REQUIRE(static_cast<int>(c.markers.size()) == sim.dataset.board.markerCount());
    REQUIRE(area[k].markers.size() == c.markers.size());
    for (std::size_t i = 0; i < c.markers.size(); ++i) {
      const auto& m = c.markers[i];
      const auto& t = truth.markers[static_cast<std::size_t>(m.id)];
      uv_ss += (Eigen::Vector2d(m.u, m.v) - t.uv_px).squaredNorm();
      ++f.markers;
      REQUIRE(m.valid());
      const double e_ray = (m.getVector3fMap().cast<double>() - t.sensor_mm).norm();
      if (t.in_hole) {
        ++f.hole_markers;
        f.hole_max_mm = std::max(f.hole_max_mm, e_ray);
      } else {
        ray_ss += e_ray * e_ray;
        ++ray_n;
      }
      if (area[k].markers[i].valid()) {
        area_ss += (area[k].markers[i].getVector3fMap().cast<double>() - t.sensor_mm).squaredNorm();
        ++f.area_valid;
      }
    }
  }
  f.uv_rms_px = std::sqrt(uv_ss / f.markers);
  f.ray_rms_mm = std::sqrt(ray_ss / std::max(1, ray_n));
  f.area_rms_mm = std::sqrt(area_ss / std::max(1, f.area_valid));
  if (printFigures())
    std::cout << "FIGURE stages " << name << ": uv rms " << f.uv_rms_px << " px, ray_plane rms " << f.ray_rms_mm
              << " mm, area_ratio rms " << f.area_rms_mm << " mm (" << f.area_valid << "/" << f.markers
              << " usable), hole markers " << f.hole_markers << " max " << f.hole_max_mm << " mm, normal max "
              << f.normal_max_deg << " deg, plane rms max " << f.plane_rms_mm << " mm\n";
  return f;
}

gp::SimulatorOptions operatingPoint(gp::Pattern pattern, double depth_noise_mm) {
  gp::SimulatorOptions o;  // "good": 1280 x 1024, 9 x 7 markers, 20 mm spacing, ~0.24 mm/px
  o.seed = 20240611;
  o.board.pattern = pattern;
  o.board.spacing_mm = pattern == gp::Pattern::asymmetric_circles ? 30.0 : 20.0;
  if (pattern == gp::Pattern::asymmetric_circles) o.board.rows = 11, o.board.cols = 5;
  o.render.depth_noise_mm = depth_noise_mm;
  o.check_count = 4;
  return o;
}
}  // namespace

TEST_CASE("Stage accuracy on simulated chessboard captures, depth noise 0.05 and 0.25 mm", "[pipeline][accuracy]") {
  const Figures low = run(operatingPoint(gp::Pattern::chessboard, 0.05), "chessboard_0.05");
  CHECK(low.uv_rms_px <= 0.03);
  CHECK(low.ray_rms_mm <= 0.01);
  CHECK(low.area_rms_mm > 2.0 * low.ray_rms_mm);
  CHECK(low.normal_max_deg <= 0.01);
  const Figures high = run(operatingPoint(gp::Pattern::chessboard, 0.25), "chessboard_0.25");
  CHECK(high.uv_rms_px <= 0.03);
  CHECK(high.ray_rms_mm <= 0.02);
  CHECK(high.area_rms_mm > 2.0 * high.ray_rms_mm);
  CHECK(high.normal_max_deg <= 0.01);
}

TEST_CASE("Stage accuracy on simulated circle grids: symmetric, and asymmetric printed light on dark", "[pipeline][accuracy]") {
  auto o = operatingPoint(gp::Pattern::circles, 0.05);
  const Figures sym = run(o, "circles_0.05");
  CHECK(sym.uv_rms_px <= 0.03);
  CHECK(sym.ray_rms_mm <= 0.01);
  CHECK(sym.normal_max_deg <= 0.01);
  auto a = operatingPoint(gp::Pattern::asymmetric_circles, 0.05);
  a.print = gantrycal::calib::Polarity::light_on_dark;
  const Figures asym = run(a, "asymmetric_circles_light_on_dark_0.05");
  CHECK(asym.uv_rms_px <= 0.03);
  CHECK(asym.ray_rms_mm <= 0.01);
}

TEST_CASE("ray_plane measures markers under NaN hole blobs within 0.03 mm", "[pipeline][accuracy]") {
  auto o = operatingPoint(gp::Pattern::chessboard, 0.05);
  o.holes_on_markers_per_capture = 3;
  o.hole_radius_px = 8.0;
  const Figures f = run(o, "chessboard_holes_0.05");
  CHECK(f.hole_markers >= 3);
  CHECK(f.hole_max_mm <= 0.03);
  CHECK(f.area_valid < f.markers);  // area_ratio loses them
}

TEST_CASE("Stage accuracy on simulated ChArUco captures: no half-pixel offset", "[pipeline][accuracy][charuco]") {
  // 10 x 8 squares of 20 mm (markers 15 mm, DICT_5X5_100): 9 x 7 = 63 corners 20 mm apart, the
  // chessboard's operating point. Issue 12 part 11: the corners were (+0.48, +0.48) px off, which
  // the image RMS and ray_plane limits below would not let through (0.68 px, ~0.16 mm).
  auto o = operatingPoint(gp::Pattern::charuco, 0.05);
  o.board.squares_x = 10;
  o.board.squares_y = 8;
  o.board.square_mm = 20.0;
  o.board.marker_mm = 15.0;
  o.board.dictionary = "DICT_5X5_100";
  const Figures f = run(o, "charuco_0.05");
  CHECK(f.markers == 3 * 63);
  CHECK(f.uv_rms_px <= 0.03);
  CHECK(f.ray_rms_mm <= 0.01);
  CHECK(f.area_rms_mm > 2.0 * f.ray_rms_mm);
  CHECK(f.normal_max_deg <= 0.01);
}
