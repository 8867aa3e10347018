#include <gantrycal/filters/charuco_board.h>

namespace gantrycal::filters {

// calib::arucoDictionaryNames() lists the names in the order of OpenCV's enum.
static_assert(cv::aruco::DICT_4X4_50 == 0 && cv::aruco::DICT_7X7_1000 == 15 &&
                  cv::aruco::DICT_ARUCO_ORIGINAL == 16 && cv::aruco::DICT_APRILTAG_36h11 == 20,
              "calib::arucoDictionaryNames() must follow cv::aruco::PREDEFINED_DICTIONARY_NAME");

cv::Ptr<cv::aruco::Dictionary> arucoDictionary(const calib::Board& board) {
  const auto id = calib::arucoDictionaryId(board.dictionary);
  if (!id) return nullptr;
  return cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(*id));
}

cv::Ptr<cv::aruco::CharucoBoard> makeCharucoBoard(const calib::Board& board) {
  const auto dictionary = arucoDictionary(board);
  if (!dictionary) return nullptr;
  return cv::aruco::CharucoBoard::create(board.squares_x, board.squares_y, static_cast<float>(board.square_mm),
                                         static_cast<float>(board.marker_mm), dictionary);
}

}  // namespace gantrycal::filters
