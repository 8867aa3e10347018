#pragma once
// The simulator: renders what a structured-light sensor on a gantry head sees and writes a
// dataset (docs/dataset-format.md) plus its ground truth `truth.yaml` (truth.h). The project's own
// source of ground truth and the generator of samples/. Deterministic for a seed: the same options
// give byte-identical files. What is modelled, and how: docs/simulator.md.
//
// Frames: base Z up (mm), table top at base z = table_z_mm; the tool (TCP) only translates
// (base_R_tool = I); the sensor frame is the pinhole camera's (x = image +u, y = image +v, z along
// the optical axis), p_base = r_k + tool_R_sensor * p_sensor + tool_t_sensor with r_k the TCP.
#include <gantrycal/filters/units.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::pipeline {

/// How the board is printed: dark pattern on light paper, or the inverse.
enum class PrintPolarity { dark_on_light, light_on_dark };
std::string_view toString(PrintPolarity polarity);
std::optional<PrintPolarity> parsePrintPolarity(std::string_view text);

/// PCD encodings PCL writes.
enum class PcdEncoding { ascii, binary, binary_compressed };
std::string_view toString(PcdEncoding encoding);
std::optional<PcdEncoding> parsePcdEncoding(std::string_view text);

/// Where the intensity goes: a PCD field (grey packed as r = g = b), or a separate PNG beside an
/// x y z cloud.
enum class CloudColour { rgb, rgba, intensity, image };
std::string_view toString(CloudColour colour);
std::optional<CloudColour> parseCloudColour(std::string_view text);

/// An offset added to what the robot reports when touching one marker (interference, as in the
/// paper's table: "contact 4 by Y + 1 mm").
struct ContactOffset {
  MarkerRef marker;        ///< the touched marker (used when contact_number is 0)
  int contact_number = 0;  ///< 1-based position in the list of contacts; 0: use `marker`
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();  ///< base frame
};

/// Everything the simulator models. In-class defaults: a realistic, good cell (preset "good").
struct SimulatorOptions {
  std::uint64_t seed = 1;

  // --- Sensor: pinhole with radial distortion, on the gantry head, looking down.
  int width_px = 1280;
  int height_px = 1024;
  std::optional<double> fx_px;  ///< default 1.328125 * width_px (1700 px at 1280: ~41 deg across)
  std::optional<double> fy_px;  ///< default fx_px
  std::optional<double> cx_px;  ///< default (width_px - 1) / 2 (pixel centres at integers)
  std::optional<double> cy_px;  ///< default (height_px - 1) / 2
  double k1 = 0.0;              ///< radial distortion (OpenCV model)
  double k2 = 0.0;
  /// Tilt of the sensor away from looking straight down: rotations about the sensor's x, y and z
  /// axes (applied in that order after the straight-down pose: x = base +X, y = base -Y).
  Eigen::Vector3d sensor_tilt_deg{1.8, -2.4, 0.9};
  Eigen::Vector3d tool_t_sensor_mm{48.3, -31.7, 62.4};  ///< sensor origin in the tool frame

  // --- Board on the table.
  Pattern pattern = Pattern::chessboard;
  int rows = 7;             ///< markers per column as seen in the image (inner corners, circles)
  int cols = 9;             ///< markers per row as seen in the image
  double spacing_mm = 15.0; ///< asymmetric circles: between neighbouring circles of one row
  double circle_diameter_mm = 0.0;  ///< 0: half the spacing (asymmetric: 0.35 of it)
  int squares_x = 8;        ///< ChArUco: squares along image +u
  int squares_y = 6;        ///< ChArUco: squares along image +v
  double square_mm = 20.0;  ///< ChArUco
  double marker_mm = 15.0;  ///< ChArUco
  std::string dictionary = "DICT_5X5_100";  ///< ChArUco, OpenCV name
  double charuco_texels_per_mm = 12.0;      ///< resolution of the drawn ChArUco texture
  PrintPolarity print = PrintPolarity::dark_on_light;
  double dark_reflectance = 0.06;
  double light_reflectance = 0.85;
  double board_thickness_mm = 3.0;   ///< its top above the table
  double board_margin_mm = 12.0;     ///< plain print around the pattern
  double board_rotation_deg = 1.2;   ///< in-plane, about base Z (|angle| <= 30)
  Eigen::Vector2d board_offset_mm{0.0, 0.0};  ///< from the centre of the views, base x y
  double table_z_mm = 0.0;
  double table_reflectance = 0.35;
  int clutter_count = 2;             ///< boxes and cylinders standing on the table

  // --- Intensity image.
  int supersample = 3;            ///< rays per pixel along each axis (anti-aliasing)
  double blur_sigma_px = 0.8;     ///< optical blur (Gaussian)
  double vignetting = 0.2;        ///< brightness lost in the image corners (0..1)
  double image_noise_dn = 1.0;    ///< 1 sigma, in 8-bit grey levels
  double brightness_dn = 225.0;   ///< grey level of light print at the image centre (8-bit)
  int image_bits = 8;             ///< 8 or 16

  // --- Depth.
  double depth_noise_mm = 0.05;          ///< 1 sigma along the viewing ray, on light print
  double dark_depth_noise_factor = 2.0;  ///< sigma multiplier on dark print
  double dropout_fraction = 0.002;       ///< pixels that return no point
  double dark_dropout_fraction = 0.0;    ///< more dropouts on dark print
  int holes_per_capture = 0;             ///< NaN blobs at random places
  int holes_on_markers_per_capture = 0;  ///< NaN blobs over randomly chosen markers
  double hole_radius_px = 10.0;          ///< mean blob radius
  double flying_pixel_fraction = 0.5;    ///< of the pixels across a depth edge
  double flying_pixel_min_step_mm = 1.0; ///< a depth step within one pixel this large is an edge

  // --- Robot.
  Eigen::Vector3d robot_origin_mm{270.0, 370.0, 347.0};  ///< reported TCP of the first capture
  /// Later captures, each a translation from the origin (the paper: two orthogonal 60 mm moves).
  std::vector<Eigen::Vector3d> moves_mm{{60.0, 0.0, 0.0}, {0.0, 60.0, 0.0}};
  double robot_noise_mm = 0.01;  ///< 1 sigma per axis, true minus reported TCP
  Eigen::Vector3d gantry_scale_error_ppm{0.0, 0.0, 0.0};
  Eigen::Vector3d gantry_nonorthogonality_deg{0.0, 0.0, 0.0};  ///< xy, xz, yz

  // --- Contacts (used to solve) and checks (only reported).
  std::vector<MarkerRef> contact_markers;  ///< empty: contact_count chosen spread over the board
  int contact_count = 4;
  std::vector<MarkerRef> check_markers;    ///< empty: check_count chosen among the others
  int check_count = 16;
  double contact_noise_mm = 0.02;  ///< 1 sigma per axis
  std::vector<ContactOffset> contact_offsets;

  // --- Output.
  CloudUnits cloud_units = CloudUnits::mm;  ///< mm or m
  PcdEncoding pcd_encoding = PcdEncoding::binary_compressed;
  CloudColour cloud_colour = CloudColour::rgb;
  /// Every marker must project at least this far inside every image; default 0.8 % of the width.
  std::optional<double> view_margin_px;
  bool overwrite = false;        ///< write into a non-empty folder (replacing our files)
  std::string command_line;      ///< recorded in truth.yaml
};

/// The presets: "good" (the defaults: a realistic good cell, with clutter), "paper" (noise like
/// the paper's cell, clear table), "demo" (paper at 640 x 512, as samples/demo), "ideal" (no
/// noise, no blur, no clutter). Throws
/// std::invalid_argument for another name.
SimulatorOptions simulatorPreset(std::string_view name);
std::vector<std::string> simulatorPresetNames();

/// Checks the options on their own and with the scene they make (every marker visible in every
/// capture, grid axes along image +u / +v); throws std::invalid_argument saying what is wrong
/// and how to fix it.
void validateSimulatorOptions(const SimulatorOptions& options);

/// What simulateDataset() made.
struct SimulationResult {
  Dataset dataset;                     ///< as written to dataset.yaml
  Truth truth;                         ///< as written to truth.yaml
  std::filesystem::path dataset_file;
  std::filesystem::path truth_file;
  std::vector<std::string> warnings;   ///< e.g. clutter that found no free place
  double seconds = 0.0;
};

/// Renders the captures and writes `out_dir`/dataset.yaml, captures/NN_<id>.pcd (+ .png),
/// truth.yaml. Refuses (std::invalid_argument) a non-empty `out_dir` unless options.overwrite;
/// bad options throw std::invalid_argument, unwritable files std::runtime_error.
SimulationResult simulateDataset(const SimulatorOptions& options, const std::filesystem::path& out_dir);

}  // namespace gantrycal::pipeline
