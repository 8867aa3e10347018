// gantrycal::filters::BoardSegmentation: the non-template helpers and explicit instantiations for the
// common point types (the only translation unit that compiles PCL's sample consensus for them).
#include <gantrycal/filters/impl/board_segmentation.hpp>

#include <pcl/point_types.h>

#include <opencv2/imgproc.hpp>

namespace gantrycal::filters::detail {

std::vector<int> largestConnectedRegion(const std::vector<int>& points, int width, int height,
                                        int cell_px) {
  if (points.empty() || width <= 0 || height <= 0) return {};
  const int cell = std::max(1, cell_px);
  const int cw = (width + cell - 1) / cell;
  const int ch = (height + cell - 1) / cell;
  cv::Mat counts(ch, cw, CV_32SC1, cv::Scalar(0));
  for (const int i : points) counts.at<int>((i / width) / cell, (i % width) / cell) += 1;
  const int min_count = std::max(1, cell * cell / 8);
  cv::Mat cells = counts >= min_count;  // CV_8UC1, 255 where set
  if (cell > 1) cv::morphologyEx(cells, cells, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8UC1));
  cv::Mat labels;
  const int n_labels = cv::connectedComponents(cells, labels, 8, CV_32S);
  if (n_labels <= 1) return {};
  // The component holding most points (not most cells).
  std::vector<long long> weight(static_cast<std::size_t>(n_labels), 0);
  for (int r = 0; r < ch; ++r)
    for (int c = 0; c < cw; ++c) weight[static_cast<std::size_t>(labels.at<int>(r, c))] += counts.at<int>(r, c);
  weight[0] = -1;  // background
  const int best = static_cast<int>(std::max_element(weight.begin(), weight.end()) - weight.begin());
  std::vector<int> out;
  out.reserve(points.size());
  for (const int i : points)
    if (labels.at<int>((i / width) / cell, (i % width) / cell) == best) out.push_back(i);
  return out;
}

void regionOfPoints(const std::vector<int>& points, int width, int height,
                    std::vector<cv::Point2f>& polygon, cv::Mat& mask) {
  polygon.clear();
  mask = cv::Mat(height, width, CV_8UC1, cv::Scalar(0));
  if (points.empty()) return;
  std::vector<int> row_min(static_cast<std::size_t>(height), width), row_max(static_cast<std::size_t>(height), -1);
  for (const int i : points) {
    const auto v = static_cast<std::size_t>(i / width);
    const int u = i % width;
    row_min[v] = std::min(row_min[v], u);
    row_max[v] = std::max(row_max[v], u);
  }
  std::vector<cv::Point> extremes;
  for (int v = 0; v < height; ++v) {
    if (row_max[static_cast<std::size_t>(v)] < 0) continue;
    extremes.emplace_back(row_min[static_cast<std::size_t>(v)], v);
    extremes.emplace_back(row_max[static_cast<std::size_t>(v)], v);
  }
  std::vector<cv::Point> hull;
  cv::convexHull(extremes, hull);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  for (const auto& p : hull) polygon.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
}

}  // namespace gantrycal::filters::detail

template class gantrycal::filters::BoardSegmentation<pcl::PointXYZ>;
template class gantrycal::filters::BoardSegmentation<pcl::PointXYZI>;
template class gantrycal::filters::BoardSegmentation<pcl::PointXYZRGB>;
template class gantrycal::filters::BoardSegmentation<pcl::PointXYZRGBA>;
