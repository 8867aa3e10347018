#pragma once
// The dataset model: one calibration session of one gantry cell, as `dataset.yaml` describes it
// (format gantrycal-dataset/1, docs/dataset-format.md).
#include <gantrycal/filters/units.h>

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

enum class Pattern { chessboard, circles, asymmetric_circles, charuco };
std::string_view toString(Pattern pattern);
std::optional<Pattern> parsePattern(std::string_view text);

enum class Mounting { eye_in_hand };

/// The printed calibration board.
struct Board {
  Pattern pattern = Pattern::chessboard;
  int rows = 0;             ///< markers per column, as seen in the image of the first capture
  int cols = 0;             ///< markers per row, as seen in the image of the first capture
  double spacing_mm = 0.0;  ///< between neighbouring markers (asymmetric circles: within a row)
  // ChArUco only (squares_x x squares_y squares of square_mm, ArUco markers of marker_mm).
  int squares_x = 0;
  int squares_y = 0;
  double square_mm = 0.0;
  double marker_mm = 0.0;
  std::string dictionary;  ///< OpenCV name, e.g. DICT_6X6_250

  /// Number of markers the board has: rows * cols (ChArUco: its inner corners).
  int markerCount() const { return rows * cols; }
};

/// A marker of the board: `[row, col]` for grids, an integer corner id for ChArUco.
struct MarkerRef {
  int row = 0;
  int col = 0;
  int id = -1;  ///< >= 0 for ChArUco, -1 for grids

  bool isId() const { return id >= 0; }
  /// The marker's integer index on `board`: row * cols + col, or the ChArUco id.
  int index(const Board& board) const { return isId() ? id : row * board.cols + col; }
  /// "[6, 0]" or "17".
  std::string toString() const;
  /// Inverse of index().
  static MarkerRef fromIndex(const Board& board, int index);
  bool operator==(const MarkerRef& o) const { return row == o.row && col == o.col && id == o.id; }
};

struct CaptureSpec {
  std::string id;
  std::filesystem::path cloud;                ///< resolved (absolute or relative to the cwd)
  std::optional<std::filesystem::path> image; ///< optional pixel-aligned image, resolved
  Eigen::Vector3d robot_mm = Eigen::Vector3d::Zero();  ///< TCP position in base
  int line = 0;                               ///< line of the entry in dataset.yaml (1-based)
};

/// A marker touched with the TCP: a contact (used to solve t) or a check (only reported).
struct TouchedMarker {
  MarkerRef marker;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();  ///< TCP position in base while touching
  int line = 0;
};

struct Dataset {
  std::filesystem::path file;  ///< the dataset.yaml that was read
  std::string units = "mm";
  Mounting mounting = Mounting::eye_in_hand;
  CloudUnits cloud_units = CloudUnits::mm;
  Board board;
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();
  std::vector<CaptureSpec> captures;
  std::vector<TouchedMarker> contacts;
  std::vector<TouchedMarker> checks;
};

/// A dataset that cannot be read: the message names the file, the line and the key at fault
/// and says what to do.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads `path` (a dataset.yaml, or a folder holding one), strictly: unknown keys, wrong types,
/// missing required keys, duplicate capture ids, markers outside the grid, fewer than 3 captures,
/// no contact, or contacts (checks) that lie about 1000 times closer together than their markers
/// on the board (written in metres) throw DatasetError. Paths in it are resolved relative to its
/// folder.
Dataset loadDataset(const std::filesystem::path& path);

/// Parses dataset YAML held in memory; `file` names it in messages and anchors relative paths.
Dataset parseDataset(const std::string& yaml_text, const std::filesystem::path& file);

/// Writes `dataset` as `file` in format gantrycal-dataset/1, with capture paths written relative
/// to the file's folder where they lie below it. Written atomically (temporary file + rename).
void saveDataset(const Dataset& dataset, const std::filesystem::path& file);

}  // namespace gantrycal::pipeline
