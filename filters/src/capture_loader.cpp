// Capture loading: PCD (header checked first, data decoded by pcd_body.cpp) + pixel-aligned image.
#include <gantrycal/filters/capture_loader.h>

#include "pcd_body.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace gantrycal::filters {
namespace fs = std::filesystem;

std::string_view toString(ImageSource source) {
  switch (source) {
    case ImageSource::pcd_rgb: return "pcd rgb";
    case ImageSource::pcd_rgba: return "pcd rgba";
    case ImageSource::pcd_intensity: return "pcd intensity";
    case ImageSource::image_file: return "image file";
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

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw CaptureLoadError(file.string() + ": " + what);
}

/// A header that cannot describe its data: what is wrong, then what to do.
[[noreturn]] void failHeader(const fs::path& file, const std::string& what) {
  fail(file, "corrupt PCD header: " + what +
                 "; the file is damaged or was not written by a PCD writer: copy the capture again, or export it "
                 "again from the sensor's software");
}

std::vector<std::string> tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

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

/// The size of `file`, bytes, after checking that it is a regular file with something in it.
std::uint64_t checkedFileSize(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) fail(file, "not found; check the path (relative paths start at the dataset's folder)");
  if (!fs::is_regular_file(file, ec)) fail(file, "is not a regular file");
  const std::uint64_t file_size = fs::file_size(file, ec);
  if (ec) fail(file, "cannot read its size: " + ec.message());
  if (file_size == 0) fail(file, "is empty (0 bytes); the capture was not written");
  return file_size;
}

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
    img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw CaptureLoadError(file.string() + ": cannot read the image: " + e.what());
  }
  if (img.empty()) {
    throw CaptureLoadError(file.string() + ": not a readable image (PNG, TIFF, JPEG or BMP expected)");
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

Capture loadCapture(const fs::path& cloud_file, const CaptureLoadOptions& options) {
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
  capture.pcd_data = header.data;
  const std::size_t w = header.width, h = header.height, n = w * h;
  const detail::FieldView* fx = body.field("x");
  const detail::FieldView* fy = body.field("y");
  const detail::FieldView* fz = body.field("z");

  // Coordinates in file units; invalid points (non-finite, or exactly (0, 0, 0) as some
  // sensors write holes) become NaN.
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(static_cast<std::uint32_t>(w),
                                                                 static_cast<std::uint32_t>(h));
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t infinite = 0;
  std::vector<float> ranges;
  ranges.reserve(std::min<std::size_t>(n, 65536));
  const std::size_t stride = std::max<std::size_t>(1, n / 65536);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = fx->at(i), y = fy->at(i), z = fz->at(i);
    auto& q = (*cloud)[i];
    if (std::isinf(x) || std::isinf(y) || std::isinf(z)) ++infinite;
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || (x == 0 && y == 0 && z == 0)) {
      q.x = q.y = q.z = nan;
      continue;
    }
    q.x = static_cast<float>(x);
    q.y = static_cast<float>(y);
    q.z = static_cast<float>(z);
    ++capture.valid_points;
    if (i % stride == 0) ranges.push_back(static_cast<float>(std::sqrt(x * x + y * y + z * z)));
  }
  if (capture.valid_points == 0) {
    fail(cloud_file, "all " + std::to_string(n) + " points are invalid (NaN or 0); the sensor saw nothing, "
                     "or this is not the capture you meant");
  }
  if (infinite > 0) {
    capture.warnings.push_back(cloud_file.filename().string() + ": " + std::to_string(infinite) +
                               " points with infinite coordinates were treated as invalid");
  }
  if (ranges.empty()) ranges.push_back(0.0f);
  std::nth_element(ranges.begin(), ranges.begin() + static_cast<std::ptrdiff_t>(ranges.size() / 2), ranges.end());
  capture.median_range_in_file = ranges[ranges.size() / 2];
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
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  for (auto& q : cloud->points) {
    if (!std::isfinite(q.x)) continue;
    q.x *= scale;
    q.y *= scale;
    q.z *= scale;
    zmin = std::min(zmin, q.z);
    zmax = std::max(zmax, q.z);
  }
  capture.depth_min_mm = zmin;
  capture.depth_max_mm = zmax;
  capture.cloud = cloud;

  if (options.image_file) {
    capture.image_file = options.image_file;
    capture.image = loadImageFile(*options.image_file, capture.image_description);
    capture.image_source = ImageSource::image_file;
    if (capture.image.cols != static_cast<int>(w) || capture.image.rows != static_cast<int>(h)) {
      throw CaptureLoadError(options.image_file->string() + ": the image is " + std::to_string(capture.image.cols) +
                             " x " + std::to_string(capture.image.rows) + " but the cloud " + cloud_file.string() +
                             " is " + std::to_string(w) + " x " + std::to_string(h) +
                             "; the image must be pixel-aligned with the cloud (same width and height)");
    }
  } else if (!(options.geometry_only && !has_colour) && !imageFromFields(header, body, capture)) {
    fail(cloud_file, "has no usable rgb, rgba or intensity field and no image was given");
  }
  return capture;
}

}  // namespace gantrycal::filters
