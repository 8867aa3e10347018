#pragma once
// Internal: a sensor whose points shear with depth (a depth map back-projected with its principal
// point off: x' = x - (dcx / fx) z, issue 26), told from the moves' linear map read on the
// sensor's side (diagnostics.h, AxisDiagnostics::depth_shear), and the words that name it. Shared
// by the translation-only solve (hand_eye.cpp) and the sensor-after-C solve at one C angle
// (c_axis/sensor_after_c.cpp).
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/diagnostics.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib::detail {

/// The upper end of a gantry's repeatability, mm.
constexpr double kUsualRobotMm = 0.05;

struct DepthShearFinding {
  AxisDiagnostics axes;
  /// The linear map leaves the moves at the robot's usual noise with degrees of freedom to tell
  /// (else, with 4 captures, a mistyped robot position fits as well).
  bool explains = false;
};

/// >= 3 non-coplanar moves among the captures `use` keeps: the shear when it stands beyond its
/// noise and beyond what a gantry's squareness could make, and the linear map leaves no more
/// than the robot's usual noise (`usual`'s robot sigma) when it has dof to tell; nullopt otherwise.
std::optional<DepthShearFinding> findDepthShear(const HandEyeProblem& problem, const ObservationIndex& index,
                                                const std::vector<char>& use, const NoiseModel& usual);

/// "the sensor's points shear with depth: per mm along its z they move ...".
std::string depthShearCause(const AxisDiagnostics& axes, bool explains);

}  // namespace gantrycal::calib::detail
