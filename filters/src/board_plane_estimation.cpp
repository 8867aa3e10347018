// gantrycal::filters::BoardPlaneEstimation: the robust fit (on a small PointXYZ cloud, so it is
// compiled once), the board's area in the image, and the explicit instantiations for the common
// point types.
#include <gantrycal/filters/impl/board_plane_estimation.hpp>

#include <pcl/sample_consensus/lmeds.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace gantrycal::filters {

std::string_view toString(DepthReading reading) {
  switch (reading) {
    case DepthReading::as_given: return "as_given";
    case DepthReading::range_read_as_z: return "range_read_as_z";
    case DepthReading::z_read_as_range: return "z_read_as_range";
  }
  return "as_given";
}

namespace detail {

double robustSigma(std::vector<float>& values) {
  if (values.empty()) return 0.0;
  for (auto& v : values) v = std::abs(v);
  const auto mid = values.begin() + static_cast<long>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return 1.4826 * static_cast<double>(*mid);
}

ShadeNoise shadeNoise(const std::vector<float>& d, const std::vector<std::uint8_t>& shade, double sigmas,
                      double min_band_mm) {
  ShadeNoise out;
  std::vector<float> of[2];
  for (std::size_t k = 0; k < d.size(); ++k) of[shade[k] ? 1 : 0].push_back(d[k]);
  const double floor_sigma = min_band_mm / sigmas;
  for (int c = 0; c < 2; ++c) {
    out.count[c] = of[c].size();
    out.sigma_mm[c] = robustSigma(of[c]);
    out.band_mm[c] = std::max(min_band_mm, sigmas * out.sigma_mm[c]);
    const double s = std::max(out.sigma_mm[c], floor_sigma);
    out.weight[c] = s > 0 ? 1.0 / (s * s) : 1.0;
  }
  return out;
}

BandedFit robustPlane(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<std::uint8_t>& shade,
                      double sigmas, double min_band_mm) {
  if (sample.size() < 3 || shade.size() != sample.size()) return {};
  // 1. Least median of squares: the plane of 3 sampled points with the smallest median distance
  //    of all; 150 draws miss an all-board triple with probability (1 - 0.5^3)^150 ~ 2e-9 when
  //    half the points are the board's. On at most 1500 of the points, evenly spread: the
  //    median, and so the start, is as well defined there.
  constexpr std::size_t kLmedsPoints = 1500;
  const std::size_t step = std::max<std::size_t>(1, sample.size() / kLmedsPoints);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(sample.size() / step + 1);
  for (std::size_t k = 0; k < sample.size(); k += step) cloud->push_back(sample[k]);
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(cloud, false);
  pcl::LeastMedianSquares<pcl::PointXYZ> lmeds(model, 1e30);  // inliers: ours, below
  lmeds.setMaxIterations(150);
  if (!lmeds.computeModel()) return {};
  Eigen::VectorXf c;
  lmeds.getModelCoefficients(c);
  if (c.size() != 4 || !c.allFinite() || !(c.head<3>().norm() > 0)) return {};
  BoardPlane plane;
  plane.normal = c.head<3>().cast<double>() / c.head<3>().cast<double>().norm();
  plane.offset_mm = c(3) / c.head<3>().cast<double>().norm();
  // 2. The bands of the measured noise and refits until the inliers settle (a few rounds).
  std::vector<int> all(sample.size());
  std::iota(all.begin(), all.end(), 0);
  return bandedRefit(sample, all, shade, plane, sigmas, min_band_mm, 6);
}

double medianDistanceOfInliers(const pcl::PointCloud<pcl::PointXYZ>& sample, const BandedFit& fit,
                               const BoardPlane& other) {
  std::vector<float> d;
  d.reserve(fit.inliers.size());
  const Eigen::Vector3f n = other.normal.cast<float>();
  const auto offset = static_cast<float>(other.offset_mm);
  for (const int k : fit.inliers) d.push_back(n.dot(sample[static_cast<std::size_t>(k)].getVector3fMap()) + offset);
  if (d.empty()) return std::numeric_limits<double>::infinity();
  return robustSigma(d) / 1.4826;
}

void checkDepthReading(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<std::uint8_t>& shade,
                       const BandedFit& fit, double sigmas, double min_band_mm, BoardPlaneEstimationResult& result) {
  pcl::PointCloud<pcl::PointXYZ> few;
  std::vector<std::uint8_t> few_shade;
  for (std::size_t k = 0; k < sample.size(); k += 5) {
    few.push_back(sample[k]);
    few_shade.push_back(shade[k]);
  }
  std::vector<int> all(few.size());
  std::iota(all.begin(), all.end(), 0);
  const BandedFit as_given = bandedRefit(few, all, few_shade, fit.plane, sigmas, min_band_mm, 2);
  // A range map read as z puts each point too far by its ray factor (divide to undo it); a z map
  // read as range too near (multiply). The same surface bent the other way: refit from the plane
  // found, its offset scaled by the factors' mean.
  auto noiseWhenScaled = [&](bool divide) {
    pcl::PointCloud<pcl::PointXYZ> scaled = few;
    double mean_factor = 0.0;
    for (auto& p : scaled) {
      const double f = rayFactor(p.getVector3fMap());
      mean_factor += f;
      p.getVector3fMap() *= static_cast<float>(divide ? 1.0 / f : f);
    }
    mean_factor /= static_cast<double>(std::max<std::size_t>(1, scaled.size()));
    BoardPlane start = fit.plane;
    start.offset_mm *= divide ? 1.0 / mean_factor : mean_factor;
    const BandedFit other = bandedRefit(scaled, all, few_shade, start, sigmas, min_band_mm, 6);
    return other.ok ? other.noise_mm : 0.0;
  };
  result.noise_range_read_as_z_mm = noiseWhenScaled(true);
  result.noise_z_read_as_range_mm = noiseWhenScaled(false);
  // Another reading is named only when it makes the board clearly flatter: at most half the
  // noise, and the curvature it removes at least 0.1 mm RMS (a board bent that much is rare, and
  // a range map read as z bends a board across a quarter of the view by millimetres).
  const double given = as_given.ok ? as_given.noise_mm : fit.noise_mm;
  auto clearlyFlatter = [&](double other) {
    return other > 0 && other <= 0.5 * given && given * given - other * other >= 0.1 * 0.1;
  };
  const double a = result.noise_range_read_as_z_mm, b = result.noise_z_read_as_range_mm;
  if (clearlyFlatter(a) && (!clearlyFlatter(b) || a <= b)) {
    result.depth_reading = DepthReading::range_read_as_z;
  } else if (clearlyFlatter(b)) {
    result.depth_reading = DepthReading::z_read_as_range;
  }
}

std::vector<std::uint8_t> printShades(const std::vector<float>& intensity) {
  std::vector<std::uint8_t> shade(intensity.size(), 0);
  if (intensity.size() < 20) return shade;
  // Otsu's threshold on a 256-bin histogram of the range.
  const auto [lo_it, hi_it] = std::minmax_element(intensity.begin(), intensity.end());
  const double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) return shade;
  constexpr int kBins = 256;
  std::vector<double> count(kBins, 0.0), sum(kBins, 0.0);
  auto bin = [&](float v) { return std::min(kBins - 1, static_cast<int>((v - lo) / (hi - lo) * kBins)); };
  for (const float v : intensity) {
    count[static_cast<std::size_t>(bin(v))] += 1;
    sum[static_cast<std::size_t>(bin(v))] += v;
  }
  const double n = static_cast<double>(intensity.size());
  double total = 0;
  for (const double s : sum) total += s;
  double best = -1, n0 = 0, s0 = 0;
  int split = 0;
  for (int b = 0; b + 1 < kBins; ++b) {
    n0 += count[static_cast<std::size_t>(b)];
    s0 += sum[static_cast<std::size_t>(b)];
    if (n0 <= 0 || n0 >= n) continue;
    const double m0 = s0 / n0, m1 = (total - s0) / (n - n0);
    const double between = n0 * (n - n0) * (m1 - m0) * (m1 - m0);
    if (between > best) {
      best = between;
      split = b;
    }
  }
  // The two classes: clear when each holds >= 5 % and their means lie > 3 pooled sd apart.
  double c[2] = {0, 0}, m[2] = {0, 0}, q[2] = {0, 0};
  for (const float v : intensity) {
    const int k = bin(v) > split ? 1 : 0;
    c[k] += 1;
    m[k] += v;
    q[k] += static_cast<double>(v) * v;
  }
  if (c[0] < 0.05 * n || c[1] < 0.05 * n) return shade;
  for (int k = 0; k < 2; ++k) {
    m[k] /= c[k];
    q[k] = std::max(0.0, q[k] / c[k] - m[k] * m[k]);
  }
  const double pooled = std::sqrt((c[0] * q[0] + c[1] * q[1]) / n);
  if (!(m[1] - m[0] > 3.0 * pooled)) return shade;
  for (std::size_t k = 0; k < intensity.size(); ++k) shade[k] = bin(intensity[k]) > split ? 1 : 0;
  return shade;
}

std::vector<float> greyAt(const cv::Mat& image, const std::vector<int>& pixels) {
  std::vector<float> out;
  if (pixels.empty() || image.empty()) return out;
  // Only the bounding box of the pixels is converted.
  int u0 = image.cols, v0 = image.rows, u1 = -1, v1 = -1;
  for (const int i : pixels) {
    const int u = i % image.cols, v = i / image.cols;
    u0 = std::min(u0, u); u1 = std::max(u1, u);
    v0 = std::min(v0, v); v1 = std::max(v1, v);
  }
  const cv::Rect box(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  cv::Mat grey = image(box);
  if (grey.channels() == 3) {
    cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  } else if (grey.channels() == 4) {
    cv::cvtColor(grey, grey, cv::COLOR_BGRA2GRAY);
  }
  grey.convertTo(grey, CV_32F);
  out.reserve(pixels.size());
  for (const int i : pixels) out.push_back(grey.at<float>(i / image.cols - v0, i % image.cols - u0));
  return out;
}

std::vector<cv::Point2f> boardAreaPolygon(const std::vector<Eigen::Vector2d>& board_xy,
                                          const std::vector<Eigen::Vector2d>& image_uv, double margin_mm) {
  std::vector<cv::Point2f> polygon;
  if (image_uv.empty() || board_xy.size() != image_uv.size()) return polygon;
  if (board_xy.size() >= 4) {
    Eigen::Vector2d lo = board_xy.front(), hi = board_xy.front();
    std::vector<cv::Point2d> src, dst;
    for (std::size_t i = 0; i < board_xy.size(); ++i) {
      lo = lo.cwiseMin(board_xy[i]);
      hi = hi.cwiseMax(board_xy[i]);
      src.emplace_back(board_xy[i].x(), board_xy[i].y());
      dst.emplace_back(image_uv[i].x(), image_uv[i].y());
    }
    // A homography needs markers off one line: the bounding box must have an area.
    if ((hi - lo).minCoeff() > 1e-6) {
      const cv::Mat h = cv::findHomography(src, dst, 0);
      if (!h.empty()) {
        lo -= Eigen::Vector2d::Constant(margin_mm);
        hi += Eigen::Vector2d::Constant(margin_mm);
        const std::vector<cv::Point2d> corners{{lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()}, {lo.x(), hi.y()}};
        std::vector<cv::Point2d> mapped;
        cv::perspectiveTransform(corners, mapped, h);
        bool finite = true;
        for (const auto& p : mapped) finite = finite && std::isfinite(p.x) && std::isfinite(p.y);
        std::vector<cv::Point2f> quad;
        for (const auto& p : mapped) quad.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
        // A board seen from its front maps to a convex quadrilateral; anything else (the markers
        // far from any homography) falls back to their hull below.
        if (finite && cv::isContourConvex(quad)) return quad;
      }
    }
  }
  // Fallback: the hull of the markers grown by half their typical distance.
  std::vector<cv::Point2f> pts;
  for (const auto& p : image_uv) pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  std::vector<double> nearest;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    double best = 1e30;
    for (std::size_t j = 0; j < pts.size(); ++j)
      if (j != i) best = std::min(best, static_cast<double>(cv::norm(pts[i] - pts[j])));
    if (best < 1e30) nearest.push_back(best);
  }
  double grow = 10.0;
  if (!nearest.empty()) {
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<long>(nearest.size() / 2), nearest.end());
    grow = std::max(3.0, 0.5 * nearest[nearest.size() / 2]);
  }
  std::vector<cv::Point2f> grown;
  for (const auto& p : pts)
    for (const auto& d : {cv::Point2f(-1, -1), cv::Point2f(1, -1), cv::Point2f(1, 1), cv::Point2f(-1, 1)})
      grown.push_back(p + static_cast<float>(grow) * d);
  cv::convexHull(grown, polygon);
  return polygon;
}

std::vector<int> pixelsInside(const std::vector<cv::Point2f>& polygon, int width, int height) {
  std::vector<int> out;
  if (polygon.size() < 3 || width <= 0 || height <= 0) return out;
  const cv::Rect box = cv::boundingRect(polygon) & cv::Rect(0, 0, width, height);
  if (box.area() <= 0) return out;
  // Rasterised at 1/16 px (fillConvexPoly's shift) in a mask of the bounding box only.
  constexpr int kShift = 4;
  std::vector<cv::Point> fixed;
  for (const auto& p : polygon)
    fixed.emplace_back(static_cast<int>(std::lround((p.x - static_cast<float>(box.x)) * (1 << kShift))),
                       static_cast<int>(std::lround((p.y - static_cast<float>(box.y)) * (1 << kShift))));
  cv::Mat mask(box.size(), CV_8UC1, cv::Scalar(0));
  cv::fillConvexPoly(mask, fixed, cv::Scalar(255), cv::LINE_8, kShift);
  out.reserve(static_cast<std::size_t>(cv::countNonZero(mask)));
  for (int r = 0; r < mask.rows; ++r) {
    const std::uint8_t* row = mask.ptr<std::uint8_t>(r);
    for (int c = 0; c < mask.cols; ++c)
      if (row[c]) out.push_back((box.y + r) * width + box.x + c);
  }
  return out;
}

}  // namespace detail
}  // namespace gantrycal::filters

template class gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZ>;
template class gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZI>;
template class gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZRGB>;
template class gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZRGBA>;
