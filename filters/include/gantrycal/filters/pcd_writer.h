#pragma once
// Writing organized clouds as PCD files (PCL's PCD v0.7: ascii, binary, binary_compressed), the
// counterpart of the loader's own decoder, without pcl_io: the gantrycal tool writes its
// simulated captures and located clouds with it, and a user's program may too. The files are
// laid out as pcl::PCDWriter lays them out (same header lines and fields), except that rgb is
// typed 4-byte unsigned (U) where PCL writes F for PointXYZRGB: PCL, CloudCompare and gantrycal
// read both alike.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <filesystem>
#include <string_view>

namespace gantrycal::filters {

enum class PcdDataFormat { ascii, binary, binary_compressed };

/// "ascii", "binary", "binary_compressed": the word of the file's DATA line, and the names the
/// simulator's --pcd takes.
std::string_view toString(PcdDataFormat format);

/// Writes `cloud` (its width x height grid as is; NaN points kept) to `file` in `format`.
/// Written to a temporary file beside it and renamed, so a reader never sees half a file.
/// Throws std::runtime_error naming the file when it cannot be written.
/// Instantiated for pcl::PointXYZ (x y z), PointXYZI (x y z intensity), PointXYZRGB
/// (x y z rgb) and PointXYZRGBA (x y z rgba).
template <typename PointT>
void savePcd(const std::filesystem::path& file, const pcl::PointCloud<PointT>& cloud, PcdDataFormat format);

}  // namespace gantrycal::filters
