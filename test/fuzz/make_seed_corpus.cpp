// Writes the seed corpus of fuzz_capture_loader into test/fuzz/corpus/capture_loader/:
// small organized clouds in every encoding and field layout the loader reads, so the fuzzer
// starts from valid files and mutates them. The committed seeds were made with
//   build/test/fuzz/fuzz_make_seed_corpus test/fuzz/corpus/capture_loader
// Each seed's first byte is the fuzz target's units selector (see fuzz_capture_loader.cpp).
// With a second argument `ply` it writes the seeds of fuzz_ply_reader instead (organized PLYs in
// every format the reader takes; first byte: units selector + image bit, see fuzz_ply_reader.cpp):
//   build/test/fuzz/fuzz_make_seed_corpus test/fuzz/corpus/ply_reader ply
#include <gantrycal/filters/ply_reader.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

template <typename PointT, typename Fill>
pcl::PointCloud<PointT> organized(int w, int h, Fill fill) {
  pcl::PointCloud<PointT> c(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      PointT& p = c.at(u, v);
      p.x = 0.5f * static_cast<float>(u - w / 2);
      p.y = 0.5f * static_cast<float>(v - h / 2);
      p.z = 400.0f + 0.01f * static_cast<float>(u);
      fill(p, u, v);
    }
  }
  c.at(1, 1).x = c.at(1, 1).y = c.at(1, 1).z = std::numeric_limits<float>::quiet_NaN();
  c.is_dense = false;
  return c;
}

/// Saves `cloud` in the three encodings, each prefixed with the units selector byte.
template <typename PointT>
void saveAll(const fs::path& dir, const std::string& stem, const pcl::PointCloud<PointT>& cloud, char units) {
  const fs::path tmp = dir / ".seed.tmp";
  for (const char* enc : {"ascii", "binary", "binary_compressed"}) {
    const std::string e = enc;
    if (e == "ascii") pcl::io::savePCDFileASCII(tmp.string(), cloud);
    else if (e == "binary") pcl::io::savePCDFileBinary(tmp.string(), cloud);
    else pcl::io::savePCDFileBinaryCompressed(tmp.string(), cloud);
    std::ifstream in(tmp, std::ios::binary);
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    std::ofstream out(dir / (stem + "_" + e + ".seed"), std::ios::binary);
    out << units << bytes;
  }
  fs::remove(tmp);
}

/// The PLY seeds: 4 x 3 grids in each format, float and double, grey and colour, one without
/// obj_info (its grid from the image), and hand-written ones with elements before and after the
/// vertices.
void plySeeds(const fs::path& dir) {
  namespace gf = gantrycal::filters;
  const int w = 4, h = 3;
  std::vector<float> xyz;
  std::vector<std::uint8_t> grey, bgr;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      xyz.insert(xyz.end(), {0.5f * static_cast<float>(u), 0.5f * static_cast<float>(v), 400.0f + static_cast<float>(u)});
      grey.push_back(static_cast<std::uint8_t>(20 * u + v));
      bgr.insert(bgr.end(), {static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(v), 9});
    }
  }
  xyz[3 * 5] = xyz[3 * 5 + 1] = xyz[3 * 5 + 2] = std::numeric_limits<float>::quiet_NaN();
  xyz[3 * 6] = xyz[3 * 6 + 1] = xyz[3 * 6 + 2] = 0.0f;
  const fs::path tmp = dir / ".seed.tmp";
  auto keep = [&](const std::string& name, char selector) {
    std::ifstream in(tmp, std::ios::binary);
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    std::ofstream(dir / (name + ".seed"), std::ios::binary) << selector << bytes;
  };
  using F = gf::PlyHeader::Format;
  for (const auto& [format, fname] : {std::pair{F::ascii, "ascii"}, std::pair{F::binary_little_endian, "le"},
                                      std::pair{F::binary_big_endian, "be"}}) {
    gf::writeOrganizedPly(tmp, w, h, xyz.data(), grey.data(), nullptr, {format, false, true});
    keep(std::string("grey_float_") + fname, 0);
    gf::writeOrganizedPly(tmp, w, h, xyz.data(), nullptr, bgr.data(), {format, true, true});
    keep(std::string("rgb_double_") + fname, 1);
    gf::writeOrganizedPly(tmp, w, h, xyz.data(), nullptr, nullptr, {format, false, false});
    keep(std::string("no_grid_image_") + fname, 4);
  }
  std::ofstream(tmp, std::ios::binary)
      << "ply\nformat ascii 1.0\ncomment hand-written\nelement info 1\nproperty int a\nobj_info num_cols 2\n"
         "obj_info num_rows 2\nelement vertex 4\nproperty float nx\nproperty float x\nproperty float y\n"
         "property float z\nproperty ushort scalar_intensity\nelement face 1\nproperty list uchar int "
         "vertex_indices\nend_header\n5\n0 1 2 500 100\n0 0 0 0 200\n0 3 4 nan 300\n0 5 6 501 400\n3 0 1 2\n";
  keep("extras_ascii", 1);
  {
    std::string s = "ply\nformat binary_little_endian 1.0\nobj_info num_cols 2\nobj_info num_rows 2\n"
                    "element camera 1\nproperty float k1\nelement vertex 4\nproperty float x\nproperty float y\n"
                    "property float z\nproperty float intensity\nelement face 1\nproperty list uchar int "
                    "vertex_indices\nend_header\n";
    const float k1 = 0.25f;
    s.append(reinterpret_cast<const char*>(&k1), 4);
    for (int i = 0; i < 4; ++i) {
      const float p[4] = {static_cast<float>(i), 1.0f, 0.5f, 100.0f * static_cast<float>(i)};
      s.append(reinterpret_cast<const char*>(p), sizeof(p));
    }
    s += std::string("\x03\0\0\0\0\x01\0\0\0\x02\0\0\0", 13);
    std::ofstream(tmp, std::ios::binary) << s;
    keep("extras_le_metres", 2);
  }
  fs::remove(tmp);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && !(argc == 3 && std::string(argv[2]) == "ply")) {
    std::fprintf(stderr, "usage: %s OUTPUT_FOLDER [ply]\n", argv[0]);
    return 2;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  if (argc == 3) {
    plySeeds(dir);
    std::printf("PLY seeds written to %s\n", dir.string().c_str());
    return 0;
  }
  saveAll(dir, "xyzi", organized<pcl::PointXYZI>(8, 6, [](auto& p, int u, int v) { p.intensity = static_cast<float>(u * 10 + v); }), 0);
  saveAll(dir, "xyzrgb_m", organized<pcl::PointXYZRGB>(6, 4, [](auto& p, int u, int v) {
            p.x *= 0.001f; p.y *= 0.001f; p.z *= 0.001f;
            p.r = static_cast<std::uint8_t>(40 * u); p.g = static_cast<std::uint8_t>(60 * v); p.b = 7;
          }), 2);
  saveAll(dir, "xyzrgba", organized<pcl::PointXYZRGBA>(5, 5, [](auto& p, int u, int v) {
            p.r = static_cast<std::uint8_t>(50 * u); p.g = static_cast<std::uint8_t>(50 * v); p.b = 9; p.a = 255;
          }), 1);
  // uint16 intensity, hand-written (PCL has no point type for it)
  {
    std::string s = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\n"
                    "SIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 4\nHEIGHT 3\nVIEWPOINT 0 0 0 1 0 0 0\n"
                    "POINTS 12\nDATA ascii\n";
    for (int i = 0; i < 12; ++i) s += std::to_string(i % 4) + " " + std::to_string(i / 4) + " 500 " + std::to_string(1000 * i) + "\n";
    std::ofstream(dir / "xyz_u16_ascii.seed", std::ios::binary) << '\0' << s;
  }
  std::printf("seeds written to %s\n", dir.string().c_str());
  return 0;
}
