#pragma once
// Every refusal's stable code (issue 26): one word a script, a regression check or a support
// request can rely on, printed on stderr after the message ("  code: board_not_found ...") and
// written to report.json ("refusal": {"code": ...}). docs/refusals.md lists each one with its
// cause, how to confirm it and the fix; a test fails when a code here is not listed there.
#include <gantrycal/calib/common/calibration.h>

#include <string>
#include <string_view>

namespace gantrycal::pipeline {

struct RefusalCode {
  const char* code;  ///< the stable word: "board_not_found"
  int exit_code;     ///< 1: the data cannot give a calibration, 2: bad input, 3: a bug
  const char* what;  ///< one line: what it means
};

/// Every code gantrycal emits; docs/refusals.md lists each (a test holds the two together).
inline constexpr RefusalCode kRefusalCodes[] = {
    {"dataset_invalid", 2, "dataset.yaml cannot be read or breaks the format (the message gives file:line)"},
    {"options_invalid", 2, "a command-line option, --set parameter or pipeline file is wrong"},
    {"output_unwritable", 2, "the output folder or a file in it cannot be written"},
    {"capture_unreadable", 2, "a capture's file is missing, not a file, damaged or of an unsupported kind"},
    {"cloud_frame", 2, "a cloud is not in its sensor's camera frame (mirrored, OpenGL's, behind, moved)"},
    {"image_not_registered", 2, "the image given beside a cloud is not pixel-aligned with it"},
    {"cloud_units", 2, "the declared cloud units contradict the clouds"},
    {"board_definition", 2, "the board's pattern, rows or columns contradict what the image shows"},
    {"board_not_found", 1, "the board was not found in a capture's image"},
    {"board_plane_not_found", 1, "the board was found in the image but no plane fits the cloud around it"},
    {"depth_intrinsics", 2, "a depth map's intrinsics cannot be its own (the principal point outside it, or for "
                            "another resolution)"},
    {"depth_kind", 2, "a depth map read as z holds range, or the other way round"},
    {"board_without_depth", 1, "the board was found in the image, but too few of its markers have depth"},
    {"captures_identical", 2, "two captures are the same file or the same data"},
    {"board_spacing", 2, "the board's spacing in dataset.yaml contradicts the pitch the clouds measure"},
    {"sensor_lengths", 2, "the sensor's lengths are off by a factor: depth units, focal lengths or cloud units"},
    {"board_turned", 1, "a capture sees the board turned or mirrored against the first capture"},
    {"invalid_input", 2, "the problem given to the solver is malformed (a duplicate observation, a bad index)"},
    {"insufficient_data", 1, "too few captures, shared markers or usable touches"},
    {"units_mismatch", 2, "the robot's lengths and the sensor's disagree by a unit's factor"},
    {"degenerate_motion", 1, "the robot's moves do not determine the rotation"},
    {"collinear_touches", 1, "a fixed sensor's touched markers lie on one line"},
    {"no_contact_consensus", 1, "the contacts disagree and no set of them agrees"},
    {"sensor_scale_mismatch", 1, "the sensor's scale is off and solve.sensor_scale=fixed forbids correcting it"},
    {"checks_disagree", 1, "the checks disagree with the calibration beyond their expected error"},
    {"checks_in_another_frame", 1, "the checks are written in another frame than the contacts"},
    {"inconsistent_moves", 1, "the robot's positions disagree with what the sensor saw"},
    {"board_moved", 1, "a fixed sensor's capture sees the board elsewhere than the others"},
    {"mirrored_frame", 2, "the robot's (or the touches') frame is mirrored against the sensor's"},
    {"c_axis_not_measured", 1, "touches away from C = 0 while the contacts do not determine the C axis"},
    {"c_axis_touches_disagree", 1, "the touches at several C angles do not fit one turn of the C axis"},
    {"c_axis_mounting", 2, "c_axis's sensor (before_c, after_c) contradicts what two captures at one stop show, or "
                           "auto cannot tell"},
    {"c_axis_after_c", 1, "a sensor that turns with the C axis (sensor: after_c) and a grid board whose turned views "
     "cannot be numbered: an asymmetric circle grid, a C angle without a robot move in the XY plane, or C's direction "
     "resting on moves along one line at one angle"},
    {"internal_error", 3, "a bug in gantrycal, not a fault of the input: please report it"},
};

/// The entry of `code`, or nullptr for a word that is not a code.
const RefusalCode* findRefusal(std::string_view code);

/// The code of a failed solve's status (statusName: the same words); "internal_error" for ok.
const char* refusalOf(calib::Status status);

/// "  code: board_not_found (docs/refusals.md#board_not_found)": the line printed after the error.
std::string refusalLine(std::string_view code);

}  // namespace gantrycal::pipeline
