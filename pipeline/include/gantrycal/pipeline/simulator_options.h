#pragma once
// What the simulator models (docs/simulator.md), described once: SimulatorOptions holds every
// setting (the board is a calib::Board, the renderer's settings a member struct), and
// simulatorParameters() is the one table of them (an option table, option_table.h, as the
// pipeline's stages have) -- command-line flag, help, check, and the key under which truth.yaml
// records it. The simulate command, truth.yaml and the checks all come from that table, so adding
// a parameter is a field, a table row and its use.
#include <gantrycal/calib/board.h>
#include <gantrycal/filters/depth_intrinsics.h>
#include <gantrycal/filters/pcd_writer.h>
#include <gantrycal/filters/units.h>
#include <gantrycal/pipeline/option_table.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::pipeline {

/// Where the intensity goes: a PCD field (grey packed as r = g = b), or a separate PNG beside an
/// x y z cloud.
enum class CloudColour { rgb, rgba, intensity, image };
std::string_view toString(CloudColour colour);
std::optional<CloudColour> parseCloudColour(std::string_view text);

/// What each capture is written as (docs/dataset-format.md, "Other capture formats"): a PCD
/// (--pcd, --field), an organized binary PLY (x y z, the colour as --field says), or a depth map
/// with its image PNG: a 16-bit PNG in 0.1 mm or a 32-bit float TIFF in metres, with
/// sensor.depth_units and sensor.intrinsics in dataset.yaml.
enum class CaptureFileFormat { pcd, ply, depth_png, depth_tiff };
std::string_view toString(CaptureFileFormat format);
std::optional<CaptureFileFormat> parseCaptureFileFormat(std::string_view text);

/// A flat plate held above the table (`--plate`): a fixture, a clamp plate, part of the gantry
/// frame. A horizontal box, its sides along base x and y, kPlateThicknessMm thick, nearer the
/// sensor than the board (its underside above the board's top), never hiding a marker: the
/// nearest large plane in view is then not the board.
struct PlateOptions {
  Eigen::Vector2d offset_mm = Eigen::Vector2d::Zero();  ///< its centre from the board's centre, base x y
  Eigen::Vector2d size_mm = Eigen::Vector2d::Zero();    ///< W along base x, D along base y
  double top_mm = 0.0;                                   ///< its top above the table
};
/// A plate's thickness: a few mm, as a fixture or clamp plate is.
inline constexpr double kPlateThicknessMm = 5.0;

/// An offset added to what the robot reports when touching one marker (interference, as in the
/// paper's table: "contact 4 by Y + 1 mm").
struct ContactOffset {
  calib::MarkerRef marker;  ///< the touched marker (used when contact_number is 0)
  int contact_number = 0;   ///< 1-based position in the list of contacts; 0: use `marker`
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();  ///< base frame
};

/// How one capture is rendered: the intensity image and the imperfections of the depth.
struct RenderSettings {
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
  /// More dropouts on light print (its IR saturates the camera: a Kinect v2's white squares often
  /// have no depth), in proportion to the pixel's light share as dark dropouts to its darkness.
  double light_dropout_fraction = 0.0;
  /// A straight band of this width with no depth in every capture, through the image projection
  /// of the board's centre at depth_band_angle_deg to the image rows (positive: from +u towards +v;
  /// structured light's stripe of
  /// lost depth, a reflection); 0: none. The intensity image is unaffected.
  double depth_band_width_px = 0.0;
  double depth_band_angle_deg = 0.0;
  double flying_pixel_fraction = 0.5;    ///< of the pixels across a depth edge
  double flying_pixel_min_step_mm = 1.0; ///< a depth step within one pixel this large is an edge
  /// The sensor's own metric error: every point the cloud holds is diag(sensor_stretch) *
  /// depth_scale times the true one (sensor frame, about its origin; 0.995: every length 0.5 %
  /// short). The image is unaffected.
  double depth_scale = 1.0;
  Eigen::Vector3d sensor_stretch{1.0, 1.0, 1.0};
};

/// The simulator's default board: a chessboard of 7 x 9 inner corners at 15 mm; its ChArUco
/// fields (used with pattern charuco) 8 x 6 squares of 20 mm, markers of 15 mm, DICT_5X5_100.
calib::Board defaultSimulatorBoard();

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

  // --- Board on the table. `board` holds both the grid fields (rows, cols, spacing_mm) and the
  // ChArUco ones; its pattern says which are used (simulatedBoard()).
  calib::Board board = defaultSimulatorBoard();
  double circle_diameter_mm = 0.0;      ///< 0: half the spacing (asymmetric: 0.35 of it)
  double charuco_texels_per_mm = 12.0;  ///< resolution of the drawn ChArUco texture
  calib::Polarity print = calib::Polarity::dark_on_light;  ///< dark_on_light or light_on_dark
  double dark_reflectance = 0.06;
  double light_reflectance = 0.85;
  double board_thickness_mm = 3.0;   ///< its top above the table
  double board_margin_mm = 12.0;     ///< plain print around the pattern
  double board_rotation_deg = 1.2;   ///< in-plane, about base Z (|angle| <= 30)
  /// The board as printed is this times the declared one (0.99: "fit to page" at 99 %); dataset.yaml
  /// keeps the declared spacing, truth.yaml's marker positions are the printed ones.
  double print_scale = 1.0;
  Eigen::Vector2d board_offset_mm{0.0, 0.0};  ///< from the centre of the views, base x y
  double table_z_mm = 0.0;
  double table_reflectance = 0.35;
  int clutter_count = 2;             ///< boxes and cylinders standing on the table
  std::optional<PlateOptions> plate;  ///< a plate held above the table (--plate); none by default

  // --- Rendering: intensity image and depth.
  RenderSettings render;
  int holes_per_capture = 0;             ///< NaN blobs at random places
  int holes_on_markers_per_capture = 0;  ///< NaN blobs over randomly chosen markers
  double hole_radius_px = 10.0;          ///< mean blob radius

  // --- Mounting. eye_to_hand (--mounting eye_to_hand): the sensor is fixed where the head's
  // first capture would put it (robot_origin_mm + tool_t_sensor_mm, looking down as configured),
  // the static board is captured `views` times with independent noise, the robot only touches
  // (moves_mm and robot_noise_mm do not apply); truth.yaml records base_T_sensor.
  bool eye_to_hand = false;
  int views = 3;  ///< eye_to_hand: captures of the static board

  // --- Robot.
  Eigen::Vector3d robot_origin_mm{270.0, 370.0, 347.0};  ///< reported TCP of the first capture
  /// Later captures, each a translation from the origin (the paper: two orthogonal 60 mm moves).
  std::vector<Eigen::Vector3d> moves_mm{{60.0, 0.0, 0.0}, {0.0, 60.0, 0.0}};
  double robot_noise_mm = 0.01;  ///< 1 sigma per axis, true minus reported TCP
  Eigen::Vector3d gantry_scale_error_ppm{0.0, 0.0, 0.0};
  Eigen::Vector3d gantry_nonorthogonality_deg{0.0, 0.0, 0.0};  ///< xy, xz, yz

  // --- Contacts (used to solve) and checks (only reported).
  std::vector<calib::MarkerRef> contact_markers;  ///< empty: contact_count chosen spread over the board
  int contact_count = 4;
  std::vector<calib::MarkerRef> check_markers;    ///< empty: check_count chosen among the others
  int check_count = 16;
  double contact_noise_mm = 0.02;  ///< 1 sigma per axis
  std::vector<ContactOffset> contact_offsets;

  // --- Output.
  filters::CloudUnits cloud_units = filters::CloudUnits::mm;  ///< mm or m
  /// How the PCD captures are written (--pcd ascii | binary | binary_compressed).
  filters::PcdDataFormat pcd_encoding = filters::PcdDataFormat::binary_compressed;
  CloudColour cloud_colour = CloudColour::rgb;
  CaptureFileFormat capture_format = CaptureFileFormat::pcd;
  /// What the depth maps store (depth_png, depth_tiff only): z along the optical axis, or the range
  /// along each pixel's ray (dataset.yaml then says sensor.depth_kind: range).
  filters::DepthKind depth_kind = filters::DepthKind::z;
  /// Every marker must project at least this far inside every image; default 0.8 % of the width.
  std::optional<double> view_margin_px;
  bool overwrite = false;        ///< write into a non-empty folder (replacing our files)
  std::string command_line;      ///< recorded in truth.yaml

  // --- A rotary C axis before the sensor (docs/simulator.md, "C axis"): the tool turns about an
  // axis near base Z, the sensor on the Z carriage does not. The first contact's marker is touched
  // at every c_angles_deg, the other contacts at C = 0, each check at an angle drawn over the turn.
  bool c_axis = false;
  /// The TCP from the axis at C = 0, base, mm (its part along the axis dropped).
  Eigen::Vector3d c_offset_mm{25.0, -10.0, 0.0};
  /// The axis's lean from base +Z towards +X and towards +Y, deg: u = (tan TX, tan TY, 1) normalized.
  Eigen::Vector2d c_tilt_deg{0.0, 0.0};
  double c_encoder_scale = 1.0;  ///< the C angle turned per degree the encoder reads (-1: counted the other way)
  std::vector<double> c_angles_deg{0.0, 60.0, 120.0, 180.0, 240.0, 300.0};  ///< distinct

  // --- The sensor after C (--c-axis after_c; c_axis is then set too): the sensor turns with the
  // tool. The captures at C = 0 are the origin and the moves; at each c_capture_angles_deg the
  // origin and the first move again, the robot moved so that the sensor's origin is where it was
  // at C = 0 (the board stays in view, turned in the image).
  bool c_sensor_after = false;
  std::vector<double> c_capture_angles_deg{90.0, 180.0, 270.0};  ///< distinct, none at 0
  /// After C: the origin captured again at each of these C angles without moving the robot
  /// (capture 'c<DEG>_still'; the board must stay in view): two captures at one stop, from which
  /// `c_axis: {sensor: auto}` tells that the sensor turns with C. Distinct, none at 0.
  std::vector<double> c_still_angles_deg;
};

/// The board as printed and as dataset.yaml / truth.yaml record it: for ChArUco
/// calib::Board::charuco() of the options' squares (rows and cols its inner corners), for grids
/// the options' rows, cols and spacing.
calib::Board simulatedBoard(const SimulatorOptions& options);
/// The board as printed: simulatedBoard() with every length times print_scale.
calib::Board printedBoard(const SimulatorOptions& options);

/// The circles' diameter as printed (circle_diameter_mm, or its default from the spacing).
double circleDiameterMm(const SimulatorOptions& options);

/// One simulator parameter, as the command line, the checks and truth.yaml see it: a row of the
/// simulator's option table. `name` is its flag ("--depth-noise"), `group` its help section
/// (Options, Sensor, Board, Image, Depth, Robot, Contacts, Output), `type_name` what --help shows
/// (INT, UINT, FLOAT or TEXT), `default_value` the default shown ("" none); `set` reads the texts
/// given on the command line (every occurrence for repeatable ones, otherwise the last) and
/// returns the message naming the flag when one does not parse; `check` says what is wrong and
/// which option fixes it; `record` is its key in truth.yaml's `noise:` mapping (an integer, a
/// number or a list of `size` numbers; optional keys read as the default when absent).
using SimulatorParameter = Option<SimulatorOptions>;

/// Every parameter, in the order they are applied and checked (the board before the markers
/// read according to it) and truth.yaml's noise keys are written.
const std::vector<SimulatorParameter>& simulatorParameters();
/// The help sections, in the order the command line lists them.
const std::vector<std::string>& simulatorParameterGroups();

/// Each parameter's own check, in table order; throws std::invalid_argument with the first
/// failure. (validateSimulatorOptions() also checks the scene they make.)
void checkSimulatorParameters(const SimulatorOptions& options);

/// A marker as the command line names it: "R,C" for grids, "ID" for ChArUco (an integer also
/// names a grid marker by row * cols + col). Throws std::invalid_argument naming `what`.
calib::MarkerRef parseSimulatorMarker(const std::string& text, const calib::Board& board, const std::string& what);
/// "MARKER:DX,DY,DZ" or "#N:DX,DY,DZ" (the N-th contact, 1-based).
ContactOffset parseContactOffset(const std::string& text, const calib::Board& board);

/// The presets: "good" (the defaults: a realistic good cell, with clutter), "paper" (noise like
/// the paper's cell, clear table), "demo" (paper at 640 x 512, as samples/demo), "ideal" (no
/// noise, no blur, no clutter). Throws std::invalid_argument for another name.
SimulatorOptions simulatorPreset(std::string_view name);
std::vector<std::string> simulatorPresetNames();

}  // namespace gantrycal::pipeline
