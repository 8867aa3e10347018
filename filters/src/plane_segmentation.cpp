// gantrycal::filters::PlaneSegmentation: the non-template helpers and explicit instantiations for the
// common point types (the only translation unit that compiles PCL's sample consensus for them).
#include <gantrycal/filters/impl/plane_segmentation.hpp>

#include <pcl/point_types.h>

#include <opencv2/imgproc.hpp>

namespace gantrycal::filters::detail {

namespace {

/// The cell (row-major in a cw-wide grid of cell x cell pixels) of grid index i of a width-wide
/// grid, without an integer division per point: the row comes from a multiplication by 1/width,
/// corrected by one where rounding put it off, the cell column from a table.
class CellOfIndex {
 public:
  CellOfIndex(int width, int height, int cell) : width_(width), inv_width_(1.0 / width), cw_((width + cell - 1) / cell) {
    col_.resize(static_cast<std::size_t>(width));
    for (int u = 0; u < width; ++u) col_[static_cast<std::size_t>(u)] = u / cell;
    row_.resize(static_cast<std::size_t>(height));
    for (int v = 0; v < height; ++v) row_[static_cast<std::size_t>(v)] = (v / cell) * cw_;
  }
  int operator()(int i) const {
    int v = static_cast<int>(i * inv_width_);
    if (v * width_ > i) --v;
    else if ((v + 1) * width_ <= i) ++v;
    return row_[static_cast<std::size_t>(v)] + col_[static_cast<std::size_t>(i - v * width_)];
  }

 private:
  int width_;
  double inv_width_;
  int cw_;
  std::vector<int> col_, row_;
};

}  // namespace

std::vector<int> largestConnectedRegion(const std::vector<int>& points, int width, int height,
                                        int cell_px, int stride) {
  if (points.empty() || width <= 0 || height <= 0) return {};
  const int cell = std::max(1, cell_px);
  const int cw = (width + cell - 1) / cell;
  const int ch = (height + cell - 1) / cell;
  const CellOfIndex cell_of(width, height, cell);
  cv::Mat counts(ch, cw, CV_32SC1, cv::Scalar(0));
  int* const count = counts.ptr<int>();  // continuous: made here
  for (const int i : points) ++count[cell_of(i)];
  const int step = std::max(1, stride);
  const int min_count = std::max(1, cell * cell / (8 * step * step));
  cv::Mat cells = counts >= min_count;  // CV_8UC1, 255 where set
  if (cell > 1) cv::morphologyEx(cells, cells, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8UC1));
  cv::Mat labels;
  const int n_labels = cv::connectedComponents(cells, labels, 8, CV_32S);
  if (n_labels <= 1) return {};
  // The component holding most points (not most cells).
  std::vector<long long> weight(static_cast<std::size_t>(n_labels), 0);
  const int* const label = labels.ptr<int>();  // continuous: made by connectedComponents
  for (int k = 0; k < ch * cw; ++k) weight[static_cast<std::size_t>(label[k])] += count[k];
  weight[0] = -1;  // background
  const int best = static_cast<int>(std::max_element(weight.begin(), weight.end()) - weight.begin());
  std::vector<int> out;
  out.reserve(points.size());
  for (const int i : points)
    if (label[cell_of(i)] == best) out.push_back(i);
  return out;
}

cv::Mat cellsAround(const std::vector<int>& points, int width, int height, int cell_px) {
  const int cell = std::max(1, cell_px);
  const int cw = (width + cell - 1) / cell;
  const int ch = (height + cell - 1) / cell;
  cv::Mat cells(ch, cw, CV_8UC1, cv::Scalar(0));
  if (points.empty() || width <= 0 || height <= 0) return cells;
  const CellOfIndex cell_of(width, height, cell);
  std::uint8_t* const c = cells.ptr<std::uint8_t>();  // continuous: made here
  for (const int i : points) c[cell_of(i)] = 255;
  cv::dilate(cells, cells, cv::Mat::ones(3, 3, CV_8UC1));
  return cells;
}

void regionOfPoints(const std::vector<int>& points, int width, int height,
                    std::vector<cv::Point2f>& polygon, cv::Mat& mask, bool fill_mask) {
  polygon.clear();
  mask = fill_mask ? cv::Mat(height, width, CV_8UC1, cv::Scalar(0)) : cv::Mat();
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
  if (fill_mask) cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  for (const auto& p : hull) polygon.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
}

}  // namespace gantrycal::filters::detail

template class gantrycal::filters::PlaneSegmentation<pcl::PointXYZ>;
template class gantrycal::filters::PlaneSegmentation<pcl::PointXYZI>;
template class gantrycal::filters::PlaneSegmentation<pcl::PointXYZRGB>;
template class gantrycal::filters::PlaneSegmentation<pcl::PointXYZRGBA>;
