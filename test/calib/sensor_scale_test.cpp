// The robot as the ruler: the sensor's scale (sensor_scale.h) and the board's pitch
// (board_pitch.h) measured, corrected, refused, and their accuracy on synthetic cells.
#include "gantrycal/calib/common/board_pitch.h"
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/sensor_scale.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

using namespace gantrycal::calib;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The good cell (`xy_captures` in the XY plane, 60 mm moves) with two moves down added:
/// -Z and X+Y-Z, `z_mm` deep.
SyntheticScene cellWithZ(int xy_captures = 3, double z_mm = 40.0) {
  SyntheticScene scene = goodCellScene(xy_captures);
  scene.robot_mm.push_back(scene.robot_mm[0] + Eigen::Vector3d(0.0, 0.0, -z_mm));
  scene.robot_mm.push_back(scene.robot_mm[0] + Eigen::Vector3d(40.0, 40.0, -z_mm));
  return scene;
}

std::vector<double> allWeights(const HandEyeProblem& p) { return std::vector<double>(p.observations.size(), 1.0); }

/// What the sensor's scale estimate and the calibration err by over many draws.
struct ScaleStats {
  int draws = 0, failures = 0, corrected = 0, beyond_3_sigma = 0;
  double z_sq = 0.0;  // (estimate - truth) / sigma, squared
  // The depth-axis model's (lateral, depth) stretch against the truth, when it is the truth's form.
  int depth_axis_draws = 0, depth_axis_beyond_3_sigma = 0;
  double depth_axis_z_sq = 0.0;
  double depth_axis_z_rms() const { return std::sqrt(depth_axis_z_sq / std::max(1, 2 * depth_axis_draws)); }
  double check_mean = 0.0, volume_mean = 0.0, volume_max = 0.0;
  double z_rms() const { return std::sqrt(z_sq / std::max(1, draws - failures)); }
};

ScaleStats monteCarlo(const SyntheticScene& scene, int draws, std::uint32_t seed, bool oracle,
                      double true_sensor_vs_robot) {
  SolveOptions options;
  options.noise.sensor_sigma_mm = scene.sensor_sigma_mm;
  options.noise.robot_sigma_mm = scene.robot_sigma_mm;
  options.noise.contact_sigma_mm = scene.contact_sigma_mm;
  ScaleStats s;
  for (int i = 0; i < draws; ++i) {
    const SolveResult r = solveHandEye(makeSyntheticProblem(scene, seed + i, oracle), options);
    ++s.draws;
    if (!r.ok()) {
      ++s.failures;
      continue;
    }
    s.corrected += r.sensor_correction.applied ? 1 : 0;
    s.check_mean += r.check_mean_mm;
    const Eigen::Matrix3d stretch = oracle ? Eigen::Matrix3d::Identity() : scene.sensor_stretch;
    const VolumeError v = workingVolumeError(r.rotation, r.translation_mm, r.sensor_correction.matrix,
                                             scene.tool_R_sensor, scene.tool_t_sensor_mm, stretch);
    s.volume_mean += v.mean_mm;
    s.volume_max += v.max_mm;
    if (r.sensor_scale && !oracle) {
      const double z = (r.sensor_scale->sensor_vs_robot - true_sensor_vs_robot) / r.sensor_scale->sigma;
      s.z_sq += z * z;
      s.beyond_3_sigma += std::abs(z) > 3.0 ? 1 : 0;
      const Eigen::Matrix3d& truth = scene.sensor_stretch;
      const bool depth_axis_truth = truth.isDiagonal() && truth(0, 0) == truth(1, 1);
      if (depth_axis_truth && r.sensor_scale->depth_axis_measured) {
        ++s.depth_axis_draws;
        const Eigen::Vector2d zs = (r.sensor_scale->depth_axis_stretch - Eigen::Vector2d(truth(0, 0), truth(2, 2)))
                                       .cwiseQuotient(r.sensor_scale->depth_axis_sigma);
        s.depth_axis_z_sq += zs.squaredNorm();
        s.depth_axis_beyond_3_sigma += zs.cwiseAbs().maxCoeff() > 3.0 ? 1 : 0;
      }
    }
  }
  const int n = std::max(1, s.draws - s.failures);
  s.check_mean /= n;
  s.volume_mean /= n;
  s.volume_max /= n;
  return s;
}

}  // namespace

TEST_CASE("exact displacements give the sensor's uniform scale and full stretch exactly", "[calib][scale]") {
  SyntheticScene scene = cellWithZ();
  scene.sensor_sigma_mm = scene.robot_sigma_mm = 0.0;
  const ObservationIndex none;

  SECTION("uniform, 0.5 % short") {
    scene.sensor_stretch = 0.995 * Eigen::Matrix3d::Identity();
    const HandEyeProblem p = makeSyntheticProblem(scene, 1);
    const SensorScale s = estimateSensorScale(p, indexObservations(p), scene.tool_R_sensor, allWeights(p), {});
    REQUIRE(s.measured);
    CHECK(s.sensor_vs_robot == Approx(0.995).epsilon(1e-9));
    CHECK(s.significant);
    REQUIRE(s.full_measured);
    CHECK_FALSE(s.anisotropic);
    CHECK((s.stretch - scene.sensor_stretch).norm() < 1e-9);
    CHECK((s.correction(false) * 0.995 - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  }
  SECTION("anisotropic: 0.4 % long along the sensor's x") {
    scene.sensor_stretch = Eigen::Vector3d(1.004, 1.0, 1.0).asDiagonal();
    const HandEyeProblem p = makeSyntheticProblem(scene, 1);
    const SensorScale s = estimateSensorScale(p, indexObservations(p), scene.tool_R_sensor, allWeights(p), {});
    REQUIRE(s.full_measured);
    CHECK(s.anisotropic);
    CHECK((s.stretch - scene.sensor_stretch).norm() < 1e-9);
    CHECK((s.correction(true) * scene.sensor_stretch - Eigen::Matrix3d::Identity()).norm() < 1e-9);
    // Not a depth error: the depth-axis model does not explain it, the full stretch corrects.
    REQUIRE(s.depth_axis_measured);
    CHECK_FALSE(s.depth_axis_explains);
  }
  SECTION("depth-axis: 0.5 % short along the optical axis, exact across it") {
    scene.sensor_stretch = Eigen::Vector3d(1.0, 1.0, 0.995).asDiagonal();
    scene.contact_sigma_mm = 0.0;
    const HandEyeProblem p = makeSyntheticProblem(scene, 1);
    const SensorScale s = estimateSensorScale(p, indexObservations(p), scene.tool_R_sensor, allWeights(p), {});
    REQUIRE(s.full_measured);
    REQUIRE(s.depth_axis_measured);
    CHECK(s.depth_axis_explains);
    CHECK(s.anisotropic);
    CHECK(s.depth_axis_stretch(0) == Approx(1.0).epsilon(1e-9));
    CHECK(s.depth_axis_stretch(1) == Approx(0.995).epsilon(1e-9));
    CHECK((s.correction(true) * scene.sensor_stretch - Eigen::Matrix3d::Identity()).norm() < 1e-9);
    // The solve corrects it with the depth-axis model and finds the truth.
    const SolveResult r = solveHandEye(p, {});
    REQUIRE(r.ok());
    CHECK(r.sensor_correction.applied);
    CHECK(r.sensor_correction.full);
    CHECK((r.sensor_correction.matrix * scene.sensor_stretch - Eigen::Matrix3d::Identity()).norm() < 1e-6);
    CHECK((r.translation_mm - scene.tool_t_sensor_mm).norm() < 1e-3);
    CHECK(contains(r.warnings.front().message, "along its optical axis it measures 0.50 % short"));
  }
  SECTION("moves in two directions measure the uniform factor only") {
    SyntheticScene flat = goodCellScene();
    flat.sensor_sigma_mm = flat.robot_sigma_mm = 0.0;
    flat.sensor_stretch = 1.003 * Eigen::Matrix3d::Identity();
    const HandEyeProblem p = makeSyntheticProblem(flat, 1);
    const SensorScale s = estimateSensorScale(p, indexObservations(p), flat.tool_R_sensor, allWeights(p), {});
    CHECK(s.sensor_vs_robot == Approx(1.003).epsilon(1e-9));
    CHECK_FALSE(s.full_measured);
  }
  SECTION("no move: nothing measured") {
    scene.robot_mm = {scene.robot_mm[0], scene.robot_mm[0]};
    const HandEyeProblem p = makeSyntheticProblem(scene, 1);
    const SensorScale s = estimateSensorScale(p, indexObservations(p), scene.tool_R_sensor, allWeights(p), {});
    CHECK_FALSE(s.measured);
  }
  (void)none;
}

TEST_CASE("a sensor 0.5 % short is corrected, not taken for robot noise", "[calib][scale]") {
  SyntheticScene scene = cellWithZ();
  scene.sensor_stretch = 0.995 * Eigen::Matrix3d::Identity();
  const HandEyeProblem problem = makeSyntheticProblem(scene, 7);

  SECTION("auto corrects and says what it would have cost") {
    const SolveResult r = solveHandEye(problem);
    INFO(r.message);
    REQUIRE(r.ok());
    CHECK(r.sensor_correction.applied);
    CHECK_FALSE(r.sensor_correction.full);
    REQUIRE(r.sensor_scale);
    CHECK(std::abs(r.sensor_scale->sensor_vs_robot - 0.995) < 3.0 * r.sensor_scale->sigma);
    CHECK(r.sensor_correction.matrix(0, 0) == Approx(1.0 / 0.995).epsilon(1e-3));
    // Uncorrected a 0.5 % scale at ~400 mm moves t by ~2 mm; corrected it is at the noise.
    CHECK(r.sensor_correction.uncorrected_translation_shift_mm > 1.5);
    CHECK((r.translation_mm - scene.tool_t_sensor_mm).norm() < 0.3);
    REQUIRE_FALSE(r.warnings.empty());
    CHECK(contains(r.warnings.front().message, "the sensor measures 0.5"));
    CHECK(contains(r.warnings.front().message, "% short"));
    CHECK(contains(r.warnings.front().message, "corrected"));
    CHECK(contains(r.warnings.front().message, "have the sensor's calibration checked"));
    CHECK(r.check_mean_mm < 0.1);
  }
  SECTION("fixed refuses with the scale, not with moves too short") {
    SolveOptions options;
    options.sensor_scale.mode = SensorScaleMode::fixed;
    const SolveResult r = solveHandEye(problem, options);
    CHECK(r.status == Status::sensor_scale_mismatch);
    CHECK(contains(r.message, "the sensor measures 0.5"));
    CHECK(contains(r.message, "solve.sensor_scale=fixed"));
    CHECK_FALSE(contains(r.message, "too short"));
    CHECK_FALSE(contains(r.message, "robot noise"));
  }
  SECTION("uniform keeps a factor even with three directions") {
    scene.sensor_stretch = Eigen::Vector3d(1.0, 1.0, 0.995).asDiagonal();
    SolveOptions options;
    options.sensor_scale.mode = SensorScaleMode::uniform;
    const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 7), options);
    if (r.ok()) CHECK_FALSE(r.sensor_correction.full);
    SolveOptions automatic;
    const SolveResult a = solveHandEye(makeSyntheticProblem(scene, 7), automatic);
    REQUIRE(a.ok());
    CHECK(a.sensor_correction.full);
    CHECK((a.sensor_correction.matrix * scene.sensor_stretch - Eigen::Matrix3d::Identity()).norm() < 2e-3);
  }
}

TEST_CASE("an exact sensor is left alone", "[calib][scale]") {
  const SyntheticScene scene = cellWithZ();
  int corrected = 0;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const SolveResult r = solveHandEye(makeSyntheticProblem(scene, seed));
    REQUIRE(r.ok());
    corrected += r.sensor_correction.applied ? 1 : 0;
  }
  // 4 sigma and 1e-4 are the thresholds: a false correction is rare (and harmless when it happens).
  CHECK(corrected <= 1);
}

TEST_CASE("Monte Carlo with sensor scale errors: within 1.25x of the oracle, the scale within its sigma",
          "[calib][scale][accuracy]") {
  struct Case { const char* name; Eigen::Matrix3d stretch; double uniform; };
  const Eigen::Matrix3d i3 = Eigen::Matrix3d::Identity();
  const std::vector<Case> cases{{"0.3 % short", 0.997 * i3, 0.997},
                                {"0.5 % short", 0.995 * i3, 0.995},
                                {"1 % long", 1.01 * i3, 1.01},
                                {"0.5 % short along z", Eigen::Vector3d(1.0, 1.0, 0.995).asDiagonal(), 0.0}};
  const int draws = 100;
  for (const Case& c : cases) {
    // The stretch along the optical axis is measured by the Z moves: 100 mm of them here.
    SyntheticScene scene = c.uniform > 0.0 ? cellWithZ() : cellWithZ(6, 100.0);
    scene.sensor_stretch = c.stretch;
    const ScaleStats ours = monteCarlo(scene, draws, 9000, false, c.uniform);
    const ScaleStats oracle = monteCarlo(scene, draws, 9000, true, c.uniform);
    INFO(c.name << ": ours check " << ours.check_mean << " volume " << ours.volume_mean << " / " << ours.volume_max
                << ", oracle check " << oracle.check_mean << " volume " << oracle.volume_mean << " / "
                << oracle.volume_max << ", z RMS " << ours.z_rms() << ", beyond 3 sigma " << ours.beyond_3_sigma
                << ", depth-axis z RMS " << ours.depth_axis_z_rms() << ", beyond 3 sigma " << ours.depth_axis_beyond_3_sigma);
    CHECK(ours.failures == 0);
    CHECK(ours.corrected == draws);
    CHECK(ours.check_mean <= 1.25 * oracle.check_mean);
    // The anisotropic sensor is corrected by the depth-axis model (2 parameters): its full
    // stretch (6) from 0.01 mm robot noise cost 1.4-1.8x at the working volume's corners.
    CHECK(ours.volume_mean <= 1.25 * oracle.volume_mean);
    CHECK(ours.volume_max <= 1.25 * oracle.volume_max);
    if (c.uniform > 0.0) {
      CHECK(ours.z_rms() > 0.6);
      CHECK(ours.z_rms() < 1.5);
      CHECK(ours.beyond_3_sigma <= draws / 50);
    } else {
      CHECK(ours.depth_axis_draws == draws);
      CHECK(ours.depth_axis_z_rms() > 0.6);
      CHECK(ours.depth_axis_z_rms() < 1.5);
      CHECK(ours.depth_axis_beyond_3_sigma <= draws / 50);
    }
  }
}

TEST_CASE("the board's pitch: a print scale measured with its sigma", "[calib][scale][pitch]") {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()).toRotationMatrix();
  auto capture = [&](double print, const Eigen::Vector3d& origin) {
    std::vector<BoardMarkerPosition> markers;
    for (int r = 0; r < 7; ++r) {
      for (int c = 0; c < 9; ++c) {
        const Eigen::Vector2d board(15.0 * c, 15.0 * r);
        const Eigen::Vector3d p = origin + turn * Eigen::Vector3d(print * board.x(), print * board.y(), 0.0) +
                                  Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        markers.push_back({board, p});
      }
    }
    return markers;
  };
  std::vector<std::vector<BoardMarkerPosition>> captures;
  for (int k = 0; k < 4; ++k) captures.push_back(capture(0.99, Eigen::Vector3d(10.0 * k, -5.0 * k, 400.0)));
  const BoardPitch pitch = measureBoardPitch(captures);
  REQUIRE(pitch.measured);
  CHECK(pitch.captures == 4);
  CHECK(pitch.markers == 4 * 63);
  CHECK(std::abs(pitch.ratio - 0.99) < 3.0 * pitch.sigma);
  CHECK(pitch.sigma < 2e-4);
  CHECK(pitch.sigma > 1e-5);
  // After a sensor correction (the sensor measured 1 % short), the print is exact.
  const BoardPitch corrected = measureBoardPitch(captures, Eigen::Matrix3d::Identity() / 0.99);
  CHECK(corrected.ratio == Approx(1.0).margin(3.0 * corrected.sigma));
  // Too few markers: not measured.
  CHECK_FALSE(measureBoardPitch({std::vector<BoardMarkerPosition>(captures[0].begin(), captures[0].begin() + 3)}).measured);
}

// Prints the table of docs/accuracy.md ("The robot as the ruler"): test_calib "[.scale_report]"
TEST_CASE("sensor scale report for docs/accuracy.md", "[.scale_report]") {
  const int draws = 200;
  std::printf("\n| sensor | corrected: check mean | volume mean | volume max | uncorrected (rigid solve "
              "forced): volume mean | oracle: volume mean | scale z RMS |\n|---|---|---|---|---|---|---|\n");
  struct Case { const char* name; Eigen::Matrix3d stretch; double uniform; };
  const Eigen::Matrix3d i3 = Eigen::Matrix3d::Identity();
  for (const Case& c : {Case{"exact", i3, 1.0}, Case{"0.3 % short", 0.997 * i3, 0.997}, Case{"0.5 % short", 0.995 * i3, 0.995},
                        Case{"1 % short", 0.99 * i3, 0.99}, Case{"1 % long", 1.01 * i3, 1.01},
                        Case{"0.5 % short along z", Eigen::Vector3d(1.0, 1.0, 0.995).asDiagonal(), 0.0}}) {
    SyntheticScene scene = cellWithZ();
    scene.sensor_stretch = c.stretch;
    const ScaleStats ours = monteCarlo(scene, draws, 9000, false, c.uniform);
    const ScaleStats oracle = monteCarlo(scene, draws, 9000, true, c.uniform);
    // Uncorrected: the rigid solve forced through (as a tool that ignores the scale would).
    double uncorrected = 0.0;
    int n = 0;
    SolveOptions rigid;
    rigid.sensor_scale.min_relative_error = 1.0;  // never significant: the rigid model throughout
    rigid.sensor_scale.min_anisotropy = 1.0;
    rigid.accept_best_effort = true;
    rigid.motion.max_rotation_sigma_deg = 90.0;  // the scale error read as robot noise: let it pass
    rigid.consensus_threshold_sigma = 1e6;
    for (int i = 0; i < draws; ++i) {
      const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 9000 + i), rigid);
      if (!r.ok()) continue;
      uncorrected += workingVolumeError(r.rotation, r.translation_mm, Eigen::Matrix3d::Identity(),
                                        scene.tool_R_sensor, scene.tool_t_sensor_mm, scene.sensor_stretch)
                         .mean_mm;
      ++n;
    }
    std::printf("| %s | %.4f | %.4f | %.4f | %s | %.4f | %s |\n", c.name, ours.check_mean, ours.volume_mean,
                ours.volume_max, n ? std::to_string(uncorrected / n).substr(0, 6).c_str() : "fails", oracle.volume_mean,
                c.uniform > 0.0 ? std::to_string(ours.z_rms()).substr(0, 4).c_str() : "-");
  }
}
