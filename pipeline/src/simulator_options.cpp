// The simulator's options described once (simulator_options.h): the names of its enums, the
// parameter table (flag, help, check, truth key), the text parsers the command line uses, and
// the presets.
#include <gantrycal/pipeline/simulator_options.h>
#include "simulator_text.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace gantrycal::pipeline {
namespace {

using sim::bad;
using sim::fmtNumber;
using sim::fmtVector;

/// An enum's names, in one table per enum: toString, parse and the list for messages.
template <typename E>
using Names = std::vector<std::pair<E, std::string_view>>;

template <typename E>
std::string_view nameOf(const Names<E>& names, E value) {
  for (const auto& [v, n] : names) {
    if (v == value) return n;
  }
  return "?";
}

template <typename E>
std::optional<E> valueOf(const Names<E>& names, std::string_view text) {
  for (const auto& [v, n] : names) {
    if (n == text) return v;
  }
  return std::nullopt;
}

/// "a, b or c".
std::string choices(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(names[i]);
  }
  return out;
}

/// filters::PcdDataFormat as filters names it (its DATA line's word).
const Names<filters::PcdDataFormat>& pcdNames() {
  using filters::PcdDataFormat;
  static const Names<PcdDataFormat> names{
      {PcdDataFormat::ascii, filters::toString(PcdDataFormat::ascii)},
      {PcdDataFormat::binary, filters::toString(PcdDataFormat::binary)},
      {PcdDataFormat::binary_compressed, filters::toString(PcdDataFormat::binary_compressed)}};
  return names;
}

const Names<CloudColour>& colourNames() {
  static const Names<CloudColour> names{{CloudColour::rgb, "rgb"},
                                        {CloudColour::rgba, "rgba"},
                                        {CloudColour::intensity, "intensity"},
                                        {CloudColour::image, "image"}};
  return names;
}

const Names<CaptureFileFormat>& formatNames() {
  static const Names<CaptureFileFormat> names{{CaptureFileFormat::pcd, "pcd"},
                                              {CaptureFileFormat::ply, "ply"},
                                              {CaptureFileFormat::depth_png, "depth_png"},
                                              {CaptureFileFormat::depth_tiff, "depth_tiff"}};
  return names;
}

}  // namespace

std::string_view toString(CloudColour colour) { return nameOf(colourNames(), colour); }
std::optional<CloudColour> parseCloudColour(std::string_view text) { return valueOf(colourNames(), text); }
std::string_view toString(CaptureFileFormat format) { return nameOf(formatNames(), format); }
std::optional<CaptureFileFormat> parseCaptureFileFormat(std::string_view text) { return valueOf(formatNames(), text); }

calib::Board defaultSimulatorBoard() {
  calib::Board b = calib::Board::chessboard(7, 9, 15.0);
  b.squares_x = 8;
  b.squares_y = 6;
  b.square_mm = 20.0;
  b.marker_mm = 15.0;
  b.dictionary = "DICT_5X5_100";
  return b;
}

calib::Board simulatedBoard(const SimulatorOptions& o) {
  const calib::Board& b = o.board;
  switch (b.pattern) {
    case calib::Pattern::chessboard: return calib::Board::chessboard(b.rows, b.cols, b.spacing_mm);
    case calib::Pattern::circles: return calib::Board::circles(b.rows, b.cols, b.spacing_mm);
    case calib::Pattern::asymmetric_circles: return calib::Board::asymmetricCircles(b.rows, b.cols, b.spacing_mm);
    case calib::Pattern::charuco:
      return calib::Board::charuco(b.squares_x, b.squares_y, b.square_mm, b.marker_mm, b.dictionary);
  }
  return b;
}

calib::Board printedBoard(const SimulatorOptions& o) {
  calib::Board b = simulatedBoard(o);
  b.spacing_mm *= o.print_scale;
  b.square_mm *= o.print_scale;
  b.marker_mm *= o.print_scale;
  return b;
}

double circleDiameterMm(const SimulatorOptions& o) {
  if (o.circle_diameter_mm > 0.0) return o.circle_diameter_mm;
  return o.board.pattern == calib::Pattern::asymmetric_circles ? 0.35 * o.board.spacing_mm : 0.5 * o.board.spacing_mm;
}

// ---------------------------------------------------------------------------------------------
// Text of the command line.

namespace {

/// Parses "X,Y,Z" (or with `n` numbers); throws std::invalid_argument naming `what`.
std::vector<double> parseNumbers(const std::string& text, std::size_t n, const std::string& what) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      bad(what + " '" + text + "': '" + item + "' is not a number");
    }
  }
  if (values.size() != n) {
    bad(what + " '" + text + "': expected " + std::to_string(n) + (n == 1 ? " number" : " numbers separated by commas"));
  }
  return values;
}

Eigen::Vector3d parseVector3(const std::string& text, const std::string& what) {
  const auto v = parseNumbers(text, 3, what);
  return {v[0], v[1], v[2]};
}

template <typename T>
T parseInteger(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    if (!text.empty() && text[0] != '-') {
      const unsigned long long v = std::stoull(text, &used, 10);
      if (used == text.size() && v <= static_cast<unsigned long long>(std::numeric_limits<T>::max())) {
        return static_cast<T>(v);
      }
    } else if (std::is_signed_v<T>) {
      const long long v = std::stoll(text, &used, 10);
      if (used == text.size() && v >= static_cast<long long>(std::numeric_limits<T>::min())) return static_cast<T>(v);
    }
  } catch (const std::exception&) {
  }
  bad(what + " '" + text + "': expected an integer");
}

/// How the command line reads and shows a value of type T.
template <typename T>
struct Text;

template <>
struct Text<int> {
  static int parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    return parseInteger<int>(s, flag);
  }
  static std::string show(int v) { return std::to_string(v); }
};
template <>
struct Text<std::uint64_t> {
  static std::uint64_t parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    return parseInteger<std::uint64_t>(s, flag);
  }
  static std::string show(std::uint64_t v) { return std::to_string(v); }
};
template <>
struct Text<double> {
  static double parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    return parseNumbers(s, 1, flag)[0];
  }
  static std::string show(double v) { return fmtNumber(v); }
};
template <>
struct Text<std::optional<double>> {
  static std::optional<double> parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    return parseNumbers(s, 1, flag)[0];
  }
};
template <>
struct Text<std::string> {
  static std::string parse(const std::string& s, const std::string&, const SimulatorOptions&) { return s; }
  static std::string show(const std::string& v) { return v; }
};
template <>
struct Text<Eigen::Vector3d> {
  static Eigen::Vector3d parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    return parseVector3(s, flag);
  }
  static std::string show(const Eigen::Vector3d& v) {
    return fmtNumber(v.x()) + "," + fmtNumber(v.y()) + "," + fmtNumber(v.z());
  }
};
template <>
struct Text<Eigen::Vector2d> {
  static Eigen::Vector2d parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const auto v = parseNumbers(s, 2, flag);
    return {v[0], v[1]};
  }
  static std::string show(const Eigen::Vector2d& v) { return fmtNumber(v.x()) + "," + fmtNumber(v.y()); }
};
template <>
struct Text<calib::Pattern> {
  static calib::Pattern parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const auto p = calib::parsePattern(s);
    if (!p) bad(flag + " '" + s + "': use " + calib::patternChoices());
    return *p;
  }
  static std::string show(calib::Pattern v) { return std::string(calib::toString(v)); }
};
template <>
struct Text<calib::Polarity> {
  static calib::Polarity parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const auto p = calib::parsePolarity(s);
    if (!p || *p == calib::Polarity::automatic) bad(flag + " '" + s + "': use dark_on_light or light_on_dark");
    return *p;
  }
  static std::string show(calib::Polarity v) { return std::string(calib::toString(v)); }
};
template <>
struct Text<filters::CloudUnits> {
  static filters::CloudUnits parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const auto u = filters::parseCloudUnits(s);
    if (!u || *u == filters::CloudUnits::automatic) bad(flag + " '" + s + "': use mm or m");
    return *u;
  }
  static std::string show(filters::CloudUnits v) { return std::string(filters::toString(v)); }
};
template <>
struct Text<filters::DepthKind> {
  static filters::DepthKind parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const auto k = filters::parseDepthKind(s);
    if (!k) bad(flag + " '" + s + "': use z (along the optical axis) or range (along each pixel's ray)");
    return *k;
  }
  static std::string show(filters::DepthKind v) { return std::string(filters::toString(v)); }
};
template <typename E>
struct EnumText {
  static E parse(const std::string& s, const std::string& flag, const SimulatorOptions&) {
    const Names<E>& names = table();
    const auto v = valueOf(names, s);
    if (!v) {
      std::vector<std::string_view> all;
      for (const auto& kv : names) all.push_back(kv.second);
      bad(flag + " '" + s + "': use " + choices(all));
    }
    return *v;
  }
  static std::string show(E v) { return std::string(nameOf(table(), v)); }
  static const Names<E>& table() {
    if constexpr (std::is_same_v<E, filters::PcdDataFormat>) {
      return pcdNames();
    } else if constexpr (std::is_same_v<E, CaptureFileFormat>) {
      return formatNames();
    } else {
      return colourNames();
    }
  }
};
template <>
struct Text<filters::PcdDataFormat> : EnumText<filters::PcdDataFormat> {};
template <>
struct Text<CloudColour> : EnumText<CloudColour> {};
template <>
struct Text<CaptureFileFormat> : EnumText<CaptureFileFormat> {};

}  // namespace

calib::MarkerRef parseSimulatorMarker(const std::string& text, const calib::Board& board, const std::string& what) {
  calib::MarkerRef m;
  const bool charuco = board.pattern == calib::Pattern::charuco;
  if (text.find(',') != std::string::npos) {
    if (charuco) bad(what + " '" + text + "': ChArUco markers are corner ids, e.g. 17");
    const auto v = parseNumbers(text, 2, what);
    m.row = static_cast<int>(v[0]);
    m.col = static_cast<int>(v[1]);
    if (m.row != v[0] || m.col != v[1]) bad(what + " '" + text + "': expected integers");
    return m;
  }
  const auto v = parseNumbers(text, 1, what);
  const int index = static_cast<int>(v[0]);
  if (index != v[0] || index < 0) bad(what + " '" + text + "': expected an integer >= 0");
  if (charuco) {
    m.id = index;
  } else {
    m.row = index / board.cols;
    m.col = index % board.cols;
  }
  return m;
}

ContactOffset parseContactOffset(const std::string& text, const calib::Board& board) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    bad("--contact-offset '" + text + "': expected MARKER:DX,DY,DZ, e.g. 6,0:0,1,0 or #4:0,1,0");
  }
  ContactOffset off;
  const std::string who = text.substr(0, colon);
  off.offset_mm = parseVector3(text.substr(colon + 1), "--contact-offset");
  if (!who.empty() && who[0] == '#') {
    off.contact_number = static_cast<int>(parseNumbers(who.substr(1), 1, "--contact-offset contact number")[0]);
  } else {
    off.marker = parseSimulatorMarker(who, board, "--contact-offset marker");
  }
  return off;
}

// ---------------------------------------------------------------------------------------------
// The table.

namespace {

using Check = std::function<std::string(const SimulatorOptions&)>;

/// "what must be lo to hi unit (--flag)" and its one-sided forms; `open_lo`: above lo (not at).
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool open_lo = false;
  std::string what;
  std::string unit;

  bool holds(double v) const { return (open_lo ? v > lo : v >= lo) && v <= hi; }
  std::string message(const std::string& flag) const {
    const std::string u = unit.empty() ? "" : " " + unit;
    std::string text;
    if (std::isinf(hi)) {
      text = open_lo && lo == 0.0 ? "positive" : (open_lo ? "> " : ">= ") + fmtNumber(lo) + u;
    } else if (open_lo) {
      text = "above " + fmtNumber(lo) + " and at most " + fmtNumber(hi) + u;
    } else {
      text = fmtNumber(lo) + " to " + fmtNumber(hi) + u;
    }
    return what + " must be " + text + (flag.empty() ? "" : " (" + flag + ")");
  }
};

Range between(double lo, double hi, std::string what, std::string unit = {}) { return {lo, hi, false, std::move(what), std::move(unit)}; }
Range atLeast(double lo, std::string what, std::string unit = {}) {
  return {lo, std::numeric_limits<double>::infinity(), false, std::move(what), std::move(unit)};
}
Range positive(std::string what) { return {0.0, std::numeric_limits<double>::infinity(), true, std::move(what), {}}; }
Range aboveZeroAtMost(double hi, std::string what, std::string unit = {}) {
  return {0.0, hi, true, std::move(what), std::move(unit)};
}

/// A parameter held in one field (reached by `access`, a generic lambda returning a reference).
template <typename Access>
SimulatorParameter field(std::string flag, std::string group, std::string help, Access access) {
  using T = std::decay_t<decltype(access(std::declval<SimulatorOptions&>()))>;
  SimulatorParameter p;
  p.flag = std::move(flag);
  p.group = std::move(group);
  p.help = std::move(help);
  if constexpr (std::is_same_v<T, int>) p.type_name = "INT";
  if constexpr (std::is_same_v<T, std::uint64_t>) p.type_name = "UINT";
  if constexpr (std::is_same_v<T, double>) p.type_name = "FLOAT";
  if constexpr (!std::is_same_v<T, std::optional<double>>) {
    static const SimulatorOptions defaults;  // preset "good"
    p.default_text = Text<T>::show(access(defaults));
  }
  p.parse = [access, name = p.flag](SimulatorOptions& o, const std::vector<std::string>& values) {
    access(o) = Text<T>::parse(values.back(), name, o);
  };
  return p;
}

/// ... with a range check.
template <typename Access>
SimulatorParameter field(std::string flag, std::string group, std::string help, Access access, Range range) {
  SimulatorParameter p = field(std::move(flag), std::move(group), std::move(help), access);
  p.check = [access, range, name = p.flag](const SimulatorOptions& o) {
    return range.holds(static_cast<double>(access(o))) ? std::string() : range.message(name);
  };
  return p;
}

/// Recorded in truth.yaml's `noise:` under `key`.
template <typename Access>
SimulatorParameter recorded(SimulatorParameter p, std::string key, Access access, bool optional = false) {
  using T = std::decay_t<decltype(access(std::declval<SimulatorOptions&>()))>;
  p.truth_key = std::move(key);
  p.truth_optional = optional;
  if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
    p.truth_size = 3;
    p.truth_get = [access](const SimulatorOptions& o) {
      const Eigen::Vector3d& v = access(o);
      return std::vector<double>{v.x(), v.y(), v.z()};
    };
    p.truth_set = [access](SimulatorOptions& o, const std::vector<double>& v) { access(o) = {v[0], v[1], v[2]}; };
  } else {
    p.truth_integer = std::is_integral_v<T>;
    p.truth_get = [access](const SimulatorOptions& o) { return std::vector<double>{static_cast<double>(access(o))}; };
    p.truth_set = [access](SimulatorOptions& o, const std::vector<double>& v) { access(o) = static_cast<T>(v[0]); };
  }
  return p;
}

/// A parameter given once per value; `apply` gets every value.
SimulatorParameter repeated(std::string flag, std::string group, std::string help,
                            std::function<void(SimulatorOptions&, const std::vector<std::string>&)> apply) {
  SimulatorParameter p;
  p.flag = std::move(flag);
  p.group = std::move(group);
  p.help = std::move(help);
  p.repeatable = true;
  p.parse = std::move(apply);
  return p;
}

/// Recorded in truth.yaml only when set (SimulatorParameter::truth_when_set).
SimulatorParameter onlyWhenSet(SimulatorParameter p) {
  p.truth_optional = true;
  p.truth_when_set = true;
  return p;
}

SimulatorParameter withCheck(SimulatorParameter p, Check check) {
  p.check = std::move(check);
  return p;
}

SimulatorParameter shown(SimulatorParameter p, std::string default_text) {
  p.default_text = std::move(default_text);
  return p;
}

// The checks that look at more than one field.

std::string checkImageSize(const SimulatorOptions& o) {
  if (o.width_px >= 32 && o.width_px <= 8192 && o.height_px >= 32 && o.height_px <= 8192) return {};
  return "image size " + std::to_string(o.width_px) + " x " + std::to_string(o.height_px) +
         " px: width and height must be 32 to 8192 (--width, --height)";
}

Check checkFocal(std::optional<double> SimulatorOptions::*f, const std::string& name) {
  return [f, name](const SimulatorOptions& o) {
    const auto& v = o.*f;
    if (!v || (*v > 0.0 && std::isfinite(*v))) return std::string();
    return "focal length " + name + " must be a positive number of pixels (--" + name + ")";
  };
}

std::string checkBoardOptions(const SimulatorOptions& o) {
  const calib::Board& b = o.board;
  if (b.pattern == calib::Pattern::charuco) {
    if (!(b.squares_x >= 3 && b.squares_y >= 3 && b.squares_x <= 100 && b.squares_y <= 100)) {
      return "a ChArUco board needs 3 to 100 squares each way (--squares-x, --squares-y)";
    }
    if (!(b.square_mm > 0.0)) return "ChArUco square size must be positive (--square)";
    if (!(b.marker_mm > 0.0 && b.marker_mm < b.square_mm)) {
      return "ChArUco marker size must be positive and smaller than the square (--marker < --square)";
    }
    if (!calib::arucoDictionaryId(b.dictionary)) {
      std::vector<std::string_view> names = calib::arucoDictionaryNames();
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + std::string(n);
      return "unknown ArUco dictionary '" + b.dictionary + "' (--dictionary); use one of: " + list;
    }
    // Whether the dictionary has markers enough is checked where OpenCV's dictionary is at hand
    // (simulator.cpp).
    if (!(o.charuco_texels_per_mm >= 2.0 && o.charuco_texels_per_mm <= 50.0)) {
      return "ChArUco texture resolution must be 2 to 50 texels per mm";
    }
    return {};
  }
  if (!(b.rows >= 2 && b.cols >= 2 && b.rows <= 200 && b.cols <= 200)) {
    return "board of " + std::to_string(b.rows) + " x " + std::to_string(b.cols) +
           " markers: rows and cols must be 2 to 200 (--rows, --cols)";
  }
  if (!(b.spacing_mm > 0.0 && std::isfinite(b.spacing_mm))) return "marker spacing must be positive (--spacing)";
  if (b.isCircles()) {
    const double limit = b.pattern == calib::Pattern::circles ? 0.9 * b.spacing_mm : 0.9 * b.spacing_mm / std::sqrt(2.0);
    if (!(o.circle_diameter_mm >= 0.0 && circleDiameterMm(o) < limit)) {
      return "circle diameter " + fmtNumber(circleDiameterMm(o)) +
             " mm: circles would touch their neighbours; use below " + fmtNumber(limit) + " mm (--circle-diameter)";
    }
  }
  return {};
}

std::string checkMoves(const SimulatorOptions& o) {
  if (o.eye_to_hand) return {};  // the sensor is fixed: no moves
  if (o.moves_mm.size() < 2) {
    return "a dataset needs >= 3 captures: give >= 2 moves (--move X,Y,Z, e.g. --move 60,0,0 --move 0,60,0)";
  }
  for (std::size_t i = 0; i < o.moves_mm.size(); ++i) {
    if (!(o.moves_mm[i].allFinite() && o.moves_mm[i].norm() > 1e-6)) {
      return "move " + std::to_string(i + 1) + " " + fmtVector(o.moves_mm[i]) +
             " is not a translation: give a non-zero move";
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (!((o.moves_mm[i] - o.moves_mm[j]).norm() > 1e-6)) {
        return "moves " + std::to_string(j + 1) + " and " + std::to_string(i + 1) + " are the same " +
               fmtVector(o.moves_mm[i]) + ": give each capture its own position";
      }
    }
  }
  return {};
}

std::string checkMarker(const calib::Board& board, const calib::MarkerRef& m, const std::string& what) {
  if (board.contains(m)) return {};
  if (board.pattern == calib::Pattern::charuco) {
    return what + " " + m.toString() + ": a ChArUco board of " + std::to_string(board.squares_x) + " x " +
           std::to_string(board.squares_y) + " squares has corner ids 0 to " + std::to_string(board.markerCount() - 1);
  }
  return what + " " + m.toString() + " is outside the " + std::to_string(board.rows) + " x " +
         std::to_string(board.cols) + " grid; give [row, col] with row 0 to " + std::to_string(board.rows - 1) +
         " and col 0 to " + std::to_string(board.cols - 1);
}

/// Contacts, checks and offsets: on the board, none twice, enough markers.
std::string checkTouches(const SimulatorOptions& o) {
  const calib::Board board = simulatedBoard(o);
  std::set<int> touched;
  for (const auto& m : o.contact_markers) {
    if (auto e = checkMarker(board, m, "contact marker"); !e.empty()) return e;
    if (!touched.insert(board.index(m)).second) return "contact marker " + m.toString() + " is listed twice";
  }
  for (const auto& m : o.check_markers) {
    if (auto e = checkMarker(board, m, "check marker"); !e.empty()) return e;
    if (!touched.insert(board.index(m)).second) {
      return "marker " + m.toString() + " is listed twice among contacts and checks; a check is never a contact";
    }
  }
  const int n_contacts = o.contact_markers.empty() ? o.contact_count : static_cast<int>(o.contact_markers.size());
  const int n_checks = o.check_markers.empty() ? o.check_count : static_cast<int>(o.check_markers.size());
  if (n_contacts < 1) return "a dataset needs >= 1 contact (--contacts N or --contact MARKER)";
  if (o.contact_count < 0 || o.check_count < 0) return "contact and check counts must be >= 0";
  if (n_contacts + n_checks > board.markerCount()) {
    return std::to_string(n_contacts) + " contacts and " + std::to_string(n_checks) + " checks: the board has only " +
           std::to_string(board.markerCount()) + " markers; touch fewer (--contacts, --checks)";
  }
  for (const auto& off : o.contact_offsets) {
    if (!off.offset_mm.allFinite()) return "contact offset must be finite";
    if (off.contact_number != 0) {
      if (off.contact_number < 1 || off.contact_number > n_contacts) {
        return "contact offset #" + std::to_string(off.contact_number) + ": there are contacts #1 to #" +
               std::to_string(n_contacts);
      }
    } else if (auto e = checkMarker(board, off.marker, "contact offset on marker"); !e.empty()) {
      return e;
    }
  }
  return {};
}

// Accessors, one per field: [](auto& o) -> auto& { return o.field; } works on const and
// non-const options alike.
#define GANTRYCAL_FIELD(member) [](auto& o) -> auto& { return o.member; }

using Table = std::vector<SimulatorParameter>;

/// --plate DX,DY,W,D,H; truth.yaml `plate: [dx, dy, w, d, h]` (mm) when there is one. Whether it
/// hides a marker is the scene's check (simulator.cpp), which knows where the board is.
SimulatorParameter plateParameter() {
  SimulatorParameter p;
  p.flag = "--plate";
  p.group = "Board";
  p.help = "DX,DY,W,D,H: a flat plate held above the table (a fixture, a clamp plate), W x D mm along base x, y, " +
           fmtNumber(kPlateThicknessMm) + " mm thick, its top H mm above the table, centred at the board's centre + "
           "(DX, DY); nearer the sensor than the board, it must hide no marker";
  p.parse = [](SimulatorOptions& o, const std::vector<std::string>& values) {
    const auto v = parseNumbers(values.back(), 5, "--plate");
    o.plate = PlateOptions{{v[0], v[1]}, {v[2], v[3]}, v[4]};
  };
  p.check = [](const SimulatorOptions& o) -> std::string {
    if (!o.plate) return {};
    const PlateOptions& plate = *o.plate;
    if (!(plate.offset_mm.allFinite() && plate.size_mm.allFinite() && std::isfinite(plate.top_mm))) {
      return "plate: every value must be a finite number of mm (--plate DX,DY,W,D,H)";
    }
    if (!(plate.size_mm.minCoeff() > 0.0 && plate.size_mm.maxCoeff() <= 2000.0)) {
      return "plate size " + fmtNumber(plate.size_mm.x()) + " x " + fmtNumber(plate.size_mm.y()) +
             " mm: W and D must be positive, at most 2000 mm (--plate DX,DY,W,D,H)";
    }
    // Its underside above the board's top: nearer the sensor than the board wherever it is, and
    // never cutting into the board.
    const double lowest = o.board_thickness_mm + kPlateThicknessMm;
    if (!(plate.top_mm > lowest)) {
      return "plate top " + fmtNumber(plate.top_mm) + " mm above the table: a " + fmtNumber(kPlateThicknessMm) +
             " mm plate held above the board's top (" + fmtNumber(o.board_thickness_mm) +
             " mm) needs H above " + fmtNumber(lowest) + " mm (--plate DX,DY,W,D,H)";
    }
    return {};
  };
  p.truth_key = "plate";
  p.truth_size = 5;
  p.truth_get = [](const SimulatorOptions& o) {
    if (!o.plate) return std::vector<double>(5, 0.0);
    const PlateOptions& q = *o.plate;
    return std::vector<double>{q.offset_mm.x(), q.offset_mm.y(), q.size_mm.x(), q.size_mm.y(), q.top_mm};
  };
  p.truth_set = [](SimulatorOptions& o, const std::vector<double>& v) {
    o.plate = PlateOptions{{v[0], v[1]}, {v[2], v[3]}, v[4]};
  };
  return onlyWhenSet(p);
}

/// --depth-band W[,ANGLE_DEG]; truth.yaml `depth_band: [width_px, angle_deg]` when there is one.
SimulatorParameter depthBandParameter() {
  SimulatorParameter p;
  p.flag = "--depth-band";
  p.group = "Depth";
  p.help = "W[,ANGLE_DEG]: in every capture a straight band W px wide without depth through the image of the "
           "board's centre, at ANGLE deg to the image rows (default 0); the image is unaffected";
  p.default_text = "0";
  p.parse = [](SimulatorOptions& o, const std::vector<std::string>& values) {
    const std::string& text = values.back();
    const auto v = parseNumbers(text, text.find(',') == std::string::npos ? 1 : 2, "--depth-band");
    o.render.depth_band_width_px = v[0];
    o.render.depth_band_angle_deg = v.size() > 1 ? v[1] : 0.0;
  };
  p.check = [](const SimulatorOptions& o) -> std::string {
    const double w = o.render.depth_band_width_px;
    const double limit = 0.5 * std::min(o.width_px, o.height_px);
    if (!(w >= 0.0 && w <= limit)) {
      return "depth band width " + fmtNumber(w) + " px must be 0 (none) to half the image's smaller side, " +
             fmtNumber(limit) + " px (--depth-band W[,ANGLE_DEG])";
    }
    if (!(std::abs(o.render.depth_band_angle_deg) <= 90.0)) {
      return "depth band angle " + fmtNumber(o.render.depth_band_angle_deg) +
             " deg must be within +-90 deg of the image rows (--depth-band W[,ANGLE_DEG])";
    }
    return {};
  };
  p.truth_key = "depth_band";
  p.truth_size = 2;
  p.truth_get = [](const SimulatorOptions& o) {
    return std::vector<double>{o.render.depth_band_width_px, o.render.depth_band_angle_deg};
  };
  p.truth_set = [](SimulatorOptions& o, const std::vector<double>& v) {
    o.render.depth_band_width_px = v[0];
    o.render.depth_band_angle_deg = v[1];
  };
  return onlyWhenSet(p);
}

void addSensorParameters(Table& t) {
  t.push_back(field("--seed", "Options", "Seed of every random draw (same seed, same bytes)", GANTRYCAL_FIELD(seed)));

  t.push_back(withCheck(field("--width", "Sensor", "Image width, px", GANTRYCAL_FIELD(width_px)), checkImageSize));
  t.push_back(field("--height", "Sensor", "Image height, px", GANTRYCAL_FIELD(height_px)));
  t.push_back(withCheck(shown(field("--fx", "Sensor", "Focal length x, px", GANTRYCAL_FIELD(fx_px)), "1.328125 * width"),
                        checkFocal(&SimulatorOptions::fx_px, "fx")));
  t.push_back(withCheck(shown(field("--fy", "Sensor", "Focal length y, px", GANTRYCAL_FIELD(fy_px)), "fx"),
                        checkFocal(&SimulatorOptions::fy_px, "fy")));
  t.push_back(withCheck(shown(field("--cx", "Sensor", "Principal point x, px (pixel centres at integers)",
                                    GANTRYCAL_FIELD(cx_px)),
                              "(width - 1) / 2"),
                        [](const SimulatorOptions& o) {
                          return !o.cx_px || (*o.cx_px >= 0 && *o.cx_px <= o.width_px - 1)
                                     ? std::string()
                                     : "principal point cx must lie inside the image, 0 to width - 1 (--cx)";
                        }));
  t.push_back(withCheck(shown(field("--cy", "Sensor", "Principal point y, px", GANTRYCAL_FIELD(cy_px)), "(height - 1) / 2"),
                        [](const SimulatorOptions& o) {
                          return !o.cy_px || (*o.cy_px >= 0 && *o.cy_px <= o.height_px - 1)
                                     ? std::string()
                                     : "principal point cy must lie inside the image, 0 to height - 1 (--cy)";
                        }));
  t.push_back(withCheck(field("--k1", "Sensor", "Radial distortion k1 (OpenCV model)", GANTRYCAL_FIELD(k1)),
                        [](const SimulatorOptions& o) {
                          return std::abs(o.k1) < 2.0 && std::abs(o.k2) < 2.0
                                     ? std::string()
                                     : "radial distortion |k1|, |k2| must be below 2 (--k1, --k2)";
                        }));
  t.push_back(field("--k2", "Sensor", "Radial distortion k2", GANTRYCAL_FIELD(k2)));
  t.push_back(withCheck(field("--tilt", "Sensor", "RX,RY,RZ: tilt from looking straight down, deg about sensor x, y, z",
                              GANTRYCAL_FIELD(sensor_tilt_deg)),
                        [](const SimulatorOptions& o) {
                          return o.sensor_tilt_deg.cwiseAbs().maxCoeff() <= 20.0
                                     ? std::string()
                                     : "sensor tilt " + fmtVector(o.sensor_tilt_deg) +
                                           " deg: each angle must be within +-20 deg of looking straight down (--tilt)";
                        }));
  t.push_back(withCheck(field("--sensor-offset", "Sensor", "TX,TY,TZ: the sensor origin in the tool frame, mm",
                              GANTRYCAL_FIELD(tool_t_sensor_mm)),
                        [](const SimulatorOptions& o) {
                          return o.tool_t_sensor_mm.allFinite() && o.tool_t_sensor_mm.norm() < 1000.0
                                     ? std::string()
                                     : "tool_t_sensor " + fmtVector(o.tool_t_sensor_mm) +
                                           " mm: must be finite and within 1 m (--sensor-offset)";
                        }));
}

void addBoardParameters(Table& t) {
  t.push_back(withCheck(field("--pattern", "Board", "chessboard | circles | asymmetric_circles | charuco",
                              GANTRYCAL_FIELD(board.pattern)),
                        checkBoardOptions));
  t.push_back(field("--rows", "Board", "Markers per column as seen in the image (inner corners / circles)",
                    GANTRYCAL_FIELD(board.rows)));
  t.push_back(field("--cols", "Board", "Markers per row as seen in the image", GANTRYCAL_FIELD(board.cols)));
  t.push_back(field("--spacing", "Board", "Between neighbouring markers, mm (asymmetric circles: within a row)",
                    GANTRYCAL_FIELD(board.spacing_mm)));
  t.push_back(field("--circle-diameter", "Board", "Circle diameter, mm; 0: half the spacing (asymmetric: 0.35 of it)",
                    GANTRYCAL_FIELD(circle_diameter_mm)));
  t.push_back(field("--squares-x", "Board", "ChArUco squares along +u", GANTRYCAL_FIELD(board.squares_x)));
  t.push_back(field("--squares-y", "Board", "ChArUco squares along +v", GANTRYCAL_FIELD(board.squares_y)));
  t.push_back(field("--square", "Board", "ChArUco square, mm", GANTRYCAL_FIELD(board.square_mm)));
  t.push_back(field("--marker", "Board", "ChArUco marker, mm", GANTRYCAL_FIELD(board.marker_mm)));
  t.push_back(field("--dictionary", "Board", "ChArUco dictionary (OpenCV name)", GANTRYCAL_FIELD(board.dictionary)));
  t.push_back(field("--print", "Board", "dark_on_light | light_on_dark", GANTRYCAL_FIELD(print)));
  t.push_back(withCheck(field("--dark-reflectance", "Board", "Reflectance of dark print, 0..1",
                              GANTRYCAL_FIELD(dark_reflectance)),
                        [](const SimulatorOptions& o) {
                          return o.dark_reflectance >= 0.0 && o.dark_reflectance < o.light_reflectance &&
                                         o.light_reflectance <= 1.0
                                     ? std::string()
                                     : "reflectances must satisfy 0 <= dark < light <= 1 (--dark-reflectance, "
                                       "--light-reflectance)";
                        }));
  t.push_back(field("--light-reflectance", "Board", "Reflectance of light print, 0..1", GANTRYCAL_FIELD(light_reflectance)));
  t.push_back(field("--board-thickness", "Board", "Board top above the table, mm", GANTRYCAL_FIELD(board_thickness_mm),
                    aboveZeroAtMost(100.0, "board thickness", "mm")));
  t.push_back(field("--board-margin", "Board", "Plain print around the pattern, mm", GANTRYCAL_FIELD(board_margin_mm),
                    atLeast(0.0, "board margin", "mm")));
  t.push_back(withCheck(field("--board-rotation", "Board", "In-plane rotation of the board about base Z, deg (|r| <= 30)",
                              GANTRYCAL_FIELD(board_rotation_deg)),
                        [](const SimulatorOptions& o) {
                          return std::abs(o.board_rotation_deg) <= 30.0
                                     ? std::string()
                                     : "board rotation " + fmtNumber(o.board_rotation_deg) +
                                           " deg: must be within +-30 deg so that the grid's rows run along image +u "
                                           "(--board-rotation)";
                        }));
  t.push_back(recorded(field("--print-scale", "Board",
                             "The board as printed against the declared spacing (0.99: printed at 99 %); "
                             "dataset.yaml keeps the declared spacing",
                             GANTRYCAL_FIELD(print_scale), between(0.5, 2.0, "print scale")),
                       "print_scale", GANTRYCAL_FIELD(print_scale), true));
  t.push_back(field("--board-offset", "Board", "DX,DY: board centre from the centre of the views, mm",
                    GANTRYCAL_FIELD(board_offset_mm)));
  t.push_back(field("--table-z", "Board", "Table top, base z mm", GANTRYCAL_FIELD(table_z_mm)));
  t.push_back(field("--table-reflectance", "Board", "Reflectance of the table, 0..1", GANTRYCAL_FIELD(table_reflectance),
                    between(0.0, 1.0, "table reflectance")));
  t.push_back(field("--clutter", "Board", "Boxes and cylinders on the table", GANTRYCAL_FIELD(clutter_count),
                    between(0.0, 20.0, "clutter count")));
  t.push_back(plateParameter());
}

/// Depth, then image: the order of truth.yaml's noise keys.
void addRenderParameters(Table& t) {
  t.push_back(recorded(field("--depth-noise", "Depth", "Depth noise sigma along the viewing ray on light print, mm",
                             GANTRYCAL_FIELD(render.depth_noise_mm), between(0.0, 50.0, "depth noise", "mm")),
                       "depth_noise_mm", GANTRYCAL_FIELD(render.depth_noise_mm)));
  t.push_back(recorded(field("--depth-scale", "Depth",
                             "The sensor's metric scale: every point is this times the true one about the sensor "
                             "(0.995: lengths 0.5 % short)",
                             GANTRYCAL_FIELD(render.depth_scale), between(0.5, 2.0, "depth scale")),
                       "depth_scale", GANTRYCAL_FIELD(render.depth_scale), true));
  t.push_back(recorded(withCheck(field("--sensor-stretch", "Depth",
                                       "SX,SY,SZ: the sensor's scale along its own x, y, z axes (on top of "
                                       "--depth-scale)",
                                       GANTRYCAL_FIELD(render.sensor_stretch)),
                                 [](const SimulatorOptions& o) {
                                   return (o.render.sensor_stretch.array() > 0.5).all() &&
                                                  (o.render.sensor_stretch.array() < 2.0).all()
                                              ? std::string()
                                              : "sensor stretch factors must be between 0.5 and 2 (--sensor-stretch)";
                                 }),
                       "sensor_stretch", GANTRYCAL_FIELD(render.sensor_stretch), true));
  t.push_back(recorded(field("--dark-depth-noise-factor", "Depth", "Depth noise multiplier on dark print",
                             GANTRYCAL_FIELD(render.dark_depth_noise_factor), atLeast(0.0, "dark depth noise factor")),
                       "dark_depth_noise_factor", GANTRYCAL_FIELD(render.dark_depth_noise_factor)));
  t.push_back(recorded(field("--dropouts", "Depth", "Fraction of pixels with no point",
                             GANTRYCAL_FIELD(render.dropout_fraction), between(0.0, 1.0, "dropout fraction")),
                       "dropout_fraction", GANTRYCAL_FIELD(render.dropout_fraction)));
  t.push_back(recorded(field("--dark-dropouts", "Depth", "Extra dropout fraction on dark print",
                             GANTRYCAL_FIELD(render.dark_dropout_fraction), between(0.0, 1.0, "dark dropout fraction")),
                       "dark_dropout_fraction", GANTRYCAL_FIELD(render.dark_dropout_fraction)));
  t.push_back(onlyWhenSet(recorded(field("--light-dropouts", "Depth",
                                         "Extra dropout fraction on light print (its IR saturates the camera)",
                                         GANTRYCAL_FIELD(render.light_dropout_fraction),
                                         between(0.0, 1.0, "light dropout fraction")),
                                   "light_dropout_fraction", GANTRYCAL_FIELD(render.light_dropout_fraction))));
  t.push_back(recorded(field("--holes", "Depth", "NaN hole blobs per capture, at random places",
                             GANTRYCAL_FIELD(holes_per_capture), between(0.0, 1000.0, "holes per capture")),
                       "holes_per_capture", GANTRYCAL_FIELD(holes_per_capture)));
  t.push_back(recorded(field("--holes-on-markers", "Depth", "NaN hole blobs per capture over random markers",
                             GANTRYCAL_FIELD(holes_on_markers_per_capture), atLeast(0.0, "holes on markers")),
                       "holes_on_markers_per_capture", GANTRYCAL_FIELD(holes_on_markers_per_capture)));
  t.push_back(recorded(field("--hole-radius", "Depth", "Mean hole radius, px", GANTRYCAL_FIELD(hole_radius_px),
                             positive("hole radius")),
                       "hole_radius_px", GANTRYCAL_FIELD(hole_radius_px)));
  t.push_back(depthBandParameter());
  t.push_back(recorded(field("--flying-pixels", "Depth", "Fraction of depth-edge pixels that mix fore- and background",
                             GANTRYCAL_FIELD(render.flying_pixel_fraction), between(0.0, 1.0, "flying pixel fraction")),
                       "flying_pixel_fraction", GANTRYCAL_FIELD(render.flying_pixel_fraction)));
  t.push_back(field("--flying-step", "Depth", "Depth step within a pixel that makes an edge, mm",
                    GANTRYCAL_FIELD(render.flying_pixel_min_step_mm), positive("flying pixel depth step")));
  t.push_back(recorded(field("--image-noise", "Image", "Image noise sigma, 8-bit grey levels",
                             GANTRYCAL_FIELD(render.image_noise_dn), atLeast(0.0, "image noise", "grey levels")),
                       "image_noise_dn", GANTRYCAL_FIELD(render.image_noise_dn)));
  t.push_back(recorded(field("--blur", "Image", "Optical blur sigma, px", GANTRYCAL_FIELD(render.blur_sigma_px),
                             between(0.0, 20.0, "blur sigma", "px")),
                       "blur_sigma_px", GANTRYCAL_FIELD(render.blur_sigma_px)));
  t.push_back(recorded(field("--vignetting", "Image", "Brightness lost in the image corners, 0..0.9",
                             GANTRYCAL_FIELD(render.vignetting), between(0.0, 0.9, "vignetting")),
                       "vignetting", GANTRYCAL_FIELD(render.vignetting)));
  t.push_back(recorded(field("--supersample", "Image", "Rays per pixel along each axis (anti-aliasing)",
                             GANTRYCAL_FIELD(render.supersample), between(1.0, 8.0, "supersampling", "rays per axis")),
                       "supersample", GANTRYCAL_FIELD(render.supersample)));
  t.push_back(field("--brightness", "Image", "Grey level of light print at the image centre (8-bit)",
                    GANTRYCAL_FIELD(render.brightness_dn), aboveZeroAtMost(255.0, "brightness")));
  t.push_back(withCheck(field("--image-bits", "Image", "8 or 16", GANTRYCAL_FIELD(render.image_bits)),
                        [](const SimulatorOptions& o) {
                          return o.render.image_bits == 8 || o.render.image_bits == 16
                                     ? std::string()
                                     : "image bits must be 8 or 16 (--image-bits)";
                        }));
}

void addRobotAndContactParameters(Table& t) {
  t.push_back(withCheck(field("--robot-origin", "Robot", "X,Y,Z: reported TCP of the first capture, mm",
                              GANTRYCAL_FIELD(robot_origin_mm)),
                        [](const SimulatorOptions& o) {
                          return o.robot_origin_mm.allFinite() ? std::string()
                                                               : "robot origin must be finite (--robot-origin)";
                        }));
  t.push_back(withCheck(repeated("--move", "Robot",
                                 "X,Y,Z: one more capture, translated from the origin, mm (repeat; default 60,0,0 and "
                                 "0,60,0)",
                                 [](SimulatorOptions& o, const std::vector<std::string>& all) {
                                   o.moves_mm.clear();
                                   for (const auto& s : all) o.moves_mm.push_back(parseVector3(s, "--move"));
                                 }),
                        checkMoves));
  {
    SimulatorParameter m;
    m.flag = "--mounting";
    m.group = "Robot";
    m.help = "eye_in_hand (the sensor on the head, moved by --move) | eye_to_hand (the sensor fixed above the table "
             "where the head's first capture would put it; --views captures of the static board, no moves)";
    m.default_text = "eye_in_hand";
    m.parse = [](SimulatorOptions& o, const std::vector<std::string>& values) {
      const std::string& v = values.back();
      if (v != "eye_in_hand" && v != "eye_to_hand") {
        throw std::invalid_argument("--mounting: use eye_in_hand or eye_to_hand, got '" + v + "'");
      }
      o.eye_to_hand = v == "eye_to_hand";
    };
    t.push_back(m);
  }
  t.push_back(field("--views", "Robot", "eye_to_hand: captures of the static board (their noise averages)",
                    GANTRYCAL_FIELD(views), between(1.0, 100.0, "views")));
  t.push_back(field("--contacts", "Contacts", "Number of contacts chosen spread over the board (when no --contact)",
                    GANTRYCAL_FIELD(contact_count)));
  t.push_back(withCheck(repeated("--contact", "Contacts", "R,C (or a ChArUco id): a marker touched to solve (repeat)",
                                 [](SimulatorOptions& o, const std::vector<std::string>& all) {
                                   const calib::Board board = simulatedBoard(o);
                                   for (const auto& s : all) {
                                     o.contact_markers.push_back(parseSimulatorMarker(s, board, "--contact"));
                                   }
                                 }),
                        checkTouches));
  t.push_back(field("--checks", "Contacts", "Number of checks drawn among the other markers (when no --check)",
                    GANTRYCAL_FIELD(check_count)));
  t.push_back(repeated("--check", "Contacts", "R,C (or a ChArUco id): a marker touched only to check (repeat)",
                       [](SimulatorOptions& o, const std::vector<std::string>& all) {
                         const calib::Board board = simulatedBoard(o);
                         for (const auto& s : all) o.check_markers.push_back(parseSimulatorMarker(s, board, "--check"));
                       }));
  // Robot and contact noise, then the gantry's errors: the order of truth.yaml's noise keys.
  t.push_back(recorded(field("--robot-noise", "Robot", "Positioning noise sigma per axis, mm",
                             GANTRYCAL_FIELD(robot_noise_mm), atLeast(0.0, "robot noise", "mm")),
                       "robot_noise_mm", GANTRYCAL_FIELD(robot_noise_mm)));
  t.push_back(recorded(field("--contact-noise", "Contacts", "Contact noise sigma per axis, mm",
                             GANTRYCAL_FIELD(contact_noise_mm), atLeast(0.0, "contact noise", "mm")),
                       "contact_noise_mm", GANTRYCAL_FIELD(contact_noise_mm)));
  t.push_back(recorded(withCheck(field("--gantry-scale-ppm", "Robot", "SX,SY,SZ: scale errors of the gantry's axes, ppm",
                                       GANTRYCAL_FIELD(gantry_scale_error_ppm)),
                                 [](const SimulatorOptions& o) {
                                   return o.gantry_scale_error_ppm.cwiseAbs().maxCoeff() <= 1e4
                                              ? std::string()
                                              : "gantry scale errors must be within +-10000 ppm (--gantry-scale-ppm)";
                                 }),
                       "gantry_scale_error_ppm", GANTRYCAL_FIELD(gantry_scale_error_ppm)));
  t.push_back(recorded(withCheck(field("--gantry-nonortho-deg", "Robot",
                                       "XY,XZ,YZ: non-orthogonality of the gantry's axes, deg",
                                       GANTRYCAL_FIELD(gantry_nonorthogonality_deg)),
                                 [](const SimulatorOptions& o) {
                                   return o.gantry_nonorthogonality_deg.cwiseAbs().maxCoeff() <= 5.0
                                              ? std::string()
                                              : "gantry non-orthogonality must be within +-5 deg per axis pair "
                                                "(--gantry-nonortho-deg)";
                                 }),
                       "gantry_nonorthogonality_deg", GANTRYCAL_FIELD(gantry_nonorthogonality_deg)));
  t.push_back(repeated("--contact-offset", "Contacts",
                       "MARKER:DX,DY,DZ or #N:DX,DY,DZ: add an offset (mm) to what the robot reports when touching "
                       "that marker, or the N-th contact (repeat; e.g. '#4:0,1,0' = contact 4 by Y+1 mm)",
                       [](SimulatorOptions& o, const std::vector<std::string>& all) {
                         const calib::Board board = simulatedBoard(o);
                         for (const auto& s : all) o.contact_offsets.push_back(parseContactOffset(s, board));
                       }));
}

void addOutputParameters(Table& t) {
  t.push_back(withCheck(field("--cloud-units", "Output", "mm | m: unit of x y z in the PCD files",
                              GANTRYCAL_FIELD(cloud_units)),
                        [](const SimulatorOptions& o) {
                          return o.cloud_units == filters::CloudUnits::mm || o.cloud_units == filters::CloudUnits::m
                                     ? std::string()
                                     : "cloud units must be mm or m (--cloud-units)";
                        }));
  t.push_back(field("--pcd", "Output", "ascii | binary | binary_compressed", GANTRYCAL_FIELD(pcd_encoding)));
  t.push_back(field("--field", "Output", "rgb | rgba | intensity | image (x y z cloud + separate PNG)",
                    GANTRYCAL_FIELD(cloud_colour)));
  t.push_back(field("--format", "Output",
                    "pcd | ply (organized binary PLY) | depth_png (16-bit PNG, 0.1 mm) | depth_tiff (float TIFF, "
                    "metres): what each capture is written as; depth maps come with a PNG image and "
                    "sensor.intrinsics",
                    GANTRYCAL_FIELD(capture_format)));
  t.push_back(withCheck(field("--depth-kind", "Output",
                              "z | range: what the depth maps of --format depth_png / depth_tiff store, the depth "
                              "along the optical axis or the distance along each pixel's ray (sensor.depth_kind)",
                              GANTRYCAL_FIELD(depth_kind)),
                        [](const SimulatorOptions& o) {
                          const bool depth_map = o.capture_format == CaptureFileFormat::depth_png ||
                                                 o.capture_format == CaptureFileFormat::depth_tiff;
                          return depth_map || o.depth_kind == filters::DepthKind::z
                                     ? std::string()
                                     : "--depth-kind range is for depth maps: give --format depth_png or depth_tiff "
                                       "(--format " + std::string(toString(o.capture_format)) +
                                           " writes points, whose x y z need no depth kind)";
                        }));
  t.push_back(withCheck(shown(field("--view-margin", "Output", "Every marker must project this far inside every image, px",
                                    GANTRYCAL_FIELD(view_margin_px)),
                              "0.008 * width"),
                        [](const SimulatorOptions& o) {
                          return !o.view_margin_px || *o.view_margin_px >= 0.0
                                     ? std::string()
                                     : "view margin must be >= 0 px (--view-margin)";
                        }));
}

/// Order: the board before the markers read according to it; the noise keys in truth.yaml's
/// order (depth, image, robot, contacts).
Table makeParameters() {
  Table t;
  addSensorParameters(t);
  addBoardParameters(t);
  addRenderParameters(t);
  addRobotAndContactParameters(t);
  addOutputParameters(t);
  return t;
}

#undef GANTRYCAL_FIELD

}  // namespace

const std::vector<SimulatorParameter>& simulatorParameters() {
  static const std::vector<SimulatorParameter> table = makeParameters();
  return table;
}

const std::vector<std::string>& simulatorParameterGroups() {
  static const std::vector<std::string> groups{"Options", "Sensor", "Board", "Image",
                                               "Depth",   "Robot",  "Contacts", "Output"};
  return groups;
}

void checkSimulatorParameters(const SimulatorOptions& o) {
  for (const auto& p : simulatorParameters()) {
    if (!p.check) continue;
    const std::string problem = p.check(o);
    if (!problem.empty()) bad(problem);
  }
}

// ---------------------------------------------------------------------------------------------
// Presets: functions that set fields.

std::vector<std::string> simulatorPresetNames() { return {"good", "paper", "demo", "ideal"}; }

namespace {

/// Noise like the paper's cell, on a clear table.
void paperCell(SimulatorOptions& o) {
  o.render.depth_noise_mm = 0.10;
  o.render.dark_depth_noise_factor = 2.5;
  o.render.dropout_fraction = 0.005;
  o.render.dark_dropout_fraction = 0.01;
  o.holes_per_capture = 2;
  o.hole_radius_px = 10.0;
  o.render.flying_pixel_fraction = 0.6;
  o.clutter_count = 0;  // the paper's table is clear; "good" (and --clutter) put objects on it
  o.render.image_noise_dn = 2.0;
  o.render.blur_sigma_px = 1.0;
  o.render.vignetting = 0.3;
  o.robot_noise_mm = 0.02;
  o.contact_noise_mm = 0.05;
}

/// samples/demo: the paper's cell at 640 x 512.
void demoCell(SimulatorOptions& o) {
  paperCell(o);
  o.width_px = 640;
  o.height_px = 512;
  o.hole_radius_px = 6.0;
  o.render.blur_sigma_px = 0.7;
  o.seed = 20240611;
}

/// No noise of any kind, no blur, no vignetting, no clutter, no flying pixels.
void idealCell(SimulatorOptions& o) {
  o.render.depth_noise_mm = 0.0;
  o.render.dark_depth_noise_factor = 1.0;
  o.render.dropout_fraction = 0.0;
  o.render.flying_pixel_fraction = 0.0;
  o.clutter_count = 0;
  o.render.image_noise_dn = 0.0;
  o.render.blur_sigma_px = 0.0;
  o.render.vignetting = 0.0;
  o.robot_noise_mm = 0.0;
  o.contact_noise_mm = 0.0;
}

}  // namespace

SimulatorOptions simulatorPreset(std::string_view name) {
  SimulatorOptions o;  // "good": the in-class defaults
  if (name == "good") return o;
  if (name == "paper") {
    paperCell(o);
  } else if (name == "demo") {
    demoCell(o);
  } else if (name == "ideal") {
    idealCell(o);
  } else {
    std::string names;
    for (const auto& n : simulatorPresetNames()) names += (names.empty() ? "" : ", ") + n;
    bad("unknown simulator preset '" + std::string(name) + "'; use one of: " + names);
  }
  return o;
}

}  // namespace gantrycal::pipeline
