// The mistakes corpus of issue 12 part 10 (test/data/mistakes/cases.yaml, described in its
// README.md): the mistakes a user makes at a cell, each made from a simulated dataset (the real
// `gantrycal simulate`, a fixed seed) and a few edits of its dataset.yaml (or files), then run
// through the real gantrycal binary, which must end with the case's exit code and say its words.
#include "cli_runner.h"
#include "corpus.h"
#include "test_support.h"

#include <gantrycal/filters/image_io.h>
#include <gantrycal/pipeline/file_io.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;

namespace {

const fs::path& corpusDir() {
  static const fs::path dir = test::sourceDir() / "test" / "data" / "mistakes";
  return dir;
}

/// One entry of cases.yaml (README.md in its folder): command calibrate | validate | batch;
/// `out` "after_success" runs the unchanged dataset into --out first.
struct MistakeCase : test::CorpusCase {
  std::string simulate;            ///< options of `gantrycal simulate OUT ...`
  std::vector<YAML::Node> mutate;  ///< each a map of one key: the mutation and its argument
  std::string folder_suffix_hex;   ///< bytes appended to the case's folder name (a path that is not UTF-8)
};

const std::set<std::string> kMutations{
    "contact_marker",   "check_marker",       "contacts_rows_from_bottom", "checks_rows_from_bottom",
    "contact_scale",    "contacts_scale",     "checks_scale",              "swap_robot",
    "robot_offset",     "swap_rows_cols",     "board_spacing",             "cloud_units",
    "duplicate_capture", "copy_capture",      "duplicate_contact",         "duplicate_check",
    "drop_checks",      "blank_capture",      "capture_robot",             "shift_capture",
    "depth_kind",       "no_depth",           "transform_cloud",           "cloud_frame",
    "robot_frame",      "robot_axes",         "transform_touches",         "image_file",
    "checks_relative_to_contact", "robot_scale",      "robot_copy",       "sensor_set",       "append_text",
    "touch_value"};
const std::set<std::string> kCommands{"calibrate", "validate", "batch"};

/// cases.yaml, or the held-out corpus (heldout.yaml, same format).
std::vector<MistakeCase> loadCases(const char* file = "cases.yaml") {
  return test::loadCorpus<MistakeCase>((corpusDir() / file).string(), "gantrycal-mistakes/1",
                                       [](const std::string& key, const YAML::Node& value, MistakeCase& c) {
                                         if (key == "simulate") {
                                           c.simulate = value.as<std::string>();
                                         } else if (key == "mutate") {
                                           for (const auto& m : value) c.mutate.push_back(m);
                                         } else if (key == "folder_suffix_hex") {
                                           c.folder_suffix_hex = value.as<std::string>();
                                         } else {
                                           return false;
                                         }
                                         return true;
                                       });
}


/// "ff" -> "\xff": the bytes of a hex string.
std::string hexBytes(const std::string& hex) {
  REQUIRE(hex.size() % 2 == 0);
  std::string out;
  for (std::size_t i = 0; i < hex.size(); i += 2) out += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  return out;
}

// ------------------------------------------------------------------------------------------------
// Mutations of a simulated dataset
// ------------------------------------------------------------------------------------------------

/// The capture with id `id` in dataset.yaml.
YAML::Node captureById(YAML::Node& root, const std::string& id) {
  for (auto c : root["captures"]) {
    if (c["id"].as<std::string>() == id) return c;
  }
  FAIL("dataset.yaml has no capture '" << id << "'");
  return YAML::Node();
}

/// Entry `index` of contacts: or checks:.
YAML::Node touch(YAML::Node& root, const char* list, const YAML::Node& index) {
  const int i = index.as<int>();
  REQUIRE(root[list].IsSequence());
  REQUIRE(i >= 0);
  REQUIRE(static_cast<std::size_t>(i) < root[list].size());
  return root[list][static_cast<std::size_t>(i)];
}

YAML::Node flowVector(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const double x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

void scaleBase(YAML::Node entry, double factor) {
  std::vector<double> base = entry["base"].as<std::vector<double>>();
  for (double& b : base) b *= factor;
  entry["base"] = flowVector(base);
}

void rowsFromBottom(YAML::Node& root, const char* list) {
  const int rows = root["board"]["rows"].as<int>();
  for (auto entry : root[list]) {
    std::vector<double> m = entry["marker"].as<std::vector<double>>();
    REQUIRE(m.size() == 2);
    m[0] = rows - 1 - m[0];
    entry["marker"] = flowVector(m);
  }
}

/// A copy of capture `of` listed again as `as` (a new, deep copy of its node).
YAML::Node appendCopy(YAML::Node& root, const std::string& of, const std::string& as) {
  YAML::Node copy = YAML::Clone(captureById(root, of));
  copy["id"] = as;
  root["captures"].push_back(copy);
  return copy;
}

/// Capture `id`'s cloud (PointXYZRGB, as `simulate` writes it by default): a band along one side
/// of its grid becomes NaN and black, as if that part of the board were out of the sensor's view.
void blankCapture(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& arg) {
  const YAML::Node cap = captureById(root, arg["capture"].as<std::string>());
  const std::string side = arg["side"].as<std::string>();
  const double fraction = arg["fraction"].as<double>();
  REQUIRE((side == "left" || side == "right" || side == "top" || side == "bottom"));
  REQUIRE(fraction > 0.0);
  REQUIRE(fraction < 1.0);
  REQUIRE(!cap["image"]);  // the image lives in the cloud's rgb
  const fs::path file = ds_dir / cap["cloud"].as<std::string>();
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  REQUIRE(pcl::io::loadPCDFile(file.string(), cloud) == 0);
  REQUIRE(cloud.height > 1);
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const bool out = (side == "left" && u < fraction * w) || (side == "right" && u >= (1.0 - fraction) * w) ||
                       (side == "top" && v < fraction * h) || (side == "bottom" && v >= (1.0 - fraction) * h);
      if (!out) continue;
      auto& p = cloud.at(u, v);
      p.x = p.y = p.z = nan;
      p.r = p.g = p.b = 0;
    }
  }
  REQUIRE(pcl::io::savePCDFileBinaryCompressed(file.string(), cloud) == 0);
}

/// Capture `id`'s cloud (PointXYZRGB, as `simulate` writes it by default): every valid point moved
/// by `by` mm in the sensor frame, the image unchanged, as if the board had been pushed (or the
/// sensor bumped) before that capture.
void shiftCapture(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& arg) {
  const YAML::Node cap = captureById(root, arg["capture"].as<std::string>());
  const auto by = arg["by"].as<std::vector<double>>();
  REQUIRE(by.size() == 3);
  REQUIRE(!cap["image"]);
  const fs::path file = ds_dir / cap["cloud"].as<std::string>();
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  REQUIRE(pcl::io::loadPCDFile(file.string(), cloud) == 0);
  REQUIRE(cloud.height > 1);
  std::size_t moved = 0;
  for (auto& p : cloud.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    p.x += static_cast<float>(by[0]);
    p.y += static_cast<float>(by[1]);
    p.z += static_cast<float>(by[2]);
    ++moved;
  }
  REQUIRE(moved > cloud.size() / 2);
  REQUIRE(pcl::io::savePCDFileBinaryCompressed(file.string(), cloud) == 0);
}

/// Capture `capture`'s cloud (PointXYZRGB), or every capture's with `capture: all`: every valid
/// point p written as matrix * p + by (mm), the image unchanged: a cloud exported in another frame
/// than the sensor's camera frame (a mirrored axis, OpenGL's y up z back, a robot frame).
void transformCloud(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& arg) {
  const auto rows = arg["matrix"].as<std::vector<std::vector<double>>>();
  REQUIRE(rows.size() == 3);
  Eigen::Matrix3f m;
  for (int i = 0; i < 3; ++i) {
    REQUIRE(rows[static_cast<std::size_t>(i)].size() == 3);
    for (int j = 0; j < 3; ++j) m(i, j) = static_cast<float>(rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
  }
  Eigen::Vector3f by = Eigen::Vector3f::Zero();
  if (arg["by"]) {
    const auto b = arg["by"].as<std::vector<double>>();
    REQUIRE(b.size() == 3);
    by = Eigen::Vector3d(b[0], b[1], b[2]).cast<float>();
  }
  const std::string which = arg["capture"].as<std::string>();
  int transformed = 0;
  for (const auto& cap : root["captures"]) {
    if (which != "all" && cap["id"].as<std::string>() != which) continue;
    REQUIRE(!cap["image"]);
    const fs::path file = ds_dir / cap["cloud"].as<std::string>();
    pcl::PointCloud<pcl::PointXYZRGB> cloud;
    REQUIRE(pcl::io::loadPCDFile(file.string(), cloud) == 0);
    REQUIRE(cloud.height > 1);
    for (auto& p : cloud.points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      p.getVector3fMap() = m * p.getVector3fMap() + by;
    }
    REQUIRE(pcl::io::savePCDFileBinaryCompressed(file.string(), cloud) == 0);
    ++transformed;
  }
  REQUIRE(transformed > 0);
}

/// Capture `id`'s cloud (PointXYZRGB): every point without depth (NaN) but those of a band of
/// `border` (default 0.08) of the grid along its sides, its colour kept, as a sensor that sees the
/// board in its image but returns no depth from it (saturated, too far, too steep).
void noDepth(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& arg) {
  const YAML::Node cap = captureById(root, arg["capture"].as<std::string>());
  const double border = arg["border"] ? arg["border"].as<double>() : 0.08;
  REQUIRE(!cap["image"]);
  const fs::path file = ds_dir / cap["cloud"].as<std::string>();
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  REQUIRE(pcl::io::loadPCDFile(file.string(), cloud) == 0);
  REQUIRE(cloud.height > 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double w = cloud.width, h = cloud.height;
  for (std::uint32_t v = 0; v < cloud.height; ++v)
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      const bool edge = u < border * w || u >= (1 - border) * w || v < border * h || v >= (1 - border) * h;
      if (!edge) cloud.at(u, v).x = cloud.at(u, v).y = cloud.at(u, v).z = nan;
    }
  REQUIRE(pcl::io::savePCDFileBinaryCompressed(file.string(), cloud) == 0);
}

/// A controller that counts its axes another way: every `robot` (when `robot`, default true) and
/// every touch's `base` (when `touches`, default true) rewritten as new[i] = sign_i * old[axis_i]
/// for `axes` such as [x, y, -z] (the key robot_axes declares the same).
void robotFrame(YAML::Node& root, const YAML::Node& arg) {
  const auto axes = test::stringList(arg["axes"]);
  REQUIRE(axes.size() == 3);
  std::array<int, 3> axis{}, sign{};
  for (std::size_t i = 0; i < 3; ++i) {
    sign[i] = axes[i][0] == '-' ? -1 : 1;
    axis[i] = axes[i].back() - 'x';
    REQUIRE(axis[i] >= 0);
    REQUIRE(axis[i] <= 2);
  }
  const auto map = [&](const YAML::Node& v) {
    const auto old = v.as<std::vector<double>>();
    REQUIRE(old.size() == 3);
    std::vector<double> out(3);
    for (std::size_t i = 0; i < 3; ++i) out[i] = sign[i] * old[static_cast<std::size_t>(axis[i])];
    return flowVector(out);
  };
  if (!arg["robot"] || arg["robot"].as<bool>()) {
    for (auto cap : root["captures"]) {
      if (cap["robot"]) cap["robot"] = map(cap["robot"]);
    }
  }
  if (!arg["touches"] || arg["touches"].as<bool>()) {
    for (const char* list : {"contacts", "checks"}) {
      for (auto entry : root[list]) entry["base"] = map(entry["base"]);
    }
  }
}

/// Every touch's `base` (contacts and checks, or those `which` names) written as `matrix * base +
/// by`: touches recorded in another frame than the robot positions (a user frame turned about Z).
void transformTouches(YAML::Node& root, const YAML::Node& arg) {
  Eigen::Matrix3d m;
  const YAML::Node rows = arg["matrix"];
  REQUIRE(rows.size() == 3);
  for (int i = 0; i < 3; ++i) {
    const auto row = rows[i].as<std::vector<double>>();
    REQUIRE(row.size() == 3);
    for (int j = 0; j < 3; ++j) m(i, j) = row[static_cast<std::size_t>(j)];
  }
  Eigen::Vector3d by = Eigen::Vector3d::Zero();
  if (arg["by"]) {
    const auto b = arg["by"].as<std::vector<double>>();
    REQUIRE(b.size() == 3);
    by = Eigen::Vector3d(b[0], b[1], b[2]);
  }
  const std::string which = arg["which"] ? arg["which"].as<std::string>() : "all";
  REQUIRE((which == "all" || which == "contacts" || which == "checks"));
  for (const char* list : {"contacts", "checks"}) {
    if (which != "all" && which != list) continue;
    for (auto entry : root[list]) {
      const auto b = entry["base"].as<std::vector<double>>();
      const Eigen::Vector3d q = m * Eigen::Vector3d(b[0], b[1], b[2]) + by;
      entry["base"] = flowVector({q.x(), q.y(), q.z()});
    }
  }
}

/// Every check's `base` written relative to contacts[I]'s (base - contact base): checks written
/// as offsets from a contact.
void checksRelativeTo(YAML::Node& root, const YAML::Node& arg) {
  const auto c = touch(root, "contacts", arg)["base"].as<std::vector<double>>();
  for (auto entry : root["checks"]) {
    auto b = entry["base"].as<std::vector<double>>();
    for (std::size_t i = 0; i < 3; ++i) b[i] -= c[i];
    entry["base"] = flowVector(b);
  }
}

/// Capture `capture` given an `image:` file: the colour of capture `from`'s cloud (default its
/// own, PointXYZRGB) as a PNG, moved by `shift` [dx, dy] px and flipped by `flip` (lr, tb, 180):
/// an image not pixel-aligned with the cloud (shifted, mirrored, another capture's).
void imageFile(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& arg) {
  const std::string id = arg["capture"].as<std::string>();
  YAML::Node cap = captureById(root, id);
  const YAML::Node from = captureById(root, arg["from"] ? arg["from"].as<std::string>() : id);
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  REQUIRE(pcl::io::loadPCDFile((ds_dir / from["cloud"].as<std::string>()).string(), cloud) == 0);
  REQUIRE(cloud.height > 1);
  cv::Mat image(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC3);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const auto& p = cloud.at(static_cast<std::size_t>(u), static_cast<std::size_t>(v));
      image.at<cv::Vec3b>(v, u) = cv::Vec3b(p.b, p.g, p.r);
    }
  if (arg["shift"]) {
    const auto d = arg["shift"].as<std::vector<double>>();
    REQUIRE(d.size() == 2);
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, d[0], 0, 1, d[1]);
    cv::warpAffine(image, image, m, image.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  }
  if (arg["flip"]) {
    const std::string f = arg["flip"].as<std::string>();
    REQUIRE((f == "lr" || f == "tb" || f == "180"));
    cv::flip(image, image, f == "lr" ? 1 : f == "tb" ? 0 : -1);
  }
  const std::string name = "captures/image_" + id + ".png";
  filters::writeImage(ds_dir / name, image);
  cap["image"] = name;
}

/// Applies one mutation (a map of one key) to dataset.yaml's tree `root` (and files in `ds_dir`).
void applyMutation(const fs::path& ds_dir, YAML::Node& root, const YAML::Node& mutation) {
  REQUIRE(mutation.IsMap());
  REQUIRE(mutation.size() == 1);
  const std::string kind = mutation.begin()->first.as<std::string>();
  const YAML::Node arg = mutation.begin()->second;
  INFO("mutation " << kind);
  if (kind == "contact_marker" || kind == "check_marker") {
    YAML::Node entry = touch(root, kind == "contact_marker" ? "contacts" : "checks", arg["index"]);
    entry["marker"] = flowVector(arg["to"].as<std::vector<double>>());
  } else if (kind == "contacts_rows_from_bottom") {
    if (arg.as<bool>()) rowsFromBottom(root, "contacts");
  } else if (kind == "checks_rows_from_bottom") {
    if (arg.as<bool>()) rowsFromBottom(root, "checks");
  } else if (kind == "contact_scale") {
    scaleBase(touch(root, "contacts", arg["index"]), arg["factor"].as<double>());
  } else if (kind == "touch_value") {
    const std::string which = arg["which"].as<std::string>();
    REQUIRE((which == "contacts" || which == "checks"));
    YAML::Node entry = touch(root, which.c_str(), arg["index"]);
    std::vector<double> b = entry["base"].as<std::vector<double>>();
    const auto axis = arg["axis"].as<std::size_t>();
    REQUIRE(axis < b.size());
    b[axis] = b[axis] * (arg["times"] ? arg["times"].as<double>() : 1.0) + (arg["plus"] ? arg["plus"].as<double>() : 0.0);
    entry["base"] = flowVector(b);
  } else if (kind == "contacts_scale" || kind == "checks_scale") {
    for (auto entry : root[kind == "contacts_scale" ? "contacts" : "checks"]) scaleBase(entry, arg.as<double>());
  } else if (kind == "swap_robot") {
    const auto ids = test::stringList(arg);
    REQUIRE(ids.size() == 2);
    YAML::Node a = captureById(root, ids[0]), b = captureById(root, ids[1]);
    const auto ra = a["robot"].as<std::vector<double>>(), rb = b["robot"].as<std::vector<double>>();
    a["robot"] = flowVector(rb);
    b["robot"] = flowVector(ra);
  } else if (kind == "robot_offset") {
    YAML::Node cap = captureById(root, arg["capture"].as<std::string>());
    std::vector<double> r = cap["robot"].as<std::vector<double>>();
    const auto by = arg["by"].as<std::vector<double>>();
    REQUIRE(by.size() == r.size());
    for (std::size_t i = 0; i < r.size(); ++i) r[i] += by[i];
    cap["robot"] = flowVector(r);
  } else if (kind == "robot_scale") {
    for (auto cap : root["captures"]) {
      if (!cap["robot"]) continue;
      std::vector<double> r = cap["robot"].as<std::vector<double>>();
      for (double& v : r) v *= arg.as<double>();
      cap["robot"] = flowVector(r);
    }
  } else if (kind == "sensor_set") {
    // sensor.<path> = value, the path's parts separated by dots (intrinsics.fx).
    YAML::Node at = root["sensor"];
    std::string path = arg["path"].as<std::string>();
    for (std::size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.')) {
      at.reset(at[path.substr(0, dot)]);
      path = path.substr(dot + 1);
    }
    REQUIRE(at[path]);
    at[path] = arg["value"];
  } else if (kind == "robot_copy") {
    const YAML::Node from = captureById(root, arg["from"].as<std::string>());
    captureById(root, arg["to"].as<std::string>())["robot"] = flowVector(from["robot"].as<std::vector<double>>());
  } else if (kind == "swap_rows_cols") {
    if (arg.as<bool>()) {
      const YAML::Node rows = YAML::Clone(root["board"]["rows"]);
      root["board"]["rows"] = YAML::Clone(root["board"]["cols"]);
      root["board"]["cols"] = rows;
    }
  } else if (kind == "board_spacing") {
    root["board"]["spacing"] = arg.as<double>();
  } else if (kind == "cloud_units") {
    root["sensor"]["cloud_units"] = arg.as<std::string>();
  } else if (kind == "duplicate_capture") {
    // The same cloud file listed a second time under another id (same robot position).
    appendCopy(root, arg["of"].as<std::string>(), arg["as"].as<std::string>());
  } else if (kind == "copy_capture") {
    // A byte-for-byte copy of the cloud under a new file name and id, at another robot position.
    const std::string as = arg["as"].as<std::string>();
    YAML::Node copy = appendCopy(root, arg["of"].as<std::string>(), as);
    const fs::path from = ds_dir / copy["cloud"].as<std::string>();
    const std::string to = "captures/copy_" + as + from.extension().string();
    fs::copy_file(from, ds_dir / to);
    copy["cloud"] = to;
    std::vector<double> r = copy["robot"].as<std::vector<double>>();
    const auto by = arg["robot_by"].as<std::vector<double>>();
    REQUIRE(by.size() == r.size());
    for (std::size_t i = 0; i < r.size(); ++i) r[i] += by[i];
    copy["robot"] = flowVector(r);
  } else if (kind == "duplicate_contact" || kind == "duplicate_check") {
    const char* list = kind == "duplicate_contact" ? "contacts" : "checks";
    root[list].push_back(YAML::Clone(touch(root, list, arg)));
  } else if (kind == "drop_checks") {
    if (arg.as<bool>()) root.remove("checks");
  } else if (kind == "blank_capture") {
    blankCapture(ds_dir, root, arg);
  } else if (kind == "capture_robot") {
    // A robot position left in a capture (e.g. an eye_in_hand dataset.yaml edited by hand).
    YAML::Node cap = captureById(root, arg["capture"].as<std::string>());
    REQUIRE(!cap["robot"]);
    cap["robot"] = flowVector(arg["robot"].as<std::vector<double>>());
  } else if (kind == "shift_capture") {
    shiftCapture(ds_dir, root, arg);
  } else if (kind == "depth_kind") {
    // The depth maps declared another kind (a range map taken for z, or the other way).
    root["sensor"]["depth_kind"] = arg.as<std::string>();
  } else if (kind == "no_depth") {
    noDepth(ds_dir, root, arg);
  } else if (kind == "transform_cloud") {
    transformCloud(ds_dir, root, arg);
  } else if (kind == "cloud_frame") {
    root["sensor"]["cloud_frame"] = arg.as<std::string>();
  } else if (kind == "robot_frame") {
    robotFrame(root, arg);
  } else if (kind == "robot_axes") {
    YAML::Node axes(YAML::NodeType::Sequence);
    axes.SetStyle(YAML::EmitterStyle::Flow);
    for (const auto& a : test::stringList(arg)) axes.push_back(a);
    root["robot_axes"] = axes;
  } else if (kind == "transform_touches") {
    transformTouches(root, arg);
  } else if (kind == "checks_relative_to_contact") {
    checksRelativeTo(root, arg);
  } else if (kind == "image_file") {
    imageFile(ds_dir, root, arg);
  } else {
    FAIL("unknown mutation '" << kind << "'");
  }
}

/// Edits OUT/dataset.yaml as the case says and writes it back.
void mutateDataset(const MistakeCase& c, const fs::path& ds_dir) {
  const fs::path file = ds_dir / "dataset.yaml";
  YAML::Node root = YAML::LoadFile(file.string());
  std::string appended;  // append_text: raw text after the written YAML (a second document)
  for (const auto& m : c.mutate) {
    if (m.begin()->first.as<std::string>() == "append_text") {
      appended += m.begin()->second.as<std::string>();
    } else {
      applyMutation(ds_dir, root, m);
    }
  }
  YAML::Emitter emitter;
  emitter << root;
  REQUIRE(emitter.good());
  pipeline::writeFileAtomically(file, std::string(emitter.c_str()) + "\n" + appended);
}

// ------------------------------------------------------------------------------------------------
// Running the cases
// ------------------------------------------------------------------------------------------------

/// One case's folders and command lines; the results of its runs.
struct Prepared {
  const MistakeCase* c = nullptr;
  fs::path dir;   ///< the case's scratch folder
  fs::path ds;    ///< the mutated dataset
  fs::path good;  ///< the unchanged dataset (batch, out: after_success)
  fs::path out;   ///< --out / --out-root
  std::vector<std::string> simulate;  ///< simulate command lines (ds, then good if any)
  std::string before;                 ///< run first (out: after_success)
  std::string cmd;
  std::vector<test::CliResult> sim_results;
  test::CliResult before_result;
  test::CliResult result;
  std::string earlier_calibration;  ///< calibration.yaml after `before`
};

Prepared prepare(const MistakeCase& c) {
  Prepared p;
  p.c = &c;
  p.dir = test::scratchDir("mistake_" + c.name);
  if (!c.folder_suffix_hex.empty()) {
    const fs::path odd = p.dir.string() + hexBytes(c.folder_suffix_hex);
    fs::remove_all(p.dir);
    fs::remove_all(odd);
    fs::create_directories(odd);
    p.dir = odd;
  }
  p.ds = p.dir / "ds";
  p.out = p.dir / "out";
  p.simulate.push_back("simulate " + test::shellQuote(p.ds.string()) + " " + c.simulate);
  if (c.command == "batch" || c.out == "after_success") {
    p.good = p.dir / "good";
    p.simulate.push_back("simulate " + test::shellQuote(p.good.string()) + " " + c.simulate);
  }
  if (c.command == "calibrate") {
    p.cmd = "calibrate " + test::shellQuote(p.ds.string()) + " --out " + test::shellQuote(p.out.string());
    if (c.out == "after_success") {
      p.before = "calibrate " + test::shellQuote(p.good.string()) + " --out " + test::shellQuote(p.out.string());
    }
  } else if (c.command == "validate") {
    p.cmd = "validate " + test::shellQuote(p.ds.string());
  } else {
    p.cmd = "batch " + test::shellQuote(p.good.string()) + " " + test::shellQuote(p.ds.string()) + " --out-root " +
            test::shellQuote(p.out.string());
  }
  for (const auto& a : c.args) p.cmd += " " + test::shellQuote(a);
  return p;
}

/// Runs `job(i)` for every i, two gantrycal processes at a time. No Catch2 macro inside.
void inParallel(std::size_t n, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t i = next++; i < n; i = next++) job(i);
  };
  std::thread other(worker);
  worker();
  other.join();
}

std::string readIfThere(const fs::path& file) { return fs::is_regular_file(file) ? pipeline::readFile(file) : ""; }

void check(const Prepared& p) {
  const MistakeCase& c = *p.c;
  const test::CliResult& r = p.result;
  INFO(c.where() << ": " << c.what);
  INFO("gantrycal " << p.cmd << "\n--- exit " << r.code << ", output:\n" << r.output << "---");
  REQUIRE(r.code != -1);  // the process started
  CHECK(r.signal == 0);   // never a crash
  CHECK((r.code == 0 || r.code == 1 || r.code == 2));
  CHECK(r.code == c.exit_code);
  test::checkWords(c, r.output);
  if (c.exit_code != 0) CHECK(r.output.find("error: ") != std::string::npos);
  // Every refusal of calibrate carries its stable code, one docs/refusals.md lists (issue 26).
  const std::string code = test::refusalCodeIn(r.output);
  if (c.exit_code != 0 && c.command == "calibrate") {
    INFO("the refusal's code line (\"  code: NAME (docs/refusals.md#NAME)\")");
    CHECK(test::refusalsDocumented().count(code) == 1);
  }
  if (c.command != "calibrate") return;
  // --out stays coherent with what the run said: report.json valid JSON (even when a path is
  // not UTF-8), written by every run that got past reading dataset.yaml (bad input found there,
  // exit 2, may leave none, as in the bad-input corpus); calibration.yaml and report.html only
  // from a successful run.
  const fs::path report = p.out / "report.json";
  if (c.exit_code != 2 || !c.out.empty() || !c.folder_suffix_hex.empty()) REQUIRE(fs::is_regular_file(report));
  nlohmann::json json;
  if (fs::is_regular_file(report)) {
    INFO("report.json must be valid JSON (UTF-8)");
    CHECK_NOTHROW(json = nlohmann::json::parse(pipeline::readFile(report)));
  }
  if (json.is_object()) {
    CHECK(json["ok"] == (c.exit_code == 0));
    if (c.exit_code != 0) {
      CHECK(json["exit_code"] == c.exit_code);
      CHECK(json["refusal"]["code"] == code);
    }
  }
  if (c.exit_code == 0) {
    CHECK(fs::is_regular_file(p.out / "calibration.yaml"));
    CHECK(fs::is_regular_file(p.out / "report.html"));
    return;
  }
  if (fs::is_regular_file(report)) {
    INFO("a failing run writes its refusal page: the code on top, no result on it");
    const std::string html = readIfThere(p.out / "report.html");
    CHECK(html.find("<p class='big'>REFUSED</p>") != std::string::npos);
    CHECK(html.find("refusal <code>" + code + "</code>") != std::string::npos);
    CHECK(html.find("tool_T_sensor (p_tool") == std::string::npos);
    CHECK(html.find("base_T_sensor (p_base") == std::string::npos);
  }
  if (c.out == "after_success") {
    INFO("a failing run never touches an earlier calibration.yaml");
    CHECK(!p.earlier_calibration.empty());
    CHECK(readIfThere(p.out / "calibration.yaml") == p.earlier_calibration);
  } else {
    CHECK(!fs::exists(p.out / "calibration.yaml"));
  }
}

/// A pending case is skipped with a loud warning, unless GANTRYCAL_MISTAKES_PENDING=1 asks to
/// check it.
bool skipPending(const MistakeCase& c) { return test::skipPending(c, "GANTRYCAL_MISTAKES_PENDING"); }

}  // namespace

TEST_CASE("mistakes: the manifest is well formed and covers the list of issue 12", "[mistakes]") {
  const auto cases = loadCases();
  std::set<std::string> names;
  std::vector<MistakeCase> both = cases;
  for (auto& c : loadCases("heldout.yaml")) both.push_back(std::move(c));
  for (const auto& c : both) {
    INFO(c.where());
    test::checkCommonFields(c, names);
    CHECK(!c.simulate.empty());
    CHECK(c.simulate.find("--seed ") != std::string::npos);  // deterministic
    CHECK(kCommands.count(c.command) == 1);
    for (const auto& m : c.mutate) {
      CHECK(m.IsMap());
      CHECK(m.size() == 1);
      if (m.IsMap() && m.size() == 1) CHECK(kMutations.count(m.begin()->first.as<std::string>()) == 1);
    }
    if (!c.out.empty()) {
      CHECK(c.command == "calibrate");
      CHECK(c.out == "after_success");
    }
  }
  // One case per mistake class of issue 12's "Why" list (and the rule of each class).
  for (const char* required :
       {"one_contact_wrong_index", "contacts_rows_from_bottom", "contacts_and_checks_rows_from_bottom",
        "check_wrong_index", "contact_wrong_index_of_4", "one_contact_in_metres", "contacts_in_cm",
        "contacts_in_inches", "checks_in_cm", "robot_positions_swapped", "robot_positions_swapped_6_captures",
        "robot_coordinate_mistyped", "rows_cols_swapped", "board_spacing_doubled", "board_spacing_16_for_15",
        "board_printed_98_5", "cloud_mm_declared_m_validate", "cloud_mm_declared_m_calibrate",
        "same_cloud_two_ids", "copied_capture", "contact_twice", "check_twice",
        "board_partly_out_of_view_of_6", "failed_run_after_success", "path_not_utf8", "batch_counts_check_failure",
        "one_contact_no_checks", "sensor_short_corrected", "sensor_short_fixed",
        // a fixed sensor (mounting: eye_to_hand)
        "fixed_sensor_contact_wrong_index_of_5", "fixed_sensor_contacts_on_one_row",
        "fixed_sensor_contacts_on_one_row_of_4", "fixed_sensor_contacts_in_metres", "fixed_sensor_robot_left_in_capture",
        "fixed_sensor_board_moved_before_view3", "fixed_sensor_board_moved_of_2_views"}) {
    INFO("issue 12 lists a mistake the manifest lacks: " << required);
    CHECK(names.count(required) == 1);
  }
}

/// Simulates, mutates and runs every case of `cases` not pending, then checks each.
static void runCorpus(const std::vector<MistakeCase>& cases) {
  std::vector<const MistakeCase*> run;
  for (const auto& c : cases) {
    if (!skipPending(c)) run.push_back(&c);
  }
  std::vector<Prepared> prepared;
  for (const auto* c : run) prepared.push_back(prepare(*c));

  // Simulate (two processes at a time), then mutate on this thread.
  std::vector<std::pair<std::size_t, std::size_t>> sims;  // (case, simulate line)
  for (std::size_t i = 0; i < prepared.size(); ++i) {
    prepared[i].sim_results.resize(prepared[i].simulate.size());
    for (std::size_t k = 0; k < prepared[i].simulate.size(); ++k) sims.emplace_back(i, k);
  }
  inParallel(sims.size(), [&](std::size_t j) {
    Prepared& p = prepared[sims[j].first];
    p.sim_results[sims[j].second] = test::runCliUnchecked(p.simulate[sims[j].second]);
  });
  for (auto& p : prepared) {
    INFO(p.c->where());
    for (std::size_t k = 0; k < p.simulate.size(); ++k) {
      INFO("gantrycal " << p.simulate[k] << "\n" << p.sim_results[k].output);
      REQUIRE(p.sim_results[k].code == 0);
    }
    mutateDataset(*p.c, p.ds);
  }

  // Run every case's command (after its earlier successful run, if any), then check in order.
  inParallel(prepared.size(), [&](std::size_t i) {
    Prepared& p = prepared[i];
    if (!p.before.empty()) {
      p.before_result = test::runCliUnchecked(p.before);
      p.earlier_calibration = readIfThere(p.out / "calibration.yaml");
    }
    p.result = test::runCliUnchecked(p.cmd);
  });
  for (const auto& p : prepared) {
    INFO(p.c->where());
    if (!p.before.empty()) {
      INFO("the earlier, successful run: gantrycal " << p.before << "\n" << p.before_result.output);
      REQUIRE(p.before_result.code == 0);
    }
    check(p);
  }
}

TEST_CASE("mistakes: every case simulated, mutated and run through the real binary", "[mistakes]") {
  runCorpus(loadCases());
}

TEST_CASE("mistakes held out: the same classes made another way, run through the real binary", "[mistakes]") {
  const auto held_out = loadCases("heldout.yaml");
  // Held out means not the development cases again: other names (their scratch folders), and
  // none simulated exactly as a case of cases.yaml.
  std::set<std::string> names, simulations;
  for (const auto& c : loadCases()) {
    names.insert(c.name);
    simulations.insert(c.simulate);
  }
  for (const auto& c : held_out) {
    INFO(c.where());
    CHECK(names.count(c.name) == 0);
    CHECK(simulations.count(c.simulate) == 0);
  }
  CHECK(held_out.size() >= 15);
  runCorpus(held_out);
}
