#pragma once
// The pipeline runner: per-capture stages (load, segment, extract, plane, interpolate) for the captures
// in parallel, then the solve, once. Every stage's time and outcome is recorded.
#include <gantrycal/calib/c_axis/sensor_after_c.h>
#include <gantrycal/calib/c_axis/tool_axis.h>
#include <gantrycal/calib/common/board_pitch.h>
#include <gantrycal/calib/eye_to_hand/eye_to_hand.h>
#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_point.h>
#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/exit_codes.h>

#include <pcl/point_cloud.h>
#include <opencv2/core/mat.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

struct StageOutcome {
  std::string stage;
  bool ok = false;
  double seconds = 0.0;
  std::string message;  ///< empty when ok (segment: why there is no planar segment, the capture going on)
};

/// What the per-capture stages made of one capture. The cloud itself is not kept.
struct CaptureResult {
  int index = 0;
  std::string id;
  bool ok = false;
  int exit_code = kExitOk;  ///< on failure: kExitBadInput (unreadable) or kExitNotPossible (no board)
  std::string error;        ///< on failure: names the capture and what to do
  std::string refusal;      ///< on failure: its stable code (refusal.h, docs/refusals.md)
  std::vector<StageOutcome> stages;
  std::vector<std::string> warnings;

  // load
  int width = 0;
  int height = 0;
  double valid_ratio = 0.0;
  double depth_min_mm = 0.0;
  double depth_max_mm = 0.0;
  std::string image_description;
  std::string cloud_units;  ///< "mm", "m", "m (auto)" ...
  // segment: the planar segments' regions, ranked as board candidates (the first also as
  // region_polygon); where the extraction looked first
  std::vector<std::vector<cv::Point2f>> segment_regions;
  std::vector<cv::Point2f> region_polygon;
  // plane: the board's plane from the cloud around the markers (filters/board_plane_estimation.h)
  filters::BoardPlane plane;
  double plane_rms_mm = 0.0;        ///< the board's own residual (RMS of its inliers)
  double plane_noise_mm = 0.0;      ///< robust 1 sigma of the board's points about the plane
  double plane_threshold_mm = 0.0;  ///< the inlier band, which also leaves markers off the plane out
  std::size_t plane_inliers = 0;
  int plane_segment = -1;           ///< the planar segment (rank, 0 first) the board lies on; -1 none
  std::vector<cv::Point2f> board_area_polygon;  ///< the board's area in the image, px
  double board_area_no_depth_share = 0.0;       ///< of that area, the share without depth
  // extract
  int markers_found = 0;
  int markers_expected = 0;
  std::optional<calib::Polarity> polarity;  ///< the print polarity the markers were found with
  int row_shift_sign = +1;  ///< asymmetric circles: odd rows shifted towards +u (+1) or -u (-1)
  filters::SquareShade corner_square = filters::SquareShade::unknown;  ///< chessboards: the square outside [0, 0]
  int found_in_region = -1;  ///< 1.. the candidate region (segment_regions) the board was found in, 0 the whole image
  // interpolate: one point per marker found, x y z in mm (NaN when unusable)
  pcl::PointCloud<filters::PointMarker> markers;
  int markers_valid = 0;
  int markers_off_plane = 0;  ///< left out: the cloud around them is off the board's plane
  std::vector<std::string> unusable;

  cv::Mat annotated;          ///< the image with what was found drawn on it (RunOptions::annotate)
  std::string thumbnail_jpeg;  ///< the annotated picture for report.html, JPEG (RunOptions::thumbnails)
  double seconds = 0.0;
  /// A grid board seen by a sensor after C: the quarter turns its markers were renumbered by to
  /// the first capture's numbering (calib/c_axis/turned_numbering.h; 0: as its image numbered
  /// them). `markers`, `corner_square` and the pictures are the renumbered ones.
  int numbering_quarters = 0;
};

struct RunOptions {
  int threads = 2;            ///< captures processed at once (and so held in memory at once)
  bool annotate = false;      ///< keep a full-size annotated image per capture
  bool thumbnails = true;     ///< make an annotated JPEG per capture (thumbnail_width_px wide at most)
  int thumbnail_width_px = 360;
};

/// The whole run of `calibrate`.
struct CalibrationRun {
  bool ok = false;
  int exit_code = kExitOk;
  std::string error;  ///< on failure: one line naming the file, capture or marker and what to do
  std::string refusal;  ///< on failure: its stable code (refusal.h, docs/refusals.md)
  Dataset dataset;
  PipelineConfig config;
  std::vector<CaptureResult> captures;
  /// The solve's result, whichever mounting made it (calib/common/calibration.h): the transform
  /// (tool_T_sensor or base_T_sensor, as its frame says), its uncertainty, contacts, checks and
  /// warnings. Null before the solve ran (a capture failed, the dataset refused).
  const calib::Calibration* calibration() const {
    if (eye_in_hand) return &*eye_in_hand;
    if (eye_to_hand) return &*eye_to_hand;
    if (after_c) return &*after_c;
    return nullptr;
  }
  /// mounting: eye_in_hand (without a sensor after C): the moving sensor's solve, with its
  /// diagnostics (calib/eye_in_hand/hand_eye.h).
  std::optional<calib::SolveResult> eye_in_hand;
  /// mounting: eye_to_hand: the fixed sensor's solve, with its diagnostics (calib/eye_to_hand/eye_to_hand.h).
  std::optional<calib::EyeToHandResult> eye_to_hand;
  std::vector<std::string> warnings;
  std::map<std::string, double> timings_s;  ///< load, segment, extract, plane, interpolate (summed over captures), solve, total
  /// The board's measured pitch against the declared (calib/common/board_pitch.h): after the sensor's
  /// correction when the solve made one (`board_pitch_corrected`), else in the sensor's own scale.
  std::optional<calib::BoardPitch> board_pitch;
  bool board_pitch_corrected = false;
  /// dataset.yaml's `c_axis: {sensor: before_c}`: the C axis fitted from the contacts at their C
  /// angles (calib/c_axis/tool_axis.h; prepareCAxis, c_axis.h). Set when the fit ran: ok (the touches were
  /// corrected by it), tool_on_axis (nothing to correct) or a refusal; unset when every touch is
  /// at C = 0 (nothing measured, nothing to correct).
  std::optional<calib::ToolAxisResult> c_axis;
  /// Per touch of the axis's fit (its residual_mm, used): the dataset's contacts[] index.
  std::vector<int> c_axis_contacts;
  /// dataset.yaml's `c_axis: {sensor: after_c}` (declared, or told by the captures): the solve of
  /// the sensor that turns with the tool (calib/c_axis/sensor_after_c.h), tool_T_sensor at C = 0
  /// and the axis from the captures at their C angles and the touches at theirs. `c_axis` then
  /// holds its axis when it succeeded.
  std::optional<calib::SensorAfterCResult> after_c;

  /// The C axis this run measured, as calibration.yaml's c_axis writes it: before C the touches'
  /// axis (ok, or tool_on_axis: the TCP found on it), after C the axis the sensor turns about
  /// (when that solve succeeded); null otherwise (no C axis, or its fit refused).
  const calib::ToolAxisResult* measuredCAxis() const {
    if (after_c) return after_c->ok() ? &after_c->axis : nullptr;
    if (!c_axis) return nullptr;
    const calib::ToolAxisStatus st = c_axis->status;
    return st == calib::ToolAxisStatus::ok || st == calib::ToolAxisStatus::tool_on_axis ? &*c_axis : nullptr;
  }
};

/// Runs load, segment, extract, plane and interpolate on every capture, `options.threads` at a time.
/// Never throws for bad data: each result says whether it worked.
std::vector<CaptureResult> runCaptureStages(const Dataset& dataset, const PipelineConfig& config,
                                            const RunOptions& options = {});

/// The hand-eye problem of the captures' markers, the robot positions and the touched markers.
calib::HandEyeProblem makeProblem(const Dataset& dataset, const std::vector<CaptureResult>& captures);
calib::SolveOptions makeSolveOptions(const PipelineConfig& config);

/// The sensor-after-C problem (calib/c_axis/sensor_after_c.h): makeProblem's, with each capture's,
/// contact's and check's C angle (c_deg; absent: 0); the touches as touched.
calib::SensorAfterCProblem makeSensorAfterCProblem(const Dataset& dataset, const std::vector<CaptureResult>& captures);
/// Its options from the pipeline's solve settings (noise priors, consensus, checks).
calib::SensorAfterCOptions makeSensorAfterCOptions(const PipelineConfig& config);

/// The eye-to-hand problem (calib/eye_to_hand/eye_to_hand.h): the captures' markers, the board's declared
/// positions (as read in the first usable capture) and the touched markers.
calib::EyeToHandProblem makeEyeToHandProblem(const Dataset& dataset, const std::vector<CaptureResult>& captures);
/// The eye-to-hand options from the pipeline's solve settings (noise priors, consensus, checks).
calib::EyeToHandOptions makeEyeToHandOptions(const PipelineConfig& config);

/// How the solver's messages name captures, markers, contacts and checks: as the dataset names
/// them ("capture 'x'", "marker [6, 0]", "contacts[3]", "checks[0]"); runCalibration sets it
/// as the SolveOptions' naming.
calib::Naming datasetNaming(const Dataset& dataset);

/// A gantry only translates, so the board must be oriented the same way in every capture as in
/// the first (calib/common/board_consistency.h): compares each capture's grid axes in the sensor frame
/// with the first capture's, then, where the board shows its orientation, the chessboard's
/// corner square (rows + cols odd) or the asymmetric grid's row shift (odd rows). Returns the
/// error for the first capture that is turned or mirrored (it says "rotated or mirrored", names
/// both captures and what to do), nullopt when all agree; captures whose orientation cannot be
/// read add a line to `warnings`. Uses the captures' valid markers; all must have succeeded.
std::optional<std::string> checkBoardOrientation(const Dataset& dataset, const std::vector<CaptureResult>& captures,
                                                 std::vector<std::string>* warnings = nullptr);

/// The error when two captures hold the same data (their valid markers equal to the last bit:
/// one file copied under two ids), nullopt when all differ. Exit 2 (bad input).
std::optional<std::string> checkDistinctCaptures(const Dataset& dataset, const std::vector<CaptureResult>& captures);

/// Each capture's valid markers with their board positions (calib::BoardMarkerPosition), in
/// capture order (failed captures give an empty list).
std::vector<std::vector<calib::BoardMarkerPosition>> boardPositions(const Dataset& dataset,
                                                                    const std::vector<CaptureResult>& captures);

/// The board's measured pitch (calib::measureBoardPitch over every capture's markers, after
/// `correction`) against the declared spacing: off by more than 10 % (a factor no printer or
/// sensor makes) is the error returned (exit 2: the board definition is wrong; set the measured
/// value). nullopt when it is within that or too few markers are valid; `*pitch` receives the
/// measurement. With robot moves the sensor's own lengths are the judge (issue 26): when the
/// moves read off by the same factor as the pitch, the sensor's lengths are wrong, not the board
/// (sensor.depth_units, sensor.intrinsics or sensor.cloud_units), and `*refusal` (when given)
/// receives "sensor_lengths" instead of "board_spacing".
std::optional<std::string> checkBoardSpacing(const Dataset& dataset, const std::vector<CaptureResult>& captures,
                                             calib::BoardPitch* pitch = nullptr,
                                             const Eigen::Matrix3d& correction = Eigen::Matrix3d::Identity(),
                                             std::string* refusal = nullptr);

/// The warning for a print scale (board vs declared beyond its noise, at least 0.1 %), nullopt
/// when the board is as declared. `corrected`: the pitch is measured after the sensor's
/// correction (the robot was the ruler); otherwise it cannot tell print from sensor and says so,
/// with `why_unknown` saying why the robot could not be the ruler.
inline constexpr const char* kNoRobotRuler = "without robot moves to compare with";
std::optional<std::string> printScaleWarning(const Board& board, const calib::BoardPitch& pitch, bool corrected,
                                             const std::string& why_unknown = kNoRobotRuler);

/// The pinhole u = fx x / z + cx, v = fy y / z + cy that capture `c`'s markers fit (least squares
/// over its valid markers with depth), with their pixel extent and mean depth; nullopt for fewer
/// than 6 such markers or a degenerate fit.
struct MarkerPinhole {
  double fx = 0, cx = 0, fy = 0, cy = 0;
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
  double mean_z_mm = 0;
};
std::optional<MarkerPinhole> fitMarkerPinhole(const CaptureResult& c);

/// The longest move along the image's rows or columns that keeps the board of capture `c` in view,
/// mm at the board's distance (0 when not measurable): the pinhole u = fx x / z + cx (and v) fitted
/// to its markers gives the view's scale there; the room is the free image beside the markers'
/// extent, less one pitch's worth of the board's border.
double maxMoveInView(const CaptureResult& c);

/// The per-capture stages, the board-orientation check and the solve. Never throws for bad data.
CalibrationRun runCalibration(const Dataset& dataset, const PipelineConfig& config, const RunOptions& options = {});

/// Draws the board region, the markers with their indices and the NaN holes on `image`, with a
/// legend strip below it naming each mark (annotate.cpp); pixel (u, v) stays where it was. With
/// zoom < 1 the image is first shrunk to zoom x its size (area averaging) and the marks are drawn
/// on that, at the sizes they would have on a picture of that width: pixel (u, v) is then at
/// zoom x (u, v). report.html's pictures are made so, without an annotated full-size image.
cv::Mat annotateCapture(const cv::Mat& image, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                        const CaptureResult& result, double zoom = 1.0);

}  // namespace gantrycal::pipeline
