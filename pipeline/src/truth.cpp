// truth.yaml (format gantrycal-truth/1): the ground truth of a simulated dataset.
#include "yaml_reader.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/truth.h>

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

Eigen::Vector2d projectToImage(const SensorIntrinsics& in, const Eigen::Vector3d& p) {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const double d = 1.0 + in.k1 * r2 + in.k2 * r2 * r2;
  return {in.fx_px * x * d + in.cx_px, in.fy_px * y * d + in.cy_px};
}

Eigen::Vector3d backProject(const SensorIntrinsics& in, double u, double v) {
  const double xd = (u - in.cx_px) / in.fx_px;
  const double yd = (v - in.cy_px) / in.fy_px;
  if (in.k1 == 0.0 && in.k2 == 0.0) return {xd, yd, 1.0};
  // Solve rd = r (1 + k1 r^2 + k2 r^4) for r by Newton's method, starting at r = rd.
  const double rd = std::sqrt(xd * xd + yd * yd);
  if (rd == 0.0) return {0.0, 0.0, 1.0};
  double r = rd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = r * r;
    const double f = r * (1.0 + in.k1 * r2 + in.k2 * r2 * r2) - rd;
    const double df = 1.0 + 3.0 * in.k1 * r2 + 5.0 * in.k2 * r2 * r2;
    const double step = f / df;
    r -= step;
    if (std::abs(step) < 1e-14) break;
  }
  const double s = r / rd;
  return {xd * s, yd * s, 1.0};
}

namespace {

void emitVector(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << values[i];
  out << YAML::EndSeq;
}

template <int N>
void emitVector(YAML::Emitter& out, const Eigen::Matrix<double, N, 1>& v) {
  emitVector(out, v.data(), N);
}

void emitMatrix(YAML::Emitter& out, const Eigen::Matrix3d& m) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) {
    const Eigen::Vector3d row = m.row(r).transpose();
    emitVector(out, row);
  }
  out << YAML::EndSeq;
}

void emitMarker(YAML::Emitter& out, const calib::MarkerRef& m) {
  if (m.isId()) {
    out << m.id;
  } else {
    out << YAML::Flow << YAML::BeginSeq << m.row << m.col << YAML::EndSeq;
  }
}

void emitTouches(YAML::Emitter& out, const char* key, const std::vector<TruthTouch>& touches) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const auto& t : touches) {
    out << YAML::BeginMap;
    out << YAML::Key << "marker" << YAML::Value;
    emitMarker(out, t.marker);
    out << YAML::Key << "base_true" << YAML::Value;
    emitVector(out, t.base_true_mm);
    out << YAML::Key << "base_reported" << YAML::Value;
    emitVector(out, t.base_reported_mm);
    out << YAML::Key << "noise" << YAML::Value;
    emitVector(out, t.noise_mm);
    out << YAML::Key << "offset" << YAML::Value;
    emitVector(out, t.offset_mm);
    if (t.c_deg) out << YAML::Key << "c_deg" << YAML::Value << *t.c_deg;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

void emitCaptures(YAML::Emitter& out, const std::vector<TruthCapture>& captures) {
  out << YAML::Key << "captures" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : captures) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id;
    out << YAML::Key << "robot_reported" << YAML::Value;
    emitVector(out, c.robot_reported_mm);
    out << YAML::Key << "robot_true" << YAML::Value;
    emitVector(out, c.robot_true_mm);
    if (c.c_deg) out << YAML::Key << "c_deg" << YAML::Value << *c.c_deg;
    out << YAML::Key << "markers" << YAML::Value << YAML::BeginSeq;
    for (const auto& m : c.markers) {
      out << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "marker" << YAML::Value;
      emitMarker(out, m.marker);
      out << YAML::Key << "sensor" << YAML::Value;
      emitVector(out, m.sensor_mm);
      out << YAML::Key << "uv" << YAML::Value;
      emitVector(out, m.uv_px);
      out << YAML::Key << "in_image" << YAML::Value << m.in_image;
      out << YAML::Key << "in_hole" << YAML::Value << m.in_hole;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "holes" << YAML::Value << YAML::BeginSeq;
    for (const auto& h : c.holes) {
      out << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "center" << YAML::Value;
      emitVector(out, h.center_px);
      out << YAML::Key << "radius" << YAML::Value << h.radius_px;
      out << YAML::Key << "on_marker" << YAML::Value << h.on_marker;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

/// The `noise:` mapping: every parameter the table records, in its order (those recorded only
/// when set: when set).
void emitNoise(YAML::Emitter& out, const SimulatorOptions& o) {
  static const SimulatorOptions defaults;
  out << YAML::Key << "noise" << YAML::Value << YAML::BeginMap;
  for (const auto& p : simulatorParameters()) {
    if (!p.record) continue;
    const NumberRecord<SimulatorOptions>& record = *p.record;
    const std::vector<double> v = record.get(o);
    if (record.when_set && v == record.get(defaults)) continue;
    out << YAML::Key << record.key << YAML::Value;
    if (record.size > 1) {
      emitVector(out, v.data(), record.size);
    } else if (record.integer) {
      out << static_cast<long long>(v[0]);
    } else {
      out << v[0];
    }
  }
  out << YAML::EndMap;
}

}  // namespace

void saveTruth(const Truth& truth, const fs::path& file) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::Comment(
      "Ground truth of a simulated gantrycal dataset (docs/simulator.md). Units mm. Pixel (u, v) "
      "centre at integer coordinates, u = column (right), v = row (down).");
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "gantrycal-truth/1";
  out << YAML::Key << "command" << YAML::Value << YAML::DoubleQuoted << truth.options.command_line;
  out << YAML::Key << "seed" << YAML::Value << truth.options.seed;
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "pixel_convention" << YAML::Value << "center_at_integer";

  const bool fixed_sensor = truth.options.eye_to_hand;
  if (fixed_sensor) {
    out << YAML::Key << "mounting" << YAML::Value << "eye_to_hand";
    out << YAML::Key << "views" << YAML::Value << truth.options.views;
  }
  out << YAML::Key << (fixed_sensor ? "base_T_sensor" : "tool_T_sensor") << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rotation" << YAML::Value;
  emitMatrix(out, truth.tool_R_sensor);
  out << YAML::Key << "translation" << YAML::Value;
  emitVector(out, truth.tool_t_sensor_mm);
  out << YAML::EndMap;
  out << YAML::Key << "base_R_tool" << YAML::Value;
  emitMatrix(out, truth.base_R_tool);
  out << YAML::Key << "gantry_matrix" << YAML::Value;
  emitMatrix(out, truth.gantry_matrix);

  const auto& in = truth.intrinsics;
  out << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << in.width_px;
  out << YAML::Key << "height" << YAML::Value << in.height_px;
  out << YAML::Key << "fx" << YAML::Value << in.fx_px;
  out << YAML::Key << "fy" << YAML::Value << in.fy_px;
  out << YAML::Key << "cx" << YAML::Value << in.cx_px;
  out << YAML::Key << "cy" << YAML::Value << in.cy_px;
  out << YAML::Key << "k1" << YAML::Value << in.k1;
  out << YAML::Key << "k2" << YAML::Value << in.k2;
  out << YAML::EndMap;

  const auto& b = truth.board;
  out << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "pattern" << YAML::Value << std::string(toString(b.pattern));
  out << YAML::Key << "rows" << YAML::Value << b.rows;
  out << YAML::Key << "cols" << YAML::Value << b.cols;
  out << YAML::Key << "spacing" << YAML::Value << b.spacing_mm;
  if (b.pattern == calib::Pattern::charuco) {
    out << YAML::Key << "squares_x" << YAML::Value << b.squares_x;
    out << YAML::Key << "squares_y" << YAML::Value << b.squares_y;
    out << YAML::Key << "square" << YAML::Value << b.square_mm;
    out << YAML::Key << "marker" << YAML::Value << b.marker_mm;
    out << YAML::Key << "dictionary" << YAML::Value << b.dictionary;
  }
  if (b.isCircles()) out << YAML::Key << "circle_diameter" << YAML::Value << truth.circle_diameter_mm;
  const SimulatorOptions& o = truth.options;
  out << YAML::Key << "print" << YAML::Value << std::string(calib::toString(o.print));
  out << YAML::Key << "thickness" << YAML::Value << o.board_thickness_mm;
  out << YAML::Key << "top_z" << YAML::Value << truth.board_top_z_mm;
  out << YAML::Key << "rotation_deg" << YAML::Value << o.board_rotation_deg;
  out << YAML::EndMap;
  out << YAML::Key << "table_z" << YAML::Value << o.table_z_mm;

  emitNoise(out, o);

  out << YAML::Key << "markers" << YAML::Value << YAML::BeginSeq;
  for (const auto& [marker, base] : truth.markers_base_mm) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "marker" << YAML::Value;
    emitMarker(out, marker);
    out << YAML::Key << "base" << YAML::Value;
    emitVector(out, base);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  emitCaptures(out, truth.captures);

  emitTouches(out, "contacts", truth.contacts);
  emitTouches(out, "checks", truth.checks);
  if (truth.c_axis) {
    out << YAML::Key << "c_axis" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "sensor" << YAML::Value << (truth.c_axis->sensor_after ? "after_c" : "before_c");
    out << YAML::Key << "direction" << YAML::Value;
    emitVector(out, truth.c_axis->direction);
    out << YAML::Key << "tcp_offset" << YAML::Value;
    emitVector(out, truth.c_axis->tcp_offset_mm);
    out << YAML::Key << "encoder_scale" << YAML::Value << truth.c_axis->encoder_scale;
    out << YAML::EndMap;
  }

  out << YAML::Key << "clutter" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : truth.clutter) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "shape" << YAML::Value << c.shape;
    out << YAML::Key << "center" << YAML::Value;
    emitVector(out, c.center_mm);
    out << YAML::Key << "size" << YAML::Value;
    emitVector(out, c.size_mm);
    out << YAML::Key << "height" << YAML::Value << c.height_mm;
    out << YAML::Key << "rotation_deg" << YAML::Value << c.rotation_deg;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot write " + file.string() + ": " + out.GetLastError());
  writeFileAtomically(file, std::string(out.c_str()) + "\n");
}

namespace {

/// Reads truth.yaml strictly (YamlReader: every error names the file, the line and the key;
/// unknown keys are refused).
class TruthReader {
 public:
  explicit TruthReader(const fs::path& file) : r_(YamlReader::throwing<TruthError>(file)) {}

  Truth read() const {
    const YAML::Node root = r_.loadFile();
    if (YamlReader::isEmpty(root) || !root.IsMap()) r_.failFile("expected a mapping with format: gantrycal-truth/1");
    const std::string format = r_.string(r_.required(root, "", "format"), "format");
    if (format != "gantrycal-truth/1") r_.fail(root["format"], "format", "is '" + format + "', expected gantrycal-truth/1");
    r_.expectKeys(root, "", {"format", "command", "seed", "units", "pixel_convention", "mounting", "views",
                             "tool_T_sensor", "base_T_sensor", "base_R_tool",
                             "gantry_matrix", "intrinsics", "board", "table_z", "noise", "markers", "captures",
                             "contacts", "checks", "clutter", "c_axis"});
    expectWord(root, "", "units", "mm");
    expectWord(root, "", "pixel_convention", "center_at_integer");

    Truth t;
    SimulatorOptions& o = t.options;
    o.command_line = r_.string(r_.required(root, "", "command"), "command");
    o.seed = r_.unsignedInteger(r_.required(root, "", "seed"), "seed");
    // eye_to_hand: the fixed sensor's base_T_sensor in the transform's fields (truth.h).
    if (const YAML::Node m = root["mounting"]) {
      const std::string mounting = r_.string(m, "mounting");
      if (mounting != "eye_to_hand" && mounting != "eye_in_hand") r_.fail(m, "mounting", "use eye_in_hand or eye_to_hand");
      o.eye_to_hand = mounting == "eye_to_hand";
    }
    if (const YAML::Node v = root["views"]) o.views = static_cast<int>(r_.unsignedInteger(v, "views"));
    const std::string key = o.eye_to_hand ? "base_T_sensor" : "tool_T_sensor";
    const YAML::Node pose = r_.required(root, "", key);
    r_.expectKeys(pose, key, {"rotation", "translation"});
    t.tool_R_sensor = r_.matrix3(r_.required(pose, key, "rotation"), key + ".rotation");
    t.tool_t_sensor_mm = r_.vector3(r_.required(pose, key, "translation"), key + ".translation", "mm");
    t.base_R_tool = r_.matrix3(r_.required(root, "", "base_R_tool"), "base_R_tool");
    t.gantry_matrix = r_.matrix3(r_.required(root, "", "gantry_matrix"), "gantry_matrix");
    t.intrinsics = intrinsics(r_.required(root, "", "intrinsics"));
    board(r_.required(root, "", "board"), t);
    o.table_z_mm = number(root, "", "table_z");
    noise(r_.required(root, "", "noise"), o);

    const YAML::Node markers = r_.required(root, "", "markers");
    r_.expectSequence(markers, "markers", "markers");
    for (std::size_t i = 0; i < markers.size(); ++i) {
      const std::string path = "markers[" + std::to_string(i) + "]";
      r_.expectKeys(markers[i], path, {"marker", "base"});
      t.markers_base_mm.emplace_back(marker(markers[i], path), vector3(markers[i], path, "base"));
    }
    const YAML::Node captures = r_.required(root, "", "captures");
    r_.expectSequence(captures, "captures", "captures");
    for (std::size_t i = 0; i < captures.size(); ++i) {
      t.captures.push_back(capture(captures[i], "captures[" + std::to_string(i) + "]"));
    }
    t.contacts = touches(root, "contacts");
    t.checks = touches(root, "checks");
    if (const YAML::Node c = root["c_axis"]) {
      r_.expectKeys(c, "c_axis", {"sensor", "direction", "tcp_offset", "encoder_scale"});
      const std::string sensor = r_.string(r_.required(c, "c_axis", "sensor"), "c_axis.sensor");
      if (sensor != "before_c" && sensor != "after_c") {
        r_.fail(c["sensor"], "c_axis.sensor", "expected before_c or after_c");
      }
      TruthCAxis axis;
      axis.sensor_after = sensor == "after_c";
      axis.direction = vector3(c, "c_axis", "direction");
      axis.tcp_offset_mm = vector3(c, "c_axis", "tcp_offset");
      axis.encoder_scale = number(c, "c_axis", "encoder_scale");
      t.c_axis = axis;
      // The options that made it, as far as the truth holds them.
      o.c_axis = true;
      o.c_offset_mm = axis.tcp_offset_mm;
      o.c_tilt_deg = Eigen::Vector2d(std::atan2(axis.direction.x(), axis.direction.z()),
                                     std::atan2(axis.direction.y(), axis.direction.z())) * 180.0 / 3.14159265358979323846;
      o.c_encoder_scale = axis.encoder_scale;
      o.c_angles_deg.clear();
      for (const TruthTouch& touch : t.contacts) {
        if (touch.marker == t.contacts.front().marker && touch.c_deg) o.c_angles_deg.push_back(*touch.c_deg);
      }
      o.c_sensor_after = axis.sensor_after;
      if (axis.sensor_after) {
        o.c_capture_angles_deg.clear();
        for (const TruthCapture& capture : t.captures) {
          if (!capture.c_deg || *capture.c_deg == 0.0) continue;
          if (std::find(o.c_capture_angles_deg.begin(), o.c_capture_angles_deg.end(), *capture.c_deg) ==
              o.c_capture_angles_deg.end()) {
            o.c_capture_angles_deg.push_back(*capture.c_deg);
          }
        }
      }
    }
    const YAML::Node clutter = r_.required(root, "", "clutter");
    r_.expectSequence(clutter, "clutter", "clutter objects");
    for (std::size_t i = 0; i < clutter.size(); ++i) {
      const std::string path = "clutter[" + std::to_string(i) + "]";
      r_.expectKeys(clutter[i], path, {"shape", "center", "size", "height", "rotation_deg"});
      TruthClutter c;
      c.shape = r_.string(r_.required(clutter[i], path, "shape"), path + ".shape");
      c.center_mm = r_.vector2(r_.required(clutter[i], path, "center"), path + ".center", "mm");
      c.size_mm = r_.vector2(r_.required(clutter[i], path, "size"), path + ".size", "mm");
      c.height_mm = number(clutter[i], path, "height");
      c.rotation_deg = number(clutter[i], path, "rotation_deg");
      t.clutter.push_back(c);
    }
    return t;
  }

 private:
  double number(const YAML::Node& map, const std::string& path, const std::string& key) const {
    return r_.number(r_.required(map, path, key), YamlReader::join(path, key));
  }
  int integer(const YAML::Node& map, const std::string& path, const std::string& key) const {
    return r_.integer(r_.required(map, path, key), YamlReader::join(path, key));
  }
  Eigen::Vector3d vector3(const YAML::Node& map, const std::string& path, const std::string& key) const {
    return r_.vector3(r_.required(map, path, key), YamlReader::join(path, key));
  }
  bool boolean(const YAML::Node& map, const std::string& path, const std::string& key) const {
    return r_.boolean(r_.required(map, path, key), YamlReader::join(path, key));
  }
  void expectWord(const YAML::Node& map, const std::string& path, const std::string& key, const std::string& word) const {
    const std::string full = YamlReader::join(path, key);
    if (r_.string(r_.required(map, path, key), full) != word) r_.fail(map[key], full, "expected " + word);
  }

  SensorIntrinsics intrinsics(const YAML::Node& n) const {
    r_.expectKeys(n, "intrinsics", {"width", "height", "fx", "fy", "cx", "cy", "k1", "k2"});
    SensorIntrinsics in;
    in.width_px = integer(n, "intrinsics", "width");
    in.height_px = integer(n, "intrinsics", "height");
    in.fx_px = number(n, "intrinsics", "fx");
    in.fy_px = number(n, "intrinsics", "fy");
    in.cx_px = number(n, "intrinsics", "cx");
    in.cy_px = number(n, "intrinsics", "cy");
    in.k1 = number(n, "intrinsics", "k1");
    in.k2 = number(n, "intrinsics", "k2");
    return in;
  }

  void board(const YAML::Node& b, Truth& t) const {
    r_.expectKeys(b, "board", {"pattern", "rows", "cols", "spacing", "squares_x", "squares_y", "square", "marker",
                               "dictionary", "circle_diameter", "print", "thickness", "top_z", "rotation_deg"});
    const auto pattern = calib::parsePattern(r_.string(r_.required(b, "board", "pattern"), "board.pattern"));
    if (!pattern) r_.fail(b["pattern"], "board.pattern", "unknown pattern; use " + calib::patternChoices());
    t.board.pattern = *pattern;
    t.board.rows = integer(b, "board", "rows");
    t.board.cols = integer(b, "board", "cols");
    t.board.spacing_mm = number(b, "board", "spacing");
    if (t.board.pattern == calib::Pattern::charuco) {
      t.board.squares_x = integer(b, "board", "squares_x");
      t.board.squares_y = integer(b, "board", "squares_y");
      t.board.square_mm = number(b, "board", "square");
      t.board.marker_mm = number(b, "board", "marker");
      t.board.dictionary = r_.string(r_.required(b, "board", "dictionary"), "board.dictionary");
    }
    if (b["circle_diameter"]) t.circle_diameter_mm = number(b, "board", "circle_diameter");
    const auto print = calib::parsePolarity(r_.string(r_.required(b, "board", "print"), "board.print"));
    if (!print || *print == calib::Polarity::automatic) {
      r_.fail(b["print"], "board.print", "expected dark_on_light or light_on_dark");
    }
    SimulatorOptions& o = t.options;
    o.board = t.board;
    o.circle_diameter_mm = t.circle_diameter_mm;
    o.print = *print;
    o.board_thickness_mm = number(b, "board", "thickness");
    t.board_top_z_mm = number(b, "board", "top_z");
    o.board_rotation_deg = number(b, "board", "rotation_deg");
  }

  /// The `noise:` mapping: every parameter the table records, and only those.
  void noise(const YAML::Node& n, SimulatorOptions& o) const {
    std::set<std::string> keys;
    for (const auto& p : simulatorParameters()) {
      if (p.record) keys.insert(p.record->key);
    }
    r_.expectKeys(n, "noise", keys);
    for (const auto& p : simulatorParameters()) {
      if (!p.record) continue;
      const NumberRecord<SimulatorOptions>& record = *p.record;
      const std::string key = "noise." + record.key;
      // Keys added after truth files were written read as the default when absent.
      if (record.optional && !n[record.key]) continue;
      const YAML::Node v = r_.required(n, "noise", record.key);
      if (record.size == 3) {
        const Eigen::Vector3d x = r_.vector3(v, key);
        record.set(o, {x.x(), x.y(), x.z()});
      } else if (record.size > 1) {
        const auto size = static_cast<std::size_t>(record.size);
        if (!v.IsSequence() || v.size() != size) {
          r_.fail(v, key, "expected a list of " + std::to_string(size) + " numbers, got " + YamlReader::describe(v));
        }
        std::vector<double> x;
        for (std::size_t i = 0; i < size; ++i) x.push_back(r_.number(v[i], key + "[" + std::to_string(i) + "]"));
        record.set(o, x);
      } else {
        record.set(o, {record.integer ? static_cast<double>(r_.integer(v, key)) : r_.number(v, key)});
      }
    }
  }

  calib::MarkerRef marker(const YAML::Node& map, const std::string& path) const {
    const std::string key = path + ".marker";
    const YAML::Node node = r_.required(map, path, "marker");
    calib::MarkerRef ref;
    if (node.IsSequence() && node.size() == 2) {
      ref.row = r_.integer(node[0], key);
      ref.col = r_.integer(node[1], key);
    } else if (node.IsScalar()) {
      ref.id = r_.integer(node, key);
    } else {
      r_.fail(node, key, "expected [row, col] or an integer id, got " + YamlReader::describe(node));
    }
    return ref;
  }

  TruthCapture capture(const YAML::Node& cn, const std::string& path) const {
    r_.expectKeys(cn, path, {"id", "robot_reported", "robot_true", "c_deg", "markers", "holes"});
    TruthCapture c;
    c.id = r_.string(r_.required(cn, path, "id"), path + ".id");
    c.robot_reported_mm = vector3(cn, path, "robot_reported");
    c.robot_true_mm = vector3(cn, path, "robot_true");
    if (cn["c_deg"]) c.c_deg = number(cn, path, "c_deg");
    const YAML::Node ms = r_.required(cn, path, "markers");
    r_.expectSequence(ms, path + ".markers", "markers");
    for (std::size_t j = 0; j < ms.size(); ++j) {
      const std::string mpath = path + ".markers[" + std::to_string(j) + "]";
      r_.expectKeys(ms[j], mpath, {"marker", "sensor", "uv", "in_image", "in_hole"});
      TruthMarkerView m;
      m.marker = marker(ms[j], mpath);
      m.sensor_mm = vector3(ms[j], mpath, "sensor");
      m.uv_px = r_.vector2(r_.required(ms[j], mpath, "uv"), mpath + ".uv", "px");
      m.in_image = boolean(ms[j], mpath, "in_image");
      m.in_hole = boolean(ms[j], mpath, "in_hole");
      c.markers.push_back(m);
    }
    // An empty list is written as `holes: []`, which is a sequence; a missing key is an error.
    const YAML::Node hs = r_.required(cn, path, "holes");
    r_.expectSequence(hs, path + ".holes", "holes");
    for (std::size_t j = 0; j < hs.size(); ++j) {
      const std::string hpath = path + ".holes[" + std::to_string(j) + "]";
      r_.expectKeys(hs[j], hpath, {"center", "radius", "on_marker"});
      TruthHole h;
      h.center_px = r_.vector2(r_.required(hs[j], hpath, "center"), hpath + ".center", "px");
      h.radius_px = number(hs[j], hpath, "radius");
      h.on_marker = boolean(hs[j], hpath, "on_marker");
      c.holes.push_back(h);
    }
    return c;
  }

  std::vector<TruthTouch> touches(const YAML::Node& root, const std::string& key) const {
    std::vector<TruthTouch> out;
    const YAML::Node list = r_.required(root, "", key);
    r_.expectSequence(list, key, "touched markers");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = key + "[" + std::to_string(i) + "]";
      r_.expectKeys(list[i], path, {"marker", "base_true", "base_reported", "noise", "offset", "c_deg"});
      TruthTouch t;
      t.marker = marker(list[i], path);
      t.base_true_mm = vector3(list[i], path, "base_true");
      t.base_reported_mm = vector3(list[i], path, "base_reported");
      t.noise_mm = vector3(list[i], path, "noise");
      t.offset_mm = vector3(list[i], path, "offset");
      if (list[i]["c_deg"]) t.c_deg = number(list[i], path, "c_deg");
      out.push_back(t);
    }
    return out;
  }

  YamlReader r_;
};

}  // namespace

Eigen::Vector3d TruthCAxis::tcpOffsetAt(double c_deg) const {
  // (1) of calib/c_axis/tool_axis.h with a = -tcp_offset: a (1 - cos) - (u x a) sin.
  const double angle = encoder_scale * c_deg * 3.14159265358979323846 / 180.0;
  const Eigen::Vector3d a = -tcp_offset_mm;
  return a * (1.0 - std::cos(angle)) - direction.cross(a) * std::sin(angle);
}

Eigen::Matrix3d TruthCAxis::turnAt(double c_deg) const {
  return Eigen::AngleAxisd(encoder_scale * c_deg * 3.14159265358979323846 / 180.0, direction).toRotationMatrix();
}

Truth loadTruth(const fs::path& source) {
  const fs::path file = fs::is_directory(source) ? source / "truth.yaml" : source;
  return TruthReader(file).read();
}

}  // namespace gantrycal::pipeline
