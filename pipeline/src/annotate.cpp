// The annotated image of a capture (inspect's PNGs, report.html's pictures): what the per-capture
// stages found, drawn on the capture's image, with a legend strip below it that names each mark.
#include <gantrycal/pipeline/runner.h>

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <string>

namespace gantrycal::pipeline {
namespace {

// The marks' colours (BGR). Markers that cannot be used are magenta, so that they are not taken
// for the red tint of the NaN holes.
const cv::Scalar kRegionColour(0, 200, 0);     // the board's area, where its plane was fitted
const cv::Scalar kSegmentColour(0, 190, 230);  // the cloud's planar segments (dark yellow)
const cv::Scalar kUsedColour(255, 160, 0);
const cv::Scalar kUnusableColour(255, 0, 255);
const cv::Scalar kTextColour(235, 235, 235);
constexpr int kMinLegendWidthPx = 160;

/// A pixel of a NaN hole: the grey value tinted red.
cv::Vec3b nanTint(const cv::Vec3b& px) {
  return {static_cast<uchar>(px[0] / 2), static_cast<uchar>(px[1] / 2), static_cast<uchar>(128 + px[2] / 2)};
}

/// The image as 8-bit BGR grey, shrunk to `size` (area averaging) when that is smaller.
cv::Mat greyBgr(const cv::Mat& image, cv::Size size) {
  cv::Mat grey = image;
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  cv::Mat grey8;
  if (grey.depth() == CV_8U) {
    grey8 = grey;
  } else {
    cv::normalize(grey, grey8, 0, 255, cv::NORM_MINMAX, CV_8U);
  }
  if (size.width < grey8.cols) cv::resize(grey8, grey8, size, 0, 0, cv::INTER_AREA);
  cv::Mat out;
  cv::cvtColor(grey8, out, cv::COLOR_GRAY2BGR);
  return out;
}

/// The legend strip, `out.cols` wide, for marks drawn at `scale` (1 for a 640 px wide image).
cv::Mat legendStrip(int cols, double scale, bool charuco) {
  double font = 0.45 * scale;
  const int thick = std::max(1, static_cast<int>(std::lround(scale)));
  const int line_h = static_cast<int>(std::ceil(22 * scale));
  const int pad = static_cast<int>(std::ceil(6 * scale));
  struct Item {
    int kind;  // 0 NaN swatch, 1 board area line, 2 used marker, 3 unusable marker, 4 segment line
    std::string text;
  };
  const std::string index = charuco ? "corner id" : "row,col";
  const Item items[] = {{0, "no depth (NaN) in the cloud"},
                        {4, "planar segments of the cloud (searched first)"},
                        {1, "board area (its plane fitted here)"},
                        {2, "marker used, labelled " + index},
                        {3, "marker found, not usable (no depth / off the plane)"}};
  // As many items per line as fit; the font smaller where the longest item alone would not.
  int baseline = 0;
  const int swatch = static_cast<int>(std::ceil(16 * scale));
  double longest = 0;
  for (const auto& it : items) {
    longest = std::max<double>(longest, cv::getTextSize(it.text, cv::FONT_HERSHEY_SIMPLEX, font, thick, &baseline).width);
  }
  const double room = cols - swatch - 4.0 * pad;
  if (longest > room && room > 0) font *= room / longest;
  std::vector<int> widths;
  for (const auto& it : items) {
    widths.push_back(swatch + pad + cv::getTextSize(it.text, cv::FONT_HERSHEY_SIMPLEX, font, thick, &baseline).width +
                     3 * pad);
  }
  std::vector<cv::Point> at;
  int x = pad, lines = 1;
  for (const int w : widths) {
    if (x > pad && x + w > cols) {
      x = pad;
      ++lines;
    }
    at.emplace_back(x, pad + (lines - 1) * line_h);
    x += w;
  }
  cv::Mat strip(lines * line_h + 2 * pad, cols, CV_8UC3, cv::Scalar(40, 40, 40));
  for (std::size_t i = 0; i < at.size(); ++i) {
    const cv::Point o = at[i];
    const cv::Rect box =
        cv::Rect(o.x, o.y + (line_h - swatch) / 2, swatch, swatch) & cv::Rect(0, 0, strip.cols, strip.rows);
    if (box.empty()) continue;
    const cv::Point mid(box.x + swatch / 2, box.y + swatch / 2);
    switch (items[i].kind) {
      case 0: {
        cv::Mat cell = strip(box);
        cell.setTo(cv::Scalar(128, 128, 128));
        for (int v = 0; v < cell.rows; ++v) {
          for (int u = 0; u < cell.cols; ++u) cell.at<cv::Vec3b>(v, u) = nanTint(cell.at<cv::Vec3b>(v, u));
        }
        break;
      }
      case 1:
      case 4:
        cv::line(strip, {box.x, mid.y}, {box.x + swatch, mid.y}, items[i].kind == 1 ? kRegionColour : kSegmentColour,
                 items[i].kind == 1 ? thick + 1 : thick, cv::LINE_AA);
        break;
      default:
        cv::circle(strip, mid, static_cast<int>(4 * scale), items[i].kind == 2 ? kUsedColour : kUnusableColour,
                   thick, cv::LINE_AA);
    }
    cv::putText(strip, items[i].text, {box.x + swatch + pad, o.y + line_h / 2 + static_cast<int>(5 * scale)},
                cv::FONT_HERSHEY_SIMPLEX, font, kTextColour, thick, cv::LINE_AA);
  }
  return strip;
}

}  // namespace

cv::Mat annotateCapture(const cv::Mat& image, const pcl::PointCloud<pcl::PointXYZ>& cloud, const CaptureResult& result,
                        double zoom) {
  if (image.empty()) return {};
  const bool aligned = static_cast<int>(cloud.width) == image.cols && static_cast<int>(cloud.height) == image.rows;
  // Indexed by hand: PCL's at(u, v) refuses a cloud one row high (it calls it unorganized).
  auto hole = [&](int u, int v) {
    return !std::isfinite(cloud.points[static_cast<std::size_t>(v) * cloud.width + static_cast<std::size_t>(u)].z);
  };
  const cv::Size shrunk(std::max(1, static_cast<int>(std::lround(image.cols * zoom))),
                        std::max(1, static_cast<int>(std::lround(image.rows * zoom))));
  const bool shrink = zoom > 0 && zoom < 1 && shrunk.width < image.cols;
  cv::Mat out = greyBgr(image, shrink ? shrunk : image.size());
  zoom = shrink ? static_cast<double>(out.cols) / image.cols : 1.0;
  if (aligned && !shrink) {
    for (int v = 0; v < out.rows; ++v) {
      auto* row = out.ptr<cv::Vec3b>(v);
      for (int u = 0; u < out.cols; ++u)
        if (hole(u, v)) row[u] = nanTint(row[u]);
    }
  } else if (aligned) {
    // A shrunk pixel is tinted where at least half of the pixels it averages are holes.
    cv::Mat holes(image.rows, image.cols, CV_8UC1);
    for (int v = 0; v < holes.rows; ++v) {
      auto* row = holes.ptr<std::uint8_t>(v);
      for (int u = 0; u < holes.cols; ++u) row[u] = hole(u, v) ? 255 : 0;
    }
    cv::resize(holes, holes, out.size(), 0, 0, cv::INTER_AREA);
    for (int v = 0; v < out.rows; ++v) {
      auto* row = out.ptr<cv::Vec3b>(v);
      const auto* h = holes.ptr<std::uint8_t>(v);
      for (int u = 0; u < out.cols; ++u)
        if (h[u] >= 128) row[u] = nanTint(row[u]);
    }
  }
  // Image coordinates (pixel centres at integers) on the drawn picture.
  auto at = [&](double u, double v) {
    return cv::Point(static_cast<int>(std::lround((u + 0.5) * zoom - 0.5)),
                     static_cast<int>(std::lround((v + 0.5) * zoom - 0.5)));
  };
  const double scale = std::max(1.0, out.cols / 640.0);
  const int thick = std::max(1, static_cast<int>(std::lround(scale)));
  auto outline = [&](const std::vector<cv::Point2f>& polygon, const cv::Scalar& colour, int width) {
    if (polygon.size() < 3) return;
    std::vector<cv::Point> poly;
    for (const auto& p : polygon) poly.push_back(at(p.x, p.y));
    cv::polylines(out, poly, true, colour, width, cv::LINE_AA);
  };
  for (const auto& region : result.segment_regions) outline(region, kSegmentColour, thick);
  outline(result.board_area_polygon, kRegionColour, static_cast<int>(std::ceil(scale)) + 1);
  // Labels no wider than about the markers' spacing in the image, so that neighbours stay apart.
  std::vector<double> nearest;
  for (const auto& a : result.markers) {
    if (!std::isfinite(a.u) || !std::isfinite(a.v)) continue;
    double best = 1e30;
    for (const auto& b : result.markers) {
      if (&a == &b || !std::isfinite(b.u) || !std::isfinite(b.v)) continue;
      best = std::min(best, zoom * std::hypot(double(a.u) - b.u, double(a.v) - b.v));
    }
    if (best < 1e30) nearest.push_back(best);
  }
  double label_font = 0.38 * scale;
  if (!nearest.empty()) {
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<long>(nearest.size() / 2), nearest.end());
    int baseline = 0;
    const double width_at_1 = cv::getTextSize("6,8", cv::FONT_HERSHEY_SIMPLEX, 1.0, thick, &baseline).width;
    label_font = std::clamp(0.75 * nearest[nearest.size() / 2] / width_at_1, 0.25, label_font);
  }
  bool charuco = false;
  for (const auto& m : result.markers) {
    if (!std::isfinite(m.u) || !std::isfinite(m.v)) continue;
    const cv::Point c = at(m.u, m.v);
    const cv::Scalar colour = m.valid() ? kUsedColour : kUnusableColour;
    cv::circle(out, c, static_cast<int>(4 * scale), colour, thick, cv::LINE_AA);
    charuco = charuco || m.row < 0;
    const std::string label = m.row >= 0 ? fmt::format("{},{}", m.row, m.col) : std::to_string(m.id);
    cv::putText(out, label, c + cv::Point(static_cast<int>(5 * scale), static_cast<int>(-5 * scale)),
                cv::FONT_HERSHEY_SIMPLEX, label_font, colour, label_font < 0.5 ? 1 : thick, cv::LINE_AA);
  }
  // The legend below the image, so that it hides nothing and pixel (u, v) stays where it was;
  // none below an image too narrow to carry it readably.
  if (out.cols < kMinLegendWidthPx) return out;
  cv::Mat with_legend;
  cv::vconcat(out, legendStrip(out.cols, scale, charuco), with_legend);
  return with_legend;
}

}  // namespace gantrycal::pipeline
