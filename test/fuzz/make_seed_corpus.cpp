// Writes the seed corpus of fuzz_capture_loader into test/fuzz/corpus/capture_loader/:
// small organized clouds in every encoding and field layout the loader reads, so the fuzzer
// starts from valid files and mutates them. The committed seeds were made with
//   build/test/fuzz/fuzz_make_seed_corpus test/fuzz/corpus/capture_loader
// Each seed's first byte is the fuzz target's units selector (see fuzz_capture_loader.cpp).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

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

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_FOLDER\n", argv[0]);
    return 2;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir);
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
