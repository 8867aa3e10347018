// The verdict of a run (verdict.h): the checks against the tolerance, for report.json, report.html,
// calibrate's last line and batch's rows.
#include <gantrycal/pipeline/verdict.h>

#include "report_common.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace gantrycal::pipeline {
using nlohmann::json;
using reporting::markerText;
using reporting::movesOf;
using reporting::seenChecks;

namespace reporting {

const char* verdictStateName(Verdict::State state) {
  switch (state) {
    case Verdict::State::pass: return "pass";
    case Verdict::State::fail: return "fail";
    case Verdict::State::not_verified: break;
  }
  return "not_verified";
}

}  // namespace reporting

const char* verdictLabel(Verdict::State state) {
  switch (state) {
    case Verdict::State::pass: return "PASS";
    case Verdict::State::fail: return "FAIL";
    case Verdict::State::not_verified: break;
  }
  return "NOT VERIFIED";
}

namespace {

/// The checks lie on the board; a principal point off shears the sensor's points with depth,
/// which moves in one plane cannot show (issue 26): off at other depths only.
constexpr const char* kOtherDepths =
    "points at other depths than the board's: the checks all lie on the board, and moves in one plane cannot show a "
    "sensor whose points shear with depth (a principal point off moves them dcx / fx mm per mm of depth); add two "
    "captures moved along Z by different lengths";

/// What the data verified of the frames, and what no data can show (Verdict::verified).
void verdictScope(const CalibrationRun& run, Verdict& v) {
  const bool axes = run.dataset.robot_axes_given;
  const std::string declared =
      axes ? " (as robot_axes " + run.dataset.robot_axes.toString() + " declares the controller's axes)" : "";
  const calib::Naming naming = datasetNaming(run.dataset);
  if (run.eye_in_hand) {
    const calib::SolveResult& s = *run.eye_in_hand;
    if (s.handedness_from_moves) {
      v.verified.push_back("the robot frame's handedness against the sensor's, from the moves in 3 directions" +
                           declared);
    } else if (s.head_side.decisive) {
      v.verified.push_back("the robot frame's handedness against the sensor's, from the TCP being on the sensor's "
                           "side of the board at every capture" + declared +
                           "; the moves lie in one plane and cannot show it themselves: a capture moved along Z "
                           "would");
    } else {
      v.not_verified.push_back("the robot frame's handedness (the moves lie in one plane, and " +
                               calib::headSideUndecided(s.head_side, naming) + "): add a capture moved along Z");
    }
    if (!s.handedness_from_moves) v.not_verified.push_back(kOtherDepths);
  } else if (run.after_c) {
    // The sensor after C: its moves at one C angle, or the head's side at every capture at its
    // own angle (sensor_after_c.h).
    const calib::SensorAfterCResult& s = *run.after_c;
    if (s.handedness_from_moves) {
      v.verified.push_back("the robot frame's handedness against the sensor's, from the moves in 3 directions at one "
                           "C angle" + declared);
    } else if (s.head_side.decisive) {
      v.verified.push_back("the robot frame's handedness against the sensor's, from the TCP being on the sensor's "
                           "side of the board at every capture, each at its C angle" + declared +
                           "; the moves lie in one plane at every C angle and cannot show it themselves: a capture "
                           "moved along Z would");
    } else {
      v.not_verified.push_back(
          "the robot frame's handedness against the sensor's: the moves cannot show it (they lie in one plane at every "
          "C angle, or a move along Z is too short to tell from its mirror), and " +
          calib::headSideUndecided(s.head_side, naming) + "; add a capture moved along Z" +
          (axes ? " (robot_axes " + run.dataset.robot_axes.toString() + " is taken as declared)"
                : std::string("; declare robot_axes in dataset.yaml if the controller counts an axis the other way")));
    }
    // With 5 or more captures in 3 directions at one C angle the solve tests a shear with depth.
    if (s.depth_shear) {
      v.not_verified.push_back("points at other depths than the board's: the moves fit a sensor whose points shear "
                               "with depth (the warning above), which the sensor-after-C solve takes as rigid");
    } else if (!s.depth_shear_tested) {
      v.not_verified.push_back("points at other depths than the board's: the checks all lie on the board, and the "
                               "moves cannot show a sensor whose points shear with depth (a principal point off moves "
                               "them dcx / fx mm per mm of depth): at one C angle capture the board at five or more "
                               "robot positions, two of them moved along Z by different lengths");
    }
  } else if (run.eye_to_hand) {
    v.verified.push_back("the touch frame's X and Y against the sensor's (the sensor looks down at the board)");
    if (axes) {
      v.verified.push_back("the direction of Z as robot_axes " + run.dataset.robot_axes.toString() +
                           " declares it (touches on one plane cannot show it)");
    } else {
      v.not_verified.push_back("whether the robot's Z counts upwards: touches on one plane cannot show it; declare "
                               "robot_axes in dataset.yaml");
    }
  }
  v.not_verified.push_back("that the touches were made with the TCP the robot positions refer to: no data can show "
                           "it (another tool length shifts the result along the tool's axis by the difference)");
}

}  // namespace

Verdict runVerdict(const CalibrationRun& run) {
  Verdict v;
  const double expected = run.calibration() ? run.calibration()->check_expected_mm : 0.0;
  if (run.config.report.tolerance_mm > 0) {
    v.tolerance_mm = run.config.report.tolerance_mm;
    v.tolerance_rule = "--tolerance " + fmt::format("{:g}", v.tolerance_mm) + " mm";
  } else if (expected > 0) {
    v.tolerance_mm = kDefaultToleranceFactor * expected;
    v.tolerance_rule = fmt::format("{:g} x the checks' expected error {:.4f} mm", kDefaultToleranceFactor, expected);
  }
  if (!run.ok) {
    v.state = Verdict::State::fail;
    v.reason = "The calibration failed, so there is no result to use: " + run.error;
    return v;
  }
  const calib::Calibration& s = *run.calibration();
  verdictScope(run, v);
  const auto seen = seenChecks(s);
  v.checks_seen = static_cast<int>(seen.size());
  if (s.checks.empty()) {
    v.reason = "Not verified: the dataset has no checks (touched markers kept out of the solve), so nothing "
               "measures this calibration's accuracy; touch a few markers and list them as checks: in dataset.yaml.";
    return v;
  }
  if (seen.empty()) {
    v.reason = fmt::format("Not verified: none of the {} checks' markers is seen in a capture, so none can be "
                           "predicted; touch markers that every capture sees.", s.checks.size());
    return v;
  }
  if (v.tolerance_mm <= 0) {
    v.reason = "Not verified: the checks have no expected error to derive a tolerance from (method '" +
               reporting::methodOf(run) + "'); give one with --tolerance MM.";
    return v;
  }
  const calib::CheckResult* worst = seen.front();
  for (const auto* c : seen) {
    if (c->error_norm_mm > v.tolerance_mm) ++v.checks_outside;
    if (c->error_norm_mm > worst->error_norm_mm) worst = c;
  }
  const std::string worst_name = markerText(run.dataset.board, worst->marker);
  if (v.checks_outside > 0) {
    v.state = Verdict::State::fail;
    v.reason = fmt::format("{} of {} checks are outside the tolerance of {:.4f} mm ({}): the worst, marker {}, is "
                           "{:.4f} mm from where the TCP touched it, so the calibration (or that touch) is off by more "
                           "than the cell allows.",
                           v.checks_outside, v.checks_seen, v.tolerance_mm, v.tolerance_rule, worst_name,
                           worst->error_norm_mm);
    return v;
  }
  v.state = Verdict::State::pass;
  v.reason = fmt::format("All {} checks are within the tolerance of {:.4f} mm ({}); the largest error is {:.4f} mm "
                         "(marker {}){}.",
                         v.checks_seen, v.tolerance_mm, v.tolerance_rule, worst->error_norm_mm, worst_name,
                         s.best_effort ? ", although the translation is a best effort (the contacts disagree)" : "");
  return v;
}

std::string checkToleranceText(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v) || v <= 0) {
    return "--tolerance takes a positive number of mm (the largest check error that passes), e.g. --tolerance 0.2; "
           "got '" + text + "'";
  }
  // As --set report.tolerance_mm: beyond a kilometre a typo, and no check could ever fail.
  if (v > 1e6) return "--tolerance " + text + " mm is beyond any gantry cell (1e6 mm, 1 km); check the value";
  return {};
}

nlohmann::json verdictJson(const Verdict& v) {
  return {{"pass", v.pass()},
          {"state", reporting::verdictStateName(v.state)},
          {"tolerance_mm", v.tolerance_mm > 0 ? json(v.tolerance_mm) : json(nullptr)},
          {"tolerance_rule", v.tolerance_rule},
          {"reason", v.reason},
          {"checks", v.checks_seen},
          {"checks_outside", v.checks_outside},
          {"verified", v.verified},
          {"not_verified", v.not_verified}};
}

}  // namespace gantrycal::pipeline
