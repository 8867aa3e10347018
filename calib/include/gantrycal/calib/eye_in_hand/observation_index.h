#pragma once
// Observations grouped by marker ("tracks"), built once per solve and shared by the estimators.
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <vector>

namespace gantrycal::calib {

/// The observations of one marker: order[begin, end) in ObservationIndex, ascending capture.
struct MarkerTrack {
  int marker = 0;
  int begin = 0;
  int end = 0;
  int size() const { return end - begin; }
};

struct ObservationIndex {
  std::vector<int> order;           ///< observation indices sorted by (marker, capture)
  std::vector<MarkerTrack> tracks;  ///< one per marker id, ascending id
  int captures = 0;                 ///< number of captures (robot positions)

  /// The track of `marker`, nullptr when it is seen in no capture.
  const MarkerTrack* find(int marker) const;
};

/// Groups `problem.observations` by marker. Observations must have valid capture indices
/// (checked by the solve before).
ObservationIndex indexObservations(const HandEyeProblem& problem);

}  // namespace gantrycal::calib
