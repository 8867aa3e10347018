// The pipeline runner: per-capture stages in parallel, then the solve.
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/refusal.h>
#include <gantrycal/pipeline/c_axis.h>

#include <gantrycal/pipeline/diagnosis.h>

#include <gantrycal/calib/c_axis/turned_numbering.h>
#include <gantrycal/calib/common/board_consistency.h>
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/image_io.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <stdexcept>
#include <thread>

namespace gantrycal::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// "capture 'x': " + message.
/// Two C readings that are one angle (as calib::SensorAfterCOptions::same_angle_deg has it).
bool sameCAngle(double a_deg, double b_deg) {
  return std::abs(a_deg - b_deg) < calib::SensorAfterCOptions{}.same_angle_deg;
}

/// A grid board seen by a sensor declared after C: its views are numbered as their images show
/// them, turned too (MarkerExtraction::setTurnedViews), and renumbered across the captures
/// (numberTurnedGrid). Asymmetric circle grids are refused (prepareCAxis).
bool gridTurnsWithC(const Dataset& ds) {
  return ds.c_axis && !ds.c_axis->automatic && ds.c_axis->sensor == CAxisSensor::after_c &&
         (ds.board.pattern == Pattern::chessboard || ds.board.pattern == Pattern::circles);
}

/// A grid board whose views may be turned by C: declared after C (gridTurnsWithC), or `sensor:
/// auto`, which tells the mounting only from the captures. Their views away from the first
/// capture's C angle are numbered turned too where the image shows the board a quarter turn round
/// (MarkerExtraction::setTurnedViews; with auto only where the upright numbering is refused): for
/// a sensor after C that is its turn, renumbered once auto has told it (numberTurnedGrid); for a
/// sensor before C the board turned, which the mounting and orientation checks refuse.
bool gridMayTurnWithC(const Dataset& ds) {
  return ds.c_axis && (ds.c_axis->automatic || ds.c_axis->sensor == CAxisSensor::after_c) &&
         (ds.board.pattern == Pattern::chessboard || ds.board.pattern == Pattern::circles);
}

std::string forCapture(const CaptureSpec& spec, const std::string& message) {
  return "capture '" + spec.id + "': " + message;
}

/// JPEG quality of report.html's capture pictures (markers and indices stay sharp at 82).
constexpr int kThumbnailJpegQuality = 82;

/// How a capture is loaded: the dataset's options with the `load` stage's.
filters::CaptureLoadOptions loadOptions(const Dataset& ds, const CaptureSpec& spec, const PipelineConfig& config) {
  filters::CaptureLoadOptions load = captureLoadOptions(ds, spec);
  load.units = config.load.cloud_units.value_or(ds.cloud_units);
  load.verify_frame = config.load.verify_frame;
  load.verify_image = config.load.verify_image;
  return load;
}

/// The annotated image and its thumbnail of `result` on `capture` (RunOptions::annotate, thumbnails).
void drawImages(const filters::Capture& capture, const RunOptions& options, CaptureResult& result) {
  if (!options.annotate && !options.thumbnails) return;
  // The thumbnail alone (calibrate, batch) is drawn at its own size, not shrunk from a
  // full-size annotated image (15 MB at 5 MP).
  const double zoom = capture.image.cols > 0
                          ? std::min(1.0, options.thumbnail_width_px / static_cast<double>(capture.image.cols))
                          : 1.0;
  cv::Mat annotated = annotateCapture(capture.image, *capture.cloud, result, options.annotate ? 1.0 : zoom);
  result.thumbnail_jpeg.clear();
  if (options.thumbnails && !annotated.empty()) {
    cv::Mat small;
    const double scale = std::min(1.0, options.thumbnail_width_px / static_cast<double>(annotated.cols));
    if (scale < 1)
      cv::resize(annotated, small, cv::Size(), scale, scale, cv::INTER_AREA);
    else
      small = annotated;
    // JPEG at moderate quality, as report.html embeds it: a 1024 px wide picture of a grey
    // image is a tenth of its PNG (and the report keeps one per capture until it is written).
    if (small.channels() == 4) cv::cvtColor(small, small, cv::COLOR_BGRA2BGR);
    if (small.depth() == CV_16U) small.convertTo(small, CV_8U, 1.0 / 257.0);
    try {
      const std::vector<std::uint8_t> jpeg = filters::encodeJpeg(small, kThumbnailJpegQuality);
      result.thumbnail_jpeg.assign(jpeg.begin(), jpeg.end());
    } catch (const filters::ImageIoError&) {
      // a type JPEG cannot hold: no thumbnail
    }
  }
  if (options.annotate) result.annotated = annotated;
}

/// One capture through load, segment, extract and interpolate; each step records its outcome in
/// `result` and returns false when the capture cannot go on.
class CaptureRun {
 public:
  CaptureRun(const Dataset& ds, int index, const PipelineConfig& config, const RunOptions& options)
      : ds_(ds), spec_(ds.captures[static_cast<std::size_t>(index)]), config_(config), options_(options) {
    result_.index = index;
    result_.id = spec_.id;
  }

  CaptureResult run() {
    if (!load()) return result_;
    segment();  // a hint and a cross-check only: the board is where the markers are
    const bool ok = extract() && fitPlane() && interpolate();
    result_.ok = ok;
    makeImages();
    if (ok) result_.seconds = secondsSince(t_capture_);
    return std::move(result_);
  }

 private:
  /// Records the failed stage. `names_capture`: the stage was given the capture's id
  /// (setCaptureName) and its message names it already.
  bool fail(const std::string& stage, double seconds, const char* refusal, const std::string& message,
            bool names_capture = false) {
    const RefusalCode* entry = findRefusal(refusal);
    if (!entry) throw std::logic_error(std::string("no such refusal code: ") + refusal);
    result_.stages.push_back({stage, false, seconds, message});
    result_.ok = false;
    result_.exit_code = entry->exit_code;
    result_.refusal = entry->code;
    result_.error = names_capture ? message : forCapture(spec_, message);
    result_.seconds = secondsSince(t_capture_);
    return false;
  }

  bool load() {
    const auto t0 = Clock::now();
    try {
      // PCD, organized PLY or depth map + intrinsics (docs/dataset-format.md, capture formats).
      capture_ = filters::loadCapture(spec_.source(), loadOptions(ds_, spec_, config_));
    } catch (const filters::CaptureLoadError& e) {
      return fail("load", secondsSince(t0), "capture_unreadable", e.what());
    }
    result_.stages.push_back({"load", true, secondsSince(t0), {}});
    result_.width = static_cast<int>(capture_.width());
    result_.height = static_cast<int>(capture_.height());
    result_.valid_ratio = capture_.validRatio();
    result_.depth_min_mm = capture_.depth_min_mm;
    result_.depth_max_mm = capture_.depth_max_mm;
    result_.image_description = capture_.image_description;
    result_.cloud_units =
        std::string(toString(capture_.units)) + (capture_.units_decided_automatically ? " (auto)" : "");
    // A cloud in another frame than its sensor's camera frame (mirrored, behind the sensor, moved
    // into a robot frame) gives a calibration no check on the board's plane shows wrong (issue
    // 25); checked before the unit, which such a cloud can seem to contradict.
    if (!capture_.refusal().empty()) {
      return fail("load", secondsSince(t0),
                  !capture_.intrinsics_problem.empty() ? "depth_intrinsics"
                  : capture_.frame_problem.empty()     ? "image_not_registered"
                                                       : "cloud_frame",
                  capture_.refusal());
    }
    // A declared unit the data contradict (clouds in metres declared mm, or the other way) would
    // fail later as "no planar region" or as moves 1000 times off: bad input, said here.
    if (!capture_.units_conflict.empty()) return fail("load", secondsSince(t0), "cloud_units", capture_.units_conflict);
    for (const auto& w : capture_.warnings) result_.warnings.push_back(forCapture(spec_, w));
    return true;
  }

  /// The cloud's planar segments: where the extraction looks first, and what the board's plane
  /// is cross-checked with. Never ends the capture: without a segment the whole image is searched.
  void segment() {
    const auto t0 = Clock::now();
    filters::PlaneSegmentation<pcl::PointXYZ> seg;
    seg.setInputCloud(capture_.cloud);
    filters::configure(seg, config_.segment, ds_.board);
    segments_ = seg.segment();
    result_.stages.push_back({"segment", true, secondsSince(t0), segments_.ok ? std::string() : segments_.message});
    result_.segment_regions = segments_.regions();
    result_.region_polygon = segments_.region_polygon;
  }

  bool extract() {
    const auto t0 = Clock::now();
    filters::MarkerExtraction<pcl::PointXYZ> ext;
    ext.setInputCloud(capture_.cloud);
    ext.setInputImage(capture_.image);
    filters::configure(ext, config_.extract, ds_.board);
    ext.setBoardRegions(segments_.regions());
    ext.setCaptureName(spec_.id);
    // Away from the first capture's C angle only: the first numbers the board for the touches, as
    // its image shows it upright (a view there with rows and columns swapped is a board definition's).
    const bool may_turn = gridMayTurnWithC(ds_) && !ds_.captures.empty() &&
                          !sameCAngle(spec_.c_deg.value_or(0.0), ds_.captures.front().c_deg.value_or(0.0));
    ext.setTurnedViews(may_turn && gridTurnsWithC(ds_));
    found_ = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
    filters::MarkerExtractionResult extracted = ext.extract(*found_);
    // `sensor: auto`: numbered turned only where the upright numbering is refused (rows and columns
    // swapped), so that a sensor before C, which sees the board alike at every C angle, numbers
    // every view as the first capture does (at a board near 45 deg in the image the better of the
    // two would follow the noise).
    if (!extracted && extracted.board_definition_wrong && may_turn && !gridTurnsWithC(ds_)) {
      ext.setTurnedViews(true);
      found_ = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
      extracted = ext.extract(*found_);
    }
    result_.markers_expected = extracted.markers_expected;
    if (!extracted) {
      return fail("extract", secondsSince(t0), extracted.board_definition_wrong ? "board_definition" : "board_not_found",
                  extracted.message, !spec_.id.empty());
    }
    result_.stages.push_back({"extract", true, secondsSince(t0), {}});
    result_.markers_found = extracted.markers_found;
    result_.polarity = extracted.polarity;
    result_.row_shift_sign = extracted.row_shift_sign;
    result_.corner_square = extracted.corner_square;
    result_.found_in_region = extracted.found_in_region;
    return true;
  }

  /// The board's plane from the cloud at and around the markers found (BoardPlaneEstimation).
  bool fitPlane() {
    const auto t0 = Clock::now();
    filters::BoardPlaneEstimation<pcl::PointXYZ> est;
    est.setInputCloud(capture_.cloud);
    est.setInputMarkers(found_);
    est.setInputImage(capture_.image);
    filters::configure(est, config_.plane, ds_.board);
    est.setRowShiftSign(result_.row_shift_sign);
    est.setPlaneSegments(segments_.planes());
    plane_ = est.estimate();
    result_.board_area_polygon = plane_.area_polygon;
    result_.board_area_no_depth_share = plane_.noDepthShare();
    if (!plane_) return fail("plane", secondsSince(t0), "board_plane_not_found", plane_.message);
    if (plane_.depth_reading != filters::DepthReading::as_given)
      return fail("plane", secondsSince(t0), "depth_kind", depthReadingMessage());
    result_.stages.push_back({"plane", true, secondsSince(t0), {}});
    result_.plane = plane_.plane;
    result_.plane_rms_mm = plane_.rms_mm;
    result_.plane_noise_mm = plane_.noise_mm;
    result_.plane_threshold_mm = plane_.threshold_mm;
    result_.plane_inliers = plane_.inliers.indices.size();
    result_.plane_segment = plane_.segment;
    return true;
  }

  /// The refusal when the board is flat only in another reading of the depth (range or z).
  std::string depthReadingMessage() const {
    const bool range_as_z = plane_.depth_reading == filters::DepthReading::range_read_as_z;
    const double other = range_as_z ? plane_.noise_range_read_as_z_mm : plane_.noise_z_read_as_range_mm;
    const std::string fit = fmt::format(
        "the board reads curved: its points scatter {:.2f} mm about its plane (1 sigma), {:.2f} mm when each depth value "
        "is read as {}",
        plane_.noise_mm, other, range_as_z ? "the distance along the pixel's ray" : "z");
    if (spec_.depth) {
      return range_as_z
                 ? fmt::format("{}: the depth map holds the distance along each ray (range), not z; set sensor: "
                               "depth_kind: range in dataset.yaml",
                               fit)
                 : fmt::format("{}: the depth map holds z, not range; remove sensor: depth_kind: range (or set it to z)",
                               fit);
    }
    return fmt::format("{}: the cloud was made from a depth map whose values were read the wrong way ({}); make it "
                       "again from the sensor's own export, or give the depth map itself as 'depth:' with the right "
                       "sensor: depth_kind",
                       fit, range_as_z ? "ranges taken for z" : "z taken for ranges");
  }

  bool interpolate() {
    const auto t0 = Clock::now();
    filters::MarkerInterpolation<pcl::PointXYZ> interp;
    interp.setInputCloud(capture_.cloud);
    interp.setInputMarkers(found_);
    filters::configure(interp, config_.interpolate);
    interp.setBoardPlane(plane_.plane);
    // A marker is measured only where the cloud around it is the board's (the plane's band).
    interp.setPlaneToleranceMm(plane_.threshold_mm);
    const filters::MarkerInterpolationResult measured = interp.compute(result_.markers);
    result_.markers_valid = measured.markers_valid;
    result_.markers_off_plane = measured.markers_off_plane;
    result_.unusable = measured.unusable;
    if (!measured) {
      std::string message = measured.message;
      if (result_.board_area_no_depth_share >= 0.5)
        message += fmt::format("; {:.0f} % of the board's area has no depth", 100 * result_.board_area_no_depth_share);
      return fail("interpolate", secondsSince(t0), "board_without_depth", message);
    }
    if (measured.markers_off_plane > 0) {
      result_.warnings.push_back(forCapture(
          spec_, fmt::format("{} of {} markers were left out: the cloud around them lies more than {:.2f} mm off the "
                             "board's plane (another surface in front of or behind the board there, or the board is "
                             "bent); first: {}",
                             measured.markers_off_plane, measured.markers_in, plane_.threshold_mm,
                             firstOffPlane(measured))));
    }
    result_.stages.push_back({"interpolate", true, secondsSince(t0), {}});
    return true;
  }

  /// The line of the first marker left out as off the plane (`unusable` lists the unusable
  /// markers in their order).
  std::string firstOffPlane(const filters::MarkerInterpolationResult& measured) const {
    std::size_t k = 0;
    for (const auto& m : result_.markers) {
      if (m.valid()) continue;
      if (m.markerStatus() == filters::MarkerStatus::off_plane && k < measured.unusable.size())
        return measured.unusable[k];
      ++k;
    }
    return {};
  }

  /// The annotated image and its thumbnail, of whatever the stages found.
  void makeImages() { drawImages(capture_, options_, result_); }

  const Dataset& ds_;
  const CaptureSpec& spec_;
  const PipelineConfig& config_;
  const RunOptions& options_;
  const Clock::time_point t_capture_ = Clock::now();
  CaptureResult result_;
  filters::Capture capture_;
  filters::PlaneSegmentationResult segments_;
  filters::BoardPlaneEstimationResult plane_;
  pcl::PointCloud<filters::PointMarker>::Ptr found_;
};

CaptureResult processCapture(const Dataset& ds, int index, const PipelineConfig& config, const RunOptions& options) {
  return CaptureRun(ds, index, config, options).run();
}

/// A capture's grid axes in the sensor frame, from all its valid markers with their board
/// positions (equation (1) of calib/common/board_consistency.h).
calib::BoardAxes boardAxesOf(const Board& board, const CaptureResult& c) {
  std::vector<calib::BoardMarkerPosition> positions;
  for (const auto& m : c.markers) {
    if (!m.valid()) continue;
    positions.push_back({board.position(MarkerRef{m.row, m.col, m.id}, c.row_shift_sign), Eigen::Vector3d(m.x, m.y, m.z)});
  }
  return calib::fitBoardAxes(positions);
}

/// The error of a capture whose board is turned or mirrored relative to the reference capture.
std::string turnedBoardMessage(const Dataset& ds, const CaptureResult& c, const CaptureResult& reference,
                               const std::string& turn, const std::string& evidence) {
  const std::string consequence =
      ds.board.pattern == Pattern::charuco
          ? "ChArUco corners keep their ids, so the board itself was moved on the table and the calibration would "
            "be wrong"
          : "every marker of this capture would carry another marker's index and the calibration would be wrong";
  return fmt::format(
      "capture '{}': the board is {} relative to capture '{}' ({}): the image or the board was rotated or mirrored "
      "between captures, so {}. Check that the camera's flip and rotate settings (such as ReverseX / ReverseY) are "
      "the same for every capture, keep the board fixed on the table, and capture again",
      c.id, turn, reference.id, evidence, consequence);
}

/// A chessboard with rows + cols odd shows its half turn by the square outside marker [0, 0]
/// (its corner squares differ in colour, marker_extraction.h): the first capture whose square
/// differs from the first's. `renumbered`: the captures were renumbered from the moves at their C
/// angles (numberTurnedGrid), whose numbering the square then contradicts.
std::optional<std::string> cornerShadeTurned(const Dataset& ds, const std::vector<CaptureResult>& captures,
                                             std::vector<std::string>* warnings, bool renumbered) {
  const Board& board = ds.board;
  const CaptureResult& reference = captures.front();
  for (const auto& c : captures) {
    if (warnings && c.ok && c.corner_square == filters::SquareShade::unknown)
      warnings->push_back(fmt::format("capture '{}': the shade of the square outside marker [0, 0] could not be read, "
                                      "so a board turned 180 deg would not be seen in it", c.id));
  }
  for (std::size_t k = 1; k < captures.size(); ++k) {
    const CaptureResult& c = captures[k];
    if (!c.ok) continue;  // left out (runCalibration)
    if (c.corner_square == filters::SquareShade::unknown || reference.corner_square == filters::SquareShade::unknown) continue;
    if (c.corner_square == reference.corner_square) continue;
    if (renumbered) {
      const auto at = static_cast<std::size_t>(c.index);
      return fmt::format(
          "capture '{}' (C {:g} deg): numbered from the robot's moves at its C angle, its board shows the square outside "
          "marker [0, 0] {} where capture '{}' shows it {}: with {} x {} inner corners, rows + cols odd, the moves put the "
          "board half a turn from where it lies. A robot position at that angle is not the one it was captured at, or "
          "the board moved on the table: check them and capture again",
          c.id, at < ds.captures.size() ? ds.captures[at].c_deg.value_or(0.0) : 0.0, toString(c.corner_square),
          reference.id, toString(reference.corner_square), board.rows, board.cols);
    }
    return turnedBoardMessage(
        ds, c, reference, "turned 180 deg",
        fmt::format("the square diagonally outside marker [0, 0] is {} here and {} in capture '{}' while the grid "
                    "axes agree; with {} x {} inner corners, rows + cols odd, that is a 180 deg turn on the table",
                    toString(c.corner_square), toString(reference.corner_square), reference.id, board.rows,
                    board.cols));
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> checkBoardOrientation(const Dataset& ds, const std::vector<CaptureResult>& captures,
                                                 std::vector<std::string>* warnings) {
  if (captures.size() < 2) return std::nullopt;
  auto warn = [&](const std::string& w) {
    if (warnings) warnings->push_back(w);
  };
  const Board& board = ds.board;
  const bool charuco = board.pattern == Pattern::charuco;
  const CaptureResult& reference = captures.front();  // indices are defined by the first capture's image

  // 1. The grid axes in the sensor frame (boardAxesOf); markers missing in a capture do not matter.
  auto axesOf = [&](const CaptureResult& c) { return boardAxesOf(board, c); };
  const std::string rows_dir =
      charuco ? fmt::format("corner 0 to {}", board.cols - 1) : fmt::format("[0, 0] to [0, {}]", board.cols - 1);
  const std::string cols_dir = charuco ? fmt::format("corner 0 to {}", (board.rows - 1) * board.cols)
                                       : fmt::format("[0, 0] to [{}, 0]", board.rows - 1);
  const calib::BoardAxes reference_axes = axesOf(reference);
  if (!reference_axes.ok) {
    warn(fmt::format("capture '{}': the board's orientation between captures was not checked: {}", reference.id,
                     reference_axes.reason));
  } else {
    for (std::size_t k = 1; k < captures.size(); ++k) {
      const CaptureResult& c = captures[k];
      if (!c.ok) continue;  // left out (runCalibration)
      const calib::BoardAxes axes = axesOf(c);
      if (!axes.ok) {
        warn(fmt::format("capture '{}': the board's orientation against capture '{}' was not checked: {}", c.id,
                         reference.id, axes.reason));
        continue;
      }
      const calib::BoardAxesComparison cmp = calib::compareBoardAxes(reference_axes, axes);
      if (cmp.turn == calib::BoardTurn::same) continue;
      return turnedBoardMessage(
          ds, c, reference, calib::describe(cmp.turn, cmp.rotation_deg),
          fmt::format("its rows ({}) turned by {:.1f} deg and its columns ({}) by {:.1f} deg in the sensor frame; "
                      "a gantry only translates, so both must agree within {:.0f} deg",
                      rows_dir, cmp.row_angle_deg, cols_dir, cmp.column_angle_deg, calib::kMaxBoardAxesAngleDeg));
    }
  }

  // 2. A symmetric grid turned 180 deg on the table has the same axes; where the board shows its
  //    orientation, that is compared too (docs/dataset-format.md, "Which marker is which").
  if (board.pattern == Pattern::chessboard && (board.rows + board.cols) % 2 == 1) {
    if (auto turned = cornerShadeTurned(ds, captures, warnings, false)) return turned;
  } else if (board.pattern == Pattern::asymmetric_circles && board.rows % 2 == 1) {
    // With an odd number of staggered rows the first and last rows are shifted the same way, so
    // turning the board 180 deg reverses the shift of row 1 against row 0.
    for (std::size_t k = 1; k < captures.size(); ++k) {
      const CaptureResult& c = captures[k];
      if (!c.ok) continue;  // left out (runCalibration)
      if (c.row_shift_sign == reference.row_shift_sign) continue;
      auto side = [](int sign) { return sign >= 0 ? "right" : "left"; };
      return turnedBoardMessage(
          ds, c, reference, "turned 180 deg",
          fmt::format("row 1 of the grid is shifted {} of row 0 here and {} in capture '{}' while the grid axes "
                      "agree; with {} staggered rows, an odd number, that is a 180 deg turn on the table",
                      side(c.row_shift_sign), side(reference.row_shift_sign), reference.id, board.rows));
    }
  }
  return std::nullopt;
}

std::vector<CaptureResult> runCaptureStages(const Dataset& ds, const PipelineConfig& config, const RunOptions& options) {
  const int n = static_cast<int>(ds.captures.size());
  std::vector<CaptureResult> results(static_cast<std::size_t>(n));
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      auto failed = [&](const char* refusal, const std::string& message) {
        CaptureResult& r = results[static_cast<std::size_t>(i)];
        r.index = i;
        r.id = ds.captures[static_cast<std::size_t>(i)].id;
        r.ok = false;
        r.refusal = refusal;
        r.exit_code = findRefusal(refusal)->exit_code;
        r.error = forCapture(ds.captures[static_cast<std::size_t>(i)], message);
      };
      try {
        results[static_cast<std::size_t>(i)] = processCapture(ds, i, config, options);
      } catch (const std::logic_error& e) {
        // A broken invariant of gantrycal's own code: not the user's input.
        failed("internal_error", std::string("internal error (a bug in gantrycal, please report it): ") + e.what());
      } catch (const std::exception& e) {
        failed("capture_unreadable", std::string("could not be processed: ") + e.what());
      }
    }
  };
  const int threads = std::max(1, std::min(options.threads, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return results;
}

namespace {

/// What each check carries from the C axis's correction (prepareCAxis); empty when none does.
std::vector<Eigen::Matrix3d> checkCovariances(const Dataset& ds) {
  std::vector<Eigen::Matrix3d> out;
  if (std::none_of(ds.checks.begin(), ds.checks.end(), [](const TouchEntry& t) { return t.c_corrected; })) return out;
  for (const auto& t : ds.checks) out.push_back(t.c_covariance_mm2);
  return out;
}

/// The same for the contacts: what a contact touched once at a C angle other than 0 carries from
/// the axis's offset there (prepareCAxis); empty when none does.
std::vector<Eigen::Matrix3d> contactCovariances(const Dataset& ds) {
  std::vector<Eigen::Matrix3d> out;
  if (std::none_of(ds.contacts.begin(), ds.contacts.end(),
                   [](const TouchEntry& t) { return !t.c_covariance_mm2.isZero(); })) {
    return out;
  }
  for (const auto& t : ds.contacts) out.push_back(t.c_covariance_mm2);
  return out;
}

}  // namespace

calib::HandEyeProblem makeProblem(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  calib::HandEyeProblem problem;
  problem.base_R_tool = ds.base_R_tool;
  for (const auto& c : ds.captures) problem.robot_mm.push_back(c.robot_mm);
  for (const auto& c : captures) {
    if (!c.ok) continue;  // left out
    for (const auto& m : c.markers) {
      if (!m.valid()) continue;
      problem.observations.push_back({c.index, m.id, Eigen::Vector3d(m.x, m.y, m.z), static_cast<double>(m.weight)});
    }
  }
  for (const auto& t : ds.contacts) problem.contacts.push_back({ds.board.index(t.marker), t.base_mm});
  for (const auto& t : ds.checks) problem.checks.push_back({ds.board.index(t.marker), t.base_mm});
  problem.check_covariance_mm2 = checkCovariances(ds);
  problem.contact_covariance_mm2 = contactCovariances(ds);
  return problem;
}

calib::SolveOptions makeSolveOptions(const PipelineConfig& config) { return config.solve; }

calib::SensorAfterCProblem makeSensorAfterCProblem(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  calib::SensorAfterCProblem problem;
  problem.hand_eye = makeProblem(ds, captures);
  for (const auto& c : ds.captures) problem.capture_c_deg.push_back(c.c_deg.value_or(0.0));
  for (const auto& t : ds.contacts) problem.contact_c_deg.push_back(t.c_deg.value_or(0.0));
  for (const auto& t : ds.checks) problem.check_c_deg.push_back(t.c_deg.value_or(0.0));
  return problem;
}

calib::SensorAfterCOptions makeSensorAfterCOptions(const PipelineConfig& config) {
  calib::SensorAfterCOptions options;
  static_cast<calib::CalibrationOptions&>(options) = config.solve;
  return options;
}

calib::EyeToHandProblem makeEyeToHandProblem(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  calib::EyeToHandProblem problem;
  problem.captures = static_cast<int>(ds.captures.size());
  int row_shift_sign = +1;
  bool first = true;
  for (const auto& c : captures) {
    if (!c.ok) continue;  // left out
    if (first) row_shift_sign = c.row_shift_sign;
    first = false;
    for (const auto& m : c.markers) {
      if (!m.valid()) continue;
      problem.observations.push_back({c.index, m.id, Eigen::Vector3d(m.x, m.y, m.z), static_cast<double>(m.weight)});
    }
  }
  for (int i = 0; i < ds.board.markerCount(); ++i) problem.board_mm.push_back(ds.board.position(i, row_shift_sign));
  for (const auto& t : ds.contacts) problem.contacts.push_back({ds.board.index(t.marker), t.base_mm});
  for (const auto& t : ds.checks) problem.checks.push_back({ds.board.index(t.marker), t.base_mm});
  problem.check_covariance_mm2 = checkCovariances(ds);
  problem.contact_covariance_mm2 = contactCovariances(ds);
  return problem;
}

calib::EyeToHandOptions makeEyeToHandOptions(const PipelineConfig& config) {
  const calib::SolveOptions& s = config.solve;
  calib::EyeToHandOptions o;
  static_cast<calib::CalibrationOptions&>(o) = s;  // noise, consensus, the checks' gate, naming
  return o;
}


calib::Naming datasetNaming(const Dataset& ds) {
  // Copies, so that the Naming does not depend on the dataset's lifetime. Indices the dataset
  // does not have keep calib's default spelling.
  std::vector<std::string> ids;
  for (const auto& c : ds.captures) ids.push_back(c.id);
  const calib::Board board = ds.board;
  // As dataset.yaml's keys are named, or as a touch corrected for the C axis says (its label).
  auto touchNames = [](const std::vector<TouchEntry>& list, const char* key) {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < list.size(); ++i) {
      out.push_back(list[i].label.empty() ? std::string(key) + "[" + std::to_string(i) + "]" : list[i].label);
    }
    return out;
  };
  const std::vector<std::string> contact_names = touchNames(ds.contacts, "contacts");
  const std::vector<std::string> check_names = touchNames(ds.checks, "checks");
  calib::Naming naming;
  naming.capture = [ids](int k) {
    return k >= 0 && k < static_cast<int>(ids.size()) ? "capture '" + ids[static_cast<std::size_t>(k)] + "'"
                                                      : "capture " + std::to_string(k);
  };
  naming.marker = [board](int id) {
    return "marker " + (id >= 0 && id < std::max(board.markerCount(), 1) ? board.marker(id).toString()
                                                                        : std::to_string(id));
  };
  naming.contact = [contact_names](int c) {
    return c >= 0 && c < static_cast<int>(contact_names.size()) ? contact_names[static_cast<std::size_t>(c)]
                                                                 : "contact " + std::to_string(c);
  };
  naming.check = [check_names](int c) {
    return c >= 0 && c < static_cast<int>(check_names.size()) ? check_names[static_cast<std::size_t>(c)]
                                                               : "check " + std::to_string(c);
  };
  // A controller that counts its axes its own way (robot_axes) is told moves and positions in its
  // own numbers, which is what the user types; base's in brackets.
  if (!ds.robot_axes.identity()) {
    const calib::RobotAxes axes = ds.robot_axes;
    naming.direction = [axes](const Eigen::Vector3d& d) {
      const Eigen::Vector3d c = axes.toController(d);
      static const char* names[] = {"x", "y", "z"};
      for (int i = 0; i < 3; ++i) {
        if (std::abs(std::abs(c(i)) - 1.0) < 1e-9) {
          const int b = axes.axis[static_cast<std::size_t>(i)];
          return fmt::format("the controller's {}{} (base {}{})", c(i) < 0 ? "-" : "+", names[i], d(b) < 0 ? "-" : "",
                             std::string(1, static_cast<char>('X' + b)));
        }
      }
      return fmt::format("the controller's direction [{:.3f}, {:.3f}, {:.3f}]", c.x(), c.y(), c.z());
    };
    naming.robot_position = [axes](const Eigen::Vector3d& p) {
      const Eigen::Vector3d c = axes.toController(p);
      return fmt::format("robot [{:.1f}, {:.1f}, {:.1f}] in the controller's axes {}", c.x(), c.y(), c.z(), axes.toString());
    };
  }
  return naming;
}

std::optional<std::string> checkDistinctCaptures(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  // A real sensor never measures a board twice to the last bit: captures whose valid markers are
  // equal in every coordinate are one capture's data listed twice (a copied file), which would
  // count as two views and shrink the stated sigma for nothing.
  auto same = [](const CaptureResult& a, const CaptureResult& b) {
    if (a.markers.size() != b.markers.size() || a.markers_valid == 0) return false;
    for (std::size_t m = 0; m < a.markers.size(); ++m) {
      const auto& p = a.markers[m];
      const auto& q = b.markers[m];
      if (p.valid() != q.valid() || (p.valid() && (p.x != q.x || p.y != q.y || p.z != q.z))) return false;
    }
    return true;
  };
  for (std::size_t j = 1; j < captures.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (!captures[i].ok || !captures[j].ok || !same(captures[i], captures[j])) continue;
      return "captures '" + captures[i].id + "' and '" + captures[j].id + "' hold the same data (" + ds.captures[i].source().string() +
             " and " + ds.captures[j].source().string() +
             ": every marker equal to the last bit): one capture copied under two ids; list each stop of the robot "
             "once, with the cloud captured there";
    }
  }
  return std::nullopt;
}

std::vector<std::vector<calib::BoardMarkerPosition>> boardPositions(const Dataset& ds,
                                                                    const std::vector<CaptureResult>& captures) {
  std::vector<std::vector<calib::BoardMarkerPosition>> all(captures.size());
  for (std::size_t k = 0; k < captures.size(); ++k) {
    const CaptureResult& c = captures[k];
    if (!c.ok) continue;
    for (const auto& m : c.markers) {
      if (!m.valid()) continue;
      all[k].push_back({ds.board.position(MarkerRef{m.row, m.col, m.id}, c.row_shift_sign), Eigen::Vector3d(m.x, m.y, m.z)});
    }
  }
  return all;
}

namespace {
std::string spacingKey(const Board& board) { return board.pattern == Pattern::charuco ? "board.square" : "board.spacing"; }
double declaredPitch(const Board& board) { return board.pattern == Pattern::charuco ? board.square_mm : board.spacing_mm; }
}  // namespace

namespace {

/// How far the sensor saw the board move against how far the robot moved (least squares over the
/// capture pairs moved >= 10 mm, the markers both saw), nullopt without such a pair.
std::optional<double> sensorToRobot(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  if (ds.mounting != Mounting::eye_in_hand) return std::nullopt;
  // A sensor that turns with C sees a pair at two C angles turned, not only moved.
  const bool turning = ds.c_axis && ds.c_axis->sensor == CAxisSensor::after_c;
  double sr = 0.0, rr = 0.0;
  for (std::size_t a = 0; a < captures.size(); ++a) {
    for (std::size_t b = a + 1; b < captures.size(); ++b) {
      if (!captures[a].ok || !captures[b].ok) continue;
      if (turning && !sameCAngle(ds.captures[a].c_deg.value_or(0.0), ds.captures[b].c_deg.value_or(0.0))) continue;
      const double robot = (ds.captures[b].robot_mm - ds.captures[a].robot_mm).norm();
      if (!(robot >= 10.0)) continue;
      std::map<int, Eigen::Vector3d> seen;
      for (const auto& m : captures[a].markers) {
        if (m.valid()) seen[m.id] = Eigen::Vector3d(m.x, m.y, m.z);
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (const auto& m : captures[b].markers) {
        const auto it = seen.find(m.id);
        if (!m.valid() || it == seen.end()) continue;
        sum += Eigen::Vector3d(m.x, m.y, m.z) - it->second;
        ++n;
      }
      if (n < 3) continue;
      sr += (sum / n).norm() * robot;
      rr += robot * robot;
    }
  }
  if (!(rr > 0.0)) return std::nullopt;
  return sr / rr;
}

/// How far apart the TCP's touches (contacts and checks) put their markers against the board's
/// declared pitch: least squares over the pairs of distinct markers at least two pitches apart;
/// nullopt without such a pair. The robot's ruler where no move is (a fixed sensor).
std::optional<double> touchesToBoard(const Dataset& ds, const std::vector<CaptureResult>& captures) {
  int sign = +1;
  for (const auto& c : captures) {
    if (c.ok) {
      sign = c.row_shift_sign;
      break;
    }
  }
  std::vector<const TouchEntry*> touches;
  for (const auto* list : {&ds.contacts, &ds.checks}) {
    for (const auto& t : *list) touches.push_back(&t);
  }
  const double pitch = ds.board.pattern == Pattern::charuco ? ds.board.square_mm : ds.board.spacing_mm;
  double rb = 0.0, bb = 0.0;
  for (std::size_t a = 0; a < touches.size(); ++a) {
    for (std::size_t b = a + 1; b < touches.size(); ++b) {
      if (ds.board.index(touches[a]->marker) == ds.board.index(touches[b]->marker)) continue;
      const double board = (ds.board.position(touches[a]->marker, sign) - ds.board.position(touches[b]->marker, sign)).norm();
      if (!(board >= 2.0 * pitch)) continue;
      rb += (touches[a]->base_mm - touches[b]->base_mm).norm() * board;
      bb += board * board;
    }
  }
  if (!(bb > 0.0)) return std::nullopt;
  return rb / bb;
}

/// The depth maps' grid scale along the sensor's x and y (kx, ky: a measured length along x is kx
/// times the true one), z taken as right: every pair of markers of a capture gives
/// dx^2 / kx^2 + dy^2 / ky^2 = d0^2 - dz^2 with d0 their distance on the board -- linear in 1/kx^2
/// and 1/ky^2. A focal length off (fx or fy, or intrinsics of another resolution) scales one axis
/// alone; a board prints alike along both. nullopt when the pairs do not tell x from y.
std::optional<Eigen::Vector2d> gridScaleXY(const std::vector<std::vector<calib::BoardMarkerPosition>>& captures) {
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  for (const auto& markers : captures) {
    const std::size_t n = std::min<std::size_t>(markers.size(), 200);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const Eigen::Vector3d d = markers[j].sensor_mm - markers[i].sensor_mm;
        const double d0 = (markers[j].board_mm - markers[i].board_mm).norm();
        const Eigen::Vector2d a(d.x() * d.x(), d.y() * d.y());
        ata += a * a.transpose();
        atb += a * (d0 * d0 - d.z() * d.z());
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(ata);
  if (!(eig.eigenvalues()(0) > 1e-4 * eig.eigenvalues()(1))) return std::nullopt;
  const Eigen::Vector2d pq = ata.ldlt().solve(atb);
  if (!(pq.x() > 0.0 && pq.y() > 0.0)) return std::nullopt;
  return Eigen::Vector2d(1.0 / std::sqrt(pq.x()), 1.0 / std::sqrt(pq.y()));
}

}  // namespace

std::optional<std::string> checkBoardSpacing(const Dataset& ds, const std::vector<CaptureResult>& captures,
                                             calib::BoardPitch* pitch_out, const Eigen::Matrix3d& correction,
                                             std::string* refusal) {
  if (refusal) *refusal = "board_spacing";
  // Every capture's markers against their board positions (calib/common/board_pitch.h): the board's
  // measured pitch, in the sensor's scale (after `correction`).
  const Board& board = ds.board;
  const calib::BoardPitch pitch = calib::measureBoardPitch(boardPositions(ds, captures), correction);
  if (pitch_out) *pitch_out = pitch;
  if (!pitch.measured) return std::nullopt;
  const double ratio = pitch.ratio;
  const double measured_mm = ratio * declaredPitch(board);
  const std::string what = spacingKey(board);
  const bool depth_maps = std::any_of(ds.captures.begin(), ds.captures.end(), [](const CaptureSpec& c) {
    return c.depth.has_value();
  });
  // A grid stretched along one of the sensor's axes: no print is 8 % uneven, a focal length can
  // be (issue 26); the fit says which and by how much, so the edit offered is one the data fit.
  if (const auto k = depth_maps && ds.intrinsics ? gridScaleXY(boardPositions(ds, captures)) : std::nullopt;
      k && std::abs(k->x() / k->y() - 1.0) > 0.08) {
    if (refusal) *refusal = "depth_intrinsics";
    const filters::DepthIntrinsics& in = *ds.intrinsics;
    return fmt::format(
        "the board reads {:.3f} times its size along the sensor's x and {:.3f} times along its y ({} markers in {} "
        "captures): no print is that uneven, the focal lengths of sensor.intrinsics are off (fx {:g}, fy {:g}); these "
        "data fit fx: {:.1f}, fy: {:.1f} (check the intrinsics are this sensor's, for this image size)",
        k->x(), k->y(), pitch.markers, pitch.captures, in.fx, in.fy, in.fx * k->x(), in.fy * k->y());
  }
  if (ratio < 0.9 || ratio > 1.1) {
    // The robot as the judge (issue 26): a board defined wrong reads off in its pitch only; the
    // sensor's own lengths off (depth units, a focal length, cloud units) read off in the robot's
    // moves by the same factor. Only the edit the data fit is offered.
    // Without moves (a fixed sensor), the touches are the robot's ruler: the TCP's positions put
    // the touched markers as far apart as the board really has them.
    const std::optional<double> moves = sensorToRobot(ds, captures);
    const std::optional<double> touched = moves ? std::nullopt : touchesToBoard(ds, captures);
    if ((moves && std::abs(*moves / ratio - 1.0) < 0.1) || (touched && std::abs(*touched - 1.0) < 0.05)) {
      if (refusal) *refusal = "sensor_lengths";
      const std::string seen =
          moves ? fmt::format("the sensor's lengths are off, not the board: the markers are {:.2f} mm apart in the "
                              "clouds ({:.3f} times {} {:g} mm) and the sensor saw the board move {:.3f} times as far "
                              "as the robot moved",
                              measured_mm, ratio, what, declaredPitch(board), moves.value_or(0.0))
                : fmt::format("the sensor's lengths are off, not the board: the markers are {:.2f} mm apart in the "
                              "clouds ({:.3f} times {} {:g} mm) but {:.3f} times it where the TCP touched them",
                              measured_mm, ratio, what, declaredPitch(board), touched.value_or(0.0));
      if (!depth_maps) {
        return seen + "; check sensor.cloud_units in dataset.yaml (the clouds' unit) and the sensor's own calibration";
      }
      const double units = ds.depth_mm_per_unit.value_or(1.0);
      // A factor of ten (or 25.4) is a unit; any other a focal length.
      const double decades = std::log10(ratio);
      const bool unit_factor = std::abs(decades - std::round(decades)) < 0.02 || std::abs(ratio / 25.4 - 1.0) < 0.02 ||
                               std::abs(ratio * 25.4 - 1.0) < 0.02;
      const std::string units_text = fmt::format("sensor.depth_units (the values read as {:g} mm each; {:.3g} would "
                                                 "fit)", units, units / ratio);
      const std::string focal_text = "the focal lengths fx, fy of sensor.intrinsics (off by that factor, or given "
                                     "for another image size)";
      return fmt::format("{}; in a depth map that is {} or {}: correct the one that is wrong, and keep {}: {:g}", seen,
                         unit_factor ? units_text : focal_text, unit_factor ? focal_text : units_text, what,
                         declaredPitch(board));
    }
    // No printer or sensor is off by 10 %: the board's definition is wrong (issues 12, 18).
    return fmt::format(
        "{} is {:g} mm, but the markers are {:.2f} mm apart in the clouds ({} markers in {} captures, {:.3f} times the "
        "declared): the board definition does not match the board; set {}: {:.2f}{} (or check rows, cols and the "
        "pattern with `gantrycal inspect`)",
        what, declaredPitch(board), measured_mm, pitch.markers, pitch.captures, ratio, what, measured_mm,
        board.pattern == Pattern::asymmetric_circles ? " (between neighbouring circles of one row)" : "") +
           (touched && std::abs(*touched / ratio - 1.0) < 0.05
                ? fmt::format(" (the touches agree: they put the markers {:.3f} times {:g} mm apart)",
                              touched.value_or(0.0), declaredPitch(board))
            : depth_maps && !moves
                ? "; in a depth map sensor.depth_units or the focal lengths of sensor.intrinsics off by that factor "
                  "read the same (robot moves, or touches of markers far apart, would tell which)"
                : "");
  }
  return std::nullopt;
}

std::optional<std::string> printScaleWarning(const Board& board, const calib::BoardPitch& pitch, bool corrected,
                                             const std::string& why_unknown) {
  if (!pitch.measured) return std::nullopt;
  const double off = std::abs(pitch.ratio - 1.0);
  if (!(off > 4.0 * pitch.sigma && off > 1e-3)) return std::nullopt;
  const double declared = declaredPitch(board);
  const double measured = pitch.ratio * declared;
  if (corrected) {
    return fmt::format(
        "the board is printed at {:.1f} %: its markers are {:.3f} mm apart, not {:g} (1 sigma {:.3f} mm, with the "
        "robot as the ruler); the calibration does not depend on it; set {}: {:.3f} to record the board as "
        "it is, or print it again at 100 % (no \"fit to page\")",
        100.0 * pitch.ratio, measured, declared, pitch.sigma * declared, spacingKey(board), measured);
  }
  return fmt::format(
      "the markers are {:.3f} mm apart in the clouds, not {:g} ({:.1f} %, 1 sigma {:.3f} mm): the board is printed at "
      "that scale or the sensor measures that much {}; {}, gantrycal cannot tell which: check the print with a ruler",
      measured, declared, 100.0 * pitch.ratio, pitch.sigma * declared, pitch.ratio < 1.0 ? "short" : "long", why_unknown);
}

std::optional<MarkerPinhole> fitMarkerPinhole(const CaptureResult& c) {
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  double z_sum = 0.0, u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  int n = 0;
  for (const auto& m : c.markers) {
    if (!m.valid() || !(m.z > 0.0f)) continue;
    const Eigen::Vector2d xu(m.x / m.z, 1.0), yv(m.y / m.z, 1.0);
    au += xu * xu.transpose();
    bu += xu * m.u;
    av += yv * yv.transpose();
    bv += yv * m.v;
    z_sum += m.z;
    u_min = std::min(u_min, static_cast<double>(m.u));
    u_max = std::max(u_max, static_cast<double>(m.u));
    v_min = std::min(v_min, static_cast<double>(m.v));
    v_max = std::max(v_max, static_cast<double>(m.v));
    ++n;
  }
  if (n < 6 || !(au.determinant() > 0.0) || !(av.determinant() > 0.0)) return std::nullopt;
  const Eigen::Vector2d pu = au.ldlt().solve(bu), pv = av.ldlt().solve(bv);
  return MarkerPinhole{pu(0), pu(1), pv(0), pv(1), u_min, u_max, v_min, v_max, z_sum / n};
}

double maxMoveInView(const CaptureResult& c) {
  const std::optional<MarkerPinhole> pin = fitMarkerPinhole(c);
  if (!pin || !(std::abs(pin->fx) > 1.0) || !(std::abs(pin->fy) > 1.0)) return 0.0;
  const double z = pin->mean_z_mm;
  // The frame around the markers: an eighth of their extent.
  const double border_u = (pin->u_max - pin->u_min) / 8.0, border_v = (pin->v_max - pin->v_min) / 8.0;
  const double room_u = std::max(pin->u_min, c.width - 1.0 - pin->u_max) - border_u;
  const double room_v = std::max(pin->v_min, c.height - 1.0 - pin->v_max) - border_v;
  return std::max({0.0, room_u * z / std::abs(pin->fx), room_v * z / std::abs(pin->fy)});
}

namespace {

/// How a calibration ends: its exit code and, unless ok, the one message.
struct Outcome {
  int code = kExitOk;
  std::string error;
  std::string refusal;  ///< the stable code (refusal.h), unless ok
};

/// The outcome of a refusal by its code.
Outcome refused(const char* refusal, std::string error) {
  const RefusalCode* entry = findRefusal(refusal);
  if (!entry) throw std::logic_error(std::string("no such refusal code: ") + refusal);
  return {entry->exit_code, std::move(error), entry->code};
}

/// The outcome of a failed solve: its status is its code.
Outcome refused(const calib::Calibration& solve, std::string error) {
  return refused(refusalOf(solve.status), std::move(error));
}

/// The captures' stages done: the failed captures that end the run (an internal error first,
/// then unreadable input, exit 2, before data that only cannot calibrate, exit 1), or a warning
/// for each one left out. Drop, don't sink: a capture whose board is not found is left out when
/// the first capture (which defines the markers' numbering) and at least 3 in all remain (1 for
/// eye_to_hand: one capture of the static board is enough); the solve then says whether the rest
/// determine the rotation.
std::optional<Outcome> leaveOutFailedCaptures(const Dataset& ds, CalibrationRun& run) {
  for (const int code : {kExitInternal, kExitBadInput}) {
    for (const auto& c : run.captures) {
      if (!c.ok && c.exit_code == code) return Outcome{c.exit_code, c.error, c.refusal};
    }
  }
  const int needed = ds.mounting == Mounting::eye_to_hand ? 1 : 3;
  int usable = 0;
  for (const auto& c : run.captures) usable += c.ok ? 1 : 0;
  for (const auto& c : run.captures) {
    if (c.ok) continue;
    if (c.index == 0 || usable < needed) {
      std::string error = c.error;
      if (c.index != 0 && run.captures.size() > 1) {
        error += fmt::format(" (it cannot be left out: {} of {} captures remain, at least {} {} needed)", usable,
                             run.captures.size(), needed, needed == 1 ? "is" : "are");
      }
      return Outcome{c.exit_code, error, c.refusal};
    }
    run.warnings.push_back(fmt::format("capture '{}' is left out ({} captures remain): {}", c.id, usable, c.error));
  }
  return std::nullopt;
}

/// A failed solve's message led by `cause` in place of its first line (the tables after it kept):
/// the checks written in another frame are that, not a wrong calibration.
std::string ledBy(const calib::Calibration& solve, const std::string& cause) {
  const std::string& error = solve.message;
  return cause + error.substr(std::min(error.find('\n'), error.size()));
}

/// A failed solve's message with the likely cause (diagnoseTouches, diagnoseFixedSensorTouches) right after its
/// first line, before any table the message holds.
std::string withFindings(const calib::Calibration& solve, const std::vector<std::string>& findings) {
  std::string error = solve.message;
  std::size_t line_end = std::min(error.find('\n'), error.size());
  if (!findings.empty() && solve.status == calib::Status::no_contact_consensus) {
    // The finding explains the disagreement: it replaces the advice to re-touch (the table stays).
    std::string lead;
    for (const auto& f : findings) lead += (lead.empty() ? "" : "; ") + f;
    return lead + error.substr(line_end);
  }
  if (!findings.empty() && line_end > 0 && error[line_end - 1] == '.') error.erase(--line_end, 1);
  std::string likely;
  for (const auto& f : findings) likely += ". Likely: " + f;
  error.insert(line_end, likely);
  return error;
}

/// The fixed sensor (calib/eye_to_hand/eye_to_hand.h): no moves, the touches tie the sensor to base.
Outcome solveFixedSensor(const Dataset& ds, const PipelineConfig& config, CalibrationRun& run) {
  const auto t_solve = Clock::now();
  calib::EyeToHandOptions options = makeEyeToHandOptions(config);
  options.naming = datasetNaming(ds);
  options.robot_axes_declared = ds.robot_axes_given;
  const calib::EyeToHandProblem problem = makeEyeToHandProblem(ds, run.captures);
  run.eye_to_hand = calib::solveEyeToHand(problem, options);
  run.timings_s["solve"] = secondsSince(t_solve);
  for (const auto& w : run.eye_to_hand->warnings) run.warnings.push_back(w.message);
  if (run.board_pitch) {
    // The touches are the robot's ruler here: the pitch over the sensor's scale against them is
    // the print's (calib/eye_to_hand/eye_to_hand.h); with fewer than 3 touches fitted it stays open.
    const calib::EyeToHandResult& e = *run.eye_to_hand;
    if (e.scale_measured && e.sensor_vs_touches > 0.0) {
      calib::BoardPitch print = *run.board_pitch;
      print.ratio = run.board_pitch->ratio / e.sensor_vs_touches;
      print.sigma = std::hypot(run.board_pitch->sigma, e.sensor_vs_touches_sigma);
      if (auto w = printScaleWarning(ds.board, print, true)) run.warnings.push_back(*w);
    } else if (auto w = printScaleWarning(ds.board, *run.board_pitch, false,
                                          "with fewer than 3 touches to measure the sensor against")) {
      run.warnings.push_back(*w);
    }
  }
  // A touch left out, or a check off, that lies on another marker: which one it was.
  const std::vector<std::string> findings = diagnoseFixedSensorTouches(ds, problem, *run.eye_to_hand, options.naming);
  if (const auto frame = run.eye_to_hand->status == calib::Status::checks_disagree && findings.empty()
                             ? checksInAnotherFrame(*run.eye_to_hand, problem.contacts, options.naming)
                             : std::nullopt) {
    return refused("checks_in_another_frame", ledBy(*run.eye_to_hand, *frame));
  }
  if (!run.eye_to_hand->ok()) return refused(*run.eye_to_hand, withFindings(*run.eye_to_hand, findings));
  run.warnings.insert(run.warnings.end(), findings.begin(), findings.end());
  return {};
}

/// The print scale of an eye_in_hand run: with the robot as the ruler (the sensor corrected, or
/// measured to agree) the pitch left is the print's; otherwise it may be either.
void judgePrintScale(const Dataset& ds, CalibrationRun& run) {
  const calib::SolveResult& solve = *run.eye_in_hand;
  const bool scale_refused = solve.status == calib::Status::sensor_scale_mismatch;
  const bool robot_ruler = solve.sensor_scale.has_value() && !scale_refused;
  // A solve refused before it measured the sensor against the moves: the pitch is not yet
  // judged (the refusal's cause may be what puts it off, a focal length for one).
  if (!solve.ok() && !solve.sensor_scale && !scale_refused) return;
  if (robot_ruler && run.board_pitch) {
    run.board_pitch = calib::measureBoardPitch(boardPositions(ds, run.captures), solve.sensor_correction.matrix);
    run.board_pitch_corrected = true;
    // The robot's ruler reaches the board through the sensor's scale: its sigma adds.
    run.board_pitch->sigma = std::hypot(run.board_pitch->sigma, solve.sensor_scale->sigma);
  }
  if (run.board_pitch) {
    if (auto w = printScaleWarning(ds.board, *run.board_pitch, run.board_pitch_corrected,
                                   scale_refused ? "as the sensor's own scale is off against the robot's moves "
                                                   "(solve.sensor_scale=fixed keeps it uncorrected)"
                                                 : kNoRobotRuler)) {
      run.warnings.push_back(*w);
    }
  }
}


/// The sensor on the tool (calib/eye_in_hand/hand_eye.h): the moves give the rotation, the touches the
/// translation; `pitch` is the board's measured pitch (its residual enters the checks' error).
Outcome solveMovingSensor(const Dataset& ds, const PipelineConfig& config, const calib::BoardPitch& pitch,
                          CalibrationRun& run) {
  const auto t_solve = Clock::now();
  const calib::HandEyeProblem problem = makeProblem(ds, run.captures);
  calib::SolveOptions solve_options = makeSolveOptions(config);
  // How far the board can move and stay in view: a suggested move beyond it cannot work.
  for (const auto& c : run.captures) {
    if (c.ok) {
      solve_options.motion.max_move_in_view_mm = maxMoveInView(c);
      break;
    }
  }
  solve_options.naming = datasetNaming(ds);
  // What a marker errs by against the printed grid, its repeating bias included: part of a
  // check's predicted error (calib/common/noise.h).
  if (pitch.measured) solve_options.noise.marker_bias_sigma_mm = pitch.residual_rms_mm;
  run.eye_in_hand = calib::solveHandEye(problem, solve_options);
  const calib::SolveResult& solve = *run.eye_in_hand;
  run.timings_s["solve"] = secondsSince(t_solve);
  for (const auto& w : solve.warnings) {
    // A capture left out above has no markers: the solve's "not seen in another capture" repeats it.
    const bool repeats = w.kind == calib::WarningKind::capture_unshared &&
                         std::all_of(w.concerns.captures.begin(), w.concerns.captures.end(),
                                     [&](int k) { return !run.captures[static_cast<std::size_t>(k)].ok; });
    if (!repeats) run.warnings.push_back(w.message);
  }
  judgePrintScale(ds, run);
  // Which mistake explains touches that disagree (a wrong index, another numbering)?
  const std::vector<std::string> findings = diagnoseTouches(ds, problem, solve_options, solve);
  if (const auto frame = solve.status == calib::Status::checks_disagree && findings.empty()
                             ? checksInAnotherFrame(solve, problem.contacts, solve_options.naming)
                             : std::nullopt) {
    return refused("checks_in_another_frame", ledBy(solve, *frame));
  }
  if (!solve.ok()) return refused(solve, withFindings(solve, findings));
  run.warnings.insert(run.warnings.end(), findings.begin(), findings.end());
  if (solve.best_effort) {
    run.warnings.push_back("best effort: the contacts do not agree, the translation is the best guess the user asked for");
  }
  return {};
}

/// checkBoardOrientation, for a sensor that turns with C among the captures at each C angle (the
/// first at that angle the reference): between angles the board is seen turned by C.
std::optional<std::string> checkOrientationPerAngle(const Dataset& ds, const std::vector<CaptureResult>& captures,
                                                    std::vector<std::string>* warnings) {
  if (!ds.c_axis || ds.c_axis->sensor != CAxisSensor::after_c) return checkBoardOrientation(ds, captures, warnings);
  std::vector<double> angles;
  for (const auto& c : ds.captures) {
    const double a = c.c_deg.value_or(0.0);
    if (std::none_of(angles.begin(), angles.end(), [&](double x) { return sameCAngle(x, a); })) angles.push_back(a);
  }
  for (const double a : angles) {
    std::vector<CaptureResult> at;
    for (std::size_t k = 0; k < captures.size() && k < ds.captures.size(); ++k) {
      if (sameCAngle(ds.captures[k].c_deg.value_or(0.0), a) && captures[k].ok) at.push_back(captures[k]);
    }
    if (auto turned = checkBoardOrientation(ds, at, warnings)) return turned;
  }
  // A grid renumbered across the angles (numberTurnedGrid): its half turn against the shade of
  // the square outside [0, 0], where the board shows it.
  if (gridTurnsWithC(ds) && ds.board.pattern == Pattern::chessboard && (ds.board.rows + ds.board.cols) % 2 == 1) {
    std::vector<CaptureResult> ok;
    for (const auto& c : captures) {
      if (c.ok) ok.push_back(c);
    }
    if (!ok.empty() && ok.front().index == 0) {
      if (auto turned = cornerShadeTurned(ds, ok, nullptr, true)) return turned;
    }
  }
  return std::nullopt;
}

/// Each capture's valid markers, what checkCAxisMounting compares.
std::vector<SeenMarkers> seenMarkers(const std::vector<CaptureResult>& captures) {
  std::vector<SeenMarkers> seen(captures.size());
  for (std::size_t k = 0; k < captures.size(); ++k) {
    for (const auto& m : captures[k].markers) {
      if (!m.valid()) continue;
      seen[k].ids.push_back(m.id);
      seen[k].sensor_mm.emplace_back(m.x, m.y, m.z);
    }
  }
  return seen;
}

/// A sensor declared before C whose capture at another C angle sees the board turned by about
/// that angle (within a quarter of it, checkCAxisMounting's rule) against the first capture: the
/// sensor turns with C (c_axis_mounting's message; `told_auto`: `sensor: auto` found it before C, so
/// the captures contradict each other), nullopt otherwise.
std::optional<std::string> turnedWithC(const Dataset& ds, const std::vector<CaptureResult>& captures, bool told_auto) {
  if (!ds.c_axis || ds.c_axis->sensor != CAxisSensor::before_c || captures.empty() || !captures[0].ok) {
    return std::nullopt;
  }
  const calib::BoardAxes reference = boardAxesOf(ds.board, captures[0]);
  if (!reference.ok) return std::nullopt;
  const double c0 = ds.captures[0].c_deg.value_or(0.0);
  for (std::size_t k = 1; k < captures.size() && k < ds.captures.size(); ++k) {
    const double c = ds.captures[k].c_deg.value_or(0.0);
    const double turn = std::abs(std::remainder(c - c0, 360.0));
    if (!captures[k].ok || turn < 5.0) continue;
    const calib::BoardAxes axes = boardAxesOf(ds.board, captures[k]);
    if (!axes.ok) continue;
    const calib::BoardAxesComparison cmp = calib::compareBoardAxes(reference, axes);
    const bool turned = cmp.turn == calib::BoardTurn::turned || cmp.turn == calib::BoardTurn::turned_180;
    if (!turned || std::abs(cmp.rotation_deg - turn) > turn / 4.0) continue;
    return fmt::format(
        "{}:{}: 'c_axis': {}, but capture '{}' (C {:g} deg) sees the board turned by {:.1f} deg against capture '{}' "
        "(C {:g} deg), as C turned: {}",
        ds.file.string(), ds.c_axis->line, told_auto ? "sensor auto found the sensor before C" : "says before_c",
        captures[k].id, c, cmp.rotation_deg, captures[0].id, c0,
        told_auto ? "the captures contradict each other (the board or the sensor moved between them); fix it and "
                    "capture again, or declare the mounting"
                  : "the sensor turns with the tool; set sensor: after_c (or auto)");
  }
  return std::nullopt;
}

/// The square outside marker [0, 0] of a chessboard renumbered by `quarters` quarter turns: the
/// one outside the corner marker that becomes [0, 0], of the other shade when the corners' squares
/// are an odd number of squares apart (rows or cols, counted in squares between them).
filters::SquareShade turnedCornerSquare(const Board& board, filters::SquareShade shade, int quarters) {
  if (shade == filters::SquareShade::unknown || quarters % 4 == 0) return shade;
  const std::vector<int> ids = calib::turnedIds(board, quarters);
  const auto corner = static_cast<int>(std::find(ids.begin(), ids.end(), 0) - ids.begin());
  const int r = corner / board.cols, c = corner % board.cols;
  const int apart = (r == 0 ? 0 : board.rows) + (c == 0 ? 0 : board.cols);
  if (apart % 2 == 0) return shade;
  return shade == filters::SquareShade::dark ? filters::SquareShade::light : filters::SquareShade::dark;
}

/// `text` with every "marker [r, c]" renamed by `ids` (turnedIds): a capture's own lines after
/// its renumbering.
std::string renamedMarkers(const std::string& text, const Board& board, const std::vector<int>& ids) {
  static const std::regex name(R"(marker \[(\d+), (\d+)\])");
  std::string out;
  auto last = text.cbegin();
  for (std::sregex_iterator it(text.begin(), text.end(), name), end; it != end; ++it) {
    const int id = std::stoi((*it)[1]) * board.cols + std::stoi((*it)[2]);
    out.append(last, (*it)[0].first);
    if (id >= 0 && id < static_cast<int>(ids.size())) {
      const int to = ids[static_cast<std::size_t>(id)];
      out += fmt::format("marker [{}, {}]", to / board.cols, to % board.cols);
    } else {
      out.append((*it)[0].first, (*it)[0].second);
    }
    last = (*it)[0].second;
  }
  out.append(last, text.cend());
  return out;
}

/// A grid board seen by a sensor after C (gridTurnsWithC): every capture renumbered to the first
/// capture's numbering (calib/c_axis/turned_numbering.h), its pictures redrawn; the refusal when
/// the moves cannot tell a turned view's numbering (c_axis_after_c) or none fits them.
std::optional<Outcome> numberTurnedGrid(const Dataset& ds, const PipelineConfig& config, const RunOptions& options,
                                        CalibrationRun& run) {
  calib::TurnedNumberingOptions o;
  o.naming = datasetNaming(ds);
  o.sensor_sigma_mm = config.solve.noise.sensor_sigma_mm;
  o.same_angle_deg = calib::SensorAfterCOptions{}.same_angle_deg;
  const calib::TurnedNumbering numbering =
      calib::resolveTurnedNumbering(makeSensorAfterCProblem(ds, run.captures), ds.board, o);
  if (!numbering.ok()) {
    // Data that cannot tell a grid's numbering are c_axis_after_c's; a view turned at one C angle
    // board_turned's; moves that disagree, too few markers or no rotation the status's.
    using Reason = calib::TurnedNumberingReason;
    const char* code = numbering.reason == Reason::no_move_at_angle || numbering.reason == Reason::direction_unconfirmed
                           ? "c_axis_after_c"
                       : numbering.reason == Reason::turned_within_angle ? "board_turned"
                       : numbering.reason == Reason::invalid_input       ? "internal_error"
                                                                         : refusalOf(numbering.status);
    return refused(code, numbering.reason == Reason::invalid_input
                             ? "internal error (a bug in gantrycal, please report it): " + numbering.message
                             : numbering.message);
  }
  for (CaptureResult& c : run.captures) {
    const auto k = static_cast<std::size_t>(c.index);
    const int q = k < numbering.quarters.size() ? numbering.quarters[k] : 0;
    if (!c.ok || q == 0) continue;
    const std::vector<int> ids = calib::turnedIds(ds.board, q);
    for (auto& m : c.markers) {
      if (m.id < 0 || m.id >= static_cast<int>(ids.size())) continue;
      m.id = ids[static_cast<std::size_t>(m.id)];
      m.row = m.id / ds.board.cols;
      m.col = m.id % ds.board.cols;
    }
    // Row-major again, as the extraction gives them.
    std::sort(c.markers.begin(), c.markers.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    c.corner_square = turnedCornerSquare(ds.board, c.corner_square, q);
    c.numbering_quarters = q;
    for (std::string& line : c.unusable) line = renamedMarkers(line, ds.board, ids);
    // Its own lines, and the run's copies of them.
    const std::string own = "capture '" + c.id + "': ";
    for (std::string& line : run.warnings) {
      if (line.rfind(own, 0) == 0 && std::find(c.warnings.begin(), c.warnings.end(), line) != c.warnings.end()) {
        line = renamedMarkers(line, ds.board, ids);
      }
    }
    for (std::string& line : c.warnings) line = renamedMarkers(line, ds.board, ids);
    if (!options.annotate && !options.thumbnails) continue;
    try {
      const filters::Capture capture = filters::loadCapture(ds.captures[k].source(), loadOptions(ds, ds.captures[k], config));
      drawImages(capture, options, c);
    } catch (const std::exception&) {
      // loaded once already; without it the pictures keep the image's own numbering
      c.thumbnail_jpeg.clear();
      c.annotated = cv::Mat();
    }
  }
  return std::nullopt;
}

/// The refusal code of a failed sensor-after-C solve: a sensor that does not turn is declared
/// where it is not (c_axis_mounting); every other by its status.
const char* afterCRefusal(const calib::SensorAfterCResult& r) {
  return r.reason == calib::AfterCReason::sensor_not_turning ? "c_axis_mounting" : refusalOf(r.status);
}

/// The sensor that turns with the tool (calib/c_axis/sensor_after_c.h): the captures at several C
/// angles give the rotation, the axis and the sensor's position across it; the touches at theirs
/// the rest.
Outcome solveTurningSensor(const Dataset& ds, const PipelineConfig& config, CalibrationRun& run) {
  const auto t_solve = Clock::now();
  const calib::SensorAfterCProblem problem = makeSensorAfterCProblem(ds, run.captures);
  calib::SensorAfterCOptions options = makeSensorAfterCOptions(config);
  options.naming = datasetNaming(ds);
  // What a marker errs by against the printed grid: part of a check's predicted error.
  if (run.board_pitch && run.board_pitch->measured) options.noise.marker_bias_sigma_mm = run.board_pitch->residual_rms_mm;
  run.after_c = calib::solveSensorAfterC(problem, options);
  run.timings_s["solve"] = secondsSince(t_solve);
  const calib::SensorAfterCResult& r = *run.after_c;
  for (const auto& w : r.warnings) run.warnings.push_back(w.message);
  // The robot's moves are compared with the sensor's at one C angle only: the pitch is the sensor's.
  if (run.board_pitch) {
    if (auto w = printScaleWarning(ds.board, *run.board_pitch, false)) run.warnings.push_back(*w);
  }
  if (r.axis.ok()) run.c_axis = r.axis;
  if (!r.ok()) return refused(afterCRefusal(r), r.message);
  return {};
}

CalibrationRun calibrateOnce(const Dataset& ds, const PipelineConfig& config, const RunOptions& options);

/// The options of a re-run: the same stages, no pictures (the refused or first run keeps its own).
RunOptions rerunOptions(RunOptions options) {
  options.annotate = false;
  options.thumbnails = false;
  return options;
}

/// Every capture a depth map, with sensor.intrinsics: the depth-map settings a re-run can try.
bool allDepthMaps(const Dataset& ds) {
  return ds.intrinsics && std::all_of(ds.captures.begin(), ds.captures.end(),
                                      [](const CaptureSpec& c) { return c.depth.has_value(); });
}

/// The calibration re-run with the principal point that undoes a shear with depth `k` (x and y
/// per mm of z; calib/eye_in_hand/diagnostics.h, AxisDiagnostics: x' = x - (dcx / fx) z, so
/// cx = cx' + k.x fx): the re-run, and in `keys` the values changed ("cx: 199.6 (for 219.5)").
/// nullopt when neither moves by half a pixel.
std::optional<CalibrationRun> rerunWithPrincipalPoint(const Dataset& ds, const PipelineConfig& config,
                                                      const RunOptions& options, const Eigen::Vector2d& k,
                                                      std::string* keys) {
  const filters::DepthIntrinsics& given = *ds.intrinsics;
  Dataset refit = ds;
  filters::DepthIntrinsics& fitted = *refit.intrinsics;
  fitted.cx = given.cx + k.x() * given.fx;
  fitted.cy = given.cy + k.y() * given.fy;
  const bool move_x = std::abs(fitted.cx - given.cx) >= 0.5, move_y = std::abs(fitted.cy - given.cy) >= 0.5;
  if (!move_x && !move_y) return std::nullopt;
  if (!move_x) fitted.cx = given.cx;
  if (!move_y) fitted.cy = given.cy;
  keys->clear();
  if (move_x) *keys += fmt::format("cx: {:.1f} (for {:g})", fitted.cx, given.cx);
  if (move_y) *keys += fmt::format("{}cy: {:.1f} (for {:g})", keys->empty() ? "" : ", ", fitted.cy, given.cy);
  return calibrateOnce(refit, config, rerunOptions(options));
}

/// "the robot's noise 0.012 mm, 12 checks mean 0.090 mm": what a re-run gave.
std::string rerunGave(const calib::Calibration& solve) {
  std::string how = fmt::format("the robot's noise {:.3f} mm", solve.noise.robot.estimate_mm);
  if (!solve.checks.empty()) how += fmt::format(", {} checks mean {:.3f} mm", solve.checks.size(), solve.check_mean_mm);
  return how;
}

/// A moving sensor's solve refused because its points shear with depth (calib's depth_shear, as
/// a principal point off makes them: x' = x - (dcx / fx) z): for depth maps, the cx and cy these
/// data fit, offered only when the whole calibration re-run with them succeeds (issue 26: an
/// edit is suggested once the data fit it). The outcome with that said; nullopt when it does not
/// apply or the re-run fails too.
std::optional<Outcome> principalPointFit(const Dataset& ds, const PipelineConfig& config, const RunOptions& options,
                                         const CalibrationRun& run, const Outcome& outcome) {
  // The translation-only solve's shear, or the sensor-after-C solve's at one C angle (which it
  // names only where the shear explains the moves).
  const std::optional<Eigen::Vector2d> shear = run.eye_in_hand ? run.eye_in_hand->depth_shear
                                               : run.after_c  ? run.after_c->depth_shear
                                                              : std::nullopt;
  const bool explains = run.eye_in_hand ? run.eye_in_hand->depth_shear_explains : true;
  if (!shear || !allDepthMaps(ds)) return std::nullopt;
  std::string keys;
  const std::optional<CalibrationRun> again = rerunWithPrincipalPoint(ds, config, options, *shear, &keys);
  if (!again || !again->ok || !again->calibration()) return std::nullopt;
  // After C the shear is named from the moves alone (a gantry's Z off square fits one too):
  // the cx or cy is offered only when the re-run leaves the robot at a gantry's usual noise.
  constexpr double kUsualRobotMm = 0.05;
  if (run.after_c && !(again->calibration()->noise.robot.estimate_mm <= 3.0 * kUsualRobotMm)) return std::nullopt;
  const std::string how = rerunGave(*again->calibration());
  Outcome out = outcome;
  if (explains) {
    out = refused("depth_intrinsics", outcome.error);
    out.error += fmt::format(". These data fit sensor.intrinsics {}: re-solved with it, the calibration succeeds ({}); "
                             "set it if the intrinsics given are not this sensor's own at this image size, else have "
                             "the sensor's calibration checked",
                             keys, how);
  } else {
    out.error += fmt::format(". sensor.intrinsics {} would fit (re-solved with it: {})", keys, how);
  }
  return out;
}

/// A moving sensor's solve refused while the board reads a little longer along one of the
/// sensor's axes than along the other (gridScaleXY; from 8 % checkBoardSpacing refuses it
/// outright): a focal length off (fx or fy) stretches the sensor's points along that axis, and the
/// robot's moves along it then disagree with what the sensor saw, as a mistyped robot position
/// would. The fx or fy these data fit is offered only when the whole calibration re-run with it
/// succeeds (issue 26); nullopt when it does not apply or the re-run fails too.
std::optional<Outcome> focalLengthFit(const Dataset& ds, const PipelineConfig& config, const RunOptions& options,
                                      const CalibrationRun& run) {
  // A print is even to a fraction of a per cent along its two axes; below 1.5 % a focal length
  // off costs less than the robot's noise over a board's width.
  constexpr double kMinStretch = 0.015;
  if (!run.eye_in_hand || !allDepthMaps(ds)) return std::nullopt;
  const std::optional<Eigen::Vector2d> k = gridScaleXY(boardPositions(ds, run.captures));
  if (!k || !(std::abs(k->x() / k->y() - 1.0) > kMinStretch)) return std::nullopt;
  const filters::DepthIntrinsics& given = *ds.intrinsics;
  // The axis further from its declared scale is the one off; the other keeps its value.
  const bool x_off = std::abs(k->x() - 1.0) >= std::abs(k->y() - 1.0);
  Dataset refit = ds;
  filters::DepthIntrinsics& fitted = *refit.intrinsics;
  if (x_off) fitted.fx = given.fx * k->x() / k->y();
  else fitted.fy = given.fy * k->y() / k->x();
  const CalibrationRun again = calibrateOnce(refit, config, rerunOptions(options));
  if (!again.ok || !again.eye_in_hand) return std::nullopt;
  const std::string how = rerunGave(*again.eye_in_hand);
  std::string error = fmt::format(
      "the board reads {:.3f} times its size along the sensor's x and {:.3f} times along its y, and the robot's moves "
      "disagree with what the sensor saw: the focal length {} of sensor.intrinsics looks off. These data fit {}: {:.1f} "
      "(for {:g}): re-solved with it, the calibration succeeds ({}); set it if the intrinsics given are not this "
      "sensor's own at this image size, else have the sensor's calibration checked (read as given, the moves along "
      "the sensor's {} look like a mistyped robot position)",
      k->x(), k->y(), x_off ? "fx" : "fy", x_off ? "fx" : "fy", x_off ? fitted.fx : fitted.fy,
      x_off ? given.fx : given.fy, how, x_off ? "x" : "y");
  return refused("depth_intrinsics", std::move(error));
}

/// A calibration that succeeded with the sensor's points corrected by a direction-dependent
/// stretch: when that stretch is a shear with depth (a depth map's principal point off) and the
/// calibration re-run with the cx or cy that undoes it succeeds with the sensor rigid, the
/// warning saying so (the result stands: the full correction models the shear).
std::optional<std::string> correctedShear(const Dataset& ds, const PipelineConfig& config, const RunOptions& options,
                                          const CalibrationRun& run) {
  const calib::SolveResult& solve = *run.eye_in_hand;
  if (!solve.sensor_correction.applied || !solve.sensor_correction.full || !solve.axes || !allDepthMaps(ds) ||
      !calib::depthShearNotable(*solve.axes)) {
    return std::nullopt;
  }
  std::string keys;
  const std::optional<CalibrationRun> again = rerunWithPrincipalPoint(ds, config, options, solve.axes->depth_shear, &keys);
  if (!again || !again->ok || !again->eye_in_hand || again->eye_in_hand->sensor_correction.full) return std::nullopt;
  const Eigen::Vector2d& k = solve.axes->depth_shear;
  return fmt::format(
      "the sensor's points are corrected by a direction-dependent stretch (sensor_correction in calibration.yaml; "
      "uncorrected the translation would move by {:.2f} mm), and that stretch is a shear with depth: per mm along "
      "its z its points move {:.4f} mm along its x and {:.4f} mm along its y ({:.2f} deg), as a depth map's principal "
      "point off makes them. Re-run with sensor.intrinsics {}, the sensor needs no direction-dependent correction "
      "({}): set it if the intrinsics given are not this sensor's own at this image size",
      solve.sensor_correction.uncorrected_translation_shift_mm, k.x(), k.y(),
      std::atan(k.norm()) * 180.0 / 3.14159265358979323846, keys, rerunGave(*again->eye_in_hand));
}

}  // namespace

CalibrationRun runCalibration(const Dataset& ds, const PipelineConfig& config, const RunOptions& options) {
  const auto t0 = Clock::now();
  CalibrationRun run = calibrateOnce(ds, config, options);
  if (run.after_c && !run.ok && run.after_c->depth_shear) {
    // The sensor after C refused for a shear with depth at one C angle: the depth maps'
    // principal point the data fit, as for the translation-only solve below.
    const Outcome before{run.exit_code, run.error, run.refusal};
    if (std::optional<Outcome> fit = principalPointFit(ds, config, options, run, before)) {
      run.after_c->concerns = {};
      run.after_c->message = fit->error;
      run.exit_code = fit->code;
      run.error = fit->error;
      run.refusal = fit->refusal;
      run.timings_s["total"] = secondsSince(t0);
    }
    return run;
  }
  if (!run.eye_in_hand || ds.mounting != Mounting::eye_in_hand) return run;
  if (run.ok) {
    if (std::optional<std::string> w = correctedShear(ds, config, options, run)) {
      // It says what the stretch is: the warning naming it by its principal stretches goes.
      run.warnings.erase(std::remove_if(run.warnings.begin(), run.warnings.end(),
                                        [](const std::string& x) {
                                          return x.rfind("the sensor's scale differs by direction", 0) == 0;
                                        }),
                         run.warnings.end());
      run.warnings.push_back(std::move(*w));
      run.timings_s["total"] = secondsSince(t0);
    }
    return run;
  }
  // A refusal of the moves against the sensor: the depth maps' intrinsics the data fit, when a
  // re-run with them succeeds (any other refusal has its own cause).
  const calib::Status status = run.eye_in_hand->status;
  if (status != calib::Status::degenerate_motion && status != calib::Status::inconsistent_moves) return run;
  const Outcome before{run.exit_code, run.error, run.refusal};
  std::optional<Outcome> fit;
  if (run.eye_in_hand->depth_shear) fit = principalPointFit(ds, config, options, run, before);
  if (!fit) fit = focalLengthFit(ds, config, options, run);
  if (fit) {
    if (fit->refusal == "depth_intrinsics") run.eye_in_hand->concerns = {};  // no capture is to blame
    run.eye_in_hand->message = fit->error;  // report.json's solve says what the refusal says
    run.exit_code = fit->code;
    run.error = fit->error;
    run.refusal = fit->refusal;
  }
  run.timings_s["total"] = secondsSince(t0);
  return run;
}

namespace {

/// A sensor declared after C with an asymmetric circle grid (prepareCAxis refuses it, its turned
/// views cannot be numbered): refused with the first turned capture's own failure, unless the
/// captures show the sensor before C (then the mounting's refusal) or one of them is unreadable
/// (said as it is, leaveOutFailedCaptures' order); nullopt for any other dataset.
std::optional<Outcome> refuseAfterCAsymmetricGrid(const Dataset& given, const PipelineConfig& config,
                                                  const CalibrationRun& run) {
  if (!given.c_axis || given.c_axis->automatic || given.c_axis->sensor != CAxisSensor::after_c ||
      given.board.pattern != Pattern::asymmetric_circles) {
    return std::nullopt;
  }
  auto boardFailed = [](const CaptureResult& c) {
    return c.refusal == "board_definition" || c.refusal == "board_not_found" || c.refusal == "board_plane_not_found" ||
           c.refusal == "board_without_depth";
  };
  for (const int code : {kExitInternal, kExitBadInput}) {
    for (const auto& c : run.captures) {
      if (!c.ok && c.exit_code == code && !boardFailed(c)) return Outcome{c.exit_code, c.error, c.refusal};
    }
  }
  const CAxisMountEvidence mount = checkCAxisMounting(given, seenMarkers(run.captures));
  if (!mount.refusal.empty() && mount.seen == CAxisSensor::before_c) return refused(mount.refusal.c_str(), mount.error);
  const CAxisPreparation grid = prepareCAxis(given, config.solve.noise);
  std::string error = grid.error;
  for (std::size_t k = 0; k < run.captures.size() && k < given.captures.size(); ++k) {
    const CaptureResult& c = run.captures[k];
    if (c.ok || !boardFailed(c) || given.captures[k].c_deg.value_or(0.0) == 0.0) continue;
    error += fmt::format(" (capture '{}' at C {:g} deg: {})", c.id, *given.captures[k].c_deg, c.error);
    break;
  }
  return refused(grid.refusal.c_str(), error);
}

/// `sensor: auto` with an asymmetric circle grid: a view a quarter turn off reads as rows and
/// columns swapped (its staggered rows cannot be numbered turned), which a sensor after C makes:
/// such a capture's error away from the first capture's C angle says so.
void explainAutoAsymmetricGrid(const Dataset& given, CalibrationRun& run) {
  if (!given.c_axis || !given.c_axis->automatic || given.board.pattern != Pattern::asymmetric_circles ||
      given.captures.empty()) {
    return;
  }
  for (std::size_t k = 0; k < run.captures.size() && k < given.captures.size(); ++k) {
    CaptureResult& c = run.captures[k];
    if (c.ok || c.refusal != "board_definition" ||
        sameCAngle(given.captures[k].c_deg.value_or(0.0), given.captures[0].c_deg.value_or(0.0))) {
      continue;
    }
    c.error += fmt::format("; or the sensor turns with C (captured here at C {:g} deg), which an asymmetric circle "
                           "grid cannot be numbered for: use a ChArUco board, a chessboard or a symmetric circle grid",
                           given.captures[k].c_deg.value_or(0.0));
  }
}

/// The C axis between the captures and the solve: where the sensor sits, as declared against
/// what the captures show (or told by them, `sensor: auto`), then the touches where the TCP stood
/// (prepareCAxis, into `prepared`: its dataset is the one the solve takes, its axis in `run`), and
/// `solve_config`, the config the solve takes: `config` with the contact prior widened when the
/// touches at several C angles scatter more than it. The refusal, if any.
std::optional<Outcome> mountCAxis(const Dataset& given, const PipelineConfig& config, CalibrationRun& run,
                                  CAxisPreparation& prepared, PipelineConfig& solve_config) {
  Dataset mounted = given;
  if (given.c_axis) {
    const CAxisMountEvidence mount = checkCAxisMounting(given, seenMarkers(run.captures));
    if (!mount.refusal.empty()) return refused(mount.refusal.c_str(), mount.error);
    if (given.c_axis->automatic && mount.seen) {
      mounted.c_axis->sensor = *mount.seen;
      mounted.c_axis->automatic = false;
      run.warnings.push_back(fmt::format("c_axis: sensor auto is {}: {}", toString(*mount.seen), mount.evidence));
    }
  }
  if (auto with_c = turnedWithC(mounted, run.captures, given.c_axis && given.c_axis->automatic)) {
    return refused("c_axis_mounting", *with_c);
  }
  prepared = prepareCAxis(mounted, config.solve.noise);
  run.c_axis = std::move(prepared.axis);
  run.c_axis_contacts = prepared.axis_contacts;
  run.warnings.insert(run.warnings.end(), prepared.warnings.begin(), prepared.warnings.end());
  if (!prepared.refusal.empty()) return refused(prepared.refusal.c_str(), prepared.error);
  // The touches at several C angles scattering more than the contact prior: every touch is made
  // so, and the hand-eye solve takes them as that noisy (only when they exceed their gate: below
  // it the widening of the axis's own sigma is chance).
  solve_config = config;
  if (run.c_axis && run.c_axis->ok() && run.c_axis->chi_square > run.c_axis->chi_square_threshold) {
    solve_config.solve.noise.contact_sigma_mm *= run.c_axis->touch_noise_factor;
    run.warnings.push_back(fmt::format(
        "C axis: the touches at several C angles scatter {:.2f} times their noise (solve.contact_sigma_mm {:g} mm, "
        "with solve.robot_sigma_mm): the hand-eye solve takes every touch as {:.3f} mm noisy",
        run.c_axis->touch_noise_factor, config.solve.noise.contact_sigma_mm, solve_config.solve.noise.contact_sigma_mm));
  }
  return std::nullopt;
}

/// One calibration of `ds` as given (runCalibration, without the principal point's re-run).
CalibrationRun calibrateOnce(const Dataset& given, const PipelineConfig& config, const RunOptions& options) {
  const auto t_total = Clock::now();
  CalibrationRun run;
  run.dataset = given;
  run.config = config;
  // The C axis's refusals depend on the touches alone: said before the captures are processed
  // (a sensor declared after C only after them: they may show it is not).
  if (given.c_axis && !given.c_axis->automatic && given.c_axis->sensor == CAxisSensor::before_c) {
    const CAxisPreparation early = prepareCAxis(given, config.solve.noise);
    if (!early.refusal.empty()) {
      const Outcome outcome = refused(early.refusal.c_str(), early.error);
      run.c_axis = early.axis;
      run.c_axis_contacts = early.axis_contacts;
      run.warnings = given.warnings;
      run.warnings.insert(run.warnings.end(), early.warnings.begin(), early.warnings.end());
      run.exit_code = outcome.code;
      run.error = outcome.error;
      run.refusal = outcome.refusal;
      run.timings_s["total"] = secondsSince(t_total);
      return run;
    }
  }
  run.captures = runCaptureStages(given, config, options);
  run.warnings = given.warnings;
  for (const char* stage : {"load", "segment", "extract", "plane", "interpolate"}) run.timings_s[stage] = 0.0;
  for (const auto& c : run.captures) {
    for (const auto& s : c.stages) run.timings_s[s.stage] += s.seconds;
    run.warnings.insert(run.warnings.end(), c.warnings.begin(), c.warnings.end());
  }
  auto finish = [&](const Outcome& outcome) {
    run.ok = outcome.code == kExitOk;
    run.exit_code = outcome.code;
    run.error = outcome.error;
    run.refusal = outcome.refusal;
    run.timings_s["total"] = secondsSince(t_total);
    return run;
  };
  if (auto refusal = refuseAfterCAsymmetricGrid(given, config, run)) return finish(*refusal);
  explainAutoAsymmetricGrid(given, run);
  if (auto failed = leaveOutFailedCaptures(given, run)) return finish(*failed);
  if (auto same = checkDistinctCaptures(given, run.captures)) return finish(refused("captures_identical", *same));
  CAxisPreparation c_axis;
  PipelineConfig solve_config;
  if (auto refusal = mountCAxis(given, config, run, c_axis, solve_config)) return finish(*refusal);
  const Dataset& ds = c_axis.dataset;
  calib::BoardPitch pitch;
  std::string spacing_refusal;
  if (auto spacing = checkBoardSpacing(ds, run.captures, &pitch, Eigen::Matrix3d::Identity(), &spacing_refusal)) {
    run.board_pitch = pitch;
    return finish(refused(spacing_refusal.c_str(), *spacing));
  }
  if (pitch.measured) run.board_pitch = pitch;
  // A grid seen by a sensor after C (declared, or told by auto): every capture numbered as the
  // first (the mount check above allows for the grid's symmetry, the spacing check does not
  // depend on it; a sensor whose lengths are off is said there, not as a move that disagrees).
  // With auto, views a quarter turn off were numbered turned already (gridMayTurnWithC).
  if (gridTurnsWithC(ds)) {
    if (auto numbering = numberTurnedGrid(ds, config, options, run)) return finish(*numbering);
  }
  // Before the solve: a capture turned or mirrored against the first would give every marker a
  // wrong index, and the solve a wrong result or a misleading error.
  if (auto turned = checkOrientationPerAngle(ds, run.captures, &run.warnings)) {
    return finish(refused("board_turned", *turned));
  }
  if (ds.c_axis && ds.c_axis->sensor == CAxisSensor::after_c) return finish(solveTurningSensor(ds, solve_config, run));
  return finish(ds.mounting == Mounting::eye_to_hand ? solveFixedSensor(ds, solve_config, run)
                                                     : solveMovingSensor(ds, solve_config, pitch, run));
}

}  // namespace

// annotateCapture: annotate.cpp.

}  // namespace gantrycal::pipeline
