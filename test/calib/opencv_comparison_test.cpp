// OpenCV's calibrateHandEye on the same pure-translation data: a gantry's tool never rotates,
// so AX = XB loses t_X ((R_A - I) t_X = R_X t_B - t_A with R_A = I) and the rotation rests on
// rotation axes that do not exist. Figures for docs/comparison.md: test_calib "[.report]".
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace gantrycal::calib;

namespace {

struct OpenCvResult {
  std::string method;
  bool threw = false;
  std::string error;
  bool finite = false;
  double rotation_error_deg = NAN;
  double translation_error_mm = NAN;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Zero();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

cv::Mat toMat(const Eigen::Matrix3d& m) {
  cv::Mat r(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = m(i, j);
  return r;
}

cv::Mat toMat(const Eigen::Vector3d& v) {
  cv::Mat r(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) r.at<double>(i) = v(i);
  return r;
}

// The board's pose in the sensor frame of each capture (what a camera-based hand-eye gets):
// rigid fit of the board model to the markers the sensor saw.
void boardPoses(const SyntheticScene& scene, const HandEyeProblem& problem, std::vector<cv::Mat>& r_target2cam,
                std::vector<cv::Mat>& t_target2cam) {
  for (std::size_t k = 0; k < problem.robot_mm.size(); ++k) {
    std::vector<Eigen::Vector3d> model, seen;
    for (const auto& o : problem.observations) {
      if (o.capture != static_cast<int>(k)) continue;
      model.emplace_back((o.marker % scene.cols) * scene.spacing_mm, (o.marker / scene.cols) * scene.spacing_mm, 0.0);
      seen.push_back(o.sensor_mm);
    }
    Eigen::Vector3d mc = Eigen::Vector3d::Zero(), sc = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < model.size(); ++i) {
      mc += model[i];
      sc += seen[i];
    }
    mc /= model.size();
    sc /= model.size();
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < model.size(); ++i) h += (seen[i] - sc) * (model[i] - mc).transpose();
    const Eigen::Matrix3d r = *procrustesRotation(h);
    r_target2cam.push_back(toMat(r));
    t_target2cam.push_back(toMat(Eigen::Vector3d(sc - r * mc)));
  }
}

std::vector<OpenCvResult> runOpenCv(const SyntheticScene& scene, const HandEyeProblem& problem) {
  std::vector<cv::Mat> r_gripper2base, t_gripper2base, r_target2cam, t_target2cam;
  for (const auto& robot : problem.robot_mm) {
    r_gripper2base.push_back(toMat(problem.base_R_tool));
    t_gripper2base.push_back(toMat(robot));
  }
  boardPoses(scene, problem, r_target2cam, t_target2cam);
  const std::pair<cv::HandEyeCalibrationMethod, const char*> methods[] = {
      {cv::CALIB_HAND_EYE_TSAI, "TSAI"},     {cv::CALIB_HAND_EYE_PARK, "PARK"},
      {cv::CALIB_HAND_EYE_HORAUD, "HORAUD"}, {cv::CALIB_HAND_EYE_ANDREFF, "ANDREFF"},
      {cv::CALIB_HAND_EYE_DANIILIDIS, "DANIILIDIS"}};
  std::vector<OpenCvResult> results;
  for (const auto& [method, name] : methods) {
    OpenCvResult r;
    r.method = name;
    try {
      cv::Mat r_cam2gripper, t_cam2gripper;
      cv::calibrateHandEye(r_gripper2base, t_gripper2base, r_target2cam, t_target2cam, r_cam2gripper, t_cam2gripper,
                           method);
      if (r_cam2gripper.rows == 3 && r_cam2gripper.cols == 3 && t_cam2gripper.total() == 3) {
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) r.rotation(i, j) = r_cam2gripper.at<double>(i, j);
          r.translation(i) = t_cam2gripper.at<double>(i);
        }
        r.finite = r.rotation.allFinite() && r.translation.allFinite();
        if (r.finite) {
          r.rotation_error_deg = rotationErrorDeg(r.rotation, scene.tool_R_sensor);
          r.translation_error_mm = (r.translation - scene.tool_t_sensor_mm).norm();
        }
      }
    } catch (const cv::Exception& e) {
      r.threw = true;
      r.error = e.what();
    }
    results.push_back(r);
  }
  return results;
}

}  // namespace

TEST_CASE("on pure-translation data OpenCV's calibrateHandEye cannot recover t, ours recovers R and t",
          "[calib][opencv]") {
  for (const int captures : {3, 6}) {
    SyntheticScene scene = goodCellScene(captures);
    scene.sensor_sigma_mm = scene.robot_sigma_mm = scene.contact_sigma_mm = 0.0;
    const HandEyeProblem problem = makeSyntheticProblem(scene, 1);
    const SolveResult ours = solveHandEye(problem);
    REQUIRE(ours.ok());
    CHECK((ours.translation_mm - scene.tool_t_sensor_mm).norm() < 1e-9);
    for (const OpenCvResult& r : runOpenCv(scene, problem)) {
      INFO(captures << " captures, " << r.method << ": threw " << r.threw << ", finite " << r.finite << ", t "
                    << r.translation.transpose() << ", error " << r.translation_error_mm);
      // Whatever it returns, it is not the translation (the data do not contain it).
      CHECK((r.threw || !r.finite || r.translation_error_mm > 1.0));
    }
  }
}

// Prints the table of docs/comparison.md.
TEST_CASE("OpenCV comparison report for docs/comparison.md", "[.report]") {
  for (const bool noisy : {false, true}) {
    for (const int captures : {3, 6}) {
      SyntheticScene scene = goodCellScene(captures);
      if (!noisy) scene.sensor_sigma_mm = scene.robot_sigma_mm = scene.contact_sigma_mm = 0.0;
      const HandEyeProblem problem = makeSyntheticProblem(scene, 1);
      const SolveResult ours = solveHandEye(problem);
      std::printf("\n%s, %d captures (truth t = [%.1f, %.1f, %.1f] mm)\n", noisy ? "good-cell noise" : "noise-free",
                  captures, scene.tool_t_sensor_mm.x(), scene.tool_t_sensor_mm.y(), scene.tool_t_sensor_mm.z());
      std::printf("| method | R error (deg) | R returned is identity | t returned (mm) | t error (mm) |\n");
      std::printf("| ours | %.6f | no | [%.3f, %.3f, %.3f] | %.4f |\n", rotationErrorDeg(ours.rotation, scene.tool_R_sensor),
                  ours.translation_mm.x(), ours.translation_mm.y(), ours.translation_mm.z(),
                  (ours.translation_mm - scene.tool_t_sensor_mm).norm());
      for (const OpenCvResult& r : runOpenCv(scene, problem)) {
        if (r.threw) {
          std::string error = r.error;
          error.erase(std::remove(error.begin(), error.end(), '\n'), error.end());
          std::printf("| %s | threw: %s | | | |\n", r.method.c_str(), error.c_str());
        } else {
          const bool identity = r.rotation.allFinite() && (r.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-9;
          std::printf("| %s | %.6f | %s | [%.3f, %.3f, %.3f] | %.4f |\n", r.method.c_str(), r.rotation_error_deg,
                      r.rotation.allFinite() ? (identity ? "yes" : "no") : "NaN", r.translation.x(), r.translation.y(),
                      r.translation.z(), r.translation_error_mm);
        }
      }
    }
  }
}
