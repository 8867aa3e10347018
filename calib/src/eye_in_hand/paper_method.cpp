// Method::paper: jog the gantry from a reference pose (capture 0) through two orthogonal moves
// (captures 1 and 2); the rotation's axes are the two displacement directions, the third their
// cross product, orthonormalised; t is the mean of (4) in the reference capture over the
// contacts. Kept for comparison: no consensus, no refinement, no uncertainty.
#include "eye_in_hand/paper_method.h"

#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"

#include "common/text.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace gantrycal::calib::detail {

std::optional<std::string> paperCapturesWarning(const HandEyeProblem& problem, const Naming& naming) {
  if (problem.robot_mm.size() <= 3) return std::nullopt;
  return "method paper uses " + naming.ofCapture(0) + " (reference), " + naming.ofCapture(1) + " and " +
         naming.ofCapture(2) + " only for the rotation";
}

namespace {

// Mean sensor shift of the markers seen in capture 0 and in capture m + 1 (m = 0, 1); nullopt
// and `*missing` = m + 1 when no marker is seen in both.
std::optional<std::array<Eigen::Vector3d, 2>> meanShifts(const HandEyeProblem& problem, const ObservationIndex& index,
                                                        int* missing) {
  const auto& obs = problem.observations;
  std::array<Eigen::Vector3d, 2> shift = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  int count[2] = {0, 0};
  for (const MarkerTrack& track : index.tracks) {
    const MarkerObservation* at[3] = {nullptr, nullptr, nullptr};
    for (int i = track.begin; i < track.end; ++i) {
      const MarkerObservation& o = obs[index.order[i]];
      if (o.capture <= 2) at[o.capture] = &o;
    }
    if (at[0] == nullptr) continue;
    for (int m = 0; m < 2; ++m) {
      if (at[m + 1] == nullptr) continue;
      shift[m] += at[m + 1]->sensor_mm - at[0]->sensor_mm;
      ++count[m];
    }
  }
  for (int m = 0; m < 2; ++m) {
    if (count[m] == 0) {
      *missing = m + 1;
      return std::nullopt;
    }
    shift[m] /= count[m];
  }
  return shift;
}

}  // namespace

std::optional<Eigen::Matrix3d> paperRotation(const HandEyeProblem& problem, const ObservationIndex& index,
                                             const Naming& naming, std::vector<Warning>* warnings) {
  int missing = 0;
  const auto shift = meanShifts(problem, index, &missing);
  if (!shift) {
    warnings->push_back(Warning{WarningKind::paper_moves, "method paper: no marker is seen in both " + naming.ofCapture(0) + " and " +
                        naming.ofCapture(missing), {}});
    return std::nullopt;
  }
  const Eigen::Matrix3d tool_R_base = problem.base_R_tool.transpose();
  const Eigen::Vector3d base_move_1_mm = problem.robot_mm[1] - problem.robot_mm[0];
  const Eigen::Vector3d base_move_2_mm = problem.robot_mm[2] - problem.robot_mm[0];
  auto rotation = twoMoveRotation(tool_R_base * base_move_1_mm, (*shift)[0], tool_R_base * base_move_2_mm, (*shift)[1]);
  if (!rotation) {
    warnings->push_back(Warning{WarningKind::paper_moves, "method paper: the moves of " + naming.ofCapture(1) + " and " + naming.ofCapture(2) +
                        " from " + naming.ofCapture(0) + " are parallel or zero", {}});
    return std::nullopt;
  }
  const double angle_deg =
      std::acos(std::clamp(base_move_1_mm.normalized().dot(base_move_2_mm.normalized()), -1.0, 1.0)) * kDegPerRad;
  if (std::abs(angle_deg - 90.0) > 1.0) {
    warnings->push_back(Warning{WarningKind::paper_moves, "method paper expects orthogonal moves; " + naming.ofCapture(1) + " and " +
                        naming.ofCapture(2) + " move " + num(angle_deg, 2) + " deg apart from " +
                        naming.ofCapture(0), {}});
  }
  return rotation;
}

Eigen::Vector3d paperTranslation(const std::vector<ContactEstimate>& estimates, const std::vector<int>& usable) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const int c : usable) {
    const ContactEstimate& e = estimates[c];
    const auto it = std::find_if(e.per_capture.begin(), e.per_capture.end(),
                                 [](const CaptureTranslation& ct) { return ct.capture == 0; });
    sum += (it != e.per_capture.end() ? *it : e.per_capture.front()).tool_t_sensor_mm;
  }
  return sum / static_cast<double>(usable.size());
}

}  // namespace gantrycal::calib::detail
