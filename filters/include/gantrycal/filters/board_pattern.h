#pragma once
// The printed calibration board, as the per-capture stages (filters/) see it.
// The pipeline maps its dataset model (pipeline::Board) onto this struct; a PCL user fills it in
// directly. Marker order follows docs/dataset-format.md: a grid of `rows x cols` as seen in the
// image, column index along image +u, row index along image +v, [0, 0] top-left; ChArUco
// markers are named by their corner id.
#include <Eigen/Core>

#include <string>
#include <string_view>

namespace gantrycal {

enum class PatternType { chessboard, circles, asymmetric_circles, charuco };

/// "chessboard", "circles", "asymmetric_circles", "charuco".
std::string_view toString(PatternType pattern);

struct BoardPattern {
  PatternType pattern = PatternType::chessboard;
  /// Markers per column / per row as seen in the image (chessboards: inner corners; circle
  /// grids: circles; asymmetric circles: circles of one staggered row). Unused for ChArUco.
  int rows = 0;
  int cols = 0;
  /// Between neighbouring markers, mm. Asymmetric circles: between neighbouring circles of one
  /// row (OpenCV's 2 x square size); the next row is shifted by half of it, spacing/2 lower.
  double spacing_mm = 0.0;
  // ChArUco only: squares_x x squares_y squares of square_mm, ArUco markers of marker_mm,
  // dictionary by its OpenCV name (e.g. "DICT_6X6_250").
  int squares_x = 0;
  int squares_y = 0;
  double square_mm = 0.0;
  double marker_mm = 0.0;
  std::string dictionary;

  static BoardPattern chessboard(int rows, int cols, double spacing_mm);
  static BoardPattern circles(int rows, int cols, double spacing_mm);
  static BoardPattern asymmetricCircles(int rows, int cols, double spacing_mm);
  static BoardPattern charuco(int squares_x, int squares_y, double square_mm, double marker_mm,
                              std::string dictionary);

  bool isGrid() const { return pattern != PatternType::charuco; }

  /// Number of markers of the board: rows * cols, ChArUco: its inner corners
  /// (squares_x - 1) * (squares_y - 1).
  int markerCount() const;

  /// Empty when the description is usable, otherwise what is wrong with it and what to set.
  std::string validate() const;

  /// Position of a marker on the board, in a board frame whose x axis runs along the columns and
  /// y along the rows (mm, z = 0). Grids: marker [row, col]; ChArUco: corner `id` (row and col
  /// ignored). `row_shift_sign` (+1 or -1): asymmetric grids only, whether odd rows are shifted
  /// towards +x or -x by spacing/2 relative to even rows; the extraction stage reports it.
  Eigen::Vector2d boardPosition(int row, int col, int id = -1, int row_shift_sign = +1) const;

  /// The marker's integer index: row * cols + col for grids, the corner id for ChArUco.
  int index(int row, int col, int id = -1) const { return isGrid() ? row * cols + col : id; }
};

}  // namespace gantrycal
