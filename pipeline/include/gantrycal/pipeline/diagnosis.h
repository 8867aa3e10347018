#pragma once
// Which mistake explains the data? When touches disagree with the calibration (contacts left out
// of the consensus, no consensus, checks that fail the gate), the usual causes at a cell are a
// wrong marker index (the touch was on the neighbour), or the whole grid numbered another way
// (rows counted from the bottom, columns from the right, the board read turned 180 deg, rows and
// columns swapped). These tests turn those hypotheses into sentences that name the marker and
// the fix, using the board's geometry (so they live here, not in calib/).
#include <gantrycal/calib/eye_to_hand/eye_to_hand.h>
#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/pipeline/dataset.h>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// Findings for `result` (the solve of `problem`, made from `dataset` by makeProblem, with
/// `options`), most telling first; empty when nothing stands out or there is nothing to explain:
///  - a contact left out, or a check off, whose touched point lies on another marker's predicted
///    position ("checks[3] was touched 0.04 mm from where marker [3, 5] is, not [3, 4]");
///  - every check shifted by the same whole number of rows/columns: the contacts' indices are
///    off by that ("contacts[0] names [3, 5]: touched at [3, 4]?");
///  - contacts (and checks) that agree only under one of the board's symmetries ("the contacts
///    agree when their rows are counted from the bottom").
/// Re-solves `problem` for the symmetries (a few ms each).
std::vector<std::string> diagnoseTouches(const Dataset& dataset, const calib::HandEyeProblem& problem,
                                         const calib::SolveOptions& options, const calib::SolveResult& result);

/// Checks that agree with the calibration once moved (and turned) together: they were written in
/// another frame than the robot positions and contacts -- as offsets from a contact ("as offsets
/// from contacts[0]"), or in a user frame shifted or turned about Z. Tested when the check gate
/// failed with most checks off and >= 3 checks are seen: a rigid fit (Umeyama, no scale) of the
/// touched positions onto the predicted ones whose residuals are within 3 x the checks' expected
/// error (at least 0.3 mm) while the fit moves them by more than 10 x it -- by a contact's
/// position, or by more than 50 mm (a shift of a few mm is a bad touch of a lone contact, not a
/// frame). The sentence names the shift (and turn) and says what to write; nullopt otherwise.
/// Either mounting; the runner asks only when diagnoseTouches found nothing (a wrong contact
/// index also moves every check by one vector: a whole number of markers).
std::optional<std::string> checksInAnotherFrame(const calib::Calibration& result,
                                                const std::vector<calib::TouchedMarker>& contacts,
                                                const calib::Naming& naming);

/// eye_to_hand: a contact left out, or a check off, whose touched point lies on another marker's
/// position in base (as the fitted base_T_sensor puts it): "contacts[2] was touched 0.05 mm from
/// where marker [6, 8] is, not [6, 7]: write [6, 8]". Empty when nothing stands out.
std::vector<std::string> diagnoseFixedSensorTouches(const Dataset& dataset, const calib::EyeToHandProblem& problem,
                                                    const calib::EyeToHandResult& result, const calib::Naming& naming);

}  // namespace gantrycal::pipeline
