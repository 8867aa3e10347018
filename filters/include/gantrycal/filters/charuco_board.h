#pragma once
// OpenCV's view of a ChArUco calib::Board: its ArUco dictionary and its CharucoBoard, made
// in one place for the extraction stage and the simulator.
#include <gantrycal/calib/board.h>

#include <opencv2/aruco/charuco.hpp>

#include <optional>

namespace gantrycal::filters {

/// The predefined dictionary named by board.dictionary (calib::arucoDictionaryNames()), or
/// nullptr when OpenCV has none of that name.
cv::Ptr<cv::aruco::Dictionary> arucoDictionary(const calib::Board& board);

/// OpenCV's CharucoBoard of `board` (squares_x x squares_y, square_mm, marker_mm, dictionary),
/// or nullptr when the dictionary is unknown. Its chessboardCorners are the corners calib::Board
/// numbers by id (calib::Board::position gives the same positions).
cv::Ptr<cv::aruco::CharucoBoard> makeCharucoBoard(const calib::Board& board);

}  // namespace gantrycal::filters
