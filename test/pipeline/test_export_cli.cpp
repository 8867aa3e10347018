// gantrycal export, locate and calibrate --export through the real binary, on the shipped demo.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/file_io.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;
using test::runCli;
using test::shellQuote;

namespace {

/// samples/demo calibrated once per test process into a scratch folder with every export.
fs::path demoCalibrated() {
  static const fs::path out = [] {
    const fs::path dir = test::processScratchDir("export_cli_demo");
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

TEST_CASE("cli: a controller whose Z counts downwards, declared: the demo's calibration, locate in its axes",
          "[cli][export][robot_axes]") {
  // samples/demo as that controller writes it: z negated in every robot position and touch.
  const fs::path ds = test::scratchDir("export_cli_z_down") / "ds";
  fs::copy(test::sourceDir() / "samples/demo", ds, fs::copy_options::recursive);
  YAML::Node root = YAML::LoadFile((ds / "dataset.yaml").string());
  auto negateZ = [](YAML::Node v) { v[2] = -v[2].as<double>(); };
  for (auto cap : root["captures"]) negateZ(cap["robot"]);
  for (const char* list : {"contacts", "checks"}) {
    for (auto t : root[list]) negateZ(t["base"]);
  }
  YAML::Node axes(YAML::NodeType::Sequence);
  for (const char* a : {"x", "y", "-z"}) axes.push_back(a);
  root["robot_axes"] = axes;
  std::ofstream(ds / "dataset.yaml") << YAML::Dump(root) << "\n";
  const fs::path out = ds.parent_path() / "out";
  const auto run = runCli("calibrate " + shellQuote(ds.string()) + " --out " + shellQuote(out.string()) + " -q");
  REQUIRE(run.code == 0);
  const auto c = pipeline::loadCalibrationFile(out / "calibration.yaml");
  const auto demo = pipeline::loadCalibrationFile(demoCalibrated() / "calibration.yaml");
  CHECK(c.robot_axes.toString() == "[x, y, -z]");
  CHECK((c.target_T_sensor.rotation - demo.target_T_sensor.rotation).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((c.target_T_sensor.translation_mm - demo.target_T_sensor.translation_mm).norm() < 1e-9);
  CHECK_THAT(pipeline::readFile(out / "calibration.yaml"), Contains("controller_axes:"));
  // locate takes the TCP and gives the point in the controller's axes.
  const Eigen::Vector3d in_base = pipeline::locatePoint(demo, {10, 5, 400}, {270, 370, 347}).base_mm;
  const auto r = runCli("locate " + shellQuote((out / "calibration.yaml").string()) +
                        " --robot 270 370 -347 --point 10 5 400");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output, Contains(fmt::format("base: [{:.4f}, {:.4f}, {:.4f}] mm (in the controller's axes [x, y, -z])",
                                            in_base.x(), in_base.y(), -in_base.z())));
  const auto tf2 = runCli("export " + shellQuote((out / "calibration.yaml").string()) + " --format tf2");
  CHECK(tf2.code == 0);
  CHECK_THAT(tf2.output, Contains("note: the controller counts its axes as [x, y, -z]"));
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

namespace {

/// `out` (written by locate) against `reference` point by point: the same grid and holes, and the
/// largest distance between the valid points (mm) and their number.
std::pair<double, std::size_t> compareLocated(const fs::path& reference, const fs::path& out) {
  pcl::PointCloud<pcl::PointXYZ> a, b;
  REQUIRE(pcl::io::loadPCDFile(reference.string(), a) == 0);
  REQUIRE(pcl::io::loadPCDFile(out.string(), b) == 0);
  REQUIRE(b.width == a.width);
  REQUIRE(b.height == a.height);
  double worst = 0.0;
  std::size_t valid = 0, hole_mismatch = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool va = std::isfinite(a[i].x), vb = std::isfinite(b[i].x);
    if (va != vb) ++hole_mismatch;
    if (!va || !vb) continue;
    ++valid;
    worst = std::max(worst, static_cast<double>((a[i].getVector3fMap() - b[i].getVector3fMap()).norm()));
  }
  CHECK(hole_mismatch == 0);
  return {worst, valid};
}

}  // namespace

TEST_CASE("cli: locate --depth gives what --cloud gives for the same capture written as PCD", "[cli][export][depth]") {
  const std::string calibration = shellQuote((demoCalibrated() / "calibration.yaml").string());
  const fs::path dir = test::scratchDir("export_cli_locate_depth");
  // One simulated capture in three forms (same seed, a distorted lens so the rays are not trivial).
  const std::string sim = " --seed 5 --width 320 --height 256 --k1 -0.08 --k2 0.02 --format ";
  for (const char* f : {"pcd", "depth_png", "depth_tiff"}) {
    REQUIRE(runCli("simulate " + shellQuote((dir / f).string()) + sim + f).code == 0);
  }
  const std::string robot = " --robot 270 370 347";
  const auto ref = runCli("locate " + calibration + robot + " --cloud " +
                          shellQuote((dir / "pcd/captures/00_origin.pcd").string()) + " --out " +
                          shellQuote((dir / "pcd.pcd").string()));
  INFO(ref.output);
  REQUIRE(ref.code == 0);

  // locate of one depth map with `dataset`'s sensor into `out`: exit 0, the output's message, and
  // the worst difference to the PCD capture's (mm) over the points valid in both.
  struct Located {
    std::string output;
    double worst = 0.0;
    std::size_t valid = 0;
  };
  const auto locateDepth = [&](const std::string& depth, const std::string& dataset, const std::string& out) {
    const auto run = runCli("locate " + calibration + robot + " --depth " + shellQuote((dir / depth).string()) +
                            " --dataset " + shellQuote((dir / dataset).string()) + " --out " +
                            shellQuote((dir / out).string()));
    INFO(run.output);
    REQUIRE(run.code == 0);
    const auto [worst, valid] = compareLocated(dir / "pcd.pcd", dir / out);
    INFO(out << ": worst " << worst << " mm over " << valid << " points");
    return Located{run.output, worst, valid};
  };

  // 16-bit PNG in 0.1 mm, with dataset.yaml: within its quantisation.
  const Located png = locateDepth("depth_png/captures/00_origin.depth.png", "depth_png/dataset.yaml", "png.pcd");
  CHECK_THAT(png.output, Contains("320 x 256 points"));
  CHECK(png.valid > 320u * 256u / 2u);
  CHECK(png.worst < 0.1);

  // Float TIFF in metres, with the dataset's folder: within float precision.
  const Located tiff = locateDepth("depth_tiff/captures/00_origin.tiff", "depth_tiff", "tiff.pcd");
  CHECK(tiff.valid == png.valid);
  CHECK(tiff.worst < 5e-4);

  // A float TIFF of ranges along the pixels' rays: dataset.yaml's sensor: depth_kind: range says so,
  // and locate takes it from there (read as z, the same map would be off by millimetres).
  REQUIRE(runCli("simulate " + shellQuote((dir / "depth_range").string()) + sim + "depth_tiff --depth-kind range").code ==
          0);
  const Located range = locateDepth("depth_range/captures/00_origin.tiff", "depth_range", "range.pcd");
  CHECK(range.valid == tiff.valid);
  CHECK(range.worst < 5e-4);
  CHECK(locateDepth("depth_range/captures/00_origin.tiff", "depth_tiff", "range_as_z.pcd").worst > 1.0);

  // A file holding just the sensor: section does as well as the whole dataset.yaml.
  std::ofstream(dir / "sensor.yaml") << "sensor:\n  depth_units: m\n  intrinsics: {fx: 425, fy: 425, cx: 159.5, cy: 127.5, "
                                        "distortion: [-0.08, 0.02, 0, 0, 0]}\n";
  const auto bare = runCli("locate " + calibration + robot + " --depth " +
                           shellQuote((dir / "depth_tiff/captures/00_origin.tiff").string()) + " --dataset " +
                           shellQuote((dir / "sensor.yaml").string()) + " --out " + shellQuote((dir / "bare.pcd").string()));
  INFO(bare.output);
  REQUIRE(bare.code == 0);
  CHECK(compareLocated(dir / "pcd.pcd", dir / "bare.pcd").first < 5e-4);

  // The dataset's tool_rotation is the capture's, as --tool-rotation is for --cloud.
  const std::string turn = "0, -1, 0, 1, 0, 0, 0, 0, 1";  // 90 deg about base z
  std::ofstream(dir / "turned.yaml") << "tool_rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]\n"
                                        "sensor:\n  depth_units: m\n  intrinsics: {fx: 425, fy: 425, cx: 159.5, "
                                        "cy: 127.5, distortion: [-0.08, 0.02, 0, 0, 0]}\n";
  const std::string turned_depth = "locate " + calibration + robot + " --depth " +
                                   shellQuote((dir / "depth_tiff/captures/00_origin.tiff").string()) + " --dataset " +
                                   shellQuote((dir / "turned.yaml").string());
  REQUIRE(runCli(turned_depth + " --out " + shellQuote((dir / "turned_depth.pcd").string())).code == 0);
  std::string turn_args = " --tool-rotation ";
  for (char ch : turn) turn_args += ch == ',' ? ' ' : ch;
  REQUIRE(runCli("locate " + calibration + robot + " --cloud " +
                 shellQuote((dir / "pcd/captures/00_origin.pcd").string()) + turn_args + " --out " +
                 shellQuote((dir / "turned_cloud.pcd").string()))
              .code == 0);
  CHECK(compareLocated(dir / "turned_cloud.pcd", dir / "turned_depth.pcd").first < 5e-4);
  CHECK(compareLocated(dir / "pcd.pcd", dir / "turned_depth.pcd").first > 1.0);  // the rotation was applied
  // The same rotation given twice is fine; two different ones are refused.
  CHECK(runCli(turned_depth + turn_args + " --out " + shellQuote((dir / "turned_twice.pcd").string())).code == 0);
  const auto clash = runCli(turned_depth + " --tool-rotation 1 0 0 0 1 0 0 0 1 --out " +
                            shellQuote((dir / "clash.pcd").string()));
  CHECK(clash.code == 2);
  CHECK_THAT(clash.output, Contains("turned.yaml") && Contains("--tool-rotation differs"));
  CHECK_FALSE(fs::exists(dir / "clash.pcd"));
  // A tool_rotation written as the identity is a rotation given, too.
  std::ofstream(dir / "straight.yaml") << "tool_rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
                                          "sensor:\n  depth_units: m\n  intrinsics: {fx: 425, fy: 425, cx: 159.5, "
                                          "cy: 127.5, distortion: [-0.08, 0.02, 0, 0, 0]}\n";
  const auto straight = runCli("locate " + calibration + robot + " --depth " +
                               shellQuote((dir / "depth_tiff/captures/00_origin.tiff").string()) + " --dataset " +
                               shellQuote((dir / "straight.yaml").string()) + turn_args + " --out " +
                               shellQuote((dir / "straight.pcd").string()));
  CHECK(straight.code == 2);
  CHECK_THAT(straight.output, Contains("straight.yaml") && Contains("--tool-rotation differs"));
}

TEST_CASE("cli: locate --depth refuses what it cannot use with one message and exit 2", "[cli][export][depth]") {
  const std::string calibration = shellQuote((demoCalibrated() / "calibration.yaml").string());
  const fs::path dir = test::scratchDir("export_cli_locate_depth_bad");
  REQUIRE(runCli("simulate " + shellQuote((dir / "sim").string()) + " --seed 3 --width 160 --height 128 --format depth_png")
              .code == 0);
  const fs::path depth = dir / "sim/captures/00_origin.depth.png";
  const fs::path out = dir / "out.pcd";
  const std::string head = "locate " + calibration + " --robot 270 370 347 ";
  const std::string tail = " --out " + shellQuote(out.string());
  auto run = [&](const std::string& args) {
    const auto r = runCli(head + args + tail);
    CAPTURE(args, r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Contains("error: "));
    CHECK_FALSE(fs::exists(out));
    return r.output;
  };
  const std::string d = " --depth " + shellQuote(depth.string());
  const std::string ds = " --dataset " + shellQuote((dir / "sim/dataset.yaml").string());

  CHECK_THAT(run(d), Contains(depth.string()) && Contains("add --dataset"));
  CHECK_THAT(run(d + ds + " --cloud " + shellQuote((test::sourceDir() / "samples/demo/captures/00_origin.pcd").string())),
             Contains("not both") && Contains(depth.string()));
  CHECK_THAT(run(d + ds + " --cloud-units mm"), Contains("depth_units") && Contains("leave out --cloud-units"));
  CHECK_THAT(run(ds + " --cloud " + shellQuote((test::sourceDir() / "samples/demo/captures/00_origin.pcd").string())),
             Contains("leave out --dataset"));
  CHECK_THAT(run(" --depth " + shellQuote((dir / "missing.png").string()) + ds), Contains("missing.png") && Contains("not found"));

  std::ofstream(dir / "no_intrinsics.yaml") << "sensor:\n  depth_units: 0.1\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "no_intrinsics.yaml").string())),
             Contains("no_intrinsics.yaml") && Contains("add sensor: intrinsics"));
  std::ofstream(dir / "no_units.yaml") << "sensor:\n  intrinsics: {fx: 212.5, fy: 212.5, cx: 79.5, cy: 63.5}\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "no_units.yaml").string())),
             Contains("no_units.yaml") && Contains("add sensor: depth_units"));
  std::ofstream(dir / "no_sensor.yaml") << "format: gantrycal-dataset/1\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "no_sensor.yaml").string())),
             Contains("no_sensor.yaml") && Contains("no 'sensor:' section"));
  std::ofstream(dir / "bad_fx.yaml") << "sensor:\n  depth_units: 0.1\n  intrinsics: {fx: -1, fy: 212.5, cx: 79.5, cy: 63.5}\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "bad_fx.yaml").string())),
             Contains("bad_fx.yaml:3") && Contains("sensor.intrinsics.fx"));
  std::ofstream(dir / "bad_kind.yaml") << "sensor:\n  depth_units: 0.1\n  depth_kind: radial\n  intrinsics: {fx: 212.5, "
                                          "fy: 212.5, cx: 79.5, cy: 63.5}\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "bad_kind.yaml").string())),
             Contains("bad_kind.yaml:3") && Contains("sensor.depth_kind") && Contains("radial"));
  // Intrinsics of the sensor's full resolution on a map of another size.
  std::ofstream(dir / "other_size.yaml") << "sensor:\n  depth_units: 0.1\n  intrinsics: {fx: 850, fy: 850, cx: 319.5, cy: 255.5}\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "other_size.yaml").string())),
             Contains("160 x 128") && Contains("principal point") && Contains(depth.string()));
  std::ofstream(dir / "bad_rotation.yaml") << "sensor:\n  depth_units: 0.1\n  intrinsics: {fx: 212.5, fy: 212.5, cx: 79.5, "
                                              "cy: 63.5}\ntool_rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]\n";
  CHECK_THAT(run(d + " --dataset " + shellQuote((dir / "bad_rotation.yaml").string())),
             Contains("bad_rotation.yaml:4") && Contains("not a rotation matrix"));
  // An 8-bit image is not a depth map.
  CHECK_THAT(run(" --depth " + shellQuote((dir / "sim/captures/00_origin.png").string()) + ds), Contains("00_origin.png"));
}

TEST_CASE("cli: a calibration that corrects the sensor's lengths is not exported rigid unasked, and tf2 is a script",
          "[cli][export]") {
  // A sensor 0.5 % long: the solve corrects it (sensor_correction in calibration.yaml).
  const fs::path root = test::scratchDir("export_cli_correction");
  const fs::path ds = root / "ds", out = root / "out";
  REQUIRE(runCli("simulate " + shellQuote(ds.string()) +
                 " --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --depth-scale 1.005")
              .code == 0);
  const auto run = runCli("calibrate " + shellQuote(ds.string()) + " --out " + shellQuote(out.string()) +
                          " --export yaml,tf2,kuka");
  REQUIRE(run.code == 0);
  const std::string calibration = shellQuote((out / "calibration.yaml").string());
  REQUIRE(pipeline::loadCalibrationFile(out / "calibration.yaml").sensor_correction);
  // calibrate writes the notation that carries it and names the others it left unwritten.
  CHECK(fs::exists(out / "export-yaml.yaml"));
  CHECK_FALSE(fs::exists(out / "export-tf2.sh"));
  CHECK_FALSE(fs::exists(out / "export-kuka.txt"));
  CHECK_THAT(run.output, Contains("export-kuka.txt was not written") && Contains("--format kuka --rigid-part"));
  CHECK_THAT(run.output, !Contains("wrote " + (out / "export-kuka.txt").string()));
  // export refuses (exit 2) naming the cost, and writes the rigid part when asked, saying so inside.
  const auto refused = runCli("export " + calibration + " --format kuka");
  CHECK(refused.code == 2);
  CHECK_THAT(refused.output, Contains("error: ") && Contains("kuka cannot hold") && Contains("mm off"));
  const auto rigid = runCli("export " + calibration + " --format kuka --rigid-part");
  CHECK(rigid.code == 0);
  CHECK_THAT(rigid.output, Contains("; gantrycal: the rigid part of tool_T_sensor only (--rigid-part)") &&
                               Contains("{X "));
  // A tf2 export written by calibrate is a runnable script whose child is the clouds' frame.
  const fs::path plain = root / "plain";
  REQUIRE(runCli("calibrate " + shellQuote((test::sourceDir() / "samples/demo").string()) + " --out " +
                 shellQuote(plain.string()) + " -q --export tf2")
              .code == 0);
  const std::string script = pipeline::readFile(plain / "export-tf2.sh");
  CHECK(script.rfind("#!/bin/sh\n", 0) == 0);
  CHECK_THAT(script, Contains("must be the frame_id of the sensor's point clouds") &&
                         Contains("--child-frame-id sensor_optical_frame\n"));
  CHECK((fs::status(plain / "export-tf2.sh").permissions() & fs::perms::owner_exec) != fs::perms::none);
  CHECK_THAT(runCli("export --help").output, Contains("frame_id of the sensor's point clouds") && Contains("--base-frame") &&
                                                 Contains("--rigid-part"));
}
