#pragma once
// Implementation of gantrycal::filters::MarkerExtraction (the point-type part; the detection itself does
// not depend on the point type and lives in filters/src/marker_extraction.cpp).
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/impl/stage_input.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <exception>
#include <utility>
#include <vector>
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
  if (const std::string wrong_input = detail::organizedInputProblem(
          label(), input_, "call setInputCloud() with the organized cloud the image belongs to");
      !wrong_input.empty()) {
    os << wrong_input;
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
  const detail::QuietPclConsole quiet;  // never PCL's console output (initCompute's included)
  markers.clear();
  MarkerExtractionResult result;
  result.markers_expected = board_.markerCount();
  if (!initCompute()) {
    result.message = error_;
    return result;
  }
  // Search areas: the candidate regions (each with a margin), then the whole image; all within
  // the bounding box of the indices. An area equal to one searched before is not searched again.
  const cv::Rect full(0, 0, image_.cols, image_.rows);
  cv::Rect bounds = full;
  if (indices_ && !this->fake_indices_ && !indices_->empty()) {
    const int w = static_cast<int>(input_->width);
    int u0 = w, v0 = static_cast<int>(input_->height), u1 = -1, v1 = -1;
    for (const auto i : *indices_) {
      const int u = static_cast<int>(i) % w, v = static_cast<int>(i) / w;
      u0 = std::min(u0, u); u1 = std::max(u1, u);
      v0 = std::min(v0, v); v1 = std::max(v1, v);
    }
    if (u1 >= u0 && v1 >= v0) bounds &= cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  }
  std::vector<std::pair<cv::Rect, int>> areas;  // (area, its region number; 0: the whole image)
  auto add = [&](const cv::Rect& area, int region) {
    const cv::Rect a = area & bounds;
    if (a.area() == 0) return;
    for (const auto& known : areas)
      if (known.first == a) return;
    areas.emplace_back(a, region);
  };
  for (std::size_t k = 0; k < regions_.size(); ++k) {
    if (regions_[k].empty()) continue;
    const cv::Rect r = cv::boundingRect(regions_[k]);
    add(cv::Rect(r.x - region_margin_px_, r.y - region_margin_px_, r.width + 2 * region_margin_px_,
                 r.height + 2 * region_margin_px_), static_cast<int>(k) + 1);
  }
  if (search_whole_image_ || areas.empty()) add(full, 0);
  if (areas.empty()) {
    result.message = label() + ": the board region is empty or outside the image; check setBoardRegions / setIndices";
    return result;
  }

  detail::ExtractionSettings settings;
  settings.board = board_;
  settings.polarity = polarity_;
  settings.coarse_max_pixels = coarse_max_pixels_;
  settings.min_charuco_corners = min_charuco_corners_;
  settings.turned_views = turned_views_;
  settings.label = label();
  std::vector<detail::DetectedMarker> found;
  int searched = 0;
  const int searched_regions = static_cast<int>(areas.size()) - (areas.back().second == 0 ? 1 : 0);
  for (std::size_t k = 0; k < areas.size(); ++k) {
    settings.roi = areas[k].first;
    if (k + 1 == areas.size() && areas.size() > 1) {
      std::ostringstream os;
      os << "searched " << (areas[k].second == 0 ? "the whole image and, before it, " : "") << searched_regions
         << " candidate region" << (searched_regions == 1 ? "" : "s") << " (the cloud's planar segments)";
      settings.searched = os.str();
    }
    std::vector<detail::DetectedMarker> markers_here;
    MarkerExtractionResult attempt;
    try {
      attempt = detail::detectMarkers(image_, settings, markers_here);
    } catch (const std::exception& e) {  // cv::Exception from OpenCV on degenerate input
      attempt = MarkerExtractionResult{};
      attempt.message = label() + ": marker detection failed inside OpenCV (" + e.what() +
                        "); check the image and the board description";
    }
    searched = static_cast<int>(k) + 1;
    if (attempt.ok) attempt.found_in_region = areas[k].second;
    // ChArUco finds part of a board too: a region holding only part of it does not end the
    // search when the next area might hold more of its corners.
    const bool better = attempt.ok && (!result.ok || markers_here.size() > found.size());
    if (better || (!result.ok && k + 1 == areas.size())) {
      result = attempt;
      found = std::move(markers_here);
    }
    if (attempt.board_definition_wrong) {
      result = attempt;
      break;
    }
    if (result.ok && static_cast<int>(found.size()) >= board_.markerCount()) break;
  }
  result.areas_searched = searched;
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
