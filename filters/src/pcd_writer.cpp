// PCD writing without pcl_io (see gantrycal/filters/pcd_writer.h). Layouts as pcd_body.cpp
// reads them: ascii (one point per line), binary (the fields of each point back to back),
// binary_compressed (sizes, then one LZF block of the fields one after another).
#include <gantrycal/filters/pcd_writer.h>

#include "lzf.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace gantrycal::filters {
namespace fs = std::filesystem;

std::string_view toString(PcdDataFormat format) {
  switch (format) {
    case PcdDataFormat::ascii: return "ascii";
    case PcdDataFormat::binary: return "binary";
    case PcdDataFormat::binary_compressed: return "binary_compressed";
  }
  return "binary";
}

namespace {

/// One 4-byte field of a point type: its name, PCD type (F float, U unsigned) and where it is in
/// the point.
struct Field {
  const char* name;
  char type;
  std::size_t offset;
};
constexpr std::size_t kFieldSize = 4;

template <typename PointT, typename Member>
std::size_t offsetIn(const PointT& p, const Member& m) {
  return static_cast<std::size_t>(reinterpret_cast<const unsigned char*>(&m) - reinterpret_cast<const unsigned char*>(&p));
}

template <typename PointT>
std::vector<Field> fieldsOf() {
  const PointT p;
  std::vector<Field> f{{"x", 'F', offsetIn(p, p.x)}, {"y", 'F', offsetIn(p, p.y)}, {"z", 'F', offsetIn(p, p.z)}};
  if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) f.push_back({"intensity", 'F', offsetIn(p, p.intensity)});
  if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) f.push_back({"rgb", 'U', offsetIn(p, p.rgba)});
  if constexpr (std::is_same_v<PointT, pcl::PointXYZRGBA>) f.push_back({"rgba", 'U', offsetIn(p, p.rgba)});
  return f;
}

std::string header(const std::vector<Field>& fields, std::uint32_t width, std::uint32_t height, PcdDataFormat format) {
  std::string names, sizes, types, counts;
  for (const auto& f : fields) {
    names += std::string(" ") + f.name;
    sizes += " 4";
    types += std::string(" ") + f.type;
    counts += " 1";
  }
  const std::uint64_t n = std::uint64_t{width} * height;
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS" + names + "\nSIZE" + sizes + "\nTYPE" + types +
         "\nCOUNT" + counts + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " + std::string(toString(format)) + "\n";
}

/// One float as the shortest text that reads back to the same value; nan / inf / -inf.
void appendFloat(std::string& out, float v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

/// The data of the points at `base` (n points, `stride` bytes apart) in `format`.
std::string body(const std::vector<Field>& fields, const unsigned char* base, std::size_t stride, std::size_t n,
                 PcdDataFormat format, const fs::path& file) {
  const std::size_t point_size = fields.size() * kFieldSize;
  if (format == PcdDataFormat::ascii) {
    std::string out;
    out.reserve(n * fields.size() * 10);
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* p = base + i * stride;
      for (std::size_t k = 0; k < fields.size(); ++k) {
        if (k) out += ' ';
        if (fields[k].type == 'F') {
          float v;
          std::memcpy(&v, p + fields[k].offset, sizeof v);
          appendFloat(out, v);
        } else {
          std::uint32_t v;
          std::memcpy(&v, p + fields[k].offset, sizeof v);
          out += std::to_string(v);
        }
      }
      out += '\n';
    }
    return out;
  }
  const std::size_t bytes = n * point_size;
  const std::unique_ptr<unsigned char[]> packed(new unsigned char[std::max<std::size_t>(1, bytes)]);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = base + i * stride;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      // binary: point by point; binary_compressed: field by field (every point's x, then y, ...).
      unsigned char* to = format == PcdDataFormat::binary ? packed.get() + i * point_size + k * kFieldSize
                                                          : packed.get() + (k * n + i) * kFieldSize;
      std::memcpy(to, p + fields[k].offset, kFieldSize);
    }
  }
  if (format == PcdDataFormat::binary) return std::string(reinterpret_cast<const char*>(packed.get()), bytes);
  if (bytes > std::numeric_limits<std::uint32_t>::max() / 2) {
    throw std::runtime_error("cannot write " + file.string() + ": " + std::to_string(n) +
                             " points are too many for one binary_compressed block; write it binary");
  }
  const std::size_t room = detail::lzfCompressBound(bytes);
  std::string out(8 + room, '\0');
  auto* data = reinterpret_cast<std::uint8_t*>(out.data() + 8);
  const std::size_t compressed = bytes == 0 ? 0 : detail::lzfCompress(packed.get(), bytes, data, room);
  if (bytes != 0 && compressed == 0) throw std::logic_error("lzfCompress: no room for " + std::to_string(bytes) + " bytes");
  const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(compressed), static_cast<std::uint32_t>(bytes)};
  std::memcpy(out.data(), sizes, sizeof sizes);
  out.resize(8 + compressed);
  return out;
}

}  // namespace

template <typename PointT>
void savePcd(const fs::path& file, const pcl::PointCloud<PointT>& cloud, PcdDataFormat format) {
  const std::vector<Field> fields = fieldsOf<PointT>();
  const std::size_t n = cloud.points.size();
  if (std::size_t{cloud.width} * cloud.height != n) {
    throw std::invalid_argument("cannot write " + file.string() + ": the cloud's width x height (" +
                                std::to_string(cloud.width) + " x " + std::to_string(cloud.height) +
                                ") is not its number of points (" + std::to_string(n) + ")");
  }
  const auto* base = reinterpret_cast<const unsigned char*>(cloud.points.data());
  const std::string text = header(fields, cloud.width, cloud.height, format) +
                           body(fields, base, sizeof(PointT), n, format, file);
  const fs::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
      // iostreams do not promise errno; it is the system's reason when one set it.
      const int why = errno;
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + file.string() + ": " +
                               (why != 0 ? std::string(std::strerror(why)) : std::string("the write failed")) +
                               " (check that the folder exists, is writable and has space)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write " + file.string() + ": " + why);
  }
}

template void savePcd(const fs::path&, const pcl::PointCloud<pcl::PointXYZ>&, PcdDataFormat);
template void savePcd(const fs::path&, const pcl::PointCloud<pcl::PointXYZI>&, PcdDataFormat);
template void savePcd(const fs::path&, const pcl::PointCloud<pcl::PointXYZRGB>&, PcdDataFormat);
template void savePcd(const fs::path&, const pcl::PointCloud<pcl::PointXYZRGBA>&, PcdDataFormat);

}  // namespace gantrycal::filters
