// cxx_consumer DATASET_DIR OUT.pcd: a C++-only program on the installed package. Loads the
// dataset and its first capture, segments the board, writes the capture's cloud with gantrycal's
// PCD writer (binary_compressed) and reads it back; exit 0 when the two clouds agree.
#include <gantrycal/filters/board_segmentation.h>
#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/pcd_writer.h>
#include <gantrycal/pipeline/dataset.h>

#include <cmath>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: cxx_consumer DATASET_DIR OUT.pcd\n");
    return 2;
  }
  namespace gf = gantrycal::filters;
  try {
    const auto ds = gantrycal::pipeline::loadDataset(argv[1]);
    gf::CaptureLoadOptions options;
    options.units = gf::CloudUnits::automatic;
    const gf::Capture capture = gf::loadCapture(ds.captures.at(0).cloud, options);
    gf::BoardSegmentation<pcl::PointXYZ> segmentation;
    segmentation.setInputCloud(capture.cloud);
    const auto plane = segmentation.segment();
    if (!plane.ok) {
      std::fprintf(stderr, "segmentation failed: %s\n", plane.message.c_str());
      return 1;
    }
    gf::savePcd(argv[2], *capture.cloud, gf::PcdDataFormat::binary_compressed);
    gf::CaptureLoadOptions geometry;
    geometry.units = gf::CloudUnits::mm;
    geometry.geometry_only = true;
    const gf::Capture again = gf::loadCapture(argv[2], geometry);
    if (again.valid_points != capture.valid_points || again.width() != capture.width()) {
      std::fprintf(stderr, "written and read back: %zu valid points, expected %zu\n", again.valid_points,
                   capture.valid_points);
      return 1;
    }
    for (std::size_t i = 0; i < capture.cloud->size(); ++i) {
      const auto& a = (*capture.cloud)[i];
      const auto& b = (*again.cloud)[i];
      if (std::isfinite(a.z) != std::isfinite(b.z) || (std::isfinite(a.z) && (a.x != b.x || a.y != b.y || a.z != b.z))) {
        std::fprintf(stderr, "point %zu differs after writing and reading\n", i);
        return 1;
      }
    }
    std::printf("cxx consumer: %zu captures, %zu valid points, board plane found, PCD round trip ok\n",
                ds.captures.size(), capture.valid_points);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
