#pragma once
// The printed calibration board: the one model every layer uses (the dataset parser, the
// per-capture stages, the solver's checks, the simulator and the apps).
//
// Marker order (docs/dataset-format.md, "Which marker is which"): a grid of `rows x cols` as seen
// in the image of the first capture, column index along image +u, row index along image +v,
// [0, 0] top-left. Chessboards count inner corners, circle grids circles; ChArUco markers are
// named by their corner id (OpenCV's CharucoBoard numbering).
//
// Board frame: x along the columns, y along the rows, z = 0 on the printed surface, mm.
#include <Eigen/Core>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::calib {

enum class Pattern { chessboard, circles, asymmetric_circles, charuco };

/// "chessboard", "circles", "asymmetric_circles", "charuco".
std::string_view toString(Pattern pattern);
std::optional<Pattern> parsePattern(std::string_view text);
/// "chessboard, circles, asymmetric_circles or charuco", for messages.
std::string patternChoices();

/// How the board is printed. `automatic` is only a request to a detector ("try both"); a board
/// that was found always reports dark_on_light or light_on_dark.
enum class Polarity { automatic, dark_on_light, light_on_dark };

/// "auto", "dark_on_light", "light_on_dark".
std::string_view toString(Polarity polarity);
/// Accepts the names toString gives (also with '-' for '_', as the simulator's flags always did).
std::optional<Polarity> parsePolarity(std::string_view text);

/// A marker of the board: `[row, col]` for grids, an integer corner id for ChArUco.
struct MarkerRef {
  int row = 0;
  int col = 0;
  int id = -1;  ///< >= 0 for ChArUco, -1 for grids

  bool isId() const { return id >= 0; }
  /// "[6, 0]" or "17".
  std::string toString() const;
  bool operator==(const MarkerRef& o) const { return row == o.row && col == o.col && id == o.id; }
  bool operator!=(const MarkerRef& o) const { return !(*this == o); }
};

/// The OpenCV names of the ArUco dictionaries, in the order of OpenCV's
/// cv::aruco::PREDEFINED_DICTIONARY_NAME (DICT_4X4_50 = 0 ... DICT_APRILTAG_36h11 = 20), so that
/// a name's position is its OpenCV value.
const std::vector<std::string_view>& arucoDictionaryNames();
/// The OpenCV value of a dictionary name, or nullopt when there is none of that name.
std::optional<int> arucoDictionaryId(std::string_view name);

struct Board {
  Pattern pattern = Pattern::chessboard;
  /// Markers per column / per row as seen in the image (chessboards: inner corners; circle
  /// grids: circles; asymmetric circles: circles of one staggered row). ChArUco: the inner
  /// corners, squares_y - 1 rows of squares_x - 1 (set by charuco()).
  int rows = 0;
  int cols = 0;
  /// Between neighbouring markers, mm. Asymmetric circles: between neighbouring circles of one
  /// row (OpenCV's 2 x square size); the next row is shifted by half of it, spacing/2 lower.
  /// ChArUco: the square size.
  double spacing_mm = 0.0;
  // ChArUco only: squares_x x squares_y squares of square_mm, ArUco markers of marker_mm,
  // dictionary by its OpenCV name (e.g. "DICT_6X6_250").
  int squares_x = 0;
  int squares_y = 0;
  double square_mm = 0.0;
  double marker_mm = 0.0;
  std::string dictionary;

  static Board chessboard(int rows, int cols, double spacing_mm);
  static Board circles(int rows, int cols, double spacing_mm);
  static Board asymmetricCircles(int rows, int cols, double spacing_mm);
  /// rows/cols become the inner corners: squares_y - 1 and squares_x - 1; spacing the square.
  static Board charuco(int squares_x, int squares_y, double square_mm, double marker_mm, std::string dictionary);

  bool isGrid() const { return pattern != Pattern::charuco; }
  bool isCircles() const { return pattern == Pattern::circles || pattern == Pattern::asymmetric_circles; }

  /// Number of markers of the board: rows * cols (ChArUco: its inner corners).
  int markerCount() const;

  /// Empty when the description is usable, otherwise what is wrong with it and what to set.
  std::string validate() const;

  /// The marker's integer index: row * cols + col for grids, the corner id for ChArUco.
  int index(const MarkerRef& marker) const { return marker.isId() ? marker.id : marker.row * cols + marker.col; }
  /// Inverse of index().
  MarkerRef marker(int index) const;
  /// Whether `marker` exists on this board (and is of its kind: an id for ChArUco, [row, col]
  /// for grids).
  bool contains(const MarkerRef& marker) const;

  /// Position of a marker in the board frame (mm). `row_shift_sign` (+1 or -1), asymmetric grids
  /// only: whether odd rows are shifted towards +x or -x by spacing/2 relative to even rows (the
  /// extraction stage reports which; a printed OpenCV grid seen unmirrored is +1).
  Eigen::Vector2d position(const MarkerRef& marker, int row_shift_sign = +1) const;
  Eigen::Vector2d position(int index, int row_shift_sign = +1) const { return position(marker(index), row_shift_sign); }

  /// Distance between two neighbouring markers along a row and between two rows, mm
  /// (asymmetric circles: rows are spacing/2 apart).
  double rowPitchMm() const { return pattern == Pattern::asymmetric_circles ? 0.5 * spacing_mm : spacing_mm; }
  /// The extent of the marker grid, mm: (cols - 1) x (rows - 1) neighbour steps.
  Eigen::Vector2d gridExtentMm() const;

  /// "7 x 9 chessboard (inner corners), 15 mm", for messages and summaries.
  std::string describe() const;
};

}  // namespace gantrycal::calib
