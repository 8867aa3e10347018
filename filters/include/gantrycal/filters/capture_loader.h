#pragma once
// Loading one capture: an organized point cloud (PCD) and its pixel-aligned intensity image.
// The first stage of the pipeline; a PCL user who already holds an organized
// pcl::PointCloud<PointT> and an image can skip it and hand those to the later stages.
#include <gantrycal/filters/units.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::filters {

/// Where a capture's image came from.
enum class ImageSource { pcd_rgb, pcd_rgba, pcd_intensity, image_file };
std::string_view toString(ImageSource source);

/// The facts of a PCD header that the loader checks before any allocation.
struct PcdHeader {
  struct Field {
    std::string name;
    int size = 0;    ///< bytes per element: 1, 2, 4 or 8
    char type = 0;   ///< 'I' signed, 'U' unsigned, 'F' floating point
    int count = 1;   ///< elements
    std::size_t offset = 0;  ///< byte offset inside one point (binary layouts)
  };
  std::vector<Field> fields;
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::uint64_t points = 0;
  std::string data;            ///< ascii | binary | binary_compressed
  std::size_t point_size = 0;  ///< bytes per point
  std::size_t data_offset = 0; ///< byte offset of the data in the file

  const Field* field(std::string_view name) const;
};

/// Thrown for a capture that cannot be loaded; the message names the file and what to do.
class CaptureLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CaptureLoadOptions {
  /// Unit of x y z in the file. `automatic` decides from the median distance of the valid points
  /// (below 20 it is metres: no structured-light sensor measures at 20 mm or less).
  CloudUnits units = CloudUnits::automatic;
  /// Optional pixel-aligned image (PNG/TIFF/JPEG/BMP, 8 or 16 bit, grey or colour); overrides the
  /// colour or intensity stored in the PCD.
  std::optional<std::filesystem::path> image_file;
  /// Only the geometry is wanted (e.g. to transform the cloud): a cloud without colour or
  /// intensity and without image_file is accepted, and Capture::image stays empty.
  bool geometry_only = false;
};

/// One loaded capture.
struct Capture {
  /// Organized (width x height as in the file), millimetres, NaN for invalid points
  /// (non-finite or (0, 0, 0) in the file).
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  /// Pixel-aligned with `cloud` (pixel (u, v) belongs to the point at column u, row v), in its
  /// stored type: CV_8UC1, CV_16UC1, CV_32FC1 (float intensity) or CV_8UC3 / CV_16UC3 (BGR).
  cv::Mat image;
  ImageSource image_source = ImageSource::pcd_rgb;
  std::string image_description;  ///< e.g. "rgb (packed float)", "image 16-bit grey"

  std::filesystem::path cloud_file;
  std::optional<std::filesystem::path> image_file;
  std::string pcd_data;             ///< ascii | binary | binary_compressed
  CloudUnits units = CloudUnits::mm;  ///< unit the file was in (never automatic)
  bool units_decided_automatically = false;
  double median_range_in_file = 0;  ///< median distance of the valid points, in file units

  std::size_t valid_points = 0;
  double depth_min_mm = 0;  ///< z range of the valid points
  double depth_max_mm = 0;
  std::vector<std::string> warnings;
  /// Set when a declared unit (not automatic) contradicts the data: what the points look like and
  /// what to set (also the last of `warnings`). gantrycal refuses such a capture (exit 2).
  std::string units_conflict;

  std::size_t width() const { return cloud ? cloud->width : 0; }
  std::size_t height() const { return cloud ? cloud->height : 0; }
  double validRatio() const {
    const std::size_t n = width() * height();
    return n ? static_cast<double>(valid_points) / static_cast<double>(n) : 0.0;
  }
};

/// Reads and checks the header of a PCD file without reading its data: field layout (SIZE, TYPE,
/// COUNT agree with FIELDS), WIDTH x HEIGHT = POINTS, and that the file is large enough to hold
/// the points it claims (so a corrupt header cannot make the reader allocate gigabytes).
/// Throws CaptureLoadError naming the file.
PcdHeader readPcdHeader(const std::filesystem::path& file);

/// Loads `cloud_file` (PCD ascii, binary or binary_compressed; organized; x y z plus rgb, rgba or
/// intensity unless options.image_file is given). Throws CaptureLoadError with a message naming
/// the file: not found, not a PCD, truncated or corrupt, not organized, no colour/intensity and no
/// image, image size differing from the cloud, all points invalid.
Capture loadCapture(const std::filesystem::path& cloud_file, const CaptureLoadOptions& options = {});

/// Decides the unit of a cloud from the median distance of its valid points (file units).
CloudUnits decideCloudUnits(double median_range);

}  // namespace gantrycal::filters
