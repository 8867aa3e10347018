// Capture loading: PCD (header checked first, data decoded by pcd_body.cpp), organized PLY
// (ply_reader.cpp) or a depth map (depth_map.cpp), + pixel-aligned image. The PLY and depth forms
// implement docs/dataset-format.md, "Other capture formats (additive to version 1)".
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/image_io.h>
#include <gantrycal/filters/image_registration.h>

#include "reader_common.h"
#include "fresh_memory.h"
#include "pcd_body.h"
#include "ply_body.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace gantrycal::filters {
namespace fs = std::filesystem;

std::string_view toString(ImageSource source) {
  switch (source) {
    case ImageSource::pcd_rgb: return "pcd rgb";
    case ImageSource::pcd_rgba: return "pcd rgba";
    case ImageSource::pcd_intensity: return "pcd intensity";
    case ImageSource::image_file: return "image file";
    case ImageSource::ply_rgb: return "ply rgb";
    case ImageSource::ply_intensity: return "ply intensity";
  }
  return "?";
}

const PcdHeader::Field* PcdHeader::field(std::string_view name) const {
  for (const auto& f : fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

CloudUnits decideCloudUnits(double median_range) {
  // Structured-light sensors measure from a few cm to a few m: in metres that is < 20,
  // in millimetres > 20.
  return median_range < 20.0 ? CloudUnits::m : CloudUnits::mm;
}

namespace {

[[noreturn]] void fail(const fs::path& file, const std::string& what) { detail::failLoading(file, what); }
[[noreturn]] void failHeader(const fs::path& file, const std::string& what) { detail::failHeader(file, "PCD", what); }

std::vector<std::string> tokens(const std::string& line) { return detail::headerTokens(line); }

std::uint64_t parseCount(const fs::path& file, const std::string& key, const std::string& text) {
  std::uint64_t value = 0;
  std::size_t used = 0;
  try {
    if (text.empty() || text[0] == '-') throw std::invalid_argument(text);
    value = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size()) failHeader(file, key + " '" + text + "' is not a whole number");
  return value;
}

using detail::checkedFileSize;

/// The header's lines as written, before they are checked against each other.
struct HeaderLines {
  std::vector<std::string> names, sizes, types, counts;  // FIELDS (or COLUMNS), SIZE, TYPE, COUNT
  bool have_width = false, have_height = false, have_points = false;
};

/// Reads the header up to and including its DATA line: WIDTH, HEIGHT, POINTS, DATA and the data's
/// offset go into `h`, the field lines are returned as written. Refuses a file that is not a PCD
/// file and a line that does not belong in a header.
HeaderLines readHeaderLines(const fs::path& file, std::istream& in, PcdHeader& h) {
  HeaderLines lines;
  constexpr std::size_t kMaxHeaderBytes = 1 << 20;
  std::string line;
  std::size_t consumed = 0;
  bool first = true;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) fail(file, "not a PCD file (no DATA line in its first MiB)");
    if (in.eof() && !first) failHeader(file, "the file ends inside its header (no DATA line)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto t = tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    const std::vector<std::string> rest(t.begin() + 1, t.end());
    if (key == "VERSION") {
    } else if (key == "FIELDS" || key == "COLUMNS") {
      lines.names = rest;
    } else if (key == "SIZE") {
      lines.sizes = rest;
    } else if (key == "TYPE") {
      lines.types = rest;
    } else if (key == "COUNT") {
      lines.counts = rest;
    } else if (key == "WIDTH" && rest.size() == 1) {
      h.width = parseCount(file, key, rest[0]);
      lines.have_width = true;
    } else if (key == "HEIGHT" && rest.size() == 1) {
      h.height = parseCount(file, key, rest[0]);
      lines.have_height = true;
    } else if (key == "POINTS" && rest.size() == 1) {
      h.points = parseCount(file, key, rest[0]);
      lines.have_points = true;
    } else if (key == "VIEWPOINT") {
    } else if (key == "DATA" && rest.size() == 1) {
      h.data = rest[0];
      h.data_offset = consumed;
      break;
    } else if (first) {
      fail(file, "not a PCD file (it does not start with a PCD header; expected lines like 'VERSION 0.7', 'FIELDS x y z')");
    } else {
      failHeader(file, "unexpected line '" + line.substr(0, 60) + "'");
    }
    first = false;
  }
  if (h.data.empty()) {
    if (first) fail(file, "not a PCD file (it does not start with a PCD header)");
    failHeader(file, "no DATA line");
  }
  return lines;
}

/// The fields of FIELDS / SIZE / TYPE / COUNT, checked and laid out one after the other, into
/// `h.fields` and `h.point_size`. Returns the number of values per point.
std::uint64_t readFields(const fs::path& file, const HeaderLines& lines, PcdHeader& h) {
  const auto& names = lines.names;
  const auto& sizes = lines.sizes;
  const auto& types = lines.types;
  const auto& counts = lines.counts;
  if (names.empty()) failHeader(file, "no FIELDS line");
  if (sizes.size() != names.size() || types.size() != names.size() ||
      (!counts.empty() && counts.size() != names.size())) {
    failHeader(file, "FIELDS has " + std::to_string(names.size()) + " entries but SIZE has " +
                   std::to_string(sizes.size()) + ", TYPE " + std::to_string(types.size()) +
                   (counts.empty() ? "" : ", COUNT " + std::to_string(counts.size())) + "; they must agree");
  }
  std::size_t offset = 0;
  std::uint64_t elements = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    PcdHeader::Field f;
    f.name = names[i];
    f.size = static_cast<int>(parseCount(file, "SIZE", sizes[i]));
    f.type = types[i].size() == 1 ? types[i][0] : '?';
    f.count = counts.empty() ? 1 : static_cast<int>(parseCount(file, "COUNT", counts[i]));
    if (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8) {
      failHeader(file, "field '" + f.name + "' has SIZE " + sizes[i] + " (expected 1, 2, 4 or 8)");
    }
    if (f.type != 'I' && f.type != 'U' && f.type != 'F') {
      failHeader(file, "field '" + f.name + "' has TYPE " + types[i] + " (expected I, U or F)");
    }
    if (f.type == 'F' && f.size != 4 && f.size != 8) {
      failHeader(file, "field '" + f.name + "' is TYPE F with SIZE " + sizes[i] + " (floats are 4 or 8 bytes)");
    }
    if (f.count < 1 || f.count > 4096) {
      failHeader(file, "field '" + f.name + "' has COUNT " + std::to_string(f.count));
    }
    f.offset = offset;
    offset += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
    elements += static_cast<std::uint64_t>(f.count);
    h.fields.push_back(f);
  }
  h.point_size = offset;
  if (h.point_size > (1u << 16)) {
    failHeader(file, std::to_string(h.point_size) + " bytes per point");
  }
  return elements;
}

/// WIDTH, HEIGHT and POINTS (the last two may be left out) agree and are of a sensible size.
void checkDimensions(const fs::path& file, const HeaderLines& lines, PcdHeader& h) {
  if (!lines.have_width) failHeader(file, "no WIDTH line");
  if (!lines.have_height) h.height = 1;
  if (!lines.have_points) h.points = h.width * h.height;
  constexpr std::uint64_t kMaxSide = 1u << 20;
  if (h.width == 0 || h.height == 0 || h.width > kMaxSide || h.height > kMaxSide) {
    failHeader(file, "WIDTH " + std::to_string(h.width) + " x HEIGHT " + std::to_string(h.height));
  }
  if (h.width * h.height != h.points) {
    failHeader(file, "WIDTH x HEIGHT (" + std::to_string(h.width) + " x " + std::to_string(h.height) +
                   " = " + std::to_string(h.width * h.height) + ") does not match POINTS " + std::to_string(h.points));
  }
}

/// The file can hold what the header claims (checked before anything is allocated); `elements`
/// is the number of values per point, `in` the open file (read for a compressed block's sizes).
void checkDataFits(const fs::path& file, std::istream& in, std::uint64_t file_size, std::uint64_t elements,
                   const PcdHeader& h) {
  const std::uint64_t available = file_size > h.data_offset ? file_size - h.data_offset : 0;
  const std::uint64_t needed = h.points * h.point_size;
  // A header claiming far more than the file holds is more likely corrupt than the file cut.
  const std::string short_file = needed / 4 > file_size ? "truncated, or its header is corrupt" : "truncated";
  if (h.data == "binary") {
    if (needed > available) {
      fail(file, short_file + ": the header says " + std::to_string(h.points) + " points of " +
                     std::to_string(h.point_size) + " bytes (" + std::to_string(needed) + " bytes) but the file holds " +
                     std::to_string(available) + " bytes of data; copy the capture again");
    }
  } else if (h.data == "binary_compressed") {
    std::uint32_t sizes_u32[2] = {0, 0};
    in.clear();
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    if (available < 8 || !in.read(reinterpret_cast<char*>(sizes_u32), sizeof(sizes_u32))) {
      fail(file, "truncated: the compressed data is missing; copy the capture again");
    }
    const std::uint64_t compressed = sizes_u32[0];
    const std::uint64_t uncompressed = sizes_u32[1];
    if (uncompressed != needed) {
      fail(file, "corrupt: the compressed block unpacks to " + std::to_string(uncompressed) + " bytes but " +
                     std::to_string(h.points) + " points of " + std::to_string(h.point_size) + " bytes need " +
                     std::to_string(needed) + "; the header's WIDTH, HEIGHT or POINTS or the data is damaged: copy "
                     "the capture again, or export it again from the sensor's software");
    }
    if (compressed + 8 > available) {
      fail(file, "truncated: the compressed block is " + std::to_string(compressed) + " bytes but the file holds " +
                     std::to_string(available - 8) + "; copy the capture again");
    }
  } else {
    // ascii: every value takes at least two characters ("0 ").
    if (elements * h.points * 2 > available + 1) {
      fail(file, short_file + ": the header says " + std::to_string(h.points) + " points but the file holds only " +
                     std::to_string(available) + " bytes of text; copy the capture again");
    }
  }
}

}  // namespace

PcdHeader readPcdHeader(const fs::path& file) {
  const std::uint64_t file_size = checkedFileSize(file);
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, std::string("cannot open: ") + std::strerror(errno));

  PcdHeader h;
  const HeaderLines lines = readHeaderLines(file, in, h);
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed") {
    failHeader(file, "DATA '" + h.data + "' (expected ascii, binary or binary_compressed)");
  }
  const std::uint64_t elements = readFields(file, lines, h);
  checkDimensions(file, lines, h);
  checkDataFits(file, in, file_size, elements, h);
  if (h.height == 1) {
    fail(file, "not organized (HEIGHT 1): the loader needs the cloud as the sensor's " "width x height grid; "
               "export the capture organized (WIDTH = image width, HEIGHT = image height)");
  }
  return h;
}

namespace {

/// The image stored in the cloud's colour or intensity field. Intensity is preferred (a
/// structured-light sensor's native grey), then rgb, then rgba.
bool imageFromFields(const PcdHeader& header, const detail::PcdBody& body, Capture& capture) {
  const std::size_t w = header.width, h = header.height;
  if (const auto* f = body.field("intensity")) {
    capture.image_source = ImageSource::pcd_intensity;
    capture.image_description = std::string("intensity (") + detail::typeName(f->type) + ")";
    if (f->type == detail::PcdType::u8 || f->type == detail::PcdType::u16) {
      const bool u8 = f->type == detail::PcdType::u8;
      cv::Mat img(static_cast<int>(h), static_cast<int>(w), u8 ? CV_8UC1 : CV_16UC1);
      for (std::size_t i = 0; i < w * h; ++i) {
        const std::uint8_t* p = f->base + i * f->stride;
        if (u8) {
          img.data[i] = *p;
        } else {
          std::memcpy(img.ptr<std::uint16_t>() + i, p, 2);
        }
      }
      capture.image = img;
    } else {
      cv::Mat img(static_cast<int>(h), static_cast<int>(w), CV_32FC1);
      float* out = img.ptr<float>();
      for (std::size_t i = 0; i < w * h; ++i) {
        const double v = f->at(i);
        out[i] = std::isfinite(v) ? static_cast<float>(v) : 0.0f;
      }
      capture.image = img;
    }
    return true;
  }
  for (const char* name : {"rgb", "rgba"}) {
    const auto* f = body.field(name);
    if (!f || header.field(name)->size != 4) continue;  // packed colour is 4 bytes: b g r a
    capture.image_source = std::string(name) == "rgb" ? ImageSource::pcd_rgb : ImageSource::pcd_rgba;
    capture.image_description = std::string(name) +
                                (f->type == detail::PcdType::f32 ? " (packed float)" : " (packed uint32)");
    cv::Mat img(static_cast<int>(h), static_cast<int>(w), CV_8UC3);
    std::uint8_t* out = img.data;
    for (std::size_t i = 0; i < w * h; ++i) {
      const std::uint8_t* p = f->base + i * f->stride;  // little-endian 0x00RRGGBB: b, g, r, a
      out[3 * i + 0] = p[0];
      out[3 * i + 1] = p[1];
      out[3 * i + 2] = p[2];
    }
    capture.image = img;
    return true;
  }
  return false;
}

cv::Mat loadImageFile(const fs::path& file, std::string& description) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw CaptureLoadError(file.string() + ": image not found; check the path");
  cv::Mat img;
  try {
    img = readImage(file);
  } catch (const ImageIoError& e) {
    throw CaptureLoadError(file.string() + ": not a readable image (PNG, TIFF, JPEG or BMP expected): " + e.reason());
  }
  if (img.channels() == 4) {
    cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  } else if (img.channels() == 2) {
    cv::extractChannel(img, img, 0);
  }
  if (img.channels() != 1 && img.channels() != 3) {
    throw CaptureLoadError(file.string() + ": " + std::to_string(img.channels()) + "-channel image not supported");
  }
  if (img.depth() != CV_8U && img.depth() != CV_16U && !(img.depth() == CV_32F && img.channels() == 1)) {
    cv::Mat as_float;
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    img.convertTo(as_float, CV_32F);
    img = as_float;
  }
  const int bits = img.depth() == CV_8U ? 8 : img.depth() == CV_16U ? 16 : 32;
  description = "image " + std::to_string(bits) + "-bit " + (img.channels() == 1 ? "grey" : "colour");
  return img;
}

}  // namespace

namespace {

/// The median distance of `cloud`'s valid points (a subsample of at most 64 Ki of them).
double medianRange(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::size_t valid) {
  std::vector<float> ranges;
  ranges.reserve(std::min<std::size_t>(valid, 65536) + 1);
  const std::size_t stride = std::max<std::size_t>(1, valid / 65536);
  std::size_t k = 0;
  for (const auto& q : cloud.points) {
    if (!std::isfinite(q.x)) continue;
    if (k++ % stride == 0) ranges.push_back(std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z));
  }
  if (ranges.empty()) return 0.0;
  std::nth_element(ranges.begin(), ranges.begin() + static_cast<std::ptrdiff_t>(ranges.size() / 2), ranges.end());
  return ranges[ranges.size() / 2];
}

/// The z range of `capture.cloud`'s valid points (mm).
void depthRange(Capture& capture) {
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  for (const auto& q : capture.cloud->points) {
    if (!std::isfinite(q.x)) continue;
    zmin = std::min(zmin, q.z);
    zmax = std::max(zmax, q.z);
  }
  capture.depth_min_mm = zmin;
  capture.depth_max_mm = zmax;
}

/// A point of a cloud file that is a measurement: finite within float's range (beyond it a cast
/// would be undefined) and not exactly (0, 0, 0), as some sensors write holes.
inline bool validPoint(double x, double y, double z) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  return std::abs(x) <= kFloatMax && std::abs(y) <= kFloatMax && std::abs(z) <= kFloatMax &&
         !(x == 0 && y == 0 && z == 0);
}

/// The median distance of the valid points of a cloud file of n points (`get` as for
/// readGeometry), in file units, from about 64 Ki points spread evenly over the grid — read
/// before the cloud is built, so the cloud is written once, already in mm. A grid with too few
/// valid points among those is read whole. Nothing when no point is valid.
template <typename Get>
std::optional<double> sampledMedianRange(std::size_t n, Get get) {
  constexpr std::size_t kSample = 65536;
  constexpr std::size_t kEnough = 1024;
  std::vector<double> ranges;  // double: a range of coordinates near FLT_MAX exceeds a float
  auto take = [&](std::size_t stride) {
    ranges.clear();
    for (std::size_t i = 0; i < n; i += stride) {
      double x, y, z;
      get(i, x, y, z);
      if (validPoint(x, y, z)) ranges.push_back(std::sqrt(x * x + y * y + z * z));
    }
  };
  const std::size_t stride = std::max<std::size_t>(1, n / kSample);
  ranges.reserve(n / stride + 1);
  take(stride);
  if (ranges.size() < kEnough && stride > 1) take(1);  // sparse: every valid point (few of them)
  if (ranges.empty()) return std::nullopt;
  std::nth_element(ranges.begin(), ranges.begin() + static_cast<std::ptrdiff_t>(ranges.size() / 2), ranges.end());
  return ranges[ranges.size() / 2];
}

/// The geometry of a cloud file (PCD or PLY) of w x h points: `get(i, x, y, z)` reads point i in
/// file units. Invalid points (non-finite, or exactly (0, 0, 0) as some sensors write holes)
/// become NaN; the unit is decided or checked (units_conflict) from a sample of the points first,
/// then the cloud is built in one pass, already in mm: each point is constructed once from the
/// file's value (reserve + emplace_back: no zero-filled cloud overwritten, no second scaling pass).
template <typename Get>
void readGeometry(const fs::path& cloud_file, std::size_t w, std::size_t h, Get get, const CaptureLoadOptions& options,
                  Capture& capture) {
  const std::size_t n = w * h;
  const std::optional<double> median = sampledMedianRange(n, get);
  if (!median) {
    fail(cloud_file, "all " + std::to_string(n) + " points are invalid (NaN or 0); the sensor saw nothing, "
                     "or this is not the capture you meant");
  }
  capture.median_range_in_file = *median;
  const CloudUnits looks_like = decideCloudUnits(capture.median_range_in_file);
  if (options.units == CloudUnits::automatic) {
    capture.units = looks_like;
    capture.units_decided_automatically = true;
  } else {
    capture.units = options.units;
    if (looks_like != options.units) {
      std::ostringstream msg;
      msg << cloud_file.filename().string() << ": cloud_units is " << toString(options.units)
          << " but the median distance of its points is " << capture.median_range_in_file << ", which looks like "
          << (looks_like == CloudUnits::m ? "metres" : "millimetres") << "; set sensor: cloud_units: "
          << toString(looks_like) << " (or auto) in dataset.yaml if that is so";
      capture.units_conflict = msg.str();
      capture.warnings.push_back(capture.units_conflict);
    }
  }
  const float scale = capture.units == CloudUnits::m ? 1000.0f : 1.0f;

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  auto& points = cloud->points;
  points.reserve(n);  // allocated, not touched: each point's memory is first written by its constructor
  detail::adviseHugePages(points.data(), points.capacity() * sizeof(pcl::PointXYZ));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  std::size_t infinite = 0, valid = 0;
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  for (std::size_t i = 0; i < n; ++i) {
    double x, y, z;
    get(i, x, y, z);
    if (!validPoint(x, y, z)) {
      // Beyond float's range (a double field) counts as infinite.
      if (std::abs(x) > kFloatMax || std::abs(y) > kFloatMax || std::abs(z) > kFloatMax) ++infinite;
      points.emplace_back(nan, nan, nan);
      continue;
    }
    // As a float first, then scaled in float: the same values as the cloud in file units scaled.
    const float zs = static_cast<float>(z) * scale;
    points.emplace_back(static_cast<float>(x) * scale, static_cast<float>(y) * scale, zs);
    zmin = std::min(zmin, zs);
    zmax = std::max(zmax, zs);
    ++valid;
  }
  cloud->width = static_cast<std::uint32_t>(w);
  cloud->height = static_cast<std::uint32_t>(h);
  cloud->is_dense = false;
  capture.valid_points = valid;
  if (infinite > 0) {
    capture.warnings.push_back(cloud_file.filename().string() + ": " + std::to_string(infinite) +
                               " points with infinite coordinates were treated as invalid");
  }
  capture.cloud = cloud;
  capture.depth_min_mm = zmin;
  capture.depth_max_mm = zmax;
}

/// readGeometry of the x, y, z fields of a PCD body (detail::FieldView) or a PLY one (PlyView).
template <typename View>
void readFieldGeometry(const fs::path& cloud_file, std::size_t w, std::size_t h, const View* fx, const View* fy,
                       const View* fz, const CaptureLoadOptions& options, Capture& capture) {
  readGeometry(
      cloud_file, w, h,
      [&](std::size_t i, double& x, double& y, double& z) {
        x = fx->at(i);
        y = fy->at(i);
        z = fz->at(i);
      },
      options, capture);
}

/// The given image (in `capture`) against the cloud's own intensity or colour (in `own`):
/// Capture::image_problem when it is shifted or mirrored against it (image_registration.h).
void checkGivenImage(const Capture& own, const fs::path& cloud_file, Capture& capture) {
  const std::string own_name = "the cloud's own " + own.image_description + " in " + cloud_file.filename().string();
  const ImageRegistration r = checkImageRegistration(own.image, capture.image, own_name);
  if (r.problem.empty()) return;
  capture.image_problem = capture.image_file->string() + ": " + r.problem +
                          " (if the two are different cameras' views by design, --set load.verify_image=false skips "
                          "this check)";
  capture.warnings.push_back(capture.image_problem);
}

/// options.image_file into the capture; it must have the grid's size.
void attachImageFile(const fs::path& source, const CaptureLoadOptions& options, Capture& capture,
                     const char* what = "the cloud") {
  capture.image_file = options.image_file;
  capture.image = loadImageFile(*options.image_file, capture.image_description);
  capture.image_source = ImageSource::image_file;
  const std::size_t w = capture.width(), h = capture.height();
  if (capture.image.cols != static_cast<int>(w) || capture.image.rows != static_cast<int>(h)) {
    throw CaptureLoadError(options.image_file->string() + ": the image is " + std::to_string(capture.image.cols) +
                           " x " + std::to_string(capture.image.rows) + " but " + what + " " + source.string() +
                           " is " + std::to_string(w) + " x " + std::to_string(h) +
                           "; the image must be pixel-aligned with it (same width and height)");
  }
}

Capture loadPcdCapture(const fs::path& cloud_file, const CaptureLoadOptions& options) {
  const PcdHeader header = readPcdHeader(cloud_file);
  for (const char* axis : {"x", "y", "z"}) {
    const auto* f = header.field(axis);
    if (!f) fail(cloud_file, std::string("has no '") + axis + "' field; a capture needs x y z");
    if (f->type != 'F' || f->count != 1) {
      fail(cloud_file, std::string("field '") + axis + "' must be a single float (TYPE F, COUNT 1)");
    }
  }
  const bool has_colour = header.field("intensity") ||
                          (header.field("rgb") && header.field("rgb")->size == 4) ||
                          (header.field("rgba") && header.field("rgba")->size == 4);
  if (!has_colour && !options.image_file && !options.geometry_only) {
    fail(cloud_file, "has no rgb, rgba or intensity field and no image was given; add 'image:' to the capture "
                     "in dataset.yaml (a pixel-aligned PNG/TIFF/JPEG)");
  }

  // Decoded here, not by pcl::PCDReader: see pcd_body.h.
  const detail::PcdBody body(cloud_file, header);

  Capture capture;
  capture.cloud_file = cloud_file;
  capture.format = CaptureFormat::pcd;
  capture.pcd_data = header.data;
  capture.format_description = "PCD " + header.data;
  const detail::FieldView* fx = body.field("x");
  const detail::FieldView* fy = body.field("y");
  const detail::FieldView* fz = body.field("z");
  readFieldGeometry(cloud_file, header.width, header.height, fx, fy, fz, options, capture);

  if (options.image_file) {
    attachImageFile(cloud_file, options, capture);
    Capture own;
    if (has_colour && options.verify_image && imageFromFields(header, body, own)) {
      checkGivenImage(own, cloud_file, capture);
    }
  } else if (!(options.geometry_only && !has_colour) && !imageFromFields(header, body, capture)) {
    fail(cloud_file, "has no usable rgb, rgba or intensity field and no image was given");
  }
  return capture;
}

/// The image stored in a PLY's vertices: intensity (or scalar_intensity) as uchar, ushort or
/// float; else red green blue as uchar. False when there is none of those.
bool imageFromPly(const PlyHeader& header, const detail::PlyBody& body, Capture& capture) {
  const int w = static_cast<int>(capture.width()), h = static_cast<int>(capture.height());
  const std::size_t n = capture.width() * capture.height();
  for (const char* name : {"intensity", "scalar_intensity"}) {
    const auto* p = header.vertex().property(name);
    if (!p) continue;
    const detail::PlyView* view = body.property(name);
    const int type = p->type == PlyScalar::uint8 ? CV_8UC1 : p->type == PlyScalar::uint16 ? CV_16UC1
                   : p->type == PlyScalar::float32 ? CV_32FC1 : -1;
    if (type < 0) continue;
    cv::Mat img(h, w, type);
    for (std::size_t i = 0; i < n; ++i) {
      const double v = view->at(i);
      if (type == CV_8UC1) {
        img.data[i] = static_cast<std::uint8_t>(v);
      } else if (type == CV_16UC1) {
        img.ptr<std::uint16_t>()[i] = static_cast<std::uint16_t>(v);
      } else {
        img.ptr<float>()[i] = std::isfinite(v) ? static_cast<float>(v) : 0.0f;
      }
    }
    capture.image = img;
    capture.image_source = ImageSource::ply_intensity;
    capture.image_description = std::string(name) + " (" + std::string(toString(p->type)) + ")";
    return true;
  }
  const auto* r = header.vertex().property("red");
  const auto* g = header.vertex().property("green");
  const auto* b = header.vertex().property("blue");
  if (r && g && b && r->type == PlyScalar::uint8 && g->type == PlyScalar::uint8 && b->type == PlyScalar::uint8) {
    const detail::PlyView* vr = body.property("red");
    const detail::PlyView* vg = body.property("green");
    const detail::PlyView* vb = body.property("blue");
    cv::Mat img(h, w, CV_8UC3);
    std::uint8_t* out = img.data;
    for (std::size_t i = 0; i < n; ++i) {
      out[3 * i + 0] = *(vb->base + i * vb->stride);
      out[3 * i + 1] = *(vg->base + i * vg->stride);
      out[3 * i + 2] = *(vr->base + i * vr->stride);
    }
    capture.image = img;
    capture.image_source = ImageSource::ply_rgb;
    capture.image_description = "red green blue (uchar)";
    return true;
  }
  return false;
}

/// What the PLY's vertices hold besides x y z that could be an image, for a refusal.
std::string plyColourProperties(const PlyHeader& header) {
  std::string out;
  for (const auto& p : header.vertex().properties) {
    if (p.name == "x" || p.name == "y" || p.name == "z") continue;
    out += (out.empty() ? "" : ", ") + p.name + " (" + std::string(toString(p.type)) + ")";
  }
  return out.empty() ? "only x y z" : out;
}

Capture loadPlyCapture(const fs::path& cloud_file, const CaptureLoadOptions& options) {
  const PlyHeader header = readPlyHeader(cloud_file);
  const std::uint64_t count = header.vertex().count;
  Capture capture;
  capture.cloud_file = cloud_file;
  capture.format = CaptureFormat::ply;
  capture.format_description = "PLY " + std::string(toString(header.format));
  // The grid: obj_info num_cols / num_rows (PCL's convention), else the image's size.
  std::uint64_t w = header.num_cols, h = header.num_rows;
  cv::Mat image;
  std::string image_description;
  if (w == 0 || h == 0) {
    if (!options.image_file) {
      bool pcl_camera = false;
      for (const auto& e : header.elements) pcl_camera = pcl_camera || (e.name == "camera" && e.property("viewportx"));
      fail(cloud_file, "is not organized as far as its header says: it has no 'obj_info num_cols W' and 'obj_info "
                       "num_rows H' lines and the capture has no image to take the size from; add 'image:' (the "
                       "pixel-aligned image) to the capture in dataset.yaml, or add the two obj_info lines to the "
                       "PLY header (W x H = " + std::to_string(count) + " vertices)" +
                       (pcl_camera ? "; PCL wrote its grid into an 'element camera', which is not read: save with "
                                     "pcl::PLYWriter::write(file, cloud, binary, false) (use_camera false) to get the "
                                     "obj_info lines"
                                   : ""));
    }
    image = loadImageFile(*options.image_file, image_description);
    w = static_cast<std::uint64_t>(image.cols);
    h = static_cast<std::uint64_t>(image.rows);
  }
  if (w * h != count) {
    fail(cloud_file, "holds " + std::to_string(count) + " vertices but its grid is " + std::to_string(w) + " x " +
                         std::to_string(h) + (header.num_cols && header.num_rows ? " (obj_info num_cols / num_rows)" : " (the image's size)") +
                         " = " + std::to_string(w * h) +
                         "; an organized PLY has one vertex per pixel, holes included (as NaN or 0 0 0): export it "
                         "organized, without removing invalid points");
  }
  if (h == 1) {
    fail(cloud_file, "not organized (one row of " + std::to_string(w) + " points): the loader needs the sensor's "
                     "width x height grid; export the capture organized or give its image");
  }
  const bool has_colour = [&] {
    for (const char* name : {"intensity", "scalar_intensity"}) {
      const auto* p = header.vertex().property(name);
      if (p && (p->type == PlyScalar::uint8 || p->type == PlyScalar::uint16 || p->type == PlyScalar::float32)) return true;
    }
    const auto* r = header.vertex().property("red");
    return r && r->type == PlyScalar::uint8 && header.vertex().property("green") &&
           header.vertex().property("green")->type == PlyScalar::uint8 && header.vertex().property("blue") &&
           header.vertex().property("blue")->type == PlyScalar::uint8;
  }();
  if (!has_colour && !options.image_file && !options.geometry_only) {
    fail(cloud_file, "has no usable colour or intensity (its vertices hold " + plyColourProperties(header) +
                         "; red green blue must be uchar, intensity uchar, ushort or float) and no image was given; "
                         "add 'image:' to the capture in dataset.yaml (a pixel-aligned PNG/TIFF/JPEG)");
  }

  const detail::PlyBody body(cloud_file, header);
  const detail::PlyView* fx = body.property("x");
  const detail::PlyView* fy = body.property("y");
  const detail::PlyView* fz = body.property("z");
  if (fx->type == PlyScalar::float32 && fy->type == PlyScalar::float32 && fz->type == PlyScalar::float32 && !fx->swap) {
    // The common case (binary little endian floats, or ascii): no type switch per value.
    readGeometry(
        cloud_file, w, h,
        [&](std::size_t i, double& x, double& y, double& z) {
          float v[3];
          std::memcpy(&v[0], fx->base + i * fx->stride, 4);
          std::memcpy(&v[1], fy->base + i * fy->stride, 4);
          std::memcpy(&v[2], fz->base + i * fz->stride, 4);
          x = v[0];
          y = v[1];
          z = v[2];
        },
        options, capture);
  } else {
    readFieldGeometry(cloud_file, w, h, fx, fy, fz, options, capture);
  }
  if (options.image_file) {
    if (!image.empty()) {
      capture.image_file = options.image_file;
      capture.image = image;
      capture.image_description = image_description;
      capture.image_source = ImageSource::image_file;
    } else {
      attachImageFile(cloud_file, options, capture);
    }
    Capture own;
    own.cloud = capture.cloud;  // imageFromPly takes the grid's size from it
    if (has_colour && options.verify_image && imageFromPly(header, body, own)) {
      checkGivenImage(own, cloud_file, capture);
    }
  } else if (!(options.geometry_only && !has_colour) && !imageFromPly(header, body, capture)) {
    fail(cloud_file, "has no usable colour or intensity and no image was given");
  }
  return capture;
}

/// The first bytes of `file` (fewer when it is shorter).
std::string magicOf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char buf[8] = {};
  in.read(buf, sizeof(buf));
  return std::string(buf, static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
}

bool looksLikeImage(const std::string& m) {
  return m.rfind("\x89PNG", 0) == 0 || m.rfind("II*", 0) == 0 || m.rfind("MM\0*", 0) == 0 ||
         (m.size() >= 4 && m[0] == 'M' && m[1] == 'M' && m[2] == 0 && m[3] == '*');
}

/// Why intrinsics cannot be those of a `width` x `height` depth map, empty when they can: a
/// principal point outside the map, or one near (width, height) or (width / 4, height / 4) --
/// intrinsics of twice or half this resolution, whose back-projection scales the grid across the
/// view and reads as a wrong board spacing (issue 26). A real sensor's lies within about 10 % of
/// the centre.
std::string principalPointProblem(const DepthIntrinsics& k, int width, int height) {
  const double u = k.cx / width, v = k.cy / height;
  char text[512];
  const auto at = [&](const char* what, double factor) {
    std::snprintf(text, sizeof text,
                  "sensor.intrinsics put the principal point at (cx %.1f, cy %.1f) px, %s of this %d x %d depth map: "
                  "they look like the intrinsics of a %d x %d image; give the intrinsics for this resolution "
                  "(fx, fy, cx and cy times %g)",
                  k.cx, k.cy, what, width, height, static_cast<int>(std::lround(width * factor)),
                  static_cast<int>(std::lround(height * factor)), 1.0 / factor);
    return std::string(text);
  };
  if (std::abs(u - 1.0) < 0.15 && std::abs(v - 1.0) < 0.15) return at("near the far corner", 2.0);
  if (std::abs(u - 0.25) < 0.06 && std::abs(v - 0.25) < 0.06) return at("a quarter of the way in", 0.5);
  if (u < 0.0 || u > 1.0 || v < 0.0 || v > 1.0) {
    std::snprintf(text, sizeof text,
                  "sensor.intrinsics put the principal point at (cx %.1f, cy %.1f) px, outside this %d x %d depth map: "
                  "they are not this sensor's (or not for this resolution); give its intrinsics as its calibration "
                  "states them, in pixels of this map",
                  k.cx, k.cy, width, height);
    return text;
  }
  return {};
}

Capture loadDepthCapture(const fs::path& depth_file, const CaptureLoadOptions& options) {
  const DepthMapOptions& d = *options.depth;
  if (const std::string bad = d.intrinsics.problem(); !bad.empty()) {
    fail(depth_file, "the depth map's intrinsics are not usable: " + bad + "; give sensor.intrinsics (fx, fy, cx, cy "
                     "in pixels) as the sensor's calibration states them");
  }
  if (!(d.mm_per_unit > 0) || !std::isfinite(d.mm_per_unit)) {
    fail(depth_file, "depth units must be a positive number of mm per stored value; set sensor.depth_units to m, mm "
                     "or e.g. 0.1");
  }
  if (!options.image_file && !options.geometry_only) {
    fail(depth_file, "a depth map has no image of its own; add 'image:' (the pixel-aligned intensity or colour image) "
                     "to the capture in dataset.yaml");
  }
  const cv::Mat depth = readDepthMap(depth_file);
  Capture capture;
  capture.cloud_file = depth_file;
  capture.format = CaptureFormat::depth;
  std::ostringstream desc;
  // A range map says so ("range 16-bit x 0.1 mm", in validate's format column); z, the default,
  // keeps the text it always had.
  desc << (d.kind == DepthKind::range ? "range " : "depth ") << (depth.depth() == CV_16U ? "16-bit" : "float") << " x "
       << d.mm_per_unit << " mm";
  capture.format_description = desc.str();
  capture.units = d.mm_per_unit == 1000.0 ? CloudUnits::m : CloudUnits::mm;
  if (options.image_file) {
    // Checked before the back-projection: a depth map and an image of different sizes are not
    // one capture.
    std::string description;
    cv::Mat image = loadImageFile(*options.image_file, description);
    if (image.cols != depth.cols || image.rows != depth.rows) {
      throw CaptureLoadError(options.image_file->string() + ": the image is " + std::to_string(image.cols) + " x " +
                             std::to_string(image.rows) + " but the depth map " + depth_file.string() + " is " +
                             std::to_string(depth.cols) + " x " + std::to_string(depth.rows) +
                             "; give the image taken with this depth map, pixel-aligned (same width and height)");
    }
    capture.image = image;
    capture.image_file = options.image_file;
    capture.image_description = description;
    capture.image_source = ImageSource::image_file;
  }
  capture.intrinsics_problem = principalPointProblem(d.intrinsics, depth.cols, depth.rows);
  try {
    capture.cloud = depthToOrganizedCloud(depth, d.intrinsics, d.mm_per_unit, d.kind);
  } catch (const std::invalid_argument& e) {
    fail(depth_file, e.what());
  }
  for (const auto& q : capture.cloud->points) capture.valid_points += std::isfinite(q.z) ? 1 : 0;
  if (capture.valid_points == 0) {
    fail(depth_file, "all " + std::to_string(depth.total()) + " depth values are holes (0 or NaN); the sensor saw "
                     "nothing, or this is not the depth map you meant");
  }
  const double median_mm = medianRange(*capture.cloud, capture.valid_points);
  capture.median_range_in_file = median_mm / d.mm_per_unit;
  // As for clouds: a structured-light sensor measures from a few cm to a few m.
  if (median_mm < 20.0 || median_mm > 20000.0) {
    std::ostringstream msg;
    msg << depth_file.filename().string() << ": depth_units say " << d.mm_per_unit
        << " mm per stored value, so the median distance of its points is " << median_mm << " mm, which no "
        << "structured-light sensor measures; "
        << (median_mm < 20.0 ? "are the values metres? set sensor: depth_units: m"
                             : "are the values millimetres (or 0.1 mm)? set sensor: depth_units: mm (or 0.1)")
        << " in dataset.yaml if that is so";
    capture.units_conflict = msg.str();
    capture.warnings.push_back(capture.units_conflict);
  }
  depthRange(capture);
  return capture;
}

}  // namespace

std::string_view toString(CaptureFormat format) {
  switch (format) {
    case CaptureFormat::pcd: return "PCD";
    case CaptureFormat::ply: return "PLY";
    case CaptureFormat::depth: return "depth";
  }
  return "?";
}

namespace {

/// A cloud file's frame: `options.frame` converted, then checked (cloud_frame.h).
Capture inCameraFrame(Capture capture, const CaptureLoadOptions& options) {
  toCameraFrame(*capture.cloud, options.frame);
  if (options.frame != CloudFrame::camera) {
    std::swap(capture.depth_min_mm, capture.depth_max_mm);
    capture.depth_min_mm = -capture.depth_min_mm;
    capture.depth_max_mm = -capture.depth_max_mm;
  }
  if (!options.verify_frame) return capture;
  const CloudFrameCheck check = checkCloudFrame(*capture.cloud, capture.cloud_file.filename().string());
  capture.frame = check.fit;
  if (!check.warning.empty()) capture.warnings.push_back(check.warning);
  if (!check.problem.empty()) {
    capture.frame_problem = check.problem;
    capture.warnings.push_back(check.problem);
  }
  return capture;
}

}  // namespace

Capture loadCapture(const fs::path& cloud_file, const CaptureLoadOptions& options) {
  if (options.depth) return loadDepthCapture(cloud_file, options);
  if (cloud_file.empty()) {
    throw CaptureLoadError("no cloud file given; a capture given as 'depth:' is loaded with its intrinsics "
                           "(CaptureLoadOptions::depth, pipeline::captureLoadOptions) from CaptureSpec::source()");
  }
  checkedFileSize(cloud_file);
  if (isPlyFile(cloud_file)) return inCameraFrame(loadPlyCapture(cloud_file, options), options);
  if (looksLikeImage(magicOf(cloud_file))) {
    fail(cloud_file, "is an image, not a PCD file (nor a PLY); if it is a depth map give it as 'depth:' (not 'cloud:') with "
                     "sensor.depth_units and sensor.intrinsics in dataset.yaml; if it is the capture's picture give "
                     "it as 'image:'");
  }
  return inCameraFrame(loadPcdCapture(cloud_file, options), options);
}

}  // namespace gantrycal::filters
