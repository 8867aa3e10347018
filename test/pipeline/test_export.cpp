// gantrycal export / locate (pipeline/export.h): every format's exact shape against values worked
// out by hand, round trips through the formats' own parsers, malformed calibration files.
#include <gantrycal/pipeline/export.h>

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>

using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

std::string fmtRow(const Eigen::Matrix3d& r, int i) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << r(i, 0) << ", " << r(i, 1) << ", " << r(i, 2) << "]";
  return os.str();
}

/// A calibration.yaml as `calibrate` writes it (rotation, translation, uncertainty).
std::string calibrationText(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, const std::string& extra = {},
                            const std::string& mounting = "eye_in_hand") {
  std::ostringstream os;
  os.precision(17);
  os << "format: gantrycal-calibration/1\nmounting: " << mounting << "\ntransform: "
     << (mounting == "eye_in_hand" ? "tool_T_sensor" : "base_T_sensor") << "\nunits: mm\n"
     << "rotation: [" << fmtRow(r, 0) << ", " << fmtRow(r, 1) << ", " << fmtRow(r, 2) << "]\n"
     << "translation: [" << t.x() << ", " << t.y() << ", " << t.z() << "]\n"
     << "uncertainty:\n  rotation_deg: 0.01\n  translation_mm: [0.02, 0.03, 0.04]\n"
     << extra << "dataset: \"/x/dataset.yaml\"\ncreated: 2026-12-15T10:00:00Z\n";
  return os.str();
}

Eigen::Matrix3d rz90() {
  Eigen::Matrix3d r;
  r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  return r;
}

std::string exported(const CalibrationFile& c, ExportFormat format, bool inverse = false) {
  ExportOptions o;
  o.format = format;
  o.inverse = inverse;
  return exportCalibration(c, o).text;
}

const Eigen::Vector3d kT(10.0, -20.0, 300.5);

/// The text after the last comment line ('#', '!', ';', '<!--') of an export: its notation.
std::string body(const std::string& text) {
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (!(line.rfind("#", 0) == 0 || line.rfind("! ", 0) == 0 || line.rfind("; ", 0) == 0 || line.rfind("<!--", 0) == 0)) break;
    at = end == std::string::npos ? text.size() : end + 1;
  }
  return text.substr(at);
}

}  // namespace

TEST_CASE("export: Rz(90 deg), t = (10, -20, 300.5) mm in every format", "[export]") {
  const CalibrationFile c = parseCalibrationYaml(calibrationText(rz90(), kT), "calibration.yaml");
  // q = (0, 0, sin 45, cos 45); rpy = (0, 0, 90 deg); rotation vector (0, 0, pi/2).
  // tf2: a script whose child frame is the clouds' optical frame (issue 27), said in a comment.
  const std::string tf2 = exported(c, ExportFormat::tf2);
  CHECK(tf2.rfind("#!/bin/sh\n# tool_T_sensor_optical_frame from gantrycal (calibration.yaml): sensor_optical_frame must "
                  "be the frame_id of the sensor's point clouds", 0) == 0);
  CHECK(body(tf2) ==
        "ros2 run tf2_ros static_transform_publisher --x 0.010000000 --y -0.020000000 --z 0.300500000 "
        "--qx 0.000000000 --qy 0.000000000 --qz 0.707106781 --qw 0.707106781 --frame-id tool --child-frame-id "
        "sensor_optical_frame\n");
  CHECK(exported(c, ExportFormat::urdf) == "<origin xyz=\"0.010000000 -0.020000000 0.300500000\" "
                                           "rpy=\"0.000000000 0.000000000 1.570796327\"/>\n");
  CHECK(exported(c, ExportFormat::fanuc) ==
        "X 10.000000 Y -20.000000 Z 300.500000 W 0.000000 P 0.000000 R 90.000000\n");
  CHECK(exported(c, ExportFormat::kuka) ==
        "{X 10.000000, Y -20.000000, Z 300.500000, A 90.000000, B 0.000000, C 0.000000}\n");
  CHECK(exported(c, ExportFormat::abb) ==
        "[[10.000000,-20.000000,300.500000],[0.707106781,0.000000000,0.000000000,0.707106781]]\n");
  CHECK(exported(c, ExportFormat::ur) ==
        "p[0.010000000, -0.020000000, 0.300500000, 0.000000000, 0.000000000, 1.570796327]\n");
  CHECK_THAT(exported(c, ExportFormat::yaml),
             Contains("rotation: [[0.000000000, -1.000000000, 0.000000000], [1.000000000, 0.000000000, 0.000000000], "
                      "[0.000000000, 0.000000000, 1.000000000]]\ntranslation: [10.000000, -20.000000, 300.500000]\n"
                      "quaternion_xyzw: [0.000000000, 0.000000000, 0.707106781, 0.707106781]\n"));
}

TEST_CASE("export: --inverse gives sensor_T_tool", "[export]") {
  const CalibrationFile c = parseCalibrationYaml(calibrationText(rz90(), kT), "calibration.yaml");
  // R^T = Rz(-90); -R^T t = -(y, -x, z) = (20, 10, -300.5).
  CHECK(exported(c, ExportFormat::fanuc, true) ==
        "X 20.000000 Y 10.000000 Z -300.500000 W 0.000000 P 0.000000 R -90.000000\n");
  CHECK_THAT(exported(c, ExportFormat::tf2, true), Contains("--frame-id sensor_optical_frame --child-frame-id tool\n") &&
                                                       Contains("sensor_optical_frame must be the frame_id") &&
                                                       Contains("set it with --parent"));
  CHECK_THROWS_WITH(exported(c, ExportFormat::easy_handeye2, true), Contains("--inverse does not apply"));
  ExportOptions o;
  o.format = ExportFormat::tf2;
  o.parent = "tool0";
  o.child = "camera_link";
  CHECK_THAT(exportCalibration(c, o).text, Contains("--frame-id tool0 --child-frame-id camera_link"));
}

TEST_CASE("export: a general rotation survives each format's own parser", "[export]") {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d t(-41.25, 17.5, 512.125);
  const CalibrationFile c = parseCalibrationYaml(calibrationText(r, t), "calibration.yaml");

  SECTION("tf2 arguments") {
    const std::string s = body(exported(c, ExportFormat::tf2));
    double x, y, z, qx, qy, qz, qw;
    char parent[32], child[32];
    REQUIRE(std::sscanf(s.c_str(),
                        "ros2 run tf2_ros static_transform_publisher --x %lf --y %lf --z %lf --qx %lf --qy %lf --qz %lf "
                        "--qw %lf --frame-id %31s --child-frame-id %31s",
                        &x, &y, &z, &qx, &qy, &qz, &qw, parent, child) == 9);
    CHECK((Eigen::Vector3d(x, y, z) * 1000 - t).norm() < 1e-5);
    CHECK((Eigen::Quaterniond(qw, qx, qy, qz).toRotationMatrix() - r).cwiseAbs().maxCoeff() < 1e-8);
    CHECK(std::string(parent) == "tool");
    CHECK(std::string(child) == "sensor_optical_frame");
  }
  SECTION("easy_handeye2 .calib YAML") {
    const YAML::Node n = YAML::Load(exported(c, ExportFormat::easy_handeye2));
    CHECK(n["parameters"]["calibration_type"].as<std::string>() == "eye_in_hand");
    CHECK(n["parameters"]["robot_effector_frame"].as<std::string>() == "tool");
    CHECK(n["parameters"]["tracking_base_frame"].as<std::string>() == "sensor_optical_frame");
    CHECK(n["parameters"]["robot_base_frame"].as<std::string>() == "base");
    ExportOptions o;
    o.format = ExportFormat::easy_handeye2;
    o.base_frame = "base_link";
    o.parent = "tool0";
    const YAML::Node named = YAML::Load(exportCalibration(c, o).text);
    CHECK(named["parameters"]["robot_base_frame"].as<std::string>() == "base_link");
    CHECK(named["parameters"]["robot_effector_frame"].as<std::string>() == "tool0");
    CHECK(exportCalibration(c, o).notes.empty());
    o.format = ExportFormat::tf2;  // --base-frame means nothing to tf2: said, not silently dropped
    const ExportResult tf2 = exportCalibration(c, o);
    REQUIRE(tf2.notes.size() == 1);
    CHECK_THAT(tf2.notes[0], Contains("--base-frame names easy_handeye2's robot_base_frame") && Contains("ignored"));
    const YAML::Node tr = n["transform"]["translation"];
    const YAML::Node rot = n["transform"]["rotation"];
    CHECK((Eigen::Vector3d(tr["x"].as<double>(), tr["y"].as<double>(), tr["z"].as<double>()) * 1000 - t).norm() < 1e-5);
    const Eigen::Quaterniond q(rot["w"].as<double>(), rot["x"].as<double>(), rot["y"].as<double>(), rot["z"].as<double>());
    CHECK((q.toRotationMatrix() - r).cwiseAbs().maxCoeff() < 1e-8);
  }
  SECTION("URDF origin: R = Rz(yaw) Ry(pitch) Rx(roll)") {
    double x, y, z, roll, pitch, yaw;
    REQUIRE(std::sscanf(exported(c, ExportFormat::urdf).c_str(), "<origin xyz=\"%lf %lf %lf\" rpy=\"%lf %lf %lf\"/>", &x,
                        &y, &z, &roll, &pitch, &yaw) == 6);
    const Eigen::Matrix3d back = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    CHECK((back - r).cwiseAbs().maxCoeff() < 1e-8);
    CHECK((Eigen::Vector3d(x, y, z) * 1000 - t).norm() < 1e-5);
  }
  SECTION("OpenCV FileStorage") {
    const std::string s = exported(c, ExportFormat::opencv);
    CHECK(s.rfind("%YAML:1.0", 0) == 0);
    cv::FileStorage fs(s, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    cv::Mat m;
    fs["tool_T_sensor"] >> m;
    REQUIRE(m.rows == 4);
    REQUIRE(m.cols == 4);
    REQUIRE(m.type() == CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) CHECK(std::abs(m.at<double>(i, j) - r(i, j)) < 1e-12);
      CHECK(std::abs(m.at<double>(i, 3) - t(i)) < 1e-9);
    }
    CHECK(m.at<double>(3, 3) == 1.0);
  }
  SECTION("KUKA and FANUC angles rebuild the rotation") {
    double x, y, z, a, b, cc;
    REQUIRE(std::sscanf(exported(c, ExportFormat::kuka).c_str(), "{X %lf, Y %lf, Z %lf, A %lf, B %lf, C %lf}", &x, &y, &z,
                        &a, &b, &cc) == 6);
    const double k = M_PI / 180;
    const Eigen::Matrix3d back = (Eigen::AngleAxisd(a * k, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b * k, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(cc * k, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    CHECK((back - r).cwiseAbs().maxCoeff() < 1e-7);
    double w, p, rr;
    REQUIRE(std::sscanf(exported(c, ExportFormat::fanuc).c_str(), "X %lf Y %lf Z %lf W %lf P %lf R %lf", &x, &y, &z, &w,
                        &p, &rr) == 6);
    CHECK(std::abs(w - cc) < 1e-9);
    CHECK(std::abs(p - b) < 1e-9);
    CHECK(std::abs(rr - a) < 1e-9);
  }
  SECTION("UR rotation vector and ABB quaternion") {
    double x, y, z, rx, ry, rzv;
    REQUIRE(std::sscanf(exported(c, ExportFormat::ur).c_str(), "p[%lf, %lf, %lf, %lf, %lf, %lf]", &x, &y, &z, &rx, &ry,
                        &rzv) == 6);
    const Eigen::Vector3d v(rx, ry, rzv);
    CHECK((Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix() - r).cwiseAbs().maxCoeff() < 1e-8);
    double q1, q2, q3, q4;
    REQUIRE(std::sscanf(exported(c, ExportFormat::abb).c_str(), "[[%lf,%lf,%lf],[%lf,%lf,%lf,%lf]]", &x, &y, &z, &q1, &q2,
                        &q3, &q4) == 7);
    CHECK((Eigen::Quaterniond(q1, q2, q3, q4).toRotationMatrix() - r).cwiseAbs().maxCoeff() < 1e-8);
    CHECK(q1 >= 0);
  }
}

TEST_CASE("export: a sensor correction is carried by yaml, and named for the rigid notations", "[export]") {
  const CalibrationFile c = parseCalibrationYaml(
      calibrationText(rz90(), kT, "sensor_correction:\n  scale: 1.0049\n  sigma: 0.00004\n"), "calibration.yaml");
  REQUIRE(c.sensor_correction);
  ExportOptions o;
  o.format = ExportFormat::yaml;
  ExportResult y = exportCalibration(c, o);
  CHECK(y.notes.empty());
  CHECK_THAT(y.text, Contains("sensor_correction:") && Contains("scale: 1.004900000"));
  // Every other notation (and yaml inverted) cannot hold it: refused, naming the cost and the
  // ways out, unless the rigid part is asked for; then the file itself says what it leaves out,
  // in its own comment syntax, and still reads as its notation (issue 27).
  o.format = ExportFormat::kuka;
  CHECK_THROWS_AS(exportCalibration(c, o), ExportRefused);
  CHECK_THROWS_WITH(exportCalibration(c, o),
                    Contains("corrects the sensor's lengths (sensor_correction: scale 1.004900)") &&
                        Contains("kuka cannot hold") && Contains("400 mm from the sensor 1.96 mm off") &&
                        Contains("--format yaml") && Contains("--rigid-part"));
  o.format = ExportFormat::yaml;
  o.inverse = true;
  CHECK_THROWS_WITH(exportCalibration(c, o), Contains("yaml with --inverse cannot hold"));
  o.inverse = false;
  o.rigid_part = true;
  const CalibrationFile plain = parseCalibrationYaml(calibrationText(rz90(), kT), "calibration.yaml");
  const std::map<ExportFormat, std::string> comment{
      {ExportFormat::tf2, "# "}, {ExportFormat::easy_handeye2, "# "}, {ExportFormat::urdf, "<!-- "},
      {ExportFormat::opencv, "# "}, {ExportFormat::fanuc, "! "}, {ExportFormat::kuka, "; "},
      {ExportFormat::abb, "! "}, {ExportFormat::ur, "# "}};
  for (const auto& [format, prefix] : comment) {
    INFO(toString(format));
    o.format = format;
    const ExportResult r = exportCalibration(c, o);
    REQUIRE(r.notes.size() == 1);
    CHECK_THAT(r.notes[0], Contains("only the rigid part of tool_T_sensor (--rigid-part)") && Contains("1.96 mm off"));
    const std::string option = format == ExportFormat::urdf ? "-rigid-part" : "--rigid-part";
    CHECK_THAT(r.text, Contains(prefix + "gantrycal: the rigid part of tool_T_sensor only (" + option + ")") &&
                           Contains("sensor_correction scale 1.004900") && Contains("1.96 mm off"));
    if (format == ExportFormat::urdf) {
      // XML forbids "--" inside a comment (xacro's parser refuses the file).
      for (std::size_t at = r.text.find("<!--"); at != std::string::npos; at = r.text.find("<!--", at + 4)) {
        const std::size_t end = r.text.find("-->", at + 4);
        REQUIRE(end != std::string::npos);
        CHECK(r.text.substr(at + 4, end - at - 4).find("--") == std::string::npos);
      }
    }
    // The notation itself is the rigid export's, to the byte.
    ExportOptions rigid = o;
    rigid.rigid_part = false;
    const std::string without = exportCalibration(plain, rigid).text;
    if (format == ExportFormat::opencv) {
      cv::FileStorage fs(r.text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
      cv::Mat m;
      fs["tool_T_sensor"] >> m;
      REQUIRE(m.rows == 4);
      CHECK(m.at<double>(0, 3) == Approx(10.0));
    } else if (format == ExportFormat::easy_handeye2) {
      CHECK(YAML::Load(r.text)["transform"]["translation"]["x"].as<double>() == Approx(0.01));
    } else {
      CHECK(body(r.text) == body(without));
    }
  }
  // Inverted, the rigid part gives points in the corrected sensor frame: C^-1 takes them back.
  o.format = ExportFormat::kuka;
  o.inverse = true;
  const ExportResult inverse = exportCalibration(c, o);
  CHECK_THAT(inverse.text, Contains("; gantrycal: the rigid part of sensor_T_tool only") &&
                               Contains("p_sensor = C^-1 * p"));
  o.rigid_part = false;
  CHECK_THROWS_WITH(exportCalibration(c, o), Contains("kuka with --inverse cannot hold: the rigid part of sensor_T_tool") &&
                                                 Contains("gantrycal locate") && !Contains("--format yaml"));
  o.inverse = false;
  o.rigid_part = true;
  // yaml carries it: never a comment there, rigid_part or not.
  o.format = ExportFormat::yaml;
  CHECK(exportCalibration(c, o).notes.empty());
}

TEST_CASE("export: a malformed calibration.yaml names the key", "[export]") {
  CHECK_THROWS_WITH(parseCalibrationYaml(calibrationText(rz90(), kT, "colour: red\n"), "c.yaml"),
                    Contains("c.yaml:") && Contains("'colour'") && Contains("unknown key"));
  Eigen::Matrix3d skew = rz90();
  skew(0, 0) = 0.1;
  CHECK_THROWS_WITH(parseCalibrationYaml(calibrationText(skew, kT), "c.yaml"),
                    Contains("'rotation'") && Contains("not a rotation matrix"));
  CHECK_THROWS_WITH(parseCalibrationYaml(calibrationText(rz90(), kT, "quaternion_xyzw: [0, 0, 0, 1]\n"), "c.yaml"),
                    Contains("'quaternion_xyzw'") && Contains("disagrees with rotation"));
  std::string wrong = calibrationText(rz90(), kT);
  wrong.replace(wrong.find("tool_T_sensor"), 13, "sensor_T_tool");
  CHECK_THROWS_WITH(parseCalibrationYaml(wrong, "c.yaml"), Contains("'transform'"));
  CHECK_THROWS_WITH(parseCalibrationYaml("format: gantrycal-dataset/1\n", "c.yaml"), Contains("'format'"));
  CHECK_THROWS_AS(loadCalibrationFile("/nonexistent/calibration.yaml"), CalibrationFileError);
}

TEST_CASE("locate: a sensor point in base, with its 1 sigma", "[export]") {
  const CalibrationFile c = parseCalibrationYaml(calibrationText(rz90(), kT), "calibration.yaml");
  // tool = Rz(90) (0, 0, 400) + t = (10, -20, 700.5); base = robot + tool (base_R_tool = I).
  const LocatedPoint p = locatePoint(c, {0, 0, 400}, {270, 370, 347});
  CHECK((p.base_mm - Eigen::Vector3d(280, 350, 1047.5)).norm() < 1e-9);
  REQUIRE(p.sigma_mm);
  const double s = 0.01 * M_PI / 180 / std::sqrt(3.0) * 400;  // the rotation's share across the ray
  CHECK(p.sigma_mm->x() == Approx(std::hypot(0.02, s)).epsilon(1e-9));
  CHECK(p.sigma_mm->y() == Approx(std::hypot(0.03, s)).epsilon(1e-9));
  CHECK(p.sigma_mm->z() == Approx(0.04).epsilon(1e-9));
  // A tool rotated 180 deg about base Z: base = robot + Rz(180) tool.
  Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
  flip(0, 0) = flip(1, 1) = -1;
  CHECK((locatePoint(c, {0, 0, 400}, {270, 370, 347}, flip).base_mm - Eigen::Vector3d(260, 390, 1047.5)).norm() < 1e-9);
  // eye_to_hand: base = R p + t, the robot does not enter.
  const CalibrationFile fixed = parseCalibrationYaml(calibrationText(rz90(), kT, {}, "eye_to_hand"), "c.yaml");
  CHECK(fixed.eye_to_hand);
  CHECK((locatePoint(fixed, {0, 0, 400}).base_mm - Eigen::Vector3d(10, -20, 700.5)).norm() < 1e-9);
  // A sensor correction is applied first.
  const CalibrationFile scaled =
      parseCalibrationYaml(calibrationText(rz90(), kT, "sensor_correction:\n  scale: 1.01\n"), "c.yaml");
  CHECK((locatePoint(scaled, {0, 0, 400}, {0, 0, 0}).base_mm - Eigen::Vector3d(10, -20, 704.5)).norm() < 1e-9);
}

TEST_CASE("export: +-90 deg about each single axis in every angle notation", "[export]") {
  // Each row: the rotation written out, then what each notation must say, worked out by hand:
  // Rx(a) is roll a (FANUC W, KUKA C), Ry(a) pitch a (FANUC P, KUKA B), Rz(a) yaw a (FANUC R,
  // KUKA A); the quaternion of a turn a about axis n is (n sin(a/2), cos(a/2)), sin 45 = 0.707106781;
  // the rotation vector is a n.
  struct Row {
    const char* name;
    double r[9];
    const char* fanuc;  // W P R
    const char* kuka;   // A B C
    const char* rpy;    // urdf roll pitch yaw
    const char* quat;   // abb q1 (w), q2, q3, q4
    const char* rotvec; // ur
  };
  const Row rows[] = {
      {"Rx(+90)", {1, 0, 0, 0, 0, -1, 0, 1, 0}, "W 90.000000 P 0.000000 R 0.000000", "A 0.000000, B 0.000000, C 90.000000",
       "1.570796327 0.000000000 0.000000000", "0.707106781,0.707106781,0.000000000,0.000000000",
       "1.570796327, 0.000000000, 0.000000000"},
      {"Rx(-90)", {1, 0, 0, 0, 0, 1, 0, -1, 0}, "W -90.000000 P 0.000000 R 0.000000", "A 0.000000, B 0.000000, C -90.000000",
       "-1.570796327 0.000000000 0.000000000", "0.707106781,-0.707106781,0.000000000,0.000000000",
       "-1.570796327, 0.000000000, 0.000000000"},
      {"Ry(+90)", {0, 0, 1, 0, 1, 0, -1, 0, 0}, "W 0.000000 P 90.000000 R 0.000000", "A 0.000000, B 90.000000, C 0.000000",
       "0.000000000 1.570796327 0.000000000", "0.707106781,0.000000000,0.707106781,0.000000000",
       "0.000000000, 1.570796327, 0.000000000"},
      {"Ry(-90)", {0, 0, -1, 0, 1, 0, 1, 0, 0}, "W 0.000000 P -90.000000 R 0.000000", "A 0.000000, B -90.000000, C 0.000000",
       "0.000000000 -1.570796327 0.000000000", "0.707106781,0.000000000,-0.707106781,0.000000000",
       "0.000000000, -1.570796327, 0.000000000"},
      {"Rz(+90)", {0, -1, 0, 1, 0, 0, 0, 0, 1}, "W 0.000000 P 0.000000 R 90.000000", "A 90.000000, B 0.000000, C 0.000000",
       "0.000000000 0.000000000 1.570796327", "0.707106781,0.000000000,0.000000000,0.707106781",
       "0.000000000, 0.000000000, 1.570796327"},
      {"Rz(-90)", {0, 1, 0, -1, 0, 0, 0, 0, 1}, "W 0.000000 P 0.000000 R -90.000000", "A -90.000000, B 0.000000, C 0.000000",
       "0.000000000 0.000000000 -1.570796327", "0.707106781,0.000000000,0.000000000,-0.707106781",
       "0.000000000, 0.000000000, -1.570796327"},
  };
  for (const Row& row : rows) {
    CAPTURE(row.name);
    Eigen::Matrix3d r;
    r << row.r[0], row.r[1], row.r[2], row.r[3], row.r[4], row.r[5], row.r[6], row.r[7], row.r[8];
    const CalibrationFile c = parseCalibrationYaml(calibrationText(r, kT), "calibration.yaml");
    CHECK(exported(c, ExportFormat::fanuc) == "X 10.000000 Y -20.000000 Z 300.500000 " + std::string(row.fanuc) + "\n");
    CHECK(exported(c, ExportFormat::kuka) == "{X 10.000000, Y -20.000000, Z 300.500000, " + std::string(row.kuka) + "}\n");
    CHECK(exported(c, ExportFormat::urdf) ==
          "<origin xyz=\"0.010000000 -0.020000000 0.300500000\" rpy=\"" + std::string(row.rpy) + "\"/>\n");
    CHECK(exported(c, ExportFormat::abb) == "[[10.000000,-20.000000,300.500000],[" + std::string(row.quat) + "]]\n");
    CHECK(exported(c, ExportFormat::ur) == "p[0.010000000, -0.020000000, 0.300500000, " + std::string(row.rotvec) + "]\n");
    // tf2: the same quaternion, x y z w.
    const std::string q = row.quat;
    const auto comma = [&](int n) {
      std::size_t p = 0;
      for (int i = 0; i < n; ++i) p = q.find(',', p) + 1;
      return p;
    };
    const std::string w = q.substr(0, comma(1) - 1), x = q.substr(comma(1), comma(2) - comma(1) - 1),
                      y = q.substr(comma(2), comma(3) - comma(2) - 1), z = q.substr(comma(3));
    CHECK_THAT(exported(c, ExportFormat::tf2), Contains("--qx " + x + " --qy " + y + " --qz " + z + " --qw " + w + " "));
  }
}

TEST_CASE("locate and export with robot_axes: the controller's axes in and out, the rotation right-handed",
          "[export][robot_axes]") {
  const CalibrationFile c =
      parseCalibrationYaml(calibrationText(rz90(), kT, "robot_axes: [x, y, -z]\ncontroller_axes:\n  matrix: "
                                                       "[[0, -1, 0], [1, 0, 0], [0, 0, -1]]\n  translation: [10, -20, "
                                                       "-300.5]\n"),
                           "calibration.yaml");
  CHECK(c.robot_axes.toString() == "[x, y, -z]");
  // The robot at controller (270, 370, -347) is base (270, 370, 347); the point is base
  // (280, 350, 1047.5) as in the test above, controller (280, 350, -1047.5).
  const LocatedPoint p = locatePoint(c, {0, 0, 400}, {270, 370, -347});
  CHECK((p.base_mm - Eigen::Vector3d(280, 350, 1047.5)).norm() < 1e-9);
  CHECK((p.controller_mm - Eigen::Vector3d(280, 350, -1047.5)).norm() < 1e-9);
  REQUIRE(p.controller_sigma_mm);
  CHECK(p.controller_sigma_mm->isApprox(*p.sigma_mm));  // a signed permutation keeps each axis' sigma
  // Without robot_axes the controller's axes are base's.
  const CalibrationFile plain = parseCalibrationYaml(calibrationText(rz90(), kT), "calibration.yaml");
  CHECK(locatePoint(plain, {0, 0, 400}, {270, 370, 347}).controller_mm.isApprox(Eigen::Vector3d(280, 350, 1047.5)));
  // Every export stays right-handed and says in which frame it is.
  for (const ExportFormat f : allExportFormats()) {
    ExportOptions o;
    o.format = f;
    const ExportResult out = exportCalibration(c, o);
    CHECK(out.text == exportCalibration(plain, o).text);
    REQUIRE(out.notes.size() == 1);
    CHECK_THAT(out.notes[0], Contains("[x, y, -z]") && Contains("right-handed tool frame") && Contains("left-handed"));
    CHECK(exportCalibration(plain, o).notes.empty());
  }
  CHECK_THROWS_WITH(parseCalibrationYaml(calibrationText(rz90(), kT, "robot_axes: [x, y, y]\n"), "c.yaml"),
                    Contains("'robot_axes'") && Contains("named twice"));
}
