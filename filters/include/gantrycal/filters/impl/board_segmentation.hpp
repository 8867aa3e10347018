#pragma once
// Implementation of gantrycal::filters::BoardSegmentation. Included by filters/src/board_segmentation.cpp
// (explicit instantiations for the common point types) and by users of other point types.
#include <gantrycal/filters/board_segmentation.h>

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <sstream>

namespace gantrycal::filters {
namespace detail {

/// Least-squares plane of points (the PCA refit): the normal is the eigenvector of the smallest
/// eigenvalue of their covariance, through their centroid; sqrt of that eigenvalue is the RMS
/// distance of the points to the plane. Also returns the in-plane spread: sqrt(12 * lambda_mid)
/// is the side of a uniformly covered rectangle with that variance (the board's smaller side).
struct PlaneFit {
  BoardPlane plane;
  double rms_mm = 0.0;
  double minor_side_mm = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  bool ok = false;
};

/// A planar segment found by the search: its connected inliers and their least-squares plane.
struct PlaneSegment {
  PlaneFit fit;
  std::vector<int> inliers;
};

template <typename PointT>
PlaneFit fitPlaneLeastSquares(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& idx) {
  PlaneFit fit;
  if (idx.size() < 3) return fit;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const int i : idx) c += cloud[i].getVector3fMap().template cast<double>();
  c /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int i : idx) {
    const Eigen::Vector3d d = cloud[i].getVector3fMap().template cast<double>() - c;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(idx.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success) return fit;
  Eigen::Vector3d n = es.eigenvectors().col(0).normalized();
  if (n.dot(c) > 0) n = -n;  // towards the sensor origin
  fit.plane.normal = n;
  fit.plane.offset_mm = -n.dot(c);
  fit.rms_mm = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
  fit.minor_side_mm = std::sqrt(12.0 * std::max(0.0, es.eigenvalues()(1)));
  fit.centroid = c;
  fit.ok = true;
  return fit;
}

template <typename PointT>
std::vector<int> pointsNearPlane(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& idx,
                                 const BoardPlane& plane, double threshold_mm) {
  const Eigen::Vector3f n = plane.normal.cast<float>();
  const auto d = static_cast<float>(plane.offset_mm);
  const auto t = static_cast<float>(threshold_mm);
  // Reserved for all of idx in one pass: a block this large is its own mapping (in the tool,
  // apps/main.cpp fixes glibc's mmap threshold), whose pages never written are never resident.
  std::vector<int> out;
  out.reserve(idx.size());
  for (const int i : idx)
    if (std::abs(n.dot(cloud[i].getVector3fMap()) + d) <= t) out.push_back(i);
  return out;
}

/// The largest connected region of `points` (indices into a width x height grid), found on a
/// grid of cell_px cells so that holes narrower than a cell do not split it: a cell counts when
/// at least 1/8 of its pixels are points, then one closing step bridges single-cell gaps.
std::vector<int> largestConnectedRegion(const std::vector<int>& points, int width, int height,
                                        int cell_px);

/// Convex hull (px) of points of a width-wide grid, from the leftmost and rightmost point of
/// each row, and that hull filled as a CV_8UC1 mask of width x height.
void regionOfPoints(const std::vector<int>& points, int width, int height,
                    std::vector<cv::Point2f>& polygon, cv::Mat& mask);

}  // namespace detail

template <typename PointT>
bool BoardSegmentation<PointT>::initCompute() {
  error_.clear();
  if (!input_) {
    error_ = class_name_ + ": no input cloud; call setInputCloud() first";
    return false;
  }
  if (!input_->isOrganized() || input_->width < 2) {
    std::ostringstream os;
    os << class_name_ << ": the input cloud is not organized (width " << input_->width
       << ", height " << input_->height
       << "); give it the sensor's organized grid (height > 1), not a filtered cloud";
    error_ = os.str();
    return false;
  }
  if (!pcl::PCLBase<PointT>::initCompute()) {
    error_ = class_name_ + ": the indices do not fit the input cloud (more indices than points)";
    return false;
  }
  return true;
}

template <typename PointT>
BoardSegmentationResult BoardSegmentation<PointT>::segment() {
  try {
    return segmentImpl();
  } catch (const std::exception& e) {  // bad_alloc, cv::Exception: reported, never thrown
    BoardSegmentationResult result;
    result.message = class_name_ + ": failed (" + e.what() + ")";
    return result;
  }
}

template <typename PointT>
BoardSegmentationResult BoardSegmentation<PointT>::segmentImpl() {
  BoardSegmentationResult result;
  if (!initCompute()) {
    result.message = error_;
    return result;
  }
  const std::vector<int> candidates = candidatePoints();
  result.candidate_points = candidates.size();
  if (candidates.size() < minSegmentPoints()) {
    std::ostringstream os;
    os << class_name_ << ": only " << candidates.size() << " valid points in the "
       << (this->fake_indices_ ? "cloud" : "given indices") << " (at least " << min_inliers_
       << " needed); is the board in the sensor's view and lit, or is the cloud all NaN?";
    result.message = os.str();
    return result;
  }

  const std::vector<detail::PlaneSegment> segments = findPlaneSegments(candidates, result.planes_examined);
  const detail::PlaneSegment* best = chooseBoard(segments);
  if (!best) {
    std::ostringstream os;
    os << class_name_ << ": no planar region of at least " << min_inliers_ << " points";
    if (min_board_size_mm_ > 0) os << " and " << min_board_size_mm_ << " mm across";
    os << " among " << result.planes_examined << " planes fitted to " << candidates.size()
       << " valid points (threshold " << threshold_mm_
       << " mm); check that the board is in view, or raise setDistanceThresholdMm for a noisy sensor";
    result.message = os.str();
    return result;
  }

  const PointCloud& cloud = *input_;
  result.plane = best->fit.plane;
  result.rms_mm = best->fit.rms_mm;
  result.inliers.header = cloud.header;
  result.inliers.indices.assign(best->inliers.begin(), best->inliers.end());
  try {
    detail::regionOfPoints(best->inliers, static_cast<int>(cloud.width), static_cast<int>(cloud.height),
                           result.region_polygon, result.region_mask);
  } catch (const std::exception& e) {
    result.message = class_name_ + ": could not outline the board region (" + e.what() + ")";
    return result;
  }
  result.ok = true;
  return result;
}

template <typename PointT>
std::vector<int> BoardSegmentation<PointT>::candidatePoints() const {
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width);
  const int height = static_cast<int>(cloud.height);
  const int n_points = width * height;

  // Candidates: valid points of the indices, without flying pixels. A flying pixel mixes the
  // depths of both sides of an edge; it differs in z from a valid 4-neighbour by more than
  // max_depth_jump_mm (a plane seen at grazing angles changes z by a few 0.1 mm per pixel).
  auto finite = [&](int i) {
    const PointT& p = cloud[i];
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  };
  std::vector<int> candidates;
  candidates.reserve(indices_->size());
  const auto jump = static_cast<float>(max_depth_jump_mm_);
  for (const auto index : *indices_) {
    const int i = static_cast<int>(index);
    if (i < 0 || i >= n_points || !finite(i)) continue;
    if (max_depth_jump_mm_ > 0) {
      const int u = i % width, v = i / width;
      const float z = cloud[i].z;
      bool flying = false;
      const int nb[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= width || q[1] < 0 || q[1] >= height) continue;
        const int j = q[1] * width + q[0];
        if (finite(j) && std::abs(cloud[j].z - z) > jump) { flying = true; break; }
      }
      if (flying) continue;
    }
    candidates.push_back(i);
  }
  return candidates;
}

template <typename PointT>
std::vector<detail::PlaneSegment> BoardSegmentation<PointT>::findPlaneSegments(
    const std::vector<int>& candidates, int& planes_examined) const {
  std::vector<detail::PlaneSegment> segments;
  // The first plane is searched among all the candidates (no copy of them); each next one among
  // the points the planes before did not take.
  std::vector<int> rest;
  const std::vector<int>* remaining = &candidates;
  std::vector<std::uint8_t> taken(static_cast<std::size_t>(input_->width) * input_->height, 0);

  for (int k = 0; k < max_planes_ && remaining->size() >= minSegmentPoints(); ++k) {
    ++planes_examined;
    BoardPlane plane;
    if (!ransacPlane(*remaining, plane)) break;
    detail::PlaneSegment segment;
    if (refinePlaneSegment(candidates, *remaining, plane, taken, segment)) segments.push_back(std::move(segment));
    std::vector<int> next;
    next.reserve(remaining->size());
    for (const int i : *remaining)
      if (!taken[static_cast<std::size_t>(i)]) next.push_back(i);
    rest.swap(next);
    remaining = &rest;
  }
  return segments;
}

template <typename PointT>
bool BoardSegmentation<PointT>::ransacPlane(const std::vector<int>& remaining, BoardPlane& plane) const {
  // RANSAC (PCL's sample consensus, plane model) on an even subsample of the candidates.
  pcl::Indices sample;
  const std::size_t step = std::max<std::size_t>(1, remaining.size() / std::max<std::size_t>(max_sample_points_, 3));
  for (std::size_t s = 0; s < remaining.size(); s += step) sample.push_back(remaining[s]);
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<PointT>>(input_, sample, false);
  pcl::RandomSampleConsensus<PointT> ransac(model, threshold_mm_);
  ransac.setMaxIterations(max_iterations_);
  ransac.setProbability(0.999);
  if (!ransac.computeModel()) return false;
  Eigen::VectorXf coefficients;
  ransac.getModelCoefficients(coefficients);
  if (coefficients.size() != 4 || !coefficients.allFinite()) return false;
  const double norm = coefficients.head<3>().cast<double>().norm();
  if (!(norm > 0)) return false;
  plane.normal = coefficients.head<3>().cast<double>() / norm;
  plane.offset_mm = coefficients(3) / norm;
  return true;
}

template <typename PointT>
bool BoardSegmentation<PointT>::refinePlaneSegment(const std::vector<int>& candidates,
                                                   const std::vector<int>& remaining, const BoardPlane& plane,
                                                   std::vector<std::uint8_t>& taken,
                                                   detail::PlaneSegment& segment) const {
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width);
  const int height = static_cast<int>(cloud.height);

  // The board is one connected piece of the plane: keep the largest connected piece of the
  // inliers, refit by least squares on it, re-select the inliers of the refit among all the
  // candidates, and repeat. (Refitting on all inliers instead can converge to a plane through
  // part of a thin board and part of the table it lies on; a connected piece cannot.)
  std::vector<int> plane_inliers = detail::pointsNearPlane(cloud, remaining, plane, threshold_mm_);
  std::vector<int> piece = detail::largestConnectedRegion(plane_inliers, width, height, region_cell_px_);
  detail::PlaneFit fit;
  for (int it = 0; it < 3 && piece.size() >= minSegmentPoints(); ++it) {
    fit = detail::fitPlaneLeastSquares(cloud, piece);
    if (!fit.ok) break;
    plane_inliers = detail::pointsNearPlane(cloud, candidates, fit.plane, threshold_mm_);
    piece = detail::largestConnectedRegion(plane_inliers, width, height, region_cell_px_);
  }
  for (const int i : plane_inliers) taken[static_cast<std::size_t>(i)] = 1;
  if (!fit.ok || piece.size() < minSegmentPoints()) {
    // Not a usable plane: drop its RANSAC inliers from the search and go on.
    for (const int i : detail::pointsNearPlane(cloud, remaining, plane, threshold_mm_)) taken[static_cast<std::size_t>(i)] = 1;
    return false;
  }
  segment.inliers = std::move(piece);
  segment.fit = detail::fitPlaneLeastSquares(cloud, segment.inliers);
  return segment.fit.ok;
}

template <typename PointT>
const detail::PlaneSegment* BoardSegmentation<PointT>::chooseBoard(
    const std::vector<detail::PlaneSegment>& segments) const {
  // The board: of the segments large enough, the one lying in front of the most other planes
  // (a board stands on the table, so its points are on the sensor's side of the table's plane:
  // that plane's signed distance of the board's centroid is > 0, normals facing the sensor);
  // ties go to the larger segment. Nearest-centroid would fail for a board off the image centre.
  const detail::PlaneSegment* best = nullptr;
  int best_in_front = -1;
  for (const auto& s : segments) {
    if (s.fit.minor_side_mm < min_board_size_mm_) continue;
    int in_front = 0;
    for (const auto& other : segments)
      if (&other != &s && other.fit.plane.signedDistanceMm(s.fit.centroid) > threshold_mm_) ++in_front;
    if (!best || in_front > best_in_front || (in_front == best_in_front && s.inliers.size() > best->inliers.size())) {
      best = &s;
      best_in_front = in_front;
    }
  }
  return best;
}

}  // namespace gantrycal::filters
