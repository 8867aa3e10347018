// The simulator's options described once (simulator_options.h): the names of its enums, the
// parameter table (an option table, option_table.h: flag, help, check, truth key), the text
// readers the command line uses, and the presets.
#include <gantrycal/pipeline/simulator_options.h>
#include "simulator_text.h"

#include <algorithm>
#include <cmath>
#include <functional>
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

// The names of the simulator's own enums, each listed once here: toString, parse, the --field and
// --format choices and their messages read them.

const EnumNames<CloudColour>& colourNames() {
  static const EnumNames<CloudColour> names{{CloudColour::rgb, "rgb"},
                                            {CloudColour::rgba, "rgba"},
                                            {CloudColour::intensity, "intensity"},
                                            {CloudColour::image, "image"}};
  return names;
}

const EnumNames<CaptureFileFormat>& formatNames() {
  static const EnumNames<CaptureFileFormat> names{{CaptureFileFormat::pcd, "pcd"},
                                                  {CaptureFileFormat::ply, "ply"},
                                                  {CaptureFileFormat::depth_png, "depth_png"},
                                                  {CaptureFileFormat::depth_tiff, "depth_tiff"}};
  return names;
}

}  // namespace

std::string_view toString(CloudColour colour) { return colourNames().name(colour); }
std::optional<CloudColour> parseCloudColour(std::string_view text) { return colourNames().parse(text); }
std::string_view toString(CaptureFileFormat format) { return formatNames().name(format); }
std::optional<CaptureFileFormat> parseCaptureFileFormat(std::string_view text) { return formatNames().parse(text); }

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
// Text of the command line. Each reader returns the refusal, a message naming the flag ("what")
// and the text as given: "--move '1,2': expected 3 numbers separated by commas".

namespace {

/// Reads "X,Y,Z" (or `n` numbers) into `out`.
Refusal readNumbers(const std::string& text, std::size_t n, const std::string& what, std::vector<double>& out) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) return what + " '" + text + "': '" + item + "' is not a number";
    values.push_back(v);
  }
  if (values.size() != n) {
    return what + " '" + text + "': expected " + std::to_string(n) +
           (n == 1 ? " number" : " numbers separated by commas");
  }
  out = std::move(values);
  return std::nullopt;
}

template <typename T>
Refusal readInteger(const std::string& text, const std::string& what, T& out) {
  try {
    std::size_t used = 0;
    if (!text.empty() && text[0] != '-') {
      const unsigned long long v = std::stoull(text, &used, 10);
      if (used == text.size() && v <= static_cast<unsigned long long>(std::numeric_limits<T>::max())) {
        out = static_cast<T>(v);
        return std::nullopt;
      }
    } else if (std::is_signed_v<T>) {
      const long long v = std::stoll(text, &used, 10);
      if (used == text.size() && v >= static_cast<long long>(std::numeric_limits<T>::min())) {
        out = static_cast<T>(v);
        return std::nullopt;
      }
    }
  } catch (const std::exception&) {
  }
  return what + " '" + text + "': expected an integer";
}

/// How the simulator's flags spell values: whole numbers in decimal, numbers as the stream prints
/// them (6 significant digits), fixed vectors as numbers separated by commas, choices by name;
/// --help shows INT, UINT, FLOAT or TEXT. Refusals name the flag and the text as given.
struct FlagSyntax {
  static Refusal read(const std::string& flag, const std::string& text, int& out) {
    return readInteger(text, flag, out);
  }
  static Refusal read(const std::string& flag, const std::string& text, std::uint64_t& out) {
    return readInteger(text, flag, out);
  }
  static Refusal read(const std::string& flag, const std::string& text, double& out) {
    std::vector<double> v;
    if (Refusal why = readNumbers(text, 1, flag, v)) return why;
    out = v[0];
    return std::nullopt;
  }
  static Refusal read(const std::string& flag, const std::string& text, std::optional<double>& out) {
    double v = 0.0;
    if (Refusal why = read(flag, text, v)) return why;
    out = v;
    return std::nullopt;
  }
  static Refusal read(const std::string&, const std::string& text, std::string& out) {
    out = text;
    return std::nullopt;
  }
  template <int N, int Flags, int MaxRows, int MaxCols>
  static Refusal read(const std::string& flag, const std::string& text, Eigen::Matrix<double, N, 1, Flags, MaxRows, MaxCols>& out) {
    std::vector<double> v;
    if (Refusal why = readNumbers(text, static_cast<std::size_t>(N), flag, v)) return why;
    for (int i = 0; i < N; ++i) out[i] = v[static_cast<std::size_t>(i)];
    return std::nullopt;
  }

  static std::string show(int v) { return std::to_string(v); }
  static std::string show(std::uint64_t v) { return std::to_string(v); }
  static std::string show(double v) { return fmtNumber(v); }
  /// A number whose default follows other options shows none (its row says what it follows).
  static std::string show(const std::optional<double>& v) { return v ? fmtNumber(*v) : std::string(); }
  static std::string show(const std::string& v) { return v; }
  template <int N, int Flags, int MaxRows, int MaxCols>
  static std::string show(const Eigen::Matrix<double, N, 1, Flags, MaxRows, MaxCols>& v) {
    std::string out;
    for (int i = 0; i < N; ++i) out += (i == 0 ? "" : ",") + fmtNumber(v[i]);
    return out;
  }

  /// A number whose default follows other options (std::optional<double>) shows TEXT, as its
  /// shown default is a formula ("TEXT=1.328125 * width").
  template <typename T>
  static std::string typeName(OptionKind, const std::vector<std::string>&) {
    if constexpr (std::is_same_v<T, int>) return "INT";
    if constexpr (std::is_same_v<T, std::uint64_t>) return "UINT";
    if constexpr (std::is_same_v<T, double>) return "FLOAT";
    return "TEXT";
  }
  /// "--pcd 'x': use ascii, binary or binary_compressed".
  static std::string refuseChoice(const std::string& flag, const std::string& text, const std::vector<std::string>& names) {
    return flag + " '" + text + "': use " + joinNames(names, ", ", " or ");
  }
};

Refusal readMarker(const std::string& text, const calib::Board& board, const std::string& what, calib::MarkerRef& out) {
  calib::MarkerRef m;
  const bool charuco = board.pattern == calib::Pattern::charuco;
  std::vector<double> v;
  if (text.find(',') != std::string::npos) {
    if (charuco) return what + " '" + text + "': ChArUco markers are corner ids, e.g. 17";
    if (Refusal why = readNumbers(text, 2, what, v)) return why;
    m.row = static_cast<int>(v[0]);
    m.col = static_cast<int>(v[1]);
    if (m.row != v[0] || m.col != v[1]) return what + " '" + text + "': expected integers";
    out = m;
    return std::nullopt;
  }
  if (Refusal why = readNumbers(text, 1, what, v)) return why;
  const int index = static_cast<int>(v[0]);
  if (index != v[0] || index < 0) return what + " '" + text + "': expected an integer >= 0";
  if (charuco) {
    m.id = index;
  } else {
    m.row = index / board.cols;
    m.col = index % board.cols;
  }
  out = m;
  return std::nullopt;
}

Refusal readContactOffset(const std::string& text, const calib::Board& board, ContactOffset& out) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    return "--contact-offset '" + text + "': expected MARKER:DX,DY,DZ, e.g. 6,0:0,1,0 or #4:0,1,0";
  }
  ContactOffset off;
  const std::string who = text.substr(0, colon);
  if (Refusal why = FlagSyntax::read("--contact-offset", text.substr(colon + 1), off.offset_mm)) return why;
  if (!who.empty() && who[0] == '#') {
    std::vector<double> n;
    if (Refusal why = readNumbers(who.substr(1), 1, "--contact-offset contact number", n)) return why;
    off.contact_number = static_cast<int>(n[0]);
  } else if (Refusal why = readMarker(who, board, "--contact-offset marker", off.marker)) {
    return why;
  }
  out = off;
  return std::nullopt;
}

}  // namespace

calib::MarkerRef parseSimulatorMarker(const std::string& text, const calib::Board& board, const std::string& what) {
  calib::MarkerRef m;
  if (Refusal why = readMarker(text, board, what, m)) bad(*why);
  return m;
}

ContactOffset parseContactOffset(const std::string& text, const calib::Board& board) {
  ContactOffset off;
  if (Refusal why = readContactOffset(text, board, off)) bad(*why);
  return off;
}

// ---------------------------------------------------------------------------------------------
// The table.

namespace {

using Check = std::function<std::string(const SimulatorOptions&)>;

/// "what must be lo to hi unit (--flag)" and its one-sided forms; `open_lo`: above lo (not at).
/// A value check of the table (OptionBinding::checkValue): "" when the value holds.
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
  std::string operator()(double v, const std::string& flag) const { return holds(v) ? std::string() : message(flag); }
};

Range between(double lo, double hi, std::string what, std::string unit = {}) { return {lo, hi, false, std::move(what), std::move(unit)}; }
Range atLeast(double lo, std::string what, std::string unit = {}) {
  return {lo, std::numeric_limits<double>::infinity(), false, std::move(what), std::move(unit)};
}
Range positive(std::string what) { return {0.0, std::numeric_limits<double>::infinity(), true, std::move(what), {}}; }
Range aboveZeroAtMost(double hi, std::string what, std::string unit = {}) {
  return {0.0, hi, true, std::move(what), std::move(unit)};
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

using Table = OptionTable<SimulatorOptions, FlagSyntax>;

/// A marker of --contact / --check, read on the board as the options so far make it.
Refusal readTouchedMarker(const std::string& flag, const std::string& text, const SimulatorOptions& o,
                          calib::MarkerRef& out) {
  return readMarker(text, simulatedBoard(o), flag, out);
}

/// --plate DX,DY,W,D,H; truth.yaml `plate: [dx, dy, w, d, h]` (mm) when there is one. Whether it
/// hides a marker is the scene's check (simulator.cpp), which knows where the board is.
std::string checkPlate(const SimulatorOptions& o) {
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
}

void addPlateParameter(Table& t) {
  NumberRecord<SimulatorOptions> record;
  record.key = "plate";
  record.size = 5;
  record.get = [](const SimulatorOptions& o) {
    if (!o.plate) return std::vector<double>(5, 0.0);
    const PlateOptions& q = *o.plate;
    return std::vector<double>{q.offset_mm.x(), q.offset_mm.y(), q.size_mm.x(), q.size_mm.y(), q.top_mm};
  };
  record.set = [](SimulatorOptions& o, const std::vector<double>& v) {
    o.plate = PlateOptions{{v[0], v[1]}, {v[2], v[3]}, v[4]};
  };
  t.custom("--plate",
           [](const std::string& flag, const std::string& text, SimulatorOptions& o) -> Refusal {
             std::vector<double> v;
             if (Refusal why = readNumbers(text, 5, flag, v)) return why;
             o.plate = PlateOptions{{v[0], v[1]}, {v[2], v[3]}, v[4]};
             return std::nullopt;
           },
           "DX,DY,W,D,H: a flat plate held above the table (a fixture, a clamp plate), W x D mm along base x, y, " +
               fmtNumber(kPlateThicknessMm) +
               " mm thick, its top H mm above the table, centred at the board's centre + "
               "(DX, DY); nearer the sensor than the board, it must hide no marker")
      .in("Board")
      .check(checkPlate)
      .record(record, RecordPresence::when_set);
}

/// --depth-band W[,ANGLE_DEG]; truth.yaml `depth_band: [width_px, angle_deg]` when there is one.
std::string checkDepthBand(const SimulatorOptions& o) {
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
}

void addDepthBandParameter(Table& t) {
  NumberRecord<SimulatorOptions> record;
  record.key = "depth_band";
  record.size = 2;
  record.get = [](const SimulatorOptions& o) {
    return std::vector<double>{o.render.depth_band_width_px, o.render.depth_band_angle_deg};
  };
  record.set = [](SimulatorOptions& o, const std::vector<double>& v) {
    o.render.depth_band_width_px = v[0];
    o.render.depth_band_angle_deg = v[1];
  };
  t.custom("--depth-band",
           [](const std::string& flag, const std::string& text, SimulatorOptions& o) -> Refusal {
             std::vector<double> v;
             if (Refusal why = readNumbers(text, text.find(',') == std::string::npos ? 1 : 2, flag, v)) return why;
             o.render.depth_band_width_px = v[0];
             o.render.depth_band_angle_deg = v.size() > 1 ? v[1] : 0.0;
             return std::nullopt;
           },
           "W[,ANGLE_DEG]: in every capture a straight band W px wide without depth through the image of the "
           "board's centre, at ANGLE deg to the image rows (default 0); the image is unaffected")
      .in("Depth")
      .shown("0")
      .check(checkDepthBand)
      .record(record, RecordPresence::when_set);
}

void addSensorParameters(Table& t) {
  t.integer("--seed", GANTRYCAL_FIELD(seed), "Seed of every random draw (same seed, same bytes)").in("Options");

  t.integer("--width", GANTRYCAL_FIELD(width_px), "Image width, px").in("Sensor").check(checkImageSize);
  t.integer("--height", GANTRYCAL_FIELD(height_px), "Image height, px").in("Sensor");
  t.number("--fx", GANTRYCAL_FIELD(fx_px), "Focal length x, px")
      .in("Sensor")
      .shown("1.328125 * width")
      .check(checkFocal(&SimulatorOptions::fx_px, "fx"));
  t.number("--fy", GANTRYCAL_FIELD(fy_px), "Focal length y, px")
      .in("Sensor")
      .shown("fx")
      .check(checkFocal(&SimulatorOptions::fy_px, "fy"));
  t.number("--cx", GANTRYCAL_FIELD(cx_px), "Principal point x, px (pixel centres at integers)")
      .in("Sensor")
      .shown("(width - 1) / 2")
      .check([](const SimulatorOptions& o) {
        return !o.cx_px || (*o.cx_px >= 0 && *o.cx_px <= o.width_px - 1)
                   ? std::string()
                   : "principal point cx must lie inside the image, 0 to width - 1 (--cx)";
      });
  t.number("--cy", GANTRYCAL_FIELD(cy_px), "Principal point y, px")
      .in("Sensor")
      .shown("(height - 1) / 2")
      .check([](const SimulatorOptions& o) {
        return !o.cy_px || (*o.cy_px >= 0 && *o.cy_px <= o.height_px - 1)
                   ? std::string()
                   : "principal point cy must lie inside the image, 0 to height - 1 (--cy)";
      });
  t.number("--k1", GANTRYCAL_FIELD(k1), "Radial distortion k1 (OpenCV model)")
      .in("Sensor")
      .check([](const SimulatorOptions& o) {
        return std::abs(o.k1) < 2.0 && std::abs(o.k2) < 2.0 ? std::string()
                                                             : "radial distortion |k1|, |k2| must be below 2 (--k1, --k2)";
      });
  t.number("--k2", GANTRYCAL_FIELD(k2), "Radial distortion k2").in("Sensor");
  t.numbers("--tilt", GANTRYCAL_FIELD(sensor_tilt_deg), "RX,RY,RZ: tilt from looking straight down, deg about sensor x, y, z")
      .in("Sensor")
      .check([](const SimulatorOptions& o) {
        return o.sensor_tilt_deg.cwiseAbs().maxCoeff() <= 20.0
                   ? std::string()
                   : "sensor tilt " + fmtVector(o.sensor_tilt_deg) +
                         " deg: each angle must be within +-20 deg of looking straight down (--tilt)";
      });
  t.numbers("--sensor-offset", GANTRYCAL_FIELD(tool_t_sensor_mm), "TX,TY,TZ: the sensor origin in the tool frame, mm")
      .in("Sensor")
      .check([](const SimulatorOptions& o) {
        return o.tool_t_sensor_mm.allFinite() && o.tool_t_sensor_mm.norm() < 1000.0
                   ? std::string()
                   : "tool_t_sensor " + fmtVector(o.tool_t_sensor_mm) + " mm: must be finite and within 1 m (--sensor-offset)";
      });
}

/// The board's pattern and print: their names as calib names them; --print takes '-' for '_' as
/// calib::parsePolarity does.
void addBoardGridParameters(Table& t) {
  using calib::Pattern;
  using calib::Polarity;
  auto name = [](auto v) { return calib::toString(v); };
  t.choice("--pattern", GANTRYCAL_FIELD(board.pattern),
           EnumNames<Pattern>::of({Pattern::chessboard, Pattern::circles, Pattern::asymmetric_circles, Pattern::charuco}, name),
           "chessboard | circles | asymmetric_circles | charuco")
      .in("Board")
      .check(checkBoardOptions);
  t.integer("--rows", GANTRYCAL_FIELD(board.rows), "Markers per column as seen in the image (inner corners / circles)")
      .in("Board");
  t.integer("--cols", GANTRYCAL_FIELD(board.cols), "Markers per row as seen in the image").in("Board");
  t.number("--spacing", GANTRYCAL_FIELD(board.spacing_mm), "Between neighbouring markers, mm (asymmetric circles: within a row)")
      .in("Board");
  t.number("--circle-diameter", GANTRYCAL_FIELD(circle_diameter_mm),
           "Circle diameter, mm; 0: half the spacing (asymmetric: 0.35 of it)")
      .in("Board");
  t.integer("--squares-x", GANTRYCAL_FIELD(board.squares_x), "ChArUco squares along +u").in("Board");
  t.integer("--squares-y", GANTRYCAL_FIELD(board.squares_y), "ChArUco squares along +v").in("Board");
  t.number("--square", GANTRYCAL_FIELD(board.square_mm), "ChArUco square, mm").in("Board");
  t.number("--marker", GANTRYCAL_FIELD(board.marker_mm), "ChArUco marker, mm").in("Board");
  t.text("--dictionary", GANTRYCAL_FIELD(board.dictionary), "ChArUco dictionary (OpenCV name)").in("Board");
  t.choice("--print", GANTRYCAL_FIELD(print),
           EnumNames<Polarity>::of({Polarity::dark_on_light, Polarity::light_on_dark}, name).parsedBy(calib::parsePolarity),
           "dark_on_light | light_on_dark")
      .in("Board");
}

void addBoardParameters(Table& t) {
  addBoardGridParameters(t);
  t.number("--dark-reflectance", GANTRYCAL_FIELD(dark_reflectance), "Reflectance of dark print, 0..1")
      .in("Board")
      .check([](const SimulatorOptions& o) {
        return o.dark_reflectance >= 0.0 && o.dark_reflectance < o.light_reflectance && o.light_reflectance <= 1.0
                   ? std::string()
                   : "reflectances must satisfy 0 <= dark < light <= 1 (--dark-reflectance, --light-reflectance)";
      });
  t.number("--light-reflectance", GANTRYCAL_FIELD(light_reflectance), "Reflectance of light print, 0..1").in("Board");
  t.number("--board-thickness", GANTRYCAL_FIELD(board_thickness_mm), "Board top above the table, mm")
      .in("Board")
      .checkValue(aboveZeroAtMost(100.0, "board thickness", "mm"));
  t.number("--board-margin", GANTRYCAL_FIELD(board_margin_mm), "Plain print around the pattern, mm")
      .in("Board")
      .checkValue(atLeast(0.0, "board margin", "mm"));
  t.number("--board-rotation", GANTRYCAL_FIELD(board_rotation_deg), "In-plane rotation of the board about base Z, deg (|r| <= 30)")
      .in("Board")
      .check([](const SimulatorOptions& o) {
        return std::abs(o.board_rotation_deg) <= 30.0
                   ? std::string()
                   : "board rotation " + fmtNumber(o.board_rotation_deg) +
                         " deg: must be within +-30 deg so that the grid's rows run along image +u (--board-rotation)";
      });
  t.number("--print-scale", GANTRYCAL_FIELD(print_scale),
           "The board as printed against the declared spacing (0.99: printed at 99 %); dataset.yaml keeps the "
           "declared spacing")
      .in("Board")
      .checkValue(between(0.5, 2.0, "print scale"))
      .record("print_scale", RecordPresence::optional);
  t.numbers("--board-offset", GANTRYCAL_FIELD(board_offset_mm), "DX,DY: board centre from the centre of the views, mm")
      .in("Board");
  t.number("--table-z", GANTRYCAL_FIELD(table_z_mm), "Table top, base z mm").in("Board");
  t.number("--table-reflectance", GANTRYCAL_FIELD(table_reflectance), "Reflectance of the table, 0..1")
      .in("Board")
      .checkValue(between(0.0, 1.0, "table reflectance"));
  t.integer("--clutter", GANTRYCAL_FIELD(clutter_count), "Boxes and cylinders on the table")
      .in("Board")
      .checkValue(between(0.0, 20.0, "clutter count"));
  addPlateParameter(t);
}

/// Depth, in the order of truth.yaml's noise keys.
void addDepthParameters(Table& t) {
  t.number("--depth-noise", GANTRYCAL_FIELD(render.depth_noise_mm), "Depth noise sigma along the viewing ray on light print, mm")
      .in("Depth")
      .checkValue(between(0.0, 50.0, "depth noise", "mm"))
      .record("depth_noise_mm");
  t.number("--depth-scale", GANTRYCAL_FIELD(render.depth_scale),
           "The sensor's metric scale: every point is this times the true one about the sensor (0.995: lengths 0.5 % "
           "short)")
      .in("Depth")
      .checkValue(between(0.5, 2.0, "depth scale"))
      .record("depth_scale", RecordPresence::optional);
  t.numbers("--sensor-stretch", GANTRYCAL_FIELD(render.sensor_stretch),
            "SX,SY,SZ: the sensor's scale along its own x, y, z axes (on top of --depth-scale)")
      .in("Depth")
      .check([](const SimulatorOptions& o) {
        return (o.render.sensor_stretch.array() > 0.5).all() && (o.render.sensor_stretch.array() < 2.0).all()
                   ? std::string()
                   : "sensor stretch factors must be between 0.5 and 2 (--sensor-stretch)";
      })
      .record("sensor_stretch", RecordPresence::optional);
  t.number("--dark-depth-noise-factor", GANTRYCAL_FIELD(render.dark_depth_noise_factor), "Depth noise multiplier on dark print")
      .in("Depth")
      .checkValue(atLeast(0.0, "dark depth noise factor"))
      .record("dark_depth_noise_factor");
  t.number("--dropouts", GANTRYCAL_FIELD(render.dropout_fraction), "Fraction of pixels with no point")
      .in("Depth")
      .checkValue(between(0.0, 1.0, "dropout fraction"))
      .record("dropout_fraction");
  t.number("--dark-dropouts", GANTRYCAL_FIELD(render.dark_dropout_fraction), "Extra dropout fraction on dark print")
      .in("Depth")
      .checkValue(between(0.0, 1.0, "dark dropout fraction"))
      .record("dark_dropout_fraction");
  t.number("--light-dropouts", GANTRYCAL_FIELD(render.light_dropout_fraction),
           "Extra dropout fraction on light print (its IR saturates the camera)")
      .in("Depth")
      .checkValue(between(0.0, 1.0, "light dropout fraction"))
      .record("light_dropout_fraction", RecordPresence::when_set);
  t.integer("--holes", GANTRYCAL_FIELD(holes_per_capture), "NaN hole blobs per capture, at random places")
      .in("Depth")
      .checkValue(between(0.0, 1000.0, "holes per capture"))
      .record("holes_per_capture");
  t.integer("--holes-on-markers", GANTRYCAL_FIELD(holes_on_markers_per_capture), "NaN hole blobs per capture over random markers")
      .in("Depth")
      .checkValue(atLeast(0.0, "holes on markers"))
      .record("holes_on_markers_per_capture");
  t.number("--hole-radius", GANTRYCAL_FIELD(hole_radius_px), "Mean hole radius, px")
      .in("Depth")
      .checkValue(positive("hole radius"))
      .record("hole_radius_px");
  addDepthBandParameter(t);
  t.number("--flying-pixels", GANTRYCAL_FIELD(render.flying_pixel_fraction),
           "Fraction of depth-edge pixels that mix fore- and background")
      .in("Depth")
      .checkValue(between(0.0, 1.0, "flying pixel fraction"))
      .record("flying_pixel_fraction");
  t.number("--flying-step", GANTRYCAL_FIELD(render.flying_pixel_min_step_mm), "Depth step within a pixel that makes an edge, mm")
      .in("Depth")
      .checkValue(positive("flying pixel depth step"));
}

/// The image, in the order of truth.yaml's noise keys.
void addImageParameters(Table& t) {
  t.number("--image-noise", GANTRYCAL_FIELD(render.image_noise_dn), "Image noise sigma, 8-bit grey levels")
      .in("Image")
      .checkValue(atLeast(0.0, "image noise", "grey levels"))
      .record("image_noise_dn");
  t.number("--blur", GANTRYCAL_FIELD(render.blur_sigma_px), "Optical blur sigma, px")
      .in("Image")
      .checkValue(between(0.0, 20.0, "blur sigma", "px"))
      .record("blur_sigma_px");
  t.number("--vignetting", GANTRYCAL_FIELD(render.vignetting), "Brightness lost in the image corners, 0..0.9")
      .in("Image")
      .checkValue(between(0.0, 0.9, "vignetting"))
      .record("vignetting");
  t.integer("--supersample", GANTRYCAL_FIELD(render.supersample), "Rays per pixel along each axis (anti-aliasing)")
      .in("Image")
      .checkValue(between(1.0, 8.0, "supersampling", "rays per axis"))
      .record("supersample");
  t.number("--brightness", GANTRYCAL_FIELD(render.brightness_dn), "Grey level of light print at the image centre (8-bit)")
      .in("Image")
      .checkValue(aboveZeroAtMost(255.0, "brightness"));
  t.integer("--image-bits", GANTRYCAL_FIELD(render.image_bits), "8 or 16")
      .in("Image")
      .check([](const SimulatorOptions& o) {
        return o.render.image_bits == 8 || o.render.image_bits == 16 ? std::string()
                                                                     : "image bits must be 8 or 16 (--image-bits)";
      });
}

/// Where the robot is and how the sensor is mounted.
void addRobotParameters(Table& t) {
  t.numbers("--robot-origin", GANTRYCAL_FIELD(robot_origin_mm), "X,Y,Z: reported TCP of the first capture, mm")
      .in("Robot")
      .check([](const SimulatorOptions& o) {
        return o.robot_origin_mm.allFinite() ? std::string() : "robot origin must be finite (--robot-origin)";
      });
  t.list("--move", GANTRYCAL_FIELD(moves_mm),
         [](const std::string& flag, const std::string& text, const SimulatorOptions&, Eigen::Vector3d& move) {
           return FlagSyntax::read(flag, text, move);
         },
         "X,Y,Z: one more capture, translated from the origin, mm (repeat; default 60,0,0 and 0,60,0)")
      .in("Robot")
      .check(checkMoves);
  t.choice("--mounting", GANTRYCAL_FIELD(eye_to_hand), EnumNames<bool>{{false, "eye_in_hand"}, {true, "eye_to_hand"}},
           "eye_in_hand (the sensor on the head, moved by --move) | eye_to_hand (the sensor fixed above the table "
           "where the head's first capture would put it; --views captures of the static board, no moves)",
           [](const std::string& text) { return "--mounting: use eye_in_hand or eye_to_hand, got '" + text + "'"; })
      .in("Robot");
  t.integer("--views", GANTRYCAL_FIELD(views), "eye_to_hand: captures of the static board (their noise averages)")
      .in("Robot")
      .checkValue(between(1.0, 100.0, "views"));
}

/// The touched markers, then robot and contact noise and the gantry's errors: the order of
/// truth.yaml's noise keys.
void addContactParameters(Table& t) {
  t.integer("--contacts", GANTRYCAL_FIELD(contact_count), "Number of contacts chosen spread over the board (when no --contact)")
      .in("Contacts");
  t.list("--contact", GANTRYCAL_FIELD(contact_markers), readTouchedMarker,
         "R,C (or a ChArUco id): a marker touched to solve (repeat)")
      .in("Contacts")
      .check(checkTouches);
  t.integer("--checks", GANTRYCAL_FIELD(check_count), "Number of checks drawn among the other markers (when no --check)")
      .in("Contacts");
  t.list("--check", GANTRYCAL_FIELD(check_markers), readTouchedMarker,
         "R,C (or a ChArUco id): a marker touched only to check (repeat)")
      .in("Contacts");
  t.number("--robot-noise", GANTRYCAL_FIELD(robot_noise_mm), "Positioning noise sigma per axis, mm")
      .in("Robot")
      .checkValue(atLeast(0.0, "robot noise", "mm"))
      .record("robot_noise_mm");
  t.number("--contact-noise", GANTRYCAL_FIELD(contact_noise_mm), "Contact noise sigma per axis, mm")
      .in("Contacts")
      .checkValue(atLeast(0.0, "contact noise", "mm"))
      .record("contact_noise_mm");
  t.numbers("--gantry-scale-ppm", GANTRYCAL_FIELD(gantry_scale_error_ppm), "SX,SY,SZ: scale errors of the gantry's axes, ppm")
      .in("Robot")
      .check([](const SimulatorOptions& o) {
        return o.gantry_scale_error_ppm.cwiseAbs().maxCoeff() <= 1e4
                   ? std::string()
                   : "gantry scale errors must be within +-10000 ppm (--gantry-scale-ppm)";
      })
      .record("gantry_scale_error_ppm");
  t.numbers("--gantry-nonortho-deg", GANTRYCAL_FIELD(gantry_nonorthogonality_deg),
            "XY,XZ,YZ: non-orthogonality of the gantry's axes, deg")
      .in("Robot")
      .check([](const SimulatorOptions& o) {
        return o.gantry_nonorthogonality_deg.cwiseAbs().maxCoeff() <= 5.0
                   ? std::string()
                   : "gantry non-orthogonality must be within +-5 deg per axis pair (--gantry-nonortho-deg)";
      })
      .record("gantry_nonorthogonality_deg");
  t.list("--contact-offset", GANTRYCAL_FIELD(contact_offsets),
         [](const std::string&, const std::string& text, const SimulatorOptions& o, ContactOffset& offset) {
           return readContactOffset(text, simulatedBoard(o), offset);
         },
         "MARKER:DX,DY,DZ or #N:DX,DY,DZ: add an offset (mm) to what the robot reports when touching that marker, "
         "or the N-th contact (repeat; e.g. '#4:0,1,0' = contact 4 by Y+1 mm)")
      .in("Contacts");
}

/// A list of C angles given by `flag`, each within +-100000 deg, none given twice (0.01 deg
/// apart at least), and each passing `also` (its message, or empty), in the order given: the first
/// problem, or empty.
std::string checkCAngles(const std::vector<double>& deg, const std::string& flag,
                         const std::function<std::string(double)>& also = {}) {
  for (std::size_t i = 0; i < deg.size(); ++i) {
    const double c = deg[i];
    if (!(std::abs(c) <= 1e5)) return "C angles must be within +-100000 deg (" + flag + ")";
    if (also) {
      if (std::string why = also(c); !why.empty()) return why;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (std::abs(deg[j] - c) < 0.01) return flag + " " + fmtNumber(c) + " is given twice";
    }
  }
  return std::string();
}

/// The C axis, before or after the sensor (docs/simulator.md, "A C axis").
void addCAxisParameters(Table& t) {
  t.custom("--c-axis",
           [](const std::string&, const std::string& text, SimulatorOptions& o) -> Refusal {
             if (text != "none" && text != "before_c" && text != "after_c") {
               return "--c-axis: use none, before_c or after_c, got '" + text + "'";
             }
             o.c_axis = text != "none";
             o.c_sensor_after = text == "after_c";
             return std::nullopt;
           },
           "none | before_c | after_c: a rotary C axis turning the tool only (the sensor on the Z carriage), or the "
           "tool and the sensor (after_c: the captures also at every --c-capture-angle); the first contact's "
           "marker is touched at every --c-angle, each check at an angle drawn over the turn")
      .in("C axis")
      .shown("none");
  t.numbers("--c-offset", GANTRYCAL_FIELD(c_offset_mm), "X,Y,Z: the TCP from the C axis at C = 0, base, mm")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        return o.c_offset_mm.allFinite() && o.c_offset_mm.norm() <= 500.0
                   ? std::string()
                   : "the TCP's offset from the C axis must be within 500 mm (--c-offset)";
      });
  t.numbers("--c-tilt", GANTRYCAL_FIELD(c_tilt_deg), "TX,TY: the C axis's lean from base +Z towards +X and +Y, deg")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        return o.c_tilt_deg.allFinite() && o.c_tilt_deg.cwiseAbs().maxCoeff() <= 10.0
                   ? std::string()
                   : "the C axis's tilt must be within +-10 deg each way (--c-tilt)";
      });
  t.number("--c-scale", GANTRYCAL_FIELD(c_encoder_scale),
           "The C angle turned per degree the encoder reads (1 exact; -1: C counted the other way)")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        return std::abs(std::abs(o.c_encoder_scale) - 1.0) <= 0.2
                   ? std::string()
                   : "the C encoder's scale must be within 0.8 to 1.2 (or -1.2 to -0.8: counted the other way) (--c-scale)";
      });
  t.list("--c-angle", GANTRYCAL_FIELD(c_angles_deg),
         [](const std::string& flag, const std::string& text, const SimulatorOptions&, double& deg) {
           return FlagSyntax::read(flag, text, deg);
         },
         "DEG: a C angle the first contact's marker is touched at (repeat; default 0, 60, 120, 180, 240, 300)")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        // Distinct: dataset.yaml refuses one marker touched twice at one angle.
        const std::string wrong = checkCAngles(o.c_angles_deg, "--c-angle");
        if (!wrong.empty()) return wrong;
        return o.c_angles_deg.empty() ? std::string("give at least one --c-angle") : std::string();
      });
  t.list("--c-capture-angle", GANTRYCAL_FIELD(c_capture_angles_deg),
         [](const std::string& flag, const std::string& text, const SimulatorOptions&, double& deg) {
           return FlagSyntax::read(flag, text, deg);
         },
         "DEG: with --c-axis after_c, a C angle the origin and the first move are captured at again (repeat; "
         "default 90, 180, 270; the robot moved to keep the sensor over the board)")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        const std::string wrong = checkCAngles(o.c_capture_angles_deg, "--c-capture-angle", [](double c) {
          if (std::abs(c) >= 0.01) return std::string();
          return std::string("--c-capture-angle 0: the captures at C = 0 are the origin and the moves");
        });
        if (!wrong.empty()) return wrong;
        if (!(o.c_axis && o.c_sensor_after) && o.c_capture_angles_deg != SimulatorOptions{}.c_capture_angles_deg) {
          return std::string("--c-capture-angle needs --c-axis after_c (the sensor turning with the tool)");
        }
        return o.c_sensor_after && o.c_capture_angles_deg.empty() ? std::string("give at least one --c-capture-angle")
                                                                    : std::string();
      });
  t.list("--c-still-angle", GANTRYCAL_FIELD(c_still_angles_deg),
         [](const std::string& flag, const std::string& text, const SimulatorOptions&, double& deg) {
           return FlagSyntax::read(flag, text, deg);
         },
         "DEG: with --c-axis after_c, a C angle the origin is captured at again without moving the robot "
         "(repeat; none by default): two captures at one stop, from which c_axis: {sensor: auto} tells the mounting")
      .in("C axis")
      .check([](const SimulatorOptions& o) {
        const std::string wrong = checkCAngles(o.c_still_angles_deg, "--c-still-angle", [](double c) {
          if (std::abs(std::remainder(c, 360.0)) >= 0.01) return std::string();
          return std::string("--c-still-angle ") + fmtNumber(c) + ": the origin at C = 0 is captured already";
        });
        if (!wrong.empty()) return wrong;
        if (!(o.c_axis && o.c_sensor_after) && !o.c_still_angles_deg.empty()) {
          return std::string("--c-still-angle needs --c-axis after_c (the sensor turning with the tool)");
        }
        return std::string();
      });
}

/// What is written, and how; the choices named as their layers name them (filters::toString).
void addOutputParameters(Table& t) {
  using filters::CloudUnits;
  using filters::DepthKind;
  using filters::PcdDataFormat;
  auto name = [](auto v) { return filters::toString(v); };
  t.choice("--cloud-units", GANTRYCAL_FIELD(cloud_units), EnumNames<CloudUnits>::of({CloudUnits::mm, CloudUnits::m}, name),
           "mm | m: unit of x y z in the PCD files")
      .in("Output")
      .check([](const SimulatorOptions& o) {
        return o.cloud_units == CloudUnits::mm || o.cloud_units == CloudUnits::m ? std::string()
                                                                                 : "cloud units must be mm or m (--cloud-units)";
      });
  t.choice("--pcd", GANTRYCAL_FIELD(pcd_encoding),
           EnumNames<PcdDataFormat>::of({PcdDataFormat::ascii, PcdDataFormat::binary, PcdDataFormat::binary_compressed}, name),
           "ascii | binary | binary_compressed")
      .in("Output");
  t.choice("--field", GANTRYCAL_FIELD(cloud_colour), colourNames(), "rgb | rgba | intensity | image (x y z cloud + separate PNG)")
      .in("Output");
  t.choice("--format", GANTRYCAL_FIELD(capture_format), formatNames(),
           "pcd | ply (organized binary PLY) | depth_png (16-bit PNG, 0.1 mm) | depth_tiff (float TIFF, metres): what "
           "each capture is written as; depth maps come with a PNG image and sensor.intrinsics")
      .in("Output");
  t.choice("--depth-kind", GANTRYCAL_FIELD(depth_kind), EnumNames<DepthKind>::of({DepthKind::z, DepthKind::range}, name),
           "z | range: what the depth maps of --format depth_png / depth_tiff store, the depth along the optical axis "
           "or the distance along each pixel's ray (sensor.depth_kind)",
           [](const std::string& text) {
             return "--depth-kind '" + text + "': use z (along the optical axis) or range (along each pixel's ray)";
           })
      .in("Output")
      .check([](const SimulatorOptions& o) {
        const bool depth_map =
            o.capture_format == CaptureFileFormat::depth_png || o.capture_format == CaptureFileFormat::depth_tiff;
        return depth_map || o.depth_kind == DepthKind::z
                   ? std::string()
                   : "--depth-kind range is for depth maps: give --format depth_png or depth_tiff (--format " +
                         std::string(toString(o.capture_format)) + " writes points, whose x y z need no depth kind)";
      });
  t.number("--view-margin", GANTRYCAL_FIELD(view_margin_px), "Every marker must project this far inside every image, px")
      .in("Output")
      .shown("0.008 * width")
      .check([](const SimulatorOptions& o) {
        return !o.view_margin_px || *o.view_margin_px >= 0.0 ? std::string() : "view margin must be >= 0 px (--view-margin)";
      });
}

/// Order: the board before the markers read according to it; the noise keys in truth.yaml's
/// order (depth, image, robot, contacts).
Table makeParameters() {
  Table t;
  addSensorParameters(t);
  addBoardParameters(t);
  addDepthParameters(t);
  addImageParameters(t);
  addRobotParameters(t);
  addContactParameters(t);
  addCAxisParameters(t);
  addOutputParameters(t);
  return t;
}

#undef GANTRYCAL_FIELD

}  // namespace

const std::vector<SimulatorParameter>& simulatorParameters() {
  static const Table table = makeParameters();
  return table.options();
}

const std::vector<std::string>& simulatorParameterGroups() {
  static const std::vector<std::string> groups{"Options", "Sensor", "Board", "Image",
                                               "Depth",   "Robot",  "Contacts", "C axis", "Output"};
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
