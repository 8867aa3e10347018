#pragma once
// The intrinsics and units of a depth map (docs/dataset-format.md, "Other capture formats": a
// depth map with intrinsics), without PCL or OpenCV; depth_map.h turns a map into a cloud.
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace gantrycal::filters {

/// The pinhole model of a depth map's pixel grid, OpenCV's convention: pixel (u, v) sees the
/// normalized point (x, y) with u = fx * x_d + cx, v = fy * y_d + cy, (x_d, y_d) = (x, y)
/// distorted by k1 k2 p1 p2 k3.
struct DepthIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> distortion{};  ///< k1 k2 p1 p2 k3 (OpenCV order), zeros: none

  /// Empty when usable, else what is wrong (fx <= 0, a value that is not finite, one beyond any
  /// camera: fx or fy over 1e6 px, cx or cy over 1e5 px, a distortion coefficient over 1e4).
  std::string problem() const;
  bool operator==(const DepthIntrinsics& o) const;
  bool operator!=(const DepthIntrinsics& o) const { return !(*this == o); }
};

/// `sensor.depth_units`: "m" (1000 mm per stored unit), "mm" (1) or a positive number of mm per
/// stored unit (e.g. "0.1"); std::nullopt for anything else.
std::optional<double> parseDepthUnits(std::string_view text);

/// What a depth map's stored value measures (`sensor.depth_kind`). `z`: the depth along the
/// optical axis, the point is value * (x, y, 1) with (x, y, 1) the pixel's undistorted ray (the
/// shared spec's depth map). `range`: the distance along the pixel's viewing ray from the sensor's
/// origin, the point is value * ray / |ray| (the "distance" or "radial" image some time-of-flight
/// sensors write).
enum class DepthKind { z, range };

/// "z", "range".
std::string_view toString(DepthKind kind);
/// Parses "z" or "range"; std::nullopt for anything else.
std::optional<DepthKind> parseDepthKind(std::string_view text);

/// What loadCapture needs to read a depth map (CaptureLoadOptions::depth).
struct DepthMapOptions {
  DepthIntrinsics intrinsics;
  double mm_per_unit = 1.0;  ///< millimetres per stored value (1000 for a float map in metres)
  DepthKind kind = DepthKind::z;
};

}  // namespace gantrycal::filters
