// The benchmarks of issue 6 ("Benchmarks and the performance budget"), side by side in one run on
// simulated captures made at startup (pipeline::simulateDataset, 1280x1024 and 2448x2048,
// binary_compressed PCD, into a temporary folder removed at exit). The ratios of the budget are
// printed at the end by bench_main.cpp's listener; docs/benchmarks.md has the figures.
// Every file of gantrycal_bench enables benchmarking before including Catch (bench_main.cpp too).
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/calib/eye_in_hand/synthetic.h>
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>

#include "bench_support.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace gantrycal;
using bench::SimulatedSet;
using bench::simulated;

namespace {

// The stages as `gantrycal calibrate` sets them up: filters::configure() with the default
// PipelineConfig, as pipeline/src/runner.cpp does, so the figures measure the shipped configuration.
const pipeline::PipelineConfig& shipped() {
  static const pipeline::PipelineConfig config;
  return config;
}

filters::Capture load(const SimulatedSet& set, std::size_t index) {
  filters::CaptureLoadOptions options;
  options.units = shipped().load.cloud_units.value_or(set.dataset.cloud_units);
  return filters::loadCapture(set.dataset.captures.at(index).cloud, options);
}

filters::PlaneSegmentationResult segment(const SimulatedSet& set, const filters::Capture& capture) {
  filters::PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(capture.cloud);
  filters::configure(seg, shipped().segment, set.dataset.board);
  return seg.segment();
}

filters::MarkerExtractionResult extract(const SimulatedSet& set, const filters::Capture& capture,
                                        const std::vector<cv::Point2f>& region,
                                        pcl::PointCloud<filters::PointMarker>& markers) {
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(capture.cloud);
  ext.setInputImage(capture.image);
  filters::configure(ext, shipped().extract, set.dataset.board);
  ext.setBoardRegion(region);
  markers.clear();
  return ext.extract(markers);
}

filters::BoardPlaneEstimationResult fitPlane(const SimulatedSet& set, const filters::Capture& capture,
                                             const filters::PlaneSegmentationResult& segments,
                                             const pcl::PointCloud<filters::PointMarker>::ConstPtr& markers) {
  filters::BoardPlaneEstimation<pcl::PointXYZ> est;
  est.setInputCloud(capture.cloud);
  est.setInputMarkers(markers);
  est.setInputImage(capture.image);
  filters::configure(est, shipped().plane, set.dataset.board);
  est.setPlaneSegments(segments.planes());
  return est.estimate();
}

// The shipped interpolation parameters with `method`: both methods are measured.
filters::MarkerInterpolationResult interpolate(const filters::Capture& capture, const filters::BoardPlane& plane,
                                               const pcl::PointCloud<filters::PointMarker>::ConstPtr& markers,
                                               filters::InterpolationMethod method,
                                               pcl::PointCloud<filters::PointMarker>& out) {
  filters::MarkerInterpolation<pcl::PointXYZ> interp;
  interp.setInputCloud(capture.cloud);
  interp.setInputMarkers(markers);
  filters::MarkerInterpolationOptions options = shipped().interpolate;
  options.method = method;
  filters::configure(interp, options);
  interp.setBoardPlane(plane);
  return interp.compute(out);
}

// RMS distance of each found point to the nearest true marker projection, px.
double rmsToTruth(const std::vector<cv::Point2f>& found, const pipeline::TruthCapture& truth) {
  if (found.empty()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
  for (const auto& p : found) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& m : truth.markers) {
      const double du = p.x - m.uv_px.x(), dv = p.y - m.uv_px.y();
      best = std::min(best, du * du + dv * dv);
    }
    sum += best;
  }
  return std::sqrt(sum / static_cast<double>(found.size()));
}

// The file into memory in one read: the floor of any loader.
std::size_t readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> bytes(static_cast<std::size_t>(fs::file_size(file)));
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return static_cast<std::size_t>(in.gcount());
}

}  // namespace

TEST_CASE("load: gantrycal::filters::loadCapture vs bare PCL vs reading the bytes", "[bench][load]") {
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    const fs::path file = set.dataset.captures.at(0).cloud;
    REQUIRE(readBytes(file) > 0);
    std::printf("load %s: %s, %.1f MB\n", set.size.c_str(), file.filename().c_str(), fs::file_size(file) / 1e6);
    BENCHMARK("load " + set.size + ": read the file's bytes") { return readBytes(file); };
    BENCHMARK("load " + set.size + ": pcl::io::loadPCDFile<PointXYZRGB>") {
      pcl::PointCloud<pcl::PointXYZRGB> cloud;
      pcl::io::loadPCDFile<pcl::PointXYZRGB>(file.string(), cloud);
      return cloud.size();
    };
    BENCHMARK("load " + set.size + ": gantrycal::filters::loadCapture") { return load(set, 0).valid_points; };
  }
}

TEST_CASE("per-capture stages: segment, extract, plane, interpolate", "[bench][stages]") {
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    const filters::Capture capture = load(set, 0);
    const filters::PlaneSegmentationResult segments = segment(set, capture);
    REQUIRE(segments.ok);
    auto markers = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
    const filters::MarkerExtractionResult found = extract(set, capture, segments.region_polygon, *markers);
    REQUIRE(found.ok);
    REQUIRE(found.markers_found == set.dataset.board.markerCount());
    const filters::BoardPlaneEstimationResult plane = fitPlane(set, capture, segments, markers);
    REQUIRE(plane.ok);

    BENCHMARK("segment " + set.size + ": PlaneSegmentation") { return segment(set, capture).inliers.indices.size(); };
    BENCHMARK("extract " + set.size + ": MarkerExtraction chessboard, board region") {
      pcl::PointCloud<filters::PointMarker> out;
      return extract(set, capture, segments.region_polygon, out).markers_found;
    };
    BENCHMARK("plane " + set.size + ": BoardPlaneEstimation, 63 markers") {
      return fitPlane(set, capture, segments, markers).inliers.indices.size();
    };
    for (const auto method : {filters::InterpolationMethod::ray_plane, filters::InterpolationMethod::area_ratio}) {
      pcl::PointCloud<filters::PointMarker> out;
      REQUIRE(interpolate(capture, plane.plane, markers, method, out).ok);
      BENCHMARK("interpolate " + set.size + ": " + std::string(toString(method)) + ", 63 markers") {
        pcl::PointCloud<filters::PointMarker> measured;
        return interpolate(capture, plane.plane, markers, method, measured).markers_valid;
      };
    }
  }
}

TEST_CASE("circle grid extraction, 2448x2048", "[bench][circles]") {
  const SimulatedSet& set = simulated().circles();
  const filters::Capture capture = load(set, 0);
  const filters::PlaneSegmentationResult plane = segment(set, capture);
  REQUIRE(plane.ok);
  pcl::PointCloud<filters::PointMarker> markers;
  REQUIRE(extract(set, capture, plane.region_polygon, markers).ok);
  REQUIRE(static_cast<int>(markers.size()) == set.dataset.board.markerCount());
  std::vector<cv::Point2f> found;
  for (const auto& m : markers) found.emplace_back(m.u, m.v);
  std::printf("accuracy 2448x2048 circles (RMS to truth, %zu centres): MarkerExtraction %.4f px\n", found.size(),
              rmsToTruth(found, set.sim.truth.captures.at(0)));
  BENCHMARK("extract 2448x2048: MarkerExtraction circles, board region") {
    pcl::PointCloud<filters::PointMarker> out;
    return extract(set, capture, plane.region_polygon, out).markers_found;
  };
}

TEST_CASE("extraction vs cv::findChessboardCornersSB on the full 2448x2048 image", "[bench][opencv]") {
  const SimulatedSet& set = simulated().get(2448);
  const filters::Capture capture = load(set, 0);
  const cv::Size pattern(set.dataset.board.cols, set.dataset.board.rows);

  // Accuracy, once: RMS distance to the simulator's true projections.
  std::vector<cv::Point2f> ours, opencv;
  pcl::PointCloud<filters::PointMarker> markers;
  REQUIRE(extract(set, capture, {}, markers).ok);
  for (const auto& m : markers) ours.emplace_back(m.u, m.v);
  REQUIRE(cv::findChessboardCornersSB(capture.image, pattern, opencv));
  REQUIRE(opencv.size() == ours.size());
  const auto& truth = set.sim.truth.captures.at(0);
  std::printf("accuracy 2448x2048 (RMS to truth, %zu corners): MarkerExtraction %.4f px, "
              "findChessboardCornersSB %.4f px\n",
              ours.size(), rmsToTruth(ours, truth), rmsToTruth(opencv, truth));

  BENCHMARK("extract 2448x2048: cv::findChessboardCornersSB, full image") {
    std::vector<cv::Point2f> corners;
    return cv::findChessboardCornersSB(capture.image, pattern, corners);
  };
  BENCHMARK("extract 2448x2048: MarkerExtraction chessboard, whole image") {
    pcl::PointCloud<filters::PointMarker> out;
    return extract(set, capture, {}, out).markers_found;
  };
}

TEST_CASE("solve: closed form and with refinement, 3 captures x 63 markers", "[bench][solve]") {
  const calib::SyntheticScene scene = calib::goodCellScene(3, 60.0, 4);
  const calib::HandEyeProblem problem = calib::makeSyntheticProblem(scene, 1);
  REQUIRE(problem.observations.size() == 3u * 63u);
  calib::SolveOptions closed;
  closed.refine = false;
  const calib::SolveOptions refined;  // refine = true
  REQUIRE(calib::solveHandEye(problem, closed).ok());
  REQUIRE(calib::solveHandEye(problem, refined).ok());
  REQUIRE(calib::solveHandEye(problem, refined).refined);

  BENCHMARK("solve 3x63: closed form (refine=false)") { return calib::solveHandEye(problem, closed).ok(); };
  BENCHMARK("solve 3x63: with refinement") { return calib::solveHandEye(problem, refined).ok(); };
}

namespace {

// The per-capture stages on a loaded capture as calibrate runs them now (issue 24): the planar
// segments as hints (coarse, 10 000 RANSAC samples), the markers in the first region, the
// board's plane from the cloud around the markers, ray_plane with the off-plane test.
int stagesNow(const SimulatedSet& set, const filters::Capture& capture) {
  const filters::PlaneSegmentationResult segments = segment(set, capture);
  auto markers = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(capture.cloud);
  ext.setInputImage(capture.image);
  filters::configure(ext, shipped().extract, set.dataset.board);
  ext.setBoardRegions(segments.regions());
  if (!ext.extract(*markers).ok) return -1;
  const filters::BoardPlaneEstimationResult plane = fitPlane(set, capture, segments, markers);
  filters::MarkerInterpolation<pcl::PointXYZ> interp;
  interp.setInputCloud(capture.cloud);
  interp.setInputMarkers(markers);
  filters::configure(interp, shipped().interpolate);
  interp.setBoardPlane(plane.plane);
  interp.setPlaneToleranceMm(plane.threshold_mm);
  pcl::PointCloud<filters::PointMarker> out;
  return interp.compute(out).markers_valid;
}

// The same stages as they ran before issue 24, with today's classes set up as they were then: the
// nearest large plane as the board (40 000 RANSAC samples, refit on the full grid), the markers
// in its region only, ray_plane on that plane.
int stagesBefore(const SimulatedSet& set, const filters::Capture& capture) {
  filters::PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(capture.cloud);
  filters::PlaneSegmentationOptions options = shipped().segment;
  options.full_grid_refit = true;
  filters::configure(seg, options, set.dataset.board);
  seg.setMaxSamplePoints(40000);
  const filters::PlaneSegmentationResult board = seg.segment();
  if (!board.ok) return -1;
  auto markers = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(capture.cloud);
  ext.setInputImage(capture.image);
  filters::configure(ext, shipped().extract, set.dataset.board);
  ext.setBoardRegion(board.region_polygon);
  ext.setSearchWholeImage(false);
  if (!ext.extract(*markers).ok) return -1;
  filters::MarkerInterpolation<pcl::PointXYZ> interp;
  interp.setInputCloud(capture.cloud);
  interp.setInputMarkers(markers);
  filters::configure(interp, shipped().interpolate);
  interp.setBoardPlane(board.plane);
  pcl::PointCloud<filters::PointMarker> out;
  return interp.compute(out).markers_valid;
}

}  // namespace

TEST_CASE("per-capture stages: now against before issue 24 side by side", "[bench][stages]") {
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    const filters::Capture capture = load(set, 0);
    REQUIRE(stagesNow(set, capture) == set.dataset.board.markerCount());
    REQUIRE(stagesBefore(set, capture) == set.dataset.board.markerCount());
    BENCHMARK("stages " + set.size + ": before issue 24 (nearest plane as the board)") {
      return stagesBefore(set, capture);
    };
    BENCHMARK("stages " + set.size + ": now (segments as hints, plane from the markers)") {
      return stagesNow(set, capture);
    };
  }
}

TEST_CASE("per-capture stages as calibrate runs them: one capture", "[bench][stages]") {
  // runCaptureStages on the first capture (load, segment, extract, plane, interpolate and the
  // report's thumbnail): the per-capture time issue 24 holds to today's.
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    pipeline::Dataset one = set.dataset;
    one.captures.resize(1);
    const pipeline::PipelineConfig config;
    REQUIRE(pipeline::runCaptureStages(one, config).front().ok);
    BENCHMARK("capture " + set.size + ": runCaptureStages, one capture") {
      return pipeline::runCaptureStages(one, config).front().markers_valid;
    };
  }
}

TEST_CASE("whole pipeline: runCalibration on 3 captures", "[bench][pipeline]") {
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    REQUIRE(set.dataset.captures.size() == 3u);
    const pipeline::PipelineConfig config;
    const pipeline::CalibrationRun run = pipeline::runCalibration(set.dataset, config);
    REQUIRE(run.ok);
    std::printf("\nrunCalibration %s, stage times of one run (s; per-capture stages summed over the 3 captures):",
                set.size.c_str());
    for (const auto& [stage, seconds] : run.timings_s) std::printf(" %s %.3f", stage.c_str(), seconds);
    std::printf("\n");
    BENCHMARK("pipeline " + set.size + ": runCalibration, 3 captures") {
      return pipeline::runCalibration(set.dataset, config).ok;
    };
  }
}
