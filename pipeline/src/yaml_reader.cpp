// The strict YAML reading layer shared by every reader of a gantrycal file (yaml_reader.h).
#include "yaml_reader.h"

#include <gantrycal/pipeline/file_io.h>

#include <cmath>
#include <sstream>
#include <string_view>
#include <algorithm>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

YamlReader::YamlReader(fs::path file, Raise raise_fn, std::string missing_hint)
    : file_(std::move(file)), raise_(raise_fn), missing_hint_(std::move(missing_hint)) {}

namespace {

/// The line (1-based) of the `---` or `...` after which a second YAML document has content, or 0.
/// A text scan: yaml-cpp 0.7's LoadAll does not return on some inputs (found by the fuzzer).
/// Document markers cannot sit inside a scalar at column 0 (YAML 1.2, sec. 9.1.1), so the scan
/// cannot be fooled by a value.
int secondDocumentLine(const std::string& text) {
  bool content = false;
  int line = 0, ended = 0;  // ended: the line of the marker that ended the first document
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view l(text.data() + at, end - at);
    ++line;
    at = end + 1;
    const auto marker = [&](std::string_view m) {
      return l.substr(0, 3) == m && (l.size() == 3 || l[3] == ' ' || l[3] == '\t' || l[3] == '\r');
    };
    const std::size_t first = l.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || l[first] == '#') continue;  // blank or a comment
    if (marker("---") || marker("...")) {
      if (content && !ended) ended = line;
      continue;
    }
    if (ended) return ended;  // content in a second document (an empty one is harmless)
    if (!content && l[0] == '%') continue;  // a directive before the document
    content = true;
  }
  return 0;
}

}  // namespace

YAML::Node YamlReader::load(const std::string& text) const {
  if (const int second = secondDocumentLine(text)) {
    raise(file_.string() + ":" + std::to_string(second) +
          ": a second YAML document starts here; gantrycal reads one document per file, so everything from this "
          "line on would be ignored: remove the '---' (or '...') line, or put the second document in a file of its own");
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << file_.string();
    if (e.mark.line >= 0) msg << ":" << e.mark.line + 1;
    msg << ": not valid YAML: " << e.msg
        << "; check the brackets, quotes, colons and indentation on this line and the lines above it";
    raise(msg.str());
  }
}

YAML::Node YamlReader::loadFile() const {
  std::string text;
  try {
    text = readFile(file_);
  } catch (const std::runtime_error& e) {
    raise(e.what());
  }
  return load(text);
}

void YamlReader::fail(const YAML::Node& at, const std::string& key, const std::string& what) const {
  std::ostringstream msg;
  msg << file_.string();
  if (at.IsDefined() && at.Mark().line >= 0) msg << ":" << at.Mark().line + 1;
  msg << ": ";
  if (!key.empty()) msg << "'" << key << "': ";
  msg << what;
  raise(msg.str());
}

void YamlReader::failFile(const std::string& what) const { raise(file_.string() + ": " + what); }

void YamlReader::raise(const std::string& message) const {
  raise_(message);
  throw std::runtime_error(message);  // not reached: raise_ throws the caller's exception
}

void YamlReader::expectUniqueKeys(const YAML::Node& map, const std::string& path) const {
  if (!map.IsMap()) fail(map, path, "expected a mapping (key: value lines), got " + describe(map));
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(kv.first, path, "keys must be plain words");
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second) fail(kv.first, join(path, key), "given twice; keep one");
  }
}

void YamlReader::expectKeys(const YAML::Node& map, const std::string& path,
                            const std::set<std::string>& allowed) const {
  if (!map.IsMap()) fail(map, path, "expected a mapping (key: value lines), got " + describe(map));
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(kv.first, path, "keys must be plain words");
    const std::string key = kv.first.Scalar();
    const std::string full = join(path, key);
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(kv.first, full, "unknown key; the keys allowed here are: " + list);
    }
    if (!seen.insert(key).second) fail(kv.first, full, "given twice; keep one");
  }
}

void YamlReader::expectSequence(const YAML::Node& node, const std::string& key, const std::string& what) const {
  if (!node.IsSequence()) fail(node, key, "expected a list of " + what + ", got " + describe(node));
}

YAML::Node YamlReader::required(const YAML::Node& map, const std::string& path, const std::string& key) const {
  if (!map.IsMap()) fail(map, path, "expected a mapping (key: value lines), got " + describe(map));
  const YAML::Node node = map[key];
  if (!node.IsDefined() || node.IsNull()) fail(map, join(path, key), "missing; this key is required" + missing_hint_);
  return node;
}

std::string YamlReader::string(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) fail(node, key, "expected a text value, got " + describe(node));
  return node.Scalar();
}

double YamlReader::number(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) fail(node, key, "expected a number, got " + describe(node));
  double value = 0;
  if (!YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
    fail(node, key, "expected a finite number, got '" + node.Scalar() + "'");
  }
  return value;
}

double YamlReader::boundedNumber(const YAML::Node& node, const std::string& key, double max_abs,
                                 const std::string& unit, const std::string& beyond) const {
  const double value = number(node, key);
  if (std::abs(value) > max_abs) {
    std::ostringstream text;
    text << value << (unit.empty() ? "" : " " + unit) << " is beyond " << beyond << "; check the value";
    fail(node, key, text.str());
  }
  return value;
}

int YamlReader::integer(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) fail(node, key, "expected a whole number, got " + describe(node));
  long long value = 0;
  if (!YAML::convert<long long>::decode(node, value) || value < -1000000000LL || value > 1000000000LL) {
    fail(node, key, "expected a whole number, got '" + node.Scalar() + "'");
  }
  return static_cast<int>(value);
}

std::uint64_t YamlReader::unsignedInteger(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) fail(node, key, "expected a whole number >= 0, got " + describe(node));
  std::uint64_t value = 0;
  const std::string& text = node.Scalar();
  if (text.empty() || text[0] == '-' || !YAML::convert<std::uint64_t>::decode(node, value)) {
    fail(node, key, "expected a whole number >= 0, got '" + text + "'");
  }
  return value;
}

bool YamlReader::boolean(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) fail(node, key, "expected true or false, got " + describe(node));
  bool value = false;
  if (!YAML::convert<bool>::decode(node, value)) fail(node, key, "expected true or false, got '" + node.Scalar() + "'");
  return value;
}

Eigen::Vector2d YamlReader::vector2(const YAML::Node& node, const std::string& key, const std::string& unit) const {
  if (!node.IsSequence() || node.size() != 2) {
    fail(node, key, "expected a list of 2 numbers [x, y]" + (unit.empty() ? "" : " in " + unit) + ", got " +
                        describe(node));
  }
  return {number(node[0], key + "[0]"), number(node[1], key + "[1]")};
}

Eigen::Vector3d YamlReader::vector3(const YAML::Node& node, const std::string& key, const std::string& unit) const {
  if (!node.IsSequence() || node.size() != 3) {
    fail(node, key, "expected a list of 3 numbers [x, y, z]" + (unit.empty() ? "" : " in " + unit) + ", got " +
                        describe(node));
  }
  const Eigen::Vector3d v(number(node[0], key + "[0]"), number(node[1], key + "[1]"), number(node[2], key + "[2]"));
  // A position in mm beyond a kilometre is a typo (an exponent, a missing decimal point), not a
  // cell: refused here rather than answered with moves of 1e300 mm.
  if (unit == "mm") {
    for (int i = 0; i < 3; ++i) boundedNumber(node[i], key + "[" + std::to_string(i) + "]", 1e6, "mm", "any gantry's travel (1 km)");
  }
  return v;
}

Eigen::Matrix3d YamlReader::matrix3(const YAML::Node& node, const std::string& key) const {
  if (!node.IsSequence() || node.size() != 3) fail(node, key, "expected 3 rows of 3 numbers, got " + describe(node));
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    const YAML::Node row = node[i];
    const std::string row_key = key + "[" + std::to_string(i) + "]";
    if (!row.IsSequence() || row.size() != 3) fail(row, row_key, "expected a row of 3 numbers, got " + describe(row));
    for (int j = 0; j < 3; ++j) m(i, j) = number(row[j], row_key + "[" + std::to_string(j) + "]");
  }
  return m;
}

std::string YamlReader::join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string YamlReader::describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map: return "a mapping";
    default: return "nothing";
  }
}

}  // namespace gantrycal::pipeline
