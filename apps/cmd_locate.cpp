// gantrycal locate CALIBRATION: a point (or a whole organized capture) seen by the sensor, in the
// robot's base frame (docs/outputs.md, "gantrycal locate").
#include "commands.h"

#include <gantrycal/calib/angles.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/pcd_writer.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/export.h>

#include <fmt/format.h>

#include <Eigen/Core>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::app {

namespace {
namespace fs = std::filesystem;

struct LocateArgs {
  std::string calibration;
  std::vector<double> robot;
  std::optional<double> c_deg;  ///< --c: the C angle the TCP is to reach the point at
  std::optional<double> seen_c_deg;  ///< --seen-c: the C angle the sensor saw it at (a sensor after C)
  std::vector<double> point;
  std::vector<double> tool_rotation;
  std::string cloud;
  std::string cloud_units = "auto";
  bool cloud_units_given = false;
  std::string depth;
  std::string dataset;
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

/// The tool's rotation for --depth with --dataset: the dataset's tool_rotation when it has one
/// and --tool-rotation is not given; both given and different is refused (which one is right?).
Eigen::Matrix3d datasetToolRotation(const LocateArgs& a, const Eigen::Matrix3d& given) {
  const pipeline::Dataset ds = pipeline::loadSensorSection(a.dataset);
  if (!ds.tool_rotation_given) return given;
  if (a.tool_rotation.empty()) return ds.base_R_tool;
  if ((ds.base_R_tool - given).cwiseAbs().maxCoeff() > 1e-6) {
    throw std::invalid_argument("--tool-rotation differs from tool_rotation in " + ds.file.string() +
                                "; give the tool's rotation once: leave out --tool-rotation to use the dataset's");
  }
  return given;
}

std::string vec(const Eigen::Vector3d& v) { return fmt::format("[{:.4f}, {:.4f}, {:.4f}]", v.x(), v.y(), v.z()); }

/// --depth FILE's intrinsics, units and depth kind (z unless sensor.depth_kind says range): the
/// `sensor:` section of --dataset (the dataset.yaml reader's own), refused with what to add when
/// the intrinsics or the units are missing.
filters::DepthMapOptions depthOptions(const LocateArgs& a) {
  if (a.dataset.empty()) {
    throw std::invalid_argument("--depth " + a.depth +
                                ": a depth map needs the intrinsics and depth units of its pixel grid; add --dataset "
                                "DATASET.yaml (a dataset.yaml of this sensor, or a file holding just its sensor: "
                                "section with depth_units and intrinsics, docs/dataset-format.md)");
  }
  const pipeline::Dataset sensor = pipeline::loadSensorSection(a.dataset);
  const std::string where = sensor.file.string();
  if (!sensor.intrinsics) {
    throw std::invalid_argument(where + ": sensor: has no intrinsics, which --depth " + a.depth +
                                " needs; add sensor: intrinsics: {fx, fy, cx, cy} (pixels, distortion: [k1, k2, p1, "
                                "p2, k3] optional) of the depth map's pixel grid");
  }
  if (!sensor.depth_mm_per_unit) {
    throw std::invalid_argument(where + ": sensor: has no depth_units, which --depth " + a.depth +
                                " needs; add sensor: depth_units: m, mm or the millimetres per stored value (e.g. 0.1)");
  }
  return {*sensor.intrinsics, *sensor.depth_mm_per_unit, sensor.depthKind()};
}

/// The capture of --cloud (PCD or PLY) or --depth (a depth map with --dataset's intrinsics), geometry only.
filters::Capture loadLocateCapture(const LocateArgs& a) {
  const std::string& file = a.depth.empty() ? a.cloud : a.depth;
  if (std::error_code ec; !fs::exists(file, ec)) {
    throw std::invalid_argument(std::string(a.depth.empty() ? "--cloud " : "--depth ") + file +
                                ": not found; check the path (relative paths start at the current folder)");
  }
  filters::CaptureLoadOptions options;
  options.geometry_only = true;  // a plain x y z scan (or a depth map without its image) is enough to transform
  if (a.depth.empty()) {
    const auto units = filters::parseCloudUnits(a.cloud_units);
    if (!units) throw std::invalid_argument("--cloud-units '" + a.cloud_units + "': use mm, m or auto");
    options.units = *units;
    return filters::loadCapture(a.cloud, options);
  }
  if (a.cloud_units_given) {
    throw std::invalid_argument("--cloud-units is for --cloud; the unit of --depth " + a.depth +
                                " is sensor: depth_units in --dataset; leave out --cloud-units");
  }
  options.depth = depthOptions(a);
  filters::Capture capture = filters::loadCapture(a.depth, options);
  // Intrinsics of another resolution (or another sensor) put the principal point off this grid.
  const auto& k = options.depth->intrinsics;
  if (!(k.cx >= 0 && k.cx < static_cast<double>(capture.width()) && k.cy >= 0 &&
        k.cy < static_cast<double>(capture.height()))) {
    throw std::invalid_argument(fmt::format(
        "--depth {} is {} x {} pixels, but the intrinsics in {} put the principal point at ({}, {}), off that grid: "
        "they belong to another resolution or sensor; give --dataset with the intrinsics of this depth map",
        a.depth, capture.width(), capture.height(), a.dataset, k.cx, k.cy));
  }
  return capture;
}

/// Where the calibration has robot_axes: " (in the controller's axes [x, y, -z])".
std::string axesNote(const pipeline::CalibrationFile& c) {
  return c.robot_axes.identity() ? std::string() : " (in the controller's axes " + c.robot_axes.toString() + ")";
}

/// Every valid point of the capture into base, written as an organized PCD (NaN stays NaN).
int locateCloud(const pipeline::CalibrationFile& c, const LocateArgs& a, const Eigen::Vector3d& robot,
                const Eigen::Matrix3d& base_R_tool) {
  const char* input = a.depth.empty() ? "--cloud" : "--depth";
  if (a.out.empty()) {
    throw std::invalid_argument(std::string(input) + " needs --out FILE.pcd, where the cloud in base is written");
  }
  const filters::Capture capture = loadLocateCapture(a);
  // As calibrate: a cloud not in its sensor's camera frame, or a declared unit the data
  // contradict, would give a cloud in base that is mirrored, moved or 1000 times off.
  if (!capture.refusal().empty()) throw std::invalid_argument(capture.refusal());
  if (!capture.units_conflict.empty()) throw std::invalid_argument(capture.units_conflict);
  for (const auto& w : capture.warnings) std::cerr << "warning: " << w << "\n";
  pcl::PointCloud<pcl::PointXYZ> base = *capture.cloud;
  for (auto& p : base.points) {
    if (!std::isfinite(p.x)) continue;
    const Eigen::Vector3d q =
        pipeline::locatePoint(c, p.getVector3fMap().cast<double>(), robot, base_R_tool, a.seen_c_deg).controller_mm;
    p.getVector3fMap() = q.cast<float>();
  }
  base.sensor_origin_ = Eigen::Vector4f::Zero();
  base.sensor_orientation_ = Eigen::Quaternionf::Identity();
  // savePcd writes beside the target and renames, so a failure never leaves half a file.
  const fs::path target(a.out);
  filters::savePcd(target, base, filters::PcdDataFormat::binary);
  std::cout << fmt::format("{}: {} x {} points ({} valid) in base, mm{}\n", target.string(), base.width, base.height,
                           capture.valid_points, axesNote(c));
  return kExitOk;
}
/// `locate --c`: the controller's position that puts the TCP on the located point with C at
/// `c_deg` (the TCP circles the axis), with its 1 sigma: the point's and the C axis's
/// (tcpOffsetCovariance). Before C where the sensor sees the point does not depend on C; after C
/// (`seen`: the point as the sensor saw it, base_R_tool, --seen-c) both depend on the axis, their
/// errors taken jointly (seenReachCovariance).
struct SeenPoint {
  Eigen::Vector3d sensor_mm;
  Eigen::Matrix3d base_R_tool;
  double c_deg = 0.0;
};
void printRobotAtC(const pipeline::CalibrationFile& c, const pipeline::LocatedPoint& p, double c_deg,
                   const std::optional<SeenPoint>& seen) {
  const Eigen::Vector3d robot = pipeline::robotForTcp(c, p.base_mm, c_deg);
  std::cout << fmt::format("robot for the TCP on it at C = {:g} deg: {} mm{}", c_deg, vec(robot), axesNote(c));
  if (c.c_axis->status == calib::ToolAxisStatus::tool_on_axis) {
    std::cout << " (the TCP is on the C axis: as at C = 0)\n";
    return;
  }
  std::cout << "\n";
  const Eigen::Vector3d axis_only = pipeline::robotForTcpSigma(c, Eigen::Matrix3d::Zero(), c_deg);
  if (seen) {
    if (const auto joint = pipeline::seenReachCovariance(c, seen->sensor_mm, seen->base_R_tool, seen->c_deg, c_deg)) {
      std::cout << "sigma: " << vec(pipeline::controllerSigma(c, *joint))
                << " mm (the calibration's and the C axis's, jointly; the TCP's offset alone " << vec(axis_only)
                << " mm)\n";
    } else {
      std::cout << "sigma: not estimated (the calibration has no c_axis.joint_covariance)\n";
    }
    return;
  }
  if (p.covariance_mm2) {
    std::cout << "sigma: " << vec(pipeline::robotForTcpSigma(c, *p.covariance_mm2, c_deg))
              << " mm (the point's and the C axis's; the C axis alone " << vec(axis_only) << " mm)\n";
  } else {
    std::cout << "sigma: the C axis alone " << vec(axis_only) << " mm (the calibration has no uncertainty)\n";
  }
}

}  // namespace

Command addLocateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "locate",
      "Use a calibration: a point the sensor saw (mm, sensor frame), or every point of an organized\n"
      "capture, in the robot's base frame. eye_in_hand: base = robot + base_R_tool (R p + t), with\n"
      "--robot the TCP position when the sensor saw it; eye_to_hand: base = R p + t. A sensor\n"
      "correction in the calibration is applied to p first. With robot_axes in the calibration,\n"
      "--robot and the output are in the controller's axes, as the controller gives and takes them.\n"
      "A sensor that turns with a C axis (c_axis.sensor: after_c) needs --seen-c, the C angle it saw at.\n"
      "Prints the 1-sigma propagated from the calibration's uncertainty.\n"
      "Examples:\n"
      "  gantrycal locate result/calibration.yaml --robot 270 370 347 --point 12.5 -3.1 402.7\n"
      "  gantrycal locate result/calibration.yaml --robot 270 370 347 --cloud scan.pcd --out scan_base.pcd\n"
      "  gantrycal locate result/calibration.yaml --robot 270 370 347 --depth scan.png --dataset dataset.yaml \\\n"
      "      --out scan_base.pcd   (a depth map, with the intrinsics, depth_units and depth_kind of dataset.yaml's\n"
      "      sensor:)");
  auto a = std::make_shared<LocateArgs>();
  cmd->add_option("CALIBRATION", a->calibration, "A calibration.yaml written by gantrycal calibrate")->required();
  cmd->add_option("--robot", a->robot,
                  "TCP position in base when the sensor saw the point, mm, as the controller gives it (eye_in_hand)")
      ->expected(3);
  cmd->add_option("--point", a->point, "A point in the sensor frame, mm")->expected(3);
  cmd->add_option("--cloud", a->cloud, "An organized capture (.pcd or .ply) to transform as a whole");
  auto* cloud_units = cmd->add_option("--cloud-units", a->cloud_units, "Unit of x y z in --cloud: mm, m or auto")
                          ->capture_default_str();
  cmd->add_option("--depth", a->depth,
                  "A depth map (16-bit PNG/TIFF or 32-bit float TIFF, z along the optical axis, or the range along "
                  "each pixel's ray with sensor: depth_kind: range) to transform as a whole, instead of --cloud; needs "
                  "--dataset");
  cmd->add_option("--dataset", a->dataset,
                  "With --depth: a dataset.yaml (or its folder, or a file holding just sensor:) whose sensor: "
                  "intrinsics, depth_units and depth_kind (default z) describe the depth map");
  cmd->add_option("--out", a->out,
                  "With --cloud or --depth: the PCD file to write (binary, organized, mm, base frame)");
  cmd->add_option("--c", a->c_deg,
                  "With --point and a calibration with a C axis (c_axis): the C angle, deg, at which the TCP is to "
                  "reach the point; also prints the controller's position that puts it there");
  cmd->add_option("--seen-c", a->seen_c_deg,
                  "With a calibration whose sensor turns with the C axis (c_axis.sensor: after_c; required then): the "
                  "C angle, deg, the sensor saw the point (or the cloud) at");
  cmd->add_option("--tool-rotation", a->tool_rotation,
                  "base_R_tool row by row (9 numbers), as tool_rotation in dataset.yaml; default identity (with --depth "
                  "--dataset: that dataset's tool_rotation)")
      ->expected(9);

  auto run = [a, cloud_units]() -> int {
    try {
      a->cloud_units_given = cloud_units->count() > 0;
      const pipeline::CalibrationFile c = pipeline::loadCalibrationFile(a->calibration);
      if (!a->cloud.empty() && !a->depth.empty()) {
        throw std::invalid_argument("give --cloud FILE (a PCD or PLY) or --depth FILE (a depth map, with --dataset), "
                                    "not both: " + a->cloud + " and " + a->depth);
      }
      const bool whole = !a->cloud.empty() || !a->depth.empty();
      if (a->c_deg && whole) {
        throw std::invalid_argument("--c gives where the TCP reaches one point at that C angle: use it with --point");
      }
      if (a->point.empty() == !whole) {
        throw std::invalid_argument("give one of --point x y z, --cloud FILE or --depth FILE --dataset DATASET.yaml "
                                    "(the last two with --out FILE.pcd)");
      }
      if (!a->dataset.empty() && a->depth.empty()) {
        throw std::invalid_argument("--dataset " + a->dataset +
                                    " gives the intrinsics of a depth map, for --depth FILE; a --cloud or --point "
                                    "needs none: leave out --dataset");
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
      Eigen::Matrix3d base_R_tool = toolRotation(*a);
      // eye_to_hand: the sensor maps straight into base, no tool rotation enters.
      if (!c.eye_to_hand && !a->depth.empty() && !a->dataset.empty()) base_R_tool = datasetToolRotation(*a, base_R_tool);
      if (whole) return locateCloud(c, *a, robot, base_R_tool);
      if (a->c_deg && !c.c_axis) {
        // Before anything is printed: the whole answer or none.
        pipeline::robotForTcp(c, Eigen::Vector3d::Zero(), *a->c_deg);
      }
      const pipeline::LocatedPoint p =
          pipeline::locatePoint(c, Eigen::Vector3d(a->point[0], a->point[1], a->point[2]), robot, base_R_tool,
                                a->seen_c_deg);
      std::cout << "base: " << vec(p.controller_mm) << " mm" << axesNote(c) << "\n";
      if (p.controller_sigma_mm) {
        std::cout << "sigma: " << vec(*p.controller_sigma_mm)
                  << " mm (1 sigma from the calibration's uncertainty; the sensor's own noise on the point is not "
                     "included)\n";
      } else {
        std::cout << (c.c_sensor_after ? "sigma: not estimated (the calibration has no c_axis.joint_covariance)\n"
                                       : "sigma: not estimated (the calibration has no uncertainty)\n");
      }
      if (a->c_deg) {
        const std::optional<SeenPoint> seen =
            a->seen_c_deg ? std::optional<SeenPoint>(SeenPoint{Eigen::Vector3d(a->point[0], a->point[1], a->point[2]),
                                                               base_R_tool, *a->seen_c_deg})
                          : std::nullopt;
        printRobotAtC(c, p, *a->c_deg, seen);
      }
      return kExitOk;
    } catch (const pipeline::CalibrationFileError& e) {
      std::cerr << "error: " << e.what() << "\n";
    } catch (const pipeline::DatasetError& e) {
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
