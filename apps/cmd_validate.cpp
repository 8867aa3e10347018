// gantrycal validate DATASET: parses the dataset and loads every capture, printing what was found.
#include "commands.h"

#include <gantrycal/calib/c_axis/sensor_after_c.h>
#include <gantrycal/calib/c_axis/turned_numbering.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/pipeline/c_axis.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/refusal.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace gantrycal::app {

namespace {

/// The distinct values of `angles`, deg, in the order first met; two within 0.01 deg (`modulo`:
/// apart by a multiple of 360 too) are one.
std::vector<double> distinctAngles(const std::vector<double>& angles, bool modulo) {
  std::vector<double> out;
  for (const double a : angles) {
    if (std::none_of(out.begin(), out.end(), [&](double x) {
          return std::abs(modulo ? std::remainder(x - a, 360.0) : x - a) < 0.01;
        })) {
      out.push_back(a);
    }
  }
  return out;
}

/// What calibrate refuses of a sensor after C, told from the robot positions and C readings alone
/// (calib::forecastTurnedNumbering): no angle whose moves give the rotation (any board: the
/// after-C solve measures it at one angle first); with a grid, numbered from the moves at each C
/// angle (calib/c_axis/turned_numbering.h), also every angle without a move across Z and which
/// way C turns resting on moves along one line. `refuses`: how each warning says it ("calibrate
/// refuses this dataset").
void warnTurnedViews(const pipeline::Dataset& ds, const std::string& refuses) {
  calib::TurnedNumberingOptions options;
  options.same_angle_deg = calib::SensorAfterCOptions{}.same_angle_deg;
  std::vector<double> c_deg;
  std::vector<Eigen::Vector3d> robot_mm;
  for (const auto& c : ds.captures) {
    c_deg.push_back(c.c_deg.value_or(0.0));
    robot_mm.push_back(c.robot_mm);
  }
  const calib::TurnedNumberingForecast f = calib::forecastTurnedNumbering(c_deg, robot_mm, options);
  auto names = [&](const calib::TurnedAngle& angle) {
    std::string out;
    for (const int k : angle.captures) out += (out.empty() ? "'" : ", '") + ds.captures[static_cast<std::size_t>(k)].id + "'";
    return out;
  };
  if (f.reason == calib::TurnedNumberingReason::no_rotation) {
    spdlog::warn("warning: {}: no C angle has captures at three robot positions or more off one line, which the "
                 "rotation is measured from before the other angles; at one C angle capture the board at three or "
                 "more robot positions spanning two directions ({})",
                 refuses, pipeline::refusalLine(pipeline::refusalOf(calib::Status::degenerate_motion)));
  }
  if (ds.board.pattern != calib::Pattern::chessboard && ds.board.pattern != calib::Pattern::circles) return;
  const char* grid = ds.board.pattern == calib::Pattern::chessboard ? "chessboard" : "circle grid";
  // Step 2's angle needs no move across Z of its own (its rotation comes from its positions).
  for (std::size_t g = 0; g < f.angles.size() && g < f.longest_move_mm.size(); ++g) {
    if (f.angles.size() < 2 || f.longest_move_mm[g] >= options.min_move_mm || static_cast<int>(g) == f.rotation_angle) {
      continue;
    }
    spdlog::warn("warning: {}: at C {:g} deg ({}) no two captures are {:g} mm or more apart in the XY plane, and a "
                 "{} turned by C is numbered from the robot's moves at each angle; capture the board there at a "
                 "second robot position moved in X or Y ({})",
                 refuses, f.angles[g].c_deg, names(f.angles[g]), options.min_move_mm, grid,
                 pipeline::refusalLine("c_axis_after_c"));
  }
  if (f.reason == calib::TurnedNumberingReason::direction_unconfirmed) {
    const calib::TurnedAngle& angle = f.angles[static_cast<std::size_t>(f.angle)];
    spdlog::warn("warning: {}: which way C turns the sensor would rest on the moves at C {:g} deg alone ({}), whose "
                 "robot positions lie on one line (two of them swapped would turn it round unseen, and a {} numbered "
                 "half a turn off would fit it); capture the board there at a robot position off that line, or at "
                 "another C angle with a move (e.g. 45 or 270 deg with 0 and 90) ({})",
                 refuses, angle.c_deg, names(angle), grid, pipeline::refusalLine("c_axis_after_c"));
  }
}

/// What calibrate will make of the touches before C (they alone decide it), or of the board after C.
void reportCAxisPreparation(const pipeline::Dataset& ds) {
  const pipeline::CAxisPreparation c = pipeline::prepareCAxis(ds, calib::NoiseModel{});  // the default priors
  for (const auto& w : c.warnings) spdlog::warn("warning: {}", w);
  if (c.refusal == "c_axis_after_c") {
    spdlog::warn("warning: calibrate refuses this board with a sensor after C: {} ({})", c.error,
                 pipeline::refusalLine(c.refusal));
  } else if (!c.refusal.empty()) {
    // Said, not decided here: a pipeline file or --set may give calibrate other priors.
    spdlog::warn("warning: with the default noise priors calibrate refuses these touches: {} ({})", c.error,
                 pipeline::refusalLine(c.refusal));
  }
  if (c.axis && c.axis->ok()) {
    spdlog::info("C axis: tilt {:.3f} deg (1 sigma {:.3f}), the TCP {:.3f} mm off it (1 sigma {:.3f}), encoder "
                 "scale {:.5f} (1 sigma {:.5f}), with the default noise priors",
                 c.axis->tilt_deg, c.axis->tilt_sigma_deg, c.axis->radius_mm, c.axis->radius_sigma_mm,
                 c.axis->encoder_scale, c.axis->encoder_scale_sigma);
  }
}

/// The C axis's lines: the angles the touches and captures give, and what calibrate will refuse.
void reportCAxis(const pipeline::Dataset& ds) {
  std::vector<double> touched, captured;
  for (const auto& t : ds.contacts) touched.push_back(t.c_deg.value_or(0.0));
  for (const auto& c : ds.captures) captured.push_back(c.c_deg.value_or(0.0));
  const std::vector<double> angles = distinctAngles(touched, false);  // calibrate fits the axis from the contacts
  const std::vector<double> capture_angles = distinctAngles(captured, true);
  spdlog::info("C axis: sensor {}; the contacts at {} C angle{}, the captures at {}",
               ds.c_axis->automatic ? "auto" : pipeline::toString(ds.c_axis->sensor), angles.size(),
               angles.size() == 1 ? "" : "s", capture_angles.size());
  const bool grid = ds.board.pattern == calib::Pattern::chessboard || ds.board.pattern == calib::Pattern::circles;
  if (ds.c_axis->automatic) {
    // What auto decides from is known before any capture is read; what it decides is not.
    if (pipeline::mountingPairs(ds).empty()) {
      spdlog::warn("warning: calibrate refuses this dataset: sensor auto tells where the sensor sits from two captures "
                   "at one robot position at C angles 5 deg or more apart, and no two captures are; capture the board "
                   "twice at one stop (at C = 0 and an angle that keeps it in view, e.g. 20 deg{}), or declare the "
                   "mounting ({})",
                   grid ? "; with a grid board and a sensor turning with C, also a second robot position moved in "
                          "X or Y at that angle"
                        : "",
                   pipeline::refusalLine("c_axis_mounting"));
    } else {
      warnTurnedViews(ds, "if sensor auto finds the sensor after C (a sensor on the Z carriage needs none of this: "
                          "declare sensor: before_c if it sits there), calibrate refuses this dataset");
    }
    return;
  }
  if (ds.c_axis->sensor == pipeline::CAxisSensor::after_c) {
    const int needed = calib::SensorAfterCOptions{}.min_angles;
    if (static_cast<int>(capture_angles.size()) < needed) {
      spdlog::warn("warning: a sensor after C needs captures at {} or more C angles (two of them 20 to 160 deg "
                   "apart); these are at {}: calibrate refuses them",
                   needed, capture_angles.size());
    }
    warnTurnedViews(ds, "calibrate refuses this dataset");
  }
  reportCAxisPreparation(ds);
}

/// Loads every capture as calibrate does (PCD, organized PLY or depth map + intrinsics), one line
/// each; returns how many failed and the first one's message.
int loadCaptures(const pipeline::Dataset& ds, std::string& first_error) {
  spdlog::info("{:<12} {:<22} {:>11} {:>7} {:>19} {:<26} {:<10} {}", "capture", "format", "size", "valid",
               "depth (mm)", "image", "units", "file");
  int failures = 0;
  for (const auto& c : ds.captures) {
    const filters::CaptureLoadOptions opts = pipeline::captureLoadOptions(ds, c);
    try {
      const filters::Capture cap = filters::loadCapture(c.source(), opts);
      // As calibrate: a cloud not in its sensor's camera frame, or a declared unit the data
      // contradict, is bad input, not a warning.
      if (!cap.refusal().empty()) throw filters::CaptureLoadError(cap.refusal());
      if (!cap.units_conflict.empty()) throw filters::CaptureLoadError(cap.units_conflict);
      const std::string units = fmt::format("{}{}", toString(cap.units),
                                            cap.units_decided_automatically ? " (auto)" : "");
      spdlog::info("{:<12} {:<22} {:>11} {:>6.1f}% {:>8.1f} .. {:>7.1f} {:<26} {:<10} {}", c.id,
                   cap.format_description, fmt::format("{}x{}", cap.width(), cap.height()), 100.0 * cap.validRatio(),
                   cap.depth_min_mm, cap.depth_max_mm, cap.image_description, units, c.source().filename().string());
      for (const auto& w : cap.warnings) spdlog::warn("  warning: capture '{}': {}", c.id, w);
    } catch (const filters::CaptureLoadError& e) {
      ++failures;
      const std::string msg = fmt::format("capture '{}' ({}:{}): {}", c.id, ds.file.string(), c.line, e.what());
      if (first_error.empty()) first_error = msg;
      spdlog::info("{:<12} FAILED: {}", c.id, e.what());
    }
  }
  return failures;
}

}  // namespace

Command addValidateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "validate",
      "Check a dataset: parse dataset.yaml strictly and load every capture.\n"
      "Prints one line per capture (size, valid points, depth range, image, units).\n"
      "Exit code 0 when everything loads, 2 when anything is malformed.\n"
      "Examples:\n"
      "  gantrycal validate samples/demo\n"
      "  gantrycal validate /data/cell3/dataset.yaml");
  auto dataset_path = std::make_shared<std::string>();
  cmd->add_option("DATASET", *dataset_path, "Dataset folder or its dataset.yaml")->required();

  auto run = [dataset_path]() -> int {
    pipeline::Dataset ds;
    try {
      ds = pipeline::loadDataset(*dataset_path);
    } catch (const pipeline::DatasetError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
    spdlog::info("{}: {} captures, board {} {} x {} ({:g} mm), {} contacts, {} checks", ds.file.string(),
                 ds.captures.size(), calib::toString(ds.board.pattern), ds.board.rows, ds.board.cols,
                 ds.board.spacing_mm, ds.contacts.size(), ds.checks.size());
    if (ds.c_axis) reportCAxis(ds);
    for (const auto& w : ds.warnings) spdlog::warn("warning: {}", w);
    std::string first_error;
    const int failures = loadCaptures(ds, first_error);
    if (failures > 0) {
      std::cerr << "error: " << first_error
                << (failures > 1 ? fmt::format(" (and {} more captures failed)", failures - 1) : "") << "\n";
      return kExitBadInput;
    }
    spdlog::info("ok: the dataset is valid");
    return kExitOk;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
