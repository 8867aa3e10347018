#include <gantrycal/filters/board_pattern.h>
#include <gantrycal/filters/marker_point.h>

#include <algorithm>
#include <sstream>
#include <utility>

namespace gantrycal {

std::string_view toString(PatternType pattern) {
  switch (pattern) {
    case PatternType::chessboard: return "chessboard";
    case PatternType::circles: return "circles";
    case PatternType::asymmetric_circles: return "asymmetric_circles";
    case PatternType::charuco: return "charuco";
  }
  return "unknown";
}

std::string_view toString(MarkerStatus status) {
  switch (status) {
    case MarkerStatus::ok: return "ok";
    case MarkerStatus::not_measured: return "not_measured";
    case MarkerStatus::nan_neighbour: return "nan_neighbour";
    case MarkerStatus::outside_cloud: return "outside_cloud";
    case MarkerStatus::no_valid_rays: return "no_valid_rays";
    case MarkerStatus::ray_misses_plane: return "ray_misses_plane";
  }
  return "unknown";
}

namespace {
BoardPattern grid(PatternType type, int rows, int cols, double spacing_mm) {
  BoardPattern b;
  b.pattern = type;
  b.rows = rows;
  b.cols = cols;
  b.spacing_mm = spacing_mm;
  return b;
}
}  // namespace

BoardPattern BoardPattern::chessboard(int rows, int cols, double spacing_mm) {
  return grid(PatternType::chessboard, rows, cols, spacing_mm);
}
BoardPattern BoardPattern::circles(int rows, int cols, double spacing_mm) {
  return grid(PatternType::circles, rows, cols, spacing_mm);
}
BoardPattern BoardPattern::asymmetricCircles(int rows, int cols, double spacing_mm) {
  return grid(PatternType::asymmetric_circles, rows, cols, spacing_mm);
}
BoardPattern BoardPattern::charuco(int squares_x, int squares_y, double square_mm, double marker_mm,
                                   std::string dictionary) {
  BoardPattern b;
  b.pattern = PatternType::charuco;
  b.squares_x = squares_x;
  b.squares_y = squares_y;
  b.square_mm = square_mm;
  b.marker_mm = marker_mm;
  b.spacing_mm = square_mm;
  b.dictionary = std::move(dictionary);
  // Inner corners as a grid, for information (rows x cols of corner ids).
  b.rows = squares_y - 1;
  b.cols = squares_x - 1;
  return b;
}

int BoardPattern::markerCount() const {
  if (pattern == PatternType::charuco) return std::max(0, squares_x - 1) * std::max(0, squares_y - 1);
  return rows * cols;
}

std::string BoardPattern::validate() const {
  std::ostringstream os;
  if (pattern == PatternType::charuco) {
    if (squares_x < 2 || squares_y < 2)
      os << "a ChArUco board needs squares_x and squares_y >= 2 (got " << squares_x << " x " << squares_y << ")";
    else if (!(square_mm > 0) || !(marker_mm > 0) || marker_mm >= square_mm)
      os << "a ChArUco board needs 0 < marker_mm < square_mm (got marker " << marker_mm << " mm, square "
         << square_mm << " mm)";
    else if (dictionary.empty())
      os << "a ChArUco board needs its dictionary (OpenCV name, e.g. DICT_6X6_250)";
    return os.str();
  }
  const int min_rows = pattern == PatternType::asymmetric_circles ? 3 : 2;
  if (rows < min_rows || cols < 2)
    os << "a " << toString(pattern) << " board needs rows >= " << min_rows << " and cols >= 2 (got " << rows
       << " x " << cols << "; count markers as seen in the image"
       << (pattern == PatternType::chessboard ? ", inner corners for a chessboard)" : ")");
  else if (!(spacing_mm > 0))
    os << "the board's spacing must be > 0 mm (got " << spacing_mm << ")";
  return os.str();
}

Eigen::Vector2d BoardPattern::boardPosition(int row, int col, int id, int row_shift_sign) const {
  switch (pattern) {
    case PatternType::chessboard:
    case PatternType::circles:
      return {col * spacing_mm, row * spacing_mm};
    case PatternType::asymmetric_circles:
      // OpenCV's asymmetric grid: rows spacing/2 apart, odd rows shifted by spacing/2.
      return {col * spacing_mm + ((row % 2) ? 0.5 * spacing_mm * (row_shift_sign >= 0 ? 1 : -1) : 0.0),
              row * 0.5 * spacing_mm};
    case PatternType::charuco: {
      // OpenCV's CharucoBoard: corner id = y * (squares_x - 1) + x at ((x + 1), (y + 1)) squares.
      const int per_row = std::max(1, squares_x - 1);
      return {(id % per_row + 1) * square_mm, (id / per_row + 1) * square_mm};
    }
  }
  return {0, 0};
}

}  // namespace gantrycal
