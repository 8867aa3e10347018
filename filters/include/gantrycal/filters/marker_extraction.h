#pragma once
// Stage 2 of a capture: find the board's markers in the capture's image, at sub-pixel precision,
// in the canonical order of docs/dataset-format.md.
//
// Chessboard corners (OpenCV's detector, refined by cornerSubPix), symmetric and asymmetric
// circle grids (OpenCV's grid finder, refined by our perspective-correct centroid: each circle's
// intensity centroid is taken on the board plane, through a local board->image homography, so
// it is the image of the circle's centre and not the centre of its image ellipse), ChArUco
// (OpenCV's aruco). Both print polarities are tried when setPolarity is `automatic`. On large
// images the detector runs on a coarse (downscaled) copy and the refinement at full resolution.
// Where to look: the candidate regions given (setBoardRegions, e.g. the planar segments of the
// cloud, most likely first), each with a margin, then the whole image (setSearchWholeImage): the
// board is found wherever it is in the image, and the regions only make the usual case fast.
// Every position returned has pixel centres at integers (OpenCV's cornerSubPix convention, and the
// organized cloud's: point (u, v) is seen through the centre of pixel (u, v)); ChArUco corners,
// which OpenCV's aruco returns half a pixel down-right of that, are shifted back and refined as
// chessboard corners (docs/accuracy.md, "ChArUco's half pixel").
//
// Usage:
//   gantrycal::filters::MarkerExtraction<pcl::PointXYZ> ext;
//   ext.setInputCloud(cloud);                      // the organized cloud the image belongs to
//   ext.setInputImage(image);                      // CV_8UC1/CV_16UC1/CV_8UC3/CV_16UC3/CV_32FC1
//   ext.setBoard(gantrycal::calib::Board::chessboard(7, 9, 15.0));
//   ext.setBoardRegions(segments.regions());     // optional: where to look first (speeds it up)
//   pcl::PointCloud<gantrycal::filters::PointMarker> markers;           // u v row col id, x y z NaN
//   const auto result = ext.extract(markers);
#include <gantrycal/calib/board.h>
#include <gantrycal/filters/marker_point.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::filters {

using calib::Polarity;  // the board's print polarity (calib/board.h)

/// The shade of a printed square as seen in the image.
enum class SquareShade { unknown, dark, light };
/// "unknown", "dark", "light".
std::string_view toString(SquareShade shade);

struct MarkerExtractionResult {
  bool ok = false;
  std::string message;  ///< empty when ok; otherwise what failed (naming the capture) and what to do

  int markers_found = 0;
  int markers_expected = 0;     ///< calib::Board::markerCount()
  Polarity polarity = Polarity::automatic;  ///< the print polarity the markers were found with
  int row_shift_sign = +1;      ///< asymmetric grids: odd rows shifted by +/- spacing/2 along +u
  /// Chessboards: the shade in this image of the square diagonally outside marker [0, 0] (the
  /// board's corner square beyond [0, 0], away from [1, 1]). Every inner corner votes: its
  /// up-left and down-right squares share a colour, which alternates with the corner's row + col,
  /// and it compares their mean intensity with that of its other two squares. An orientation cue: when rows + cols is odd the board's corner squares differ,
  /// and a board turned 180 deg shows the other shade (docs/dataset-format.md). `unknown` for the
  /// other patterns and when fewer than 3 in 4 of the corners agree.
  SquareShade corner_square = SquareShade::unknown;
  int coarse_factor = 1;        ///< the detector ran on the image downscaled by this factor
  /// Not ok because the board as declared contradicts the image (its rows run along +u: rows and
  /// cols swapped): bad input, not a board that cannot be found.
  bool board_definition_wrong = false;
  /// RMS distance of the markers to a homography of the board model, px (grids; lens
  /// distortion and detection errors show here).
  double homography_rms_px = 0.0;
  /// Where the board was found: 1.. the candidate region (setBoardRegions) it was found in, 0
  /// the whole image; -1 when not found. `areas_searched` counts the searches made.
  int found_in_region = -1;
  int areas_searched = 0;

  explicit operator bool() const { return ok; }
};

namespace detail {
/// Marker detection on an image, independent of the point type (implemented in the library).
struct ExtractionSettings {
  calib::Board board;
  Polarity polarity = Polarity::automatic;
  cv::Rect roi;                 ///< search area, px (empty: the whole image)
  double coarse_max_pixels = 1.6e6;
  int min_charuco_corners = 1;
  std::string label;            ///< "MarkerExtraction (capture 'x')" for messages
  /// What was searched, for messages ("searched the whole image and, before it, 2 candidate
  /// regions ..."); empty for a single search.
  std::string searched;
  bool turned_views = false;    ///< MarkerExtraction::setTurnedViews
};
struct DetectedMarker {
  double u = 0, v = 0;
  int row = -1, col = -1, id = -1;
};
MarkerExtractionResult detectMarkers(const cv::Mat& image, const ExtractionSettings& settings,
                                     std::vector<DetectedMarker>& markers);
}  // namespace detail

/// The parameters of MarkerExtraction that gantrycal's pipeline configures (its `extract` stage;
/// pipeline/config.h binds them to names). The in-class defaults are the stage's defaults.
struct MarkerExtractionOptions {
  Polarity polarity = Polarity::automatic;  ///< setPolarity
  int region_margin_px = 24;                ///< setRegionMarginPx
  double coarse_max_pixels = 1.6e6;         ///< setCoarseMaxPixels
  int min_charuco_corners = 1;              ///< setMinCharucoCorners
};

template <typename PointT>
class MarkerExtraction : public pcl::PCLBase<PointT> {
 public:
  using Ptr = std::shared_ptr<MarkerExtraction<PointT>>;
  using ConstPtr = std::shared_ptr<const MarkerExtraction<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using MarkerCloud = pcl::PointCloud<PointMarker>;

  MarkerExtraction() = default;

  const std::string& getClassName() const { return class_name_; }

  void setOptions(const MarkerExtractionOptions& options) {
    polarity_ = options.polarity;
    region_margin_px_ = options.region_margin_px;
    coarse_max_pixels_ = options.coarse_max_pixels;
    min_charuco_corners_ = options.min_charuco_corners;
  }
  MarkerExtractionOptions getOptions() const {
    return {polarity_, region_margin_px_, coarse_max_pixels_, min_charuco_corners_};
  }

  /// The capture's image, pixel-aligned with the input cloud (pixel (u, v) belongs to the point
  /// at column u, row v). Any of CV_8UC1, CV_16UC1, CV_8UC3 / CV_16UC3 (BGR), CV_32FC1; it is
  /// converted to float grey for the sub-pixel work and to 8 bit for OpenCV's detectors.
  void setInputImage(const cv::Mat& image) { image_ = image; }
  const cv::Mat& getInputImage() const { return image_; }

  void setBoard(const calib::Board& board) { board_ = board; }
  const calib::Board& getBoard() const { return board_; }

  /// Print polarity (default automatic: dark on light first, then light on dark).
  void setPolarity(Polarity polarity) { polarity_ = polarity; }
  Polarity getPolarity() const { return polarity_; }

  /// Where the board may be, most likely first (px; e.g. the planar segments' regions): each is
  /// searched with a margin of region_margin_px around it, in order, then the whole image unless
  /// setSearchWholeImage(false). Empty: the whole image. Always within the bounding box of the
  /// indices when setIndices was called.
  void setBoardRegions(const std::vector<std::vector<cv::Point2f>>& polygons) { regions_ = polygons; }
  const std::vector<std::vector<cv::Point2f>>& getBoardRegions() const { return regions_; }
  /// One region: setBoardRegions({polygon}) (an empty polygon: none).
  void setBoardRegion(const std::vector<cv::Point2f>& polygon) {
    regions_.clear();
    if (!polygon.empty()) regions_.push_back(polygon);
  }
  /// Search the whole image when the board is not in the regions (default true; false: the
  /// regions only).
  void setSearchWholeImage(bool search) { search_whole_image_ = search; }
  bool getSearchWholeImage() const { return search_whole_image_; }
  void setRegionMarginPx(int margin_px) { region_margin_px_ = margin_px; }
  int getRegionMarginPx() const { return region_margin_px_; }

  /// Above this many pixels in the search region the detector runs on a copy downscaled by an
  /// integer factor, the refinement at full resolution (default 1.6e6).
  void setCoarseMaxPixels(double pixels) { coarse_max_pixels_ = pixels; }
  double getCoarseMaxPixels() const { return coarse_max_pixels_; }

  /// ChArUco: the extraction fails with fewer corners than this (default 1).
  void setMinCharucoCorners(int corners) { min_charuco_corners_ = corners; }
  int getMinCharucoCorners() const { return min_charuco_corners_; }

  /// Grids seen turned (default false): a sensor that turns with a C axis sees the board at any
  /// angle, a rows x cols board at 90 deg as cols x rows. Off, such a view is refused as a board
  /// definition with rows and cols swapped; on, it is numbered as the upright view turned by 90
  /// deg ([0, 0] the corner whose rows run down the image, along +v, and columns to the left,
  /// along -u), so that every view's numbering is the board's own up to a turn of the board onto
  /// itself (180 deg; 90 deg for square grids), which the caller resolves across the captures
  /// (calib/c_axis/turned_numbering.h). Asymmetric circle grids are not turned.
  void setTurnedViews(bool turned) { turned_views_ = turned; }
  bool getTurnedViews() const { return turned_views_; }

  /// Names the capture in messages (e.g. its dataset id).
  void setCaptureName(const std::string& name) { capture_name_ = name; }
  const std::string& getCaptureName() const { return capture_name_; }

  /// Finds the markers. `markers` gets one point per marker found, in canonical order (grids:
  /// row-major [0, 0] first; ChArUco: ascending id), u v row col id set, x y z NaN, status
  /// not_measured. Never throws for bad data; result.ok says whether it worked.
  MarkerExtractionResult extract(MarkerCloud& markers);

 protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;

  bool initCompute();
  std::string label() const;

  std::string class_name_ = "MarkerExtraction";
  std::string error_;
  cv::Mat image_;
  calib::Board board_;
  Polarity polarity_ = MarkerExtractionOptions{}.polarity;
  std::vector<std::vector<cv::Point2f>> regions_;
  bool search_whole_image_ = true;
  int region_margin_px_ = MarkerExtractionOptions{}.region_margin_px;
  double coarse_max_pixels_ = MarkerExtractionOptions{}.coarse_max_pixels;
  int min_charuco_corners_ = MarkerExtractionOptions{}.min_charuco_corners;
  std::string capture_name_;
  bool turned_views_ = false;
};

/// The one way gantrycal sets up the stage (its runner, benchmarks and accuracy tests): the board
/// and `options`.
template <typename PointT>
void configure(MarkerExtraction<PointT>& extraction, const MarkerExtractionOptions& options,
               const calib::Board& board) {
  extraction.setBoard(board);
  extraction.setOptions(options);
}

}  // namespace gantrycal::filters
