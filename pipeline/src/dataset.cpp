// Reader and writer of dataset.yaml, format gantrycal-dataset/1 (docs/dataset-format.md).
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/calib/length_units.h>

#include "yaml_reader.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

namespace {

/// The strict reader (yaml_reader.h); its errors are DatasetErrors naming file, line and key.
using Reader = YamlReader;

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
  const auto parsed = calib::parsePattern(pattern);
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
    // Beyond a metre or below a micrometre no printed board: a typo (an exponent, a decimal point).
    if (r.number(n, "board." + key) <= 0) r.fail(n, "board." + key, "must be a positive length in mm");
    const double v = r.boundedNumber(n, "board." + key, 1000.0, "mm", "any printed board's lengths (1 m)");
    if (v < 1e-3) r.fail(n, "board." + key, n.Scalar() + " mm is below any printed board's lengths (0.001 mm); check the value");
    return v;
  };

  if (board.pattern == Pattern::charuco) {
    const int squares_x = positive_int("squares_x");
    const int squares_y = positive_int("squares_y");
    const double square_mm = positive_number("square");
    const double marker_mm = positive_number("marker");
    if (marker_mm >= square_mm) {
      r.fail(node["marker"], "board.marker", "the ArUco marker must be smaller than the square");
    }
    const YAML::Node dictionary = r.required(node, "board", "dictionary");
    board = Board::charuco(squares_x, squares_y, square_mm, marker_mm, r.string(dictionary, "board.dictionary"));
    if (const std::string bad = board.validate(); !bad.empty()) r.fail(dictionary, "board.dictionary", bad);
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

/// The two C angles are one (within 0.01 deg, calib::ToolAxisOptions::same_angle_deg); an absent
/// angle is C = 0.
bool sameCAngle(const std::optional<double>& a, const std::optional<double>& b) {
  return std::abs(a.value_or(0.0) - b.value_or(0.0)) < 0.01;
}

/// `c_deg` of a capture or touch at `path`: only with `c_axis:` (refused without, naming what to
/// add); `required` refuses its absence.
std::optional<double> readCAngle(const Reader& r, const YAML::Node& entry, const std::string& path, const Dataset& ds,
                                 bool required, const char* why_required) {
  const YAML::Node n = entry["c_deg"];
  if (!n) {
    if (required) {
      r.fail(entry, path, std::string("needs 'c_deg': the C axis's reading, deg (") + why_required + ")");
    }
    return std::nullopt;
  }
  if (!ds.c_axis) {
    r.fail(n, path + ".c_deg",
           "a C angle needs the C axis declared: add c_axis: {sensor: before_c} (the sensor on the Z carriage, only "
           "the tool turns) or {sensor: after_c} (the sensor turns with the tool) at the top, or remove 'c_deg'");
  }
  // Controllers count C over several turns; beyond 100 000 deg is a typo (an exponent, radians x 1000).
  return r.boundedNumber(n, path + ".c_deg", 1e5, "deg", "any C axis's travel (100000 deg)");
}

std::vector<TouchEntry> readTouched(const Reader& r, const YAML::Node& list, const std::string& key,
                                    const Dataset& ds) {
  if (!list.IsSequence()) r.fail(list, key, "expected a list of '- marker: ..., base: [x, y, z]' entries");
  std::vector<TouchEntry> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = key + "[" + std::to_string(i) + "]";
    const YAML::Node entry = list[i];
    r.expectKeys(entry, path, {"marker", "base", "c_deg"});
    TouchEntry t;
    t.line = entry.Mark().line + 1;
    t.marker = readMarker(r, r.required(entry, path, "marker"), path + ".marker", ds.board);
    t.base_mm = r.vector3(r.required(entry, path, "base"), path + ".base", "mm");
    t.c_deg = readCAngle(r, entry, path, ds, ds.c_axis.has_value(),
                         "with c_axis every touch says at which C angle the TCP touched");
    out.push_back(t);
  }
  return out;
}

/// The board is fixed and the tool only translates, so two touched markers' base positions lie
/// exactly as far apart as the markers on the board. Positions written in metres, centimetres or
/// inches in a millimetre dataset are 1000, 10 or 25.4 times too close: said here, with what to
/// do, instead of as a disagreement between contacts after the whole run. Compares the pair of
/// touched markers farthest apart on the board (at least 2 spacings); each unit's window is
/// +-30 % around its ratio, far from 1 (a print scale or touch noise) and from each other.
void checkTouchedUnits(const Reader& r, const YAML::Node& list, const std::string& key,
                       const std::vector<TouchEntry>& touched, const Board& board) {
  double best = 0.0;
  std::size_t a = 0, b = 0;
  for (std::size_t i = 0; i < touched.size(); ++i) {
    for (std::size_t j = i + 1; j < touched.size(); ++j) {
      // At another C angle the TCP stands elsewhere against the head (the C axis's offset).
      if (!sameCAngle(touched[i].c_deg, touched[j].c_deg)) continue;
      const double d = (board.position(touched[i].marker) - board.position(touched[j].marker)).norm();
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
  const calib::ForeignLengthUnit* unit = nullptr;
  for (const calib::ForeignLengthUnit& u : calib::kForeignLengthUnits) {
    if (std::abs(ratio * u.mm_per_unit - 1.0) < 0.3) unit = &u;
  }
  if (unit == nullptr) return;
  std::ostringstream msg;
  msg.precision(4);
  msg << key << "[" << a << "] (marker " << touched[a].marker.toString() << ") and " << key << "[" << b
      << "] (marker " << touched[b].marker.toString() << ") lie " << touched_mm
      << " mm apart as written, but the markers are " << best << " mm apart on the board: the " << key
      << " look like " << unit->name << "; give every 'base' in mm (multiply by " << unit->mm_per_unit << ")";
  r.fail(list, key, msg.str());
}

/// One touched position in another unit than the rest (the only contact in metres, the checks in
/// mm): checkTouchedUnits cannot see it within one list. For each entry, the distances to every
/// other touch (at least 2 spacings apart on the board) against the board's: when they only agree
/// with the entry multiplied by 1000, 10 or 25.4 (median within 10 %, while as written they are
/// more than 30 % off), the entry is in that unit.
void checkTouchedUnitsAcross(const Reader& r, const YAML::Node& root, const Dataset& ds) {
  struct Entry {
    const TouchEntry* touch;
    const char* key;
    std::size_t index;
  };
  std::vector<Entry> all;
  for (std::size_t i = 0; i < ds.contacts.size(); ++i) all.push_back({&ds.contacts[i], "contacts", i});
  for (std::size_t i = 0; i < ds.checks.size(); ++i) all.push_back({&ds.checks[i], "checks", i});
  if (all.size() < 3) return;
  const Board& board = ds.board;
  auto medianRatio = [&](const Entry& e, double factor) {
    std::vector<double> ratios;
    for (const Entry& o : all) {
      if (o.touch == e.touch || !sameCAngle(o.touch->c_deg, e.touch->c_deg)) continue;
      const double d = (board.position(e.touch->marker) - board.position(o.touch->marker)).norm();
      if (!(d >= 2.0 * board.spacing_mm)) continue;
      ratios.push_back((factor * e.touch->base_mm - o.touch->base_mm).norm() / d);
    }
    if (ratios.size() < 2) return -1.0;
    std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2), ratios.end());
    return ratios[ratios.size() / 2];
  };
  for (const Entry& e : all) {
    const double as_written = medianRatio(e, 1.0);
    if (as_written < 0.0 || std::abs(as_written - 1.0) < 0.3) continue;
    for (const auto& [name, factor] : calib::kForeignLengthUnits) {
      const double scaled = medianRatio(e, factor);
      if (scaled < 0.0 || std::abs(scaled - 1.0) > 0.1) continue;
      const YAML::Node list = root[e.key];
      std::ostringstream msg;
      msg << e.key << "[" << e.index << "] (marker " << e.touch->marker.toString()
          << ") lies as written nowhere near the other touched markers, but where the board puts it when read in "
          << name << ": give its 'base' in mm (multiply by " << factor << ")";
      r.fail(list[e.index]["base"], std::string(e.key) + "[" + std::to_string(e.index) + "].base", msg.str());
    }
  }
}

/// Two entries of `captures` that read the same cloud file (or image) would be counted as two
/// views of the board, and the stated sigma would shrink for nothing: refused, naming both.
/// Two captures at the same robot position are legitimate repeats, but more often a position
/// copied by mistake: a warning.
void checkDuplicateCaptures(const YamlReader& r, const YAML::Node& list, Dataset& ds) {
  auto same_file = [](const fs::path& a, const fs::path& b) {
    std::error_code ec;
    return a.lexically_normal() == b.lexically_normal() || fs::equivalent(a, b, ec);
  };
  for (std::size_t j = 1; j < ds.captures.size(); ++j) {
    const CaptureSpec& b = ds.captures[j];
    for (std::size_t i = 0; i < j; ++i) {
      const CaptureSpec& a = ds.captures[i];
      const std::string which = "captures[" + std::to_string(j) + "]";
      if (same_file(a.source(), b.source())) {
        const char* key = b.depth ? "depth" : "cloud";
        r.fail(list[j][key], which + "." + key,
               "the same file as capture '" + a.id + "' (line " + std::to_string(a.line) +
                   "): each capture is its own stop of the robot with its own cloud or depth map; list each capture once");
      }
      if (a.image && b.image && same_file(*a.image, *b.image)) {
        r.fail(list[j]["image"], which + ".image",
               "the same file as the image of capture '" + a.id + "' (line " + std::to_string(a.line) +
                   "); each capture needs the image taken with its own cloud");
      }
      // At one robot position and two C angles: the C axis's mounting test (checkCAxisMounting).
      const bool turned = std::abs(a.c_deg.value_or(0.0) - b.c_deg.value_or(0.0)) >= 0.01;
      if (ds.mounting == Mounting::eye_in_hand && (a.robot_mm - b.robot_mm).norm() < 1e-3 && !turned) {
        ds.warnings.push_back("captures '" + a.id + "' and '" + b.id +
                              "' were taken at the same robot position: a repeated view adds no move; if the robot "
                              "moved between them, correct the 'robot' of one of them");
      }
    }
  }
}

/// A marker touched twice in `contacts` (or `checks`) would count as two agreeing touches:
/// refused, with what to do. A check on a contact's marker is accepted with a warning: it does
/// not test the calibration independently.
void checkDuplicateTouches(const YamlReader& r, const YAML::Node& list, const std::string& key,
                           const std::vector<TouchEntry>& touched, const Board& board) {
  // (A marker touched at several C angles is no repeat: each angle puts the TCP elsewhere.)
  for (std::size_t j = 1; j < touched.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (board.index(touched[i].marker) != board.index(touched[j].marker)) continue;
      // One marker at several C angles measures the C axis (docs/dataset-format.md, "A C axis").
      if (!sameCAngle(touched[i].c_deg, touched[j].c_deg)) continue;
      r.fail(list[j]["marker"], key + "[" + std::to_string(j) + "].marker",
             "marker " + touched[j].marker.toString() + " is already " + key + "[" + std::to_string(i) +
                 "] (line " + std::to_string(touched[i].line) + ")" +
                 (touched[j].c_deg ? " at the same C angle" : "") +
                 "; give each touched marker once (average repeated touches yourself), or touch another marker");
    }
  }
}

void warnChecksOnContacts(Dataset& ds) {
  for (std::size_t k = 0; k < ds.checks.size(); ++k) {
    std::optional<std::size_t> same_angle, other_angle;
    for (std::size_t c = 0; c < ds.contacts.size(); ++c) {
      if (ds.board.index(ds.checks[k].marker) != ds.board.index(ds.contacts[c].marker)) continue;
      auto& slot = sameCAngle(ds.checks[k].c_deg, ds.contacts[c].c_deg) ? same_angle : other_angle;
      if (!slot) slot = c;
    }
    const std::string head = "checks[" + std::to_string(k) + "] touches marker " + ds.checks[k].marker.toString() +
                             ", which contacts[";
    if (same_angle) {
      ds.warnings.push_back(head + std::to_string(*same_angle) +
                            "] already touches: it does not test the calibration independently; check another marker");
    } else if (other_angle) {
      // At another C angle it tests where the C axis puts the TCP, not tool_T_sensor.
      ds.warnings.push_back(head + std::to_string(*other_angle) +
                            "] touches at another C angle: it tests the C axis only, not tool_T_sensor; check another "
                            "marker too");
    }
  }
}

/// `tool_rotation:` (base_R_tool, row by row), when given: refused unless a rotation.
void readToolRotation(const Reader& r, const YAML::Node& root, Dataset& ds) {
  const YAML::Node rot = root["tool_rotation"];
  if (!rot) return;
  ds.tool_rotation_given = true;
  ds.base_R_tool = r.matrix3(rot, "tool_rotation");
  const double orth = (ds.base_R_tool.transpose() * ds.base_R_tool - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-6 || ds.base_R_tool.determinant() < 0) {
    r.fail(rot, "tool_rotation", "not a rotation matrix (orthonormal, determinant +1); give base_R_tool to 7 digits");
  }
}

/// `robot_axes:` ([x, y, -z]), when given: how the controller counts its axes.
void readRobotAxes(const Reader& r, const YAML::Node& root, Dataset& ds) {
  const YAML::Node axes = root["robot_axes"];
  if (!axes) return;
  if (!axes.IsSequence()) {
    r.fail(axes, "robot_axes", "expected a list of 3 axes, e.g. [x, y, -z] for a controller whose Z counts downwards");
  }
  std::vector<std::string> entries;
  for (std::size_t i = 0; i < axes.size(); ++i) entries.push_back(r.string(axes[i], "robot_axes"));
  std::string why;
  const auto parsed = calib::parseRobotAxes(entries, &why);
  if (!parsed) r.fail(axes, "robot_axes", why);
  ds.robot_axes = *parsed;
  ds.robot_axes_given = true;
}

/// The robot positions and touches, read in the controller's axes, into the right-handed base.
void toBaseAxes(Dataset& ds) {
  if (ds.robot_axes.identity()) return;
  for (CaptureSpec& c : ds.captures) c.robot_mm = ds.robot_axes.toBase(c.robot_mm);
  for (TouchEntry& t : ds.contacts) t.base_mm = ds.robot_axes.toBase(t.base_mm);
  for (TouchEntry& t : ds.checks) t.base_mm = ds.robot_axes.toBase(t.base_mm);
}

/// `sensor:`: cloud_units, cloud_frame, depth_units, depth_kind and intrinsics
/// (docs/dataset-format.md, "Frames and conventions" and "Other capture formats": a depth map with
/// intrinsics).
void readSensor(const Reader& r, const YAML::Node& sensor, Dataset& ds) {
  r.expectKeys(sensor, "sensor", {"cloud_units", "cloud_frame", "depth_units", "depth_kind", "intrinsics"});
  if (const YAML::Node cu = sensor["cloud_units"]) {
    const auto units = filters::parseCloudUnits(r.string(cu, "sensor.cloud_units"));
    if (!units) r.fail(cu, "sensor.cloud_units", "use mm, m or auto, got '" + cu.Scalar() + "'");
    ds.cloud_units = *units;
  }
  if (const YAML::Node cf = sensor["cloud_frame"]) {
    const auto frame = filters::parseCloudFrame(r.string(cf, "sensor.cloud_frame"));
    if (!frame) {
      r.fail(cf, "sensor.cloud_frame",
             "use camera (x along the image's columns, y along its rows, z forward) or opengl (x right, y up, z "
             "backwards), got '" + cf.Scalar() + "'");
    }
    ds.cloud_frame = *frame;
  }
  if (const YAML::Node du = sensor["depth_units"]) {
    ds.depth_units = r.string(du, "sensor.depth_units");
    ds.depth_mm_per_unit = filters::parseDepthUnits(ds.depth_units);
    if (!ds.depth_mm_per_unit) {
      r.fail(du, "sensor.depth_units",
             "use m, mm or a positive number of millimetres per stored value (e.g. 0.1), got '" + du.Scalar() + "'");
    }
    // 10 m or a nanometre per stored value is no sensor's depth format (m is 1000).
    if (*ds.depth_mm_per_unit > 1e4 || *ds.depth_mm_per_unit < 1e-6) {
      r.fail(du, "sensor.depth_units",
             du.Scalar() + " mm per stored value is outside any depth map's units (1e-6 to 1e4 mm; m is 1000); check "
             "the value: 16-bit maps store 1, 0.1 or 0.25 mm per unit, float maps mm (1) or m (m)");
    }
  }
  if (const YAML::Node dk = sensor["depth_kind"]) {
    ds.depth_kind = filters::parseDepthKind(r.string(dk, "sensor.depth_kind"));
    if (!ds.depth_kind) {
      r.fail(dk, "sensor.depth_kind",
             "use z (the depth along the optical axis, the default) or range (the distance along each pixel's ray "
             "from the sensor, as time-of-flight 'distance' or 'radial' images hold), got '" + dk.Scalar() + "'");
    }
  }
  if (const YAML::Node in = sensor["intrinsics"]) {
    r.expectKeys(in, "sensor.intrinsics", {"fx", "fy", "cx", "cy", "distortion"});
    filters::DepthIntrinsics k;
    // Beyond these no camera (a typo: an exponent, a missing decimal point): refused here with the
    // line rather than read as a depth map without a usable pixel.
    auto pixels = [&](const char* key, double max_abs, const char* beyond) {
      const YAML::Node n = r.required(in, "sensor.intrinsics", key);
      const bool focal = key[0] == 'f';
      if (focal && r.number(n, std::string("sensor.intrinsics.") + key) <= 0) {
        r.fail(n, std::string("sensor.intrinsics.") + key,
               "must be a positive focal length in pixels (the sensor's camera matrix K[0][0], K[1][1])");
      }
      return r.boundedNumber(n, std::string("sensor.intrinsics.") + key, max_abs, "px", beyond);
    };
    k.fx = pixels("fx", 1e6, "any sensor's focal length (1e6 px)");
    k.fy = pixels("fy", 1e6, "any sensor's focal length (1e6 px)");
    k.cx = pixels("cx", 1e5, "any sensor's image (100000 px)");
    k.cy = pixels("cy", 1e5, "any sensor's image (100000 px)");
    if (const YAML::Node d = in["distortion"]; d && !d.IsNull()) {
      if (!d.IsSequence() || d.size() != 5) {
        r.fail(d, "sensor.intrinsics.distortion",
               "expected [k1, k2, p1, p2, k3] (5 numbers, OpenCV order), got " + Reader::describe(d));
      }
      for (std::size_t i = 0; i < 5; ++i) {
        k.distortion[i] = r.boundedNumber(d[i], "sensor.intrinsics.distortion[" + std::to_string(i) + "]", 1e4, "",
                                          "any lens's distortion coefficient (1e4)");
      }
    }
    ds.intrinsics = k;
  }
}

/// A capture's `cloud:` or `depth:` (never both) and its `image:` (required with `depth:`, which
/// also needs sensor.depth_units and sensor.intrinsics).
void readCaptureSource(const Reader& r, const YAML::Node& entry, const std::string& path, const Dataset& ds,
                       CaptureSpec& c) {
  const YAML::Node cloud = entry["cloud"];
  const YAML::Node depth = entry["depth"];
  if (cloud && depth) {
    r.fail(depth, path + ".depth",
           "a capture gives 'cloud:' (PCD or PLY) or 'depth:' (a depth map with intrinsics), not both; remove one");
  }
  if (const YAML::Node image = entry["image"]; image && !image.IsNull()) {
    c.image = resolve(ds.file, r.string(image, path + ".image"));
  }
  if (!depth) {
    c.cloud = resolve(ds.file, r.string(r.required(entry, path, "cloud"), path + ".cloud"));
    return;
  }
  c.depth = resolve(ds.file, r.string(depth, path + ".depth"));
  if (!c.image) {
    r.fail(depth, path + ".depth",
           "a depth map needs its pixel-aligned image: add 'image:' (the intensity or colour image taken with it)");
  }
  if (!ds.intrinsics) {
    r.fail(depth, path + ".depth",
           "a depth map needs the intrinsics of its pixel grid: add sensor: intrinsics: {fx, fy, cx, cy} (pixels; "
           "distortion: [k1, k2, p1, p2, k3] optional) at the top of dataset.yaml");
  }
  if (!ds.depth_mm_per_unit) {
    r.fail(depth, path + ".depth",
           "a depth map needs the unit of its values: add sensor: depth_units: m, mm or the millimetres per stored "
           "value (e.g. 0.1) at the top of dataset.yaml");
  }
}

/// `c_axis:` ({sensor: before_c | after_c}), when given: the head's rotary C axis.
void readCAxis(const Reader& r, const YAML::Node& root, Dataset& ds) {
  const YAML::Node node = root["c_axis"];
  if (!node) return;
  if (!node.IsMap()) {
    r.fail(node, "c_axis", "expected {sensor: before_c} (the sensor on the Z carriage, only the tool turns with C) or "
                           "{sensor: after_c} (the sensor turns with the tool)");
  }
  r.expectKeys(node, "c_axis", {"sensor"});
  const YAML::Node sensor = r.required(node, "c_axis", "sensor");
  const std::string where = r.string(sensor, "c_axis.sensor");
  CAxisSpec spec;
  spec.line = node.Mark().line + 1;
  if (where == "after_c") {
    spec.sensor = CAxisSensor::after_c;
  } else if (where == "auto") {
    spec.automatic = true;
  } else if (where != "before_c") {
    r.fail(sensor, "c_axis.sensor",
           "use before_c (the sensor on the Z carriage: only the tool turns with C), after_c (the sensor on the "
           "turning part: it turns with the tool) or auto (told by two captures at one robot position at two C "
           "angles), got '" + where + "'");
  }
  if (spec.automatic && ds.mounting == Mounting::eye_to_hand) spec.automatic = false;  // a fixed sensor: before C
  if (spec.sensor == CAxisSensor::after_c && ds.mounting == Mounting::eye_to_hand) {
    r.fail(sensor, "c_axis.sensor",
           "a fixed sensor (mounting: eye_to_hand) cannot turn with the C axis; use before_c (only the tool turns) or "
           "mounting: eye_in_hand");
  }
  ds.c_axis = spec;
}

/// The keys a setup (loadSetup) and a dataset (parseDataset) share, in this order: format, units,
/// mounting, sensor, board, tool_rotation and robot_axes.
void readSetupKeys(const Reader& r, const YAML::Node& root, Dataset& ds) {
  const YAML::Node format = r.required(root, "", "format");
  if (r.string(format, "format") != "gantrycal-dataset/1") {
    r.fail(format, "format", "expected 'gantrycal-dataset/1', got '" + format.Scalar() + "'");
  }
  if (const YAML::Node units = root["units"]) {
    if (r.string(units, "units") != "mm") r.fail(units, "units", "only 'mm' is supported in version 1");
  }
  if (const YAML::Node mounting = root["mounting"]) {
    const std::string m = r.string(mounting, "mounting");
    if (m == "eye_to_hand") {
      ds.mounting = Mounting::eye_to_hand;
    } else if (m != "eye_in_hand") {
      r.fail(mounting, "mounting",
             "use eye_in_hand (sensor on the gantry head) or eye_to_hand (sensor fixed above the work area), got '" + m +
                 "'");
    }
  }
  ds.cloud_units = filters::CloudUnits::automatic;
  if (const YAML::Node sensor = root["sensor"]) readSensor(r, sensor, ds);
  ds.board = readBoard(r, r.required(root, "", "board"));
  readToolRotation(r, root, ds);
  readRobotAxes(r, root, ds);
}

}  // namespace

const char* toString(CAxisSensor sensor) { return sensor == CAxisSensor::after_c ? "after_c" : "before_c"; }
const char* toString(Mounting mounting) { return mounting == Mounting::eye_to_hand ? "eye_to_hand" : "eye_in_hand"; }
const char* transformName(Mounting mounting) {
  return mounting == Mounting::eye_to_hand ? "base_T_sensor" : "tool_T_sensor";
}

Dataset parseDataset(const std::string& yaml_text, const fs::path& file) {
  const auto r = YamlReader::throwing<DatasetError>(file, " (see docs/dataset-format.md)");
  const YAML::Node root = r.load(yaml_text);  // const: a look-up of a missing key must not insert it
  if (r.isEmpty(root)) r.failFile("the file is empty; see docs/dataset-format.md for what it holds");
  r.expectKeys(root, "", {"format", "units", "mounting", "sensor", "board", "tool_rotation", "robot_axes",
                          "c_axis", "captures", "contacts", "checks"});
  Dataset ds;
  ds.file = file;
  readSetupKeys(r, root, ds);
  readCAxis(r, root, ds);
  const bool fixed_sensor = ds.mounting == Mounting::eye_to_hand;

  const YAML::Node captures = r.required(root, "", "captures");
  if (!captures.IsSequence()) r.fail(captures, "captures", "expected a list of captures");
  std::map<std::string, int> ids;
  for (std::size_t i = 0; i < captures.size(); ++i) {
    const std::string path = "captures[" + std::to_string(i) + "]";
    const YAML::Node entry = captures[i];
    if (fixed_sensor && entry.IsMap() && entry["robot"]) {
      r.fail(entry["robot"], path + ".robot",
             "mounting: eye_to_hand has no robot positions: the sensor is fixed and the board static, so every capture "
             "is a view of the same scene; remove 'robot' (or use mounting: eye_in_hand for a sensor on the head)");
    }
    r.expectKeys(entry, path, {"id", "cloud", "depth", "image", "robot", "c_deg"});
    CaptureSpec c;
    c.line = entry.Mark().line + 1;
    const YAML::Node id = r.required(entry, path, "id");
    c.id = r.string(id, path + ".id");
    if (c.id.empty()) r.fail(id, path + ".id", "must not be empty");
    if (auto [it, inserted] = ids.emplace(c.id, c.line); !inserted) {
      r.fail(id, path + ".id", "capture id '" + c.id + "' is used twice (also at line " +
                                   std::to_string(it->second) + "); ids must be unique");
    }
    readCaptureSource(r, entry, path, ds, c);
    if (!fixed_sensor) c.robot_mm = r.vector3(r.required(entry, path, "robot"), path + ".robot", "mm");
    c.c_deg = readCAngle(r, entry, path, ds, ds.c_axis && ds.c_axis->sensor == CAxisSensor::after_c,
                         "with c_axis: {sensor: after_c} the sensor turns with C, so every capture says its angle");
    ds.captures.push_back(c);
  }
  checkDuplicateCaptures(r, captures, ds);
  const bool any_depth = std::any_of(ds.captures.begin(), ds.captures.end(), [](const CaptureSpec& c) { return c.depth.has_value(); });
  if (!any_depth && (ds.intrinsics || ds.depth_mm_per_unit || ds.depth_kind)) {
    // Name the keys given: a depth_kind alone is as unused as the pair.
    std::vector<std::string> unused;
    if (ds.intrinsics) unused.emplace_back("sensor.intrinsics");
    if (ds.depth_mm_per_unit) unused.emplace_back("sensor.depth_units");
    if (ds.depth_kind) unused.emplace_back("sensor.depth_kind");
    std::string keys;
    for (std::size_t i = 0; i < unused.size(); ++i) {
      keys += (i == 0 ? "" : i + 1 == unused.size() ? " and " : ", ") + unused[i];
    }
    ds.warnings.push_back(keys + (unused.size() == 1 ? " is" : " are") +
                          " used only by captures given as 'depth:'; no capture is, so " +
                          (unused.size() == 1 ? "it is" : "they are") + " ignored");
  }
  if (fixed_sensor && ds.captures.empty()) {
    r.fail(captures, "captures", "is empty; capture the board on the table at least once (several views average the noise)");
  }
  if (!fixed_sensor && ds.captures.size() < 3) {
    r.fail(captures, "captures",
           "has " + std::to_string(ds.captures.size()) +
               "; at least 3 are needed: a reference and 2 moves in different directions");
  }

  ds.contacts = readTouched(r, r.required(root, "", "contacts"), "contacts", ds);
  if (ds.contacts.empty()) {
    r.fail(root["contacts"], "contacts", "is empty; touch at least one marker with the TCP and list it here");
  }
  // Touched markers, not entries: one marker touched at several C angles is one (docs: A C axis).
  std::set<int> touched_markers;
  for (const TouchEntry& t : ds.contacts) touched_markers.insert(ds.board.index(t.marker));
  if (fixed_sensor && touched_markers.size() < 3) {
    r.fail(root["contacts"], "contacts",
           "has " + std::to_string(touched_markers.size()) + (touched_markers.size() == ds.contacts.size() ? "" : " markers") +
               "; a fixed sensor (eye_to_hand) needs at least 3 touched markers not on one line, 4 or more spread over "
               "the board (its corners) so that a bad touch is found and named");
  }
  checkTouchedUnits(r, root["contacts"], "contacts", ds.contacts, ds.board);
  checkDuplicateTouches(r, root["contacts"], "contacts", ds.contacts, ds.board);
  if (const YAML::Node checks = root["checks"]; checks && !checks.IsNull()) {
    ds.checks = readTouched(r, checks, "checks", ds);
    checkTouchedUnits(r, checks, "checks", ds.checks, ds.board);
    checkDuplicateTouches(r, checks, "checks", ds.checks, ds.board);
  }
  checkTouchedUnitsAcross(r, root, ds);
  warnChecksOnContacts(ds);
  toBaseAxes(ds);
  return ds;
}

filters::CaptureLoadOptions captureLoadOptions(const Dataset& ds, const CaptureSpec& c) {
  filters::CaptureLoadOptions o;
  o.units = ds.cloud_units;
  o.frame = ds.cloud_frame;
  o.image_file = c.image;
  if (c.depth && ds.intrinsics && ds.depth_mm_per_unit) {
    o.depth = filters::DepthMapOptions{*ds.intrinsics, *ds.depth_mm_per_unit, ds.depthKind()};
  }
  return o;
}

namespace {

/// `path` (a dataset.yaml or a folder holding one) as its file and text; DatasetError when absent.
std::pair<fs::path, std::string> readDatasetText(const fs::path& path) {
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
  return {file, text};
}

}  // namespace

Dataset loadDataset(const fs::path& path) {
  const auto [file, text] = readDatasetText(path);
  return parseDataset(text, file);
}

Dataset loadSensorSection(const fs::path& path) {
  const auto [file, text] = readDatasetText(path);
  const auto r = YamlReader::throwing<DatasetError>(file, " (see docs/dataset-format.md)");
  const YAML::Node root = r.load(text);
  if (r.isEmpty(root) || !root.IsMap() || !root["sensor"]) {
    r.failFile("has no 'sensor:' section; add sensor: depth_units and sensor: intrinsics {fx, fy, cx, cy} (the "
               "dataset.yaml keys of docs/dataset-format.md, \"Other capture formats\")");
  }
  Dataset ds;
  ds.file = file;
  ds.cloud_units = filters::CloudUnits::automatic;
  readSensor(r, root["sensor"], ds);
  readToolRotation(r, root, ds);  // locate --depth --dataset takes the tool's rotation from it too
  return ds;
}

Dataset loadSetup(const fs::path& file) {
  std::string text;
  try {
    text = readFile(file);
  } catch (const std::runtime_error& e) {
    throw DatasetError(e.what());
  }
  const auto r = YamlReader::throwing<DatasetError>(file, " (see docs/assist.md)");
  const YAML::Node root = r.load(text);
  if (r.isEmpty(root)) r.failFile("the file is empty; a setup holds format, board and, when needed, sensor, mounting, "
                                  "tool_rotation and robot_axes (docs/assist.md)");
  for (const char* key : {"captures", "contacts", "checks"}) {
    if (root[key]) {
      r.fail(root[key], key,
             "a setup has no captures or touches: the assistant adds them as they are made; remove '" +
                 std::string(key) + "' (or calibrate a finished dataset.yaml with `gantrycal calibrate`)");
    }
  }
  if (root["c_axis"]) {
    // A sensor before C captures as without one, so a session at C = 0 is a whole calibration; its
    // axis needs touches at C angles, which the assistant does not take yet.
    r.fail(root["c_axis"], "c_axis",
           "the assistant does not take a C axis yet; remove 'c_axis' and make the session at C = 0 "
           "(a sensor before C captures as without one), then add c_axis and the touches at other C "
           "angles (each with its c_deg) to the dataset.yaml it writes and run `gantrycal calibrate` "
           "(docs/dataset-format.md, \"A C axis\"); a sensor after C: write dataset.yaml by hand");
  }
  r.expectKeys(root, "", {"format", "units", "mounting", "sensor", "board", "tool_rotation", "robot_axes"});
  Dataset ds;
  ds.file = file;
  readSetupKeys(r, root, ds);
  return ds;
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

void emitTouched(YAML::Emitter& out, const char* key, const std::vector<TouchEntry>& list,
                 const calib::RobotAxes& axes) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const auto& t : list) {
    out << YAML::BeginMap << YAML::Key << "marker" << YAML::Value;
    emitMarker(out, t.marker);
    out << YAML::Key << "base" << YAML::Value;
    emitVector(out, axes.toController(t.base_mm));
    if (t.c_deg) out << YAML::Key << "c_deg" << YAML::Value << *t.c_deg;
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
  out << YAML::Key << "mounting" << YAML::Value << toString(ds.mounting);
  out << YAML::Key << "sensor" << YAML::Value << YAML::BeginMap << YAML::Key << "cloud_units" << YAML::Value
      << std::string(toString(ds.cloud_units));
  // Only when not the default: datasets written without the key keep their bytes.
  if (ds.cloud_frame != filters::CloudFrame::camera) {
    out << YAML::Key << "cloud_frame" << YAML::Value << std::string(filters::toString(ds.cloud_frame));
  }
  if (ds.depth_mm_per_unit) {
    out << YAML::Key << "depth_units" << YAML::Value;
    if (ds.depth_units.empty()) {
      out << *ds.depth_mm_per_unit;
    } else {
      out << ds.depth_units;
    }
  }
  // Only when given: z is the default, and datasets written without the key keep their bytes.
  if (ds.depth_kind) out << YAML::Key << "depth_kind" << YAML::Value << std::string(filters::toString(*ds.depth_kind));
  if (ds.intrinsics) {
    const auto& k = *ds.intrinsics;
    out << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "fx" << YAML::Value << k.fx << YAML::Key << "fy" << YAML::Value << k.fy;
    out << YAML::Key << "cx" << YAML::Value << k.cx << YAML::Key << "cy" << YAML::Value << k.cy;
    out << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const double v : k.distortion) out << v;
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndMap;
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
  // Only when given or not the identity: datasets written without the key keep their bytes. The
  // positions go back in the controller's axes, as the user wrote them.
  const bool axes = ds.robot_axes_given || !ds.robot_axes.identity();
  if (axes) {
    out << YAML::Key << "robot_axes" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (std::size_t i = 0; i < 3; ++i) {
      out << (std::string(ds.robot_axes.sign[i] < 0 ? "-" : "") + static_cast<char>('x' + ds.robot_axes.axis[i]));
    }
    out << YAML::EndSeq;
  }
  if (ds.c_axis) {
    out << YAML::Key << "c_axis" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "sensor" << YAML::Value
        << (ds.c_axis->automatic ? "auto" : toString(ds.c_axis->sensor)) << YAML::EndMap;
  }
  out << YAML::Key << "captures" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : ds.captures) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id;
    if (c.depth) {
      out << YAML::Key << "depth" << YAML::Value << relativeTo(*c.depth, dir);
    } else {
      out << YAML::Key << "cloud" << YAML::Value << relativeTo(c.cloud, dir);
    }
    if (c.image) out << YAML::Key << "image" << YAML::Value << relativeTo(*c.image, dir);
    if (ds.mounting == Mounting::eye_in_hand) {
      out << YAML::Key << "robot" << YAML::Value;
      emitVector(out, ds.robot_axes.toController(c.robot_mm));
    }
    if (c.c_deg) out << YAML::Key << "c_deg" << YAML::Value << *c.c_deg;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  emitTouched(out, "contacts", ds.contacts, ds.robot_axes);
  if (!ds.checks.empty()) emitTouched(out, "checks", ds.checks, ds.robot_axes);
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot write " + file.string() + ": " + out.GetLastError());
  writeFileAtomically(file, std::string(out.c_str()) + "\n");
}

}  // namespace gantrycal::pipeline
