#pragma once
// The convention a cloud file's frame is written in (`sensor.cloud_frame`), without PCL: what the
// dataset names; filters/cloud_frame.h converts and checks clouds.
#include <optional>
#include <string_view>

namespace gantrycal::filters {

/// - `camera`: the sensor's camera frame (x right along the columns, y down along the rows, z
///   forward), as PCL, OpenCV, ROS optical frames and most structured-light SDKs write it.
/// - `opengl`: OpenGL's camera frame, x right, y up, z backwards (the scene at z < 0), as some
///   viewers and game-engine exports write it; loaded as (x, -y, -z).
enum class CloudFrame { camera, opengl };

/// "camera", "opengl".
std::string_view toString(CloudFrame frame);
/// Parses "camera" or "opengl"; std::nullopt for anything else.
std::optional<CloudFrame> parseCloudFrame(std::string_view text);

}  // namespace gantrycal::filters
