// gantrycal locate CALIBRATION: a point (or a whole organized capture) seen by the sensor, in the
// robot's base frame (docs/outputs.md, "gantrycal locate").
#include "commands.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/pcd_writer.h>
#include <gantrycal/pipeline/export.h>

#include <fmt/format.h>

#include <Eigen/Core>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::app {

namespace {
namespace fs = std::filesystem;

struct LocateArgs {
  std::string calibration;
  std::vector<double> robot;
  std::vector<double> point;
  std::vector<double> tool_rotation;
  std::string cloud;
  std::string cloud_units = "auto";
  std::string out;
};

Eigen::Matrix3d toolRotation(const LocateArgs& a) {
  if (a.tool_rotation.empty()) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = a.tool_rotation[static_cast<std::size_t>(i)];
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0) {
    throw std::invalid_argument("--tool-rotation is not a rotation matrix (9 numbers, row by row, as tool_rotation "
                                "in dataset.yaml)");
  }
  return r;
}

std::string vec(const Eigen::Vector3d& v) { return fmt::format("[{:.4f}, {:.4f}, {:.4f}]", v.x(), v.y(), v.z()); }

/// Every valid point of the capture into base, written as an organized PCD (NaN stays NaN).
int locateCloud(const pipeline::CalibrationFile& c, const LocateArgs& a, const Eigen::Vector3d& robot,
                const Eigen::Matrix3d& base_R_tool) {
  if (a.out.empty()) throw std::invalid_argument("--cloud needs --out FILE.pcd, where the cloud in base is written");
  filters::CaptureLoadOptions options;
  const auto units = filters::parseCloudUnits(a.cloud_units);
  if (!units) throw std::invalid_argument("--cloud-units '" + a.cloud_units + "': use mm, m or auto");
  options.units = *units;
  options.geometry_only = true;  // a plain x y z scan is enough to transform
  const filters::Capture capture = filters::loadCapture(a.cloud, options);
  // As calibrate: a declared unit the data contradict would give a cloud 1000 times off.
  if (!capture.units_conflict.empty()) throw std::invalid_argument(capture.units_conflict);
  for (const auto& w : capture.warnings) std::cerr << "warning: " << w << "\n";
  pcl::PointCloud<pcl::PointXYZ> base = *capture.cloud;
  for (auto& p : base.points) {
    if (!std::isfinite(p.x)) continue;
    const Eigen::Vector3d q = pipeline::locatePoint(c, p.getVector3fMap().cast<double>(), robot, base_R_tool).base_mm;
    p.getVector3fMap() = q.cast<float>();
  }
  base.sensor_origin_ = Eigen::Vector4f::Zero();
  base.sensor_orientation_ = Eigen::Quaternionf::Identity();
  // savePcd writes beside the target and renames, so a failure never leaves half a file.
  const fs::path target(a.out);
  filters::savePcd(target, base, filters::PcdDataFormat::binary);
  std::cout << fmt::format("{}: {} x {} points ({} valid) in base, mm\n", target.string(), base.width, base.height,
                           capture.valid_points);
  return kExitOk;
}
}  // namespace

Command addLocateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "locate",
      "Use a calibration: a point the sensor saw (mm, sensor frame), or every point of an organized\n"
      "capture, in the robot's base frame. eye_in_hand: base = robot + base_R_tool (R p + t), with\n"
      "--robot the TCP position when the sensor saw it; eye_to_hand: base = R p + t. A sensor\n"
      "correction in the calibration is applied to p first. Prints the 1-sigma propagated from the\n"
      "calibration's uncertainty.\n"
      "Examples:\n"
      "  gantrycal locate result/calibration.yaml --robot 270 370 347 --point 12.5 -3.1 402.7\n"
      "  gantrycal locate result/calibration.yaml --robot 270 370 347 --cloud scan.pcd --out scan_base.pcd");
  auto a = std::make_shared<LocateArgs>();
  cmd->add_option("CALIBRATION", a->calibration, "A calibration.yaml written by gantrycal calibrate")->required();
  cmd->add_option("--robot", a->robot, "TCP position in base when the sensor saw the point, mm (eye_in_hand)")
      ->expected(3);
  cmd->add_option("--point", a->point, "A point in the sensor frame, mm")->expected(3);
  cmd->add_option("--cloud", a->cloud, "An organized capture (.pcd) to transform as a whole");
  cmd->add_option("--cloud-units", a->cloud_units, "Unit of x y z in --cloud: mm, m or auto")->capture_default_str();
  cmd->add_option("--out", a->out, "With --cloud: the PCD file to write (binary, organized, mm, base frame)");
  cmd->add_option("--tool-rotation", a->tool_rotation,
                  "base_R_tool row by row (9 numbers), as tool_rotation in dataset.yaml; default identity")
      ->expected(9);

  auto run = [a]() -> int {
    try {
      const pipeline::CalibrationFile c = pipeline::loadCalibrationFile(a->calibration);
      if (a->point.empty() == a->cloud.empty()) {
        throw std::invalid_argument("give either --point x y z or --cloud FILE (with --out FILE.pcd)");
      }
      if (c.eye_to_hand && !a->robot.empty()) {
        throw std::invalid_argument("an eye_to_hand calibration maps sensor points straight into base; leave out --robot");
      }
      if (!c.eye_to_hand && a->robot.empty()) {
        throw std::invalid_argument("an eye_in_hand calibration needs --robot X Y Z: the TCP position (mm) when the "
                                    "sensor saw the point");
      }
      const Eigen::Vector3d robot = a->robot.empty() ? Eigen::Vector3d::Zero()
                                                     : Eigen::Vector3d(a->robot[0], a->robot[1], a->robot[2]);
      const Eigen::Matrix3d base_R_tool = toolRotation(*a);
      if (!a->cloud.empty()) return locateCloud(c, *a, robot, base_R_tool);
      const pipeline::LocatedPoint p =
          pipeline::locatePoint(c, Eigen::Vector3d(a->point[0], a->point[1], a->point[2]), robot, base_R_tool);
      std::cout << "base: " << vec(p.base_mm) << " mm\n";
      if (p.sigma_mm) {
        std::cout << "sigma: " << vec(*p.sigma_mm)
                  << " mm (1 sigma from the calibration's uncertainty; the sensor's own noise on the point is not "
                     "included)\n";
      } else {
        std::cout << "sigma: not estimated (the calibration has no uncertainty)\n";
      }
      return kExitOk;
    } catch (const pipeline::CalibrationFileError& e) {
      std::cerr << "error: " << e.what() << "\n";
    } catch (const filters::CaptureLoadError& e) {
      std::cerr << "error: " << e.what() << "\n";
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: " << e.what() << "\n";
    } catch (const std::runtime_error& e) {  // --out cannot be written
      std::cerr << "error: " << e.what() << "; choose another --out\n";
    }
    return kExitBadInput;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
