// Depth map + intrinsics to an organized cloud. Implements docs/dataset-format.md (and
// ../shared/spec/dataset-format.md), "Other capture formats (additive to version 1)", a depth map
// with intrinsics: the stored value is z along the optical axis (0 or NaN: a hole), the point of
// pixel (u, v) is z * undistorted_ray(u, v) with the ray's z = 1, OpenCV pinhole model, pixel
// centres at integer coordinates. Additive to that (`sensor.depth_kind: range`): the stored value
// is the range along the pixel's ray, the point value * ray / |ray|.
#include <gantrycal/filters/capture_error.h>
#include "gantrycal/filters/file_kind.h"
#include <gantrycal/filters/depth_map.h>
#include <gantrycal/filters/image_io.h>

#include "fresh_memory.h"

#include <opencv2/calib3d.hpp>

#include <charconv>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <type_traits>

namespace gantrycal::filters {
namespace fs = std::filesystem;

std::string DepthIntrinsics::problem() const {
  for (const double v : {fx, fy, cx, cy}) {
    if (!std::isfinite(v)) return "fx, fy, cx and cy must be finite numbers";
  }
  for (const double v : distortion) {
    if (!std::isfinite(v)) return "the distortion coefficients must be finite numbers";
  }
  if (fx <= 0 || fy <= 0) return "fx and fy must be positive focal lengths in pixels";
  // As the dataset reader bounds them (docs/dataset-format.md): beyond these, no camera.
  if (fx > 1e6 || fy > 1e6) return "fx and fy beyond 1e6 px are no sensor's focal lengths";
  if (std::abs(cx) > 1e5 || std::abs(cy) > 1e5) return "cx and cy beyond 100000 px are no sensor's principal point";
  for (const double v : distortion) {
    if (std::abs(v) > 1e4) return "distortion coefficients beyond 1e4 are no lens's";
  }
  return {};
}

bool DepthIntrinsics::operator==(const DepthIntrinsics& o) const {
  return fx == o.fx && fy == o.fy && cx == o.cx && cy == o.cy && distortion == o.distortion;
}

std::string_view toString(DepthKind kind) { return kind == DepthKind::range ? "range" : "z"; }

std::optional<DepthKind> parseDepthKind(std::string_view text) {
  if (text == "z") return DepthKind::z;
  if (text == "range") return DepthKind::range;
  return std::nullopt;
}

std::optional<double> parseDepthUnits(std::string_view text) {
  if (text == "m") return 1000.0;
  if (text == "mm") return 1.0;
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v) || v <= 0) return std::nullopt;
  return v;
}

DepthBackProjector::DepthBackProjector(const DepthIntrinsics& intrinsics, int width, int height, DepthKind kind)
    : intrinsics_(intrinsics), width_(width), height_(height), kind_(kind) {
  if (const std::string bad = intrinsics.problem(); !bad.empty()) throw std::invalid_argument("intrinsics: " + bad);
  if (width <= 0 || height <= 0) throw std::invalid_argument("depth map size must be positive");
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const bool range = kind == DepthKind::range;
  rays_.resize((range ? 3 : 2) * n);
  // The ray (rx, ry, 1) of pixel i, in double until stored: for a range map its unit vector, so
  // that projecting a range map is one multiplication per coordinate, as for a z map.
  auto store = [&](std::size_t i, double rx, double ry) {
    if (!range) {
      rays_[2 * i] = static_cast<float>(rx);
      rays_[2 * i + 1] = static_cast<float>(ry);
      return;
    }
    const double inv_norm = 1.0 / std::sqrt(rx * rx + ry * ry + 1.0);
    rays_[3 * i] = static_cast<float>(rx * inv_norm);
    rays_[3 * i + 1] = static_cast<float>(ry * inv_norm);
    rays_[3 * i + 2] = static_cast<float>(inv_norm);
  };
  const auto& d = intrinsics.distortion;
  const bool distorted = d[0] != 0 || d[1] != 0 || d[2] != 0 || d[3] != 0 || d[4] != 0;
  if (!distorted) {
    // Exact: no iteration needed.
    for (int v = 0; v < height; ++v) {
      const double ry = (v - intrinsics.cy) / intrinsics.fy;
      const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(width);
      for (int u = 0; u < width; ++u) store(row + static_cast<std::size_t>(u), (u - intrinsics.cx) / intrinsics.fx, ry);
    }
    return;
  }
  // Every pixel centre of the grid at once, then OpenCV's iterative undistortion (more iterations
  // than its default 5, so strong distortion converges to float precision).
  cv::Mat pixels(static_cast<int>(n), 1, CV_64FC2);
  auto* p = pixels.ptr<cv::Vec2d>();
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) *p++ = cv::Vec2d(u, v);
  }
  const cv::Matx33d K(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1);
  const cv::Matx<double, 1, 5> D(d[0], d[1], d[2], d[3], d[4]);
  cv::Mat normalized;
  cv::undistortPoints(pixels, normalized, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
  const auto* q = normalized.ptr<cv::Vec2d>();
  for (std::size_t i = 0; i < n; ++i) store(i, q[i][0], q[i][1]);
}

namespace {

/// Writes the points of `depth` into `out`: over its points when it already has the grid's size
/// (a reused cloud), else constructing each point once as it is computed (reserve +
/// emplace_back: a fresh cloud is not value-initialised first and then overwritten).
/// kRange: `rays` holds the unit ray (3 floats) per pixel and the value is the range along it;
/// otherwise (rx, ry) per pixel and the value is z.
template <typename T, bool kReuse, bool kRange>
std::size_t projectRows(const cv::Mat& depth, const float* rays, float scale, pcl::PointCloud<pcl::PointXYZ>& out) {
  // In double for a double map (beyond float's range a cast is undefined); float otherwise.
  using Wide = std::conditional_t<std::is_same_v<T, double>, double, float>;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if constexpr (!kReuse) {
    out.points.clear();
    out.points.shrink_to_fit();  // a smaller cloud's buffer would be copied by the growth otherwise
    out.points.reserve(depth.total());
    detail::adviseHugePages(out.points.data(), out.points.capacity() * sizeof(pcl::PointXYZ));
  }
  std::size_t valid = 0;
  pcl::PointXYZ* dst = out.points.data();
  auto emit = [&](float x, float y, float z) {
    if constexpr (kReuse) {
      dst->x = x;
      dst->y = y;
      dst->z = z;
      ++dst;
    } else {
      out.points.emplace_back(x, y, z);
    }
  };
  constexpr int kStride = kRange ? 3 : 2;
  for (int v = 0; v < depth.rows; ++v) {
    const T* row = depth.ptr<T>(v);
    for (int u = 0; u < depth.cols; ++u, rays += kStride) {
      const Wide zw = static_cast<Wide>(row[u]) * static_cast<Wide>(scale);
      if (zw > 0 && zw <= std::numeric_limits<float>::max()) {  // false for NaN too
        const float z = static_cast<float>(zw);  // the range, for a range map
        if constexpr (kRange) {
          emit(z * rays[0], z * rays[1], z * rays[2]);
        } else {
          emit(z * rays[0], z * rays[1], z);
        }
        ++valid;
      } else {
        emit(nan, nan, nan);
      }
    }
  }
  return valid;
}

}  // namespace

std::size_t DepthBackProjector::project(const cv::Mat& depth, double mm_per_unit,
                                        pcl::PointCloud<pcl::PointXYZ>& out) const {
  if (depth.cols != width_ || depth.rows != height_) {
    throw std::invalid_argument("depth map is " + std::to_string(depth.cols) + " x " + std::to_string(depth.rows) +
                                " but the back-projector's grid is " + std::to_string(width_) + " x " +
                                std::to_string(height_));
  }
  if (!(mm_per_unit > 0) || !std::isfinite(mm_per_unit)) throw std::invalid_argument("mm_per_unit must be positive");
  const int type = depth.type();
  if (type != CV_16UC1 && type != CV_32FC1 && type != CV_64FC1) {
    throw std::invalid_argument("a depth map must be one channel of 16-bit unsigned, float or double values");
  }
  const float scale = static_cast<float>(mm_per_unit);
  const bool reuse = out.points.size() == static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  // The map's value type, a reused or a fresh cloud, z or range: each its own loop.
  auto rows = [&](auto value_type) {
    using T = decltype(value_type);
    if (kind_ == DepthKind::range) {
      return reuse ? projectRows<T, true, true>(depth, rays_.data(), scale, out)
                   : projectRows<T, false, true>(depth, rays_.data(), scale, out);
    }
    return reuse ? projectRows<T, true, false>(depth, rays_.data(), scale, out)
                 : projectRows<T, false, false>(depth, rays_.data(), scale, out);
  };
  std::size_t valid = 0;
  if (type == CV_16UC1) {
    valid = rows(std::uint16_t{});
  } else if (type == CV_32FC1) {
    valid = rows(float{});
  } else {
    valid = rows(double{});
  }
  out.width = static_cast<std::uint32_t>(width_);
  out.height = static_cast<std::uint32_t>(height_);
  out.is_dense = false;
  return valid;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr depthToOrganizedCloud(const cv::Mat& depth, const DepthIntrinsics& intrinsics,
                                                           double mm_per_unit, DepthKind kind) {
  // The rays of the last grid, shared between calls and threads (a projector is immutable).
  // Computed under the lock: captures loaded in parallel wait for one computation, not one each.
  static std::mutex mutex;
  static std::shared_ptr<const DepthBackProjector> last;
  std::shared_ptr<const DepthBackProjector> projector;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!last || last->width() != depth.cols || last->height() != depth.rows || last->intrinsics() != intrinsics ||
        last->kind() != kind) {
      last = std::make_shared<const DepthBackProjector>(intrinsics, depth.cols, depth.rows, kind);
    }
    projector = last;
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  projector->project(depth, mm_per_unit, *cloud);
  return cloud;
}

cv::Mat readDepthMap(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    throw CaptureLoadError(file.string() + ": not found; check the path (relative paths start at the dataset's folder)");
  }
  if (!fs::is_regular_file(file, ec)) throw CaptureLoadError(file.string() + ": " + notAFileProblem(file));
  cv::Mat depth;
  try {
    depth = readImage(file);
  } catch (const ImageIoError& e) {
    throw CaptureLoadError(file.string() + ": not a readable depth map (expected a 16-bit PNG or TIFF, or a 32-bit "
                                           "float TIFF; export the depth again from the sensor's software): " + e.reason());
  }
  if (depth.channels() != 1) {
    throw CaptureLoadError(file.string() + ": a depth map has one channel, this image has " +
                           std::to_string(depth.channels()) +
                           "; give the sensor's raw depth (16-bit or float), not a coloured depth picture");
  }
  if (depth.depth() != CV_16U && depth.depth() != CV_32F) {
    const std::string what = depth.depth() == CV_8U || depth.depth() == CV_8S ? "8-bit" : "of an unsupported type";
    throw CaptureLoadError(file.string() + ": the depth map is " + what +
                           "; depth needs a 16-bit PNG/TIFF (with sensor.depth_units) or a 32-bit float TIFF");
  }
  return depth;
}

}  // namespace gantrycal::filters
