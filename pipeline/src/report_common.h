#pragma once
// Internal to the report writers (report*.cpp, verdict.cpp): what calibration.yaml, report.json,
// the verdict and report.html say the same way — a marker's name, vectors and matrices as JSON,
// the quaternion's sign, the time of writing, which checks and observations count.
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/verdict.h>

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace gantrycal::pipeline::reporting {

/// The time of writing, UTC, ISO 8601 to the second (calibration.yaml and report.json `created`).
std::string isoNow();

nlohmann::json vec(const Eigen::Vector3d& v);
/// A 3 x 3 matrix as three rows.
nlohmann::json mat(const Eigen::Matrix3d& m);
/// Marker `index` as report.json names it: [row, col], or the ChArUco corner id.
nlohmann::json markerName(const Board& board, int index);
/// Marker `index` as the verdict and report.html name it: "[6, 0]", or the ChArUco corner id "17".
std::string markerText(const Board& board, int index);
/// `v` with `decimals` decimals: how report.html writes its millimetres and degrees.
std::string fixed(double v, int decimals = 4);
/// JSON has no NaN or infinity: those are written as null.
nlohmann::json finiteOrNull(double v);

/// The rotation as a unit quaternion with w >= 0, the one of the two calibration.yaml,
/// report.json and report.html all print.
Eigen::Quaterniond quaternion(const Eigen::Matrix3d& r);

/// The checks whose marker is seen in a capture (the others have no prediction).
std::vector<const calib::CheckResult*> seenChecks(const calib::Calibration& s);

/// The moves' diagnostics of a run (the eye-in-hand solve's result); a fixed sensor has none: an
/// empty one, whose keys report.json still writes (docs/outputs.md).
const calib::SolveResult& movesOf(const CalibrationRun& run);
/// report.json's solve.method: the eye-in-hand method, "eye_to_hand" or "sensor_after_c".
std::string methodOf(const CalibrationRun& run);

/// The (capture, marker) observations the eye-in-hand solve left out as outliers of the rotation
/// fit; empty without one (a fixed sensor, or before the solve).
std::set<std::pair<int, int>> outlierObservations(const std::optional<calib::SolveResult>& solve);

/// "pass", "fail" or "not_verified": report.json's verdict.state and report.html's banner class.
const char* verdictStateName(Verdict::State state);

}  // namespace gantrycal::pipeline::reporting
