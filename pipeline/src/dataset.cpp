// Reader and writer of dataset.yaml, format gantrycal-dataset/1 (docs/dataset-format.md).
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

std::string_view toString(Pattern pattern) {
  switch (pattern) {
    case Pattern::chessboard: return "chessboard";
    case Pattern::circles: return "circles";
    case Pattern::asymmetric_circles: return "asymmetric_circles";
    case Pattern::charuco: return "charuco";
  }
  return "?";
}

std::optional<Pattern> parsePattern(std::string_view text) {
  if (text == "chessboard") return Pattern::chessboard;
  if (text == "circles") return Pattern::circles;
  if (text == "asymmetric_circles") return Pattern::asymmetric_circles;
  if (text == "charuco") return Pattern::charuco;
  return std::nullopt;
}

std::string MarkerRef::toString() const {
  if (isId()) return std::to_string(id);
  return "[" + std::to_string(row) + ", " + std::to_string(col) + "]";
}

MarkerRef MarkerRef::fromIndex(const Board& board, int index) {
  MarkerRef ref;
  if (board.pattern == Pattern::charuco) {
    ref.id = index;
  } else {
    ref.row = index / board.cols;
    ref.col = index % board.cols;
  }
  return ref;
}

namespace {

/// Strict reader over a yaml-cpp tree: every error names file, line and the key's path.
class Reader {
 public:
  explicit Reader(fs::path file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& what) const {
    std::ostringstream msg;
    msg << file_.string();
    if (at.IsDefined() && at.Mark().line >= 0) msg << ":" << at.Mark().line + 1;
    msg << ": ";
    if (!key.empty()) msg << "'" << key << "': ";
    msg << what;
    throw DatasetError(msg.str());
  }

  /// Checks that `map` is a mapping whose keys are all in `allowed`, each once.
  void expectKeys(const YAML::Node& map, const std::string& path, const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, path, "expected a mapping (key: value lines), got " + describe(map));
    std::set<std::string> seen;
    for (const auto& kv : map) {
      if (!kv.first.IsScalar()) fail(kv.first, path, "keys must be plain words");
      const std::string key = kv.first.Scalar();
      const std::string full = path.empty() ? key : path + "." + key;
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, full, "unknown key; the keys allowed here are: " + list);
      }
      if (!seen.insert(key).second) fail(kv.first, full, "given twice; keep one");
    }
  }

  YAML::Node required(const YAML::Node& map, const std::string& path, const std::string& key) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) {
      fail(map, join(path, key), "missing; this key is required (see docs/dataset-format.md)");
    }
    return node;
  }

  std::string string(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "expected a text value, got " + describe(node));
    return node.Scalar();
  }

  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "expected a number, got " + describe(node));
    double value = 0;
    if (!YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
      fail(node, key, "expected a finite number, got '" + node.Scalar() + "'");
    }
    return value;
  }

  int integer(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "expected a whole number, got " + describe(node));
    long long value = 0;
    if (!YAML::convert<long long>::decode(node, value) || value < -1000000000LL || value > 1000000000LL) {
      fail(node, key, "expected a whole number, got '" + node.Scalar() + "'");
    }
    return static_cast<int>(value);
  }

  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 3) {
      fail(node, key, "expected a list of 3 numbers [x, y, z] in mm, got " + describe(node));
    }
    return {number(node[0], key + "[0]"), number(node[1], key + "[1]"), number(node[2], key + "[2]")};
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  static std::string describe(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Null: return "nothing";
      case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
      case YAML::NodeType::Sequence: return "a list of " + std::to_string(node.size());
      case YAML::NodeType::Map: return "a mapping";
      default: return "nothing";
    }
  }

  const fs::path& file() const { return file_; }

 private:
  fs::path file_;
};

fs::path resolve(const fs::path& file, const std::string& value) {
  const fs::path p(value);
  if (p.is_absolute()) return p;
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  return (dir / p).lexically_normal();
}

Board readBoard(const Reader& r, const YAML::Node& node) {
  r.expectKeys(node, "board", {"pattern", "rows", "cols", "spacing", "squares_x", "squares_y", "square",
                               "marker", "dictionary"});
  Board board;
  const YAML::Node pattern_node = r.required(node, "board", "pattern");
  const std::string pattern = r.string(pattern_node, "board.pattern");
  const auto parsed = parsePattern(pattern);
  if (!parsed) {
    r.fail(pattern_node, "board.pattern",
           "unknown pattern '" + pattern + "'; use chessboard, circles, asymmetric_circles or charuco");
  }
  board.pattern = *parsed;

  auto positive_int = [&](const std::string& key) {
    const YAML::Node n = r.required(node, "board", key);
    const int v = r.integer(n, "board." + key);
    if (v < 2) r.fail(n, "board." + key, "must be at least 2, got " + std::to_string(v));
    return v;
  };
  auto positive_number = [&](const std::string& key) {
    const YAML::Node n = r.required(node, "board", key);
    const double v = r.number(n, "board." + key);
    if (v <= 0) r.fail(n, "board." + key, "must be a positive length in mm");
    return v;
  };

  if (board.pattern == Pattern::charuco) {
    board.squares_x = positive_int("squares_x");
    board.squares_y = positive_int("squares_y");
    board.square_mm = positive_number("square");
    board.marker_mm = positive_number("marker");
    if (board.marker_mm >= board.square_mm) {
      r.fail(node["marker"], "board.marker", "the ArUco marker must be smaller than the square");
    }
    board.dictionary = r.string(r.required(node, "board", "dictionary"), "board.dictionary");
    board.cols = board.squares_x - 1;
    board.rows = board.squares_y - 1;
    board.spacing_mm = board.square_mm;
    // rows / cols / spacing are implied; when given they must agree.
    if (node["rows"] && r.integer(node["rows"], "board.rows") != board.rows) {
      r.fail(node["rows"], "board.rows", "a ChArUco board of squares_y " + std::to_string(board.squares_y) +
                                             " has " + std::to_string(board.rows) + " rows of inner corners");
    }
    if (node["cols"] && r.integer(node["cols"], "board.cols") != board.cols) {
      r.fail(node["cols"], "board.cols", "a ChArUco board of squares_x " + std::to_string(board.squares_x) +
                                             " has " + std::to_string(board.cols) + " columns of inner corners");
    }
    if (node["spacing"] && std::abs(r.number(node["spacing"], "board.spacing") - board.square_mm) > 1e-9) {
      r.fail(node["spacing"], "board.spacing", "for ChArUco the spacing is the square size; leave it out");
    }
  } else {
    for (const char* key : {"squares_x", "squares_y", "square", "marker", "dictionary"}) {
      if (node[key]) r.fail(node[key], std::string("board.") + key, "only for pattern: charuco; remove it");
    }
    board.rows = positive_int("rows");
    board.cols = positive_int("cols");
    board.spacing_mm = positive_number("spacing");
  }
  return board;
}

MarkerRef readMarker(const Reader& r, const YAML::Node& node, const std::string& key, const Board& board) {
  MarkerRef ref;
  if (board.pattern == Pattern::charuco) {
    if (!node.IsScalar()) r.fail(node, key, "a ChArUco marker is its corner id (a whole number), got " + Reader::describe(node));
    ref.id = r.integer(node, key);
    if (ref.id < 0 || ref.id >= board.markerCount()) {
      r.fail(node, key, "corner id " + std::to_string(ref.id) + " is not on the board (ids 0 to " +
                            std::to_string(board.markerCount() - 1) + ")");
    }
    return ref;
  }
  if (!node.IsSequence() || node.size() != 2) {
    r.fail(node, key, "expected [row, col], got " + Reader::describe(node));
  }
  ref.row = r.integer(node[0], key + "[0]");
  ref.col = r.integer(node[1], key + "[1]");
  if (ref.row < 0 || ref.row >= board.rows || ref.col < 0 || ref.col >= board.cols) {
    r.fail(node, key, "marker " + ref.toString() + " is outside the " + std::to_string(board.rows) + " x " +
                          std::to_string(board.cols) + " grid (rows 0 to " + std::to_string(board.rows - 1) +
                          ", cols 0 to " + std::to_string(board.cols - 1) + ")");
  }
  return ref;
}

std::vector<TouchedMarker> readTouched(const Reader& r, const YAML::Node& list, const std::string& key,
                                       const Board& board) {
  if (!list.IsSequence()) r.fail(list, key, "expected a list of '- marker: ..., base: [x, y, z]' entries");
  std::vector<TouchedMarker> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = key + "[" + std::to_string(i) + "]";
    const YAML::Node entry = list[i];
    r.expectKeys(entry, path, {"marker", "base"});
    TouchedMarker t;
    t.line = entry.Mark().line + 1;
    t.marker = readMarker(r, r.required(entry, path, "marker"), path + ".marker", board);
    t.base_mm = r.vector3(r.required(entry, path, "base"), path + ".base");
    out.push_back(t);
  }
  return out;
}

/// Where a marker lies on the board (mm, board frame: x along the columns, y along the rows).
/// Asymmetric circles: the staggered rows' half-spacing shift is taken as +x (the distance check
/// below tolerates the difference).
Eigen::Vector2d boardPositionMm(const Board& board, const MarkerRef& m) {
  if (board.pattern == Pattern::charuco) {
    const int cols = std::max(board.squares_x - 1, 1);
    return {(m.id % cols) * board.square_mm, (m.id / cols) * board.square_mm};
  }
  if (board.pattern == Pattern::asymmetric_circles) {
    return {(m.col + 0.5 * (m.row % 2)) * board.spacing_mm, m.row * 0.5 * board.spacing_mm};
  }
  return {m.col * board.spacing_mm, m.row * board.spacing_mm};
}

/// The board is fixed and the tool only translates, so two touched markers' base positions lie
/// exactly as far apart as the markers on the board. Positions written in metres in a millimetre
/// dataset are 1000 times too close: said here, with what to do, instead of as a disagreement
/// between contacts after the whole run. Compares the pair of touched markers farthest apart on
/// the board (at least 2 spacings).
void checkTouchedUnits(const Reader& r, const YAML::Node& list, const std::string& key,
                       const std::vector<TouchedMarker>& touched, const Board& board) {
  double best = 0.0;
  std::size_t a = 0, b = 0;
  for (std::size_t i = 0; i < touched.size(); ++i) {
    for (std::size_t j = i + 1; j < touched.size(); ++j) {
      const double d = (boardPositionMm(board, touched[i].marker) - boardPositionMm(board, touched[j].marker)).norm();
      if (d > best) {
        best = d;
        a = i;
        b = j;
      }
    }
  }
  if (!(best >= 2.0 * board.spacing_mm)) return;
  const double touched_mm = (touched[a].base_mm - touched[b].base_mm).norm();
  const double ratio = touched_mm / best;
  if (ratio < 0.0003 || ratio > 0.003) return;
  std::ostringstream msg;
  msg.precision(4);
  msg << key << "[" << a << "] (marker " << touched[a].marker.toString() << ") and " << key << "[" << b
      << "] (marker " << touched[b].marker.toString() << ") lie " << touched_mm
      << " mm apart as written, but the markers are " << best << " mm apart on the board: the " << key
      << " look like metres; give every 'base' in mm (multiply by 1000)";
  r.fail(list, key, msg.str());
}

}  // namespace

Dataset parseDataset(const std::string& yaml_text, const fs::path& file) {
  const Reader r(file);
  YAML::Node loaded;
  try {
    loaded = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << file.string() << ":" << e.mark.line + 1 << ": not valid YAML: " << e.msg
        << "; check the brackets, quotes, colons and indentation on this line and the lines above it";
    throw DatasetError(msg.str());
  }
  const YAML::Node root = loaded;  // const: a look-up of a missing key must not insert it
  if (!root.IsDefined() || root.IsNull()) {
    throw DatasetError(file.string() + ": the file is empty; see docs/dataset-format.md for what it holds");
  }
  r.expectKeys(root, "", {"format", "units", "mounting", "sensor", "board", "tool_rotation", "captures",
                          "contacts", "checks"});
  Dataset ds;
  ds.file = file;

  const YAML::Node format = r.required(root, "", "format");
  if (r.string(format, "format") != "gantrycal-dataset/1") {
    r.fail(format, "format", "expected 'gantrycal-dataset/1', got '" + format.Scalar() + "'");
  }
  if (const YAML::Node units = root["units"]) {
    if (r.string(units, "units") != "mm") r.fail(units, "units", "only 'mm' is supported in version 1");
  }
  if (const YAML::Node mounting = root["mounting"]) {
    if (r.string(mounting, "mounting") != "eye_in_hand") {
      r.fail(mounting, "mounting", "only 'eye_in_hand' (sensor on the gantry head) is supported");
    }
  }
  ds.cloud_units = CloudUnits::automatic;
  if (const YAML::Node sensor = root["sensor"]) {
    r.expectKeys(sensor, "sensor", {"cloud_units"});
    if (const YAML::Node cu = sensor["cloud_units"]) {
      const auto units = parseCloudUnits(r.string(cu, "sensor.cloud_units"));
      if (!units) r.fail(cu, "sensor.cloud_units", "use mm, m or auto, got '" + cu.Scalar() + "'");
      ds.cloud_units = *units;
    }
  }
  ds.board = readBoard(r, r.required(root, "", "board"));

  if (const YAML::Node rot = root["tool_rotation"]) {
    if (!rot.IsSequence() || rot.size() != 3) r.fail(rot, "tool_rotation", "expected 3 rows of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      const YAML::Node row = rot[i];
      const std::string key = "tool_rotation[" + std::to_string(i) + "]";
      if (!row.IsSequence() || row.size() != 3) r.fail(row, key, "expected a row of 3 numbers");
      for (int j = 0; j < 3; ++j) ds.base_R_tool(i, j) = r.number(row[j], key + "[" + std::to_string(j) + "]");
    }
    const double orth = (ds.base_R_tool.transpose() * ds.base_R_tool - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-6 || ds.base_R_tool.determinant() < 0) {
      r.fail(rot, "tool_rotation", "not a rotation matrix (orthonormal, determinant +1); give base_R_tool to 7 digits");
    }
  }

  const YAML::Node captures = r.required(root, "", "captures");
  if (!captures.IsSequence()) r.fail(captures, "captures", "expected a list of captures");
  std::map<std::string, int> ids;
  for (std::size_t i = 0; i < captures.size(); ++i) {
    const std::string path = "captures[" + std::to_string(i) + "]";
    const YAML::Node entry = captures[i];
    r.expectKeys(entry, path, {"id", "cloud", "image", "robot"});
    CaptureSpec c;
    c.line = entry.Mark().line + 1;
    const YAML::Node id = r.required(entry, path, "id");
    c.id = r.string(id, path + ".id");
    if (c.id.empty()) r.fail(id, path + ".id", "must not be empty");
    if (auto [it, inserted] = ids.emplace(c.id, c.line); !inserted) {
      r.fail(id, path + ".id", "capture id '" + c.id + "' is used twice (also at line " +
                                   std::to_string(it->second) + "); ids must be unique");
    }
    c.cloud = resolve(file, r.string(r.required(entry, path, "cloud"), path + ".cloud"));
    if (const YAML::Node image = entry["image"]; image && !image.IsNull()) {
      c.image = resolve(file, r.string(image, path + ".image"));
    }
    c.robot_mm = r.vector3(r.required(entry, path, "robot"), path + ".robot");
    ds.captures.push_back(c);
  }
  if (ds.captures.size() < 3) {
    r.fail(captures, "captures",
           "has " + std::to_string(ds.captures.size()) +
               "; at least 3 are needed: a reference and 2 moves in different directions");
  }

  ds.contacts = readTouched(r, r.required(root, "", "contacts"), "contacts", ds.board);
  if (ds.contacts.empty()) {
    r.fail(root["contacts"], "contacts", "is empty; touch at least one marker with the TCP and list it here");
  }
  checkTouchedUnits(r, root["contacts"], "contacts", ds.contacts, ds.board);
  if (const YAML::Node checks = root["checks"]; checks && !checks.IsNull()) {
    ds.checks = readTouched(r, checks, "checks", ds.board);
    checkTouchedUnits(r, checks, "checks", ds.checks, ds.board);
  }
  return ds;
}

Dataset loadDataset(const fs::path& path) {
  fs::path file = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) file = path / "dataset.yaml";
  if (!fs::exists(file, ec)) {
    if (fs::is_directory(path, ec)) {
      throw DatasetError(path.string() + ": no dataset.yaml in this folder; give the dataset's folder or its dataset.yaml");
    }
    throw DatasetError(file.string() + ": not found; give the dataset's folder or its dataset.yaml");
  }
  std::string text;
  try {
    text = readFile(file);
  } catch (const std::runtime_error& e) {
    throw DatasetError(e.what());
  }
  return parseDataset(text, file);
}

namespace {

void emitVector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

void emitMarker(YAML::Emitter& out, const MarkerRef& m) {
  if (m.isId()) {
    out << m.id;
  } else {
    out << YAML::Flow << YAML::BeginSeq << m.row << m.col << YAML::EndSeq;
  }
}

std::string relativeTo(const fs::path& p, const fs::path& dir) {
  const fs::path abs = fs::absolute(p).lexically_normal();
  const fs::path base = fs::absolute(dir).lexically_normal();
  const fs::path rel = abs.lexically_relative(base);
  if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
  return abs.generic_string();
}

void emitTouched(YAML::Emitter& out, const char* key, const std::vector<TouchedMarker>& list) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const auto& t : list) {
    out << YAML::BeginMap << YAML::Key << "marker" << YAML::Value;
    emitMarker(out, t.marker);
    out << YAML::Key << "base" << YAML::Value;
    emitVector(out, t.base_mm);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

}  // namespace

void saveDataset(const Dataset& ds, const fs::path& file) {
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "gantrycal-dataset/1";
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "mounting" << YAML::Value << "eye_in_hand";
  out << YAML::Key << "sensor" << YAML::Value << YAML::BeginMap << YAML::Key << "cloud_units" << YAML::Value
      << std::string(toString(ds.cloud_units)) << YAML::EndMap;
  out << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "pattern" << YAML::Value << std::string(toString(ds.board.pattern));
  if (ds.board.pattern == Pattern::charuco) {
    out << YAML::Key << "squares_x" << YAML::Value << ds.board.squares_x;
    out << YAML::Key << "squares_y" << YAML::Value << ds.board.squares_y;
    out << YAML::Key << "square" << YAML::Value << ds.board.square_mm;
    out << YAML::Key << "marker" << YAML::Value << ds.board.marker_mm;
    out << YAML::Key << "dictionary" << YAML::Value << ds.board.dictionary;
  } else {
    out << YAML::Key << "rows" << YAML::Value << ds.board.rows;
    out << YAML::Key << "cols" << YAML::Value << ds.board.cols;
    out << YAML::Key << "spacing" << YAML::Value << ds.board.spacing_mm;
  }
  out << YAML::EndMap;
  if (!ds.base_R_tool.isIdentity(0.0)) {
    out << YAML::Key << "tool_rotation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) {
      out << YAML::Flow << YAML::BeginSeq << ds.base_R_tool(i, 0) << ds.base_R_tool(i, 1) << ds.base_R_tool(i, 2)
          << YAML::EndSeq;
    }
    out << YAML::EndSeq;
  }
  out << YAML::Key << "captures" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : ds.captures) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id;
    out << YAML::Key << "cloud" << YAML::Value << relativeTo(c.cloud, dir);
    if (c.image) out << YAML::Key << "image" << YAML::Value << relativeTo(*c.image, dir);
    out << YAML::Key << "robot" << YAML::Value;
    emitVector(out, c.robot_mm);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  emitTouched(out, "contacts", ds.contacts);
  if (!ds.checks.empty()) emitTouched(out, "checks", ds.checks);
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot write " + file.string() + ": " + out.GetLastError());
  writeFileAtomically(file, std::string(out.c_str()) + "\n");
}

}  // namespace gantrycal::pipeline
