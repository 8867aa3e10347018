// The reference process of issue 17's start-up and memory budgets: a bare PCL program (pcl_io)
// that loads one capture and exits, as a user's own tool would.
//   gantrycal_bare_pcl_load CAPTURE.pcd    -> prints the number of points; exit 1 when unreadable
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CAPTURE.pcd\n", argv[0]);
    return 2;
  }
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  if (pcl::io::loadPCDFile(argv[1], cloud) != 0) return 1;
  std::printf("%zu\n", cloud.size());
  return 0;
}
