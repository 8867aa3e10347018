// The printed board (board.h): names, indexing and marker positions.
#include "gantrycal/calib/board.h"

#include <algorithm>
#include <sstream>
#include <utility>

namespace gantrycal::calib {

std::string_view toString(Pattern pattern) {
  switch (pattern) {
    case Pattern::chessboard: return "chessboard";
    case Pattern::circles: return "circles";
    case Pattern::asymmetric_circles: return "asymmetric_circles";
    case Pattern::charuco: return "charuco";
  }
  return "unknown";
}

std::optional<Pattern> parsePattern(std::string_view text) {
  for (Pattern p : {Pattern::chessboard, Pattern::circles, Pattern::asymmetric_circles, Pattern::charuco}) {
    if (text == toString(p)) return p;
  }
  return std::nullopt;
}

std::string patternChoices() { return "chessboard, circles, asymmetric_circles or charuco"; }

std::string_view toString(Polarity polarity) {
  switch (polarity) {
    case Polarity::automatic: return "auto";
    case Polarity::dark_on_light: return "dark_on_light";
    case Polarity::light_on_dark: return "light_on_dark";
  }
  return "unknown";
}

std::optional<Polarity> parsePolarity(std::string_view text) {
  std::string t(text);
  std::replace(t.begin(), t.end(), '-', '_');
  if (t == "auto") return Polarity::automatic;
  if (t == "dark_on_light") return Polarity::dark_on_light;
  if (t == "light_on_dark") return Polarity::light_on_dark;
  return std::nullopt;
}

std::string MarkerRef::toString() const {
  if (isId()) return std::to_string(id);
  return "[" + std::to_string(row) + ", " + std::to_string(col) + "]";
}

const std::vector<std::string_view>& arucoDictionaryNames() {
  // OpenCV 4.6, modules/aruco/include/opencv2/aruco/dictionary.hpp, PREDEFINED_DICTIONARY_NAME.
  static const std::vector<std::string_view> names = {
      "DICT_4X4_50",         "DICT_4X4_100",       "DICT_4X4_250",       "DICT_4X4_1000",
      "DICT_5X5_50",         "DICT_5X5_100",       "DICT_5X5_250",       "DICT_5X5_1000",
      "DICT_6X6_50",         "DICT_6X6_100",       "DICT_6X6_250",       "DICT_6X6_1000",
      "DICT_7X7_50",         "DICT_7X7_100",       "DICT_7X7_250",       "DICT_7X7_1000",
      "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9", "DICT_APRILTAG_36h10",
      "DICT_APRILTAG_36h11"};
  return names;
}

std::optional<int> arucoDictionaryId(std::string_view name) {
  const auto& names = arucoDictionaryNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<int>(it - names.begin());
}

namespace {
Board grid(Pattern type, int rows, int cols, double spacing_mm) {
  Board b;
  b.pattern = type;
  b.rows = rows;
  b.cols = cols;
  b.spacing_mm = spacing_mm;
  return b;
}
}  // namespace

Board Board::chessboard(int rows, int cols, double spacing_mm) {
  return grid(Pattern::chessboard, rows, cols, spacing_mm);
}
Board Board::circles(int rows, int cols, double spacing_mm) { return grid(Pattern::circles, rows, cols, spacing_mm); }
Board Board::asymmetricCircles(int rows, int cols, double spacing_mm) {
  return grid(Pattern::asymmetric_circles, rows, cols, spacing_mm);
}
Board Board::charuco(int squares_x, int squares_y, double square_mm, double marker_mm, std::string dictionary) {
  Board b;
  b.pattern = Pattern::charuco;
  b.squares_x = squares_x;
  b.squares_y = squares_y;
  b.square_mm = square_mm;
  b.marker_mm = marker_mm;
  b.spacing_mm = square_mm;
  b.dictionary = std::move(dictionary);
  // The inner corners form a grid of squares_y - 1 rows and squares_x - 1 columns; corner id =
  // row * (squares_x - 1) + col.
  b.rows = squares_y - 1;
  b.cols = squares_x - 1;
  return b;
}

int Board::markerCount() const { return std::max(0, rows) * std::max(0, cols); }

MarkerRef Board::marker(int index) const {
  MarkerRef ref;
  if (!isGrid()) {
    ref.id = index;
  } else if (cols > 0) {
    ref.row = index / cols;
    ref.col = index % cols;
  }
  return ref;
}

bool Board::contains(const MarkerRef& m) const {
  if (!isGrid()) return m.isId() && m.id < markerCount();
  return !m.isId() && m.row >= 0 && m.row < rows && m.col >= 0 && m.col < cols;
}

std::string Board::validate() const {
  std::ostringstream os;
  if (pattern == Pattern::charuco) {
    if (squares_x < 2 || squares_y < 2)
      os << "a ChArUco board needs squares_x and squares_y >= 2 (got " << squares_x << " x " << squares_y << ")";
    else if (!(square_mm > 0) || !(marker_mm > 0) || marker_mm >= square_mm)
      os << "a ChArUco board needs 0 < marker_mm < square_mm (got marker " << marker_mm << " mm, square "
         << square_mm << " mm)";
    else if (dictionary.empty())
      os << "a ChArUco board needs its dictionary (OpenCV name, e.g. DICT_6X6_250)";
    else if (!arucoDictionaryId(dictionary))
      os << "unknown ArUco dictionary '" << dictionary << "'; use an OpenCV name such as DICT_6X6_250 or DICT_5X5_100";
    else if (rows != squares_y - 1 || cols != squares_x - 1)
      os << "a ChArUco board's rows and cols are its inner corners, squares_y - 1 and squares_x - 1 (got " << rows
         << " x " << cols << " for " << squares_x << " x " << squares_y << " squares); make it with Board::charuco()";
    return os.str();
  }
  const int min_rows = pattern == Pattern::asymmetric_circles ? 3 : 2;
  if (rows < min_rows || cols < 2)
    os << "a " << toString(pattern) << " board needs rows >= " << min_rows << " and cols >= 2 (got " << rows
       << " x " << cols << "; count markers as seen in the image"
       << (pattern == Pattern::chessboard ? ", inner corners for a chessboard)" : ")");
  else if (!(spacing_mm > 0))
    os << "the board's spacing must be > 0 mm (got " << spacing_mm << ")";
  return os.str();
}

Eigen::Vector2d Board::position(const MarkerRef& m, int row_shift_sign) const {
  switch (pattern) {
    case Pattern::chessboard:
    case Pattern::circles:
      return {m.col * spacing_mm, m.row * spacing_mm};
    case Pattern::asymmetric_circles:
      // OpenCV's asymmetric grid: rows spacing/2 apart, odd rows shifted by spacing/2.
      return {m.col * spacing_mm + ((m.row % 2) ? 0.5 * spacing_mm * (row_shift_sign >= 0 ? 1 : -1) : 0.0),
              m.row * 0.5 * spacing_mm};
    case Pattern::charuco: {
      // OpenCV's CharucoBoard: corner id = y * (squares_x - 1) + x lies at ((x + 1), (y + 1))
      // squares from the board's top-left corner (CharucoBoard::chessboardCorners).
      const int per_row = std::max(1, cols);
      return {(m.id % per_row + 1) * square_mm, (m.id / per_row + 1) * square_mm};
    }
  }
  return {0, 0};
}

Eigen::Vector2d Board::gridExtentMm() const {
  return {std::max(0, cols - 1) * spacing_mm, std::max(0, rows - 1) * rowPitchMm()};
}

std::string Board::describe() const {
  std::ostringstream os;
  if (pattern == Pattern::charuco) {
    os << squares_x << " x " << squares_y << " ChArUco (" << dictionary << "), " << square_mm << " mm squares";
  } else {
    os << rows << " x " << cols << " " << toString(pattern)
       << (pattern == Pattern::chessboard ? " (inner corners)" : "") << ", " << spacing_mm << " mm";
  }
  return os.str();
}

}  // namespace gantrycal::calib
