#pragma once
// gantrycal::filters::PointMarker — one measured marker as a registered PCL point type, so a cloud of
// markers can be filtered, transformed and saved as PCD (pcl::io::savePCDFile) by a PCL user.
#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>

#include <cstdint>
#include <limits>
#include <string_view>

namespace gantrycal::filters {

/// Why a marker has no usable 3D position (PointMarker::status).
enum class MarkerStatus : std::int32_t {
  ok = 0,              ///< x y z measured
  not_measured = 1,    ///< found in the image, not interpolated (yet)
  nan_neighbour = 2,   ///< area_ratio: one of the four organized points around it is NaN
  outside_cloud = 3,   ///< its image position is outside the organized grid
  no_valid_rays = 4,   ///< ray_plane: too few valid organized points around it to model its ray (or rays that do not turn with the pixel)
  ray_misses_plane = 5, ///< ray_plane: its ray is (nearly) parallel to the plane or meets it behind
  off_plane = 6        ///< the cloud around it lies off the board's plane (another surface, a bent board)
};

/// "ok", "not_measured", "nan_neighbour", ...
std::string_view toString(MarkerStatus status);

struct EIGEN_ALIGN16 PointMarker {
  PCL_ADD_POINT4D;  ///< x y z: the marker's position in the sensor frame, mm (NaN when unusable)
  float u;          ///< sub-pixel image position, px (pixel centres at integer coordinates)
  float v;
  std::int32_t row;  ///< grid index (-1 for ChArUco)
  std::int32_t col;
  std::int32_t id;   ///< integer index: row * cols + col for grids, the ChArUco corner id
  float weight;      ///< 0: unusable; > 0: usable, 1 for a fully supported measurement
  std::int32_t status;  ///< a MarkerStatus

  PointMarker()
      : u(std::numeric_limits<float>::quiet_NaN()),
        v(std::numeric_limits<float>::quiet_NaN()),
        row(-1), col(-1), id(-1), weight(0.0f),
        status(static_cast<std::int32_t>(MarkerStatus::not_measured)) {
    x = y = z = std::numeric_limits<float>::quiet_NaN();
    data[3] = 1.0f;
  }

  bool valid() const { return status == static_cast<std::int32_t>(MarkerStatus::ok) && weight > 0; }
  MarkerStatus markerStatus() const { return static_cast<MarkerStatus>(status); }

  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

}  // namespace gantrycal::filters

POINT_CLOUD_REGISTER_POINT_STRUCT(gantrycal::filters::PointMarker,
                                  (float, x, x)(float, y, y)(float, z, z)
                                  (float, u, u)(float, v, v)
                                  (std::int32_t, row, row)(std::int32_t, col, col)
                                  (std::int32_t, id, id)
                                  (float, weight, weight)
                                  (std::int32_t, status, status))
