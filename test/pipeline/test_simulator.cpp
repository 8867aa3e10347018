// The simulator (pipeline/simulator.h): determinism, its geometry checked against what it drew
// (without any detector), its output formats, its noise features and its option checks.
#include <gantrycal/calib/angles.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/simulator.h>
#include <gantrycal/pipeline/truth.h>

#include "test_support.h"

#include <Eigen/Dense>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;

namespace {

/// The "ideal" preset at a small resolution: no noise, so geometry can be checked tightly.
SimulatorOptions quiet(int width = 640, int height = 512) {
  SimulatorOptions o = simulatorPreset("ideal");
  o.width_px = width;
  o.height_px = height;
  return o;
}

/// quiet(), drawn for sub-pixel geometry checks: supersampled 4x, a little blur, 16-bit images,
/// the image as the cloud's colour.
SimulatorOptions quietDrawnFine() {
  SimulatorOptions o = quiet();
  o.render.supersample = 4;
  o.render.blur_sigma_px = 0.8;
  o.render.image_bits = 16;
  o.cloud_colour = CloudColour::image;
  return o;
}

std::string fileBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The capture's image as float grey levels (from the PNG, or the PCD's rgb / intensity field).
cv::Mat loadImage(const SimulationResult& r, std::size_t k) {
  const CaptureSpec& c = r.dataset.captures.at(k);
  cv::Mat image;
  if (c.image) {
    image = cv::imread(c.image->string(), cv::IMREAD_UNCHANGED);
  } else {
    pcl::PointCloud<pcl::PointXYZRGB> cloud;
    REQUIRE(pcl::io::loadPCDFile(c.cloud.string(), cloud) == 0);
    image.create(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC1);
    for (int v = 0; v < image.rows; ++v) {
      for (int u = 0; u < image.cols; ++u) image.at<std::uint8_t>(v, u) = cloud.at(u, v).r;
    }
  }
  REQUIRE(!image.empty());
  cv::Mat f;
  image.convertTo(f, CV_64F);
  return f;
}

pcl::PointCloud<pcl::PointXYZ> loadXYZ(const fs::path& file) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  REQUIRE(pcl::io::loadPCDFile(file.string(), cloud) == 0);
  return cloud;
}

double bilinear(const cv::Mat& image, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const double fu = u - u0;
  const double fv = v - v0;
  return (1 - fu) * (1 - fv) * image.at<double>(v0, u0) + fu * (1 - fv) * image.at<double>(v0, u0 + 1) +
         (1 - fu) * fv * image.at<double>(v0 + 1, u0) + fu * fv * image.at<double>(v0 + 1, u0 + 1);
}

/// The saddle of the intensity near `start`: the stationary point of the quadratic
/// a x^2 + b xy + c y^2 + d x + e y + f fitted to `smoothed` over a (2 radius + 1)^2 window,
/// re-centred on the estimate a few times (a window centred on the saddle is unbiased by symmetry).
Eigen::Vector2d saddle(const cv::Mat& smoothed, const Eigen::Vector2d& start, int radius) {
  Eigen::Vector2d centre(std::round(start.x()), std::round(start.y()));
  const int n = (2 * radius + 1) * (2 * radius + 1);
  for (int iteration = 0; iteration < 4; ++iteration) {
    Eigen::MatrixXd a(n, 6);
    Eigen::VectorXd b(n);
    int i = 0;
    for (int dv = -radius; dv <= radius; ++dv) {
      for (int du = -radius; du <= radius; ++du) {
        const double x = du;
        const double y = dv;
        a.row(i) << x * x, x * y, y * y, x, y, 1.0;
        b[i] = bilinear(smoothed, centre.x() + du, centre.y() + dv);
        ++i;
      }
    }
    const Eigen::VectorXd q = a.colPivHouseholderQr().solve(b);
    Eigen::Matrix2d h;
    h << 2 * q[0], q[1], q[1], 2 * q[2];
    const Eigen::Vector2d step = h.inverse() * -Eigen::Vector2d(q[3], q[4]);
    if (step.norm() > radius) break;  // not a saddle here: leave it to the caller's check
    centre += step;
  }
  return centre;
}

/// Chessboard-like corners (chessboard, ChArUco): the quadrants around each true projection
/// alternate dark / light as drawn, and the saddle of the intensity is at the projection.
void checkSaddles(const SimulationResult& r, double quadrant_px, double tolerance_px) {
  const Truth& truth = r.truth;
  for (std::size_t k = 0; k < truth.captures.size(); ++k) {
    const cv::Mat image = loadImage(r, k);
    cv::Mat smoothed;
    cv::GaussianBlur(image, smoothed, cv::Size(0, 0), 1.5);
    double worst = 0.0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& m : truth.captures[k].markers) {
      const Eigen::Vector2d uv = m.uv_px;
      const double tl = bilinear(image, uv.x() - quadrant_px, uv.y() - quadrant_px);
      const double tr = bilinear(image, uv.x() + quadrant_px, uv.y() - quadrant_px);
      const double bl = bilinear(image, uv.x() - quadrant_px, uv.y() + quadrant_px);
      const double br = bilinear(image, uv.x() + quadrant_px, uv.y() + quadrant_px);
      // Chessboard: the square up-left of inner corner [r, c] is dark when r + c is even.
      // ChArUco (OpenCV): square (0, 0) is black and corner id (x, y) has square (x, y) up-left,
      // so the same rule holds.
      const int rr = m.marker.isId() ? m.marker.id / truth.board.cols : m.marker.row;
      const int cc = m.marker.isId() ? m.marker.id % truth.board.cols : m.marker.col;
      const bool up_left_dark = ((rr + cc) % 2 == 0) != (truth.options.print == calib::Polarity::light_on_dark);
      INFO("capture " << truth.captures[k].id << " marker " << m.marker.toString() << " tl " << tl << " tr " << tr
                      << " bl " << bl << " br " << br);
      const double lo_max = up_left_dark ? std::max(tl, br) : std::max(tr, bl);
      const double hi_min = up_left_dark ? std::min(tr, bl) : std::min(tl, br);
      CHECK(hi_min > 2.0 * lo_max);
      const Eigen::Vector2d s = saddle(smoothed, uv, 3);
      worst = std::max(worst, (s - uv).norm());
      mean += (s - uv) / static_cast<double>(truth.captures[k].markers.size());
      CHECK((s - uv).norm() < tolerance_px);
    }
    // No systematic offset (e.g. a half-pixel slip of the pixel-centre convention).
    INFO("worst saddle distance " << worst << " px, mean offset " << mean.transpose());
    CHECK(worst < tolerance_px);
    CHECK(mean.norm() < 0.2 * tolerance_px);
  }
}

/// Circle grids: the intensity-weighted centroid of the blob around each true projection.
void checkCircleCentroids(const SimulationResult& r, bool light_on_dark, double tolerance_px) {
  const Truth& truth = r.truth;
  const int cols = truth.board.cols;
  for (std::size_t k = 0; k < truth.captures.size(); ++k) {
    const cv::Mat image = loadImage(r, k);
    const auto& ms = truth.captures[k].markers;
    const double pitch = (ms[1].uv_px - ms[0].uv_px).norm();  // along a row
    const bool asymmetric = truth.board.pattern == Pattern::asymmetric_circles;
    const int half = static_cast<int>(std::floor((asymmetric ? 0.34 : 0.45) * pitch));
    double worst = 0.0;
    for (const auto& m : ms) {
      const int u0 = static_cast<int>(std::lround(m.uv_px.x()));
      const int v0 = static_cast<int>(std::lround(m.uv_px.y()));
      // Background: a plane fitted to the window's rim (the shading falls off across the image).
      Eigen::MatrixXd rim_a(8 * half + 4, 3);
      Eigen::VectorXd rim_b(8 * half + 4);
      int n_rim = 0;
      for (int d = -half; d <= half; ++d) {
        for (const auto& [du, dv] :
             {std::pair{d, -half}, std::pair{d, half}, std::pair{-half, d}, std::pair{half, d}}) {
          rim_a.row(n_rim) << 1.0, du, dv;
          rim_b[n_rim] = image.at<double>(v0 + dv, u0 + du);
          ++n_rim;
        }
      }
      const Eigen::Vector3d plane = rim_a.topRows(n_rim).colPivHouseholderQr().solve(rim_b.head(n_rim));
      double sw = 0.0;
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (int dv = -half; dv <= half; ++dv) {
        for (int du = -half; du <= half; ++du) {
          const double value = image.at<double>(v0 + dv, u0 + du);
          const double background = plane[0] + plane[1] * du + plane[2] * dv;
          const double w = std::max(0.0, light_on_dark ? value - background : background - value);
          sw += w;
          sum += w * Eigen::Vector2d(u0 + du, v0 + dv);
        }
      }
      REQUIRE(sw > 0.0);
      const Eigen::Vector2d centroid = sum / sw;
      worst = std::max(worst, (centroid - m.uv_px).norm());
      INFO("capture " << truth.captures[k].id << " marker " << m.marker.toString() << " (index "
                      << m.marker.row * cols + m.marker.col << ")");
      CHECK((centroid - m.uv_px).norm() < tolerance_px);
    }
    INFO("worst centroid distance " << worst << " px");
    CHECK(worst < tolerance_px);
  }
}

/// Capture k of a simulated dataset as gantrycal loads it (PCD, PLY or depth map + dataset.yaml's sensor:).
filters::Capture loadSimulated(const SimulationResult& r, std::size_t k) {
  const Dataset ds = loadDataset(r.dataset_file);
  return filters::loadCapture(ds.captures.at(k).source(), captureLoadOptions(ds, ds.captures.at(k)));
}

/// The centre of the board's top in base: for a chessboard (its margins alike all round) the mean
/// of its markers.
Eigen::Vector3d boardCentre(const Truth& t) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& [marker, base] : t.markers_base_mm) sum += base;
  return sum / static_cast<double>(t.markers_base_mm.size());
}

/// A base point in capture k's sensor frame.
Eigen::Vector3d toSensor(const Truth& t, std::size_t k, const Eigen::Vector3d& base) {
  return t.tool_R_sensor.transpose() * (base - t.captures[k].robot_true_mm - t.tool_t_sensor_mm);
}

Eigen::Vector3d toBase(const Truth& t, std::size_t k, const pcl::PointXYZ& p) {
  return t.captures[k].robot_true_mm + t.tool_R_sensor * Eigen::Vector3d(p.x, p.y, p.z) + t.tool_t_sensor_mm;
}

}  // namespace

TEST_CASE("simulator: the same seed writes byte-identical files, another seed does not", "[simulator]") {
  SimulatorOptions o = simulatorPreset("paper");
  o.width_px = 320;
  o.height_px = 256;
  o.holes_on_markers_per_capture = 1;
  o.hole_radius_px = 4;
  const auto a = simulateDataset(o, test::scratchDir("sim_determinism_a"));
  const auto b = simulateDataset(o, test::scratchDir("sim_determinism_b"));
  o.seed += 1;
  const auto c = simulateDataset(o, test::scratchDir("sim_determinism_c"));
  std::vector<fs::path> files{a.dataset_file, a.truth_file};
  for (const auto& cap : a.dataset.captures) files.push_back(cap.cloud);
  REQUIRE(files.size() == 5);
  const fs::path dir_a = a.dataset_file.parent_path();
  for (const auto& f : files) {
    const fs::path rel = fs::relative(f, dir_a);
    INFO(rel.string());
    const std::string bytes = fileBytes(f);
    CHECK(!bytes.empty());
    CHECK(bytes == fileBytes(b.dataset_file.parent_path() / rel));
  }
  CHECK(fileBytes(a.dataset.captures[0].cloud) != fileBytes(c.dataset.captures[0].cloud));
  CHECK(fileBytes(a.truth_file) != fileBytes(c.truth_file));
}

TEST_CASE("simulator: truth markers satisfy p_base = r_k + R p_sensor + t and project to uv", "[simulator]") {
  SimulatorOptions o = simulatorPreset("paper");
  o.width_px = 320;
  o.height_px = 256;
  o.k1 = -0.08;
  o.k2 = 0.01;
  o.moves_mm = {{60, 0, 0}, {0, 60, 0}, {30, -20, 25}, {-40, 0, -15}};
  o.gantry_scale_error_ppm = {300, -200, 100};
  o.gantry_nonorthogonality_deg = {0.05, -0.02, 0.03};
  const auto r = simulateDataset(o, test::scratchDir("sim_frames"));
  const Truth truth = loadTruth(r.truth_file);
  REQUIRE(truth.captures.size() == 5);
  REQUIRE(truth.markers_base_mm.size() == 63);
  CHECK(truth.tool_R_sensor.isUnitary(1e-12));
  CHECK(truth.tool_R_sensor.determinant() == Approx(1.0));
  // Looking down with a small tilt.
  CHECK(truth.tool_R_sensor.col(2).z() < -0.99);
  CHECK(truth.gantry_matrix(0, 0) == Approx(1.0003));
  for (const auto& c : truth.captures) {
    REQUIRE(c.markers.size() == truth.markers_base_mm.size());
    for (std::size_t i = 0; i < c.markers.size(); ++i) {
      const auto& m = c.markers[i];
      CHECK(m.marker == truth.markers_base_mm[i].first);
      const Eigen::Vector3d p_base = c.robot_true_mm + truth.tool_R_sensor * m.sensor_mm + truth.tool_t_sensor_mm;
      CHECK((p_base - truth.markers_base_mm[i].second).norm() < 1e-6);
      CHECK((projectToImage(truth.intrinsics, m.sensor_mm) - m.uv_px).norm() < 1e-6);
      CHECK(m.in_image);
      // backProject inverts the distortion.
      const Eigen::Vector3d ray = backProject(truth.intrinsics, m.uv_px.x(), m.uv_px.y());
      CHECK((ray * m.sensor_mm.z() - m.sensor_mm).norm() < 1e-6);
    }
    // True robot = gantry matrix * reported + small noise.
    CHECK((c.robot_true_mm - truth.gantry_matrix * c.robot_reported_mm).norm() < 0.2);
  }
  // Markers on the board's top, a few mm above the table.
  for (const auto& [marker, base] : truth.markers_base_mm) CHECK(base.z() == Approx(truth.board_top_z_mm));
  CHECK(truth.board_top_z_mm - truth.options.table_z_mm == Approx(3.0));

  // dataset.yaml loads strictly and agrees with the truth.
  const Dataset ds = loadDataset(r.dataset_file);
  REQUIRE(ds.captures.size() == 5);
  CHECK(ds.captures[0].id == "origin");
  CHECK(ds.captures[1].id == "x");
  CHECK(ds.captures[2].id == "y");
  for (std::size_t k = 0; k < ds.captures.size(); ++k) {
    CHECK((ds.captures[k].robot_mm - truth.captures[k].robot_reported_mm).norm() < 1e-9);
    CHECK(fs::exists(ds.captures[k].cloud));
  }
  REQUIRE(ds.contacts.size() == 4);
  REQUIRE(ds.checks.size() == 16);
  CHECK(ds.contacts[0].marker == MarkerRef{6, 0, -1});  // the corners first, as in the paper
  for (std::size_t i = 0; i < ds.contacts.size(); ++i) {
    CHECK((ds.contacts[i].base_mm - truth.contacts[i].base_reported_mm).norm() < 1e-6);
    // Reported contact = gantry^-1 (true marker + contact noise).
    const Eigen::Vector3d expected =
        truth.gantry_matrix.inverse() * (truth.contacts[i].base_true_mm + truth.contacts[i].noise_mm);
    CHECK((ds.contacts[i].base_mm - expected).norm() < 1e-6);
  }
  for (const auto& check : ds.checks) {
    for (const auto& contact : ds.contacts) CHECK_FALSE(check.marker == contact.marker);
  }
}

TEST_CASE("simulator: chessboard corners are drawn at their true projections", "[simulator]") {
  SimulatorOptions o = quietDrawnFine();
  SECTION("pinhole") {
    const auto r = simulateDataset(o, test::scratchDir("sim_chessboard"));
    checkSaddles(r, 0.3 * r.truth.board.spacing_mm * 850.0 / 400.0, 0.1);
  }
  SECTION("radial distortion, light on dark, 8-bit rgb in the PCD, a little noise") {
    o.k1 = -0.15;
    o.k2 = 0.05;
    o.print = calib::Polarity::light_on_dark;
    o.render.image_bits = 8;
    o.cloud_colour = CloudColour::rgb;
    o.render.image_noise_dn = 1.0;
    o.render.vignetting = 0.3;
    const auto r = simulateDataset(o, test::scratchDir("sim_chessboard_distorted"));
    checkSaddles(r, 0.3 * r.truth.board.spacing_mm * 850.0 / 400.0, 0.15);
  }
}

TEST_CASE("simulator: circle centroids are at their true projections", "[simulator]") {
  SimulatorOptions o = quietDrawnFine();
  SECTION("symmetric circles, dark on light") {
    o.board.pattern = Pattern::circles;
    const auto r = simulateDataset(o, test::scratchDir("sim_circles"));
    CHECK(r.truth.circle_diameter_mm == Approx(0.5 * r.truth.board.spacing_mm));
    checkCircleCentroids(r, false, 0.05);
  }
  SECTION("asymmetric circles, light on dark (OpenCV's layout: odd rows shifted by half)") {
    o.board.pattern = Pattern::asymmetric_circles;
    o.board.rows = 11;
    o.board.cols = 7;
    o.board.spacing_mm = 24.0;
    o.print = calib::Polarity::light_on_dark;
    const auto r = simulateDataset(o, test::scratchDir("sim_asymmetric"));
    const auto& ms = r.truth.markers_base_mm;
    // Row 1 starts half a spacing along the row, half a spacing down (board rotation aside).
    const Eigen::Vector3d step = ms[7].second - ms[0].second;
    CHECK(std::hypot(step.x(), step.y()) == Approx(std::hypot(12.0, 12.0)).epsilon(1e-9));
    CHECK((ms[1].second - ms[0].second).norm() == Approx(24.0));
    checkCircleCentroids(r, true, 0.05);
  }
}

TEST_CASE("simulator: ChArUco corner ids are where OpenCV's board puts them", "[simulator]") {
  SimulatorOptions o = quiet();
  o.board.pattern = Pattern::charuco;
  o.board.squares_x = 8;
  o.board.squares_y = 6;
  o.board.square_mm = 22.0;
  o.board.marker_mm = 16.0;
  o.board.dictionary = "DICT_5X5_100";
  o.render.supersample = 4;
  o.render.blur_sigma_px = 0.8;
  o.cloud_colour = CloudColour::image;
  const auto r = simulateDataset(o, test::scratchDir("sim_charuco"));
  REQUIRE(r.truth.markers_base_mm.size() == 35);
  CHECK(r.dataset.board.rows == 5);
  CHECK(r.dataset.board.cols == 7);
  // Geometry without a detector: saddles at the true corners, quadrants inside the white rims.
  const double px_per_mm = 850.0 / 400.0;
  checkSaddles(r, 0.5 * 0.5 * (22.0 - 16.0) * px_per_mm, 0.1);
  // The ids agree with OpenCV's own reading of the drawn board.
  const cv::Mat image = cv::imread(r.dataset.captures[0].image->string(), cv::IMREAD_GRAYSCALE);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
  const auto board = cv::aruco::CharucoBoard::create(8, 6, 22.0f, 16.0f, dict);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, dict, corners, ids);
  REQUIRE(ids.size() >= 20);
  cv::Mat charuco_corners;
  cv::Mat charuco_ids;
  cv::aruco::interpolateCornersCharuco(corners, ids, image, board, charuco_corners, charuco_ids);
  REQUIRE(charuco_ids.rows >= 30);
  // A wrong id would be a square (~47 px) off. OpenCV 4.6's interpolated ChArUco corners sit about
  // half a pixel from the drawn saddles (checked above to < 0.1 px), so allow 1.5 px here.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < charuco_ids.rows; ++i) {
    const int id = charuco_ids.at<int>(i);
    const cv::Point2f p = charuco_corners.at<cv::Point2f>(i);
    const Eigen::Vector2d truth_uv = r.truth.captures[0].markers.at(static_cast<std::size_t>(id)).uv_px;
    INFO("corner id " << id);
    CHECK((Eigen::Vector2d(p.x, p.y) - truth_uv).norm() < 1.5);
    mean += (Eigen::Vector2d(p.x, p.y) - truth_uv) / charuco_ids.rows;
  }
  WARN("OpenCV's ChArUco corners minus the true projections, mean: " << mean.transpose() << " px");
}

TEST_CASE("simulator: cloud points at the markers lie on the board's top plane", "[simulator]") {
  SimulatorOptions o = quiet();
  o.render.depth_noise_mm = 0.01;
  const auto r = simulateDataset(o, test::scratchDir("sim_plane"));
  const Truth& t = r.truth;
  for (std::size_t k = 0; k < t.captures.size(); ++k) {
    const auto cloud = loadXYZ(r.dataset.captures[k].cloud);
    REQUIRE(cloud.width == 640);
    REQUIRE(cloud.height == 512);
    for (std::size_t i = 0; i < t.captures[k].markers.size(); ++i) {
      const auto& m = t.captures[k].markers[i];
      const auto& p = cloud.at(static_cast<int>(std::lround(m.uv_px.x())), static_cast<int>(std::lround(m.uv_px.y())));
      REQUIRE(std::isfinite(p.z));
      const Eigen::Vector3d base = t.captures[k].robot_true_mm + t.tool_R_sensor * Eigen::Vector3d(p.x, p.y, p.z) +
                                   t.tool_t_sensor_mm;
      CHECK(std::abs(base.z() - t.board_top_z_mm) < 0.06);
      // ... and within a pixel's footprint (< 0.5 mm here) of the marker.
      CHECK((base - t.markers_base_mm[i].second).head<2>().norm() < 0.5);
    }
  }
}

TEST_CASE("simulator: cloud units m write values 1000 times smaller", "[simulator]") {
  SimulatorOptions o = simulatorPreset("paper");
  o.width_px = 160;
  o.height_px = 128;
  const auto mm = simulateDataset(o, test::scratchDir("sim_units_mm"));
  o.cloud_units = filters::CloudUnits::m;
  const auto m = simulateDataset(o, test::scratchDir("sim_units_m"));
  CHECK(loadDataset(m.dataset_file).cloud_units == filters::CloudUnits::m);
  const auto a = loadXYZ(mm.dataset.captures[1].cloud);
  const auto b = loadXYZ(m.dataset.captures[1].cloud);
  REQUIRE(a.size() == b.size());
  std::size_t valid = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(std::isfinite(a[i].z) == std::isfinite(b[i].z));
    if (!std::isfinite(a[i].z)) continue;
    ++valid;
    CHECK(b[i].z * 1000.0 == Approx(a[i].z).epsilon(1e-6));
    CHECK(b[i].x * 1000.0 == Approx(a[i].x).epsilon(1e-6).margin(1e-4));
  }
  CHECK(valid > a.size() / 2);
}

TEST_CASE("simulator: every PCD encoding and colour field round-trips through PCL", "[simulator]") {
  const std::vector<std::pair<filters::PcdDataFormat, std::string>> encodings{
      {filters::PcdDataFormat::ascii, "ascii"},
      {filters::PcdDataFormat::binary, "binary"},
      {filters::PcdDataFormat::binary_compressed, "binary_compressed"}};
  const std::vector<std::pair<CloudColour, std::string>> fields{{CloudColour::rgb, "rgb"},
                                                                 {CloudColour::rgba, "rgba"},
                                                                 {CloudColour::intensity, "intensity"},
                                                                 {CloudColour::image, "image"}};
  for (const auto& [encoding, encoding_name] : encodings) {
    for (const auto& [field, field_name] : fields) {
      SimulatorOptions o = simulatorPreset("paper");
      o.width_px = 160;
      o.height_px = 128;
      o.pcd_encoding = encoding;
      o.cloud_colour = field;
      const auto r = simulateDataset(o, test::scratchDir("sim_pcd_" + encoding_name + "_" + field_name));
      INFO(encoding_name << " " << field_name);
      const fs::path file = r.dataset.captures[0].cloud;
      // The header says what was asked for.
      std::ifstream in(file);
      std::string header;
      std::string line;
      while (std::getline(in, line) && line.rfind("DATA", 0) != 0) header += line + "\n";
      CHECK(line == "DATA " + encoding_name);
      pcl::PCLPointCloud2 blob;
      REQUIRE(pcl::io::loadPCDFile(file.string(), blob) == 0);
      CHECK(blob.width == 160);
      CHECK(blob.height == 128);
      std::vector<std::string> names;
      for (const auto& f : blob.fields) names.push_back(f.name);
      CHECK(std::find(names.begin(), names.end(), "x") != names.end());
      CHECK(std::find(names.begin(), names.end(), "z") != names.end());
      if (field != CloudColour::image) {
        CHECK(std::find(names.begin(), names.end(), field_name) != names.end());
        CHECK_FALSE(r.dataset.captures[0].image.has_value());
      } else {
        CHECK(names.size() == 3);
        REQUIRE(r.dataset.captures[0].image.has_value());
        const cv::Mat image = cv::imread(r.dataset.captures[0].image->string(), cv::IMREAD_UNCHANGED);
        CHECK(image.cols == 160);
        CHECK(image.rows == 128);
      }
      // Organized, with NaN holes, and the same points whatever the encoding.
      const auto cloud = loadXYZ(file);
      CHECK(cloud.isOrganized());
      CHECK_FALSE(cloud.is_dense);
      if (field == CloudColour::intensity) {
        pcl::PointCloud<pcl::PointXYZI> ci;
        REQUIRE(pcl::io::loadPCDFile(file.string(), ci) == 0);
        float lo = 1e9f;
        float hi = -1e9f;
        for (const auto& p : ci) {
          lo = std::min(lo, p.intensity);
          hi = std::max(hi, p.intensity);
        }
        CHECK(lo < 60.0f);   // dark print
        CHECK(hi > 150.0f);  // light print
      }
      if (field == CloudColour::rgba) {
        pcl::PointCloud<pcl::PointXYZRGBA> ca;
        REQUIRE(pcl::io::loadPCDFile(file.string(), ca) == 0);
        CHECK(ca.at(80, 64).a == 255);
        CHECK(ca.at(80, 64).r == ca.at(80, 64).g);
      }
    }
  }
  // The same seed gives the same points in every encoding (ascii keeps 8 significant digits).
  const fs::path scratch = fs::path(GANTRYCAL_BINARY_DIR) / "test_scratch";
  const auto binary = loadXYZ(scratch / "sim_pcd_binary_rgb" / "captures" / "00_origin.pcd");
  const auto ascii = loadXYZ(scratch / "sim_pcd_ascii_intensity" / "captures" / "00_origin.pcd");
  REQUIRE(binary.size() == ascii.size());
  for (std::size_t i = 0; i < binary.size(); i += 97) {
    if (!std::isfinite(binary[i].z)) {
      CHECK_FALSE(std::isfinite(ascii[i].z));
      continue;
    }
    CHECK(ascii[i].z == Approx(binary[i].z).epsilon(1e-6));
  }
}

TEST_CASE("simulator: holes over markers appear when asked", "[simulator]") {
  SimulatorOptions o = quiet(320, 256);
  o.holes_on_markers_per_capture = 3;
  o.hole_radius_px = 5.0;
  const auto r = simulateDataset(o, test::scratchDir("sim_holes"));
  for (std::size_t k = 0; k < r.truth.captures.size(); ++k) {
    const auto& c = r.truth.captures[k];
    CHECK(std::count_if(c.holes.begin(), c.holes.end(), [](const TruthHole& h) { return h.on_marker; }) == 3);
    const auto cloud = loadXYZ(r.dataset.captures[k].cloud);
    int holed = 0;
    for (const auto& m : c.markers) {
      const auto& p = cloud.at(static_cast<int>(std::lround(m.uv_px.x())), static_cast<int>(std::lround(m.uv_px.y())));
      if (m.in_hole) {
        ++holed;
        CHECK_FALSE(std::isfinite(p.z));
      } else {
        CHECK(std::isfinite(p.z));  // no other noise in this preset
      }
    }
    CHECK(holed >= 3);
  }
  // Without holes, none.
  o.holes_on_markers_per_capture = 0;
  const auto clean = simulateDataset(o, test::scratchDir("sim_no_holes"));
  for (const auto& c : clean.truth.captures) {
    CHECK(c.holes.empty());
    for (const auto& m : c.markers) CHECK_FALSE(m.in_hole);
  }
}

TEST_CASE("simulator: clutter stands on the table and flying pixels sit at depth edges", "[simulator]") {
  SimulatorOptions o = quiet(320, 256);
  o.clutter_count = 4;
  o.render.flying_pixel_fraction = 1.0;
  const auto r = simulateDataset(o, test::scratchDir("sim_clutter"));
  const Truth& t = r.truth;
  REQUIRE(t.clutter.size() >= 2);
  const auto cloud = loadXYZ(r.dataset.captures[0].cloud);
  const auto& c0 = t.captures[0];
  auto toBase = [&](const pcl::PointXYZ& p) {
    return Eigen::Vector3d(c0.robot_true_mm + t.tool_R_sensor * Eigen::Vector3d(p.x, p.y, p.z) + t.tool_t_sensor_mm);
  };
  int seen = 0;
  for (const auto& c : t.clutter) {
    CHECK(c.height_mm > t.options.board_thickness_mm);
    const Eigen::Vector3d top(c.center_mm.x(), c.center_mm.y(), t.options.table_z_mm + c.height_mm);
    const Eigen::Vector3d p_sensor = t.tool_R_sensor.transpose() * (top - c0.robot_true_mm - t.tool_t_sensor_mm);
    const Eigen::Vector2d uv = projectToImage(t.intrinsics, p_sensor);
    if (uv.x() < 1 || uv.y() < 1 || uv.x() > 318 || uv.y() > 254) continue;
    ++seen;
    const auto& p = cloud.at(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
    REQUIRE(std::isfinite(p.z));
    CHECK(toBase(p).z() == Approx(top.z()).margin(0.01));
  }
  CHECK(seen >= 1);
  // Flying pixels: points strictly between table and board top appear (at the board's edges).
  int between = 0;
  for (const auto& p : cloud) {
    if (!std::isfinite(p.z)) continue;
    const double z = toBase(p).z();
    if (z > t.options.table_z_mm + 0.2 && z < t.board_top_z_mm - 0.2) ++between;
  }
  CHECK(between > 20);
  // ... and none without them (the board's side walls are nearly edge-on).
  o.render.flying_pixel_fraction = 0.0;
  o.clutter_count = 0;
  const auto clean = simulateDataset(o, test::scratchDir("sim_no_clutter"));
  CHECK(clean.truth.clutter.empty());
  const auto clean_cloud = loadXYZ(clean.dataset.captures[0].cloud);
  int clean_between = 0;
  for (const auto& p : clean_cloud) {
    if (!std::isfinite(p.z)) continue;
    const double z = toBase(p).z();
    if (z > t.options.table_z_mm + 0.2 && z < t.board_top_z_mm - 0.2) ++clean_between;
  }
  CHECK(clean_between < between / 4);
}

TEST_CASE("simulator: --depth-kind range stores |p| of each point, and reads back to the z map's points",
          "[simulator][range]") {
  SimulatorOptions o = simulatorPreset("paper");  // noise, dropouts and holes: the same in both
  o.width_px = 320;
  o.height_px = 256;
  o.k1 = -0.08;  // the rays' norms differ from pixel to pixel beyond the pinhole's
  o.capture_format = CaptureFileFormat::depth_tiff;
  const auto z = simulateDataset(o, test::scratchDir("sim_range_z"));
  o.depth_kind = filters::DepthKind::range;
  const auto range = simulateDataset(o, test::scratchDir("sim_range"));
  CHECK_FALSE(loadDataset(z.dataset_file).depth_kind);
  CHECK(loadDataset(range.dataset_file).depth_kind == filters::DepthKind::range);
  CHECK(fileBytes(range.dataset_file).find("depth_kind: range") != std::string::npos);
  for (std::size_t k = 0; k < range.dataset.captures.size(); ++k) {
    CAPTURE(k);
    // The image is the same; the stored value of every pixel is the range |p| of the z map's point.
    CHECK(fileBytes(*range.dataset.captures[k].image) == fileBytes(*z.dataset.captures[k].image));
    const filters::Capture from_z = loadSimulated(z, k);
    const cv::Mat stored = cv::imread(range.dataset.captures[k].depth->string(), cv::IMREAD_UNCHANGED);
    REQUIRE(stored.type() == CV_32FC1);
    REQUIRE(stored.total() == from_z.cloud->size());
    const filters::Capture from_range = loadSimulated(range, k);
    CHECK(from_range.format_description == "range float x 1000 mm");
    double worst_value = 0, worst_point = 0;
    std::size_t valid = 0;
    for (std::size_t i = 0; i < from_z.cloud->size(); ++i) {
      const auto& p = (*from_z.cloud)[i];
      const float value_m = stored.ptr<float>()[i];
      REQUIRE(std::isfinite(p.z) == (value_m > 0.0f));
      if (!std::isfinite(p.z)) continue;
      ++valid;
      const double norm = p.getVector3fMap().cast<double>().norm();
      worst_value = std::max(worst_value, std::abs(1000.0 * value_m - norm) / norm);
      const auto& q = (*from_range.cloud)[i];
      worst_point = std::max(worst_point, static_cast<double>((q.getVector3fMap() - p.getVector3fMap()).norm()) / norm);
    }
    CHECK(valid > from_z.cloud->size() / 2);
    CHECK(worst_value < 1e-6);  // float rounding of a value near 0.4 m
    CHECK(worst_point < 1e-6);
  }
  // 16-bit PNG in 0.1 mm: the same, within the quantisation.
  o.capture_format = CaptureFileFormat::depth_png;
  const auto png = simulateDataset(o, test::scratchDir("sim_range_png"));
  const cv::Mat stored = cv::imread(png.dataset.captures[1].depth->string(), cv::IMREAD_UNCHANGED);
  REQUIRE(stored.type() == CV_16UC1);
  const filters::Capture from_z = loadSimulated(z, 1);
  double worst = 0;
  for (std::size_t i = 0; i < from_z.cloud->size(); ++i) {
    const auto& p = (*from_z.cloud)[i];
    if (!std::isfinite(p.z)) continue;
    worst = std::max(worst, std::abs(0.1 * stored.ptr<std::uint16_t>()[i] - p.getVector3fMap().cast<double>().norm()));
  }
  CHECK(worst < 0.05 + 1e-3);
}

TEST_CASE("simulator: --plate puts a plate nearer the sensor than the board, hiding no marker", "[simulator][plate]") {
  SimulatorOptions o = quiet(320, 256);
  o.render.depth_noise_mm = 0.01;
  o.render.flying_pixel_fraction = 1.0;
  const auto clear = simulateDataset(o, test::scratchDir("sim_plate_clear"));
  o.plate = PlateOptions{{0.0, -90.0}, {160.0, 60.0}, 40.0};
  const auto r = simulateDataset(o, test::scratchDir("sim_plate"));
  const Truth t = loadTruth(r.truth_file);
  REQUIRE(t.options.plate);
  CHECK(t.options.plate->offset_mm == Eigen::Vector2d(0.0, -90.0));
  CHECK(t.options.plate->size_mm == Eigen::Vector2d(160.0, 60.0));
  CHECK(t.options.plate->top_mm == 40.0);
  CHECK_FALSE(loadTruth(clear.truth_file).options.plate);
  CHECK(fileBytes(clear.truth_file).find("plate") == std::string::npos);

  const Eigen::Vector3d centre = boardCentre(t);
  const double plate_top_z = t.options.table_z_mm + 40.0;
  for (std::size_t k = 0; k < t.captures.size(); ++k) {
    CAPTURE(k);
    const auto cloud = loadXYZ(r.dataset.captures[k].cloud);
    // Every marker is still seen on the board's top: the plate hides none.
    double farthest_marker_z = 0.0, nearest_marker_z = 1e9;
    for (std::size_t i = 0; i < t.captures[k].markers.size(); ++i) {
      const auto& m = t.captures[k].markers[i];
      const auto& p = cloud.at(static_cast<int>(std::lround(m.uv_px.x())), static_cast<int>(std::lround(m.uv_px.y())));
      REQUIRE(std::isfinite(p.z));
      CHECK(toBase(t, k, p).z() == Approx(t.board_top_z_mm).margin(0.05));
      nearest_marker_z = std::min(nearest_marker_z, m.sensor_mm.z());
      farthest_marker_z = std::max(farthest_marker_z, m.sensor_mm.z());
    }
    // Where the image sees the plate's top, the points are on it, nearer the sensor than any
    // point of the board.
    int on_plate = 0;
    for (double dx = -70.0; dx <= 70.0; dx += 10.0) {
      for (double dy = -115.0; dy <= -65.0; dy += 10.0) {
        const Eigen::Vector3d top(centre.x() + dx, centre.y() + dy, plate_top_z);
        const Eigen::Vector2d uv = projectToImage(t.intrinsics, toSensor(t, k, top));
        if (uv.x() < 2 || uv.y() < 2 || uv.x() > 317 || uv.y() > 253) continue;
        const auto& p = cloud.at(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
        REQUIRE(std::isfinite(p.z));
        CHECK(toBase(t, k, p).z() == Approx(plate_top_z).margin(0.05));
        CHECK(p.z < nearest_marker_z - 20.0);
        ++on_plate;
      }
    }
    if (k == 0) CHECK(on_plate >= 20);  // the first capture sees much of it
    // Its edges are depth steps: flying pixels between its top and the table or board below.
    if (k == 0) {
      int between = 0;
      for (const auto& p : cloud) {
        if (!std::isfinite(p.z)) continue;
        const double z = toBase(t, k, p).z();
        if (z > t.board_top_z_mm + 2.0 && z < plate_top_z - 2.0) ++between;
      }
      CHECK(between > 20);
    }
    (void)farthest_marker_z;
  }
  // The plate shows in the image too.
  CHECK(fileBytes(r.dataset.captures[0].cloud) != fileBytes(clear.dataset.captures[0].cloud));
}

TEST_CASE("simulator: --depth-band cuts a band of no depth through the board's centre, the image unchanged",
          "[simulator][band]") {
  SimulatorOptions o = quiet(320, 256);
  o.cloud_colour = CloudColour::image;
  const auto clear = simulateDataset(o, test::scratchDir("sim_band_clear"));
  o.render.depth_band_width_px = 10.0;
  o.render.depth_band_angle_deg = 20.0;
  const auto r = simulateDataset(o, test::scratchDir("sim_band"));
  const Truth t = loadTruth(r.truth_file);
  CHECK(t.options.render.depth_band_width_px == 10.0);
  CHECK(t.options.render.depth_band_angle_deg == 20.0);
  CHECK(loadTruth(clear.truth_file).options.render.depth_band_width_px == 0.0);
  const double angle = 20.0 * calib::kPi / 180.0;
  for (std::size_t k = 0; k < t.captures.size(); ++k) {
    CAPTURE(k);
    CHECK(fileBytes(*r.dataset.captures[k].image) == fileBytes(*clear.dataset.captures[k].image));
    const auto banded = loadXYZ(r.dataset.captures[k].cloud);
    const auto full = loadXYZ(clear.dataset.captures[k].cloud);
    const Eigen::Vector2d c = projectToImage(t.intrinsics, toSensor(t, k, boardCentre(t)));
    int board_in_band = 0, kept_in_band = 0, changed_outside = 0;
    for (int v = 0; v < 256; ++v) {
      for (int u = 0; u < 320; ++u) {
        const double d = std::abs(-std::sin(angle) * (u - c.x()) + std::cos(angle) * (v - c.y()));
        const auto& a = banded.at(u, v);
        const auto& b = full.at(u, v);
        if (d < 4.5) {  // inside the band (half width 5 px)
          if (std::isfinite(b.z) && std::abs(toBase(t, k, b).z() - t.board_top_z_mm) < 0.01) ++board_in_band;
          if (std::isfinite(a.z)) ++kept_in_band;
        } else if (d > 5.5) {  // outside: every point as without the band
          const bool same = std::isfinite(a.z) ? (a.x == b.x && a.y == b.y && a.z == b.z) : !std::isfinite(b.z);
          if (!same) ++changed_outside;
        }
      }
    }
    CHECK(board_in_band > 9 * 120);  // across the board (~150 px wide here), about 9 px of it
    CHECK(kept_in_band == 0);
    CHECK(changed_outside == 0);
  }
}

TEST_CASE("simulator: --light-dropouts loses depth on light print, as often as asked, and not on dark print",
          "[simulator][dropouts]") {
  SimulatorOptions o = quiet(640, 512);
  o.render.supersample = 1;  // a pixel is wholly light or dark but at the squares' edges
  const auto clear = simulateDataset(o, test::scratchDir("sim_light_clear"));
  o.render.light_dropout_fraction = 0.3;
  const auto r = simulateDataset(o, test::scratchDir("sim_light"));
  CHECK(loadTruth(r.truth_file).options.render.light_dropout_fraction == Approx(0.3));
  CHECK(fileBytes(clear.truth_file).find("light_dropout_fraction") == std::string::npos);
  for (std::size_t k = 0; k < r.truth.captures.size(); ++k) {
    CAPTURE(k);
    const cv::Mat image = loadImage(clear, k);  // the same image with and without the dropouts
    const auto lossy = loadXYZ(r.dataset.captures[k].cloud);
    const auto full = loadXYZ(clear.dataset.captures[k].cloud);
    std::size_t light = 0, light_lost = 0, dark = 0, dark_changed = 0;
    for (int v = 0; v < 512; ++v) {
      for (int u = 0; u < 640; ++u) {
        const double grey = image.at<double>(v, u);
        const auto& a = lossy.at(u, v);
        const auto& b = full.at(u, v);
        if (!std::isfinite(b.z)) continue;
        if (grey > 200.0) {  // light print (brightness 225 at reflectance 0.85)
          ++light;
          light_lost += std::isfinite(a.z) ? 0 : 1;
        } else if (grey < 30.0) {  // dark print (~16)
          ++dark;
          dark_changed += std::isfinite(a.z) && a.z == b.z ? 0 : 1;
        }
      }
    }
    REQUIRE(light > 20000);
    REQUIRE(dark > 20000);
    INFO("light print: " << light_lost << " of " << light << " lost");
    CHECK(static_cast<double>(light_lost) / static_cast<double>(light) == Approx(0.3).margin(0.02));
    CHECK(dark_changed == 0);
  }
}

TEST_CASE("simulator: contacts, checks and injected offsets", "[simulator]") {
  SimulatorOptions o = quiet(160, 128);
  o.contact_markers = {{6, 0, -1}, {0, 8, -1}, {0, 0, -1}, {6, 8, -1}, {3, 4, -1}};
  o.check_markers = {{1, 1, -1}, {5, 7, -1}};
  ContactOffset by_number;
  by_number.contact_number = 4;
  by_number.offset_mm = {0.0, 1.0, 0.0};
  ContactOffset by_marker;
  by_marker.marker = {5, 7, -1};
  by_marker.offset_mm = {-0.5, 0.0, 0.2};
  o.contact_offsets = {by_number, by_marker};
  const auto r = simulateDataset(o, test::scratchDir("sim_contacts"));
  REQUIRE(r.dataset.contacts.size() == 5);
  REQUIRE(r.dataset.checks.size() == 2);
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(r.dataset.contacts[i].marker == o.contact_markers[i]);
    const Eigen::Vector3d expected = i == 3 ? Eigen::Vector3d(0.0, 1.0, 0.0) : Eigen::Vector3d::Zero();
    CHECK((r.dataset.contacts[i].base_mm - r.truth.contacts[i].base_true_mm - expected).norm() < 1e-9);
  }
  CHECK((r.dataset.checks[1].base_mm - r.truth.checks[1].base_true_mm - by_marker.offset_mm).norm() < 1e-9);
  CHECK((r.dataset.checks[0].base_mm - r.truth.checks[0].base_true_mm).norm() < 1e-9);
}

namespace {

/// simulateDataset(o) into out/ds is refused with a message holding `message`, and writes nothing.
void checkRefused(const SimulatorOptions& o, const std::string& message, const fs::path& out) {
  INFO("expected: " << message);
  bool refused = false;
  try {
    simulateDataset(o, out / "ds");
  } catch (const std::invalid_argument& e) {
    refused = true;
    INFO("message: " << e.what());
    CHECK(std::string(e.what()).find(message) != std::string::npos);
  }
  CHECK(refused);
  CHECK_FALSE(fs::exists(out / "ds"));
}

}  // namespace

TEST_CASE("simulator: bad options are refused with what to fix, and nothing is written", "[simulator]") {
  const fs::path out = test::scratchDir("sim_bad");
  const auto refuses = [&out](const SimulatorOptions& o, const std::string& message) { checkRefused(o, message, out); };
  auto base = [] { return quiet(160, 128); };
  SimulatorOptions o = base();
  o.width_px = 8;
  refuses(o, "width and height must be 32 to 8192");
  o = base();
  o.board.spacing_mm = 60.0;
  refuses(o, "fall outside the image");
  o = base();
  o.moves_mm = {{60, 0, 0}};
  refuses(o, ">= 2 moves");
  o = base();
  o.moves_mm = {{60, 0, 0}, {60, 0, 0}};
  refuses(o, "are the same");
  o = base();
  o.sensor_tilt_deg = {45, 0, 0};
  refuses(o, "within +-20 deg");
  o = base();
  o.contact_markers = {{7, 0, -1}};
  refuses(o, "outside the 7 x 9 grid");
  o = base();
  o.contact_markers = {{1, 1, -1}};
  o.check_markers = {{1, 1, -1}};
  refuses(o, "listed twice");
  o = base();
  o.contact_count = 0;
  refuses(o, ">= 1 contact");
  o = base();
  o.board.pattern = Pattern::asymmetric_circles;
  o.circle_diameter_mm = 15.0;
  refuses(o, "would touch their neighbours");
  o = base();
  o.board.pattern = Pattern::charuco;
  o.board.marker_mm = 30.0;
  refuses(o, "smaller than the square");
  o = base();
  o.board.pattern = Pattern::charuco;
  o.board.dictionary = "DICT_4X4_50";
  o.board.squares_x = 12;
  o.board.squares_y = 10;
  o.board.square_mm = 10.0;
  o.board.marker_mm = 7.0;
  refuses(o, "choose a larger dictionary");
  o = base();
  o.board.dictionary = "DICT_NOPE";
  o.board.pattern = Pattern::charuco;
  refuses(o, "unknown ArUco dictionary");
  o = base();
  o.k1 = -1.5;
  refuses(o, "folds over");
  o = base();
  o.cloud_units = filters::CloudUnits::automatic;
  refuses(o, "mm or m");
  o = base();
  o.robot_origin_mm.z() = -100.0;
  refuses(o, "not above the board");
  ContactOffset off;
  off.contact_number = 9;
  o = base();
  o.contact_offsets = {off};
  refuses(o, "there are contacts #1 to #4");
  CHECK_THROWS_AS(simulatorPreset("nope"), std::invalid_argument);
  CHECK_NOTHROW(validateSimulatorOptions(base()));

  // A non-empty OUT is refused unless overwriting.
  const fs::path full = test::scratchDir("sim_full");
  std::ofstream(full / "keep.txt") << "mine";
  CHECK_THROWS_WITH(simulateDataset(base(), full), Catch::Contains("--force"));
  o = base();
  o.overwrite = true;
  const auto r = simulateDataset(o, full);
  CHECK(fs::exists(full / "keep.txt"));
  CHECK(fs::exists(r.truth_file));
}

TEST_CASE("simulator: a plate over the board, a band without depth, light dropouts and range depth are refused with "
          "what to fix",
          "[simulator]") {
  const fs::path out = test::scratchDir("sim_bad_scene");
  const auto refuses = [&out](const SimulatorOptions& o, const std::string& message) { checkRefused(o, message, out); };
  auto base = [] { return quiet(160, 128); };
  // A plate over the board hides markers: refused, saying where it would hide none.
  SimulatorOptions o = base();
  o.plate = PlateOptions{{0.0, 0.0}, {100.0, 80.0}, 40.0};
  refuses(o, "the plate (--plate 0,0,100,80,40) hides");
  refuses(o, "move it off the board (DX, DY) (e.g. --plate ");
  try {
    validateSimulatorOptions(o);
  } catch (const std::invalid_argument& e) {
    // The offset it names is one at which the plate hides no marker.
    const std::string msg = e.what();
    const auto at = msg.find("(e.g. --plate ") + 14;
    std::stringstream numbers(msg.substr(at, msg.find(')', at) - at));
    std::vector<double> v;
    for (std::string item; std::getline(numbers, item, ',');) v.push_back(std::stod(item));
    REQUIRE(v.size() == 5);
    SimulatorOptions moved = base();
    moved.plate = PlateOptions{{v[0], v[1]}, {v[2], v[3]}, v[4]};
    CHECK_NOTHROW(validateSimulatorOptions(moved));
  }
  o.plate = PlateOptions{{0.0, -90.0}, {100.0, 60.0}, 6.0};
  refuses(o, "needs H above 8 mm (--plate");
  o.plate = PlateOptions{{0.0, -90.0}, {0.0, 60.0}, 40.0};
  refuses(o, "W and D must be positive");
  o.plate = PlateOptions{{0.0, -90.0}, {100.0, 60.0}, 500.0};
  refuses(o, "is not below the sensor");
  o = base();
  o.render.light_dropout_fraction = 1.5;
  refuses(o, "light dropout fraction must be 0 to 1 (--light-dropouts)");
  o = base();
  o.render.depth_band_width_px = 100.0;
  refuses(o, "(--depth-band W[,ANGLE_DEG])");
  o = base();
  o.render.depth_band_angle_deg = 120.0;
  refuses(o, "within +-90 deg");
  o = base();
  o.depth_kind = filters::DepthKind::range;
  refuses(o, "--depth-kind range is for depth maps");
  o.capture_format = CaptureFileFormat::ply;
  refuses(o, "--depth-kind range is for depth maps");
  o.capture_format = CaptureFileFormat::depth_png;
  CHECK_NOTHROW(validateSimulatorOptions(o));
}

TEST_CASE("simulator: truth.yaml round-trips and is checked", "[simulator]") {
  SimulatorOptions o = simulatorPreset("paper");
  o.width_px = 160;
  o.height_px = 128;
  o.command_line = "gantrycal simulate x --preset paper";
  const auto r = simulateDataset(o, test::scratchDir("sim_truth"));
  const Truth a = r.truth;
  const Truth b = loadTruth(r.truth_file.parent_path());
  CHECK(b.options.command_line == o.command_line);
  CHECK(b.options.seed == o.seed);
  CHECK((a.tool_R_sensor - b.tool_R_sensor).norm() < 1e-10);
  CHECK((a.tool_t_sensor_mm - b.tool_t_sensor_mm).norm() < 1e-10);
  CHECK(b.intrinsics.fx_px == Approx(a.intrinsics.fx_px));
  CHECK(b.intrinsics.width_px == 160);
  CHECK(b.board.rows == 7);
  CHECK(b.options.render.depth_noise_mm == Approx(0.1));
  CHECK(b.clutter.size() == a.clutter.size());
  REQUIRE(b.captures.size() == a.captures.size());
  CHECK((b.captures[2].markers[5].uv_px - a.captures[2].markers[5].uv_px).norm() < 1e-8);
  CHECK(b.contacts.size() == 4);
  CHECK(b.checks.size() == 16);
  const fs::path broken = test::scratchDir("sim_truth_broken") / "truth.yaml";
  std::ofstream(broken) << "format: gantrycal-truth/9\n";
  CHECK_THROWS_AS(loadTruth(broken), TruthError);
}

TEST_CASE("simulator: the default 1280 x 1024 dataset", "[simulator]") {
  // How long this takes is not a test's business: gantrycal_bench prints the simulation times.
  const auto r = simulateDataset(SimulatorOptions{}, test::scratchDir("sim_default"));
  const Dataset ds = loadDataset(r.dataset_file);
  REQUIRE(ds.captures.size() == 3);
  const auto cloud = loadXYZ(ds.captures[2].cloud);
  CHECK(cloud.width == 1280);
  CHECK(cloud.height == 1024);
}
