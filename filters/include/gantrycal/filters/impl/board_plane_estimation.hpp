#pragma once
// Implementation of gantrycal::filters::BoardPlaneEstimation. Included by
// filters/src/board_plane_estimation.cpp (explicit instantiations for the common point types) and
// by users of other point types; the robust fit itself is not a template (detail::robustPlane).
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/impl/stage_input.hpp>
#include <gantrycal/filters/impl/plane_segmentation.hpp>

#include <pcl/point_types.h>

#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <sstream>
#include <vector>

namespace gantrycal::filters {
namespace detail {

/// The shade of each point's print, 0 dark and 1 light (or all 0 without an image), and the
/// noise, band and weight of each shade about a plane: a print's two shades return depth of
/// different quality (a dark square reflects less: a time-of-flight sensor's depth there is
/// noisier and often biased, a structured-light sensor's too), so each point's band and weight
/// follow its own shade's noise.
struct ShadeNoise {
  double sigma_mm[2] = {0.0, 0.0};  ///< 1.4826 x the median |distance| of the shade's points
  double band_mm[2] = {0.0, 0.0};   ///< max(min band, sigmas x sigma)
  double weight[2] = {1.0, 1.0};    ///< 1 / sigma^2, sigma at least min band / sigmas
  std::size_t count[2] = {0, 0};
};

/// A plane fitted to points of two shades (BoardPlaneEstimation, step 2): from `plane`, `rounds`
/// times the noise of each shade about the current plane, the points within their shade's band,
/// and a weighted least-squares (PCA) refit on them; stops when the inliers settle.
struct BandedFit {
  bool ok = false;
  BoardPlane plane;
  ShadeNoise noise;
  double noise_mm = 0.0;       ///< 1.4826 x the median |distance| of all the points
  std::vector<int> inliers;    ///< grid indices within their shade's band
  double minor_side_mm = 0.0;  ///< of the inliers (0: on a line)
};

/// 1.4826 x the median of |values| (the normal's sigma from the median absolute deviation about
/// a known centre, 0); `values` is reordered.
double robustSigma(std::vector<float>& values);

/// Each shade's noise, band and weight from the signed distances `d` of points of `shade`.
ShadeNoise shadeNoise(const std::vector<float>& d, const std::vector<std::uint8_t>& shade, double sigmas,
                      double min_band_mm);

/// Least-squares plane of the points `idx` of `cloud`, point k weighted by weight[shade[k]].
template <typename PointT>
PlaneFit fitPlaneWeighted(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& idx,
                          const std::vector<std::uint8_t>& shade, const double weight[2]) {
  PlaneFit fit;
  if (idx.size() < 3) return fit;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double w_sum = 0.0;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const double w = weight[shade[k]];
    c += w * cloud[idx[k]].getVector3fMap().template cast<double>();
    w_sum += w;
  }
  if (!(w_sum > 0)) return fit;
  c /= w_sum;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const Eigen::Vector3d d = cloud[idx[k]].getVector3fMap().template cast<double>() - c;
    cov.noalias() += weight[shade[k]] * d * d.transpose();
  }
  cov /= w_sum;
  return planeOfMoments(c, cov);
}

template <typename PointT>
BandedFit bandedRefit(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& points,
                      const std::vector<std::uint8_t>& shade, BoardPlane plane, double sigmas, double min_band_mm,
                      int rounds) {
  BandedFit fit;
  std::vector<float> d(points.size());
  std::vector<int> inliers;
  std::vector<std::uint8_t> inlier_shade;
  for (int round = 0; round < rounds; ++round) {
    const Eigen::Vector3f n = plane.normal.cast<float>();
    const auto offset = static_cast<float>(plane.offset_mm);
    for (std::size_t k = 0; k < points.size(); ++k) d[k] = n.dot(cloud[points[k]].getVector3fMap()) + offset;
    fit.noise = shadeNoise(d, shade, sigmas, min_band_mm);
    std::vector<int> next;
    std::vector<std::uint8_t> next_shade;
    next.reserve(points.size());
    next_shade.reserve(points.size());
    for (std::size_t k = 0; k < points.size(); ++k)
      if (std::abs(d[k]) <= fit.noise.band_mm[shade[k]]) {
        next.push_back(points[k]);
        next_shade.push_back(shade[k]);
      }
    if (next.size() < 3) return fit;
    const bool settled = next == inliers;
    inliers = std::move(next);
    inlier_shade = std::move(next_shade);
    if (settled) break;
    const PlaneFit refit = fitPlaneWeighted(cloud, inliers, inlier_shade, fit.noise.weight);
    if (!refit.ok || !(refit.minor_side_mm > 0)) return fit;
    plane = refit.plane;
    fit.minor_side_mm = refit.minor_side_mm;
  }
  // The inliers and the noise about the final plane (with the last bands measured).
  const Eigen::Vector3f n = plane.normal.cast<float>();
  const auto offset = static_cast<float>(plane.offset_mm);
  fit.inliers.clear();
  for (std::size_t k = 0; k < points.size(); ++k) {
    d[k] = n.dot(cloud[points[k]].getVector3fMap()) + offset;
    if (std::abs(d[k]) <= fit.noise.band_mm[shade[k]]) fit.inliers.push_back(points[k]);
  }
  fit.plane = plane;
  fit.noise_mm = robustSigma(d);
  fit.ok = fit.minor_side_mm > 0 && fit.inliers.size() >= 3;
  return fit;
}

/// A plane fitted robustly to a small cloud (BoardPlaneEstimation, steps 1-2): least median of
/// squares for a start that needs no threshold, then bandedRefit until the inliers settle.
BandedFit robustPlane(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<std::uint8_t>& shade,
                      double sigmas, double min_band_mm);

/// Median of |n . p + d| over `fit`'s inliers of `sample` (positions into it), for `other`: how
/// far the board's points lie from another plane.
double medianDistanceOfInliers(const pcl::PointCloud<pcl::PointXYZ>& sample, const BandedFit& fit,
                               const BoardPlane& other);

/// How the depth of `sample` (its shades `shade`, its plane `fit`) reads best (BoardPlaneEstimation):
/// every 5th point divided or multiplied by its ray factor and refit from `fit`'s plane (its
/// offset scaled by the factors' mean), against the same points as given. Sets the result's
/// depth_reading and the two noises.
void checkDepthReading(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<std::uint8_t>& shade,
                       const BandedFit& fit, double sigmas, double min_band_mm, BoardPlaneEstimationResult& result);

/// The print's shade (0 dark, 1 light) of each intensity: Otsu's split of them, when it is clear
/// (both shades at least 5 % of the points, their means more than 3 pooled standard deviations
/// apart); all 0 otherwise.
std::vector<std::uint8_t> printShades(const std::vector<float>& intensity);

/// The board's area in the image: the markers' bounding box on the board (board frame, mm) grown
/// by `margin_mm`, mapped through the homography of `board_xy` -> `image_uv`; when no homography
/// fits (fewer than 4 markers, or on one line), the convex hull of `image_uv` grown by half the
/// markers' typical distance (or 10 px). Convex, px; empty without markers.
std::vector<cv::Point2f> boardAreaPolygon(const std::vector<Eigen::Vector2d>& board_xy,
                                          const std::vector<Eigen::Vector2d>& image_uv, double margin_mm);

/// The pixels of a width x height grid inside the convex `polygon` (row-major indices).
std::vector<int> pixelsInside(const std::vector<cv::Point2f>& polygon, int width, int height);

/// The grey value (float) of `image` at each of `pixels` (row-major indices of its grid); any
/// of 1, 3 (BGR) or 4 (BGRA) channels of 8 or 16 bit or float.
std::vector<float> greyAt(const cv::Mat& image, const std::vector<int>& pixels);

/// Normalized image coordinates' ray factor sqrt(1 + (x/z)^2 + (y/z)^2) = |p| / z of a point.
inline double rayFactor(const Eigen::Vector3f& p) {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  return std::sqrt(1.0 + x * x + y * y);
}

}  // namespace detail

template <typename PointT>
bool BoardPlaneEstimation<PointT>::initCompute() {
  error_.clear();
  std::ostringstream os;
  if (const std::string wrong_input = detail::cloudAndMarkersProblem(class_name_, input_, markers_, false); !wrong_input.empty()) {
    os << wrong_input;
  } else if (const std::string bad = board_.validate(); !bad.empty()) {
    os << class_name_ << ": " << bad;
  } else if (!(noise_sigmas_ > 0) || !(min_threshold_mm_ >= 0) || !(area_margin_ >= 0)) {
    os << class_name_ << ": noise_sigmas must be > 0, min_threshold_mm and area_margin >= 0";
  }
  error_ = os.str();
  return error_.empty();
}

template <typename PointT>
std::vector<cv::Point2f> BoardPlaneEstimation<PointT>::boardArea() const {
  std::vector<Eigen::Vector2d> board_xy, image_uv;
  for (const auto& m : *markers_) {
    if (!std::isfinite(m.u) || !std::isfinite(m.v)) continue;
    const calib::MarkerRef ref{m.row, m.col, board_.pattern == calib::Pattern::charuco ? m.id : -1};
    if (!board_.contains(ref)) continue;
    board_xy.push_back(board_.position(ref, row_shift_sign_));
    image_uv.emplace_back(m.u, m.v);
  }
  return detail::boardAreaPolygon(board_xy, image_uv, area_margin_ * board_.spacing_mm);
}

template <typename PointT>
std::vector<int> BoardPlaneEstimation<PointT>::areaPoints(BoardPlaneEstimationResult& result) const {
  const PointCloud& cloud = *input_;
  result.area_polygon = boardArea();
  const std::vector<int> area =
      detail::pixelsInside(result.area_polygon, static_cast<int>(cloud.width), static_cast<int>(cloud.height));
  result.area_pixels = area.size();
  std::vector<int> points;
  points.reserve(area.size());
  for (const int i : area) {
    const PointT& p = cloud[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && p.z > 0) points.push_back(i);
  }
  result.area_points = points.size();
  return points;
}

template <typename PointT>
BoardPlaneEstimationResult BoardPlaneEstimation<PointT>::estimate() {
  return detail::reportingExceptions<BoardPlaneEstimationResult>(class_name_, [this] { return estimateImpl(); });
}

template <typename PointT>
BoardPlaneEstimationResult BoardPlaneEstimation<PointT>::estimateImpl() {
  BoardPlaneEstimationResult result;
  if (!initCompute()) {
    result.message = error_;
    return result;
  }
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width), height = static_cast<int>(cloud.height);
  const std::vector<int> points = areaPoints(result);
  auto no_depth = [&](const std::string& why) {
    std::ostringstream os;
    os << class_name_ << ": the board was found in the image (" << markers_->size() << " markers), but "
       << static_cast<int>(std::lround(100.0 * result.noDepthShare())) << " % of its area has no depth ("
       << result.area_points << " of " << result.area_pixels << " pixels have a point" << why
       << "); check that the sensor returns depth on the board (a saturated or very dark print, a board beyond the "
          "working range or at a grazing angle return none) and that the image is the cloud's own, pixel-aligned";
    return os.str();
  };
  if (points.size() < static_cast<std::size_t>(std::max(3, min_points_))) {
    result.message = no_depth(", at least " + std::to_string(std::max(3, min_points_)) + " needed");
    return result;
  }

  // Steps 1-2 on an even subsample of the area's points (its plane is as precise as all of
  // theirs would give, the noise sigma / sqrt(points) far below the noise), with the print's
  // shade of each from the image when one is given (pixel-aligned).
  constexpr std::size_t kFitPoints = 20000;
  const std::size_t step = std::max<std::size_t>(1, points.size() / kFitPoints);
  pcl::PointCloud<pcl::PointXYZ> sample;
  std::vector<int> sample_pixels;
  sample.reserve(points.size() / step + 1);
  sample_pixels.reserve(points.size() / step + 1);
  for (std::size_t k = 0; k < points.size(); k += step) {
    const PointT& p = cloud[points[k]];
    sample.push_back(pcl::PointXYZ(p.x, p.y, p.z));
    sample_pixels.push_back(points[k]);
  }
  const std::vector<std::uint8_t> shade = !image_.empty() && image_.cols == width && image_.rows == height
                                              ? detail::printShades(detail::greyAt(image_, sample_pixels))
                                              : std::vector<std::uint8_t>(sample.size(), 0);
  const detail::BandedFit fit = detail::robustPlane(sample, shade, noise_sigmas_, min_threshold_mm_);
  if (!fit.ok) {
    result.message = no_depth("; they do not span a plane: they lie along a line or at one point");
    return result;
  }
  result.plane = fit.plane;
  result.noise_mm = fit.noise_mm;
  for (int c = 0; c < 2; ++c) result.noise_by_shade_mm[c] = fit.noise.count[c] ? fit.noise.sigma_mm[c] : 0.0;
  result.shades = fit.noise.count[1] > 0 ? 2 : 1;

  // Step 3 on all of them: the board's points are those within the band of the noise of all
  // (what a marker's surroundings, which mix both shades, are tested against), in one pass.
  result.threshold_mm = std::max(min_threshold_mm_, noise_sigmas_ * result.noise_mm);
  {
    const Eigen::Vector3f n = result.plane.normal.cast<float>();
    const auto offset = static_cast<float>(result.plane.offset_mm);
    const auto band = static_cast<float>(result.threshold_mm);
    double ss = 0.0;
    std::vector<int>& inliers = result.inliers.indices;
    inliers.reserve(points.size());
    for (const int i : points) {
      const float d = n.dot(cloud[i].getVector3fMap()) + offset;
      if (std::abs(d) > band) continue;
      ss += static_cast<double>(d) * d;
      inliers.push_back(i);
    }
    result.inliers.header = cloud.header;
    result.rms_mm = inliers.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(inliers.size()));
    result.off_plane_points = points.size() - inliers.size();
  }

  // The cross-check: the first planar segment the board's points lie on.
  for (std::size_t s = 0; s < segments_.size() && result.segment < 0; ++s)
    if (detail::medianDistanceOfInliers(sample, fit, segments_[s]) <= result.threshold_mm)
      result.segment = static_cast<int>(s);

  // The other readings of the depth: range for z, z for range.
  if (check_depth_reading_) detail::checkDepthReading(sample, shade, fit, noise_sigmas_, min_threshold_mm_, result);
  result.ok = true;
  return result;
}

}  // namespace gantrycal::filters
