// gantrycal export, locate and calibrate --export through the real binary, on the shipped demo.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/file_io.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;
using test::runCli;
using test::shellQuote;

namespace {

/// samples/demo calibrated once into a scratch folder with every export.
fs::path demoCalibrated() {
  static const fs::path out = [] {
    const fs::path dir = test::scratchDir("export_cli_demo");
    const auto r = runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                          shellQuote(dir.string()) + " -q");
    REQUIRE(r.code == 0);
    return dir;
  }();
  return out;
}

}  // namespace

TEST_CASE("cli: calibrate --export writes each notation, the same as gantrycal export prints", "[cli][export]") {
  std::string formats;
  for (const char* f : {"yaml", "tf2", "easy_handeye2", "urdf", "opencv", "fanuc", "kuka", "abb", "ur"}) {
    formats += std::string(formats.empty() ? "" : ",") + f;
  }
  const fs::path dir = test::scratchDir("export_cli_all");
  const auto run = runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                          shellQuote(dir.string()) + " --export " + formats);
  REQUIRE(run.code == 0);
  const std::string calibration = shellQuote((dir / "calibration.yaml").string());
  for (const char* f : {"yaml", "tf2", "easy_handeye2", "urdf", "opencv", "fanuc", "kuka", "abb", "ur"}) {
    CAPTURE(f);
    const fs::path written = dir / pipeline::exportFileName(*pipeline::parseExportFormat(f));
    REQUIRE(fs::exists(written));
    const auto printed = runCli("export " + calibration + " --format " + f);
    CHECK(printed.code == 0);
    CHECK(printed.output == pipeline::readFile(written));
  }
  CHECK_THAT(runCli("export " + calibration + " --format kuka --inverse").output, Contains("{X "));
  // A new calibration without --export removes the exports of the earlier one; --export tf2 keeps tf2 only.
  REQUIRE(runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                 shellQuote(dir.string()) + " -q --export tf2")
              .code == 0);
  CHECK(fs::exists(dir / "export-tf2.sh"));
  CHECK_FALSE(fs::exists(dir / "export-kuka.txt"));
  REQUIRE(runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                 shellQuote(dir.string()) + " -q")
              .code == 0);
  CHECK_FALSE(fs::exists(dir / "export-tf2.sh"));
  const auto bad = runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                          shellQuote(dir.string()) + " --export tf3");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.output, Contains("tf3") && Contains("easy_handeye2"));
}

TEST_CASE("cli: export of a malformed calibration.yaml exits 2 naming the key", "[cli][export]") {
  const fs::path dir = test::scratchDir("export_cli_bad");
  std::ofstream(dir / "calibration.yaml") << "format: gantrycal-calibration/1\nmounting: eye_in_hand\n"
                                             "transform: tool_T_sensor\nrotation: [[1, 0, 0], [0, 1, 0]]\n"
                                             "translation: [0, 0, 0]\n";
  const auto r = runCli("export " + shellQuote((dir / "calibration.yaml").string()) + " --format tf2");
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Contains("calibration.yaml:4") && Contains("'rotation'"));
  CHECK(runCli("export " + shellQuote((dir / "missing.yaml").string())).code == 2);
  CHECK(runCli("export " + shellQuote((dir / "calibration.yaml").string()) + " --format easy_handeye2 --inverse").code == 2);
}

TEST_CASE("cli: locate a point and a whole capture in base", "[cli][export]") {
  const auto c = pipeline::loadCalibrationFile(demoCalibrated() / "calibration.yaml");
  const std::string calibration = shellQuote((demoCalibrated() / "calibration.yaml").string());
  const auto r = runCli("locate " + calibration + " --robot 270 370 347 --point 10 5 400");
  REQUIRE(r.code == 0);
  const Eigen::Vector3d expected = pipeline::locatePoint(c, {10, 5, 400}, {270, 370, 347}).base_mm;
  CHECK_THAT(r.output, Contains(fmt::format("base: [{:.4f}, {:.4f}, {:.4f}] mm", expected.x(), expected.y(), expected.z())));
  CHECK_THAT(r.output, Contains("sigma: ["));
  const auto no_robot = runCli("locate " + calibration + " --point 10 5 400");
  CHECK(no_robot.code == 2);
  CHECK_THAT(no_robot.output, Contains("--robot"));

  const fs::path out = test::scratchDir("export_cli_locate") / "base.pcd";
  const fs::path capture = test::sourceDir() / "samples/demo/captures/00_origin.pcd";
  const auto cloud = runCli("locate " + calibration + " --robot 270 370 347 --cloud " + shellQuote(capture.string()) +
                            " --out " + shellQuote(out.string()));
  REQUIRE(cloud.code == 0);
  CHECK(fs::file_size(out) > 640u * 512u * 12u);
  CHECK(runCli("locate " + calibration + " --robot 270 370 347 --cloud " + shellQuote(capture.string())).code == 2);
}

TEST_CASE("cli: locate --cloud takes a plain x y z scan and refuses a unit the data contradict", "[cli][export]") {
  const std::string calibration = shellQuote((demoCalibrated() / "calibration.yaml").string());
  const fs::path dir = test::scratchDir("export_cli_locate_xyz");
  pcl::PointCloud<pcl::PointXYZ> scan(4, 3);  // organized, no colour: only the geometry matters here
  for (std::size_t i = 0; i < scan.size(); ++i) scan[i] = pcl::PointXYZ(static_cast<float>(i), 2.0f, 400.0f);
  scan[5].x = scan[5].y = scan[5].z = std::numeric_limits<float>::quiet_NaN();
  pcl::io::savePCDFileBinary((dir / "scan.pcd").string(), scan);
  const auto r = runCli("locate " + calibration + " --robot 270 370 347 --cloud " + shellQuote((dir / "scan.pcd").string()) +
                        " --out " + shellQuote((dir / "base.pcd").string()));
  INFO(r.output);
  REQUIRE(r.code == 0);
  pcl::PointCloud<pcl::PointXYZ> base;
  REQUIRE(pcl::io::loadPCDFile((dir / "base.pcd").string(), base) == 0);
  REQUIRE(base.width == 4);
  REQUIRE(base.height == 3);
  CHECK(std::isnan(base[5].x));
  const auto c = pipeline::loadCalibrationFile(demoCalibrated() / "calibration.yaml");
  const Eigen::Vector3d expected = pipeline::locatePoint(c, {2, 2, 400}, {270, 370, 347}).base_mm;
  CHECK((base[2].getVector3fMap().cast<double>() - expected).norm() < 1e-3);
  // The same scan declared in metres: its points lie 400 m away, which they do not.
  const auto wrong = runCli("locate " + calibration + " --robot 270 370 347 --cloud " +
                            shellQuote((dir / "scan.pcd").string()) + " --cloud-units m --out " +
                            shellQuote((dir / "wrong.pcd").string()));
  CHECK(wrong.code == 2);
  CHECK_THAT(wrong.output, Contains("looks like millimetres"));
  CHECK_FALSE(fs::exists(dir / "wrong.pcd"));
}
