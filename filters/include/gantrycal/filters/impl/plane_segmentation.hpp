#pragma once
// Implementation of gantrycal::filters::PlaneSegmentation. Included by filters/src/plane_segmentation.cpp
// (explicit instantiations for the common point types) and by users of other point types.
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/impl/stage_input.hpp>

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

/// The plane through centroid `c` across the smallest eigenvector of the points' covariance `cov`
/// (mm^2), its normal towards the sensor origin.
inline PlaneFit planeOfMoments(const Eigen::Vector3d& c, const Eigen::Matrix3d& cov) {
  PlaneFit fit;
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
  return planeOfMoments(c, cov);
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
/// at least 1/8 of its pixels are points, then one closing step bridges single-cell gaps. Points
/// of a coarse grid (every stride-th row and column) count for stride^2 pixels each.
std::vector<int> largestConnectedRegion(const std::vector<int>& points, int width, int height,
                                        int cell_px, int stride = 1);

/// The cells (CV_8UC1, one per cell_px x cell_px cell of a width x height grid, 255 set) holding
/// any of `points`, grown by one cell: where the full grid is searched for a board found on a
/// coarse one.
cv::Mat cellsAround(const std::vector<int>& points, int width, int height, int cell_px);

/// Convex hull (px) of points of a width-wide grid, from the leftmost and rightmost point of
/// each row, and that hull filled as a CV_8UC1 mask of width x height.
void regionOfPoints(const std::vector<int>& points, int width, int height,
                    std::vector<cv::Point2f>& polygon, cv::Mat& mask, bool fill_mask = true);

}  // namespace detail

template <typename PointT>
bool PlaneSegmentation<PointT>::initCompute() {
  error_.clear();
  error_ = detail::organizedInputProblem(class_name_, input_, "call setInputCloud() first");
  if (!error_.empty()) return false;
  // No indices given: every point of the grid, visited in place (PCLBase::initCompute would
  // build a list of all of them, 20 MB at 5 MP).
  all_points_ = !indices_ || this->fake_indices_;
  if (all_points_) return true;
  if (!pcl::PCLBase<PointT>::initCompute()) {
    error_ = class_name_ + ": the indices do not fit the input cloud (more indices than points)";
    return false;
  }
  return true;
}

template <typename PointT>
int PlaneSegmentation<PointT>::searchStride() const {
  int stride = search_stride_px_;
  if (stride <= 0) {
    const std::size_t n = input_ ? static_cast<std::size_t>(input_->width) * input_->height : 0;
    stride = n >= (std::size_t{1} << 20) ? 4 : 1;
  }
  return std::max(1, std::min(stride, std::max(1, region_cell_px_)));
}

template <typename PointT>
PlaneSegmentationResult PlaneSegmentation<PointT>::segment() {
  return detail::reportingExceptions<PlaneSegmentationResult>(class_name_, [this] { return segmentImpl(); });
}

template <typename PointT>
PlaneSegmentationResult PlaneSegmentation<PointT>::segmentImpl() {
  PlaneSegmentationResult result;
  if (!initCompute()) {
    result.message = error_;
    return result;
  }
  const int stride = searchStride();
  result.search_stride = stride;
  const std::vector<int> candidates = candidatePoints(stride);
  result.candidate_points = candidates.size();
  const auto s2 = static_cast<std::size_t>(stride) * static_cast<std::size_t>(stride);
  if (candidates.size() < minSegmentPoints(stride)) {
    std::ostringstream os;
    os << class_name_ << ": only " << candidates.size() * s2 << " valid points in the "
       << (all_points_ ? "cloud" : "given indices");
    if (stride > 1) os << " (estimated from one point in every " << stride << " x " << stride << " pixels)";
    os << " (at least " << min_inliers_ << " needed); is the board in the sensor's view and lit, or is the cloud all NaN?";
    result.message = os.str();
    return result;
  }

  const std::vector<detail::PlaneSegment> segments = findPlaneSegments(candidates, stride, result.planes_examined);
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width);
  const int height = static_cast<int>(cloud.height);
  std::vector<int> planes_behind;
  const std::vector<std::size_t> order = rankCandidates(segments, planes_behind);
  for (const std::size_t k : order) {
    const detail::PlaneSegment& s = segments[k];
    PlaneCandidate c;
    c.plane = s.fit.plane;
    c.rms_mm = s.fit.rms_mm;
    c.points = s.inliers.size();
    c.minor_side_mm = s.fit.minor_side_mm;
    c.large_enough = s.fit.minor_side_mm >= min_board_size_mm_;
    c.planes_behind = planes_behind[k];
    cv::Mat unused;
    detail::regionOfPoints(s.inliers, width, height, c.region_polygon, unused, false);
    result.candidates.push_back(std::move(c));
  }
  const detail::PlaneSegment* best =
      !order.empty() && result.candidates.front().large_enough ? &segments[order.front()] : nullptr;
  auto no_plane = [&] {
    std::ostringstream os;
    os << class_name_ << ": no planar region of at least " << min_inliers_ << " points";
    if (min_board_size_mm_ > 0) os << " and " << min_board_size_mm_ << " mm across";
    os << " among " << result.planes_examined << " planes fitted to " << (stride > 1 ? "about " : "")
       << candidates.size() * s2 << " valid points (threshold " << threshold_mm_
       << " mm); check that the board is in view, or raise the threshold for a noisy sensor (on the command line "
       << "--set segment.distance_threshold_mm=" << 2.0 * threshold_mm_ << "; setDistanceThresholdMm in code)";
    return os.str();
  };
  if (!best) {
    result.message = no_plane();
    return result;
  }

  detail::PlaneSegment board;
  if (stride > 1 && full_grid_refit_) {
    // The board on the full grid, inside the cells its coarse points cover grown by one cell,
    // starting from the coarse plane: the refinement a full-grid search would end with.
    const std::vector<int> board_candidates =
        candidatePoints(1, detail::cellsAround(best->inliers, width, height, region_cell_px_));
    result.board_candidate_points = board_candidates.size();
    if (!refinePlaneSegment(board_candidates, board_candidates, best->fit.plane, 1, nullptr, board) ||
        board.fit.minor_side_mm < min_board_size_mm_) {
      result.message = no_plane();
      return result;
    }
  } else {
    board = *best;
    result.board_candidate_points = candidates.size();
  }

  result.plane = board.fit.plane;
  result.rms_mm = board.fit.rms_mm;
  PlaneCandidate& first = result.candidates.front();  // now as the full grid gives it
  first.plane = board.fit.plane;
  first.rms_mm = board.fit.rms_mm;
  first.points = board.inliers.size();
  first.minor_side_mm = board.fit.minor_side_mm;
  result.inliers.header = cloud.header;
  result.inliers.indices.assign(board.inliers.begin(), board.inliers.end());
  try {
    detail::regionOfPoints(board.inliers, width, height, result.region_polygon, result.region_mask);
    first.region_polygon = result.region_polygon;
  } catch (const std::exception& e) {
    result.message = class_name_ + ": could not outline the board region (" + e.what() + ")";
    return result;
  }
  result.ok = true;
  return result;
}

template <typename PointT>
std::vector<int> PlaneSegmentation<PointT>::candidatePoints(int stride, const cv::Mat& cells) const {
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width);
  const int height = static_cast<int>(cloud.height);
  const int n_points = width * height;
  const int cell = std::max(1, region_cell_px_);
  const bool in_cells = !cells.empty();

  // Candidates: valid points of the indices, without flying pixels. A flying pixel mixes the
  // depths of both sides of an edge; it differs in z from a valid 4-neighbour by more than
  // max_depth_jump_mm (a plane seen at grazing angles changes z by a few 0.1 mm per pixel).
  auto finite = [&](int i) {
    const PointT& p = cloud[i];
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  };
  const auto jump = static_cast<float>(max_depth_jump_mm_);
  const bool test_jump = max_depth_jump_mm_ > 0;
  auto candidate = [&](int u, int v) {
    const int i = v * width + u;
    if (!finite(i)) return false;
    if (!test_jump) return true;
    const float z = cloud[i].z;
    auto jumps = [&](int j) { return finite(j) && std::abs(cloud[j].z - z) > jump; };
    return !((u > 0 && jumps(i - 1)) || (u + 1 < width && jumps(i + 1)) || (v > 0 && jumps(i - width)) ||
             (v + 1 < height && jumps(i + width)));
  };
  auto cell_set = [&](int u, int v) { return cells.at<std::uint8_t>(v / cell, u / cell) != 0; };

  std::vector<int> candidates;
  if (all_points_) {
    // Every point of the grid, row by row (only the rows and columns of the stride, only
    // inside the cells).
    const std::size_t s2 = static_cast<std::size_t>(stride) * static_cast<std::size_t>(stride);
    candidates.reserve(static_cast<std::size_t>(n_points) / s2 + 1);
    for (int v = 0; v < height; v += stride) {
      if (in_cells) {
        const std::uint8_t* row = cells.ptr<std::uint8_t>(v / cell);
        for (int c = 0; c < cells.cols; ++c) {
          if (!row[c]) continue;
          const int u_end = std::min(width, (c + 1) * cell);
          for (int u = (c * cell + stride - 1) / stride * stride; u < u_end; u += stride)
            if (candidate(u, v)) candidates.push_back(v * width + u);
        }
      } else {
        for (int u = 0; u < width; u += stride)
          if (candidate(u, v)) candidates.push_back(v * width + u);
      }
    }
    return candidates;
  }
  candidates.reserve(indices_->size() / (static_cast<std::size_t>(stride) * static_cast<std::size_t>(stride)) + 1);
  for (const auto index : *indices_) {
    const int i = static_cast<int>(index);
    if (i < 0 || i >= n_points) continue;
    const int u = i % width, v = i / width;
    if ((stride > 1 && (u % stride != 0 || v % stride != 0)) || (in_cells && !cell_set(u, v))) continue;
    if (candidate(u, v)) candidates.push_back(i);
  }
  return candidates;
}

template <typename PointT>
std::vector<detail::PlaneSegment> PlaneSegmentation<PointT>::findPlaneSegments(
    const std::vector<int>& candidates, int stride, int& planes_examined) const {
  std::vector<detail::PlaneSegment> segments;
  // The first plane is searched among all the candidates (no copy of them); each next one among
  // the points the planes before did not take.
  std::vector<int> rest;
  const std::vector<int>* remaining = &candidates;
  std::vector<std::uint8_t> taken(static_cast<std::size_t>(input_->width) * input_->height, 0);

  for (int k = 0; k < max_planes_ && remaining->size() >= minSegmentPoints(stride); ++k) {
    ++planes_examined;
    BoardPlane plane;
    if (!ransacPlane(*remaining, plane)) break;
    detail::PlaneSegment segment;
    if (refinePlaneSegment(candidates, *remaining, plane, stride, &taken, segment))
      segments.push_back(std::move(segment));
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
bool PlaneSegmentation<PointT>::ransacPlane(const std::vector<int>& remaining, BoardPlane& plane) const {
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
bool PlaneSegmentation<PointT>::refinePlaneSegment(const std::vector<int>& candidates,
                                                   const std::vector<int>& remaining, const BoardPlane& plane,
                                                   int stride, std::vector<std::uint8_t>* taken,
                                                   detail::PlaneSegment& segment) const {
  const PointCloud& cloud = *input_;
  const int width = static_cast<int>(cloud.width);
  const int height = static_cast<int>(cloud.height);

  // The board is one connected piece of the plane: keep the largest connected piece of the
  // inliers, refit by least squares on it, re-select the inliers of the refit among all the
  // candidates, and repeat. (Refitting on all inliers instead can converge to a plane through
  // part of a thin board and part of the table it lies on; a connected piece cannot.)
  std::vector<int> plane_inliers = detail::pointsNearPlane(cloud, remaining, plane, threshold_mm_);
  std::vector<int> piece = detail::largestConnectedRegion(plane_inliers, width, height, region_cell_px_, stride);
  detail::PlaneFit fit;
  bool converged = false;
  for (int it = 0; it < 3 && piece.size() >= minSegmentPoints(stride); ++it) {
    fit = detail::fitPlaneLeastSquares(cloud, piece);
    if (!fit.ok) break;
    plane_inliers = detail::pointsNearPlane(cloud, candidates, fit.plane, threshold_mm_);
    std::vector<int> next = detail::largestConnectedRegion(plane_inliers, width, height, region_cell_px_, stride);
    converged = next == piece;  // the same piece: `fit` is its fit, and the next one would be too
    piece = std::move(next);
    if (converged) break;
  }
  if (taken)
    for (const int i : plane_inliers) (*taken)[static_cast<std::size_t>(i)] = 1;
  if (!fit.ok || piece.size() < minSegmentPoints(stride)) {
    // Not a usable plane: drop its RANSAC inliers from the search and go on.
    if (taken)
      for (const int i : detail::pointsNearPlane(cloud, remaining, plane, threshold_mm_))
        (*taken)[static_cast<std::size_t>(i)] = 1;
    return false;
  }
  segment.inliers = std::move(piece);
  segment.fit = converged ? fit : detail::fitPlaneLeastSquares(cloud, segment.inliers);
  return segment.fit.ok;
}

template <typename PointT>
std::vector<std::size_t> PlaneSegmentation<PointT>::rankCandidates(const std::vector<detail::PlaneSegment>& segments,
                                                                   std::vector<int>& planes_behind) const {
  // The board's likely segment: of those large enough, the one lying in front of the most other
  // planes (a board stands on the table, so its points are on the sensor's side of the table's
  // plane: that plane's signed distance of the board's centroid is > 0, normals facing the
  // sensor); ties go to the larger segment. Nearest-centroid would fail for a board off the image
  // centre. Only a ranking: the markers in the image decide (MarkerExtraction).
  planes_behind.assign(segments.size(), 0);
  for (std::size_t k = 0; k < segments.size(); ++k)
    for (const auto& other : segments)
      if (&other != &segments[k] && other.fit.plane.signedDistanceMm(segments[k].fit.centroid) > threshold_mm_)
        ++planes_behind[k];
  std::vector<std::size_t> order(segments.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto large = [&](std::size_t k) { return segments[k].fit.minor_side_mm >= min_board_size_mm_; };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (large(a) != large(b)) return large(a);
    if (planes_behind[a] != planes_behind[b]) return planes_behind[a] > planes_behind[b];
    return segments[a].inliers.size() > segments[b].inliers.size();
  });
  return order;
}

}  // namespace gantrycal::filters
