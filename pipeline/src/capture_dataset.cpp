// A dataset of one capture, from a command line's board options (`gantrycal inspect CAPTURE.pcd`),
// checked as dataset.yaml's board and cloud units are.
#include <gantrycal/pipeline/dataset.h>

#include <sstream>

namespace gantrycal::pipeline {

Dataset singleCaptureDataset(const SingleCaptureOptions& o) {
  const auto pattern = calib::parsePattern(o.pattern);
  if (!pattern || *pattern == Pattern::charuco) {
    throw DatasetError("--pattern '" + o.pattern +
                       "': use chessboard, circles or asymmetric_circles for a single capture "
                       "(a ChArUco board needs its dataset.yaml)");
  }
  if (o.rows < 2 || o.cols < 2) {
    std::ostringstream msg;
    msg << "--rows and --cols: inspecting a single capture needs the board: --rows R --cols C, the markers per "
           "column and per row as seen in the image, at least 2 each (got "
        << o.rows << " x " << o.cols << ")";
    throw DatasetError(msg.str());
  }
  if (!(o.spacing_mm > 0)) {
    std::ostringstream msg;
    msg << "--spacing: inspecting a single capture needs the distance between neighbouring markers in mm, "
           "more than 0 (";
    if (o.spacing_mm == 0) {
      msg << "not given";
    } else {
      msg << "got " << o.spacing_mm;
    }
    msg << "); the board's size tells its plane from the table's";
    throw DatasetError(msg.str());
  }
  Dataset ds;
  ds.file = o.cloud;
  ds.board.pattern = *pattern;
  ds.board.rows = o.rows;
  ds.board.cols = o.cols;
  ds.board.spacing_mm = o.spacing_mm;
  if (const std::string bad = ds.board.validate(); !bad.empty()) {
    throw DatasetError("--pattern, --rows, --cols, --spacing: " + bad);
  }
  const auto units = filters::parseCloudUnits(o.cloud_units);
  if (!units) throw DatasetError("--cloud-units: use mm, m or auto, got '" + o.cloud_units + "'");
  ds.cloud_units = *units;

  CaptureSpec spec;
  spec.id = o.cloud.stem().string();
  spec.cloud = o.cloud;
  spec.image = o.image;
  ds.captures.push_back(spec);
  return ds;
}

}  // namespace gantrycal::pipeline
