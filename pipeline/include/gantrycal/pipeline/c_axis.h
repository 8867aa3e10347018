#pragma once
// A gantry head's rotary C axis in a dataset (docs/dataset-format.md, "A C axis"): the axis fitted
// to the touches at their C angles, and the touches moved to where the TCP stood, before the
// hand-eye solve takes them.
#include <gantrycal/calib/c_axis/tool_axis.h>
#include <gantrycal/calib/common/noise.h>
#include <gantrycal/pipeline/dataset.h>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// What prepareCAxis made of a dataset.
struct CAxisPreparation {
  /// The dataset the solve takes (unusable when `refusal` is set).
  Dataset dataset;
  /// The fit, when it ran: ok (the touches corrected by it), tool_on_axis (nothing to correct) or
  /// the refusal's cause.
  std::optional<calib::ToolAxisResult> axis;
  std::vector<std::string> warnings;
  std::string refusal;  ///< the refusal's code (refusal.h), empty when the dataset can be solved
  std::string error;    ///< the refusal's message: what is wrong and what to do
  /// Per touch of the axis's fit (axis->residual_mm, used): the dataset's contacts[] index.
  std::vector<int> axis_contacts;
};

/// One capture's valid markers in the sensor frame (mm), by marker index: what
/// checkCAxisMounting compares.
struct SeenMarkers {
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> sensor_mm;
};

/// What the captures say about where the sensor sits against the C axis.
struct CAxisMountEvidence {
  std::optional<CAxisSensor> seen;  ///< what a pair of captures shows, when one does
  /// "captures 'origin' and 'c90' (one robot position, C = 0 and 90 deg) see the board in one
  /// place (0.04 mm RMS apart)": the pair and what it shows; empty when no pair tells.
  std::string evidence;
  std::string refusal;  ///< c_axis_mounting, when the declaration and the data disagree or auto cannot tell
  std::string error;
};

/// docs/dataset-format.md, "A C axis": two captures at one robot position (within 0.05 mm) whose C
/// angles differ by 5 deg or more (modulo 360) tell the mounting. The sensor before C sees the
/// board in one place in both (the markers within 1 mm RMS of each other); after C it sees the
/// board turned by the C angle between them (the rigid fit of one capture's markers to the
/// other's turns by that angle, within a quarter of it, Umeyama 1991); anything else is the
/// board or the sensor moved, refused. With `c_axis: {sensor: auto}` the mounting is what the
/// pair shows (refused when no pair tells); a declaration the pair contradicts is refused with
/// what the data show. `captures` in the dataset's order; at least 4 markers shared. Without
/// `c_axis`, nothing.
CAxisMountEvidence checkCAxisMounting(const Dataset& dataset, const std::vector<SeenMarkers>& captures);

/// The pairs of captures checkCAxisMounting compares, as indices into dataset.captures (i < j):
/// one robot position (within 0.05 mm), C angles 5 deg or more apart (modulo 360). None, and
/// `sensor: auto` is refused.
std::vector<std::pair<int, int>> mountingPairs(const Dataset& dataset);

/// dataset.yaml's `c_axis: {sensor: before_c}`: fits the axis (calib::solveToolAxis, the noise
/// priors' contact and robot sigma) to the contacts at their C angles and returns the dataset the
/// hand-eye solve takes: each marker touched at several angles becomes one contact at the base
/// position the fit gives it; every other contact and every check moves to where the TCP stood
/// (its position plus tcpOffsetAt(c_deg)), marked c_corrected, a check with what the axis's error
/// adds to it (c_covariance_mm2, tcpOffsetCovariance; part of its expected error); each contact is
/// labelled with the entries it comes from. Without `c_axis` the dataset as it is. When every
/// touch is at C = 0 nothing is measured and nothing corrected (a warning says so); when the fit
/// finds the TCP on the axis the touches are used as they are, a marker's touches at several
/// angles as one contact at their mean. Refusals name the file and line of the touch at fault.
/// A sensor after C: the dataset as it is (the after-C solve takes the touches as touched), or the
/// refusal c_axis_after_c for a grid board (its numbering does not follow the turned views).
/// Refusals (the result's `refusal`): c_axis_not_measured (touches away from C = 0 and an axis
/// the contacts do not determine), c_axis_touches_disagree, c_axis_after_c, invalid_input.
CAxisPreparation prepareCAxis(const Dataset& dataset, const calib::NoiseModel& noise);

}  // namespace gantrycal::pipeline
