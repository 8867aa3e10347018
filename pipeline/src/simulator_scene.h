#pragma once
// Internal to the simulator (simulator.cpp, simulator_render.cpp): the scene, its ray caster,
// the printed pattern, the seeded random streams and the renderer of one capture.
#include <gantrycal/calib/angles.h>
#include <gantrycal/calib/board.h>
#include <gantrycal/pipeline/simulator_options.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <vector>

namespace gantrycal::pipeline::sim {

/// SplitMix64 of (seed, stream, index): the seed of one independent random stream, so that every
/// draw depends only on the seed and on what it is for, never on the order of other draws.
inline std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index = 0) {
  auto mix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  return mix(mix(mix(seed) ^ stream) ^ index);
}

/// std::mt19937_64 (whose output the standard fixes) with portable uniform and normal draws
/// (std::normal_distribution's algorithm is left to the library).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n).
  int index(int n) { return std::min(n - 1, static_cast<int>(uniform() * n)); }
  /// Standard normal (Box-Muller).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * calib::kPi * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Random stream ids.
enum Stream : std::uint64_t {
  kStreamRobot = 1,
  kStreamClutter = 2,
  kStreamChecks = 3,
  kStreamContactNoise = 4,
  kStreamCAngles = 5,
  kStreamHoles = 100,        // + capture
  kStreamDepthRow = 1000,    // + capture, index = row
  kStreamImageRow = 2000,    // + capture, index = row
};

enum class Surface : std::uint8_t { none, table, board_top, board_side, clutter, plate };

/// A box or a vertical cylinder standing on the table.
struct ClutterObject {
  bool cylinder = false;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< base x y
  Eigen::Vector2d half = Eigen::Vector2d::Zero();    ///< box half extents (cylinder: radius twice)
  double height = 0.0;
  double rotation_rad = 0.0;                         ///< about base Z (boxes)
  double cos_rotation = 1.0;                         ///< of rotation_rad, kept for the ray caster
  double sin_rotation = 0.0;
  double reflectance = 0.5;
};

/// A plate held above the table (--plate): a box with its sides along base x and y.
struct PlateBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  ///< base x y of one corner, z of its underside
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();  ///< base x y of the other, z of its top
  double reflectance = 0.6;                      ///< of its top; its sides a little darker
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();  ///< along the ray o + t d
  Surface surface = Surface::none;
  double reflectance = 0.0;
  double cos_incidence = 1.0;  ///< |n . d| / |d|
};

/// The printed pattern, in board coordinates (mm): x along image +u, y along image +v (as seen
/// in the first capture), origin at marker [0, 0] (ChArUco: the outer corner of square (0, 0)).
struct PrintedPattern {
  calib::Board board;        ///< as simulatedBoard() makes it
  double circle_radius = 0.0;
  cv::Mat charuco_texture;  ///< CV_8UC1, CharucoBoard::draw, texel (i, j) covers [i, i+1) / tpm
  double texels_per_mm = 1.0;
  calib::Polarity polarity = calib::Polarity::dark_on_light;  ///< as printed
  double dark = 0.06;
  double light = 0.85;

  /// Reflectance of the print at (x, y); outside the pattern: the paper.
  double reflectance(double x, double y) const;
  /// The position of marker `index` (row * cols + col, or the ChArUco id) in board coordinates.
  Eigen::Vector2d markerXY(int index) const { return board.position(index); }
  int markerCount() const { return board.markerCount(); }
  /// Bounding box of what is printed (x0, y0, x1, y1).
  Eigen::Vector4d printedBounds() const;
};

struct Scene {
  double table_z = 0.0;
  double top_z = 0.0;
  double table_reflectance = 0.35;
  double side_reflectance = 0.55;
  /// Board frame: p_base = origin + x * ex + y * ey (z = top_z on the printed surface).
  Eigen::Vector3d board_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  Eigen::Vector3d ey = -Eigen::Vector3d::UnitY();
  Eigen::Vector4d board_box = Eigen::Vector4d::Zero();  ///< x0, y0, x1, y1 in board coordinates
  PrintedPattern print;
  std::vector<ClutterObject> clutter;
  std::optional<PlateBox> plate;

  Eigen::Vector3d boardToBase(const Eigen::Vector2d& xy) const {
    return board_origin + xy.x() * ex + xy.y() * ey;
  }
  /// The first thing the ray o + t d (t > 0) meets.
  Hit intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const;
  /// Whether the footprint of `object` (grown by `clearance`) overlaps the board, the plate or
  /// other clutter.
  bool overlaps(const ClutterObject& object, double clearance) const;
};

struct RenderedCapture {
  cv::Mat image;                        ///< CV_8UC1 or CV_16UC1
  std::vector<Eigen::Vector3f> points;  ///< row-major, sensor frame, mm; NaN where invalid
  std::vector<std::uint8_t> in_hole;    ///< row-major, 1 inside a hole blob
};

/// The sensor of one capture: its intrinsics, and its pose in base (origin base_t_sensor).
struct SensorView {
  SensorIntrinsics intrinsics;
  Eigen::Matrix3d base_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d base_t_sensor = Eigen::Vector3d::Zero();
};

/// Renders capture number `capture_index` (its noise streams come from `seed` and it) as the
/// sensor `view` sees the scene; `holes` are cut into the cloud as NaN, and so is the band of
/// settings.depth_band_width_px (when not 0) through `band_centre_px`, this capture's image of the
/// board's centre.
RenderedCapture renderCapture(const Scene& scene, const RenderSettings& settings, const SensorView& view,
                              std::uint64_t seed, int capture_index, const std::vector<TruthHole>& holes,
                              const Eigen::Vector2d& band_centre_px);

}  // namespace gantrycal::pipeline::sim
