#include "gantrycal/calib/eye_in_hand/observation_index.h"

#include <algorithm>
#include <numeric>

namespace gantrycal::calib {

const MarkerTrack* ObservationIndex::find(int marker) const {
  const auto it = std::lower_bound(tracks.begin(), tracks.end(), marker,
                                   [](const MarkerTrack& t, int m) { return t.marker < m; });
  return it != tracks.end() && it->marker == marker ? &*it : nullptr;
}

ObservationIndex indexObservations(const HandEyeProblem& problem) {
  const auto& obs = problem.observations;
  ObservationIndex index;
  index.captures = static_cast<int>(problem.robot_mm.size());
  index.order.resize(obs.size());
  std::iota(index.order.begin(), index.order.end(), 0);
  std::sort(index.order.begin(), index.order.end(), [&obs](int a, int b) {
    return obs[a].marker != obs[b].marker ? obs[a].marker < obs[b].marker
                                          : obs[a].capture < obs[b].capture;
  });
  const int n = static_cast<int>(index.order.size());
  for (int i = 0; i < n;) {
    const int marker = obs[index.order[i]].marker;
    int end = i + 1;
    while (end < n && obs[index.order[end]].marker == marker) ++end;
    index.tracks.push_back({marker, i, end});
    i = end;
  }
  return index;
}

}  // namespace gantrycal::calib
