#pragma once
// Loading one capture: an organized point cloud (PCD or PLY) or a depth map with intrinsics, and
// its pixel-aligned intensity image (docs/dataset-format.md, "Captures" and "Other capture formats").
// The first stage of the pipeline; a PCL user who already holds an organized
// pcl::PointCloud<PointT> and an image can skip it and hand those to the later stages.
#include <gantrycal/filters/capture_error.h>
#include <gantrycal/filters/cloud_frame.h>
#include <gantrycal/filters/depth_map.h>
#include <gantrycal/filters/ply_reader.h>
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

/// Where a capture's image came from (ply_*: the colour or intensity of a PLY's vertices).
enum class ImageSource { pcd_rgb, pcd_rgba, pcd_intensity, image_file, ply_rgb, ply_intensity };
std::string_view toString(ImageSource source);

/// What a capture's geometry was read from.
enum class CaptureFormat { pcd, ply, depth };
std::string_view toString(CaptureFormat format);  ///< "PCD", "PLY", "depth"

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
  /// Set: the file given to loadCapture is a depth map (16-bit PNG/TIFF or 32-bit float TIFF)
  /// back-projected with these intrinsics, units and depth kind; image_file is then required (unless
  /// geometry_only) and `units` is not used. Unset: the file is a PCD or PLY cloud.
  std::optional<DepthMapOptions> depth = std::nullopt;
  /// The convention of a PCD or PLY cloud's frame (`sensor.cloud_frame`): converted to the camera
  /// frame when loaded. Not used for a depth map (its points are made in the camera frame).
  CloudFrame frame = CloudFrame::camera;
  /// Check that a PCD or PLY cloud is, after `frame`'s conversion, in its sensor's camera frame
  /// (checkCloudFrame): Capture::frame, frame_problem and a warning for a turned frame.
  bool verify_frame = true;
  /// With image_file given for a PCD or PLY cloud that has its own intensity or colour: check that
  /// the image shows the same as the cloud's own at the same pixels (image_registration.h):
  /// Capture::image_problem when shifted or mirrored.
  bool verify_image = true;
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

  std::filesystem::path cloud_file;  ///< the cloud (PCD, PLY) or depth map that was read
  std::optional<std::filesystem::path> image_file;
  CaptureFormat format = CaptureFormat::pcd;
  /// e.g. "PCD binary_compressed", "PLY binary_little_endian", "depth 16-bit x 0.1 mm", "range float
  /// x 1000 mm" (a map of ranges along the pixels' rays, DepthKind::range)
  std::string format_description;
  std::string pcd_data;             ///< ascii | binary | binary_compressed (PCD only)
  /// Unit the file was in (never automatic); a depth map: m for depth_units m, otherwise mm.
  CloudUnits units = CloudUnits::mm;
  bool units_decided_automatically = false;
  double median_range_in_file = 0;  ///< median distance of the valid points, in file units

  std::size_t valid_points = 0;
  double depth_min_mm = 0;  ///< z range of the valid points
  double depth_max_mm = 0;
  std::vector<std::string> warnings;
  /// Set when a declared unit (not automatic) contradicts the data: what the points look like and
  /// what to set (also the last of `warnings`). gantrycal refuses such a capture (exit 2).
  std::string units_conflict;
  /// What checkCloudFrame found (finding `undecided` when not checked: a depth map, or
  /// verify_frame off).
  calib::SensorFrameResult frame;
  /// Set when the cloud is not in a camera frame gantrycal can calibrate (mirrored, behind the
  /// sensor, not on the grid's rays): what was seen and what to do (also the last of `warnings`).
  /// gantrycal refuses such a capture (exit 2).
  std::string frame_problem;
  /// Set when the given image is not pixel-aligned with the cloud's own intensity or colour
  /// (shifted, mirrored): what was seen and what to do. gantrycal refuses such a capture (exit 2).
  std::string image_problem;
  /// Set when a depth map's intrinsics cannot be its own: the principal point (cx, cy) outside the
  /// map, or near its far corner or a quarter of it (intrinsics for twice or half the resolution).
  /// gantrycal refuses such a capture (exit 2).
  std::string intrinsics_problem;
  /// The first reason to refuse the capture (intrinsics_problem, frame_problem, then
  /// image_problem), empty when none.
  const std::string& refusal() const {
    return !intrinsics_problem.empty() ? intrinsics_problem : frame_problem.empty() ? image_problem : frame_problem;
  }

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

/// Loads one capture. `cloud_file` is, with options.depth unset, an organized PCD (ascii, binary
/// or binary_compressed; x y z plus rgb, rgba or intensity unless options.image_file is given) or
/// an organized PLY (recognised by its `ply` magic; ascii or binary; x y z plus red green blue or
/// intensity / scalar_intensity unless options.image_file is given; grid from `obj_info num_cols`
/// / `num_rows`, else from the image's size); with options.depth set, a depth map (readDepthMap)
/// back-projected by depthToOrganizedCloud. Throws CaptureLoadError with a message naming the file
/// and what to do: not found, not a PCD or PLY, truncated or corrupt, not organized, vertex count
/// not W x H, no colour/intensity and no image, image size differing from the cloud or depth map,
/// a depth map without options.depth, all points invalid.
Capture loadCapture(const std::filesystem::path& cloud_file, const CaptureLoadOptions& options = {});

/// Decides the unit of a cloud from the median distance of its valid points (file units).
CloudUnits decideCloudUnits(double median_range);

}  // namespace gantrycal::filters
