#pragma once
// The board as the second ruler: its measured pitch against the declared one.
//
// With (1) of board_consistency.h written with unscaled axes, sensor_p_j = o + x_j a + y_j b, a
// board printed at scale k (every length k times the declared) and a sensor whose points are
// corrected by C gives |a| = |b| = k: the least-squares a, b of each capture (all its markers)
// measure the print scale. The robot's moves do not enter, so this ruler is only as good as the
// sensor's own scale: applied after the sensor's correction (sensor_scale.h) it is the print
// scale; without one (a single capture) it is the print scale times the sensor's scale.
#include "gantrycal/calib/common/board_consistency.h"

#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

struct BoardPitch {
  bool measured = false;  ///< at least one capture with markers spread in two directions
  double ratio = 1.0;     ///< measured / declared (0.99: printed at 99 %)
  double sigma = 0.0;     ///< 1 sigma of ratio
  double along_rows = 1.0;     ///< |a| alone: along the rows (board x)
  double along_columns = 1.0;  ///< |b| alone: along the columns (board y)
  int captures = 0;
  int markers = 0;
  /// RMS residual per axis of the markers about the fitted grid (mean over the captures), mm:
  /// what a single marker's position errs by, its bias included.
  double residual_rms_mm = 0.0;
};

/// Fits (1) to every capture's markers (each after `correction`: p -> C p) and combines |a|
/// and |b| over the captures, weighted by the board coordinates' spread. 1 sigma: the larger of
/// the fits' own (their residual RMS over the spread) and the scatter between captures, over
/// sqrt(captures).
BoardPitch measureBoardPitch(const std::vector<std::vector<BoardMarkerPosition>>& captures,
                             const Eigen::Matrix3d& correction = Eigen::Matrix3d::Identity());

}  // namespace gantrycal::calib
