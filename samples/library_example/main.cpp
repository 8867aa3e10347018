// calibrate_my_cell: gantrycal's stages in a plain PCL program.
//
//   calibrate_my_cell ROWS COLS SPACING_MM  CLOUD.pcd X Y Z  CLOUD.pcd X Y Z  CLOUD.pcd X Y Z ...
//                     --contact ROW COL X Y Z
//
// Each capture is an organized PCD with an rgb field (the sensor's intensity) and the TCP
// position in mm at which it was taken; the contact is a chessboard corner touched with the TCP.
#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 4 + 3 * 4 + 6) {
    std::fprintf(stderr, "usage: %s ROWS COLS SPACING_MM (CLOUD.pcd X Y Z)x3+ --contact ROW COL X Y Z\n", argv[0]);
    return 2;
  }
  const int rows = std::atoi(argv[1]);
  const int cols = std::atoi(argv[2]);
  const auto board = gantrycal::calib::Board::chessboard(rows, cols, std::atof(argv[3]));

  gantrycal::calib::HandEyeProblem problem;
  int arg = 4;
  for (int capture = 0; arg + 3 < argc && std::string(argv[arg]) != "--contact"; ++capture, arg += 4) {
    // 1. Load: any organized cloud the user has; here a PCD with colour.
    auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
    if (pcl::io::loadPCDFile(argv[arg], *cloud) != 0 || !cloud->isOrganized()) {
      std::fprintf(stderr, "%s: cannot read an organized cloud\n", argv[arg]);
      return 2;
    }
    cv::Mat image(static_cast<int>(cloud->height), static_cast<int>(cloud->width), CV_8UC3);
    for (int v = 0; v < image.rows; ++v)
      for (int u = 0; u < image.cols; ++u) {
        const auto& p = cloud->at(u, v);
        image.at<cv::Vec3b>(v, u) = cv::Vec3b(p.b, p.g, p.r);
      }

    // 2. The cloud's planar segments: where the board is looked for first.
    gantrycal::filters::PlaneSegmentation<pcl::PointXYZRGB> segmentation;
    segmentation.setInputCloud(cloud);
    const auto segments = segmentation.segment();  // a hint: without one the whole image is searched

    // 3. Extract the markers to sub-pixel precision, wherever the board is in the image.
    gantrycal::filters::MarkerExtraction<pcl::PointXYZRGB> extraction;
    extraction.setInputCloud(cloud);
    extraction.setInputImage(image);
    extraction.setBoard(board);
    extraction.setBoardRegions(segments.regions());
    auto found = pcl::make_shared<pcl::PointCloud<gantrycal::filters::PointMarker>>();
    const auto extracted = extraction.extract(*found);
    if (!extracted) {
      std::fprintf(stderr, "%s: %s\n", argv[arg], extracted.message.c_str());
      return 1;
    }

    // 4. The board's plane, from the cloud at and around the markers.
    gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZRGB> estimation;
    estimation.setInputCloud(cloud);
    estimation.setInputMarkers(found);
    estimation.setInputImage(image);
    estimation.setBoard(board);
    const auto plane = estimation.estimate();
    if (!plane) {
      std::fprintf(stderr, "%s: %s\n", argv[arg], plane.message.c_str());
      return 1;
    }

    // 5. Interpolate their 3D positions (viewing ray meets the board plane; markers whose
    //    surroundings lie off the plane are left out).
    gantrycal::filters::MarkerInterpolation<pcl::PointXYZRGB> interpolation;
    interpolation.setInputCloud(cloud);
    interpolation.setInputMarkers(found);
    interpolation.setBoardPlane(plane.plane);
    interpolation.setPlaneToleranceMm(plane.threshold_mm);
    pcl::PointCloud<gantrycal::filters::PointMarker> markers;
    if (!interpolation.compute(markers)) return 1;
    pcl::io::savePCDFileBinary("markers_" + std::to_string(capture) + ".pcd", markers);  // any PCL tool reads it

    problem.robot_mm.emplace_back(std::atof(argv[arg + 1]), std::atof(argv[arg + 2]), std::atof(argv[arg + 3]));
    for (const auto& m : markers) {
      if (m.valid()) problem.observations.push_back({capture, m.id, Eigen::Vector3d(m.x, m.y, m.z), m.weight});
    }
  }
  if (arg + 5 >= argc) {
    std::fprintf(stderr, "give the touched marker: --contact ROW COL X Y Z\n");
    return 2;
  }
  problem.contacts.push_back({board.index(gantrycal::calib::MarkerRef{std::atoi(argv[arg + 1]), std::atoi(argv[arg + 2])}),
                              Eigen::Vector3d(std::atof(argv[arg + 3]), std::atof(argv[arg + 4]), std::atof(argv[arg + 5]))});

  // 6. Solve tool_T_sensor.
  const auto result = gantrycal::calib::solveHandEye(problem);
  if (!result.ok()) {
    std::fprintf(stderr, "%s\n", result.message.c_str());
    return 1;
  }
  const auto& r = result.rotation;  // the calibration's transform, named by result.transformName()
  const auto& t = result.translation_mm;
  std::printf("%s:\n", result.transformName());
  for (int i = 0; i < 3; ++i) std::printf("  %12.9f %12.9f %12.9f   %10.4f\n", r(i, 0), r(i, 1), r(i, 2), t(i));
  return 0;
}
