// truth.yaml (format gantrycal-truth/1): the ground truth of a simulated dataset.
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/truth.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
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

void emitMarker(YAML::Emitter& out, const MarkerRef& m) {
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
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

/// Reads the tree of one truth.yaml; every error names the file and the key.
class Reader {
 public:
  explicit Reader(fs::path file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw TruthError(file_.string() + ": '" + key + "': " + what);
  }

  YAML::Node get(const YAML::Node& map, const std::string& key, const std::string& path) const {
    if (!map.IsMap()) fail(path, "expected a mapping");
    YAML::Node node = map[key];
    if (!node) fail(path.empty() ? key : path + "." + key, "missing");
    return node;
  }

  template <typename T>
  T scalar(const YAML::Node& map, const std::string& key, const std::string& path) const {
    const YAML::Node node = get(map, key, path);
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      fail(path.empty() ? key : path + "." + key, "not a valid value");
    }
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vector(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != N) fail(key, "expected " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    try {
      for (int i = 0; i < N; ++i) v[i] = node[i].as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "expected numbers");
    }
    return v;
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vector(const YAML::Node& map, const std::string& key, const std::string& path) const {
    return vector<N>(get(map, key, path), path.empty() ? key : path + "." + key);
  }

  Eigen::Matrix3d matrix(const YAML::Node& map, const std::string& key, const std::string& path) const {
    const YAML::Node node = get(map, key, path);
    const std::string full = path.empty() ? key : path + "." + key;
    if (!node.IsSequence() || node.size() != 3) fail(full, "expected 3 rows of 3 numbers");
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r) m.row(r) = vector<3>(node[r], full).transpose();
    return m;
  }

  MarkerRef marker(const YAML::Node& map, const std::string& path) const {
    const YAML::Node node = get(map, "marker", path);
    MarkerRef ref;
    try {
      if (node.IsSequence() && node.size() == 2) {
        ref.row = node[0].as<int>();
        ref.col = node[1].as<int>();
      } else if (node.IsScalar()) {
        ref.id = node.as<int>();
      } else {
        fail(path + ".marker", "expected [row, col] or an integer id");
      }
    } catch (const YAML::Exception&) {
      fail(path + ".marker", "expected [row, col] or an integer id");
    }
    return ref;
  }

  std::vector<TruthTouch> touches(const YAML::Node& root, const std::string& key) const {
    std::vector<TruthTouch> out;
    const YAML::Node list = get(root, key, "");
    if (!list.IsSequence()) fail(key, "expected a list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = key + "[" + std::to_string(i) + "]";
      TruthTouch t;
      t.marker = marker(list[i], path);
      t.base_true_mm = vector<3>(list[i], "base_true", path);
      t.base_reported_mm = vector<3>(list[i], "base_reported", path);
      t.noise_mm = vector<3>(list[i], "noise", path);
      t.offset_mm = vector<3>(list[i], "offset", path);
      out.push_back(t);
    }
    return out;
  }

 private:
  fs::path file_;
};

}  // namespace

void saveTruth(const Truth& truth, const fs::path& file) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::Comment(
      "Ground truth of a simulated gantrycal dataset (docs/simulator.md). Units mm. Pixel (u, v) "
      "centre at integer coordinates, u = column (right), v = row (down).");
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "gantrycal-truth/1";
  out << YAML::Key << "command" << YAML::Value << YAML::DoubleQuoted << truth.command;
  out << YAML::Key << "seed" << YAML::Value << truth.seed;
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "pixel_convention" << YAML::Value << "center_at_integer";

  out << YAML::Key << "tool_T_sensor" << YAML::Value << YAML::BeginMap;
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
  if (b.pattern == Pattern::charuco) {
    out << YAML::Key << "squares_x" << YAML::Value << b.squares_x;
    out << YAML::Key << "squares_y" << YAML::Value << b.squares_y;
    out << YAML::Key << "square" << YAML::Value << b.square_mm;
    out << YAML::Key << "marker" << YAML::Value << b.marker_mm;
    out << YAML::Key << "dictionary" << YAML::Value << b.dictionary;
  }
  if (b.pattern == Pattern::circles || b.pattern == Pattern::asymmetric_circles) {
    out << YAML::Key << "circle_diameter" << YAML::Value << truth.circle_diameter_mm;
  }
  out << YAML::Key << "print" << YAML::Value << truth.print;
  out << YAML::Key << "thickness" << YAML::Value << truth.board_thickness_mm;
  out << YAML::Key << "top_z" << YAML::Value << truth.board_top_z_mm;
  out << YAML::Key << "rotation_deg" << YAML::Value << truth.board_rotation_deg;
  out << YAML::EndMap;
  out << YAML::Key << "table_z" << YAML::Value << truth.table_z_mm;

  const auto& n = truth.noise;
  out << YAML::Key << "noise" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "depth_noise_mm" << YAML::Value << n.depth_noise_mm;
  out << YAML::Key << "dark_depth_noise_factor" << YAML::Value << n.dark_depth_noise_factor;
  out << YAML::Key << "dropout_fraction" << YAML::Value << n.dropout_fraction;
  out << YAML::Key << "dark_dropout_fraction" << YAML::Value << n.dark_dropout_fraction;
  out << YAML::Key << "holes_per_capture" << YAML::Value << n.holes_per_capture;
  out << YAML::Key << "holes_on_markers_per_capture" << YAML::Value << n.holes_on_markers_per_capture;
  out << YAML::Key << "hole_radius_px" << YAML::Value << n.hole_radius_px;
  out << YAML::Key << "flying_pixel_fraction" << YAML::Value << n.flying_pixel_fraction;
  out << YAML::Key << "image_noise_dn" << YAML::Value << n.image_noise_dn;
  out << YAML::Key << "blur_sigma_px" << YAML::Value << n.blur_sigma_px;
  out << YAML::Key << "vignetting" << YAML::Value << n.vignetting;
  out << YAML::Key << "supersample" << YAML::Value << n.supersample;
  out << YAML::Key << "robot_noise_mm" << YAML::Value << n.robot_noise_mm;
  out << YAML::Key << "contact_noise_mm" << YAML::Value << n.contact_noise_mm;
  out << YAML::Key << "gantry_scale_error_ppm" << YAML::Value;
  emitVector(out, n.gantry_scale_error_ppm);
  out << YAML::Key << "gantry_nonorthogonality_deg" << YAML::Value;
  emitVector(out, n.gantry_nonorthogonality_deg);
  out << YAML::EndMap;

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

  out << YAML::Key << "captures" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : truth.captures) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id;
    out << YAML::Key << "robot_reported" << YAML::Value;
    emitVector(out, c.robot_reported_mm);
    out << YAML::Key << "robot_true" << YAML::Value;
    emitVector(out, c.robot_true_mm);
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

  emitTouches(out, "contacts", truth.contacts);
  emitTouches(out, "checks", truth.checks);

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

Truth loadTruth(const fs::path& source) {
  const fs::path file = fs::is_directory(source) ? source / "truth.yaml" : source;
  YAML::Node root;
  try {
    root = YAML::Load(readFile(file));
  } catch (const YAML::Exception& e) {
    throw TruthError(file.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  } catch (const std::runtime_error& e) {
    throw TruthError(e.what());
  }
  const Reader r(file);
  if (!root.IsMap()) r.fail("format", "expected a mapping with format: gantrycal-truth/1");
  const auto format = r.scalar<std::string>(root, "format", "");
  if (format != "gantrycal-truth/1") r.fail("format", "is '" + format + "', expected gantrycal-truth/1");

  Truth t;
  t.command = r.scalar<std::string>(root, "command", "");
  t.seed = r.scalar<std::uint64_t>(root, "seed", "");
  const YAML::Node pose = r.get(root, "tool_T_sensor", "");
  t.tool_R_sensor = r.matrix(pose, "rotation", "tool_T_sensor");
  t.tool_t_sensor_mm = r.vector<3>(pose, "translation", "tool_T_sensor");
  t.base_R_tool = r.matrix(root, "base_R_tool", "");
  t.gantry_matrix = r.matrix(root, "gantry_matrix", "");

  const YAML::Node in = r.get(root, "intrinsics", "");
  t.intrinsics.width_px = r.scalar<int>(in, "width", "intrinsics");
  t.intrinsics.height_px = r.scalar<int>(in, "height", "intrinsics");
  t.intrinsics.fx_px = r.scalar<double>(in, "fx", "intrinsics");
  t.intrinsics.fy_px = r.scalar<double>(in, "fy", "intrinsics");
  t.intrinsics.cx_px = r.scalar<double>(in, "cx", "intrinsics");
  t.intrinsics.cy_px = r.scalar<double>(in, "cy", "intrinsics");
  t.intrinsics.k1 = r.scalar<double>(in, "k1", "intrinsics");
  t.intrinsics.k2 = r.scalar<double>(in, "k2", "intrinsics");

  const YAML::Node b = r.get(root, "board", "");
  const auto pattern = parsePattern(r.scalar<std::string>(b, "pattern", "board"));
  if (!pattern) r.fail("board.pattern", "unknown pattern");
  t.board.pattern = *pattern;
  t.board.rows = r.scalar<int>(b, "rows", "board");
  t.board.cols = r.scalar<int>(b, "cols", "board");
  t.board.spacing_mm = r.scalar<double>(b, "spacing", "board");
  if (t.board.pattern == Pattern::charuco) {
    t.board.squares_x = r.scalar<int>(b, "squares_x", "board");
    t.board.squares_y = r.scalar<int>(b, "squares_y", "board");
    t.board.square_mm = r.scalar<double>(b, "square", "board");
    t.board.marker_mm = r.scalar<double>(b, "marker", "board");
    t.board.dictionary = r.scalar<std::string>(b, "dictionary", "board");
  }
  if (b["circle_diameter"]) t.circle_diameter_mm = r.scalar<double>(b, "circle_diameter", "board");
  t.print = r.scalar<std::string>(b, "print", "board");
  t.board_thickness_mm = r.scalar<double>(b, "thickness", "board");
  t.board_top_z_mm = r.scalar<double>(b, "top_z", "board");
  t.board_rotation_deg = r.scalar<double>(b, "rotation_deg", "board");
  t.table_z_mm = r.scalar<double>(root, "table_z", "");

  const YAML::Node n = r.get(root, "noise", "");
  t.noise.depth_noise_mm = r.scalar<double>(n, "depth_noise_mm", "noise");
  t.noise.dark_depth_noise_factor = r.scalar<double>(n, "dark_depth_noise_factor", "noise");
  t.noise.dropout_fraction = r.scalar<double>(n, "dropout_fraction", "noise");
  t.noise.dark_dropout_fraction = r.scalar<double>(n, "dark_dropout_fraction", "noise");
  t.noise.holes_per_capture = r.scalar<int>(n, "holes_per_capture", "noise");
  t.noise.holes_on_markers_per_capture = r.scalar<int>(n, "holes_on_markers_per_capture", "noise");
  t.noise.hole_radius_px = r.scalar<double>(n, "hole_radius_px", "noise");
  t.noise.flying_pixel_fraction = r.scalar<double>(n, "flying_pixel_fraction", "noise");
  t.noise.image_noise_dn = r.scalar<double>(n, "image_noise_dn", "noise");
  t.noise.blur_sigma_px = r.scalar<double>(n, "blur_sigma_px", "noise");
  t.noise.vignetting = r.scalar<double>(n, "vignetting", "noise");
  t.noise.supersample = r.scalar<int>(n, "supersample", "noise");
  t.noise.robot_noise_mm = r.scalar<double>(n, "robot_noise_mm", "noise");
  t.noise.contact_noise_mm = r.scalar<double>(n, "contact_noise_mm", "noise");
  t.noise.gantry_scale_error_ppm = r.vector<3>(n, "gantry_scale_error_ppm", "noise");
  t.noise.gantry_nonorthogonality_deg = r.vector<3>(n, "gantry_nonorthogonality_deg", "noise");

  const YAML::Node markers = r.get(root, "markers", "");
  if (!markers.IsSequence()) r.fail("markers", "expected a list");
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const std::string path = "markers[" + std::to_string(i) + "]";
    t.markers_base_mm.emplace_back(r.marker(markers[i], path), r.vector<3>(markers[i], "base", path));
  }

  const YAML::Node captures = r.get(root, "captures", "");
  if (!captures.IsSequence()) r.fail("captures", "expected a list");
  for (std::size_t i = 0; i < captures.size(); ++i) {
    const YAML::Node& cn = captures[i];
    const std::string path = "captures[" + std::to_string(i) + "]";
    TruthCapture c;
    c.id = r.scalar<std::string>(cn, "id", path);
    c.robot_reported_mm = r.vector<3>(cn, "robot_reported", path);
    c.robot_true_mm = r.vector<3>(cn, "robot_true", path);
    const YAML::Node ms = r.get(cn, "markers", path);
    if (!ms.IsSequence()) r.fail(path + ".markers", "expected a list");
    for (std::size_t j = 0; j < ms.size(); ++j) {
      const std::string mpath = path + ".markers[" + std::to_string(j) + "]";
      TruthMarkerView m;
      m.marker = r.marker(ms[j], mpath);
      m.sensor_mm = r.vector<3>(ms[j], "sensor", mpath);
      m.uv_px = r.vector<2>(ms[j], "uv", mpath);
      m.in_image = r.scalar<bool>(ms[j], "in_image", mpath);
      m.in_hole = r.scalar<bool>(ms[j], "in_hole", mpath);
      c.markers.push_back(m);
    }
    const YAML::Node hs = r.get(cn, "holes", path);
    if (!hs.IsSequence()) r.fail(path + ".holes", "expected a list");
    for (std::size_t j = 0; j < hs.size(); ++j) {
      const std::string hpath = path + ".holes[" + std::to_string(j) + "]";
      TruthHole h;
      h.center_px = r.vector<2>(hs[j], "center", hpath);
      h.radius_px = r.scalar<double>(hs[j], "radius", hpath);
      h.on_marker = r.scalar<bool>(hs[j], "on_marker", hpath);
      c.holes.push_back(h);
    }
    t.captures.push_back(std::move(c));
  }
  t.contacts = r.touches(root, "contacts");
  t.checks = r.touches(root, "checks");

  const YAML::Node clutter = r.get(root, "clutter", "");
  if (!clutter.IsSequence()) r.fail("clutter", "expected a list");
  for (std::size_t i = 0; i < clutter.size(); ++i) {
    const std::string path = "clutter[" + std::to_string(i) + "]";
    TruthClutter c;
    c.shape = r.scalar<std::string>(clutter[i], "shape", path);
    c.center_mm = r.vector<2>(clutter[i], "center", path);
    c.size_mm = r.vector<2>(clutter[i], "size", path);
    c.height_mm = r.scalar<double>(clutter[i], "height", path);
    c.rotation_deg = r.scalar<double>(clutter[i], "rotation_deg", path);
    t.clutter.push_back(c);
  }
  return t;
}

}  // namespace gantrycal::pipeline
