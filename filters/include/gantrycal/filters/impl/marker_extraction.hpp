#pragma once
// Implementation of gantrycal::filters::MarkerExtraction (the point-type part; the detection itself does
// not depend on the point type and lives in filters/src/marker_extraction.cpp).
#include <gantrycal/filters/marker_extraction.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <exception>
#include <sstream>

namespace gantrycal::filters {

template <typename PointT>
std::string MarkerExtraction<PointT>::label() const {
  return capture_name_.empty() ? class_name_ : class_name_ + " (capture '" + capture_name_ + "')";
}

template <typename PointT>
bool MarkerExtraction<PointT>::initCompute() {
  error_.clear();
  // PCLBase::initCompute only for indices a caller gave: without them it would build a list of
  // every point (20 MB at 5 MP) that this stage never reads.
  std::ostringstream os;
  if (!input_) {
    os << label() << ": no input cloud; call setInputCloud() with the organized cloud the image belongs to";
  } else if (!input_->isOrganized() || input_->width < 2) {
    os << label() << ": the input cloud is not organized (width " << input_->width << ", height "
       << input_->height << "); give it the sensor's organized grid (height > 1)";
  } else if (image_.empty()) {
    os << label() << ": no image; call setInputImage() with the capture's pixel-aligned image";
  } else if (image_.cols != static_cast<int>(input_->width) || image_.rows != static_cast<int>(input_->height)) {
    os << label() << ": the image is " << image_.cols << " x " << image_.rows << " but the cloud is "
       << input_->width << " x " << input_->height << "; they must be pixel-aligned";
  } else if (const std::string bad = board_.validate(); !bad.empty()) {
    os << label() << ": " << bad;
  } else if (this->indices_ && !this->fake_indices_ && !pcl::PCLBase<PointT>::initCompute()) {
    os << label() << ": the indices do not fit the input cloud";
  }
  error_ = os.str();
  return error_.empty();
}

template <typename PointT>
MarkerExtractionResult MarkerExtraction<PointT>::extract(MarkerCloud& markers) {
  markers.clear();
  MarkerExtractionResult result;
  result.markers_expected = board_.markerCount();
  if (!initCompute()) {
    result.message = error_;
    return result;
  }
  // Search area: the board region (with a margin), within the bounding box of the indices.
  const cv::Rect full(0, 0, image_.cols, image_.rows);
  cv::Rect roi = full;
  if (!region_.empty()) {
    const cv::Rect r = cv::boundingRect(region_);
    roi = cv::Rect(r.x - region_margin_px_, r.y - region_margin_px_, r.width + 2 * region_margin_px_,
                   r.height + 2 * region_margin_px_) & full;
  }
  if (indices_ && !this->fake_indices_ && !indices_->empty()) {
    const int w = static_cast<int>(input_->width);
    int u0 = w, v0 = static_cast<int>(input_->height), u1 = -1, v1 = -1;
    for (const auto i : *indices_) {
      const int u = static_cast<int>(i) % w, v = static_cast<int>(i) / w;
      u0 = std::min(u0, u); u1 = std::max(u1, u);
      v0 = std::min(v0, v); v1 = std::max(v1, v);
    }
    if (u1 >= u0 && v1 >= v0) roi &= cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  }
  if (roi.area() == 0) {
    result.message = label() + ": the board region is empty or outside the image; check setBoardRegion / setIndices";
    return result;
  }

  detail::ExtractionSettings settings;
  settings.board = board_;
  settings.polarity = polarity_;
  settings.roi = roi;
  settings.coarse_max_pixels = coarse_max_pixels_;
  settings.min_charuco_corners = min_charuco_corners_;
  settings.label = label();
  std::vector<detail::DetectedMarker> found;
  try {
    result = detail::detectMarkers(image_, settings, found);
  } catch (const std::exception& e) {  // cv::Exception from OpenCV on degenerate input
    result = MarkerExtractionResult{};
    result.message = label() + ": marker detection failed inside OpenCV (" + e.what() +
                     "); check the image and the board description";
  }
  result.markers_expected = board_.markerCount();
  if (!result.ok) return result;

  markers.header = input_->header;
  markers.reserve(found.size());
  for (const auto& f : found) {
    PointMarker m;
    m.u = static_cast<float>(f.u);
    m.v = static_cast<float>(f.v);
    m.row = f.row;
    m.col = f.col;
    m.id = f.id;
    markers.push_back(m);
  }
  markers.width = static_cast<std::uint32_t>(markers.size());
  markers.height = 1;
  markers.is_dense = false;
  return result;
}

}  // namespace gantrycal::filters
