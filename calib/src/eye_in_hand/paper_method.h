#pragma once
// Internal: what Method::paper does in place of steps 3 and 6 of the solve (hand_eye.h).
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/translation.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib::detail {

/// Step 1 note: the published method uses captures 0 (reference), 1 and 2 only; empty when
/// there are no others.
std::optional<std::string> paperCapturesWarning(const HandEyeProblem& problem, const Naming& naming);

/// Step 3: the published rotation from the moves of captures 1 and 2 from capture 0 and the
/// markers' mean shifts (twoMoveRotation, rotation.h). Appends to `warnings` when the moves are
/// not orthogonal, or when there is no rotation (parallel or zero moves, no shared marker): the
/// observability check then says which move to add.
std::optional<Eigen::Matrix3d> paperRotation(const HandEyeProblem& problem, const ObservationIndex& index,
                                             const Naming& naming, std::vector<Warning>* warnings);

/// Step 6: the published translation, (4) in the reference capture (or the first that sees the
/// marker) averaged over the `usable` contacts.
Eigen::Vector3d paperTranslation(const std::vector<ContactEstimate>& estimates, const std::vector<int>& usable);

}  // namespace gantrycal::calib::detail
